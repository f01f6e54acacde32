//! Real-time scheduling of the scheduler threads (Linux): SCHED_FIFO at a chosen priority, each
//! thread pinned to its own CPU, memory locked, and a wall-clock wait that sleeps to an absolute
//! deadline instead of spinning.
//!
//! Why the wait must sleep: a SCHED_FIFO thread that spins the end of every period holds its CPU
//! the whole time, so the kernel's real-time throttling (`/proc/sys/kernel/sched_rt_runtime_us`,
//! 950 000 of every 1 000 000 µs by default) takes the CPU away for ≈ 50 ms each second — far worse
//! lateness than without real-time scheduling. `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`
//! wakes a SCHED_FIFO thread within tens of microseconds, so it need not spin.

use std::time::Instant;

/// How `myoflow run --realtime` runs the scheduler threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Realtime {
    /// SCHED_FIFO priority, 1 (lowest) to 99.
    pub priority: i32,
    /// Pin scheduler thread k to CPU k mod the CPUs available.
    pub pin: bool,
}

/// Why real-time scheduling could not be had.
fn not_permitted(what: &str, e: std::io::Error) -> String {
    format!(
        "cannot {what}: {e}; real-time scheduling needs root, CAP_SYS_NICE (and CAP_IPC_LOCK), or \
         `rtprio`/`memlock` limits for your user in /etc/security/limits.conf; run without --realtime"
    )
}

/// Makes the calling thread (scheduler thread `index`) a SCHED_FIFO thread, pinned when asked.
#[cfg(target_os = "linux")]
pub(crate) fn enter(rt: &Realtime, index: usize) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: rt.priority,
    };
    // SAFETY: `pthread_self` is the calling thread; `param` is a valid sched_param.
    let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if r != 0 {
        let e = std::io::Error::from_raw_os_error(r);
        return Err(not_permitted(
            &format!(
                "run the scheduler thread with SCHED_FIFO priority {}",
                rt.priority
            ),
            e,
        ));
    }
    if rt.pin {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let cpu = index % cpus;
        // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET stays inside it (cpu < CPU_SETSIZE
        // for any machine `available_parallelism` reports); sched_setaffinity(0) is this thread.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(not_permitted(
                    &format!("pin the scheduler thread to CPU {cpu}"),
                    std::io::Error::last_os_error(),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(not(target_os = "linux"))]
pub(crate) fn enter(_rt: &Realtime, _index: usize) -> Result<(), String> {
    Err("--realtime is only available on Linux".into())
}

/// Locks the process's memory (current and future pages), so no page fault stalls a tick.
#[cfg(target_os = "linux")]
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(not_permitted(
            "lock the process's memory",
            std::io::Error::last_os_error(),
        ));
    }
    Ok(())
}

#[cfg(not(target_os = "linux"))]
pub fn lock_memory() -> Result<(), String> {
    Err("--realtime is only available on Linux".into())
}

/// Sleeps until `target` (an instant of the monotonic clock) with an absolute-time
/// `clock_nanosleep`, so neither the time spent computing the sleep nor a signal makes it drift.
#[cfg(target_os = "linux")]
pub(crate) fn sleep_until(target: Instant) {
    let left = target.saturating_duration_since(Instant::now());
    if left.is_zero() {
        return;
    }
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec to write; CLOCK_MONOTONIC is the clock `Instant` reads.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let nanos = ts.tv_nsec as u128 + left.as_nanos();
    ts.tv_sec += (nanos / 1_000_000_000) as libc::time_t;
    ts.tv_nsec = (nanos % 1_000_000_000) as libc::c_long;
    loop {
        // SAFETY: an absolute sleep on CLOCK_MONOTONIC to the valid `ts`, no remainder wanted.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            return;
        }
    }
}

#[cfg(not(target_os = "linux"))]
pub(crate) fn sleep_until(target: Instant) {
    std::thread::sleep(target.saturating_duration_since(Instant::now()));
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_absolute_sleep_never_wakes_early() {
        for ms in [0u64, 1, 3] {
            let target = Instant::now() + Duration::from_millis(ms);
            sleep_until(target);
            assert!(Instant::now() >= target);
        }
    }
}
