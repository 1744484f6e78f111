//! The wire between longwall's processes, and its whole contract: the message types with their
//! construction and decoding, typed ports that return [`WireError`], the service names, the one
//! place that opens services (with limits sized for a face), and the lockstep block, a small
//! shared-memory segment of futex words that wakes every support at once. The system calls and
//! the shared mapping are the `sys` crate's; this crate has no `unsafe`.
//!
//! Protocol contract (version [`PROTOCOL_VERSION`]; docs/architecture.md is the design of
//! record):
//! - every message is a fixed-size `#[repr(C)]` value with a versioned type name; those of a
//!   tick start with a [`Header`] (protocol version, support id, config fingerprint, run id,
//!   tick, time); the face's description and a controller's request and answer carry their
//!   own fields instead;
//! - data travels on iceoryx2 publish-subscribe only: `measurements` (plant → all, one slice per
//!   tick, entry j with support j's estimate of the tick before) and `support/<j>/command`
//!   (support j → plant and monitors: its command with the estimate it was computed from). A
//!   support sends one sample and receives one per tick; its neighbours' estimates reach it
//!   through the plant's slice. Each command service has one publisher: its owner;
//! - the wake-up is the [`sync::LockstepBlock`]: the plant bumps one futex word per tick, each
//!   support bumps a done counter after it has published; the last one wakes the plant;
//! - a controller in another process is asked over request-response services of its own
//!   ([`external`]), outside the face's namespace.
//!
//! Any change to a message layout bumps its type name and [`PROTOCOL_VERSION`].

pub mod error;
pub mod external;
pub mod hosts;
pub mod messages;
pub mod ports;
pub mod services;
pub mod sync;

pub use error::WireError;
pub use messages::{
    ChainDescription, Command, CommandStatus, DecodedCommand, Estimate, Expect, FaceDescription,
    Header, Measurement, PROTOCOL_VERSION, Planning, Rejected,
};
pub use ports::{CommandReceiver, CommandSender, MeasurementReceiver, MeasurementSender, Reading};
pub use services::{FaceMonitor, FaceName, FaceServices};
pub use sync::LockstepBlock;
