//! `longwall report DIR [DIR...]`: a self-contained `report.html` and its SVG plots, written
//! into the (first) run directory: the Table-2 style error table, tracking and error plots,
//! the observer's estimates against the truth, for faces a support × time heatmap of the
//! position error, neighbour-gap deviation and coupling force, and the faults timeline. With
//! several directories: one table and the errors overlaid. No scripts, no network.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use plotters::prelude::*;

/// The columns of trace.csv a report uses.
#[derive(Debug, Clone, Copy)]
struct Row {
    t: f64,
    yd: f64,
    y: f64,
    v: f64,
    a: f64,
    z2: f64,
    z3: f64,
    phi: f64,
    phi_hat: f64,
    fc: f64,
}

struct Run {
    dir: PathBuf,
    summary: scenario::Summary,
    /// rows[j] = support j's rows in time order.
    rows: Vec<Vec<Row>>,
}

fn load(dir: &Path) -> Result<Run> {
    let summary: scenario::Summary = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).with_context(|| {
            format!(
                "{} has no summary.json: is it a run directory?",
                dir.display()
            )
        })?,
    )
    .with_context(|| format!("{}/summary.json is not a longwall summary", dir.display()))?;
    let text = std::fs::read_to_string(dir.join("trace.csv"))
        .with_context(|| format!("{} has no trace.csv", dir.display()))?;
    let mut lines = text.lines();
    let header = lines.next().context("trace.csv is empty")?;
    if header != scenario::trace::HEADER {
        bail!("{}/trace.csv has an unknown header", dir.display());
    }
    let mut rows: Vec<Vec<Row>> = vec![Vec::new(); summary.supports];
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| {
            f.get(k)
                .and_then(|x| x.parse::<f64>().ok())
                .with_context(|| {
                    format!("trace.csv line {}: field {} is not a number", i + 2, k + 1)
                })
        };
        let support: usize = f
            .get(1)
            .and_then(|x| x.parse().ok())
            .with_context(|| format!("trace.csv line {}: bad support", i + 2))?;
        let row = Row {
            t: num(0)?,
            yd: num(2)?,
            y: num(3)?,
            v: num(5)?,
            a: num(6)?,
            z2: num(8)?,
            z3: num(9)?,
            phi: num(11)?,
            phi_hat: num(12)?,
            fc: num(16)?,
        };
        rows.get_mut(support)
            .with_context(|| {
                format!(
                    "trace.csv line {}: support {support} beyond the summary's {}",
                    i + 2,
                    summary.supports
                )
            })?
            .push(row);
    }
    Ok(Run {
        dir: dir.to_path_buf(),
        summary,
        rows,
    })
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

pub(crate) type Series = (String, Vec<(f64, f64)>);

/// A line chart of several series over time to an SVG file.
fn line_chart(path: &Path, title: &str, y_label: &str, series: &[Series]) -> Result<()> {
    chart(path, title, "t (s)", y_label, series)
}

