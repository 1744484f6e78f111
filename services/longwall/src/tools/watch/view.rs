//! What `longwall watch` knows of a running face, built from the measurement slices it sees:
//! each support's row (its reading against its plan, the bend at its node against the free
//! angle, the load the stops put on it, its status), the tick rate, and the recent changes of
//! status as a list of faults. Pure: the wall time comes in with each slice, nothing is drawn
//! here.

use std::collections::VecDeque;

use control::PanGeometry;
use wire::messages::{
    ESTIMATE_ACTIVE, ESTIMATE_DEGRADED, ESTIMATE_DRAGGING, ESTIMATE_HOLDING, ESTIMATE_LEFT_BEHIND,
    ESTIMATE_LOWERED, ESTIMATE_OUT_OF_SERVICE, ESTIMATE_STALLED, ESTIMATE_YIELDING,
};
use wire::{FaceDescription, Measurement};

/// How many status changes the fault list keeps.
const EVENTS_KEPT: usize = 64;
/// The window the tick rate is measured over, s of wall time.
const RATE_WINDOW_S: f64 = 1.0;
/// Silent this long (face time) a support counts as lost rather than restarting: longer than
/// any restart the supervisor's back-off allows (`runtime.restart_backoff_max_ms`, 5 s, times
/// its five restarts per support).
const LOST_AFTER_S: f64 = 30.0;

/// A support's state as the watch names it, from what the plant holds of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The plant has no estimate from it yet.
    Joining,
    /// Between pushes.
    Idle,
    Pushing,
    /// Held by the governor for a neighbour or a bend.
    Held,
    /// Held by the bend around a support that is gone around.
    Yielding,
    /// Its shield is lowered for its advance.
    Advancing,
    /// Dragging a stalled neighbour.
    Dragging,
    /// Its ram makes no progress at full opening.
    Stalled,
    /// Stalled and not freed in time: the face goes around it.
    LeftBehind,
    /// A sensor fault: it holds its ram.
    Degraded,
    /// Its controller failed: taken out of service for the run.
    OutOfService,
    /// It answered the tick before last, not the last one (a deadline missed).
    Late,
    /// Silent for ticks: its process died and the supervisor is restarting it.
    Restarting,
    /// Silent longer than any restart takes.
    Lost,
}

impl Status {
    pub fn label(self) -> &'static str {
        match self {
            Status::Joining => "joining",
            Status::Idle => "idle",
            Status::Pushing => "pushing",
            Status::Held => "held",
            Status::Yielding => "yielding",
            Status::Advancing => "advancing",
            Status::Dragging => "dragging",
            Status::Stalled => "STALLED",
            Status::LeftBehind => "LEFT BEHIND",
            Status::Degraded => "DEGRADED",
            Status::OutOfService => "OUT OF SERVICE",
            Status::Late => "late",
            Status::Restarting => "RESTARTING",
            Status::Lost => "LOST",
        }
    }

    /// A status an operator must look at.
    pub fn is_alarm(self) -> bool {
        matches!(
            self,
            Status::Stalled
                | Status::LeftBehind
                | Status::Degraded
                | Status::OutOfService
                | Status::Restarting
                | Status::Lost
        )
    }

    fn of(m: &Measurement, dt_s: f64) -> Status {
        let silent_s = f64::from(m.missed_ticks) * dt_s;
        if m.missed_ticks >= 2 {
            return if silent_s > LOST_AFTER_S {
                Status::Lost
            } else {
                Status::Restarting
            };
        }
        let Some(e) = m.previous() else {
            return Status::Joining;
        };
        let has = |flag: u32| e.flags & flag != 0;
        if has(ESTIMATE_OUT_OF_SERVICE) {
            Status::OutOfService
        } else if has(ESTIMATE_DEGRADED) {
            Status::Degraded
        } else if has(ESTIMATE_LEFT_BEHIND) {
            Status::LeftBehind
        } else if has(ESTIMATE_STALLED) {
            Status::Stalled
        } else if m.missed_ticks == 1 {
            Status::Late
        } else if has(ESTIMATE_DRAGGING) {
            Status::Dragging
        } else if has(ESTIMATE_LOWERED) {
            Status::Advancing
        } else if has(ESTIMATE_YIELDING) {
            Status::Yielding
        } else if has(ESTIMATE_HOLDING) {
            Status::Held
        } else if has(ESTIMATE_ACTIVE) {
            Status::Pushing
        } else {
            Status::Idle
        }
    }
}

/// What the face's lockstep block says of a support's process (`wire::LockstepBlock`): how
/// many processes have joined as it, and whether the one holding it is alive. A restart that
/// fell between two of the watch's frames still shows in the count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Process {
    pub joins: u32,
    pub alive: bool,
}

