//! The step times a tick loop measures, kept in a buffer in the order measured and folded into the
//! components' histograms after a pass, in batches.
//!
//! A component's histogram is 2.4 KiB of its own; with thousands of components they do not stay in
//! cache, and recording into one from inside a step waits on its memory before the next step can go
//! on. Appending to one buffer touches memory the loop has just used; the fold then increments
//! thousands of counters that do not depend on each other, whose misses the CPU overlaps.

use super::About;

/// Samples kept before a pass ends with a fold.
const BATCH: usize = 1024;

/// One measured step: the node (its index in the partition) and how long it took.
#[derive(Clone, Copy, Debug)]
struct Sample {
    node: u32,
    ns: u64,
}

#[derive(Debug, Default)]
pub(crate) struct StepTimes {
    samples: Vec<Sample>,
}

impl StepTimes {
    /// Room for a batch and one pass over `nodes` nodes (a pass times each node at most once), so
    /// that recording never allocates.
    pub(crate) fn with_room_for(nodes: usize) -> StepTimes {
        StepTimes {
            samples: Vec::with_capacity(BATCH + nodes),
        }
    }

    /// Keeps the step time `ns` of node `node`.
    #[inline]
    pub(crate) fn push(&mut self, node: usize, ns: u64) {
        debug_assert!(
            self.samples.len() < self.samples.capacity(),
            "folded every pass"
        );
        self.samples.push(Sample {
            node: node as u32,
            ns,
        });
    }

    /// After a pass: folds the samples into the histograms once a batch has gathered.
    #[inline]
    pub(crate) fn pass_done(&mut self, abouts: &mut [About]) {
        if self.samples.len() >= BATCH {
            self.fold(abouts);
        }
    }

    /// Records every kept sample in its node's histogram, and empties the buffer.
    #[inline(never)]
    pub(crate) fn fold(&mut self, abouts: &mut [About]) {
        for s in self.samples.drain(..) {
            abouts[s.node as usize].stats.record_step(s.ns);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_reaches_its_nodes_histogram_in_batches_and_at_the_end() {
        let mut abouts: Vec<About> = (0..3)
            .map(|i| About::new(format!("c{i}"), "test".into()))
            .collect();
        for a in &mut abouts {
            a.stats.step_ns = Some(Box::default());
        }
        let count = |abouts: &[About], k: usize| abouts[k].stats.step_ns.as_ref().unwrap().count();
        let mut times = StepTimes::with_room_for(3);
        let capacity = times.samples.capacity();
        for pass in 0..BATCH {
            for k in 0..3 {
                if (pass + k).is_multiple_of(2) {
                    times.push(k, 10 + k as u64);
                }
            }
            times.pass_done(&mut abouts);
        }
        // Some were folded along the way, the rest when the loop ends.
        assert!(count(&abouts, 0) > 0 && times.samples.len() < BATCH);
        times.fold(&mut abouts);
        let timed = |k: usize| (0..BATCH).filter(|p| (p + k).is_multiple_of(2)).count() as u64;
        for k in 0..3 {
            assert_eq!(count(&abouts, k), timed(k), "node {k}");
        }
        assert_eq!(count(&abouts, 1), BATCH as u64 / 2);
        assert_eq!(abouts[2].stats.step_ns.as_ref().unwrap().max(), 12);
        assert_eq!(times.samples.capacity(), capacity, "never grew");
    }
}
