//! The reference governor: a support's own plan, slowed or held while it runs ahead of a
//! neighbour that is behind on its plan, while a connector it would bend further nears its free
//! angle, while its own ram cannot follow, or while a neighbour has failed; and let go again,
//! catching up, when they recover. Only the reference is shaped, with continuous
//! derivatives up to the third, so the backstepping chain (Eqs. 12–23) and its Lyapunov argument
//! stay as they are. docs/control.md ("Cooperation: the reference governor") gives the
//! equations and the string-stability argument.
//!
//! The plan p(t) is warped in time: the shaped reference is r(t) = p(τ(t)) with τ̇ = λ, where the
//! progress rate λ follows a target λ* ∈ [0, λ_max] through three first-order lags (so λ is C²
//! and, each lag being an average of its input, never leaves [0, λ_max]):
//! ```text
//! ṙ = p'(τ) λ,   r̈ = p''(τ) λ² + p'(τ) λ̇,   r⃛ = p'''(τ) λ³ + 3 p''(τ) λ λ̇ + p'(τ) λ̈
//! λ* = (1 + clamp(k_c d, −1, λ_max − 1)) · min(f_lead, f_sync, f_bend, f_failed),   d = t − τ
//! ```
//! Every factor that looks at a neighbour looks only at one that is behind this support on its
//! plan (τ_i < τ_j): the support furthest behind is never held by its neighbours, so the face
//! cannot deadlock, and a lag spreads along the face as a bounded plan-time difference per
//! support (the string-stability argument of docs/control.md).
//! Without cooperation the same warp serves one purpose only: a support that takes over where
//! its ram stands (a restart, a sensor's return) catches up with its plan without a bump, then
//! follows the plan's own time again, exactly.
//!
//! A stall changes two of these rules on a face with a drag limit (`drag`): a stalled neighbour
//! is dragged (no plan-time limit, its joint may lock, the load on the nodes is limited instead),
//! and around a neighbour left behind every bend counts, whoever is ahead on the plan, while
//! no plan-time limit holds: the face bends around it instead of waiting. Beside a dragger whose
//! node is bent back towards it, a support is not held by the dragger's plan time either, and
//! comes up at the drag speed; a push beside a drag ends at the plan's end position, not at its
//! end time (`settle`). A stalled support pushes through until it is back on its plan: no
//! neighbour holds it, so its ram pushes at full opening and the chain passes on only what it
//! lacks; a dragger that stalls is dragged in turn. A support out of
//! service for good (its controller failed) is gone around so on every governed face. A face
//! without either steps exactly as before.

mod drag;
mod neighbours;
mod params;
mod settle;

pub use params::{
    GovernorParams, GovernorReport, LEAD_BAND_RESOLUTIONS, NeighbourView, PanGeometry, PanLoad,
    Shaped,
};
use params::{Warp, ramp_down};

use serde::{Deserialize, Serialize};

use crate::trajectory::{Reference, Trajectory};
use drag::Dragger;

/// The governor's state: the warped plan time and the progress-rate lags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Governor {
    params: GovernorParams,
    /// The conveyor, for a cooperating governor.
    geometry: Option<PanGeometry>,
    plan: Trajectory,
    dt_s: f64,
    warp: Warp,
    /// t − τ: how far the plan is behind the clock, s. The state, rather than τ itself, so that
    /// a plan that is never slowed (λ = 1 exactly) stays at τ = t to the bit: a sum of dt's
    /// drifts from k·dt by ulps, enough to move the tick on which a push ends.
    delay_s: f64,
    /// τ of the current tick (t − delay), s.
    plan_time_s: f64,
    /// The three lags; the last is λ.
    lags: [f64; 3],
    /// The neighbours (previous, next) as last heard, and the ticks since.
    last_seen: [Option<NeighbourView>; 2],
    unheard_ticks: [u32; 2],
    /// The support is not under its own control (its sensor failed): the plan waits.
    stopped: bool,
    /// Where its ram is on the plan, s: τ less the lead beyond normal tracking (what it
    /// publishes and compares with its neighbours).
    ram_plan_time_s: f64,
    /// Per neighbour (previous, next): it stalled, and this support drags it (within the drag
    /// limit) instead of waiting for it, until it is no longer behind.
    #[serde(default)]
    dragging: [bool; 2],
    /// It yielded to the bend around a neighbour gone around, and is still behind its plan by
    /// more than `sync_slow_s` because of it: it still yields (see [`Self::step`]).
    #[serde(default)]
    yielded: bool,
    /// Its push was shaped by a drag beside it (it dragged, or a neighbour was stalled or
    /// dragged), and no neighbour is gone around: past the plan's end it stays active until its
    /// ram stands at the plan's end ([`Self::settle`]).
    #[serde(default)]
    beside_a_stall: bool,
    /// Its own ram stalled (the support's stall watch, as of the last tick).
    #[serde(default)]
    own_stall: bool,
    /// It stalled on a face that drags, and its ram is not yet back within `sync_slow_s` of its
    /// plan: it pushes at full opening whatever its neighbours say ([`Self::step`]).
    #[serde(default)]
    pushing_through: bool,
}

