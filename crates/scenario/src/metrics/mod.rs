//! Run metrics: the tracking indexes of Eqs. (29)–(31) over each support's window, the
//! observers' estimation errors, and the face metrics of docs/usage.md, accumulated tick by tick.

mod connector;
pub mod passes;

use control::Trajectory;
use serde::{Deserialize, Serialize};

use crate::trace::TraceRow;
use connector::ConnectorLoad;
pub use connector::PeakHistogram;

/// Running mean, spread and maximum of a non-negative quantity (Welford).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    count: u64,
    mean: f64,
    m2: f64,
    max: f64,
}

impl Stats {
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let d = x - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (x - self.mean);
        self.max = self.max.max(x);
    }
    pub fn count(&self) -> u64 {
        self.count
    }
    pub fn mean(&self) -> f64 {
        self.mean
    }
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Population standard deviation.
    pub fn std(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.m2 / self.count as f64).sqrt()
        }
    }
}

/// Ae, Me, Se of one support, mm (Eqs. 29–31 on e = y − y_d).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    pub support: usize,
    pub ae_mm: f64,
    pub me_mm: f64,
    pub se_mm: f64,
    /// Final error |y − y_d| at the end of the window, mm.
    pub final_mm: f64,
}

/// Observer errors of one support (NNOC only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimation {
    pub support: usize,
    pub velocity_mae_mm_s: f64,
    pub accel_mae_m_s2: f64,
    pub phi_mae: f64,
    pub phi_max: f64,
    pub phi_rel_pct: f64,
}

/// The face metrics of `summary.json` (all over every tick of the run, mm and N).
///
/// f_c is the force the coupling puts on support j's node (the trace's `fc_n`): the pan
/// chain's on a face with a `[conveyor]`, the paper's spring otherwise. It is the net lateral
/// force of the connectors on either side of the node, not a connector's own tension; the
/// force metrics read it as the connector's load, which is what the model has.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FaceMetrics {
    /// Largest spread max_j − min_j of (y_j − y_dj) over the run.
    pub straightness_max_mm: f64,
    /// max_j − min_j of (y_j − y_dj) at the end of the run (with a complete pass every plan
    /// ends at the same place, so this is the spread of the final positions).
    pub straightness_final_mm: f64,
    /// Largest |(y_j − y_j−1) − (y_dj − y_dj−1)|: a neighbour gap off its plan.
    pub max_neighbour_gap_mm: f64,
    /// The same, only over ticks where both neighbours push (where the cooperative terms act).
    pub max_neighbour_gap_moving_mm: f64,
    /// Largest |f_c| on any support. Equal to `max_connector_force_n`; kept under its old
    /// name for the readers of older summaries (scripts/face-tables.sh and others).
    pub max_coupling_force_n: f64,
    /// RMS over supports of (y_j − y_dj) about its mean, at the end.
    #[serde(default)]
    pub straightness_final_rms_mm: f64,
    /// Largest |θ_j| of the pan chain, degrees (0 without a chain).
    #[serde(default)]
    pub max_joint_angle_deg: f64,
    /// Simulated time during which at least one connector was at or beyond its free angle, s.
    #[serde(default)]
    pub joint_stop_s: f64,
    /// From the first push's start until every support is (and stays) within 1 mm of its
    /// final planned position, s; null if that never happens within the run.
    #[serde(default)]
    pub pass_time_s: Option<f64>,
    /// Largest |f_c| over supports and ticks, N (the same number as `max_coupling_force_n`).
    #[serde(default)]
    pub max_connector_force_n: f64,
    /// The 99th percentile over ticks of each tick's largest |f_c| along the face, N: nearest
    /// rank (the ⌈0.99·ticks⌉-th smallest), from a fixed histogram ([`PeakHistogram`]) whose
    /// report is never below the exact value and less than 2^−10 (0.098 %) above it.
    #[serde(default)]
    pub connector_force_p99_n: f64,
    /// Ticks on which some |f_c| was above `conveyor.rated_connector_load_n` (strictly), times
    /// the control period, s; null without a rating (or without a chain).
    #[serde(default)]
    pub time_above_rated_s: Option<f64>,
    /// Ticks on which some |f_c| was above `conveyor.drag_share_of_rating` of the rating
    /// (strictly), times the control period, s; absent without a share.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_above_drag_share_s: Option<f64>,
    /// The supports that never reached their target: |y_j − (its plan's end)| beyond
    /// [`PASS_TOLERANCE_M`] at the end of the run, in support order (a plan without an end, the
    /// sine, has no target). A run stopped before a support's push was due lists it too.
    /// (Not the stall watch's stalls: those are `faults.stalled`.)
    #[serde(default, alias = "stalls")]
    pub short_of_target: Vec<usize>,
    /// `short_of_target.len()`.
    #[serde(default, alias = "stall_count")]
    pub short_of_target_count: usize,
    /// Per support j, y_j − (its plan's end) at the end of the run, mm: positive beyond the
    /// target, negative short of it; null for a plan without an end (the sine).
    #[serde(default)]
    pub final_error_mm: Vec<Option<f64>>,
}

