//! The contract of a controller in another process (`controller.kind = "external"`): the two
//! message types, the service name, and the client a support asks through. docs/custom.md
//! ("A controller in another process") gives the layouts for a peer in another language.
//!
//! One iceoryx2 request-response service per support, `longwall-ext/<channel>/support/<j>`,
//! under the file prefix `iox2_lw_ext-<channel>_` (so a face's cleanup never touches it, and a
//! peer finds it without knowing the face). Each tick the support sends one
//! [`ExternalRequest`] and waits for the one [`ExternalAnswer`] to it. The support creates the
//! service if it is not there, with iceoryx2's default limits; the external process opens it
//! (or creates it first, with the same defaults) and serves it.

use std::time::{Duration, Instant};

use iceoryx2::port::client::Client;
use iceoryx2::prelude::*;

use crate::error::WireError;
use crate::services::FaceName;

/// Support → external process, once per tick (and once at start, as a probe).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("longwall::ExternalRequest.v1")]
#[repr(C)]
pub struct ExternalRequest {
    pub support: u32,
    /// 1: a probe at start-up (answer it at once, without stepping); 0: a tick.
    pub probe: u32,
    pub tick: u64,
    pub t_s: f64,
    /// The control period, s.
    pub dt_s: f64,
    pub measured_position_m: f64,
    /// The reference to track: position (m), speed (m/s), acceleration (m/s²), jerk (m/s³).
    pub reference: [f64; 4],
    /// 1 while the support pushes (outside its push the valve is to be centred).
    pub active: u32,
    /// 1 on the first tick after a takeover (a restart, a sensor's return).
    pub takeover: u32,
    /// With `takeover`: the plant's last valid command, V, and the blend length, ticks.
    pub last_command_v: f64,
    pub blend_ticks: u32,
    /// Which neighbours' estimates are present: bit 0 support j−1, bit 1 support j+1.
    pub neighbours_present: u32,
    /// Their estimates of the tick before: ẑ1..ẑ4 and Φ̂ (NaN where absent).
    pub neighbour_z: [[f64; 5]; 2],
    /// The valve's limit, V.
    pub command_limit_v: f64,
}

/// External process → support: its answer to one request.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("longwall::ExternalAnswer.v1")]
#[repr(C)]
pub struct ExternalAnswer {
    pub support: u32,
    /// 1 when the command was limited.
    pub saturated: u32,
    /// The request's tick: an answer to another tick is not this tick's.
    pub tick: u64,
    pub command_v: f64,
    /// What the support publishes: ẑ1..ẑ4 and Φ̂.
    pub z: [f64; 4],
    pub phi_hat: f64,
}

/// The face-like name whose file prefix holds a channel's services.
fn channel_face(channel: &str) -> Result<FaceName, WireError> {
    FaceName::new(&format!("ext-{channel}"))
}

/// The service of support j on `channel`.
pub fn service_name(channel: &str, support: usize) -> String {
    format!("longwall-ext/{channel}/support/{support}")
}

/// A support's end of its service.
pub struct ExternalClient {
    // Declared before the node: ports go before their node.
    client: Client<ipc_threadsafe::Service, ExternalRequest, (), ExternalAnswer, ()>,
    _node: Node<ipc_threadsafe::Service>,
    service: String,
}

impl std::fmt::Debug for ExternalClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalClient")
            .field("service", &self.service)
            .finish_non_exhaustive()
    }
}

fn ice<E: core::fmt::Debug>(what: &'static str, service: &str) -> impl FnOnce(E) -> WireError {
    let service = service.to_owned();
    move |e| WireError::Iceoryx {
        what,
        service,
        detail: format!("{e:?}"),
    }
}

impl ExternalClient {
    /// Open (or create) support j's service on `channel` and its client.
    pub fn open(channel: &str, support: usize) -> Result<Self, WireError> {
        let face = channel_face(channel)?;
        let service = service_name(channel, support);
        let config = face.iceoryx_config()?;
        // What a killed support (or external process) left is cleaned first: its client would
        // otherwise hold a client slot of the service for good.
        crate::services::cleanup_dead_nodes(&face);
        let node_name = face.node_name(&format!("support-{support}"));
        let node = NodeBuilder::new()
            .config(&config)
            .name(&NodeName::new(&node_name).map_err(ice("node name", &node_name))?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc_threadsafe::Service>()
            .map_err(ice("node creation", &service))?;
        let factory = node
            .service_builder(&ServiceName::new(&service).map_err(ice("service name", &service))?)
            .request_response::<ExternalRequest, ExternalAnswer>()
            .open_or_create()
            .map_err(ice("open service", &service))?;
        let client = factory
            .client_builder()
            .create()
            .map_err(ice("client", &service))?;
        Ok(Self {
            client,
            _node: node,
            service,
        })
    }

    pub fn service(&self) -> &str {
        &self.service
    }

    /// Send `request` and wait up to `timeout` for its answer: None when none came.
    pub fn ask(
        &self,
        request: ExternalRequest,
        timeout: Duration,
    ) -> Result<Option<ExternalAnswer>, WireError> {
        let pending = self
            .client
            .send_copy(request)
            .map_err(ice("request", &self.service))?;
        let started = Instant::now();
        let mut spins = 0u32;
        loop {
            if let Some(answer) = pending.receive().map_err(ice("answer", &self.service))? {
                let a = *answer.payload();
                if a.tick == request.tick && a.support == request.support {
                    return Ok(Some(a));
                }
            }
            if started.elapsed() >= timeout {
                return Ok(None);
            }
            // The answer comes from another process on the same cores: yield at once, and
            // sleep briefly once the wait is longer than a tick.
            spins += 1;
            if spins < 1000 {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(20));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A peer in another language matches these by name, size and alignment only
    /// (examples/python/controller.py declares the same): a change here is a new version.
    #[test]
    fn the_layouts_a_peer_matches_are_fixed() {
        assert_eq!(
            (
                core::mem::size_of::<ExternalRequest>(),
                core::mem::align_of::<ExternalRequest>()
            ),
            (184, 8)
        );
        assert_eq!(
            (
                core::mem::size_of::<ExternalAnswer>(),
                core::mem::align_of::<ExternalAnswer>()
            ),
            (64, 8)
        );
        assert_eq!(service_name("pi", 3), "longwall-ext/pi/support/3");
    }

    #[test]
    fn a_channel_that_cannot_name_files_is_refused() {
        assert!(ExternalClient::open("bad/channel", 0).is_err());
    }
}
