//! A face across two hosts: two network namespaces joined by a veth pair, made and removed by
//! each test (skipped, saying why, where namespaces cannot be made). Host `a` runs the plant,
//! its gateway and supports 0..=19 under `longwall run`; host `b` runs its agent and supports
//! 20..=39 under `longwall host`. Each host has its own iceoryx2 prefix (face `F` and `F-b`),
//! and the Zenoh traffic crosses only the veth pair: mutual TLS with certificates that
//! `longwall certs` makes for the test, or plain TCP where the test says so.

mod common;

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus, Stdio};
use std::sync::Mutex;
use std::time::Duration;

use common::*;
use longwall::tools::netns::{NetnsPair, Side};
use scenario::config::{HostSpec, HostsLink, LinkTransport};

/// One face across hosts at a time: each is 40 processes and more on two cores.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

const SUPPORTS: usize = 40;

/// What the test face's link runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Link {
    /// `tls/` endpoints, a CA and a certificate per host in `certs/` beside the config.
    Tls,
    /// `tcp/` endpoints (`transport = "plain-tcp"` off loopback).
    PlainTcp,
}

/// Two hosts, their config, and the processes started on them; dropping it stops them and
/// removes what they left (the namespaces go with the pair).
struct TwoHosts {
    face: String,
    dir: PathBuf,
    config: PathBuf,
    children: Vec<Child>,
    /// None: both hosts on this machine's loopback.
    pair: Option<NetnsPair>,
}

impl TwoHosts {
    /// None (and a message) where network namespaces cannot be made.
    fn new(test: &str, tag: u8, duration_s: f64) -> Option<Self> {
        Self::over(test, tag, duration_s, Link::Tls)
    }

    fn over(test: &str, tag: u8, duration_s: f64, link: Link) -> Option<Self> {
        let pid = std::process::id();
        match NetnsPair::create(
            &format!("lw{}{tag}", pid % 100_000),
            200 + tag,
            (pid % 250) as u8,
        ) {
            Ok(pair) => Some(Self::with(test, Some(pair), duration_s, link)),
            Err(e) => {
                eprintln!("SKIPPED {test}: network namespaces cannot be made here ({e:#})");
                None
            }
        }
    }

    /// Both hosts on loopback (on ports from the test's pid), over plain TCP.
    fn on_loopback(test: &str, duration_s: f64) -> Self {
        Self::with(test, None, duration_s, Link::PlainTcp)
    }