/// The plan speed below which a lead is turned into plan time at this speed instead (at a
/// push's very start and end the plan barely moves), m/s.
const RAM_SPEED_FLOOR_MPS: f64 = 2e-3;

/// Below this progress rate, with nothing asking for more, a held support rests (idle).
const RESTING_PROGRESS: f64 = 1e-3;

impl Governor {
    /// A governor of `plan`; with `geometry` it cooperates, without it it only catches up after
    /// a takeover.
    pub fn new(
        params: GovernorParams,
        geometry: Option<PanGeometry>,
        plan: Trajectory,
        dt_s: f64,
    ) -> Self {
        Self {
            params,
            warp: if geometry.is_some() {
                Warp::Cooperating
            } else {
                Warp::Off
            },
            geometry,
            plan,
            dt_s,
            delay_s: 0.0,
            plan_time_s: 0.0,
            lags: [1.0; 3],
            last_seen: [None; 2],
            unheard_ticks: [0; 2],
            stopped: false,
            ram_plan_time_s: 0.0,
            dragging: [false; 2],
            yielded: false,
            beside_a_stall: false,
            own_stall: false,
            pushing_through: false,
        }
    }

    /// What the support's stall watch said of its own ram last tick. On a face that drags, a
    /// stalled support pushes through: no neighbour holds it until it is back on its plan.
    pub fn note_own_stall(&mut self, stalled: bool) {
        self.own_stall = stalled;
    }

    pub fn plan(&self) -> &Trajectory {
        &self.plan
    }

    /// τ: where on its plan the reference stands, s.
    pub fn plan_time_s(&self) -> f64 {
        self.plan_time_s
    }

    /// A support about to sleep between pushes (economy `rest = "hold"`): true when nothing
    /// shapes its plan any more (the plan at its own time, or cooperating at full progress
    /// within a microsecond of it), which is then made exact: the governor stands at the fixed
    /// point a step would keep it at, so that skipping steps changes nothing of it.
    pub fn settle_for_sleep(&mut self) -> bool {
        const NEAR: f64 = 1e-6;
        let settled = match self.warp {
            Warp::Off => true,
            Warp::CatchingUp => false,
            Warp::Cooperating => {
                !self.stopped
                    && self.dragging == [false; 2]
                    && !self.beside_a_stall
                    && self.delay_s.abs() < NEAR
                    && self.lags.iter().all(|l| (l - 1.0).abs() < NEAR)
            }
        };
        if settled && self.warp == Warp::Cooperating {
            self.delay_s = 0.0;
            self.lags = [1.0; 3];
        }
        settled
    }

    /// Take over where the support stands (a restart, a sensor's return): the plan time whose
    /// planned position is the measured one, and no progress yet, so the reference starts on
    /// the ram and then catches up.
    pub fn reanchor(&mut self, t_s: f64, position_m: f64) {
        self.plan_time_s = self.plan.time_at_position(position_m, t_s);
        self.delay_s = t_s - self.plan_time_s;
        self.ram_plan_time_s = self.plan_time_s;
        self.lags = [0.0; 3];
        self.stopped = false;
        if self.warp == Warp::Off {
            self.warp = Warp::CatchingUp;
        }
    }

    /// The support lost control of its ram (a sensor fault) at `position_m`: its plan time
    /// goes to where the ram stands and waits there, at once, so that neighbours see how far
    /// behind it is from the first tick, until [`Self::reanchor`] when it takes over again.
    pub fn stop(&mut self, t_s: f64, position_m: f64) {
        self.reanchor(t_s, position_m);
        self.stopped = true;
    }

    /// Its plan waits ([`Self::stop`]) until a [`Self::reanchor`].
    pub fn is_stopped(&self) -> bool {
        self.stopped
    }

    /// The reference at `t_s` as it stands, without a step (what a takeover starts from).
    pub fn peek(&self, t_s: f64) -> Reference {
        match self.warp {
            Warp::Off => self.plan.sample(t_s),
            Warp::CatchingUp | Warp::Cooperating => self.shape().reference,
        }
    }

    /// The neighbours as this tick sees them: a neighbour that sent nothing is taken where it
    /// was last heard of.
    fn hear(&mut self, heard: [Option<NeighbourView>; 2]) -> [Option<NeighbourView>; 2] {
        for ((seen, unheard), now) in self
            .last_seen
            .iter_mut()
            .zip(self.unheard_ticks.iter_mut())
            .zip(heard)
        {
            match now {
                Some(n) => {
                    *seen = Some(n);
                    *unheard = 0;
                }
                None => *unheard = unheard.saturating_add(1),
            }
        }
        self.last_seen
    }

