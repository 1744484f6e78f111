//! Which neighbours a governor drags, and how it goes around one left behind: the part of
//! the cooperation that only a stall sets off (docs/control.md, "Dragging a stalled
//! neighbour").

use super::params::NeighbourView;

/// Going around a support left behind, the advance slows to the drag speed once the bend it
/// deepens passes this share of the free angle ...
pub(super) const AROUND_SLOW_SHARE: f64 = 0.4;
/// ... slows further from this share, and holds at this one: a bowl of joints held at the free
/// angle itself ends a few hundredths of a degree past it, every joint locked.
pub(super) const AROUND_SLOW_AT: f64 = 0.55;
pub(super) const AROUND_HOLD_AT: f64 = 0.7;

/// What the drag decision needs of the governor that makes it.
pub(super) struct Dragger {
    /// The face may load its chain (a drag limit is set).
    pub drags: bool,
    /// Where the support's own ram is on its plan, s.
    pub ram_plan_time_s: f64,
    pub sync_slow_s: f64,
    pub stale_ticks: u32,
    /// Ticks since each neighbour (previous, next) was last heard.
    pub unheard_ticks: [u32; 2],
}

impl Dragger {
    /// Which neighbours this support drags from now on (docs/control.md, "Dragging a stalled
    /// neighbour"), from which it dragged until now: with a drag limit, one that declares
    /// itself stalled, from then on until it is no longer behind this support on the plan
    /// (dragged level, or freed and caught up), fails, goes unheard or is left behind. A
    /// stalled neighbour that drags one of its own is taken on as well: a dragger that stalls
    /// at full opening passes on all its ram has, and a stalled pair needs two draggers a side
    /// (docs/control.md, "Dragging a stalled pair"); the load limit bounds what the chain of
    /// drags puts on each node.
    pub fn update(
        &self,
        mut dragging: [bool; 2],
        views: &[Option<NeighbourView>; 2],
        exists: [bool; 2],
    ) -> [bool; 2] {
        for i in 0..2 {
            let Some(n) = views[i].filter(|_| exists[i] && self.drags) else {
                dragging[i] = false;
                continue;
            };
            let behind = n.plan_time_s.map_or(0.0, |tau| self.ram_plan_time_s - tau);
            if n.failed || n.to_go_around(true) || self.unheard_ticks[i] >= self.stale_ticks {
                dragging[i] = false;
            } else if n.stalled {
                dragging[i] = true;
            } else if behind <= self.sync_slow_s {
                dragging[i] = false;
            }
        }
        dragging
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stalled neighbour is taken on also when it drags one of its own (a dragger that
    /// stalled at full opening is dragged in turn: the chain of drags a stalled pair needs),
    /// and let go once it is level on the plan, left behind, or unheard.
    #[test]
    fn a_stalled_dragger_is_dragged_in_turn() {
        let dragger = Dragger {
            drags: true,
            ram_plan_time_s: 10.0,
            sync_slow_s: 0.2,
            stale_ticks: 20,
            unheard_ticks: [0, 0],
        };
        let view = |stalled, dragging, left_behind, plan_time_s| NeighbourView {
            stalled,
            dragging,
            left_behind,
            plan_time_s: Some(plan_time_s),
            ..NeighbourView::default()
        };
        let both = [true, true];
        let stalled_dragger = [Some(view(true, true, false, 5.0)), None];
        assert_eq!(
            dragger.update([false; 2], &stalled_dragger, both),
            [true, false]
        );
        // Freed but still behind: the drag goes on; level on the plan: it ends.
        let freed = [Some(view(false, true, false, 5.0)), None];
        assert_eq!(dragger.update([true, false], &freed, both), [true, false]);
        let level = [Some(view(false, true, false, 9.9)), None];
        assert_eq!(dragger.update([true, false], &level, both), [false; 2]);
        let left = [Some(view(true, true, true, 5.0)), None];
        assert_eq!(dragger.update([true, false], &left, both), [false; 2]);
        let unheard = Dragger {
            unheard_ticks: [20, 0],
            ..dragger
        };
        assert_eq!(
            unheard.update([true, false], &stalled_dragger, both),
            [false; 2]
        );
        let no_limit = Dragger {
            drags: false,
            ..dragger
        };
        assert_eq!(
            no_limit.update([false; 2], &stalled_dragger, both),
            [false; 2]
        );
    }
}
