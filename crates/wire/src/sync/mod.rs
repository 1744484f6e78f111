//! The lockstep block: one small shared-memory segment per face holding futex words.
//!
//! Tick k in lockstep (docs/architecture.md, "The lockstep"): the plant publishes the measurement slice on iceoryx2, then
//! [`LockstepBlock::begin_tick`] resets the done counter and bumps the `generation` word with one
//! `FUTEX_WAKE` for every waiting support. Each support reads its measurement, publishes its
//! estimate and command, records the generation in its slot and bumps `done`; whoever brings
//! `done` to the expected count wakes the plant. One broadcast wake-up per tick instead of one
//! notification per support is what the measurements of issue 4 call the floor.
//!
//! Only atomics live in the segment, so any bit pattern another process leaves is a valid value.
//! A stale increment from a support that finished late can only wake the plant early; the plant
//! always confirms completion from the per-support slots.

use std::fs::{File, OpenOptions};
use std::mem::size_of;
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use sys::futex;
use sys::shm::SharedMapping;

use crate::error::WireError;
use crate::messages::PROTOCOL_VERSION;
use crate::services::FaceName;

const MAGIC: u64 = 0x4C4F_4E47_5741_4C4C; // "LONGWALL"

const _: () = {
    assert!(size_of::<Header>() == 192);
    assert!(size_of::<Slot>() == 128);
};

fn block_path(face: &FaceName) -> PathBuf {
    PathBuf::from(format!("/dev/shm/longwall-{}.lockstep", face.as_str()))
}

fn sync_err(path: &std::path::Path, detail: impl Into<String>) -> WireError {
    WireError::Sync {
        path: path.display().to_string(),
        detail: detail.into(),
    }
}

mod layout;
pub mod tick;

use layout::{Header, HeaderView, Slot, SlotView, width_of};
pub use layout::{PHASE_NAMES, PHASES};

/// A mapped lockstep block. The creator (the plant) removes the file when dropped.
#[derive(Debug)]
pub struct LockstepBlock {
    mapping: SharedMapping,
    supports: usize,
    path: PathBuf,
    owner: bool,
}

impl LockstepBlock {
    fn size_for(supports: usize) -> usize {
        size_of::<Header>() + supports * size_of::<Slot>()
    }

    fn map(
        file: File,
        len: usize,
        supports: usize,
        path: PathBuf,
        owner: bool,
    ) -> Result<Self, WireError> {
        let mapping = SharedMapping::map(file, len, width_of)
            .map_err(|e| sync_err(&path, format!("mmap failed: {e}")))?;
        Ok(Self {
            mapping,
            supports,
            path,
            owner,
        })
    }

