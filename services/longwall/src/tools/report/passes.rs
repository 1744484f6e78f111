//! A face of many shears on the report, first: the pan line's and the shield line's
//! straightness against the pass (every run compared on one chart), and the first run's face
//! line at its first, middle and last pass (from passes.csv), as the deviation of each pan
//! from the straight line fitted to it (docs/shears.md, "Metrics per pass").

use std::path::Path;

use anyhow::{Context, Result};
use scenario::metrics::passes::line_deviation;

use super::charts::{Series, chart};
use super::load::Run;
use super::page::{Page, label};

/// The section, when any run has passes.
pub(super) fn section(page: &mut Page, runs: &[Run], out: &Path) -> Result<()> {
    let with: Vec<&Run> = runs.iter().filter(|r| r.summary.passes.is_some()).collect();
    if with.is_empty() {
        return Ok(());
    }
    let mut series: Vec<Series> = Vec::new();
    for r in &with {
        let Some(p) = &r.summary.passes else { continue };
        let at = |f: fn(&scenario::metrics::passes::PassRecord) -> f64| -> Vec<(f64, f64)> {
            p.records
                .iter()
                .map(|x| (f64::from(x.pass + 1), f(x)))
                .collect()
        };
        series.push((format!("pan: {}", label(r)), at(|x| x.pan.range_mm)));
        if with.len() == 1 {
            series.push(("shield".to_owned(), at(|x| x.shield.range_mm)));
        }
    }
    chart(
        &out.join("passes-straightness.svg"),
        "straightness after each pass (range about the fitted line)",
        "pass",
        "mm",
        &series,
    )?;
    page.plot("Straightness against the pass", "passes-straightness.svg");
    let first = with[0];
    if let Some(lines) = face_lines(&first.dir.join("passes.csv"))? {
        chart(
            &out.join("passes-face-line.svg"),
            &format!("pan line of {} at chosen passes", label(first)),
            "support",
            "deviation from the fitted line (mm)",
            &lines,
        )?;
        page.plot("The face line at chosen passes", "passes-face-line.svg");
    }
    page.section("Many shears");
    Ok(())
}

/// The pan line's deviation at the first, middle and last pass in passes.csv (None without
/// the file).
fn face_lines(path: &Path) -> Result<Option<Vec<Series>>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(None);
    };
    let mut by_pass: Vec<Vec<f64>> = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let parse = |k: usize| -> Result<f64> {
            f.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .with_context(|| {
                    format!(
                        "{} line {}: not a number in column {k}",
                        path.display(),
                        i + 1
                    )
                })
        };
        // The file's passes count from 0 and come in order: a pass is one already seen or
        // the next.
        let pass = f
            .first()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&p| p <= by_pass.len())
            .with_context(|| {
                format!(
                    "{} line {}: the pass is not the one before or the next ({} so far)",
                    path.display(),
                    i + 1,
                    by_pass.len()
                )
            })?;
        if pass == by_pass.len() {
            by_pass.push(Vec::new());
        }
        by_pass[pass].push(parse(2)?);
    }
    let n = by_pass.len();
    if n == 0 {
        return Ok(None);
    }
    let mut chosen = vec![0, n / 2, n - 1];
    chosen.dedup();
    Ok(Some(
        chosen
            .into_iter()
            .map(|p| {
                let d = line_deviation(&by_pass[p]);
                (
                    format!("pass {}", p + 1),
                    d.iter().enumerate().map(|(j, x)| (j as f64, *x)).collect(),
                )
            })
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// passes.csv's face lines are labelled by pass from 1; a pass out of order (a corrupt or
    /// foreign file) is refused with its line, not taken as a size.
    #[test]
    fn face_lines_read_passes_in_order_and_refuse_others() {
        let dir =
            std::env::temp_dir().join(format!("longwall-report-passes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("passes.csv");
        let header = "pass,support,pan_mm,shield_mm,web_mm\n";
        let rows: String = (0..3)
            .flat_map(|p| (0..4).map(move |j| format!("{p},{j},{},0,800\n", 800 * p + j)))
            .collect();
        std::fs::write(&path, format!("{header}{rows}")).expect("write");
        let lines = face_lines(&path).expect("read").expect("lines");
        let labels: Vec<&str> = lines.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["pass 1", "pass 2", "pass 3"]);

        std::fs::write(&path, format!("{header}0,0,1,0,800\n1e18,1,1,0,800\n")).expect("write");
        let err = face_lines(&path).expect_err("refused").to_string();
        assert!(err.contains("line 3"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
