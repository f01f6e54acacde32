//! `sink.exo_plots`: the power-assist experiment's figures, like Hayashi, Kiguchi & Dubey's Figs. 7–8
//! — (a) the hand position, (b) the EMG signals, (c) the motor commands — as SVG files, each with the
//! plotted data beside it as CSV.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use figures::{Axes, Sample, FILES, MAX_AXIS};

pub mod figures;

/// Records the run every `every_s` and, at `stop`, writes into `dir`:
/// - `fig_a_hand.svg` and `.csv`: the hand point x, y, z (m, Σ₀) over time, actual (the driver's
///   `hand_pose`) and intended (the wearer's), one panel per coordinate — the paper's panel (a);
/// - `fig_b_emg.svg` and `.csv`: eq. 1's 16 normalised RMS features (fractions of MVC) over time, one
///   small panel per channel of Table 1 on a common scale — panel (b) (the paper plots the EMG; the
///   features are what the controller reads);
/// - `fig_c_motor.svg` and `.csv`: the 7 motor torques (N·m) over time — panel (c) (the paper plots
///   the motors' input voltage; the simulated motors take torque, and their torque is the command).
///
/// Ports: inputs `hand`, `intended_hand` (f64 × 12: x, y, z m, r11…r33), `features` (f64 × 16,
/// fractions of MVC), `motor_torque` (f64 × 7, N·m). No outputs.
///
/// Each figure has one legend below its panels and its caption in the SVG `<title>`; the value
/// axes are the data's or, given as `axes`, fixed (the same for a graph's conventional and
/// proposed runs, so that their figures share their axes).
///
/// Choices: samples are recorded every `every_s` (10 ms), rounded to whole ticks (at least one), from
/// the first tick every input has a sample, into a buffer allocated at build time for `max_samples`
/// (later samples are not kept; a warning says so). Files are written atomically (a reader never
/// sees half a figure); the directory is relative to the graph file and created if missing.
///
/// Refused when the graph loads: an `every_s` that is not positive or longer than a day, a
/// `max_samples` above [`MAX_SAMPLES`], an axis that is not an increasing pair of finite bounds,
/// and a `dir` that is an existing file or outside the directories a graph may write to.
pub struct ExoPlots {
    ports: ExoPlotsPorts,
    dir: PathBuf,
    axes: Axes,
    every_ticks: u64,
    samples: Vec<Sample>,
    dropped: u64,
    recorded_ticks: u64,
}

#[derive(Clone, Copy, Debug)]
pub struct ExoPlotsPorts {
    hand: Input,
    intended_hand: Input,
    features: Input,
    motor_torque: Input,
}

/// The most samples kept (`max_samples`; 240 bytes each, allocated at build time).
pub const MAX_SAMPLES: usize = 1_000_000;
/// The longest recording period accepted (`every_s`): a day, s.
pub const MAX_PERIOD_S: f64 = 86_400.0;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExoPlotsParams {
    /// Directory for the SVG and CSV files, relative to the graph file.
    pub dir: PathBuf,
    /// The recording period, s (positive, at most a day). Default 0.01.
    #[serde(default = "every")]
    pub every_s: f64,
    /// The most samples kept (at most 1 000 000). Default 20 000 (200 s at 10 ms).
    #[serde(default = "max_samples")]
    pub max_samples: usize,
    /// Fixed value axes — give the compared runs of a graph (conventional and proposed) the same,
    /// so that their figures compare: `hand_m = [[x0, x1], [y0, y1], [z0, z1]]`, `features = [lo,
    /// hi]` (fractions of MVC), `motor_nm = [lo, hi]`. An axis not given is its data's range; data
    /// beyond a fixed axis is clipped at the plot's edge.
    #[serde(default)]
    pub axes: Axes,
}

fn every() -> f64 {
    0.01
}
fn max_samples() -> usize {
    20_000
}

