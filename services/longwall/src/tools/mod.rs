//! The user's tools, linked only into `longwall` (never into the runtime binaries): the
//! benchmarks, the report and the export.

pub mod bench;
pub mod export;
pub mod netns;
pub mod report;
