//! The observer of a sensor that is read every few ticks and seen late (a shield's stroke sensor
//! on its bus): NNOC's ẑ1..ẑ3 from held, delayed samples.
//!
//! Why not the differentiator of Eq. (7): its corrections grow with |σ|^(1/2)… |σ|^0 (that is
//! what makes it exact in finite time on a clean signal), so every quantisation step and every
//! noise sample of a coarse sensor kicks ẑ2 and ẑ3 by the full gain, and on a reading held for
//! a period it keeps pulling ẑ1 back to a value the rod has left. Measured on the `longwall`
//! face with 1 mm steps read every 100 ms, its ẑ2 swung between −6 and +14 mm/s on a push at
//! 4 mm/s (docs/control.md, "The sensor as installed").
//!
//! This observer is multi-rate and linear in the innovation, on the chain ẑ1' = ẑ2, ẑ2' = ẑ3,
//! ẑ3' = 0 (a constant-acceleration model):
//! - between samples it predicts, every tick, along the chain (no correction: a held reading
//!   says nothing new);
//! - on the tick a sample arrives (taken `latency` ticks earlier) it compares the sample with
//!   what it had predicted for that tick, corrects the state of that tick by K·σ, and carries the
//!   correction forward to now through the chain (exact: the chain is linear), so ẑ1 estimates
//!   the rod now, not the rod the sensor saw;
//! - K places the three poles of the sampled error dynamics at e^(−ω·T), T the sensor's period
//!   (Ackermann's formula on the chain sampled at T).
//!
//! Two states of the differentiator are left out, each measured on the `longwall` face (40
//! supports, the governor; docs/control.md, "The sensor as installed"):
//! - the jerk ẑ4 (reported as 0): a fourth state fitted a cubic through four noisy samples and
//!   extrapolated it; on a still rod read in 1 mm steps every 100 ms it put ẑ1 3.9 mm off the
//!   rod (2.2 mm with three), and with σ = 1 mm the face's mean Ae was 77 mm against 0.46 mm;
//! - the known input g1·u, not injected: the face ram is a flow-controlled integrator, so with
//!   its valve open at a steady speed its jerk is zero while g1·u is hundreds of m/s³; a
//!   prediction through g1·u over a 100 ms hold is off by g1·u·T³/6, 0.1 m at 10 V, and sent the
//!   loop into a ±10 V limit cycle. Read every tick, the differentiator corrects that error
//!   within the tick; here a whole period has to pass.

use std::collections::VecDeque;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// When a support's sensor takes its samples and when it sees them, in control ticks (the
/// plant's `hydraulics::sensor` samples at the ticks that are multiples of the period).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorTiming {
    pub period_ticks: u64,
    pub latency_ticks: u64,
}

impl SensorTiming {
    /// The timing of a sensor of `period_s` and `latency_s` on a loop of `dt_s` (validation has
    /// made both whole ticks).
    pub fn of(period_s: f64, latency_s: f64, dt_s: f64) -> Self {
        let ticks = |s: f64| (s / dt_s).round().max(0.0) as u64;
        Self {
            period_ticks: ticks(period_s).max(1),
            latency_ticks: ticks(latency_s),
        }
    }

    /// A sample every tick, seen at once: the differentiator of Eq. (7) is the observer.
    pub fn is_every_tick(&self) -> bool {
        self.period_ticks == 1 && self.latency_ticks == 0
    }

    /// Whether a sample arrives at `tick` (the one taken at `tick − latency`).
    pub fn arrives_at(&self, tick: u64) -> bool {
        tick >= self.latency_ticks && (tick - self.latency_ticks).is_multiple_of(self.period_ticks)
    }
}

/// The chain of `N` integrators advanced by `t` s (its transition matrix: the Taylor
/// polynomial is exact, as the chain is nilpotent).
fn chain<const N: usize>(t: f64) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, j| {
        if j < i {
            return 0.0;
        }
        let n = j - i;
        (1..=n).fold(1.0, |acc, m| acc * t / m as f64)
    })
}