    fn with(test: &str, pair: Option<NetnsPair>, duration_s: f64, link: Link) -> Self {
        let face = face_name(test);
        let dir = scratch(&face);
        let port = 30_000 + (std::process::id() % 15_000) as u16 * 2;
        let scheme = match link {
            Link::Tls => "tls",
            Link::PlainTcp => "tcp",
        };
        let address = |side: Side| match &pair {
            Some(p) => (p.address(side).to_owned(), 7447),
            None => ("127.0.0.1".to_owned(), port + u16::from(side == Side::B)),
        };
        let endpoint = |side: Side| {
            let (host, port) = address(side);
            format!("{scheme}/{host}:{port}")
        };
        if link == Link::Tls {
            let hosts = format!("a={},b={}", address(Side::A).0, address(Side::B).0);
            make_certs(&dir.join("certs"), &hosts);
        }
        let config = dir.join("face.toml");
        let text = face_config(duration_s, [endpoint(Side::A), endpoint(Side::B)], link);
        std::fs::write(&config, text).expect("config");
        Self {
            config,
            face,
            dir,
            children: Vec::new(),
            pair,
        }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Start `longwall ARGS` in `side`'s namespace, its stderr into `<log>.err`.
    fn start(&mut self, side: Side, args: &[&str], log: &str) -> usize {
        let err = File::create(self.path(&format!("{log}.err"))).expect("log file");
        let mut command = match &self.pair {
            Some(pair) => pair.command(side, LONGWALL),
            None => std::process::Command::new(LONGWALL),
        };
        let child = command
            .args(args)
            .env("RUST_LOG", "warn,runtime::support=info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err)
            .spawn()
            .expect("spawn longwall");
        self.children.push(child);
        self.children.len() - 1
    }

    /// Host b: `longwall host` with `extra` options.
    fn start_b(&mut self, extra: &[&str]) -> usize {
        let config = self.config.clone();
        self.start_b_with(&config, extra)
    }

    /// Host b with a config file of its own.
    fn start_b_with(&mut self, config: &Path, extra: &[&str]) -> usize {
        let (config, out, face) = (config.to_path_buf(), self.path("b"), self.face.clone());
        let mut args = vec![
            "host",
            config.to_str().expect("utf8"),
            "--name",
            "b",
            "--face",
            &face,
            "--quiet",
            "--out",
            out.to_str().expect("utf8"),
        ];
        args.extend_from_slice(extra);
        self.start(Side::B, &args, "b")
    }

    /// Host a: `longwall run`.
    fn start_a(&mut self) -> usize {
        self.start_a_with(&[])
    }

    /// Host a: `longwall run` with `extra` options.
    fn start_a_with(&mut self, extra: &[&str]) -> usize {
        let (config, out) = (self.config.clone(), self.path("a"));
        let face = self.face.clone();
        let mut args = vec![
            "run",
            config.to_str().expect("utf8"),
            "--face",
            &face,
            "--quiet",
            "--out",
            out.to_str().expect("utf8"),
        ];
        args.extend_from_slice(extra);
        self.start(Side::A, &args, "a")
    }

    fn wait(&mut self, i: usize, what: &str) -> ExitStatus {
        wait_with_watchdog(&mut self.children[i], Duration::from_secs(240), what)
    }

    /// Wait for both hosts; each must have ended well.
    fn both_succeed(&mut self, a: usize, b: usize) {
        let status = self.wait(a, "host a");
        assert!(status.success(), "host a: {status}\n{}", self.log("a"));
        let status = self.wait(b, "host b");
        assert!(status.success(), "host b: {status}\n{}", self.log("b"));
    }

    /// Wait for both hosts; each must have failed (`why` says why it should).
    fn both_fail(&mut self, a: usize, b: usize, why: &str) {
        let status = self.wait(a, "host a");
        assert!(!status.success(), "host a must fail {why}");
        let status = self.wait(b, "host b");
        assert!(!status.success(), "host b must fail {why}");
    }

    /// Stop child `i` as an operator would, with SIGINT (its agent and supports go with it,
    /// and the port is free again), and wait for it.
    fn interrupt(&mut self, i: usize, what: &str) {
        let _ = std::process::Command::new("kill")
            .args(["-INT", &self.children[i].id().to_string()])
            .status();
        self.wait(i, what);
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.path(&format!("{name}.err"))).unwrap_or_default()
    }

    /// Until the face has run `ticks` ticks (host b's block says so).
    fn wait_ticks(&self, ticks: u32) {
        let local = wire::FaceName::new(&format!("{}-b", self.face)).expect("face name");
        wait_until(Duration::from_secs(120), "the face to tick", || {
            wire::LockstepBlock::open(&local).is_ok_and(|b| b.generation() > ticks)
        });
    }

    fn assert_clean(&self) {
        assert_clean(&self.face);
        assert_clean(&format!("{}-b", self.face));
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        for face in [self.face.clone(), format!("{}-b", self.face)] {
            let _ = std::process::Command::new(LONGWALL)
                .args(["cleanup", &face])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status();
        }
    }
}

/// `longwall certs DIR --hosts HOSTS`.
fn make_certs(dir: &Path, hosts: &str) {
    let (status, err) = run_to_end(
        &["certs", dir.to_str().expect("utf8"), "--hosts", hosts],
        Duration::from_secs(30),
    );
    assert!(status.success(), "longwall certs: {err}");
}

/// The test face's config as TOML: 40 supports, a on 0..=19 and b on 20..=39; on TLS the
/// certificates in `certs/` beside it.
fn face_config(duration_s: f64, endpoints: [String; 2], link: Link) -> String {
    let mut c = scenario::presets::face();
    c.face.supports = SUPPORTS;
    c.timing.duration_s = duration_s;
    c.runtime.liveness_ms = 500;
    let [a, b] = endpoints;
    c.hosts = [("a", a, [0, 19]), ("b", b, [20, 39])]
        .map(|(name, endpoint, supports)| HostSpec {
            name: name.into(),
            endpoint,
            supports,
        })
        .to_vec();
    c.hosts_link = Some(match link {
        Link::Tls => HostsLink {
            transport: LinkTransport::Tls,
            ca_certificate: Some("certs/ca.crt".into()),
            certificate_dir: Some("certs".into()),
        },
        Link::PlainTcp => HostsLink {
            transport: LinkTransport::PlainTcp,
            ..HostsLink::default()
        },
    });
    c.validate().expect("valid").to_toml()
}

fn hosts_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("hosts.json")).expect("hosts.json"))
        .expect("JSON")
}

