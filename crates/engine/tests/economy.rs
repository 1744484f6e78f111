//! The economies on a 12-support `longwall` pass: with a face at rest held (`economy.rest =
//! "hold"`) most of the time most rams are held and most supports asleep, and with the coarse
//! step (`economy.step = "coarse"`) the plant takes 2 RK4 substeps a tick instead of 10; either
//! way the pass is the same pass (docs/architecture.md, "Economies", states the bounds and how
//! they were measured). On a face of the paper's cylinders both are refused.

use engine::Engine;
use scenario::config::{EconomyConfig, RestMode, StepMode};
use scenario::presets;

struct Pass {
    pass_time_s: f64,
    straightness_final_mm: f64,
    mean_ae_mm: f64,
    final_positions_m: Vec<f64>,
    /// Per tick, the share of rams held and of supports asleep, averaged.
    held_share: f64,
    asleep_share: f64,
}

fn pass(rest: RestMode, step: StepMode) -> Pass {
    let n = 12;
    let mut config = presets::longwall();
    config.face.supports = n;
    config.timing.duration_s = presets::natural_duration_s(&config.schedule, n);
    config.economy = EconomyConfig {
        rest,
        step,
        ..EconomyConfig::default()
    };
    let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
    let (mut held, mut asleep) = (0usize, 0usize);
    while !engine.is_done() {
        engine.step().expect("step");
        held += n - engine.face().awake().len();
        asleep += engine.local_supports_mut().map_or(0, |l| l.asleep());
    }
    let ticks = engine.tick() as f64;
    let face = engine.metrics().face(&engine.final_positions_m());
    let tracking = engine.metrics().tracking();
    Pass {
        pass_time_s: face.pass_time_s.expect("the pass completes"),
        straightness_final_mm: face.straightness_final_mm,
        mean_ae_mm: tracking.iter().map(|t| t.ae_mm).sum::<f64>() / n as f64,
        final_positions_m: engine.final_positions_m(),
        held_share: held as f64 / (ticks * n as f64),
        asleep_share: asleep as f64 / (ticks * n as f64),
    }
}

/// The same pass within the bound of docs/architecture.md: the pass time to the tick's tenth
/// of a second, the final line and the tracking within what a micrometre's change of the start
/// moves them; and not the very same trace (the economy took effect).
fn assert_same_pass(economy: &str, on: &Pass, off: &Pass) {
    assert!(
        (on.pass_time_s - off.pass_time_s).abs() < 1.0,
        "{economy}: {} vs {}",
        on.pass_time_s,
        off.pass_time_s
    );
    assert!(on.straightness_final_mm < 1.0 && off.straightness_final_mm < 1.0);
    assert!(
        (on.mean_ae_mm - off.mean_ae_mm).abs() < 0.1 * off.mean_ae_mm,
        "{economy}: mean Ae {} vs {}",
        on.mean_ae_mm,
        off.mean_ae_mm
    );
    for (j, (a, b)) in on
        .final_positions_m
        .iter()
        .zip(&off.final_positions_m)
        .enumerate()
    {
        assert!((a - b).abs() < 5e-4, "{economy}: support {j}: {a} vs {b}");
    }
    assert_ne!(
        on.final_positions_m, off.final_positions_m,
        "{economy}: the economy took effect"
    );
}

#[test]
fn the_coarse_step_leaves_the_pass_as_it_was() {
    let (off, coarse) = std::thread::scope(|s| {
        let off = s.spawn(|| pass(RestMode::Off, StepMode::Exact));
        let coarse = s.spawn(|| pass(RestMode::Off, StepMode::Coarse));
        (off.join().expect("off"), coarse.join().expect("coarse"))
    });
    eprintln!(
        "coarse: pass {} / {} s, final {:.3} / {:.3} mm, mean Ae {:.4} / {:.4} mm",
        coarse.pass_time_s,
        off.pass_time_s,
        coarse.straightness_final_mm,
        off.straightness_final_mm,
        coarse.mean_ae_mm,
        off.mean_ae_mm
    );
    assert_eq!((coarse.held_share, coarse.asleep_share), (0.0, 0.0));
    assert_same_pass("coarse", &coarse, &off);
}

#[test]
fn the_coarse_step_is_2_substeps_of_a_1_ms_tick_and_never_more_than_the_timings() {
    let mut config = presets::longwall();
    assert_eq!(config.plant_substeps(), 10);
    config.economy.step = StepMode::Coarse;
    assert_eq!(config.plant_substeps(), 2);
    config.timing.substeps = 1;
    assert_eq!(config.plant_substeps(), 1);
    config.timing.substeps = 10;
    config.timing.dt_control_s = 5e-3;
    assert_eq!(config.plant_substeps(), 10);
    assert_eq!(config.economy.label().as_deref(), Some("coarse"));
    config.economy.rest = RestMode::Hold;
    assert_eq!(config.economy.label().as_deref(), Some("hold,coarse"));
}

#[test]
fn holding_rams_at_rest_leaves_the_pass_as_it_was() {
    let (off, hold) = std::thread::scope(|s| {
        let off = s.spawn(|| pass(RestMode::Off, StepMode::Exact));
        let hold = s.spawn(|| pass(RestMode::Hold, StepMode::Exact));
        (off.join().expect("off"), hold.join().expect("hold"))
    });
    eprintln!(
        "held {:.3}, asleep {:.3}; pass {} / {} s, final {:.3} / {:.3} mm, mean Ae {:.4} / {:.4} mm",
        hold.held_share,
        hold.asleep_share,
        hold.pass_time_s,
        off.pass_time_s,
        hold.straightness_final_mm,
        off.straightness_final_mm,
        hold.mean_ae_mm,
        off.mean_ae_mm
    );
    assert_eq!((off.held_share, off.asleep_share), (0.0, 0.0));
    // Each push takes about 190 s of a 320 s pass: more than a third of the ram-ticks rest.
    assert!(hold.held_share > 0.3, "held {:.2}", hold.held_share);
    assert!(hold.asleep_share > 0.2, "asleep {:.2}", hold.asleep_share);
    assert_same_pass("hold", &hold, &off);
}

#[test]
fn a_face_of_the_papers_cylinders_refuses_to_hold() {
    let mut config = presets::face();
    config.economy.rest = RestMode::Hold;
    let e = config.clone().validate().expect_err("refused").to_string();
    assert!(e.contains("economy.rest"), "{e}");
    config.economy = EconomyConfig {
        step: StepMode::Coarse,
        ..EconomyConfig::default()
    };
    let e = config.validate().expect_err("refused").to_string();
    assert!(e.contains("economy.step"), "{e}");
}
