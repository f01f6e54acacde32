//! Drawing the figures of [`super`] (`sink.reach_plots`) with plotters' SVG backend, each with its
//! data beside it as CSV ([`crate::shared::figure`]: one legend below the panels, captions in the
//! SVG `<title>`, shared axes across the speed panels, equal x/y scales for the paths).

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::shared::figure::{
    equal_aspect, legend_layout, plot_size, svg, with_legend_below, Area, Csv, DrawResult,
    LegendEntry,
};
use crate::shared::files::write_atomically;
use crate::shared::kinematics::P2;

/// One recorded instant of a reach.
#[derive(Clone, Copy, Debug)]
pub struct PathSample {
    pub target: u32,
    pub speed: u32,
    /// Time since the reach started, s.
    pub t: f64,
    pub truth: P2,
    pub armax: P2,
    pub corrected: P2,
    /// Corrected with the true reach line, when the graph computes it.
    pub true_line: Option<P2>,
}

/// The motion-law line at one tracker sample.
#[derive(Clone, Copy, Debug)]
pub struct LineSample {
    pub target: u32,
    pub speed: u32,
    /// Time since the reach started, s.
    pub t: f64,
    pub theta_rad: f64,
}

fn speed_name(speed: u32) -> &'static str {
    match speed {
        1 => "slow",
        2 => "medium",
        3 => "fast",
        _ => "speed",
    }
}

fn dist(a: P2, b: P2) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// A panel's width, px.
const PANEL_W: u32 = 420;
const MARGIN: u32 = 12;
const X_LABEL: u32 = 32;
const Y_LABEL: u32 = 46;
/// The panel title's height as plotters' `titled` takes it, about, px (the aspect is computed from
/// the area left, so this only sizes the figure).
const TITLE_H: u32 = 30;
const GREY: RGBColor = RGBColor(190, 190, 190);
const GREEN: RGBColor = RGBColor(0, 150, 70);

/// A curve of a figure: its legend, its name in the CSV, its colour, and which point of a sample it
/// draws.
type Series = (
    &'static str,
    &'static str,
    RGBColor,
    fn(&PathSample) -> Option<P2>,
);

const TRUTH: Series = ("true", "true", BLACK, |s| Some(s.truth));

/// The estimates a figure draws: ARMAX alone, corrected, and corrected with the true line when the
/// target's samples have it.
fn estimates(mine: &[&PathSample]) -> Vec<Series> {
    let mut e: Vec<Series> = vec![
        ("ARMAX only", "armax_only", RED, |s| Some(s.armax)),
        ("corrected", "corrected", BLUE, |s| Some(s.corrected)),
    ];
    if mine.iter().any(|s| s.true_line.is_some()) {
        e.push(("corrected, true line", "corrected_true_line", GREEN, |s| {
            s.true_line
        }));
    }
    e
}

/// The legend of `series`, each drawn 2 px wide, and the extra entries.
fn legend_of(series: &[Series], extra: Option<LegendEntry<'static>>) -> Vec<LegendEntry<'static>> {
    let mut entries: Vec<LegendEntry<'static>> = series
        .iter()
        .map(|(label, _, colour, _)| (*label, colour.stroke_width(2)))
        .collect();
    entries.extend(extra);
    entries
}

/// The speeds drawn (one panel each, from 1): the highest recorded.
fn speed_count(samples: &[PathSample]) -> u32 {
    samples.iter().map(|s| s.speed).max().unwrap_or(1).max(1)
}

/// `target`'s samples of `speed`.
fn of_panel<'s>(mine: &[&'s PathSample], speed: u32) -> Vec<&'s PathSample> {
    mine.iter().copied().filter(|s| s.speed == speed).collect()
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A panel's area under its title "`T<target>`, `<speed>`".
fn titled<'b>(
    panel: &Area<'b>,
    target: u32,
    speed: u32,
) -> Result<Area<'b>, Box<dyn std::error::Error>> {
    Ok(panel.titled(
        &format!("T{target}, {}", speed_name(speed)),
        ("sans-serif", 18),
    )?)
}

