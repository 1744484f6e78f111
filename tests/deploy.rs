//! The deploy files as a deployment uses them: the preset files and the documented example
//! config in sync with the code, the systemd units accepted by `systemd-analyze verify`, and the
//! units' own command lines running a face.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::*;

/// The deploy files: the example config documents exactly the `face` preset (so its values are
/// the defaults), the preset files are what `longwall preset` prints, and `systemd-analyze
/// verify` accepts the units (with their paths pointed at this build).
#[test]
fn deploy_files_are_in_sync_and_valid() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let example = std::fs::read_to_string(root.join("deploy/example.toml")).expect("example.toml");
    let example = scenario::Config::from_toml(&example).expect("example.toml parses");
    assert_eq!(
        example,
        scenario::presets::face(),
        "deploy/example.toml must equal the face preset: regenerate its values"
    );
    for name in scenario::presets::NAMES {
        let out = Command::new(LONGWALL)
            .args(["preset", name])
            .output()
            .expect("longwall preset");
        assert!(out.status.success());
        let file = std::fs::read_to_string(root.join(format!("deploy/presets/{name}.toml")))
            .expect("preset file");
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            file,
            "deploy/presets/{name}.toml is stale: `longwall preset {name} > deploy/presets/{name}.toml`"
        );
    }
    // The face across hosts: the 40-support face, split in two halves.
    let two = std::fs::read_to_string(root.join("deploy/hosts/two-hosts.toml")).expect("two-hosts");
    let two = scenario::Config::from_toml(&two)
        .expect("two-hosts.toml parses")
        .validate()
        .expect("two-hosts.toml is valid");
    assert_eq!(two.face.supports, 40);
    assert_eq!(
        two.hosts.iter().map(|h| h.supports).collect::<Vec<_>>(),
        [[0, 19], [20, 39]]
    );
    // Between machines the example is mutual TLS, with the files the docs name.
    assert!(two.hosts.iter().all(scenario::config::HostSpec::is_tls));
    let link = two.hosts_link.as_ref().expect("[hosts_link]");
    assert_eq!(
        link.ca_certificate.as_deref(),
        Some("/etc/longwall/certs/ca.crt")
    );
    let lo = std::fs::read_to_string(root.join("deploy/hosts/loopback.toml")).expect("loopback");
    let lo = scenario::Config::from_toml(&lo)
        .expect("loopback.toml parses")
        .validate()
        .expect("loopback.toml is valid");
    assert!(
        lo.hosts
            .iter()
            .all(|h| h.endpoint.starts_with("tcp/127.0.0.1:"))
    );
    let units = std::env::temp_dir().join(format!("longwall-units-{}", std::process::id()));
    std::fs::create_dir_all(&units).expect("dir");
    let bin_dir = Path::new(LONGWALL)
        .parent()
        .expect("bin dir")
        .display()
        .to_string();
    let env_file = root
        .join("deploy/systemd/longwall.env")
        .canonicalize()
        .expect("env file")
        .display()
        .to_string();
    for unit in [
        "longwall-plant.service",
        "longwall-support@.service",
        "longwall-host@.service",
        "longwall-gateway.service",
        "longwall-face.target",
    ] {
        let text = std::fs::read_to_string(root.join("deploy/systemd").join(unit)).expect("unit");
        let text = text
            .replace("/usr/local/bin", &bin_dir)
            .replace("/etc/longwall/longwall.env", &env_file);
        std::fs::write(units.join(unit), text).expect("write");
    }
    let out = Command::new("systemd-analyze")
        .current_dir(&units)
        .args([
            "verify",
            "longwall-plant.service",
            "longwall-support@3.service",
            "longwall-host@b.service",
            "longwall-gateway.service",
            "longwall-face.target",
        ])
        .output()
        .expect("systemd-analyze (Debian package systemd) must be installed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.trim().is_empty(),
        "systemd-analyze verify: {stderr}"
    );
    let _ = std::fs::remove_dir_all(units);
}

