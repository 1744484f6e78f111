//! The user's tools, linked only into `longwall` (never into the runtime binaries): the
//! benchmarks and the report.

pub mod bench;
pub mod netns;
pub mod report;