    /// One tick at `t_s`: the reference, from the support's own estimated position and what its
    /// neighbours (previous, next: `exists` says which there are) published the tick before.
    pub fn step(
        &mut self,
        t_s: f64,
        own_position_m: f64,
        heard: [Option<NeighbourView>; 2],
        exists: [bool; 2],
    ) -> Shaped {
        let views = self.hear(heard);
        let own_bend = match (self.geometry, views[0], views[1]) {
            (Some(g), Some(a), Some(b)) if exists == [true, true] => {
                Some(g.bend_rad(a.position_m, own_position_m, b.position_m))
            }
            _ => None,
        };
        let bend_of = |i: usize| views[i].filter(|_| exists[i]).and_then(|v| v.bend_rad);
        let own_load_n = self
            .geometry
            .map_or(0.0, |g| g.node_load_n(bend_of(0), own_bend, bend_of(1)));
        // What neighbours need to hear: how hard this node is dragged forward.
        let load = self.geometry.map_or(PanLoad::Light, |g| {
            g.load_class(own_load_n.max(0.0), &self.params)
        });
        if self.warp == Warp::Off {
            let reference = self.plan.sample(t_s);
            return Shaped {
                reference,
                active: self.plan.is_active(t_s),
                bend_rad: own_bend,
                holding: false,
                plan_time_s: t_s,
                load,
                dragging: false,
                yielding: false,
            };
        }
        let p = self.params;
        self.plan_time_s = t_s - self.delay_s;
        let planned = self.plan.sample(self.plan_time_s);
        let lead = planned.position_m - own_position_m;
        // Where the ram itself is on the plan: behind τ by the part of the lead beyond normal
        // tracking, at the plan's speed there. Neighbours compare this, so a reference allowed to
        // run ahead of a stalled ram does not make the ram look further along than it is.
        let ram_time = self.plan_time_s
            - (lead - p.lead_slow_m).max(0.0) / planned.velocity_mps.max(RAM_SPEED_FLOOR_MPS);
        self.ram_plan_time_s = ram_time;
        let face_drags = self.geometry.is_some_and(|g| g.drag_limit_n.is_some());
        let dragger = Dragger {
            drags: face_drags,
            ram_plan_time_s: ram_time,
            sync_slow_s: p.sync_slow_s,
            stale_ticks: p.stale_ticks,
            unheard_ticks: self.unheard_ticks,
        };
        self.dragging = dragger.update(self.dragging, &views, exists);
        let mut f = ramp_down(lead, p.lead_slow_m, p.lead_hold_m);
        let finishing = self
            .plan
            .final_position_m()
            .is_some_and(|end| (end - own_position_m).abs() < p.finish_m);
        // A stalled support on a face that drags pushes through from its stall until its ram is
        // back within `sync_slow_s` of its plan (also across the moments the drag frees it):
        // its own push is what the chain does not have to pass on, and a stalled ram held by
        // its neighbours rests, its valve centred, so that its draggers would have to pass all
        // of its resistance.
        let behind_its_plan = t_s - ram_time > p.sync_slow_s;
        self.pushing_through =
            face_drags && (self.own_stall || (self.pushing_through && behind_its_plan));
        let mut yielding = false;
        if let Some(g) = self
            .geometry
            .filter(|_| !finishing && !self.pushing_through)
        {
            let (neighbours, yields) = self.neighbour_factor(
                g,
                own_bend,
                own_load_n,
                planned.velocity_mps,
                &views,
                exists,
            );
            f = f.min(neighbours);
            yielding = yields;
        }
        // A support that yielded stays yielding while it is behind its plan because of it: in
        // the bowl around one that never moves again its plan time falls further behind each
        // tick, and a neighbour that no longer felt the bend would wait for that plan time,
        // and its own neighbour for it, to the end of the face. Caught up, or at its plan's
        // end, it is a support like any other again. On every face: around the stalled pair
        // left behind it also lowered the largest force from 465 to 373 kN (docs/control.md).
        if yielding {
            self.yielded = true;
        } else if finishing || t_s - ram_time <= p.sync_slow_s {
            self.yielded = false;
        }
        yielding |= self.yielded;
        if self.stopped {
            f = 0.0;
        }
        // Next to a stall: dragging, next to a support that drags, or next to one to go around.
        let near_a_stall = self.dragging.contains(&true)
            || (0..2).any(|i| {
                exists[i]
                    && views[i].is_some_and(|n| {
                        n.to_go_around(face_drags) || face_drags && (n.dragging || n.stalled)
                    })
            });
        // Beside a stall that is dragged (not one gone around: its neighbours hold in the bowl).
        let beside_a_drag = self.dragging.contains(&true)
            || (0..2).any(|i| {
                exists[i] && views[i].is_some_and(|n| face_drags && (n.dragging || n.stalled))
            });
        let beside_a_bowl =
            (0..2).any(|i| exists[i] && views[i].is_some_and(|n| n.to_go_around(face_drags)));
        self.beside_a_stall = (self.beside_a_stall || beside_a_drag) && !beside_a_bowl;
        if near_a_stall && f < 1.0 && lead < -p.lead_slow_m {
            // Slowed next to a stall with its ram run past the reference: the reference moves
            // up to the ram instead of pulling it back, since a ram drawn back against a
            // neighbour held still bends the joint between them onto its stop.
            self.plan_time_s = self.plan.time_at_position(own_position_m, t_s);
            self.delay_s = t_s - self.plan_time_s;
        }
        let delay = self.delay_s;
        // Catching up only while nothing slows it: a boost against a neighbour's hold would
        // make the two trade plan time back and forth.
        let boost = if f < 1.0 {
            0.0
        } else {
            (p.catch_up_gain_per_s * delay).clamp(-1.0, p.catch_up - 1.0)
        };
        let target = (1.0 + boost) * f;
        // Three first-order lags, each stepped exactly over the tick.
        let keep = (-p.bandwidth_per_s * self.dt_s).exp();
        let mut input = target;
        for lag in &mut self.lags {
            *lag = input + (*lag - input) * keep;
            input = *lag;
        }
        let mut shaped = Shaped {
            bend_rad: own_bend,
            holding: f < 1.0,
            load,
            dragging: self.dragging.contains(&true),
            yielding,
            ..self.shape()
        };
        // Held to a standstill, the ram rests on its oil with the valve centred, as between
        // pushes: a loop kept closed on a reference at rest against stick-slip friction would
        // hunt, and its disturbance estimate would wander, for as long as the hold lasts.
        // (Not while its own ram is what holds it: that one must close the gap.)
        if target == 0.0 && self.lags[2] < RESTING_PROGRESS && lead < p.lead_slow_m {
            shaped.active = false;
        }
        shaped.active |= self.settle(t_s, own_position_m);
        self.delay_s += (1.0 - self.lags[2]) * self.dt_s;
        self.plan_time_s = t_s + self.dt_s - self.delay_s;
        if self.warp == Warp::CatchingUp
            && self.delay_s.abs() < 1e-5
            && (self.lags[2] - 1.0).abs() < 1e-3
        {
            // Caught up: the plan's own time from the next tick on.
            self.warp = Warp::Off;
        }
        shaped
    }

