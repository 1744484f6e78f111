//! `longwall-plant`: owns the face model (the engine with remote drivers), publishes each tick's
//! measurements, wakes the supports through the lockstep block, collects their commands and
//! integrates. It writes trace.csv and summary.json like `sim`, with mode `lockstep`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Parser;
use control::ControlOutput;
use engine::Engine;
use scenario::summary::{Faults, Runtime};
use wire::services::CommandSubscriber;
use wire::sync::DoneOutcome;
use wire::{FaceName, FaceServices, LockstepBlock, Measurement, PROTOCOL_VERSION};

use super::{convert, load_config, raise_fd_limit, stop_flag};
use crate::rundir;

#[derive(Debug, Clone, Parser)]
#[command(
    name = "longwall-plant",
    version,
    about = "The face model of a running face (started by `longwall run`)"
)]
pub struct PlantArgs {
    /// The face's config file (every process of the face loads the same one).
    #[arg(long)]
    pub config: PathBuf,
    /// Face name: the namespace of its iceoryx2 services.
    #[arg(long)]
    pub face: String,
    /// Run directory for trace.csv and summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// A live support silent for this long (wall time) is declared lost, ms (default: the
    /// config's runtime.liveness_ms).
    #[arg(long)]
    pub liveness_ms: Option<u64>,
    /// `lockstep` (default): every tick waits for every live support. `realtime`: ticks run on
    /// the wall clock and the plant applies the newest command it holds.
    #[arg(long, value_enum, default_value_t = Mode::Lockstep)]
    pub mode: Mode,
    /// Stop (as on SIGTERM) when the parent process dies (set by `longwall run`).
    #[arg(long)]
    pub die_with_parent: bool,
    /// How long to wait for every support to join, s.
    #[arg(long, default_value_t = 120)]
    pub startup_timeout_s: u64,
}

/// Drain a command subscriber; return the command for `tick`, if it came.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    Lockstep,
    Realtime,
}

/// Why a command cannot be applied, if it cannot. In real time a late command (for an earlier
/// tick) is still the newest the plant holds; in lockstep only this tick's counts.
fn command_problem(
    c: &wire::Command,
    tick: u64,
    fingerprint: u64,
    limit_v: f64,
    late_ok: bool,
) -> Option<String> {
    if c.protocol != PROTOCOL_VERSION {
        Some(format!(
            "protocol {} (this plant speaks {PROTOCOL_VERSION})",
            c.protocol
        ))
    } else if c.fingerprint != fingerprint {
        Some(format!(
            "config fingerprint {:016x} is not this run's",
            c.fingerprint
        ))
    } else if c.tick > tick || (c.tick < tick && !late_ok) {
        Some(format!("command for tick {} during tick {tick}", c.tick))
    } else if !c.command_v.is_finite() {
        Some(format!("non-finite command {}", c.command_v))
    } else if c.command_v.abs() > limit_v {
        Some(format!(
            "command {} V beyond the valve limit ±{limit_v} V",
            c.command_v
        ))
    } else {
        None
    }
}

/// Drain a command subscriber: the valid command for `tick`, if it came, and the problem of the
/// last rejected one (each rejection is counted).
fn take_command(
    sub: &CommandSubscriber,
    tick: u64,
    fingerprint: u64,
    limit_v: f64,
    late_ok: bool,
    rejected: &mut u64,
) -> Result<(Option<wire::Command>, Option<String>)> {
    let mut found = None;
    let mut problem = None;
    while let Some(sample) = sub
        .receive()
        .map_err(|e| anyhow::anyhow!("receiving a command: {e:?}"))?
    {
        let c = *sample;
        match command_problem(&c, tick, fingerprint, limit_v, late_ok) {
            None => found = Some(c),
            Some(why) => {
                *rejected += 1;
                problem = Some(why);
            }
        }
    }
    Ok((found, problem))
}

/// What a real-time run records besides the lockstep figures.
#[derive(Debug, Default)]
struct Realtime {
    /// Measurement published → every command received, per tick that completed in time, µs.
    loop_latency_us: Vec<f64>,
    /// Support-ticks without a command computed for that tick.
    deadline_misses: u64,
    /// Age of each applied command, ticks.
    command_age_ticks: Vec<f64>,
    /// Ticks the plant itself started more than a period late.
    overruns: u64,
}

