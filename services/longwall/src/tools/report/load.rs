//! A run directory as the report reads it: its summary and its trace, by support.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use scenario::TraceRow;

pub(crate) struct Run {
    pub(crate) dir: PathBuf,
    pub(crate) summary: scenario::Summary,
    /// rows[j] = support j's rows in time order.
    pub(crate) rows: Vec<Vec<TraceRow>>,
    /// The connectors' free angle from the run's config.toml, when the face has a pan chain.
    pub(crate) joint_limit_deg: Option<f64>,
}

pub(crate) fn load(dir: &Path) -> Result<Run> {
    let summary = runtime::rundir::read_summary(dir)?;
    let path = dir.join("trace.csv");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{} has no trace.csv", dir.display()))?;
    let mut rows: Vec<Vec<TraceRow>> = vec![Vec::new(); summary.supports];
    for row in TraceRow::parse_trace(&text).with_context(|| format!("{}", path.display()))? {
        let j = row.support;
        rows.get_mut(j)
            .with_context(|| {
                format!(
                    "{}: support {j} beyond the summary's {}",
                    path.display(),
                    summary.supports
                )
            })?
            .push(row);
    }
    // A run directory without its config (an older one) still reports, without the limit.
    let joint_limit_deg = std::fs::read_to_string(dir.join("config.toml"))
        .ok()
        .and_then(|text| scenario::Config::from_toml(&text).ok())
        .and_then(|c| c.conveyor.map(|chain| chain.joint_limit_deg));
    Ok(Run {
        dir: dir.to_path_buf(),
        summary,
        rows,
        joint_limit_deg,
    })
}