/// One panel's axes on `ranges` with the axis names.
fn panel_chart<'a, 'b>(
    area: &'a Area<'b>,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, 'b>, Box<dyn std::error::Error>> {
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .draw()?;
    Ok(chart)
}

/// Draws each curve (colour, points), 2 px wide.
fn draw_curves<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    curves: impl IntoIterator<Item = (RGBColor, Vec<(f64, f64)>)>,
) -> DrawResult {
    for (colour, points) in curves {
        chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?;
    }
    Ok(())
}

/// The figure's height for panels whose plotting areas are `plot_h` px high, with the legend strip
/// `entries` need across `width`.
fn figure_height(width: u32, plot_h: u32, entries: &[LegendEntry<'_>]) -> u32 {
    let labels: Vec<&str> = entries.iter().map(|e| e.0).collect();
    let strip = legend_layout(width, 100_000, &labels).legend.h;
    plot_h + 2 * MARGIN + X_LABEL + TITLE_H + strip
}

/// Writes `svg` at `path` and `csv` beside it (same stem, `.csv`), each atomically.
fn write_pair(path: &Path, svg: &str, csv: Csv) -> DrawResult {
    write_atomically(path, svg.as_bytes())?;
    write_atomically(&path.with_extension("csv"), csv.into_string().as_bytes())?;
    Ok(())
}

/// The shared x and y ranges of every path of `mine` and the start point, padded 3 cm, m.
fn path_ranges(mine: &[&PathSample], start: P2) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let all = mine
        .iter()
        .flat_map(|s| [Some(s.truth), Some(s.armax), Some(s.corrected), s.true_line])
        .flatten()
        .chain(std::iter::once(start));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let pad = 0.03;
    (x0 - pad..x1 + pad, y0 - pad..y1 + pad)
}

/// Fig. 5: hand paths (x horizontal, y vertical, tracker frame) with the motion-law lines, one panel
/// per speed on the same axes with equal x and y scales, written at `path` with its data as CSV
/// (`speed, series, t_s, x_m, y_m`; a motion-law line is two rows, its start and its end, at the
/// time of its tracker sample).
pub fn draw_paths(
    path: &Path,
    target: u32,
    samples: &[PathSample],
    lines: &[LineSample],
    start: P2,
    line_length: f64,
) -> DrawResult {
    let speeds = speed_count(samples);
    let mine: Vec<&PathSample> = samples.iter().filter(|s| s.target == target).collect();
    let lines: Vec<&LineSample> = lines.iter().filter(|l| l.target == target).collect();
    let series: Vec<Series> = std::iter::once(TRUTH).chain(estimates(&mine)).collect();
    let line_entry = ("motion-law line", GREY.stroke_width(1));
    let legend = legend_of(&series, (!lines.is_empty()).then_some(line_entry));
    let (x, y) = path_ranges(&mine, start);
    let plot_w = PANEL_W - 2 * MARGIN - Y_LABEL;
    let ratio = (y.end - y.start) / (x.end - x.start);
    let plot_h = ((f64::from(plot_w) * ratio).round() as u32).clamp(160, 560);
    let width = PANEL_W * speeds;
    let end_of = |l: &LineSample| {
        [
            start[0] + line_length * l.theta_rad.cos(),
            start[1] + line_length * l.theta_rad.sin(),
        ]
    };
    let tl = if series.len() > 3 {
        ", corrected with the true line"
    } else {
        ""
    };
    let caption = format!(
        "Fig. 5, target T{target}: the true hand path and its estimates (ARMAX only, \
         corrected{tl}) in the tracker's x–y plane, m, on equal x and y scales shared by the \
         speed panels, with the motion-law line (grey) at every tracker sample; data in the CSV \
         of the same name"
    );
    let text = svg(
        (width, figure_height(width, plot_h, &legend)),
        &caption,
        |root| {
            let panels = with_legend_below(root, &legend)?;
            for (speed, panel) in (1..=speeds).zip(panels.split_evenly((1, speeds as usize)).iter())
            {
                let here = of_panel(&mine, speed);
                if here.is_empty() {
                    continue;
                }
                let area = titled(panel, target, speed)?;
                let plot = plot_size(area.dim_in_pixel(), MARGIN, X_LABEL, Y_LABEL);
                let ranges = equal_aspect(x.clone(), y.clone(), plot);
                let mut chart = panel_chart(&area, ranges, ("x (m)", "y (m)"))?;
                for l in lines.iter().filter(|l| l.speed == speed) {
                    let end = end_of(l);
                    chart.draw_series(LineSeries::new(
                        [(start[0], start[1]), (end[0], end[1])],
                        GREY.stroke_width(1),
                    ))?;
                }
                let curves = series.iter().map(|(_, _, colour, pick)| {
                    let points = here.iter().filter_map(|s| pick(s)).map(|p| (p[0], p[1]));
                    (*colour, points.collect())
                });
                draw_curves(&mut chart, curves)?;
            }
            Ok(())
        },
    )?;
    let mut csv = Csv::new(["speed", "series", "t_s", "x_m", "y_m"]);
    for speed in 1..=speeds {
        let name = speed_name(speed);
        for (_, id, _, pick) in &series {
            for s in of_panel(&mine, speed) {
                if let Some(p) = pick(s) {
                    csv.row(&[name, id], &[s.t, p[0], p[1]]);
                }
            }
        }
        for l in lines.iter().filter(|l| l.speed == speed) {
            let end = end_of(l);
            csv.row(&[name, "motion_law_line"], &[l.t, start[0], start[1]]);
            csv.row(&[name, "motion_law_line"], &[l.t, end[0], end[1]]);
        }
    }
    write_pair(path, &text, csv)
}

