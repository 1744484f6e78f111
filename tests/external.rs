//! A controller in another process and language (`controller.kind = "external"`): the paper's
//! PI in Python (examples/python/controller.py) reproduces `--controller pi`'s trace bit for bit
//! in `sim` and in `run`; a Python process killed mid-run leaves its supports in their safe
//! state, named and counted, and the face finishes; in real time a late answer is a miss, and
//! its support stays in service; a face whose controller process does not answer is refused
//! before it starts. Each test has a channel and a face of its own, and
//! removes the channel's files when it ends, also when it fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::RwLock;
use std::time::Duration;

use common::*;

/// The real-time test runs alone: its controller process answers at normal priority, and the
/// other tests' faces on the same two cores could hold it past its answer timeout.
static ALONE: RwLock<()> = RwLock::new(());

/// The other tests share the machine with each other, not with the real-time one.
fn beside_others() -> std::sync::RwLockReadGuard<'static, ()> {
    ALONE.read().unwrap_or_else(|e| e.into_inner())
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// The Python controller on one channel, killed (and its channel's files removed) on drop.
struct Controller {
    child: Option<Child>,
    channel: String,
}

impl Controller {
    fn start(channel: &str, extra: &[&str]) -> Self {
        let script = repo("examples/python/controller.py");
        let mut args = vec![
            script.to_str().expect("utf8").to_owned(),
            "--channel".to_owned(),
            channel.to_owned(),
            "--supports".to_owned(),
            "3".to_owned(),
        ];
        args.extend(extra.iter().map(|s| (*s).to_owned()));
        let child = Command::new(python_with_iceoryx2())
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn the Python controller");
        Self {
            child: Some(child),
            channel: channel.to_owned(),
        }
    }

    /// Whether the process has gone by now (it kills itself in the drill).
    fn is_gone(&mut self) -> bool {
        self.child
            .as_mut()
            .is_some_and(|c| c.try_wait().ok().flatten().is_some())
    }
}

impl Drop for Controller {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        remove_channel_files(&self.channel);
    }
}

/// Every iceoryx2 file of a channel (prefix `iox2_lw_ext-<channel>_`).
fn channel_files(channel: &str) -> Vec<PathBuf> {
    let prefix = format!("iox2_lw_ext-{channel}_");
    let mut found = Vec::new();
    let mut dirs = vec![PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                dirs.push(entry.path());
            } else if entry.file_name().to_string_lossy().starts_with(&prefix) {
                found.push(entry.path());
            }
        }
    }
    found
}

fn remove_channel_files(channel: &str) {
    for f in channel_files(channel) {
        let _ = std::fs::remove_file(f);
    }
}

/// deploy/external-pi.toml on `channel`, with `answer_timeout_ms` and `startup_timeout_s`.
fn config(dir: &Path, channel: &str, answer_ms: f64, startup_s: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo("deploy/external-pi.toml"))
        .expect("deploy/external-pi.toml")
        .replace("channel = \"pi\"", &format!("channel = \"{channel}\""))
        .replace(
            "answer_timeout_ms = 500.0",
            &format!("answer_timeout_ms = {answer_ms:?}"),
        )
        .replace(
            "startup_timeout_s = 10.0",
            &format!("startup_timeout_s = {startup_s:?}"),
        );
    assert!(text.contains(&format!("channel = \"{channel}\"")));
    let path = dir.join("external.toml");
    std::fs::write(&path, text).expect("write config");
    path
}

/// `longwall run CONFIG --quiet --face FACE --out OUT` and `extra`, to its end (two minutes
/// at most): its exit status and stderr.
fn run_face(
    cfg: &Path,
    face: &str,
    out: &Path,
    extra: &[&str],
) -> (std::process::ExitStatus, String) {
    let mut args = vec![
        "run",
        cfg.to_str().expect("utf8"),
        "--quiet",
        "--face",
        face,
        "--out",
        out.to_str().expect("utf8"),
    ];
    args.extend_from_slice(extra);
    run_to_end(&args, Duration::from_secs(120))
}

fn hash(dir: &Path) -> serde_json::Value {
    summary(dir)["trace_sha256"].clone()
}

