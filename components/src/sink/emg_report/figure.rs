//! The figure of [`super`] (`sink.emg_report`): one panel per channel with the filtered EMG and its
//! two envelopes over time, drawn with plotters' SVG backend into a string.

use std::ops::Range;

use plotters::prelude::*;

/// One channel's curves, as (time s, value) points.
pub struct ChannelCurves<'a> {
    pub name: &'a str,
    pub filtered: Vec<(f64, f64)>,
    pub envelope: Vec<(f64, f64)>,
    pub rms: Vec<(f64, f64)>,
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

const GREY: RGBColor = RGBColor(170, 170, 170);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const BLUE: RGBColor = RGBColor(31, 119, 180);

/// The SVG: channels in a grid two panels wide, each on the value range of its own filtered signal.
pub fn svg(
    channels: &[ChannelCurves<'_>],
    unit: &str,
) -> Result<String, Box<dyn std::error::Error>> {
    let rows = channels.len().div_ceil(2).max(1);
    let mut text = String::new();
    {
        let height = 40 + 200 * rows as u32;
        let root = SVGBackend::with_string(&mut text, (1200, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let (title, body) = root.split_vertically(40);
        title.titled(
            "filtered EMG (grey), linear envelope (orange), moving RMS (blue)",
            ("sans-serif", 18),
        )?;
        for (c, area) in channels.iter().zip(body.split_evenly((rows, 2)).iter()) {
            draw_channel(area, c, unit)?;
        }
        root.present()?;
    }
    Ok(text)
}

fn draw_channel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    c: &ChannelCurves<'_>,
    unit: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let t = time_range(&c.filtered);
    let y = value_range(
        c.filtered
            .iter()
            .chain(&c.rms)
            .chain(&c.envelope)
            .map(|p| p.1),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(c.name, ("sans-serif", 14))
        .margin(6)
        .x_label_area_size(24)
        .y_label_area_size(48)
        .build_cartesian_2d(t, y)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(unit)
        .light_line_style(WHITE)
        .draw()?;
    chart.draw_series(LineSeries::new(
        c.filtered.iter().copied(),
        GREY.stroke_width(1),
    ))?;
    chart.draw_series(LineSeries::new(
        c.envelope.iter().copied(),
        ORANGE.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(c.rms.iter().copied(), BLUE.stroke_width(2)))?;
    Ok(())
}

/// The time axis, s (a tenth of a second when there are fewer than two points).
fn time_range(points: &[(f64, f64)]) -> Range<f64> {
    let t0 = points.first().map_or(0.0, |p| p.0);
    let t1 = points.last().map_or(0.1, |p| p.0).max(t0 + 0.1);
    t0..t1
}

/// The range of the finite `values`, padded by 5 % (−1..1 for none), within ±1e100 so that the
/// pixel arithmetic stays finite (larger values are drawn clipped).
fn value_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-1e100, 1e100))
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = (0.05 * (hi - lo)).max(1e-9);
    lo - pad..hi + pad
}
