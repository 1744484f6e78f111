//! The user's tools, linked only into `longwall` (never into the runtime binaries): the
//! benchmarks, the report, the export and the live view.

pub mod bench;
pub mod export;
pub mod netns;
pub mod report;
pub mod watch;
