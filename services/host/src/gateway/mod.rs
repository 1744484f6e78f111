//! `longwall-host gateway`: beside the plant on the first host, the stand-in for every support
//! that runs elsewhere. It joins the plant's lockstep block as those supports, and per tick
//! sends each remote host one `Down` frame (its entries of tick k's measurement slice, and the
//! estimates of tick k − 1 of the supports just beyond its range, which that slice holds too),
//! waits for its `Up`, publishes the commands in it on this host's services as the remote
//! supports would (each carries its estimate, which the plant hands on to the neighbours), and
//! completes their slots. The plant cannot tell a remote support from a
//! local one; it does not link Zenoh.
//!
//! A host that stays silent for [`silence_limit`] ends the run: the gateway writes the reason
//! (naming the host) to `hosts.json` and exits with it; `longwall run` reports it.
//!
//! Phases: [`Gateway::start`] (the plant's block, every remote host greeted and ready, its
//! slots joined), [`Gateway::run`] (one [`Gateway::tick`] per generation), [`Gateway::finish`].

use runtime::boot::Booted;
use runtime::joining::JoinedFace;
use std::ops::RangeInclusive;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use scenario::ValidConfig;
use scenario::summary::TickPercentiles;
use serde::Serialize;
use wire::hosts::{Direction, Envelope, Frame, FrameExpect, FrameHeader, key};
use wire::{CommandSender, Expect, FaceServices, LockstepBlock, Measurement, MeasurementReceiver};

mod handshake;

use crate::link::{Link, LinkCounts, open_session};
use crate::security::HostSecurity;
use crate::silence_limit;

pub use runtime::host_args::GatewayArgs;

/// One remote host as the gateway sees it.
struct Remote {
    name: String,
    endpoint: String,
    range: RangeInclusive<usize>,
    link: Link,
    /// This host's publishers for the remote supports' commands, in range order.
    commands: Vec<CommandSender>,
    /// The supports just beyond its range, whose estimates of the tick before go down to it.
    beyond: Vec<usize>,
    /// Send of `Down` to arrival of its `Up`, µs, per tick.
    round_trip_us: Vec<f64>,
}

/// What the gateway writes to `hosts.json`, per remote host.
#[derive(Debug, Serialize)]
struct HostRecord {
    name: String,
    endpoint: String,
    supports: [usize; 2],
    #[serde(flatten)]
    counts: LinkCounts,
    round_trip: Option<TickPercentiles>,
}

#[derive(Debug, Serialize)]
struct Record {
    /// `zenoh/tls` or `zenoh/tcp` (`zenoh` when the gateway failed before it knew).
    transport: &'static str,
    hosts: Vec<HostRecord>,
    /// Why the run stopped early, naming the host; None when it ran to the end.
    lost: Option<String>,
}

/// A gateway whose remote hosts are all ready and whose slots are joined.
pub struct Gateway {
    config: ValidConfig,
    expect: Expect,
    block: LockstepBlock,
    measurements: MeasurementReceiver,
    remotes: Vec<Remote>,
    silence: Duration,
    stop: Arc<AtomicBool>,
    out: PathBuf,
    last_generation: u32,
    transport: &'static str,
    _session: zenoh::Session,
    _services: FaceServices,
}

impl std::fmt::Debug for Gateway {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gateway")
            .field("remotes", &self.remotes.len())
            .finish_non_exhaustive()
    }
}

