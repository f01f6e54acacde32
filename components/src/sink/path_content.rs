//! `sink.path_content`: how much of each 2-D path lies above a frequency — the zig-zag a command asks a
//! robot to follow (issue 19, beyond the paper).

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::dsp::sos::{butterworth, PassBand, SosFilter};
use crate::shared::report::{only_targets, Labels, Report, Rows};

/// The most paths one sink measures.
pub const MAX_PATHS: usize = 16;

/// For every path (x, y), the RMS of its content above `cutoff_hz`: each coordinate through a causal
/// Butterworth high-pass of `order` at `cutoff_hz` (the design of [`crate::shared::dsp::sos`]),
/// settled at the path's first sample so that the start adds no step, and the RMS magnitude of the
/// filtered 2-D point, √(mean(h_x² + h_y²)), over the counted ticks: every tick, or with `protocol`
/// connected only the ticks of a trial (trial label > 0: rest, reach, hold and return), and with
/// `only_targets` only those of trials to these targets.
///
/// Ports: inputs one per name in `paths` (f64 × 2, m), optional `protocol` (f64 × 4, the session's
/// labels); output `rms_m` (f64 × paths, m: the RMS so far, published on counted ticks, in the order of
/// `paths`). At `stop` the table (Markdown, mm) goes to `table_path` (relative to the graph's
/// directory) and, with `print = true`, to standard output.
///
/// Choices: a high-pass filter rather than an FFT, so that the sink runs in a stream without keeping
/// the paths; its transition band lets a little of the content just below the cut-off through (−24 dB
/// an octave below at order 4), which a smooth reach's minimum-jerk profile, all below 2 Hz, does
/// not reach. A path counts from its first sample.
pub struct PathContent {
    paths: Vec<Input>,
    protocol: Input,
    rms: Output,
    names: Vec<String>,
    cutoff_hz: f64,
    filters: Vec<[SosFilter; 2]>,
    started: Vec<bool>,
    sum_sq: Vec<f64>,
    ticks: u64,
    only_targets: Vec<u32>,
    report: Report,
}

/// The handles of the ports (one input per path: their number is a param).
#[derive(Clone, Debug)]
pub struct PathContentPorts {
    paths: Vec<Input>,
    protocol: Input,
    rms: Output,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PathContentParams {
    /// The paths' input names, 1 to 16, distinct, none named `protocol`.
    pub paths: Vec<String>,
    /// The cut-off of the high-pass, Hz (positive, below half the component's rate).
    #[serde(default = "cutoff")]
    pub cutoff_hz: f64,
    /// The high-pass's order (1 to 64).
    #[serde(default = "order")]
    pub order: usize,
    /// Where to write the table, relative to the graph's directory; none by default.
    #[serde(default)]
    pub table_path: Option<PathBuf>,
    /// Also print the table on standard output at the end of the run.
    #[serde(default)]
    pub print: bool,
    /// With `protocol`, count only the trials to these targets (labels from 1); all when empty.
    #[serde(default)]
    pub only_targets: Vec<u32>,
}

fn cutoff() -> f64 {
    5.0
}
fn order() -> usize {
    4
}

impl ComponentKind for PathContent {
    type Params = PathContentParams;
    type Ports = PathContentPorts;
    const KIND: &'static str = "sink.path_content";
    const DOC: &'static str =
        "RMS content of 2-D paths above a cut-off (high-pass Butterworth), printed as a table.";

