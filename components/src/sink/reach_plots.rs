//! `sink.reach_plots`: the paper's Fig. 5 (hand paths with the motion-law lines) and Fig. 6 (distance
//! error over time) as SVG files, one pair per target, each with its data as CSV.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::P2;
use figures::{draw_errors, draw_paths, LineSample, PathSample};

/// Records every reach (phase 1 of the protocol labels) and, at `stop`, writes for each target
/// `fig5_T<k>.svg` — the true, ARMAX-only and corrected hand paths with the motion-law line drawn at
/// every tracker sample, one panel per speed, like the paper's Fig. 5 — and `fig6_T<k>.svg` — the
/// distance between estimate and true hand over the reach, with and without the correction, like Fig. 6.
/// Each figure's data is written beside it (`fig5_T<k>.csv`: speed, series, t_s, x_m, y_m — a
/// motion-law line as two rows, its start and its end; `fig6_T<k>.csv`: speed, series, t_s,
/// error_mm), and its caption is the SVG's `<title>`. The legend, every drawn series with the grey
/// motion-law lines, sits below the panels; the speed panels share their axes, and Fig. 5 draws x
/// and y on equal scales (a sideways error looks as large as it is).
///
/// Ports: inputs `protocol` (f64 × 4), `true_hand`, `armax_hand`, `corrected_hand` (f64 × 2, m), `line`
/// (f64 × 2: θ rad and 1 when the motion law trusts it, `corrector.motion_law`'s `line`), optional
/// `true_line_hand` (f64 × 2, m: the hand corrected with the true line, drawn as a third estimate).
/// No outputs.
///
/// Choices: paths are recorded every `every_s` (10 ms) and the line every `line_every_s` (1/30 s, the
/// tracker's period), each rounded to whole ticks (at least one), into buffers allocated at build time
/// for `max_samples` and `max_lines` (further samples are not kept). Lines are drawn from `start_m`
/// over `line_length_m`. Files are written atomically; the directory is relative to the graph file and created if missing.
///
/// Refused when the graph loads: periods that are not positive or longer than a day, a line length
/// that is not positive or longer than [`MAX_LINE_LENGTH_M`] (the figure's pixel arithmetic would
/// overflow), a start point that is not finite or farther than [`MAX_START_M`] from the origin,
/// buffers above [`MAX_SAMPLES`] or [`MAX_LINES`], and a `dir` that is an existing file.
pub struct ReachPlots {
    ports: ReachPlotsPorts,
    dir: PathBuf,
    start: P2,
    line_length: f64,
    every_ticks: u64,
    line_every_ticks: u64,
    paths: Vec<PathSample>,
    lines: Vec<LineSample>,
    reach_tick: u64,
    current_trial: u32,
    reach_start_s: f64,
}

#[derive(Clone, Copy, Debug)]
pub struct ReachPlotsPorts {
    protocol: Input,
    true_hand: Input,
    armax_hand: Input,
    corrected_hand: Input,
    line: Input,
    true_line_hand: Input,
}

/// The most path samples kept (`max_samples`; about 100 bytes each, allocated at build time).
pub const MAX_SAMPLES: usize = 1_000_000;
/// The most motion-law lines kept (`max_lines`; 24 bytes each, allocated at build time).
pub const MAX_LINES: usize = 1_000_000;
/// The longest recording period accepted (`every_s`, `line_every_s`): a day, s.
pub const MAX_PERIOD_S: f64 = 86_400.0;
/// The longest line accepted (`line_length_m`), m: a reach is under a metre, and far longer lines
/// would map past the pixel range of the figure.
pub const MAX_LINE_LENGTH_M: f64 = 10.0;
/// The farthest start point accepted (`start_m`, each coordinate), m.
pub const MAX_START_M: f64 = 100.0;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReachPlotsParams {
    /// Directory for the SVG files, relative to the graph file.
    pub dir: PathBuf,
    /// The start point the motion-law lines pass through, m (each coordinate within ±100 m).
    pub start_m: P2,
    /// The length the motion-law lines are drawn with, m (positive, at most 10 m).
    #[serde(default = "line_length")]
    pub line_length_m: f64,
    /// The period the hand paths are recorded at, s (positive, at most a day).
    #[serde(default = "every")]
    pub every_s: f64,
    /// The period the motion-law line is recorded at, s (positive, at most a day).
    #[serde(default = "line_every")]
    pub line_every_s: f64,
    /// The most path samples kept (at most 1 000 000).
    #[serde(default = "max_samples")]
    pub max_samples: usize,
    /// The most lines kept (at most 1 000 000).
    #[serde(default = "max_lines")]
    pub max_lines: usize,
}

