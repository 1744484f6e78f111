//! One support's per-tick logic, shared by the in-process engine and the support process so
//! that both do exactly the same: the lossy-link fault on the neighbour's estimate, the sensor
//! watch (safe state on a stuck or missing sensor, and back when a lost one returns), the
//! reference governor (the plan, shaped), and the controller step.

use control::governor::GovernorReport;
use control::{
    AnyController, ControlInput, ControlOutput, Controller, Degradation, Governor,
    NeighbourEstimate, NeighbourView, Nnoc, PanGeometry, Pi, SensorTiming, SensorWatch, StallEvent,
    StallWatch, Takeover, TargetStroke, Trajectory,
};
use hydraulics::Rng;
use scenario::ValidConfig;
use scenario::config::{ControllerKind, CooperationMode, ShearerPlan};

use crate::sleep::{Asleep, SleepRule, WAKE_BAND_M};

/// Build support j's controller from the config (shared with the support process).
pub fn build_controller(config: &ValidConfig, support: usize) -> Option<AnyController> {
    let dt = config.timing.dt_control_s;
    // Only the paper's law couples to the previous support's plan.
    let previous = support
        .checked_sub(1)
        .filter(|_| config.cooperation.mode == CooperationMode::Paper)
        .map(|i| config.trajectory(i));
    match config.controller.kind {
        ControllerKind::Nnoc => Some(AnyController::Nnoc(
            Nnoc::new(
                config
                    .controller
                    .nnoc
                    .for_sensor_delay(config.sensor.period_s, config.sensor.latency_s),
                config.cooperation.paper_law(),
                previous,
                dt,
            )
            .on_sensor(SensorTiming::of(
                config.sensor.period_s,
                config.sensor.latency_s,
                dt,
            )),
        )),
        ControllerKind::Pi => Some(AnyController::Pi(Pi::new(config.controller.pi, dt))),
        ControllerKind::TargetStroke => {
            Some(AnyController::TargetStroke(target_stroke(config, support)))
        }
        ControllerKind::OpenLoop => None,
    }
}

/// Support j's push to its target stroke: started behind the shearer (or at its plan's start
/// on a single-push schedule), towards the given share of its plan's stroke.
fn target_stroke(config: &ValidConfig, support: usize) -> TargetStroke {
    let params = config.controller.target_stroke_params();
    let n = config.face.supports;
    let plan = config.trajectory(support);
    let (origin_m, stroke_m, plan_start_s) = match plan {
        Trajectory::Push {
            origin_m,
            stroke_m,
            start_s,
            ..
        } => (origin_m, stroke_m, start_s),
        // Validation refuses the practice on a schedule without a push.
        _ => (plan.sample(0.0).position_m, 0.0, 0.0),
    };
    let start_s = match ShearerPlan::from_schedule(&config.schedule) {
        Some(s) => params.start_s(support, n, s.first_start_s, s.interval_s(), s.speed_mps),
        None => plan_start_s,
    };
    TargetStroke::new(
        params,
        start_s,
        origin_m + params.target_web_fraction * stroke_m,
        [support > 0, support + 1 < n],
        config.timing.dt_control_s,
    )
}

/// The conveyor as a cooperating governor sees it; none outside `governor` mode (validation
/// makes sure that mode has a `[conveyor]`).
fn pan_geometry(config: &ValidConfig) -> Option<PanGeometry> {
    let chain = config
        .conveyor
        .filter(|_| config.cooperation.mode == CooperationMode::Governor)?;
    Some(PanGeometry {
        pan_length_m: chain.pan_length_m,
        free_angle_rad: chain.joint_limit_rad(),
        stop_stiffness_n_m_per_rad: chain.stop_stiffness_n_m_per_rad,
        drag_limit_n: chain
            .rated_connector_load_n
            .zip(chain.drag_share_of_rating)
            .map(|(rated, share)| rated * share),
    })
}

/// What a tick's step says besides the output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// The previous neighbour's estimate of tick k−1 was not there (missing, lost, or none
    /// sent).
    pub neighbour_stale: bool,
    /// Set on the tick the sensor watch declared the sensor failed.
    pub newly_degraded: Option<Degradation>,
    /// Set on the tick a lost sensor's readings came back and the support took over again.
    pub recovered: bool,
    /// What the governor tells the neighbours.
    pub governor: GovernorReport,
    /// Set on the tick the support declared its ram stalled, or a stalled ram moved again.
    pub stall: Option<StallEvent>,
    /// Set on the tick a stalled support was left behind (not freed in time).
    pub left_behind: bool,
}

/// A support taking over a running face (a restart): what it learns from the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joining {
    pub tick: u64,
    pub t_s: f64,
    pub measured_position_m: f64,
    /// The last valid command the plant applied for this support, V.
    pub last_command_v: f64,
    /// Ticks the plant went without a command from this support (its ram held meanwhile).
    pub missed_ticks: u32,
}

