//! Metrics of a face over many shears, one record per pass: the pan line's and the shield
//! line's straightness, the largest connector force, and the spread of the web cut; and a
//! summary over the passes (trend, final, worst).
//!
//! Straightness is taken against the straight line fitted to the line by least squares over
//! the supports' places j (a face is judged by its bends, not by how far it has advanced, nor
//! by a tilt the gate roads take up): with d_j = y_j − (a + b j),
//! ```text
//! range = max d − min d,   rms = √(Σ d² / N)
//! ```
//! in mm. The web cut at support j in pass p is P_j(p) − P_j(p−1): its spread is max − min.

use serde::{Deserialize, Serialize};

/// A line's straightness, mm.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Straightness {
    pub range_mm: f64,
    pub rms_mm: f64,
}

impl Straightness {
    pub fn of(line_m: &[f64]) -> Self {
        let d = line_deviation(line_m);
        if d.is_empty() {
            return Self::default();
        }
        let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        Self {
            range_mm: (hi - lo) * 1e3,
            rms_mm: rms * 1e3,
        }
    }
}

/// d_j: each point's deviation from the least-squares line through (j, y_j), m.
pub fn line_deviation(line_m: &[f64]) -> Vec<f64> {
    let n = line_m.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let nf = n as f64;
    let mean_j = (nf - 1.0) / 2.0;
    let mean_y = line_m.iter().sum::<f64>() / nf;
    let (mut sjy, mut sjj) = (0.0, 0.0);
    for (j, y) in line_m.iter().enumerate() {
        let dj = j as f64 - mean_j;
        sjy += dj * (y - mean_y);
        sjj += dj * dj;
    }
    let slope = sjy / sjj;
    line_m
        .iter()
        .enumerate()
        .map(|(j, y)| y - (mean_y + slope * (j as f64 - mean_j)))
        .collect()
}

/// One pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassRecord {
    /// 0 for the first.
    pub pass: u32,
    /// When the record was taken (the pass's end, or the run's), s.
    pub t_s: f64,
    pub pan: Straightness,
    pub shield: Straightness,
    /// The largest |f_c| on any node during the pass, N.
    pub max_connector_force_n: f64,
    /// The web cut over the pass: its mean and its spread (max − min) along the face, mm.
    pub web_mean_mm: f64,
    pub web_spread_mm: f64,
}

impl PassRecord {
    pub fn of(
        pass: u32,
        t_s: f64,
        pans_m: &[f64],
        bases_m: &[f64],
        webs_m: &[f64],
        max_connector_force_n: f64,
    ) -> Self {
        let lo = webs_m.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = webs_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            pass,
            t_s,
            pan: Straightness::of(pans_m),
            shield: Straightness::of(bases_m),
            max_connector_force_n,
            web_mean_mm: webs_m.iter().sum::<f64>() / webs_m.len().max(1) as f64 * 1e3,
            web_spread_mm: if lo.is_finite() { (hi - lo) * 1e3 } else { 0.0 },
        }
    }
}

/// The lines of one pass, for passes.csv and the report, m.
#[derive(Debug, Clone, PartialEq)]
pub struct PassLine {
    pub pass: u32,
    pub pans_m: Vec<f64>,
    pub bases_m: Vec<f64>,
    pub webs_m: Vec<f64>,
}

/// The passes in summary.json: every record, and what they add up to.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PassesSummary {
    pub records: Vec<PassRecord>,
    /// The pan line's range: its least-squares slope over the passes, mm per pass.
    pub pan_range_trend_mm_per_pass: f64,
    /// The pan line's range after the last pass, and its largest over the passes, mm.
    pub pan_range_final_mm: f64,
    pub pan_range_worst_mm: f64,
    pub shield_range_final_mm: f64,
    pub shield_range_worst_mm: f64,
    /// The largest connector force over all passes, N.
    pub max_connector_force_n: f64,
    /// Under `offsets`, the bound its pan line's range keeps on every pass
    /// (`ValidConfig::offsets_bound_m`), mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offsets_bound_mm: Option<f64>,
}

