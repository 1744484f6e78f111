//! The lockstep engine: a face and its supports, stepped tick by tick with the semantics of
//! docs/architecture.md ("The lockstep"). Tick k:
//! 1. every support's position is measured at t_k = k·dt;
//! 2. every support steps on its measurement and its neighbours' outputs of tick k−1 (never k),
//!    in any order — in this process ([`LocalSupports`]) or in other processes (the plant's
//!    [`Supports`] implementation over the wire);
//! 3. the face integrates to t_{k+1} with the commands held.
//!
//! [`Engine::step_with`] is the one routine that steps a tick, whoever computes the commands:
//! `longwall sim`, the plant process and the benchmarks all go through it. Because step 2 reads
//! only tick k−1 neighbour data, the stepping order cannot change a bit of the result;
//! [`LocalSupports::set_order`] exists to prove it.

mod build;
pub mod checkpoint;
mod error;
mod local;
mod recorder;
mod shears;
pub mod shield;
mod sleep;
pub mod support;
pub mod support_io;
mod supports;

pub use build::{build_controller, build_controller_on, custom_setup};
pub use error::EngineError;
pub use local::LocalSupports;
pub use supports::{Supports, TickInput, TickOutputs};

use control::{ControlOutput, OnStall, StallEvent};
use hydraulics::{Face, Rng, SampledSensor};
use scenario::config::FaultSpec;
use scenario::{InputTable, Metrics, TraceRow, ValidConfig};

use recorder::Recorder;
use support::StepReport;

/// Where a tick's recorded rows go (tick, one row per support), for a [`Supports`] with error E.
pub type RowSink<'a, E> = dyn FnMut(u64, &[TraceRow]) -> Result<(), E> + 'a;

/// A face stepped tick by tick, with its metrics and trace rows.
#[derive(Debug)]
pub struct Engine {
    config: ValidConfig,
    face: Face,
    sensor_rngs: Vec<Rng>,
    sensors: Vec<SampledSensor>,
    sensor_faults: Vec<Option<FaultSpec>>,
    stuck_at: Vec<Option<f64>>,
    tick: u64,
    measurements: Vec<f64>,
    out: TickOutputs,
    commands: Vec<f64>,
    recorder: Recorder,
    faults: scenario::summary::Faults,
    /// The supports of `longwall sim`, when they run in this process.
    local: Option<LocalSupports>,
    /// The face's side of many shears (a face with `[advance]`).
    shears: Option<shears::FaceComputer>,
}

impl Engine {
    /// An engine with its supports in this process (controllers, or the open-loop table).
    pub fn new(config: ValidConfig, input: Option<InputTable>) -> Result<Self, EngineError> {
        Self::with_registry(config, input, &control::Registry::new())
    }

    /// As [`Self::new`], with the custom controllers `registry` holds.
    pub fn with_registry(
        config: ValidConfig,
        input: Option<InputTable>,
        registry: &control::Registry,
    ) -> Result<Self, EngineError> {
        let local = LocalSupports::with_registry(&config, input, registry)?;
        let mut engine = Self::external(config)?;
        engine.local = Some(local);
        Ok(engine)
    }

    /// An engine whose commands come from outside (another process, or supports the caller
    /// holds): step it with [`Self::step_with`].
    pub fn external(config: ValidConfig) -> Result<Self, EngineError> {
        let n = config.face.supports;
        let face = Face::new(
            (0..n).map(|j| config.cylinder_params(j)).collect(),
            config.coupling,
            config.disturbances(),
            config.initial_states(),
            config.timing.dt_control_s,
            config.plant_substeps(),
        )?
        .with_parts(config.plant_parts())?;
        let face = match config.economy.rest_params() {
            Some(rest) => face.with_rest(rest)?,
            None => face,
        };
        let face = match &config.advance {
            Some(a) => face.with_shields(hydraulics::ShieldParams {
                mass_kg: a.shield_mass_kg,
                friction_n: a.friction_n(),
            })?,
            None => face,
        };
        let shears = shears::FaceComputer::of(&config, &face);
        Ok(Self {
            sensor_rngs: (0..n).map(|j| config.sensor_rng(j)).collect(),
            sensors: (0..n)
                .map(|_| SampledSensor::new(config.sensor, config.timing.dt_control_s))
                .collect(),
            sensor_faults: (0..n).map(|j| config.sensor_fault(j)).collect(),
            stuck_at: vec![None; n],
            tick: 0,
            measurements: vec![0.0; n],
            out: TickOutputs {
                outputs: vec![ControlOutput::default(); n],
                reports: vec![StepReport::default(); n],
            },
            commands: vec![0.0; n],
            recorder: Recorder::new(&config),
            faults: scenario::summary::Faults {
                stale_neighbour_ticks_per_support: vec![0; n],
                ..Default::default()
            },
            face,
            local: None,
            shears,
            config,
        })
    }

