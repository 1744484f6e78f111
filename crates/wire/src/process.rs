//! The few process-level system calls the runtime needs, kept beside the lockstep block so that
//! all of longwall's `unsafe` lives in this crate.

/// Whether a process with this pid exists.
pub fn alive(pid: u32) -> bool {
    if pid == 0 {
        return false;
    }
    // SAFETY: kill with signal 0 only checks for existence and permission; it sends nothing.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Send `signal` (e.g. `libc::SIGTERM`) to `pid`.
pub fn send_signal(pid: u32, signal: libc::c_int) -> std::io::Result<()> {
    // SAFETY: kill(2) has no memory effects; a wrong pid is reported as an error.
    if unsafe { libc::kill(pid as libc::pid_t, signal) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

pub use libc::{SIGINT, SIGKILL, SIGTERM};

/// iceoryx2 holds a few descriptors per port; past the soft limit it only logs and some
/// supports silently get no data, so every process raises its limit to the hard one.
pub fn raise_fd_limit() -> std::io::Result<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit with a valid, initialised rlimit owned by this frame.
    if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    if limit.rlim_cur < limit.rlim_max {
        limit.rlim_cur = limit.rlim_max;
        // SAFETY: as above.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &limit) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(limit.rlim_cur)
}

/// Put this process under SCHED_BATCH: the kernel then never lets it preempt a running task
/// when it wakes up. A support woken by the plant's broadcast would otherwise preempt the plant
/// in the middle of its wake-up loop, serialising the tick.
pub fn set_batch_scheduling() -> std::io::Result<()> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: sched_setscheduler on this process (pid 0) with a valid sched_param for
    // SCHED_BATCH (priority must be 0).
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_BATCH, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// CLOCK_MONOTONIC in nanoseconds: one clock for every process of the machine, so a benchmark
/// can carry a send time to another process.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Ask the kernel to send this process SIGTERM when its parent dies, so the children of a
/// `longwall run` that was itself killed do not live on as orphans. Returns false if the parent
/// is already gone.
pub fn terminate_with_parent() -> std::io::Result<bool> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) takes a signal number and touches no memory of ours.
    if unsafe {
        libc::prctl(
            libc::PR_SET_PDEATHSIG,
            libc::SIGTERM as libc::c_ulong,
            0,
            0,
            0,
        )
    } != 0
    {
        return Err(std::io::Error::last_os_error());
    }
    // The parent may have died before the prctl: then we were re-parented already.
    // SAFETY: getppid has no failure modes and no memory effects.
    Ok(unsafe { libc::getppid() } != 1)
}