/// One support as the watch shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The sensor's reading, m (NaN: no reading this tick).
    pub position_m: f64,
    /// The plan of the tick its estimate is of, m (NaN: no estimate yet).
    pub planned_m: f64,
    /// The bend at its node as the support estimates it, rad (None at the face's ends or
    /// without both neighbours).
    pub bend_rad: Option<f64>,
    /// The static load of the stops on its node from its own and its neighbours' bends, N
    /// (None without a pan chain).
    pub load_n: Option<f64>,
    pub status: Status,
    pub missed_ticks: u32,
    /// Times its process was restarted (0 without the lockstep block).
    pub restarts: u32,
}

impl Row {
    /// Reading minus plan, m (NaN when either is missing).
    pub fn error_m(&self) -> f64 {
        self.position_m - self.planned_m
    }
}

/// A change of a support's status worth an operator's eye.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub t_s: f64,
    pub support: usize,
    pub text: String,
}

/// The face as the watch last saw it.
#[derive(Debug, Clone)]
pub struct FaceView {
    pub face: String,
    pub description: FaceDescription,
    geometry: Option<PanGeometry>,
    pub rows: Vec<Row>,
    /// The tick and time of the newest slice (None before the first).
    pub tick: Option<u64>,
    pub t_s: f64,
    /// (wall s, tick) of the slices within the rate window.
    recent: VecDeque<(f64, u64)>,
    pub events: VecDeque<Event>,
    /// Ticks the plant ran between the slices the watch saw (it reads the newest slice only:
    /// it never makes the face wait).
    pub ticks_skipped: u64,
    /// Supports seen silent for a tick (a missed deadline) or more, counted once per spell.
    pub late_answers: u64,
    /// The face is over: its last tick came, or its plant is gone.
    pub ended: Option<String>,
}

impl FaceView {
    pub fn new(face: &str, description: FaceDescription) -> Self {
        let geometry = description.chain().map(|c| PanGeometry {
            pan_length_m: c.pan_length_m,
            free_angle_rad: c.free_angle_rad,
            stop_stiffness_n_m_per_rad: c.stop_stiffness_n_m_per_rad,
            drag_limit_n: c.drag_limit_n,
        });
        Self {
            face: face.to_owned(),
            description,
            geometry,
            rows: Vec::new(),
            tick: None,
            t_s: 0.0,
            recent: VecDeque::new(),
            events: VecDeque::new(),
            ticks_skipped: 0,
            late_answers: 0,
            ended: None,
        }
    }

    pub fn supports(&self) -> usize {
        self.description.supports as usize
    }

    /// The free angle, rad, when the face has a pan chain.
    pub fn free_angle_rad(&self) -> Option<f64> {
        self.geometry.map(|g| g.free_angle_rad)
    }

    /// The connectors' rated load, N, if configured.
    pub fn rated_load_n(&self) -> Option<f64> {
        self.description.chain()?.rated_connector_load_n
    }

