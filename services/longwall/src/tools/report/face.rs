//! The report's face sections: support × time heatmaps of one run (position error, gap
//! deviation, joint angle, coupling force), and several runs' joint angles and coupling forces
//! side by side on one colour scale (their face metrics are the story's table, first).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::charts::{Grid, heatmap};
use super::load::Run;
use super::page::{Page, escape, label};

/// A support × time grid of `value` from the recorded rows, at most 400 columns.
fn grid(run: &Run, value: impl Fn(&Run, usize, usize) -> f64) -> Option<Grid> {
    let steps = run.rows.iter().map(Vec::len).min().unwrap_or(0);
    if steps < 2 {
        return None;
    }
    let columns = steps.min(400);
    let stride = steps.div_ceil(columns);
    let cells = (0..run.rows.len())
        .map(|j| {
            (0..steps)
                .step_by(stride)
                .map(|k| value(run, j, k))
                .collect()
        })
        .collect();
    let dt_s = (run.rows[0][1].t_s - run.rows[0][0].t_s) * stride as f64;
    Some(Grid { cells, dt_s })
}

/// A heatmap cell's value: (run, support, recorded row).
type CellOf = fn(&Run, usize, usize) -> f64;

fn joint_angle(r: &Run, j: usize, k: usize) -> f64 {
    r.rows[j][k].theta_deg
}

fn coupling_force(r: &Run, j: usize, k: usize) -> f64 {
    r.rows[j][k].fc_n
}

/// What the recorded trace is, for a heatmap's caption.
fn decimation(run: &Run) -> String {
    let every = run.summary.ticks / run.rows[0].len().max(1) as u64;
    format!(
        "every {}th tick, decimated to the plot's columns; the table's maxima are over every tick",
        every.max(1)
    )
}

/// One run's face along its length over time.
pub(super) fn along(page: &mut Page, run: &Run, index: usize, out: &Path) -> Result<()> {
    let maps: [(&str, &str, &str, CellOf); 4] = [
        ("error", "|y − y_d|", "mm", |r, j, k| {
            (r.rows[j][k].y_m - r.rows[j][k].yd_m) * 1e3
        }),
        ("gap", "|neighbour-gap deviation|", "mm", |r, j, k| {
            if j == 0 {
                0.0
            } else {
                ((r.rows[j][k].y_m - r.rows[j - 1][k].y_m)
                    - (r.rows[j][k].yd_m - r.rows[j - 1][k].yd_m))
                    * 1e3
            }
        }),
        ("angle", "|joint angle θ|", "°", joint_angle),
        ("force", "|coupling force|", "N", coupling_force),
    ];
    for (key, title, unit, value) in maps {
        if key == "angle" && run.joint_limit_deg.is_none() {
            continue; // no pan chain
        }
        let Some(g) = grid(run, value) else {
            continue;
        };
        let file = format!("heat_{key}_{index}.svg");
        // The joint angle is coloured up to the free angle: red is a connector on its stop.
        let top = if key == "angle" {
            run.joint_limit_deg
        } else {
            None
        };
        let peak = heatmap(&out.join(&file), title, unit, &g, top)?;
        page.plot(
            format!(
                "{title}: largest {peak:.3} {unit} in the recorded trace ({})",
                decimation(run)
            ),
            &file,
        );
    }
    let f = &run.summary.face;
    let _ = writeln!(
        page.html,
        "<p>Face of {}: straightness final {:.3} mm, max {:.3} mm; largest neighbour-gap deviation {:.3} mm ({:.3} mm while both push); largest coupling force {:.1} N (every tick).</p>",
        escape(&label(run)),
        f.straightness_final_mm,
        f.straightness_max_mm,
        f.max_neighbour_gap_mm,
        f.max_neighbour_gap_moving_mm,
        f.max_coupling_force_n
    );
    page.section(&format!("The face along its length: {}", label(run)));
    Ok(())
}

/// Several faces: their metrics in one table, then joint angle and coupling force side by side,
/// each quantity on the same colour scale for every run.
pub(super) fn compare(page: &mut Page, runs: &[Run], out: &Path) -> Result<()> {
    let faces: Vec<(usize, &Run)> = runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.rows.len() > 1)
        .collect();
    if faces.len() < 2 {
        return Ok(());
    }
    page.html.push_str("<h2>Faces compared</h2>\n");
    let quantities: [(&str, &str, &str, CellOf); 2] = [
        ("angle", "|joint angle θ|", "°", joint_angle),
        ("force", "|coupling force|", "N", coupling_force),
    ];
    for (key, title, unit, value) in quantities {
        let grids: Vec<(usize, &Run, Grid)> = faces
            .iter()
            .filter_map(|&(i, r)| grid(r, value).map(|g| (i, r, g)))
            .collect();
        let shared = grids
            .iter()
            .flat_map(|(_, _, g)| g.cells.iter().flatten())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        // Angles up to the free angle (red: on the stop), forces up to the largest of any run.
        let limit = faces.iter().find_map(|(_, r)| r.joint_limit_deg);
        let top = if key == "angle" {
            limit.or(Some(shared))
        } else {
            Some(shared)
        };
        let _ = writeln!(
            page.html,
            "<h3>{} side by side (one colour scale)</h3><div style=\"display:flex;gap:8px\">",
            escape(title)
        );
        for (i, r, g) in &grids {
            let file = format!("compare_{key}_{i}.svg");
            heatmap(&out.join(&file), &label(r), unit, g, top)?;
            let _ = writeln!(
                page.html,
                "<figure style=\"flex:1;margin:0\"><img src=\"{file}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                escape(&label(r)),
                escape(&label(r))
            );
        }
        page.html.push_str("</div>\n");
    }
    Ok(())
}
