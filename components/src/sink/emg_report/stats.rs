//! Per-channel statistics and time-domain EMG features of a recorded run ([`super`],
//! `sink.emg_report`).

use std::fmt::Write as _;

/// One channel's signals over the run, one value per recorded tick.
pub struct ChannelSeries<'a> {
    pub raw: &'a [f64],
    pub filtered: &'a [f64],
    pub envelope: &'a [f64],
    pub rms: &'a [f64],
}

/// The statistics of one channel, in the unit of the inputs (counts of `zc` excepted).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelStats {
    pub samples: usize,
    /// The raw signal's mean (its offset), minimum and maximum.
    pub raw_mean: f64,
    pub raw_min: f64,
    pub raw_max: f64,
    /// Of the filtered signal x over the run: RMS √(Σx²/n), mean absolute value Σ|x|/n, waveform
    /// length Σ|x_k − x_{k−1}|, zero crossings (k with x_{k−1}·x_k < 0) — the time-domain features
    /// of Hudgins, Parker & Scott (1993, IEEE Trans. Biomed. Eng. 40(1)) and Phinyomark et al. (2012,
    /// Expert Syst. Appl. 39(8)), over the whole run instead of windows, and ZC without the amplitude
    /// threshold Hudgins adds against noise (a threshold depends on the recording's noise floor).
    pub rms: f64,
    pub mav: f64,
    pub wl: f64,
    pub zc: u64,
    /// The linear envelope's mean and peak, and the moving-RMS envelope's mean, peak and its time, s.
    pub envelope_mean: f64,
    pub envelope_peak: f64,
    pub rms_envelope_mean: f64,
    pub rms_envelope_peak: f64,
    pub rms_envelope_peak_s: f64,
}

/// The header of the statistics table.
pub const HEADER: &str = "channel,samples,raw_mean,raw_min,raw_max,rms,mav,wl,zc,\
envelope_mean,envelope_peak,rms_envelope_mean,rms_envelope_peak,rms_envelope_peak_s";

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

fn peak(x: &[f64]) -> (usize, f64) {
    x.iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (k, v)| {
            if v > best.1 {
                (k, v)
            } else {
                best
            }
        })
}

impl ChannelStats {
    /// The statistics of `s`, recorded at the times `t` (s).
    pub fn of(s: &ChannelSeries<'_>, t: &[f64]) -> ChannelStats {
        let x = s.filtered;
        let pairs = || x.windows(2).map(|w| (w[0], w[1]));
        let (peak_k, rms_envelope_peak) = peak(s.rms);
        ChannelStats {
            samples: x.len(),
            raw_mean: mean(s.raw),
            raw_min: s.raw.iter().copied().fold(f64::INFINITY, f64::min),
            raw_max: s.raw.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            rms: (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt(),
            mav: x.iter().map(|v| v.abs()).sum::<f64>() / x.len().max(1) as f64,
            wl: pairs().map(|(a, b)| (b - a).abs()).sum(),
            zc: pairs().filter(|(a, b)| a * b < 0.0).count() as u64,
            envelope_mean: mean(s.envelope),
            envelope_peak: peak(s.envelope).1,
            rms_envelope_mean: mean(s.rms),
            rms_envelope_peak,
            rms_envelope_peak_s: t.get(peak_k).copied().unwrap_or(0.0),
        }
    }

    /// The table row of channel `name`, values in the shortest form that reads back exactly.
    pub fn row(&self, name: &str) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "{name},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.samples,
            self.raw_mean,
            self.raw_min,
            self.raw_max,
            self.rms,
            self.mav,
            self.wl,
            self.zc,
            self.envelope_mean,
            self.envelope_peak,
            self.rms_envelope_mean,
            self.rms_envelope_peak,
            self.rms_envelope_peak_s
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_of_a_short_series_are_exact() {
        let s = ChannelSeries {
            raw: &[3.0, 5.0, -1.0, 1.0],
            filtered: &[1.0, -2.0, 2.0, 0.0],
            envelope: &[0.5, 1.5, 1.0, 0.25],
            rms: &[1.0, 3.0, 2.0, 3.0],
        };
        let st = ChannelStats::of(&s, &[0.0, 0.005, 0.01, 0.015]);
        assert_eq!(
            st,
            ChannelStats {
                samples: 4,
                raw_mean: 2.0,
                raw_min: -1.0,
                raw_max: 5.0,
                rms: 1.5, // √((1 + 4 + 4 + 0)/4)
                mav: 1.25,
                wl: 9.0, // 3 + 4 + 2
                zc: 2,   // 1→−2, −2→2; 2→0 is not a crossing
                envelope_mean: 0.8125,
                envelope_peak: 1.5,
                rms_envelope_mean: 2.25,
                rms_envelope_peak: 3.0,
                rms_envelope_peak_s: 0.005, // the first of two equal peaks
            }
        );
        assert_eq!(
            st.row("ch0"),
            "ch0,4,2,-1,5,1.5,1.25,9,2,0.8125,1.5,2.25,3,0.005"
        );
    }
}