/// What the face metrics need to know about the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePlan {
    /// A support is where its plan ends once it is this close ([`PASS_TOLERANCE_M`] unless
    /// the config or its sensor says otherwise: `ValidConfig::pass_tolerance_m`), m.
    pub pass_tolerance_m: f64,
    /// Support j's trajectory.
    pub trajectories: Vec<Trajectory>,
    pub dt_s: f64,
    /// The chain's free angle, degrees, when the face has a chain.
    pub joint_limit_deg: Option<f64>,
    /// The connectors' rated load, N, when the face has a chain with a rating.
    pub rated_connector_load_n: Option<f64>,
    /// The share of it a cooperating face may use (`conveyor.drag_share_of_rating`), as a
    /// load, N.
    pub drag_share_load_n: Option<f64>,
}

/// A support is where its plan ends once it is this close, unless the config says otherwise, m.
pub const PASS_TOLERANCE_M: f64 = 1e-3;

#[derive(Debug, Clone, Copy, Default)]
struct SupportAccumulator {
    error: Stats,
    last_error_mm: f64,
    velocity: Stats,
    accel: Stats,
    phi_error: Stats,
    phi_magnitude: Stats,
    saturated_ticks: u64,
    ticks_after_first_second: u64,
}

/// Accumulates metrics over a run.
#[derive(Debug, Clone)]
pub struct Metrics {
    windows: Vec<(f64, f64)>,
    with_estimation: bool,
    supports: Vec<SupportAccumulator>,
    face: FaceMetrics,
    plan: Option<FacePlan>,
    connectors: ConnectorLoad,
    stop_ticks: u64,
    last_t_s: Option<f64>,
    /// The last tick at which some support was not yet within tolerance of its plan's end.
    last_outside_s: Option<f64>,
}

impl Metrics {
    /// `windows[j]` is support j's scoring window (t0, t1), inclusive; `with_estimation` for
    /// controllers with an observer.
    pub fn new(windows: Vec<(f64, f64)>, with_estimation: bool) -> Self {
        let n = windows.len();
        Self {
            windows,
            with_estimation,
            supports: vec![SupportAccumulator::default(); n],
            face: FaceMetrics::default(),
            plan: None,
            connectors: ConnectorLoad::default(),
            stop_ticks: 0,
            last_t_s: None,
            last_outside_s: None,
        }
    }

    /// Also score the pass: final straightness against the plan, the time spent on a
    /// connector's stop, and the pass time.
    pub fn with_plan(mut self, plan: FacePlan) -> Self {
        self.plan = Some(plan);
        self
    }

