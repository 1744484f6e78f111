//! `longwall bench pass`: one pass of a preset (the `longwall` face by default) through the
//! engine with the economies (all of them unless `--economy` says which) and, in the same
//! run, without them: the wall times and their ratio, and what the approximations moved (the
//! pass's figures side by side, and the largest difference of any support's position between
//! the two traces at the recorded ticks).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use runtime::rundir;
use serde::Serialize;

use super::common::write_report;
use crate::args::EconomyArg;
use crate::sweep::rows::PointMetrics;

#[derive(Debug, Clone, Args)]
pub struct PassArgs {
    /// The preset of the pass.
    #[arg(long, default_value = "longwall")]
    pub preset: String,
    /// Supports [default: the preset's]; the schedule's length follows.
    #[arg(long)]
    pub supports: Option<usize>,
    /// Cut the pass short, s [default: the whole pass].
    #[arg(long)]
    pub duration: Option<f64>,
    /// The economies of the first pass, comma-separated (the second has none).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "hold,coarse")]
    pub economy: Vec<EconomyArg>,
    /// Output directory (default: a new directory under runs/); each pass's run directory is
    /// in it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Serialize)]
struct Case {
    economy: String,
    wall_s: f64,
    support_tick_us: f64,
    trace_sha256: String,
    pass_time_s: Option<f64>,
    straightness_final_mm: f64,
    straightness_max_mm: f64,
    mean_ae_mm: f64,
    max_connector_force_kn: f64,
    joint_stop_s: f64,
}

#[derive(Debug, Serialize)]
struct Outcome {
    cases: Vec<Case>,
    /// Wall time with the economies over wall time without them.
    wall_ratio: f64,
    /// The largest |y_on − y_off| of any support at any recorded tick, mm.
    max_position_difference_mm: f64,
}

pub fn run(args: &PassArgs) -> Result<ExitCode> {
    let dir = rundir::prepare(args.out.as_deref(), "bench-pass", true)?;
    if args.economy.contains(&EconomyArg::Off) {
        anyhow::bail!("--economy names the economies of the first pass; the second has none");
    }
    let mut cases = Vec::new();
    let mut traces = Vec::new();
    let stop = runtime::signals::stop_flag();
    for economy in [args.economy.clone(), vec![EconomyArg::Off]] {
        let flags = crate::args::ScenarioFlags {
            supports: args.supports,
            duration: args.duration,
            economy,
            ..Default::default()
        };
        let config = crate::args::apply_flags(crate::args::preset_config(&args.preset)?, &flags)?
            .validate()?;
        let label = config.economy.label().unwrap_or_else(|| "off".to_owned());
        let run_dir = rundir::prepare(Some(&dir.join(label.replace(',', "-"))), &label, true)?;
        eprintln!(
            "bench pass: {} supports, {:.1} s simulated, economy {label} ...",
            config.face.supports, config.timing.duration_s
        );
        let s = crate::sim::simulate(
            &config,
            crate::sim::supports(&config, None)?,
            &run_dir,
            &stop,
            &mut runtime::progress::Silent,
        )?;
        let m = PointMetrics::of(&s);
        println!(
            "economy {label:>11}: wall {:7.1} s ({:.3} us per support-tick); pass {}, final straightness {:.3} mm, mean Ae {:.4} mm, largest connector force {:.1} kN",
            s.runtime.wall_s,
            s.runtime.support_tick_us,
            m.pass_time_s
                .map_or("none".to_owned(), |t| format!("{t:.1} s")),
            m.straightness_final_mm,
            m.mean_ae_mm,
            m.max_connector_force_kn
        );
        traces.push(
            std::fs::read_to_string(run_dir.join("trace.csv"))
                .with_context(|| format!("{} has no trace", run_dir.display()))?,
        );
        cases.push(Case {
            economy: label,
            wall_s: s.runtime.wall_s,
            support_tick_us: s.runtime.support_tick_us,
            trace_sha256: s.trace_sha256,
            pass_time_s: m.pass_time_s,
            straightness_final_mm: m.straightness_final_mm,
            straightness_max_mm: m.straightness_max_mm,
            mean_ae_mm: m.mean_ae_mm,
            max_connector_force_kn: m.max_connector_force_kn,
            joint_stop_s: m.joint_stop_s,
        });
    }
    let outcome = Outcome {
        wall_ratio: cases[0].wall_s / cases[1].wall_s,
        max_position_difference_mm: max_position_difference_mm(&traces[0], &traces[1])?,
        cases,
    };
    println!(
        "economy {} / off: wall ratio {:.3} ({:.1}x faster); largest position difference at a recorded tick {:.3} mm",
        outcome.cases[0].economy,
        outcome.wall_ratio,
        1.0 / outcome.wall_ratio,
        outcome.max_position_difference_mm
    );
    write_report(&dir, "pass", &outcome)?;
    println!("report: {}", dir.join("bench.json").display());
    Ok(ExitCode::SUCCESS)
}

/// The largest |y_a − y_b| over the rows the two traces share, mm.
fn max_position_difference_mm(a: &str, b: &str) -> Result<f64> {
    let a = scenario::TraceRow::parse_trace(a)?;
    let b = scenario::TraceRow::parse_trace(b)?;
    Ok(a.iter()
        .zip(&b)
        .filter(|(x, y)| x.support == y.support && x.t_s == y.t_s)
        .map(|(x, y)| (x.y_m - y.y_m).abs() * 1e3)
        .fold(0.0, f64::max))
}
