//! The paper's Section 4.1 results, reproduced (issue 2's acceptance figures), and the
//! engine's determinism and open-loop accuracy.

use engine::Engine;
use scenario::config::{ControllerKind, StartKind, TuningName};
use scenario::{Config, InputTable, presets};
use sha2::{Digest, Sha256};

struct Outcome {
    ae: f64,
    me: f64,
    se: f64,
    velocity_mae_mm_s: Option<f64>,
    accel_mae: Option<f64>,
    saturation_pct: f64,
    trace_hash: String,
}

fn run(config: Config, input: Option<InputTable>) -> (Outcome, Engine) {
    let mut engine = Engine::new(config.validate().expect("valid config"), input).expect("engine");
    let mut hash = Sha256::new();
    let mut line = String::new();
    while !engine.is_done() {
        line.clear();
        for r in engine.step().expect("step") {
            r.write_csv(&mut line);
        }
        hash.update(line.as_bytes());
    }
    let t = engine.metrics().tracking()[0];
    let e = engine.metrics().estimation().map(|e| e[0]);
    let outcome = Outcome {
        ae: t.ae_mm,
        me: t.me_mm,
        se: t.se_mm,
        velocity_mae_mm_s: e.map(|e| e.velocity_mae_mm_s),
        accel_mae: e.map(|e| e.accel_mae_m_s2),
        saturation_pct: engine.metrics().saturation_pct()[0],
        trace_hash: hash.finalize().iter().map(|b| format!("{b:02x}")).collect(),
    };
    (outcome, engine)
}

fn sine(kind: ControllerKind, tuning: TuningName, noise_m: f64, start: StartKind) -> Config {
    let mut c = presets::paper_sine();
    c.controller.kind = kind;
    c.set_tuning(tuning);
    c.sensor.noise_sigma_m = noise_m;
    c.start.kind = start;
    c
}

#[test]
fn pi_matches_the_paper() {
    let (o, _) = run(
        sine(
            ControllerKind::Pi,
            TuningName::Robust,
            0.0,
            StartKind::Balanced,
        ),
        None,
    );
    assert!((0.6..=0.95).contains(&o.ae), "PI Ae {}", o.ae);
    assert!((1.5..=1.9).contains(&o.me), "PI Me {}", o.me);
    assert!((0.40..=0.60).contains(&o.se), "PI Se {}", o.se);
}

#[test]
fn paper_tuning_beats_pi_fivefold() {
    let (pi, _) = run(
        sine(
            ControllerKind::Pi,
            TuningName::Robust,
            0.0,
            StartKind::Balanced,
        ),
        None,
    );
    let (o, _) = run(
        sine(
            ControllerKind::Nnoc,
            TuningName::Paper,
            0.0,
            StartKind::Balanced,
        ),
        None,
    );
    assert!(o.ae <= 0.15, "Ae {}", o.ae);
    assert!(o.me <= 0.5, "Me {}", o.me);
    assert!(o.ae * 5.0 <= pi.ae, "NNOC Ae {} vs PI {}", o.ae, pi.ae);
    let (v, a) = (
        o.velocity_mae_mm_s.expect("estimated"),
        o.accel_mae.expect("estimated"),
    );
    assert!(v.is_finite() && v > 0.0 && a.is_finite() && a > 0.0);
}

#[test]
fn robust_tuning_without_noise() {
    let (o, _) = run(
        sine(
            ControllerKind::Nnoc,
            TuningName::Robust,
            0.0,
            StartKind::Balanced,
        ),
        None,
    );
    assert!(o.ae <= 0.02, "Ae {}", o.ae);
}

#[test]
fn robust_tuning_with_noise_and_an_unbalanced_start() {
    for seed in [1, 2, 3] {
        let mut c = sine(
            ControllerKind::Nnoc,
            TuningName::Robust,
            10e-6,
            StartKind::Unbalanced,
        );
        c.seed = seed;
        let (o, _) = run(c, None);
        assert!(o.ae <= 0.05, "seed {seed}: Ae {}", o.ae);
        assert!(o.me <= 1.0, "seed {seed}: Me {}", o.me);
        assert!(
            o.saturation_pct < 1.0,
            "seed {seed}: saturated on {} % of ticks",
            o.saturation_pct
        );
    }
}

#[test]
fn same_config_and_seed_give_the_same_trace() {
    let c = sine(
        ControllerKind::Nnoc,
        TuningName::Robust,
        10e-6,
        StartKind::Unbalanced,
    );
    let mut short = c.clone();
    short.timing.duration_s = 5.0;
    let (a, _) = run(short.clone(), None);
    let (b, _) = run(short.clone(), None);
    assert_eq!(a.trace_hash, b.trace_hash);
    short.seed += 1;
    let (other, _) = run(short, None);
    assert_ne!(
        a.trace_hash, other.trace_hash,
        "the seed must reach the sensor noise"
    );
}

/// 10 s of piecewise-constant commands in ±1.5 V: the default integrator (RK4, 10 × 0.1 ms)
/// against the same equations with 100× finer steps.
#[test]
fn open_loop_default_step_agrees_with_a_converged_solution() {
    let mut csv = String::from("t_s,u0_v\n");
    let mut rng = hydraulics::Rng::new(42);
    for i in 0..40 {
        csv.push_str(&format!(
            "{},{}\n",
            f64::from(i) * 0.25,
            rng.uniform(-1.5, 1.5)
        ));
    }
    let mut config = presets::paper_sine();
    config.controller.kind = ControllerKind::OpenLoop;
    config.timing.duration_s = 10.0;
    let input = || InputTable::parse(&csv, 1, 10.0).expect("valid table");
    let mut fine = config.clone();
    fine.timing.substeps = 1000;
    let mut coarse = Engine::new(config.validate().expect("valid"), Some(input())).expect("engine");
    let mut reference =
        Engine::new(fine.validate().expect("valid"), Some(input())).expect("engine");
    let mut worst = 0.0f64;
    let mut travel = 0.0f64;
    while !coarse.is_done() {
        coarse.step().expect("step");
        reference.step().expect("step");
        let (a, b) = (
            coarse.face().states()[0].position_m,
            reference.face().states()[0].position_m,
        );
        worst = worst.max((a - b).abs());
        travel = travel.max(b.abs());
    }
    assert!(
        travel > 0.05,
        "the commands must move the rod (max |y| = {travel} m)"
    );
    assert!(
        worst <= 1e-5,
        "position differs from the converged solution by {worst} m"
    );
}
