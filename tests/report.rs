//! `longwall report` tells a face's story first: two runs of a stalled ram (the governor's and
//! no cooperation) compared on one page start with their face-level figures side by side and
//! what happened, draw the face line, follow the stalled support rather than support 0, and
//! fold the per-support table. The page is then opened in headless Chromium (Debian's package;
//! `.ci/run` installs it): the screenshot's top holds text only, and below it the plots are
//! drawn (coloured pixels, which only plots have: an image that failed to load shows none).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::*;

/// The repository's own files (the scenario, the screenshot's reader).
fn repo_file(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .to_str()
        .expect("utf8")
        .to_owned()
}

fn sim(dir: &Path, extra: &[&str]) {
    let scenario = repo_file("deploy/scenarios/stalled-ram.toml");
    let mut args = vec![
        "sim",
        &scenario,
        "--duration",
        "250",
        "--economy",
        "hold",
        "--record-every",
        "500",
        "--quiet",
        "--out",
        dir.to_str().expect("utf8"),
    ];
    args.extend_from_slice(extra);
    let (status, err) = run_to_end(&args, Duration::from_secs(180));
    assert!(status.success(), "sim {extra:?}: {err}");
}

/// Where each of `marks` first appears in `html`, in order; fails naming a missing one.
fn positions(html: &str, marks: &[&str]) -> Vec<usize> {
    marks
        .iter()
        .map(|m| {
            html.find(m)
                .unwrap_or_else(|| panic!("the report has no `{m}`"))
        })
        .collect()
}

#[test]
fn a_report_of_two_stalled_faces_tells_what_happened_first_and_renders_in_chromium() {
    let dir = scratch(&face_name("report-story"));
    let (governed, alone) = (dir.join("governor"), dir.join("none"));
    sim(&governed, &[]);
    sim(&alone, &["--cooperation", "none"]);
    let (status, err) = run_to_end(
        &[
            "report",
            governed.to_str().expect("utf8"),
            alone.to_str().expect("utf8"),
        ],
        Duration::from_secs(120),
    );
    assert!(status.success(), "report: {err}");
    let html = std::fs::read_to_string(governed.join("report.html")).expect("report.html");
    // The story, then the details, in this order.
    let at = positions(
        &html,
        &[
            "<h2>The face at a glance</h2>",
            "<h2>What happened</h2>",
            "<h2>The face line: ",
            "<h2>Plots of run ",
            "<h2>Faces compared</h2>",
            "<h2>Tracking errors (Eqs. 29–31)</h2>",
            "<details><summary>Every support's Ae, Me and Se</summary>",
        ],
    );
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{at:?}");
    // Both runs side by side in the first table, and what happened to support 20 in words.
    let glance = &html[at[0]..at[1]];
    assert!(
        glance.contains("(nnoc-longwall, governor)</th>"),
        "{glance}"
    );
    assert!(glance.contains("(nnoc-longwall, none)</th>"), "{glance}");
    let happened = &html[at[1]..at[2]];
    assert_eq!(
        happened.matches("stalled: support 20 at 238.3 s").count(),
        2,
        "{happened}"
    );
    assert!(
        happened.contains("the plots below follow support 19, 20, 21 (the first stalled"),
        "{happened}"
    );
    // The plots follow the stalled support, not support 0.
    assert!(html.contains("Observer: velocity of support 20"));
    assert!(!html.contains("of support 0<"));
    // The per-support table is folded: its 80 rows come after the summary.
    let folded = &html[at[6]..];
    assert_eq!(folded.matches("<tr><td").count(), 80);
    // Every image the page shows exists.
    for src in html.split("<img src=\"").skip(1) {
        let file = &src[..src.find('"').expect("a quoted src")];
        assert!(governed.join(file).is_file(), "{file} is missing");
    }

    let shot = dir.join("report.png");
    let out = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--window-size=1000,2400",
        ])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!(
            "file://{}",
            governed
                .join("report.html")
                .canonicalize()
                .expect("path")
                .display()
        ))
        .output()
        .expect("Debian's chromium is installed (.ci/run installs it: apt-get install chromium)");
    assert!(
        out.status.success() && shot.is_file(),
        "chromium: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new("python3")
        .arg(repo_file("scripts/check-screenshot.py"))
        .arg(&shot)
        .arg("400")
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(seen["width"], 1000);
    assert_eq!(seen["height"], 2400);
    let coloured: Vec<u64> = seen["coloured"]
        .as_array()
        .expect("bands")
        .iter()
        .map(|c| c.as_u64().expect("count"))
        .collect();
    // The first 400 rows are the title and the table of figures: text only.
    assert_eq!(coloured[0], 0, "{coloured:?}");
    // The face lines follow within the first screens, drawn.
    assert!(
        coloured[2..].iter().filter(|&&c| c > 100).count() >= 3,
        "the plots did not render: {coloured:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_report_of_the_paper_rig_follows_its_worst_cylinder() {
    let dir = scratch(&face_name("report-rig"));
    let (status, err) = run_to_end(
        &[
            "sim",
            "--preset",
            "paper-rig",
            "--quiet",
            "--out",
            dir.to_str().expect("utf8"),
        ],
        Duration::from_secs(120),
    );
    assert!(status.success(), "sim: {err}");
    let (status, err) = run_to_end(
        &["report", dir.to_str().expect("utf8")],
        Duration::from_secs(120),
    );
    assert!(status.success(), "report: {err}");
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    let summary = summary(&dir);
    let worst = summary["tracking"]
        .as_array()
        .expect("tracking")
        .iter()
        .max_by(|a, b| {
            a["ae_mm"]
                .as_f64()
                .unwrap_or(0.0)
                .total_cmp(&b["ae_mm"].as_f64().unwrap_or(0.0))
        })
        .and_then(|t| t["support"].as_u64())
        .expect("a worst support");
    assert!(
        html.contains(&format!("Observer: velocity of support {worst}<")),
        "the observer plots do not follow support {worst}"
    );
    assert!(html.contains("nothing out of the ordinary"));
    // Three cylinders: no face line to draw.
    assert!(!html.contains("<h2>The face line: "));
    let _ = std::fs::remove_dir_all(dir);
}
