//! One component as its scheduler thread runs it: what every tick needs ([`Node`], kept small: the
//! tick loop walks thousands of them) and what only reports, logs and errors need ([`About`]).

use std::ops::Range;
use std::time::Instant;

use crate::component::guard::panic_message;
use crate::component::{Component, StepContext};
use crate::runtime::clock::WallClock;
use crate::runtime::error::RunError;
use crate::runtime::stats::NodeStats;
use crate::time::{Rate, TickClock, Time};

use super::signals::{slot32, Signals};
use super::step_times::StepTimes;

/// In simulated time, step times are measured on one tick in this many, on average.
pub(crate) const SIM_TIMING_MEAN_GAP: u64 = 64;

/// What a tick of one component needs.
pub(crate) struct Node {
    pub component: Box<dyn Component>,
    /// The next tick to run and its time.
    pub clock: TickClock,
    /// Where its inputs (their states and feeds) lie in the partition's signals.
    inputs: Slots,
    /// Where its outputs (their states and routes) lie in the partition's signals.
    outputs: Slots,
    /// Simulated time: the next tick whose step time is measured.
    next_timed: u64,
    /// Whether an input is fed from a ring (only those need reading before a step; a direct input
    /// has been written by its producer already).
    pub reads_rings: bool,
    /// Picks the ticks timed in simulated time (a hash of the component's id).
    timing_seed: u32,
}

/// What only reports, logs and errors need of a component, beside its [`Node`].
pub(crate) struct About {
    pub id: String,
    pub kind: String,
    pub stats: NodeStats,
    /// The tick it started at (0, or where a host joining a run under way joined).
    pub first_tick: u64,
}

/// A range of a partition's port slots.
#[derive(Clone, Copy, Debug)]
struct Slots {
    start: u32,
    end: u32,
}

impl Slots {
    fn new(r: Range<usize>) -> Slots {
        Slots {
            start: slot32(r.start),
            end: slot32(r.end),
        }
    }
    fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }
}

impl Node {
    pub(crate) fn new(
        id: &str,
        component: Box<dyn Component>,
        rate: Rate,
        inputs: Range<usize>,
        outputs: Range<usize>,
    ) -> Node {
        Node {
            component,
            clock: TickClock::new(rate),
            inputs: Slots::new(inputs),
            outputs: Slots::new(outputs),
            next_timed: 0,
            reads_rings: false,
            timing_seed: timing_seed(id),
        }
    }

    /// How many steps it has run: a step that returns moves its clock on.
    pub(crate) fn steps(&self, about: &About) -> u64 {
        self.clock.tick() - about.first_tick
    }

    /// Its inputs' slots in the partition's signals.
    pub(crate) fn inputs(&self) -> Range<usize> {
        self.inputs.range()
    }

    /// Its outputs' slots in the partition's signals.
    pub(crate) fn outputs(&self) -> Range<usize> {
        self.outputs.range()
    }

    /// Runs the component's step, caught and (when measured) timed into `times` as node `k`; in wall
    /// clock returns when it finished.
    ///
    /// Step time comes from the TSC (a few ns per read); the wall clock's own time only where lateness
    /// needs it. Wall clock times every step (lateness and overruns need it). Sim clock times a random
    /// sample of the ticks, one in [`SIM_TIMING_MEAN_GAP`] on average and the first always, so that
    /// timing (two TSC reads and a sample kept) does not dominate the cost of small steps.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step<const WALL: bool>(
        &mut self,
        k: usize,
        about: &mut About,
        signals: &mut Signals,
        now: Time,
        clock: WallClock,
        timer: &quanta::Clock,
        times: &mut StepTimes,
    ) -> Result<Option<Instant>, RunError> {
        let started = WALL.then(Instant::now);
        if let (Some(started), Some(lateness)) = (started, &mut about.stats.lateness_ns) {
            lateness.record(clock.lateness_ns(now, started));
        }
        let tick = self.clock.tick();
        let timed = WALL || tick == self.next_timed;
        let mut ctx = StepContext {
            clock: &self.clock,
            inputs: &signals.inputs[self.inputs.range()],
            input_values: &signals.input_values,
            outputs: &mut signals.outputs[self.outputs.range()],
            output_values: &mut signals.output_values,
        };
        let t0 = if timed { timer.raw() } else { 0 };
        let result = self.component.step(&mut ctx);
        let mut finished = None;
        if timed {
            let ns = timer.delta_as_nanos(t0, timer.raw());
            times.push(k, ns);
            finished = started.map(|s| s + std::time::Duration::from_nanos(ns));
            self.next_timed = next_timed(self.timing_seed, tick);
        }
        match result {
            Ok(()) => Ok(finished),
            Err(source) => Err(about.step_failed(now, source)),
        }
    }
}

