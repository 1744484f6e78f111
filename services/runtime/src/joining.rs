//! How a process of a face (a support, the host gateway) finds its plant: the face's lockstep
//! block, waited for up to the start-up timeout, and refused if the plant loaded another config.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use scenario::ValidConfig;
use wire::{FaceName, LockstepBlock};

/// The plant's block of `face`, once it is there; None if `stop` is raised first. `who` names
/// the caller in the errors.
pub fn wait_for_plant(
    face: &FaceName,
    config: &ValidConfig,
    timeout: Duration,
    stop: &AtomicBool,
    who: &str,
) -> Result<Option<LockstepBlock>> {
    let deadline = Instant::now() + timeout;
    let block = loop {
        match LockstepBlock::open(face) {
            Ok(b) => break b,
            Err(e) if Instant::now() > deadline => {
                return Err(e).context(format!("{who}: no plant for face `{}`", face.as_str()));
            }
            Err(_) if stop.load(Ordering::Relaxed) => return Ok(None),
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    };
    if block.fingerprint() != config.fingerprint() {
        bail!(
            "{who}: config fingerprint {} differs from the plant's {:016x}; every process of a face must load the same config",
            config.fingerprint_hex(),
            block.fingerprint()
        );
    }
    Ok(Some(block))
}