    fn declare(
        p: &PathContentParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<PathContentPorts, BuildError> {
        check_paths(&p.paths)?;
        butterworth(p.order, p.cutoff_hz, cx.rate().as_hz_f64(), PassBand::High)
            .map_err(|e| BuildError::param("cutoff_hz", e))?;
        if let Some(t) = &p.table_path {
            if cx.resolve_output("table_path", t)?.is_dir() {
                return Err(BuildError::param(
                    "table_path",
                    "is a directory; name a file in it",
                ));
            }
        }
        let paths = p
            .paths
            .iter()
            .map(|name| cx.input(name, 2, "a path (x, y), m"))
            .collect();
        let protocol = cx.optional_input(
            "protocol",
            4,
            "trial, target, speed, phase: only trial ticks count",
        );
        let names: Vec<&str> = p.paths.iter().map(String::as_str).collect();
        let rms = cx.named_output(
            "rms_m",
            &names,
            "each path's RMS content above the cut-off, m",
        );
        Ok(PathContentPorts {
            paths,
            protocol,
            rms,
        })
    }

    fn build(
        p: &PathContentParams,
        ports: PathContentPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let sections = butterworth(p.order, p.cutoff_hz, env.rate.as_hz_f64(), PassBand::High)
            .map_err(|e| BuildError::param("cutoff_hz", e))?;
        let n = p.paths.len();
        Ok(PathContent {
            paths: ports.paths,
            protocol: ports.protocol,
            rms: ports.rms,
            names: p.paths.clone(),
            cutoff_hz: p.cutoff_hz,
            filters: (0..n)
                .map(|_| {
                    [
                        SosFilter::new(sections.clone()),
                        SosFilter::new(sections.clone()),
                    ]
                })
                .collect(),
            started: vec![false; n],
            sum_sq: vec![0.0; n],
            ticks: 0,
            only_targets: p.only_targets.clone(),
            report: Report {
                path: p.table_path.as_ref().map(|t| env.resolve(t)),
                print: p.print,
            },
        })
    }
}

/// Refuses no paths, too many, a repeated name or one that is the `protocol` input's.
fn check_paths(paths: &[String]) -> Result<(), BuildError> {
    if paths.is_empty() || paths.len() > MAX_PATHS {
        return Err(BuildError::param(
            "paths",
            format!("must name 1 to {MAX_PATHS} paths"),
        ));
    }
    for (k, name) in paths.iter().enumerate() {
        if name == "protocol" || paths[..k].contains(name) {
            return Err(BuildError::param(
                &format!("paths[{k}]"),
                format!("`{name}` is taken (names are distinct and not `protocol`)"),
            ));
        }
    }
    Ok(())
}

impl PathContent {
    /// The RMS so far of path `k`, m.
    fn rms_of(&self, k: usize) -> f64 {
        (self.sum_sq[k] / self.ticks.max(1) as f64).sqrt()
    }

