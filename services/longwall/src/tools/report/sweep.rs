//! The report of a sweep, from its sweep.csv: a table of the points, then each main metric
//! against each varied key (over the other keys: the mean, and the least and the most).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};

use super::charts::{Series, chart};
use super::page::escape;

/// The metrics plotted against every key: (column, axis label).
const PLOTTED: [(&str, &str); 7] = [
    ("straightness_final_mm", "final straightness (mm)"),
    (
        "pan_range_final_mm",
        "pan line range after the last pass (mm)",
    ),
    (
        "pan_range_trend_mm_per_pass",
        "pan line range's trend (mm per pass)",
    ),
    ("mean_ae_mm", "mean Ae (mm)"),
    ("max_connector_force_kn", "largest connector force (kN)"),
    ("pass_time_s", "pass time (s)"),
    ("joint_stop_s", "time at a joint stop (s)"),
];

/// The first metric column: the varied keys are the columns between `dir` and it.
const FIRST_METRIC: &str = "complete";

/// Write `dir`/report.html and its plots from `dir`/sweep.csv.
pub fn write(dir: &Path) -> Result<()> {
    let path = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{} has no sweep.csv", dir.display()))?;
    let table =
        parse(&text).with_context(|| format!("{} is not a sweep's table", path.display()))?;
    let mut html = String::from(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>longwall sweep</title><style>body{font-family:sans-serif;margin:2em;max-width:980px}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;text-align:right}img{max-width:100%}</style></head><body>\n",
    );
    let _ = writeln!(
        html,
        "<h1>longwall sweep</h1><p>{} points over {}.</p>",
        table.rows.len(),
        if table.keys.is_empty() {
            "no key".to_owned()
        } else {
            table
                .keys
                .iter()
                .map(|k| format!("<code>{}</code>", escape(k)))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    for (k, key) in table.keys.iter().enumerate() {
        let _ = writeln!(html, "<h2>Against {}</h2>", escape(key));
        let categories = table.categories(k);
        if let Some(names) = &categories {
            let _ = writeln!(
                html,
                "<p>Not a number: x is the value's place in {}.</p>",
                names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| format!("{i} = {}", escape(n)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        for (metric, label) in PLOTTED {
            let Some(series) = table.against(k, metric, categories.as_deref()) else {
                continue;
            };
            let file = format!("sweep-{}-{metric}.svg", slug(key));
            chart(
                &dir.join(&file),
                &format!("{label} against {key}"),
                key,
                label,
                &series,
            )?;
            let _ = writeln!(
                html,
                "<img src=\"{file}\" alt=\"{} against {}\">",
                escape(label),
                escape(key)
            );
        }
    }
    html.push_str("<h2>Points</h2>\n<table><tr>");
    for h in &table.header {
        let _ = write!(html, "<th>{}</th>", escape(h));
    }
    html.push_str("</tr>\n");
    for row in &table.rows {
        html.push_str("<tr>");
        for (i, cell) in row.iter().enumerate() {
            if i == 1 {
                let _ = write!(
                    html,
                    "<td><a href=\"{0}/summary.json\">{0}</a></td>",
                    escape(cell)
                );
            } else {
                let _ = write!(html, "<td>{}</td>", escape(cell));
            }
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table></body></html>\n");
    runtime::rundir::write_text(dir, "report.html", &html)
}

/// sweep.csv, read back.
struct Table {
    header: Vec<String>,
    keys: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The values of key k when one of them is not a number, in order of appearance.
    fn categories(&self, k: usize) -> Option<Vec<String>> {
        let col = 2 + k;
        let numeric = self.rows.iter().all(|r| r[col].parse::<f64>().is_ok());
        if numeric {
            return None;
        }
        let mut names: Vec<String> = Vec::new();
        for r in &self.rows {
            if !names.contains(&r[col]) {
                names.push(r[col].clone());
            }
        }
        Some(names)
    }

    /// `metric` against key k: its mean over the points that share a value of k, and (with
    /// other keys varied) the least and the most. None when the metric has no value.
    fn against(
        &self,
        k: usize,
        metric: &str,
        categories: Option<&[String]>,
    ) -> Option<Vec<Series>> {
        let m = self.column(metric)?;
        let mut groups: BTreeMap<u64, (f64, Vec<f64>)> = BTreeMap::new();
        for r in &self.rows {
            let x = match categories {
                Some(names) => names.iter().position(|n| *n == r[2 + k])? as f64,
                None => r[2 + k].parse::<f64>().ok()?,
            };
            let Ok(y) = r[m].parse::<f64>() else { continue };
            // Group by the exact value (its bits, ordered for finite numbers of one sign is
            // enough here: the x axis is sorted below).
            groups
                .entry(x.to_bits())
                .or_insert((x, Vec::new()))
                .1
                .push(y);
        }
        if groups.is_empty() {
            return None;
        }
        let mut stats: Vec<(f64, f64, f64, f64)> = groups
            .into_values()
            .map(|(x, ys)| {
                let mean = ys.iter().sum::<f64>() / ys.len() as f64;
                let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (x, mean, lo, hi)
            })
            .collect();
        stats.sort_by(|a, b| a.0.total_cmp(&b.0));
        let line = |name: &str, f: fn(&(f64, f64, f64, f64)) -> f64| -> Series {
            (name.to_owned(), stats.iter().map(|s| (s.0, f(s))).collect())
        };
        if stats.iter().all(|s| s.2 == s.3) {
            return Some(vec![line("value", |s| s.1)]);
        }
        Some(vec![
            line("mean", |s| s.1),
            line("least", |s| s.2),
            line("most", |s| s.3),
        ])
    }
}

fn parse(text: &str) -> Result<Table> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = split(lines.next().context("empty")?);
    if header.len() < 3 || header[0] != "point" || header[1] != "dir" {
        bail!("the header does not start with point,dir");
    }
    let first_metric = header
        .iter()
        .position(|h| h == FIRST_METRIC)
        .context("no `complete` column")?;
    let keys = header[2..first_metric].to_vec();
    let rows: Vec<Vec<String>> = lines.map(split).collect();
    if let Some((i, r)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != header.len())
    {
        bail!(
            "row {} has {} cells under a header of {}",
            i + 1,
            r.len(),
            header.len()
        );
    }
    Ok(Table { header, keys, rows })
}

/// One CSV line's cells (a quoted cell may hold commas and doubled quotes).
fn split(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            (c, _) => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// A key as a file name.
fn slug(key: &str) -> String {
    key.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "point,dir,\"a.b\",seed,complete,pass_time_s,mean_ae_mm\n\
        0,points/p000,1.5,1,true,10,0.2\n\
        1,points/p001,1.5,2,true,,0.4\n\
        2,points/p002,3,1,true,12,0.6\n";

    #[test]
    fn a_metric_against_a_key_is_its_mean_least_and_most_over_the_other_keys() {
        let t = parse(CSV).expect("a table");
        assert_eq!(t.keys, ["a.b", "seed"]);
        let s = t.against(0, "mean_ae_mm", None).expect("series");
        let names: Vec<&str> = s.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["mean", "least", "most"]);
        let close = |a: &[(f64, f64)], b: &[(f64, f64)]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(p, q)| (p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12)
        };
        assert!(close(&s[0].1, &[(1.5, 0.3), (3.0, 0.6)]), "{:?}", s[0].1);
        assert!(close(&s[1].1, &[(1.5, 0.2), (3.0, 0.6)]));
        assert!(close(&s[2].1, &[(1.5, 0.4), (3.0, 0.6)]));
        // An empty cell (no pass) is left out, not read as zero.
        let pass = t.against(0, "pass_time_s", None).expect("series");
        assert_eq!(
            pass,
            vec![("value".to_owned(), vec![(1.5, 10.0), (3.0, 12.0)])]
        );
        assert!(t.against(0, "no_such_metric", None).is_none());
    }

    #[test]
    fn a_key_of_words_is_plotted_by_its_place() {
        let t =
            parse("point,dir,mode,complete,mean_ae_mm\n0,d0,none,true,1\n1,d1,governor,true,2\n")
                .expect("a table");
        let names = t.categories(0).expect("words");
        assert_eq!(names, ["none", "governor"]);
        let s = t.against(0, "mean_ae_mm", Some(&names)).expect("series");
        assert_eq!(s[0].1, vec![(0.0, 1.0), (1.0, 2.0)]);
        assert!(parse("point,dir,x\n0,d\n").is_err());
        assert_eq!(
            split("1,\"a,b\",\"say \"\"hi\"\"\""),
            ["1", "a,b", "say \"hi\""]
        );
    }
}
