//! The face's side of many shears, run by the plant: the floor each pass's advances meet,
//! the face computer's alignment offsets (`alignment.mode = "offsets"`), and the record of
//! each pass (its face line and its metrics).
//!
//! At the start of pass p the plant sets where each ram's advance will meet its floor,
//! y_bind = y₀ + δ(j, p) (module `scenario::floor`). At the end of a pass it records the pan
//! and shield lines; under `offsets` it measures the pan line as an inertial unit on the
//! shearer would,
//! ```text
//! m_j = P_j + e_j + w_j,   e_j ~ N(0, σ_n²),   w_j = w_{j−1} + σ_d √(pitch/100 m) ξ_j,
//! ```
//! fits a straight line to m by least squares and sets c_j = −g (m_j − fit_j) for the next
//! pass, which the supports read with their measurements.

use hydraulics::Face;
use scenario::ValidConfig;
use scenario::config::AlignmentMode;
use scenario::floor::FloorField;
use scenario::metrics::passes::{PassLine, PassRecord, line_deviation};

/// The plant's record and rules of the shears.
#[derive(Debug, Clone)]
pub(crate) struct FaceComputer {
    period_s: f64,
    passes: u32,
    start_stroke_m: f64,
    floor: FloorField,
    /// Offsets mode only: the noise, drift, gain; and the corrections in force.
    offsets: Option<scenario::config::AlignmentConfig>,
    pitch_m: f64,
    corrections_m: Vec<f64>,
    /// The pass whose floor is set (None before the first tick).
    pass: Option<u32>,
    /// The pan line at the end of the last pass recorded (the start line before the first).
    last_pans_m: Vec<f64>,
    /// The largest |f_c| of the pass so far, N.
    peak_force_n: f64,
    records: Vec<PassRecord>,
    lines: Vec<PassLine>,
}

impl FaceComputer {
    /// The face computer of a face with `[advance]` (None without).
    pub(crate) fn of(config: &ValidConfig, face: &Face) -> Option<Self> {
        config.advance.as_ref()?;
        let plan = config.shearer()?;
        let n = config.face.supports;
        Some(Self {
            period_s: config.pass_period_s()?,
            passes: plan.passes,
            start_stroke_m: config.start.position_m,
            floor: FloorField::of(config)?,
            offsets: config
                .alignment
                .filter(|a| a.mode == AlignmentMode::Offsets),
            pitch_m: plan.pitch_m,
            corrections_m: vec![0.0; n],
            pass: None,
            last_pans_m: (0..n).map(|j| face.pan_m(j)).collect(),
            peak_force_n: 0.0,
            records: Vec::new(),
            lines: Vec::new(),
        })
    }

    /// The corrections the supports read this tick, m.
    pub(crate) fn corrections_m(&self) -> &[f64] {
        &self.corrections_m
    }

    /// Before tick k at t: at a pass's start, close the pass before it and set the new one's
    /// floor and offsets.
    pub(crate) fn before_tick(&mut self, config: &ValidConfig, t_s: f64, face: &mut Face) {
        let pass = scenario::config::pass_of(t_s, self.period_s, self.passes);
        if self.pass == Some(pass) {
            return;
        }
        if let Some(done) = self.pass {
            self.close(done, t_s, face);
            if let Some(a) = self.offsets {
                self.corrections_m = self.measure_offsets(config, pass, a, face);
            }
        }
        for j in 0..face.len() {
            face.set_binding_stroke(j, self.start_stroke_m + self.floor.shortfall_m(j, pass));
        }
        self.pass = Some(pass);
    }

    /// The largest connector force of a recorded tick, N.
    pub(crate) fn note_force(&mut self, force_n: f64) {
        self.peak_force_n = self.peak_force_n.max(force_n.abs());
    }

    /// The run is over at t: the pass in progress is recorded as it stands.
    pub(crate) fn finish(&mut self, t_s: f64, face: &Face) {
        if let Some(p) = self.pass.take() {
            self.close(p, t_s, face);
        }
    }

    pub(crate) fn records(&self) -> &[PassRecord] {
        &self.records
    }

    pub(crate) fn lines(&self) -> &[PassLine] {
        &self.lines
    }

    fn close(&mut self, pass: u32, t_s: f64, face: &Face) {
        let n = face.len();
        let pans: Vec<f64> = (0..n).map(|j| face.pan_m(j)).collect();
        let bases: Vec<f64> = (0..n).map(|j| face.base_m(j)).collect();
        let webs: Vec<f64> = pans
            .iter()
            .zip(&self.last_pans_m)
            .map(|(now, before)| now - before)
            .collect();
        self.records.push(PassRecord::of(
            pass,
            t_s,
            &pans,
            &bases,
            &webs,
            self.peak_force_n,
        ));
        self.lines.push(PassLine {
            pass,
            pans_m: pans.clone(),
            bases_m: bases,
            webs_m: webs,
        });
        self.last_pans_m = pans;
        self.peak_force_n = 0.0;
    }

    /// c_j for pass `pass` from the pan line measured with the inertial unit's errors.
    fn measure_offsets(
        &self,
        config: &ValidConfig,
        pass: u32,
        a: scenario::config::AlignmentConfig,
        face: &Face,
    ) -> Vec<f64> {
        let mut rng = config.ins_rng(pass);
        let step = a.ins_drift_m_per_100m * (self.pitch_m / 100.0).sqrt();
        let mut drift = 0.0;
        let measured: Vec<f64> = (0..face.len())
            .map(|j| {
                drift += step * rng.gaussian();
                face.pan_m(j) + a.ins_noise_sigma_m * rng.gaussian() + drift
            })
            .collect();
        line_deviation(&measured)
            .into_iter()
            .map(|d| (-a.gain * d).clamp(-a.max_correction_m, a.max_correction_m))
            .collect()
    }
}
