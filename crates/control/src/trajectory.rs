//! Desired trajectories y_d(t) with analytic derivatives up to the third (the backstepping law
//! needs ẏ_d, ÿ_d and y⃛_d through α̇1 and α̇2).

use serde::{Deserialize, Serialize};

/// y_d and its first three time derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    pub position_m: f64,
    pub velocity_mps: f64,
    pub acceleration_mps2: f64,
    pub jerk_mps3: f64,
}

impl Reference {
    pub fn derivatives(&self) -> [f64; 4] {
        [
            self.position_m,
            self.velocity_mps,
            self.acceleration_mps2,
            self.jerk_mps3,
        ]
    }
}

/// A desired trajectory. (Externally tagged in serde: it is part of the controller state that
/// checkpoints encode with bincode, which cannot read internally tagged enums.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Trajectory {
    /// Section 4.1: y_d = A sin(ωt)(1 − exp(−c t²)); always active.
    Sine {
        amplitude_m: f64,
        omega_rad_s: f64,
        ramp_per_s2: f64,
    },
    /// A smooth push of `stroke_m` from `origin_m`, starting at `start_s` and lasting
    /// `duration_s`, along the septic smootherstep 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (speed,
    /// acceleration and jerk all zero at both ends). Active only during the push.
    Push {
        origin_m: f64,
        stroke_m: f64,
        start_s: f64,
        duration_s: f64,
    },
    /// A constant-speed push of `stroke_m` from `origin_m`, starting at `start_s` and lasting
    /// `duration_s`: a trapezoidal speed that rises at a constant acceleration over `ramp_s`,
    /// cruises at stroke/(duration − ramp), and falls over the last `ramp_s` to rest at the
    /// stroke (0 < `ramp_s` ≤ `duration_s`/2; at the half the cruise is gone and the speed is a
    /// triangle). Build it from an acceleration with [`Trajectory::trapezoid`]. Active only
    /// during the push, as `Push`.
    ///
    /// The speed has corners, so the acceleration steps (±a at the start and end of each ramp)
    /// and the jerk is a Dirac impulse there, zero everywhere else. No sample can carry an
    /// impulse: `jerk_mps3` is 0 throughout, and the pieces are closed on the left (at a corner
    /// the sample is the piece that begins there; at the end, rest). So PI sees a position with
    /// a kinked slope; the backstepping law, whose α2 holds ÿ_d through α̇1, sees its
    /// acceleration step and so steps its command for one tick at each corner, never the
    /// impulse; the governor's time-warp chains the plan's ÿ_d and y⃛_d = 0 as for any plan.
    /// (Appended last so that checkpoints holding a `Sine` or `Push` keep their encoding.)
    Trapezoid {
        origin_m: f64,
        stroke_m: f64,
        start_s: f64,
        duration_s: f64,
        ramp_s: f64,
    },
}

/// The ramp time of a trapezoidal push of `stroke_m` in `duration_s` at an acceleration of
/// `accel_mps2`, s: the root t_r ≤ T/2 of a·t_r·(T − t_r) = |S| (the ramps' and the cruise's
/// distances sum to the stroke). None when no such push exists: a non-finite or non-positive
/// acceleration or duration, or an acceleration below the triangle's 4|S|/T², which cannot
/// cover the stroke in the time. A zero stroke has no ramp to speak of: T/2.
pub fn trapezoid_ramp_s(stroke_m: f64, duration_s: f64, accel_mps2: f64) -> Option<f64> {
    let (s, t, a) = (stroke_m.abs(), duration_s, accel_mps2);
    if !(s.is_finite() && t.is_finite() && t > 0.0 && a.is_finite() && a > 0.0) {
        return None;
    }
    if s == 0.0 {
        return Some(0.5 * t);
    }
    // D = T² − 4|S|/a. A D below zero by a rounding is the triangle itself (a = 4|S|/T²
    // typed in decimal); anything further below is too slow.
    let d = t * t - 4.0 * s / a;
    if d < -1e-12 * t * t {
        return None;
    }
    // t_r = (T − √D)/2, written as 2|S|/(a(T + √D)) so a steep ramp does not cancel.
    let ramp_s = 2.0 * s / (a * (t + d.max(0.0).sqrt()));
    Some(ramp_s.min(0.5 * t))
}

