//! What the end-to-end tests share: the binaries, scratch directories, watchdogs, and the
//! checks that a face left nothing behind. Each test file uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

pub const LONGWALL: &str = env!("CARGO_BIN_EXE_longwall");

/// A runtime binary (package `runtime`) beside `longwall` in the same target directory.
/// `cargo test --workspace` builds it (package `runtime` has a test of its own); a run of this
/// package's tests alone needs `cargo build --release --bins` first.
pub fn runtime_binary(name: &str) -> PathBuf {
    let path = Path::new(LONGWALL).with_file_name(name);
    assert!(
        path.is_file(),
        "{} is missing: build it with `cargo build --release --bins` (or run `cargo test --workspace`)",
        path.display()
    );
    path
}

pub fn support_binary() -> PathBuf {
    runtime_binary("longwall-support")
}

pub fn face_name(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

pub fn scratch(face: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("longwall-e2e-{face}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Wait for a child, killing it and failing the test after `limit`.
pub fn wait_with_watchdog(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not finish within {} s", limit.as_secs());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn run_to_end(args: &[&str], limit: Duration) -> (ExitStatus, String) {
    let mut child = Command::new(LONGWALL)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn longwall");
    let status = wait_with_watchdog(&mut child, limit, &format!("longwall {args:?}"));
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut stderr);
    }
    (status, stderr)
}

pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .unwrap_or_else(|e| panic!("{}/summary.json: {e}", dir.display()));
    serde_json::from_str(&text).expect("summary is JSON")
}

/// Every file this face could have left: iceoryx2's (by the face's file prefix) and the block.
pub fn leftovers(face: &str) -> Vec<PathBuf> {
    let prefix = format!("iox2_lw_{face}_");
    let block = format!("longwall-{face}.lockstep");
    let mut found = Vec::new();
    let mut dirs = vec![PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                dirs.push(entry.path());
            } else if name.starts_with(&prefix) || name == block {
                found.push(entry.path());
            }
        }
    }
    found
}

pub fn assert_clean(face: &str) {
    let left = leftovers(face);
    assert!(left.is_empty(), "face {face} left files behind: {left:?}");
}

