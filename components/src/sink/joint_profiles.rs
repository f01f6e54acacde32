//! `sink.joint_profiles`: five-joint angle profiles over time as SVG figures, like Artemiadis,
//! Katsiaris & Kyriakopoulos' Fig. 7 (human, biomimetic and classic robot joints) and Fig. 10 (the
//! generated motion), each with its data as CSV.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use figure::Sample;

pub mod figure;

/// Records up to three five-joint series every `every_s` and, at `stop`, writes into `dir` one
/// figure per segment: `<name>.svg` and `<name>.csv`, or `<name>_<segment>.svg/.csv` when the
/// `segment` input is connected (e.g. the subject's number): five panels q1 … q5 in degrees over
/// time, one curve per series, labelled by `labels` in one legend below the panels, the caption in
/// the SVG `<title>`; the CSV holds the plotted degrees.
///
/// Ports: inputs `first` (f64 × 5, rad), `second` and `third` (f64 × 5, rad; optional, one per
/// label beyond the first), `segment` (f64 × 1; optional). No outputs.
///
/// Choices: a sample is kept from the first tick every connected series has a value, into a buffer
/// allocated at build time (`max_samples`; later ones are counted, not kept); files are written
/// atomically. Refused when the graph loads: 1 or more than 3 labels wrong for the inputs, an
/// `every_s` not positive or over a day, `max_samples` above [`MAX_SAMPLES`], a `dir` that is a file
/// or outside where a graph may write.
pub struct JointProfiles {
    ports: JointProfilesPorts,
    dir: PathBuf,
    name: String,
    labels: Vec<String>,
    every_ticks: u64,
    ticks: u64,
    samples: Vec<Sample>,
    dropped: u64,
}

#[derive(Clone, Copy, Debug)]
pub struct JointProfilesPorts {
    first: Input,
    second: Input,
    third: Input,
    segment: Input,
}

/// The most samples kept (`max_samples`).
pub const MAX_SAMPLES: usize = 1_000_000;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointProfilesParams {
    /// Directory for the files, relative to the graph file.
    pub dir: PathBuf,
    /// The files' stem (letters, digits, `_`, `-`; 1 to 64). Default "profiles".
    #[serde(default = "default_name")]
    pub name: String,
    /// The series' names, 1 to 3 (`first`, `second`, `third` in order), each 1 to 32 characters.
    pub labels: Vec<String>,
    /// The recording period, s (positive, at most a day). Default 1/60.
    #[serde(default = "every")]
    pub every_s: f64,
    /// The most samples kept (at most 1 000 000). Default 100 000.
    #[serde(default = "max_samples")]
    pub max_samples: usize,
}

fn default_name() -> String {
    "profiles".into()
}
fn every() -> f64 {
    1.0 / 60.0
}
fn max_samples() -> usize {
    100_000
}

impl JointProfilesParams {
    fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        let name_ok = (1..=64).contains(&self.name.len())
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !name_ok {
            return Err(BuildError::param(
                "name",
                "must be 1 to 64 letters, digits, `_` or `-`",
            ));
        }
        if !(1..=3).contains(&self.labels.len())
            || self
                .labels
                .iter()
                .any(|l| !(1..=32).contains(&l.chars().count()))
        {
            return Err(BuildError::param(
                "labels",
                "must name 1 to 3 series, each 1 to 32 characters",
            ));
        }
        if !(self.every_s > 0.0 && self.every_s <= 86_400.0) {
            return Err(BuildError::param(
                "every_s",
                "must be positive and at most 86400 s (a day)",
            ));
        }
        if self.max_samples > MAX_SAMPLES {
            return Err(BuildError::param(
                "max_samples",
                format!("must be at most {MAX_SAMPLES} (allocated when the graph is built)"),
            ));
        }
        let files = ["svg", "csv"].map(|ext| format!("{}.{ext}", self.name));
        crate::shared::checks::output_dir(cx, &self.dir, &files.each_ref().map(String::as_str))?;
        Ok(())
    }
}

impl ComponentKind for JointProfiles {
    type Params = JointProfilesParams;
    type Ports = JointProfilesPorts;
    const KIND: &'static str = "sink.joint_profiles";
    const DOC: &'static str =
        "Writes Fig. 7/10-style SVGs of five joint-angle profiles (up to three series, one figure per segment) with CSV.";

