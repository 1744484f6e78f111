//! The gateway's start-up handshake: each remote host says `Hello` until it is answered, with
//! `Welcome` (the run id) or, for a host of another config, `Refused` (why); then it says
//! `Ready` once its supports have joined its local face.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use wire::hosts::{Envelope, Frame, FrameHeader};

use super::Gateway;

impl Gateway {
    /// Answer every host's `Hello` (refusing another config) until each says `Ready`.
    pub(super) fn greet_all(&mut self, deadline: Instant) -> Result<bool> {
        let mut ready = vec![false; self.remotes.len()];
        let (fingerprint, run) = (self.expect.fingerprint, self.expect.run);
        let realtime = self.block.is_realtime();
        while ready.iter().any(|r| !r) {
            if self.stop.load(Ordering::Relaxed) {
                return Ok(false);
            }
            if Instant::now() > deadline {
                let waiting: Vec<&str> = self
                    .remotes
                    .iter()
                    .zip(&ready)
                    .filter(|(_, r)| !**r)
                    .map(|(h, _)| h.name.as_str())
                    .collect();
                bail!(
                    "host(s) {} did not join within the start-up timeout: start `longwall host --name NAME` with this config on each",
                    waiting.join(", ")
                );
            }
            for (r, is_ready) in self.remotes.iter_mut().zip(&mut ready) {
                let host = r.link.expect.host;
                let until = Instant::now() + Duration::from_millis(20);
                while let Some(e) = r.link.receive_unchecked_until(until)? {
                    let theirs = e.header.fingerprint;
                    match e.frame {
                        Frame::Hello { name } if theirs != fingerprint => {
                            let why = format!(
                                "config fingerprint {theirs:016x} is not the face's {fingerprint:016x}: every host must load the same config file"
                            );
                            r.link.refuse(format!("Hello from `{name}`: {why}"));
                            // In their fingerprint, so that they read it.
                            r.link.send(&Envelope {
                                header: FrameHeader::new(theirs, 0, host, 0),
                                frame: Frame::Refused { why },
                            })?;
                        }
                        Frame::Hello { name } if name != r.name => {
                            r.link.refuse(format!(
                                "Hello from `{name}` on the key of host `{}`",
                                r.name
                            ));
                        }
                        Frame::Hello { .. } => r.link.send(&Envelope {
                            header: FrameHeader::new(fingerprint, run, host, 0),
                            frame: Frame::Welcome { realtime },
                        })?,
                        Frame::Ready if theirs == fingerprint && e.header.run == run => {
                            *is_ready = true;
                        }
                        other => r
                            .link
                            .refuse(format!("unexpected frame while joining: {other:?}")),
                    }
                }
            }
        }
        Ok(true)
    }
}
