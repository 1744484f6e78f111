//! `longwall sweep SWEEP.toml --out DIR`: every point of a sweep (scenario::sweep) run by the
//! in-process engine on a bounded pool of threads, each into its own run directory under
//! DIR/points/, then DIR/sweep.csv and DIR/report.html. A point whose run directory already holds
//! a finished run of the same config fingerprint is not run again, so the same command after a
//! Ctrl-C resumes where the sweep stopped.

mod pool;
pub mod rows;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use scenario::Summary;
use scenario::sweep::{self, SweepFile};

use crate::args::ScenarioFlags;
pub use pool::Planned;
use rows::{PointMetrics, PointRow};

#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The sweep file (TOML): its base (`preset = "NAME"` or `config = "FILE"`), `[vary]` with
    /// dotted keys, and/or `points = "FILE.csv"`.
    pub sweep: PathBuf,
    #[command(flatten)]
    pub flags: ScenarioFlags,
    /// The sweep's directory: sweep.csv, report.html, and a run directory per point under
    /// points/. The same command into the same directory resumes a stopped sweep.
    #[arg(long)]
    pub out: PathBuf,
    /// Points run at once [default: the sweep file's `jobs`, else one per core]
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print only errors.
    #[arg(long)]
    pub quiet: bool,
    /// Validate every point and list them (with their run directories); run nothing.
    #[arg(long)]
    pub dry_run: bool,
}

