//! The samples a link holds on the consumer's side and how a consumer's input is made from them.
//!
//! Every link has one [`LinkBuffer`]: a fixed-capacity ring of time-stamped samples, allocated once.
//! Samples must arrive in increasing time order; an out-of-order or duplicate stamp is dropped and
//! counted. At each consumer tick a [`Reader`] turns the buffer into the input's value with the link's
//! [`Resample`] policy.

use crate::plan::Resample;
use crate::runtime::io::InputState;
use crate::time::{Span, Time};

#[derive(Debug)]
pub struct LinkBuffer {
    width: usize,
    cap: usize,
    times: Vec<Time>,
    values: Vec<f64>,
    /// Index the next sample is written to.
    head: usize,
    len: usize,
    /// Samples accepted so far; the newest sample has sequence number `pushed`.
    pushed: u64,
    /// Samples refused because their stamp was not after the newest one.
    pub(crate) out_of_order: u64,
}

impl LinkBuffer {
    pub fn new(width: usize, capacity: usize) -> LinkBuffer {
        let cap = capacity.max(2);
        LinkBuffer {
            width,
            cap,
            times: vec![Time::ZERO; cap],
            values: vec![0.0; cap * width],
            head: 0,
            len: 0,
            pushed: 0,
            out_of_order: 0,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    /// Appends a sample; returns false (and counts it) when its stamp is not after the newest one.
    pub fn push(&mut self, t: Time, values: &[f64]) -> bool {
        debug_assert_eq!(values.len(), self.width);
        if self.len > 0 && t <= self.time(self.len - 1) {
            self.out_of_order += 1;
            return false;
        }
        self.times[self.head] = t;
        self.values[self.head * self.width..(self.head + 1) * self.width].copy_from_slice(values);
        self.head = (self.head + 1) % self.cap;
        self.len = (self.len + 1).min(self.cap);
        self.pushed += 1;
        true
    }

    fn slot(&self, k: usize) -> usize {
        (self.head + self.cap - self.len + k) % self.cap
    }
    /// Time of buffered sample `k` (0 = oldest).
    fn time(&self, k: usize) -> Time {
        self.times[self.slot(k)]
    }
    fn sample(&self, k: usize) -> &[f64] {
        let s = self.slot(k);
        &self.values[s * self.width..(s + 1) * self.width]
    }
    /// Sequence number of buffered sample `k`.
    fn seq(&self, k: usize) -> u64 {
        self.pushed - self.len as u64 + k as u64 + 1
    }
    /// The index of the newest buffered sample stamped at or before `t`.
    fn newest_at_or_before(&self, t: Time) -> Option<usize> {
        (0..self.len).rev().find(|&k| self.time(k) <= t)
    }
}

/// The consumer side of one link: its policy and how far it has read.
#[derive(Clone, Debug)]
pub struct Reader {
    pub policy: Resample,
    /// The producer's nominal period (used by `linear`).
    pub producer_period: Span,
    /// Sequence number of the newest sample this reader has taken into account.
    seen: u64,
    /// Samples overwritten in the ring before this reader saw them.
    pub(crate) lost: u64,
}

impl Reader {
    pub fn new(policy: Resample, producer_period: Span) -> Reader {
        Reader {
            policy,
            producer_period,
            seen: 0,
            lost: 0,
        }
    }

    /// Sets `input`'s value for the consumer tick at `t` from `buf`.
    pub fn read(&mut self, buf: &LinkBuffer, t: Time, input: &mut InputState) {
        input.window_len = 0;
        input.new_samples = 0;
        let Some(newest) = buf.newest_at_or_before(t) else {
            if self.policy == Resample::Latest && buf.len > 0 {
                self.take_latest(buf, input);
            }
            return;
        };
        let newest_seq = buf.seq(newest);
        // Index of the first sample this reader has not seen yet.
        // Only the block-taking policies need every sample; for them an overwritten one is lost.
        let first_new = match self.policy {
            Resample::Mean | Resample::Window => self.first_unseen(buf),
            _ => 0,
        };
        if newest_seq > self.seen {
            input.new_samples = (newest_seq - self.seen.max(buf.seq(0) - 1)) as usize;
        }
        match self.policy {
            Resample::Hold => set(input, buf.sample(newest), buf.time(newest)),
            Resample::Latest => {
                self.take_latest(buf, input);
                return;
            }
            Resample::Linear => self.interpolate(buf, t, newest, input),
            Resample::Mean => {
                if first_new <= newest {
                    let n = (newest + 1 - first_new) as f64;
                    input.values.fill(0.0);
                    for k in first_new..=newest {
                        for (acc, v) in input.values.iter_mut().zip(buf.sample(k)) {
                            *acc += v;
                        }
                    }
                    input.values.iter_mut().for_each(|v| *v /= n);
                    input.stamp = Some(buf.time(newest));
                }
            }
            Resample::Window => {
                let cap = input.window_times.len();
                let w = buf.width;
                // Keep the newest `cap` samples if more arrived than the block holds.
                let start = first_new.max((newest + 1).saturating_sub(cap));
                self.lost += (start - first_new.min(start)) as u64;
                for (j, k) in (start..=newest).enumerate() {
                    input.window_times[j] = buf.time(k);
                    input.window_values[j * w..(j + 1) * w].copy_from_slice(buf.sample(k));
                }
                input.window_len = if first_new <= newest {
                    newest + 1 - start
                } else {
                    0
                };
                set(input, buf.sample(newest), buf.time(newest));
            }
        }
        self.seen = self.seen.max(newest_seq);
    }

    fn take_latest(&mut self, buf: &LinkBuffer, input: &mut InputState) {
        let newest = buf.len - 1;
        let seq = buf.seq(newest);
        if seq > self.seen {
            input.new_samples = (seq - self.seen.max(buf.seq(0) - 1)) as usize;
            self.seen = seq;
        }
        set(input, buf.sample(newest), buf.time(newest));
    }

    fn first_unseen(&mut self, buf: &LinkBuffer) -> usize {
        let oldest_seq = buf.seq(0);
        if oldest_seq > self.seen + 1 {
            self.lost += oldest_seq - self.seen - 1;
            self.seen = oldest_seq - 1;
        }
        (self.seen + 1 - oldest_seq) as usize
    }

    /// `linear`: the producer signal evaluated at `t − T_p` between its bracketing samples.
    fn interpolate(&self, buf: &LinkBuffer, t: Time, newest: usize, input: &mut InputState) {
        let tau = t.saturating_sub(self.producer_period);
        let stamp = buf.time(newest);
        let Some(k) = buf.newest_at_or_before(tau) else {
            // Not enough history yet: hold the oldest sample.
            let values = buf.sample(0);
            input.values.copy_from_slice(values);
            input.stamp = Some(stamp);
            return;
        };
        if k >= newest {
            // The producer has fallen silent past τ: hold rather than extrapolate.
            set(input, buf.sample(newest), stamp);
            return;
        }
        let (t0, t1) = (buf.time(k).as_nanos(), buf.time(k + 1).as_nanos());
        let w = (tau.as_nanos() - t0) as f64 / (t1 - t0) as f64;
        for ((out, a), b) in input
            .values
            .iter_mut()
            .zip(buf.sample(k))
            .zip(buf.sample(k + 1))
        {
            *out = a + w * (b - a);
        }
        input.stamp = Some(stamp);
    }
}

fn set(input: &mut InputState, values: &[f64], stamp: Time) {
    input.values.copy_from_slice(values);
    input.stamp = Some(stamp);
}
