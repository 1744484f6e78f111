//! `summary.json`: what a run was and what it measured (DESIGN.md, "Run directory").

use serde::{Deserialize, Serialize};

use crate::metrics::{Estimation, FaceMetrics, Tracking};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub preset: String,
    pub controller: String,
    /// `engine` for `sim`, `lockstep` or `realtime` for `run`.
    pub mode: String,
    pub seed: u64,
    pub command: String,
    pub version: String,
    /// False when the run was stopped before its last tick.
    pub complete: bool,
    pub supports: usize,
    pub ticks: u64,
    pub dt_control_s: f64,
    pub config_fingerprint: String,
    pub trace_sha256: String,
    pub tracking: Vec<Tracking>,
    pub estimation: Option<Vec<Estimation>>,
    pub face: FaceMetrics,
    pub faults: Faults,
    pub runtime: Runtime,
    /// Percentage of ticks after t = 1 s with the valve command at its limit, per support.
    pub saturation_pct: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Faults {
    pub restarts: u64,
    pub missed_commands: u64,
    pub safe_ticks: u64,
    pub stale_neighbour_ticks: u64,
    pub rejected_commands: u64,
    pub restart_latency_ms: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Runtime {
    pub wall_s: f64,
    pub realtime_factor: f64,
}