/// The supports of host b that said they published the safe state.
fn safe_supports(log: &str) -> std::collections::BTreeSet<usize> {
    log.lines()
        .filter(|l| l.contains("safe state published"))
        .filter_map(|l| {
            let rest = &l[l.find("support=")? + "support=".len()..];
            rest.split(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok()
        })
        .collect()
}

#[test]
fn a_tls_face_across_two_namespaces_equals_sim_bit_for_bit() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(mut t) = TwoHosts::new("hosts-equal", 1, 6.0) else {
        return;
    };
    let b = t.start_b(&[]);
    let a = t.start_a();
    t.both_succeed(a, b);
    let sim = t.path("sim");
    let (status, err) = run_to_end(
        &[
            "sim",
            t.config.to_str().expect("utf8"),
            "--quiet",
            "--out",
            sim.to_str().expect("utf8"),
        ],
        Duration::from_secs(120),
    );
    assert!(status.success(), "sim: {err}");
    let (s, r) = (summary(&sim), summary(&t.path("a")));
    assert_eq!(r["complete"], true);
    assert_eq!(s["ticks"], r["ticks"]);
    assert_eq!(s["trace_sha256"], r["trace_sha256"], "the traces differ");
    let sim_trace = std::fs::read(sim.join("trace.csv")).expect("sim trace");
    let run_trace = std::fs::read(t.path("a").join("trace.csv")).expect("run trace");
    assert!(sim_trace == run_trace, "trace.csv differs from sim's");
    // Every tick crossed: one Down and one Up each, none refused.
    let h = &hosts_json(&t.path("a"))["hosts"][0];
    assert_eq!(h["name"], "b");
    assert_eq!(h["rejected"], 0);
    assert_eq!(h["round_trip"]["samples"], r["ticks"]);
    assert_eq!(r["faults"]["missed_commands"], 0);
    t.assert_clean();
}

#[test]
fn a_support_killed_on_the_remote_host_is_restarted_there() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(mut t) = TwoHosts::new("hosts-kill", 2, 6.0) else {
        return;
    };
    let b = t.start_b(&["--kill", "27@2"]);
    let a = t.start_a();
    t.both_succeed(a, b);
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(t.path("b").join("supervisor.json")).expect("supervisor.json"),
    )
    .expect("JSON");
    assert_eq!(record["kills_injected"][0][0], 27);
    assert!(record["restarts"].as_u64() >= Some(1), "{record}");
    let r = summary(&t.path("a"));
    assert_eq!(r["complete"], true);
    let resumed = r["faults"]["resumed"].as_array().expect("resumed");
    assert!(
        resumed.iter().any(|x| x["support"] == 27),
        "the plant saw support 27 come back: {resumed:?}"
    );
    t.assert_clean();
}

#[test]
fn a_killed_host_agent_stops_the_run_naming_the_host() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(mut t) = TwoHosts::new("hosts-agent", 3, 60.0) else {
        return;
    };
    let b = t.start_b(&[]);
    let a = t.start_a();
    t.wait_ticks(300);
    sigkill_matching(&format!("longwall-host agent .*--face {} ", t.face));
    t.both_fail(a, b, "when host b's agent is killed");
    let log_a = t.log("a");
    assert!(
        log_a.contains("host `b`") && log_a.contains("lost"),
        "the error names the host: {log_a}"
    );
    let safe = safe_supports(&t.log("b"));
    assert_eq!(
        safe,
        (20..40).collect(),
        "every support of host b published the safe state"
    );
    assert!(
        hosts_json(&t.path("a"))["lost"]
            .as_str()
            .is_some_and(|s| s.contains("host `b`"))
    );
    t.assert_clean();
}

