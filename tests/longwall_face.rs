//! The `longwall` preset distributed: a 40-support face over five pushes equals the engine bit
//! for bit, and a 10-support face survives a support killed mid-push with its neighbours
//! holding for it (the governor) and the chain off its stops. The face as installed (on/off
//! valves, today's practice with its interlocks over the wire) equals the engine too.

mod common;

use std::path::Path;
use std::time::Duration;

use common::*;

/// Each support's largest delay of its shaped reference behind its plan, max of y_d − y_r, m.
fn largest_reference_lags(trace: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(trace).expect("trace.csv");
    let mut header = text.lines().next().expect("header").split(',');
    let yd = header.clone().position(|c| c == "yd_m").expect("yd_m");
    let yr = header.position(|c| c == "yr_m").expect("yr_m");
    let mut lag: Vec<f64> = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let j: usize = f[1].parse().expect("support");
        let (d, r): (f64, f64) = (f[yd].parse().expect("yd_m"), f[yr].parse().expect("yr_m"));
        if lag.len() <= j {
            lag.resize(j + 1, 0.0);
        }
        lag[j] = lag[j].max(d - r);
    }
    lag
}

/// The `longwall` preset on 40 supports for 50 s: pushes start every 10.5 s from 5 s, so by
/// 50 s five are under way.
const LONGWALL_40: [&str; 8] = [
    "--preset",
    "longwall",
    "--supports",
    "40",
    "--duration",
    "50",
    "--record-every",
    "20",
];

#[test]
fn a_longwall_face_of_40_run_equals_sim_over_five_pushes() {
    let sim = assert_run_equals_sim("lw40", &LONGWALL_40);
    assert_eq!(sim["cooperation"], "governor");
}

#[test]
fn a_longwall_face_of_40_with_its_economies_on_run_equals_sim() {
    // The economies: rams at rest held by the plant, idle supports asleep in their own
    // processes, both decided from what `sim` decides them from; and the plant's coarse step.
    let sim = assert_run_equals_sim(
        "lw40hold",
        &[&LONGWALL_40[..], &["--economy", "hold,coarse"]].concat(),
    );
    assert_eq!(sim["economy"], "hold,coarse");
    // The pushes under way moved on (a push lasts about 190 s); the supports the shearer has
    // not reached were held and stayed.
    let from_end = |j: usize| {
        sim["face"]["final_error_mm"][j]
            .as_f64()
            .expect("final error")
    };
    for j in [0, 1, 2] {
        assert!(
            from_end(j) > -799.0,
            "support {j} pushes: {} mm",
            from_end(j)
        );
    }
    assert!(
        from_end(20) < -799.9,
        "support 20 waits: {} mm",
        from_end(20)
    );
}

#[test]
fn the_installed_face_of_40_run_equals_sim_with_its_interlocks_over_the_wire() {
    // The practice starts support j 10 shields behind the shearer, at 110 s + j·10.5 s: by
    // 130 s supports 0 and 1 push, each held by its interlock on the next.
    let sim = assert_run_equals_sim(
        "lwinst40",
        &[
            "--preset",
            "longwall-installed",
            "--supports",
            "40",
            "--duration",
            "130",
            "--record-every",
            "20",
        ],
    );
    assert_eq!(sim["controller"], "target-stroke");
    assert_eq!(sim["cooperation"], "none");
    // Signed y − plan end: −800 mm for a support that has not moved.
    let from_end = |j: usize| {
        sim["face"]["final_error_mm"][j]
            .as_f64()
            .expect("final error")
    };
    assert!(from_end(0) > -780.0, "support 0 pushed: {} mm", from_end(0));
    assert!(from_end(5) < -799.0, "support 5 waits for the shearer");
}

#[test]
fn neighbours_hold_for_a_support_killed_mid_push() {
    let face = face_name("lwkill");
    let dir = scratch(&face);
    let out = dir.join("run");
    // Support 4 pushes from 47 s to 257 s. Killed at 100 s it is restarted at once, which can be
    // so quick that it misses no more than a tick or two (nothing to hold for); killed again
    // at 100.5 s its restart waits the supervisor's backoff (100 ms of wall time, hundreds of
    // ticks at this face's pace), so its neighbours do go without it, and it takes over at rest.
    let (status, err) = run_to_end(
        &[
            "run",
            "--quiet",
            "--preset",
            "longwall",
            "--supports",
            "10",
            "--duration",
            "140",
            "--record-every",
            "10",
            "--kill",
            "4@100",
            "--kill",
            "4@100.5",
            "--face",
            &face,
            "--out",
            out.to_str().expect("utf8"),
        ],
        Duration::from_secs(300),
    );
    assert!(status.success(), "run with a kill failed: {err}");
    let s = summary(&out);
    assert_eq!(s["complete"], true);
    assert!(
        s["faults"]["restarts"].as_u64().is_some_and(|r| r >= 2),
        "{}",
        s["faults"]
    );
    assert_eq!(
        s["face"]["joint_stop_s"].as_f64(),
        Some(0.0),
        "the chain never reached its stop: {} {}",
        s["face"],
        s["faults"]
    );
    let lag = largest_reference_lags(&out.join("trace.csv"));
    // Its neighbours waited for it: their references fell behind their plans (on plan, or
    // without cooperation, the reference is the plan to the last bit or two).
    for j in [3, 5] {
        assert!(lag[j] > 5e-5, "support {j} did not hold: {lag:?}");
    }
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}
