//! The wall clock: real time on the monotonic clock, and the sleep-then-spin wait for an instant.

use std::time::{Duration, Instant};

use crate::time::Time;

/// The wait sleeps until `margin` before the instant, then spins. The margin adapts to how late this
/// machine wakes sleepers (tens of microseconds on a busy host, up to a millisecond on an idle virtual
/// machine whose vCPU halts), but never below this.
const MIN_MARGIN: Duration = Duration::from_micros(150);
/// The margin starts here and never exceeds it: a thread whose ticks are closer than this apart (a 1 kHz
/// loop) spins between them and keeps a core busy, as real-time control loops do; slower threads learn
/// the real overshoot from their first sleep and sleep most of their period.
const MAX_MARGIN: Duration = Duration::from_millis(2);

/// The wall clock's origin and its sleep-then-spin wait.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
    /// How long before an instant the wait stops sleeping and starts to spin.
    margin: Duration,
    /// The largest recent sleep overshoot, decaying by 1/64 per sleep.
    peak_overshoot: Duration,
    /// Sleep to each instant, never spin (real-time scheduling: see [`super::realtime`]).
    pub(crate) sleep_only: bool,
}

impl WallClock {
    pub fn starting_now() -> WallClock {
        WallClock::starting_at(Instant::now())
    }
    pub fn starting_at(origin: Instant) -> WallClock {
        WallClock {
            origin,
            margin: MAX_MARGIN,
            peak_overshoot: Duration::ZERO,
            sleep_only: false,
        }
    }
    pub fn instant_of(&self, t: Time) -> Instant {
        self.origin + Duration::from_nanos(t.as_nanos())
    }
    /// Blocks until timeline instant `t`: sleeps until `margin` before it, then spins. Every sleep
    /// measures how late the OS woke it and widens the margin to 1.5 × the recent peak + 50 µs.
    pub fn wait_until(&mut self, t: Time) {
        let target = self.instant_of(t);
        if self.sleep_only {
            super::realtime::sleep_until(target);
            return;
        }
        loop {
            let now = Instant::now();
            if now >= target {
                return;
            }
            let left = target - now;
            if left > self.margin {
                let want = left - self.margin;
                std::thread::sleep(want);
                let overshoot = now.elapsed().saturating_sub(want);
                let decayed = self.peak_overshoot - self.peak_overshoot / 64;
                self.peak_overshoot = overshoot.max(decayed);
                let margin = self.peak_overshoot * 3 / 2 + Duration::from_micros(50);
                self.margin = margin.clamp(MIN_MARGIN, MAX_MARGIN);
            } else {
                std::hint::spin_loop();
            }
        }
    }
    /// The current spin margin.
    #[cfg(test)]
    pub fn margin(&self) -> Duration {
        self.margin
    }
    /// How late `now` is relative to instant `t`, in nanoseconds (0 when early).
    pub fn lateness_ns(&self, t: Time, now: Instant) -> u64 {
        now.saturating_duration_since(self.instant_of(t)).as_nanos() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wait_never_returns_early_and_its_margin_stays_in_bounds() {
        let mut clock = WallClock::starting_now();
        for k in 1..=20u64 {
            let t = Time(k * 1_000_000);
            clock.wait_until(t);
            assert!(Instant::now() >= clock.instant_of(t));
            assert!(clock.margin() >= MIN_MARGIN && clock.margin() <= MAX_MARGIN);
        }
    }
}
