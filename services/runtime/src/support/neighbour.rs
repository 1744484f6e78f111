//! What a support knows of a neighbour: the last few estimates it published, from which the one
//! of tick k − 1 is picked.

use anyhow::Result;
use wire::services::SUBSCRIBER_BUFFER;
use wire::{Estimate, EstimateReceiver, Expect};

/// A neighbour's recent estimates: it may already have published tick k when we read, so the
/// last few are kept and the one of tick k−1 is picked. (The host gateway reads the supports at
/// a host's range ends the same way.)
#[derive(Debug)]
pub struct Neighbour {
    receiver: EstimateReceiver,
    recent: [Option<Estimate>; SUBSCRIBER_BUFFER],
}

impl Neighbour {
    pub fn new(receiver: EstimateReceiver) -> Self {
        Self {
            receiver,
            recent: [None; SUBSCRIBER_BUFFER],
        }
    }

    /// Its estimate of `tick`, if it came (and is of this run).
    pub fn estimate_of(&mut self, tick: u64, expect: Expect) -> Result<Option<Estimate>> {
        while let Some(e) = self.receiver.receive()? {
            let slot = (e.header.tick % self.recent.len() as u64) as usize;
            self.recent[slot] = Some(e);
        }
        Ok(self
            .recent
            .iter()
            .flatten()
            .find(|e| e.header.tick == tick && e.header.check(expect).is_ok())
            .copied())
    }
}
