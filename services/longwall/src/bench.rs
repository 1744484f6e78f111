//! `longwall bench lockstep`: ticks per second and tick-time percentiles of the lockstep loop
//! with N support processes, next to the in-process engine on the same scenario (the lower
//! bound), and the overhead per support-tick between them.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use scenario::summary::TickPercentiles;
use serde::Serialize;

use crate::cli::{Cli, Command};
use crate::rundir;

#[derive(Debug, Clone, Subcommand)]
pub enum BenchCommand {
    /// The lockstep loop with N support processes against the in-process engine.
    Lockstep(LockstepArgs),
    /// A face in real-time mode: deadline misses, command age and loop latency.
    Realtime(RealtimeArgs),
    /// One exchange plant → support → plant: the project's wire against a Unix socket.
    Latency(crate::bench_latency::LatencyArgs),
    /// The far side of `bench latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(crate::bench_latency::PeerArgs),
    /// A support behind a Unix socket for the lockstep baseline (started by `bench lockstep`).
    #[command(hide = true)]
    LockstepUdsPeer(crate::bench_uds::UdsPeerArgs),
}

#[derive(Debug, Clone, Args)]
pub struct LockstepArgs {
    /// Face sizes to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,10,50,100,200")]
    pub supports: Vec<usize>,
    /// Control ticks per case (the `face` preset, cut to this many ticks).
    #[arg(long, default_value_t = 3000)]
    pub ticks: u64,
    /// Output directory (default: a new directory under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Clone, Args)]
pub struct RealtimeArgs {
    /// Supports of the face.
    #[arg(long, default_value_t = 50)]
    pub supports: usize,
    /// Control rate, Hz (the plant ticks on the wall clock at this rate).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Wall time to run, s.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Output directory (default: a new directory under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Serialize)]
struct RealtimeCase {
    transport: &'static str,
    supports: usize,
    rate_hz: f64,
    /// Loop latency (measurement published → every command received) samples and percentiles.
    samples: u64,
    p50_us: f64,
    p99_us: f64,
    p999_us: f64,
    max_us: f64,
    ticks_per_s: f64,
    deadline_miss_pct: f64,
    command_age_ticks_mean: f64,
    command_age_ticks_max: f64,
    plant_overruns: u64,
}

fn realtime(args: &RealtimeArgs) -> Result<ExitCode> {
    if !(args.rate.is_finite() && args.rate >= 10.0 && args.rate <= 20_000.0) {
        bail!("--rate {}: expected 10..=20000 Hz", args.rate);
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!("--seconds must be positive");
    }
    let dir = rundir::prepare(args.out.as_deref(), "bench-realtime")?;
    let run_dir = dir.join("run");
    // A config of the face preset at this rate and length, written for `run` to load.
    let mut config = scenario::presets::face();
    config.face.supports = args.supports;
    config.timing.dt_control_s = 1.0 / args.rate;
    config.timing.duration_s = args.seconds;
    config.record.every = 1_000_000;
    let config = config.validate()?;
    std::fs::create_dir_all(&run_dir)?;
    let config_path = dir.join("realtime.toml");
    rundir::write_text(&dir, "realtime.toml", &config.to_toml())?;
    let face = format!("rt{}", std::process::id());
    let argv: Vec<String> = [
        "longwall",
        "run",
        "--quiet",
        "--mode",
        "realtime",
        "--face",
        &face,
        "--out",
        &run_dir.display().to_string(),
        &config_path.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let s = run_face(&argv, &run_dir)?;
    let rt = s
        .runtime
        .realtime
        .context("the plant recorded no real-time figures")?;
    let latency = raw_column(&run_dir.join("loop_latency.csv"))?;
    let mut csv = String::from("sample,loop_latency_us\n");
    for (i, us) in latency.iter().enumerate() {
        csv.push_str(&format!("{i},{us}\n"));
    }
    rundir::write_text(&dir, "bench.csv", &csv)?;
    let bins = 50;
    let top = latency.iter().copied().fold(1.0, f64::max);
    let mut counts = vec![0u64; bins];
    for &us in &latency {
        counts[((us / top * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let histogram: Vec<(f64, f64)> = counts
        .iter()
        .enumerate()
        .map(|(b, &c)| {
            (
                (b as f64 + 0.5) * top / bins as f64,
                100.0 * c as f64 / latency.len().max(1) as f64,
            )
        })
        .collect();
    crate::report::chart(
        &dir.join("latency_histogram.svg"),
        "real time: loop latency (measurement out → all commands in)",
        "µs",
        "% of ticks",
        &[("iceoryx2".to_owned(), histogram)],
    )?;
    let lat = rt.loop_latency_us.unwrap_or_default();
    let case = RealtimeCase {
        transport: "iceoryx2",
        supports: args.supports,
        rate_hz: rt.rate_hz,
        samples: lat.samples,
        p50_us: lat.p50_us,
        p99_us: lat.p99_us,
        p999_us: lat.p999_us,
        max_us: lat.max_us,
        ticks_per_s: s.runtime.ticks_per_s,
        deadline_miss_pct: rt.deadline_miss_pct,
        command_age_ticks_mean: rt.command_age_ticks_mean,
        command_age_ticks_max: rt.command_age_ticks_max,
        plant_overruns: rt.plant_overruns,
    };
    println!(
        "{} supports at {:.0} Hz: {:.0} ticks/s, deadline misses {:.3} % of support-ticks, loop latency p50 {:.0} / p99 {:.0} / max {:.0} us, command age mean {:.3} max {:.0} ticks, plant overruns {}",
        case.supports,
        case.rate_hz,
        case.ticks_per_s,
        case.deadline_miss_pct,
        case.p50_us,
        case.p99_us,
        case.max_us,
        case.command_age_ticks_mean,
        case.command_age_ticks_max,
        case.plant_overruns
    );
    #[derive(Serialize)]
    struct Report {
        bench: &'static str,
        command: String,
        machine: Machine,
        results: Vec<RealtimeCase>,
    }
    let report = Report {
        bench: "realtime",
        command: std::env::args().collect::<Vec<_>>().join(" "),
        machine: machine(),
        results: vec![case],
    };
    rundir::write_text(
        &dir,
        "bench.json",
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;
    println!("bench directory: {}", dir.display());
    Ok(ExitCode::SUCCESS)
}

#[derive(Debug, Serialize)]
pub struct Machine {
    pub cores: usize,
    pub load1: f64,
}

#[derive(Debug, Serialize)]
struct Case {
    transport: &'static str,
    supports: usize,
    samples: u64,
    p50_us: f64,
    p99_us: f64,
    p999_us: f64,
    max_us: f64,
    ticks_per_s: f64,
    support_tick_us: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    bench: &'static str,
    command: String,
    machine: Machine,
    results: Vec<Case>,
}

pub fn machine() -> Machine {
    let load1 = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN);
    Machine {
        cores: std::thread::available_parallelism()
            .map(usize::from)
            .unwrap_or(1),
        load1,
    }
}

fn case(
    transport: &'static str,
    supports: usize,
    ticks_per_s: f64,
    support_tick_us: f64,
    p: TickPercentiles,
) -> Case {
    Case {
        transport,
        supports,
        samples: p.samples,
        p50_us: p.p50_us,
        p99_us: p.p99_us,
        p999_us: p.p999_us,
        max_us: p.max_us,
        ticks_per_s,
        support_tick_us,
    }
}

fn scenario_args(n: usize, ticks: u64) -> Vec<String> {
    [
        "--preset",
        "face",
        "--supports",
        &n.to_string(),
        "--duration",
        &format!("{}", ticks as f64 * 1e-3),
        "--record-every",
        "1000000",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The config `longwall sim` would run for the bench's scenario of N supports.
fn bench_config(n: usize, ticks: u64) -> Result<scenario::ValidConfig> {
    let mut argv = vec!["longwall".to_owned(), "sim".to_owned()];
    argv.extend(scenario_args(n, ticks));
    let Cli {
        command: Command::Sim(args),
        ..
    } = Cli::try_parse_from(&argv)?
    else {
        bail!("internal: not a sim command")
    };
    crate::cli::resolve_config(&args.scenario)
}

/// Run `longwall run ARGV` in this process (the supervisor) and read the summary it wrote.
fn run_face(argv: &[String], run_dir: &std::path::Path) -> Result<scenario::Summary> {
    let Cli {
        command: Command::Run(args),
        ..
    } = Cli::try_parse_from(argv)?
    else {
        bail!("internal: not a run command")
    };
    crate::runtime::supervisor::run(&args)?;
    let path = run_dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(serde_json::from_str(&text)?)
}

fn engine_case(n: usize, ticks: u64) -> Result<(Case, Vec<f64>)> {
    let config = bench_config(n, ticks)?;
    let mut engine = engine::Engine::new(config, None)?;
    let mut samples = Vec::with_capacity(ticks as usize);
    let started = Instant::now();
    while !engine.is_done() {
        let t = Instant::now();
        engine.step()?;
        samples.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let wall = started.elapsed().as_secs_f64();
    let raw = samples.clone();
    let p = TickPercentiles::of(&mut samples).context("no ticks")?;
    Ok((
        case(
            "engine",
            n,
            engine.tick() as f64 / wall,
            wall * 1e6 / (engine.tick() as f64 * n as f64),
            p,
        ),
        raw,
    ))
}

fn uds_case(n: usize, ticks: u64, dir: &std::path::Path) -> Result<(Case, Vec<f64>)> {
    let mut config = bench_config(n, ticks)?.into_inner();
    // One message each way per support-tick: no neighbour estimates over the sockets.
    config.cooperation.beta = 0.0;
    config.cooperation.gamma = 0.0;
    let config = config.validate()?;
    let path = dir.join(format!("uds-{n}.toml"));
    rundir::write_text(dir, &format!("uds-{n}.toml"), &config.to_toml())?;
    let (ticks_per_s, p, raw) = crate::bench_uds::lockstep(config, &path)?;
    Ok((
        case("uds", n, ticks_per_s, 1e6 / (ticks_per_s * n as f64), p),
        raw,
    ))
}

/// Raw samples the plant wrote (`tick_times.csv`, `loop_latency.csv`): the second column.
fn raw_column(path: &std::path::Path) -> Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(1)
                .and_then(|x| x.parse().ok())
                .with_context(|| format!("{}: bad line `{l}`", path.display()))
        })
        .collect()
}

fn lockstep_case(n: usize, ticks: u64, dir: &std::path::Path) -> Result<(Case, Vec<f64>)> {
    let run_dir = dir.join(format!("lockstep-{n}"));
    let face = format!("bench{}-{n}", std::process::id());
    let mut argv: Vec<String> = vec![
        "longwall".into(),
        "run".into(),
        "--quiet".into(),
        "--face".into(),
        face,
        "--out".into(),
        run_dir.display().to_string(),
    ];
    argv.extend(scenario_args(n, ticks));
    let s = run_face(&argv, &run_dir)?;
    let p = s
        .runtime
        .tick_us
        .context("the plant recorded no tick times")?;
    let raw = raw_column(&run_dir.join("tick_times.csv"))?;
    Ok((
        case(
            "iceoryx2",
            n,
            s.runtime.ticks_per_s,
            s.runtime.support_tick_us,
            p,
        ),
        raw,
    ))
}

pub fn run(command: &BenchCommand) -> Result<ExitCode> {
    let args = match command {
        BenchCommand::Lockstep(args) => args,
        BenchCommand::Latency(args) => return crate::bench_latency::run(args),
        BenchCommand::Realtime(args) => return realtime(args),
        BenchCommand::LatencyPeer(args) => return crate::bench_latency::peer(args),
        BenchCommand::LockstepUdsPeer(args) => return crate::bench_uds::peer(args),
    };
    if args.supports.is_empty() || args.supports.contains(&0) {
        bail!("--supports needs face sizes >= 1");
    }
    let dir = rundir::prepare(args.out.as_deref(), "bench-lockstep")?;
    let mut results = Vec::new();
    // Raw samples: the wall time of every tick of every case.
    let mut raw_csv = String::from("transport,supports,tick,tick_us\n");
    println!(
        "{:>8} {:>10} {:>14} {:>12} {:>12} {:>12} {:>14}",
        "supports", "transport", "ticks/s", "p50 us", "p99 us", "max us", "us/support-tick"
    );
    for &n in &args.supports {
        for (c, samples) in [
            engine_case(n, args.ticks)?,
            lockstep_case(n, args.ticks, &dir)?,
            uds_case(n, args.ticks, &dir)?,
        ] {
            for (tick, us) in samples.iter().enumerate() {
                raw_csv.push_str(&format!("{},{},{tick},{us}\n", c.transport, c.supports));
            }
            println!(
                "{:>8} {:>10} {:>14.0} {:>12.1} {:>12.1} {:>12.1} {:>14.2}",
                c.supports,
                c.transport,
                c.ticks_per_s,
                c.p50_us,
                c.p99_us,
                c.max_us,
                c.support_tick_us
            );
            results.push(c);
        }
        let (e, l) = (&results[results.len() - 3], &results[results.len() - 2]);
        println!(
            "{:>8} overhead of the processes: {:.2} us per support-tick",
            n,
            l.support_tick_us - e.support_tick_us
        );
    }
    let report = Report {
        bench: "lockstep",
        command: std::env::args().collect::<Vec<_>>().join(" "),
        machine: machine(),
        results,
    };
    rundir::write_text(
        &dir,
        "bench.json",
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;
    rundir::write_text(&dir, "bench.csv", &raw_csv)?;
    let series: Vec<crate::report::Series> = ["engine", "iceoryx2", "uds"]
        .iter()
        .map(|t| {
            (
                (*t).to_owned(),
                report
                    .results
                    .iter()
                    .filter(|c| c.transport == *t)
                    .map(|c| (c.supports as f64, c.ticks_per_s))
                    .collect(),
            )
        })
        .collect();
    crate::report::chart(
        &dir.join("rate_vs_n.svg"),
        "lockstep: ticks per second against face size",
        "supports N",
        "ticks/s",
        &series,
    )?;
    println!(
        "bench directory: {} (bench.json, bench.csv, rate_vs_n.svg)",
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}
