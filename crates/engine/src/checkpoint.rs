//! Controller checkpoints: what a support saves so that a restarted process resumes where the
//! dead one left off (observer, NN weights, integrators), with the tick, the config fingerprint
//! and the run id it belongs to.
//!
//! Layout: magic `LWCK`, format version (u32 LE), config fingerprint (u64 LE), run id (u64 LE),
//! tick (u64 LE), payload length (u64 LE), the first 8 bytes of the payload's SHA-256, then the
//! payload: the controller and, on a face of many shears, the support's place in them
//! (`SavedShears`), serialised together with bincode 2 (serde, standard config). Anything that
//! does not match exactly — short, garbage, another format, another config, another run — is
//! refused with a reason.

use control::AnyController;
use sha2::{Digest, Sha256};

const MAGIC: &[u8; 4] = b"LWCK";
/// Bump on any change of the layout or of a serialised controller type.
pub const FORMAT_VERSION: u32 = 4;
const HEADER_LEN: usize = 4 + 4 + 8 + 8 + 8 + 8 + 8;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckpointError {
    #[error("checkpoint is truncated ({len} bytes; the header alone is {HEADER_LEN})")]
    Truncated { len: usize },
    #[error("not a longwall checkpoint (bad magic)")]
    BadMagic,
    #[error("checkpoint format {found}, this build reads {FORMAT_VERSION}")]
    Version { found: u32 },
    #[error(
        "checkpoint belongs to another config (fingerprint {found:016x}, this run is {expected:016x})"
    )]
    Foreign { found: u64, expected: u64 },
    #[error("checkpoint belongs to another run (run {found:016x}, this run is {expected:016x})")]
    OtherRun { found: u64, expected: u64 },
    #[error("checkpoint payload is {found} bytes, its header says {expected}")]
    Length { found: usize, expected: usize },
    #[error("checkpoint payload is corrupt (checksum mismatch)")]
    Checksum,
    #[error("checkpoint payload does not decode: {0}")]
    Decode(String),
    #[error("controller state cannot be encoded: {0}")]
    Encode(String),
}

/// A decoded checkpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The last tick the saved controller stepped.
    pub tick: u64,
    pub controller: AnyController,
    pub shears: Option<SavedShears>,
}

/// A support's place in the shears: its cycle, and the plan of the pass it is in.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedShears {
    pub cycle: crate::shield::ShieldCycle,
    pub plan: control::Trajectory,
}

fn checksum(payload: &[u8]) -> [u8; 8] {
    let digest = Sha256::digest(payload);
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    first
}

/// Which run a checkpoint belongs to: its config and its run id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Owner {
    pub fingerprint: u64,
    pub run: u64,
}

pub fn encode(
    controller: &AnyController,
    shears: Option<SavedShears>,
    tick: u64,
    owner: Owner,
) -> Result<Vec<u8>, CheckpointError> {
    let payload = bincode::serde::encode_to_vec((controller, shears), bincode::config::standard())
        .map_err(|e| CheckpointError::Encode(e.to_string()))?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&owner.fingerprint.to_le_bytes());
    out.extend_from_slice(&owner.run.to_le_bytes());
    out.extend_from_slice(&tick.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(&payload));
    out.extend_from_slice(&payload);
    Ok(out)
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(b)
}

