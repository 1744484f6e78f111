//! `longwall-plant`: the one physical simulation of a running face. It owns the engine (with
//! the supports behind the wire), draws the run id, publishes each tick's measurements, wakes
//! the supports through the lockstep block, collects their commands and integrates; it writes
//! trace.csv and is the one writer of summary.json (mode `lockstep` or `realtime`).
//!
//! Three phases: [`Plant::start`] (services, block, wait for every support to join),
//! [`Plant::run`] (the tick loop) and [`Plant::finish`] (summary, raw samples, let the supports
//! see the stop).

mod exchange;
mod realtime;

use crate::boot::Booted;
use crate::hosting::HostedFace;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Parser;
use engine::Engine;
use scenario::ValidConfig;
use scenario::summary::{Runtime, TickPercentiles};
use sha2::{Digest, Sha256};
use wire::{ChainDescription, Expect, FaceDescription, FaceName, FaceServices};

use crate::args::FaceProcess;
use crate::progress::Silent;
use crate::rundir::{self, TraceWriter};
use crate::ticks::{self, LoopOutcome, Pace};
use exchange::{Waiting, WireSupports};

#[derive(Debug, Clone, Parser, PartialEq)]
#[command(
    name = "longwall-plant",
    version,
    about = "The face model of a running face (started by `longwall run` or its systemd unit)"
)]
pub struct PlantArgs {
    #[command(flatten)]
    pub process: FaceProcess,
    /// Run directory for trace.csv and summary.json; `{run}` in it becomes the run id.
    #[arg(long)]
    pub out: PathBuf,
    /// A live support silent for this long (wall time) is declared lost, ms [default: the
    /// config's runtime.liveness_ms].
    #[arg(long)]
    pub liveness_ms: Option<u64>,
    /// `lockstep`: every tick waits for every live support (bit-identical to `sim`).
    /// `realtime`: ticks run on the wall clock and the plant applies the newest command it holds.
    #[arg(long, value_enum, default_value_t = Mode::Lockstep)]
    pub mode: Mode,
    /// The command that started the run, for summary.json [default: this process's own].
    #[arg(long)]
    pub command: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    Lockstep,
    Realtime,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lockstep => "lockstep",
            Self::Realtime => "realtime",
        }
    }
}

impl PlantArgs {
    /// The command line that starts a plant with these arguments (for the supervisor).
    pub fn to_args(&self) -> Vec<std::ffi::OsString> {
        self.process
            .args()
            .value("--out", self.out.clone())
            .value("--mode", self.mode.as_str())
            .maybe("--liveness-ms", self.liveness_ms.map(|ms| ms.to_string()))
            .maybe("--command", self.command.clone())
            .into_vec()
    }
}

/// A run id: 64 bits no other run of this machine will draw (pid, clocks, face name hashed).
fn draw_run_id(face: &FaceName) -> u64 {
    let mut h = Sha256::new();
    h.update(std::process::id().to_le_bytes());
    h.update(sys::process::monotonic_ns().to_le_bytes());
    h.update(crate::clock::unix_now().to_le_bytes());
    h.update(face.as_str().as_bytes());
    let digest = h.finalize();
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    u64::from_le_bytes(first).max(1)
}

/// A plant whose supports have all joined.
#[derive(Debug)]
pub struct Plant {
    args: PlantArgs,
    config: ValidConfig,
    run: u64,
    engine: Engine,
    supports: WireSupports,
    stop: Arc<AtomicBool>,
    startup_s: f64,
    // Kept for the life of the plant: the services go away with it.
    _services: FaceServices,
}

