//! Small component kinds the engine's own tests build graphs from (the engine knows no real components).
#![allow(dead_code)]

use myoflow_engine::{
    BoolOutput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, Registry, StepContext, WindowInput,
};
use schemars::JsonSchema;
use serde::Deserialize;

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}

fn one() -> usize {
    1
}

/// `test.ramp`: out = the tick's time in seconds (+ `offset`), on `channels` channels.
pub struct Ramp {
    out: Output,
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
impl Component for Ramp {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let t = ctx.now().as_secs_f64() + self.offset;
        ctx.output(self.out).fill(t);
        Ok(())
    }
}
impl ComponentKind for Ramp {
    type Params = RampParams;
    type Ports = Output;
    const KIND: &'static str = "test.ramp";
    const DOC: &'static str = "Outputs the time in seconds.";
    fn declare(p: &RampParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        if p.channels == 0 {
            return Err(BuildError::param("channels", "must be at least 1"));
        }
        Ok(cx.output("out", p.channels, "time [s]"))
    }
    fn build(p: &RampParams, out: Output, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Ramp {
            out,
            offset: p.offset,
        })
    }
}

/// `test.pass`: out = in (+ optional `aux`), with params to exercise param errors: `order` (unused) and
/// `cutoff_hz`, refused at or above half the component's rate (a rate-dependent check).
pub struct Pass {
    ports: PassPorts,
}
#[derive(Clone, Copy)]
pub struct PassPorts {
    input: Input,
    aux: Input,
    out: Output,
}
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
        let PassPorts { input, aux, out } = self.ports;
        let aux = if ctx.is_connected(aux) {
            ctx.scalar(aux)
        } else {
            0.0
        };
        for i in 0..ctx.read(input).len() {
            let v = ctx.read(input)[i] + aux;
            ctx.output(out)[i] = v;
        }
        Ok(())
    }
}
impl ComponentKind for Pass {
    type Params = PassParams;
    type Ports = PassPorts;
    const KIND: &'static str = "test.pass";
    const DOC: &'static str = "Copies its input.";
    fn declare(p: &PassParams, cx: &mut DeclareContext<'_>) -> Result<PassPorts, BuildError> {
        let nyquist = cx.rate().as_hz_f64() / 2.0;
        if p.cutoff_hz >= nyquist {
            return Err(BuildError::param(
                "cutoff_hz",
                format!("must be below {nyquist} Hz, half the component's rate"),
            ));
        }
        Ok(PassPorts {
            input: cx.input("in", p.channels, "x"),
            aux: cx.optional_input("aux", 1, "added to every channel"),
            out: cx.output("out", p.channels, "x + aux"),
        })
    }
    fn build(_: &PassParams, ports: PassPorts, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Pass { ports })
    }
}

/// `test.noise`: seeded pseudo-random numbers (SplitMix64), to test determinism.
pub struct Noise {
    out: Output,
    state: u64,
}
impl Component for Noise {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ctx.write_scalar(self.out, (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        Ok(())
    }
}
impl ComponentKind for Noise {
    type Params = NoParams;
    type Ports = Output;
    const KIND: &'static str = "test.noise";
    const DOC: &'static str = "Uniform noise in [-0.5, 0.5).";
    fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        Ok(cx.output("out", 1, "noise"))
    }
    fn build(_: &NoParams, out: Output, env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Noise {
            out,
            state: env.seed,
        })
    }
}

/// `test.flag`: a bool output, true on odd ticks.
pub struct Flag {
    out: BoolOutput,
}
impl Component for Flag {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let odd = ctx.tick() % 2 == 1;
        ctx.write_bool(self.out, 0, odd);
        Ok(())
    }
}
impl ComponentKind for Flag {
    type Params = NoParams;
    type Ports = BoolOutput;
    const KIND: &'static str = "test.flag";
    const DOC: &'static str = "True on odd ticks.";
    fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<BoolOutput, BuildError> {
        Ok(cx.bool_output("out", 1, "odd tick"))
    }
    fn build(_: &NoParams, out: BoolOutput, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Flag { out })
    }
}

/// `test.block_sum`: sums every sample of its window input since the last tick.
pub struct BlockSum {
    ports: (WindowInput, Output),
}
impl Component for BlockSum {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let (input, out) = self.ports;
        let s: f64 = ctx.window(input).iter().map(|(_, v)| v[0]).sum();
        let n = ctx.window(input).len() as f64;
        ctx.write(out, &[s, n]);
        Ok(())
    }
}
impl ComponentKind for BlockSum {
    type Params = NoParams;
    type Ports = (WindowInput, Output);
    const KIND: &'static str = "test.block_sum";
    const DOC: &'static str = "Sum and count of the samples since the last tick.";
    fn declare(
        _: &NoParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<(WindowInput, Output), BuildError> {
        Ok((
            cx.window_input("in", 1, "samples"),
            cx.output("out", 2, "[sum, count]"),
        ))
    }
    fn build(_: &NoParams, ports: (WindowInput, Output), _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(BlockSum { ports })
    }
}

/// `test.nan`: NaN on every third tick, else the tick index.
pub struct NanEveryThird {
    out: Output,
}
impl Component for NanEveryThird {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let k = ctx.tick();
        ctx.write_scalar(self.out, if k % 3 == 2 { f64::NAN } else { k as f64 });
        Ok(())
    }
}
impl ComponentKind for NanEveryThird {
    type Params = NoParams;
    type Ports = Output;
    const KIND: &'static str = "test.nan";
    const DOC: &'static str = "NaN every third tick.";
    fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        Ok(cx.output("out", 1, "k or NaN"))
    }
    fn build(_: &NoParams, out: Output, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(NanEveryThird { out })
    }
}

