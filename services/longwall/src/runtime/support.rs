//! `longwall-support --id N`: one support's controller. It sleeps on the lockstep block, reads
//! its measurement and its previous neighbour's estimate of tick k−1, steps its controller, and
//! publishes its estimate and then its command.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Parser;
use control::Controller;
use wire::{Estimate, FaceName, FaceServices, LockstepBlock, PROTOCOL_VERSION};

use super::{convert, load_config, raise_fd_limit, stop_flag};

#[derive(Debug, Clone, Parser)]
#[command(
    name = "longwall-support",
    version,
    about = "One support's controller (started by `longwall run`)"
)]
pub struct SupportArgs {
    /// The face's config file (the same one the plant loaded).
    #[arg(long)]
    pub config: PathBuf,
    /// Face name.
    #[arg(long)]
    pub face: String,
    /// Support id, 0..N−1 along the face.
    #[arg(long)]
    pub id: usize,
    /// How long to wait for the plant to come up, s.
    #[arg(long, default_value_t = 60)]
    pub startup_timeout_s: u64,
    /// Stop (as on SIGTERM) when the parent process dies (set by `longwall run`).
    #[arg(long)]
    pub die_with_parent: bool,
    /// Where to keep this support's checkpoint (`support-<id>.ckpt`); none without it.
    #[arg(long)]
    pub checkpoint_dir: Option<PathBuf>,
}

/// Create one of this support's own publishers. While the previous holder of this id is dead
/// but its iceoryx2 ports are not yet removed (the supervisor is on it), the slot reads as taken:
/// wait for it (bounded). A live holder is a genuine duplicate and refused at once.
fn own_publisher<P>(
    block: &LockstepBlock,
    face: &FaceName,
    id: usize,
    mut create: impl FnMut() -> Result<P, wire::WireError>,
) -> Result<P> {
    let started = Instant::now();
    let mut cleaned = false;
    loop {
        match create() {
            Ok(p) => return Ok(p),
            Err(wire::WireError::DuplicateSupport { .. })
                if !wire::process::alive(block.holder(id))
                    && started.elapsed() < Duration::from_secs(5) =>
            {
                // Nobody else removed the dead predecessor's ports (no `longwall run`, e.g.
                // under systemd): do it ourselves.
                if !cleaned && started.elapsed() > Duration::from_millis(50) {
                    wire::services::cleanup_dead_nodes(face);
                    cleaned = true;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            Err(e) => return Err(e.into()),
        }
    }
}

/// A checkpoint to resume from, or None; a bad one is refused with a warning, never fatal.
fn load_checkpoint(
    path: &Path,
    fingerprint: u64,
    id: usize,
) -> Option<engine::checkpoint::Checkpoint> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
        Err(e) => {
            tracing::warn!(
                support = id,
                "checkpoint {} unreadable ({e}); starting fresh",
                path.display()
            );
            return None;
        }
    };
    match engine::checkpoint::decode(&bytes, fingerprint) {
        Ok(c) => {
            tracing::info!(
                support = id,
                tick = c.tick,
                "resuming from checkpoint {}",
                path.display()
            );
            Some(c)
        }
        Err(e) => {
            tracing::warn!(
                support = id,
                "checkpoint {} refused: {e}; starting fresh",
                path.display()
            );
            None
        }
    }
}

/// Write a checkpoint atomically: to a temporary file, fsync, rename over the old one.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let tmp = path.with_extension("ckpt.tmp");
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(&tmp, path)
}

/// Checkpoints are written by a thread of their own, so fsync never delays a tick; if it falls
/// behind, the newest checkpoint waits and older ones are skipped.
fn checkpoint_writer(path: PathBuf, id: usize) -> std::sync::mpsc::SyncSender<Vec<u8>> {
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(1);
    std::thread::spawn(move || {
        let mut warned = false;
        for bytes in rx {
            if let Err(e) = write_atomically(&path, &bytes)
                && !std::mem::replace(&mut warned, true)
            {
                tracing::warn!(
                    support = id,
                    "cannot write checkpoint {}: {e}",
                    path.display()
                );
            }
        }
    });
    tx
}