    /// One tick: `rows[j]` for support j, `saturated[j]` whether its command was limited.
    pub fn record(&mut self, rows: &[TraceRow], saturated: &[bool]) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut peak_n: f64 = 0.0;
        // The plan's part (the largest bend, anyone not yet at the plan's end) is taken in
        // the same pass over the rows: a long face's rows are read once per tick.
        let (mut bend, mut outside): (f64, bool) = (0.0, false);
        for (j, r) in rows.iter().enumerate() {
            if let Some(plan) = &self.plan
                && let Some(traj) = plan.trajectories.get(j)
            {
                bend = bend.max(r.theta_deg.abs());
                outside |= traj
                    .final_position_m()
                    .is_none_or(|end| (r.y_m - end).abs() > plan.pass_tolerance_m);
            }
            let acc = &mut self.supports[j];
            let (t0, t1) = self.windows[j];
            if r.t_s >= t0 && r.t_s <= t1 {
                let e_mm = (r.y_m - r.yd_m).abs() * 1e3;
                acc.error.push(e_mm);
                acc.last_error_mm = e_mm;
                if self.with_estimation {
                    acc.velocity.push((r.z[1] - r.v_mps).abs() * 1e3);
                    acc.accel.push((r.z[2] - r.a_mps2).abs());
                    acc.phi_error.push((r.phi - r.phi_hat).abs());
                    acc.phi_magnitude.push(r.phi.abs());
                }
            }
            if r.t_s >= 1.0 {
                acc.ticks_after_first_second += 1;
                acc.saturated_ticks += u64::from(saturated.get(j).copied().unwrap_or(false));
            }
            let deviation = r.y_m - r.yd_m;
            lo = lo.min(deviation);
            hi = hi.max(deviation);
            peak_n = peak_n.max(r.fc_n.abs());
            if j > 0 {
                let prev = &rows[j - 1];
                let gap = ((r.y_m - prev.y_m) - (r.yd_m - prev.yd_m)).abs() * 1e3;
                self.face.max_neighbour_gap_mm = self.face.max_neighbour_gap_mm.max(gap);
                if r.active && prev.active {
                    self.face.max_neighbour_gap_moving_mm =
                        self.face.max_neighbour_gap_moving_mm.max(gap);
                }
            }
        }
        self.face.max_coupling_force_n = self.face.max_coupling_force_n.max(peak_n);
        let rated_n = self.plan.as_ref().and_then(|p| p.rated_connector_load_n);
        let share_n = self.plan.as_ref().and_then(|p| p.drag_share_load_n);
        self.connectors.record(peak_n, rated_n, share_n);
        if rows.len() > 1 {
            self.face.straightness_max_mm = self.face.straightness_max_mm.max((hi - lo) * 1e3);
        }
        if let Some(plan) = &self.plan {
            self.face.max_joint_angle_deg = self.face.max_joint_angle_deg.max(bend);
            if plan.joint_limit_deg.is_some_and(|limit| bend >= limit) {
                self.stop_ticks += 1;
            }
            if let Some(r) = rows.first() {
                self.last_t_s = Some(r.t_s);
                if outside {
                    self.last_outside_s = Some(r.t_s);
                }
            }
        }
    }

    pub fn tracking(&self) -> Vec<Tracking> {
        self.supports
            .iter()
            .enumerate()
            .map(|(support, a)| Tracking {
                support,
                ae_mm: a.error.mean(),
                me_mm: a.error.max(),
                se_mm: a.error.std(),
                final_mm: a.last_error_mm,
            })
            .collect()
    }

    pub fn estimation(&self) -> Option<Vec<Estimation>> {
        self.with_estimation.then(|| {
            self.supports
                .iter()
                .enumerate()
                .map(|(support, a)| Estimation {
                    support,
                    velocity_mae_mm_s: a.velocity.mean(),
                    accel_mae_m_s2: a.accel.mean(),
                    phi_mae: a.phi_error.mean(),
                    phi_max: a.phi_error.max(),
                    phi_rel_pct: if a.phi_magnitude.mean() > 0.0 {
                        100.0 * a.phi_error.mean() / a.phi_magnitude.mean()
                    } else {
                        0.0
                    },
                })
                .collect()
        })
    }

    /// Percentage of ticks after t = 1 s with the command at its limit, per support.
    pub fn saturation_pct(&self) -> Vec<f64> {
        self.supports
            .iter()
            .map(|a| {
                if a.ticks_after_first_second == 0 {
                    0.0
                } else {
                    100.0 * a.saturated_ticks as f64 / a.ticks_after_first_second as f64
                }
            })
            .collect()
    }

    /// Face metrics, with the final straightness from the final positions (the state after
    /// the last tick).
    pub fn face(&self, final_positions_m: &[f64]) -> FaceMetrics {
        let mut face = self.face.clone();
        face.max_connector_force_n = face.max_coupling_force_n;
        face.connector_force_p99_n = self.connectors.p99_n();
        let Some(plan) = &self.plan else {
            face.straightness_final_mm = spread_mm(final_positions_m.iter().copied());
            return face;
        };
        let t_end = self.last_t_s.map_or(0.0, |t| t + plan.dt_s);
        let planned: Vec<f64> = plan
            .trajectories
            .iter()
            .map(|t| t.sample(t_end).position_m)
            .collect();
        let deviations: Vec<f64> = final_positions_m
            .iter()
            .zip(&planned)
            .map(|(y, yd)| y - yd)
            .collect();
        // With one planned end for all (a complete pass) the spread of the positions is the
        // spread of the deviations; taking it from the positions keeps its last bit as it was.
        let common_end = planned.windows(2).all(|w| w[0].to_bits() == w[1].to_bits());
        face.straightness_final_mm = if common_end {
            spread_mm(final_positions_m.iter().copied())
        } else {
            spread_mm(deviations.iter().copied())
        };
        if !deviations.is_empty() {
            let n = deviations.len() as f64;
            let mean = deviations.iter().sum::<f64>() / n;
            let var = deviations
                .iter()
                .map(|d| (d - mean) * (d - mean))
                .sum::<f64>()
                / n;
            face.straightness_final_rms_mm = var.sqrt() * 1e3;
        }
        face.joint_stop_s = self.stop_ticks as f64 * plan.dt_s;
        face.time_above_rated_s = plan
            .rated_connector_load_n
            .map(|_| self.connectors.ticks_above_rated as f64 * plan.dt_s);
        face.time_above_drag_share_s = plan
            .drag_share_load_n
            .map(|_| self.connectors.ticks_above_share as f64 * plan.dt_s);
        face.final_error_mm = final_errors_mm(plan, final_positions_m);
        face.short_of_target = short_of_target(plan, final_positions_m);
        face.short_of_target_count = face.short_of_target.len();
        face.pass_time_s = pass_time_s(plan, final_positions_m, self.last_outside_s);
        face
    }
}

