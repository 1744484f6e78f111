//! One support's per-tick logic, shared by the in-process engine and the support process so
//! that both do exactly the same: the lossy-link fault on the neighbour's estimate, the sensor
//! watch (safe state on a stuck or missing sensor, and back when a lost one returns), the
//! reference governor (the plan, shaped), and the controller step; on a face of many shears
//! also the shield's advance after each push (`shield`) and each pass's new plan.

use control::governor::GovernorReport;
use control::{
    AnyController, ControlInput, ControlOutput, Controller, Degradation, Governor,
    NeighbourEstimate, NeighbourView, SensorWatch, StallEvent, StallWatch, Takeover, Trajectory,
};
use hydraulics::Rng;
use scenario::ValidConfig;

pub use crate::support_io::{Joining, StepReport};

use crate::build::{Renew, pan_geometry, sleep_rule};
use crate::shield::{CycleStep, ShieldCycle, ShieldRule};
use crate::sleep::{Asleep, SleepRule};

/// How long a ram may have gone without commands before a support taking over treats it as
/// held (at rest) rather than still moving as planned, ticks.
const MOVING_GAP_TICKS: u32 = 5;

#[derive(Debug, Clone)]
pub struct SupportLogic {
    support: usize,
    /// Boxed, as `renew` is: an asleep support reads neither, the rest stays close together.
    controller: Box<AnyController>,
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
    /// On a face of many shears: the rule and the support's place in it.
    shields: Option<(ShieldRule, ShieldCycle)>,
    /// The face computer's correction of the next push, m (`alignment.mode = "offsets"`).
    alignment_m: f64,
    /// What a new pass builds its governor, watch and stall watch from.
    renew: Box<Renew>,
}