pub fn decode(bytes: &[u8], owner: Owner) -> Result<Checkpoint, CheckpointError> {
    if bytes.len() < HEADER_LEN {
        return Err(CheckpointError::Truncated { len: bytes.len() });
    }
    if &bytes[..4] != MAGIC {
        return Err(CheckpointError::BadMagic);
    }
    let mut v = [0u8; 4];
    v.copy_from_slice(&bytes[4..8]);
    let version = u32::from_le_bytes(v);
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version { found: version });
    }
    let found = u64_at(bytes, 8);
    if found != owner.fingerprint {
        return Err(CheckpointError::Foreign {
            found,
            expected: owner.fingerprint,
        });
    }
    let found = u64_at(bytes, 16);
    if found != owner.run {
        return Err(CheckpointError::OtherRun {
            found,
            expected: owner.run,
        });
    }
    let tick = u64_at(bytes, 24);
    let expected = u64_at(bytes, 32) as usize;
    let payload = &bytes[HEADER_LEN..];
    if payload.len() != expected {
        return Err(CheckpointError::Length {
            found: payload.len(),
            expected,
        });
    }
    if bytes[40..48] != checksum(payload) {
        return Err(CheckpointError::Checksum);
    }
    let ((controller, shears), used) =
        bincode::serde::decode_from_slice(payload, bincode::config::standard())
            .map_err(|e| CheckpointError::Decode(e.to_string()))?;
    if used != payload.len() {
        return Err(CheckpointError::Decode(format!(
            "{} trailing bytes",
            payload.len() - used
        )));
    }
    Ok(Checkpoint {
        tick,
        controller,
        shears,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use control::{ControlInput, Controller};

    fn stepped_controller() -> AnyController {
        stepped(scenario::presets::paper_rig())
    }

    /// Support 1's NNOC (which holds support 0's plan), 0.5 s into its push.
    fn stepped(config: scenario::Config) -> AnyController {
        let config = config.validate().expect("valid");
        let mut c = crate::build_controller(&config, 1, &control::Registry::new())
            .expect("built")
            .expect("nnoc");
        let plan = config.trajectory(1);
        for k in 0..500 {
            c.step(&ControlInput::on_plan(
                f64::from(k) * 1e-3 + 1.5,
                1e-3 * f64::from(k).sin(),
                &plan,
                None,
            ));
        }
        c
    }

    #[test]
    fn round_trip_restores_the_exact_state() {
        let c = stepped_controller();
        let owner = Owner {
            fingerprint: 0xFEED,
            run: 3,
        };
        let bytes = encode(&c, None, 1234, owner).expect("encode");
        let back = decode(&bytes, owner).expect("decode");
        assert_eq!(back.tick, 1234);
        assert_eq!(back.controller, c);
        assert_eq!(back.shears, None);
        // A support in the middle of its shield's pull keeps where the pull began.
        let shears = SavedShears {
            cycle: crate::shield::ShieldCycle {
                pass: 3,
                base_m: 2.4,
                phase: crate::shield::AdvancePhase::Pulling {
                    from_stroke_m: 0.41,
                    best_stroke_m: 0.2,
                    best_at_s: 77.5,
                },
            },
            plan: control::Trajectory::Push {
                origin_m: 2.0,
                stroke_m: 0.8,
                start_s: 30.0,
                duration_s: 210.0,
            },
        };
        let bytes = encode(&c, Some(shears), 1234, owner).expect("encode");
        assert_eq!(decode(&bytes, owner).expect("decode").shears, Some(shears));
    }

    /// A trapezoidal plan (the enum's last variant) is saved and restored like a smooth one.
    #[test]
    fn a_trapezoidal_plan_round_trips() {
        let mut config = scenario::presets::paper_rig();
        if let scenario::config::Schedule::Push {
            profile,
            accel_mps2,
            ..
        } = &mut config.schedule
        {
            *profile = scenario::config::PushProfile::Trapezoid;
            *accel_mps2 = Some(0.1);
        }
        let c = stepped(config);
        let owner = Owner {
            fingerprint: 0xFEED,
            run: 3,
        };
        let back = decode(&encode(&c, None, 99, owner).expect("encode"), owner).expect("decode");
        assert_eq!(back.controller, c);
    }

    #[test]
    fn truncated_garbage_and_foreign_checkpoints_are_refused() {
        let c = stepped_controller();
        let owner = Owner {
            fingerprint: 42,
            run: 9,
        };
        let bytes = encode(&c, None, 7, owner).expect("encode");
        for cut in [0, 3, HEADER_LEN - 1, HEADER_LEN, bytes.len() - 1] {
            assert!(
                decode(&bytes[..cut], owner).is_err(),
                "cut at {cut} accepted"
            );
        }
        let garbage: Vec<u8> = (0..bytes.len()).map(|i| (i * 131 % 251) as u8).collect();
        assert_eq!(decode(&garbage, owner), Err(CheckpointError::BadMagic));
        let mut flipped = bytes.clone();
        let last = flipped.len() - 5;
        flipped[last] ^= 0x40;
        assert_eq!(decode(&flipped, owner), Err(CheckpointError::Checksum));
        assert!(matches!(
            decode(
                &bytes,
                Owner {
                    fingerprint: 43,
                    ..owner
                }
            ),
            Err(CheckpointError::Foreign {
                found: 42,
                expected: 43
            })
        ));
        assert!(matches!(
            decode(&bytes, Owner { run: 10, ..owner }),
            Err(CheckpointError::OtherRun {
                found: 9,
                expected: 10
            })
        ));
        let mut future = bytes.clone();
        future[4] = 99;
        assert!(matches!(
            decode(&future, owner),
            Err(CheckpointError::Version { found: 99 })
        ));
    }
}
