//! How a consumer's input is made from its link's buffer: at each consumer tick a [`Reader`] turns the
//! [`LinkBuffer`] into the input's value with the link's [`Resample`] policy (the policies' arithmetic).

use super::buffer::LinkBuffer;
use super::policy::Resample;
use super::state::{Block, InputState};
use crate::time::{Span, Time};

/// The consumer side of one link: its policy and how far it has read.
#[derive(Clone, Debug)]
pub(crate) struct Reader {
    pub(crate) policy: Resample,
    /// The producer's nominal period (used by `linear`).
    pub(crate) producer_period: Span,
    /// Sequence number of the newest sample this reader has taken into account.
    seen: u64,
    /// Samples overwritten in the ring before this reader saw them.
    pub(crate) lost: u64,
}

impl Reader {
    pub(crate) fn new(policy: Resample, producer_period: Span) -> Reader {
        Reader {
            policy,
            producer_period,
            seen: 0,
            lost: 0,
        }
    }

    /// Sets `input`'s value (`values`, its channels) for the consumer tick at `t` from `buf`.
    #[inline]
    pub(crate) fn read(
        &mut self,
        buf: &LinkBuffer,
        t: Time,
        input: &mut InputState,
        values: &mut [f64],
    ) {
        if self.policy == Resample::Hold {
            return self.hold(buf, t, input, values);
        }
        if let Some(block) = input.window.as_deref_mut() {
            block.len = 0;
        }
        input.new_samples = 0;
        let Some(newest) = buf.newest_at_or_before(t) else {
            if self.policy == Resample::Latest && buf.len > 0 {
                self.take_latest(buf, input, values);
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
            input.new_samples = new_count(newest_seq, self.seen, buf);
        }
        match self.policy {
            Resample::Hold => set(input, values, buf.sample(newest), buf.time(newest)),
            Resample::Latest => {
                self.take_latest(buf, input, values);
                return;
            }
            Resample::Linear => self.interpolate(buf, t, newest, input, values),
            Resample::Mean => {
                if first_new <= newest {
                    let n = (newest + 1 - first_new) as f64;
                    values.fill(0.0);
                    for k in first_new..=newest {
                        for (acc, v) in values.iter_mut().zip(buf.sample(k)) {
                            *acc += v;
                        }
                    }
                    values.iter_mut().for_each(|v| *v /= n);
                    input.set_stamp(buf.time(newest));
                }
            }
            Resample::Window => {
                if let Some(block) = input.window.as_deref_mut() {
                    self.lost += take_block(block, buf, first_new, newest);
                }
                set(input, values, buf.sample(newest), buf.time(newest));
            }
        }
        self.seen = self.seen.max(newest_seq);
    }

    /// `hold`, the most common policy, on its own path: the newest sample at or before `t`, copied
    /// only when it is not the one the input already holds.
    #[inline]
    fn hold(&mut self, buf: &LinkBuffer, t: Time, input: &mut InputState, values: &mut [f64]) {
        input.new_samples = 0;
        let Some(newest) = buf.newest_at_or_before(t) else {
            return;
        };
        let newest_seq = buf.seq(newest);
        if newest_seq > self.seen {
            input.new_samples = new_count(newest_seq, self.seen, buf);
            self.seen = newest_seq;
            set(input, values, buf.sample(newest), buf.time(newest));
        }
    }

    fn take_latest(&mut self, buf: &LinkBuffer, input: &mut InputState, values: &mut [f64]) {
        let newest = buf.len - 1;
        let seq = buf.seq(newest);
        if seq > self.seen {
            input.new_samples = new_count(seq, self.seen, buf);
            self.seen = seq;
        }
        set(input, values, buf.sample(newest), buf.time(newest));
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
    fn interpolate(
        &self,
        buf: &LinkBuffer,
        t: Time,
        newest: usize,
        input: &mut InputState,
        values: &mut [f64],
    ) {
        let tau = t.saturating_sub(self.producer_period);
        let stamp = buf.time(newest);
        let Some(k) = buf.newest_at_or_before(tau) else {
            // Not enough history yet: hold the oldest sample.
            values.copy_from_slice(buf.sample(0));
            input.set_stamp(stamp);
            return;
        };
        if k >= newest {
            // The producer has fallen silent past τ: hold rather than extrapolate.
            set(input, values, buf.sample(newest), stamp);
            return;
        }
        let (t0, t1) = (buf.time(k).as_nanos(), buf.time(k + 1).as_nanos());
        let w = (tau.as_nanos() - t0) as f64 / (t1 - t0) as f64;
        for ((out, a), b) in values.iter_mut().zip(buf.sample(k)).zip(buf.sample(k + 1)) {
            *out = a + w * (b - a);
        }
        input.set_stamp(stamp);
    }
}

/// Fills `block` with samples `first_new..=newest` of `buf`, the newest that fit if more arrived than
/// it holds; how many did not fit.
fn take_block(block: &mut Block, buf: &LinkBuffer, first_new: usize, newest: usize) -> u64 {
    let cap = block.times.len();
    let w = buf.width;
    let start = first_new.max((newest + 1).saturating_sub(cap));
    for (j, k) in (start..=newest).enumerate() {
        block.times[j] = buf.time(k);
        block.values[j * w..(j + 1) * w].copy_from_slice(buf.sample(k));
    }
    block.len = if first_new <= newest {
        newest + 1 - start
    } else {
        0
    };
    (start - first_new.min(start)) as u64
}

/// How many samples up to sequence number `newest_seq` a reader that has seen up to `seen` has not
/// seen, of those `buf` still holds.
#[inline]
fn new_count(newest_seq: u64, seen: u64, buf: &LinkBuffer) -> u32 {
    u32::try_from(newest_seq - seen.max(buf.seq(0) - 1)).unwrap_or(u32::MAX)
}

#[inline]
fn set(input: &mut InputState, dst: &mut [f64], values: &[f64], stamp: Time) {
    super::copy_values(dst, values);
    input.set_stamp(stamp);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::port::{ElemType, InputMode, InputSpec, PortType};

    const MS: u64 = 1_000_000;

    /// An input of one channel; with a block of `window` samples when `window` is above 1.
    fn input(window: usize) -> InputState {
        let spec = InputSpec {
            name: "in".into(),
            ty: PortType {
                elem: ElemType::F64,
                width: 1,
            },
            required: true,
            mode: if window > 1 {
                InputMode::Window
            } else {
                InputMode::Value
            },
            doc: String::new(),
        };
        InputState::new(&spec, None, window, 0)
    }

    /// Reads at each consumer time in `at_ms`, pushing producer samples `(t_ms, value)` as their time comes.
    fn run(policy: Resample, period_ms: u64, samples: &[(u64, f64)], at_ms: &[f64]) -> Vec<f64> {
        let mut buf = LinkBuffer::new(1, 16);
        let mut reader = Reader::new(policy, Span(period_ms * MS));
        let mut inp = input(1);
        let mut inp_values = vec![0.0; 1];
        let mut next = 0;
        at_ms
            .iter()
            .map(|&t| {
                let now = Time((t * MS as f64) as u64);
                while next < samples.len() && Time(samples[next].0 * MS) <= now {
                    buf.push(Time(samples[next].0 * MS), &[samples[next].1]);
                    next += 1;
                }
                reader.read(&buf, now, &mut inp, &mut inp_values);
                inp_values[0]
            })
            .collect()
    }

    /// A 250 Hz producer: 0, 10, 20, 30 at 0, 4, 8, 12 ms.
    const P250: [(u64, f64); 4] = [(0, 0.0), (4, 10.0), (8, 20.0), (12, 30.0)];

    #[test]
    fn hold_keeps_the_newest_sample_at_or_before_the_tick() {
        let got = run(
            Resample::Hold,
            4,
            &P250,
            &[0.0, 1.0, 3.0, 4.0, 7.0, 8.0, 13.0],
        );
        assert_eq!(got, vec![0.0, 0.0, 0.0, 10.0, 10.0, 20.0, 30.0]);
    }

    #[test]
    fn linear_interpolates_one_producer_period_late() {
        // At t the value is the producer signal at t − 4 ms: 10 ms → 6 ms → halfway between 10 and 20.
        let got = run(
            Resample::Linear,
            4,
            &P250,
            &[0.0, 2.0, 4.0, 5.0, 10.0, 11.0, 12.0],
        );
        assert_eq!(got, vec![0.0, 0.0, 0.0, 2.5, 15.0, 17.5, 20.0]);
    }

    #[test]
    fn linear_holds_instead_of_extrapolating_when_the_producer_falls_silent() {
        // Last sample at 12 ms; at 20 ms, τ = 16 ms lies past it.
        let got = run(Resample::Linear, 4, &P250, &[14.0, 20.0]);
        assert_eq!(got, vec![25.0, 30.0]);
    }

    #[test]
    fn mean_averages_the_samples_since_the_last_tick() {
        // 1 kHz producer, values = t in ms; 400 Hz consumer at 0, 2.5, 5, 7.5 ms.
        let p: Vec<(u64, f64)> = (0..8).map(|k| (k, k as f64)).collect();
        let got = run(Resample::Mean, 1, &p, &[0.0, 2.5, 5.0, 7.5]);
        assert_eq!(got, vec![0.0, 1.5, 4.0, 6.5]);
    }

    #[test]
    fn mean_holds_the_previous_mean_when_nothing_arrived() {
        let got = run(Resample::Mean, 4, &P250, &[0.0, 1.0, 2.0, 4.0]);
        assert_eq!(got, vec![0.0, 0.0, 0.0, 10.0]);
    }

    #[test]
    fn window_delivers_every_sample_since_the_last_tick_with_stamps() {
        let mut buf = LinkBuffer::new(1, 8);
        let mut reader = Reader::new(Resample::Window, Span(MS));
        let mut inp = input(8);
        let mut inp_values = vec![0.0; 1];
        for k in 0..3 {
            buf.push(Time(k * MS), &[k as f64]);
        }
        reader.read(&buf, Time(2 * MS), &mut inp, &mut inp_values);
        let block = inp.window.as_deref().expect("a window input has a block");
        assert_eq!(block.len, 3);
        assert_eq!(&block.values[..3], &[0.0, 1.0, 2.0]);
        assert_eq!(&block.times[..3], &[Time(0), Time(MS), Time(2 * MS)]);
        buf.push(Time(3 * MS), &[3.0]);
        reader.read(&buf, Time(4 * MS), &mut inp, &mut inp_values);
        let block = inp.window.as_deref().expect("a window input has a block");
        assert_eq!((block.len, block.values[0], inp.new_samples), (1, 3.0, 1));
        reader.read(&buf, Time(5 * MS), &mut inp, &mut inp_values);
        let block = inp.window.as_deref().expect("a window input has a block");
        assert_eq!((block.len, inp.new_samples), (0, 0));
        assert_eq!(
            inp_values[0], 3.0,
            "the value of a window input is its newest sample"
        );
    }

    #[test]
    fn latest_takes_a_sample_stamped_after_the_tick_hold_does_not() {
        let mut buf = LinkBuffer::new(1, 4);
        buf.push(Time(5 * MS), &[1.0]);
        buf.push(Time(15 * MS), &[2.0]);
        let (mut hold, mut latest) = (input(1), input(1));
        let (mut hold_values, mut latest_values) = ([0.0], [0.0]);
        Reader::new(Resample::Hold, Span(MS)).read(
            &buf,
            Time(10 * MS),
            &mut hold,
            &mut hold_values,
        );
        Reader::new(Resample::Latest, Span(MS)).read(
            &buf,
            Time(10 * MS),
            &mut latest,
            &mut latest_values,
        );
        assert_eq!((hold_values[0], latest_values[0]), (1.0, 2.0));
    }

    #[test]
    fn out_of_order_and_duplicate_stamps_are_dropped_and_counted() {
        let mut buf = LinkBuffer::new(1, 4);
        assert!(buf.push(Time(2), &[1.0]));
        assert!(!buf.push(Time(2), &[9.0]));
        assert!(!buf.push(Time(1), &[9.0]));
        assert_eq!(buf.out_of_order, 2);
    }

    #[test]
    fn samples_overwritten_before_a_mean_reads_them_are_counted_as_lost() {
        let mut buf = LinkBuffer::new(1, 2);
        let mut reader = Reader::new(Resample::Mean, Span(MS));
        let mut inp = input(1);
        let mut inp_values = vec![0.0; 1];
        for k in 0..5 {
            buf.push(Time(k * MS), &[k as f64]);
        }
        reader.read(&buf, Time(5 * MS), &mut inp, &mut inp_values);
        assert_eq!(reader.lost, 3);
        assert_eq!(inp_values[0], 3.5);
    }

    #[test]
    fn stamps_and_new_sample_counts_follow_the_producer() {
        let mut buf = LinkBuffer::new(1, 8);
        let mut reader = Reader::new(Resample::Hold, Span(4 * MS));
        let mut inp = input(1);
        let mut inp_values = vec![0.0; 1];
        reader.read(&buf, Time(0), &mut inp, &mut inp_values);
        assert_eq!((inp.stamp(), inp.new_samples), (None, 0));
        buf.push(Time(0), &[1.0]);
        reader.read(&buf, Time(MS), &mut inp, &mut inp_values);
        assert_eq!((inp.stamp(), inp.new_samples), (Some(Time(0)), 1));
        reader.read(&buf, Time(2 * MS), &mut inp, &mut inp_values);
        assert_eq!((inp.stamp(), inp.new_samples), (Some(Time(0)), 0));
    }
}