impl Trajectory {
    /// The paper's Section 4.1 trajectory: 0.2 sin(0.125πt)(1 − exp(−0.01t²)) m.
    pub fn paper_sine() -> Self {
        Self::Sine {
            amplitude_m: 0.2,
            omega_rad_s: 0.125 * std::f64::consts::PI,
            ramp_per_s2: 0.01,
        }
    }

    /// A trapezoidal push (see [`Trajectory::Trapezoid`]) at `accel_mps2`; None where
    /// [`trapezoid_ramp_s`] finds none.
    pub fn trapezoid(
        origin_m: f64,
        stroke_m: f64,
        start_s: f64,
        duration_s: f64,
        accel_mps2: f64,
    ) -> Option<Self> {
        let ramp_s = trapezoid_ramp_s(stroke_m, duration_s, accel_mps2)?;
        Some(Self::Trapezoid {
            origin_m,
            stroke_m,
            start_s,
            duration_s,
            ramp_s,
        })
    }

    /// A push's (origin, stroke, start, duration), whatever its profile; None for the sine.
    #[inline]
    fn push_span(&self) -> Option<(f64, f64, f64, f64)> {
        match *self {
            Self::Sine { .. } => None,
            Self::Push {
                origin_m,
                stroke_m,
                start_s,
                duration_s,
            }
            | Self::Trapezoid {
                origin_m,
                stroke_m,
                start_s,
                duration_s,
                ..
            } => Some((origin_m, stroke_m, start_s, duration_s)),
        }
    }

    pub fn sample(&self, t_s: f64) -> Reference {
        match *self {
            Self::Sine {
                amplitude_m: a,
                omega_rad_s: w,
                ramp_per_s2: c,
            } => {
                let (s, co) = (w * t_s).sin_cos();
                let f = [s, w * co, -w * w * s, -w * w * w * co];
                let e = (-c * t_s * t_s).exp();
                let g = [
                    1.0 - e,
                    2.0 * c * t_s * e,
                    (2.0 * c - 4.0 * c * c * t_s * t_s) * e,
                    (-12.0 * c * c * t_s + 8.0 * c * c * c * t_s * t_s * t_s) * e,
                ];
                Reference {
                    position_m: a * f[0] * g[0],
                    velocity_mps: a * (f[1] * g[0] + f[0] * g[1]),
                    acceleration_mps2: a * (f[2] * g[0] + 2.0 * f[1] * g[1] + f[0] * g[2]),
                    jerk_mps3: a
                        * (f[3] * g[0] + 3.0 * f[2] * g[1] + 3.0 * f[1] * g[2] + f[0] * g[3]),
                }
            }
            Self::Push {
                origin_m,
                stroke_m,
                start_s,
                duration_s,
            } => {
                let tau = ((t_s - start_s) / duration_s).clamp(0.0, 1.0);
                let (t2, t3) = (tau * tau, tau * tau * tau);
                let t4 = t2 * t2;
                let p = t4 * (35.0 - 84.0 * tau + 70.0 * t2 - 20.0 * t3);
                let dp = 140.0 * t3 * (1.0 - tau).powi(3);
                let d2p = 420.0 * t2 * (1.0 - tau).powi(2) * (1.0 - 2.0 * tau);
                let d3p = 840.0 * tau * (1.0 - tau) * (1.0 - 5.0 * tau + 5.0 * t2);
                let (s, d) = (stroke_m, duration_s);
                Reference {
                    position_m: origin_m + s * p,
                    velocity_mps: s * dp / d,
                    acceleration_mps2: s * d2p / (d * d),
                    jerk_mps3: s * d3p / (d * d * d),
                }
            }
            Self::Trapezoid {
                origin_m,
                stroke_m,
                start_s,
                duration_s,
                ramp_s,
            } => {
                let tau = t_s - start_s;
                if !(tau >= 0.0 && tau < duration_s) {
                    // At rest before the push and from its end on (at the stroke exactly).
                    let done = if tau >= duration_s { stroke_m } else { 0.0 };
                    return Reference {
                        position_m: origin_m + done,
                        ..Reference::default()
                    };
                }
                let speed = stroke_m / (duration_s - ramp_s);
                let accel = speed / ramp_s;
                let (x, v, a) = if tau < ramp_s {
                    (0.5 * accel * tau * tau, accel * tau, accel)
                } else if tau < duration_s - ramp_s {
                    (speed * (tau - 0.5 * ramp_s), speed, 0.0)
                } else {
                    let left = duration_s - tau;
                    (stroke_m - 0.5 * accel * left * left, accel * left, -accel)
                };
                Reference {
                    position_m: origin_m + x,
                    velocity_mps: v,
                    acceleration_mps2: a,
                    jerk_mps3: 0.0,
                }
            }
        }
    }

