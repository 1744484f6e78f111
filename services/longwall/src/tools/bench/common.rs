//! What the benchmarks share: the machine they ran on, the report's schema, the scenario they
//! run and how they run a face.

use std::path::Path;

use anyhow::{Context, Result};
use runtime::plant::Mode;
use runtime::supervisor::RunOptions;
use scenario::summary::TickPercentiles;
use serde::Serialize;

#[derive(Debug, Serialize)]
pub struct Machine {
    pub cores: usize,
    pub load1: f64,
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

/// `bench.json`: what ran, on what, and the results.
pub fn write_report(dir: &Path, bench: &'static str, results: &impl Serialize) -> Result<()> {
    #[derive(Serialize)]
    struct Report<'a, R: Serialize> {
        bench: &'static str,
        command: String,
        machine: Machine,
        results: &'a R,
    }
    runtime::rundir::write_json(
        dir,
        "bench.json",
        &Report {
            bench,
            command: std::env::args().collect::<Vec<_>>().join(" "),
            machine: machine(),
            results,
        },
    )
}

/// Percentile fields of a result row.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Spread {
    pub samples: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

impl From<TickPercentiles> for Spread {
    fn from(p: TickPercentiles) -> Self {
        Self {
            samples: p.samples,
            p50_us: p.p50_us,
            p99_us: p.p99_us,
            p999_us: p.p999_us,
            max_us: p.max_us,
        }
    }
}

/// The `face` preset cut to `ticks` ticks of N supports, recording (almost) nothing.
pub fn bench_config(n: usize, ticks: u64, dt_control_s: f64) -> Result<scenario::ValidConfig> {
    let mut config = scenario::presets::face();
    config.face.supports = n;
    config.timing.dt_control_s = dt_control_s;
    config.timing.duration_s = ticks as f64 * dt_control_s;
    config.record.every = 1_000_000;
    Ok(config.validate()?)
}

/// Run a face under the supervisor in this process, quietly, into `dir`.
pub fn run_face(
    config: scenario::ValidConfig,
    face: String,
    mode: Mode,
    dir: &Path,
) -> Result<scenario::Summary> {
    let options = RunOptions {
        face: Some(face),
        out: Some(dir.to_path_buf()),
        // The bench owns its run directories: a bench again into the same --out replaces them.
        replace: true,
        mode,
        kills: Vec::new(),
        chaos: None,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        host: None,
        link_delay_us: 0,
        support_command: None,
    };
    Ok(runtime::supervisor::run(config, options, &mut runtime::progress::Silent)?.summary)
}

/// Raw samples the plant wrote (`tick_times.csv`, `loop_latency.csv`): the second column.
pub fn raw_column(path: &Path) -> Result<Vec<f64>> {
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
