//! What [`super`] (`sink.exo_comparison`) sums tick by tick for each method, and the table it makes.

use std::fmt::Write as _;

/// ch. 12 of Table 1 (extensor carpi ulnaris), 0-based.
pub const CH12: usize = 11;

/// The scores of one method, per method in the `scores` output (prefix `a_` or `b_`), in this order.
pub const METHOD_COLUMNS: [&str; 13] = [
    "path_rms_m",
    "q1_rms_rad",
    "q2_rms_rad",
    "q3_rms_rad",
    "q4_rms_rad",
    "q5_rms_rad",
    "q6_rms_rad",
    "q7_rms_rad",
    "elbow_rms_rad",
    "wrist_rms_rad",
    "mean_ch12",
    "mean_emg",
    "safety_events",
];

/// The pair's columns after both methods'.
pub const PAIR_COLUMNS: [&str; 2] = ["difference_rms_m", "difference_max_m"];

/// One method's running sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MethodTally {
    pub ticks: u64,
    path_sq: f64,
    joint_sq: [f64; 7],
    features: [f64; 16],
    pub stopper_ticks: u64,
    /// The driver's and the monitor's running counts at the last tick.
    pub counts: [f64; 8],
    pub non_finite: u64,
}

/// One tick of one method.
pub struct MethodSample<'a> {
    pub hand: &'a [f64],
    pub intended_hand: &'a [f64],
    pub q: &'a [f64],
    pub intended_q: &'a [f64],
    pub features: &'a [f64],
    pub counts: [f64; 8],
    pub at_stopper: bool,
}

/// The distance between the points of two 12-wide hand poses, m.
pub fn point_distance(a: &[f64], b: &[f64]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

impl MethodTally {
    pub fn add(&mut self, s: &MethodSample<'_>) {
        let path = point_distance(s.hand, s.intended_hand);
        let errors: [f64; 7] = std::array::from_fn(|j| s.q[j] - s.intended_q[j]);
        let finite = path.is_finite()
            && errors.iter().all(|e| e.is_finite())
            && s.features.iter().all(|f| f.is_finite());
        self.counts = s.counts;
        self.stopper_ticks += s.at_stopper as u64;
        if !finite {
            self.non_finite += 1;
            return;
        }
        self.ticks += 1;
        self.path_sq += path * path;
        for (sq, e) in self.joint_sq.iter_mut().zip(errors) {
            *sq += e * e;
        }
        for (sum, f) in self.features.iter_mut().zip(s.features) {
            *sum += f;
        }
    }

    fn mean(&self, sum: f64) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            sum / self.ticks as f64
        }
    }

    /// RMS of the joints `joints` (0-based) together, rad.
    pub fn joints_rms(&self, joints: &[usize]) -> f64 {
        let sum: f64 = joints.iter().map(|&j| self.joint_sq[j]).sum();
        (self.mean(sum) / joints.len().max(1) as f64).sqrt()
    }

    /// Every safety event: the counts' growth from zero and the stopper ticks.
    pub fn events(&self) -> f64 {
        self.counts.iter().sum::<f64>() + self.stopper_ticks as f64
    }

    /// The values of [`METHOD_COLUMNS`].
    pub fn scores(&self) -> [f64; 13] {
        let mut out = [0.0; 13];
        out[0] = self.mean(self.path_sq).sqrt();
        for j in 0..7 {
            out[1 + j] = self.joints_rms(&[j]);
        }
        out[8] = self.joints_rms(&[0, 1, 2]);
        out[9] = self.joints_rms(&[4, 5, 6]);
        out[10] = self.mean(self.features[CH12]);
        out[11] = self.mean(self.features.iter().sum::<f64>()) / 16.0;
        out[12] = self.events();
        out
    }
}

/// The pair's hand-path difference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairTally {
    ticks: u64,
    sq: f64,
    pub max: f64,
}

impl PairTally {
    pub fn add(&mut self, distance: f64) {
        if distance.is_finite() {
            self.ticks += 1;
            self.sq += distance * distance;
            self.max = self.max.max(distance);
        }
    }
    pub fn rms(&self) -> f64 {
        match self.ticks {
            0 => 0.0,
            n => (self.sq / n as f64).sqrt(),
        }
    }
}

/// What the table says about the run.
pub struct TableText<'a> {
    pub title: &'a str,
    pub labels: &'a [String; 2],
    /// The joints the paper names (1-based).
    pub named_joints: &'a [usize],
    pub from_s: f64,
    pub to_s: f64,
}

fn change(a: f64, b: f64) -> String {
    if a == 0.0 {
        "–".into()
    } else {
        format!("{:+.1} %", 100.0 * (b - a) / a)
    }
}

/// The Markdown table: one row per method, the relative change, then the pair's hand-path difference.
pub fn format_table(t: &TableText<'_>, methods: &[MethodTally; 2], pair: &PairTally) -> String {
    let named: Vec<usize> = t.named_joints.iter().map(|j| j - 1).collect();
    let named_label = t
        .named_joints
        .iter()
        .map(|j| format!("q{j}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut s = format!(
        "\n{}: {} vs {}, {:.2}–{:.2} s. Joint-level intention error: RMS of the arm's joint angles \
         against the intended ones (°); effort: the mean eq. 1 feature (fraction of MVC)\n\n\
         | method | hand path RMS (mm) | q1 | q2 | q3 | q4 | q5 | q6 | q7 | elbow q1–q3 | wrist q5–q7 | \
         named ({named_label}) | EMG ch. 12 | EMG mean 16 ch | safety events |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        t.title, t.labels[0], t.labels[1], t.from_s, t.to_s
    );
    let rows: Vec<[f64; 14]> = methods
        .iter()
        .map(|m| {
            let v = m.scores();
            let mut r = [0.0; 14];
            r[0] = 1000.0 * v[0];
            for k in 1..10 {
                r[k] = v[k].to_degrees();
            }
            r[10] = m.joints_rms(&named).to_degrees();
            (r[11], r[12], r[13]) = (v[10], v[11], v[12]);
            r
        })
        .collect();
    for (label, r) in t.labels.iter().zip(&rows) {
        let _ = write!(s, "| {label} | {:.1} |", r[0]);
        for v in &r[1..11] {
            let _ = write!(s, " {v:.2} |");
        }
        let _ = writeln!(s, " {:.4} | {:.4} | {:.0} |", r[11], r[12], r[13]);
    }
    let _ = write!(s, "| change |");
    for (a, b) in rows[0].iter().zip(&rows[1]).take(13) {
        let _ = write!(s, " {} |", change(*a, *b));
    }
    let _ = writeln!(s, " {} |", change(rows[0][13], rows[1][13]));
    let _ = writeln!(
        s,
        "\nHand-path difference between the methods: RMS {:.1} mm, max {:.1} mm.",
        1000.0 * pair.rms(),
        1000.0 * pair.max
    );
    for (label, m) in t.labels.iter().zip(methods) {
        if m.non_finite > 0 {
            let _ = writeln!(s, "{label}: {} non-finite ticks not scored.", m.non_finite);
        }
    }
    s
}