/// A line chart of several (x, y) series to an SVG file.
pub(crate) fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    // No finite point, or a single value: a unit range around it.
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    } else if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if !y0.is_finite() {
        (y0, y1) = (-1.0, 1.0);
    } else if y1 <= y0 {
        (y0, y1) = (y0 - 1.0, y1 + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let root = SVGBackend::new(path, (900, 360)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()?;
    for (i, (name, pts)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                pts.iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite()),
                colour,
            ))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A support × time heatmap of `value` (colour: magnitude relative to the largest).
fn heatmap(
    path: &Path,
    title: &str,
    run: &Run,
    value: impl Fn(&Run, usize, usize) -> f64,
) -> Result<f64> {
    let n = run.rows.len();
    let steps = run.rows.iter().map(Vec::len).min().unwrap_or(0);
    if steps == 0 {
        bail!("no rows to draw");
    }
    let columns = steps.min(400);
    let stride = steps.div_ceil(columns);
    let mut grid = vec![vec![0.0f64; columns]; n];
    let mut peak = 0.0f64;
    for (j, row) in grid.iter_mut().enumerate() {
        for (c, cell) in row.iter_mut().enumerate() {
            let k = (c * stride).min(steps - 1);
            *cell = value(run, j, k).abs();
            peak = peak.max(*cell);
        }
    }
    let t_end = run.rows[0][steps - 1].t;
    let root = SVGBackend::new(path, (900, 360)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title} (max {peak:.3})"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, 0.0..n as f64)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("support")
        .disable_mesh()
        .draw()?;
    let dt = t_end / columns as f64;
    chart.draw_series(grid.iter().enumerate().flat_map(|(j, row)| {
        row.iter().enumerate().map(move |(c, &v)| {
            let w = if peak > 0.0 { v / peak } else { 0.0 };
            let colour = RGBColor(
                (255.0 * w) as u8,
                (255.0 * (1.0 - (2.0 * w - 1.0).abs())) as u8,
                (255.0 * (1.0 - w)) as u8,
            );
            Rectangle::new(
                [
                    (c as f64 * dt, j as f64),
                    ((c + 1) as f64 * dt, j as f64 + 1.0),
                ],
                colour.filled(),
            )
        })
    }))?;
    root.present()?;
    Ok(peak)
}

fn shown_supports(n: usize) -> Vec<usize> {
    if n <= 6 {
        (0..n).collect()
    } else {
        vec![0, n / 4, n / 2, 3 * n / 4, n - 1]
    }
}

fn table(runs: &[Run]) -> String {
    let mut html = String::from(
        "<table><tr><th>run</th><th>controller</th><th>support</th><th>Ae mm</th><th>Me mm</th><th>Se mm</th></tr>\n",
    );
    for r in runs {
        for t in &r.summary.tracking {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td></tr>",
                escape(&r.dir.display().to_string()),
                escape(&r.summary.controller),
                t.support,
                t.ae_mm,
                t.me_mm,
                t.se_mm
            );
        }
    }
    html.push_str("</table>\n");
    html
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

pub fn run(dirs: &[PathBuf]) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("give at least one run directory");
    }
    let runs = dirs.iter().map(|d| load(d)).collect::<Result<Vec<_>>>()?;
    let out = &runs[0].dir;
    let mut plots: Vec<(String, String)> = Vec::new();
    let mut html = String::from(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>longwall report</title><style>body{font-family:sans-serif;margin:2em;max-width:960px}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;text-align:right}img{max-width:100%}</style></head><body>\n",
    );
    let first = &runs[0];
    let s = &first.summary;
    let _ = writeln!(
        html,
        "<h1>longwall report</h1><p>{} / {} / {}: {} supports, {} ticks, {}; seed {}, fingerprint {}, trace {}</p>",
        escape(&s.preset),
        escape(&s.controller),
        escape(&s.mode),
        s.supports,
        s.ticks,
        if s.complete { "complete" } else { "incomplete" },
        s.seed,
        s.config_fingerprint,
        &s.trace_sha256[..16.min(s.trace_sha256.len())]
    );
    html.push_str("<h2>Tracking errors (Eqs. 29–31)</h2>\n");
    html.push_str(&table(&runs));

    if runs.len() > 1 {
        let series: Vec<Series> = runs
            .iter()
            .map(|r| {
                (
                    format!("{} {}", r.summary.controller, r.dir.display()),
                    r.rows[0]
                        .iter()
                        .map(|x| (x.t, (x.y - x.yd) * 1e3))
                        .collect(),
                )
            })
            .collect();
        line_chart(
            &out.join("compare_error.svg"),
            "support 0: y − y_d, runs overlaid",
            "mm",
            &series,
        )?;
        plots.push((
            "Runs compared: support 0's error".into(),
            "compare_error.svg".into(),
        ));
    }
    let shown = shown_supports(first.rows.len());
    let track: Vec<Series> = shown
        .iter()
        .flat_map(|&j| {
            let rows = &first.rows[j];
            [
                (
                    format!("y {j}"),
                    rows.iter().map(|x| (x.t, x.y * 1e3)).collect(),
                ),
                (
                    format!("y_d {j}"),
                    rows.iter().map(|x| (x.t, x.yd * 1e3)).collect(),
                ),
            ]
        })
        .take(6)
        .collect();
    line_chart(
        &out.join("tracking.svg"),
        "position and reference",
        "mm",
        &track,
    )?;
    plots.push(("Tracking".into(), "tracking.svg".into()));
    let err: Vec<Series> = shown
        .iter()
        .map(|&j| {
            (
                format!("support {j}"),
                first.rows[j]
                    .iter()
                    .map(|x| (x.t, (x.y - x.yd) * 1e3))
                    .collect(),
            )
        })
        .collect();
    line_chart(&out.join("error.svg"), "tracking error y − y_d", "mm", &err)?;
    plots.push(("Tracking error".into(), "error.svg".into()));
    if s.estimation.is_some() {
        let r0 = &first.rows[0];
        line_chart(
            &out.join("velocity.svg"),
            "support 0: velocity, true and ẑ2",
            "m/s",
            &[
                ("true".into(), r0.iter().map(|x| (x.t, x.v)).collect()),
                ("estimate".into(), r0.iter().map(|x| (x.t, x.z2)).collect()),
            ],
        )?;
        line_chart(
            &out.join("acceleration.svg"),
            "support 0: acceleration, true and ẑ3",
            "m/s²",
            &[
                ("true".into(), r0.iter().map(|x| (x.t, x.a)).collect()),
                ("estimate".into(), r0.iter().map(|x| (x.t, x.z3)).collect()),
            ],
        )?;
        line_chart(
            &out.join("phi.svg"),
            "support 0: lumped disturbance Φ and Φ̂",
            "m/s³",
            &[
                ("Φ".into(), r0.iter().map(|x| (x.t, x.phi)).collect()),
                ("Φ̂".into(), r0.iter().map(|x| (x.t, x.phi_hat)).collect()),
            ],
        )?;
        plots.extend([
            ("Observer: velocity".into(), "velocity.svg".into()),
            ("Observer: acceleration".into(), "acceleration.svg".into()),
            ("NNDO: Φ".into(), "phi.svg".into()),
        ]);
    }
    if first.rows.len() > 1 {
        heatmap(
            &out.join("heat_error.svg"),
            "|y − y_d| (mm)",
            first,
            |r, j, k| (r.rows[j][k].y - r.rows[j][k].yd) * 1e3,
        )?;
        heatmap(
            &out.join("heat_gap.svg"),
            "|neighbour-gap deviation| (mm)",
            first,
            |r, j, k| {
                if j == 0 {
                    0.0
                } else {
                    ((r.rows[j][k].y - r.rows[j - 1][k].y)
                        - (r.rows[j][k].yd - r.rows[j - 1][k].yd))
                        * 1e3
                }
            },
        )?;
        heatmap(
            &out.join("heat_force.svg"),
            "|coupling force| (N)",
            first,
            |r, j, k| r.rows[j][k].fc,
        )?;
        plots.extend([
            ("Face: position error".into(), "heat_error.svg".into()),
            (
                "Face: neighbour-gap deviation".into(),
                "heat_gap.svg".into(),
            ),
            ("Face: coupling force".into(), "heat_force.svg".into()),
        ]);
        let f = &s.face;
        let _ = writeln!(
            html,
            "<p>Face: straightness final {:.3} mm, max {:.3} mm; largest neighbour-gap deviation {:.3} mm ({:.3} mm while both push); largest coupling force {:.1} N.</p>",
            f.straightness_final_mm,
            f.straightness_max_mm,
            f.max_neighbour_gap_mm,
            f.max_neighbour_gap_moving_mm,
            f.max_coupling_force_n
        );
    }
    let faults = &s.faults;
    if faults.restarts > 0 || !faults.resumed.is_empty() || !faults.degraded.is_empty() {
        html.push_str("<h2>Faults timeline</h2><table><tr><th>t (s)</th><th>support</th><th>event</th></tr>\n");
        let dt = s.dt_control_s;
        let mut events: Vec<(f64, usize, String)> = faults
            .resumed
            .iter()
            .map(|r| {
                (
                    r.tick as f64 * dt,
                    r.support,
                    format!(
                        "back after {} missed ticks, command jump {:.4} V",
                        r.missed_ticks, r.command_jump_v
                    ),
                )
            })
            .collect();
        events.extend(faults.degraded.iter().map(|d| {
            (
                d.tick as f64 * dt,
                d.support,
                format!("safe state: {}", escape(&d.reason)),
            )
        }));
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (t, j, what) in events {
            let _ = writeln!(
                html,
                "<tr><td>{t:.3}</td><td>{j}</td><td style=\"text-align:left\">{what}</td></tr>"
            );
        }
        let _ = writeln!(
            html,
            "</table><p>restarts {}, missed commands {}, safe ticks {}, stale-neighbour ticks {}, rejected commands {}; restart latency (ms): {:?}</p>",
            faults.restarts,
            faults.missed_commands,
            faults.safe_ticks,
            faults.stale_neighbour_ticks,
            faults.rejected_commands,
            faults
                .restart_latency_ms
                .iter()
                .map(|x| (x * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
    }
    for (title, file) in &plots {
        let _ = writeln!(
            html,
            "<h2>{}</h2><img src=\"{}\" alt=\"{}\">",
            escape(title),
            file,
            escape(title)
        );
    }
    html.push_str("</body></html>\n");
    crate::rundir::write_text(out, "report.html", &html)?;
    println!("{}: report.html and {} plots", out.display(), plots.len());
    Ok(ExitCode::SUCCESS)
}