    pub fn config(&self) -> &ValidConfig {
        &self.config
    }

    /// Ticks done so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// All ticks run, or the run stopped at a stall (`on_stall = "stop"`).
    pub fn is_done(&self) -> bool {
        self.tick >= self.config.ticks() || self.faults.stopped_at.is_some()
    }

    /// The stall the run stopped at, if it did.
    pub fn stopped_at(&self) -> Option<scenario::summary::Stalled> {
        self.faults.stopped_at
    }

    pub fn metrics(&self) -> &Metrics {
        self.recorder.metrics()
    }

    pub fn face(&self) -> &Face {
        &self.face
    }

    /// The in-process supports (for the stepping-order test).
    pub fn local_supports_mut(&mut self) -> Option<&mut LocalSupports> {
        self.local.as_mut()
    }

    /// Fault counters of the face itself (sensor faults, stale neighbours, degraded ticks).
    pub fn faults(&self) -> &scenario::summary::Faults {
        &self.faults
    }

    /// One tick with the in-process supports; returns the tick's trace rows (one per support).
    pub fn step(&mut self) -> Result<&[TraceRow], EngineError> {
        let mut local = self.local.take().ok_or(EngineError::NoLocalSupports)?;
        let stepped = self.step_with(&mut local, &mut |_, _| Ok(()));
        self.local = Some(local);
        stepped?;
        Ok(self
            .recorder
            .record(&self.face, &self.config)
            .unwrap_or(&[]))
    }

    /// The one tick routine: measure, let `supports` compute (recording the previous tick in
    /// the meantime, its rows going to `rows`), integrate.
    pub fn step_with<S: Supports>(
        &mut self,
        supports: &mut S,
        rows: &mut RowSink<'_, S::Error>,
    ) -> Result<(), S::Error> {
        let tick = self.tick;
        let t_s = self.config.tick_time_s(tick);
        if let Some(shears) = &mut self.shears {
            shears.before_tick(&self.config, t_s, &mut self.face);
        }
        self.measure(t_s);
        let Self {
            config,
            face,
            recorder,
            measurements,
            out,
            shears,
            ..
        } = self;
        let input = TickInput {
            tick,
            t_s,
            measurements,
            alignment_m: shears.as_ref().map_or(&[], |s| s.corrections_m()),
        };
        out.reports.fill(StepReport::default());
        supports.exchange(input, out, &mut || match recorder.record(face, config) {
            Some(r) => rows(tick - 1, r),
            None => Ok(()),
        })?;
        // An implementation that never called `meanwhile` leaves the previous tick pending.
        if let Some(r) = self.recorder.record(&self.face, &self.config) {
            rows(tick - 1, r)?;
        }
        if let Some(shears) = &mut self.shears {
            shears.note_force(self.recorder.peak_coupling_force_n());
        }
        for (j, report) in self.out.reports.iter().enumerate() {
            note_into(&mut self.faults, tick, j, report);
            if report.stall.is_none() && !report.left_behind {
                // Most supports of a long face, most ticks: nothing more to note.
                continue;
            }
            let event = scenario::summary::Stalled {
                support: j,
                tick,
                t_s,
                chain_force_n: self.recorder.last_coupling_force_n(j),
            };
            match report.stall {
                Some(StallEvent::Stalled) => self.faults.stalled.push(event),
                Some(StallEvent::Freed) => self
                    .faults
                    .freed
                    .push(scenario::summary::Recovered { support: j, tick }),
                None => {}
            }
            if report.left_behind {
                self.faults.left_behind.push(event);
                if self.config.controller.stall_params().on_stall == OnStall::Stop
                    && self.faults.stopped_at.is_none()
                {
                    self.faults.stopped_at = Some(event);
                }
            }
        }
        self.integrate(t_s)?;
        Ok(())
    }