    /// The planned position at `t_s`, m: `sample(t_s).position_m` to the bit, without the
    /// derivatives (a face's recorder asks it of every support every tick, and most of them
    /// are before or after their push).
    #[inline]
    pub fn position_m(&self, t_s: f64) -> f64 {
        match *self {
            Self::Push {
                origin_m,
                stroke_m,
                start_s,
                duration_s,
            } => {
                // Before and after the push without the division: x ≤ 0 gives τ = 0 and
                // x ≥ d gives x/d ≥ 1 (a correctly rounded quotient is monotone), so τ = 1;
                // p(0) = 0 and p(1) = 1 as the polynomial gives them.
                let x = t_s - start_s;
                let tau = if x <= 0.0 {
                    return origin_m + stroke_m * 0.0;
                } else if x >= duration_s {
                    return origin_m + stroke_m * 1.0;
                } else {
                    (x / duration_s).clamp(0.0, 1.0)
                };
                let (t2, t3) = (tau * tau, tau * tau * tau);
                let t4 = t2 * t2;
                origin_m + stroke_m * (t4 * (35.0 - 84.0 * tau + 70.0 * t2 - 20.0 * t3))
            }
            Self::Sine { .. } | Self::Trapezoid { .. } => self.sample(t_s).position_m,
        }
    }

    /// Whether the support is pushing at `t_s` (the activity flag of the cooperative law).
    #[inline]
    pub fn is_active(&self, t_s: f64) -> bool {
        self.push_span()
            .is_none_or(|(_, _, start_s, duration_s)| t_s >= start_s && t_s <= start_s + duration_s)
    }