#[test]
fn the_python_pi_reproduces_the_built_in_pi_in_sim_and_in_run() {
    let _shared = beside_others();
    let face = face_name("extpi");
    let channel = face.clone();
    let dir = scratch(&face);
    let _controller = Controller::start(&channel, &[]);
    let cfg = config(&dir, &channel, 500.0, 20.0);
    let cfg = cfg.to_str().expect("utf8");
    let (pi, sim, run) = (dir.join("pi"), dir.join("sim"), dir.join("run"));
    let limit = Duration::from_secs(120);
    let pi_args = [
        "sim",
        "--quiet",
        "--preset",
        "paper-rig",
        "--controller",
        "pi",
        "--out",
    ];
    let (status, err) = run_to_end(
        &[&pi_args[..], &[pi.to_str().expect("utf8")]].concat(),
        limit,
    );
    assert!(status.success(), "{err}");
    let (status, err) = run_to_end(
        &["sim", cfg, "--quiet", "--out", sim.to_str().expect("utf8")],
        limit,
    );
    assert!(status.success(), "sim with the Python PI: {err}");
    let (status, err) = run_face(Path::new(cfg), &face, &run, &[]);
    assert!(status.success(), "run with the Python PI: {err}");
    assert_eq!(summary(&sim)["controller"], "external");
    assert_eq!(
        hash(&sim),
        hash(&pi),
        "sim with the Python PI differs from --controller pi"
    );
    assert_eq!(
        hash(&run),
        hash(&pi),
        "run with the Python PI differs from --controller pi"
    );
    let r = summary(&run);
    assert_eq!(
        (
            r["complete"].clone(),
            r["faults"]["missed_commands"].clone()
        ),
        (true.into(), 0.into())
    );
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_python_controller_killed_mid_run_leaves_its_supports_safe_and_the_face_finishes() {
    let _shared = beside_others();
    let face = face_name("extkill");
    let channel = face.clone();
    let dir = scratch(&face);
    // It SIGKILLs itself when the request of tick 4000 (4 s, mid-push) arrives.
    let mut controller = Controller::start(&channel, &["--die-at-tick", "4000"]);
    let cfg = config(&dir, &channel, 200.0, 20.0);
    let run = dir.join("run");
    let (status, err) = run_face(&cfg, &face, &run, &[]);
    assert!(status.success(), "the face did not finish: {err}");
    assert!(
        controller.is_gone(),
        "the drill did not kill the Python controller"
    );
    let s = summary(&run);
    assert_eq!(s["complete"], true);
    let degraded = s["faults"]["degraded"].as_array().expect("degraded");
    let mut failed: Vec<u64> = degraded
        .iter()
        .filter(|d| d["reason"] == "controller-failed")
        .map(|d| {
            assert_eq!(d["tick"], 4000, "{d}");
            d["support"].as_u64().expect("support")
        })
        .collect();
    failed.sort_unstable();
    assert_eq!(failed, [0, 1, 2], "{degraded:?}");
    // Counted: from tick 4000 to the end of the 9 s run, every support in its safe state.
    assert_eq!(s["faults"]["safe_ticks"], 3 * (9000 - 4000));
    for j in 0..3 {
        assert!(
            err.contains(&format!("support {j}: its controller failed")),
            "support {j} not named:\n{err}"
        );
    }
    assert!(
        err.contains("no answer on `longwall-ext/"),
        "the reason is not given:\n{err}"
    );
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

/// In real time a late answer is a miss: the support applies its safe command that tick and
/// counts it, and stays in service while its misses last less than `answer_timeout_ms`. At
/// 200 Hz the controller answers the requests of tick 800 (4 s, mid-push) 60 ms late, each of
/// the three, so every support misses at least the 12 ticks of its own late answer, and the
/// face still finishes its push.
#[test]
fn in_real_time_a_late_answer_is_a_miss_and_the_support_stays_in_service() {
    let _alone = ALONE.write().unwrap_or_else(|e| e.into_inner());
    let face = face_name("extlate");
    let channel = face.clone();
    let dir = scratch(&face);
    let _controller = Controller::start(&channel, &["--late-at-tick", "800", "--late-ms", "60"]);
    let cfg = config(&dir, &channel, 500.0, 20.0);
    let text = std::fs::read_to_string(&cfg)
        .expect("config")
        .replace("dt_control_s = 0.001", "dt_control_s = 0.005");
    assert!(text.contains("dt_control_s = 0.005"));
    std::fs::write(&cfg, text).expect("write config");
    let run = dir.join("run");
    let (status, err) = run_face(&cfg, &face, &run, &["--mode", "realtime"]);
    assert!(status.success(), "the face did not finish: {err}");
    let s = summary(&run);
    assert_eq!(s["complete"], true);
    assert_eq!(
        s["faults"]["degraded"],
        serde_json::json!([]),
        "a late answer took a support out of service"
    );
    let safe = s["faults"]["safe_ticks"].as_u64().expect("safe_ticks");
    assert!(
        safe >= 3 * 12,
        "{safe} safe ticks: the late answers were not missed"
    );
    for (j, e) in s["face"]["final_error_mm"]
        .as_array()
        .expect("final errors")
        .iter()
        .enumerate()
    {
        let e = e.as_f64().expect("a push has a target");
        assert!(e.abs() < 2.0, "support {j} ended {e} mm from its target");
    }
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_face_whose_controller_process_does_not_answer_is_refused_before_it_starts() {
    let _shared = beside_others();
    let face = face_name("extnone");
    let channel = face.clone();
    let dir = scratch(&face);
    let cfg = config(&dir, &channel, 500.0, 0.3);
    let cfg = cfg.to_str().expect("utf8");
    for command in ["sim", "run", "check"] {
        let out = dir.join(command);
        let mut args = vec![command, cfg];
        if command != "check" {
            args.extend_from_slice(&["--quiet", "--out", out.to_str().expect("utf8")]);
        }
        if command == "run" {
            args.extend_from_slice(&["--face", &face]);
        }
        let (status, err) = run_to_end(&args, Duration::from_secs(60));
        assert!(
            !status.success(),
            "{command} started without its controller"
        );
        assert!(
            err.contains(
                "controller.external.startup_timeout_s: no process answered on `longwall-ext/"
            ) && err.contains("within 0.3 s"),
            "{command}: {err}"
        );
        assert!(!out.exists(), "{command} made a run directory");
    }
    remove_channel_files(&channel);
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}