#[test]
fn a_dropped_link_stops_both_hosts() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(mut t) = TwoHosts::new("hosts-link", 4, 60.0) else {
        return;
    };
    let b = t.start_b(&[]);
    let a = t.start_a();
    t.wait_ticks(300);
    t.pair
        .as_ref()
        .expect("namespaces")
        .link_down(Side::A)
        .expect("veth down");
    t.both_fail(a, b, "when the link drops");
    assert!(t.log("a").contains("host `b`"), "{}", t.log("a"));
    let log_b = t.log("b");
    assert!(
        log_b.contains("no frame from the plant's host `a`"),
        "{log_b}"
    );
    assert_eq!(safe_supports(&log_b), (20..40).collect());
    t.assert_clean();
}

#[test]
fn a_host_of_another_config_is_refused_and_counted() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut t = TwoHosts::on_loopback("hosts-foreign", 2.0);
    let a = t.start_a();
    // The same face, but another seed: another fingerprint.
    let foreign = t.path("foreign.toml");
    let text = std::fs::read_to_string(&t.config).expect("config");
    let seed_line = text
        .lines()
        .find(|l| l.starts_with("seed = "))
        .expect("seed");
    let seed: u64 = seed_line["seed = ".len()..].parse().expect("seed");
    std::fs::write(
        &foreign,
        text.replace(seed_line, &format!("seed = {}", seed + 1)),
    )
    .expect("foreign config");
    let b = t.start_b_with(&foreign, &[]);
    let status = t.wait(b, "the foreign host b");
    assert!(
        !status.success(),
        "a host of another config must be refused"
    );
    let log_b = t.log("b");
    assert!(
        log_b.contains("refused host `b`") && log_b.contains("fingerprint"),
        "{log_b}"
    );
    // The right host still joins the waiting face, which then runs to its end.
    let b = t.start_b(&["--force"]);
    t.both_succeed(a, b);
    let h = &hosts_json(&t.path("a"))["hosts"][0];
    assert!(
        h["rejected"].as_u64() >= Some(1),
        "the refusal is counted: {h}"
    );
    t.assert_clean();
}

#[test]
fn a_face_across_hosts_runs_in_real_time() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut t = TwoHosts::on_loopback("hosts-realtime", 3.0);
    let b = t.start_b(&[]);
    let a = t.start_a_with(&["--mode", "realtime"]);
    t.both_succeed(a, b);
    let r = summary(&t.path("a"));
    assert_eq!(
        (r["mode"].as_str(), r["complete"].as_bool()),
        (Some("realtime"), Some(true))
    );
    // Misses are counted as on one host; whatever they were, the remote supports were under
    // control: each of them answered, and the frames crossed every tick.
    assert!(
        r["runtime"]["realtime"]["deadline_misses"].is_number(),
        "{r}"
    );
    let h = &hosts_json(&t.path("a"))["hosts"][0];
    assert_eq!(h["rejected"], 0);
    assert!(h["round_trip"]["samples"].as_u64() > Some(2000), "{h}");
    assert_eq!(
        r["faults"]["resumed"].as_array().map(Vec::len),
        Some(0),
        "{r}"
    );
    t.assert_clean();
}

