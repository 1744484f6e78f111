//! `longwall bench hosts`: a face split over two hosts, against the same face on one host in
//! the same run. Rows: `single` (one host, iceoryx2 only), `loopback` (two hosts on this
//! machine's loopback), `veth` (two network namespaces joined by a veth pair, plain TCP),
//! `veth+tls` (the same over mutual TLS, certificates made for the run), `veth+delay`
//! (the same, the agent holding each frame it sends for `--delay-us`: this kernel has no netem
//! qdisc) and `veth+loss` (the same, with `iptables` dropping `--loss` of the packets into and
//! out of host b's namespace, below TCP, so that Zenoh's transport retransmits them). Each row:
//! ticks per second, tick time and gateway round trip p50 / p99 / p99.9 / max, and what a tick
//! costs over the single host.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use runtime::plant::Mode;
use scenario::config::HostSpec;
use serde::Serialize;

use super::common::{Spread, bench_config, raw_column, run_face, write_report};
use crate::tools::netns::{NetnsPair, Side};

#[derive(Debug, Clone, Args)]
pub struct HostsArgs {
    /// Supports of the face (split in two halves, one per host).
    #[arg(long, default_value_t = 40)]
    pub supports: usize,
    /// Control ticks per row.
    #[arg(long, default_value_t = 3000)]
    pub ticks: u64,
    /// Rows to measure besides `single`, comma-separated: loopback, veth, veth+tls,
    /// veth+delay, veth+loss.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "loopback,veth,veth+tls,veth+delay,veth+loss"
    )]
    pub links: Vec<String>,
    /// The one-way delay of `veth+delay`, µs.
    #[arg(long, default_value_t = 200)]
    pub delay_us: u64,
    /// The packet loss of `veth+loss`, per direction (0.01 = 1 %).
    #[arg(long, default_value_t = 0.01)]
    pub loss: f64,
    /// Output directory (default: a new directory under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Serialize)]
struct Row {
    link: String,
    transport: &'static str,
    supports: usize,
    hosts: usize,
    ticks_per_s: f64,
    tick: Spread,
    /// The gateway's send of `Down` to the arrival of `Up`, per tick (cross-host rows).
    round_trip: Option<Spread>,
    /// Wall time per tick over the single host's of the same run, µs.
    overhead_us_per_tick: f64,
    /// Frames refused by the gateway (garbled, foreign, late).
    rejected_frames: u64,
}

const DT: f64 = 1e-3;
const LINKS: [&str; 5] = ["loopback", "veth", "veth+tls", "veth+delay", "veth+loss"];

/// Where the two hosts of a row run.
enum Place<'a> {
    Loopback { port: u16 },
    Namespaces(&'a NetnsPair),
}

/// The two-host face of a row: over TLS with the CA and certificates in `tls` (made here for
/// the row's addresses), over plain TCP without.
fn two_host_config(
    n: usize,
    ticks: u64,
    place: &Place<'_>,
    tls: Option<&Path>,
) -> Result<scenario::ValidConfig> {
    let mut c = bench_config(n, ticks, DT)?.into_inner();
    let (a, b) = match place {
        Place::Loopback { port } => (
            ("127.0.0.1".to_owned(), *port),
            ("127.0.0.1".to_owned(), port + 1),
        ),
        Place::Namespaces(pair) => (
            (pair.address(Side::A).to_owned(), 7447),
            (pair.address(Side::B).to_owned(), 7447),
        ),
    };
    let scheme = if tls.is_some() { "tls" } else { "tcp" };
    c.hosts_link = Some(match tls {
        Some(dir) => {
            let hosts =
                [("a", &a.0), ("b", &b.0)].map(|(name, address)| crate::tools::certs::HostName {
                    name: name.into(),
                    address: Some(address.clone()),
                });
            crate::tools::certs::make(dir, &hosts, 1, false)?;
            scenario::config::HostsLink {
                transport: scenario::config::LinkTransport::Tls,
                ca_certificate: Some(dir.join("ca.crt").display().to_string()),
                certificate_dir: Some(dir.display().to_string()),
            }
        }
        None => scenario::config::HostsLink {
            transport: scenario::config::LinkTransport::PlainTcp,
            ..Default::default()
        },
    });
    let (a, b) = (
        format!("{scheme}/{}:{}", a.0, a.1),
        format!("{scheme}/{}:{}", b.0, b.1),
    );
    c.hosts = vec![
        HostSpec {
            name: "a".into(),
            endpoint: a,
            supports: [0, n / 2 - 1],
        },
        HostSpec {
            name: "b".into(),
            endpoint: b,
            supports: [n / 2, n - 1],
        },
    ];
    Ok(c.validate()?)
}