    /// r, ṙ, r̈, r⃛ at the current plan time and progress.
    fn shape(&self) -> Shaped {
        let a = self.params.bandwidth_per_s;
        let [x1, x2, lambda] = self.lags;
        let lambda_dot = a * (x2 - lambda);
        let lambda_ddot = a * (a * (x1 - x2) - lambda_dot);
        let p = self.plan.sample(self.plan_time_s);
        let (d1, d2, d3) = (p.velocity_mps, p.acceleration_mps2, p.jerk_mps3);
        Shaped {
            reference: Reference {
                position_m: p.position_m,
                velocity_mps: d1 * lambda,
                acceleration_mps2: d2 * lambda * lambda + d1 * lambda_dot,
                jerk_mps3: d3 * lambda * lambda * lambda
                    + 3.0 * d2 * lambda * lambda_dot
                    + d1 * lambda_ddot,
            },
            active: self.plan.is_active(self.plan_time_s),
            bend_rad: None,
            holding: false,
            plan_time_s: self.ram_plan_time_s,
            load: PanLoad::Light,
            dragging: false,
            yielding: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::drag::{AROUND_HOLD_AT, AROUND_SLOW_AT};
    use super::settle::SETTLED_WITHIN_M;
    use super::*;

    fn push() -> Trajectory {
        Trajectory::Push {
            origin_m: -0.4,
            stroke_m: 0.8,
            start_s: 1.0,
            duration_s: 20.0,
        }
    }

    /// The same stroke at constant speed: ramps of 2.25 s at 0.02 m/s², cruise at 45 mm/s.
    fn trapezoid() -> Trajectory {
        Trajectory::trapezoid(-0.4, 0.8, 1.0, 20.0, 0.02).expect("feasible")
    }

    const GEOMETRY: PanGeometry = PanGeometry {
        pan_length_m: 1.75,
        free_angle_rad: 1.0 * std::f64::consts::PI / 180.0,
        stop_stiffness_n_m_per_rad: 5e8,
        drag_limit_n: None,
    };

    fn quiet(position: f64) -> Option<NeighbourView> {
        Some(NeighbourView {
            position_m: position,
            bend_rad: Some(0.0),
            plan_time_s: None,
            failed: false,
            ..NeighbourView::default()
        })
    }

    /// A governor of [`push`] on `geometry` whose ram follows its reference exactly, stepped
    /// `ticks` ms beside the neighbours (previous, next) that `beside(y)` makes of its position:
    /// its last output and its plan time then.
    fn tracking(
        geometry: PanGeometry,
        ticks: u32,
        beside: impl Fn(f64) -> [Option<NeighbourView>; 2],
    ) -> (Shaped, Governor) {
        let mut g = Governor::new(GovernorParams::default(), Some(geometry), push(), 1e-3);
        let mut s = None;
        for k in 0..ticks {
            let t = f64::from(k) * 1e-3;
            let y = g.plan.sample(g.plan_time_s).position_m;
            s = Some(g.step(t, y, beside(y), [true, true]));
        }
        (s.expect("stepped"), g)
    }

    /// Without cooperation and without a takeover the reference is the plan, to the bit.
    #[test]
    fn off_it_is_the_plan_exactly() {
        let mut g = Governor::new(GovernorParams::default(), None, push(), 1e-3);
        for k in 0..5000 {
            let t = f64::from(k) * 1e-3;
            let s = g.step(t, 0.0, [None, None], [false, false]);
            assert_eq!(s.reference, push().sample(t));
            assert_eq!(s.active, push().is_active(t));
        }
    }

    /// With quiet neighbours the reference is the plan at the clock's time, to the bit, however
    /// long the run (what makes a healthy face under the governor the face without it).
    #[test]
    fn with_quiet_neighbours_it_keeps_to_plan() {
        for plan in [push(), trapezoid()] {
            let mut g = Governor::new(GovernorParams::default(), Some(GEOMETRY), plan, 1e-3);
            for k in 0..200_000 {
                let t = f64::from(k) * 1e-3;
                let y = plan.sample(t).position_m;
                let s = g.step(t, y, [quiet(y), quiet(y)], [true, true]);
                assert_eq!(s.reference, plan.sample(t), "off plan at t = {t}");
                assert_eq!(s.active, plan.is_active(t), "activity at t = {t}");
                assert!(!s.holding, "held at t = {t}");
            }
        }
    }

    /// A neighbour that stops answering makes the support hold: its reference comes to rest
    /// (smoothly: the speed falls continuously) and stays, and moves on, catching up, once the
    /// neighbour is back.
    #[test]
    fn a_silent_neighbour_holds_it_and_its_return_lets_it_catch_up() {
        // The speed changes by the plan's speed times λ̇ per tick as the hold sets in and lifts:
        // the trapezoid is held while it cruises at 45 mm/s, the smooth push at 28 mm/s, so
        // the trapezoid's smooth steps are larger (≈ 1.5e-4 m/s); a jump would be its 0.045.
        for (plan, step_bound_mps) in [(push(), 1e-4), (trapezoid(), 2e-4)] {
            let params = GovernorParams::default();
            let mut g = Governor::new(params, Some(GEOMETRY), plan, 1e-3);
            let dt = 1e-3;
            let mut last_speed = 0.0f64;
            let mut max_speed_step = 0.0f64;
            let mut held_at = None;
            for k in 0..40_000 {
                let t = f64::from(k) * dt;
                let here = g.plan.sample(g.plan_time_s).position_m;
                let silent = (5.0..10.0).contains(&t);
                let heard = if silent {
                    [None, None]
                } else {
                    [quiet(here), quiet(here)]
                };
                let s = g.step(t, here, heard, [true, true]);
                max_speed_step = max_speed_step.max((s.reference.velocity_mps - last_speed).abs());
                last_speed = s.reference.velocity_mps;
                if (9.0..10.0).contains(&t) {
                    assert!(s.holding && s.reference.velocity_mps.abs() < 1e-6, "t {t}");
                    held_at.get_or_insert(s.reference.position_m);
                }
            }
            let plan_top = plan.sample(40.0).position_m;
            assert!(
                held_at.is_some_and(|h| h < plan_top - 0.05),
                "it held mid-push"
            );
            assert!(
                (g.plan.sample(g.plan_time_s).position_m - plan_top).abs() < 1e-9,
                "finished"
            );
            assert!(
                (g.plan_time_s - 40.0).abs() < 1e-3,
                "caught up with the plan's time"
            );
            assert!(
                max_speed_step < step_bound_mps,
                "the reference's speed jumped by {max_speed_step} m/s"
            );
        }
    }

    /// A bend at a neighbour's node near the free angle slows, then holds the support.
    #[test]
    fn a_neighbour_bend_near_the_limit_holds_it() {
        let params = GovernorParams {
            slow_at: 0.6,
            hold_at: 0.85,
            ..GovernorParams::default()
        };
        let mut g = Governor::new(params, Some(GEOMETRY), push(), 1e-3);
        let limit = GEOMETRY.free_angle_rad;
        let bent = |share: f64, y: f64| {
            Some(NeighbourView {
                position_m: y,
                bend_rad: Some(share * limit),
                plan_time_s: None,
                failed: false,
                ..NeighbourView::default()
            })
        };
        for k in 0..8000 {
            let t = f64::from(k) * 1e-3;
            let y = g.plan.sample(g.plan_time_s).position_m;
            let s = g.step(t, y, [quiet(y), bent(0.9, y)], [true, true]);
            if t > 7.0 {
                assert!(s.holding && s.reference.velocity_mps.abs() < 1e-6);
            }
        }
        let mut g = Governor::new(params, Some(GEOMETRY), push(), 1e-3);
        for k in 0..8000 {
            let t = f64::from(k) * 1e-3;
            let y = g.plan.sample(g.plan_time_s).position_m;
            let s = g.step(t, y, [bent(0.5, y), bent(-0.9, y)], [true, true]);
            assert!(
                !s.holding,
                "a bend this advance relieves, or one below slow_at, holds nothing"
            );
        }
    }

    fn on_plan_at(position: f64, plan_time_s: f64) -> Option<NeighbourView> {
        Some(NeighbourView {
            position_m: position,
            bend_rad: Some(0.0),
            plan_time_s: Some(plan_time_s),
            failed: false,
            ..NeighbourView::default()
        })
    }

    /// A neighbour stuck behind on its plan holds the support once it leads that neighbour by
    /// `sync_hold_s` of plan time (not before: it moves on until then), and a neighbour ahead
    /// on the plan holds nothing: the one furthest behind is never held by its neighbours.
    #[test]
    fn a_neighbour_behind_on_the_plan_holds_it_one_ahead_does_not() {
        let params = GovernorParams::default();
        let mut g = Governor::new(params, Some(GEOMETRY), push(), 1e-3);
        let stuck_at = 4.0;
        let mut last = None;
        for k in 0..12_000 {
            let t = f64::from(k) * 1e-3;
            let y = g.plan.sample(g.plan_time_s).position_m;
            last = Some(g.step(
                t,
                y,
                [on_plan_at(y, t.min(stuck_at)), quiet(y)],
                [true, true],
            ));
        }
        let s = last.expect("stepped");
        assert!(s.holding && s.reference.velocity_mps.abs() < 1e-6, "{s:?}");
        let lead = s.plan_time_s - stuck_at;
        assert!(
            (params.sync_slow_s..=params.sync_hold_s + 0.05).contains(&lead),
            "it leads the stuck neighbour by {lead} s of plan time"
        );
        let mut g = Governor::new(params, Some(GEOMETRY), push(), 1e-3);
        for k in 0..12_000 {
            let t = f64::from(k) * 1e-3;
            let y = g.plan.sample(g.plan_time_s).position_m;
            let s = g.step(t, y, [on_plan_at(y, t + 5.0), quiet(y)], [true, true]);
            assert!(!s.holding, "held by a neighbour ahead of it at t = {t}");
        }
    }

    /// A failed neighbour holds a support level with it or ahead, at once; one behind it may
    /// still close up to it.
    #[test]
    fn a_failed_neighbour_holds_only_a_support_not_behind_it() {
        let failed_at = |plan_time: f64| {
            Some(NeighbourView {
                failed: true,
                ..on_plan_at(-0.4, plan_time).expect("view")
            })
        };
        let mut g = Governor::new(GovernorParams::default(), Some(GEOMETRY), push(), 1e-3);
        let y = g.plan.sample(0.0).position_m;
        let s = g.step(5.0, y, [failed_at(0.0), quiet(y)], [true, true]);
        assert!(s.holding, "level with or ahead of it");
        let mut g = Governor::new(GovernorParams::default(), Some(GEOMETRY), push(), 1e-3);
        let s = g.step(0.0, y, [failed_at(5.0), quiet(y)], [true, true]);
        assert!(!s.holding, "behind it");
    }

    /// The last millimetres of a stroke are finished whatever the neighbours say.
    #[test]
    fn a_support_at_the_end_of_its_stroke_finishes_it() {
        let params = GovernorParams::default();
        let mut g = Governor::new(params, Some(GEOMETRY), push(), 1e-3);
        let end = push().final_position_m().expect("a push ends");
        let near = end - 0.5 * params.finish_m;
        g.reanchor(30.0, near);
        let s = g.step(
            30.0,
            near,
            [on_plan_at(near, 0.0), quiet(near)],
            [true, true],
        );
        assert!(!s.holding, "{s:?}");
    }

    /// Past its plan's end a support whose push ran beside a stalled neighbour keeps its loop
    /// closed while its ram is short of the end, and rests once it is there; the same support
    /// with nothing stalled beside it rests at the plan's end, short or not.
    #[test]
    fn beside_a_stall_a_push_ends_at_the_plan_not_at_its_end_time() {
        let limited = PanGeometry {
            drag_limit_n: Some(2e5),
            ..GEOMETRY
        };
        let end = push().final_position_m().expect("a push ends");
        let run = |stalled: bool, short_m: f64| {
            let mut g = Governor::new(GovernorParams::default(), Some(limited), push(), 1e-3);
            let mut activity = Vec::new();
            for k in 0..33_000 {
                let t = f64::from(k) * 1e-3;
                // The ram a little behind its reference all along, as a dragging ram is;
                // its neighbour level with it and, if stalled, saying so early in the push
                // (then freed, so that the drag does not hold the plan back).
                let y = g.plan.sample(g.plan_time_s).position_m - short_m;
                let beside = NeighbourView {
                    stalled: stalled && (1.0..1.5).contains(&t),
                    ..on_plan_at(y, g.plan_time_s).expect("a view")
                };
                let s = g.step(t, y, [quiet(y), Some(beside)], [true, true]);
                activity.push((t, s.active));
            }
            activity
        };
        let active_at = |a: &[(f64, bool)], t_s: f64| {
            a.iter()
                .find(|(t, _)| (t - t_s).abs() < 5e-4)
                .is_some_and(|(_, on)| *on)
        };
        let plain = run(false, 1e-3);
        assert!(active_at(&plain, 20.0) && !active_at(&plain, 22.0));
        let beside = run(true, 1e-3);
        assert!(active_at(&beside, 22.0), "short of {end} m past the end");
        assert!(
            active_at(&beside, 30.5) && !active_at(&beside, 31.5),
            "at most SETTLE_AT_MOST_S"
        );
        let there = run(true, 0.5 * SETTLED_WITHIN_M);
        assert!(!active_at(&there, 22.0), "within SETTLED_WITHIN_M it rests");
    }

    /// The static load of the stops on a node: a node bent past the free angle alone is pushed
    /// back to the line with 2M/L (the chain's own single-joint force), each neighbour of it
    /// pulled with M/L; bends within the free angle load nothing.
    #[test]
    fn a_node_bent_past_its_stop_is_loaded_by_the_stop_law() {
        let g = GEOMETRY;
        let excess = 1e-3;
        let bent = g.free_angle_rad + excess;
        let moment = g.stop_stiffness_n_m_per_rad * excess;
        let middle = g.node_load_n(Some(0.0), Some(bent), Some(0.0));
        assert!(
            (middle - 2.0 * moment / g.pan_length_m).abs() < 1e-6,
            "{middle}"
        );
        let beside = g.node_load_n(None, Some(0.0), Some(bent));
        assert!((beside + moment / g.pan_length_m).abs() < 1e-6, "{beside}");
        let free = 0.99 * g.free_angle_rad;
        assert_eq!(g.node_load_n(Some(free), Some(-free), Some(free)), 0.0);
    }

    /// Next to a neighbour stuck behind on its plan, the support waits for it; once that
    /// neighbour declares itself stalled and the face allows a drag, the support goes on at the
    /// drag speed (the neighbour's lag and its locked joint no longer hold it), and a load at
    /// the limit reported by the neighbour holds it again.
    #[test]
    fn a_stalled_neighbour_is_dragged_within_the_load_limit() {
        let limited = PanGeometry {
            drag_limit_n: Some(2e5),
            ..GEOMETRY
        };
        let run = |geometry: PanGeometry, stalled: bool, load: PanLoad| {
            let (s, g) = tracking(geometry, 12_000, |y| {
                // Dragged along 20 mm behind, its own joint just on its stop (a pull of 29 kN
                // on this support, well within the limit), this support's joint free, and its
                // plan time stuck at the start.
                let stuck = NeighbourView {
                    stalled,
                    load,
                    bend_rad: Some(geometry.free_angle_rad + 1e-4),
                    ..on_plan_at(y - 0.02, 1.0).expect("a view")
                };
                [quiet(y), Some(stuck)]
            });
            (s, g.plan_time_s)
        };
        let (waits, waited_at) = run(limited, false, PanLoad::Light);
        assert!(waits.holding && waited_at < 3.0, "{waits:?} at {waited_at}");
        // Dragged, it goes on at the drag speed (the plan wants up to 60 mm/s here).
        let (drags, dragged_to) = run(limited, true, PanLoad::Light);
        let drag_speed = GovernorParams::default().drag_speed_mps;
        assert!(
            dragged_to > waited_at + 1.0
                && drags.reference.velocity_mps <= 1.05 * drag_speed
                && drags.reference.velocity_mps > 0.5 * drag_speed,
            "{drags:?} at {dragged_to}"
        );
        let (no_drag, _) = run(GEOMETRY, true, PanLoad::Light);
        assert!(no_drag.holding, "without a limit it waits: {no_drag:?}");
        let (at_limit, stopped_at) = run(limited, true, PanLoad::AtLimit);
        assert!(
            at_limit.holding && stopped_at < 3.0,
            "{at_limit:?} at {stopped_at}"
        );
    }

    /// A stalled support on a face that drags pushes through: a neighbour stuck behind on its
    /// plan, which holds a healthy support (it then rests, its valve centred), does not hold
    /// it, so its reference runs ahead of its stuck ram by the lead band and its command stays
    /// at full opening while it is dragged; once freed it goes on pushing while it is behind its
    /// plan. Without a drag limit a stalled support is held as any other.
    #[test]
    fn a_stalled_support_pushes_through_while_it_is_dragged() {
        let limited = PanGeometry {
            drag_limit_n: Some(2e5),
            ..GEOMETRY
        };
        let ram_m = -0.4;
        let run = |geometry: PanGeometry, stalled_for: u32, ticks: u32| {
            let mut g = Governor::new(GovernorParams::default(), Some(geometry), push(), 1e-3);
            let mut s = None;
            for k in 0..ticks {
                g.note_own_stall(k < stalled_for);
                let stuck = on_plan_at(ram_m, 1.0);
                s = Some(g.step(
                    f64::from(k) * 1e-3,
                    ram_m,
                    [stuck, quiet(ram_m)],
                    [true, true],
                ));
            }
            s.expect("stepped")
        };
        let p = GovernorParams::default();
        let lead = |s: &Shaped| s.reference.position_m - ram_m;
        let held = run(limited, 0, 12_000);
        assert!(!held.active && lead(&held) < p.lead_slow_m, "{held:?}");
        let pushes = run(limited, 12_000, 12_000);
        assert!(
            pushes.active && lead(&pushes) > p.lead_slow_m && lead(&pushes) < 2.0 * p.lead_hold_m,
            "{pushes:?}"
        );
        let freed = run(limited, 6_000, 12_000);
        assert!(freed.active && lead(&freed) > p.lead_slow_m, "{freed:?}");
        let no_drag = run(GEOMETRY, 12_000, 12_000);
        assert!(
            !no_drag.active && lead(&no_drag) < p.lead_slow_m,
            "{no_drag:?}"
        );
    }

    /// A neighbour that drags a stall falls behind on its plan; a support on its other side,
    /// behind it on the plan, is not held by that plan time while its advance eases the
    /// dragger's bend (its node bent back towards this support): it comes up at the drag speed.
    /// Where the advance would deepen that bend, it waits as for any neighbour behind it.
    #[test]
    fn beside_a_dragger_bent_back_a_support_comes_up_instead_of_waiting() {
        let limited = PanGeometry {
            drag_limit_n: Some(2e5),
            ..GEOMETRY
        };
        let run = |bend_share: f64| {
            let (s, g) = tracking(limited, 12_000, |y| {
                let dragger = NeighbourView {
                    dragging: true,
                    bend_rad: Some(bend_share * limited.free_angle_rad),
                    ..on_plan_at(y, 1.0).expect("a view")
                };
                [Some(dragger), quiet(y)]
            });
            (s, g.plan_time_s)
        };
        let (waits, waited_at) = run(0.5);
        assert!(waits.holding && waited_at < 3.0, "{waits:?} at {waited_at}");
        let (comes_up, came_to) = run(-0.5);
        let drag_speed = GovernorParams::default().drag_speed_mps;
        assert!(
            came_to > waited_at + 1.0 && comes_up.reference.velocity_mps <= 1.05 * drag_speed,
            "{comes_up:?} at {came_to}"
        );
    }

    /// A neighbour left behind far back: without a drag limit the support waits for it (held on
    /// the plan-time lag); with one it goes around it, advancing until the bend its advance
    /// deepens reaches the go-around hold (0.7 of the free angle), and then yields.
    #[test]
    fn a_neighbour_left_behind_is_gone_around_within_the_free_angle() {
        let limited = PanGeometry {
            drag_limit_n: Some(2e5),
            ..GEOMETRY
        };
        let stalled_left_behind = NeighbourView {
            left_behind: true,
            stalled: true,
            ..NeighbourView::default()
        };
        let run = |geometry: PanGeometry, kind: NeighbourView| {
            let (s, g) = tracking(geometry, 15_000, |y| {
                // Stuck at the start; its bend is what this support's lead over it makes.
                let bend = (y + 0.4) / geometry.pan_length_m;
                let left = NeighbourView {
                    left_behind: kind.left_behind,
                    stalled: kind.stalled,
                    failed: kind.failed,
                    out_of_service: kind.out_of_service,
                    bend_rad: Some(bend),
                    ..on_plan_at(-0.4, 1.0).expect("a view")
                };
                [quiet(y), Some(left)]
            });
            (s, g.plan.sample(g.plan_time_s).position_m + 0.4)
        };
        let (waits, lead) = run(GEOMETRY, stalled_left_behind);
        assert!(waits.holding && !waits.yielding, "{waits:?}");
        assert!(lead < 0.01, "it waits near the start: {lead}");
        // Out of service for good: gone around on a face without a drag limit too.
        let out_of_service = NeighbourView {
            failed: true,
            out_of_service: true,
            ..NeighbourView::default()
        };
        for (geometry, kind) in [
            (limited, stalled_left_behind),
            (GEOMETRY, out_of_service),
            (limited, out_of_service),
        ] {
            let (around, lead) = run(geometry, kind);
            let bend = lead / GEOMETRY.pan_length_m / GEOMETRY.free_angle_rad;
            assert!(around.yielding && around.holding, "{kind:?}: {around:?}");
            assert!(
                bend > AROUND_SLOW_AT && bend < AROUND_HOLD_AT + 0.05,
                "{kind:?}: held within the free angle: {bend}"
            );
        }
        // A support whose sensor failed may come back: it is waited for, also when it still
        // says it yields (it yielded before its sensor failed) or is a stall left behind.
        for also in [(false, false), (true, false), (false, true)] {
            let sensor_failed = NeighbourView {
                failed: true,
                yielding: also.0,
                left_behind: also.1,
                ..NeighbourView::default()
            };
            let (waits, lead) = run(limited, sensor_failed);
            assert!(
                waits.holding && !waits.yielding && lead < 0.01,
                "{also:?}: {waits:?} {lead}"
            );
        }
    }

    /// After a takeover without cooperation, the reference starts on the ram at rest, catches
    /// up, and then is the plan again, exactly.
    #[test]
    fn a_takeover_catches_up_then_returns_to_the_plan() {
        for plan in [push(), trapezoid()] {
            let mut g = Governor::new(GovernorParams::default(), None, plan, 1e-3);
            let behind = plan.sample(6.0).position_m;
            g.reanchor(8.0, behind);
            let first = g.step(8.0, behind, [None, None], [false, false]);
            assert!((first.reference.position_m - behind).abs() < 1e-9);
            assert!(first.reference.velocity_mps.abs() < 1e-6, "from rest");
            let mut t = 8.0;
            for k in 1..30_000 {
                t = 8.0 + f64::from(k) * 1e-3;
                let y = g.plan.sample(g.plan_time_s).position_m;
                g.step(t, y, [None, None], [false, false]);
            }
            let s = g.step(t + 1e-3, 0.0, [None, None], [false, false]);
            assert_eq!(
                s.reference,
                plan.sample(t + 1e-3),
                "the plan's own time again"
            );
        }
    }
}
