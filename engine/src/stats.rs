//! Timing histograms small enough to keep one per component, and their summaries (the run report's
//! step times and lateness, the transports' link latencies).
//!
//! A [`Histogram`] of nanoseconds counts values in log-linear buckets: exact below 16 ns, then 16
//! buckets per octave (each 1/16 of an octave wide, so a percentile is within 6.25 % of the value it
//! stands for) up to 2⁴¹ ns (about 37 minutes; longer values count in the top bucket). It is a fixed
//! array of 608 counters (2.4 KiB) held inline (box it where it is kept, so that recording reaches one
//! allocation); recording is a leading-zero count, a shift and an increment. The count, sum, minimum
//! and maximum are kept exactly, so the mean and the maximum are exact.

/// Octaves of 16 buckets above the 16 exact ones: values up to 2^(4 + OCTAVES) ns.
const OCTAVES: usize = 37;
const BUCKETS: usize = 16 + 16 * OCTAVES;

/// Counts of nanosecond values in log-linear buckets (see the module docs).
#[derive(Clone)]
pub struct Histogram {
    /// Inline, so that recording touches one allocation (the caller boxes the whole histogram).
    counts: [u32; BUCKETS],
    count: u64,
    sum: u128,
    max: u64,
}

impl std::fmt::Debug for Histogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Histogram")
            .field("count", &self.count)
            .field("max", &self.max)
            .finish()
    }
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram::new()
    }
}

/// The bucket of value `v`.
fn bucket(v: u64) -> usize {
    if v < 16 {
        return v as usize;
    }
    let octave = 63 - v.leading_zeros() as usize; // ≥ 4
    let sub = ((v >> (octave - 4)) & 15) as usize;
    (16 + 16 * (octave - 4) + sub).min(BUCKETS - 1)
}

/// The largest value of bucket `b`.
fn bucket_top(b: usize) -> u64 {
    if b < 16 {
        return b as u64;
    }
    let (octave, sub) = (4 + (b - 16) / 16, ((b - 16) % 16) as u64);
    ((16 + sub + 1) << (octave - 4)) - 1
}

impl Histogram {
    pub fn new() -> Histogram {
        Histogram {
            counts: [0; BUCKETS],
            count: 0,
            sum: 0,
            max: 0,
        }
    }

    /// Counts one value (in nanoseconds). Never allocates.
    pub fn record(&mut self, v: u64) {
        let c = &mut self.counts[bucket(v)];
        *c = c.saturating_add(1);
        self.count += 1;
        self.sum += u128::from(v);
        self.max = self.max.max(v);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    pub fn max(&self) -> u64 {
        self.max
    }

    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum as f64 / self.count as f64
        }
    }

    /// The value at quantile `q` (0 to 1): the top of the bucket the ⌈q·count⌉-th value falls in, at
    /// most the maximum seen.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen >= rank {
                return bucket_top(b).min(self.max);
            }
        }
        self.max
    }
}

/// A summary of one histogram, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percentiles {
    pub p50: u64,
    pub p99: u64,
    pub max: u64,
    pub mean: f64,
}

impl Percentiles {
    pub fn of(h: &Histogram) -> Percentiles {
        Percentiles {
            p50: h.quantile(0.5),
            p99: h.quantile(0.99),
            max: h.max(),
            mean: h.mean(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_values_are_exact_and_larger_ones_within_a_sixteenth() {
        for v in 0..16 {
            assert_eq!(bucket_top(bucket(v)), v);
        }
        for v in [
            16u64,
            17,
            100,
            1_000,
            12_345,
            999_999,
            60_000_000_000,
            1 << 40,
        ] {
            let top = bucket_top(bucket(v));
            assert!(
                top >= v && (top - v) as f64 <= v as f64 / 16.0,
                "{v} → {top}"
            );
        }
        assert_eq!(bucket(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn buckets_are_in_order_and_contiguous() {
        for b in 1..BUCKETS {
            assert_eq!(bucket_top(b - 1) + 1, bucket_top(b) - bucket_width(b) + 1);
        }
        fn bucket_width(b: usize) -> u64 {
            if b < 16 {
                1
            } else {
                1 << ((b - 16) / 16)
            }
        }
    }

    #[test]
    fn quantiles_mean_and_max_of_a_known_set() {
        let mut h = Histogram::new();
        for v in 1..=100u64 {
            h.record(v * 1000);
        }
        assert_eq!(h.count(), 100);
        assert_eq!(h.max(), 100_000);
        assert_eq!(h.mean(), 50_500.0);
        let p50 = h.quantile(0.5);
        assert!((50_000..=50_000 + 50_000 / 16).contains(&p50), "{p50}");
        assert_eq!(h.quantile(1.0), 100_000);
        assert_eq!(Histogram::new().quantile(0.5), 0);
    }
}
