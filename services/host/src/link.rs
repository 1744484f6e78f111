//! The Zenoh side of a host: one session per process (peer mode, TLS or TCP as `[hosts_link]`
//! says, no scouting: a face's hosts find each other by the endpoints in `[[hosts]]`), and per
//! peer host a [`Link`] that sends frames on one key and receives them on another. Frames that
//! are garbled, foreign or of another run are counted and dropped here, never handed on.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use serde::Serialize;
use wire::hosts::{Envelope, FrameExpect};
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;

/// A Zenoh session that listens on `listen` and, for a host other than the plant's, connects to
/// the plant host's endpoint (retried until it answers), with `settings` (key, JSON5 value:
/// `security::Security::zenoh_settings`).
pub fn open_session(
    listen: &str,
    connect: Option<&str>,
    settings: &[(&'static str, String)],
) -> Result<zenoh::Session> {
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, json: &str| {
        config
            .insert_json5(key, json)
            .map_err(|e| anyhow!("zenoh config `{key}` = {json}: {e}"))
    };
    set("mode", "\"peer\"")?;
    set("listen/endpoints", &format!("[\"{listen}\"]"))?;
    if let Some(c) = connect {
        set("connect/endpoints", &format!("[\"{c}\"]"))?;
    }
    for (key, json) in settings {
        set(key, json)?;
    }
    zenoh::open(config)
        .wait()
        .map_err(|e| anyhow!("cannot open a Zenoh session listening on {listen}: {e}"))
}

/// What crossed one link, for `hosts.json`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LinkCounts {
    pub sent: u64,
    pub received: u64,
    /// Frames refused: garbled, another version, config, run, host, or tick.
    pub rejected: u64,
}

/// Frames to and from one peer host.
pub struct Link {
    /// The peer's name, for errors.
    pub peer: String,
    publisher: Publisher<'static>,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    pub expect: FrameExpect,
    pub counts: LinkCounts,
    /// The last refusal, logged once per kind of reason.
    last_refusal: Option<String>,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("peer", &self.peer)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl Link {
    pub fn new(
        session: &zenoh::Session,
        peer: &str,
        send_key: String,
        receive_key: String,
        expect: FrameExpect,
    ) -> Result<Self> {
        let publisher = session
            .declare_publisher(send_key.clone())
            // A frame per tick each way: no batching, and no frame dropped under pressure (the
            // lockstep would wait for it).
            .express(true)
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow!("cannot declare Zenoh publisher {send_key}: {e}"))?;
        let subscriber = session
            .declare_subscriber(receive_key.clone())
            .wait()
            .map_err(|e| anyhow!("cannot declare Zenoh subscriber {receive_key}: {e}"))?;
        Ok(Self {
            peer: peer.to_owned(),
            publisher,
            subscriber,
            expect,
            counts: LinkCounts::default(),
            last_refusal: None,
        })
    }

    pub fn send(&mut self, envelope: &Envelope) -> Result<()> {
        self.publisher
            .put(envelope.encode())
            .wait()
            .map_err(|e| anyhow!("cannot send to host `{}`: {e}", self.peer))?;
        self.counts.sent += 1;
        Ok(())
    }

    /// The next acceptable frame, waiting at most until `deadline`; None when it passes.
    pub fn receive_until(&mut self, deadline: Instant) -> Result<Option<Envelope>> {
        self.receive_with(deadline, Envelope::accept)
    }

    /// The next frame of this face's frame version and host, of whatever config or run
    /// (the handshake answers a foreign `Hello` rather than ignore it).
    pub fn receive_unchecked_until(&mut self, deadline: Instant) -> Result<Option<Envelope>> {
        self.receive_with(deadline, Envelope::decode)
    }

    fn receive_with(
        &mut self,
        deadline: Instant,
        decode: fn(&[u8], FrameExpect) -> Result<Envelope, wire::hosts::FrameRejected>,
    ) -> Result<Option<Envelope>> {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let Some(sample) = self
                .subscriber
                .recv_timeout(left.max(Duration::from_micros(1)))
                .map_err(|e| anyhow!("the Zenoh link to host `{}` closed: {e}", self.peer))
                .context("receiving a frame")?
            else {
                if Instant::now() >= deadline {
                    return Ok(None);
                }
                continue;
            };
            let bytes = sample.payload().to_bytes();
            match decode(&bytes, self.expect) {
                Ok(e) => {
                    self.counts.received += 1;
                    return Ok(Some(e));
                }
                Err(why) => self.refuse(why.to_string()),
            }
        }
    }

    /// Count a refused frame; log the reason when it changes.
    pub fn refuse(&mut self, why: String) {
        self.counts.rejected += 1;
        if self.last_refusal.as_deref() != Some(why.as_str()) {
            tracing::warn!(host = self.peer, "frame refused: {why}");
            self.last_refusal = Some(why);
        }
    }
}