    fn table(&self) -> String {
        let mut s = format!(
            "Hand paths' content above {} Hz (Butterworth high-pass, RMS over the trials{})\n\n\
             | path | above {} Hz (mm RMS) |\n|---|---|\n",
            self.cutoff_hz,
            if self.only_targets.is_empty() {
                String::new()
            } else {
                format!(" to targets {:?}", self.only_targets)
            },
            self.cutoff_hz
        );
        for (k, name) in self.names.iter().enumerate() {
            s.push_str(&format!("| {name} | {:.3} |\n", 1e3 * self.rms_of(k)));
        }
        s
    }
}

impl Component for PathContent {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let counted = match ctx.read_if_any(self.protocol) {
            Some(labels) => {
                let labels = only_targets(Labels::of(labels), &self.only_targets);
                labels.trial > 0
            }
            None => !ctx.is_connected(self.protocol),
        };
        if self.paths.iter().any(|&p| ctx.stamp(p).is_none()) {
            ctx.skip(self.rms);
            return Ok(());
        }
        for (k, &input) in self.paths.iter().enumerate() {
            let p = ctx.read(input);
            let [fx, fy] = &mut self.filters[k];
            if !self.started[k] {
                fx.settle_at(p[0]);
                fy.settle_at(p[1]);
                self.started[k] = true;
            }
            let (hx, hy) = (fx.process(p[0]), fy.process(p[1]));
            if counted {
                self.sum_sq[k] += hx * hx + hy * hy;
            }
        }
        if !counted {
            ctx.skip(self.rms);
            return Ok(());
        }
        self.ticks += 1;
        for k in 0..self.paths.len() {
            let v = self.rms_of(k);
            ctx.output(self.rms)[k] = v;
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        let table = self.table();
        Ok(self.report.finish(&Rows::<()>::with_capacity(0), &table)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use myoflow_engine::{Harness, Rate};

    fn harness(paths: &[&str]) -> Harness {
        let p = PathContentParams {
            paths: paths.iter().map(|s| s.to_string()).collect(),
            cutoff_hz: 5.0,
            order: 4,
            table_path: None,
            print: false,
            only_targets: Vec::new(),
        };
        Harness::new::<PathContent>(p, Rate::hz(1000).unwrap()).unwrap()
    }

    #[test]
    fn a_sine_above_the_cutoff_passes_and_one_below_is_removed() {
        // 2 mm amplitude at 20 Hz on x (RMS 1.414 mm) over a slow 0.5 Hz, 5 cm swing on y.
        let rate = Rate::hz(1000).unwrap();
        let mut h = harness(&["fast", "slow"]);
        let tau = std::f64::consts::TAU;
        let fast: Vec<[f64; 2]> = (0..4000)
            .map(|k| [0.3 + 0.002 * (tau * 20.0 * k as f64 / 1000.0).sin(), 0.2])
            .collect();
        let slow: Vec<[f64; 2]> = (0..4000)
            .map(|k| [0.3, 0.2 + 0.05 * (tau * 0.5 * k as f64 / 1000.0).sin()])
            .collect();
        h.feed_rows("fast", rate, &fast).unwrap();
        h.feed_rows("slow", rate, &slow).unwrap();
        h.run_ticks(4000).unwrap();
        let rms = h.last("rms_m").unwrap().unwrap();
        assert!((rms[0] - 0.002 / 2f64.sqrt()).abs() < 0.05e-3, "{rms:?}");
        // |H(0.5 Hz)| of a 4th-order high-pass at 5 Hz is 10⁻⁴ (5 cm → 5 µm RMS once settled); the
        // start-up transient of the swing's first cycles adds a little, all well under a millimetre.
        assert!(rms[1] < 0.2e-3, "{rms:?}");
    }

    #[test]
    fn with_a_protocol_only_the_trials_count() {
        // A 20 Hz wiggle outside the trial, a still path during it: nothing counted.
        let rate = Rate::hz(1000).unwrap();
        let mut h = harness(&["hand"]);
        let tau = std::f64::consts::TAU;
        let path: Vec<[f64; 2]> = (0..2000)
            .map(|k| {
                let w = if k < 1000 {
                    0.002 * (tau * 20.0 * k as f64 / 1000.0).sin()
                } else {
                    0.0
                };
                [w, 0.0]
            })
            .collect();
        let labels: Vec<[f64; 4]> = (0..2000)
            .map(|k| {
                if k < 1000 {
                    [0.0; 4]
                } else {
                    [1.0, 1.0, 1.0, 0.0]
                }
            })
            .collect();
        h.feed_rows("hand", rate, &path).unwrap();
        h.feed_rows("protocol", rate, &labels).unwrap();
        h.run_ticks(2000).unwrap();
        let out = h.output("rms_m").unwrap();
        assert_eq!(out.len(), 1000);
        // The filter's ringing after the wiggle stops decays within the first 100 ms of the trial.
        assert!(out.last().unwrap().1[0] < 0.2e-3, "{:?}", out.last());
    }

    #[test]
    fn paths_that_cannot_be_inputs_are_refused() {
        let refused = |toml: &str| {
            Harness::from_toml::<PathContent>(toml, Rate::hz(1000).unwrap())
                .err()
                .map(|e| e.to_string())
        };
        assert_eq!(
            refused("paths = []").as_deref(),
            Some("param `paths` must name 1 to 16 paths")
        );
        assert_eq!(
            refused("paths = [\"a\", \"a\"]").as_deref(),
            Some("param `paths[1]` `a` is taken (names are distinct and not `protocol`)")
        );
        assert!(refused("paths = [\"a\"]\ncutoff_hz = 600.0").is_some());
        assert!(refused("paths = [\"a\", \"b\"]").is_none());
    }
}
