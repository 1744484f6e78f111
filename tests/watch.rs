//! `longwall watch` on a running face, in a real terminal: tmux (a server of the test's own,
//! 80 × 24) runs the view while `longwall run` runs a 50-support `longwall` face, and
//! `capture-pane` reads the screen. The view shows the supports' rows and leaves the face's
//! trace as it is without it (the same hash as `sim`); a support killed under it shows as
//! restarting. Without a face, or with a bad name, the command says so.

mod common;

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::*;

/// The face for both runs: 50 supports of the `longwall` preset; its first pushes start at
/// 5 s, so by 10 s a few supports move.
const FACE_50: [&str; 8] = [
    "--preset",
    "longwall",
    "--supports",
    "50",
    "--duration",
    "10",
    "--record-every",
    "50",
];

/// A tmux server of one test's own (its own socket), killed when the test ends, also when it
/// fails.
struct Tmux {
    socket: String,
}

impl Tmux {
    /// A detached session of 80 × 24 running `shell`.
    fn start(test: &str, shell: &str) -> Self {
        let tmux = Self {
            socket: format!("lw-{}-{test}", std::process::id()),
        };
        let out = tmux.command(&[
            "new-session",
            "-d",
            "-s",
            "watch",
            "-x",
            "80",
            "-y",
            "24",
            shell,
        ]);
        assert!(
            out.status.success(),
            "tmux new-session: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        tmux
    }

    fn command(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket])
            .args(args)
            .output()
            .expect("tmux is installed (.ci/run installs it)")
    }

    fn screen(&self) -> String {
        let out = self.command(&["capture-pane", "-p", "-t", "watch"]);
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.command(&["kill-server"]);
    }
}

/// Run `args` (a `longwall run` of `face` into `dir`) with the view attached in tmux, and
/// return every screen captured while it ran (every 50 ms) and the last one.
fn watched_run(test: &str, face: &str, dir: &Path, extra: &[&str]) -> Vec<String> {
    // The view retries until the face exists, so it attaches as soon as the plant is up.
    let shell = format!(
        "until {LONGWALL} watch {face}; do sleep 0.1; done; sleep 60",
        LONGWALL = LONGWALL
    );
    let tmux = Tmux::start(test, &shell);
    let mut child = Command::new(LONGWALL)
        .args(["run", "--quiet", "--face", face, "--out"])
        .arg(dir)
        .args(FACE_50)
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn longwall run");
    let deadline = Instant::now() + Duration::from_secs(180);
    let mut screens = Vec::new();
    loop {
        screens.push(tmux.screen());
        if child.try_wait().expect("try_wait").is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{test}: the face did not finish within 180 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = child.wait().expect("wait");
    assert!(status.success(), "{test}: longwall run failed");
    // The view says the face ended, then quits on q.
    wait_until(Duration::from_secs(10), "the view to see the end", || {
        let s = tmux.screen();
        screens.push(s.clone());
        s.contains("the face ended")
    });
    let _ = tmux.command(&["send-keys", "-t", "watch", "q"]);
    screens
}

fn trace_hash(dir: &Path) -> String {
    summary(dir)["trace_sha256"]
        .as_str()
        .expect("trace_sha256")
        .to_owned()
}

fn sim_hash(dir: &Path) -> String {
    let mut args = vec!["sim", "--quiet", "--out", dir.to_str().expect("utf8")];
    args.extend_from_slice(&FACE_50);
    let (status, err) = run_to_end(&args, Duration::from_secs(120));
    assert!(status.success(), "sim failed: {err}");
    trace_hash(dir)
}

#[test]
fn the_view_shows_the_rows_of_a_running_face_and_leaves_its_trace_as_it_is() {
    let face = face_name("watch");
    let dir = scratch(&face);
    let screens = watched_run("watch", &face, &dir.join("run"), &[]);
    let running = screens
        .iter()
        .find(|s| s.contains("ticks/s") && !s.contains("the face ended"))
        .unwrap_or_else(|| panic!("no screen of the running face: {screens:?}"));
    assert!(
        running.contains(&format!("longwall watch {face}: 50 supports, tick ")),
        "{running}"
    );
    assert!(running.contains("sup  read mm  plan mm"), "{running}");
    // At 24 lines the rows from support 0 fit below the face line.
    for j in 0..=6 {
        assert!(
            running.contains(&format!("\n{j:>4} -")) || running.contains(&format!("\n{j:>4} +")),
            "support {j}'s row: {running}"
        );
    }
    assert!(
        screens
            .last()
            .is_some_and(|s| s.contains("its last tick (9999) came")),
        "{:?}",
        screens.last()
    );
    assert_eq!(
        trace_hash(&dir.join("run")),
        sim_hash(&dir.join("sim")),
        "the face with the view attached differs from the engine"
    );
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_support_killed_under_the_view_shows_as_restarting() {
    let face = face_name("watchkill");
    let dir = scratch(&face);
    let screens = watched_run("watchkill", &face, &dir.join("run"), &["--kill", "3@4"]);
    assert_eq!(summary(&dir.join("run"))["faults"]["restarts"], 1);
    // Support 3 is in the rows from the start (the cursor is on support 0); its restart is
    // listed among the faults, whether a frame fell in the ticks it was silent or not.
    let shown = screens.iter().any(|s| {
        s.lines().any(|l| {
            l.contains("support   3  RESTART") || (l.starts_with("   3 ") && l.contains("RESTART"))
        })
    });
    assert!(
        shown,
        "support 3 never showed as restarting: {:?}",
        screens.last()
    );
    assert!(
        screens.last().is_some_and(|s| s
            .lines()
            .any(|l| l.starts_with("   3 ") && l.contains("↻1"))),
        "{:?}",
        screens.last()
    );
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn without_a_face_the_view_says_so() {
    let out = Command::new(LONGWALL)
        .args(["watch", "nosuchface"])
        .output()
        .expect("spawn longwall watch");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no face `nosuchface` is running here"),
        "{err}"
    );
    let out = Command::new(LONGWALL)
        .args(["watch", "no such face"])
        .output()
        .expect("spawn longwall watch");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("face name `no such face` is not valid"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