fn line_length() -> f64 {
    0.35
}
fn every() -> f64 {
    0.01
}
fn line_every() -> f64 {
    1.0 / 30.0
}
fn max_samples() -> usize {
    20_000
}
fn max_lines() -> usize {
    10_000
}

impl ReachPlotsParams {
    /// Refuses, at its key, a param that would make no figure, overflow its drawing or allocate
    /// without bound.
    fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        let in_range = |name: &str, v: f64, max: f64, unit: &str| {
            if v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(BuildError::param(
                    name,
                    format!("must be positive and at most {max} {unit}, not {v:?}"),
                ))
            }
        };
        in_range("every_s", self.every_s, MAX_PERIOD_S, "s (a day)")?;
        in_range("line_every_s", self.line_every_s, MAX_PERIOD_S, "s (a day)")?;
        in_range("line_length_m", self.line_length_m, MAX_LINE_LENGTH_M, "m")?;
        if let Some(i) = self
            .start_m
            .iter()
            .position(|v| !(v.is_finite() && v.abs() <= MAX_START_M))
        {
            return Err(BuildError::param(
                &format!("start_m[{i}]"),
                format!(
                    "must be a finite coordinate within ±{MAX_START_M} m, not {:?}",
                    self.start_m[i]
                ),
            ));
        }
        for (name, count, max) in [
            ("max_samples", self.max_samples, MAX_SAMPLES),
            ("max_lines", self.max_lines, MAX_LINES),
        ] {
            if count > max {
                return Err(BuildError::param(
                    name,
                    format!(
                        "must be at most {max} (allocated when the graph is built), not {count}"
                    ),
                ));
            }
        }
        crate::shared::checks::output_dir(cx, &self.dir, &[])?;
        Ok(())
    }
}

/// `period_s` in whole ticks of `hz`, at least one.
fn ticks(period_s: f64, hz: f64) -> u64 {
    ((period_s * hz).round() as u64).max(1)
}

impl ComponentKind for ReachPlots {
    type Params = ReachPlotsParams;
    type Ports = ReachPlotsPorts;
    const KIND: &'static str = "sink.reach_plots";
    const DOC: &'static str =
        "Writes Fig. 5/Fig. 6-style SVGs per target: hand paths with motion-law lines, error over time.";