#[test]
fn a_host_with_a_certificate_of_another_ca_is_refused_and_named() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(mut t) = TwoHosts::new("hosts-ca", 5, 3.0) else {
        return;
    };
    // Host b's own folder: the same config, beside certificates of another CA.
    let other = t.path("other");
    std::fs::create_dir_all(&other).expect("dir");
    std::fs::copy(&t.config, other.join("face.toml")).expect("copy");
    let b_address = t
        .pair
        .as_ref()
        .expect("namespaces")
        .address(Side::B)
        .to_owned();
    make_certs(&other.join("certs"), &format!("b={b_address}"));
    let a = t.start_a();
    let wrong = t.start_b_with(&other.join("face.toml"), &[]);
    let named = |log: &str, host: &str| {
        log.contains(&format!("host `{host}`")) && log.contains("not signed by the face's CA")
    };
    wait_until(
        Duration::from_secs(60),
        "host a to name the refusal",
        || named(&t.log("a"), "b"),
    );
    wait_until(
        Duration::from_secs(60),
        "host b to name the refusal",
        || named(&t.log("b"), "a"),
    );
    assert!(
        t.children[a].try_wait().expect("wait").is_none(),
        "host a keeps waiting for the right host b: {}",
        t.log("a")
    );
    t.interrupt(wrong, "the host b of the other CA");
    // A host b over plain TCP, at the same addresses, gets nothing from the TLS face.
    let plain = t.path("plain");
    std::fs::create_dir_all(&plain).expect("dir");
    let text = std::fs::read_to_string(&t.config).expect("config");
    let text = text
        .replace("endpoint = \"tls/", "endpoint = \"tcp/")
        .replace("transport = \"tls\"", "transport = \"plain-tcp\"");
    std::fs::write(plain.join("face.toml"), text).expect("plain config");
    let plain_b = t.start_b_with(&plain.join("face.toml"), &[]);
    std::thread::sleep(Duration::from_secs(3));
    let log_b = t.log("b");
    // Its supports join their local face only once the plant's host has answered.
    let answered = |log: &str| log.contains("support joined") || log.contains("refused host");
    assert!(
        !answered(&log_b),
        "a plain TCP host must get no answer from a TLS face: {log_b}"
    );
    t.interrupt(plain_b, "the plain TCP host b");
    // The right host b joins the face that waited, which runs to its end.
    let b = t.start_b(&["--force"]);
    t.both_succeed(a, b);
    assert_eq!(summary(&t.path("a"))["complete"], true);
    assert!(
        answered(&t.log("b")),
        "the right host was answered: {}",
        t.log("b")
    );
    t.assert_clean();
}

/// Whether `bytes` holds `needle`.
fn holds(bytes: &[u8], needle: &[u8]) -> bool {
    bytes.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn no_frame_header_crosses_the_veth_in_the_clear() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Plain TCP first: the same search must find the header there, or it proves nothing.
    for (link, tag, name) in [
        (Link::PlainTcp, 6, "hosts-clear-tcp"),
        (Link::Tls, 7, "hosts-clear-tls"),
    ] {
        let Some(mut t) = TwoHosts::over(name, tag, 1.0, link) else {
            return;
        };
        let pcap = t.path("link.pcap");
        let pair = t.pair.as_ref().expect("namespaces");
        // -U: every packet written as it comes, so a kill loses nothing.
        let dump = pair
            .command(Side::A, "tcpdump")
            .args(["-i", pair.veth(Side::A), "-U", "-s", "0", "-w"])
            .arg(&pcap)
            .arg("tcp")
            .stdout(Stdio::null())
            .stderr(File::create(t.path("tcpdump.err")).expect("log"))
            .spawn()
            .expect("tcpdump (Debian's package; .ci/run installs it)");
        // Killed with the hosts, also when the test fails.
        t.children.push(dump);
        let dump = t.children.len() - 1;
        wait_until(Duration::from_secs(10), "tcpdump to listen", || {
            std::fs::read_to_string(t.path("tcpdump.err")).is_ok_and(|e| e.contains("listening"))
        });
        let b = t.start_b(&[]);
        let a = t.start_a();
        t.both_succeed(a, b);
        std::thread::sleep(Duration::from_millis(300));
        let _ = t.children[dump].kill();
        let _ = t.children[dump].wait();
        let captured = std::fs::read(&pcap).expect("capture");
        let r = summary(&t.path("a"));
        let run = u64::from_str_radix(r["run_id"].as_str().expect("run id"), 16).expect("hex");
        let fingerprint =
            u64::from_str_radix(r["config_fingerprint"].as_str().expect("fingerprint"), 16)
                .expect("hex");
        // A frame header: version, protocol, fingerprint, run (little-endian, fixed width).
        let (run_bytes, fp_bytes) = (run.to_le_bytes(), fingerprint.to_le_bytes());
        assert!(
            captured.len() > 10_000,
            "{name}: the capture holds the face's traffic ({} bytes)",
            captured.len()
        );
        let clear = link == Link::PlainTcp;
        assert_eq!(
            holds(&captured, &run_bytes),
            clear,
            "{name}: the run id in the clear"
        );
        assert_eq!(
            holds(&captured, &fp_bytes),
            clear,
            "{name}: the fingerprint in the clear"
        );
        assert_eq!(
            holds(&captured, b"longwall/"),
            clear,
            "{name}: the key expressions in the clear"
        );
        t.assert_clean();
    }
}