/// The correction gain K for poles at `pole` (0 < pole < 1) of the `N`-chain sampled at
/// `period_s`. The a-priori error at the samples obeys e⁻(n+1) = Φ(I − K·C)·e⁻(n); Ackermann's
/// formula gives K̃ = Φ·K for the poles of Φ − K̃·C, and K = Φ⁻¹·K̃.
fn correction_gain<const N: usize>(period_s: f64, pole: f64) -> SVector<f64, N> {
    let phi = chain::<N>(period_s);
    let mut c = SMatrix::<f64, 1, N>::zeros();
    c[0] = 1.0;
    let mut observability = SMatrix::<f64, N, N>::zeros();
    let mut row = c;
    for i in 0..N {
        observability.set_row(i, &row);
        row *= phi;
    }
    let shifted = phi - SMatrix::<f64, N, N>::identity() * pole;
    let characteristic = (0..N).fold(SMatrix::<f64, N, N>::identity(), |m, _| m * shifted);
    // The chain is observable through its position for any T > 0 (O is triangular with
    // powers of T on its diagonal), so O inverts.
    let inverse = observability
        .try_inverse()
        .unwrap_or_else(SMatrix::<f64, N, N>::identity);
    let mut last = SVector::<f64, N>::zeros();
    last[N - 1] = 1.0;
    chain::<N>(-period_s) * characteristic * inverse * last
}

/// The states the observer carries: position, velocity, acceleration (the chain's fourth,
/// the jerk, is not estimated; see the module's comment).
const ORDER: usize = 3;

/// The observer's state: ẑ now, and ẑ1 as it is now believed to have been at each tick a
/// sample still on the bus was taken.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledObserver {
    timing: SensorTiming,
    dt_s: f64,
    gain: [f64; ORDER],
    z: [f64; ORDER],
    /// ẑ1 at ticks now − latency … now − 1, oldest first.
    past_positions: VecDeque<f64>,
    anchored: bool,
}

impl SampledObserver {
    /// An observer of a sensor of `timing` on a loop of `dt_s`, its error poles at
    /// `bandwidth_rad_s` (continuous: at e^(−ω·T) on the samples).
    pub fn new(timing: SensorTiming, dt_s: f64, bandwidth_rad_s: f64) -> Self {
        let period_s = timing.period_ticks as f64 * dt_s;
        let k = correction_gain::<ORDER>(period_s, (-bandwidth_rad_s * period_s).exp());
        Self {
            timing,
            dt_s,
            gain: k.into(),
            z: [0.0; ORDER],
            past_positions: VecDeque::new(),
            anchored: false,
        }
    }

    /// Reset onto a measurement, its speed and acceleration given: the samples on the bus are
    /// taken to have seen the rod where it is now.
    pub fn anchor(&mut self, position_m: f64, velocity_mps: f64, acceleration_mps2: f64) {
        self.z = [position_m, velocity_mps, acceleration_mps2];
        self.past_positions.clear();
        self.anchored = true;
    }

    pub fn is_anchored(&self) -> bool {
        self.anchored
    }

    /// ẑ1..ẑ4 now, ẑ4 (the jerk) 0.
    pub fn state(&self) -> [f64; 4] {
        [self.z[0], self.z[1], self.z[2], 0.0]
    }

    /// Tick `tick`: take the sample that arrives now, if one does (`reading_m` is the sensor's
    /// held reading), then predict one tick ahead.
    pub fn update(&mut self, tick: u64, reading_m: f64) {
        if !self.anchored {
            self.anchor(reading_m, 0.0, 0.0);
        }
        let latency = self.timing.latency_ticks as usize;
        if self.timing.arrives_at(tick) {
            self.correct(reading_m, latency);
        }
        self.past_positions.push_back(self.z[0]);
        while self.past_positions.len() > latency {
            self.past_positions.pop_front();
        }
        let t = self.dt_s;
        let [x, v, a] = self.z;
        self.z = [x + t * v + 0.5 * t * t * a, v + t * a, a];
    }

