//! The distributed runtime: the plant and support process loops over iceoryx2 and the lockstep
//! block, and the supervisor behind `longwall run`.

pub mod plant;
pub mod supervisor;
pub mod support;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use control::{ControlOutput, Estimate as DomainEstimate, NeighbourEstimate};
use scenario::{Config, ValidConfig};

/// Load and validate the config every process of a face shares.
pub fn load_config(path: &Path) -> Result<ValidConfig> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read config file {}", path.display()))?;
    Config::from_toml(&text)
        .and_then(Config::validate)
        .with_context(|| format!("{} is not a valid longwall config", path.display()))
}

/// Raise the open-file limit (iceoryx2 needs a few descriptors per port).
pub fn raise_fd_limit() {
    if let Err(e) = wire::process::raise_fd_limit() {
        tracing::warn!("could not raise the open-file limit: {e}");
    }
}

/// The process's flag set by SIGINT or SIGTERM (the handler is installed once).
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    Arc::clone(FLAG.get_or_init(|| {
        let stop = Arc::new(AtomicBool::new(false));
        let handler = Arc::clone(&stop);
        if let Err(e) = ctrlc::set_handler(move || handler.store(true, Ordering::SeqCst)) {
            tracing::warn!("termination signals will not stop this process cleanly: {e}");
        }
        stop
    }))
}

/// Wire → domain and back, in one place.
pub mod convert {
    use super::*;
    use wire::{Command, CommandStatus, Estimate, PROTOCOL_VERSION};

    pub fn estimate_msg(
        support: usize,
        fingerprint: u64,
        tick: u64,
        t_s: f64,
        out: &ControlOutput,
    ) -> Estimate {
        Estimate {
            protocol: PROTOCOL_VERSION,
            support: support as u32,
            fingerprint,
            tick,
            t_s,
            z: out.estimate.z,
            phi_hat: out.estimate.phi_hat,
            command_v: out.command_v,
            active: u32::from(out.active),
            reserved: 0,
        }
    }

    pub fn command_msg(
        support: usize,
        fingerprint: u64,
        tick: u64,
        t_s: f64,
        out: &ControlOutput,
        neighbour_stale: bool,
    ) -> Command {
        Command {
            protocol: PROTOCOL_VERSION,
            support: support as u32,
            fingerprint,
            tick,
            t_s,
            command_v: out.command_v,
            status: if out.degraded {
                CommandStatus::Degraded as u32
            } else if out.saturated {
                CommandStatus::Saturated as u32
            } else {
                CommandStatus::Ok as u32
            },
            active: u32::from(out.active),
            z: out.estimate.z,
            phi_hat: out.estimate.phi_hat,
            neighbour_stale: u32::from(neighbour_stale),
            degradation: 0,
        }
    }

    pub fn output_of(c: &Command) -> ControlOutput {
        ControlOutput {
            command_v: c.command_v,
            estimate: DomainEstimate {
                z: c.z,
                phi_hat: c.phi_hat,
            },
            active: c.active != 0,
            saturated: c.status == CommandStatus::Saturated as u32,
            degraded: c.status == CommandStatus::Degraded as u32,
        }
    }

    pub fn degradation_code(d: control::Degradation) -> u32 {
        match d {
            control::Degradation::SensorMissing => 1,
            control::Degradation::SensorStuck => 2,
        }
    }

    pub fn degradation_of(code: u32) -> Option<control::Degradation> {
        match code {
            1 => Some(control::Degradation::SensorMissing),
            2 => Some(control::Degradation::SensorStuck),
            _ => None,
        }
    }

    pub fn neighbour_of(e: &Estimate) -> NeighbourEstimate {
        NeighbourEstimate {
            t_s: e.t_s,
            estimate: DomainEstimate {
                z: e.z,
                phi_hat: e.phi_hat,
            },
            active: e.active != 0,
        }
    }
}
