//! Rams at rest: which cylinders a step integrates. A ram behind a closed valve whose spool has
//! settled, slower than `speed_mps`, with every connector at its node free by a margin, is held
//! where it is once this has been so for `dwell_s`; the face integrates only the others
//! (`awake`), until the ram's command opens its valve, it moves, or a neighbour bends a joint at
//! its node towards the stop. This is the economy of a face at rest (docs/architecture.md,
//! "Economies"): at any moment only the snake behind the shearer moves.
//!
//! It is an approximation, and a config choice (`economy.rest`): a ram held this way misses what
//! would have moved it behind its closed valve — the slow swing of its disturbance load against
//! the stiffness of its oil and its pan's bristles, the creep of its cross-port leakage. Nothing
//! else changes: a closed valve meters no flow (so the shared supply sees exactly what it would),
//! and a free joint carries no force (so its neighbours feel exactly what they would).

use serde::{Deserialize, Serialize};

use crate::chain::ChainParams;
use crate::cylinder::CylinderState;
use crate::state::FaceState;
use crate::valve::ValveParams;

/// When a ram counts as at rest (config `[economy]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RestParams {
    /// Below this speed a ram behind a closed valve is at rest, m/s.
    pub speed_mps: f64,
    /// It must have been at rest this long before it is held, s (the oil's and the spool's
    /// transients after a valve closes die out within tens of milliseconds).
    pub dwell_s: f64,
    /// Each connector at its node must be bent less than this share of the free angle (on the
    /// slope difference, which bounds the bend: atan is 1-Lipschitz).
    pub joint_share: f64,
}

impl Default for RestParams {
    fn default() -> Self {
        Self {
            speed_mps: 1e-5,
            dwell_s: 0.1,
            joint_share: 0.9,
        }
    }
}

/// Which rams are held, tick by tick.
#[derive(Debug, Clone)]
pub(crate) struct RestWatch {
    params: RestParams,
    dwell_ticks: u32,
    /// Ticks each ram has been at rest: beyond the dwell it is held.
    quiet_ticks: Vec<u32>,
    /// The rams the step integrates, in order.
    awake: Vec<usize>,
    /// This tick, per node: its connector is bent little enough for its neighbours to rest
    /// (each joint judged once, not once for each of the three rams beside it).
    joint_free: Vec<bool>,
}

impl RestWatch {
    pub(crate) fn new(params: RestParams, n: usize, dt_control_s: f64) -> Self {
        Self {
            params,
            dwell_ticks: (params.dwell_s / dt_control_s).ceil() as u32,
            quiet_ticks: vec![0; n],
            awake: (0..n).collect(),
            joint_free: vec![true; n],
        }
    }

    pub(crate) fn params(&self) -> RestParams {
        self.params
    }

    pub(crate) fn awake(&self) -> &[usize] {
        &self.awake
    }

    /// Held over the last two steps: its position has not changed since the tick before.
    pub(crate) fn is_held_steady(&self, i: usize) -> bool {
        self.quiet_ticks
            .get(i)
            .is_some_and(|&q| q > self.dwell_ticks + 1)
    }

    /// Ram i's state was changed from outside the step (a shield set: its chambers relieved):
    /// it is integrated again until it has been at rest for the dwell.
    pub(crate) fn wake(&mut self, i: usize) {
        if let Some(q) = self.quiet_ticks.get_mut(i) {
            *q = 0;
        }
    }

    /// Held over the last step.
    pub(crate) fn is_held(&self, i: usize) -> bool {
        self.quiet_ticks
            .get(i)
            .is_some_and(|&q| q > self.dwell_ticks)
    }