pub fn wait_until(limit: Duration, what: &str, mut ready: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !ready() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Start `longwall run` on a face of `supports` supports for `duration_s` and wait until it
/// ticks (its lockstep block exists and the plant has opened the trace).
pub fn start_face(
    face: &str,
    run_dir: &Path,
    supports: usize,
    duration_s: u64,
    capture_stderr: bool,
) -> Child {
    let run = Command::new(LONGWALL)
        .args([
            "run",
            "--quiet",
            "--preset",
            "face",
            "--supports",
            &supports.to_string(),
            "--duration",
            &duration_s.to_string(),
            "--face",
            face,
            "--out",
            run_dir.to_str().expect("utf8"),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(if capture_stderr {
            Stdio::piped()
        } else {
            Stdio::inherit()
        })
        .spawn()
        .expect("spawn run");
    let block = PathBuf::from(format!("/dev/shm/longwall-{face}.lockstep"));
    wait_until(Duration::from_secs(60), "the face to start", || {
        block.exists() && run_dir.join("trace.csv").exists()
    });
    run
}

/// The pids (and command lines) of the live processes of a face, empty when there are none.
pub fn face_processes(face: &str) -> String {
    // `--` ends pgrep's options: the pattern itself starts with dashes.
    let out = Command::new("pgrep")
        .args(["-a", "-f", "--", &format!("--face {face} ")])
        .output()
        .expect("pgrep");
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "pgrep failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

/// Start `longwall-support` for `id` on `face` with `config`, which must be refused; its stderr.
pub fn refused_support(config: &Path, face: &str, id: usize, what: &str) -> String {
    let out = Command::new(support_binary())
        .args([
            "--config",
            config.to_str().expect("utf8"),
            "--face",
            face,
            "--id",
            &id.to_string(),
        ])
        .output()
        .expect("spawn support");
    assert!(!out.status.success(), "{what} must be refused");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// SIGKILL the one process whose command line matches `pattern`.
pub fn sigkill_matching(pattern: &str) {
    let pgrep = Command::new("pgrep")
        .args(["-f", pattern])
        .output()
        .expect("pgrep");
    let pid = String::from_utf8_lossy(&pgrep.stdout)
        .lines()
        .next()
        .map(str::to_owned)
        .unwrap_or_else(|| panic!("no process matches {pattern}"));
    assert!(
        Command::new("kill")
            .args(["-KILL", &pid])
            .status()
            .expect("kill")
            .success()
    );
}

/// Run `longwall bench ARGS --out DIR` under the watchdog; its pid (benchmarks name their faces
/// after it) and its bench.json.
pub fn run_bench(args: &[&str], dir: &Path) -> (u32, serde_json::Value) {
    let mut child = Command::new(LONGWALL)
        .arg("bench")
        .args(args)
        .args(["--out", dir.to_str().expect("utf8")])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn bench");
    let pid = child.id();
    let status = wait_with_watchdog(&mut child, Duration::from_secs(120), "longwall bench");
    assert!(status.success(), "longwall bench {args:?} failed: {status}");
    let report =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench.json")).expect("bench.json"))
            .expect("json");
    (pid, report)
}

/// What `longwall run` does after its children exit, for tests that start processes by hand.
pub fn wire_cleanup(face: &str) {
    let status = Command::new(LONGWALL)
        .args(["cleanup", face])
        .status()
        .expect("spawn cleanup");
    assert!(status.success(), "longwall cleanup {face} failed");
}

/// `longwall run` and `longwall sim` produce the same trace, bit for bit.
/// Returns the engine run's summary.
pub fn assert_run_equals_sim(test: &str, scenario: &[&str]) -> serde_json::Value {
    let face = face_name(test);
    let dir = scratch(&face);
    let (sim_dir, run_dir) = (dir.join("sim"), dir.join("run"));
    let mut sim_args = vec!["sim", "--quiet", "--out", sim_dir.to_str().expect("utf8")];
    sim_args.extend_from_slice(scenario);
    let (status, err) = run_to_end(&sim_args, Duration::from_secs(120));
    assert!(status.success(), "sim failed: {err}");
    let mut run_args = vec![
        "run",
        "--quiet",
        "--face",
        &face,
        "--out",
        run_dir.to_str().expect("utf8"),
    ];
    run_args.extend_from_slice(scenario);
    // A hang guard, not a timing: 40 support processes over 130 s of face take about 150 s
    // on an idle 2-core machine, and more than 240 s when it is busy.
    let (status, err) = run_to_end(&run_args, Duration::from_secs(600));
    assert!(status.success(), "run failed: {err}");
    let (s, r) = (summary(&sim_dir), summary(&run_dir));
    assert_eq!(r["mode"], "lockstep");
    assert_eq!(r["complete"], true);
    assert_eq!(s["ticks"], r["ticks"]);
    assert_eq!(
        s["trace_sha256"], r["trace_sha256"],
        "{test}: the distributed run differs from the engine"
    );
    assert_eq!(r["faults"]["missed_commands"], 0);
    assert!(
        r["runtime"]["ticks_per_s"]
            .as_f64()
            .is_some_and(|t| t > 0.0)
    );
    assert!(r["runtime"]["startup_s"].as_f64().is_some());
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
    s
}

/// The Python interpreter (`LONGWALL_PYTHON`, or `python3`) with `module`; the test fails with
/// `install` as the fix otherwise.
pub fn python_with(module: &str, install: &str) -> String {
    let python = std::env::var("LONGWALL_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let probe = Command::new(&python)
        .args(["-c", &format!("import {module}")])
        .output();
    assert!(
        probe.as_ref().is_ok_and(|o| o.status.success()),
        "{python} cannot import {module}: install it with `{install}` (or point LONGWALL_PYTHON at such an interpreter)"
    );
    python
}

/// The Python interpreter with the `iceoryx2` package of the crate's version (0.10.0):
/// `LONGWALL_PYTHON`, or `python3`; the test fails with how to install it otherwise.
pub fn python_with_iceoryx2() -> String {
    let python = std::env::var("LONGWALL_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let probe = Command::new(&python)
        .args(["-c", "import iceoryx2"])
        .output();
    assert!(
        probe.as_ref().is_ok_and(|o| o.status.success()),
        "{python} cannot import iceoryx2: install it with `python3 -m pip install iceoryx2==0.10.0` (or point LONGWALL_PYTHON at such an interpreter)"
    );
    python
}
