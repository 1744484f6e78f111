//! The user's tools, linked only into `longwall` (never into the runtime binaries): the
//! benchmarks, the report, the export, the live view and the certificates of a first
//! deployment.

pub mod bench;
pub mod certs;
pub mod export;
pub mod netns;
pub mod report;
pub mod watch;