impl Plant {
    /// Load the config, open the services and the block, and wait for every support.
    pub fn start(mut args: PlantArgs) -> Result<Self> {
        let Booted { stop, config, face } = args.process.boot("this plant")?;
        let n = config.face.supports;
        let started = Instant::now();
        let run = draw_run_id(&face);
        args.out = crate::args::with_run_id(&args.out, run);
        let engine = Engine::external(config.clone())?;
        let hosted = HostedFace::open(
            &face,
            "plant",
            &config,
            run,
            args.mode == Mode::Realtime,
            0..=n - 1,
        )?;
        let description = hosted.services.description_sender()?;
        description.send(describe_face(&config, run))?;
        tracing::info!(face = face.as_str(), supports = n, fingerprint = %config.fingerprint_hex(), run = %format!("{run:016x}"), "plant up; waiting for supports");
        let deadline = started + Duration::from_secs(args.process.startup_timeout_s);
        let timeout_s = args.process.startup_timeout_s;
        if !hosted.wait_for_supports(deadline, &stop, |joined| {
            anyhow::anyhow!("only {joined} of {n} supports joined within {timeout_s} s")
        })? {
            bail!(
                "stopped while waiting for supports ({} of {n} joined)",
                hosted.joined()
            );
        }
        let startup_s = started.elapsed().as_secs_f64();
        tracing::info!(startup_s, "all {n} supports joined");
        let liveness =
            Duration::from_millis(args.liveness_ms.unwrap_or(config.runtime.liveness_ms));
        let waiting = match args.mode {
            Mode::Lockstep => Waiting::Lockstep { liveness },
            Mode::Realtime => Waiting::Realtime {
                period: Duration::from_secs_f64(config.timing.dt_control_s),
                stale_after_ticks: (liveness.as_secs_f64() / config.timing.dt_control_s).ceil()
                    as u64,
                liveness,
            },
        };
        let HostedFace {
            block,
            measurements,
            commands,
            services,
            ..
        } = hosted;
        let supports = WireSupports::new(
            measurements,
            commands,
            description,
            block,
            Expect {
                fingerprint: config.fingerprint(),
                run,
            },
            config.command_limit_v(),
            waiting,
            Duration::from_micros(config.runtime.spin_us),
        );
        Ok(Self {
            args,
            config,
            run,
            engine,
            supports,
            stop,
            startup_s,
            _services: services,
        })
    }

    /// The tick loop, to the end or until stopped.
    pub fn run(&mut self) -> Result<LoopOutcome> {
        std::fs::create_dir_all(&self.args.out)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", self.args.out.display()))?;
        let mut trace = TraceWriter::create(&self.args.out)?;
        let pace = match self.args.mode {
            Mode::Lockstep => Pace::AsFast,
            Mode::Realtime => {
                // On the wall clock the plant must start each tick on time, whatever the
                // supports do.
                crate::realtime::enter(
                    "the plant",
                    crate::realtime::PLANT_PRIORITY,
                    crate::realtime::Threads::Calling,
                );
                Pace::WallClock {
                    period: Duration::from_secs_f64(self.config.timing.dt_control_s),
                }
            }
        };
        let outcome = ticks::run(
            &mut self.engine,
            &mut self.supports,
            &mut trace,
            pace,
            &self.stop,
            &mut Silent,
        );
        self.supports.block().stop();
        let outcome = outcome?;
        self.write_results(&outcome, trace.finish()?)?;
        Ok(outcome)
    }

    /// summary.json and the raw samples of a finished (or stopped) loop.
    fn write_results(&mut self, outcome: &LoopOutcome, trace_sha256: String) -> Result<()> {
        let n = self.config.face.supports;
        let out = &self.args.out;
        let ticks = self.engine.tick();
        let mut runtime =
            Runtime::measured(outcome.wall_s, ticks, self.config.timing.dt_control_s, n);
        runtime.startup_s = Some(self.startup_s);
        write_samples(out, "tick_times.csv", "tick,tick_us", &outcome.tick_us)?;
        runtime.tick_us = TickPercentiles::of(&mut outcome.tick_us.clone());
        if self.args.mode == Mode::Realtime {
            let rt = &self.supports.realtime;
            write_samples(
                out,
                "loop_latency.csv",
                "sample,loop_latency_us",
                &rt.loop_latency_us,
            )?;
            runtime.realtime = Some(rt.stats(
                ticks,
                n,
                1.0 / self.config.timing.dt_control_s,
                outcome.overruns,
            ));
        }
        runtime.phases = self.phases(&outcome.tick_us);
        let block = self.supports.block();
        let mut faults = self.supports.faults.clone();
        faults.restarts = (0..n)
            .map(|j| u64::from(block.joins(j).saturating_sub(1)))
            .sum();
        let mut summary = rundir::summary(
            &self.config,
            &self.engine,
            self.args.mode.as_str(),
            outcome.complete,
            trace_sha256,
            runtime,
            faults,
        );
        summary.run_id = Some(format!("{:016x}", self.run));
        if let Some(c) = &self.args.command {
            summary.command = c.clone();
        }
        rundir::write_summary(out, &summary)?;
        rundir::write_passes(out, &self.engine)?;
        tracing::info!(
            ticks,
            wall_s = outcome.wall_s,
            ticks_per_s = summary.runtime.ticks_per_s,
            "plant done"
        );
        Ok(())
    }

