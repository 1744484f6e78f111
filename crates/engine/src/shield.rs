//! A support's own side of many shears: the pass it is in, its shield's base as it reckons it
//! from its own strokes, and the advance after its push (lower, pull, set).
//!
//! The support measures only its ram's stroke y. It keeps its base b̂ and works in pan
//! coordinates, p̂ = b̂ + y, so that its plan, its governor and what it publishes are the pan
//! line's. When a pull ends, b̂ grows by the stroke the pull took in: the shield came up that
//! far under its held pan. So b̂ carries the sensor's error of two readings per pass, no more.
//!
//! Each pass p begins at p·T (T: the pass period). The push's target is, by alignment mode
//! (docs/shears.md, "Alignment"):
//! ```text
//! none        p̂* = b̂ + y₀ + W                     (a full web to the target stroke)
//! offsets     p̂* = b̂ + y₀ + W + c_j               (c_j from the face computer)
//! neighbours  p̂* = p̂ + W + clamp(g (p̄ − p̂))      (p̄: mean of own and neighbours' p̂)
//! ```
//! with y₀ = `start.position_m` (the stroke a full pull returns to) and W the web; every correction within ±c_max, and
//! the stroke within the ram's travel.

use control::{NeighbourEstimate, Trajectory};
use scenario::ValidConfig;
use scenario::config::{AdvanceConfig, AlignmentConfig, AlignmentMode, ShearerPlan};
use serde::{Deserialize, Serialize};

/// A stroke that fell by less than this made no progress, m: a stroke sensor's resolution
/// (the installed sensor's 1 mm quantum).
const PROGRESS_M: f64 = 1e-3;
/// How far inside its travel a target stroke stays, m. Assumed: a ram is not driven onto its
/// end stop.
const TRAVEL_MARGIN_M: f64 = 5e-3;

/// What a support knows of the shears from its config.
#[derive(Debug, Clone, PartialEq)]
pub struct ShieldRule {
    support: usize,
    supports: usize,
    plan: ShearerPlan,
    passes: u32,
    period_s: f64,
    /// When a pass's pushes are over and its advances must begin, from the pass's start, s.
    advance_by_s: f64,
    advance: AdvanceConfig,
    alignment: AlignmentConfig,
    /// y₀ and the ram's travel, m.
    start_stroke_m: f64,
    half_stroke_m: f64,
    pull_command_v: f64,
}

impl ShieldRule {
    /// Support j's rule on a face with `[advance]` (None without).
    pub fn of(config: &ValidConfig, support: usize) -> Option<Self> {
        let advance = config.advance.clone()?;
        let plan = config.shearer()?;
        let n = config.face.supports;
        Some(Self {
            support,
            supports: n,
            plan,
            passes: plan.passes,
            period_s: config.pass_period_s()?,
            advance_by_s: plan.natural_duration_s(n),
            advance,
            alignment: config.alignment.unwrap_or_default(),
            start_stroke_m: config.start.position_m,
            half_stroke_m: config.cylinder.half_stroke_m,
            pull_command_v: -config.command_limit_v(),
        })
    }

    /// The plan of pass p from pan `origin_m` to `target_m`.
    pub fn push(&self, pass: u32, origin_m: f64, target_m: f64) -> Trajectory {
        self.plan.pass_push(
            pass,
            self.support,
            self.supports,
            self.period_s,
            origin_m,
            target_m - origin_m,
        )
    }

    /// When pass p begins, s.
    pub fn pass_start_s(&self, pass: u32) -> f64 {
        f64::from(pass) * self.period_s
    }