pub fn run(args: &SupportArgs) -> Result<ExitCode> {
    let process_started = Instant::now();
    let config = load_config(&args.config)?;
    let id = args.id;
    let n = config.face.supports;
    if id >= n {
        bail!(
            "support id {id} is outside the face: the config has {n} supports (ids 0..{})",
            n - 1
        );
    }
    raise_fd_limit();
    if let Err(e) = wire::process::set_batch_scheduling() {
        tracing::debug!("SCHED_BATCH refused: {e}");
    }
    let face = FaceName::new(&args.face)?;
    let stop = stop_flag();
    if args.die_with_parent && !wire::process::terminate_with_parent().unwrap_or(true) {
        bail!("support {id}: the process that started it is gone");
    }

    let deadline = Instant::now() + Duration::from_secs(args.startup_timeout_s);
    let block = loop {
        match LockstepBlock::open(&face) {
            Ok(b) => break b,
            Err(e) if Instant::now() > deadline => {
                return Err(e).context(format!(
                    "support {id}: no plant for face `{}`",
                    face.as_str()
                ));
            }
            Err(_) if stop.load(Ordering::Relaxed) => return Ok(ExitCode::SUCCESS),
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    };
    if block.fingerprint() != config.fingerprint() {
        bail!(
            "support {id}: config fingerprint {} differs from the plant's {:016x}; every process of a face must load the same config",
            config.fingerprint_hex(),
            block.fingerprint()
        );
    }
    let node = FaceServices::node(&face, &format!("support-{id}"))?;
    let services = FaceServices::new(&node, face.clone(), config.face.max_supports);
    let commands = own_publisher(&block, &face, id, || services.command_publisher(id))?;
    let estimates = own_publisher(&block, &face, id, || services.estimate_publisher(id))?;
    let measurements = services.measurement_subscriber()?;
    let neighbour = id
        .checked_sub(1)
        .map(|i| services.estimate_subscriber(i))
        .transpose()?;
    block
        .join(id)
        .with_context(|| format!("support {id} cannot join face `{}`", face.as_str()))?;
    let fingerprint = config.fingerprint();
    let checkpoint_path = args
        .checkpoint_dir
        .as_ref()
        .map(|d| d.join(format!("support-{id}.ckpt")));
    let restored = checkpoint_path
        .as_deref()
        .and_then(|p| load_checkpoint(p, fingerprint, id));
    let controller = match restored {
        Some(c) => c.controller,
        None => engine::build_controller(&config, id)
            .context("open-loop runs have no support controllers")?,
    };
    let mut logic = engine::support::SupportLogic::new(&config, id, controller);
    let checkpoints = checkpoint_path
        .filter(|_| config.runtime.checkpoint_every_ticks > 0)
        .map(|p| checkpoint_writer(p, id));
    tracing::info!(
        support = id,
        face = face.as_str(),
        startup_ms = process_started.elapsed().as_secs_f64() * 1e3,
        "support joined"
    );

    // Start from what this id last completed: a restarted process takes up the generation its
    // predecessor died in instead of waiting for the next.
    let mut last_generation = block.completed_generation(id);
    let spin = Duration::from_micros(config.runtime.spin_us);
    let mut last_tick: Option<u64> = None;
    // The neighbour's recent estimates; it may already have published tick k when we read.
    let mut recent: [Option<Estimate>; wire::services::SUBSCRIBER_BUFFER] =
        [None; wire::services::SUBSCRIBER_BUFFER];
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        let Some(generation) =
            block.wait_generation_spinning(last_generation, Duration::from_millis(100), spin)
        else {
            if !wire::sync::process_alive(block.plant_pid()) {
                // Safe state: valve centred, said on both services for whoever listens.
                let tick = last_tick.map_or(0, |k| k + 1);
                let t = config.tick_time_s(tick);
                let safe = control::ControlOutput::default();
                let _ = estimates.send_copy(convert::estimate_msg(id, fingerprint, tick, t, &safe));
                let mut command = convert::command_msg(id, fingerprint, tick, t, &safe, false);
                command.status = wire::CommandStatus::Stopping as u32;
                let _ = commands.send_copy(command);
                break Err(anyhow::anyhow!(
                    "support {id}: the plant (pid {}) is gone; valve centred, exiting",
                    block.plant_pid()
                ));
            }
            continue;
        };
        last_generation = generation;
        if block.is_stopped() {
            break Ok(());
        }
        let mut frame = None;
        while let Some(sample) = measurements
            .receive()
            .map_err(|e| anyhow::anyhow!("receiving measurements: {e:?}"))?
        {
            if let Some(m) = sample.payload().get(id) {
                frame = Some(*m);
            }
        }
        let Some(m) = frame else {
            // No new frame: this generation repeats the last tick (the plant moved on without us).
            block.complete(id, generation);
            continue;
        };
        if m.protocol != PROTOCOL_VERSION || m.fingerprint != fingerprint {
            break Err(anyhow::anyhow!(
                "support {id}: measurement from another protocol or config (fingerprint {:016x})",
                m.fingerprint
            ));
        }
        if last_tick == Some(m.tick) {
            block.complete(id, generation);
            continue;
        }
        let k = m.tick;
        if let Some(sub) = &neighbour {
            while let Some(sample) = sub
                .receive()
                .map_err(|e| anyhow::anyhow!("receiving the neighbour's estimate: {e:?}"))?
            {
                let e = *sample;
                let slot = (e.tick % recent.len() as u64) as usize;
                recent[slot] = Some(e);
            }
        }
        let previous = k
            .checked_sub(1)
            .and_then(|p| {
                recent
                    .iter()
                    .flatten()
                    .find(|e| e.tick == p && e.fingerprint == fingerprint)
            })
            .map(convert::neighbour_of);
        let t = config.tick_time_s(k);
        if last_tick.is_none() && k > 0 {
            // Joining a running face: re-anchor and take over from the plant's last valid command.
            logic.controller_mut().resume(
                t,
                m.position_m,
                m.last_command_v,
                config.runtime.resume_blend_ticks,
            );
        }
        let (out, report) = logic.step(k, t, m.position_m, previous);
        if let Some(d) = report.newly_degraded {
            tracing::warn!(
                support = id,
                tick = k,
                reason = d.as_str(),
                "sensor fault: safe state (valve centred), degraded"
            );
        }
        estimates
            .send_copy(convert::estimate_msg(id, fingerprint, k, t, &out))
            .map_err(|e| anyhow::anyhow!("publishing the estimate: {e:?}"))?;
        let mut command = convert::command_msg(id, fingerprint, k, t, &out, report.neighbour_stale);
        command.degradation = logic.degraded().map_or(0, convert::degradation_code);
        commands
            .send_copy(command)
            .map_err(|e| anyhow::anyhow!("publishing the command: {e:?}"))?;
        last_tick = Some(k);
        block.complete(id, generation);
        if let Some(tx) = &checkpoints
            && k % config.runtime.checkpoint_every_ticks == 0
        {
            match engine::checkpoint::encode(logic.controller(), k, fingerprint) {
                Ok(bytes) => {
                    let _ = tx.try_send(bytes);
                }
                Err(e) => tracing::warn!(support = id, "checkpoint not encoded: {e}"),
            }
        }
    };
    block.leave(id);
    result.map(|()| ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A checkpoint cut short, filled with garbage, or from another config is refused (the
    /// support starts fresh); a good one restores the controller.
    #[test]
    fn bad_checkpoints_are_refused_without_a_crash() {
        let dir = std::env::temp_dir().join(format!("longwall-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("support-1.ckpt");
        let config = scenario::presets::paper_rig().validate().expect("valid");
        let controller = engine::build_controller(&config, 1).expect("controller");
        let good =
            engine::checkpoint::encode(&controller, 77, config.fingerprint()).expect("encode");

        write_atomically(&path, &good).expect("write");
        let restored =
            load_checkpoint(&path, config.fingerprint(), 1).expect("a good checkpoint loads");
        assert_eq!((restored.tick, restored.controller), (77, controller));

        for bad in [
            good[..good.len() / 2].to_vec(),
            vec![0xA5; good.len()],
            Vec::new(),
        ] {
            std::fs::write(&path, bad).expect("write");
            assert!(load_checkpoint(&path, config.fingerprint(), 1).is_none());
        }
        write_atomically(&path, &good).expect("write");
        assert!(
            load_checkpoint(&path, config.fingerprint() ^ 1, 1).is_none(),
            "another config's checkpoint"
        );
        assert!(load_checkpoint(&dir.join("absent.ckpt"), config.fingerprint(), 1).is_none());
        let _ = std::fs::remove_dir_all(dir);
    }
}
