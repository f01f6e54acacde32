//! `sink.emg_report`: a figure of EMG channels with their envelopes, and a table of per-channel
//! statistics and time-domain features, written when the run stops.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use figure::ChannelCurves;
use stats::{ChannelSeries, ChannelStats};

pub mod figure;
pub mod stats;

/// Records an EMG recording's processing at every tick on which `raw` has a new sample, and at
/// `stop` writes into `dir`:
/// - `emg.svg`: one panel per channel with the filtered signal and its two envelopes over time,
///   one legend below the panels, its caption in the SVG `<title>`; and its data, `emg.csv`:
///   `time_s`, then `<channel>_filtered_<unit>`, `_envelope_<unit>`, `_rms_<unit>` per channel;
/// - `channel_stats.csv`: one row per channel — the raw signal's mean, minimum and maximum; the
///   filtered signal's RMS, mean absolute value, waveform length and zero crossings over the run
///   ([`stats::ChannelStats`]); the envelopes' means and peaks (the RMS envelope's with its time).
///
/// Ports: inputs `raw` (the signal as recorded), `filtered` (band-passed), `envelope` (e.g. the
/// low-passed rectified signal), `rms` (e.g. a moving RMS), each f64 × `channel_names.len()`, in the
/// same unit (`unit`, for the axes). No outputs.
///
/// Choices: a tick is recorded only when `raw` has a new sample and every input has one, so a
/// replay that stops publishing at the end of its file ends the record there (its held last row is
/// not counted again). Samples go into a buffer allocated at build time for `max_samples` ticks;
/// later ones are not kept and a warning says how many. Files are written atomically; the directory
/// is relative to the graph file and created if missing.
///
/// Refused when the graph loads: no channel or more than [`MAX_CHANNELS`], an empty or repeated
/// channel name, a `unit` longer than 32 bytes, `max_samples` of 0 or above [`MAX_SAMPLES`], and a
/// `dir` that is a file or outside the directories a graph may write to.
pub struct EmgReport {
    ports: EmgReportPorts,
    dir: PathBuf,
    names: Vec<String>,
    unit: String,
    /// Recorded ticks, row-major: the time (s), then `raw`, `filtered`, `envelope`, `rms`.
    record: Vec<f64>,
    max_samples: usize,
    dropped: u64,
}

#[derive(Clone, Copy, Debug)]
pub struct EmgReportPorts {
    raw: Input,
    filtered: Input,
    envelope: Input,
    rms: Input,
}

/// The most channels (figure panels).
pub const MAX_CHANNELS: usize = 64;
/// The most recorded ticks × channels (`max_samples × channels`; 32 bytes each, allocated at build).
pub const MAX_SAMPLES: usize = 4_000_000;
/// The files written, in `dir`.
pub const FILES: [&str; 3] = ["emg.svg", "channel_stats.csv", "emg.csv"];

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EmgReportParams {
    /// Directory for the files, relative to the graph file.
    pub dir: PathBuf,
    /// One name per channel (1 to 64), for the panels and the table.
    pub channel_names: Vec<String>,
    /// The inputs' unit, for the axes (at most 32 bytes). Default `a.u.`.
    #[serde(default = "arbitrary_units")]
    pub unit: String,
    /// The most ticks recorded (at most 4 000 000 / channels). Default 60 000.
    #[serde(default = "max_samples")]
    pub max_samples: usize,
}

fn arbitrary_units() -> String {
    "a.u.".into()
}
fn max_samples() -> usize {
    60_000
}

impl EmgReportParams {
    /// Refuses, at its key, a param that would draw nothing or allocate without bound.
    fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        let n = self.channel_names.len();
        if n == 0 || n > MAX_CHANNELS {
            return Err(BuildError::param(
                "channel_names",
                format!("must name 1 to {MAX_CHANNELS} channels, not {n}"),
            ));
        }
        for (j, name) in self.channel_names.iter().enumerate() {
            if name.is_empty() || name.len() > 64 || self.channel_names[..j].contains(name) {
                return Err(BuildError::param(
                    &format!("channel_names[{j}]"),
                    "is empty, longer than 64 bytes, or appears twice",
                ));
            }
        }
        if self.unit.len() > 32 {
            return Err(BuildError::param("unit", "must be at most 32 bytes"));
        }
        if self.max_samples == 0 || self.max_samples > MAX_SAMPLES / n {
            return Err(BuildError::param(
                "max_samples",
                format!(
                    "must be 1 to {} for {n} channels ({MAX_SAMPLES} samples in all), not {}",
                    MAX_SAMPLES / n,
                    self.max_samples
                ),
            ));
        }
        crate::shared::checks::output_dir(cx, &self.dir, &FILES)?;
        Ok(())
    }
}