pub fn run(args: &PlantArgs) -> Result<ExitCode> {
    let config = load_config(&args.config)?;
    raise_fd_limit();
    let face = FaceName::new(&args.face)?;
    let stop = stop_flag();
    if args.die_with_parent && !wire::process::terminate_with_parent().unwrap_or(true) {
        bail!("the process that started this plant is gone");
    }
    let n = config.face.supports;
    let fingerprint = config.fingerprint();
    let started = Instant::now();

    let mut engine = Engine::remote(config.clone())?;
    let node = FaceServices::node(&face, "plant")?;
    let services = FaceServices::new(&node, face.clone(), config.face.max_supports);
    let publisher = services.measurement_publisher(n)?;
    let commands = (0..n)
        .map(|j| services.command_subscriber(j))
        .collect::<Result<Vec<_>, _>>()?;
    let block = LockstepBlock::create(&face, n, fingerprint)?;
    tracing::info!(face = face.as_str(), supports = n, fingerprint = %config.fingerprint_hex(), "plant up; waiting for supports");

    let deadline = started + Duration::from_secs(args.startup_timeout_s);
    while block.joined() < n {
        if stop.load(Ordering::Relaxed) {
            bail!(
                "stopped while waiting for supports ({} of {n} joined)",
                block.joined()
            );
        }
        if Instant::now() > deadline {
            bail!(
                "only {} of {n} supports joined within {} s",
                block.joined(),
                args.startup_timeout_s
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let startup_s = started.elapsed().as_secs_f64();
    tracing::info!(startup_s, "all {n} supports joined");

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut trace = rundir::TraceWriter::create(&args.out)?;
    let mut outputs = vec![ControlOutput::default(); n];
    let mut live = vec![true; n];
    let mut waiting: Vec<usize> = (0..n).collect();
    let mut faults = Faults::default();
    let mut last_valid_v = vec![0.0; n];
    let mut degraded = vec![false; n];
    let mut rejecting = vec![false; n];
    let mut missing_since: Vec<Option<u64>> = vec![None; n];
    let spin = Duration::from_micros(config.runtime.spin_us);
    let liveness = Duration::from_millis(args.liveness_ms.unwrap_or(config.runtime.liveness_ms));
    let every = config.record.every;
    let limit_v = config
        .controller
        .nnoc
        .command_limit_v
        .max(config.controller.pi.command_limit_v);
    let realtime = args.mode == Mode::Realtime;
    if realtime {
        // On the wall clock the plant must start each tick on time, whatever the supports do.
        match wire::process::set_fifo_scheduling(10) {
            Ok(()) => tracing::info!("real time: plant under SCHED_FIFO"),
            Err(e) => tracing::warn!(
                "real time: SCHED_FIFO refused ({e}); ticks may start late under load"
            ),
        }
    }
    let period = Duration::from_secs_f64(config.timing.dt_control_s);
    let mut rt = Realtime::default();
    let mut held: Vec<Option<wire::Command>> = vec![None; n];
    let loop_started = Instant::now();
    let mut tick_us: Vec<f64> = Vec::with_capacity(config.ticks().min(10_000_000) as usize);
    let mut tick_started = loop_started;
    while !engine.is_done() && !stop.load(Ordering::Relaxed) {
        if realtime {
            // Tick k starts at its wall-clock time; a plant that is late starts at once.
            let due = loop_started + period * engine.tick() as u32;
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            } else if now - due > period {
                rt.overruns += 1;
            }
        }
        let now = Instant::now();
        if engine.tick() > 0 {
            tick_us.push((now - tick_started).as_secs_f64() * 1e6);
        }
        tick_started = now;
        let k = engine.tick();
        let t = config.tick_time_s(k);
        let measured = engine.measure();
        let sample = publisher
            .loan_slice_uninit(n)
            .map_err(|e| anyhow::anyhow!("loaning the measurement slice: {e:?}"))?;
        let sample = sample.write_from_fn(|j| Measurement {
            protocol: PROTOCOL_VERSION,
            support: j as u32,
            fingerprint,
            tick: k,
            t_s: t,
            position_m: measured[j],
            last_command_v: last_valid_v[j],
            flags: 0,
            reserved: 0,
        });
        sample
            .send()
            .map_err(|e| anyhow::anyhow!("publishing measurements: {e:?}"))?;

        let published = Instant::now();
        waiting.clear();
        waiting.extend((0..n).filter(|&j| live[j]));
        let generation = block.begin_tick(waiting.len());
        // The previous tick's rows and metrics are written while the supports compute.
        if let Some(rows) = engine.record_pending()
            && (k - 1) % every == 0
        {
            trace.write_rows(rows)?;
        }
        if realtime {
            // Wait for the commands at most until shortly before the next tick is due.
            let next = loop_started + period * (k as u32 + 1);
            let budget = next
                .saturating_duration_since(Instant::now())
                .saturating_sub(Duration::from_micros(50));
            if block.wait_done_spinning(generation, &waiting, budget, spin) == DoneOutcome::AllDone
            {
                rt.loop_latency_us
                    .push(published.elapsed().as_secs_f64() * 1e6);
            }
        } else if let DoneOutcome::Missing(lost) =
            block.wait_done_spinning(generation, &waiting, liveness, spin)
        {
            for j in lost {
                tracing::warn!(
                    support = j,
                    tick = k,
                    "support lost (silent or exited): safe command until it publishes again"
                );
                live[j] = false;
            }
        }
        for (j, out) in outputs.iter_mut().enumerate() {
            let (fresh, problem) = take_command(
                &commands[j],
                k,
                fingerprint,
                limit_v,
                realtime,
                &mut faults.rejected_commands,
            )?;
            let command = if realtime {
                // The newest command the plant holds; a support without one for this tick
                // missed its deadline.
                if fresh.as_ref().is_none_or(|c| c.tick < k) {
                    rt.deadline_misses += 1;
                }
                if let Some(c) = fresh {
                    held[j] = Some(c);
                }
                if let Some(c) = held[j] {
                    rt.command_age_ticks.push((k - c.tick) as f64);
                }
                held[j]
            } else {
                fresh
            };
            match (&problem, rejecting[j]) {
                // Logged once per burst of rejections, not per tick.
                (Some(why), false) => {
                    tracing::warn!(
                        support = j,
                        tick = k,
                        "command rejected ({why}): safe command instead"
                    );
                    rejecting[j] = true;
                }
                (None, true) if command.is_some() => rejecting[j] = false,
                _ => {}
            }
            match command {
                Some(c) => {
                    *out = convert::output_of(&c);
                    let degradation = convert::degradation_of(c.degradation);
                    let newly_degraded = degradation.filter(|_| !degraded[j]);
                    degraded[j] |= degradation.is_some();
                    engine.note(
                        j,
                        engine::support::StepReport {
                            neighbour_stale: c.neighbour_stale != 0,
                            newly_degraded,
                        },
                    );
                    if let Some(since) = missing_since[j].take() {
                        let unix_s = std::time::SystemTime::now()
                            .duration_since(std::time::UNIX_EPOCH)
                            .map(|d| d.as_secs_f64())
                            .unwrap_or(0.0);
                        let jump = (c.command_v - last_valid_v[j]).abs();
                        tracing::info!(
                            support = j,
                            tick = k,
                            missed = k - since,
                            jump_v = jump,
                            "support back"
                        );
                        faults.resumed.push(scenario::summary::Resumed {
                            support: j,
                            tick: k,
                            unix_s,
                            missed_ticks: k - since,
                            command_jump_v: jump,
                        });
                    }
                    live[j] = true;
                    last_valid_v[j] = c.command_v;
                }
                None => {
                    missing_since[j].get_or_insert(k);
                    faults.missed_commands += 1;
                    faults.safe_ticks += 1;
                    *out = ControlOutput {
                        command_v: 0.0,
                        ..ControlOutput::default()
                    };
                    // A support that is merely slow rejoins the wait as soon as it completes.
                    if !live[j] && block.holder(j) != 0 {
                        live[j] = wire::sync::process_alive(block.holder(j));
                    }
                }
            }
        }
        engine.integrate(&outputs)?;
    }
    let last = engine.tick().saturating_sub(1);
    if let Some(rows) = engine.record_pending()
        && last % every == 0
    {
        trace.write_rows(rows)?;
    }
    let wall_s = loop_started.elapsed().as_secs_f64();
    block.stop();
    let complete = engine.is_done();
    let trace_sha256 = trace.finish()?;
    let mut runtime = Runtime::measured(wall_s, engine.tick(), config.timing.dt_control_s, n);
    runtime.startup_s = Some(startup_s);
    tick_us.push(tick_started.elapsed().as_secs_f64() * 1e6);
    // The raw samples for benchmarks: wall time of every tick, and in real time the loop latency.
    let raw = |name: &str, header: &str, xs: &[f64]| {
        let mut text = format!("{header}\n");
        for (i, x) in xs.iter().enumerate() {
            let _ = writeln!(text, "{i},{x}");
        }
        rundir::write_text(&args.out, name, &text)
    };
    raw("tick_times.csv", "tick,tick_us", &tick_us)?;
    if realtime {
        raw(
            "loop_latency.csv",
            "sample,loop_latency_us",
            &rt.loop_latency_us,
        )?;
    }
    runtime.tick_us = scenario::summary::TickPercentiles::of(&mut tick_us);
    if realtime {
        let support_ticks = engine.tick() * n as u64;
        runtime.realtime = Some(scenario::summary::RealtimeStats {
            rate_hz: 1.0 / config.timing.dt_control_s,
            deadline_misses: rt.deadline_misses,
            deadline_miss_pct: if support_ticks > 0 {
                100.0 * rt.deadline_misses as f64 / support_ticks as f64
            } else {
                0.0
            },
            plant_overruns: rt.overruns,
            command_age_ticks_mean: if rt.command_age_ticks.is_empty() {
                0.0
            } else {
                rt.command_age_ticks.iter().sum::<f64>() / rt.command_age_ticks.len() as f64
            },
            command_age_ticks_max: rt.command_age_ticks.iter().copied().fold(0.0, f64::max),
            loop_latency_us: scenario::summary::TickPercentiles::of(&mut rt.loop_latency_us),
        });
    }
    let summary = rundir::summary(
        &config,
        &engine,
        if realtime { "realtime" } else { "lockstep" },
        complete,
        trace_sha256,
        runtime,
        faults,
    );
    rundir::write_summary(&args.out, &summary)?;
    tracing::info!(
        ticks = engine.tick(),
        wall_s,
        ticks_per_s = summary.runtime.ticks_per_s,
        "plant done"
    );
    // Give the supports a moment to see the stop before the services go away with this node.
    let leave_deadline = Instant::now() + Duration::from_secs(2);
    while block.joined() > 0 && Instant::now() < leave_deadline {
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(130)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(tick: u64, u: f64) -> wire::Command {
        wire::Command {
            protocol: PROTOCOL_VERSION,
            support: 0,
            fingerprint: 7,
            tick,
            t_s: 0.0,
            command_v: u,
            status: 0,
            active: 1,
            z: [0.0; 4],
            phi_hat: 0.0,
            neighbour_stale: 0,
            degradation: 0,
        }
    }

    #[test]
    fn in_real_time_a_late_command_is_still_the_newest() {
        assert_eq!(command_problem(&command(4, 1.0), 5, 7, 10.0, true), None);
        assert!(
            command_problem(&command(6, 1.0), 5, 7, 10.0, true).is_some(),
            "a command from the future"
        );
    }

    #[test]
    fn bad_commands_are_named_and_good_ones_pass() {
        assert_eq!(command_problem(&command(5, 1.0), 5, 7, 10.0, false), None);
        for (c, needle) in [
            (command(5, f64::NAN), "non-finite"),
            (command(5, f64::INFINITY), "non-finite"),
            (command(5, -10.5), "valve limit"),
            (command(4, 1.0), "tick 4"),
            (
                wire::Command {
                    fingerprint: 8,
                    ..command(5, 1.0)
                },
                "fingerprint",
            ),
            (
                wire::Command {
                    protocol: 1,
                    ..command(5, 1.0)
                },
                "protocol",
            ),
        ] {
            let why = command_problem(&c, 5, 7, 10.0, false).expect("rejected");
            assert!(why.contains(needle), "{why}");
        }
    }
}
