//! The hosts of a face (docs/architecture.md, "A face across hosts"): the one package that
//! links Zenoh. [`gateway`] runs beside the plant and stands in for the supports of the other
//! hosts; [`agent`] runs on each other host and stands in for the plant; [`link`] is the Zenoh
//! session and the per-host frame link both use. The frames themselves are `wire::hosts`.

pub mod agent;
pub mod gateway;
pub mod link;

/// In a real-time run the gateway and the agent are on every tick's path: they run under
/// SCHED_FIFO one level below the plant, all their threads (Zenoh's too), with their memory
/// locked; refused (no privilege), they say so and run as they are.
pub(crate) fn realtime_scheduling(who: &str) {
    let priority = runtime::plant::PLANT_FIFO_PRIORITY - 1;
    match wire::process::set_fifo_scheduling_all_threads(priority) {
        Ok(()) => {
            if let Err(e) = wire::process::lock_memory() {
                tracing::debug!("{who}: mlockall refused: {e}");
            }
        }
        Err(e) => tracing::warn!(
            "real time: SCHED_FIFO refused for {who} ({e}); remote ticks may miss their deadline"
        ),
    }
}