    fn header(&self) -> HeaderView<'_> {
        HeaderView::of(&self.mapping)
    }

    fn slot(&self, support: usize) -> SlotView<'_> {
        assert!(
            support < self.supports,
            "support {support} outside the block ({} supports)",
            self.supports
        );
        SlotView::of(&self.mapping, support)
    }

    /// The plant's block for a face of `supports` supports. A block left by a plant that is no
    /// longer alive is replaced; one whose plant is alive means the face is already running.
    pub fn create(
        face: &FaceName,
        supports: usize,
        fingerprint: u64,
        run: u64,
    ) -> Result<Self, WireError> {
        let path = block_path(face);
        if let Ok(existing) = Self::open(face) {
            let pid = existing.header().plant_pid.load(Ordering::Acquire);
            if sys::process::alive(pid) && pid != std::process::id() {
                return Err(sync_err(
                    &path,
                    format!(
                        "face `{}` is already running (plant pid {pid})",
                        face.as_str()
                    ),
                ));
            }
            drop(existing);
        }
        let _ = std::fs::remove_file(&path);
        // Only the face's own user may read or bump the block (docs/security.md): the
        // processes of a face run as one user, and no other needs it.
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&path)
            .map_err(|e| sync_err(&path, format!("cannot create: {e}")))?;
        let len = Self::size_for(supports);
        file.set_len(len as u64)
            .map_err(|e| sync_err(&path, format!("cannot size: {e}")))?;
        let block = Self::map(file, len, supports, path, true)?;
        let h = block.header();
        h.protocol.store(PROTOCOL_VERSION, Ordering::Relaxed);
        h.supports.store(supports as u32, Ordering::Relaxed);
        h.fingerprint.store(fingerprint, Ordering::Relaxed);
        h.plant_pid.store(std::process::id(), Ordering::Relaxed);
        h.run.store(run, Ordering::Relaxed);
        h.magic.store(MAGIC, Ordering::Release); // last: openers see a complete header
        Ok(block)
    }

    /// A support's (or monitor's) view of a running face's block.
    pub fn open(face: &FaceName) -> Result<Self, WireError> {
        let path = block_path(face);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|e| sync_err(&path, format!("cannot open (is the plant running?): {e}")))?;
        let file_len = file
            .metadata()
            .map_err(|e| sync_err(&path, e.to_string()))?
            .len() as usize;
        if file_len < size_of::<Header>() {
            return Err(sync_err(&path, "too short to be a lockstep block"));
        }
        let header_only = Self::map(
            file.try_clone()
                .map_err(|e| sync_err(&path, e.to_string()))?,
            size_of::<Header>(),
            0,
            path.clone(),
            false,
        )?;
        let h = header_only.header();
        if h.magic.load(Ordering::Acquire) != MAGIC {
            return Err(sync_err(&path, "not initialised (plant starting?)"));
        }
        let protocol = h.protocol.load(Ordering::Relaxed);
        if protocol != PROTOCOL_VERSION {
            return Err(sync_err(
                &path,
                format!("protocol {protocol}, this build speaks {PROTOCOL_VERSION}"),
            ));
        }
        let supports = h.supports.load(Ordering::Relaxed) as usize;
        let len = Self::size_for(supports);
        if file_len < len {
            return Err(sync_err(&path, "shorter than its support count says"));
        }
        drop(header_only);
        Self::map(file, len, supports, path, false)
    }

    pub fn supports(&self) -> usize {
        self.supports
    }

    pub fn fingerprint(&self) -> u64 {
        self.header().fingerprint.load(Ordering::Relaxed)
    }

    /// The run id the plant drew for this run.
    pub fn run(&self) -> u64 {
        self.header().run.load(Ordering::Relaxed)
    }

    pub fn plant_pid(&self) -> u32 {
        self.header().plant_pid.load(Ordering::Relaxed)
    }

    /// The plant runs on the wall clock (set before the supports join).
    pub fn set_realtime(&self) {
        self.header().realtime.store(1, Ordering::Release);
    }

    pub fn is_realtime(&self) -> bool {
        self.header().realtime.load(Ordering::Acquire) != 0
    }

    pub fn is_stopped(&self) -> bool {
        self.header().stop.load(Ordering::Acquire) != 0
    }

    pub fn generation(&self) -> u32 {
        self.header().generation.load(Ordering::Acquire)
    }

    /// Claim support `id` for this process. Refused while another live process holds it.
    pub fn join(&self, id: usize) -> Result<(), WireError> {
        if id >= self.supports {
            return Err(sync_err(
                &self.path,
                format!(
                    "support id {id} is outside this face (0..{})",
                    self.supports
                ),
            ));
        }
        let slot = self.slot(id);
        let me = std::process::id();
        loop {
            let holder = slot.pid.load(Ordering::Acquire);
            if holder != 0 && holder != me && sys::process::alive(holder) {
                return Err(sync_err(
                    &self.path,
                    format!("support {id} is already held by pid {holder}"),
                ));
            }
            if slot
                .pid
                .compare_exchange(holder, me, Ordering::AcqRel, Ordering::Acquire)
                .is_ok()
            {
                if holder != me {
                    slot.joins.fetch_add(1, Ordering::AcqRel);
                }
                return Ok(());
            }
        }
    }

    /// Give up support `id` (on a clean exit); a plant waiting for it stops waiting.
    pub fn leave(&self, id: usize) {
        let _ = self.slot(id).pid.compare_exchange(
            std::process::id(),
            0,
            Ordering::AcqRel,
            Ordering::Relaxed,
        );
        futex::wake(self.header().done, 1);
    }

    /// pid holding support `id`, 0 if none.
    pub fn holder(&self, id: usize) -> u32 {
        self.slot(id).pid.load(Ordering::Acquire)
    }

    /// The last generation support `id` completed (by any process that held it).
    pub fn completed_generation(&self, id: usize) -> u32 {
        self.slot(id).done_generation.load(Ordering::Acquire)
    }

    /// Processes that have joined as support `id` so far (1 + its restarts).
    pub fn joins(&self, id: usize) -> u32 {
        self.slot(id).joins.load(Ordering::Acquire)
    }

    /// A supervisor saw the holder of support `id` die now (CLOCK_MONOTONIC); a plant waiting
    /// for it stops waiting.
    pub fn mark_died(&self, id: usize) {
        self.slot(id)
            .died_ns
            .store(sys::process::monotonic_ns(), Ordering::Release);
        futex::wake(self.header().done, 1);
    }

    /// When the last holder of support `id` died, as its supervisor saw it (ns, CLOCK_MONOTONIC),
    /// if a supervisor saw it; the mark is taken.
    pub fn take_death(&self, id: usize) -> Option<u64> {
        let ns = self.slot(id).died_ns.swap(0, Ordering::AcqRel);
        (ns != 0).then_some(ns)
    }

    /// Add one tick's phases (ns, in [`PHASE_NAMES`] order) to support `id`'s sums.
    pub fn add_phases(&self, id: usize, ns: [u64; PHASES]) {
        let slot = self.slot(id);
        for (sum, x) in slot.phases_ns.iter().zip(ns) {
            sum.fetch_add(x, Ordering::Relaxed);
        }
        slot.phase_ticks.fetch_add(1, Ordering::Relaxed);
    }

    /// Support `id`'s phase sums (ns) and the ticks they cover.
    pub fn phases(&self, id: usize) -> ([u64; PHASES], u64) {
        let slot = self.slot(id);
        (
            std::array::from_fn(|i| slot.phases_ns[i].load(Ordering::Relaxed)),
            slot.phase_ticks.load(Ordering::Relaxed),
        )
    }

    /// When the plant began the current generation (CLOCK_MONOTONIC, ns).
    pub fn began_ns(&self) -> u64 {
        self.header().began_ns.load(Ordering::Relaxed)
    }

    /// Supports that have joined.
    pub fn joined(&self) -> usize {
        (0..self.supports).filter(|&j| self.holder(j) != 0).count()
    }
}

impl Drop for LockstepBlock {
    fn drop(&mut self) {
        if self.owner {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Remove a face's block file if its plant is gone (after a killed run).
pub fn remove_stale_block(face: &FaceName) -> bool {
    let path = block_path(face);
    match LockstepBlock::open(face) {
        Ok(b) if sys::process::alive(b.plant_pid()) => false,
        _ => std::fs::remove_file(&path).is_ok(),
    }
}

#[cfg(test)]
mod tests;
