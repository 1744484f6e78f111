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
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use crate::error::WireError;
use crate::messages::PROTOCOL_VERSION;
use crate::services::FaceName;

const MAGIC: u64 = 0x4C4F_4E47_5741_4C4C; // "LONGWALL"

#[repr(C, align(64))]
struct Header {
    magic: AtomicU64,
    protocol: AtomicU32,
    supports: AtomicU32,
    fingerprint: AtomicU64,
    plant_pid: AtomicU32,
    stop: AtomicU32,
    /// The run id the plant drew; supports and monitors learn it here.
    run: AtomicU64,
    /// 1 when the plant runs on the wall clock: supports then ask for real-time scheduling.
    realtime: AtomicU32,
    _line0: [u8; 20],
    /// Futex word the supports wait on: bumped once per tick.
    generation: AtomicU32,
    _gap: u32,
    /// CLOCK_MONOTONIC when the plant began the current generation, ns (on the generation's
    /// line: a woken support reads both at once).
    began_ns: AtomicU64,
    _line1: [u8; 48],
    /// Futex word the plant waits on: supports done with the current generation.
    done: AtomicU32,
    expected: AtomicU32,
    _line2: [u8; 56],
}

#[repr(C, align(64))]
struct Slot {
    /// pid of the process that holds this support id, 0 if none.
    pid: AtomicU32,
    /// Last generation this support completed.
    done_generation: AtomicU32,
    /// How many processes have joined as this support (restarts = joins − 1).
    joins: AtomicU32,
    _pad: u32,
    /// CLOCK_MONOTONIC of the holder's death, ns, as its supervisor saw it (0: none seen). The
    /// plant measures a restart's latency from it.
    died_ns: AtomicU64,
    _line: [u8; 40],
    /// Where the holder's ticks went, summed over the run (its own cache line: only the
    /// support writes it), ns; and the ticks summed.
    phases_ns: [AtomicU64; PHASES],
    phase_ticks: AtomicU64,
    _line2: [u8; 64 - 8 * (PHASES + 1)],
}

/// A support's phases of a tick, in order: woken (from the plant's begin), received (its
/// measurement and its neighbours' estimates), stepped (the controller), published (estimate
/// and command), completed (the done counter).
pub const PHASES: usize = 5;
pub const PHASE_NAMES: [&str; PHASES] = ["wake", "receive", "controller", "publish", "done"];

const _: () = {
    assert!(core::mem::size_of::<Header>() == 192);
    assert!(core::mem::size_of::<Slot>() == 128);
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

mod futex;
pub mod tick;

/// A mapped lockstep block. The creator (the plant) removes the file when dropped.
#[derive(Debug)]
pub struct LockstepBlock {
    ptr: NonNull<u8>,
    len: usize,
    supports: usize,
    path: PathBuf,
    owner: bool,
    _file: File,
}

// SAFETY: the mapping is only accessed through atomics; sharing it between threads is as safe as
// sharing it between processes.
unsafe impl Send for LockstepBlock {}
// SAFETY: see above.
unsafe impl Sync for LockstepBlock {}

impl LockstepBlock {
    fn size_for(supports: usize) -> usize {
        core::mem::size_of::<Header>() + supports * core::mem::size_of::<Slot>()
    }

    fn map(
        file: File,
        len: usize,
        supports: usize,
        path: PathBuf,
        owner: bool,
    ) -> Result<Self, WireError> {
        // SAFETY: mapping `len` bytes of a file we just sized or checked to be at least `len`
        // long, shared, read-write; the result is checked for MAP_FAILED.
        let raw = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                file.as_raw_fd(),
                0,
            )
        };
        if raw == libc::MAP_FAILED {
            return Err(sync_err(
                &path,
                format!("mmap failed: {}", std::io::Error::last_os_error()),
            ));
        }
        let ptr =
            NonNull::new(raw.cast::<u8>()).ok_or_else(|| sync_err(&path, "mmap returned null"))?;
        Ok(Self {
            ptr,
            len,
            supports,
            path,
            owner,
            _file: file,
        })
    }

    fn header(&self) -> &Header {
        // SAFETY: the mapping is page-aligned and at least size_of::<Header>() long; Header holds
        // only atomics and padding, valid for any bytes, and lives as long as `self`.
        unsafe { &*self.ptr.as_ptr().cast::<Header>() }
    }

    fn slot(&self, support: usize) -> &Slot {
        assert!(
            support < self.supports,
            "support {support} outside the block ({} supports)",
            self.supports
        );
        // SAFETY: in bounds by the assert above (len = header + supports·slot); slots are 64-byte
        // aligned after a 192-byte header in a page-aligned mapping; only atomics inside.
        unsafe {
            &*self
                .ptr
                .as_ptr()
                .add(core::mem::size_of::<Header>())
                .cast::<Slot>()
                .add(support)
        }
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
            if crate::process::alive(pid) && pid != std::process::id() {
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
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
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
        if file_len < core::mem::size_of::<Header>() {
            return Err(sync_err(&path, "too short to be a lockstep block"));
        }
        let header_only = Self::map(
            file.try_clone()
                .map_err(|e| sync_err(&path, e.to_string()))?,
            core::mem::size_of::<Header>(),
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
            if holder != 0 && holder != me && crate::process::alive(holder) {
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
        futex::futex_wake(&self.header().done, 1);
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
            .store(crate::process::monotonic_ns(), Ordering::Release);
        futex::futex_wake(&self.header().done, 1);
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
        // SAFETY: unmapping exactly the region `map` created; no reference into it outlives self.
        unsafe {
            libc::munmap(self.ptr.as_ptr().cast(), self.len);
        }
        if self.owner {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Remove a face's block file if its plant is gone (after a killed run).
pub fn remove_stale_block(face: &FaceName) -> bool {
    let path = block_path(face);
    match LockstepBlock::open(face) {
        Ok(b) if crate::process::alive(b.plant_pid()) => false,
        _ => std::fs::remove_file(&path).is_ok(),
    }
}

#[cfg(test)]
mod tests;