/// y_j − (support j's plan end), mm, per support (None for a plan without an end).
fn final_errors_mm(plan: &FacePlan, final_positions_m: &[f64]) -> Vec<Option<f64>> {
    plan.trajectories
        .iter()
        .zip(final_positions_m)
        .map(|(traj, y)| traj.final_position_m().map(|end| (y - end) * 1e3))
        .collect()
}

/// The supports whose final position is beyond the pass tolerance of their plan's end, in
/// order (the test `pass_time_s` makes, in metres, so the two agree at the edge).
fn short_of_target(plan: &FacePlan, final_positions_m: &[f64]) -> Vec<usize> {
    plan.trajectories
        .iter()
        .zip(final_positions_m)
        .enumerate()
        .filter(|(_, (traj, y))| {
            traj.final_position_m()
                .is_some_and(|end| (*y - end).abs() > plan.pass_tolerance_m)
        })
        .map(|(j, _)| j)
        .collect()
}

/// max − min, mm (0 for none).
fn spread_mm(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() { (hi - lo) * 1e3 } else { 0.0 }
}

/// The pass time: from the earliest push start until the face is within tolerance of its
/// plan's end for good (None if it is not at the end, or the plan never ends).
fn pass_time_s(
    plan: &FacePlan,
    final_positions_m: &[f64],
    last_outside_s: Option<f64>,
) -> Option<f64> {
    let mut first_start = f64::INFINITY;
    for (traj, y) in plan.trajectories.iter().zip(final_positions_m) {
        let end = traj.final_position_m()?;
        if (y - end).abs() > plan.pass_tolerance_m {
            return None;
        }
        let (start, _) = traj.error_window_s(0.0);
        first_start = first_start.min(start);
    }
    if !first_start.is_finite() {
        return None;
    }
    let settled = last_outside_s.map_or(first_start, |t| t + plan.dt_s);
    Some((settled - first_start).max(0.0))
}

#[cfg(test)]
mod tests;
