//! The table that sets a run next to the paper's published figures (`scenario::presets::published`).

use std::fmt::Write;

use scenario::Summary;

use scenario::presets::published;

fn paper_row(preset: &str, controller: &str, support: usize) -> Option<[f64; 3]> {
    published::tracking(preset, controller, support)
}

/// "1 support", "3 supports".
fn count(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

/// The result table of a run, as `sim` and `run` print it.
pub fn result_table(s: &Summary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} / {}: {}, {} ticks{}",
        s.preset,
        s.controller,
        count(s.supports, "support"),
        s.ticks,
        if s.complete { "" } else { " (incomplete)" }
    );
    // The paper's columns only where the paper has figures for this run.
    let with_paper = s.controller != "open-loop"
        && s.tracking
            .iter()
            .any(|t| paper_row(&s.preset, &s.controller, t.support).is_some());
    let _ = write!(
        out,
        "{:>8} {:>9} {:>9} {:>9}",
        "support", "Ae mm", "Me mm", "Se mm"
    );
    if with_paper {
        let _ = write!(
            out,
            "   {:>9} {:>9} {:>9}",
            "paper Ae", "paper Me", "paper Se"
        );
    }
    out.push('\n');
    let shown: Vec<_> = if s.tracking.len() > 12 {
        s.tracking
            .iter()
            .take(5)
            .chain(s.tracking.iter().rev().take(5).rev())
            .collect()
    } else {
        s.tracking.iter().collect()
    };
    for t in shown {
        let _ = write!(
            out,
            "{:>8} {:>9.4} {:>9.4} {:>9.4}",
            t.support, t.ae_mm, t.me_mm, t.se_mm
        );
        if let Some([a, m, d]) =
            paper_row(&s.preset, &s.controller, t.support).filter(|_| with_paper)
        {
            let _ = write!(out, "   {a:>9.2} {m:>9.2} {d:>9.2}");
        }
        out.push('\n');
    }
    if s.tracking.len() > 12 {
        let worst = s.tracking.iter().map(|t| t.ae_mm).fold(0.0, f64::max);
        let _ = writeln!(
            out,
            "  ({}; worst Ae {worst:.4} mm)",
            count(s.tracking.len(), "support")
        );
    }
    if let Some(e) = s.estimation.as_ref().and_then(|est| est.first()) {
        let _ = writeln!(
            out,
            "estimation (support 0): velocity {:.3} mm/s, acceleration {:.3} m/s^2, |phi - phi_hat| mean {:.1} m/s^3, max {:.1} m/s^3 ({:.2} % of mean |phi|){}",
            e.velocity_mae_mm_s,
            e.accel_mae_m_s2,
            e.phi_mae,
            e.phi_max,
            e.phi_rel_pct,
            if s.preset == "paper-sine" {
                let [v, a, phi] = published::SINE_ESTIMATION;
                format!("   paper: {v} mm/s, {a} m/s^2, {phi} %")
            } else {
                String::new()
            }
        );
    }
    if s.supports > 1 {
        let f = &s.face;
        let _ = writeln!(
            out,
            "face: straightness final {:.3} mm, max {:.3} mm; largest neighbour-gap deviation {:.3} mm; largest coupling force {:.1} N",
            f.straightness_final_mm,
            f.straightness_max_mm,
            f.max_neighbour_gap_mm,
            f.max_coupling_force_n
        );
        if let Some(line) = chain_line(f, &s.cooperation) {
            let _ = writeln!(out, "{line}");
        }
        let _ = writeln!(out, "{}", force_line(f));
    }
    if let Some(p) = &s.passes {
        let _ = writeln!(out, "{}", passes_line(p));
    }
    if let Some(line) = faults_line(&s.faults) {
        let _ = writeln!(out, "{line}");
    }
    if let Some(line) = stalls_line(&s.faults) {
        let _ = writeln!(out, "{line}");
    }
    let worst_sat = s.saturation_pct.iter().copied().fold(0.0, f64::max);
    let economy = match &s.economy {
        Some(e) => {
            let what: Vec<&str> = e
                .split(',')
                .map(|part| match part {
                    "hold" => "rams at rest held, idle supports asleep",
                    "coarse" => "the plant's RK4 at 0.5 ms",
                    other => other,
                })
                .collect();
            format!("; economy {e} ({})", what.join("; "))
        }
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "valve at its limit on {worst_sat:.2} % of ticks after t = 1 s; wall {:.2} s ({:.0}x real time){economy}",
        s.runtime.wall_s, s.runtime.realtime_factor
    );
    out
}

