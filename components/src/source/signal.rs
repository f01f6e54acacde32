//! `source.signal`: test signals as functions of the graph time — sine, step, ramp, seeded noise.

use std::f64::consts::TAU;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, Ports, StepContext, Time,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::math::gain::PerChannel;

/// A signal generator. At each tick, with `t` the tick's time in seconds on the graph timeline
/// (`ctx.now()`, not a tick counter, so the signal is the same at any rate), channel `c` is:
///
/// - `sine`:  `offset[c] + amplitude[c] · sin(2π · frequency_hz[c] · t + phase[c])`, phase in radians;
/// - `step`:  `from[c]` for `t < at_s`, `to[c]` from `t = at_s` on (compared in whole nanoseconds);
/// - `ramp`:  `offset[c] + slope[c] · max(0, t − start_s)`, slope in units per second;
/// - `noise`: `mean[c] + std[c] · z`, `z` a fresh standard normal draw per tick and channel (white
///   Gaussian noise), from a ChaCha8 generator seeded with the component's seed (derived from the graph
///   seed and the component id), so a run is reproducible bit for bit.
///
/// Ports: `out` (f64 × `channels`, the unit of `amplitude`/`offset`/`from`/`mean`).
///
/// Choices: every per-channel param takes one number for all channels or a list with one per channel.
/// A param that does not belong to the chosen waveform is refused rather than ignored. The sine is not
/// band-limited: a frequency above the rate's Nyquist aliases, as sampling a real sine would. Noise
/// draws channel 0 first, then 1, … at each tick.
pub struct SignalGenerator {
    wave: Wave,
    channels: usize,
}

enum Wave {
    Sine {
        amplitude: Vec<f64>,
        frequency_hz: Vec<f64>,
        phase: Vec<f64>,
        offset: Vec<f64>,
    },
    Step {
        at: Time,
        from: Vec<f64>,
        to: Vec<f64>,
    },
    Ramp {
        start: Time,
        offset: Vec<f64>,
        slope: Vec<f64>,
    },
    Noise {
        rng: ChaCha8Rng,
        mean: Vec<f64>,
        std: Vec<f64>,
    },
}

/// The shape of the signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Waveform {
    Sine,
    Step,
    Ramp,
    Noise,
}

impl Waveform {
    fn name(self) -> &'static str {
        match self {
            Waveform::Sine => "sine",
            Waveform::Step => "step",
            Waveform::Ramp => "ramp",
            Waveform::Noise => "noise",
        }
    }
    /// The params this waveform takes (besides `waveform` and `channels`).
    fn params(self) -> &'static [&'static str] {
        match self {
            Waveform::Sine => &["amplitude", "frequency_hz", "phase", "offset"],
            Waveform::Step => &["at_s", "from", "to"],
            Waveform::Ramp => &["slope", "start_s", "offset"],
            Waveform::Noise => &["mean", "std"],
        }
    }
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SignalParams {
    /// `sine`, `step`, `ramp` or `noise`.
    pub waveform: Waveform,
    /// Number of output channels.
    #[serde(default = "one")]
    pub channels: usize,
    /// sine: peak amplitude (default 1).
    pub amplitude: Option<PerChannel>,
    /// sine: frequency in Hz, ≥ 0 (required for a sine).
    pub frequency_hz: Option<PerChannel>,
    /// sine: phase at t = 0 in radians (default 0).
    pub phase: Option<PerChannel>,
    /// sine, ramp: value added to the signal (default 0).
    pub offset: Option<PerChannel>,
    /// step: time of the step in seconds, ≥ 0 (default 0).
    pub at_s: Option<f64>,
    /// step: value before `at_s` (default 0).
    pub from: Option<PerChannel>,
    /// step: value from `at_s` on (default 1).
    pub to: Option<PerChannel>,
    /// ramp: rate of rise in units per second (default 1).
    pub slope: Option<PerChannel>,
    /// ramp: time the rise starts in seconds, ≥ 0 (default 0).
    pub start_s: Option<f64>,
    /// noise: mean (default 0).
    pub mean: Option<PerChannel>,
    /// noise: standard deviation, ≥ 0 (default 1).
    pub std: Option<PerChannel>,
}

