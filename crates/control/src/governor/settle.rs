//! Past the plan's end after a push shaped by a stall beside it: the support keeps its loop
//! closed until its ram stands at the plan's end (docs/control.md, "A push beside a drag ends
//! at the plan's end").

use super::Governor;

/// A support whose push was shaped by a stall beside it keeps its loop closed past the plan's
/// end until its ram is this close to the plan's end, m: the tracking error of a healthy
/// support at rest (docs/control.md, "Dragging a stalled neighbour")...
pub(super) const SETTLED_WITHIN_M: f64 = 1e-4;

/// ...or for at most this long past the plan's end, s: a ram that cannot close the gap (its
/// neighbour left behind at the stop) rests as any other would.
const SETTLE_AT_MOST_S: f64 = 10.0;

impl Governor {
    /// Past the plan's end, after a push shaped by a stall: true while the ram is still short
    /// of the plan's end (it was held behind its reference by the drag or the bend when the
    /// plan time ran out, and would rest there, leaving the stalled pan short too); false, and
    /// done, once it is there or after [`SETTLE_AT_MOST_S`]. A push without a stall beside it
    /// never settles here, so every healthy face is as before.
    pub(super) fn settle(&mut self, t_s: f64, own_position_m: f64) -> bool {
        if !self.beside_a_stall {
            return false;
        }
        let (Some(end_s), Some(end_m)) = (self.plan.end_s(), self.plan.final_position_m()) else {
            return false;
        };
        if self.plan_time_s <= end_s {
            return false;
        }
        let short = (end_m - own_position_m).abs() > SETTLED_WITHIN_M;
        if short && t_s - self.delay_s - end_s < SETTLE_AT_MOST_S && !self.stopped {
            true
        } else {
            self.beside_a_stall = false;
            false
        }
    }
}
