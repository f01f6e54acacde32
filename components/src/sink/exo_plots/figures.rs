//! Drawing and writing the figures of [`super`] (`sink.exo_plots`): plotters' SVG backend into a
//! string ([`crate::shared::figure`]: one legend below the panels, the caption in the SVG
//! `<title>`), the data as CSV, each file written atomically.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

use plotters::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::figure::{
    svg, time_range, value_range, with_legend_below, Area, DrawResult, PALETTE,
};

/// One recorded instant.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Graph time, s.
    pub t: f64,
    /// The hand point, m (Σ₀).
    pub hand: [f64; 3],
    /// The intended hand point, m (Σ₀).
    pub intended: [f64; 3],
    /// Eq. 1's features, fractions of MVC.
    pub features: [f64; 16],
    /// The motor torques, N·m.
    pub motor: [f64; 7],
}

/// The value axes of the three figures, when the graph fixes them (e.g. the same for the
/// conventional and the proposed controller, so that their figures compare); each is the data's
/// range otherwise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// (a)'s x, y and z axes, [low, high] m each.
    #[serde(default)]
    pub hand_m: Option<[[f64; 2]; 3]>,
    /// (b)'s axis, [low, high] fractions of MVC.
    #[serde(default)]
    pub features: Option<[f64; 2]>,
    /// (c)'s axis, [low, high] N·m.
    #[serde(default)]
    pub motor_nm: Option<[f64; 2]>,
}

/// The largest axis bound accepted, in the axis' unit.
pub const MAX_AXIS: f64 = 1e6;

impl Axes {
    /// The first axis that is not a finite [low, high] with low < high within ±[`MAX_AXIS`]: its
    /// key and its value.
    pub fn invalid(&self) -> Option<(String, [f64; 2])> {
        let hand = self.hand_m.iter().flat_map(|h| {
            h.iter()
                .enumerate()
                .map(|(i, r)| (format!("axes.hand_m[{i}]"), *r))
        });
        let rest = [
            ("axes.features", self.features),
            ("axes.motor_nm", self.motor_nm),
        ]
        .into_iter()
        .filter_map(|(k, r)| r.map(|r| (k.to_string(), r)));
        hand.chain(rest).find(|(_, [lo, hi])| {
            !(lo.is_finite() && hi.is_finite() && lo < hi && lo.abs().max(hi.abs()) <= MAX_AXIS)
        })
    }
}

/// The files written, in `dir`.
pub const FILES: [&str; 6] = [
    "fig_a_hand.svg",
    "fig_a_hand.csv",
    "fig_b_emg.svg",
    "fig_b_emg.csv",
    "fig_c_motor.svg",
    "fig_c_motor.csv",
];

/// The seven motors' colours (and the intended hand's, the features').
const COLOURS: [RGBColor; 7] = PALETTE;

/// Writes the three figures and their CSV files into `dir` (created if missing), on `axes` where
/// they are given.
pub fn write_all(dir: &Path, samples: &[Sample], axes: &Axes) -> DrawResult {
    std::fs::create_dir_all(dir)?;
    let write = |name: &str, text: &str| {
        crate::shared::files::write_atomically(&dir.join(name), text.as_bytes())
    };
    let caption = |what: &str| format!("{what}; data in the CSV of the same name");
    let a = caption(
        "(a) The hand position x, y and z (m, Σ₀) over time (s), actual (black) and intended (red)",
    );
    write(
        FILES[0],
        &svg((900, 930), &a, |r| draw_hand(r, samples, axes))?,
    )?;
    write(FILES[1], &hand_csv(samples))?;
    let b = caption(
        "(b) Eq. 1's RMS features of the 16 EMG channels (fractions of MVC) over time (s), one \
         panel per channel on a shared axis, ch. 12 (extensor carpi ulnaris) in red",
    );
    write(
        FILES[2],
        &svg((1200, 830), &b, |r| draw_emg(r, samples, axes))?,
    )?;
    write(
        FILES[3],
        &table_csv(samples, ("ch", "_rms_mvc", 16), |s| &s.features),
    )?;
    let c = caption("(c) The seven motor torque commands (N·m) over time (s)");
    write(
        FILES[4],
        &svg((900, 470), &c, |r| draw_motor(r, samples, axes))?,
    )?;
    write(
        FILES[5],
        &table_csv(samples, ("tau", "_nm", 7), |s| &s.motor),
    )?;
    Ok(())
}

/// A curve of a panel: its name, its line style, its (t, value) points.
type Curve = (String, ShapeStyle, Vec<(f64, f64)>);

/// One panel with a caption and axis names, and its curves (their legend is the figure's).
fn panel(
    area: &Area<'_>,
    caption: &str,
    (x, y): (Range<f64>, Range<f64>),
    y_desc: &str,
    curves: Vec<Curve>,
    font: u32,
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", font))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(52)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .draw()?;
    for (_, style, points) in curves {
        chart.draw_series(LineSeries::new(points, style))?;
    }
    Ok(())
}