impl PassesSummary {
    /// The summary of `records`, with the bound the run's alignment states (m), if any.
    pub fn of(records: Vec<PassRecord>, offsets_bound_m: Option<f64>) -> Self {
        let ranges: Vec<f64> = records.iter().map(|r| r.pan.range_mm).collect();
        let worst = |f: fn(&PassRecord) -> f64| records.iter().map(f).fold(0.0, f64::max);
        Self {
            pan_range_trend_mm_per_pass: trend(&ranges),
            pan_range_final_mm: records.last().map_or(0.0, |r| r.pan.range_mm),
            pan_range_worst_mm: worst(|r| r.pan.range_mm),
            shield_range_final_mm: records.last().map_or(0.0, |r| r.shield.range_mm),
            shield_range_worst_mm: worst(|r| r.shield.range_mm),
            max_connector_force_n: worst(|r| r.max_connector_force_n),
            offsets_bound_mm: offsets_bound_m.map(|b| b * 1e3),
            records,
        }
    }

    /// Whether every pass kept within the stated bound (None where none is stated).
    pub fn within_bound(&self) -> Option<bool> {
        self.offsets_bound_mm.map(|b| self.pan_range_worst_mm <= b)
    }
}

/// The least-squares slope of values over their index (0 for fewer than two).
fn trend(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let d = line_deviation(values);
    // The fitted line a + b·j is y − d; its step from one pass to the next is b.
    (values[1] - d[1]) - (values[0] - d[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line, however tilted, is straight; a kink shows its depth.
    #[test]
    fn straightness_is_taken_against_the_fitted_line() {
        let tilted: Vec<f64> = (0..10).map(|j| 0.5 + 0.01 * j as f64).collect();
        let s = Straightness::of(&tilted);
        assert!(s.range_mm < 1e-9 && s.rms_mm < 1e-9, "{s:?}");
        let mut kinked = vec![0.0; 11];
        kinked[5] = -0.02;
        let k = Straightness::of(&kinked);
        assert!((k.range_mm - 20.0).abs() < 0.01, "{k:?}");
        assert!(k.rms_mm > 5.0 && k.rms_mm < 7.0, "{k:?}");
    }

    /// The summary's trend is the slope of the pan ranges over the passes.
    #[test]
    fn the_summary_gives_trend_final_and_worst() {
        let record = |pass: u32, range: f64| PassRecord {
            pass,
            t_s: f64::from(pass),
            pan: Straightness {
                range_mm: range,
                rms_mm: 0.0,
            },
            shield: Straightness::default(),
            max_connector_force_n: f64::from(pass) * 1e3,
            web_mean_mm: 800.0,
            web_spread_mm: 0.0,
        };
        let records = vec![
            record(0, 2.0),
            record(1, 4.0),
            record(2, 6.0),
            record(3, 5.0),
        ];
        let s = PassesSummary::of(records.clone(), None);
        assert_eq!(s.within_bound(), None);
        let bounded = |b_mm: f64| PassesSummary::of(records.clone(), Some(b_mm * 1e-3));
        assert_eq!(bounded(6.5).within_bound(), Some(true));
        assert_eq!(bounded(5.5).within_bound(), Some(false));
        assert!(
            (s.pan_range_trend_mm_per_pass - 1.1).abs() < 1e-9,
            "{}",
            s.pan_range_trend_mm_per_pass
        );
        assert_eq!((s.pan_range_final_mm, s.pan_range_worst_mm), (5.0, 6.0));
        assert_eq!(s.max_connector_force_n, 3e3);
        let webs = PassRecord::of(0, 1.0, &[0.0, 0.0], &[0.0, 0.0], &[0.8, 0.79], 0.0);
        assert!((webs.web_spread_mm - 10.0).abs() < 1e-9);
    }
}
