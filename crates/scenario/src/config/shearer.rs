//! The shearer's snake (`schedule.kind = "shearer"`): support j pushes its web along the
//! septic smootherstep of `control::Trajectory::Push`, starting when the shearer has passed it
//! and lasting snake length / shearer speed, so that at any instant the pushes form a
//! travelling S-curve of the snake's length behind the shearer.
//!
//! The plan must bend the chain by no more than 70 % of a connector's free angle, so that a
//! support can lag a little without the pans locking. Its own worst bend follows from the
//! travelling profile: the web W spread over a snake of length S bends a joint by about
//! W·L·p''/S² with the septic's peak second derivative p'' ≈ 7.5, so a 0.8 m web with 1.75 m
//! pans at 1° needs S ≳ 29 m (17 pans). The exact figure is computed from the discrete plan.

use control::Trajectory;

use super::checks::{finite, non_negative, positive};
use super::error::{ConfigError, invalid};
use super::schema::Config;
use super::sections::Schedule;

/// The share of a connector's free angle the plan may use.
pub const PLAN_BEND_SHARE: f64 = 0.7;

/// The pass that time t belongs to, ⌊t/T⌋ within [0, passes − 1]: the one rule by which the
/// face computer, the supports, the recorder and the trace split a run into passes.
pub fn pass_of(t_s: f64, period_s: f64, passes: u32) -> u32 {
    ((t_s / period_s).floor().max(0.0) as u32).min(passes.saturating_sub(1))
}

/// The shearer schedule in physical terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShearerPlan {
    pub web_m: f64,
    pub speed_mps: f64,
    pub snake_length_m: f64,
    pub pitch_m: f64,
    pub first_start_s: f64,
    pub settle_s: f64,
    /// Passes of the shearer, cut in both directions (pass p from support 0 when p is even).
    pub passes: u32,
}

impl ShearerPlan {
    /// The plan of a `shearer` schedule (None for the other kinds).
    pub fn from_schedule(schedule: &Schedule) -> Option<Self> {
        match *schedule {
            Schedule::Shearer {
                web_m,
                shearer_speed_m_per_min,
                snake_length_m,
                support_pitch_m,
                first_start_s,
                settle_s,
                passes,
            } => Some(Self {
                web_m,
                speed_mps: shearer_speed_m_per_min / 60.0,
                snake_length_m,
                pitch_m: support_pitch_m,
                first_start_s,
                settle_s,
                passes,
            }),
            Schedule::Sine { .. } | Schedule::Push { .. } => None,
        }
    }

    /// How long one support's push lasts: the snake's length at the shearer's speed, s.
    pub fn push_duration_s(&self) -> f64 {
        self.snake_length_m / self.speed_mps
    }

    /// The shearer's time from one support to the next, s.
    pub fn interval_s(&self) -> f64 {
        self.pitch_m / self.speed_mps
    }

    /// Support j's push, from `origin_m`.
    pub fn trajectory(&self, origin_m: f64, support: usize) -> Trajectory {
        Trajectory::Push {
            origin_m,
            stroke_m: self.web_m,
            start_s: self.first_start_s + support as f64 * self.interval_s(),
            duration_s: self.push_duration_s(),
        }
    }

    /// One pass of N supports with `advance_s` kept for the shields' advances (0 without
    /// `[advance]`), s: pass p runs over [p·T, (p+1)·T).
    pub fn pass_period_s(&self, supports: usize, advance_s: f64) -> f64 {
        self.natural_duration_s(supports) + advance_s
    }

    /// Where support j is in pass p's order: the shearer cuts from support 0 on even passes
    /// and from support N−1 on odd ones (it cuts in both directions: no clean-up run).
    pub fn order_in_pass(pass: u32, support: usize, supports: usize) -> usize {
        if pass.is_multiple_of(2) {
            support
        } else {
            supports - 1 - support
        }
    }

    /// Support j's push in pass p from `origin_m` by `stroke_m`, in a pass of `period_s`.
    pub fn pass_push(
        &self,
        pass: u32,
        support: usize,
        supports: usize,
        period_s: f64,
        origin_m: f64,
        stroke_m: f64,
    ) -> Trajectory {
        let order = Self::order_in_pass(pass, support, supports);
        Trajectory::Push {
            origin_m,
            stroke_m,
            start_s: f64::from(pass) * period_s
                + self.first_start_s
                + order as f64 * self.interval_s(),
            duration_s: self.push_duration_s(),
        }
    }