/// (a): x, y, z of the hand, actual and intended, one panel each.
fn draw_hand(root: &Area<'_>, samples: &[Sample], axes: &Axes) -> DrawResult {
    let actual = BLACK.stroke_width(2);
    let intended = COLOURS[3].stroke_width(1);
    let root = with_legend_below(root, &[("actual", actual), ("intended", intended)])?;
    for (i, area) in root.split_evenly((3, 1)).iter().enumerate() {
        let axis = ["x", "y", "z"][i];
        let values = samples.iter().flat_map(|s| [s.hand[i], s.intended[i]]);
        let y = fixed_or(axes.hand_m.map(|h| h[i]), || value_range(values, 0.01));
        let curves = vec![
            (
                "actual".to_string(),
                actual,
                samples.iter().map(|s| (s.t, s.hand[i])).collect(),
            ),
            (
                "intended".to_string(),
                intended,
                samples.iter().map(|s| (s.t, s.intended[i])).collect(),
            ),
        ];
        panel(
            area,
            &format!("(a) hand position {axis}"),
            (times(samples), y),
            &format!("{axis} (m)"),
            curves,
            16,
        )?;
    }
    Ok(())
}

/// `fixed` as a range, or what `data` gives.
fn fixed_or(fixed: Option<[f64; 2]>, data: impl FnOnce() -> Range<f64>) -> Range<f64> {
    fixed.map_or_else(data, |[lo, hi]| lo..hi)
}

fn times(samples: &[Sample]) -> Range<f64> {
    time_range(samples.iter().map(|s| s.t))
}

/// (b): the 16 features, a small panel per channel on one scale; ch. 12 (ECU) in red.
fn draw_emg(root: &Area<'_>, samples: &[Sample], axes: &Axes) -> DrawResult {
    let top = samples
        .iter()
        .flat_map(|s| s.features)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let y = fixed_or(axes.features, || 0.0..(1.05 * top).max(0.01));
    let (other, ecu) = (COLOURS[0].stroke_width(1), COLOURS[3].stroke_width(1));
    let root = with_legend_below(
        root,
        &[
            ("RMS feature", other),
            ("ch. 12, extensor carpi ulnaris", ecu),
        ],
    )?;
    for (ch, area) in root.split_evenly((4, 4)).iter().enumerate() {
        let style = if ch == 11 { ecu } else { other };
        let points = samples.iter().map(|s| (s.t, s.features[ch])).collect();
        let curves = vec![(String::new(), style, points)];
        panel(
            area,
            &format!("(b) ch. {} RMS", ch + 1),
            (times(samples), y.clone()),
            "of MVC",
            curves,
            13,
        )?;
    }
    Ok(())
}

/// (c): the seven motor torques.
fn draw_motor(root: &Area<'_>, samples: &[Sample], axes: &Axes) -> DrawResult {
    let values = samples.iter().flat_map(|s| s.motor);
    let y = fixed_or(axes.motor_nm, || value_range(values, 0.1));
    let names: Vec<String> = (1..=7).map(|j| format!("motor {j}")).collect();
    let styles: Vec<ShapeStyle> = COLOURS.iter().map(|c| c.stroke_width(1)).collect();
    let legend: Vec<(&str, ShapeStyle)> = names
        .iter()
        .map(String::as_str)
        .zip(styles.iter().copied())
        .collect();
    let root = with_legend_below(root, &legend)?;
    let curves = (0..7)
        .map(|j| {
            (
                names[j].clone(),
                styles[j],
                samples.iter().map(|s| (s.t, s.motor[j])).collect(),
            )
        })
        .collect();
    panel(
        &root,
        "(c) motor torque commands",
        (times(samples), y),
        "torque (N·m)",
        curves,
        16,
    )
}

/// (a)'s data: time, the hand point and the intended one.
pub fn hand_csv(samples: &[Sample]) -> String {
    let mut s = String::from("time_s,x_m,y_m,z_m,intended_x_m,intended_y_m,intended_z_m\n");
    for r in samples {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.t, r.hand[0], r.hand[1], r.hand[2], r.intended[0], r.intended[1], r.intended[2]
        );
    }
    s
}

/// (b)'s or (c)'s data: time and the `n` columns `<prefix>k<suffix>`, k from 1, of what `pick` gives.
pub fn table_csv(
    samples: &[Sample],
    (prefix, suffix, n): (&str, &str, usize),
    pick: fn(&Sample) -> &[f64],
) -> String {
    let mut s = String::from("time_s");
    for k in 1..=n {
        let _ = write!(s, ",{prefix}{k}{suffix}");
    }
    s.push('\n');
    for r in samples {
        let _ = write!(s, "{}", r.t);
        for v in pick(r) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}
