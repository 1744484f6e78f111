//! The hosts of a face (docs/architecture.md, "A face across hosts"): the one package that
//! links Zenoh. [`gateway`] runs beside the plant and stands in for the supports of the other
//! hosts; [`agent`] runs on each other host and stands in for the plant; [`link`] is the Zenoh
//! session and the per-host frame link both use. The frames themselves are `wire::hosts`.

pub mod agent;
pub mod gateway;
pub mod link;
pub mod security;

use std::time::Duration;

/// How long a host waits for its peer before it calls the link lost: long enough for the
/// other side to declare one of its own supports lost first (`liveness`) and still answer.
pub fn silence_limit(liveness: Duration) -> Duration {
    liveness * 3
}

/// How long the agent waits for a silent support of its own before it answers without it.
/// The plant waits `liveness` for the gateway's slots (all of this host's supports at once), so
/// the agent must answer first, with a fifth of the timeout left for the link's round trip:
/// otherwise one dead support here would cost its 19 live neighbours a tick in the safe state.
pub fn support_wait(liveness: Duration) -> Duration {
    liveness * 4 / 5
}