impl SupportLogic {
    pub fn new(config: &ValidConfig, support: usize, controller: AnyController) -> Self {
        let plan = config.trajectory(support);
        let n = config.face.supports;
        let shields = ShieldRule::of(config, support).map(|r| (r, ShieldCycle::new()));
        let renew = Box::new(Renew::of(config));
        Self {
            shields,
            alignment_m: 0.0,
            renew,
            support,
            controller: Box::new(controller),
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

    /// Which support this is.
    pub fn support(&self) -> usize {
        self.support
    }

    pub fn degraded(&self) -> Option<Degradation> {
        self.watch.degraded().or_else(|| {
            self.controller
                .failure()
                .map(|_| Degradation::ControllerFailed)
        })
    }

    /// The plan's position at `t_s` (what the support was asked to be at), m.
    pub fn planned_m(&self, t_s: f64) -> f64 {
        self.governor.plan().position_m(t_s)
    }

    /// Take over a running face after a restart. A ram that went without commands for more
    /// than a few ticks was held where it is: the governor starts the reference on it, at
    /// rest, and catches up with the plan; otherwise it is still moving as planned and the
    /// plan goes on. Either way the command blends from the plant's last valid one.
    pub fn take_over(&mut self, joining: &Joining) {
        if let Some((_, cycle)) = &mut self.shields {
            cycle.rejoin(joining.t_s);
        }
        let measured_m = self.pan_of(joining.measured_position_m);
        if joining.missed_ticks > MOVING_GAP_TICKS {
            self.governor.reanchor(joining.t_s, measured_m);
        }
        let reference = self.governor.peek(joining.t_s);
        self.controller.resume(&Takeover {
            reference,
            measured_position_m: measured_m,
            last_command_v: joining.last_command_v,
            blend_ticks: self.resume_blend_ticks,
        });
    }

    /// The face computer's correction of the next push, m, as the plant passes it on.
    pub fn set_alignment(&mut self, correction_m: f64) {
        self.alignment_m = correction_m;
    }

    /// Its place in the shears (None on a face of one push), for its checkpoint.
    pub fn cycle(&self) -> Option<ShieldCycle> {
        self.shields.as_ref().map(|(_, c)| *c)
    }

    /// Resume its place in the shears from a checkpoint; its plan is pass `cycle.pass`'s, from
    /// the pan it reckons at the checkpoint to the target it then had.
    pub fn restore_cycle(&mut self, cycle: ShieldCycle, plan: Option<Trajectory>) {
        if let Some((_, c)) = &mut self.shields {
            *c = cycle;
            if let Some(plan) = plan {
                // The restored controller is the one of this pass already.
                self.renew_plan(plan, cycle.pass, false);
            }
        }
    }

    /// Its plan as it stands (what a checkpoint keeps besides the controller).
    pub fn plan(&self) -> Trajectory {
        *self.governor.plan()
    }

    /// A stroke as a pan position: the support's own base plus the stroke (the stroke itself on
    /// a face of one push).
    fn pan_of(&self, stroke_m: f64) -> f64 {
        match &self.shields {
            Some((_, cycle)) => cycle.pan_m(stroke_m),
            None => stroke_m,
        }
    }

    /// Tick k at t_k with this tick's reading and the neighbours' (previous, next) estimates
    /// of tick k−1.
    pub fn step(
        &mut self,
        tick: u64,
        t_s: f64,
        measured_stroke_m: f64,
        mut neighbours: [Option<NeighbourEstimate>; 2],
    ) -> (ControlOutput, StepReport) {
        if let Some(advancing) = self.shear_cycle(t_s, measured_stroke_m, &neighbours) {
            return advancing;
        }
        let measured_position_m = self.pan_of(measured_stroke_m);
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
        let controller_failed = self.controller.failure().is_some();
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
                left_behind: n.left_behind,
                yielding: n.yielding,
                out_of_service: n.out_of_service,
            })
        });
        self.governor.note_own_stall(self.stall.is_stalled());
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
        let out_of_service = self.controller.failure().is_some();
        let controller_fails = !controller_failed && out_of_service;
        if out_of_service && !self.governor.is_stopped() {
            // Out of service for good (also when a restart took over from a checkpoint that
            // holds the failure): its plan waits where its ram stands, its neighbours see it
            // degraded, and they go around it (`NeighbourView::to_go_around`).
            self.governor.stop(t_s, measured_position_m);
        }
        let newly_degraded = if before.is_none() { now } else { None }
            .or_else(|| controller_fails.then_some(Degradation::ControllerFailed));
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
                    out_of_service,
                },
                stall,
                left_behind,
            },
        )
    }

    /// The shears' part of a tick: a new pass's plan when it begins, the advance after the
    /// push. Some(output) while the advance drives the valve; None when the controller steps.
    fn shear_cycle(
        &mut self,
        t_s: f64,
        stroke_m: f64,
        neighbours: &[Option<NeighbourEstimate>; 2],
    ) -> Option<(ControlOutput, StepReport)> {
        let (rule, cycle) = self.shields.as_ref()?;
        if cycle.next_pass_due(rule, t_s) && stroke_m.is_finite() {
            let mut next = *cycle;
            next.begin_pass();
            let pan = next.pan_m(stroke_m);
            let target = rule.target_m(next.base_m, pan, self.alignment_m, neighbours);
            let plan = rule.push(next.pass, pan, target);
            if let Some((_, c)) = &mut self.shields {
                *c = next;
            }
            self.renew_plan(plan, next.pass, true);
            self.resume_on_plan(t_s, pan);
        }
        let push_done = self.push_done();
        let (rule, cycle) = self.shields.as_mut()?;
        cycle.maybe_finish_push(rule, t_s, push_done);
        match cycle.step(rule, t_s, stroke_m) {
            CycleStep::Control => None,
            CycleStep::TakeOver => {
                // Set again: what it publishes until the controller steps says so too.
                self.last_output.lowered = false;
                let pan = cycle.pan_m(stroke_m);
                self.resume_on_plan(t_s, pan);
                None
            }
            CycleStep::Advance { command_v, lowered } => {
                let out = ControlOutput {
                    command_v,
                    active: false,
                    saturated: false,
                    lowered,
                    reference_m: None,
                    ..self.last_output
                };
                self.last_output = out;
                Some((out, self.asleep_step(t_s).1))
            }
        }
    }

    /// The pass's push is over: today's practice has ended it, or the reference has reached
    /// the plan's end.
    fn push_done(&self) -> bool {
        match &*self.controller {
            AnyController::TargetStroke(ts) => !matches!(
                ts.phase(),
                control::PushPhase::Waiting | control::PushPhase::Pushing
            ),
            _ => {
                let (_, end_s) = self.governor.plan().error_window_s(0.0);
                self.governor.plan_time_s() >= end_s && !self.stall.is_stalled()
            }
        }
    }

    /// A new push: the governor, the sensor watch and the stall watch start afresh on it, and
    /// (`new_practice`) today's practice is built on it.
    /// The controller takes over on the plan at `t_s` from a ram at rest behind a centred
    /// valve (a new pass, a shield set again, a wake), with no blend.
    fn resume_on_plan(&mut self, t_s: f64, pan_m: f64) {
        let reference = self.governor.plan().sample(t_s);
        self.controller.resume(&Takeover {
            reference,
            measured_position_m: pan_m,
            last_command_v: 0.0,
            blend_ticks: 0,
        });
    }

    fn renew_plan(&mut self, plan: Trajectory, pass: u32, new_practice: bool) {
        let r = &self.renew;
        self.governor = r.governor(plan);
        self.watch = r.watch(plan);
        self.stall = r.stall();
        if let Some(practice) = r
            .practice(self.support, plan, pass)
            .filter(|_| new_practice)
        {
            *self.controller = AnyController::TargetStroke(practice);
        }
    }

    /// Whether [`Self::step`] would leave it asleep, after a tick it dozed through beside dozing
    /// neighbours: all it reads stands but its plan's clock and its reading (`sim` takes this
    /// shortcut, a support process the full step). Not with shields, whose cycle has a clock.
    pub fn stays_asleep(&self, t_s: f64, stroke_m: f64) -> bool {
        match (self.sleep, self.asleep, &self.shields) {
            (Some(rule), Some(a), None) => a.stays(&rule, self.governor.plan(), t_s, stroke_m),
            _ => false,
        }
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
            && self.degraded().is_none()
            && !self.stall.is_stalled()
            && !plan.is_active(t_s)
            && !plan.is_active(t_s + rule.dt_s)
            && rule.bent_little(self.last_bend)
            && rule.neighbours_quiet(t_s, neighbours, self.neighbours_exist);
        match self.asleep {
            Some(a) if quiet && a.holds(&rule, measured_m) => return Some(self.asleep_step(t_s)),
            Some(_) => {
                self.asleep = None;
                self.resume_on_plan(t_s, measured_m);
            }
            None if quiet
                && (measured_m - plan.position_m(t_s)).abs() < rule.band_m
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

    /// A tick asleep: the idle output as it stood, its report held ([`crate::sleep::report`]).
    fn asleep_step(&self, t_s: f64) -> (ControlOutput, StepReport) {
        // A failed controller stays out of service through a shield's advance.
        let out_of_service = self.controller.failure().is_some();
        let report = crate::sleep::report(t_s, self.last_bend, out_of_service);
        (self.last_output, report)
    }
}