    /// The pan pass p's push aims at, from the base and pan as the support reckons them, the
    /// face computer's correction, and the neighbours' pans.
    pub fn target_m(
        &self,
        base_m: f64,
        pan_m: f64,
        correction_m: f64,
        neighbours: &[Option<NeighbourEstimate>; 2],
    ) -> f64 {
        let a = &self.alignment;
        let web = self.plan.web_m;
        let limit = a.max_correction_m;
        let target = match a.mode {
            AlignmentMode::None => base_m + self.start_stroke_m + web,
            AlignmentMode::Offsets => {
                base_m + self.start_stroke_m + web + correction_m.clamp(-limit, limit)
            }
            AlignmentMode::Neighbours => {
                let (sum, count) = neighbours
                    .iter()
                    .flatten()
                    .map(|n| n.estimate.z[0])
                    .filter(|p| p.is_finite())
                    .fold((pan_m, 1.0), |(s, c), p| (s + p, c + 1.0));
                let pull = (a.gain * (sum / count - pan_m)).clamp(-limit, limit);
                pan_m + web + pull
            }
        };
        // A stroke within the ram's travel.
        target.min(base_m + self.half_stroke_m - TRAVEL_MARGIN_M)
    }
}

/// Where the advance stands.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum AdvancePhase {
    /// The pass's push (or waiting for it).
    Pushing,
    /// The push is done; the pan settles before the shield lowers.
    Settling { until_s: f64 },
    /// Lowering the legs, the ram still.
    Lowering { until_s: f64, from_stroke_m: f64 },
    /// The ram pulls the shield up to its pan.
    Pulling {
        from_stroke_m: f64,
        best_stroke_m: f64,
        best_at_s: f64,
    },
    /// The legs set again.
    Setting { until_s: f64 },
    /// Set behind its pan until the next pass.
    Set,
}

/// A support's state in the shears (saved in its checkpoint).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShieldCycle {
    pub pass: u32,
    /// b̂, m.
    pub base_m: f64,
    pub phase: AdvancePhase,
}

/// What the cycle asks of the support this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CycleStep {
    /// Push (or hold) with the controller, as a support without shields.
    Control,
    /// The advance drives the valve: this command, with the shield lowered or not.
    Advance { command_v: f64, lowered: bool },
    /// The shield has just set: the controller takes over at its pan.
    TakeOver,
}

impl ShieldCycle {
    /// Pass 0's push from a straight base line at 0.
    pub fn new() -> Self {
        Self {
            pass: 0,
            base_m: 0.0,
            phase: AdvancePhase::Pushing,
        }
    }

    /// The pan at stroke `stroke_m`, as the support reckons it, m. While the shield is
    /// lowered the pan stands where the pull began.
    pub fn pan_m(&self, stroke_m: f64) -> f64 {
        match self.phase {
            AdvancePhase::Lowering { from_stroke_m, .. }
            | AdvancePhase::Pulling { from_stroke_m, .. } => self.base_m + from_stroke_m,
            _ => self.base_m + stroke_m,
        }
    }

    pub fn is_advancing(&self) -> bool {
        !matches!(self.phase, AdvancePhase::Pushing | AdvancePhase::Set)
    }

    /// Pass p + 1 begins: its push is next. The pass of t is the face computer's
    /// (`scenario::config::pass_of`), so that a support never aims with the last pass's
    /// corrections because its clock rounded the other way.
    pub fn next_pass_due(&self, rule: &ShieldRule, t_s: f64) -> bool {
        self.phase == AdvancePhase::Set
            && scenario::config::pass_of(t_s, rule.period_s, rule.passes) > self.pass
    }

    /// Back after a restart: a pull's no-progress clock starts again, for the plant held the
    /// valve centred while the support was away (the ram did not stall; nobody drove it).
    pub fn rejoin(&mut self, t_s: f64) {
        if let AdvancePhase::Pulling { best_at_s, .. } = &mut self.phase {
            *best_at_s = t_s;
        }
    }

    /// Whether `other` is another phase or pass (not the same phase further on), which is
    /// what a checkpoint must keep at once.
    pub fn changed_from(&self, other: &Self) -> bool {
        self.pass != other.pass
            || std::mem::discriminant(&self.phase) != std::mem::discriminant(&other.phase)
    }

    pub fn begin_pass(&mut self) {
        self.pass += 1;
        self.phase = AdvancePhase::Pushing;
    }

