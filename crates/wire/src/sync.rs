//! The lockstep block: one small shared-memory segment per face holding futex words.
//!
//! Tick k in lockstep (DESIGN.md): the plant publishes the measurement slice on iceoryx2, then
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
use std::time::{Duration, Instant};

use crate::messages::PROTOCOL_VERSION;
use crate::services::{FaceName, WireError};

const MAGIC: u64 = 0x4C4F_4E47_5741_4C4C; // "LONGWALL"

#[repr(C, align(64))]
struct Header {
    magic: AtomicU64,
    protocol: AtomicU32,
    supports: AtomicU32,
    fingerprint: AtomicU64,
    plant_pid: AtomicU32,
    stop: AtomicU32,
    _line0: [u8; 32],
    /// Futex word the supports wait on: bumped once per tick.
    generation: AtomicU32,
    _line1: [u8; 60],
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
    _line: [u8; 56],
}

const _: () = {
    assert!(core::mem::size_of::<Header>() == 192);
    assert!(core::mem::size_of::<Slot>() == 64);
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

pub use crate::process::alive as process_alive;

fn futex_wait(word: &AtomicU32, expected: u32, timeout: Duration) {
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
    };
    // SAFETY: `word` is a live AtomicU32 in a MAP_SHARED mapping that outlives the call; a
    // shared (non-private) FUTEX_WAIT only reads it and sleeps while it equals `expected`.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            expected,
            &ts as *const libc::timespec,
            std::ptr::null::<u32>(),
            0,
        );
    }
}

fn futex_wake(word: &AtomicU32, count: i32) {
    // SAFETY: as in `futex_wait`; FUTEX_WAKE touches no memory and only wakes waiters.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE,
            count,
            std::ptr::null::<libc::timespec>(),
            std::ptr::null::<u32>(),
            0,
        );
    }
}

/// How long a waiter of a face with `supports` support processes should spin before it sleeps:
/// only when every process of the face (supports and plant) can have a core of its own, else
/// spinning steals the core another process needs. Up to 100 µs, the scale of one sleep and
/// wake-up on this kind of machine.
pub fn spin_budget(supports: usize) -> Duration {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    if supports < cores {
        Duration::from_micros(100)
    } else {
        Duration::ZERO
    }
}