    /// The last tick's rows, once the run is over (or interrupted).
    pub fn finish(&mut self) -> Option<(u64, &[TraceRow])> {
        if let Some(shears) = &mut self.shears {
            shears.finish(self.config.tick_time_s(self.tick), &self.face);
        }
        let last = self.tick.checked_sub(1)?;
        self.recorder
            .record(&self.face, &self.config)
            .map(|r| (last, r))
    }

    /// Step 1: every support's measurement for tick k (the noise stream is drawn whatever the
    /// injected sensor faults do with the reading). A ram the face held at rest over the last
    /// step reads as it did (economy `rest = "hold"`: it has not moved; no new noise is drawn),
    /// unless its sensor has a fault to inject.
    fn measure(&mut self, t_s: f64) {
        let tick = self.tick;
        for (j, (((m, s), rng), sensor)) in self
            .measurements
            .iter_mut()
            .zip(self.face.states())
            .zip(&mut self.sensor_rngs)
            .zip(&mut self.sensors)
            .enumerate()
        {
            if tick > 0 && self.sensor_faults[j].is_none() && self.face.is_held(j) {
                continue;
            }
            *m = sensor.read(tick, s.position_m, rng);
            match self.sensor_faults[j] {
                // A reed welded shut: beyond it the rod reads the reed's position.
                Some(FaultSpec::StuckReed { at_s, reed_m, .. }) if t_s >= at_s => {
                    *m = m.min(reed_m)
                }
                Some(FaultSpec::StuckSensor { at_s, .. }) if t_s >= at_s => {
                    *m = *self.stuck_at[j].get_or_insert(*m)
                }
                Some(FaultSpec::SensorDropout { at_s, for_s, .. })
                    if t_s >= at_s && t_s < at_s + for_s =>
                {
                    *m = f64::NAN
                }
                _ => {}
            }
        }
    }

    /// Step 3: hold the commands over the tick and integrate; the tick's rows are recorded
    /// later (during the next exchange, or by [`Self::finish`]).
    fn integrate(&mut self, t_s: f64) -> Result<(), EngineError> {
        for (c, out) in self.commands.iter_mut().zip(&self.out.outputs) {
            *c = out.command_v;
            self.faults.safe_ticks += u64::from(out.degraded);
        }
        if self.shears.is_some() {
            for (j, out) in self.out.outputs.iter().enumerate() {
                self.face.set_lowered(j, out.lowered);
            }
        }
        self.recorder.hold(
            self.tick,
            self.face.state(),
            &self.measurements,
            &self.out.outputs,
            &self.commands,
        );
        self.face.step(&self.commands, t_s)?;
        self.tick += 1;
        Ok(())
    }

    /// Final positions of the face (its pans), for the final straightness.
    pub fn final_positions_m(&self) -> Vec<f64> {
        (0..self.face.len()).map(|j| self.face.pan_m(j)).collect()
    }

    /// The record of each pass so far (empty on a face without `[advance]`; the pass in
    /// progress is added by [`Self::finish`]).
    pub fn pass_records(&self) -> &[scenario::metrics::passes::PassRecord] {
        self.shears.as_ref().map_or(&[], |s| s.records())
    }

    /// The pan and shield lines at the end of each pass recorded.
    pub fn pass_lines(&self) -> &[scenario::metrics::passes::PassLine] {
        self.shears.as_ref().map_or(&[], |s| s.lines())
    }
}

fn note_into(faults: &mut scenario::summary::Faults, tick: u64, support: usize, r: &StepReport) {
    if r.neighbour_stale {
        faults.stale_neighbour_ticks += 1;
        if let Some(n) = faults.stale_neighbour_ticks_per_support.get_mut(support) {
            *n += 1;
        }
    }
    if let Some(d) = r.newly_degraded {
        faults.degraded.push(scenario::summary::Degraded {
            support,
            tick,
            reason: d.as_str().to_owned(),
        });
    }
    if r.recovered {
        faults
            .recovered
            .push(scenario::summary::Recovered { support, tick });
    }
}
