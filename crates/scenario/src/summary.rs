//! `summary.json`: what a run was and what it measured (docs/architecture.md, "The run directory").

use serde::{Deserialize, Serialize};

use crate::metrics::{Estimation, FaceMetrics, Tracking};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub preset: String,
    pub controller: String,
    /// `engine` for `sim`, `lockstep` or `realtime` for `run`.
    pub mode: String,
    /// `cooperation.mode`: none, paper or governor.
    #[serde(default)]
    pub cooperation: String,
    /// The economies on, as `--economy` names them (`hold`, `coarse`, `hold,coarse`: each an
    /// approximation); absent when off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub economy: Option<String>,
    pub seed: u64,
    pub command: String,
    pub version: String,
    /// False when the run was stopped before its last tick.
    pub complete: bool,
    pub supports: usize,
    pub ticks: u64,
    pub dt_control_s: f64,
    pub config_fingerprint: String,
    /// The run id the plant drew (distributed runs; checkpoints carry it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_id: Option<String>,
    pub trace_sha256: String,
    pub tracking: Vec<Tracking>,
    pub estimation: Option<Vec<Estimation>>,
    pub face: FaceMetrics,
    pub faults: Faults,
    pub runtime: Runtime,
    /// Percentage of ticks after t = 1 s with the valve command at its limit, per support.
    pub saturation_pct: Vec<f64>,
    /// A healthy ram's push margins (support 0, without overrides' faults), for a face with a
    /// shearer schedule and push resistance: what it pushes with, what resists, how much of
    /// its valve the plan needs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub push_margins: Option<MarginsSummary>,
    /// A face of many shears: one record per pass, and what they add up to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passes: Option<crate::metrics::passes::PassesSummary>,
}

/// A ram's push margins with their shares, as summary.json gives them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarginsSummary {
    /// A_push·Ps − A_pull·Pr of the ram as mounted, N.
    pub push_force_n: f64,
    /// The sliding resistance at the plan's peak speed, N.
    pub resistance_n: f64,
    pub breakaway_n: f64,
    /// resistance / push force.
    pub resistance_share: f64,
    /// break-away / push force.
    pub breakaway_share: f64,
    pub plan_peak_speed_mps: f64,
    /// Steady speed at full opening against the sliding resistance, m/s.
    pub full_opening_speed_mps: f64,
    /// plan peak / full-opening speed.
    pub flow_share: f64,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Faults {
    pub restarts: u64,
    pub missed_commands: u64,
    pub safe_ticks: u64,
    pub stale_neighbour_ticks: u64,
    pub rejected_commands: u64,
    pub restart_latency_ms: Vec<f64>,
    /// Supports that came back after missing ticks, as the plant saw them.
    #[serde(default)]
    pub resumed: Vec<Resumed>,
    /// Ticks each support ran without its neighbour's estimate of the tick before.
    #[serde(default)]
    pub stale_neighbour_ticks_per_support: Vec<u64>,
    /// Supports that went to the safe state on a sensor fault.
    #[serde(default)]
    pub degraded: Vec<Degraded>,
    /// Supports whose lost sensor came back, and who took over again.
    #[serde(default)]
    pub recovered: Vec<Recovered>,
    /// Supports that stalled: no progress at full opening (`controller.stall_watch`).
    #[serde(default)]
    pub stalled: Vec<Stalled>,
    /// Stalled supports whose ram moved again (dragged free, or its load gone).
    #[serde(default)]
    pub freed: Vec<Recovered>,
    /// Stalled supports not freed within `left_behind_after_s`: the face went around them (or
    /// stopped at the first, with `on_stall = "stop"`). The force is the chain's on it then.
    #[serde(default)]
    pub left_behind: Vec<Stalled>,
    /// The run stopped where a stalled support was left behind
    /// (`controller.stall_watch.on_stall = "stop"`): that event.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_at: Option<Stalled>,
}

/// A support that declared its ram stalled at `tick`, with the force the pan chain put on it
/// then (the tick before's, N; positive pulls it forward).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stalled {
    pub support: usize,
    pub tick: u64,
    pub t_s: f64,
    pub chain_force_n: f64,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Degraded {
    pub support: usize,
    pub tick: u64,
    pub reason: String,
}

/// A support whose lost sensor's readings came back: it took over again at `tick`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Recovered {
    pub support: usize,
    pub tick: u64,
}

