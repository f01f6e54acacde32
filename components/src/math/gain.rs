//! `math.gain`: y = gain · x + offset, channel by channel.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, Ports, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Scales and shifts every channel: `out[i] = gain[i] · in[i] + offset[i]`.
///
/// Ports: `in` (f64 × `channels`, any unit), `out` (f64 × `channels`, the unit of `in` times `gain`).
pub struct Gain {
    gain: Vec<f64>,
    offset: Vec<f64>,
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
    /// Expands to `channels` values, or says why it cannot.
    pub fn expand(&self, name: &str, channels: usize) -> Result<Vec<f64>, BuildError> {
        match self {
            PerChannel::All(v) => Ok(vec![*v; channels]),
            PerChannel::Each(v) if v.len() == channels => Ok(v.clone()),
            PerChannel::Each(v) => Err(BuildError::param(
                name,
                format!("has {} values but `channels` is {channels}; give one number or one per channel", v.len()),
            )),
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
    const KIND: &'static str = "math.gain";
    const DOC: &'static str = "Scales and shifts each channel: out = gain · in + offset.";

    fn ports(p: &GainParams) -> Result<Ports, BuildError> {
        if p.channels == 0 {
            return Err(BuildError::param("channels", "must be at least 1"));
        }
        p.gain.expand("gain", p.channels)?;
        p.offset.expand("offset", p.channels)?;
        Ok(Ports::new().input("in", p.channels, "signal").output(
            "out",
            p.channels,
            "gain · in + offset",
        ))
    }

    fn build(p: GainParams, _env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Gain {
            gain: p.gain.expand("gain", p.channels)?,
            offset: p.offset.expand("offset", p.channels)?,
        })
    }
}

impl Component for Gain {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let (gain, offset) = (&self.gain, &self.offset);
        for i in 0..gain.len() {
            let x = ctx.input(0)[i];
            ctx.output(0)[i] = gain[i] * x + offset[i];
        }
        Ok(())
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
            Rate::hz(10),
        )
        .unwrap();
        h.feed("in", myoflow_engine::Time::ZERO, &[1.0, 3.0]);
        h.run_ticks(2).unwrap();
        assert_eq!(
            h.output("out")
                .iter()
                .map(|(_, v)| v.clone())
                .collect::<Vec<_>>(),
            vec![vec![2.5, -2.5]; 2]
        );
    }

    #[test]
    fn a_gain_list_of_the_wrong_length_is_refused() {
        let err = Harness::from_toml::<Gain>("channels = 3\ngain = [1.0, 2.0]", Rate::hz(10))
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("has 2 values but `channels` is 3"),
            "{err}"
        );
    }
}