    /// The push is over (`push_done`), or the pass's time for pushes is (a ram that cannot
    /// finish advances all the same): settle, then lower.
    pub fn maybe_finish_push(&mut self, rule: &ShieldRule, t_s: f64, push_done: bool) {
        let late = t_s >= rule.pass_start_s(self.pass) + rule.advance_by_s;
        if self.phase == AdvancePhase::Pushing && (push_done || late) {
            self.phase = AdvancePhase::Settling {
                until_s: t_s + rule.advance.start_after_s,
            };
        }
    }

    /// One tick of the advance at stroke `stroke_m` (NaN: no reading).
    pub fn step(&mut self, rule: &ShieldRule, t_s: f64, stroke_m: f64) -> CycleStep {
        let a = &rule.advance;
        let read = stroke_m.is_finite();
        match self.phase {
            AdvancePhase::Pushing | AdvancePhase::Set => return CycleStep::Control,
            AdvancePhase::Settling { until_s } => {
                if t_s < until_s || !read {
                    return CycleStep::Control;
                }
                self.phase = AdvancePhase::Lowering {
                    until_s: t_s + a.lower_s,
                    from_stroke_m: stroke_m,
                };
            }
            AdvancePhase::Lowering {
                until_s,
                from_stroke_m,
            } => {
                if t_s >= until_s {
                    self.phase = AdvancePhase::Pulling {
                        from_stroke_m,
                        best_stroke_m: from_stroke_m,
                        best_at_s: t_s,
                    };
                }
            }
            AdvancePhase::Pulling {
                from_stroke_m,
                best_stroke_m,
                best_at_s,
            } => {
                let (best, at) = if read && stroke_m < best_stroke_m - PROGRESS_M {
                    (stroke_m, t_s)
                } else {
                    (best_stroke_m, best_at_s)
                };
                let closed = read && stroke_m <= rule.start_stroke_m + a.closed_band_m;
                if closed || t_s - at >= a.no_progress_s {
                    // The shield came up by what the ram took in.
                    let end = if read { stroke_m } else { best };
                    self.base_m += from_stroke_m - end;
                    self.phase = AdvancePhase::Setting {
                        until_s: t_s + a.set_s,
                    };
                } else {
                    self.phase = AdvancePhase::Pulling {
                        from_stroke_m,
                        best_stroke_m: best,
                        best_at_s: at,
                    };
                    return CycleStep::Advance {
                        command_v: rule.pull_command_v,
                        lowered: true,
                    };
                }
            }
            AdvancePhase::Setting { until_s } => {
                if t_s >= until_s {
                    self.phase = AdvancePhase::Set;
                    return CycleStep::TakeOver;
                }
            }
        }
        CycleStep::Advance {
            command_v: 0.0,
            lowered: !matches!(self.phase, AdvancePhase::Settling { .. }),
        }
    }
}

impl Default for ShieldCycle {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule() -> ShieldRule {
        let mut c = scenario::presets::longwall();
        c.face.supports = 4;
        if let scenario::config::Schedule::Shearer { passes, .. } = &mut c.schedule {
            *passes = 3;
        }
        c.advance = Some(AdvanceConfig::default());
        ShieldRule::of(&c.validate().expect("valid"), 1).expect("a rule")
    }

