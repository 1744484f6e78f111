//! A support asleep between pushes (`economy.rest = "hold"`), as a shield controller is: its
//! valve centred, nothing computed, what it publishes held, until its push is due, a neighbour
//! stirs, or its reading leaves the band it fell asleep in; then it takes over as after a
//! restart (engine::support). Shared by `sim` and the support process, so both sleep and wake
//! on the same ticks.
//!
//! It falls asleep only where a step would change nothing its neighbours or its plant act on:
//! idle (outside its push, valve centred, not degraded, not stalled), its governor at the fixed
//! point of full progress, both neighbours heard and idle, none failed, stalled, dragging, to be
//! gone around, loaded, bent past half the free angle, or behind on its plan. What it misses is
//! its observer's view of a ram that holds still; it reanchors on waking.

use control::governor::{GovernorReport, PanLoad};
use control::{ControlOutput, NeighbourEstimate, Trajectory};

use crate::support_io::StepReport;

/// When a support may sleep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SleepRule {
    /// A reading this far from where it fell asleep wakes it (the ram was moved), m.
    pub band_m: f64,
    pub dt_s: f64,
    /// A neighbour bent this far (half the free angle) keeps it awake, rad; none without a
    /// chain.
    pub bend_limit_rad: Option<f64>,
}

/// Half a millimetre: ten times the sensor noise of the full-scale presets, a quarter of the
/// governor's lead band.
pub(crate) const WAKE_BAND_M: f64 = 5e-4;

impl SleepRule {
    /// Both neighbours (`exists` says which there are) heard, idle and quiet, none behind on
    /// its plan at the tick before `t_s`.
    pub(crate) fn neighbours_quiet(
        &self,
        t_s: f64,
        neighbours: &[Option<NeighbourEstimate>; 2],
        exists: [bool; 2],
    ) -> bool {
        (0..2).all(|i| {
            if !exists[i] {
                return true;
            }
            let Some(n) = neighbours[i] else {
                return false;
            };
            !n.active
                && !n.degraded
                && !n.stalled
                && !n.dragging
                && !n.left_behind
                && !n.yielding
                && !n.out_of_service
                && n.load == PanLoad::Light
                && self.bent_little(n.bend_rad)
                && n.plan_time_s
                    .is_none_or(|tau| tau >= t_s - self.dt_s - 1e-9)
        })
    }

    pub(crate) fn bent_little(&self, bend_rad: Option<f64>) -> bool {
        match (self.bend_limit_rad, bend_rad) {
            (Some(limit), Some(b)) => b.abs() < limit,
            _ => true,
        }
    }

    /// Its own last output leaves nothing to do: idle, valve centred, in control.
    pub(crate) fn idle(out: &ControlOutput) -> bool {
        !out.active && !out.degraded && !out.stalled && !out.left_behind && out.command_v == 0.0
    }
}

/// A support asleep: where its reading stood when it fell asleep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Asleep {
    pub anchor_m: f64,
}

impl Asleep {
    /// The reading still says the ram holds where it fell asleep.
    pub(crate) fn holds(&self, rule: &SleepRule, measured_m: f64) -> bool {
        (measured_m - self.anchor_m).abs() < rule.band_m
    }

    /// What is left to check of a support that dozed last tick beside dozing neighbours
    /// (`SupportLogic::stays_asleep`): its plan still idle over this tick, its reading held.
    pub(crate) fn stays(
        &self,
        rule: &SleepRule,
        plan: &Trajectory,
        t_s: f64,
        measured_m: f64,
    ) -> bool {
        !plan.is_active(t_s) && !plan.is_active(t_s + rule.dt_s) && self.holds(rule, measured_m)
    }
}

/// What a support reports on a tick asleep (or while its shield advances): its governor at
/// full progress on its own plan's time, its bend as it last estimated it.
pub(crate) fn report(t_s: f64, bend_rad: Option<f64>, out_of_service: bool) -> StepReport {
    StepReport {
        governor: GovernorReport {
            bend_rad,
            holding: false,
            plan_time_s: Some(t_s),
            load: PanLoad::Light,
            dragging: false,
            yielding: false,
            out_of_service,
        },
        ..StepReport::default()
    }
}
