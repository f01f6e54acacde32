//! Drawing [`super`]'s figures: five panels (q1 … q5, degrees, over time), one curve per series,
//! plotters' SVG backend into a string; and the plotted data as CSV.

use std::fmt::Write as _;
use std::ops::Range;

use plotters::prelude::*;

/// One recorded instant: time (s), segment, and up to three series of five angles (rad).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub segment: i64,
    pub series: [[f64; 5]; 3],
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

const STYLES: [(RGBColor, u32); 3] = [
    (RGBColor(0, 0, 0), 2),
    (RGBColor(214, 39, 40), 2),
    (RGBColor(31, 119, 180), 2),
];

fn range_of(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = (0.05 * (hi - lo)).max(1.0);
    lo - pad..hi + pad
}

/// The SVG of `samples` (one segment's), `labels` naming the series drawn.
pub fn svg(
    title: &str,
    labels: &[String],
    samples: &[Sample],
) -> Result<String, Box<dyn std::error::Error>> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (900, 1100)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 20))?;
        for (j, area) in root.split_evenly((5, 1)).iter().enumerate() {
            draw_joint(area, j, labels, samples)?;
        }
        root.present()?;
    }
    Ok(text)
}

fn draw_joint(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    j: usize,
    labels: &[String],
    samples: &[Sample],
) -> DrawResult {
    let n = labels.len();
    let t0 = samples.first().map_or(0.0, |s| s.t);
    let t1 = samples.last().map_or(0.1, |s| s.t).max(t0 + 0.1);
    let values = samples
        .iter()
        .flat_map(|s| (0..n).map(move |k| s.series[k][j].to_degrees()));
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .x_label_area_size(26)
        .y_label_area_size(52)
        .build_cartesian_2d(t0..t1, range_of(values))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(format!("q{} (deg)", j + 1))
        .light_line_style(WHITE)
        .draw()?;
    for (k, label) in labels.iter().enumerate() {
        let (colour, width) = STYLES[k];
        let style = colour.stroke_width(width);
        let points = samples.iter().map(|s| (s.t, s.series[k][j].to_degrees()));
        chart
            .draw_series(LineSeries::new(points, style))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// time_s, then `<label>_q<j>_deg` for every series and joint.
pub fn csv(labels: &[String], samples: &[Sample]) -> String {
    let mut s = String::from("time_s");
    for l in labels {
        for j in 1..=5 {
            let _ = write!(s, ",{l}_q{j}_deg");
        }
    }
    s.push('\n');
    for r in samples {
        let _ = write!(s, "{}", r.t);
        for k in 0..labels.len() {
            for v in r.series[k] {
                let _ = write!(s, ",{}", v.to_degrees());
            }
        }
        s.push('\n');
    }
    s
}
