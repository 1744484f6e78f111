//! `longwall run`: start the plant and N supports, wait for the run, stop everything on
//! completion or Ctrl-C (SIGTERM, then SIGKILL after a grace period), reap every child, remove
//! what dead processes left in shared memory, and complete the run directory.

use std::path::PathBuf;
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

/// Deaths and restarts of the supports (DESIGN.md: restart with backoff, budgets).
#[derive(Debug)]
struct Supervision {
    budget: scenario::config::RuntimeConfig,
    deaths: Vec<u32>,
    restarts: u64,
    /// Wall clock (Unix s) of every death: (support, time).
    death_times: Vec<(usize, f64)>,
    pending_restart: Vec<Option<Instant>>,
    exited: Vec<bool>,
    stopping: bool,
}

fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

impl Supervision {
    fn new(n: usize, budget: scenario::config::RuntimeConfig) -> Self {
        Self {
            budget,
            deaths: vec![0; n],
            restarts: 0,
            death_times: Vec::new(),
            pending_restart: vec![None; n],
            exited: vec![false; n],
            stopping: false,
        }
    }

    /// Support j died (or was killed by fault injection): schedule its restart if the budgets
    /// allow. The first restart is immediate; each further one backs off, doubling.
    fn died(&mut self, j: usize, injected: bool) {
        if self.pending_restart[j].is_some() {
            return;
        }
        self.deaths[j] += 1;
        self.death_times.push((j, unix_now()));
        let within = self.deaths[j] <= self.budget.restarts_per_support
            && self.restarts < u64::from(self.budget.restarts_per_run);
        if !within {
            tracing::error!(
                support = j,
                deaths = self.deaths[j],
                "restart budget exhausted: support stays down (safe command)"
            );
            self.exited[j] = true;
            return;
        }
        let backoff_ms = match self.deaths[j] {
            1 => 0,
            d => (self.budget.restart_backoff_ms << (d - 2).min(20))
                .min(self.budget.restart_backoff_max_ms),
        };
        tracing::debug!(support = j, injected, backoff_ms, "restart scheduled");
        self.pending_restart[j] = Some(Instant::now() + Duration::from_millis(backoff_ms));
    }

    /// Per death, the wall time to the support's first valid command afterwards, ms.
    fn latencies_ms(&self, resumed: &[scenario::summary::Resumed]) -> Vec<f64> {
        self.death_times
            .iter()
            .filter_map(|&(j, died)| {
                resumed
                    .iter()
                    .find(|r| r.support == j && r.unix_s >= died)
                    .map(|r| (r.unix_s - died) * 1e3)
            })
            .collect()
    }
}

