//! `longwall run`: start the plant and N supports, wait for the run, stop everything on
//! completion or Ctrl-C (SIGTERM, then SIGKILL after a grace period), reap every child, remove
//! what dead processes left in shared memory, and complete the run directory.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use scenario::config::ControllerKind;
use wire::FaceName;

use super::stop_flag;
use crate::cli::RunArgs;
use crate::{paper, rundir};

/// How long children get between SIGTERM and SIGKILL.
const GRACE: Duration = Duration::from_secs(5);

fn sibling_binary(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot locate the longwall executable")?;
    let dir = exe
        .parent()
        .context("the longwall executable has no directory")?;
    // Test harnesses run from target/<profile>/deps; the binaries sit one level up.
    for candidate in [dir.join(name), dir.join("..").join(name)] {
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    bail!(
        "cannot find `{name}` next to {}; build it with `cargo build --release --bins`",
        exe.display()
    )
}

/// Signal a child we have not reaped yet (so its pid cannot have been reused).
fn signal(child: &Child, sig: i32) {
    let _ = wire::process::send_signal(child.id(), sig);
}

/// SIGTERM, wait up to GRACE, SIGKILL, reap. Returns how many needed SIGKILL.
fn stop_all(children: &mut [(String, Child)]) -> usize {
    for (_, c) in children.iter_mut() {
        if matches!(c.try_wait(), Ok(None)) {
            signal(c, wire::process::SIGTERM);
        }
    }
    let deadline = Instant::now() + GRACE;
    let mut killed = 0;
    for (name, c) in children.iter_mut() {
        loop {
            match c.try_wait() {
                Ok(Some(_)) | Err(_) => break,
                Ok(None) if Instant::now() >= deadline => {
                    tracing::warn!("{name} ignored SIGTERM for {} s: SIGKILL", GRACE.as_secs());
                    let _ = c.kill();
                    let _ = c.wait();
                    killed += 1;
                    break;
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
    }
    killed
}

/// Remove every trace of the face's dead processes; with `finished`, also the files iceoryx2
/// keeps for the face's prefix (every process of the face has exited).
pub fn cleanup_face(face: &FaceName, finished: bool) -> usize {
    let nodes = wire::services::cleanup_dead_nodes(face);
    wire::sync::remove_stale_block(face);
    if finished {
        wire::services::remove_face_files(face);
    }
    nodes
}

pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let config = crate::cli::resolve_config(&args.scenario)?;
    if config.controller.kind == ControllerKind::OpenLoop {
        bail!(
            "open-loop runs have no support processes; use `longwall sim --controller open-loop`"
        );
    }
    let face = FaceName::new(
        &args
            .face
            .clone()
            .unwrap_or_else(|| format!("run{}", std::process::id())),
    )?;
    let plant_bin = sibling_binary("longwall-plant")?;
    let support_bin = sibling_binary("longwall-support")?;
    let stale = cleanup_face(&face, false);
    if stale > 0 {
        tracing::info!(stale, "removed resources of dead iceoryx2 nodes");
    }
    let label = format!(
        "{}-{}",
        config.preset,
        crate::sim::controller_label(&config)
    );
    let dir = rundir::prepare(args.out.as_deref(), &label)?;
    rundir::write_text(&dir, "config.toml", &config.to_toml())?;
    let config_path = dir.join("config.toml");
    let n = config.face.supports;
    let stop = stop_flag();

    let started = Instant::now();
    let mut plant = Command::new(&plant_bin)
        .args([
            "--config".as_ref(),
            config_path.as_os_str(),
            "--face".as_ref(),
            face.as_str().as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start {}", plant_bin.display()))?;
    let mut supports: Vec<(String, Child)> = Vec::with_capacity(n);
    let spawn_result = (|| -> Result<()> {
        for j in 0..n {
            let child = Command::new(&support_bin)
                .args([
                    "--config".as_ref(),
                    config_path.as_os_str(),
                    "--face".as_ref(),
                    face.as_str().as_ref(),
                    "--id".as_ref(),
                    j.to_string().as_ref(),
                ])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .with_context(|| format!("cannot start support {j} ({})", support_bin.display()))?;
            supports.push((format!("support {j}"), child));
        }
        Ok(())
    })();
    if let Err(e) = spawn_result {
        let mut all = std::mem::take(&mut supports);
        all.push(("plant".into(), plant));
        stop_all(&mut all);
        cleanup_face(&face, true);
        return Err(e);
    }
    tracing::info!(
        supports = n,
        spawn_s = started.elapsed().as_secs_f64(),
        "all processes started"
    );

    // Wait for the plant; it ends the run. Supports that die early are reported.
    let mut reported = vec![false; n];
    let plant_status = loop {
        if stop.load(Ordering::Relaxed) {
            tracing::warn!("interrupted: stopping the face");
            signal(&plant, wire::process::SIGTERM);
            stop.store(false, Ordering::Relaxed);
        }
        if let Some(status) = plant.try_wait().context("waiting for the plant")? {
            break status;
        }
        for (j, (name, c)) in supports.iter_mut().enumerate() {
            if !reported[j]
                && let Ok(Some(status)) = c.try_wait()
            {
                reported[j] = true;
                if status.success() {
                    tracing::debug!("{name} exited: {status}");
                } else {
                    tracing::warn!("{name} exited early: {status}");
                }
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let plant_done = Instant::now();
    let killed = stop_all(&mut supports);
    let shutdown_s = plant_done.elapsed().as_secs_f64();
    let cleaned = cleanup_face(&face, true);
    tracing::info!(shutdown_s, killed, cleaned, "face stopped");

    let summary_path = dir.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&summary_path) else {
        bail!(
            "the plant exited ({plant_status}) without writing {}",
            summary_path.display()
        );
    };
    let mut summary: scenario::Summary = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a summary", summary_path.display()))?;
    summary.runtime.shutdown_s = Some(shutdown_s);
    summary.command = std::env::args().collect::<Vec<_>>().join(" ");
    rundir::write_summary(&dir, &summary)?;
    if !args.quiet {
        print!("{}", paper::result_table(&summary));
        if let (Some(up), Some(down)) = (summary.runtime.startup_s, summary.runtime.shutdown_s) {
            println!(
                "lockstep: {:.0} ticks/s, {:.2} us per support-tick; startup {:.2} s, shutdown {:.2} s",
                summary.runtime.ticks_per_s, summary.runtime.support_tick_us, up, down
            );
        }
        println!("run directory: {}", dir.display());
    }
    if !plant_status.success() {
        if !summary.complete {
            eprintln!(
                "run interrupted after {} ticks; {} is marked incomplete",
                summary.ticks,
                dir.display()
            );
            return Ok(ExitCode::from(130));
        }
        bail!("the plant failed: {plant_status}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The run directory of a finished run (for tests and tools).
pub fn summary_path(dir: &Path) -> PathBuf {
    dir.join("summary.json")
}
