//! The gateway's start-up handshake: each remote host says `Hello` until it is answered, with
//! `Welcome` (the run id) or, for a host of another config, `Refused` (why); then it says
//! `Ready` once its supports have joined its local face.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use wire::hosts::{Envelope, Frame, FrameHeader};

use super::Gateway;
use crate::security::HostSecurity;

impl Gateway {
    /// Answer every host's `Hello` (refusing another config) until each says `Ready`; on TLS,
    /// a host not heard yet is tried by a handshake of this host's, to name a refusal.
    pub(super) fn greet_all(
        &mut self,
        deadline: Instant,
        security: &mut HostSecurity,
    ) -> Result<bool> {
        let mut ready = vec![false; self.remotes.len()];
        let mut heard = vec![false; self.remotes.len()];
        let mut refused: Vec<Option<String>> = vec![None; self.remotes.len()];
        let (fingerprint, run) = (self.expect.fingerprint, self.expect.run);
        let realtime = self.block.is_realtime();
        while ready.iter().any(|r| !r) {
            if self.stop.load(Ordering::Relaxed) {
                return Ok(false);
            }
            for (i, r) in self.remotes.iter().enumerate() {
                if !heard[i]
                    && let Some(spec) = self.config.hosts.get(r.link.expect.host)
                {
                    refused[i] = security.watch(spec).map(str::to_owned);
                }
            }
            if Instant::now() > deadline {
                let waiting: Vec<String> = self
                    .remotes
                    .iter()
                    .zip(&ready)
                    .zip(&refused)
                    .filter(|((_, r), _)| !**r)
                    .map(|((h, _), why)| match why {
                        Some(why) => format!("{} ({why})", h.name),
                        None => h.name.clone(),
                    })
                    .collect();
                bail!(
                    "host(s) {} did not join within the start-up timeout: start `longwall host --name NAME` with this config on each",
                    waiting.join(", ")
                );
            }
            for ((r, is_ready), heard) in self.remotes.iter_mut().zip(&mut ready).zip(&mut heard) {
                let host = r.link.expect.host;
                let until = Instant::now() + Duration::from_millis(20);
                while let Some(e) = r.link.receive_unchecked_until(until)? {
                    let theirs = e.header.fingerprint;
                    *heard = true;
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