    fn declare(
        p: &JointProfilesParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<JointProfilesPorts, BuildError> {
        p.check(cx)?;
        Ok(JointProfilesPorts {
            first: cx.input("first", 5, "the first series' q1…q5, rad"),
            second: cx.optional_input("second", 5, "the second series' q1…q5, rad"),
            third: cx.optional_input("third", 5, "the third series' q1…q5, rad"),
            segment: cx.optional_input("segment", 1, "which figure a sample belongs to"),
        })
    }

    fn build(
        p: &JointProfilesParams,
        ports: JointProfilesPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(JointProfiles {
            ports,
            dir: env.resolve(&p.dir),
            name: p.name.clone(),
            labels: p.labels.clone(),
            every_ticks: ((p.every_s * env.rate.as_hz_f64()).round() as u64).max(1),
            ticks: 0,
            samples: Vec::with_capacity(p.max_samples),
            dropped: 0,
        })
    }
}

impl Component for JointProfiles {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let p = self.ports;
        let inputs = [p.first, p.second, p.third];
        let n = self.labels.len();
        if inputs[..n].iter().any(|&i| ctx.stamp(i).is_none()) {
            return Ok(());
        }
        let due = self.ticks.is_multiple_of(self.every_ticks);
        self.ticks += 1;
        if !due {
            return Ok(());
        }
        if self.samples.len() == self.samples.capacity() {
            self.dropped += 1;
            return Ok(());
        }
        let mut series = [[0.0; 5]; 3];
        for (k, input) in inputs[..n].iter().enumerate() {
            series[k].copy_from_slice(ctx.read(*input));
        }
        let segment = if ctx.stamp(p.segment).is_some() {
            ctx.scalar(p.segment).round() as i64
        } else {
            i64::MIN
        };
        self.samples.push(Sample {
            t: ctx.now().as_secs_f64(),
            segment,
            series,
        });
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if self.dropped > 0 {
            tracing::warn!(
                "sink.joint_profiles: {} samples beyond max_samples were not kept",
                self.dropped
            );
        }
        self.write().map_err(|e| {
            ComponentError::failed(format!(
                "writing the figures in `{}`: {e}",
                self.dir.display()
            ))
        })
    }
}

impl JointProfiles {
    fn write(&self) -> Result<(), Box<dyn std::error::Error>> {
        std::fs::create_dir_all(&self.dir)?;
        let mut start = 0;
        while start < self.samples.len() {
            let seg = self.samples[start].segment;
            let len = self.samples[start..]
                .iter()
                .take_while(|s| s.segment == seg)
                .count();
            let part = &self.samples[start..start + len];
            let stem = if seg == i64::MIN {
                self.name.clone()
            } else {
                format!("{}_{seg}", self.name)
            };
            let title = format!("{} — {}", stem, self.labels.join(", "));
            let caption = format!(
                "{stem}: the joint angles q1 … q5 (deg) over time (s), {}; data in the CSV of \
                 the same name",
                self.labels.join(", ")
            );
            let write = |ext: &str, text: &str| {
                crate::shared::files::write_atomically(
                    &self.dir.join(format!("{stem}.{ext}")),
                    text.as_bytes(),
                )
            };
            write("svg", &figure::svg(&title, &caption, &self.labels, part)?)?;
            write("csv", &figure::csv(&self.labels, part))?;
            start += len;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::scratch::ScratchDir;
    use myoflow_engine::{Harness, Rate, Time};

    #[test]
    fn one_figure_per_segment_with_the_recorded_degrees() {
        let dir = ScratchDir::new("joint-profiles");
        let mut env = BuildEnv::standalone("plots", Rate::hz(60).unwrap(), 0);
        env.base_dir = dir.path().to_path_buf();
        let params = "dir = \"figs\"\nname = \"fig7\"\nlabels = [\"human\", \"robot\"]";
        let mut h = Harness::from_toml_in::<JointProfiles>(params, env).unwrap();
        let rate = Rate::hz(60).unwrap();
        for k in 0..4u64 {
            let t = rate.tick_time(k);
            h.feed("first", t, &[0.1 * k as f64; 5]).unwrap();
            h.feed("second", t, &[std::f64::consts::FRAC_PI_2; 5])
                .unwrap();
            h.feed("segment", t, &[if k < 2 { 1.0 } else { 2.0 }])
                .unwrap();
        }
        h.run_ticks(4).unwrap();
        h.finish().unwrap();
        let csv = std::fs::read_to_string(dir.path().join("figs/fig7_2.csv")).unwrap();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows.len(), 3, "{csv}");
        assert!(rows[0].starts_with("time_s,human_q1_deg"));
        let second: Vec<f64> = rows[1].split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            (second[1] - 0.2f64.to_degrees()).abs() < 1e-12 && (second[6] - 90.0).abs() < 1e-12
        );
        let svg = std::fs::read_to_string(dir.path().join("figs/fig7_1.svg")).unwrap();
        assert!(svg.contains(
            "<title>fig7_1: the joint angles q1 … q5 (deg) over time (s), human, robot;"
        ));
        for legend in ["human", "robot"] {
            assert_eq!(
                svg.matches(&format!(">\n{legend}\n</text>")).count(),
                1,
                "{legend}"
            );
        }
        let _ = Time::ZERO;
    }

    #[test]
    fn labels_that_do_not_fit_are_refused() {
        let err =
            Harness::from_toml::<JointProfiles>("dir = \"x\"\nlabels = []", Rate::hz(60).unwrap())
                .err()
                .unwrap()
                .to_string();
        assert!(err.contains("labels"), "{err}");
    }
}