    /// Until the last of N supports has pushed, plus the settle time, s.
    pub fn natural_duration_s(&self, supports: usize) -> f64 {
        self.first_start_s
            + supports.saturating_sub(1) as f64 * self.interval_s()
            + self.push_duration_s()
            + self.settle_s
    }

    /// The largest |θ| the plan itself puts on an inner connector, rad. The plan travels, so
    /// every inner joint sees the same history shifted in time: one joint, sampled finely over
    /// its neighbours' pushes, gives the whole face's worst bend.
    pub fn worst_bend_rad(&self) -> f64 {
        let push = self.trajectory(0.0, 0);
        let (dt, duration) = (self.interval_s(), self.push_duration_s());
        let y = |t: f64| push.sample(t).position_m;
        let inv_l = 1.0 / self.pitch_m;
        let samples = 20_000;
        let span = duration + 2.0 * dt;
        (0..=samples)
            .map(|k| {
                // The joint's own support at time t; its predecessor started dt earlier.
                let t = self.first_start_s - dt + span * f64::from(k) / f64::from(samples);
                let (before, at, after) = (y(t + dt), y(t), y(t - dt));
                (((after - at) * inv_l).atan() - ((at - before) * inv_l).atan()).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// The shearer schedule's ranges, and its plan's bend against the conveyor's free angle.
pub(super) fn check(c: &Config) -> Result<(), ConfigError> {
    let Some(plan) = ShearerPlan::from_schedule(&c.schedule) else {
        return Ok(());
    };
    if !(plan.speed_mps.is_finite() && plan.speed_mps > 0.0) {
        return Err(invalid(
            "schedule.shearer_speed_m_per_min",
            format!(
                "the shearer must move along the face: a speed > 0 m/min, got {}",
                plan.speed_mps * 60.0
            ),
        ));
    }
    finite("schedule.web_m", plan.web_m)?;
    let end = c.start.position_m + plan.web_m;
    if end.abs() > c.cylinder.half_stroke_m {
        return Err(invalid(
            "schedule.web_m",
            format!(
                "a web of {} m from {} m ends at {end} m, beyond the ram's travel (±{} m)",
                plan.web_m, c.start.position_m, c.cylinder.half_stroke_m
            ),
        ));
    }
    positive("schedule.snake_length_m", plan.snake_length_m)?;
    positive("schedule.support_pitch_m", plan.pitch_m)?;
    non_negative("schedule.first_start_s", plan.first_start_s)?;
    non_negative("schedule.settle_s", plan.settle_s)?;
    let Some(conveyor) = &c.conveyor else {
        return Err(invalid(
            "schedule.kind",
            "the shearer's snake is planned against the pan chain: add a [conveyor] section",
        ));
    };
    if (plan.pitch_m - conveyor.pan_length_m).abs() > 1e-9 * conveyor.pan_length_m {
        return Err(invalid(
            "schedule.support_pitch_m",
            format!(
                "{} m differs from conveyor.pan_length_m = {} m: each support pushes one pan",
                plan.pitch_m, conveyor.pan_length_m
            ),
        ));
    }
    let worst = plan.worst_bend_rad();
    let allowed = PLAN_BEND_SHARE * conveyor.joint_limit_rad();
    if worst > allowed {
        // θ ∝ 1/S²: the snake that would bring the plan down to its share.
        let needed = plan.snake_length_m * (worst / allowed).sqrt();
        return Err(invalid(
            "schedule.snake_length_m",
            format!(
                "the plan itself bends a connector by {:.3}°, more than {:.0} % of conveyor.joint_limit_deg = {}°; a snake of at least {:.1} m ({:.0} pans) keeps it inside",
                worst.to_degrees(),
                PLAN_BEND_SHARE * 100.0,
                conveyor.joint_limit_deg,
                needed,
                (needed / conveyor.pan_length_m).ceil()
            ),
        ));
    }
    Ok(())
}
