//! End-to-end tests of the tools around a running face: the three benchmarks write their
//! reports, and a Python monitor reads a live face.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;

/// The lockstep benchmark runs in a short mode and writes the promised fields (no timing is
/// asserted: benchmarks report numbers, tests check behaviour).
#[test]
fn lockstep_bench_writes_its_report() {
    let face = face_name("bench");
    let dir = scratch(&face);
    let (bench_pid, report) = run_bench(&["lockstep", "--supports", "1,3", "--ticks", "200"], &dir);
    assert_eq!(report["bench"], "lockstep");
    assert!(report["command"].is_string());
    assert!(
        report["machine"]["cores"].as_u64().is_some_and(|c| c >= 1)
            && report["machine"]["load1"].is_number()
    );
    let results = report["results"].as_array().expect("results");
    assert_eq!(
        results.len(),
        8,
        "engine, iceoryx2, uds and the wake-up floor for N = 1 and 3"
    );
    for r in results {
        for key in [
            "transport",
            "supports",
            "samples",
            "p50_us",
            "p99_us",
            "p999_us",
            "max_us",
            "ticks_per_s",
        ] {
            assert!(r.get(key).is_some(), "result lacks `{key}`: {r}");
        }
        assert!(r["samples"].as_u64().is_some_and(|s| s >= 199), "{r}");
        assert!(
            r["p50_us"].as_f64().unwrap_or(-1.0) <= r["max_us"].as_f64().unwrap_or(-2.0),
            "{r}"
        );
    }
    assert_eq!(
        results
            .iter()
            .filter(|r| r["transport"] == "iceoryx2")
            .count(),
        2
    );
    for r in results.iter().filter(|r| r["transport"] == "iceoryx2") {
        assert!(
            r["floor_ratio"].as_f64().is_some_and(|x| x > 0.0),
            "an iceoryx2 row is compared with the floor of its N: {r}"
        );
    }
    assert!(dir.join("bench.csv").exists());
    for transport in ["uds", "floor"] {
        assert_eq!(
            results
                .iter()
                .filter(|r| r["transport"] == transport)
                .count(),
            2,
            "{transport}"
        );
    }
    let plot = std::fs::read_to_string(dir.join("rate_vs_n.svg")).expect("rate-vs-N plot");
    assert!(plot.contains("<polyline"), "the plot has lines");
    for n in [1, 3] {
        assert_clean(&format!("bench{bench_pid}-{n}"));
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `longwall bench latency` runs in a short mode and writes the promised fields, one-way and
/// round trip for the project's wire and the Unix-socket peer, with nothing left behind.
#[test]
fn latency_bench_writes_its_report() {
    let face = face_name("latency");
    let dir = scratch(&face);
    let (bench_pid, report) = run_bench(&["latency", "--samples", "2000"], &dir);
    assert_eq!(report["bench"], "latency");
    assert!(report["machine"]["cores"].is_number() && report["machine"]["load1"].is_number());
    let results = report["results"].as_array().expect("results");
    for transport in ["iceoryx2", "uds"] {
        for direction in ["one-way", "round-trip"] {
            let r = results
                .iter()
                .find(|r| r["transport"] == transport && r["direction"] == direction)
                .unwrap_or_else(|| panic!("no {transport} {direction}"));
            assert_eq!(r["samples"], 2000, "{r}");
            for key in ["supports", "p50_us", "p99_us", "p999_us", "max_us"] {
                assert!(
                    r[key].is_number(),
                    "{transport} {direction} lacks {key}: {r}"
                );
            }
        }
    }
    let plot = std::fs::read_to_string(dir.join("latency_histogram.svg")).expect("histogram");
    assert!(plot.contains("<polyline"), "the histogram has lines");
    let raw = std::fs::read_to_string(dir.join("bench.csv")).expect("bench.csv");
    assert!(raw.lines().count() > 4000, "raw samples of both transports");
    assert_clean(&format!("latency{bench_pid}"));
    let _ = std::fs::remove_dir_all(dir);
}

/// `longwall bench hosts` (the loopback and veth+tls rows, short) writes one row per link with
/// its round trip, the single host beside it, and leaves both hosts' faces clean; veth+tls
/// only where network namespaces can be made.
#[test]
fn hosts_bench_writes_its_report() {
    let face = face_name("hostsbench");
    let dir = scratch(&face);
    let namespaces = longwall::tools::netns::NetnsPair::create(
        &format!("lq{}", std::process::id() % 100_000),
        199,
        (std::process::id() % 250) as u8,
    )
    .is_ok();
    let (pid, report) = run_bench(
        &[
            "hosts",
            "--supports",
            "4",
            "--ticks",
            "300",
            "--links",
            "loopback,veth+tls",
        ],
        &dir,
    );
    assert_eq!(report["bench"], "hosts");
    let rows = report["results"].as_array().expect("results");
    assert_eq!(rows.len(), 2 + usize::from(namespaces), "{rows:?}");
    if namespaces {
        let tls = &rows[2];
        assert_eq!(
            (tls["link"].as_str(), tls["transport"].as_str()),
            (Some("veth+tls"), Some("zenoh/tls"))
        );
        assert_eq!(tls["round_trip"]["samples"], 300, "{tls}");
        assert_eq!(tls["rejected_frames"], 0);
    }
    assert_eq!(rows[0]["link"], "single");
    assert_eq!(rows[0]["overhead_us_per_tick"], 0.0);
    let r = &rows[1];
    assert_eq!(
        (r["link"].as_str(), r["transport"].as_str()),
        (Some("loopback"), Some("zenoh/tcp"))
    );
    assert_eq!(r["hosts"], 2);
    assert_eq!(
        r["round_trip"]["samples"], 300,
        "one round trip per tick: {r}"
    );
    for key in ["p50_us", "p99_us", "p999_us", "max_us"] {
        assert!(
            r["round_trip"][key].as_f64().is_some_and(|x| x > 0.0),
            "{key}: {r}"
        );
    }
    assert!(r["overhead_us_per_tick"].is_number());
    assert_eq!(r["rejected_frames"], 0);
    for f in [
        format!("bh{pid}-single"),
        format!("bh{pid}-loopback"),
        format!("bh{pid}-loopback-b"),
    ] {
        assert_clean(&f);
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// The Python monitor (examples/python/monitor.py, the `iceoryx2` package 0.10.0) reads real
/// estimates of a running face: ticks that advance and positions on the push.
#[test]
fn python_monitor_reads_a_running_face() {
    let python = python_with_iceoryx2();
    let face = face_name("pymon");
    let dir = scratch(&face);
    let run_dir = dir.join("run");
    let mut run = start_face(&face, &run_dir, 3, 600, false);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/python/monitor.py");
    let mut monitor = Command::new(&python)
        .args([
            script.to_str().expect("utf8"),
            "--face",
            &face,
            "--supports",
            "1,2",
            "--samples",
            "40",
            "--timeout",
            "20",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn monitor");
    let status = wait_with_watchdog(&mut monitor, Duration::from_secs(60), "the Python monitor");
    let mut out = String::new();
    let mut err = String::new();
    {
        use std::io::Read;
        monitor
            .stdout
            .take()
            .expect("stdout")
            .read_to_string(&mut out)
            .expect("read");
        monitor
            .stderr
            .take()
            .expect("stderr")
            .read_to_string(&mut err)
            .expect("read");
    }
    assert!(status.success(), "monitor failed: {err}\n{out}");
    let mut last_tick = [0u64; 3];
    let mut rows = 0;
    let described = out.lines().next().expect("a description line").to_owned();
    assert!(
        described.starts_with(&format!("# face {face}: 3 supports, dt 0.001 s")),
        "the face's description: {described}"
    );
    for line in out.lines().skip(2) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let support: usize = f[0].parse().expect("support");
        let tick: u64 = f[1].parse().expect("tick");
        let z1: f64 = f[3].parse().expect("z1");
        assert!(support == 1 || support == 2, "{line}");
        assert!(tick > last_tick[support], "ticks must advance: {line}");
        assert!(
            (-0.01..=0.12).contains(&z1),
            "a position on the 100 mm push: {line}"
        );
        last_tick[support] = tick;
        rows += 1;
    }
    assert_eq!(rows, 40, "{out}");
    assert!(
        Command::new("kill")
            .args(["-INT", &run.id().to_string()])
            .status()
            .expect("kill")
            .success()
    );
    wait_with_watchdog(&mut run, Duration::from_secs(60), "the face");
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

/// A monitor attached to the end of a run takes each support's last command (status 3,
/// stopping) as the end, says so and detaches before `longwall run` removes the face's files:
/// no alarming message from the package, and nothing left behind.
#[test]
fn python_monitor_detaches_when_the_face_ends() {
    let python = python_with_iceoryx2();
    let face = face_name("pymonend");
    let dir = scratch(&face);
    let run_dir = dir.join("run");
    let mut run = start_face(&face, &run_dir, 3, 15, false);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/python/monitor.py");
    let monitor = Command::new(&python)
        .args([
            script.to_str().expect("utf8"),
            "--face",
            &face,
            "--timeout",
            "30",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn monitor");
    let out = monitor.wait_with_output().expect("the monitor");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "monitor failed: {stderr}\n{stdout}");
    let last = stdout.lines().last().unwrap_or_default();
    assert_eq!(
        last,
        format!("# face {face} ended: every support stopping; detached"),
        "{stdout}"
    );
    assert!(!stderr.contains("static storage"), "{stderr}");
    let status = wait_with_watchdog(&mut run, Duration::from_secs(60), "the face");
    assert!(status.success());
    assert_clean(&face);
    let _ = std::fs::remove_dir_all(dir);
}

/// `longwall bench realtime` runs a short real-time face and reports its figures.
#[test]
fn realtime_bench_writes_its_report() {
    let face = face_name("rtbench");
    let dir = scratch(&face);
    let (pid, report) = run_bench(
        &[
            "realtime",
            "--supports",
            "2",
            "--rate",
            "200",
            "--seconds",
            "0.5",
        ],
        &dir,
    );
    assert_eq!(report["bench"], "realtime");
    let r = &report["results"][0];
    for key in [
        "transport",
        "supports",
        "samples",
        "p50_us",
        "p99_us",
        "p999_us",
        "max_us",
        "ticks_per_s",
        "deadline_miss_pct",
    ] {
        assert!(r.get(key).is_some(), "result lacks `{key}`: {r}");
    }
    assert_eq!(r["supports"], 2);
    // The bench reports the run's own figures: the share of the 2 × 100 support-ticks that
    // missed, and a latency sample for each tick that completed in time.
    let summary = summary(&dir.join("run"));
    let rt = &summary["runtime"]["realtime"];
    let misses = rt["deadline_misses"].as_u64().expect("misses");
    let pct = r["deadline_miss_pct"].as_f64().expect("pct");
    assert!(
        (pct - 100.0 * misses as f64 / 200.0).abs() < 1e-9,
        "{pct} % is not {misses} of 200 support-ticks"
    );
    let samples = r["samples"].as_u64().expect("samples");
    assert!(
        samples > 0 && samples <= 100,
        "{samples} latency samples of 100 ticks"
    );
    assert!(
        std::fs::read_to_string(dir.join("bench.csv"))
            .expect("bench.csv")
            .lines()
            .count()
            > 10,
        "raw loop latencies"
    );
    assert!(
        std::fs::read_to_string(dir.join("latency_histogram.svg"))
            .expect("histogram")
            .contains("<polyline")
    );
    assert_eq!(summary["mode"], "realtime");
    assert_eq!(summary["ticks"], 100, "0.5 s at 200 Hz");
    assert_clean(&format!("rt{pid}"));
    let _ = std::fs::remove_dir_all(dir);
}

/// `--economy` takes a list; `off` with another, and the coarse step on the paper's cylinders,
/// are refused before anything runs, naming what is wrong.
#[test]
fn economies_that_cannot_apply_are_refused() {
    let dir = scratch(&face_name("economy-flags"));
    let out = dir.join("run");
    let out = out.to_str().expect("utf8");
    let (status, err) = run_to_end(
        &[
            "sim",
            "--preset",
            "longwall",
            "--economy",
            "off,hold",
            "--out",
            out,
        ],
        Duration::from_secs(30),
    );
    assert!(!status.success());
    assert!(err.contains("--economy off cannot be combined"), "{err}");
    let (status, err) = run_to_end(
        &[
            "sim",
            "--preset",
            "face",
            "--economy",
            "coarse",
            "--out",
            out,
        ],
        Duration::from_secs(30),
    );
    assert!(!status.success());
    assert!(err.contains("economy.step"), "{err}");
    assert!(!dir.join("run").exists(), "nothing ran");
    let _ = std::fs::remove_dir_all(dir);
}

/// `longwall certs`: a CA and a certificate and key per host, the keys readable by their
/// owner only; a CA already there is kept unless `--force` says otherwise.
#[test]
fn certs_makes_a_ca_and_a_pair_per_host_and_keeps_an_existing_ca() {
    use std::os::unix::fs::PermissionsExt;
    let face = face_name("certs");
    let dir = scratch(&face).join("certs");
    let d = dir.to_str().expect("utf8");
    let certs =
        |extra: &[&str]| run_to_end(&[&["certs", d], extra].concat(), Duration::from_secs(30));
    let (status, err) = certs(&["--hosts", "a=10.0.0.1,b=10.0.0.2"]);
    assert!(status.success(), "{err}");
    for f in ["ca.crt", "ca.key", "a.crt", "a.key", "b.crt", "b.key"] {
        let meta = std::fs::metadata(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        if f.ends_with(".key") {
            assert_eq!(meta.permissions().mode() & 0o777, 0o600, "{f}");
        }
    }
    let ca = std::fs::read(dir.join("ca.crt")).expect("ca");
    let (status, err) = certs(&["--hosts", "c"]);
    assert!(!status.success() && err.contains("--reuse-ca"), "{err}");
    let (status, err) = certs(&["--hosts", "c=10.0.0.3", "--reuse-ca"]);
    assert!(status.success(), "{err}");
    assert_eq!(
        std::fs::read(dir.join("ca.crt")).expect("ca"),
        ca,
        "the same CA"
    );
    assert!(dir.join("c.crt").exists());
    let (status, err) = certs(&["--hosts", "a", "--force"]);
    assert!(status.success(), "{err}");
    assert_ne!(
        std::fs::read(dir.join("ca.crt")).expect("ca"),
        ca,
        "a new CA"
    );
    let (status, err) = certs(&["--hosts", "a b"]);
    assert!(!status.success() && err.contains("`a b`"), "{err}");
    let _ = std::fs::remove_dir_all(dir.parent().expect("scratch"));
}