    /// σ against the prediction for the sample's tick (`latency` ticks ago; a bus not yet full
    /// after an anchoring holds the anchor), the state of that tick corrected by K·σ, and the
    /// correction carried to every later tick and to now.
    fn correct(&mut self, sample_m: f64, latency: usize) {
        let seen = if latency == 0 {
            self.z[0]
        } else {
            self.past_positions.front().copied().unwrap_or(self.z[0])
        };
        let delta = SVector::<f64, ORDER>::from(self.gain) * (sample_m - seen);
        let start = latency - self.past_positions.len().min(latency);
        for (i, p) in self.past_positions.iter_mut().enumerate() {
            // The first row of the chain over `age`: δ1 + δ2·age + δ3·age²/2.
            let age = (start + i) as f64 * self.dt_s;
            *p += delta[0] + age * (delta[1] + 0.5 * age * delta[2]);
        }
        let now = chain::<ORDER>(latency as f64 * self.dt_s) * delta;
        for (z, d) in self.z.iter_mut().zip(now.iter()) {
            *z += d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled, delayed reading of `f` (period and latency in ticks of 1 ms).
    fn observe(
        timing: SensorTiming,
        bandwidth: f64,
        f: impl Fn(f64) -> f64,
        ticks: u64,
    ) -> (SampledObserver, f64) {
        let dt = 1e-3;
        let mut o = SampledObserver::new(timing, dt, bandwidth);
        let mut reading = f(0.0);
        for k in 0..ticks {
            if k >= timing.latency_ticks
                && (k - timing.latency_ticks).is_multiple_of(timing.period_ticks)
            {
                reading = f((k - timing.latency_ticks) as f64 * dt);
            }
            o.update(k, reading);
        }
        (o, ticks as f64 * dt)
    }

    #[test]
    fn a_sample_arrives_on_its_period_after_its_latency() {
        let t = SensorTiming::of(0.05, 0.02, 1e-3);
        assert_eq!((t.period_ticks, t.latency_ticks), (50, 20));
        let arrivals: Vec<u64> = (0..200).filter(|&k| t.arrives_at(k)).collect();
        assert_eq!(arrivals, vec![20, 70, 120, 170]);
        assert!(SensorTiming::of(0.001, 0.0, 1e-3).is_every_tick());
        assert!(!t.is_every_tick());
    }

    #[test]
    fn the_gain_places_the_sampled_poles() {
        fn check<const N: usize>(period: f64, pole: f64) {
            let k = correction_gain::<N>(period, pole);
            let phi = chain::<N>(period);
            let mut c = SMatrix::<f64, 1, N>::zeros();
            c[0] = 1.0;
            let closed = phi * (SMatrix::<f64, N, N>::identity() - k * c);
            // All N at `pole`: (closed − pole·I)^N = 0 (Cayley–Hamilton), trace N·pole.
            let shifted = closed - SMatrix::<f64, N, N>::identity() * pole;
            let power = (0..N).fold(SMatrix::<f64, N, N>::identity(), |m, _| m * shifted);
            assert!(power.abs().max() < 1e-9, "N = {N}: {power}");
            assert!((closed.trace() - N as f64 * pole).abs() < 1e-9);
        }
        check::<3>(0.1, 0.4);
        check::<4>(0.05, 0.6);
        check::<2>(0.2, 0.1);
    }

    #[test]
    fn the_chain_is_the_taylor_polynomial() {
        let m = chain::<4>(0.5);
        assert_eq!(m[(0, 1)], 0.5);
        assert_eq!(m[(0, 2)], 0.125);
        assert!((m[(0, 3)] - 0.125 / 6.0).abs() < 1e-15);
        assert_eq!(m[(1, 0)], 0.0);
        assert_eq!(
            chain::<3>(0.2) * chain::<3>(-0.2),
            SMatrix::<f64, 3, 3>::identity()
        );
    }

    /// A parabola is the chain's own motion: the estimate converges onto the rod *now*, through
    /// a latency, from a start at rest.
    #[test]
    fn recovers_the_rod_now_through_a_latency() {
        let timing = SensorTiming {
            period_ticks: 100,
            latency_ticks: 50,
        };
        let y = |t: f64| 0.01 + 0.004 * t + 0.002 * t * t;
        let (o, t) = observe(timing, 8.0, y, 20_000);
        let truth = [y(t), 0.004 + 0.004 * t, 0.004, 0.0];
        let z = o.state();
        for i in 0..4 {
            assert!(
                (z[i] - truth[i]).abs() < 1e-6 * (1.0 + truth[i].abs()),
                "ẑ{}: {} against {}",
                i + 1,
                z[i],
                truth[i]
            );
        }
    }

    /// A held reading is not news: between two arrivals the estimate moves as the model does,
    /// not towards the held value.
    #[test]
    fn predicts_between_samples() {
        let timing = SensorTiming {
            period_ticks: 50,
            latency_ticks: 0,
        };
        let mut o = SampledObserver::new(timing, 1e-3, 10.0);
        o.anchor(0.0, 0.01, 0.0);
        o.update(0, 0.0);
        let after_first = o.state();
        for k in 1..50 {
            o.update(k, 0.0);
        }
        let z = o.state();
        let expected = after_first[0] + 49.0 * 1e-3 * after_first[1];
        assert!((z[0] - expected).abs() < 1e-12, "{} {}", z[0], expected);
        assert_eq!(z[1], after_first[1]);
    }

    /// A still rod read in 1 mm steps with ±0.3 mm of noise every 100 ms, 40 ms late, at the
    /// bandwidth the `longwall` face gives this sensor (11 rad/s), against the differentiator of
    /// Eq. (7) on the same held readings at the face's L (500 m/s⁴): the estimate has no bias,
    /// and its speed wanders less than half as far as the differentiator's (0.4 measured).
    #[test]
    fn a_quantised_still_rod_reads_as_still() {
        let timing = SensorTiming {
            period_ticks: 100,
            latency_ticks: 40,
        };
        let mut rng = 12345u64;
        let mut noise = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng % 1000) as f64 / 1000.0 - 0.5
        };
        // A rod at 200.5 mm read in 1 mm steps with ±0.3 mm of noise: 200 or 201 at random.
        let samples: Vec<f64> = (0..400)
            .map(|_| ((0.2005 + 0.0006 * noise()) / 1e-3).round() * 1e-3)
            .collect();
        let mut o = SampledObserver::new(timing, 1e-3, 11.0);
        let mut differentiator = crate::hosmo::Hosmo::new(crate::hosmo::HosmoTuning {
            form: crate::hosmo::HosmoForm::LivneLevant,
            lambda: [3.0, 4.16, 3.06, 1.1],
            lipschitz: 500.0,
            input_injection: false,
            acquisition_lipschitz: 0.0,
            acquisition_s: 0.0,
        });
        differentiator.anchor(samples[0], [0.0; 3]);
        let (mut speed, mut differentiated, mut mean) = (0.0f64, 0.0f64, 0.0);
        let mut reading = samples[0];
        let counted = 35_000.0;
        for k in 0..40_000u64 {
            if timing.arrives_at(k) {
                reading = samples[((k - 40) / 100) as usize];
            }
            o.update(k, reading);
            differentiator.update(reading, 0.0, 1e-3);
            if k >= 5_000 {
                speed = speed.max(o.state()[1].abs());
                differentiated = differentiated.max(differentiator.state()[1].abs());
                mean += o.state()[0] / counted;
            }
        }
        assert!((mean - 0.2005).abs() < 2e-4, "ẑ1 averages {mean} m");
        assert!(
            speed < 0.5 * differentiated,
            "|ẑ2| up to {speed} m/s, the differentiator's {differentiated}"
        );
    }
}