    /// The advance settles, lowers, pulls until the floor stops the ram, and sets: the base
    /// grows by the stroke the pull took in, and the pan stands still throughout.
    #[test]
    fn an_advance_lowers_pulls_to_the_floor_and_sets() {
        let r = rule();
        let mut c = ShieldCycle::new();
        let dt = 1e-3;
        let mut t = 100.0;
        c.maybe_finish_push(&r, t, true);
        let mut stroke: f64 = 0.4;
        let (mut lowered_ticks, mut pulled_ticks) = (0, 0);
        let pan = c.pan_m(stroke);
        loop {
            match c.step(&r, t, stroke) {
                CycleStep::Control => assert!(lowered_ticks == 0, "settling, not lowered"),
                CycleStep::Advance { command_v, lowered } => {
                    assert!(lowered);
                    lowered_ticks += 1;
                    if command_v < 0.0 {
                        pulled_ticks += 1;
                        // 20 mm/s, stopped by the floor 4 mm above the start stroke.
                        stroke = (stroke - 0.02 * dt).max(-0.4 + 0.004);
                    }
                    assert!((c.pan_m(stroke) - pan).abs() < 1e-12, "the pan is held");
                }
                CycleStep::TakeOver => break,
            }
            t += dt;
            assert!(t < 200.0, "the advance ends");
        }
        assert_eq!(c.phase, AdvancePhase::Set);
        assert!((c.base_m - (0.8 - 0.004)).abs() < 1e-9, "base {}", c.base_m);
        // 39.8 s of pull, then a second without progress.
        assert!(
            (pulled_ticks as f64 * dt - 40.8).abs() < 0.05,
            "{pulled_ticks}"
        );
        assert!(c.next_pass_due(&r, r.pass_start_s(1)));
        assert!(!c.next_pass_due(&r, r.pass_start_s(1) - 1.0));
    }

    /// A support back from a restart in its pull pulls on: the time it was away (the valve
    /// centred by the plant) is not a pull without progress. Only another phase or pass is a
    /// change its checkpoint must keep at once.
    #[test]
    fn a_pull_resumed_after_an_outage_is_not_taken_for_a_stalled_one() {
        let r = rule();
        let pulling = |best_at_s: f64| ShieldCycle {
            pass: 0,
            base_m: 0.0,
            phase: AdvancePhase::Pulling {
                from_stroke_m: 0.4,
                best_stroke_m: 0.1,
                best_at_s,
            },
        };
        // Restored from a checkpoint of t = 50 s, back at t = 60 s with the ram where it was.
        let mut stale = pulling(50.0);
        let mut back = pulling(50.0);
        back.rejoin(60.0);
        assert!(matches!(
            stale.step(&r, 60.0, 0.1),
            CycleStep::Advance { .. }
        ));
        assert!(
            matches!(stale.phase, AdvancePhase::Setting { .. }),
            "taken as stalled"
        );
        assert!(matches!(
            back.step(&r, 60.0, 0.1),
            CycleStep::Advance { command_v, lowered: true } if command_v < 0.0
        ));
        assert!(
            matches!(back.phase, AdvancePhase::Pulling { .. }),
            "pulls on"
        );

        let further = pulling(60.0);
        assert!(
            !further.changed_from(&pulling(50.0)),
            "the same pull further on"
        );
        assert!(stale.changed_from(&pulling(50.0)), "set");
    }

    /// Each alignment mode's target for the next push.
    #[test]
    fn the_next_push_aims_where_the_alignment_mode_says() {
        let mut r = rule();
        let neighbour = |pan: f64| {
            Some(NeighbourEstimate {
                estimate: control::Estimate {
                    z: [pan, 0.0, 0.0, 0.0],
                    phi_hat: 0.0,
                },
                ..NeighbourEstimate::default()
            })
        };
        let around = [neighbour(0.41), neighbour(0.43)];
        // Base 0.79 (short by 10 mm), the pan at 0.4 with the ram at −0.39.
        let none = r.target_m(0.79, 0.4, 0.02, &around);
        assert!((none - (0.79 - 0.4 + 0.8)).abs() < 1e-12);
        r.alignment.mode = AlignmentMode::Offsets;
        let offsets = r.target_m(0.79, 0.4, 0.2, &around);
        assert!(
            (offsets - (none + 0.05)).abs() < 1e-12,
            "clamped to max_correction_m"
        );
        r.alignment.mode = AlignmentMode::Neighbours;
        let lean = r.target_m(0.79, 0.4, 0.0, &around);
        assert!(
            (lean - (0.4 + 0.8 + 0.0133333333333)).abs() < 1e-9,
            "{lean}"
        );
    }
}
