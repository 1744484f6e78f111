//! The full-scale face: a healthy `longwall` face follows its snake with the chain free; the
//! three scenario files, cut to 24 supports (their faults sit at supports 18–22), each show,
//! without cooperation, a lag, a connector locked on its stop and the force that follows; the
//! hard spot and the weak ram recover, and so does the failed support once its sensor is back.
//! With the files' own cooperation, the `governor`, the neighbours wait for the lagging support
//! instead: the chain stays off its stops (the hard spot's exit still touches them briefly,
//! docs/control.md says why) and the pass takes little longer. A ram stalled for good is dragged
//! within the drag share and leaves the face no further out of line than without cooperation.

use std::sync::{Arc, Mutex, OnceLock};

use engine::Engine;
use scenario::config::{ControllerKind, CooperationMode};
use scenario::metrics::{FaceMetrics, Tracking};
use scenario::{Config, presets};

#[derive(Debug, Clone)]
struct Outcome {
    face: FaceMetrics,
    tracking: Vec<Tracking>,
    degraded: Vec<usize>,
    recovered: Vec<usize>,
}

/// Time a pass that waits for a lagging support is given beyond the plan's own end, s.
const ROOM_S: f64 = 150.0;

fn run(mut config: Config, supports: usize) -> Outcome {
    config.face.supports = supports;
    config.timing.duration_s = presets::natural_duration_s(&config.schedule, supports) + ROOM_S;
    let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
    while !engine.is_done() {
        engine.step().expect("step");
    }
    Outcome {
        face: engine.metrics().face(&engine.final_positions_m()),
        tracking: engine.metrics().tracking(),
        degraded: engine.faults().degraded.iter().map(|d| d.support).collect(),
        recovered: engine
            .faults()
            .recovered
            .iter()
            .map(|d| d.support)
            .collect(),
    }
}

/// A run shared by the tests that ask for it, made by the first.
type SharedRun = Arc<OnceLock<Outcome>>;