/// Fig. 6: distance between the estimated and the true hand over the reach, one panel per speed on
/// a shared error axis, written at `path` with its data as CSV (`speed, series, t_s, error_mm`).
pub fn draw_errors(path: &Path, target: u32, samples: &[PathSample]) -> DrawResult {
    let speeds = speed_count(samples);
    let mine: Vec<&PathSample> = samples.iter().filter(|s| s.target == target).collect();
    let series = estimates(&mine);
    let legend = legend_of(&series, None);
    let error_mm = |s: &PathSample, pick: fn(&PathSample) -> Option<P2>| {
        pick(s).map(|p| 1000.0 * dist(p, s.truth))
    };
    let e1 = mine
        .iter()
        .flat_map(|s| {
            series
                .iter()
                .filter_map(|(_, _, _, pick)| error_mm(s, *pick))
        })
        .filter(|e| e.is_finite())
        .fold(0.0, f64::max)
        .max(1.0);
    let width = PANEL_W * speeds;
    let caption = format!(
        "Fig. 6, target T{target}: the distance between the estimated and the true hand, mm, \
         over the time in the reach, s, with and without the correction, one panel per speed on \
         a shared error axis; data in the CSV of the same name"
    );
    let text = svg(
        (width, figure_height(width, 220, &legend)),
        &caption,
        |root| {
            let panels = with_legend_below(root, &legend)?;
            for (speed, panel) in (1..=speeds).zip(panels.split_evenly((1, speeds as usize)).iter())
            {
                let here = of_panel(&mine, speed);
                if here.is_empty() {
                    continue;
                }
                let t1 = here.iter().map(|s| s.t).fold(0.0, f64::max).max(0.1);
                let area = titled(panel, target, speed)?;
                let mut chart = panel_chart(
                    &area,
                    (0.0..t1, 0.0..1.1 * e1),
                    ("time in the reach (s)", "distance error (mm)"),
                )?;
                let curves = series.iter().map(|(_, _, colour, pick)| {
                    let points = here
                        .iter()
                        .filter_map(|s| error_mm(s, *pick).map(|e| (s.t, e)));
                    (*colour, points.collect())
                });
                draw_curves(&mut chart, curves)?;
            }
            Ok(())
        },
    )?;
    let mut csv = Csv::new(["speed", "series", "t_s", "error_mm"]);
    for speed in 1..=speeds {
        for (_, id, _, pick) in &series {
            for s in of_panel(&mine, speed) {
                if let Some(e) = error_mm(s, *pick) {
                    csv.row(&[speed_name(speed), id], &[s.t, e]);
                }
            }
        }
    }
    write_pair(path, &text, csv)
}