    fn declare(
        p: &ReachPlotsParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ReachPlotsPorts, BuildError> {
        p.check(cx)?;
        Ok(ReachPlotsPorts {
            protocol: cx.input("protocol", 4, "trial, target, speed, phase"),
            true_hand: cx.input("true_hand", 2, "true hand point, m"),
            armax_hand: cx.input("armax_hand", 2, "ARMAX-only hand point, m"),
            corrected_hand: cx.input("corrected_hand", 2, "corrected hand point, m"),
            line: cx.input("line", 2, "motion-law line θ, rad; trusted flag"),
            true_line_hand: cx.optional_input(
                "true_line_hand",
                2,
                "hand point corrected with the true reach line, m",
            ),
        })
    }

    fn build(
        p: &ReachPlotsParams,
        ports: ReachPlotsPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let hz = env.rate.as_hz_f64();
        Ok(ReachPlots {
            ports,
            dir: env.resolve(&p.dir),
            start: p.start_m,
            line_length: p.line_length_m,
            every_ticks: ticks(p.every_s, hz),
            line_every_ticks: ticks(p.line_every_s, hz),
            paths: Vec::with_capacity(p.max_samples),
            lines: Vec::with_capacity(p.max_lines),
            reach_tick: 0,
            current_trial: 0,
            reach_start_s: 0.0,
        })
    }
}

impl Component for ReachPlots {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let drawn = [
            ports.protocol,
            ports.true_hand,
            ports.armax_hand,
            ports.corrected_hand,
            ports.line,
        ];
        if drawn.iter().any(|&input| ctx.stamp(input).is_none()) {
            return Ok(());
        }
        let prot = ctx.read(ports.protocol);
        let (trial, phase) = (prot[0] as u32, prot[3] as u32);
        if phase != 1 || trial == 0 {
            return Ok(());
        }
        let now = ctx.now().as_secs_f64();
        if trial != self.current_trial {
            self.current_trial = trial;
            self.reach_tick = 0;
            self.reach_start_s = now;
        }
        let (target, speed) = (prot[1] as u32, prot[2] as u32);
        let t = now - self.reach_start_s;
        let xy = |v: &[f64]| [v[0], v[1]];
        if self.reach_tick.is_multiple_of(self.every_ticks)
            && self.paths.len() < self.paths.capacity()
        {
            self.paths.push(PathSample {
                target,
                speed,
                t,
                truth: xy(ctx.read(ports.true_hand)),
                armax: xy(ctx.read(ports.armax_hand)),
                corrected: xy(ctx.read(ports.corrected_hand)),
                true_line: ctx.read_if_any(ports.true_line_hand).map(xy),
            });
        }
        let line = ctx.read(ports.line);
        if self.reach_tick.is_multiple_of(self.line_every_ticks)
            && line[1] == 1.0
            && self.lines.len() < self.lines.capacity()
        {
            self.lines.push(LineSample {
                target,
                speed,
                t,
                theta_rad: line[0],
            });
        }
        self.reach_tick += 1;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if self.paths.is_empty() {
            return Ok(());
        }
        std::fs::create_dir_all(&self.dir)?;
        let targets = self.paths.iter().map(|s| s.target).max().unwrap_or(0);
        for target in (1..=targets).filter(|t| self.paths.iter().any(|s| s.target == *t)) {
            let fig5 = self.dir.join(format!("fig5_T{target}.svg"));
            draw_paths(
                &fig5,
                target,
                &self.paths,
                &self.lines,
                self.start,
                self.line_length,
            )
            .map_err(|e| ComponentError::failed(format!("{}: {e}", fig5.display())))?;
            let fig6 = self.dir.join(format!("fig6_T{target}.svg"));
            draw_errors(&fig6, target, &self.paths)
                .map_err(|e| ComponentError::failed(format!("{}: {e}", fig6.display())))?;
        }
        Ok(())
    }
}

