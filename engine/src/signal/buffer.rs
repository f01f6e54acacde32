//! The samples a link holds on the consumer's side: a fixed-capacity ring of time-stamped samples,
//! allocated once. Samples must arrive in increasing time order; an out-of-order or duplicate stamp is
//! dropped and counted.

use crate::time::Time;

#[derive(Debug)]
pub struct LinkBuffer {
    pub(crate) width: usize,
    cap: usize,
    times: Vec<Time>,
    values: Vec<f64>,
    /// Index the next sample is written to.
    head: usize,
    pub(crate) len: usize,
    /// Samples accepted so far; the newest sample has sequence number `pushed`.
    pushed: u64,
    /// Samples refused because their stamp was not after the newest one.
    pub(crate) out_of_order: u64,
    /// The stamp of the newest sample (meaningful once `len > 0`).
    newest_time: Time,
}

impl LinkBuffer {
    pub fn new(width: usize, capacity: usize) -> LinkBuffer {
        // A power of two, so ring positions are a mask rather than a division.
        let cap = capacity.max(2).next_power_of_two();
        LinkBuffer {
            width,
            cap,
            times: vec![Time::ZERO; cap],
            values: vec![0.0; cap * width],
            head: 0,
            len: 0,
            pushed: 0,
            out_of_order: 0,
            newest_time: Time::ZERO,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    /// Appends a sample; returns false (and counts it) when its stamp is not after the newest one.
    #[inline]
    pub fn push(&mut self, t: Time, values: &[f64]) -> bool {
        debug_assert_eq!(values.len(), self.width);
        if self.len > 0 && t <= self.newest_time {
            self.out_of_order += 1;
            return false;
        }
        let head = self.head;
        self.times[head] = t;
        super::copy_values(
            &mut self.values[head * self.width..(head + 1) * self.width],
            values,
        );
        self.head = (head + 1) & (self.cap - 1);
        if self.len < self.cap {
            self.len += 1;
        }
        self.pushed += 1;
        self.newest_time = t;
        true
    }

    #[inline]
    fn slot(&self, k: usize) -> usize {
        (self.head + self.cap - self.len + k) & (self.cap - 1)
    }
    /// Time of buffered sample `k` (0 = oldest).
    #[inline]
    pub(crate) fn time(&self, k: usize) -> Time {
        self.times[self.slot(k)]
    }
    #[inline]
    pub(crate) fn sample(&self, k: usize) -> &[f64] {
        let s = self.slot(k);
        &self.values[s * self.width..(s + 1) * self.width]
    }
    /// Sequence number of buffered sample `k`.
    #[inline]
    pub(crate) fn seq(&self, k: usize) -> u64 {
        self.pushed - self.len as u64 + k as u64 + 1
    }
    /// The index of the newest buffered sample stamped at or before `t` (usually the newest of all,
    /// which is checked first).
    #[inline]
    pub(crate) fn newest_at_or_before(&self, t: Time) -> Option<usize> {
        let last = self.len.checked_sub(1)?;
        if self.newest_time <= t {
            return Some(last);
        }
        (0..last).rev().find(|&k| self.time(k) <= t)
    }
}
