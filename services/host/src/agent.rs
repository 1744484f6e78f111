//! `longwall-host agent --name B`: the plant's stand-in on host B. Its supports see an ordinary
//! face (their own lockstep block and iceoryx2 services, under the local face name
//! `<face>-<B>`). Per tick it takes one `Down` frame (measurement k for its supports, and the
//! estimates of tick k − 1 of the supports just beyond its range), publishes them locally as
//! one slice (the estimates in the entries beyond the range, where the supports at the range's
//! ends read them), wakes its supports, waits for them as the plant would (a silent one is lost
//! after `runtime.liveness_ms`), and answers with one `Up` frame: every command its supports
//! sent, each with its estimate.
//!
//! Phases: [`Agent::start`] (the handshake, the local face, every local support joined),
//! [`Agent::run`] (one [`Agent::tick`] per `Down`), [`Agent::finish`].

use runtime::boot::Booted;
use runtime::hosting::HostedFace;
use std::ops::RangeInclusive;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use scenario::ValidConfig;
use wire::hosts::{Direction, Envelope, Frame, FrameExpect, FrameHeader, key};
use wire::sync::tick::DoneOutcome;
use wire::{
    Command, CommandReceiver, CommandStatus, Estimate, Expect, FaceName, FaceServices, Header,
    LockstepBlock, Measurement, MeasurementSender,
};

use crate::link::{Link, open_session};
use crate::security::HostSecurity;
use crate::{silence_limit, support_wait};

pub use runtime::host_args::AgentArgs;

/// A host agent whose supports have all joined.
pub struct Agent {
    name: String,
    range: RangeInclusive<usize>,
    config: ValidConfig,
    expect: Expect,
    link: Link,
    block: LockstepBlock,
    measurements: MeasurementSender,
    commands: Vec<CommandReceiver>,
    live: Vec<bool>,
    support_wait: Duration,
    silence: Duration,
    link_delay: Duration,
    stop: Arc<AtomicBool>,
    /// The first frame may take as long as the plant's host takes to start.
    first_deadline: Option<Instant>,
    // Kept for the life of the agent: the session and the services go with it.
    _session: zenoh::Session,
    _services: FaceServices,
}

impl std::fmt::Debug for Agent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Agent")
            .field("name", &self.name)
            .field("range", &self.range)
            .field("link", &self.link)
            .finish_non_exhaustive()
    }
}

impl Agent {
    /// Load the config, find this host, greet the plant's host, set up the local face and wait
    /// for its supports.
    pub fn start(args: &AgentArgs) -> Result<Option<Self>> {
        let Booted {
            stop,
            config,
            face: _,
        } = args.process.boot("this agent")?;
        let names: Vec<&str> = config.hosts.iter().map(|h| h.name.as_str()).collect();
        let Some((index, spec)) = config.host(&args.name) else {
            bail!(
                "there is no host `{}` in the config's [[hosts]] ({})",
                args.name,
                if names.is_empty() {
                    "it lists none".to_owned()
                } else {
                    names.join(", ")
                }
            );
        };
        if index == 0 {
            bail!(
                "host `{}` runs the plant: start it with `longwall run`, not as an agent",
                args.name
            );
        }
        let plant_host = &config.hosts[0];
        let deadline = Instant::now() + Duration::from_secs(args.process.startup_timeout_s);
        let mut security = HostSecurity::open(&config, spec)?;
        let session = open_session(
            &spec.endpoint,
            Some(&plant_host.endpoint),
            &security.settings,
        )?;
        let mut link = Link::new(
            &session,
            &plant_host.name,
            key(&args.process.face, &args.name, Direction::Up),
            key(&args.process.face, &args.name, Direction::Down),
            FrameExpect {
                fingerprint: config.fingerprint(),
                run: None,
                host: index,
            },
        )?;
        let Some((run, realtime)) = greet(&mut link, &args.name, deadline, &stop, &mut || {
            security.watch(plant_host).map(str::to_owned)
        })?
        else {
            return Ok(None);
        };
        if realtime {
            runtime::realtime::enter(
                "the host agent",
                runtime::realtime::HOST_LINK_PRIORITY,
                runtime::realtime::Threads::All,
            );
        }
        link.expect.run = Some(run);
        let range = spec.range();
        let face = FaceName::of_host(&args.process.face, &args.name)?;
        let hosted = HostedFace::open(&face, "agent", &config, run, realtime, range.clone())?;
        tracing::info!(
            host = args.name,
            face = face.as_str(),
            run = %format!("{run:016x}"),
            "host agent up; waiting for its supports"
        );
        let (name, timeout_s, total) = (
            &args.name,
            args.process.startup_timeout_s,
            range.clone().count(),
        );
        if !hosted.wait_for_supports(deadline, &stop, |joined| {
            anyhow::anyhow!(
                "host `{name}`: only {joined} of its {total} supports joined within {timeout_s} s"
            )
        })? {
            return Ok(None);
        }
        let HostedFace {
            block,
            measurements,
            commands,
            services,
            ..
        } = hosted;
        link.send(&Envelope {
            header: FrameHeader::new(config.fingerprint(), run, index, 0),
            frame: Frame::Ready,
        })?;
        let liveness = Duration::from_millis(config.runtime.liveness_ms);
        Ok(Some(Self {
            name: args.name.clone(),
            live: vec![true; range.clone().count()],
            range,
            expect: Expect {
                fingerprint: config.fingerprint(),
                run,
            },
            config,
            link,
            block,
            measurements,
            commands,
            support_wait: support_wait(liveness),
            silence: silence_limit(liveness),
            link_delay: Duration::from_micros(args.link_delay_us),
            stop,
            first_deadline: Some(deadline),
            _session: session,
            _services: services,
        }))
    }

