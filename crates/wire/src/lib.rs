//! The wire between longwall's processes: the iceoryx2 message types, the service names, the
//! one place that opens services (with limits sized for a face), and the lockstep block, a small
//! shared-memory segment of futex words that wakes every support at once.
//!
//! Protocol contract (version [`PROTOCOL_VERSION`]; v2 added `Measurement::last_command_v`, v3
//! `Command::neighbour_stale`):
//! - every message is a fixed-size `#[repr(C)]` value with a versioned type name, and carries the
//!   protocol version, the config fingerprint, the support id, the tick and the tick's time;
//! - data travels on iceoryx2 publish-subscribe only: `measurements` (plant → all, one slice per
//!   tick), `support/<j>/command` (support j → plant) and `support/<j>/estimate` (support j →
//!   support j+1 and monitors). Each support service has one publisher: its owner;
//! - the wake-up is the [`sync::LockstepBlock`]: the plant bumps one futex word per tick, each
//!   support bumps a done counter after it has published; the last one wakes the plant.
//!
//! Any change to a message layout bumps its type name and [`PROTOCOL_VERSION`].

pub mod messages;
pub mod process;
pub mod services;
pub mod sync;

pub use messages::{Command, CommandStatus, Estimate, Measurement, PROTOCOL_VERSION};
pub use services::{FaceName, FaceServices, WireError};
pub use sync::LockstepBlock;