/// How a wait for the supports ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DoneOutcome {
    /// Every expected support completed the generation.
    AllDone,
    /// These supports did not complete it before the deadline.
    Missing(Vec<usize>),
}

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
    pub fn create(face: &FaceName, supports: usize, fingerprint: u64) -> Result<Self, WireError> {
        let path = block_path(face);
        if let Ok(existing) = Self::open(face) {
            let pid = existing.header().plant_pid.load(Ordering::Acquire);
            if process_alive(pid) && pid != std::process::id() {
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

    pub fn plant_pid(&self) -> u32 {
        self.header().plant_pid.load(Ordering::Relaxed)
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
            if holder != 0 && holder != me && process_alive(holder) {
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
                return Ok(());
            }
        }
    }

    /// Give up support `id` (on a clean exit).
    pub fn leave(&self, id: usize) {
        let _ = self.slot(id).pid.compare_exchange(
            std::process::id(),
            0,
            Ordering::AcqRel,
            Ordering::Relaxed,
        );
    }

    /// pid holding support `id`, 0 if none.
    pub fn holder(&self, id: usize) -> u32 {
        self.slot(id).pid.load(Ordering::Acquire)
    }

    /// The last generation support `id` completed (by any process that held it).
    pub fn completed_generation(&self, id: usize) -> u32 {
        self.slot(id).done_generation.load(Ordering::Acquire)
    }

    /// Supports that have joined.
    pub fn joined(&self) -> usize {
        (0..self.supports).filter(|&j| self.holder(j) != 0).count()
    }

    // ---- plant side ----

    /// Start a generation that `expected` supports will complete; wakes every waiting support.
    pub fn begin_tick(&self, expected: usize) -> u32 {
        let h = self.header();
        h.done.store(0, Ordering::Relaxed);
        h.expected.store(expected as u32, Ordering::Relaxed);
        let generation = h.generation.fetch_add(1, Ordering::AcqRel).wrapping_add(1);
        futex_wake(&h.generation, i32::MAX);
        generation
    }

    /// Wait until every support in `waiting_for` has completed `generation`, or `timeout`.
    ///
    /// The done counter says when to look; the per-support slots say what is true. The slots are
    /// read (one cache line each, written by other cores) only once the count is reached or a
    /// bounded sleep ends, not on every wake-up.
    pub fn wait_done(
        &self,
        generation: u32,
        waiting_for: &[usize],
        timeout: Duration,
    ) -> DoneOutcome {
        self.wait_done_spinning(generation, waiting_for, timeout, Duration::ZERO)
    }

    /// [`Self::wait_done`], polling the count for up to `spin` before sleeping.
    pub fn wait_done_spinning(
        &self,
        generation: u32,
        waiting_for: &[usize],
        timeout: Duration,
        spin: Duration,
    ) -> DoneOutcome {
        let h = self.header();
        let expected = waiting_for.len() as u32;
        if !spin.is_zero() {
            let until = Instant::now() + spin;
            while h.done.load(Ordering::Acquire) < expected && Instant::now() < until {
                for _ in 0..64 {
                    std::hint::spin_loop();
                }
            }
        }
        let deadline = Instant::now() + timeout;
        let all_done = || {
            waiting_for
                .iter()
                .all(|&j| self.slot(j).done_generation.load(Ordering::Acquire) == generation)
        };
        loop {
            let seen = h.done.load(Ordering::Acquire);
            let now = Instant::now();
            if (seen >= expected || now >= deadline) && all_done() {
                return DoneOutcome::AllDone;
            }
            if now >= deadline {
                let missing = waiting_for
                    .iter()
                    .copied()
                    .filter(|&j| self.slot(j).done_generation.load(Ordering::Acquire) != generation)
                    .collect();
                return DoneOutcome::Missing(missing);
            }
            // Sleeps until some support bumps `done`; the 50 ms cap notices supports whose
            // increments were eaten by a stale count.
            futex_wait(
                &h.done,
                seen,
                (deadline - now).min(Duration::from_millis(50)),
            );
            if h.done.load(Ordering::Acquire) == seen && Instant::now() < deadline && all_done() {
                return DoneOutcome::AllDone;
            }
        }
    }

    /// End the run: supports see `stop` on their next wake-up.
    pub fn stop(&self) {
        let h = self.header();
        h.stop.store(1, Ordering::Release);
        h.generation.fetch_add(1, Ordering::AcqRel);
        futex_wake(&h.generation, i32::MAX);
    }

    // ---- support side ----

    /// Sleep until the generation differs from `last` (returns it) or `timeout` passes (None).
    /// With a `spin` budget it first polls for that long: a waiter with a core of its own then
    /// skips the sleep and the wake-up (the costly part on a virtual machine).
    pub fn wait_generation_spinning(
        &self,
        last: u32,
        timeout: Duration,
        spin: Duration,
    ) -> Option<u32> {
        if !spin.is_zero() {
            let h = self.header();
            let until = Instant::now() + spin;
            loop {
                let current = h.generation.load(Ordering::Acquire);
                if current != last {
                    return Some(current);
                }
                if Instant::now() >= until {
                    break;
                }
                for _ in 0..64 {
                    std::hint::spin_loop();
                }
            }
        }
        self.wait_generation(last, timeout)
    }

    /// Sleep until the generation differs from `last` (returns it) or `timeout` passes (None).
    pub fn wait_generation(&self, last: u32, timeout: Duration) -> Option<u32> {
        let h = self.header();
        let current = h.generation.load(Ordering::Acquire);
        if current != last {
            return Some(current);
        }
        futex_wait(&h.generation, last, timeout);
        let current = h.generation.load(Ordering::Acquire);
        (current != last).then_some(current)
    }

    /// Support `id` has published everything for `generation`.
    pub fn complete(&self, id: usize, generation: u32) {
        let h = self.header();
        self.slot(id)
            .done_generation
            .store(generation, Ordering::Release);
        let done = h.done.fetch_add(1, Ordering::AcqRel) + 1;
        if done >= h.expected.load(Ordering::Acquire) {
            futex_wake(&h.done, 1);
        }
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
        Ok(b) if process_alive(b.plant_pid()) => false,
        _ => std::fs::remove_file(&path).is_ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_round_trip_between_threads() {
        let face = FaceName::new(&format!("unit-sync-{}", std::process::id())).expect("name");
        let plant = LockstepBlock::create(&face, 3, 0xABCD).expect("create");
        let workers: Vec<_> = (0..3)
            .map(|id| {
                let face = face.clone();
                std::thread::spawn(move || {
                    let block = LockstepBlock::open(&face).expect("open");
                    assert_eq!(block.fingerprint(), 0xABCD);
                    let mut last = 0;
                    let mut ticks = 0;
                    loop {
                        let Some(g) = block.wait_generation(last, Duration::from_millis(100))
                        else {
                            continue;
                        };
                        last = g;
                        if block.is_stopped() {
                            return ticks;
                        }
                        ticks += 1;
                        block.complete(id, g);
                    }
                })
            })
            .collect();
        for _ in 0..100 {
            let g = plant.begin_tick(3);
            assert_eq!(
                plant.wait_done(g, &[0, 1, 2], Duration::from_secs(10)),
                DoneOutcome::AllDone
            );
        }
        plant.stop();
        for w in workers {
            assert_eq!(w.join().expect("worker"), 100);
        }
        let path = block_path(&face);
        drop(plant);
        assert!(!path.exists(), "the owner removes the block");
    }

    #[test]
    fn a_silent_support_is_reported_missing() {
        let face = FaceName::new(&format!("unit-miss-{}", std::process::id())).expect("name");
        let plant = LockstepBlock::create(&face, 2, 1).expect("create");
        let g = plant.begin_tick(2);
        plant.complete(0, g);
        assert_eq!(
            plant.wait_done(g, &[0, 1], Duration::from_millis(30)),
            DoneOutcome::Missing(vec![1])
        );
    }

    #[test]
    fn a_held_support_id_is_refused_to_another_live_process() {
        let face = FaceName::new(&format!("unit-join-{}", std::process::id())).expect("name");
        let plant = LockstepBlock::create(&face, 2, 1).expect("create");
        plant.join(1).expect("first join");
        // Pretend pid 1 (init, always alive) holds support 0.
        plant.slot(0).pid.store(1, Ordering::Release);
        let err = plant.join(0).expect_err("held by a live process");
        assert!(err.to_string().contains("already held"), "{err}");
        assert!(plant.join(5).is_err());
    }
}
