//! `longwall report DIR [DIR...]`: a self-contained `report.html` and its SVG plots, written
//! into the (first) run directory. It tells the story first (module `story`): every run's
//! face-level figures side by side, what happened in words, the face line at chosen times.
//! Then the details: tracking, error and observer plots of the supports where something
//! happened, the errors of several runs overlaid, the faces' joint angles and coupling forces
//! as support × time heatmaps (module `face`), the per-support errors summarised with the
//! full table folded, and the faults timeline. A sweep's directory (one with sweep.csv) gets
//! the sweep's report instead (module `sweep`). No scripts, no network.

mod charts;
mod face;
pub(crate) mod load;
mod page;
mod passes;
mod story;
pub mod sweep;

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};

use charts::{Scale, line_chart};
pub use charts::{Series, chart};
use load::{Run, load};
use page::{Page, escape, label};

/// Runs compared: support `j`'s |error| on a log scale, so a 0.004 mm controller reads next to
/// a 1.6 mm one.
fn compare(page: &mut Page, runs: &[Run], j: usize, out: &std::path::Path) -> Result<()> {
    let series: Vec<Series> = runs
        .iter()
        .filter(|r| j < r.rows.len())
        .map(|r| {
            (
                label(r),
                r.rows[j]
                    .iter()
                    .map(|x| (x.t_s, (x.y_m - x.yd_m) * 1e3))
                    .collect(),
            )
        })
        .collect();
    line_chart(
        &out.join("compare_error.svg"),
        &format!("support {j}: |y − y_d| of every run (log scale)"),
        "mm",
        &series,
        Scale::Log { floor: 1e-4 },
    )?;
    page.plot(
        format!("support {j}'s error, every run"),
        "compare_error.svg",
    );
    page.section("Runs compared");
    Ok(())
}

/// The first run's tracking, error and observer plots, of the supports where something
/// happened.
fn tracking(page: &mut Page, run: &Run, out: &std::path::Path) -> Result<()> {
    let focus = story::focus(run);
    let shown = &focus.supports;
    let track: Vec<Series> = shown
        .iter()
        .flat_map(|&j| {
            let rows = &run.rows[j];
            [
                (
                    format!("y {j}"),
                    rows.iter().map(|x| (x.t_s, x.y_m * 1e3)).collect(),
                ),
                (
                    format!("y_d {j}"),
                    rows.iter().map(|x| (x.t_s, x.yd_m * 1e3)).collect(),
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
        Scale::Linear,
    )?;
    page.plot("Tracking", "tracking.svg");
    let err: Vec<Series> = shown
        .iter()
        .map(|&j| {
            (
                format!("support {j}"),
                run.rows[j]
                    .iter()
                    .map(|x| (x.t_s, (x.y_m - x.yd_m) * 1e3))
                    .collect(),
            )
        })
        .collect();
    line_chart(
        &out.join("error.svg"),
        "tracking error y − y_d (central 99 % of the range; the start transient may be clipped)",
        "mm",
        &err,
        Scale::Robust,
    )?;
    page.plot("Tracking error", "error.svg");
    if run.summary.estimation.is_some() {
        let main = focus.main;
        let r0 = &run.rows[main];
        let pair = |truth: fn(&scenario::TraceRow) -> f64,
                    estimate: fn(&scenario::TraceRow) -> f64| {
            vec![
                (
                    "true".to_owned(),
                    r0.iter().map(|x| (x.t_s, truth(x))).collect(),
                ),
                (
                    "estimate".to_owned(),
                    r0.iter().map(|x| (x.t_s, estimate(x))).collect(),
                ),
            ]
        };
        line_chart(
            &out.join("velocity.svg"),
            &format!("support {main}: velocity, true and ẑ2"),
            "m/s",
            &pair(|x| x.v_mps, |x| x.z[1]),
            Scale::Robust,
        )?;
        line_chart(
            &out.join("acceleration.svg"),
            &format!("support {main}: acceleration, true and ẑ3"),
            "m/s²",
            &pair(|x| x.a_mps2, |x| x.z[2]),
            Scale::Robust,
        )?;
        line_chart(
            &out.join("phi.svg"),
            &format!("support {main}: lumped disturbance Φ (true) and Φ̂ (estimate)"),
            "m/s³",
            &pair(|x| x.phi, |x| x.phi_hat),
            Scale::Robust,
        )?;
        page.plot(
            format!("Observer: velocity of support {main}"),
            "velocity.svg",
        );
        page.plot(
            format!("Observer: acceleration of support {main}"),
            "acceleration.svg",
        );
        page.plot(format!("NNDO: Φ of support {main}"), "phi.svg");
    }
    page.section(&format!(
        "Plots of run {}: support {} ({})",
        label(run),
        shown
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        focus.why
    ));
    Ok(())
}

/// Restarts, returns and degraded supports in time order.
fn faults(page: &mut Page, run: &Run) {
    let s = &run.summary;
    let faults = &s.faults;
    if faults.restarts == 0 && faults.resumed.is_empty() && faults.degraded.is_empty() {
        return;
    }
    page.html.push_str(
        "<h2>Faults timeline</h2><table><tr><th>t (s)</th><th>support</th><th>event</th></tr>\n",
    );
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
            page.html,
            "<tr><td>{t:.3}</td><td>{j}</td><td style=\"text-align:left\">{what}</td></tr>"
        );
    }
    let _ = writeln!(
        page.html,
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

pub fn run(dirs: &[PathBuf]) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("give at least one run directory");
    }
    if let [dir] = dirs
        && dir.join("sweep.csv").exists()
        && !dir.join("summary.json").exists()
    {
        sweep::write(dir)?;
        println!("{}: report.html (the sweep's)", dir.display());
        return Ok(ExitCode::SUCCESS);
    }
    let runs = dirs.iter().map(|d| load(d)).collect::<Result<Vec<_>>>()?;
    if let Some(r) = runs.iter().find(|r| r.rows.iter().any(Vec::is_empty)) {
        bail!(
            "{}: its trace has no rows for some support",
            r.dir.display()
        );
    }
    let out = &runs[0].dir;
    let mut page = Page {
        html: String::from(
            "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>longwall report</title><style>body{font-family:sans-serif;margin:2em;max-width:980px}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;text-align:right}img{max-width:100%}</style></head><body>\n",
        ),
        plots: Vec::new(),
    };
    let first = &runs[0];
    let s = &first.summary;
    let _ = writeln!(
        page.html,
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
    story::glance(&mut page, &runs);
    story::happened(&mut page, &runs);
    passes::section(&mut page, &runs, out)?;
    for (i, r) in runs.iter().enumerate() {
        story::face_line(&mut page, r, i, out)?;
    }
    tracking(&mut page, first, out)?;
    if runs.len() > 1 {
        compare(&mut page, &runs, story::focus(first).main, out)?;
        face::compare(&mut page, &runs, out)?;
    }
    for (i, r) in runs.iter().enumerate().filter(|(_, r)| r.rows.len() > 1) {
        face::along(&mut page, r, i, out)?;
    }
    story::per_support(&mut page, &runs);
    faults(&mut page, first);
    page.html.push_str("</body></html>\n");
    runtime::rundir::write_text(out, "report.html", &page.html)?;
    println!("{}: report.html", out.display());
    Ok(ExitCode::SUCCESS)
}
