//! The governor's neighbour factor: how far a support may advance given what its neighbours
//! published (their plan times, bends, loads and states), min(f_sync, f_bend, f_failed,
//! f_load) of the module's equation.

use super::Governor;
use super::drag::{AROUND_HOLD_AT, AROUND_SLOW_AT, AROUND_SLOW_SHARE};
use super::params::{NeighbourView, PanGeometry, PanLoad, ramp_down};

impl Governor {
    /// min(f_sync, f_bend, f_failed, f_load) over the neighbours that are behind this support on
    /// the plan (`exists` says which there are): its plan-time lead over each, the bend at that
    /// neighbour's node (or its own) that an advance deepens, against the free angle; and 0
    /// while one of them has failed or gone unheard for `stale_ticks`. A neighbour it drags
    /// sets neither a plan-time nor a bend limit: the load limit does, on this support's own
    /// node (`own_load_n`) and on what each neighbour reports of its own.
    pub(super) fn neighbour_factor(
        &self,
        geometry: PanGeometry,
        own_bend: Option<f64>,
        own_load_n: f64,
        plan_speed_mps: f64,
        views: &[Option<NeighbourView>; 2],
        exists: [bool; 2],
    ) -> (f64, bool) {
        let p = &self.params;
        let own_time = self.ram_plan_time_s;
        let mut f = 1.0f64;
        let mut yielding = false;
        // Which neighbours are gone around (`NeighbourView::to_go_around`). Next to one, every
        // bend this support's advance deepens counts, whoever is ahead on the plan: in the bowl
        // around it, plan order says nothing about where the joints are.
        let face_drags = geometry.drag_limit_n.is_some();
        let around = |i: usize| {
            exists[i] && views[i].is_some_and(|n: NeighbourView| n.to_go_around(face_drags))
        };
        let going_around = around(0) || around(1);
        if let Some(limit) = geometry.drag_limit_n {
            // An advance loads this node further back (f_j falls) and a neighbour's further
            // forward: the limit binds on a node held back here, on one dragged there (below).
            let held_back = (-own_load_n).max(0.0);
            f = f.min(ramp_down(held_back / limit, p.drag_slow_at, p.drag_hold_at));
        }
        for i in 0..2 {
            let Some(n) = views[i].filter(|_| exists[i]) else {
                continue;
            };
            let gone_around = around(i);
            if geometry.drag_limit_n.is_some() {
                f = f.min(match n.load {
                    PanLoad::Light => 1.0,
                    PanLoad::Heavy => 0.5,
                    PanLoad::AtLimit => 0.0,
                });
            }
            // A peer that does not publish its plan time counts as level with this support.
            let behind = n.plan_time_s.map_or(0.0, |tau| own_time - tau);
            if behind < 0.0 && !going_around {
                // It is ahead on its plan: it waits for this one, not the other way round.
                continue;
            }
            // A support out of service for good has failed too, but is gone around, not
            // waited for; any other failure (a sensor, which may come back) is waited for,
            // also when the failed support still says it yields.
            if (n.failed && !n.out_of_service) || self.unheard_ticks[i] >= p.stale_ticks {
                return (0.0, false);
            }
            // An advance here raises the bend at a neighbour's node and lowers its own. A
            // neighbour dragged sets no plan-time limit and lets its own joint lock; this
            // support's own joint stays free, so that the drag does not load it as well. One to
            // go around sets no plan-time limit either, and both joints stay free.
            let own_deepened = own_bend.map_or(0.0, |b| -b);
            let at_drag_speed = p.drag_speed_mps / plan_speed_mps.abs().max(f64::MIN_POSITIVE);
            let relieving = face_drags && n.dragging && n.bend_rad.is_some_and(|b| b < 0.0);
            let deepened = if gone_around || (going_around && behind < 0.0) {
                n.bend_rad.unwrap_or(0.0).max(own_deepened)
            } else if self.dragging[i] || relieving {
                // Dragged, or relieved: a neighbour that drags a stall falls behind on its plan
                // because of the drag, and its node is bent back towards this support, so
                // waiting for its plan time would hold the support it needs to come up on this
                // side (at the face's end the only one it has), while this advance eases that
                // bend. Either way only this support's own bend counts, at the drag's speed
                // (held as in a bowl when relieving, below, so that the lags do not carry its
                // own joint onto the stop).
                // Dragging a dragger (one that stalled at full opening), this support's own joint
                // may lock too: only a joint locked on both sides of the inner dragger passes
                // this support's push on to the stall (docs/control.md, "Dragging a stalled
                // pair"); the load limit still holds it.
                f = f.min(at_drag_speed);
                if self.dragging[i] && n.dragging {
                    0.0
                } else {
                    own_deepened
                }
            } else {
                f = f.min(ramp_down(behind, p.sync_slow_s, p.sync_hold_s));
                n.bend_rad.unwrap_or(0.0).max(own_deepened)
            };
            let share = deepened / geometry.free_angle_rad;
            let bend_factor = if going_around || relieving {
                ramp_down(share, AROUND_SLOW_AT, AROUND_HOLD_AT)
            } else {
                ramp_down(share, p.slow_at, p.hold_at)
            };
            if gone_around {
                // Into the bend around it at the drag's speed, so that the lags do not carry
                // the joint onto its stop; held there, this support yields in turn.
                if share > AROUND_SLOW_SHARE {
                    f = f.min(at_drag_speed);
                }
                yielding |= bend_factor < 1.0;
            }
            f = f.min(bend_factor);
        }
        (f, yielding)
    }
}
