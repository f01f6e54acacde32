//! Drawing [`super`]'s figures: five panels (q1 … q5, degrees, over time), one curve per series,
//! plotters' SVG backend into a string ([`crate::shared::figure`]: one legend below the panels,
//! the caption in the SVG `<title>`); and the plotted data as CSV.

use std::fmt::Write as _;

use plotters::prelude::*;

use crate::shared::figure::{
    self, time_range, value_range, with_legend_below, Area, DrawResult, PALETTE,
};

/// One recorded instant: time (s), segment, and up to three series of five angles (rad).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub segment: i64,
    pub series: [[f64; 5]; 3],
}

const STYLES: [(RGBColor, u32); 3] = [(BLACK, 2), (PALETTE[3], 2), (PALETTE[0], 2)];

/// The SVG of `samples` (one segment's), `labels` naming the series drawn, under the heading
/// `title`, with `caption` as its `<title>`: one legend below the five panels.
pub fn svg(
    title: &str,
    caption: &str,
    labels: &[String],
    samples: &[Sample],
) -> Result<String, Box<dyn std::error::Error>> {
    let styles: Vec<ShapeStyle> = STYLES[..labels.len()]
        .iter()
        .map(|(colour, width)| colour.stroke_width(*width))
        .collect();
    let legend: Vec<(&str, ShapeStyle)> = labels
        .iter()
        .map(String::as_str)
        .zip(styles.iter().copied())
        .collect();
    figure::svg((900, 1130), caption, |root| {
        let root = root.titled(title, ("sans-serif", 20))?;
        let root = with_legend_below(&root, &legend)?;
        for (j, area) in root.split_evenly((5, 1)).iter().enumerate() {
            draw_joint(area, j, &styles, samples)?;
        }
        Ok(())
    })
}

fn draw_joint(area: &Area<'_>, j: usize, styles: &[ShapeStyle], samples: &[Sample]) -> DrawResult {
    let degrees = |s: &Sample, k: usize| s.series[k][j].to_degrees();
    let values = samples
        .iter()
        .flat_map(|s| (0..styles.len()).map(move |k| degrees(s, k)));
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .x_label_area_size(26)
        .y_label_area_size(52)
        .build_cartesian_2d(
            time_range(samples.iter().map(|s| s.t)),
            value_range(values, 1.0),
        )?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(format!("q{} (deg)", j + 1))
        .light_line_style(WHITE)
        .draw()?;
    for (k, style) in styles.iter().enumerate() {
        let points = samples.iter().map(|s| (s.t, degrees(s, k)));
        chart.draw_series(LineSeries::new(points, *style))?;
    }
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
