//! `longwall export DIR --mcap` read back by an independent reader: Python's `mcap` package
//! and `jsonschema` (scripts/check-mcap.py) check every message against its channel's schema
//! and against trace.csv and summary.json, value for value; the same check fails on a trace
//! changed after the export, and the export refuses a directory that holds no run.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::*;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// scripts/check-mcap.py on a run directory and its MCAP file: success, and what it printed.
fn check(dir: &Path, file: &Path) -> (bool, String) {
    let python = python_with(
        "mcap, jsonschema",
        "python3 -m pip install mcap==1.6.0 jsonschema",
    );
    let out = Command::new(python)
        .arg(repo().join("scripts/check-mcap.py"))
        .args([dir, file])
        .output()
        .expect("run the checker");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn an_exported_run_reads_back_as_its_trace_and_its_faults() {
    let face = face_name("export");
    let dir = scratch(&face);
    let run = dir.join("run");
    let run_arg = run.to_str().expect("utf8");
    // A dropout degrades support 2 at 1.5 s; it recovers when its readings return.
    let (status, err) = run_to_end(
        &[
            "sim",
            "--preset",
            "face",
            "--supports",
            "4",
            "--duration",
            "4",
            "--fault",
            "dropout:2@1.5+0.5",
            "--record-every",
            "10",
            "--quiet",
            "--out",
            run_arg,
        ],
        Duration::from_secs(60),
    );
    assert!(status.success(), "{err}");
    let (status, err) = run_to_end(&["export", run_arg, "--mcap"], Duration::from_secs(60));
    assert!(status.success(), "{err}");
    let file = run.join("run.mcap");
    let (ok, said) = check(&run, &file);
    assert!(ok, "{said}");
    assert!(
        said.contains("1600 support messages, 400 face, 2 faults"),
        "{said}"
    );

    // One stroke of the trace moved by a micrometre after the export: the check must see it.
    let trace = run.join("trace.csv");
    let text = std::fs::read_to_string(&trace).expect("trace.csv");
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut fields: Vec<String> = lines[5].split(',').map(str::to_owned).collect();
    let y: f64 = fields[3].parse().expect("y_m");
    fields[3] = (y + 1e-6).to_string();
    lines[5] = fields.join(",");
    std::fs::write(&trace, lines.join("\n") + "\n").expect("write");
    let (ok, said) = check(&run, &file);
    assert!(
        !ok && said.contains("y_m is"),
        "a changed trace passed: {said}"
    );

    // No run there: refused, naming the directory.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let (status, err) = run_to_end(
        &["export", empty.to_str().expect("utf8"), "--mcap"],
        Duration::from_secs(30),
    );
    assert!(!status.success());
    assert!(err.contains("empty"), "unclear refusal: {err}");
    let _ = std::fs::remove_dir_all(dir);
}
