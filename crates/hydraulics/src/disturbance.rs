//! The paper's disturbances: the load force F_d and the chamber uncertainties Δ1, Δ2 (Section
//! 4.1), each an offset plus one sinusoid, per cylinder.
//!
//! The integrator needs them at every RK4 stage. A [`Phasor`] starts from an exact `sin_cos` at
//! each control tick and rotates by half a substep between stages, so a tick costs one
//! trigonometric call per channel instead of forty.

use serde::{Deserialize, Serialize};

/// `offset + amplitude · sin(omega · t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Waveform {
    pub offset: f64,
    pub amplitude: f64,
    pub omega_rad_s: f64,
    pub phase_rad: f64,
}

impl Waveform {
    pub const ZERO: Self = Self {
        offset: 0.0,
        amplitude: 0.0,
        omega_rad_s: 0.0,
        phase_rad: 0.0,
    };

    pub fn sine(amplitude: f64, omega_rad_s: f64) -> Self {
        Self {
            offset: 0.0,
            amplitude,
            omega_rad_s,
            phase_rad: 0.0,
        }
    }

    pub fn value(&self, t_s: f64) -> f64 {
        self.offset + self.amplitude * (self.omega_rad_s * t_s + self.phase_rad).sin()
    }

    pub fn rate(&self, t_s: f64) -> f64 {
        self.amplitude * self.omega_rad_s * (self.omega_rad_s * t_s + self.phase_rad).cos()
    }

    pub fn is_finite(&self) -> bool {
        self.offset.is_finite()
            && self.amplitude.is_finite()
            && self.omega_rad_s.is_finite()
            && self.phase_rad.is_finite()
    }

    /// Its value and rate at every t ≥ 0, when they are one pair of numbers to the bit: a
    /// wave of no frequency (ω = ±0 makes ω·t a zero of ω's sign for every t ≥ 0, so the
    /// argument is the same number at each). A face's load is steady unless it is made to
    /// vary, and a steady one needs no trigonometry after the first.
    pub fn steady(&self) -> Option<Steady> {
        (self.omega_rad_s == 0.0).then(|| Steady {
            value: self.value(0.0),
            rate: self.rate(0.0),
        })
    }

    /// A phasor at `t_s` that advances by `step_s` per [`Phasor::advance`].
    pub fn phasor(&self, t_s: f64, step_s: f64) -> Phasor {
        let (rot_sin, rot_cos) = (self.omega_rad_s * step_s).sin_cos();
        let mut p = Phasor {
            offset: self.offset,
            amplitude: self.amplitude,
            sin: 0.0,
            cos: 1.0,
            rot_sin,
            rot_cos,
        };
        self.restart(&mut p, t_s);
        p
    }

    /// Move a phasor made by [`Self::phasor`] to `t_s`, keeping its step (one `sin_cos`).
    #[inline]
    pub fn restart(&self, phasor: &mut Phasor, t_s: f64) {
        let (sin, cos) = (self.omega_rad_s * t_s + self.phase_rad).sin_cos();
        phasor.sin = sin;
        phasor.cos = cos;
    }
}

/// A steady [`Waveform`]'s value and rate ([`Waveform::steady`]), for t ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    pub value: f64,
    pub rate: f64,
}

impl Steady {
    /// What `steady` says at `t_s`: the pair for t ≥ 0, None before, where ω·t is a zero of
    /// the other sign and the wave is taken as it is.
    pub fn at(steady: Option<Self>, t_s: f64) -> Option<Self> {
        steady.filter(|_| t_s >= 0.0)
    }
}

/// A [`Waveform`] sampled on a uniform time grid by rotation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Phasor {
    offset: f64,
    amplitude: f64,
    sin: f64,
    cos: f64,
    rot_sin: f64,
    rot_cos: f64,
}

impl Phasor {
    #[inline]
    pub fn value(&self) -> f64 {
        self.offset + self.amplitude * self.sin
    }

