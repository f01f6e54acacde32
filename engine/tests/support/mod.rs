//! Small component kinds the engine's own tests build graphs from (the engine knows no real components).
#![allow(dead_code)]

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, Ports, Registry, StepContext,
};
use schemars::JsonSchema;
use serde::Deserialize;

/// `test.ramp`: out = the tick's time in seconds (+ `offset`), on `channels` channels.
pub struct Ramp {
    offset: f64,
}
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RampParams {
    #[serde(default = "one")]
    pub channels: usize,
    #[serde(default)]
    pub offset: f64,
}
fn one() -> usize {
    1
}
impl Component for Ramp {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let t = ctx.now().as_secs_f64() + self.offset;
        ctx.output(0).fill(t);
        Ok(())
    }
}
impl ComponentKind for Ramp {
    type Params = RampParams;
    const KIND: &'static str = "test.ramp";
    const DOC: &'static str = "Outputs the time in seconds.";
    fn ports(p: &RampParams) -> Result<Ports, BuildError> {
        if p.channels == 0 {
            return Err(BuildError::param("channels", "must be at least 1"));
        }
        Ok(Ports::new().output("out", p.channels, "time [s]"))
    }
    fn build(p: RampParams, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Ramp { offset: p.offset })
    }
}

/// `test.pass`: out = in (+ optional `aux`), with a required `order` param to exercise param errors.
pub struct Pass;
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PassParams {
    #[serde(default = "one")]
    pub channels: usize,
    /// Unused; present so tests can get it wrong.
    #[serde(default = "two")]
    pub order: u32,
    #[serde(default)]
    pub cutoff_hz: f64,
}
fn two() -> u32 {
    2
}
impl Component for Pass {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let aux = if ctx.is_connected(1) {
            ctx.input_scalar(1)
        } else {
            0.0
        };
        for i in 0..ctx.input(0).len() {
            let v = ctx.input(0)[i] + aux;
            ctx.output(0)[i] = v;
        }
        Ok(())
    }
}
impl ComponentKind for Pass {
    type Params = PassParams;
    const KIND: &'static str = "test.pass";
    const DOC: &'static str = "Copies its input.";
    fn ports(p: &PassParams) -> Result<Ports, BuildError> {
        Ok(Ports::new()
            .input("in", p.channels, "x")
            .optional_input("aux", 1, "added to every channel")
            .output("out", p.channels, "x + aux"))
    }
    fn build(_: PassParams, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Pass)
    }
}

/// `test.noise`: seeded pseudo-random numbers (SplitMix64), to test determinism.
pub struct Noise {
    state: u64,
}
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}
impl Component for Noise {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ctx.set_scalar(0, (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        Ok(())
    }
}
impl ComponentKind for Noise {
    type Params = NoParams;
    const KIND: &'static str = "test.noise";
    const DOC: &'static str = "Uniform noise in [-0.5, 0.5).";
    fn ports(_: &NoParams) -> Result<Ports, BuildError> {
        Ok(Ports::new().output("out", 1, "noise"))
    }
    fn build(_: NoParams, env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Noise { state: env.seed })
    }
}

/// `test.flag`: a bool output, true on odd ticks.
pub struct Flag;
impl Component for Flag {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let odd = ctx.tick() % 2 == 1;
        ctx.set_bool(0, 0, odd);
        Ok(())
    }
}
impl ComponentKind for Flag {
    type Params = NoParams;
    const KIND: &'static str = "test.flag";
    const DOC: &'static str = "True on odd ticks.";
    fn ports(_: &NoParams) -> Result<Ports, BuildError> {
        Ok(Ports::new().bool_output("out", 1, "odd tick"))
    }
    fn build(_: NoParams, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Flag)
    }
}

/// `test.block_sum`: sums every sample of its window input since the last tick.
pub struct BlockSum;
impl Component for BlockSum {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let s: f64 = ctx.window(0).iter().map(|(_, v)| v[0]).sum();
        let n = ctx.window(0).len() as f64;
        ctx.set_output(0, &[s, n]);
        Ok(())
    }
}
impl ComponentKind for BlockSum {
    type Params = NoParams;
    const KIND: &'static str = "test.block_sum";
    const DOC: &'static str = "Sum and count of the samples since the last tick.";
    fn ports(_: &NoParams) -> Result<Ports, BuildError> {
        Ok(Ports::new()
            .window_input("in", 1, "samples")
            .output("out", 2, "[sum, count]"))
    }
    fn build(_: NoParams, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(BlockSum)
    }
}

/// `test.nan`: NaN on every third tick, else the tick index.
pub struct NanEveryThird;
impl Component for NanEveryThird {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let k = ctx.tick();
        ctx.set_scalar(0, if k % 3 == 2 { f64::NAN } else { k as f64 });
        Ok(())
    }
}
impl ComponentKind for NanEveryThird {
    type Params = NoParams;
    const KIND: &'static str = "test.nan";
    const DOC: &'static str = "NaN every third tick.";
    fn ports(_: &NoParams) -> Result<Ports, BuildError> {
        Ok(Ports::new().output("out", 1, "k or NaN"))
    }
    fn build(_: NoParams, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(NanEveryThird)
    }
}

pub fn registry() -> Registry {
    let mut r = Registry::new();
    r.register::<Ramp>().unwrap();
    r.register::<Pass>().unwrap();
    r.register::<Noise>().unwrap();
    r.register::<Flag>().unwrap();
    r.register::<BlockSum>().unwrap();
    r.register::<NanEveryThird>().unwrap();
    r
}
