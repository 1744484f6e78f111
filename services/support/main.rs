//! `longwall-support --id N`: one support's controller.

use clap::Parser;

fn main() -> std::process::ExitCode {
    longwall::init_logging();
    longwall::exit_with(longwall::runtime::support::run(
        &longwall::runtime::support::SupportArgs::parse(),
    ))
}