    /// Where the ticks' time went: the plant's own phases, and the supports' from their slots.
    fn phases(&self, tick_us: &[f64]) -> Option<scenario::summary::PhaseBreakdown> {
        let s = &self.supports;
        if s.phase_ticks == 0 {
            return None;
        }
        let per_tick = |ns: u64| ns as f64 / 1e3 / s.phase_ticks as f64;
        let plant: [f64; 5] = s.phase_ns.map(per_tick);
        let tick_mean = tick_us.iter().sum::<f64>() / tick_us.len().max(1) as f64;
        let block = s.block();
        let (mut sums, mut ticks) = ([0u64; wire::sync::PHASES], 0u64);
        for j in 0..self.config.face.supports {
            let (ns, k) = block.phases(j);
            for (a, b) in sums.iter_mut().zip(ns) {
                *a += b;
            }
            ticks += k;
        }
        let support = sums.map(|ns| ns as f64 / 1e3 / ticks.max(1) as f64);
        Some(scenario::summary::PhaseBreakdown {
            plant_publish_us: plant[0],
            plant_wake_us: plant[1],
            plant_record_us: plant[2],
            plant_wait_us: plant[3],
            plant_gather_us: plant[4],
            plant_integrate_us: (tick_mean - plant.iter().sum::<f64>()).max(0.0),
            support_wake_us: support[0],
            support_receive_us: support[1],
            support_controller_us: support[2],
            support_publish_us: support[3],
            support_done_us: support[4],
        })
    }

    /// Give the supports a moment to see the stop before the services go away with the plant.
    pub fn finish(self, outcome: &LoopOutcome) -> ExitCode {
        let block = self.supports.block();
        let leave_deadline = Instant::now() + Duration::from_secs(2);
        while block.joined() > 0 && Instant::now() < leave_deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        if outcome.complete {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(130)
        }
    }
}

/// `name` as CSV: a header and one `index,value` line per sample.
fn write_samples(dir: &std::path::Path, name: &str, header: &str, xs: &[f64]) -> Result<()> {
    let mut text = format!("{header}\n");
    for (i, x) in xs.iter().enumerate() {
        let _ = writeln!(text, "{i},{x}");
    }
    rundir::write_text(dir, name, &text)
}

/// The plant process from start to end.
pub fn main(args: PlantArgs) -> Result<ExitCode> {
    let mut plant = Plant::start(args)?;
    let outcome = plant.run()?;
    Ok(plant.finish(&outcome))
}

/// What monitors learn of the face: its size, run and period, and its conveyor if it has one.
fn describe_face(config: &ValidConfig, run: u64) -> FaceDescription {
    let face = FaceDescription::new(
        config.face.supports,
        config.fingerprint(),
        run,
        config.timing.dt_control_s,
        config.ticks(),
    );
    match config.conveyor {
        Some(chain) => face.with_chain(ChainDescription {
            pan_length_m: chain.pan_length_m,
            free_angle_rad: chain.joint_limit_rad(),
            stop_stiffness_n_m_per_rad: chain.stop_stiffness_n_m_per_rad,
            rated_connector_load_n: chain.rated_connector_load_n,
            drag_limit_n: chain
                .rated_connector_load_n
                .zip(chain.drag_share_of_rating)
                .map(|(rated, share)| rated * share),
        }),
        None => face,
    }
}