/// A support's first valid command after a gap.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Resumed {
    pub support: usize,
    pub tick: u64,
    /// Wall clock (Unix time) when the plant received it, s.
    pub unix_s: f64,
    /// Ticks it was missing.
    pub missed_ticks: u64,
    /// |u| change against its last valid command before the gap, V.
    pub command_jump_v: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Runtime {
    /// Wall time of the tick loop, s.
    pub wall_s: f64,
    pub realtime_factor: f64,
    /// Ticks per second of wall time.
    #[serde(default)]
    pub ticks_per_s: f64,
    /// Wall time per support per tick, µs.
    #[serde(default)]
    pub support_tick_us: f64,
    /// Percentiles of the wall time of one tick, µs (p50, p99, p99.9, max).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tick_us: Option<TickPercentiles>,
    /// Real-time runs only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime: Option<RealtimeStats>,
    /// Distributed runs: where a tick's time went, phase by phase.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<PhaseBreakdown>,
    /// Distributed runs: from the plant's start until every support had joined, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub startup_s: Option<f64>,
    /// Distributed runs: from the last tick until every process had exited, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shutdown_s: Option<f64>,
}

impl Runtime {
    pub fn measured(wall_s: f64, ticks: u64, dt_control_s: f64, supports: usize) -> Self {
        let per = |x: f64| if wall_s > 0.0 { x / wall_s } else { 0.0 };
        Self {
            wall_s,
            realtime_factor: per(ticks as f64 * dt_control_s),
            ticks_per_s: per(ticks as f64),
            support_tick_us: if ticks > 0 {
                wall_s * 1e6 / (ticks as f64 * supports as f64)
            } else {
                0.0
            },
            tick_us: None,
            realtime: None,
            phases: None,
            startup_s: None,
            shutdown_s: None,
        }
    }
}

/// Where a distributed tick's wall time went, from CLOCK_MONOTONIC stamps in the plant and
/// every support. Plant phases are µs per tick, in order: publish the measurements, wake the
/// supports (the broadcast), record the previous tick (trace rows, metrics), wait for the last
/// support, gather and check every command, integrate the face. Support phases are µs per
/// support-tick, means over the supports: woken (from the plant's broadcast to running),
/// receive (measurement, neighbours' estimates), controller, publish (estimate, command), done
/// (bump the count, wake the plant).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PhaseBreakdown {
    pub plant_publish_us: f64,
    pub plant_wake_us: f64,
    pub plant_record_us: f64,
    pub plant_wait_us: f64,
    pub plant_gather_us: f64,
    pub plant_integrate_us: f64,
    pub support_wake_us: f64,
    pub support_receive_us: f64,
    pub support_controller_us: f64,
    pub support_publish_us: f64,
    pub support_done_us: f64,
}

/// What a real-time run (`longwall run --mode realtime`) measured.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RealtimeStats {
    pub rate_hz: f64,
    /// Support-ticks whose command for that tick had not arrived by the next tick.
    pub deadline_misses: u64,
    pub deadline_miss_pct: f64,
    /// Ticks the plant started more than a period late.
    pub plant_overruns: u64,
    pub command_age_ticks_mean: f64,
    pub command_age_ticks_max: f64,
    /// Measurement published → every command received, for the ticks where all came in time.
    pub loop_latency_us: Option<TickPercentiles>,
}

/// Nearest-rank percentiles of a sample, in the sample's own unit (what a caller names).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Percentiles {
    pub samples: u64,
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

impl Percentiles {
    /// The percentiles of `samples` (sorted in place); None for none.
    pub fn of(samples: &mut [f64]) -> Option<Self> {
        if samples.is_empty() {
            return None;
        }
        samples.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            samples[((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1]
        };
        Some(Self {
            samples: samples.len() as u64,
            p50: rank(0.5),
            p99: rank(0.99),
            p999: rank(0.999),
            max: rank(1.0),
        })
    }
}

/// Tick-time percentiles as `summary.json` writes them, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TickPercentiles {
    pub samples: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

impl TickPercentiles {
    /// Nearest-rank percentiles of `samples_us`, µs (sorted in place).
    pub fn of(samples_us: &mut [f64]) -> Option<Self> {
        Percentiles::of(samples_us).map(|p| Self {
            samples: p.samples,
            p50_us: p.p50,
            p99_us: p.p99,
            p999_us: p.p999,
            max_us: p.max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let mut xs: Vec<f64> = (1..=1000).rev().map(f64::from).collect();
        let p = TickPercentiles::of(&mut xs).expect("samples");
        assert_eq!(
            (p.p50_us, p.p99_us, p.p999_us, p.max_us, p.samples),
            (500.0, 990.0, 999.0, 1000.0, 1000)
        );
        assert!(TickPercentiles::of(&mut []).is_none());
    }
}