fn unit(name: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/systemd");
    std::fs::read_to_string(root.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The value of `key=` in a unit file.
fn unit_value(text: &str, key: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key}= in the unit"))
        .to_owned()
}

/// The plant's and the support's default startup timeout, from their --help.
fn default_startup_timeout(binary: &Path) -> String {
    let help = Command::new(binary).arg("--help").output().expect("--help");
    let text = String::from_utf8_lossy(&help.stdout).replace('\n', " ");
    let at = text
        .find("--startup-timeout-s")
        .expect("the flag is documented");
    let rest = &text[at..];
    let start = rest.find("[default: ").expect("with its default") + "[default: ".len();
    rest[start..].split(']').next().expect("a value").to_owned()
}

/// The units run as the system user `longwall`, and the plant's and supports' startup
/// timeouts agree with each other, with the binaries' defaults and with TimeoutStartSec.
#[test]
fn the_units_agree_on_their_user_and_timeouts() {
    let plant = unit("longwall-plant.service");
    for (name, binary) in [
        ("longwall-plant.service", runtime_binary("longwall-plant")),
        (
            "longwall-support@.service",
            runtime_binary("longwall-support"),
        ),
    ] {
        let text = unit(name);
        assert_eq!(unit_value(&text, "User"), "longwall", "{name}");
        let timeout = unit_value(&text, "TimeoutStartSec");
        let exec = unit_value(&text, "ExecStart");
        assert!(
            exec.contains(&format!("--startup-timeout-s {timeout}")),
            "{name}: ExecStart and TimeoutStartSec disagree"
        );
        assert_eq!(default_startup_timeout(&binary), timeout, "{name}");
        assert_eq!(
            unit_value(&text, "TimeoutStopSec"),
            unit_value(&plant, "TimeoutStopSec"),
            "{name}"
        );
    }
    // The gateway's flag is the plant's and the supports' (FaceProcess), with their default.
    let gateway = unit("longwall-gateway.service");
    assert_eq!(unit_value(&gateway, "User"), "longwall");
    let timeout = unit_value(&gateway, "TimeoutStartSec");
    assert!(unit_value(&gateway, "ExecStart").contains(&format!("--startup-timeout-s {timeout}")));
    assert_eq!(
        timeout,
        default_startup_timeout(&runtime_binary("longwall-support"))
    );
    assert_eq!(
        unit_value(&gateway, "TimeoutStopSec"),
        unit_value(&plant, "TimeoutStopSec")
    );
    // `longwall host` passes its agent and supports the binaries' default startup timeout.
    let host = unit("longwall-host@.service");
    assert_eq!(unit_value(&host, "User"), "longwall");
    assert_eq!(unit_value(&host, "Group"), "longwall");
    assert_eq!(
        unit_value(&host, "TimeoutStartSec"),
        default_startup_timeout(&runtime_binary("longwall-support"))
    );
    assert_eq!(
        unit_value(&host, "TimeoutStopSec"),
        unit_value(&plant, "TimeoutStopSec")
    );
    assert_eq!(
        unit_value(&host, "EnvironmentFile"),
        unit_value(&plant, "EnvironmentFile")
    );
}

/// install.sh checks its inputs before it installs anything: it finds the binaries under
/// CARGO_TARGET_DIR, refuses a config whose face is not of N supports, and a remote host that
/// the config does not list or that runs the plant.
#[test]
fn install_refuses_a_config_of_another_size() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let target = Path::new(LONGWALL)
        .parent()
        .and_then(Path::parent)
        .expect("target dir");
    let install = |n: &str, target: &Path| {
        Command::new("bash")
            .current_dir(&root)
            .env("CARGO_TARGET_DIR", target)
            .args(["deploy/systemd/install.sh", n, "deploy/presets/face.toml"])
            .output()
            .expect("bash")
    };
    let out = install("5", target);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("a face of 100 supports, not 5"),
        "unclear refusal: {err}"
    );
    let out = install("100", Path::new("/nonexistent-target"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("/nonexistent-target/release/longwall is missing"),
        "{err}"
    );
    // A remote host must be one of the config's [[hosts]], and not the plant's.
    let install_host = |name: &str| {
        Command::new("bash")
            .current_dir(&root)
            .env("CARGO_TARGET_DIR", target)
            .args([
                "deploy/systemd/install.sh",
                "--host",
                name,
                "deploy/hosts/loopback.toml",
            ])
            .output()
            .expect("bash")
    };
    for (name, why) in [
        ("c", "has no host `c` in its [[hosts]] (it lists: a,b)"),
        ("a", "host `a` runs the plant"),
    ] {
        let out = install_host(name);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(why),
            "--host {name}: {err}"
        );
    }
}