/// `longwall ARGS` (this executable), in `side`'s namespace where there are namespaces.
fn longwall(place: &Place<'_>, side: Side) -> Result<Command> {
    let exe = std::env::current_exe().context("cannot locate longwall")?;
    Ok(match place {
        Place::Loopback { .. } => Command::new(exe),
        Place::Namespaces(pair) => pair.command(side, exe),
    })
}

/// One two-host face: host b under `longwall host`, host a under `longwall run`.
fn cross_host_row(
    link: &str,
    n: usize,
    ticks: u64,
    dir: &Path,
    place: &Place<'_>,
    delay_us: u64,
) -> Result<(Row, Vec<f64>)> {
    let tag = link.replace('+', "-");
    let certs = dir.join(format!("{tag}-certs"));
    let tls = (link == "veth+tls").then_some(certs.as_path());
    let config = two_host_config(n, ticks, place, tls)?;
    let path = dir.join(format!("{tag}.toml"));
    runtime::rundir::write_text(dir, &format!("{tag}.toml"), &config.to_toml())?;
    let face = format!("bh{}-{tag}", std::process::id());
    let (dir_a, dir_b) = (dir.join(format!("{tag}-a")), dir.join(format!("{tag}-b")));
    let spawn = |side: Side, args: Vec<String>| -> Result<std::process::Child> {
        longwall(place, side)?
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .context("cannot start longwall")
    };
    let common = |out: &Path| {
        vec![
            path.display().to_string(),
            "--face".into(),
            face.clone(),
            "--quiet".into(),
            "--force".into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let mut b_args = vec!["host".to_owned()];
    b_args.extend(common(&dir_b));
    b_args.extend(["--name".into(), "b".into()]);
    b_args.extend(["--link-delay-us".into(), delay_us.to_string()]);
    let mut host_b = spawn(Side::B, b_args)?;
    let mut a_args = vec!["run".to_owned()];
    a_args.extend(common(&dir_a));
    let mut host_a = match spawn(Side::A, a_args) {
        Ok(c) => c,
        Err(e) => {
            let _ = host_b.kill();
            let _ = host_b.wait();
            return Err(e);
        }
    };
    let deadline = Instant::now() + Duration::from_secs(600);
    let wait = |c: &mut std::process::Child, what: &str| -> Result<()> {
        loop {
            if let Some(status) = c.try_wait()? {
                if !status.success() {
                    bail!("{link}: {what} failed ({status})");
                }
                return Ok(());
            }
            if Instant::now() > deadline {
                let _ = c.kill();
                let _ = c.wait();
                bail!("{link}: {what} did not finish within 600 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    let a = wait(&mut host_a, "host a");
    let b = wait(&mut host_b, "host b");
    a.and(b)?;
    let summary = runtime::rundir::read_summary(&dir_a)?;
    let hosts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir_a.join("hosts.json")).context("hosts.json")?,
    )?;
    let h = &hosts["hosts"][0];
    let round_trip =
        serde_json::from_value::<scenario::summary::TickPercentiles>(h["round_trip"].clone())
            .ok()
            .map(Spread::from);
    let tick = summary.runtime.tick_us.context("no tick times")?;
    Ok((
        Row {
            link: link.to_owned(),
            transport: if tls.is_some() {
                "zenoh/tls"
            } else {
                "zenoh/tcp"
            },
            supports: n,
            hosts: 2,
            ticks_per_s: summary.runtime.ticks_per_s,
            tick: tick.into(),
            round_trip,
            overhead_us_per_tick: f64::NAN,
            rejected_frames: h["rejected"].as_u64().unwrap_or(0),
        },
        raw_column(&dir_a.join("tick_times.csv"))?,
    ))
}

fn single_row(n: usize, ticks: u64, dir: &Path) -> Result<(Row, Vec<f64>)> {
    let run_dir = dir.join("single");
    let face = format!("bh{}-single", std::process::id());
    let s = run_face(bench_config(n, ticks, DT)?, face, Mode::Lockstep, &run_dir)?;
    let tick = s.runtime.tick_us.context("no tick times")?;
    Ok((
        Row {
            link: "single".into(),
            transport: "iceoryx2",
            supports: n,
            hosts: 1,
            ticks_per_s: s.runtime.ticks_per_s,
            tick: tick.into(),
            round_trip: None,
            overhead_us_per_tick: 0.0,
            rejected_frames: 0,
        },
        raw_column(&run_dir.join("tick_times.csv"))?,
    ))
}

/// Drop `loss` of the packets into and out of host b's namespace, below TCP.
fn add_loss(pair: &NetnsPair, loss: f64) -> Result<()> {
    for chain in ["INPUT", "OUTPUT"] {
        let status = pair
            .command(Side::B, "iptables")
            .args(["-A", chain, "-m", "statistic", "--mode", "random"])
            .args(["--probability", &loss.to_string(), "-j", "DROP"])
            .status()
            .context("cannot run iptables (apt-get install iptables)")?;
        if !status.success() {
            bail!("iptables refused the loss rule ({status})");
        }
    }
    Ok(())
}

pub fn run(args: &HostsArgs) -> Result<ExitCode> {
    if args.supports < 2 {
        bail!("--supports must be at least 2 (one per host)");
    }
    if args.ticks == 0 {
        bail!("--ticks must be at least 1");
    }
    if let Some(bad) = args.links.iter().find(|l| !LINKS.contains(&l.as_str())) {
        bail!("--links: `{bad}` is none of {}", LINKS.join(", "));
    }
    if !(args.loss > 0.0 && args.loss < 1.0) {
        bail!("--loss must be a fraction in (0, 1), got {}", args.loss);
    }
    let dir = runtime::rundir::prepare(args.out.as_deref(), "bench-hosts", false)?;
    let (n, ticks) = (args.supports, args.ticks);
    let mut rows = vec![single_row(n, ticks, &dir)?];
    let pid = std::process::id();
    let mut pair: Option<NetnsPair> = None;
    for link in &args.links {
        let row = if link == "loopback" {
            let port = 20_000 + (pid % 20_000) as u16 * 2;
            cross_host_row(link, n, ticks, &dir, &Place::Loopback { port }, 0)
        } else {
            if pair.is_none() {
                match NetnsPair::create(&format!("lb{}", pid % 100_000), 250, (pid % 250) as u8) {
                    Ok(p) => pair = Some(p),
                    Err(e) => {
                        println!("{link}: skipped, network namespaces cannot be made ({e:#})");
                        continue;
                    }
                }
            }
            let Some(p) = pair.as_ref() else { continue };
            if link == "veth+loss"
                && let Err(e) = add_loss(p, args.loss)
            {
                println!("{link}: skipped ({e:#})");
                continue;
            }
            let delay = if link == "veth+delay" {
                args.delay_us
            } else {
                0
            };
            cross_host_row(link, n, ticks, &dir, &Place::Namespaces(p), delay)
        };
        rows.push(row?);
    }
    drop(pair);
    let single_tick_us = 1e6 / rows[0].0.ticks_per_s;
    let mut raw_csv = String::from("link,tick,tick_us\n");
    println!(
        "{:>11} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>8}",
        "link",
        "ticks/s",
        "tick p50",
        "tick p99",
        "rtt p50",
        "rtt p99",
        "rtt p99.9",
        "rtt max",
        "+us/tick",
        "us/tick",
        "refused"
    );
    for (row, samples) in &mut rows {
        row.overhead_us_per_tick = 1e6 / row.ticks_per_s - single_tick_us;
        for (tick, us) in samples.iter().enumerate() {
            raw_csv.push_str(&format!("{},{tick},{us}\n", row.link));
        }
        let rt = |f: fn(&Spread) -> f64| row.round_trip.as_ref().map_or(f64::NAN, f);
        println!(
            "{:>11} {:>9.0} {:>8.1} {:>8.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>10.1} {:>8}",
            row.link,
            row.ticks_per_s,
            row.tick.p50_us,
            row.tick.p99_us,
            rt(|s| s.p50_us),
            rt(|s| s.p99_us),
            rt(|s| s.p999_us),
            rt(|s| s.max_us),
            row.overhead_us_per_tick,
            1e6 / row.ticks_per_s,
            row.rejected_frames
        );
    }
    let results: Vec<&Row> = rows.iter().map(|(r, _)| r).collect();
    write_report(&dir, "hosts", &results)?;
    runtime::rundir::write_text(&dir, "bench.csv", &raw_csv)?;
    let series: Vec<crate::tools::report::Series> = rows
        .iter()
        .map(|(r, samples)| {
            let mut sorted = samples.clone();
            sorted.sort_by(f64::total_cmp);
            let len = sorted.len().max(1) as f64;
            (
                r.link.clone(),
                sorted
                    .iter()
                    .enumerate()
                    .map(|(i, us)| ((i + 1) as f64 / len, *us))
                    .collect(),
            )
        })
        .collect();
    crate::tools::report::chart(
        &dir.join("tick_cdf.svg"),
        "hosts: tick time, single host against two",
        "fraction of ticks",
        "tick time, us",
        &series,
    )?;
    println!(
        "bench directory: {} (bench.json, bench.csv, tick_cdf.svg)",
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}