/// How long a ram may have gone without commands before a support taking over treats it as
/// held (at rest) rather than still moving as planned, ticks.
const MOVING_GAP_TICKS: u32 = 5;

#[derive(Debug, Clone)]
pub struct SupportLogic {
    support: usize,
    controller: AnyController,
    watch: SensorWatch,
    governor: Governor,
    /// Which neighbours there are (previous, next).
    neighbours_exist: [bool; 2],
    link_loss: f64,
    link_rng: Rng,
    resume_blend_ticks: u32,
    stall: StallWatch,
    last_output: ControlOutput,
    /// When it may sleep between pushes (None: it never does).
    sleep: Option<SleepRule>,
    asleep: Option<Asleep>,
    /// The bend its governor estimated last, rad: what it publishes while asleep.
    last_bend: Option<f64>,
}

/// Support j's sleep between pushes, where the economy holds rams at rest: a metering controller
/// (today's practice keeps its own state machine awake) on a link without injected losses.
fn sleep_rule(config: &ValidConfig, support: usize) -> Option<SleepRule> {
    config.economy.rest_params()?;
    let metering = matches!(
        config.controller.kind,
        ControllerKind::Nnoc | ControllerKind::Pi
    );
    (metering && config.link_loss(support) == 0.0).then(|| SleepRule {
        band_m: WAKE_BAND_M,
        dt_s: config.timing.dt_control_s,
        bend_limit_rad: config.conveyor.map(|c| 0.5 * c.joint_limit_rad()),
    })
}

impl SupportLogic {
    pub fn new(config: &ValidConfig, support: usize, controller: AnyController) -> Self {
        let plan = config.trajectory(support);
        let n = config.face.supports;
        Self {
            support,
            controller,
            watch: SensorWatch::new(
                config.controller.sensor_watch,
                plan,
                config.sensor.resolution_m(),
                config.timing.dt_control_s,
            ),
            governor: Governor::new(
                config
                    .cooperation
                    .governor
                    .for_sensor(config.sensor.resolution_m()),
                pan_geometry(config),
                plan,
                config.timing.dt_control_s,
            ),
            neighbours_exist: [support > 0, support + 1 < n],
            link_loss: config.link_loss(support),
            link_rng: config.link_rng(support),
            resume_blend_ticks: config.runtime.resume_blend_ticks,
            stall: StallWatch::new(config.controller.stall_params(), config.timing.dt_control_s),
            last_output: ControlOutput::default(),
            sleep: sleep_rule(config, support),
            asleep: None,
            last_bend: None,
        }
    }

    /// Asleep between pushes (economy `rest = "hold"`).
    pub fn is_asleep(&self) -> bool {
        self.asleep.is_some()
    }

    pub fn controller(&self) -> &AnyController {
        &self.controller
    }

    pub fn degraded(&self) -> Option<Degradation> {
        self.watch.degraded()
    }

    /// The plan's position at `t_s` (what the support was asked to be at), m.
    pub fn planned_m(&self, t_s: f64) -> f64 {
        self.governor.plan().sample(t_s).position_m
    }

    /// Take over a running face after a restart. A ram that went without commands for more
    /// than a few ticks was held where it is: the governor starts the reference on it, at
    /// rest, and catches up with the plan; otherwise it is still moving as planned and the
    /// plan goes on. Either way the command blends from the plant's last valid one.
    pub fn take_over(&mut self, joining: &Joining) {
        if joining.missed_ticks > MOVING_GAP_TICKS {
            self.governor
                .reanchor(joining.t_s, joining.measured_position_m);
        }
        let reference = self.governor.peek(joining.t_s);
        self.controller.resume(&Takeover {
            reference,
            measured_position_m: joining.measured_position_m,
            last_command_v: joining.last_command_v,
            blend_ticks: self.resume_blend_ticks,
        });
    }

