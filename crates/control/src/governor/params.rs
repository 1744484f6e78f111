//! What the governor is told and tells: its thresholds, the conveyor as it sees it, what a
//! neighbour published, and what it publishes in turn; what shaping gives a tick, and how.

use serde::{Deserialize, Serialize};

use crate::trajectory::Reference;

/// When the governor slows and holds a support's plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GovernorParams {
    /// Slowing starts when the worst bend an advance of this support would deepen reaches
    /// this share of the connectors' free angle (the plan's own bends stay below it).
    pub slow_at: f64,
    /// The plan is held (no progress) from this share of the free angle on.
    pub hold_at: f64,
    /// Slowing starts when the reference leads the support's own estimated position by this
    /// much (its ram is not following), m.
    pub lead_slow_m: f64,
    /// ... and it is held from this lead on, m.
    pub lead_hold_m: f64,
    /// A support behind its plan progresses at up to this many times the plan's speed.
    pub catch_up: f64,
    /// A delay d (plan time behind the clock) is closed at this rate, k_c·d, up to the
    /// `catch_up` speed; well below the lags' bandwidth, so the catch-up does not ring, 1/s.
    pub catch_up_gain_per_s: f64,
    /// Rate of each of the three lags the progress rate follows its target through, 1/s.
    pub bandwidth_per_s: f64,
    /// A support ahead of a neighbour on the plan by this much plan time starts to slow, s.
    pub sync_slow_s: f64,
    /// ... and holds from this much on, s.
    pub sync_hold_s: f64,
    /// A neighbour without a new estimate for this many ticks counts as failed: a support that
    /// is not behind it holds.
    pub stale_ticks: u32,
    /// A support this close to the end of its stroke finishes it whatever its neighbours do:
    /// its last millimetres bend no connector much, and a ram released from rest to creep them
    /// sticks and slips, m.
    pub finish_m: f64,
    /// Next to a stalled neighbour the chain may be loaded up to the drag limit (the share of
    /// the connectors' rating, `conveyor.drag_share_of_rating`): progress slows from this share
    /// of the limit on, at this support's node or as a neighbour reports its own ...
    pub drag_slow_at: f64,
    /// ... and is held from this share on, so that the lags' overshoot stays below the limit.
    pub drag_hold_at: f64,
    /// A support dragging a neighbour advances at most this fast, m/s: a stalled ram's own
    /// push falls with its speed (less pressure is left across a valve that passes more flow),
    /// so the slower the drag, the less of the load the chain must carry.
    pub drag_speed_mps: f64,
}

impl Default for GovernorParams {
    /// Chosen by measurement on the `longwall` preset's scenario files (docs/control.md): the
    /// plan-time sync does the work; the bend thresholds are a backstop near the stop itself
    /// (slowing earlier made supports creep, and creeping rams stick and slip).
    fn default() -> Self {
        Self {
            slow_at: 0.95,
            hold_at: 1.0,
            lead_slow_m: 0.002,
            lead_hold_m: 0.006,
            catch_up: 1.5,
            catch_up_gain_per_s: 0.5,
            bandwidth_per_s: 8.0,
            sync_slow_s: 0.2,
            sync_hold_s: 1.2,
            stale_ticks: 20,
            finish_m: 0.005,
            drag_slow_at: 0.6,
            drag_hold_at: 0.85,
            drag_speed_mps: 0.003,
        }
    }
}

/// How many sensor resolutions a healthy ram may lag its reference before the governor takes
/// it for one that cannot follow: the lead band starts at this many, and holds at three times
/// it. A controller on a sensor of 1 mm steps and 0.3 mm of noise keeps a healthy lag of a few
/// millimetres (measured on the `longwall` face: Me 3.9 mm), so a band of 2 mm would take every
/// healthy ram for a lagging one and slow the face to a crawl.
pub const LEAD_BAND_RESOLUTIONS: f64 = 5.0;

impl GovernorParams {
    /// These thresholds, widened for a sensor of `resolution_m` (quantisation step or noise σ,
    /// the larger) where they are narrower than it can resolve: the lead band to at least
    /// [`LEAD_BAND_RESOLUTIONS`] resolutions (slow) and three times that (hold), the finishing
    /// distance to at least the slowing lead. A fine sensor leaves them as they are, bit for bit.
    pub fn for_sensor(self, resolution_m: f64) -> Self {
        let slow = LEAD_BAND_RESOLUTIONS * resolution_m;
        Self {
            lead_slow_m: self.lead_slow_m.max(slow),
            lead_hold_m: self.lead_hold_m.max(3.0 * slow),
            finish_m: self.finish_m.max(slow),
            ..self
        }
    }
}

/// The conveyor as the governor sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PanGeometry {
    /// Pan length L between neighbouring nodes, m.
    pub pan_length_m: f64,
    /// Free angle of a connector, rad.
    pub free_angle_rad: f64,
    /// Rotational stiffness k_θ of a connector locked on its stop, N·m/rad.
    pub stop_stiffness_n_m_per_rad: f64,
    /// The load the chain may put on a node to drag a stalled pan, N: the connectors' rated
    /// load times `conveyor.drag_share_of_rating`. None: no drag, neighbours hold for a stalled
    /// support.
    pub drag_limit_n: Option<f64>,
}

impl PanGeometry {
    /// The bend at a node between neighbours at `prev` and `next`:
    /// θ = atan((y_next − y)/L) − atan((y − y_prev)/L).
    pub fn bend_rad(&self, prev: f64, own: f64, next: f64) -> f64 {
        let l = self.pan_length_m;
        ((next - own) / l).atan() - ((own - prev) / l).atan()
    }

