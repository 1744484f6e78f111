//! The report's story, told before its details: every run's face-level figures side by side,
//! what happened in each (stalls, supports left behind, restarts, degraded supports, a stop),
//! which supports the plots follow (chosen by what happened, not support 0), the face line at
//! chosen times, and the per-support errors summarised with the full table folded below.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::charts::{Series, chart};
use super::load::Run;
use super::page::{Page, escape, label};

/// How many moments the face line is drawn at, besides those of what happened.
const FACE_LINE_MOMENTS: usize = 5;

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
}

/// The support with the largest Ae, and its Ae.
fn worst_ae(run: &Run) -> Option<(usize, f64)> {
    run.summary
        .tracking
        .iter()
        .max_by(|a, b| a.ae_mm.total_cmp(&b.ae_mm))
        .map(|t| (t.support, t.ae_mm))
}

fn mean_ae(run: &Run) -> f64 {
    let t = &run.summary.tracking;
    t.iter().map(|x| x.ae_mm).sum::<f64>() / t.len().max(1) as f64
}

/// Every run's face in one table: a row per figure, a column per run.
pub(super) fn glance(page: &mut Page, runs: &[Run]) {
    let mut rows: Vec<(&str, Vec<String>)> = Vec::new();
    let mut add = |name: &'static str, f: &dyn Fn(&Run) -> String| {
        rows.push((name, runs.iter().map(f).collect()));
    };
    let chain = |r: &Run| r.joint_limit_deg.is_some();
    add("run", &|r| {
        if r.summary.complete {
            "complete".to_owned()
        } else {
            "stopped short".to_owned()
        }
    });
    add("pass time (s)", &|r| {
        r.summary
            .face
            .pass_time_s
            .map_or_else(|| "not completed".to_owned(), |p| format!("{p:.1}"))
    });
    add("final straightness (mm)", &|r| {
        format!("{:.3}", r.summary.face.straightness_final_mm)
    });
    add("largest straightness (mm)", &|r| {
        format!("{:.3}", r.summary.face.straightness_max_mm)
    });
    add("largest bend (°)", &|r| {
        opt(chain(r).then_some(r.summary.face.max_joint_angle_deg), 3)
            + &r.joint_limit_deg
                .map_or(String::new(), |l| format!(" of {l}"))
    });
    add("time at a stop (s)", &|r| {
        opt(chain(r).then_some(r.summary.face.joint_stop_s), 1)
    });
    add("largest connector force (kN)", &|r| {
        opt(
            chain(r).then_some(r.summary.face.max_connector_force_n / 1e3),
            1,
        )
    });
    add("connector force p99 (kN)", &|r| {
        opt(
            chain(r).then_some(r.summary.face.connector_force_p99_n / 1e3),
            1,
        )
    });
    add("time above the drag share (s)", &|r| {
        opt(r.summary.face.time_above_drag_share_s, 1)
    });
    add("mean Ae (mm)", &|r| format!("{:.4}", mean_ae(r)));
    add("worst Ae (mm), support", &|r| {
        worst_ae(r).map_or_else(|| "–".to_owned(), |(j, ae)| format!("{ae:.4}, {j}"))
    });
    add("short of target", &|r| {
        opt(
            chain(r).then_some(r.summary.face.short_of_target_count as f64),
            0,
        )
    });
    add("stalled, left behind", &|r| {
        let f = &r.summary.faults;
        format!("{}, {}", f.stalled.len(), f.left_behind.len())
    });
    add("restarts, degraded", &|r| {
        let f = &r.summary.faults;
        format!("{}, {}", f.restarts, f.degraded.len())
    });
    page.html
        .push_str("<h2>The face at a glance</h2><table><tr><th></th>");
    for r in runs {
        let _ = write!(page.html, "<th>{}</th>", escape(&label(r)));
    }
    page.html.push_str("</tr>\n");
    for (name, cells) in rows {
        let _ = write!(page.html, "<tr><th style=\"text-align:left\">{name}</th>");
        for c in cells {
            let _ = write!(page.html, "<td>{}</td>", escape(&c));
        }
        page.html.push_str("</tr>\n");
    }
    page.html.push_str("</table>\n");
}

