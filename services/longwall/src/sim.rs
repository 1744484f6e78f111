//! `longwall sim`: the in-process engine, tick by tick, into a run directory.

use std::process::ExitCode;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use engine::{Engine, LocalSupports};
use runtime::progress::Progress;
use runtime::rundir::{self, TraceWriter};
use runtime::ticks::{self, InProcess, Pace};
use scenario::summary::{Faults, Runtime};
use scenario::{InputTable, Summary, ValidConfig};

use crate::args::SimArgs;
use crate::progress::Bar;

/// The exit status of a run that stopped at a stall (`on_stall = "stop"`).
pub const STOPPED_AT_STALL: u8 = 3;

pub fn run(args: &SimArgs) -> Result<ExitCode> {
    let config = crate::args::resolve_config(&args.scenario)?;
    if args.scenario.print_config {
        print!("{}", config.to_toml());
        return Ok(ExitCode::SUCCESS);
    }
    let input = crate::args::read_input(&args.scenario, &config)?;
    // Built before the run directory: a custom name or table they refuse leaves nothing behind.
    let supports = supports(&config, input)?;
    // Ctrl-C from here on stops at the next tick and still writes the run directory.
    let stop = runtime::signals::stop_flag();
    let label = format!("{}-{}", config.preset, config.controller_label());
    let dir = rundir::prepare(args.output.out.as_deref(), &label, args.output.force)?;
    let mut bar = Bar::new(config.timing.duration_s, args.output.quiet);
    let summary = simulate(&config, supports, &dir, &stop, &mut bar)?;
    if !args.output.quiet {
        print!("{}", crate::table::result_table(&summary));
        println!("run directory: {}", dir.display());
    }
    if let Some(message) = crate::table::stopped_at_stall(&summary.faults) {
        eprintln!("{message}; {} is marked incomplete", dir.display());
        return Ok(ExitCode::from(STOPPED_AT_STALL));
    }
    if !summary.complete {
        eprintln!(
            "run interrupted after {} of {} ticks; {} is marked incomplete",
            summary.ticks,
            config.ticks(),
            dir.display()
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

/// The supports of an in-process run: the config's controllers (this binary's custom ones
/// among them), or its open-loop table.
pub fn supports(config: &ValidConfig, input: Option<InputTable>) -> Result<LocalSupports> {
    Ok(LocalSupports::with_registry(
        config,
        input,
        crate::controllers::registry(),
    )?)
}

/// One run of the engine with `supports` into `dir` (prepared): config.toml, trace.csv,
/// summary.json. `stop` ends it at the next tick, the run marked incomplete.
pub fn simulate(
    config: &ValidConfig,
    supports: LocalSupports,
    dir: &Path,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Summary> {
    let mut supports = InProcess(supports);
    let mut engine = Engine::external(config.clone())?;
    rundir::write_text(dir, "config.toml", &config.to_toml())?;
    tracing::info!(preset = %config.preset, controller = config.controller_label(), supports = config.face.supports, ticks = config.ticks(), dir = %dir.display(), "sim starting");
    let mut trace = TraceWriter::create(dir)?;
    let outcome = ticks::run(
        &mut engine,
        &mut supports,
        &mut trace,
        Pace::AsFast,
        stop,
        progress,
    )?;
    let runtime = Runtime::measured(
        outcome.wall_s,
        engine.tick(),
        config.timing.dt_control_s,
        config.face.supports,
    );
    let summary = rundir::summary(
        config,
        &engine,
        "engine",
        outcome.complete,
        trace.finish()?,
        runtime,
        Faults::default(),
    );
    rundir::write_summary(dir, &summary)?;
    rundir::write_passes(dir, &engine)?;
    Ok(summary)
}
