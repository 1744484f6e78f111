//! `longwall sweep` end to end: the issue's sweep file as it is, its table against the points'
//! own summaries, bad input refused before anything runs, and a sweep stopped by Ctrl-C that
//! resumes without running a finished point again.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;

/// sweep.csv as rows of (column → cell).
fn table(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).expect("sweep.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn the_sweep_of_the_issue_runs_every_point_with_the_flags_and_tables_it() {
    let dir = scratch(&face_name("sweep"));
    let file = write(
        &dir,
        "sweep.toml",
        "preset = \"paper-rig\"\n[vary]\n\"controller.pi.kp_v_per_m\" = [600.0, 1000.0]\nseed = [1, 2, 3, 4]\n",
    );
    let out = dir.join("out");
    let (status, stderr) = run_to_end(
        &[
            "sweep",
            file.to_str().expect("utf-8"),
            "--controller",
            "pi",
            "--out",
            out.to_str().expect("utf-8"),
        ],
        Duration::from_secs(120),
    );
    assert!(status.success(), "{stderr}");
    let rows = table(&out);
    assert_eq!(rows.len(), 8);
    let mut seen = Vec::new();
    for r in &rows {
        let point_dir = out.join(&r["dir"]);
        let s = summary(&point_dir);
        // The flag applies to every point, the varied keys to their own.
        assert_eq!(s["controller"], "pi", "{}", point_dir.display());
        assert_eq!(s["complete"], true);
        assert_eq!(
            s["config_fingerprint"].as_str(),
            Some(r["config_fingerprint"].as_str())
        );
        let config = std::fs::read_to_string(point_dir.join("config.toml")).expect("config");
        let kp: f64 = r["controller.pi.kp_v_per_m"].parse().expect("kp");
        assert!(config.contains(&format!("kp_v_per_m = {kp:?}")), "{config}");
        assert_eq!(s["seed"].to_string(), r["seed"]);
        // The row's metric is the point's own.
        let ae: Vec<f64> = s["tracking"]
            .as_array()
            .expect("tracking")
            .iter()
            .map(|t| t["ae_mm"].as_f64().expect("ae"))
            .collect();
        let mean = ae.iter().sum::<f64>() / ae.len() as f64;
        let row_mean: f64 = r["mean_ae_mm"].parse().expect("mean ae");
        assert!((mean - row_mean).abs() < 1e-5, "{mean} vs {row_mean}");
        seen.push((kp as u64, r["seed"].clone()));
    }
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 8, "every combination once: {seen:?}");
    // A larger gain tracks closer: the sweep sees the effect it was made for.
    let mean_of = |kp: &str| -> f64 {
        let ae: Vec<f64> = rows
            .iter()
            .filter(|r| r["controller.pi.kp_v_per_m"] == kp)
            .map(|r| r["mean_ae_mm"].parse::<f64>().expect("ae"))
            .collect();
        ae.iter().sum::<f64>() / ae.len() as f64
    };
    assert!(mean_of("1000.0") < mean_of("600.0"));
    // A point in a thread of the pool computes what `sim` computes from its config.toml.
    let point_dir = out.join(&rows[5]["dir"]);
    let replay = dir.join("replay");
    let (status, stderr) = run_to_end(
        &[
            "sim",
            point_dir.join("config.toml").to_str().expect("utf-8"),
            "--out",
            replay.to_str().expect("utf-8"),
            "--quiet",
        ],
        Duration::from_secs(60),
    );
    assert!(status.success(), "{stderr}");
    assert_eq!(
        summary(&replay)["trace_sha256"],
        summary(&point_dir)["trace_sha256"]
    );
    let report = std::fs::read_to_string(out.join("report.html")).expect("report");
    for key in ["controller_pi_kp_v_per_m", "seed"] {
        let plot = format!("sweep-{key}-mean_ae_mm.svg");
        assert!(report.contains(&plot), "{plot} on the page");
        let svg = std::fs::read_to_string(out.join(&plot)).expect("plot");
        assert!(svg.contains("<polyline"), "{plot} has a line");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_input_is_refused_before_anything_runs() {
    let dir = scratch(&face_name("sweep-bad"));
    for (text, says) in [
        (
            "preset = \"paper-rig\"\n[vary]\n\"controller.pi.kpp\" = [1.0]\n",
            "controller.pi.kpp",
        ),
        (
            "preset = \"paper-rig\"\n[vary]\n\"controller.pi.kp_v_per_m\" = [800.0, -5.0]\n",
            "controller.pi.kp_v_per_m",
        ),
        ("preset = \"paper-rig\"\n[vary]\nseed = []\n", "empty"),
        ("[vary]\nseed = [1]\n", "names no base"),
        (
            "preset = \"paper-rig\"\npoints = \"missing.csv\"\n",
            "missing.csv",
        ),
    ] {
        let file = write(&dir, "bad.toml", text);
        let out = dir.join("out-bad");
        let (status, stderr) = run_to_end(
            &[
                "sweep",
                file.to_str().expect("utf-8"),
                "--out",
                out.to_str().expect("utf-8"),
            ],
            Duration::from_secs(60),
        );
        assert!(!status.success(), "{text}");
        assert!(stderr.contains(says), "{text}: {stderr}");
        assert!(!out.exists(), "{text}: nothing was started");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_sweep_stopped_by_ctrl_c_resumes_without_running_a_finished_point_again() {
    let dir = scratch(&face_name("sweep-resume"));
    let file = write(
        &dir,
        "seeds.toml",
        "preset = \"face\"\n[vary]\nseed = { seeds = 4 }\n",
    );
    let out = dir.join("out");
    let args = [
        "sweep",
        file.to_str().expect("utf-8"),
        "--duration",
        "12",
        "--jobs",
        "1",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    let mut child = Command::new(LONGWALL)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let finished = |out: &Path| -> Vec<(PathBuf, Vec<u8>, std::time::SystemTime)> {
        let mut found = Vec::new();
        for e in std::fs::read_dir(out.join("points"))
            .into_iter()
            .flatten()
            .flatten()
        {
            let path = e.path().join("summary.json");
            if let Ok(bytes) = std::fs::read(&path)
                && String::from_utf8_lossy(&bytes).contains("\"complete\": true")
            {
                let modified = std::fs::metadata(&path)
                    .and_then(|m| m.modified())
                    .expect("mtime");
                found.push((path, bytes, modified));
            }
        }
        found.sort();
        found
    };
    wait_until(Duration::from_secs(120), "a finished point", || {
        !finished(&out).is_empty()
    });
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(sent.success());
    let status = wait_with_watchdog(&mut child, Duration::from_secs(60), "the stopped sweep");
    assert_eq!(status.code(), Some(130), "a stopped sweep says so");
    let before = finished(&out);
    assert!(
        !before.is_empty() && before.len() < 4,
        "stopped midway: {} finished",
        before.len()
    );
    let (status, stderr) = run_to_end(&args, Duration::from_secs(240));
    assert!(status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("({} already done", before.len())),
        "{stderr}"
    );
    let after = finished(&out);
    assert_eq!(after.len(), 4);
    for (path, bytes, modified) in &before {
        let again = after
            .iter()
            .find(|(p, _, _)| p == path)
            .expect("still there");
        assert_eq!(
            (&again.1, again.2),
            (bytes, *modified),
            "{} was not run again",
            path.display()
        );
    }
    assert_eq!(table(&out).len(), 4);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_sweep_files_in_deploy_are_valid() {
    let deploy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/sweeps");
    let mut n = 0;
    for entry in std::fs::read_dir(&deploy).expect("deploy/sweeps") {
        let path = entry.expect("entry").path();
        let (status, stderr) = run_to_end(
            &[
                "sweep",
                path.to_str().expect("utf-8"),
                "--out",
                "/nonexistent/never-written",
                "--dry-run",
            ],
            Duration::from_secs(60),
        );
        assert!(status.success(), "{}: {stderr}", path.display());
        n += 1;
    }
    assert!(n >= 2, "the sweeps the README names");
}
