//! The longwall services: the CLI (`sim`, `run`, `check`), the run directory, and the runtime
//! loops of the plant and support processes. The binaries (`longwall`, `longwall-plant` in
//! services/plant, `longwall-support` in services/support) are thin mains over this library.

pub mod bench;
pub mod bench_latency;
pub mod cli;
pub mod paper;
pub mod rundir;
pub mod runtime;
pub mod sim;

/// Logging for every binary: `RUST_LOG` sets the level (default: warnings), to stderr.
pub fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    wire::services::quiet_iceoryx_logs();
}

/// Run a fallible main, printing the error chain and mapping it to a failure exit code.
pub fn exit_with(result: anyhow::Result<std::process::ExitCode>) -> std::process::ExitCode {
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
