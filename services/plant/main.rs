//! `longwall-plant`: the face model of one running face, in lockstep with its supports.

use clap::Parser;

fn main() -> std::process::ExitCode {
    longwall::init_logging();
    longwall::exit_with(longwall::runtime::plant::run(
        &longwall::runtime::plant::PlantArgs::parse(),
    ))
}
