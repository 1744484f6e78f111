//! The command line: the commands and what each one calls. Argument structs of the scenario
//! commands live in the `args` module, those of the tools beside the tools.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use std::io::Write;

use scenario::presets;

use crate::args::{HostArgs, RunArgs, SimArgs};

#[derive(Debug, Parser)]
#[command(
    name = "longwall",
    version,
    about = "Cooperative position control of longwall push cylinders: simulator and runtime"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario in-process (the reference engine) and write a run directory.
    Sim(SimArgs),
    /// Run a scenario distributed: a plant process and one process per support over iceoryx2.
    Run(RunArgs),
    /// Run every point of a sweep (a base config and `[vary]`, or a CSV of points) on a pool of
    /// threads, each into its own run directory; then sweep.csv and report.html.
    Sweep(crate::sweep::SweepArgs),
    /// Join a face across hosts as one of its `[[hosts]]`: this host's agent and supports.
    Host(HostArgs),
    /// Benchmarks of the runtime.
    #[command(subcommand)]
    Bench(crate::tools::bench::BenchCommand),
    /// Write report.html and SVG plots into a run directory; several directories are compared.
    Report {
        /// Run directories (the report goes into the first).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Write a run directory as an MCAP file (JSON channels with their schemas, the config as
    /// metadata) for Foxglove, Lichtblick or PlotJuggler.
    Export(crate::tools::export::ExportArgs),
    /// A live view of a running face on the terminal: each support's reading against its
    /// plan, its bend against the free angle, the load on its node, its status, and the
    /// recent faults (it attaches as a monitor; the face never waits for it).
    Watch(crate::tools::watch::WatchArgs),
    /// Make a CA and a certificate and key per host for a face across hosts over TLS (a first
    /// deployment; docs/security.md says how to use the mine's own PKI instead).
    Certs(crate::tools::certs::CertsArgs),
    /// Print a preset's complete config (TOML): a starting point for a config file.
    Preset {
        /// The preset's name.
        name: String,
    },
    /// Remove what a stopped or crashed face left in /dev/shm and iceoryx2's directory.
    Cleanup {
        /// The face name (as given to `longwall run --face`).
        face: String,
    },
    /// One support's controller, started by the supervisor of a binary with custom
    /// controllers (`longwall::main_with`) in place of `longwall-support`.
    #[command(hide = true)]
    Support(runtime::support::SupportArgs),
    /// Print the JSON Schema of a config file, for an editor (Taplo, Even Better TOML) or a
    /// validator.
    Schema,
    /// Validate a config file and print its fingerprint.
    Check {
        /// The config file (TOML).
        config: PathBuf,
    },
}

pub fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Sim(args) => crate::sim::run(&args),
        Command::Support(args) => {
            runtime::support::main_with(&args, crate::controllers::registry())
        }
        Command::Run(args) => crate::run::run(&args),
        Command::Sweep(args) => crate::sweep::run(&args),
        Command::Host(args) => crate::run::host(&args),
        Command::Bench(command) => crate::tools::bench::run(&command),
        Command::Certs(args) => crate::tools::certs::run(&args),
        Command::Report { dirs } => crate::tools::report::run(&dirs),
        Command::Export(args) => crate::tools::export::run(&args),
        Command::Watch(args) => crate::tools::watch::run(&args),
        Command::Preset { name } => {
            let config = presets::by_name(&name).with_context(|| {
                format!(
                    "unknown preset `{name}`; known presets: {}",
                    presets::NAMES.join(", ")
                )
            })?;
            print!("{}", config.validate()?.to_toml());
            Ok(ExitCode::SUCCESS)
        }
        Command::Cleanup { face } => {
            let face = wire::FaceName::new(&face)?;
            if let Ok(block) = wire::LockstepBlock::open(&face)
                && sys::process::alive(block.plant_pid())
            {
                bail!(
                    "face `{}` is running (plant pid {}); stop it first",
                    face.as_str(),
                    block.plant_pid()
                );
            }
            let nodes = runtime::supervisor::cleanup_face(&face, true);
            println!(
                "face {}: cleaned up ({nodes} dead iceoryx2 nodes)",
                face.as_str()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Schema => {
            let schema = scenario::Config::json_schema();
            let text = serde_json::to_string_pretty(&schema)?;
            // A reader that stops early (`| head`) is not an error.
            match writeln!(std::io::stdout().lock(), "{text}") {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
                _ => Ok(ExitCode::SUCCESS),
            }
        }
        Command::Check { config } => {
            let valid = runtime::config::load(&config)?;
            crate::controllers::preflight(&valid)?;
            println!(
                "{}: valid, preset {}, {} supports, {} ticks, fingerprint {}",
                config.display(),
                valid.preset,
                valid.face.supports,
                valid.ticks(),
                valid.fingerprint_hex()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}
