//! Clocks: simulated time (as fast as possible) or the wall clock (real time on the monotonic clock).

use std::time::{Duration, Instant};

use crate::time::Time;

/// How a run advances through the graph timeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockMode {
    /// As fast as possible and deterministic: same graph and seed, bit-identical outputs.
    Sim,
    /// Real time: each instant starts when the monotonic clock reaches it.
    Wall,
}

impl std::str::FromStr for ClockMode {
    type Err = String;
    fn from_str(s: &str) -> Result<ClockMode, String> {
        match s {
            "sim" => Ok(ClockMode::Sim),
            "wall" => Ok(ClockMode::Wall),
            _ => Err(format!("unknown clock `{s}`; use `sim` or `wall`")),
        }
    }
}

/// Below this much remaining time the wait spins instead of sleeping (the OS wakes a sleeper late by
/// tens of microseconds).
const SPIN: Duration = Duration::from_micros(150);

/// The wall clock's origin and its sleep-then-spin wait.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
}

impl WallClock {
    pub fn starting_now() -> WallClock {
        WallClock {
            origin: Instant::now(),
        }
    }
    pub fn starting_at(origin: Instant) -> WallClock {
        WallClock { origin }
    }
    pub fn instant_of(&self, t: Time) -> Instant {
        self.origin + Duration::from_nanos(t.as_nanos())
    }
    /// Blocks until timeline instant `t`: sleeps until just before it, then spins.
    pub fn wait_until(&self, t: Time) {
        let target = self.instant_of(t);
        loop {
            let now = Instant::now();
            if now >= target {
                return;
            }
            let left = target - now;
            if left > SPIN {
                std::thread::sleep(left - SPIN);
            } else {
                std::hint::spin_loop();
            }
        }
    }
    /// How late `now` is relative to instant `t`, in nanoseconds (0 when early).
    pub fn lateness_ns(&self, t: Time, now: Instant) -> u64 {
        now.saturating_duration_since(self.instant_of(t)).as_nanos() as u64
    }
}
