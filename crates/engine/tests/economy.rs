//! The economy of a face at rest (`economy.rest = "hold"`) on a 12-support `longwall` pass:
//! most of the time most rams are held and most supports asleep, the pass is the same pass
//! (docs/architecture.md, "Economies", states the bound and how it was measured), and on a
//! face of the paper's cylinders it is refused.

use engine::Engine;
use scenario::config::RestMode;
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

fn pass(rest: RestMode) -> Pass {
    let n = 12;
    let mut config = presets::longwall();
    config.face.supports = n;
    config.timing.duration_s = presets::natural_duration_s(&config.schedule, n);
    config.economy.rest = rest;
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

#[test]
fn holding_rams_at_rest_leaves_the_pass_as_it_was() {
    let (off, hold) = std::thread::scope(|s| {
        let off = s.spawn(|| pass(RestMode::Off));
        let hold = s.spawn(|| pass(RestMode::Hold));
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
    // The same pass: the pass time to the tick's tenth of a second, the final line and the
    // tracking within what a micrometre's change of the start moves them (the bound of
    // docs/architecture.md).
    assert!(
        (hold.pass_time_s - off.pass_time_s).abs() < 1.0,
        "{} vs {}",
        hold.pass_time_s,
        off.pass_time_s
    );
    assert!(hold.straightness_final_mm < 1.0 && off.straightness_final_mm < 1.0);
    assert!(
        (hold.mean_ae_mm - off.mean_ae_mm).abs() < 0.1 * off.mean_ae_mm,
        "mean Ae {} vs {}",
        hold.mean_ae_mm,
        off.mean_ae_mm
    );
    for (j, (a, b)) in hold
        .final_positions_m
        .iter()
        .zip(&off.final_positions_m)
        .enumerate()
    {
        assert!((a - b).abs() < 5e-4, "support {j}: {a} vs {b}");
    }
    assert_ne!(
        hold.final_positions_m, off.final_positions_m,
        "the economy took effect"
    );
}

#[test]
fn a_face_of_the_papers_cylinders_refuses_to_hold() {
    let mut config = presets::face();
    config.economy.rest = RestMode::Hold;
    let e = config.validate().expect_err("refused").to_string();
    assert!(e.contains("economy.rest"), "{e}");
}
