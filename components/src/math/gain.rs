//! `math.gain`: y = gain · x + offset, channel by channel.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Scales and shifts every channel: `out[i] = gain[i] · in[i] + offset[i]`.
///
/// Ports: `in` (f64 × `channels`, any unit), `out` (f64 × `channels`, the unit of `in` times `gain`).
/// Until `in` has received its first sample `out` publishes nothing.
pub struct Gain {
    ports: GainPorts,
    /// Each channel's `(gain, offset)`: one allocation, read front to back with the channels.
    channels: Vec<(f64, f64)>,
}

#[derive(Clone, Copy, Debug)]
pub struct GainPorts {
    input: Input,
    out: Output,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GainParams {
    /// Number of channels.
    #[serde(default = "one")]
    pub channels: usize,
    /// One gain for all channels, or one per channel.
    #[serde(default = "unit_gain")]
    pub gain: PerChannel,
    /// One offset for all channels, or one per channel, added after the gain.
    #[serde(default = "zero_offset")]
    pub offset: PerChannel,
}

/// A value for every channel, or a list with one per channel.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum PerChannel {
    All(f64),
    Each(Vec<f64>),
}

impl PerChannel {
    /// Why this cannot give `channels` finite values, if it cannot.
    pub fn check(&self, name: &str, channels: usize) -> Result<(), BuildError> {
        match self {
            PerChannel::Each(v) if v.len() != channels => Err(BuildError::param(
                name,
                format!("has {} values but `channels` is {channels}; give one number or one per channel", v.len()),
            )),
            PerChannel::All(v) if !v.is_finite() => Err(BuildError::param(name, "must be finite")),
            PerChannel::Each(v) => match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(BuildError::param(&format!("{name}[{i}]"), "must be finite")),
                None => Ok(()),
            },
            PerChannel::All(_) => Ok(()),
        }
    }
    /// The value of each of `channels` channels (checked by [`PerChannel::check`]).
    pub fn expand(&self, channels: usize) -> Vec<f64> {
        match self {
            PerChannel::All(v) => vec![*v; channels],
            PerChannel::Each(v) => v.clone(),
        }
    }
}

fn one() -> usize {
    1
}
fn unit_gain() -> PerChannel {
    PerChannel::All(1.0)
}
fn zero_offset() -> PerChannel {
    PerChannel::All(0.0)
}

impl ComponentKind for Gain {
    type Params = GainParams;
    type Ports = GainPorts;
    const KIND: &'static str = "math.gain";
    const DOC: &'static str = "Scales and shifts each channel: out = gain · in + offset.";

    fn declare(p: &GainParams, cx: &mut DeclareContext<'_>) -> Result<GainPorts, BuildError> {
        if p.channels == 0 {
            return Err(BuildError::param("channels", "must be at least 1"));
        }
        p.gain.check("gain", p.channels)?;
        p.offset.check("offset", p.channels)?;
        Ok(GainPorts {
            input: cx.input("in", p.channels, "signal"),
            out: cx.output("out", p.channels, "gain · in + offset"),
        })
    }

    fn build(p: &GainParams, ports: GainPorts, _env: &BuildEnv) -> Result<Self, BuildError> {
        let (gain, offset) = (p.gain.expand(p.channels), p.offset.expand(p.channels));
        Ok(Gain {
            ports,
            channels: gain.into_iter().zip(offset).collect(),
        })
    }
}

impl Component for Gain {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let GainPorts { input, out } = self.ports;
        let Some(x) = ctx.read_if_any(input) else {
            // Nothing to scale yet: publishing `offset` would inject a sample no input produced.
            ctx.skip(out);
            return Ok(());
        };
        scale(ctx.output(out), x, &self.channels);
        Ok(())
    }
}

/// `y[i] = gain[i] · x[i] + offset[i]`. A function of its own so that `y` and `x` arrive as
/// arguments, which the compiler knows do not overlap: the loop needs no run-time overlap checks (and
/// the registers they take) before its first channel.
#[inline]
fn scale(y: &mut [f64], x: &[f64], channels: &[(f64, f64)]) {
    for ((y, &x), &(gain, offset)) in y.iter_mut().zip(x).zip(channels) {
        *y = gain * x + offset;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use myoflow_engine::{Harness, Rate};

    #[test]
    fn scales_then_offsets_each_channel() {
        let mut h = Harness::from_toml::<Gain>(
            "channels = 2\ngain = [2.0, -1.0]\noffset = 0.5",
            Rate::hz(10).unwrap(),
        )
        .unwrap();
        h.feed("in", myoflow_engine::Time::ZERO, &[1.0, 3.0])
            .unwrap();
        h.run_ticks(2).unwrap();
        assert_eq!(
            h.output("out")
                .unwrap()
                .iter()
                .map(|(_, v)| v.clone())
                .collect::<Vec<_>>(),
            vec![vec![2.5, -2.5]; 2]
        );
    }

    #[test]
    fn a_gain_list_of_the_wrong_length_is_refused() {
        let err =
            Harness::from_toml::<Gain>("channels = 3\ngain = [1.0, 2.0]", Rate::hz(10).unwrap())
                .err()
                .unwrap();
        assert!(
            err.to_string().contains("has 2 values but `channels` is 3"),
            "{err}"
        );
    }

    #[test]
    fn a_gain_that_is_not_finite_is_refused_at_its_index() {
        let err =
            Harness::from_toml::<Gain>("channels = 2\ngain = [1.0, nan]", Rate::hz(10).unwrap())
                .err()
                .unwrap();
        assert_eq!(err.to_string(), "param `gain[1]` must be finite");
    }

    #[test]
    fn nothing_is_published_before_the_first_input() {
        let rate = Rate::hz(100).unwrap();
        let mut h = Harness::from_toml::<Gain>("gain = 2.0\noffset = 1.0", rate).unwrap();
        h.feed("in", rate.tick_time(2), &[3.0]).unwrap();
        h.run_ticks(4).unwrap();
        let out = h.output("out").unwrap();
        assert_eq!(
            out,
            vec![
                (rate.tick_time(2), vec![7.0]),
                (rate.tick_time(3), vec![7.0])
            ]
        );
    }
}