/// The pan chain's figures, for a face that has one (a bend somewhere): what the connectors
/// went through and when the pass was done.
fn chain_line(f: &scenario::metrics::FaceMetrics, cooperation: &str) -> Option<String> {
    if f.max_joint_angle_deg == 0.0 {
        return None;
    }
    let pass = f
        .pass_time_s
        .map_or_else(|| "not done".to_owned(), |p| format!("{p:.1} s"));
    Some(format!(
        "chain: largest bend {:.3} deg, {:.1} s with a connector at its stop; pass {pass}; cooperation {}",
        f.max_joint_angle_deg,
        f.joint_stop_s,
        if cooperation.is_empty() {
            "paper"
        } else {
            cooperation
        }
    ))
}

/// A force in the unit that keeps it short: MN, kN or N.
fn newtons(x: f64) -> String {
    if x.abs() >= 1e6 {
        format!("{:.3} MN", x / 1e6)
    } else if x.abs() >= 1e3 {
        format!("{:.1} kN", x / 1e3)
    } else {
        format!("{x:.1} N")
    }
}

/// The connectors' load (largest and p99 of f_c, time above the rating) and what the pass left
/// undone (the stalled supports, the range of the final errors against the plans' ends).
fn force_line(f: &scenario::metrics::FaceMetrics) -> String {
    let mut rated = f.time_above_rated_s.map_or_else(
        || "no rating".to_owned(),
        |t| format!("{t:.1} s above rating"),
    );
    if let Some(t) = f.time_above_drag_share_s {
        rated.push_str(&format!(", {t:.1} s above the drag share"));
    }
    let short = match f.short_of_target.as_slice() {
        [] => "none".to_owned(),
        ids => {
            let shown: Vec<String> = ids.iter().take(6).map(usize::to_string).collect();
            let more = if ids.len() > 6 { ", ..." } else { "" };
            format!("{} ({}{more})", f.short_of_target_count, shown.join(", "))
        }
    };
    let errors = f.final_error_mm.iter().flatten();
    let (lo, hi) = errors
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
    let final_error = if errors.count() > 0 {
        format!("; final error {lo:+.2} .. {hi:+.2} mm")
    } else {
        String::new()
    };
    format!(
        "force: largest {}, p99 {}, {rated}; short of target {short}{final_error}",
        newtons(f.max_connector_force_n),
        newtons(f.connector_force_p99_n)
    )
}

/// A face of many shears: its straightness over the passes.
fn passes_line(p: &scenario::metrics::passes::PassesSummary) -> String {
    let last = p.records.last();
    let line = format!(
        "passes: {} recorded; pan line range final {:.1} mm (rms {:.1}), worst {:.1} mm, trend {:+.2} mm/pass; shield line final {:.1} mm; web spread last {:.1} mm; largest force {}",
        p.records.len(),
        p.pan_range_final_mm,
        last.map_or(0.0, |r| r.pan.rms_mm),
        p.pan_range_worst_mm,
        p.pan_range_trend_mm_per_pass,
        p.shield_range_final_mm,
        last.map_or(0.0, |r| r.web_spread_mm),
        newtons(p.max_connector_force_n)
    );
    match (p.offsets_bound_mm, p.within_bound()) {
        (Some(bound), Some(true)) => format!("{line}; within the offsets' bound of {bound:.1} mm"),
        (Some(bound), _) => format!("{line}; OVER the offsets' bound of {bound:.1} mm"),
        _ => line,
    }
}