/// Each run once per test binary, however many tests ask for it (they run in parallel).
fn once(key: &'static str, make: impl FnOnce() -> Outcome) -> Outcome {
    static RUNS: Mutex<Vec<(&'static str, SharedRun)>> = Mutex::new(Vec::new());
    let cell = {
        let mut runs = RUNS.lock().unwrap_or_else(|e| e.into_inner());
        match runs.iter().find(|(k, _)| *k == key) {
            Some((_, cell)) => Arc::clone(cell),
            None => {
                let cell = Arc::new(OnceLock::new());
                runs.push((key, Arc::clone(&cell)));
                cell
            }
        }
    };
    cell.get_or_init(make).clone()
}

/// A scenario file as it is (its cooperation is the preset's, `governor`).
fn scenario(name: &str) -> Config {
    let text = match name {
        "hard-spot" => include_str!("../../../deploy/scenarios/hard-spot.toml"),
        "weak-ram" => include_str!("../../../deploy/scenarios/weak-ram.toml"),
        _ => include_str!("../../../deploy/scenarios/failed-support.toml"),
    };
    Config::from_toml(text).expect("scenario parses")
}

/// A scenario file without cooperation.
fn uncooperative(name: &str) -> Config {
    let mut c = scenario(name);
    c.cooperation.mode = CooperationMode::None;
    c
}

fn worst_mm(tracking: &[Tracking]) -> f64 {
    tracking.iter().map(|t| t.me_mm).fold(0.0, f64::max)
}

#[test]
fn a_healthy_face_follows_its_snake_with_the_chain_free() {
    let nnoc = run(presets::longwall(), 5);
    let f = nnoc.face;
    assert!(worst_mm(&nnoc.tracking) < 0.6, "{:?}", nnoc.tracking);
    assert!(
        f.max_joint_angle_deg < 0.7,
        "the plan keeps 30 % in hand: {f:?}"
    );
    assert_eq!(
        (f.joint_stop_s, f.max_coupling_force_n),
        (0.0, 0.0),
        "{f:?}"
    );
    assert!(
        f.straightness_final_mm < 1.0 && f.pass_time_s.is_some(),
        "{f:?}"
    );
    // The paper's PI baseline runs on the same face, an order of magnitude behind.
    let mut pi = presets::longwall();
    pi.set_controller(ControllerKind::Pi);
    let pi = run(pi, 5);
    let mean = |t: &[Tracking]| t.iter().map(|t| t.ae_mm).sum::<f64>() / t.len() as f64;
    assert!(
        mean(&pi.tracking) > 5.0 * mean(&nnoc.tracking),
        "PI {} vs NNOC {} mm",
        mean(&pi.tracking),
        mean(&nnoc.tracking)
    );
}

#[test]
fn a_hard_spot_starves_five_rams_which_lag_lock_the_chain_and_recover() {
    let out = once("hard-spot/none", || run(uncooperative("hard-spot"), 24));
    let f = out.face;
    assert!(
        worst_mm(&out.tracking[18..=22]) > 20.0,
        "{:?}",
        out.tracking
    );
    assert!(
        worst_mm(&out.tracking[..15]) < 1.0,
        "far from the hard spot all is well"
    );
    assert!(
        f.joint_stop_s > 10.0 && f.max_joint_angle_deg > 1.0,
        "{f:?}"
    );
    // The five rams push with 340 kN each (the annulus); the chain drags them with what it has.
    assert!(f.max_coupling_force_n > 1.5e5, "{f:?}");
    assert!(
        f.pass_time_s.is_some() && f.straightness_final_mm < 1.0,
        "recovers: {f:?}"
    );
}

#[test]
fn a_weak_ram_falls_behind_in_the_fast_middle_and_catches_up() {
    let out = once("weak-ram/none", || run(uncooperative("weak-ram"), 24));
    let f = out.face;
    assert!(out.tracking[20].me_mm > 10.0, "{:?}", out.tracking[20]);
    assert!(
        f.joint_stop_s > 10.0 && f.max_joint_angle_deg > 1.0,
        "{f:?}"
    );
    assert!(f.max_coupling_force_n > 1e5, "{f:?}");
    assert!(
        f.pass_time_s.is_some() && f.straightness_final_mm < 1.0,
        "recovers: {f:?}"
    );
}

#[test]
fn a_failed_support_is_dragged_by_the_locked_chain_then_takes_over_again() {
    let out = once("failed-support/none", || {
        run(uncooperative("failed-support"), 24)
    });
    let f = out.face;
    assert_eq!(out.degraded, vec![20]);
    assert_eq!(out.recovered, vec![20], "its sensor came back after 60 s");
    assert!(out.tracking[20].me_mm > 10.0, "{:?}", out.tracking[20]);
    assert!(f.joint_stop_s > 10.0, "{f:?}");
    // The neighbours drag it against its relief valve: A2 × 38 MPa plus the pan's resistance.
    assert!(f.max_coupling_force_n > 4e5, "{f:?}");
    assert!(f.straightness_final_mm < 5.0, "it caught up: {f:?}");
}

/// The governor against no cooperation on one scenario at 24 supports: no worse straightness,
/// a coupling force at least 3× smaller, and a pass at most 10 % longer than the healthy face's
/// plus the time the lagging support was lost; returns the governor's face metrics.
fn governor_against_none(name: &str, lost_s: f64) -> FaceMetrics {
    assert_eq!(
        scenario(name).cooperation.mode,
        CooperationMode::Governor,
        "the scenario files run the preset's cooperation"
    );
    let key = |mode: &str| -> &'static str { format!("{name}/{mode}").leak() };
    let none = once(key("none"), || run(uncooperative(name), 24)).face;
    let governor = run(scenario(name), 24).face;
    let healthy = once("healthy/24", || run(presets::longwall(), 24)).face;
    // "No worse" up to the rams' stopping precision: final positions scatter by ±0.1 mm.
    assert!(
        governor.straightness_final_mm <= none.straightness_final_mm + 0.05,
        "straightness {governor:?} against {none:?}"
    );
    assert!(
        governor.max_coupling_force_n * 3.0 <= none.max_coupling_force_n,
        "force {governor:?} against {none:?}"
    );
    let plan = healthy.pass_time_s.expect("a healthy face passes");
    let pass = governor.pass_time_s.expect("the face recovers and passes");
    assert!(
        pass <= 1.1 * plan + lost_s,
        "pass {pass} s, healthy {plan} s, lost {lost_s} s"
    );
    governor
}

#[test]
fn with_the_governor_a_weak_ram_is_waited_for_off_the_stops() {
    let f = governor_against_none("weak-ram", 0.0);
    assert_eq!(f.joint_stop_s, 0.0, "{f:?}");
}

#[test]
fn with_the_governor_a_failed_support_is_waited_for_off_the_stops() {
    // Its sensor is lost for 60 s.
    let f = governor_against_none("failed-support", 60.0);
    assert_eq!(f.joint_stop_s, 0.0, "{f:?}");
}

#[test]
fn with_the_governor_a_hard_spot_is_waited_for_off_the_stops() {
    let f = governor_against_none("hard-spot", 0.0);
    assert_eq!(f.joint_stop_s, 0.0, "{f:?}");
}

/// A uniform face (no override, no fault): the governor costs nothing that matters against no
/// cooperation, at most 5 % on the final straightness, on every support's Ae and on the
/// coupling force.
#[test]
fn on_a_uniform_face_the_governor_costs_nothing() {
    let governor = once("healthy/24", || run(presets::longwall(), 24));
    let mut none = presets::longwall();
    none.cooperation.mode = CooperationMode::None;
    let none = run(none, 24);
    let (g, n) = (governor.face, none.face);
    assert!(
        g.straightness_final_mm <= 1.05 * n.straightness_final_mm,
        "{g:?} against {n:?}"
    );
    assert!(
        g.max_coupling_force_n <= 1.05 * n.max_coupling_force_n,
        "{g:?} against {n:?}"
    );
    for (a, b) in governor.tracking.iter().zip(&none.tracking) {
        assert!(
            a.ae_mm <= 1.05 * b.ae_mm,
            "support {}: {a:?} against {b:?}",
            a.support
        );
    }
}

/// On a sensor of 1 mm steps and σ 0.3 mm read every 100 ms and seen 50 ms late (twice the
/// installed sensor's period, more than twice its latency), NNOC under the governor still
/// completes its pass straight, and no healthy support is taken for a stuck sensor. (With the
/// differentiator on the held readings its mean Ae was tens of millimetres and the governor
/// slowed the face to a crawl; `control::sampled` says why.)
#[test]
fn on_a_slow_coarse_sensor_the_governed_face_still_passes_straight() {
    let mut config = presets::longwall();
    config.sensor.quantum_m = 1e-3;
    config.sensor.noise_sigma_m = 3e-4;
    config.sensor.period_s = 0.1;
    config.sensor.latency_s = 0.05;
    let o = run(config, 8);
    let mean = o.tracking.iter().map(|t| t.ae_mm).sum::<f64>() / o.tracking.len() as f64;
    assert!(o.face.pass_time_s.is_some(), "{:?}", o.face);
    assert!(o.face.straightness_final_mm < 10.0, "{:?}", o.face);
    assert!(mean < 3.0, "mean Ae {mean} mm: {:?}", o.tracking);
    assert!(o.degraded.is_empty(), "{:?}", o.degraded);
}

/// Three supports, the middle one under 600 kN more than its 340 kN push can move: the stall
/// watch declares it once (3 s at full opening without 5 mm of travel), no healthy support is
/// taken for stalled, 30 s later it is left behind, and with `on_stall = "stop"` the run ends
/// on that tick, naming it. Without the preset's drag share, so that its neighbours wait for
/// it: dragged, it would be freed and stall again (the drag's own tests).
#[test]
fn a_ram_that_cannot_move_is_declared_stalled_once_and_can_stop_the_face() {
    let stalled_face = |on_stall| {
        let mut c = presets::longwall();
        c.face.supports = 3;
        if let Some(conveyor) = c.conveyor.as_mut() {
            conveyor.drag_share_of_rating = None;
        }
        c.timing.duration_s = 110.0;
        c.overrides.push(scenario::config::Override {
            supports: [1, 1],
            extra_resistance_n: Some(6e5),
            ..scenario::config::Override::default()
        });
        c.controller.stall_watch = Some(control::StallParams {
            on_stall,
            ..control::StallParams::default()
        });
        let mut engine = Engine::new(c.validate().expect("valid"), None).expect("engine");
        while !engine.is_done() {
            engine.step().expect("step");
        }
        engine
    };
    let on = stalled_face(control::OnStall::GoOn);
    let stalls = &on.faults().stalled;
    assert_eq!(stalls.len(), 1, "{stalls:?}");
    assert_eq!(stalls[0].support, 1);
    // Its push starts at 15.5 s; the command needs time to reach its limit, then 3 s.
    assert!(stalls[0].t_s > 18.5 && stalls[0].t_s < 60.0, "{stalls:?}");
    assert_eq!(on.tick(), on.config().ticks(), "the face went on");
    assert!(on.stopped_at().is_none());
    let left = &on.faults().left_behind;
    assert_eq!(left.len(), 1, "{left:?}");
    assert_eq!(
        (left[0].support, left[0].tick),
        (1, stalls[0].tick + 30_000),
        "left behind 30 s after its stall"
    );

    let stop = stalled_face(control::OnStall::Stop);
    let at = stop.stopped_at().expect("stopped where it was left behind");
    assert_eq!((at.support, at.tick), (1, left[0].tick));
    assert_eq!(
        stop.tick(),
        at.tick + 1,
        "the tick of the stall is the last one run"
    );
    assert!(stop.is_done());
}

/// The `longwall` preset under `mode`, the drag allowed within 0.2 of the connectors' rating,
/// the supports `stalled` (first, last) under `extra_n` more resistance, the stall watch on.
fn stalled_longwall(mode: CooperationMode, stalled: [usize; 2], extra_n: f64) -> Config {
    let mut c = presets::longwall();
    c.cooperation.mode = mode;
    if let Some(conveyor) = c.conveyor.as_mut() {
        conveyor.drag_share_of_rating = Some(0.2);
    }
    c.overrides.push(scenario::config::Override {
        supports: stalled,
        extra_resistance_n: Some(extra_n),
        ..scenario::config::Override::default()
    });
    c.controller.stall_watch = Some(control::StallParams::default());
    c
}

/// Nine supports, the middle one stalled for good (+300 kN: 425 kN of break-away against its
/// 340 kN push), the drag allowed within 0.2 of the connectors' rating: the governor's
/// neighbours drag it and each finishes its own push at the plan's end, not at its end time,
/// so the face ends no further out of line than the chain's own drag leaves it, within the
/// share (docs/control.md, "Dragging a stalled neighbour").
#[test]
fn a_stall_dragged_within_the_share_ends_no_worse_than_without_cooperation() {
    let stalled = |mode| run(stalled_longwall(mode, [4, 4], 3e5), 9).face;
    let none = stalled(CooperationMode::None);
    let dragged = stalled(CooperationMode::Governor);
    assert!(
        none.straightness_final_mm > 10.0,
        "the stalled pan ends behind: {none:?}"
    );
    assert!(
        dragged.straightness_final_mm <= none.straightness_final_mm + 0.05,
        "dragged {dragged:?}\nnone {none:?}"
    );
    assert!(dragged.max_coupling_force_n <= 0.2 * 2e6, "{dragged:?}");
}

/// Fourteen supports, two neighbours (6 and 7) each under 589 kN more than its 340 kN push can
/// move, the drag allowed within 0.2 of the rating: neither nearest neighbour alone can pass
/// what a stalled ram lacks, so the pair moves only if each stalled ram keeps pushing while it
/// is dragged and the supports beyond the draggers drag the draggers in turn (docs/control.md,
/// "Dragging a stalled pair"). Waiting for the pair instead leaves both a web behind.
#[test]
fn a_stalled_pair_is_dragged_by_two_supports_a_side_within_the_share() {
    let stalled = |mode| {
        let mut c = stalled_longwall(mode, [6, 7], 588_876.0);
        c.face.supports = 14;
        c.timing.duration_s = 800.0;
        let mut engine = Engine::new(c.validate().expect("valid"), None).expect("engine");
        while !engine.is_done() {
            engine.step().expect("step");
        }
        (
            engine.metrics().face(&engine.final_positions_m()),
            engine.final_positions_m(),
        )
    };
    let (none, _) = stalled(CooperationMode::None);
    let (dragged, at) = stalled(CooperationMode::Governor);
    // Each stalled pan started at -0.4 m; held for, it would end there, a web behind.
    assert!(
        at[6] > 0.25 && at[7] > 0.25,
        "the pair was dragged most of its web: {at:?}"
    );
    assert!(
        dragged.straightness_final_mm < 1.05 * none.straightness_final_mm,
        "dragged {dragged:?}\nnone {none:?}"
    );
    assert!(
        dragged.connector_force_p99_n <= 0.2 * 2e6
            && dragged.max_connector_force_n < none.max_connector_force_n,
        "dragged {dragged:?}\nnone {none:?}"
    );
}
