//! The frames between the plant's host and the other hosts of a face (docs/architecture.md,
//! "A face across hosts"). Zenoh carries them; this module only says what they hold, how they
//! are encoded (bincode, fixed-width little-endian integers, f64 bit for bit) and what a
//! receiver checks, so it stays free of any transport.
//!
//! Per tick and remote host there is one frame each way:
//! - [`Frame::Down`] (plant host → host): the plant's measurement entries of tick k for the
//!   host's supports (each with that support's estimate of tick k − 1), and the estimates of
//!   tick k − 1 of the supports just beyond its range;
//! - [`Frame::Up`] (host → plant host): every command its supports sent for tick k (each with
//!   the estimate it was computed from).
//!
//! Around them: `Hello` / `Welcome` / `Refused` at start (the fingerprint check), `Ready` once
//! the host's supports have joined, and `Stop` when the run ends.

use bincode::config::{Configuration, Fixint, LittleEndian};
use serde::{Deserialize, Serialize};

use crate::messages::{Command, Estimate, Measurement, PROTOCOL_VERSION};

/// Version of the frame layout; a frame of another version is refused.
pub const FRAME_VERSION: u32 = 2;

/// The Zenoh key a host receives its frames on (`down`) and sends them on (`up`).
pub fn key(face: &str, host: &str, direction: Direction) -> String {
    let d = match direction {
        Direction::Down => "down",
        Direction::Up => "up",
    };
    format!("longwall/{face}/hosts/{host}/{d}")
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Plant host → host.
    Down,
    /// Host → plant host.
    Up,
}

/// What every frame starts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameHeader {
    pub frame_version: u32,
    pub protocol: u32,
    pub fingerprint: u64,
    /// 0 in `Hello`, before the host has learnt the run.
    pub run: u64,
    /// The host's place in `[[hosts]]`.
    pub host: u32,
    pub tick: u64,
}

impl FrameHeader {
    pub fn new(fingerprint: u64, run: u64, host: usize, tick: u64) -> Self {
        Self {
            frame_version: FRAME_VERSION,
            protocol: PROTOCOL_VERSION,
            fingerprint,
            run,
            host: host as u32,
            tick,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Frame {
    /// Host → plant host, repeated until answered: "I am host `name`, with this config".
    Hello {
        name: String,
    },
    /// Plant host → host: the run it joins (the run id is in the header), and whether the
    /// plant runs on the wall clock (then the host's processes ask for real-time scheduling).
    Welcome {
        realtime: bool,
    },
    /// Plant host → host: it may not join, and why.
    Refused {
        why: String,
    },
    /// Host → plant host: all its supports have joined its local face.
    Ready,
    Down {
        measurements: Vec<Measurement>,
        estimates: Vec<Estimate>,
    },
    Up {
        commands: Vec<Command>,
    },
    /// Plant host → host: the run is over.
    Stop,
}

/// A frame with its header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub header: FrameHeader,
    pub frame: Frame,
}

/// Why a frame was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameRejected {
    #[error("not a longwall frame: {0}")]
    Garbled(String),
    #[error("frame version {found} (this build speaks {FRAME_VERSION})")]
    Version { found: u32 },
    #[error("protocol {found} (this build speaks {PROTOCOL_VERSION})")]
    Protocol { found: u32 },
    #[error("config fingerprint {found:016x} is not this face's")]
    Fingerprint { found: u64 },
    #[error("run id {found:016x} is not this run's")]
    Run { found: u64 },
    #[error("from host {found}, expected host {expected}")]
    Host { found: u32, expected: u32 },
}

/// What a receiver expects of a frame. `run: None` before the run is known (a `Hello`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameExpect {
    pub fingerprint: u64,
    pub run: Option<u64>,
    pub host: usize,
}