/// `test.probe`: what its input looks like at each tick, as `[value, stamp in s (−1 before any sample),
/// has_new (0 or 1)]`.
pub struct Probe {
    ports: (Input, Output),
}
impl Component for Probe {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let (input, out) = self.ports;
        let stamp = ctx.stamp(input).map_or(-1.0, |t| t.as_secs_f64());
        let seen = [
            ctx.scalar(input),
            stamp,
            f64::from(u8::from(ctx.has_new(input))),
        ];
        ctx.write(out, &seen);
        Ok(())
    }
}
impl ComponentKind for Probe {
    type Params = NoParams;
    type Ports = (Input, Output);
    const KIND: &'static str = "test.probe";
    const DOC: &'static str = "Reports its input's value, stamp and whether it is new.";
    fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<(Input, Output), BuildError> {
        Ok((
            cx.input("in", 1, "x"),
            cx.output("out", 3, "value, stamp [s], has_new"),
        ))
    }
    fn build(_: &NoParams, ports: (Input, Output), _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Probe { ports })
    }
}

/// `test.panicky`: panics where `panic_in` says (`declare`, `build`, `start`, `step`, `stop`), as a
/// buggy kind would; also declares `width` channels on its output (to test the engine's port checks).
pub struct Panicky {
    out: Output,
    panic_in: String,
}
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PanickyParams {
    #[serde(default)]
    pub panic_in: String,
    #[serde(default = "one")]
    pub width: usize,
}
impl Panicky {
    fn maybe(&self, hook: &str) {
        if self.panic_in == hook {
            panic!("test.panicky panics in {hook}");
        }
    }
}
impl Component for Panicky {
    fn start(&mut self, _: &mut myoflow_engine::StartContext<'_>) -> Result<(), ComponentError> {
        self.maybe("start");
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.maybe("step");
        ctx.output(self.out).fill(1.0);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), ComponentError> {
        self.maybe("stop");
        Ok(())
    }
}
impl ComponentKind for Panicky {
    type Params = PanickyParams;
    type Ports = Output;
    const KIND: &'static str = "test.panicky";
    const DOC: &'static str = "Panics where it is told to.";
    fn declare(p: &PanickyParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        if p.panic_in == "declare" {
            panic!("test.panicky panics in declare");
        }
        Ok(cx.output("out", p.width, "ones"))
    }
    fn build(p: &PanickyParams, out: Output, _: &BuildEnv) -> Result<Self, BuildError> {
        if p.panic_in == "build" {
            panic!("test.panicky panics in build");
        }
        Ok(Panicky {
            out,
            panic_in: p.panic_in.clone(),
        })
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
    r.register::<Panicky>().unwrap();
    r.register::<StopProbe>().unwrap();
    r.register::<Aloof>().unwrap();
    r.register::<Probe>().unwrap();
    r
}

/// What `test.stop_probe` components saw, by their `probe` param: ticks stepped, and whether their
/// `stop` ran (a driver's `stop` is where it reaches its safe state).
pub static PROBES: std::sync::Mutex<Vec<(String, u64, bool)>> = std::sync::Mutex::new(Vec::new());

/// The record of the probe named `probe`, if its `stop` ran.
pub fn probe_stopped(probe: &str) -> Option<u64> {
    let seen = PROBES.lock().unwrap_or_else(|e| e.into_inner());
    seen.iter()
        .find(|(name, _, stopped)| name == probe && *stopped)
        .map(|(_, ticks, _)| *ticks)
}

/// `test.stop_probe`: counts its ticks and records them in [`PROBES`] when its `stop` runs, as a
/// driver's safe stop would be observed.
pub struct StopProbe {
    out: Output,
    probe: String,
    ticks: u64,
}
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StopProbeParams {
    pub probe: String,
}
impl Component for StopProbe {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.ticks += 1;
        ctx.output(self.out).fill(self.ticks as f64);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), ComponentError> {
        let mut seen = PROBES.lock().unwrap_or_else(|e| e.into_inner());
        seen.push((self.probe.clone(), self.ticks, true));
        Ok(())
    }
}
impl ComponentKind for StopProbe {
    type Params = StopProbeParams;
    type Ports = Output;
    const KIND: &'static str = "test.stop_probe";
    const DOC: &'static str = "Records its ticks when stopped.";
    fn declare(_: &StopProbeParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        Ok(cx.output("out", 1, "tick count"))
    }
    fn build(p: &StopProbeParams, out: Output, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(StopProbe {
            out,
            probe: p.probe.clone(),
            ticks: 0,
        })
    }
}

/// `test.aloof`: a ramp whose kind asks for a thread of its own (`OWN_THREAD`), as an embedded
/// interpreter's does.
pub struct Aloof(Ramp);
impl Component for Aloof {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.0.step(ctx)
    }
}
impl ComponentKind for Aloof {
    type Params = NoParams;
    type Ports = Output;
    const KIND: &'static str = "test.aloof";
    const DOC: &'static str = "A ramp on a thread of its own.";
    const OWN_THREAD: bool = true;
    fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<Output, BuildError> {
        Ok(cx.output("out", 1, "t"))
    }
    fn build(_: &NoParams, out: Output, _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Aloof(Ramp { out, offset: 0.0 }))
    }
}