mod figures;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::scratch::ScratchDir;
    use myoflow_engine::{Harness, Rate};

    fn params(dir: PathBuf) -> ReachPlotsParams {
        ReachPlotsParams {
            dir,
            start_m: [0.3, 0.2],
            line_length_m: 0.3,
            every_s: 0.01,
            line_every_s: 0.03,
            max_samples: 1000,
            max_lines: 100,
        }
    }

    #[test]
    fn writes_one_pair_of_figures_per_target() {
        let scratch = ScratchDir::new("reach_plots_figures");
        let dir = scratch.path().join("figures");
        let mut h =
            Harness::new::<ReachPlots>(params(dir.clone()), Rate::hz(100).unwrap()).unwrap();
        let r = Rate::hz(100).unwrap();
        for k in 0..50u64 {
            let s = k as f64 / 50.0;
            let t = r.tick_time(k);
            h.feed("protocol", t, &[1.0, 2.0, 1.0, 1.0]).unwrap();
            h.feed("true_hand", t, &[0.3 + 0.2 * s, 0.2]).unwrap();
            h.feed("armax_hand", t, &[0.3 + 0.2 * s, 0.22]).unwrap();
            h.feed("corrected_hand", t, &[0.3 + 0.2 * s, 0.21]).unwrap();
            h.feed("line", t, &[0.05, 1.0]).unwrap();
            h.feed("true_line_hand", t, &[0.3 + 0.2 * s, 0.2]).unwrap();
        }
        h.run_ticks(50).unwrap();
        h.finish().unwrap();
        for name in ["fig5_T2.svg", "fig6_T2.svg"] {
            let svg = std::fs::read_to_string(dir.join(name)).unwrap();
            assert!(
                svg.starts_with("<svg") && svg.contains("T2, slow"),
                "{name}"
            );
            assert!(svg.contains("corrected"), "{name} has a legend");
            assert!(
                svg.contains("corrected, true line"),
                "{name} draws the true-line estimate"
            );
        }
        assert!(
            !dir.join("fig5_T1.svg").exists(),
            "a target without reaches gets no figure"
        );
    }

    /// The CSV beside each figure holds what the figure plots: every point of every series, and
    /// the motion-law lines' ends.
    #[test]
    fn the_data_beside_each_figure_is_the_plotted_series() {
        use crate::shared::figure::read_csv;
        let scratch = ScratchDir::new("reach_plots_csv");
        let dir = scratch.path().to_path_buf();
        let r = Rate::hz(100).unwrap();
        let mut h = Harness::new::<ReachPlots>(params(dir.clone()), r).unwrap();
        let hand = |k: u64| [0.3 + 0.004 * k as f64, 0.2];
        for k in 0..50u64 {
            let t = r.tick_time(k);
            h.feed("protocol", t, &[1.0, 2.0, 1.0, 1.0]).unwrap();
            h.feed("true_hand", t, &hand(k)).unwrap();
            h.feed("armax_hand", t, &[hand(k)[0], 0.22]).unwrap();
            h.feed("corrected_hand", t, &[hand(k)[0], 0.21]).unwrap();
            h.feed("line", t, &[0.05, 1.0]).unwrap();
        }
        h.run_ticks(50).unwrap();
        h.finish().unwrap();
        let rows = |name: &str| read_csv(&std::fs::read_to_string(dir.join(name)).unwrap());
        let num = |c: &String| c.parse::<f64>().unwrap();

        let fig5 = rows("fig5_T2.csv");
        assert_eq!(fig5[0], ["speed", "series", "t_s", "x_m", "y_m"]);
        let corrected: Vec<[f64; 3]> = fig5[1..]
            .iter()
            .filter(|r| r[0] == "slow" && r[1] == "corrected")
            .map(|r| [num(&r[2]), num(&r[3]), num(&r[4])])
            .collect();
        assert_eq!(corrected.len(), 50);
        for (k, [t, x, y]) in corrected.into_iter().enumerate() {
            assert!((t - k as f64 / 100.0).abs() < 1e-12, "t at {k}: {t}");
            assert_eq!([x, y], [hand(k as u64)[0], 0.21], "sample {k}");
        }
        let series: std::collections::BTreeSet<&str> =
            fig5[1..].iter().map(|r| r[1].as_str()).collect();
        assert_eq!(
            series.into_iter().collect::<Vec<_>>(),
            ["armax_only", "corrected", "motion_law_line", "true"]
        );
        let line: Vec<&Vec<String>> = fig5.iter().filter(|r| r[1] == "motion_law_line").collect();
        assert_eq!(line.len(), 2 * 17, "a line every 3 ticks, two ends each");
        assert_eq!([num(&line[0][3]), num(&line[0][4])], [0.3, 0.2]);
        assert_eq!(
            [num(&line[1][3]), num(&line[1][4])],
            [0.3 + 0.3 * 0.05f64.cos(), 0.2 + 0.3 * 0.05f64.sin()]
        );

        let fig6 = rows("fig6_T2.csv");
        assert_eq!(fig6[0], ["speed", "series", "t_s", "error_mm"]);
        let armax: Vec<f64> = fig6[1..]
            .iter()
            .filter(|r| r[1] == "armax_only")
            .map(|r| num(&r[3]))
            .collect();
        assert_eq!(armax.len(), 50);
        assert!(armax.iter().all(|e| (e - 20.0).abs() < 1e-9), "{armax:?}");

        let svg = std::fs::read_to_string(dir.join("fig5_T2.svg")).unwrap();
        assert!(svg.contains("<title>Fig. 5, target T2: "), "caption");
        assert!(
            svg.contains("motion-law line"),
            "the grey lines are in the legend"
        );
    }

    fn refused(p: ReachPlotsParams) -> String {
        Harness::new::<ReachPlots>(p, Rate::hz(100).unwrap())
            .err()
            .unwrap()
            .to_string()
    }

    #[test]
    fn buffers_above_their_cap_are_refused_before_anything_is_allocated() {
        let p = || params(PathBuf::from("unused"));
        assert_eq!(
            refused(ReachPlotsParams {
                max_lines: 1 << 32,
                ..p()
            }),
            "param `max_lines` must be at most 1000000 (allocated when the graph is built), not 4294967296"
        );
        assert_eq!(
            refused(ReachPlotsParams {
                max_samples: usize::MAX,
                ..p()
            }),
            format!(
                "param `max_samples` must be at most 1000000 (allocated when the graph is built), not {}",
                usize::MAX
            )
        );
        let at_caps = ReachPlotsParams {
            max_samples: MAX_SAMPLES,
            max_lines: MAX_LINES,
            ..p()
        };
        assert!(Harness::new::<ReachPlots>(at_caps, Rate::hz(100).unwrap()).is_ok());
    }

    #[test]
    fn periods_lengths_and_start_points_that_cannot_be_drawn_are_refused_at_their_key() {
        let p = || params(PathBuf::from("unused"));
        let cases = [
            (
                ReachPlotsParams {
                    every_s: 0.0,
                    ..p()
                },
                "param `every_s` must be positive and at most 86400 s (a day), not 0.0",
            ),
            (
                ReachPlotsParams {
                    every_s: f64::NAN,
                    ..p()
                },
                "param `every_s` must be positive and at most 86400 s (a day), not NaN",
            ),
            (
                ReachPlotsParams {
                    line_every_s: 1e308,
                    ..p()
                },
                "param `line_every_s` must be positive and at most 86400 s (a day), not 1e308",
            ),
            (
                ReachPlotsParams {
                    line_length_m: -1.0,
                    ..p()
                },
                "param `line_length_m` must be positive and at most 10 m, not -1.0",
            ),
            (
                ReachPlotsParams {
                    line_length_m: f64::INFINITY,
                    ..p()
                },
                "param `line_length_m` must be positive and at most 10 m, not inf",
            ),
            (
                ReachPlotsParams {
                    start_m: [0.3, f64::NAN],
                    ..p()
                },
                "param `start_m[1]` must be a finite coordinate within ±100 m, not NaN",
            ),
            (
                ReachPlotsParams {
                    start_m: [-1e308, 0.2],
                    ..p()
                },
                "param `start_m[0]` must be a finite coordinate within ±100 m, not -1e308",
            ),
        ];
        for (params, message) in cases {
            assert_eq!(refused(params), message);
        }
    }

    #[test]
    fn a_dir_that_is_a_file_is_refused() {
        let scratch = ScratchDir::new("reach_plots_dir_is_file");
        let file = scratch.write("figures", "not a directory");
        assert_eq!(
            refused(params(file.clone())),
            format!(
                "param `dir` `{}` is a file; name a directory",
                file.display()
            )
        );
    }

    /// A line as long as accepted, from the hand's own start point (the smallest figure) or from a
    /// start point as far as accepted, with a reach that does not move: the figure's pixel arithmetic
    /// stays in range.
    #[test]
    fn the_longest_line_and_the_farthest_start_are_drawn() {
        for (name, start_m) in [("near", [0.3, 0.2]), ("far", [-MAX_START_M, MAX_START_M])] {
            let scratch = ScratchDir::new(&format!("reach_plots_{name}"));
            let p = ReachPlotsParams {
                start_m,
                line_length_m: MAX_LINE_LENGTH_M,
                every_s: 5e-324,
                line_every_s: MAX_PERIOD_S,
                ..params(scratch.path().to_path_buf())
            };
            let mut h = Harness::new::<ReachPlots>(p, Rate::hz(100).unwrap()).unwrap();
            let r = Rate::hz(100).unwrap();
            for k in 0..5u64 {
                let t = r.tick_time(k);
                h.feed("protocol", t, &[1.0, 1.0, 1.0, 1.0]).unwrap();
                h.feed("true_hand", t, &[0.3, 0.2]).unwrap();
                h.feed("armax_hand", t, &[0.3, 0.2]).unwrap();
                h.feed("corrected_hand", t, &[0.3, 0.2]).unwrap();
                h.feed("line", t, &[0.05, 1.0]).unwrap();
            }
            h.run_ticks(5).unwrap();
            h.finish().unwrap();
            for figure in ["fig5_T1.svg", "fig6_T1.svg"] {
                let svg = std::fs::read_to_string(scratch.path().join(figure)).unwrap();
                assert!(svg.starts_with("<svg"), "{name}: {figure}");
            }
        }
    }
}