/// Kill times from `--kill ID@SECONDS` and `--chaos RATE`, as (sim time, support), latest first.
fn fault_schedule(args: &RunArgs, config: &scenario::ValidConfig) -> Result<Vec<(f64, usize)>> {
    let n = config.face.supports;
    let mut kills = Vec::new();
    for spec in &args.kill {
        let (id, at) = spec
            .split_once('@')
            .with_context(|| format!("--kill {spec}: expected ID@SECONDS, e.g. 3@2.5"))?;
        let id: usize = id
            .trim()
            .parse()
            .with_context(|| format!("--kill {spec}: `{id}` is not a support id"))?;
        let at: f64 = at
            .trim()
            .parse()
            .with_context(|| format!("--kill {spec}: `{at}` is not a time in seconds"))?;
        if id >= n {
            bail!(
                "--kill {spec}: support {id} is outside the face (0..{})",
                n - 1
            );
        }
        if !(at.is_finite() && at >= 0.0) {
            bail!("--kill {spec}: the time must be a finite number of seconds >= 0");
        }
        kills.push((at, id));
    }
    if let Some(rate) = args.chaos {
        if !(rate.is_finite() && rate > 0.0) {
            bail!("--chaos {rate}: expected kills per simulated second > 0");
        }
        // A Poisson process of kills, seeded from the run's seed so a chaos run can be repeated.
        let mut rng = hydraulics::Rng::for_stream(config.seed, 0xC4A0_5000);
        let mut t = 0.0;
        loop {
            t += -rng.uniform_open().ln() / rate;
            if t >= config.timing.duration_s {
                break;
            }
            kills.push((t, (rng.next_u64() % n as u64) as usize));
        }
    }
    kills.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(kills)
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
            "--die-with-parent".as_ref(),
            "--mode".as_ref(),
            match args.mode {
                super::plant::Mode::Lockstep => "lockstep",
                super::plant::Mode::Realtime => "realtime",
            }
            .as_ref(),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start {}", plant_bin.display()))?;
    let checkpoints = dir.join("checkpoints");
    // Checkpoints are for restarts within this run: a new run into an old directory must not
    // resume from the last run's state.
    if checkpoints.exists() {
        std::fs::remove_dir_all(&checkpoints).with_context(|| {
            format!("cannot clear old checkpoints in {}", checkpoints.display())
        })?;
    }
    std::fs::create_dir_all(&checkpoints)
        .with_context(|| format!("cannot create {}", checkpoints.display()))?;
    let spawn_support = |j: usize| -> Result<Child> {
        Command::new(&support_bin)
            .args([
                "--config".as_ref(),
                config_path.as_os_str(),
                "--face".as_ref(),
                face.as_str().as_ref(),
                "--id".as_ref(),
                j.to_string().as_ref(),
                "--checkpoint-dir".as_ref(),
                checkpoints.as_os_str(),
                "--die-with-parent".as_ref(),
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .with_context(|| format!("cannot start support {j} ({})", support_bin.display()))
    };
    let mut supports: Vec<(String, Child)> = Vec::with_capacity(n);
    let spawn_result = (0..n).try_for_each(|j| {
        supports.push((format!("support {j}"), spawn_support(j)?));
        Ok::<(), anyhow::Error>(())
    });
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

    let mut kills = fault_schedule(args, &config)?;
    let mut faults = Supervision::new(n, config.runtime);
    let mut block: Option<wire::LockstepBlock> = None;
    let dt = config.timing.dt_control_s;
    let bar = crate::progress(config.timing.duration_s, args.quiet);
    let mut ticking_since: Option<Instant> = None;
    // Wait for the plant; it ends the run. Dead supports are restarted within their budgets.
    let plant_status = loop {
        if stop.load(Ordering::Relaxed) {
            tracing::warn!("interrupted: stopping the face");
            signal(&plant, wire::process::SIGTERM);
            stop.store(false, Ordering::Relaxed);
            faults.stopping = true;
        }
        if let Some(status) = plant.try_wait().context("waiting for the plant")? {
            break status;
        }
        if block.is_none() {
            block = wire::LockstepBlock::open(&face).ok();
        }
        let sim_s = block
            .as_ref()
            .map_or(0.0, |b| f64::from(b.generation().saturating_sub(1)) * dt);
        if sim_s > 0.0 {
            let since = *ticking_since.get_or_insert_with(Instant::now);
            crate::show_progress(
                &bar,
                sim_s,
                config.timing.duration_s,
                since.elapsed().as_secs_f64(),
            );
        }
        while let Some(&(at, j)) = kills.last()
            && at <= sim_s
        {
            kills.pop();
            if matches!(supports[j].1.try_wait(), Ok(None)) {
                tracing::info!(support = j, sim_s, "fault injection: SIGKILL");
                faults.died(j, true);
                let _ = supports[j].1.kill();
                let _ = supports[j].1.wait(); // reap it: its file locks go with it
            }
        }
        for (j, (name, child)) in supports.iter_mut().enumerate() {
            if faults.pending_restart[j].is_none()
                && !faults.exited[j]
                && let Ok(Some(status)) = child.try_wait()
            {
                if status.success() {
                    // A clean exit: it saw the plant's stop (or a stop signal).
                    faults.exited[j] = true;
                    continue;
                }
                tracing::warn!("{name} died: {status}");
                faults.died(j, false);
            }
            if let Some(at) = faults.pending_restart[j]
                && Instant::now() >= at
                && !faults.stopping
            {
                faults.pending_restart[j] = None;
                // The dead process's iceoryx2 ports still hold its support's one publisher slot.
                // Removing them takes tens of ms, so it runs while the new process starts up
                // (which waits for the slot to free).
                let cleaner_face = face.clone();
                std::thread::spawn(move || {
                    let started = Instant::now();
                    let cleaned = wire::services::cleanup_dead_nodes(&cleaner_face);
                    tracing::debug!(
                        support = j,
                        cleaned,
                        cleanup_ms = started.elapsed().as_secs_f64() * 1e3,
                        "dead nodes removed"
                    );
                });
                match spawn_support(j) {
                    Ok(c) => {
                        *child = c;
                        faults.restarts += 1;
                        tracing::info!(
                            support = j,
                            restarts = faults.restarts,
                            "support restarted"
                        );
                    }
                    Err(e) => tracing::error!("{e:#}"),
                }
            }
        }
        let busy = !kills.is_empty() || faults.pending_restart.iter().any(Option::is_some);
        std::thread::sleep(Duration::from_millis(if busy { 1 } else { 5 }));
    };
    drop(block);
    bar.finish_and_clear();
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
    summary.faults.restarts = faults.restarts;
    summary.faults.restart_latency_ms = faults.latencies_ms(&summary.faults.resumed);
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
