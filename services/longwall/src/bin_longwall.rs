//! `longwall`: the command line of the longwall simulator and runtime.

use clap::Parser;

fn main() -> std::process::ExitCode {
    longwall::init_logging();
    longwall::exit_with(longwall::cli::dispatch(longwall::cli::Cli::parse()))
}
