//! `sink.clik_scorer`: how human-like, how fast and how accurate the biomimetic and the classic
//! inverse kinematics are on the same human motion (Artemiadis, Katsiaris & Kyriakopoulos, section
//! 3.2.2 and Fig. 7): per joint the RMS distance between each robot's angles and the human's, the
//! loops each needed per pose, and each robot's pose error.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use table::{Method, Segment};

pub mod table;

/// Scores, at every tick (run it at the robots' rate) from `settle_s` after a segment (subject)
/// begins, each robot's five joints against the human's true angles (degrees, the
/// difference wrapped into (−180°, 180°]), and each robot's wrist pose ([`pose`] of its measured
/// joints) against the target (position error norm in mm, roll error in degrees, and the share of
/// ticks within footnote 5's 1 mm per axis and 1°). The loops per pose are the CLIKs' own counts
/// (their `stats`), differenced over the segment: the mean loops per converged pose and the share of
/// poses that converged before the next arrived. At `stop` it writes the table (Markdown) to
/// `table_path` and, with `print`, to standard output: one row per segment and method, then the
/// segments pooled, then the ratio of the methods' loops.
///
/// Ports (all inputs): `human` (f64 × 5, rad: the true angles), `target` (f64 × 4: m, m, m, rad),
/// `biomimetic`, `classic` (f64 × 5, rad: the two CLIKs' `joints`, or the first five of the
/// PA-10s' `measured` through `math.select`), `biomimetic_stats`,
/// `classic_stats` (f64 × 4: the CLIKs' `stats`), `segment` (f64 × 1, optional: e.g. the subject).
///
/// Refused when the graph loads: `settle_s` not from 0 to a day, `max_segments` not 1 to
/// [`MAX_SEGMENTS`], a `table_path` that is a directory or outside where a graph may write.
///
/// [`pose`]: crate::shared::kinematics::pa10_arm5::pose
pub struct ClikScorer {
    ports: ClikScorerPorts,
    settle_s: f64,
    segments: Vec<Segment>,
    current: Option<(i64, f64)>,
    dropped: u64,
    table_path: Option<PathBuf>,
    print: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct ClikScorerPorts {
    human: Input,
    target: Input,
    biomimetic: Input,
    classic: Input,
    biomimetic_stats: Input,
    classic_stats: Input,
    segment: Input,
}

/// The most segments scored.
pub const MAX_SEGMENTS: usize = 256;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClikScorerParams {
    /// Where to write the table, relative to the graph's directory; none by default.
    #[serde(default)]
    pub table_path: Option<PathBuf>,
    /// Also print the table at the end of the run.
    #[serde(default)]
    pub print: bool,
    /// Ticks this long after a segment begins are not scored (the robots converging from where the
    /// previous segment left them), s. Default 1.
    #[serde(default = "settle")]
    pub settle_s: f64,
    /// The most segments kept (allocated at build time, 1 to 256). Default 16.
    #[serde(default = "segments")]
    pub max_segments: usize,
}

fn settle() -> f64 {
    1.0
}
fn segments() -> usize {
    16
}

impl ComponentKind for ClikScorer {
    type Params = ClikScorerParams;
    type Ports = ClikScorerPorts;
    const KIND: &'static str = "sink.clik_scorer";
    const DOC: &'static str =
        "Biomimetic vs classic CLIK: per-joint RMS robot–human angle distance, loops per pose, pose error (table).";

    fn declare(
        p: &ClikScorerParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ClikScorerPorts, BuildError> {
        if !(p.settle_s >= 0.0 && p.settle_s <= 86_400.0) {
            return Err(BuildError::param(
                "settle_s",
                "must be from 0 to 86400 s (a day)",
            ));
        }
        if !(1..=MAX_SEGMENTS).contains(&p.max_segments) {
            return Err(BuildError::param(
                "max_segments",
                format!("must be from 1 to {MAX_SEGMENTS}"),
            ));
        }
        if let Some(t) = &p.table_path {
            if cx.resolve_output("table_path", t)?.is_dir() {
                return Err(BuildError::param(
                    "table_path",
                    "is a directory; name a file in it",
                ));
            }
        }
        Ok(ClikScorerPorts {
            human: cx.input("human", 5, "the human's true q1…q5, rad"),
            target: cx.input("target", 4, "p_d: m, m, m, rad"),
            biomimetic: cx.input("biomimetic", 5, "the biomimetic robot's q1…q5, rad"),
            classic: cx.input("classic", 5, "the classic robot's q1…q5, rad"),
            biomimetic_stats: cx.input("biomimetic_stats", 4, "the biomimetic CLIK's stats"),
            classic_stats: cx.input("classic_stats", 4, "the classic CLIK's stats"),
            segment: cx.optional_input("segment", 1, "the segment (subject) a tick belongs to"),
        })
    }

    fn build(
        p: &ClikScorerParams,
        ports: ClikScorerPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(ClikScorer {
            ports,
            settle_s: p.settle_s,
            segments: Vec::with_capacity(p.max_segments),
            current: None,
            dropped: 0,
            table_path: p.table_path.as_ref().map(|t| env.resolve(t)),
            print: p.print,
        })
    }
}

impl Component for ClikScorer {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let p = self.ports;
        let needed = [
            p.human,
            p.target,
            p.biomimetic,
            p.classic,
            p.biomimetic_stats,
            p.classic_stats,
        ];
        if needed.iter().any(|&i| ctx.stamp(i).is_none()) {
            return Ok(());
        }
        let now = ctx.now().as_secs_f64();
        let seg = if ctx.stamp(p.segment).is_some() {
            ctx.scalar(p.segment).round() as i64
        } else {
            0
        };
        let stats = |i: Input, ctx: &StepContext<'_>| {
            let s = ctx.read(i);
            [s[0], s[1], s[2]]
        };
        let (bs, cs) = (stats(p.biomimetic_stats, ctx), stats(p.classic_stats, ctx));
        if self.current.map(|c| c.0) != Some(seg) {
            self.current = Some((seg, now));
            if self.segments.len() == self.segments.capacity() {
                self.dropped += 1;
            } else {
                self.segments.push(Segment::new(seg, bs, cs));
            }
        }
        let Some((_, start)) = self.current else {
            return Ok(());
        };
        if self.dropped > 0 && self.segments.last().map(|s| s.id) != Some(seg) {
            return Ok(());
        }
        let Some(segment) = self.segments.last_mut() else {
            return Ok(());
        };
        segment.set_stats(bs, cs);
        if now - start < self.settle_s {
            return Ok(());
        }
        let five = |v: &[f64]| [v[0], v[1], v[2], v[3], v[4]];
        let human = five(ctx.read(p.human));
        let t = ctx.read(p.target);
        let target = [t[0], t[1], t[2], t[3]];
        segment.score(
            Method::Biomimetic,
            &human,
            &five(ctx.read(p.biomimetic)),
            &target,
        );
        segment.score(Method::Classic, &human, &five(ctx.read(p.classic)), &target);
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if self.dropped > 0 {
            tracing::warn!("sink.clik_scorer: segments beyond max_segments were not scored");
        }
        let text = table::render(&self.segments);
        if let Some(path) = &self.table_path {
            crate::shared::files::write_atomically(path, text.as_bytes()).map_err(|e| {
                ComponentError::failed(format!("writing `{}`: {e}", path.display()))
            })?;
        }
        if self.print {
            myoflow_engine::component::outputs::print_result(&text)
                .map_err(|e| ComponentError::failed(format!("printing the table: {e}")))?;
        }
        Ok(())
    }
}

#[cfg(test)]
#[path = "clik_scorer/tests.rs"]
mod tests;