impl Gateway {
    /// Open the plant's face, listen for the remote hosts, greet them, wait until each is
    /// ready, and join the plant's block as their supports.
    pub fn start(args: &GatewayArgs) -> Result<Option<Self>> {
        let Booted { stop, config, face } = args.process.boot("this gateway")?;
        if config.hosts.len() < 2 {
            bail!("the config lists no [[hosts]]: a one-host face needs no gateway");
        }
        let timeout = Duration::from_secs(args.process.startup_timeout_s);
        let deadline = Instant::now() + timeout;
        let Some(joined) =
            JoinedFace::join(&face, "gateway", &config, timeout, &stop, "the gateway")?
        else {
            return Ok(None);
        };
        let expect = joined.expect(&config);
        let JoinedFace { block, services } = joined;
        let n = config.face.supports;
        if block.is_realtime() {
            // Before the session: Zenoh's threads inherit it.
            runtime::realtime::enter(
                "the gateway",
                runtime::realtime::HOST_LINK_PRIORITY,
                runtime::realtime::Threads::All,
            );
        }
        let mut security = HostSecurity::open(&config, &config.hosts[0])?;
        let session = open_session(&config.hosts[0].endpoint, None, &security.settings)?;
        let mut remotes = Vec::new();
        for (index, h) in config.hosts.iter().enumerate().skip(1) {
            let range = h.range();
            let link = Link::new(
                &session,
                &h.name,
                key(face.as_str(), &h.name, Direction::Down),
                key(face.as_str(), &h.name, Direction::Up),
                FrameExpect {
                    fingerprint: expect.fingerprint,
                    run: None,
                    host: index,
                },
            )?;
            let commands = range
                .clone()
                .map(|j| services.command_sender(j))
                .collect::<Result<Vec<_>, _>>()?;
            remotes.push(Remote {
                name: h.name.clone(),
                endpoint: h.endpoint.clone(),
                range,
                link,
                commands,
                beyond: h.beyond(n),
                round_trip_us: Vec::new(),
            });
        }
        let measurements = services.measurement_receiver()?;
        // The plant's ports are there: connect now, not in the first tick.
        measurements.connect_now()?;
        for sender in remotes.iter().flat_map(|r| &r.commands) {
            sender.connect_now()?;
        }
        // `{run}` in the directory (the deploy unit's) becomes the run id, as in the plant's.
        let out = runtime::args::with_run_id(&args.out, expect.run);
        let mut this = Self {
            silence: silence_limit(Duration::from_millis(config.runtime.liveness_ms)),
            config,
            expect,
            last_generation: block.generation(),
            transport: security.transport,
            block,
            measurements,
            remotes,
            stop,
            out,
            _session: session,
            _services: services,
        };
        if !this.greet_all(deadline, &mut security)? {
            return Ok(None);
        }
        // From here on a frame of another run is refused, as one of another config.
        for r in &mut this.remotes {
            r.link.expect.run = Some(this.expect.run);
        }
        for r in &this.remotes {
            for j in r.range.clone() {
                this.block.join(j).with_context(|| {
                    format!(
                        "the gateway cannot stand in for support {j} of host `{}`",
                        r.name
                    )
                })?;
            }
        }
        tracing::info!(
            hosts = this.remotes.len(),
            "gateway: every remote host is ready"
        );
        Ok(Some(this))
    }

    /// One tick per generation of the plant, until it stops the run.
    pub fn run(&mut self) -> Result<()> {
        while !self.stop.load(Ordering::Relaxed) {
            let Some(generation) = self
                .block
                .wait_generation(self.last_generation, Duration::from_millis(100))
            else {
                if !sys::process::alive(self.block.plant_pid()) {
                    bail!("the plant (pid {}) is gone", self.block.plant_pid());
                }
                continue;
            };
            self.last_generation = generation;
            if self.block.is_stopped() {
                return Ok(());
            }
            if let Some(slice) = self.measurements.latest_slice()? {
                self.tick(&slice)?;
            }
            for r in &self.remotes {
                for j in r.range.clone() {
                    self.block.complete(j, generation);
                }
            }
        }
        Ok(())
    }

