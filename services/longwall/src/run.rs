//! `longwall run`: the scenario's config, run by the supervisor as a plant process and one
//! process per support; the same table as `sim` at the end.

use std::process::ExitCode;

use anyhow::{Result, bail};
use runtime::supervisor::{Kill, RunOptions};

use crate::args::{HostArgs, RunArgs};
use crate::progress::Bar;

pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let config = crate::args::resolve_config(&args.scenario)?;
    if args.scenario.print_config {
        print!("{}", config.to_toml());
        return Ok(ExitCode::SUCCESS);
    }
    let kills = args
        .kill
        .iter()
        .map(|k| Kill::parse(k))
        .collect::<Result<Vec<_>>>()?;
    let options = RunOptions {
        face: args.face.clone(),
        out: args.output.out.clone(),
        replace: args.output.force,
        mode: args.mode,
        kills,
        chaos: args.chaos,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        host: None,
        link_delay_us: 0,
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
    let config = crate::args::resolve_config(&args.scenario)?;
    if args.scenario.print_config {
        print!("{}", config.to_toml());
        return Ok(ExitCode::SUCCESS);
    }
    let kills = args
        .kill
        .iter()
        .map(|k| Kill::parse(k))
        .collect::<Result<Vec<_>>>()?;
    let options = RunOptions {
        face: args.face.clone(),
        out: args.output.out.clone(),
        replace: args.output.force,
        mode: runtime::plant::Mode::Lockstep,
        kills,
        chaos: args.chaos,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        host: Some(args.name.clone()),
        link_delay_us: args.link_delay_us,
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
