//! What the figure-writing sinks share, so that every figure reads the same way in a paper: an SVG
//! drawn with plotters into a string and given a caption in its `<title>` ([`svg`],
//! [`insert_title`]), one legend for the whole figure in a strip below every panel — never over
//! data ([`legend_layout`], [`with_legend_below`]) —, value ranges shared across compared panels
//! ([`value_range`]), equal x/y scales for paths ([`equal_aspect`], [`plot_size`]), and the
//! plotted data as CSV beside the figure ([`Csv`]).
//!
//! Everything is deterministic: text widths are estimated from the character count (plotters is
//! built without a font engine), so two runs write the same bytes.

use std::fmt::Write as _;
use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub type DrawResult = Result<(), Box<dyn std::error::Error>>;
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Colours for series, distinguishable in print (Tableau 10, its first seven).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// The legend's font size, px.
pub const LEGEND_FONT_PX: u32 = 14;
/// The length of the line sample before a legend label, px.
const SAMPLE_PX: u32 = 24;
/// The gap between the line sample and its label, and around the strip's edges, px.
const GAP_PX: u32 = 6;
/// The space between two entries of a row, px.
const SPACING_PX: u32 = 22;
/// The height of one row of entries, px.
const ROW_PX: u32 = 22;

/// An SVG of `width` × `height` px drawn by `draw` on the white root area (which `draw` splits),
/// with `caption` as its `<title>`.
pub fn svg(
    (width, height): (u32, u32),
    caption: &str,
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<String, Box<dyn std::error::Error>> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(insert_title(&text, caption))
}

/// `svg` with `<title>caption</title>` (XML-escaped) as the first child of its root `<svg …>`
/// element, where viewers show it as the figure's caption and screen readers read it. A text
/// without an `<svg` tag is returned unchanged.
pub fn insert_title(svg: &str, caption: &str) -> String {
    let Some(end) = svg
        .find("<svg")
        .and_then(|start| svg[start..].find('>').map(|end| start + end + 1))
    else {
        return svg.to_string();
    };
    let mut out = String::with_capacity(svg.len() + caption.len() + 20);
    out.push_str(&svg[..end]);
    out.push_str("\n<title>");
    for c in caption.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            c => out.push(c),
        }
    }
    out.push_str("</title>");
    out.push_str(&svg[end..]);
    out
}

/// A rectangle of a figure, px: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub w: u32,
    pub h: u32,
}

impl Rect {
    /// Whether the two share any pixel.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    /// Whether `o` lies wholly inside.
    pub fn contains(&self, o: &Rect) -> bool {
        o.x >= self.x
            && o.y >= self.y
            && o.x + o.w <= self.x + self.w
            && o.y + o.h <= self.y + self.h
    }
}

/// Where a figure of `width` × `height` px puts its panels and its legend.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendLayout {
    /// The panels' area (every data area lies in it): the figure above the strip.
    pub data: Rect,
    /// The legend strip across the bottom of the figure.
    pub legend: Rect,
    /// Each entry's box (line sample and label) in the strip, in the order given.
    pub entries: Vec<Rect>,
}

/// The estimated width of `label` at `font_px`, px (sans-serif averages about 0.55 em a character).
fn label_px(label: &str, font_px: u32) -> u32 {
    (label.chars().count() as u32 * font_px * 11).div_ceil(20)
}