impl ComponentKind for EmgReport {
    type Params = EmgReportParams;
    type Ports = EmgReportPorts;
    const KIND: &'static str = "sink.emg_report";
    const DOC: &'static str =
        "Writes an SVG of EMG channels with their envelopes and a CSV of per-channel statistics and features.";

    fn declare(
        p: &EmgReportParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<EmgReportPorts, BuildError> {
        p.check(cx)?;
        let n = p.channel_names.len();
        Ok(EmgReportPorts {
            raw: cx.input("raw", n, "the signal as recorded"),
            filtered: cx.input("filtered", n, "the band-passed signal"),
            envelope: cx.input("envelope", n, "a linear envelope"),
            rms: cx.input("rms", n, "a moving-RMS envelope"),
        })
    }

    fn build(
        p: &EmgReportParams,
        ports: EmgReportPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let row = 1 + 4 * p.channel_names.len();
        Ok(EmgReport {
            ports,
            dir: env.resolve(&p.dir),
            names: p.channel_names.clone(),
            unit: p.unit.clone(),
            record: Vec::with_capacity(p.max_samples * row),
            max_samples: p.max_samples,
            dropped: 0,
        })
    }
}

impl Component for EmgReport {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let p = self.ports;
        let inputs = [p.raw, p.filtered, p.envelope, p.rms];
        if !ctx.has_new(p.raw) || inputs.iter().any(|&i| ctx.stamp(i).is_none()) {
            return Ok(());
        }
        let row = 1 + 4 * self.names.len();
        if self.record.len() >= self.max_samples * row {
            self.dropped += 1;
            return Ok(());
        }
        self.record.push(ctx.now().as_nanos() as f64 / 1e9);
        for input in inputs {
            self.record.extend_from_slice(ctx.read(input));
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if self.dropped > 0 {
            tracing::warn!(
                "sink.emg_report: {} ticks beyond max_samples = {} were not kept",
                self.dropped,
                self.max_samples
            );
        }
        self.write().map_err(|e| {
            ComponentError::failed(format!(
                "writing the report in `{}`: {e}",
                self.dir.display()
            ))
        })
    }
}

impl EmgReport {
    /// Signal `signal` (0 raw, 1 filtered, 2 envelope, 3 rms) of channel `ch`, every recorded tick.
    fn series(&self, signal: usize, ch: usize) -> Vec<f64> {
        let n = self.names.len();
        let column = 1 + signal * n + ch;
        self.record
            .chunks_exact(1 + 4 * n)
            .map(|r| r[column])
            .collect()
    }

    fn write(&self) -> Result<(), Box<dyn std::error::Error>> {
        let t: Vec<f64> = self
            .record
            .chunks_exact(1 + 4 * self.names.len())
            .map(|r| r[0])
            .collect();
        let mut table = String::from(stats::HEADER);
        table.push('\n');
        let mut curves = Vec::with_capacity(self.names.len());
        for (ch, name) in self.names.iter().enumerate() {
            let [raw, filtered, envelope, rms] = [0, 1, 2, 3].map(|s| self.series(s, ch));
            let series = ChannelSeries {
                raw: &raw,
                filtered: &filtered,
                envelope: &envelope,
                rms: &rms,
            };
            table.push_str(&ChannelStats::of(&series, &t).row(name));
            table.push('\n');
            let points = |v: &[f64]| t.iter().copied().zip(v.iter().copied()).collect();
            curves.push(ChannelCurves {
                name,
                filtered: points(&filtered),
                envelope: points(&envelope),
                rms: points(&rms),
            });
        }
        std::fs::create_dir_all(&self.dir)?;
        let write = |name: &str, text: &str| {
            crate::shared::files::write_atomically(&self.dir.join(name), text.as_bytes())
        };
        write(FILES[0], &figure::svg(&curves, &self.unit)?)?;
        write(FILES[1], &table)?;
        write(FILES[2], &figure::csv(&curves, &self.unit))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