fn codec() -> Configuration<LittleEndian, Fixint> {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

impl Envelope {
    pub fn encode(&self) -> Vec<u8> {
        // Encoding plain data into a Vec cannot fail.
        bincode::serde::encode_to_vec(self, codec()).unwrap_or_default()
    }

    /// Decode and check version, protocol and host; fingerprint and run are checked by
    /// [`Envelope::check`], so a caller can answer a `Hello` of a foreign config.
    pub fn decode(bytes: &[u8], expect: FrameExpect) -> Result<Self, FrameRejected> {
        let (envelope, _): (Self, usize) = bincode::serde::decode_from_slice(bytes, codec())
            .map_err(|e| FrameRejected::Garbled(e.to_string()))?;
        let h = envelope.header;
        if h.frame_version != FRAME_VERSION {
            return Err(FrameRejected::Version {
                found: h.frame_version,
            });
        }
        if h.protocol != PROTOCOL_VERSION {
            return Err(FrameRejected::Protocol { found: h.protocol });
        }
        if h.host as usize != expect.host {
            return Err(FrameRejected::Host {
                found: h.host,
                expected: expect.host as u32,
            });
        }
        Ok(envelope)
    }

    /// The config and run checks.
    pub fn check(&self, expect: FrameExpect) -> Result<(), FrameRejected> {
        let h = self.header;
        if h.fingerprint != expect.fingerprint {
            return Err(FrameRejected::Fingerprint {
                found: h.fingerprint,
            });
        }
        match expect.run {
            Some(run) if h.run != run => Err(FrameRejected::Run { found: h.run }),
            _ => Ok(()),
        }
    }

    /// [`Envelope::decode`] and [`Envelope::check`] together.
    pub fn accept(bytes: &[u8], expect: FrameExpect) -> Result<Self, FrameRejected> {
        let e = Self::decode(bytes, expect)?;
        e.check(expect)?;
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Header;

    fn expect() -> FrameExpect {
        FrameExpect {
            fingerprint: 0xfeed,
            run: Some(7),
            host: 1,
        }
    }

    fn down() -> Envelope {
        let h = Header::new(3, 0xfeed, 7, 42, 0.042);
        let m = Measurement::new(h, f64::NAN, -0.25, 2, None);
        Envelope {
            header: FrameHeader::new(0xfeed, 7, 1, 42),
            frame: Frame::Down {
                measurements: vec![m, Measurement::new(h, 0.1 + 0.2, 1e-300, 0, None)],
                estimates: vec![],
            },
        }
    }

    #[test]
    fn a_frame_comes_back_bit_for_bit() {
        let sent = down();
        let back = Envelope::accept(&sent.encode(), expect()).expect("accepted");
        let (
            Frame::Down {
                measurements: a, ..
            },
            Frame::Down {
                measurements: b, ..
            },
        ) = (&sent.frame, &back.frame)
        else {
            panic!("not a Down frame: {back:?}");
        };
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.position_m.to_bits(), y.position_m.to_bits());
            assert_eq!(x.last_command_v.to_bits(), y.last_command_v.to_bits());
            assert_eq!(x.header, y.header);
            assert_eq!(x.missed_ticks, y.missed_ticks);
        }
        assert_eq!(back.header, sent.header);
    }

    #[test]
    fn foreign_frames_are_refused_with_the_reason() {
        let mut e = down();
        e.header.fingerprint = 0xbad;
        assert_eq!(
            Envelope::accept(&e.encode(), expect()),
            Err(FrameRejected::Fingerprint { found: 0xbad })
        );
        let mut e = down();
        e.header.run = 8;
        assert_eq!(
            Envelope::accept(&e.encode(), expect()),
            Err(FrameRejected::Run { found: 8 })
        );
        let mut e = down();
        e.header.host = 2;
        assert!(matches!(
            Envelope::accept(&e.encode(), expect()),
            Err(FrameRejected::Host { found: 2, .. })
        ));
        let mut e = down();
        e.header.frame_version = 9;
        assert!(matches!(
            Envelope::accept(&e.encode(), expect()),
            Err(FrameRejected::Version { found: 9 })
        ));
        assert!(matches!(
            Envelope::accept(&[1, 2, 3], expect()),
            Err(FrameRejected::Garbled(_))
        ));
    }

    #[test]
    fn a_hello_of_another_config_decodes_so_it_can_be_answered() {
        let hello = Envelope {
            header: FrameHeader::new(0xbad, 0, 1, 0),
            frame: Frame::Hello { name: "b".into() },
        };
        let e = Envelope::decode(&hello.encode(), expect()).expect("decodes");
        assert!(e.check(expect()).is_err());
    }
}