/// What happened in each run, in words: the events a reader should know before the plots.
pub(super) fn happened(page: &mut Page, runs: &[Run]) {
    page.html.push_str("<h2>What happened</h2>\n");
    for r in runs {
        let s = &r.summary;
        let f = &s.faults;
        let mut said: Vec<String> = Vec::new();
        let ids = |v: &[scenario::summary::Stalled]| -> String {
            v.iter()
                .map(|x| format!("{} at {:.1} s", x.support, x.t_s))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if !f.stalled.is_empty() {
            said.push(format!(
                "stalled: support {} ({} declarations, {} releases)",
                ids(&f.stalled[..f.stalled.len().min(1)]),
                f.stalled.len(),
                f.freed.len()
            ));
        }
        if !f.left_behind.is_empty() {
            said.push(format!("left behind: support {}", ids(&f.left_behind)));
        }
        if let Some(stop) = &f.stopped_at {
            said.push(format!(
                "the face stopped at {:.1} s for support {} (the chain's load on it {:.0} kN)",
                stop.t_s,
                stop.support,
                stop.chain_force_n / 1e3
            ));
        }
        if f.restarts > 0 {
            said.push(format!(
                "{} restart(s): support {}",
                f.restarts,
                f.resumed
                    .iter()
                    .map(|x| x.support.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        for d in &f.degraded {
            said.push(format!(
                "support {} degraded at tick {}: {}",
                d.support, d.tick, d.reason
            ));
        }
        if r.joint_limit_deg.is_some() && s.face.joint_stop_s > 0.0 {
            said.push(format!(
                "a connector was on its stop for {:.1} s, the largest force {:.0} kN",
                s.face.joint_stop_s,
                s.face.max_connector_force_n / 1e3
            ));
        }
        // A target is a face's (a push's end); the rig's cylinders track a sine.
        if r.joint_limit_deg.is_some() && s.face.short_of_target_count > 0 {
            said.push(format!(
                "{} support(s) short of target at the end",
                s.face.short_of_target_count
            ));
        }
        if said.is_empty() {
            said.push("nothing out of the ordinary: no stall, restart or fault".to_owned());
        }
        let focus = focus(r);
        said.push(format!(
            "the plots below follow support {} ({})",
            focus
                .supports
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            focus.why
        ));
        let _ = write!(page.html, "<p><b>{}</b></p><ul>", escape(&label(r)));
        for line in said {
            let _ = write!(page.html, "<li>{}</li>", escape(&line));
        }
        page.html.push_str("</ul>\n");
    }
}

/// The supports the plots follow, and why.
pub(super) struct Focus {
    pub(super) supports: Vec<usize>,
    /// The one the single-support plots (the observer's) follow.
    pub(super) main: usize,
    pub(super) why: String,
}

/// The support where something happened (a stall, a degraded sensor, a restart; else the
/// worst Ae) and its neighbours.
pub(super) fn focus(run: &Run) -> Focus {
    let f = &run.summary.faults;
    let (main, why) = if let Some(s) = f.stalled.first() {
        (s.support, "the first stalled and its neighbours".to_owned())
    } else if let Some(d) = f.degraded.first() {
        (
            d.support,
            "the first degraded and its neighbours".to_owned(),
        )
    } else if let Some(r) = f.resumed.first() {
        (
            r.support,
            "the first restarted and its neighbours".to_owned(),
        )
    } else {
        let (j, _) = worst_ae(run).unwrap_or((0, 0.0));
        (j, "the worst Ae and its neighbours".to_owned())
    };
    let n = run.rows.len();
    let main = main.min(n.saturating_sub(1));
    let supports = (main.saturating_sub(1)..=(main + 1).min(n.saturating_sub(1))).collect();
    Focus {
        supports,
        main,
        why,
    }
}

/// The recorded rows at which the face line is drawn: evenly through the run, and at the
/// moments of what happened (the first stall, the first restart).
fn moments(run: &Run) -> Vec<usize> {
    let steps = run.rows.iter().map(Vec::len).min().unwrap_or(0);
    if steps == 0 {
        return Vec::new();
    }
    let dt = run.summary.dt_control_s;
    let at_t = |t_s: f64| {
        run.rows[0]
            .iter()
            .position(|x| x.t_s >= t_s)
            .unwrap_or(steps - 1)
    };
    let f = &run.summary.faults;
    let mut k: Vec<usize> = (1..=FACE_LINE_MOMENTS)
        .map(|i| (i * (steps - 1)) / FACE_LINE_MOMENTS)
        .collect();
    k.extend(f.stalled.first().map(|s| at_t(s.t_s)));
    k.extend(f.resumed.first().map(|r| at_t(r.tick as f64 * dt)));
    k.sort_unstable();
    k.dedup();
    k
}

/// The face line of `run` at chosen moments: the readings along the face (the snake), and
/// each support's distance from its plan (where the line bent away from it).
pub(super) fn face_line(page: &mut Page, run: &Run, index: usize, out: &Path) -> Result<()> {
    // The paper's rig (three cylinders) has no face to draw.
    if run.rows.len() <= 3 {
        return Ok(());
    }
    let at = |value: fn(&scenario::TraceRow) -> f64| -> Vec<Series> {
        moments(run)
            .into_iter()
            .map(|k| {
                (
                    format!("t = {:.1} s", run.rows[0][k].t_s),
                    run.rows
                        .iter()
                        .enumerate()
                        .map(|(j, rows)| (j as f64, value(&rows[k]) * 1e3))
                        .collect(),
                )
            })
            .collect()
    };
    let (line, off) = (
        format!("face_line_{index}.svg"),
        format!("face_off_plan_{index}.svg"),
    );
    chart(
        &out.join(&line),
        "the pan line along the face at chosen times",
        "support",
        "reading y (mm)",
        &at(|x| x.y_m),
    )?;
    chart(
        &out.join(&off),
        "each support's distance from its plan at the same times",
        "support",
        "y − y_d (mm)",
        &at(|x| x.y_m - x.yd_m),
    )?;
    page.plot("The face line", &line);
    page.plot("Off plan along the face", &off);
    page.section(&format!("The face line: {}", label(run)));
    Ok(())
}

/// The per-support errors: mean, worst and which support per run, the full table folded.
pub(super) fn per_support(page: &mut Page, runs: &[Run]) {
    page.html.push_str(
        "<h2>Tracking errors (Eqs. 29–31)</h2><table><tr><th>run</th><th>supports</th><th>mean Ae mm</th><th>worst Ae mm (support)</th><th>worst Me mm (support)</th><th>worst Se mm (support)</th></tr>\n",
    );
    for r in runs {
        let t = &r.summary.tracking;
        let worst = |f: fn(&scenario::metrics::Tracking) -> f64| {
            t.iter().max_by(|a, b| f(a).total_cmp(&f(b))).map_or_else(
                || "–".to_owned(),
                |x| format!("{:.4} ({})", f(x), x.support),
            )
        };
        let _ = writeln!(
            page.html,
            "<tr><td style=\"text-align:left\">{}</td><td>{}</td><td>{:.4}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&label(r)),
            t.len(),
            mean_ae(r),
            worst(|x| x.ae_mm),
            worst(|x| x.me_mm),
            worst(|x| x.se_mm)
        );
    }
    page.html.push_str(
        "</table>\n<details><summary>Every support's Ae, Me and Se</summary><table><tr><th>run</th><th>support</th><th>Ae mm</th><th>Me mm</th><th>Se mm</th></tr>\n",
    );
    for r in runs {
        for t in &r.summary.tracking {
            let _ = writeln!(
                page.html,
                "<tr><td style=\"text-align:left\">{}</td><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td></tr>",
                escape(&label(r)),
                t.support,
                t.ae_mm,
                t.me_mm,
                t.se_mm
            );
        }
    }
    page.html.push_str("</table></details>\n");
}