/// A unit's ExecStart for this machine: the binaries of this build, the config, the face, the
/// instance (a support's id, a host's name) and the state directory given.
fn exec_line(text: &str, config: &Path, face: &str, instance: &str, state: &Path) -> Vec<String> {
    let bin_dir = Path::new(LONGWALL).parent().expect("bin dir");
    unit_value(text, "ExecStart")
        .replace("/usr/local/bin", &bin_dir.display().to_string())
        .replace("${LONGWALL_CONFIG}", &config.display().to_string())
        .replace("${LONGWALL_FACE}", face)
        .replace("%i", instance)
        .replace("/var/lib/longwall", &state.display().to_string())
        .split_whitespace()
        .map(str::to_owned)
        .collect()
}

/// The plant and the supports of `config` started as the units start them (the support unit's
/// text given); the run directory the plant wrote, and the supports' stderr.
fn run_units(
    support_unit: &str,
    config: &Path,
    face: &str,
    supports: usize,
    state: &Path,
) -> (PathBuf, String) {
    let spawn = |argv: Vec<String>| {
        Command::new(&argv[0])
            .args(&argv[1..])
            .env("RUST_LOG", "warn")
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let mut plant = spawn(exec_line(
        &unit("longwall-plant.service"),
        config,
        face,
        "",
        state,
    ));
    let mut children: Vec<_> = (0..supports)
        .map(|j| spawn(exec_line(support_unit, config, face, &j.to_string(), state)))
        .collect();
    let status = wait_with_watchdog(&mut plant, Duration::from_secs(120), "the plant unit");
    assert!(status.success(), "the plant failed: {status}");
    let mut stderr = String::new();
    for c in &mut children {
        let status = wait_with_watchdog(c, Duration::from_secs(30), "a support unit");
        assert!(status.success(), "a support failed: {status}");
        use std::io::Read;
        let _ = c.stderr.take().expect("stderr").read_to_string(&mut stderr);
    }
    wire_cleanup(face);
    let runs: Vec<PathBuf> = std::fs::read_dir(state.join("runs"))
        .expect("runs/")
        .flatten()
        .map(|e| e.path())
        .collect();
    let newest = runs
        .into_iter()
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .expect("a run directory");
    (newest, stderr)
}

/// The units' command lines, as written, run a 3-support face twice on one state directory:
/// each run gets its own run and checkpoint directories, and each equals `sim` bit for bit.
/// Then twice more on one shared checkpoint directory: the second run refuses the first run's
/// checkpoints (a warning names the other run) and still equals `sim`.
#[test]
fn the_units_run_a_face_twice_and_each_run_is_its_own() {
    let face = face_name("units");
    let dir = scratch(&face);
    let sim = dir.join("sim");
    let (status, err) = run_to_end(
        &[
            "sim",
            "--quiet",
            "--preset",
            "face",
            "--supports",
            "3",
            "--out",
            sim.to_str().expect("utf8"),
        ],
        Duration::from_secs(60),
    );
    assert!(status.success(), "{err}");
    let config = sim.join("config.toml");
    let expected = summary(&sim)["trace_sha256"].clone();
    let state = dir.join("state");
    std::fs::create_dir_all(state.join("runs")).expect("state");
    let as_written = unit("longwall-support@.service");
    let (first, _) = run_units(&as_written, &config, &face, 3, &state);
    std::thread::sleep(Duration::from_millis(20));
    let (second, _) = run_units(&as_written, &config, &face, 3, &state);
    assert_ne!(first, second, "each run writes its own directory");
    for run in [&first, &second] {
        let s = summary(run);
        assert_eq!(s["complete"], true);
        assert_eq!(
            s["trace_sha256"],
            expected,
            "{} differs from sim",
            run.display()
        );
        let id = s["run_id"].as_str().expect("a run id").to_owned();
        assert!(
            run.ends_with(&id),
            "the run directory is named by its run id"
        );
        let checkpoints = state.join("checkpoints").join(&id);
        assert!(
            checkpoints.join("support-1.ckpt").is_file(),
            "{} has this run's checkpoints",
            checkpoints.display()
        );
    }
    // One checkpoint directory for both runs: the second refuses the first's checkpoints.
    let shared = dir.join("shared");
    std::fs::create_dir_all(shared.join("runs")).expect("shared");
    let fixed = as_written.replace("/checkpoints/{run}", "/checkpoints/all");
    assert_ne!(fixed, as_written);
    let (_, first_err) = run_units(&fixed, &config, &face, 3, &shared);
    assert!(!first_err.contains("refused"), "{first_err}");
    std::thread::sleep(Duration::from_millis(20));
    let (again, again_err) = run_units(&fixed, &config, &face, 3, &shared);
    assert!(
        again_err.contains("belongs to another run"),
        "the old run's checkpoints must be refused: {again_err}"
    );
    assert_eq!(summary(&again)["trace_sha256"], expected);
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

/// A child process killed when the test ends, also when it fails.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The units' command lines, as written, run the loopback face across two hosts: on host a the
/// plant, the gateway and supports 0..=4, on host b `longwall-host@b`. Every process ends
/// cleanly, the plant's run equals `sim` bit for bit with the gateway's hosts.json in its run
/// directory, and host b's state directory holds its share of the run.
#[test]
fn the_host_and_gateway_units_run_a_face_across_hosts() {
    let face = face_name("hostunit");
    let dir = scratch(&face);
    // Ports of this test's own (tests/hosts.rs takes 30 000 and up).
    let port = 20_000 + (std::process::id() % 5_000) as u16 * 2;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let written =
        std::fs::read_to_string(root.join("deploy/hosts/loopback.toml")).expect("loopback.toml");
    let text = written
        .replace("tcp/127.0.0.1:7451", &format!("tcp/127.0.0.1:{port}"))
        .replace("tcp/127.0.0.1:7452", &format!("tcp/127.0.0.1:{}", port + 1));
    assert_eq!(
        text.matches(&format!(":{port}\"")).count(),
        1,
        "host a's endpoint"
    );
    let config = dir.join("face.toml");
    std::fs::write(&config, text).expect("config");
    let sim = dir.join("sim");
    let (status, err) = run_to_end(
        &[
            "sim",
            config.to_str().expect("utf8"),
            "--quiet",
            "--out",
            sim.to_str().expect("utf8"),
        ],
        Duration::from_secs(60),
    );
    assert!(status.success(), "{err}");

    let state = dir.join("state");
    let spawn = |unit_name: &str, instance: &str| {
        let argv = exec_line(&unit(unit_name), &config, &face, instance, &state);
        Killed(
            Command::new(&argv[0])
                .args(&argv[1..])
                .env("RUST_LOG", "warn")
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap_or_else(|e| panic!("{unit_name}: {e}")),
        )
    };
    let mut host_b = spawn("longwall-host@.service", "b");
    let mut plant = spawn("longwall-plant.service", "");
    let mut gateway = spawn("longwall-gateway.service", "");
    let mut supports: Vec<Killed> = (0..5)
        .map(|j| spawn("longwall-support@.service", &j.to_string()))
        .collect();
    let status = wait_with_watchdog(&mut plant.0, Duration::from_secs(120), "the plant unit");
    assert!(status.success(), "the plant ended with {status}");
    for (what, child) in [
        ("the gateway unit", &mut gateway),
        ("the host unit", &mut host_b),
    ]
    .into_iter()
    .chain(supports.iter_mut().map(|s| ("a support unit", s)))
    {
        let status = wait_with_watchdog(&mut child.0, Duration::from_secs(60), what);
        assert!(status.success(), "{what} ended with {status}");
    }
    wire_cleanup(&face);
    let runs: Vec<PathBuf> = std::fs::read_dir(state.join("runs"))
        .expect("runs/")
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(runs.len(), 1, "one run directory: {runs:?}");
    let run = &runs[0];
    assert_eq!(
        summary(run)["trace_sha256"],
        summary(&sim)["trace_sha256"],
        "the face across hosts differs from sim"
    );
    let hosts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("hosts.json")).expect("the gateway's hosts.json"),
    )
    .expect("json");
    assert_eq!(hosts["hosts"][0]["name"], "b", "{hosts}");
    let share = state.join("hosts/b");
    assert!(
        share.join("config.toml").is_file(),
        "{} holds host b's share of the run",
        share.display()
    );
    assert_clean(&face);
    assert_clean(&format!("{face}-b"));
    let _ = std::fs::remove_dir_all(dir);
}
