//! Many shears distributed (`deploy/scenarios/shears-quick.toml`: 10 supports, 2 passes in both
//! directions, each shield advancing after its push): `run` equals `sim` bit for bit, and a
//! support killed during its advance comes back from its checkpoint and sets its shield where
//! the fault-free run sets it.

mod common;

use std::path::Path;
use std::time::Duration;

use common::*;

const QUICK: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../deploy/scenarios/shears-quick.toml"
);

/// Support j's shield base at the end of each pass, mm, from passes.csv.
fn shields_mm(dir: &Path, support: usize) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("passes.csv")).expect("passes.csv");
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            (f[1].parse::<usize>().ok()? == support).then(|| f[3].parse().expect("shield_mm"))
        })
        .collect()
}

#[test]
fn a_face_of_two_passes_run_equals_sim() {
    let sim = assert_run_equals_sim("shears2", &[QUICK]);
    let passes = &sim["passes"]["records"];
    assert_eq!(passes.as_array().map(Vec::len), Some(2), "{passes}");
    for p in passes.as_array().into_iter().flatten() {
        let web = p["web_mean_mm"].as_f64().expect("web");
        assert!((web - 200.0).abs() < 3.0, "each pass cuts a web: {p}");
    }
}

#[test]
fn a_face_of_two_passes_with_its_rams_at_rest_held_run_equals_sim() {
    // Held rams and sleeping supports through the advances as well: lowered shields at rest
    // are held, a shield set again wakes its ram.
    let sim = assert_run_equals_sim("shears2hold", &[QUICK, "--economy", "hold"]);
    assert_eq!(sim["economy"], "hold");
}

#[test]
fn a_support_killed_during_its_advance_sets_its_shield_where_it_would_have() {
    let face = face_name("shearskill");
    let dir = scratch(&face);
    let (sim_dir, run_dir) = (dir.join("sim"), dir.join("run"));
    let (status, err) = run_to_end(
        &[
            "sim",
            "--quiet",
            QUICK,
            "--out",
            sim_dir.to_str().expect("utf8"),
        ],
        Duration::from_secs(120),
    );
    assert!(status.success(), "sim failed: {err}");
    // Support 4 pushes from 19 s to 54 s of pass 0, settles and lowers until 58 s, and pulls
    // its 0.2 m for about 12 s: killed at 62 s, mid-pull, it is restarted from the checkpoint
    // it wrote when the pull began.
    let (status, err) = run_to_end(
        &[
            "run",
            "--quiet",
            QUICK,
            "--kill",
            "4@62",
            "--face",
            &face,
            "--out",
            run_dir.to_str().expect("utf8"),
        ],
        Duration::from_secs(300),
    );
    assert!(status.success(), "run with a kill failed: {err}");
    let s = summary(&run_dir);
    assert_eq!(s["complete"], true);
    assert!(
        s["faults"]["restarts"].as_u64().is_some_and(|r| r >= 1),
        "{}",
        s["faults"]
    );
    let (clean, killed) = (shields_mm(&sim_dir, 4), shields_mm(&run_dir, 4));
    assert_eq!(clean.len(), 2);
    assert_eq!(killed.len(), 2);
    for (pass, (a, b)) in clean.iter().zip(&killed).enumerate() {
        assert!(
            (a - b).abs() < 10.0,
            "pass {pass}: the killed support's shield at {b} mm, fault-free at {a} mm"
        );
    }
    // The shield did advance on both passes (a web each, less the floor's shortfall).
    assert!(
        killed[0] > 190.0 && killed[1] - killed[0] > 190.0,
        "{killed:?}"
    );
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}
