//! The sweep's pool: `jobs` threads take the next point until none is left, each running the
//! engine into the point's run directory; the caller's thread shows the progress over all the
//! points' simulated time, and the time left at the rate so far.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use scenario::sweep::Point;
use scenario::{Summary, ValidConfig};

/// A point of the sweep, ready to run.
#[derive(Debug)]
pub struct Planned {
    pub index: usize,
    pub point: Point,
    pub config: ValidConfig,
    /// Relative to the sweep's directory.
    pub dir: String,
}

/// Run `points` on at most `jobs` threads. Entry i is point i's outcome: its summary (an
/// interrupted run's too, marked incomplete), its error, or None when `stop` came before it
/// started.
pub fn run_points(
    out: &Path,
    points: &[&Planned],
    jobs: usize,
    stop: &AtomicBool,
    quiet: bool,
) -> Vec<Option<Result<Summary>>> {
    let results: Vec<Mutex<Option<Result<Summary>>>> =
        points.iter().map(|_| Mutex::new(None)).collect();
    if points.is_empty() {
        return Vec::new();
    }
    let total_ms: u64 = points.iter().map(|p| simulated_ms(p)).sum();
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    // Simulated time done: of the finished points, and of the one each thread is on.
    let finished_ms = AtomicU64::new(0);
    let workers = jobs.clamp(1, points.len());
    let current_ms: Vec<AtomicU64> = (0..workers).map(|_| AtomicU64::new(0)).collect();
    let running = AtomicUsize::new(workers);
    let started = Instant::now();
    let line_per_point = !quiet && !std::io::stderr().is_terminal();
    std::thread::scope(|scope| {
        for slot in &current_ms {
            let (next, finished, finished_ms, results, running) =
                (&next, &finished, &finished_ms, &results, &running);
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= points.len() || stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let p = points[i];
                    let t0 = Instant::now();
                    let outcome = run_one(out, p, stop, slot);
                    slot.store(0, Ordering::Relaxed);
                    finished_ms.fetch_add(simulated_ms(p), Ordering::Relaxed);
                    let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                    if line_per_point {
                        eprintln!(
                            "point {} ({}) {} in {:.1} s [{n}/{}]: {}",
                            p.index,
                            p.dir,
                            match &outcome {
                                Ok(s) if s.complete => "done",
                                Ok(_) => "stopped",
                                Err(_) => "failed",
                            },
                            t0.elapsed().as_secs_f64(),
                            points.len(),
                            scenario::sweep::describe(&p.point)
                        );
                    }
                    if let Ok(mut r) = results[i].lock() {
                        *r = Some(outcome);
                    }
                }
                running.fetch_sub(1, Ordering::SeqCst);
            });
        }
        let bar = progress_bar(total_ms, quiet);
        while running.load(Ordering::SeqCst) > 0 {
            let done_ms = finished_ms.load(Ordering::Relaxed)
                + current_ms
                    .iter()
                    .map(|c| c.load(Ordering::Relaxed))
                    .sum::<u64>();
            bar.set_position(done_ms.min(total_ms));
            bar.set_message(message(
                finished.load(Ordering::Relaxed),
                points.len(),
                done_ms,
                total_ms,
                started.elapsed().as_secs_f64(),
            ));
            std::thread::sleep(Duration::from_millis(100));
        }
        bar.finish_and_clear();
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
        })
        .collect()
}

fn simulated_ms(p: &Planned) -> u64 {
    (p.config.timing.duration_s * 1e3).round() as u64
}

fn run_one(out: &Path, p: &Planned, stop: &AtomicBool, slot: &AtomicU64) -> Result<Summary> {
    let label = format!("{}-{}", p.config.preset, p.config.controller_label());
    // An interrupted run of this point is replaced; a finished one was never scheduled.
    let dir = runtime::rundir::prepare(Some(&out.join(&p.dir)), &label, true)?;
    let supports = crate::sim::supports(&p.config, None)?;
    crate::sim::simulate(&p.config, supports, &dir, stop, &mut SlotProgress(slot))
}

/// A point's progress, as simulated ms in its thread's slot.
struct SlotProgress<'a>(&'a AtomicU64);

impl runtime::progress::Progress for SlotProgress<'_> {
    fn show(&mut self, simulated_s: f64, _total_s: f64, _wall_s: f64) {
        self.0
            .store((simulated_s * 1e3).round() as u64, Ordering::Relaxed);
    }
    fn finish(&mut self) {}
}

fn progress_bar(total_ms: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total_ms);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {msg}") {
        bar.set_style(style);
    }
    bar
}

/// Points finished, and once the rate is known the time left at it.
fn message(finished: usize, points: usize, done_ms: u64, total_ms: u64, wall_s: f64) -> String {
    let at = format!("{finished}/{points} points");
    if wall_s < 1.0 || done_ms == 0 {
        return at;
    }
    let left = (total_ms.saturating_sub(done_ms)) as f64 / (done_ms as f64 / wall_s);
    format!(
        "{at}, {:.0}:{:02.0} elapsed, {:.0}:{:02.0} left",
        (wall_s / 60.0).floor(),
        wall_s % 60.0,
        (left / 60.0).floor(),
        left % 60.0
    )
}

#[cfg(test)]
mod tests {
    use super::message;

    #[test]
    fn the_time_left_follows_the_rate_so_far() {
        assert_eq!(message(0, 8, 0, 80_000, 0.5), "0/8 points");
        // A quarter done in 30 s: 90 s left.
        assert_eq!(
            message(2, 8, 20_000, 80_000, 30.0),
            "2/8 points, 0:30 elapsed, 1:30 left"
        );
    }
}