    /// One tick per `Down` frame, until `Stop`, a signal, or silence.
    pub fn run(&mut self) -> Result<()> {
        while !self.stop.load(Ordering::Relaxed) {
            let waited = Instant::now();
            let deadline = self.first_deadline.unwrap_or(waited + self.silence);
            let Some(envelope) = self.link.receive_until(deadline)? else {
                bail!(
                    "host `{}`: no frame from the plant's host `{}` for {} ms (its gateway died or the link dropped); supports in the safe state",
                    self.name,
                    self.link.peer,
                    waited.elapsed().as_millis()
                );
            };
            self.first_deadline = None;
            match envelope.frame {
                Frame::Stop => {
                    tracing::info!(host = self.name, "the run is over");
                    return Ok(());
                }
                Frame::Down {
                    measurements,
                    estimates,
                } => self.tick(envelope.header.tick, &measurements, &estimates)?,
                // A repeat of the handshake's answer, sent before our `Ready` arrived.
                Frame::Welcome { .. } => {}
                other => self
                    .link
                    .refuse(format!("unexpected frame from the plant's host: {other:?}")),
            }
        }
        Ok(())
    }

    /// Tick k: publish what came, wake the supports, wait, answer.
    fn tick(&mut self, k: u64, measurements: &[Measurement], estimates: &[Estimate]) -> Result<()> {
        let first = *self.range.start();
        let ours = measurements.len() == self.live.len()
            && measurements
                .iter()
                .enumerate()
                .all(|(i, m)| m.header.support as usize == first + i && m.header.tick == k);
        if !ours {
            self.link.refuse(format!(
                "Down frame of tick {k} is not this host's supports"
            ));
            return Ok(());
        }
        let t_s = self.config.tick_time_s(k);
        let (fingerprint, run) = (self.expect.fingerprint, self.expect.run);
        self.measurements.send(|j| {
            if self.range.contains(&j) {
                measurements[j - first]
            } else {
                // Not a support of this host: only its estimate, if it is a neighbour.
                let estimate = estimates
                    .iter()
                    .find(|e| e.header.support as usize == j)
                    .copied();
                Measurement::new(
                    Header::new(j, fingerprint, run, k, t_s),
                    f64::NAN,
                    0.0,
                    0,
                    estimate,
                )
            }
        })?;
        let waiting: Vec<usize> = self
            .range
            .clone()
            .filter(|&j| self.live[j - first])
            .collect();
        let generation = self.block.begin_tick(waiting.len());
        if let DoneOutcome::Missing(lost) =
            self.block
                .wait_done(generation, &waiting, self.support_wait)
        {
            for j in lost {
                tracing::warn!(
                    host = self.name,
                    support = j,
                    tick = k,
                    "support lost (silent or exited): no command until it publishes again"
                );
                self.live[j - first] = false;
            }
        }
        let mut commands: Vec<Command> = Vec::with_capacity(self.commands.len());
        for (i, receiver) in self.commands.iter().enumerate() {
            let before = commands.len();
            while let Some(c) = receiver.receive()? {
                commands.push(c);
            }
            let sent = &commands[before..];
            let stopping = sent
                .iter()
                .any(|c| c.status == CommandStatus::Stopping as u32);
            // As the plant does: a support that went quiet rejoins the wait once its process
            // is there again; one that said it is stopping does not.
            let holder = self.block.holder(first + i);
            self.live[i] = !stopping
                && (self.live[i]
                    || sent.iter().any(|c| c.header.tick == k)
                    || (holder != 0 && sys::process::alive(holder)));
        }
        if !self.link_delay.is_zero() {
            std::thread::sleep(self.link_delay);
        }
        self.link.send(&Envelope {
            header: FrameHeader::new(fingerprint, run, self.link.expect.host, k),
            frame: Frame::Up { commands },
        })
    }

    /// Let the supports see the stop and leave.
    pub fn finish(self) {
        self.block.stop();
        let deadline = Instant::now() + Duration::from_secs(2);
        while self.range.clone().any(|j| self.block.holder(j) != 0) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        tracing::info!(host = self.name, counts = ?self.link.counts, "host agent done");
    }
}

/// Say `Hello` until the plant's host answers: `Welcome` gives the run id, `Refused` why not.
fn greet(
    link: &mut Link,
    name: &str,
    deadline: Instant,
    stop: &AtomicBool,
    refused: &mut dyn FnMut() -> Option<String>,
) -> Result<Option<(u64, bool)>> {
    let hello = Envelope {
        header: FrameHeader::new(link.expect.fingerprint, 0, link.expect.host, 0),
        frame: Frame::Hello {
            name: name.to_owned(),
        },
    };
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let why = refused();
        if Instant::now() > deadline {
            bail!(
                "host `{name}`: the plant's host `{}` did not answer before the start-up timeout{}",
                link.peer,
                why.map(|w| format!(" ({w})")).unwrap_or_default()
            );
        }
        link.send(&hello)?;
        let until = (Instant::now() + Duration::from_millis(200)).min(deadline);
        while let Some(e) = link.receive_until(until)? {
            match e.frame {
                Frame::Welcome { realtime } => return Ok(Some((e.header.run, realtime))),
                Frame::Refused { why } => {
                    return Err(anyhow::anyhow!("{why}")).context(format!(
                        "the plant's host `{}` refused host `{name}`",
                        link.peer
                    ));
                }
                _ => {}
            }
        }
    }
}

/// The agent from start to end.
pub fn main(args: &AgentArgs) -> Result<std::process::ExitCode> {
    let Some(mut agent) = Agent::start(args)? else {
        return Ok(std::process::ExitCode::SUCCESS);
    };
    let result = agent.run();
    agent.finish();
    result.map(|()| std::process::ExitCode::SUCCESS)
}