/// The error of a run that stopped at a stall: the support, the tick and the load.
pub fn stopped_at_stall(f: &scenario::summary::Faults) -> Option<String> {
    f.stopped_at.map(|st| {
        format!(
            "the face stopped: support {} stalled and was not freed, left behind at tick {} ({:.1} s) with {} from the pan chain (controller.stall_watch.on_stall = \"stop\")",
            st.support,
            st.tick,
            st.t_s,
            newtons(st.chain_force_n.abs())
        )
    })
}

/// The stalled supports in one line, each named once (at its first stall, with how often it
/// stalled when more than once); None without a stall.
fn stalls_line(f: &scenario::summary::Faults) -> Option<String> {
    let mut first: Vec<(usize, f64, usize)> = Vec::new();
    for s in &f.stalled {
        match first.iter_mut().find(|(j, _, _)| *j == s.support) {
            Some((_, _, times)) => *times += 1,
            None => first.push((s.support, s.t_s, 1)),
        }
    }
    if first.is_empty() {
        return None;
    }
    let which: Vec<String> = first
        .iter()
        .map(|&(j, t, times)| match times {
            1 => format!("{j} at {t:.1} s"),
            n => format!("{j} at {t:.1} s, {n} times"),
        })
        .collect();
    let freed = if f.freed.is_empty() {
        String::new()
    } else {
        format!(
            "; {} when dragged or let go",
            count(f.freed.len(), "release")
        )
    };
    let left: Vec<String> = f
        .left_behind
        .iter()
        .map(|s| format!("{} at {:.1} s", s.support, s.t_s))
        .collect();
    let left = if left.is_empty() {
        String::new()
    } else {
        format!("; left behind: {}", left.join(", "))
    };
    Some(format!(
        "stalls: {} ({}){freed}{left}",
        count(first.len(), "stalled support"),
        which.join("; ")
    ))
}