    /// At a tick's start, with its commands (and the on/off pilots) applied: hold the rams at
    /// rest, wake the others. A ram held from this tick on has its stage state set to its
    /// state, so that its neighbours' joints see it where it stands.
    /// `pans`: where the chain sees the nodes, on a face of many shears (the rams' strokes
    /// otherwise).
    pub(crate) fn update(
        &mut self,
        valve: &ValveParams,
        chain: Option<&ChainParams>,
        commands_v: &[f64],
        state: &FaceState,
        pans: Option<&[CylinderState]>,
        stage: &mut FaceState,
    ) {
        self.awake.clear();
        let nodes = pans.unwrap_or(&state.cylinders);
        // The largest second difference of the pan line a free joint may have, m.
        let bound = chain.map(|c| self.params.joint_share * c.joint_limit_rad() * c.pan_length_m);
        if let Some(b) = bound {
            mark_free_joints(nodes, b, &mut self.joint_free);
        }
        for (i, &command_v) in commands_v.iter().enumerate() {
            let at_rest = valve_closed(valve, command_v, state, i)
                && state.cylinders[i].velocity_mps.abs() < self.params.speed_mps
                && (bound.is_none() || joints_free(&self.joint_free, i));
            self.quiet_ticks[i] = if at_rest {
                self.quiet_ticks[i].saturating_add(1)
            } else {
                0
            };
            if self.quiet_ticks[i] == self.dwell_ticks + 1 {
                // Held from this tick on.
                stage.cylinders[i] = state.cylinders[i];
                if let (Some(s), Some(a)) = (stage.aux.get_mut(i), state.aux.get(i)) {
                    *s = *a;
                }
            }
            if !self.is_held(i) {
                self.awake.push(i);
            }
        }
    }
}

/// The valve of ram i meters nothing over the whole tick: its spool has settled on what drives
/// it (snapped there, at rest) inside the overlap, and an on/off pilot has no switch pending.
fn valve_closed(valve: &ValveParams, command_v: f64, state: &FaceState, i: usize) -> bool {
    if let Some(p) = state.pilots.get(i)
        && p.direction != p.requested
    {
        return false;
    }
    let target = state.spool_target_v(i, command_v);
    let spool = match state.aux.get(i) {
        Some(a) => {
            let spool = valve.spool_position_v(target, a.spool_v);
            if spool != target || a.spool_rate_v_s != 0.0 {
                return false;
            }
            spool
        }
        None => target,
    };
    valve.effective_opening_v(spool) == 0.0
}

/// `free[j]`: the joint at inner node j has a second difference of the pan line below
/// `bound` (the share of the free angle times the pan length); the end nodes have none.
fn mark_free_joints(nodes: &[CylinderState], bound: f64, free: &mut Vec<bool>) {
    free.resize(nodes.len(), true);
    for (f, w) in free[1..].iter_mut().zip(nodes.windows(3)) {
        let [a, b, c] = [0, 1, 2].map(|k| w[k].position_m);
        *f = ((c - b) - (b - a)).abs() < bound;
    }
}

/// Every connector at node i (the joints at i−1, i and i+1) is free ([`mark_free_joints`]).
fn joints_free(free: &[bool], i: usize) -> bool {
    let n = free.len();
    (i.saturating_sub(1).max(1)..=(i + 1).min(n.saturating_sub(2))).all(|j| free[j])
}

#[cfg(test)]
mod tests {
    use crate::face::{Face, FaceState};
    use crate::rest::RestParams;
    use crate::test_faces::full_scale_face;

    const N: usize = 5;
    const DT: f64 = 1e-3;

    fn run(face: &mut Face, commands: impl Fn(u64) -> [f64; N], ticks: std::ops::Range<u64>) {
        for k in ticks {
            face.step(&commands(k), k as f64 * DT).expect("step");
        }
    }

    fn holding() -> Face {
        full_scale_face(N, DT, None)
            .with_rest(RestParams::default())
            .expect("a full-scale face holds")
    }

    /// Ram 2 pushes from tick 200 on; the others keep their valves centred.
    fn push_two(k: u64) -> [f64; N] {
        let mut u = [0.0; N];
        if k >= 200 {
            u[2] = 6.0;
        }
        u
    }