impl About {
    pub(crate) fn new(id: String, kind: String) -> About {
        About {
            id,
            kind,
            stats: NodeStats::default(),
            first_tick: 0,
        }
    }

    pub(crate) fn panicked(&self, at: Time, payload: &(dyn std::any::Any + Send)) -> RunError {
        RunError::Panicked {
            component: self.id.clone(),
            kind: self.kind.clone(),
            at,
            message: panic_message(payload),
        }
    }

    #[cold]
    fn step_failed(&self, at: Time, source: crate::ComponentError) -> RunError {
        RunError::Step {
            component: self.id.clone(),
            kind: self.kind.clone(),
            at,
            source,
        }
    }
}

/// The tick after `tick` whose step time is measured: 1 to 2·[`SIM_TIMING_MEAN_GAP`] − 1 ticks
/// later, uniformly (so one tick in [`SIM_TIMING_MEAN_GAP`] on average). The gap is a hash of the
/// component's seed and the tick: the same ticks are timed run after run, and the sample does not
/// lock onto a component's own period, as every k-th tick would.
fn next_timed(seed: u32, tick: u64) -> u64 {
    tick + 1 + splitmix64((u64::from(seed) << 32) ^ tick) % (2 * SIM_TIMING_MEAN_GAP - 1)
}

/// The seed that picks a component's timed ticks: FNV-1a of its id, folded to 32 bits (so that it
/// fits beside the rest of the node).
fn timing_seed(id: &str) -> u32 {
    let h = fnv1a(id.as_bytes());
    (h ^ (h >> 32)) as u32
}

/// SplitMix64's output function: a well-mixed 64-bit hash of `x`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a of `bytes` (a component's id, to seed which ticks are timed).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_node_is_what_the_overhead_notes_say() {
        // docs/engine_overhead.md counts the bytes a step reads; a node is 104 of them.
        assert_eq!(std::mem::size_of::<Node>(), 104);
    }

    #[test]
    fn the_timed_ticks_are_one_in_the_mean_gap_and_never_periodic() {
        let seed = timing_seed("g0");
        let mut timed = vec![0u64];
        while *timed.last().unwrap() < 1_000_000 {
            timed.push(next_timed(seed, *timed.last().unwrap()));
        }
        let gaps: Vec<u64> = timed.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps
            .iter()
            .all(|&g| (1..2 * SIM_TIMING_MEAN_GAP).contains(&g)));
        let mean = gaps.iter().sum::<u64>() as f64 / gaps.len() as f64;
        assert!((mean - SIM_TIMING_MEAN_GAP as f64).abs() < 1.0, "{mean}");
        // Every residue of a period a component might have (here 8) is sampled about equally.
        let mut by_residue = [0usize; 8];
        for t in &timed {
            by_residue[(t % 8) as usize] += 1;
        }
        let expected = timed.len() as f64 / 8.0;
        assert!(
            by_residue
                .iter()
                .all(|&c| (c as f64 - expected).abs() < 0.1 * expected),
            "{by_residue:?}"
        );
    }

    #[test]
    fn two_components_are_timed_on_different_ticks() {
        let ticks = |id: &str| {
            let seed = timing_seed(id);
            let mut t = vec![0u64];
            while *t.last().unwrap() < 100_000 {
                t.push(next_timed(seed, *t.last().unwrap()));
            }
            t
        };
        let (a, b) = (ticks("g0"), ticks("g1"));
        let common = a.iter().filter(|t| b.binary_search(t).is_ok()).count();
        assert!(common < a.len() / 10, "{common} of {}", a.len());
    }
}