/// Lays `labels` out in centred rows across a strip at the bottom of a `width` × `height` figure,
/// wrapping when a row is full, and gives the panels the rest. The strip takes as many rows as the
/// labels need (one entry a row at the least) and never more than half the figure.
pub fn legend_layout(width: u32, height: u32, labels: &[&str]) -> LegendLayout {
    let usable = width.saturating_sub(2 * GAP_PX).max(1);
    let widths: Vec<u32> = labels
        .iter()
        .map(|l| SAMPLE_PX + GAP_PX + label_px(l, LEGEND_FONT_PX))
        .collect();
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut row_w = 0;
    for (i, &w) in widths.iter().enumerate() {
        match rows.last_mut() {
            Some(row) if row_w + SPACING_PX + w <= usable => {
                row.push(i);
                row_w += SPACING_PX + w;
            }
            _ => {
                rows.push(vec![i]);
                row_w = w;
            }
        }
    }
    let strip_h = (rows.len() as u32 * ROW_PX + 2 * GAP_PX).min(height / 2);
    let strip_y = height - strip_h;
    let mut entries = vec![
        Rect {
            x: 0,
            y: 0,
            w: 0,
            h: 0
        };
        labels.len()
    ];
    for (r, row) in rows.iter().enumerate() {
        let total: u32 = row.iter().map(|&i| widths[i]).sum::<u32>()
            + SPACING_PX * (row.len() as u32).saturating_sub(1);
        let mut x = GAP_PX + usable.saturating_sub(total) / 2;
        for &i in row {
            entries[i] = Rect {
                x,
                y: strip_y + GAP_PX + r as u32 * ROW_PX,
                w: widths[i].min(width.saturating_sub(x)),
                h: ROW_PX,
            };
            x += widths[i] + SPACING_PX;
        }
    }
    LegendLayout {
        data: Rect {
            x: 0,
            y: 0,
            w: width,
            h: strip_y,
        },
        legend: Rect {
            x: 0,
            y: strip_y,
            w: width,
            h: strip_h,
        },
        entries,
    }
}

/// One legend entry: what it says and the style its series is drawn with.
pub type LegendEntry<'s> = (&'s str, ShapeStyle);

/// Draws the legend of `entries` in a strip at the bottom of `root` ([`legend_layout`]) and
/// returns the area above it, for the panels.
pub fn with_legend_below<'a>(
    root: &Area<'a>,
    entries: &[LegendEntry<'_>],
) -> Result<Area<'a>, Box<dyn std::error::Error>> {
    let (width, height) = root.dim_in_pixel();
    let labels: Vec<&str> = entries.iter().map(|e| e.0).collect();
    let layout = legend_layout(width, height, &labels);
    let (data, strip) = root.split_vertically(layout.data.h);
    let font = TextStyle::from(("sans-serif", LEGEND_FONT_PX).into_font())
        .pos(Pos::new(HPos::Left, VPos::Center));
    let top = layout.legend.y as i32;
    for ((label, style), r) in entries.iter().zip(&layout.entries) {
        let (x, y) = (r.x as i32, r.y as i32 - top + r.h as i32 / 2);
        strip.draw(&PathElement::new(
            vec![(x, y), (x + SAMPLE_PX as i32, y)],
            *style,
        ))?;
        strip.draw(&Text::new(
            label.to_string(),
            (x + (SAMPLE_PX + GAP_PX) as i32, y),
            font.clone(),
        ))?;
    }
    Ok(data)
}

/// The range holding every finite value of `values` (each clamped to ±1e100 so that the pixel
/// arithmetic stays finite), padded by 5 % and at least `min_pad` each side; −1..1 when there is
/// none. Compared panels pass all their values, to share it.
pub fn value_range(values: impl IntoIterator<Item = f64>, min_pad: f64) -> Range<f64> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-1e100, 1e100))
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = (0.05 * (hi - lo)).max(min_pad);
    lo - pad..hi + pad
}

/// The time axis of points whose times are `times`, s: first to last, a tenth of a second at the
/// least.
pub fn time_range(times: impl IntoIterator<Item = f64>) -> Range<f64> {
    let mut times = times.into_iter();
    let t0 = times.next().unwrap_or(0.0);
    let t1 = times.last().unwrap_or(t0).max(t0 + 0.1);
    t0..t1
}

/// Widens the one of `x` and `y` that has fewer units a pixel, about its centre, so that a unit is
/// as long on both axes of a plotting area of `px` = (width, height): a path's sideways error then
/// looks as large as it is. Empty or reversed ranges are taken as a span of 1e-9.
pub fn equal_aspect(x: Range<f64>, y: Range<f64>, (w, h): (u32, u32)) -> (Range<f64>, Range<f64>) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let span = |r: &Range<f64>| (r.end - r.start).max(1e-9);
    let per_px = (span(&x) / w).max(span(&y) / h);
    let widen = |r: Range<f64>, px: f64| {
        let mid = 0.5 * (r.start + r.end);
        let half = 0.5 * per_px * px;
        mid - half..mid + half
    };
    if span(&x) / w >= span(&y) / h {
        (x, widen(y, h))
    } else {
        (widen(x, w), y)
    }
}

