//! The longwall services: the CLI (`sim`, `run`, `check`), the run directory, and the runtime
//! loops of the plant and support processes. The binaries (`longwall`, `longwall-plant` in
//! services/plant, `longwall-support` in services/support) are thin mains over this library.

pub mod bench;
pub mod bench_latency;
pub mod bench_uds;
pub mod cli;
pub mod paper;
pub mod report;
pub mod rundir;
pub mod runtime;
pub mod sim;

/// A progress bar of simulated time on a terminal (stderr); hidden when stderr is not a
/// terminal or with `--quiet`.
pub fn progress(total_s: f64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new((total_s * 1000.0).round() as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:40} {msg} (eta {eta})") {
        bar.set_style(style);
    }
    bar
}

/// Update a progress bar: simulated time and the real-time factor so far.
pub fn show_progress(bar: &indicatif::ProgressBar, simulated_s: f64, total_s: f64, wall_s: f64) {
    bar.set_position((simulated_s * 1000.0).round() as u64);
    let factor = if wall_s > 0.0 {
        simulated_s / wall_s
    } else {
        0.0
    };
    bar.set_message(format!(
        "t = {simulated_s:.1} / {total_s:.1} s, {factor:.1}x real time"
    ));
}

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
