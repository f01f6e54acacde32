//! The progress line of a long run, on standard error when it is a terminal.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use myoflow_engine::runtime::Progress;
use myoflow_engine::{Span, Time};

/// No line for runs shorter than this.
const QUIET_FOR: Duration = Duration::from_secs(2);
/// How often the line is redrawn.
const EVERY: Duration = Duration::from_millis(250);

/// A progress line being drawn; cleared when dropped.
pub struct ProgressLine {
    done: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ProgressLine {
    /// Starts drawing `progress` against `end` (None: no end) when standard error is a terminal
    /// and `enabled`; otherwise draws nothing.
    /// With `wall`, the line also gives the largest lateness so far.
    pub fn start(progress: Progress, end: Option<Span>, wall: bool, enabled: bool) -> ProgressLine {
        let done = Arc::new(AtomicBool::new(false));
        let thread = (enabled && std::io::stderr().is_terminal()).then(|| {
            let done = done.clone();
            std::thread::spawn(move || draw(&progress, end, wall, &done))
        });
        ProgressLine { done, thread }
    }
}

impl Drop for ProgressLine {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn draw(progress: &Progress, end: Option<Span>, wall: bool, done: &AtomicBool) {
    let started = Instant::now();
    let mut drawn = false;
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep(EVERY);
        if started.elapsed() < QUIET_FOR {
            continue;
        }
        let mut line = line(progress.reached(), end, started.elapsed());
        if wall {
            let late = progress.max_lateness().as_secs_f64() * 1e3;
            line += &format!(", max lateness so far {late:.2} ms");
        }
        let _ = write!(std::io::stderr(), "\r{line}\x1b[K");
        drawn = true;
    }
    if drawn {
        let _ = write!(std::io::stderr(), "\r\x1b[K");
    }
}

/// `12.3 / 77.0 s graph time (16 %), 4.1 s wall, 3.0x real time`.
pub fn line(reached: Time, end: Option<Span>, wall: Duration) -> String {
    let t = reached.as_secs_f64();
    let w = wall.as_secs_f64();
    let pace = format!("{:.1} s wall, {:.1}x real time", w, t / w.max(1e-9));
    match end {
        Some(end) => {
            let e = end.as_secs_f64();
            format!(
                "{t:.1} / {e:.1} s graph time ({:.0} %), {pace}",
                100.0 * t / e.max(1e-9)
            )
        }
        None => format!("{t:.1} s graph time, {pace}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_says_how_far_against_the_end_and_how_fast() {
        let l = line(
            Time::from_secs_f64(12.3),
            Some(Span::from_millis(77_000)),
            Duration::from_millis(4100),
        );
        assert_eq!(
            l,
            "12.3 / 77.0 s graph time (16 %), 4.1 s wall, 3.0x real time"
        );
        let open = line(Time::from_secs_f64(5.0), None, Duration::from_secs(5));
        assert_eq!(open, "5.0 s graph time, 5.0 s wall, 1.0x real time");
    }
}
