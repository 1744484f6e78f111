//! The entry point of `longwall` and of every binary that brings its own controllers.

/// The `longwall` command line with the custom controllers of `registry`
/// (`controller.kind = "custom"`): a user's own binary calls this from its `main`, and its
/// `sim`, `run`, `sweep` and `host` then run those controllers, in this process or as one
/// process per support started from this same binary (docs/custom.md).
pub fn main_with(registry: control::Registry) -> std::process::ExitCode {
    use clap::Parser;
    runtime::init_logging();
    crate::controllers::install(registry);
    runtime::exit_with(crate::cli::dispatch(crate::cli::Cli::parse()))
}