    #[inline]
    pub fn advance(&mut self) {
        let sin = self.sin * self.rot_cos + self.cos * self.rot_sin;
        let cos = self.cos * self.rot_cos - self.sin * self.rot_sin;
        self.sin = sin;
        self.cos = cos;
    }
}

/// The three disturbance channels of one cylinder.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderDisturbance {
    /// Load force F_d on the rod (positive pushes it out), N.
    pub force_n: Waveform,
    /// Δ1, cap-chamber modelling uncertainty, Pa/s.
    pub cap_uncertainty_pa_s: Waveform,
    /// Δ2, rod-chamber modelling uncertainty, Pa/s.
    pub rod_uncertainty_pa_s: Waveform,
}

impl CylinderDisturbance {
    /// The three channels, in the order force, Δ1, Δ2.
    pub fn channels(&self) -> [Waveform; 3] {
        [
            self.force_n,
            self.cap_uncertainty_pa_s,
            self.rod_uncertainty_pa_s,
        ]
    }

    /// Section 4.1: F_d = 1000 sin(0.2πt) N, Δ1 = Δ2 = 100 sin(t) Pa/s.
    pub fn paper_sine() -> Self {
        Self {
            force_n: Waveform::sine(1000.0, 0.2 * std::f64::consts::PI),
            cap_uncertainty_pa_s: Waveform::sine(100.0, 1.0),
            rod_uncertainty_pa_s: Waveform::sine(100.0, 1.0),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.force_n.is_finite()
            && self.cap_uncertainty_pa_s.is_finite()
            && self.rod_uncertainty_pa_s.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Waves of no frequency, signed zeros among them: what `steady` and a face that skips
    /// their restarts rely on.
    fn steady_waves() -> Vec<Waveform> {
        let mut waves = Vec::new();
        for omega_rad_s in [0.0, -0.0] {
            for phase_rad in [0.0, -0.0, 0.4, -2.5] {
                for (offset, amplitude) in [(0.0, 0.0), (-0.0, 0.0), (3.0, 1000.0), (0.0, -7.0)] {
                    waves.push(Waveform {
                        offset,
                        amplitude,
                        omega_rad_s,
                        phase_rad,
                    });
                }
            }
        }
        waves
    }

    #[test]
    fn a_steady_wave_has_the_same_value_and_rate_at_every_time_to_the_bit() {
        let times = [0.0, 1e-3, 0.5, 17.25, 1789.499, 1e6];
        for w in steady_waves() {
            let steady = w.steady().expect("no frequency: steady");
            for t in times {
                assert_eq!(steady.value.to_bits(), w.value(t).to_bits(), "{w:?} at {t}");
                assert_eq!(steady.rate.to_bits(), w.rate(t).to_bits(), "{w:?} at {t}");
            }
        }
        assert_eq!(Waveform::sine(1.0, 1e-9).steady(), None);
    }

    #[test]
    fn a_steady_waves_phasor_stands_still_as_it_advances() {
        for w in steady_waves() {
            let made = w.phasor(0.0, 5e-5);
            let mut p = made;
            for k in 1..=20_000u32 {
                p.advance();
                let mut restarted = p;
                w.restart(&mut restarted, f64::from(k) * 5e-5);
                for (a, b) in [(p.sin, restarted.sin), (p.cos, restarted.cos)] {
                    assert_eq!(a.to_bits(), b.to_bits(), "{w:?} after {k} steps");
                }
                assert_eq!(p.value().to_bits(), made.value().to_bits());
            }
        }
    }

    #[test]
    fn phasor_tracks_the_exact_waveform_over_a_tick() {
        let w = Waveform {
            offset: 3.0,
            amplitude: 1000.0,
            omega_rad_s: 0.2 * std::f64::consts::PI,
            phase_rad: 0.4,
        };
        let t0 = 23.517;
        let step = 5e-5;
        let mut p = w.phasor(t0, step);
        for i in 0..=20 {
            let exact = w.value(t0 + f64::from(i) * step);
            assert!(
                (p.value() - exact).abs() < 1e-9,
                "sample {i}: {} vs {exact}",
                p.value()
            );
            p.advance();
        }
    }
}
