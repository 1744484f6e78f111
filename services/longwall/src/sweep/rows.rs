//! sweep.csv: one row per point, its varied values, then the main metrics of its run. The
//! sweep's report reads this file back, so the columns are written in one place.

use scenario::Summary;
use scenario::sweep::{Point, show};

/// The main metrics of one point's run, in the columns after the varied keys.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMetrics {
    pub complete: bool,
    pub pass_time_s: Option<f64>,
    pub straightness_final_mm: f64,
    pub straightness_max_mm: f64,
    pub mean_ae_mm: f64,
    pub worst_ae_mm: f64,
    pub max_connector_force_kn: f64,
    pub connector_force_p99_kn: f64,
    pub joint_stop_s: f64,
    /// Supports that declared a stall (each counted once).
    pub stalled: usize,
    pub left_behind: usize,
    /// Many shears: the pan line's range after the last pass, its worst, its trend per pass.
    pub pan_range_final_mm: Option<f64>,
    pub pan_range_worst_mm: Option<f64>,
    pub pan_range_trend_mm_per_pass: Option<f64>,
    pub wall_s: f64,
    pub config_fingerprint: String,
}

/// The metric columns, in order; the report plots the numeric ones.
pub const METRIC_COLUMNS: [&str; 16] = [
    "complete",
    "pass_time_s",
    "straightness_final_mm",
    "straightness_max_mm",
    "mean_ae_mm",
    "worst_ae_mm",
    "max_connector_force_kn",
    "connector_force_p99_kn",
    "joint_stop_s",
    "stalled",
    "left_behind",
    "pan_range_final_mm",
    "pan_range_worst_mm",
    "pan_range_trend_mm_per_pass",
    "wall_s",
    "config_fingerprint",
];

impl PointMetrics {
    pub fn of(s: &Summary) -> Self {
        let ae = s.tracking.iter().map(|t| t.ae_mm);
        let n = s.tracking.len().max(1) as f64;
        let mut stalled: Vec<usize> = s.faults.stalled.iter().map(|e| e.support).collect();
        stalled.sort_unstable();
        stalled.dedup();
        Self {
            complete: s.complete,
            pass_time_s: s.face.pass_time_s,
            straightness_final_mm: s.face.straightness_final_mm,
            straightness_max_mm: s.face.straightness_max_mm,
            mean_ae_mm: ae.clone().sum::<f64>() / n,
            worst_ae_mm: ae.fold(0.0, f64::max),
            max_connector_force_kn: s.face.max_connector_force_n / 1e3,
            connector_force_p99_kn: s.face.connector_force_p99_n / 1e3,
            joint_stop_s: s.face.joint_stop_s,
            stalled: stalled.len(),
            left_behind: s.faults.left_behind.len(),
            pan_range_final_mm: s.passes.as_ref().map(|p| p.pan_range_final_mm),
            pan_range_worst_mm: s.passes.as_ref().map(|p| p.pan_range_worst_mm),
            pan_range_trend_mm_per_pass: s.passes.as_ref().map(|p| p.pan_range_trend_mm_per_pass),
            wall_s: s.runtime.wall_s,
            config_fingerprint: s.config_fingerprint.clone(),
        }
    }

    fn cells(&self) -> [String; 16] {
        let x = |v: f64| format!("{v:.6}");
        [
            self.complete.to_string(),
            self.pass_time_s.map(x).unwrap_or_default(),
            x(self.straightness_final_mm),
            x(self.straightness_max_mm),
            x(self.mean_ae_mm),
            x(self.worst_ae_mm),
            x(self.max_connector_force_kn),
            x(self.connector_force_p99_kn),
            x(self.joint_stop_s),
            self.stalled.to_string(),
            self.left_behind.to_string(),
            self.pan_range_final_mm.map(x).unwrap_or_default(),
            self.pan_range_worst_mm.map(x).unwrap_or_default(),
            self.pan_range_trend_mm_per_pass.map(x).unwrap_or_default(),
            format!("{:.3}", self.wall_s),
            self.config_fingerprint.clone(),
        ]
    }
}

/// One row of sweep.csv.
#[derive(Debug, Clone)]
pub struct PointRow {
    pub index: usize,
    /// The run directory, relative to the sweep's.
    pub dir: String,
    pub point: Point,
    pub metrics: PointMetrics,
}

/// The whole file: `point,dir,<keys...>,<metrics...>`.
pub fn to_csv(keys: &[String], rows: &[PointRow]) -> String {
    let mut out = String::from("point,dir");
    for k in keys.iter().map(String::as_str).chain(METRIC_COLUMNS) {
        out.push(',');
        out.push_str(&cell(k));
    }
    out.push('\n');
    for r in rows {
        out.push_str(&format!("{},{}", r.index, cell(&r.dir)));
        for k in keys {
            let v = r
                .point
                .iter()
                .find(|(key, _)| key == k)
                .map(|(_, v)| show(v));
            out.push(',');
            out.push_str(&cell(&v.unwrap_or_default()));
        }
        for c in r.metrics.cells() {
            out.push(',');
            out.push_str(&c);
        }
        out.push('\n');
    }
    out
}

/// A CSV cell: quoted when it holds a comma or a quote.
fn cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}