    /// The stop's static moment at a joint bent `bend_rad`, M = k_θ·sgn θ·(|θ| − θ_f)⁺, N·m
    /// (the chain's own law, hydraulics::chain, without its damping).
    pub fn stop_moment_n_m(&self, bend_rad: f64) -> f64 {
        let excess = (bend_rad.abs() - self.free_angle_rad).max(0.0);
        self.stop_stiffness_n_m_per_rad * excess.copysign(bend_rad)
    }

    /// The static load the stops put on a node from the bends at it and its two neighbours,
    /// f = (2M_j − M_{j−1} − M_{j+1})/L (small slopes: ∂θ_j/∂y = (1, −2, 1)/L), N; a bend not
    /// known (a face end) counts as free.
    pub fn node_load_n(&self, prev: Option<f64>, own: Option<f64>, next: Option<f64>) -> f64 {
        let m = |b: Option<f64>| b.map_or(0.0, |b| self.stop_moment_n_m(b));
        (2.0 * m(own) - m(prev) - m(next)) / self.pan_length_m
    }

    /// How heavily a node's `load_n` weighs against the drag limit, at the thresholds of `p`.
    pub fn load_class(&self, load_n: f64, p: &GovernorParams) -> PanLoad {
        let Some(limit) = self.drag_limit_n else {
            return PanLoad::Light;
        };
        let share = load_n.abs() / limit;
        if share >= p.drag_hold_at {
            PanLoad::AtLimit
        } else if share >= p.drag_slow_at {
            PanLoad::Heavy
        } else {
            PanLoad::Light
        }
    }
}

/// How hard the pan chain drags a support's node forward, against the drag limit (two flag
/// bits on the wire): what tells a neighbour that its advance would load the node further.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PanLoad {
    /// Below `drag_slow_at` of the limit (a free chain: no load at all).
    #[default]
    Light,
    /// From `drag_slow_at` of the limit: neighbours slow.
    Heavy,
    /// From `drag_hold_at` of the limit: neighbours hold.
    AtLimit,
}

/// What one neighbour published the tick before.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NeighbourView {
    /// Its estimated position ẑ1, m.
    pub position_m: f64,
    /// The bend it estimated at its own node, rad (None at the face's ends).
    pub bend_rad: Option<f64>,
    /// How far along its plan it is, τ, s (None: a peer that does not say).
    pub plan_time_s: Option<f64>,
    /// It is not under its own control (safe state after a sensor fault).
    pub failed: bool,
    /// It has declared its ram stalled: its neighbours may drag it, within the drag limit.
    pub stalled: bool,
    /// It drags a stalled neighbour of its own: if it stalls as well, it is dragged in turn,
    /// and the support that drags it lets its own joint lock.
    pub dragging: bool,
    /// It is left behind: a stall not freed in time.
    pub left_behind: bool,
    /// It is held by the bend around a neighbour gone around.
    pub yielding: bool,
    /// It is out of service for good (its controller failed): its ram holds where it stands,
    /// and no drag moves it.
    pub out_of_service: bool,
    /// How heavily the chain loads its node.
    pub load: PanLoad,
}

impl NeighbourView {
    /// Go around it: no plan-time limit, no drag, both joints within the free angle. One out of
    /// service for good is gone around on every governed face, since nothing will move it and
    /// a face that waited for it would wait to the end of the run; so is one that yields, which
    /// only a go-around makes. A stall left behind is gone around only on a face that may load
    /// its chain (`face_drags`: the load limit guards the bowl around a ram that still pushes);
    /// elsewhere it is waited for, named and counted (docs/control.md).
    pub fn to_go_around(&self, face_drags: bool) -> bool {
        self.out_of_service || self.yielding || (self.left_behind && face_drags)
    }
}

/// What a support's governor says about it to its neighbours each tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GovernorReport {
    /// The bend at its node from its own and its neighbours' estimates, rad.
    pub bend_rad: Option<f64>,
    /// The progress target is below the plan's: slowing or holding.
    pub holding: bool,
    /// Its plan time τ this tick, s.
    pub plan_time_s: Option<f64>,
    /// How heavily the chain loads its node (from its own and its neighbours' bends).
    pub load: PanLoad,
    /// It drags a stalled neighbour.
    pub dragging: bool,
    /// It is held by the bend around a neighbour gone around: go around it in turn.
    pub yielding: bool,
    /// The support is out of service for good (its controller failed; set by the support, not
    /// by the governor): its neighbours go around it.
    pub out_of_service: bool,
}

/// What shaping gave this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaped {
    pub reference: Reference,
    /// True while the (shaped) push runs.
    pub active: bool,
    /// The bend at this support's node from its own and its neighbours' estimates, rad.
    pub bend_rad: Option<f64>,
    /// The progress target is below the plan's: slowing or holding.
    pub holding: bool,
    /// The plan time τ the reference stands at, s.
    pub plan_time_s: f64,
    /// How heavily the chain loads this support's node.
    pub load: PanLoad,
    /// It drags a stalled neighbour.
    pub dragging: bool,
    /// It is held by the bend around a neighbour left behind (or one that yields): its own
    /// neighbours go around it in turn.
    pub yielding: bool,
}

/// How the governor shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(super) enum Warp {
    /// The plan at its own time, exactly (no cooperation, nothing to catch up).
    Off,
    /// Warped, catching up after a takeover; back to `Off` once caught up.
    CatchingUp,
    /// Warped, cooperating: bends, leads and neighbours' failures slow the plan.
    Cooperating,
}

/// 1 below `from`, 0 from `to` on, linear between.
pub(super) fn ramp_down(x: f64, from: f64, to: f64) -> f64 {
    if to <= from {
        return if x < from { 1.0 } else { 0.0 };
    }
    (1.0 - (x - from) / (to - from)).clamp(0.0, 1.0)
}