fn one() -> usize {
    1
}

impl SignalParams {
    /// Refuses params that do not belong to the waveform.
    fn check_applicable(&self) -> Result<(), BuildError> {
        let given = [
            ("amplitude", self.amplitude.is_some()),
            ("frequency_hz", self.frequency_hz.is_some()),
            ("phase", self.phase.is_some()),
            ("offset", self.offset.is_some()),
            ("at_s", self.at_s.is_some()),
            ("from", self.from.is_some()),
            ("to", self.to.is_some()),
            ("slope", self.slope.is_some()),
            ("start_s", self.start_s.is_some()),
            ("mean", self.mean.is_some()),
            ("std", self.std.is_some()),
        ];
        let allowed = self.waveform.params();
        match given
            .iter()
            .find(|(name, set)| *set && !allowed.contains(name))
        {
            Some((name, _)) => Err(BuildError::param(
                name,
                format!(
                    "does not apply to waveform `{}`, which takes {}",
                    self.waveform.name(),
                    allowed.join(", ")
                ),
            )),
            None => Ok(()),
        }
    }

    /// Expands a per-channel param (or its default), refusing non-finite values.
    fn each(
        &self,
        name: &str,
        value: &Option<PerChannel>,
        default: f64,
    ) -> Result<Vec<f64>, BuildError> {
        let v = value
            .clone()
            .unwrap_or(PerChannel::All(default))
            .expand(name, self.channels)?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(BuildError::param(name, "must be finite"));
        }
        Ok(v)
    }

    fn non_negative(&self, name: &str, value: &Option<PerChannel>) -> Result<Vec<f64>, BuildError> {
        let v = self.each(name, value, 1.0)?;
        if v.iter().any(|x| *x < 0.0) {
            return Err(BuildError::param(name, "must not be negative"));
        }
        Ok(v)
    }

    fn time(name: &str, seconds: Option<f64>) -> Result<Time, BuildError> {
        match seconds.unwrap_or(0.0) {
            s if s.is_finite() && s >= 0.0 => Ok(Time::from_secs_f64(s)),
            s => Err(BuildError::param(
                name,
                format!("must be a time in seconds ≥ 0, not {s}"),
            )),
        }
    }

    fn wave(&self, seed: u64) -> Result<Wave, BuildError> {
        if self.channels == 0 {
            return Err(BuildError::param("channels", "must be at least 1"));
        }
        self.check_applicable()?;
        Ok(match self.waveform {
            Waveform::Sine => {
                if self.frequency_hz.is_none() {
                    return Err(BuildError::param(
                        "frequency_hz",
                        "is required for waveform `sine`",
                    ));
                }
                Wave::Sine {
                    amplitude: self.each("amplitude", &self.amplitude, 1.0)?,
                    frequency_hz: self.non_negative("frequency_hz", &self.frequency_hz)?,
                    phase: self.each("phase", &self.phase, 0.0)?,
                    offset: self.each("offset", &self.offset, 0.0)?,
                }
            }
            Waveform::Step => Wave::Step {
                at: Self::time("at_s", self.at_s)?,
                from: self.each("from", &self.from, 0.0)?,
                to: self.each("to", &self.to, 1.0)?,
            },
            Waveform::Ramp => Wave::Ramp {
                start: Self::time("start_s", self.start_s)?,
                offset: self.each("offset", &self.offset, 0.0)?,
                slope: self.each("slope", &self.slope, 1.0)?,
            },
            Waveform::Noise => Wave::Noise {
                rng: ChaCha8Rng::seed_from_u64(seed),
                mean: self.each("mean", &self.mean, 0.0)?,
                std: self.non_negative("std", &self.std)?,
            },
        })
    }
}