impl ExoPlotsParams {
    /// Refuses, at its key, a param that would record nothing or allocate without bound.
    fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        if !(self.every_s > 0.0 && self.every_s <= MAX_PERIOD_S) {
            return Err(BuildError::param(
                "every_s",
                format!(
                    "must be positive and at most {MAX_PERIOD_S} s (a day), not {:?}",
                    self.every_s
                ),
            ));
        }
        if self.max_samples > MAX_SAMPLES {
            return Err(BuildError::param(
                "max_samples",
                format!(
                    "must be at most {MAX_SAMPLES} (allocated when the graph is built), not {}",
                    self.max_samples
                ),
            ));
        }
        if let Some((key, [lo, hi])) = self.axes.invalid() {
            return Err(BuildError::param(
                &key,
                format!(
                    "must be [low, high] with low < high, both finite and within ±{MAX_AXIS}, not [{lo:?}, {hi:?}]"
                ),
            ));
        }
        crate::shared::checks::output_dir(cx, &self.dir, &FILES)?;
        Ok(())
    }
}

impl ComponentKind for ExoPlots {
    type Params = ExoPlotsParams;
    type Ports = ExoPlotsPorts;
    const KIND: &'static str = "sink.exo_plots";
    const DOC: &'static str =
        "Writes Fig. 7/8-style SVGs (hand position vs intended, EMG features, motor torques), each with its data as CSV.";

    fn declare(
        p: &ExoPlotsParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ExoPlotsPorts, BuildError> {
        p.check(cx)?;
        Ok(ExoPlotsPorts {
            hand: cx.input("hand", 12, "the actual hand frame (x, y, z m, R)"),
            intended_hand: cx.input(
                "intended_hand",
                12,
                "the intended hand frame (x, y, z m, R)",
            ),
            features: cx.input("features", 16, "eq. 1's features, fractions of MVC"),
            motor_torque: cx.input("motor_torque", 7, "the motors' torques, N·m"),
        })
    }

    fn build(p: &ExoPlotsParams, ports: ExoPlotsPorts, env: &BuildEnv) -> Result<Self, BuildError> {
        let hz = env.rate.as_hz_f64();
        Ok(ExoPlots {
            ports,
            dir: env.resolve(&p.dir),
            axes: p.axes,
            every_ticks: ((p.every_s * hz).round() as u64).max(1),
            samples: Vec::with_capacity(p.max_samples),
            dropped: 0,
            recorded_ticks: 0,
        })
    }
}

impl Component for ExoPlots {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let p = self.ports;
        let inputs = [p.hand, p.intended_hand, p.features, p.motor_torque];
        if inputs.iter().any(|&i| ctx.stamp(i).is_none()) {
            return Ok(());
        }
        let due = self.recorded_ticks.is_multiple_of(self.every_ticks);
        self.recorded_ticks += 1;
        if !due {
            return Ok(());
        }
        if self.samples.len() == self.samples.capacity() {
            self.dropped += 1;
            return Ok(());
        }
        let three = |v: &[f64]| [v[0], v[1], v[2]];
        let mut features = [0.0; 16];
        features.copy_from_slice(ctx.read(p.features));
        let mut motor = [0.0; 7];
        motor.copy_from_slice(ctx.read(p.motor_torque));
        self.samples.push(Sample {
            t: ctx.now().as_secs_f64(),
            hand: three(ctx.read(p.hand)),
            intended: three(ctx.read(p.intended_hand)),
            features,
            motor,
        });
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if self.dropped > 0 {
            tracing::warn!(
                "sink.exo_plots: {} samples beyond max_samples = {} were not kept",
                self.dropped,
                self.samples.capacity()
            );
        }
        figures::write_all(&self.dir, &self.samples, &self.axes).map_err(|e| {
            ComponentError::failed(format!(
                "writing the figures in `{}`: {e}",
                self.dir.display()
            ))
        })
    }
}

#[cfg(test)]
mod tests;