    #[test]
    fn a_ram_at_rest_is_held_after_the_dwell_and_wakes_when_its_valve_opens() {
        let mut face = holding();
        // The balanced start is at rest: after the dwell (100 ticks) every ram is held.
        run(&mut face, |_| [0.0; N], 0..102);
        assert!(face.awake().is_empty(), "awake: {:?}", face.awake());
        let held: FaceState = face.state().clone();
        run(&mut face, |_| [0.0; N], 102..150);
        assert_eq!(face.state(), &held, "a held face does not move at all");
        // Ram 2's command opens its valve: it is integrated from that very tick on.
        run(&mut face, push_two, 150..201);
        assert_eq!(face.awake(), &[2]);
        run(&mut face, push_two, 201..400);
        assert!(face.states()[2].position_m > held.cylinders[2].position_m + 1e-3);
        assert!(!face.is_held(2) && face.is_held(0));
    }

    #[test]
    fn a_moving_ram_beside_held_ones_moves_exactly_as_on_the_full_face() {
        // Behind closed valves the idle rams meter nothing and their free joints carry nothing:
        // holding them changes not a bit of ram 2's push (nor of the shared supply).
        let mut full = full_scale_face(N, DT, None);
        let mut held = holding();
        let push_from_the_start = |k: u64| push_two(k + 200);
        for k in 0..1500 {
            for f in [&mut full, &mut held] {
                f.step(&push_from_the_start(k), k as f64 * DT)
                    .expect("step");
            }
            assert_eq!(full.states()[2], held.states()[2], "tick {k}");
            assert_eq!(full.state().supply_pa, held.state().supply_pa, "tick {k}");
        }
        assert!(held.is_held(0) && held.is_held(4));
        // What holding misses: the idle rams' drift behind their closed valves (here the creep
        // of the cross-port leakage), micrometres over a second and a half.
        for j in [0, 1, 3, 4] {
            let drift = (full.states()[j].position_m - held.states()[j].position_m).abs();
            assert!(drift < 5e-6, "ram {j}: {drift} m");
        }
    }

    #[test]
    fn a_neighbour_that_bends_a_joint_at_a_held_node_wakes_it() {
        let mut face = holding();
        run(&mut face, |_| [0.0; N], 0..150);
        assert!(face.is_held(1) && face.is_held(3));
        // Ram 2 runs ahead of its neighbours: the joints at 1, 2 and 3 bend; once a bend
        // nears the free angle the rams at its nodes are integrated again.
        let mut woke_at = None;
        for k in 150..6000 {
            face.step(&push_two(k), k as f64 * DT).expect("step");
            if !face.is_held(1) {
                woke_at = Some(k);
                break;
            }
        }
        let k = woke_at.expect("ram 1 woke");
        let y = |j: usize| face.states()[j].position_m;
        // The joints at ram 1's node and at ram 2's (which bends twice as fast).
        let bend = |j: usize| ((y(j + 1) - y(j)) - (y(j) - y(j - 1))).abs() / 1.75;
        let worst = bend(1).max(bend(2));
        assert!(
            worst >= 0.9 * 1f64.to_radians() * 0.999 && worst < 1f64.to_radians(),
            "woke at tick {k} with a slope difference of {worst} rad"
        );
        assert!(
            face.is_held(0) || k < 200,
            "a node with free joints stays held"
        );
    }

    #[test]
    fn only_a_full_scale_face_holds() {
        let paper = Face::new(
            vec![crate::cylinder::CylinderParams::default()],
            crate::coupling::CouplingParams::default(),
            vec![crate::disturbance::CylinderDisturbance::default()],
            vec![crate::cylinder::CylinderParams::default().balanced_state(0.0)],
            DT,
            10,
        )
        .expect("face");
        assert!(paper.with_rest(RestParams::default()).is_err());
    }
}
