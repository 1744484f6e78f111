//! `longwall run`: the scenario's config, run by the supervisor as a plant process and one
//! process per support; the same table as `sim` at the end.

use std::process::ExitCode;

use anyhow::{Result, bail};
use runtime::plant::Mode;
use runtime::supervisor::{Kill, RunOptions};
use scenario::ValidConfig;

use crate::args::{FaceArgs, HostArgs, OutputArgs, RunArgs, ScenarioArgs};
use crate::progress::Bar;

/// The config and the supervisor's options, as `run` and `host` both build them; None when
/// `--print-config` has printed the config instead.
fn prepare(
    scenario: &ScenarioArgs,
    output: &OutputArgs,
    face: &FaceArgs,
    mode: Mode,
    host: Option<(&str, u64)>,
) -> Result<Option<(ValidConfig, RunOptions)>> {
    let config = crate::args::resolve_config(scenario)?;
    if scenario.print_config {
        print!("{}", config.to_toml());
        return Ok(None);
    }
    crate::controllers::preflight(&config)?;
    let support_command = crate::controllers::support_command(&config)?;
    let kills = face
        .kill
        .iter()
        .map(|k| Kill::parse(k))
        .collect::<Result<Vec<_>>>()?;
    let options = RunOptions {
        face: face.face.clone(),
        out: output.out.clone(),
        replace: output.force,
        mode,
        kills,
        chaos: face.chaos,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        host: host.map(|(name, _)| name.to_owned()),
        link_delay_us: host.map_or(0, |(_, delay)| delay),
        support_command,
    };
    Ok(Some((config, options)))
}

pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let Some((config, options)) =
        prepare(&args.scenario, &args.output, &args.face, args.mode, None)?
    else {
        return Ok(ExitCode::SUCCESS);
    };
    let mut bar = Bar::new(config.timing.duration_s, args.output.quiet);
    let outcome = runtime::supervisor::run(config, options, &mut bar)?;
    let s = &outcome.summary;
    if !args.output.quiet {
        print!("{}", crate::table::result_table(s));
        if let Some(up) = s.runtime.startup_s {
            println!(
                "{}: {:.0} ticks/s, {:.2} us per support-tick; startup {:.2} s, shutdown {:.2} s",
                s.mode, s.runtime.ticks_per_s, s.runtime.support_tick_us, up, outcome.shutdown_s
            );
        }
        println!("run directory: {}", outcome.dir.display());
    }
    if let Some(message) = crate::table::stopped_at_stall(&s.faults) {
        eprintln!("{message}; {} is marked incomplete", outcome.dir.display());
        return Ok(ExitCode::from(crate::sim::STOPPED_AT_STALL));
    }
    if !outcome.plant_status.success() {
        if !s.complete {
            eprintln!(
                "run interrupted after {} ticks; {} is marked incomplete",
                s.ticks,
                outcome.dir.display()
            );
            return Ok(ExitCode::from(130));
        }
        bail!("the plant failed: {}", outcome.plant_status);
    }
    Ok(ExitCode::SUCCESS)
}

/// `longwall host`: this host's agent and supports, until the plant's host ends the run.
pub fn host(args: &HostArgs) -> Result<ExitCode> {
    // The mode is the plant host's; this host learns it at the handshake.
    let Some((config, options)) = prepare(
        &args.scenario,
        &args.output,
        &args.face,
        Mode::Lockstep,
        Some((&args.name, args.link_delay_us)),
    )?
    else {
        return Ok(ExitCode::SUCCESS);
    };
    let mut bar = Bar::new(config.timing.duration_s, args.output.quiet);
    let outcome = runtime::supervisor::join(config, options, &mut bar)?;
    if !args.output.quiet {
        println!(
            "host {}: shutdown {:.2} s; run directory: {}",
            args.name,
            outcome.shutdown_s,
            outcome.dir.display()
        );
    }
    if !outcome.agent_status.success() {
        bail!(
            "host {}: its agent ended with {}",
            args.name,
            outcome.agent_status
        );
    }
    Ok(ExitCode::SUCCESS)
}
