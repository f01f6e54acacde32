//! The figure of [`super`] (`sink.emg_report`): one panel per channel with the filtered EMG and its
//! two envelopes over time, drawn with plotters' SVG backend into a string
//! ([`crate::shared::figure`]: one legend below the panels, the caption in the SVG `<title>`), and
//! its data as CSV.

use plotters::prelude::*;

use crate::shared::figure::{
    svg as figure_svg, time_range, value_range, with_legend_below, Area, Csv, DrawResult, PALETTE,
};

/// One channel's curves, as (time s, value) points.
pub struct ChannelCurves<'a> {
    pub name: &'a str,
    pub filtered: Vec<(f64, f64)>,
    pub envelope: Vec<(f64, f64)>,
    pub rms: Vec<(f64, f64)>,
}

const GREY: RGBColor = RGBColor(170, 170, 170);
const ORANGE: RGBColor = PALETTE[1];
const BLUE: RGBColor = PALETTE[0];

/// The SVG: channels in a grid two panels wide, each on the value range of its own signals (the
/// channels differ in gain; their time axes are the same).
pub fn svg(
    channels: &[ChannelCurves<'_>],
    unit: &str,
) -> Result<String, Box<dyn std::error::Error>> {
    let rows = channels.len().div_ceil(2).max(1);
    let height = 40 + 200 * rows as u32;
    let caption = format!(
        "The filtered EMG (grey), its linear envelope (orange) and its moving RMS (blue) of each \
         channel, {unit}, over time (s); data in the CSV of the same name"
    );
    let styles = [
        GREY.stroke_width(1),
        ORANGE.stroke_width(2),
        BLUE.stroke_width(2),
    ];
    figure_svg((1200, height), &caption, |root| {
        let legend = [
            ("filtered EMG", styles[0]),
            ("linear envelope", styles[1]),
            ("moving RMS", styles[2]),
        ];
        let body = with_legend_below(root, &legend)?;
        for (c, area) in channels.iter().zip(body.split_evenly((rows, 2)).iter()) {
            draw_channel(area, c, unit, &styles)?;
        }
        Ok(())
    })
}

fn draw_channel(
    area: &Area<'_>,
    c: &ChannelCurves<'_>,
    unit: &str,
    [filtered, envelope, rms]: &[ShapeStyle; 3],
) -> DrawResult {
    let t = time_range(c.filtered.iter().map(|p| p.0));
    let y = value_range(
        c.filtered
            .iter()
            .chain(&c.rms)
            .chain(&c.envelope)
            .map(|p| p.1),
        1e-9,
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
    for (points, style) in [
        (&c.filtered, filtered),
        (&c.envelope, envelope),
        (&c.rms, rms),
    ] {
        chart.draw_series(LineSeries::new(points.iter().copied(), *style))?;
    }
    Ok(())
}

/// The figure's data: `time_s`, then `<channel>_filtered_<unit>`, `<channel>_envelope_<unit>` and
/// `<channel>_rms_<unit>` for every channel, a row per recorded tick.
pub fn csv(channels: &[ChannelCurves<'_>], unit: &str) -> String {
    let mut columns = vec!["time_s".to_string()];
    for c in channels {
        for signal in ["filtered", "envelope", "rms"] {
            columns.push(format!("{}_{signal}_{unit}", c.name));
        }
    }
    let mut table = Csv::new(columns);
    let ticks = channels.first().map_or(0, |c| c.filtered.len());
    let mut row = Vec::with_capacity(1 + 3 * channels.len());
    for k in 0..ticks {
        row.clear();
        row.push(channels[0].filtered[k].0);
        for c in channels {
            row.extend([c.filtered[k].1, c.envelope[k].1, c.rms[k].1]);
        }
        table.row(&[], &row);
    }
    table.into_string()
}