/// The plotting area of a chart built on an area of `area` px (width, height) with `margin` on
/// every side and label areas of `x_label` (below) and `y_label` (left) px, as plotters lays it out:
/// what [`equal_aspect`] needs before the chart is built.
pub fn plot_size((w, h): (u32, u32), margin: u32, x_label: u32, y_label: u32) -> (u32, u32) {
    (
        w.saturating_sub(2 * margin + y_label),
        h.saturating_sub(2 * margin + x_label),
    )
}

/// A CSV table of a figure's data, built row by row: named columns (units in the names, e.g.
/// `time_s`), then text cells (quoted when they hold a comma, a quote or a line break) and numbers
/// in Rust's shortest exact form, so that a reader gets back the plotted `f64`s bit for bit.
pub struct Csv {
    text: String,
    columns: usize,
}

impl Csv {
    pub fn new<S: AsRef<str>>(columns: impl IntoIterator<Item = S>) -> Csv {
        let mut csv = Csv {
            text: String::new(),
            columns: 0,
        };
        for (i, c) in columns.into_iter().enumerate() {
            if i > 0 {
                csv.text.push(',');
            }
            csv.push_text(c.as_ref());
            csv.columns += 1;
        }
        csv.text.push('\n');
        csv
    }

    /// Appends a row: the `text` cells first, then the `numbers` (NaN and ±inf as `NaN`, `inf`,
    /// `-inf`). The cells must be as many as the columns: a broken invariant of the caller.
    pub fn row(&mut self, text: &[&str], numbers: &[f64]) {
        debug_assert_eq!(text.len() + numbers.len(), self.columns, "cells ≠ columns");
        for (i, t) in text.iter().enumerate() {
            if i > 0 {
                self.text.push(',');
            }
            self.push_text(t);
        }
        for (i, v) in numbers.iter().enumerate() {
            if i > 0 || !text.is_empty() {
                self.text.push(',');
            }
            let _ = write!(self.text, "{v}");
        }
        self.text.push('\n');
    }

    fn push_text(&mut self, t: &str) {
        if t.contains([',', '"', '\n', '\r']) {
            self.text.push('"');
            self.text.push_str(&t.replace('"', "\"\""));
            self.text.push('"');
        } else {
            self.text.push_str(t);
        }
    }

    pub fn into_string(self) -> String {
        self.text
    }
}