/// What went wrong during the run, in one line; None for a run without faults.
fn faults_line(f: &scenario::summary::Faults) -> Option<String> {
    let quiet = f.restarts == 0
        && f.missed_commands == 0
        && f.rejected_commands == 0
        && f.stale_neighbour_ticks == 0
        && f.degraded.is_empty()
        && f.resumed.is_empty();
    if quiet {
        return None;
    }
    let restarts = match scenario::summary::Percentiles::of(&mut f.restart_latency_ms.clone()) {
        Some(ms) => format!(
            "{} (restart latency median {:.1} ms, max {:.1} ms)",
            count(f.restarts as usize, "restart"),
            ms.p50,
            ms.max
        ),
        None => count(f.restarts as usize, "restart"),
    };
    let degraded = if f.degraded.is_empty() {
        "no degraded support".to_owned()
    } else {
        let which: Vec<String> = f
            .degraded
            .iter()
            .map(|d| format!("{}: {}", d.support, d.reason))
            .collect();
        format!(
            "{} ({})",
            count(f.degraded.len(), "degraded support"),
            which.join(", ")
        )
    };
    let jump = f
        .resumed
        .iter()
        .map(|r| r.command_jump_v)
        .fold(0.0, f64::max);
    Some(format!(
        "faults: {restarts}; {} missed and {} rejected commands; {}; {degraded}; {} (largest command jump {jump:.3} V)",
        f.missed_commands,
        f.rejected_commands,
        count(f.stale_neighbour_ticks as usize, "stale-neighbour tick"),
        count(f.resumed.len(), "resumed command")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_line_is_shown_for_a_face_with_a_chain_only() {
        let mut f = scenario::metrics::FaceMetrics::default();
        assert_eq!(chain_line(&f, "none"), None, "no chain, no line");
        f.max_joint_angle_deg = 1.0594;
        f.joint_stop_s = 74.7;
        assert_eq!(
            chain_line(&f, "none").as_deref(),
            Some(
                "chain: largest bend 1.059 deg, 74.7 s with a connector at its stop; pass not done; cooperation none"
            )
        );
        f.pass_time_s = Some(602.31);
        assert!(
            chain_line(&f, "governor")
                .is_some_and(|l| l.contains("pass 602.3 s; cooperation governor"))
        );
    }

    #[test]
    fn the_force_line_shows_the_load_the_rating_and_the_stalls() {
        let mut f = scenario::metrics::FaceMetrics {
            max_connector_force_n: 2.345e6,
            connector_force_p99_n: 812.4e3,
            final_error_mm: vec![Some(-0.4), Some(0.2), None],
            ..Default::default()
        };
        assert_eq!(
            force_line(&f),
            "force: largest 2.345 MN, p99 812.4 kN, no rating; short of target none; final error -0.40 .. +0.20 mm"
        );
        f.time_above_rated_s = Some(12.34);
        f.short_of_target = (10..18).collect();
        f.short_of_target_count = 8;
        f.final_error_mm.clear();
        assert_eq!(
            force_line(&f),
            "force: largest 2.345 MN, p99 812.4 kN, 12.3 s above rating; short of target 8 (10, 11, 12, 13, 14, 15, ...)"
        );
    }

    #[test]
    fn the_faults_line_names_every_kind_of_fault() {
        let mut f = scenario::summary::Faults::default();
        assert_eq!(faults_line(&f), None, "a clean run has no faults line");
        f.restarts = 2;
        f.restart_latency_ms = vec![40.0, 30.0];
        f.missed_commands = 3;
        f.rejected_commands = 1;
        f.stale_neighbour_ticks = 7;
        f.degraded.push(scenario::summary::Degraded {
            support: 5,
            tick: 10,
            reason: "sensor-stuck".into(),
        });
        f.resumed.push(scenario::summary::Resumed {
            support: 1,
            tick: 20,
            unix_s: 0.0,
            missed_ticks: 3,
            command_jump_v: 0.25,
        });
        let line = faults_line(&f).expect("a line");
        for needle in [
            "2 restarts (restart latency median 30.0 ms, max 40.0 ms)",
            "3 missed and 1 rejected commands",
            "7 stale-neighbour ticks",
            "1 degraded support (5: sensor-stuck)",
            "1 resumed command (largest command jump 0.250 V)",
        ] {
            assert!(line.contains(needle), "`{needle}` not in: {line}");
        }
    }

    #[test]
    fn stalls_are_named_once_each_and_a_stop_names_support_tick_and_load() {
        let mut f = scenario::summary::Faults::default();
        assert_eq!(stalls_line(&f), None, "no stall, no line");
        let stall = scenario::summary::Stalled {
            support: 17,
            tick: 206_804,
            t_s: 206.804,
            chain_force_n: -1.25e5,
        };
        f.stalled.push(stall);
        f.stalled.push(scenario::summary::Stalled {
            support: 3,
            t_s: 40.0,
            ..stall
        });
        f.freed.push(scenario::summary::Recovered {
            support: 3,
            tick: 50_000,
        });
        assert_eq!(
            stalls_line(&f).as_deref(),
            Some(
                "stalls: 2 stalled supports (17 at 206.8 s; 3 at 40.0 s); 1 release when dragged or let go"
            )
        );
        // A second stall of the same support (dragged free, stuck again): named once, counted.
        f.stalled.push(scenario::summary::Stalled {
            t_s: 300.0,
            ..stall
        });
        assert_eq!(
            stalls_line(&f).as_deref(),
            Some(
                "stalls: 2 stalled supports (17 at 206.8 s, 2 times; 3 at 40.0 s); 1 release when dragged or let go"
            )
        );
        f.left_behind.push(scenario::summary::Stalled {
            t_s: 236.8,
            ..stall
        });
        assert!(
            stalls_line(&f)
                .expect("a line")
                .ends_with("; left behind: 17 at 236.8 s"),
            "{:?}",
            stalls_line(&f)
        );
        assert_eq!(stopped_at_stall(&f), None);
        f.stopped_at = Some(stall);
        let message = stopped_at_stall(&f).expect("a message");
        assert!(
            message.contains("support 17") && message.contains("tick 206804"),
            "{message}"
        );
        assert!(message.contains(&newtons(1.25e5)), "{message}");
    }
}
