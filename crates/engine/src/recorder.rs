//! What a tick leaves for the record: the state the face started the tick from, the
//! measurements and outputs the supports used, turned into trace rows and metrics once the
//! tick is integrated (a distributed plant does it while the supports compute the next tick).

use control::{ControlOutput, Trajectory};
use hydraulics::face::CylinderObservation;
use hydraulics::{Face, FaceState};
use scenario::config::ControllerKind;
use scenario::{Metrics, TraceRow, ValidConfig};

#[derive(Debug)]
pub(crate) struct Recorder {
    nominal_input_gain: f64,
    trajectories: Vec<Trajectory>,
    /// The tick integrated but not yet recorded.
    pending: Option<u64>,
    snapshot: FaceState,
    observations: Vec<CylinderObservation>,
    /// What the observation works in, kept so that a recorded tick allocates nothing.
    scratch: hydraulics::ObserveScratch,
    measured: Vec<f64>,
    outputs: Vec<ControlOutput>,
    commands: Vec<f64>,
    saturated: Vec<bool>,
    rows: Vec<TraceRow>,
    metrics: Metrics,
    /// On a face of many shears, the plan is each pass's nominal push (from the nominal line
    /// of the pass before).
    passes: Option<NominalPasses>,
}

/// The nominal plans of a face of many shears: pass p pushes from y₀ + p·W by W.
#[derive(Debug, Clone)]
struct NominalPasses {
    plan: scenario::config::ShearerPlan,
    supports: usize,
    period_s: f64,
    start_m: f64,
}

impl NominalPasses {
    fn of(config: &ValidConfig) -> Option<Self> {
        config.advance.as_ref()?;
        Some(Self {
            plan: config.shearer()?,
            supports: config.face.supports,
            period_s: config.pass_period_s()?,
            start_m: config.start.position_m,
        })
    }

    fn nominal(&self, support: usize, t_s: f64) -> Trajectory {
        let pass = scenario::config::pass_of(t_s, self.period_s, self.plan.passes);
        let web = self.plan.web_m;
        self.plan.pass_push(
            pass,
            support,
            self.supports,
            self.period_s,
            self.start_m + f64::from(pass) * web,
            web,
        )
    }
}

impl Recorder {
    pub(crate) fn new(config: &ValidConfig) -> Self {
        let n = config.face.supports;
        let windows = (0..n).map(|j| config.error_window_s(j)).collect();
        let with_estimation = config.controller.kind == ControllerKind::Nnoc;
        let passes = NominalPasses::of(config);
        // Many shears: the face is judged against the last pass's nominal line.
        let last_pass_s = config.timing.duration_s - config.timing.dt_control_s;
        let plan = scenario::metrics::FacePlan {
            pass_tolerance_m: config.pass_tolerance_m(),
            trajectories: (0..n)
                .map(|j| match &passes {
                    Some(p) => p.nominal(j, last_pass_s),
                    None => config.trajectory(j),
                })
                .collect(),
            dt_s: config.timing.dt_control_s,
            joint_limit_deg: config.conveyor.map(|c| c.joint_limit_deg),
            rated_connector_load_n: config.conveyor.and_then(|c| c.rated_connector_load_n),
            drag_share_load_n: config
                .conveyor
                .and_then(|c| Some(c.rated_connector_load_n? * c.drag_share_of_rating?)),
        };
        Self {
            nominal_input_gain: config.controller.nnoc.nominal_input_gain,
            trajectories: (0..n).map(|j| config.trajectory(j)).collect(),
            pending: None,
            snapshot: FaceState::default(),
            observations: Vec::with_capacity(n),
            scratch: hydraulics::ObserveScratch::default(),
            measured: vec![0.0; n],
            outputs: vec![ControlOutput::default(); n],
            commands: vec![0.0; n],
            saturated: vec![false; n],
            rows: vec![TraceRow::default(); n],
            metrics: Metrics::new(windows, with_estimation).with_plan(plan),
            passes,
        }
    }

    pub(crate) fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// The force the pan chain put on support `j` in the last recorded tick, N.
    pub(crate) fn last_coupling_force_n(&self, j: usize) -> f64 {
        self.rows.get(j).map_or(0.0, |r| r.fc_n)
    }

    /// The largest |f_c| of the last recorded tick, N.
    pub(crate) fn peak_coupling_force_n(&self) -> f64 {
        self.rows.iter().map(|r| r.fc_n.abs()).fold(0.0, f64::max)
    }

    /// Keep what tick `tick`'s rows need, before the face integrates it.
    pub(crate) fn hold(
        &mut self,
        tick: u64,
        state: &FaceState,
        measured: &[f64],
        outputs: &[ControlOutput],
        commands: &[f64],
    ) {
        self.snapshot.clone_from(state);
        self.measured.copy_from_slice(measured);
        self.outputs.copy_from_slice(outputs);
        self.commands.copy_from_slice(commands);
        for (s, o) in self.saturated.iter_mut().zip(outputs) {
            *s = o.saturated;
        }
        self.pending = Some(tick);
    }

    /// Trace rows and metrics of the held tick, once (None if already recorded).
    pub(crate) fn record(&mut self, face: &Face, config: &ValidConfig) -> Option<&[TraceRow]> {
        let k = self.pending.take()?;
        let t = config.tick_time_s(k);
        face.observe_recorded(
            &self.snapshot,
            &self.commands,
            t,
            &mut self.observations,
            &mut self.scratch,
        );
        for (j, row) in self.rows.iter_mut().enumerate() {
            let s = self.snapshot.cylinders[j];
            let o = &self.observations[j];
            let out = &self.outputs[j];
            let yd_m = match &self.passes {
                Some(p) => p.nominal(j, t).position_m(t),
                None => self.trajectories[j].position_m(t),
            };
            *row = TraceRow {
                t_s: t,
                support: j,
                yd_m,
                yr_m: out.reference_m.unwrap_or(yd_m),
                y_m: face
                    .shields()
                    .map_or(s.position_m, |sh| sh.pan_m(j, s.position_m)),
                y_meas_m: self.measured[j],
                v_mps: s.velocity_mps,
                a_mps2: o.acceleration_mps2,
                z: out.estimate.z,
                phi: o.jerk_mps3 - self.nominal_input_gain * out.command_v,
                phi_hat: out.estimate.phi_hat,
                u_v: out.command_v,
                p1_pa: s.cap_pressure_pa,
                p2_pa: s.rod_pressure_pa,
                fc_n: o.coupling_force_n,
                active: out.active,
                theta_deg: o.joint_angle_rad.to_degrees(),
            };
        }
        self.metrics.record(&self.rows, &self.saturated);
        Some(&self.rows)
    }
}