    /// Tick k at t_k with this tick's reading and the neighbours' (previous, next) estimates
    /// of tick k−1.
    pub fn step(
        &mut self,
        tick: u64,
        t_s: f64,
        measured_position_m: f64,
        mut neighbours: [Option<NeighbourEstimate>; 2],
    ) -> (ControlOutput, StepReport) {
        if let Some(rule) = self.sleep
            && let Some(asleep) = self.sleep_or_wake(rule, t_s, measured_position_m, &neighbours)
        {
            return asleep;
        }
        // One draw per tick whatever arrives, so the link's losses depend on the tick alone.
        if self.link_loss > 0.0 && self.link_rng.uniform_open() < self.link_loss {
            neighbours[0] = None;
        }
        let neighbour_stale = self.support > 0 && tick > 0 && neighbours[0].is_none();
        let before = self.watch.degraded();
        // The reference the support tracked last tick: where the ram should be heading.
        let now = self
            .watch
            .check(t_s, measured_position_m, self.last_output.reference_m);
        let recovered = before.is_some() && now.is_none();
        if before.is_none() && now.is_some() {
            // It lost its sensor: its plan waits where the ram was last estimated.
            self.governor.stop(t_s, self.last_output.estimate.z[0]);
        }
        if recovered {
            // The readings are back: take over where the ram was held, at rest, from the
            // centred valve.
            self.governor.reanchor(t_s, measured_position_m);
            let reference = self.governor.peek(t_s);
            self.controller.resume(&Takeover {
                reference,
                measured_position_m,
                last_command_v: 0.0,
                blend_ticks: self.resume_blend_ticks,
            });
        }
        let own = if now.is_some() {
            self.last_output.estimate.z[0]
        } else {
            measured_position_m
        };
        let views = neighbours.map(|n| {
            n.map(|n| NeighbourView {
                position_m: n.estimate.z[0],
                bend_rad: n.bend_rad,
                plan_time_s: n.plan_time_s,
                failed: n.degraded,
                stalled: n.stalled,
                load: n.load,
                dragging: n.dragging,
                around: n.around,
            })
        });
        let shaped = self.governor.step(t_s, own, views, self.neighbours_exist);
        self.last_bend = shaped.bend_rad;
        let mut out = match now {
            Some(_) => ControlOutput::degraded(self.last_output.estimate),
            None => self.controller.step(&ControlInput {
                t_s,
                measured_position_m,
                reference: shaped.reference,
                active: shaped.active,
                neighbour: neighbours[0],
                next: neighbours[1],
            }),
        };
        // A metering controller's stall is watched here; today's practice watches its own.
        self.stall.check(
            now.is_none() && out.active,
            out.saturated,
            measured_position_m,
        );
        out.stalled |= self.stall.is_stalled();
        out.left_behind = self.stall.is_left_behind();
        let stall = StallEvent::between(self.last_output.stalled, out.stalled);
        let left_behind = out.left_behind && !self.last_output.left_behind;
        self.last_output = out;
        let newly_degraded = if before.is_none() { now } else { None };
        (
            out,
            StepReport {
                neighbour_stale,
                newly_degraded,
                recovered,
                governor: GovernorReport {
                    bend_rad: shaped.bend_rad,
                    holding: shaped.holding,
                    plan_time_s: Some(shaped.plan_time_s),
                    load: shaped.load,
                    dragging: shaped.dragging,
                    yielding: shaped.yielding,
                },
                stall,
                left_behind,
            },
        )
    }

    /// Asleep this tick: what it publishes, held. Falls asleep where nothing is left to do at
    /// its plan; wakes (taking over as after a restart, from the centred valve) once something
    /// is, and then steps as usual this very tick.
    fn sleep_or_wake(
        &mut self,
        rule: SleepRule,
        t_s: f64,
        measured_m: f64,
        neighbours: &[Option<NeighbourEstimate>; 2],
    ) -> Option<(ControlOutput, StepReport)> {
        let plan = self.governor.plan();
        let quiet = measured_m.is_finite()
            && SleepRule::idle(&self.last_output)
            && self.watch.degraded().is_none()
            && !self.stall.is_stalled()
            && !plan.is_active(t_s)
            && !plan.is_active(t_s + rule.dt_s)
            && rule.bent_little(self.last_bend)
            && rule.neighbours_quiet(t_s, neighbours, self.neighbours_exist);
        match self.asleep {
            Some(a) if quiet && a.holds(&rule, measured_m) => return Some(self.asleep_step(t_s)),
            Some(_) => {
                self.asleep = None;
                let reference = self.governor.plan().sample(t_s);
                self.controller.resume(&Takeover {
                    reference,
                    measured_position_m: measured_m,
                    last_command_v: 0.0,
                    blend_ticks: 0,
                });
            }
            None if quiet
                && (measured_m - plan.sample(t_s).position_m).abs() < rule.band_m
                && self.governor.settle_for_sleep() =>
            {
                self.asleep = Some(Asleep {
                    anchor_m: measured_m,
                });
                return Some(self.asleep_step(t_s));
            }
            None => {}
        }
        None
    }

    /// A tick asleep: the idle output as it stood, and its governor at full progress on its
    /// own plan's time.
    fn asleep_step(&self, t_s: f64) -> (ControlOutput, StepReport) {
        (
            self.last_output,
            StepReport {
                governor: GovernorReport {
                    bend_rad: self.last_bend,
                    holding: false,
                    plan_time_s: Some(t_s),
                    load: control::governor::PanLoad::Light,
                    dragging: false,
                    yielding: false,
                },
                ..StepReport::default()
            },
        )
    }
}