/// Reads a CSV [`Csv`] wrote back into rows of cells (quotes removed): for the tests that check a
/// figure's data against its series.
#[cfg(test)]
pub(crate) fn read_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let (mut row, mut cell, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                cell.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => row.push(std::mem::take(&mut cell)),
            ('\n', false) => {
                row.push(std::mem::take(&mut cell));
                rows.push(std::mem::take(&mut row));
            }
            (c, _) => cell.push(c),
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_caption_becomes_the_first_child_of_the_svg_element_escaped() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"5\">\n<rect/>\n</svg>\n";
        assert_eq!(
            insert_title(svg, "x < 1 & y > 2: paths"),
            "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"5\">\n\
             <title>x &lt; 1 &amp; y &gt; 2: paths</title>\n<rect/>\n</svg>\n"
        );
        assert_eq!(insert_title("no figure", "c"), "no figure");
    }

    #[test]
    fn a_drawn_figure_carries_its_caption_once() {
        let text = svg((100, 80), "Fig. 1: a test", |root| {
            root.draw(&Circle::new((50, 40), 5, BLACK.filled()))?;
            Ok(())
        })
        .unwrap();
        assert!(text.starts_with("<svg"), "{text}");
        assert_eq!(text.matches("<title>Fig. 1: a test</title>").count(), 1);
        let title_at = text.find("<title>").unwrap();
        assert!(title_at < text.find("<circle").unwrap());
    }

    #[test]
    fn equal_aspect_widens_the_axis_with_fewer_units_a_pixel_about_its_centre() {
        // 0.3 m over 300 px and 0.1 m over 200 px: y must show 0.2 m.
        let (x, y) = equal_aspect(0.3..0.6, 0.2..0.3, (300, 200));
        assert_eq!(x, 0.3..0.6);
        assert!(
            (y.start - 0.15).abs() < 1e-12 && (y.end - 0.35).abs() < 1e-12,
            "{y:?}"
        );
        let per_px = |r: &Range<f64>, px: f64| (r.end - r.start) / px;
        assert!((per_px(&x, 300.0) - per_px(&y, 200.0)).abs() < 1e-15);
        // The other way round: a tall path widens x.
        let (x, y) = equal_aspect(0.0..0.1, 0.0..1.0, (200, 200));
        assert_eq!(y, 0.0..1.0);
        assert!(
            (x.start + 0.45).abs() < 1e-12 && (x.end - 0.55).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn the_predicted_plotting_area_is_the_one_plotters_builds() {
        let _ = svg((420, 300), "", |root| {
            let chart = ChartBuilder::on(root)
                .margin(12)
                .x_label_area_size(32)
                .y_label_area_size(46)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            assert_eq!(
                chart.plotting_area().dim_in_pixel(),
                plot_size((420, 300), 12, 32, 46)
            );
            Ok(())
        })
        .unwrap();
    }

    #[test]
    fn the_legend_lies_in_a_strip_below_the_panels_and_no_entries_overlap() {
        let labels = [
            "true",
            "ARMAX only",
            "corrected",
            "corrected, true line",
            "motion-law line",
        ];
        for (width, rows) in [(1260, 1), (420, 2), (200, 5)] {
            let l = legend_layout(width, 440, &labels);
            assert!(!l.data.overlaps(&l.legend), "{width}: {l:?}");
            assert_eq!(l.data.h + l.legend.h, 440);
            assert_eq!(l.legend.h, rows * ROW_PX + 2 * GAP_PX, "{width} px wide");
            for (i, e) in l.entries.iter().enumerate() {
                assert!(
                    l.legend.contains(e),
                    "{width}: entry {i} {e:?} outside {l:?}"
                );
                assert!(!l.data.overlaps(e));
                for o in &l.entries[i + 1..] {
                    assert!(!e.overlaps(o), "{width}: {e:?} and {o:?}");
                }
            }
        }
    }

    #[test]
    fn a_legend_never_takes_more_than_half_the_figure() {
        let labels = ["a"; 50];
        let l = legend_layout(40, 100, &labels);
        assert_eq!(l.legend.h, 50);
        assert_eq!(l.data.h, 50);
    }

    #[test]
    fn shared_ranges_hold_every_panel_and_ignore_non_finite_values() {
        let r = value_range([1.0, f64::NAN, 3.0, f64::INFINITY], 0.0);
        assert!(
            (r.start - 0.9).abs() < 1e-12 && (r.end - 3.1).abs() < 1e-12,
            "{r:?}"
        );
        assert_eq!(value_range([], 1.0), -1.0..1.0);
        assert_eq!(value_range([2.0], 0.5), 1.5..2.5);
        assert_eq!(time_range([0.5, 0.6, 2.0]), 0.5..2.0);
        assert_eq!(time_range([]), 0.0..0.1);
    }

    #[test]
    fn a_csv_reads_back_to_the_exact_values_and_texts() {
        let values = [0.1 + 0.2, -1.0 / 3.0, 1e-300, f64::NAN];
        let mut csv = Csv::new(["series", "note", "t_s", "x_m", "y_m", "z_m"]);
        csv.row(&["corrected, true line", "say \"hi\""], &values);
        csv.row(&["true", ""], &[0.0, 1.0, 2.0, 3.0]);
        let text = csv.into_string();
        assert!(text.starts_with("series,note,t_s,x_m,y_m,z_m\n\"corrected, true line\""));
        let rows = read_csv(&text);
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[1][..2], ["corrected, true line", "say \"hi\""]);
        let back: Vec<f64> = rows[1][2..].iter().map(|c| c.parse().unwrap()).collect();
        assert_eq!(back[..3], values[..3]);
        assert!(back[3].is_nan());
        assert_eq!(rows[2], ["true", "", "0", "1", "2", "3"]);
    }
}