    /// The plan time at which the planned position is `position_m`, for a support found there
    /// at `t_s` (after a restart or a sensor's return): on a push, the time along it (bisection
    /// of the monotone profile); before the push has moved the rod, the push's start (or `t_s`
    /// if that is still ahead); past its end, the later of the end and `t_s`. A sine has no
    /// such time: `t_s`.
    pub fn time_at_position(&self, position_m: f64, t_s: f64) -> f64 {
        let Some((origin_m, stroke_m, start_s, duration_s)) = self.push_span() else {
            return t_s;
        };
        let share = if stroke_m == 0.0 {
            1.0
        } else {
            ((position_m - origin_m) / stroke_m).clamp(0.0, 1.0)
        };
        if share <= 0.0 {
            return t_s.min(start_s);
        }
        if share >= 1.0 {
            return t_s.max(start_s + duration_s);
        }
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let at = self.sample(start_s + mid * duration_s).position_m;
            if (at - origin_m) / stroke_m < share {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        start_s + 0.5 * (lo + hi) * duration_s
    }

    /// The position held after the trajectory ends (None if it never ends).
    #[inline]
    pub fn final_position_m(&self) -> Option<f64> {
        self.push_span()
            .map(|(origin_m, stroke_m, ..)| origin_m + stroke_m)
    }

    /// When the push ends, s (None if it never ends).
    pub fn end_s(&self) -> Option<f64> {
        self.push_span()
            .map(|(_, _, start_s, duration_s)| start_s + duration_s)
    }

    /// The window over which tracking errors are scored: the push plus `settle_s` (docs/control.md),
    /// or the whole run.
    pub fn error_window_s(&self, settle_s: f64) -> (f64, f64) {
        match (self.push_span(), self.end_s()) {
            (Some((_, _, start_s, _)), Some(end_s)) => (start_s, end_s + settle_s),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_position_alone_is_the_samples_to_the_bit() {
        let plans = [
            Trajectory::Push {
                origin_m: -0.4,
                stroke_m: 0.8,
                start_s: 5.0,
                duration_s: 190.0,
            },
            Trajectory::Push {
                origin_m: 0.3,
                stroke_m: -0.7,
                start_s: 0.0,
                duration_s: 3.3,
            },
            Trajectory::Sine {
                amplitude_m: 0.05,
                omega_rad_s: 1.3,
                ramp_per_s2: 0.4,
            },
        ];
        for plan in plans {
            for k in 0..40_000 {
                let t = -1.0 + k as f64 * 0.0051;
                assert_eq!(
                    plan.position_m(t).to_bits(),
                    plan.sample(t).position_m.to_bits(),
                    "{plan:?} at {t}"
                );
            }
        }
    }

    fn check_derivatives(traj: Trajectory, times: &[f64]) {
        let h = 1e-5;
        for &t in times {
            let (a, b) = (
                traj.sample(t - h).derivatives(),
                traj.sample(t + h).derivatives(),
            );
            let mid = traj.sample(t).derivatives();
            for i in 0..3 {
                let fd = (b[i] - a[i]) / (2.0 * h);
                assert!(
                    (fd - mid[i + 1]).abs() < 1e-5 * mid[i + 1].abs().max(1e-2),
                    "{traj:?} t {t} d{} fd {fd} vs {}",
                    i + 1,
                    mid[i + 1]
                );
            }
        }
    }

    #[test]
    fn the_time_at_a_position_inverts_a_push() {
        let push = Trajectory::Push {
            origin_m: -0.4,
            stroke_m: 0.8,
            start_s: 10.0,
            duration_s: 200.0,
        };
        for t in [10.5, 50.0, 110.0, 209.0] {
            let y = push.sample(t).position_m;
            assert!((push.time_at_position(y, 500.0) - t).abs() < 1e-6, "t {t}");
        }
        assert_eq!(
            push.time_at_position(-0.4, 5.0),
            5.0,
            "not started, not yet due"
        );
        assert_eq!(push.time_at_position(-0.41, 50.0), 10.0, "not started, due");
        assert_eq!(push.time_at_position(0.4, 300.0), 300.0, "done");
        assert_eq!(push.time_at_position(0.45, 100.0), 210.0, "done early");
    }

    #[test]
    fn sine_derivatives_are_consistent() {
        check_derivatives(Trajectory::paper_sine(), &[0.3, 5.0, 11.7, 23.5, 39.0]);
    }

    #[test]
    fn push_derivatives_are_consistent_and_it_ends_at_rest() {
        let push = Trajectory::Push {
            origin_m: 0.01,
            stroke_m: 0.1,
            start_s: 1.0,
            duration_s: 4.0,
        };
        check_derivatives(push, &[1.2, 2.0, 3.0, 4.5, 4.99]);
        let end = push.sample(5.0);
        assert!((end.position_m - 0.11).abs() < 1e-15);
        assert_eq!(
            (end.velocity_mps, end.acceleration_mps2, end.jerk_mps3),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(push.sample(0.0).position_m, 0.01);
        assert!(!push.is_active(0.99) && push.is_active(1.0) && !push.is_active(5.01));
    }

    /// 100 mm in 4 s at 0.1 m/s²: ramps of 0.268 s, cruise at 26.8 mm/s.
    fn trapezoid() -> Trajectory {
        Trajectory::trapezoid(0.01, 0.1, 1.0, 4.0, 0.1).expect("feasible")
    }

    #[test]
    fn the_ramp_solves_the_stroke() {
        let Trajectory::Trapezoid { ramp_s, .. } = trapezoid() else {
            panic!("a trapezoid");
        };
        // a·t_r·(T − t_r) = S.
        assert!(
            (0.1 * ramp_s * (4.0 - ramp_s) - 0.1).abs() < 1e-15,
            "{ramp_s}"
        );
        // A steep ramp keeps its digits (no cancellation in T − √D).
        let steep = trapezoid_ramp_s(0.1, 4.0, 1e6).expect("feasible");
        assert!(
            (1e6 * steep * (4.0 - steep) / 0.1 - 1.0).abs() < 1e-12,
            "{steep}"
        );
        // A retraction ramps as its mirror.
        assert_eq!(trapezoid_ramp_s(-0.1, 4.0, 0.1), Some(ramp_s));
    }

    #[test]
    fn a_trapezoid_is_continuous_reaches_the_stroke_and_cruises_at_constant_speed() {
        let push = trapezoid();
        let Trajectory::Trapezoid { ramp_s, .. } = push else {
            panic!("a trapezoid");
        };
        let cruise = 0.1 / (4.0 - ramp_s);
        // Both sides of every corner: position and speed continuous.
        for corner in [1.0, 1.0 + ramp_s, 5.0 - ramp_s, 5.0] {
            let (a, b) = (push.sample(corner - 1e-12), push.sample(corner));
            assert!((a.position_m - b.position_m).abs() < 1e-12, "y at {corner}");
            assert!(
                (a.velocity_mps - b.velocity_mps).abs() < 1e-9,
                "v at {corner}"
            );
        }
        let end = push.sample(5.0);
        assert_eq!(end.position_m, 0.01 + 0.1, "at the stroke exactly");
        assert_eq!(end, push.sample(7.0), "and held");
        assert_eq!(
            (end.velocity_mps, end.acceleration_mps2, end.jerk_mps3),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(push.sample(0.5), push.sample(0.0), "at rest before");
        assert_eq!(push.sample(0.5).position_m, 0.01);
        for k in 0..=100 {
            let t = 1.0 + ramp_s + (4.0 - 2.0 * ramp_s) * f64::from(k) / 100.0 * 0.999;
            let r = push.sample(t);
            assert!((r.velocity_mps - cruise).abs() < 1e-15, "cruise at {t}");
            assert_eq!((r.acceleration_mps2, r.jerk_mps3), (0.0, 0.0));
        }
        assert!(!push.is_active(0.99) && push.is_active(1.0) && !push.is_active(5.01));
        assert_eq!(push.final_position_m(), Some(0.11));
        assert_eq!(push.error_window_s(1.0), (1.0, 6.0));
    }

    #[test]
    fn trapezoid_derivatives_are_consistent_within_its_pieces() {
        // Away from the corners (1, 1.268, 4.732 and 5 s), where the acceleration steps.
        check_derivatives(trapezoid(), &[1.1, 1.2, 2.0, 3.0, 4.5, 4.8, 4.99]);
        let triangle = Trajectory::trapezoid(0.0, 0.1, 0.0, 4.0, 0.025).expect("the triangle");
        check_derivatives(triangle, &[0.5, 1.9, 2.1, 3.5]);
    }

    #[test]
    fn the_slowest_acceleration_is_the_triangle_and_below_it_there_is_none() {
        // 4|S|/T² = 0.025 m/s² for 100 mm in 4 s: the speed peaks at mid-push, 50 mm/s.
        let triangle = Trajectory::trapezoid(0.0, 0.1, 0.0, 4.0, 0.025).expect("the triangle");
        let Trajectory::Trapezoid { ramp_s, .. } = triangle else {
            panic!("a trapezoid");
        };
        assert!((ramp_s - 2.0).abs() < 1e-6, "{ramp_s}");
        assert!((triangle.sample(2.0).velocity_mps - 0.05).abs() < 1e-6);
        assert!((triangle.sample(4.0 - 1e-12).position_m - 0.1).abs() < 1e-12);
        assert_eq!(trapezoid_ramp_s(0.1, 4.0, 0.0249), None, "too slow");
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(trapezoid_ramp_s(0.1, 4.0, bad), None, "{bad}");
        }
        assert_eq!(trapezoid_ramp_s(0.1, 0.0, 0.1), None, "no time");
        assert_eq!(trapezoid_ramp_s(0.0, 4.0, 0.1), Some(2.0), "no stroke");
    }

    #[test]
    fn the_time_at_a_position_inverts_a_trapezoid() {
        let push = trapezoid();
        for t in [1.1, 1.25, 3.0, 4.9] {
            let y = push.sample(t).position_m;
            assert!((push.time_at_position(y, 500.0) - t).abs() < 1e-6, "t {t}");
        }
        assert_eq!(push.time_at_position(0.12, 3.0), 5.0, "done early");
    }
}