pub fn run(args: &SweepArgs) -> Result<ExitCode> {
    let (text, keys, planned, jobs) = plan(args)?;
    if args.dry_run {
        for p in &planned {
            println!("{:>5}  {}  {}", p.index, p.dir, sweep::describe(&p.point));
        }
        println!(
            "{} points, all valid; they would run {jobs} at a time into {}",
            planned.len(),
            args.out.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let points_dir = args.out.join("points");
    std::fs::create_dir_all(&points_dir)
        .with_context(|| format!("cannot create {}", points_dir.display()))?;
    // The sweep as it was run: the command (its flags apply to every point), then the file.
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    runtime::rundir::write_text(&args.out, "sweep.toml", &format!("# {command}\n{text}"))?;
    let mut finished = finished_runs(&points_dir);
    // A finished run is found by its fingerprint wherever it is under points/.
    let mut dirs: Vec<String> = planned.iter().map(|p| p.dir.clone()).collect();
    let mut done: Vec<Option<Summary>> = planned
        .iter()
        .map(|p| {
            let (dir, summary) = finished.remove(&p.config.fingerprint_hex())?;
            dirs[p.index] = dir;
            Some(summary)
        })
        .collect();
    let already = done.iter().filter(|d| d.is_some()).count();
    let todo: Vec<&Planned> = planned
        .iter()
        .zip(&done)
        .filter(|(_, d)| d.is_none())
        .map(|(p, _)| p)
        .collect();
    if !args.quiet {
        eprintln!(
            "sweep: {} points ({already} already done in {}), {} to run on {} threads",
            planned.len(),
            args.out.display(),
            todo.len(),
            jobs.min(todo.len())
        );
    }
    let stop = runtime::signals::stop_flag();
    let started = Instant::now();
    let outcomes = pool::run_points(&args.out, &todo, jobs, &stop, args.quiet);
    let wall_s = started.elapsed().as_secs_f64();
    let mut failures = Vec::new();
    let mut own_wall_s = 0.0;
    for (p, outcome) in todo.iter().zip(outcomes) {
        match outcome {
            Some(Ok(s)) => {
                own_wall_s += s.runtime.wall_s;
                done[p.index] = Some(s);
            }
            Some(Err(e)) => failures.push(format!("point {} ({}): {e:#}", p.index, p.dir)),
            None => {}
        }
    }
    let table: Vec<PointRow> = planned
        .iter()
        .zip(&done)
        .filter_map(|(p, s)| {
            s.as_ref().filter(|s| is_finished(s)).map(|s| PointRow {
                index: p.index,
                dir: dirs[p.index].clone(),
                point: p.point.clone(),
                metrics: PointMetrics::of(s),
            })
        })
        .collect();
    runtime::rundir::write_text(&args.out, "sweep.csv", &rows::to_csv(&keys, &table))?;
    crate::tools::report::sweep::write(&args.out)?;
    let ran = table.len() - already;
    if !args.quiet {
        print!("{}", summary_table(&keys, &table));
        if ran > 0 {
            println!(
                "sweep: {ran} points run in {wall_s:.1} s of wall time; their own wall times sum to {own_wall_s:.1} s (ratio {:.2})",
                wall_s / own_wall_s.max(f64::MIN_POSITIVE)
            );
        }
        println!(
            "sweep directory: {} (sweep.csv, report.html, points/)",
            args.out.display()
        );
    }
    if !failures.is_empty() {
        bail!("{} points failed:\n{}", failures.len(), failures.join("\n"));
    }
    if table.len() < planned.len() {
        eprintln!(
            "sweep stopped: {} of {} points finished; the same command resumes it",
            table.len(),
            planned.len()
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

/// The sweep file's text, its varied keys and its points, every one validated before anything
/// runs, and the pool's size.
fn plan(args: &SweepArgs) -> Result<(String, Vec<String>, Vec<Planned>, usize)> {
    let text = std::fs::read_to_string(&args.sweep)
        .with_context(|| format!("cannot read sweep file {}", args.sweep.display()))?;
    let at = |e: sweep::SweepError| anyhow::anyhow!("{}: {e}", args.sweep.display());
    let file = SweepFile::from_toml(&text).map_err(at)?;
    let here = args.sweep.parent().unwrap_or(Path::new("."));
    let base = match (&file.preset, &file.config) {
        (Some(name), None) => crate::args::preset_config(name)?,
        (None, Some(path)) => runtime::config::read(&here.join(path))?,
        _ => bail!(
            "{}: the sweep file names no base; add `preset = \"NAME\"` or `config = \"FILE\"`",
            args.sweep.display()
        ),
    };
    let base = crate::args::apply_flags(base, &args.flags)?;
    let csv = match &file.points {
        Some(path) => {
            let path = here.join(path);
            Some(
                std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read points CSV {}", path.display()))?,
            )
        }
        None => None,
    };
    let points = file.points(csv.as_deref()).map_err(at)?;
    let keys: Vec<String> = points
        .first()
        .map(|p| p.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let planned = points
        .into_iter()
        .enumerate()
        .map(|(index, point)| {
            let config = sweep::apply(&base, index, &point).map_err(at)?;
            let fingerprint = config.fingerprint_hex();
            Ok(Planned {
                index,
                dir: format!("points/p{index:03}-{}", &fingerprint[..8]),
                point,
                config,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let jobs = match args.jobs.or(file.jobs) {
        Some(0) => bail!("--jobs must be at least 1"),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    Ok((text, keys, planned, jobs))
}

/// A run that needs no second run: it ran to its end, or stopped at a stall as configured.
fn is_finished(s: &Summary) -> bool {
    s.complete || s.faults.stopped_at.is_some()
}

/// The finished runs under points/, by config fingerprint: (directory relative to the
/// sweep's, summary).
fn finished_runs(points_dir: &Path) -> std::collections::HashMap<String, (String, Summary)> {
    let Ok(entries) = std::fs::read_dir(points_dir) else {
        return Default::default();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let s = runtime::rundir::read_summary(&e.path()).ok()?;
            let name = format!("points/{}", e.file_name().to_string_lossy());
            is_finished(&s).then(|| (s.config_fingerprint.clone(), (name, s)))
        })
        .collect()
}

/// The points as a table on stdout: the varied values and a few metrics.
fn summary_table(keys: &[String], rows: &[PointRow]) -> String {
    let mut out = String::new();
    let mut line = format!("{:>5}", "point");
    for k in keys {
        line.push_str(&format!("  {k}"));
    }
    line.push_str("  final_mm  mean_ae_mm  max_kN  pass_s  wall_s\n");
    out.push_str(&line);
    for r in rows {
        let mut line = format!("{:>5}", r.index);
        for (k, v) in &r.point {
            line.push_str(&format!("  {:>w$}", sweep::show(v), w = k.len()));
        }
        let m = &r.metrics;
        line.push_str(&format!(
            "  {:>8.3}  {:>10.4}  {:>6.1}  {:>6}  {:>6.1}\n",
            m.straightness_final_mm,
            m.mean_ae_mm,
            m.max_connector_force_kn,
            m.pass_time_s.map_or("-".to_owned(), |t| format!("{t:.1}")),
            m.wall_s
        ));
        out.push_str(&line);
    }
    out
}
