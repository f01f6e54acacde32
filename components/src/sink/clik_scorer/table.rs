//! The accumulators of [`super`] (`sink.clik_scorer`) and its table.

use std::fmt::Write as _;

use crate::shared::kinematics::pa10_arm5::{pose, Joints5, Pose4};
use crate::shared::kinematics::wrap_angle;

/// The two inverse kinematics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Biomimetic,
    Classic,
}

/// One method's sums over a segment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sums {
    /// Σ (q_robot − q_human)², deg², per joint.
    pub joint_sq: [f64; 5],
    /// Σ ‖position error‖², mm².
    pub position_sq: f64,
    /// Σ roll error², deg².
    pub roll_sq: f64,
    /// Ticks within 1 mm per axis and 1°.
    pub within: u64,
    /// The CLIK's (poses, converged poses, loops) at the segment's start and now.
    pub stats_start: [f64; 3],
    pub stats_now: [f64; 3],
}

/// A segment (a subject): its id, the scored ticks, both methods' sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub id: i64,
    pub ticks: u64,
    pub methods: [Sums; 2],
}

impl Segment {
    pub fn new(id: i64, biomimetic: [f64; 3], classic: [f64; 3]) -> Segment {
        let sums = |s: [f64; 3]| Sums {
            stats_start: s,
            stats_now: s,
            ..Sums::default()
        };
        Segment {
            id,
            ticks: 0,
            methods: [sums(biomimetic), sums(classic)],
        }
    }

    pub fn set_stats(&mut self, biomimetic: [f64; 3], classic: [f64; 3]) {
        self.methods[0].stats_now = biomimetic;
        self.methods[1].stats_now = classic;
    }

    /// Adds one tick of `method` (the ticks are counted on the biomimetic one).
    pub fn score(&mut self, method: Method, human: &Joints5, robot: &Joints5, target: &Pose4) {
        let m = &mut self.methods[method as usize];
        for j in 0..5 {
            let d = wrap_angle(robot[j] - human[j]).to_degrees();
            m.joint_sq[j] += d * d;
        }
        let p = pose(robot);
        let e = [target[0] - p[0], target[1] - p[1], target[2] - p[2]];
        let roll = wrap_angle(target[3] - p[3]).to_degrees();
        m.position_sq += 1e6 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        m.roll_sq += roll * roll;
        if e.iter().all(|v| v.abs() <= 1e-3) && roll.abs() <= 1.0 {
            m.within += 1;
        }
        if method == Method::Biomimetic {
            self.ticks += 1;
        }
    }
}

/// One table row's numbers: RMS per joint (deg), their mean, loops per converged pose, converged
/// share, position RMS (mm), roll RMS (deg), share of ticks within the threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub joint_rms_deg: [f64; 5],
    pub mean_rms_deg: f64,
    pub loops_per_pose: f64,
    pub converged: f64,
    pub position_rms_mm: f64,
    pub roll_rms_deg: f64,
    pub within: f64,
}

/// The row of `method` over `segments` pooled.
pub fn row(segments: &[Segment], method: usize) -> Row {
    let ticks: u64 = segments.iter().map(|s| s.ticks).sum();
    let n = (ticks as f64).max(1.0);
    let sum =
        |f: &dyn Fn(&Sums) -> f64| segments.iter().map(|s| f(&s.methods[method])).sum::<f64>();
    let joint_rms_deg = [0, 1, 2, 3, 4].map(|j| (sum(&|m| m.joint_sq[j]) / n).sqrt());
    let d = |k: usize| sum(&|m| m.stats_now[k] - m.stats_start[k]);
    let (poses, converged, loops) = (d(0), d(1), d(2));
    Row {
        joint_rms_deg,
        mean_rms_deg: joint_rms_deg.iter().sum::<f64>() / 5.0,
        loops_per_pose: if converged > 0.0 {
            loops / converged
        } else {
            f64::NAN
        },
        converged: if poses > 0.0 {
            converged / poses
        } else {
            f64::NAN
        },
        position_rms_mm: (sum(&|m| m.position_sq) / n).sqrt(),
        roll_rms_deg: (sum(&|m| m.roll_sq) / n).sqrt(),
        within: sum(&|m| m.within as f64) / n,
    }
}

const NAMES: [&str; 2] = ["biomimetic", "classic"];

fn push_row(text: &mut String, label: &str, method: usize, r: &Row) {
    let _ = write!(text, "| {label} | {} |", NAMES[method]);
    for v in r.joint_rms_deg {
        let _ = write!(text, " {v:.1} |");
    }
    let _ = writeln!(
        text,
        " {:.1} | {:.2} | {:.1} % | {:.2} | {:.2} | {:.1} % |",
        r.mean_rms_deg,
        r.loops_per_pose,
        100.0 * r.converged,
        r.position_rms_mm,
        r.roll_rms_deg,
        100.0 * r.within
    );
}

/// The Markdown table.
pub fn render(segments: &[Segment]) -> String {
    let mut t = String::from(
        "| segment | method | q1 RMS (deg) | q2 | q3 | q4 | q5 | mean | loops/pose | poses converged | position RMS (mm) | roll RMS (deg) | ticks within 1 mm/1° |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in segments {
        for m in 0..2 {
            push_row(
                &mut t,
                &s.id.to_string(),
                m,
                &row(std::slice::from_ref(s), m),
            );
        }
    }
    let (b, c) = (row(segments, 0), row(segments, 1));
    push_row(&mut t, "all", 0, &b);
    push_row(&mut t, "all", 1, &c);
    let _ = writeln!(
        t,
        "\nloops per pose, biomimetic / classic: {:.3} (the paper: about 1.10); mean RMS joint distance to the human, biomimetic / classic: {:.3}",
        b.loops_per_pose / c.loops_per_pose,
        b.mean_rms_deg / c.mean_rms_deg
    );
    t
}
