//! What one support's step says besides its output, and what a support taking over a running
//! face learns from the plant: the types between `support::SupportLogic` and its callers.

use control::governor::GovernorReport;
use control::{Degradation, StallEvent};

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