impl ComponentKind for SignalGenerator {
    type Params = SignalParams;
    const KIND: &'static str = "source.signal";
    const DOC: &'static str =
        "Test signal of the graph time: sine, step, ramp or seeded white Gaussian noise.";

    fn ports(p: &SignalParams) -> Result<Ports, BuildError> {
        p.wave(0)?;
        Ok(Ports::new().output("out", p.channels, "the signal"))
    }

    fn build(p: SignalParams, env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(SignalGenerator {
            wave: p.wave(env.seed)?,
            channels: p.channels,
        })
    }
}

/// Seconds from `since` to `now` (0 before `since`), from whole nanoseconds.
fn seconds_after(now: Time, since: Time) -> f64 {
    now.saturating_since(since).as_nanos() as f64 / 1e9
}

impl Component for SignalGenerator {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let now = ctx.now();
        let t = seconds_after(now, Time::ZERO);
        let out = ctx.output(0);
        for c in 0..self.channels {
            out[c] = match &mut self.wave {
                Wave::Sine {
                    amplitude,
                    frequency_hz,
                    phase,
                    offset,
                } => offset[c] + amplitude[c] * (TAU * frequency_hz[c] * t + phase[c]).sin(),
                Wave::Step { at, from, to } => {
                    if now < *at {
                        from[c]
                    } else {
                        to[c]
                    }
                }
                Wave::Ramp {
                    start,
                    offset,
                    slope,
                } => offset[c] + slope[c] * seconds_after(now, *start),
                Wave::Noise { rng, mean, std } => {
                    let z: f64 = StandardNormal.sample(rng);
                    mean[c] + std[c] * z
                }
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use myoflow_engine::{Harness, Rate, Span};
    use std::f64::consts::FRAC_PI_2;

    fn run(params: &str, rate: Rate, ticks: u64) -> Harness {
        let mut h = Harness::from_toml::<SignalGenerator>(params, rate).unwrap();
        h.run_ticks(ticks).unwrap();
        h
    }

    fn refused(params: &str) -> String {
        let h = Harness::from_toml::<SignalGenerator>(params, Rate::hz(10));
        h.err().unwrap().to_string()
    }

    #[test]
    fn sine_is_offset_plus_amplitude_times_sin_of_2_pi_f_t_plus_phase() {
        let h = run(
            "waveform = \"sine\"\namplitude = 2.0\nfrequency_hz = 1.0\noffset = 0.5",
            Rate::hz(4),
            4,
        );
        let out = h.output_channel("out", 0);
        let t = [0.0, 0.25, 0.5, 0.75];
        let want: Vec<f64> = t.iter().map(|t| 0.5 + 2.0 * (TAU * t).sin()).collect();
        assert_eq!(out, want);
        assert_eq!((out[0], out[1], out[3]), (0.5, 2.5, -1.5));
        assert!((out[2] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn the_value_depends_on_the_time_not_on_the_tick_count() {
        let params = "waveform = \"sine\"\nfrequency_hz = 3.0\nphase = 0.1";
        let slow = run(params, Rate::hz(100), 50).output("out");
        let fast = run(params, Rate::hz(400), 200).output("out");
        for (k, sample) in slow.iter().enumerate() {
            assert_eq!(*sample, fast[4 * k], "t = {}", sample.0);
        }
    }

    #[test]
    fn per_channel_params_give_each_channel_its_own_sine() {
        let h = run(
            "waveform = \"sine\"\nchannels = 2\nfrequency_hz = [1.0, 2.0]\nphase = [0.0, 1.5707963267948966]",
            Rate::hz(8),
            2,
        );
        let out = h.output("out");
        assert_eq!(out[0].1, vec![0.0, FRAC_PI_2.sin()]);
        assert_eq!(
            out[1].1,
            vec![(TAU * 0.125).sin(), (TAU * 2.0 * 0.125 + FRAC_PI_2).sin()]
        );
    }

    #[test]
    fn step_switches_from_from_to_to_exactly_at_at_s() {
        let h = run(
            "waveform = \"step\"\nat_s = 0.25\nfrom = -1.0\nto = 3.0",
            Rate::hz(8),
            4,
        );
        // Ticks at 0, 0.125, 0.25, 0.375 s.
        assert_eq!(h.output_channel("out", 0), vec![-1.0, -1.0, 3.0, 3.0]);
        let unit = run("waveform = \"step\"", Rate::hz(8), 2);
        assert_eq!(unit.output_channel("out", 0), vec![1.0, 1.0]);
    }

    #[test]
    fn ramp_rises_at_slope_per_second_from_start_s() {
        let h = run(
            "waveform = \"ramp\"\nslope = 2.0\nstart_s = 0.5\noffset = 1.0",
            Rate::hz(4),
            5,
        );
        assert_eq!(h.output_channel("out", 0), vec![1.0, 1.0, 1.0, 1.5, 2.0]);
    }

    #[test]
    fn noise_is_mean_plus_std_times_chacha8_standard_normal_draws_from_the_seed() {
        let params = SignalParams {
            waveform: Waveform::Noise,
            channels: 2,
            mean: Some(PerChannel::All(3.0)),
            std: Some(PerChannel::Each(vec![2.0, 0.5])),
            ..unset()
        };
        let env = BuildEnv::standalone("noise", Rate::hz(1000), 42);
        let mut h = Harness::with_env::<SignalGenerator>(params, env).unwrap();
        h.run_for(Span::from_secs(10)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
        let first = h.output("out")[0].1.clone();
        assert_eq!(first, vec![3.0 + 2.0 * draw(), 3.0 + 0.5 * draw()]);
        // 10 000 draws per channel: mean within 4 standard errors, spread within 3 %.
        for (ch, std) in [(0, 2.0), (1, 0.5)] {
            let x = h.output_channel("out", ch);
            let n = x.len() as f64;
            let mean = x.iter().sum::<f64>() / n;
            let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            assert!((mean - 3.0).abs() < 4.0 * std / n.sqrt(), "mean {mean}");
            assert!((sd / std - 1.0).abs() < 0.03, "std {sd}");
        }
    }

    #[test]
    fn the_same_seed_repeats_the_noise_and_another_seed_does_not() {
        let noise = |seed| {
            let params = SignalParams {
                waveform: Waveform::Noise,
                ..unset()
            };
            let env = BuildEnv::standalone("noise", Rate::hz(100), seed);
            let mut h = Harness::with_env::<SignalGenerator>(params, env).unwrap();
            h.run_ticks(100).unwrap();
            h.output_channel("out", 0)
        };
        assert_eq!(noise(7), noise(7));
        assert_ne!(noise(7), noise(8));
    }

    /// Every optional param unset (sine needs `frequency_hz`, so tests set the waveform).
    fn unset() -> SignalParams {
        SignalParams {
            waveform: Waveform::Sine,
            channels: 1,
            amplitude: None,
            frequency_hz: None,
            phase: None,
            offset: None,
            at_s: None,
            from: None,
            to: None,
            slope: None,
            start_s: None,
            mean: None,
            std: None,
        }
    }

    #[test]
    fn params_that_do_not_fit_the_waveform_are_refused() {
        assert_eq!(
            refused("waveform = \"step\"\namplitude = 2.0"),
            "param `amplitude` does not apply to waveform `step`, which takes at_s, from, to"
        );
        assert_eq!(
            refused("waveform = \"sine\""),
            "param `frequency_hz` is required for waveform `sine`"
        );
        assert_eq!(
            refused("waveform = \"noise\"\nstd = -1.0"),
            "param `std` must not be negative"
        );
        assert_eq!(
            refused("waveform = \"step\"\nat_s = -0.5"),
            "param `at_s` must be a time in seconds ≥ 0, not -0.5"
        );
        assert_eq!(
            refused("waveform = \"ramp\"\nchannels = 3\nslope = [1.0, 2.0]"),
            "param `slope` has 2 values but `channels` is 3; give one number or one per channel"
        );
        assert!(refused("waveform = \"square\"").contains("unknown variant `square`"));
    }
}
