//! Per-component run statistics, recorded without allocating.

use crate::stats::Histogram;

#[derive(Clone, Debug, Default)]
pub struct NodeStats {
    /// Measured step times: every step in wall clock, a random sample of them in sim clock. Made
    /// when the partition starts, after every component is built, so that the components' own memory
    /// lies close together rather than between histograms; boxed, so that the nodes a tick loop walks
    /// stay small.
    pub step_ns: Option<Box<Histogram>>,
    /// Wall clock only (made when a wall-clock run starts): how late each step started after its
    /// scheduled instant.
    pub lateness_ns: Option<Box<Histogram>>,
    /// Wall clock only: steps that finished after the component's next tick was due.
    pub overruns: u64,
    /// Output samples refused because a value was NaN/infinite (or a bool port held neither 0 nor 1).
    pub rejected: u64,
}

impl NodeStats {
    pub(crate) fn record_step(&mut self, ns: u64) {
        if let Some(h) = self.step_ns.as_deref_mut() {
            h.record(ns);
        }
    }
}