    /// Tick k: a `Down` to every remote host, then each one's `Up` onto this host's services.
    fn tick(&mut self, slice: &[Measurement]) -> Result<()> {
        let n = self.config.face.supports;
        let Some(k) = slice.first().map(|m| m.header.tick) else {
            return Ok(());
        };
        if slice.len() != n {
            bail!(
                "the measurement slice of tick {k} has {} entries, not the face's {n}",
                slice.len()
            );
        }
        let sent = Instant::now();
        for r in &mut self.remotes {
            // Whether they run here or on a third host, the plant took their commands of
            // tick k − 1 and holds their estimates in this slice.
            let estimates = r
                .beyond
                .iter()
                .filter_map(|&j| slice[j].previous())
                .collect();
            r.link.send(&Envelope {
                header: FrameHeader::new(
                    self.expect.fingerprint,
                    self.expect.run,
                    r.link.expect.host,
                    k,
                ),
                frame: Frame::Down {
                    measurements: slice[r.range.clone()].to_vec(),
                    estimates,
                },
            })?;
        }
        for r in &mut self.remotes {
            let deadline = Instant::now() + self.silence;
            let commands = loop {
                let Some(e) = r.link.receive_until(deadline)? else {
                    bail!(
                        "host `{}` ({}) sent nothing for {} ms at tick {k}: its agent died or the link dropped; its supports {}..={} are lost",
                        r.name,
                        r.endpoint,
                        self.silence.as_millis(),
                        r.range.start(),
                        r.range.end()
                    );
                };
                match e.frame {
                    Frame::Up { commands } if e.header.tick == k => break commands,
                    other => r.link.refuse(format!(
                        "frame of tick {} during tick {k}: {}",
                        e.header.tick,
                        frame_kind(&other)
                    )),
                }
            };
            r.round_trip_us.push(sent.elapsed().as_secs_f64() * 1e6);
            for c in commands {
                match (c.header.support as usize)
                    .checked_sub(*r.range.start())
                    .and_then(|i| r.commands.get(i))
                {
                    Some(sender) => sender.send(c)?,
                    None => r.link.refuse(format!(
                        "a command of support {}, not one of host `{}`",
                        c.header.support, r.name
                    )),
                }
            }
        }
        Ok(())
    }

    /// Tell every host the run is over, leave the plant's block and write `hosts.json`.
    pub fn finish(mut self, lost: Option<String>) -> Result<()> {
        let (fingerprint, run) = (self.expect.fingerprint, self.expect.run);
        for r in &mut self.remotes {
            let host = r.link.expect.host;
            let _ = r.link.send(&Envelope {
                header: FrameHeader::new(fingerprint, run, host, 0),
                frame: Frame::Stop,
            });
            for j in r.range.clone() {
                self.block.leave(j);
            }
        }
        let record = Record {
            transport: self.transport,
            hosts: self
                .remotes
                .iter_mut()
                .map(|r| HostRecord {
                    name: r.name.clone(),
                    endpoint: r.endpoint.clone(),
                    supports: [*r.range.start(), *r.range.end()],
                    counts: r.link.counts.clone(),
                    round_trip: TickPercentiles::of(&mut r.round_trip_us),
                })
                .collect(),
            lost,
        };
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("cannot create {}", self.out.display()))?;
        runtime::rundir::write_json(&self.out, "hosts.json", &record)
    }
}

fn frame_kind(frame: &Frame) -> &'static str {
    match frame {
        Frame::Hello { .. } => "Hello",
        Frame::Welcome { .. } => "Welcome",
        Frame::Refused { .. } => "Refused",
        Frame::Ready => "Ready",
        Frame::Down { .. } => "Down",
        Frame::Up { .. } => "Up",
        Frame::Stop => "Stop",
    }
}

/// The gateway from start to end; a lost host is written down before the error is returned.
pub fn main(args: &GatewayArgs) -> Result<std::process::ExitCode> {
    let mut gateway = match Gateway::start(args) {
        Ok(Some(g)) => g,
        Ok(None) => return Ok(std::process::ExitCode::SUCCESS),
        Err(e) => {
            // `longwall run` reports the reason from here.
            let record = Record {
                transport: "zenoh",
                hosts: Vec::new(),
                lost: Some(format!("{e:#}")),
            };
            // Before the run id is known a `{run}` directory has no name yet: the error then
            // goes to the log only (the unit's journal).
            let unnamed = args.out.to_string_lossy().contains("{run}");
            if !unnamed && std::fs::create_dir_all(&args.out).is_ok() {
                let _ = runtime::rundir::write_json(&args.out, "hosts.json", &record);
            }
            return Err(e);
        }
    };
    let result = gateway.run();
    let lost = result.as_ref().err().map(|e| format!("{e:#}"));
    gateway.finish(lost)?;
    result.map(|()| std::process::ExitCode::SUCCESS)
}