    /// Take a slice seen at `wall_s` (seconds on any monotonic clock), with the supports'
    /// processes as the lockstep block gives them (empty when the watch cannot read it).
    pub fn update(&mut self, slice: &[Measurement], processes: &[Process], wall_s: f64) {
        let Some(first) = slice.first() else {
            return;
        };
        let tick = first.header.tick;
        if let Some(last) = self.tick {
            if tick <= last {
                return;
            }
            self.ticks_skipped += tick - last - 1;
        }
        let dt_s = self.description.dt_control_s;
        let last_tick = tick + 1 >= self.description.ticks;
        let bends: Vec<Option<f64>> = slice
            .iter()
            .map(|m| m.previous().map(|e| e.bend_rad).filter(|b| b.is_finite()))
            .collect();
        let rows: Vec<Row> = slice
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let around = |i: Option<usize>| i.and_then(|i| bends.get(i).copied().flatten());
                let process = processes.get(j);
                // After the last tick the supports leave: gone then is not dead.
                let dead = process.is_some_and(|p| p.joins > 0 && !p.alive) && !last_tick;
                Row {
                    position_m: m.position_m,
                    planned_m: m.previous().map_or(f64::NAN, |e| e.planned_m),
                    bend_rad: bends[j],
                    load_n: self.geometry.map(|g| {
                        g.node_load_n(around(j.checked_sub(1)), bends[j], around(Some(j + 1)))
                    }),
                    status: if dead {
                        Status::Restarting
                    } else {
                        Status::of(m, dt_s)
                    },
                    missed_ticks: m.missed_ticks,
                    restarts: process.map_or(0, |p| p.joins.saturating_sub(1)),
                }
            })
            .collect();
        self.note_changes(&rows, first.header.t_s);
        self.rows = rows;
        self.tick = Some(tick);
        self.t_s = first.header.t_s;
        self.recent.push_back((wall_s, tick));
        while self
            .recent
            .front()
            .is_some_and(|&(w, _)| wall_s - w > RATE_WINDOW_S)
        {
            self.recent.pop_front();
        }
        if last_tick {
            self.ended = Some(format!("the face ended: its last tick ({tick}) came"));
        }
    }

    /// The plant stopped without its last tick (killed, crashed or stopped early).
    pub fn plant_gone(&mut self) {
        if self.ended.is_none() {
            let at = self.tick.map_or("before its first tick".to_owned(), |t| {
                format!("at tick {t}")
            });
            self.ended = Some(format!("the face's plant is gone ({at})"));
        }
    }

    /// Ticks per second of wall time over the last second, if two slices came in it.
    pub fn ticks_per_s(&self) -> Option<f64> {
        let (&(w0, t0), &(w1, t1)) = (self.recent.front()?, self.recent.back()?);
        (w1 > w0).then(|| (t1 - t0) as f64 / (w1 - w0))
    }

    /// Supports whose status is an alarm now.
    pub fn alarms(&self) -> usize {
        self.rows.iter().filter(|r| r.status.is_alarm()).count()
    }

    /// The worst alarm or the largest |error| decides which support a reader should see
    /// first: the first support in alarm, else the one furthest from its plan.
    pub fn worst_support(&self) -> Option<usize> {
        if let Some(j) = self.rows.iter().position(|r| r.status.is_alarm()) {
            return Some(j);
        }
        self.rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.error_m().is_finite())
            .max_by(|a, b| a.1.error_m().abs().total_cmp(&b.1.error_m().abs()))
            .map(|(j, _)| j)
    }

    fn note_changes(&mut self, rows: &[Row], t_s: f64) {
        for (j, new) in rows.iter().enumerate() {
            let old_row = self.rows.get(j);
            let old = old_row.map_or(Status::Joining, |r| r.status);
            let restarted = old_row.map_or(0, |r| r.restarts) < new.restarts;
            if restarted && old != Status::Restarting && new.status != Status::Restarting {
                // Killed and back between two frames: the count is all that shows it.
                self.late_answers += 1;
                self.events.push_front(Event {
                    t_s,
                    support: j,
                    text: format!("RESTARTED (restart {})", new.restarts),
                });
            }
            if old == new.status {
                continue;
            }
            if new.status == Status::Late || new.status == Status::Restarting && old != Status::Late
            {
                self.late_answers += 1;
            }
            let text = if new.status.is_alarm() {
                match new.status {
                    Status::Restarting => {
                        format!("{} (silent {} ticks)", new.status.label(), new.missed_ticks)
                    }
                    s => s.label().to_owned(),
                }
            } else if old.is_alarm() {
                format!(
                    "{} ended: {}",
                    old.label().to_lowercase(),
                    new.status.label()
                )
            } else {
                continue;
            };
            self.events.push_front(Event {
                t_s,
                support: j,
                text,
            });
            self.events.truncate(EVENTS_KEPT);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::{ChainDescription, Estimate, Header};

    fn description(supports: usize) -> FaceDescription {
        FaceDescription::new(supports, 7, 9, 0.001, 1000).with_chain(ChainDescription {
            pan_length_m: 1.75,
            free_angle_rad: 1f64.to_radians(),
            stop_stiffness_n_m_per_rad: 5e8,
            rated_connector_load_n: Some(2e6),
            drag_limit_n: None,
        })
    }

    fn slice(tick: u64, flags: &[u32], missed: &[u32], bends_deg: &[f64]) -> Vec<Measurement> {
        (0..flags.len())
            .map(|j| {
                let header = Header::new(j, 7, 9, tick, tick as f64 * 0.001);
                let estimate = Estimate {
                    header,
                    z: [0.0; 4],
                    phi_hat: 0.0,
                    command_v: 0.0,
                    planned_m: 0.1,
                    reference_m: 0.1,
                    bend_rad: bends_deg[j].to_radians(),
                    plan_time_s: 0.0,
                    flags: flags[j],
                    reserved: 0,
                };
                Measurement::new(
                    header,
                    0.1 + 0.001 * j as f64,
                    0.0,
                    missed[j],
                    Some(estimate),
                )
            })
            .collect()
    }

    #[test]
    fn statuses_come_from_the_flags_and_the_silence() {
        let mut view = FaceView::new("f", description(4));
        let flags = [ESTIMATE_ACTIVE, ESTIMATE_HOLDING, ESTIMATE_STALLED, 0];
        view.update(&slice(5, &flags, &[0, 0, 0, 3], &[0.0; 4]), &[], 0.0);
        let statuses: Vec<Status> = view.rows.iter().map(|r| r.status).collect();
        assert_eq!(
            statuses,
            [
                Status::Pushing,
                Status::Held,
                Status::Stalled,
                Status::Restarting
            ]
        );
        assert_eq!(view.alarms(), 2);
        assert_eq!(view.worst_support(), Some(2));
        assert!((view.rows[3].error_m() - 0.003).abs() < 1e-12);
    }

    #[test]
    fn a_restart_is_listed_when_it_starts_and_when_it_ends() {
        let mut view = FaceView::new("f", description(3));
        let active = [ESTIMATE_ACTIVE; 3];
        view.update(&slice(1, &active, &[0, 0, 0], &[0.0; 3]), &[], 0.0);
        view.update(&slice(50, &active, &[0, 40, 0], &[0.0; 3]), &[], 0.1);
        view.update(&slice(90, &active, &[0, 0, 0], &[0.0; 3]), &[], 0.2);
        let texts: Vec<(usize, &str)> = view
            .events
            .iter()
            .map(|e| (e.support, e.text.as_str()))
            .collect();
        assert_eq!(
            texts,
            [
                (1, "restarting ended: pushing"),
                (1, "RESTARTING (silent 40 ticks)")
            ]
        );
        assert_eq!(view.late_answers, 1);
        assert_eq!(view.ticks_skipped, 48 + 39);
        assert!((view.ticks_per_s().unwrap_or(0.0) - 445.0).abs() < 1e-9);
    }

    #[test]
    fn the_lockstep_block_shows_a_dead_process_and_a_restart_between_frames() {
        let mut view = FaceView::new("f", description(3));
        let active = [ESTIMATE_ACTIVE; 3];
        let alive = |joins: [u32; 3], dead: usize| -> Vec<Process> {
            (0..3)
                .map(|j| Process {
                    joins: joins[j],
                    alive: j != dead,
                })
                .collect()
        };
        view.update(
            &slice(1, &active, &[0; 3], &[0.0; 3]),
            &alive([1; 3], 9),
            0.0,
        );
        view.update(
            &slice(2, &active, &[0; 3], &[0.0; 3]),
            &alive([1; 3], 0),
            0.1,
        );
        assert_eq!(view.rows[0].status, Status::Restarting);
        // Support 2 died and came back between the frames.
        view.update(
            &slice(3, &active, &[0; 3], &[0.0; 3]),
            &alive([2, 1, 2], 9),
            0.2,
        );
        let texts: Vec<(usize, &str)> = view
            .events
            .iter()
            .map(|e| (e.support, e.text.as_str()))
            .collect();
        assert_eq!(
            texts,
            [
                (2, "RESTARTED (restart 1)"),
                (0, "restarting ended: pushing"),
                (0, "RESTARTING (silent 0 ticks)")
            ]
        );
        assert_eq!(view.rows[2].restarts, 1);
    }

    #[test]
    fn the_load_is_the_chain_law_on_the_published_bends() {
        let mut view = FaceView::new("f", description(3));
        // Only the middle joint is past its stop, by 0.1°: f = 2·k·Δθ/L on its node, −k·Δθ/L
        // on each neighbour's.
        view.update(
            &slice(1, &[ESTIMATE_ACTIVE; 3], &[0; 3], &[0.5, 1.1, 0.5]),
            &[],
            0.0,
        );
        let expected = 2.0 * 5e8 * 0.1f64.to_radians() / 1.75;
        let loads: Vec<f64> = view.rows.iter().map(|r| r.load_n.unwrap_or(0.0)).collect();
        assert!((loads[1] - expected).abs() < 1e-6 * expected);
        assert!((loads[0] + expected / 2.0).abs() < 1e-6 * expected);
    }

    #[test]
    fn the_last_tick_ends_the_view_and_an_old_slice_is_ignored() {
        let mut view = FaceView::new("f", description(2));
        view.update(&slice(998, &[0, 0], &[0, 0], &[0.0; 2]), &[], 0.0);
        view.update(&slice(997, &[0, 0], &[0, 0], &[0.0; 2]), &[], 0.1);
        assert_eq!(view.tick, Some(998));
        assert!(view.ended.is_none());
        view.update(&slice(999, &[0, 0], &[0, 0], &[0.0; 2]), &[], 0.2);
        assert!(view.ended.as_deref().is_some_and(|e| e.contains("999")));
        view.plant_gone();
        assert!(
            view.ended
                .as_deref()
                .is_some_and(|e| e.contains("last tick"))
        );
    }
}
