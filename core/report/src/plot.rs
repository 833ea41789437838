//! PNG figures drawn with plotters and the bundled DejaVu Sans font.
//!
//! * [`evolution_summary`]: `mesh_evolution_summary.png`, one panel per metric
//!   over the frames, arranged in a grid; frames flagged invalid (not
//!   watertight) get a red cross on the panels that ask for it.
//! * [`line_plot`]: a generic figure with several named series and a legend.
//!
//! NaN values are skipped (the line has a gap there); a constant series gets a
//! small symmetric y range around its value; a panel without any finite value
//! is drawn empty with a "no data" note.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{BoldPoints, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

use crate::{ReportError, create_parent};

static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the bundled font for every family name plotters may ask for.
pub(crate) fn ensure_font() {
    FONT_ONCE.call_once(|| {
        for family in ["sans-serif", "serif", "monospace"] {
            // The font is bundled and valid; a failure would show up as a
            // drawing error naming the file later.
            let _ = register_font(family, FontStyle::Normal, FONT);
        }
    });
}

/// Line colour of a single-series panel (matplotlib's tab:blue).
pub const SERIES_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Colour of the "not watertight" crosses.
pub const INVALID_COLOR: RGBColor = RGBColor(255, 0, 0);
/// Background of every figure.
pub const BACKGROUND: RGBColor = RGBColor(255, 255, 255);

/// Colours of the series of [`line_plot`] (matplotlib's tab10 without red,
/// which is reserved for the invalid markers).
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One panel of [`evolution_summary`]: a metric over the frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The metric (column) name, shown as the panel title.
    pub title: String,
    /// One value per frame; NaN where undefined.
    pub values: Vec<f64>,
    /// Mark the frames flagged in `invalid` with a red cross (the
    /// volume-based metrics: volume, sphericity, convexity, surface_to_volume).
    pub mark_invalid: bool,
}

impl Panel {
    pub fn new(title: impl Into<String>, values: Vec<f64>) -> Self {
        Panel {
            title: title.into(),
            values,
            mark_invalid: false,
        }
    }
    /// Sets [`Panel::mark_invalid`].
    pub fn mark_invalid(mut self, mark: bool) -> Self {
        self.mark_invalid = mark;
        self
    }
}

/// One named series of [`line_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
}

impl Series {
    pub fn new(name: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            xs,
            ys,
        }
    }
}

/// Pixel geometry of an [`evolution_summary`] figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SummaryLayout {
    pub width: u32,
    pub height: u32,
    pub cols: u32,
    pub rows: u32,
    pub panel_width: u32,
    pub panel_height: u32,
    /// Height of the title band above the panels.
    pub header_height: u32,
}

impl SummaryLayout {
    pub const PANEL_WIDTH: u32 = 500;
    pub const PANEL_HEIGHT: u32 = 400;
    pub const HEADER_HEIGHT: u32 = 110;

    /// The layout for `n_panels` panels: up to 4 columns for 12 panels or
    /// fewer, 5 columns above.
    pub fn for_panels(n_panels: usize) -> Self {
        let n = n_panels.max(1) as u32;
        let cols = n.min(if n > 12 { 5 } else { 4 });
        let rows = n.div_ceil(cols);
        SummaryLayout {
            width: cols * Self::PANEL_WIDTH,
            height: Self::HEADER_HEIGHT + rows * Self::PANEL_HEIGHT,
            cols,
            rows,
            panel_width: Self::PANEL_WIDTH,
            panel_height: Self::PANEL_HEIGHT,
            header_height: Self::HEADER_HEIGHT,
        }
    }

    /// Pixel rectangle `(x0, y0, x1, y1)` (exclusive end) of panel `i`.
    pub fn panel_rect(&self, i: usize) -> (u32, u32, u32, u32) {
        let i = i as u32;
        let (r, c) = (i / self.cols, i % self.cols);
        let x0 = c * self.panel_width;
        let y0 = self.header_height + r * self.panel_height;
        (x0, y0, x0 + self.panel_width, y0 + self.panel_height)
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn check_png_path(path: &Path) -> Result<(), ReportError> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if ok {
        Ok(())
    } else {
        Err(ReportError::invalid(
            path,
            "a plot file name must end in .png",
        ))
    }
}

/// Draws `mesh_evolution_summary.png`-style figures: one panel per metric,
/// the frame index on x. `frames` are the frame labels (file names, in
/// order); each panel has one value per frame. `invalid` is empty (no frame
/// is invalid) or has one flag per frame; flagged frames are marked with a
/// red cross on the panels with [`Panel::mark_invalid`]. Creates the parent
/// directory; the path must end in `.png`.
pub fn evolution_summary(
    path: &Path,
    title: &str,
    frames: &[String],
    panels: &[Panel],
    invalid: &[bool],
) -> Result<(), ReportError> {
    check_png_path(path)?;
    let n = frames.len();
    if !invalid.is_empty() && invalid.len() != n {
        return Err(ReportError::invalid(
            path,
            format!("{} invalid flags for {n} frames", invalid.len()),
        ));
    }
    for p in panels {
        if p.values.len() != n {
            return Err(ReportError::invalid(
                path,
                format!(
                    "panel {:?} has {} values for {n} frames",
                    p.title,
                    p.values.len()
                ),
            ));
        }
    }
    ensure_font();
    create_parent(path)?;
    let layout = SummaryLayout::for_panels(panels.len());
    let root = BitMapBackend::new(path, (layout.width, layout.height)).into_drawing_area();
    root.fill(&BACKGROUND).map_err(|e| plot_err(path, e))?;
    let (header, body) = root.split_vertically(layout.header_height);

    draw_header(&header, &layout, title, frames, panels, invalid).map_err(|e| plot_err(path, e))?;

    let areas = body.split_evenly((layout.rows as usize, layout.cols as usize));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let flags = if panel.mark_invalid { invalid } else { &[] };
        draw_panel(area, panel, flags).map_err(|e| plot_err(path, e))?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw_header(
    header: &DrawingArea<BitMapBackend<'_>, Shift>,
    layout: &SummaryLayout,
    title: &str,
    frames: &[String],
    panels: &[Panel],
    invalid: &[bool],
) -> DrawResult {
    let cx = (layout.width / 2) as i32;
    header.draw(&Text::new(
        title.to_string(),
        (cx, 14),
        (FAMILY, 34)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    let span = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) if frames.len() > 1 => {
            format!(
                "{} frames: {a} (0) \u{2026} {b} ({})",
                frames.len(),
                frames.len() - 1
            )
        }
        (Some(a), _) => format!("1 frame: {a}"),
        _ => "no frames".to_string(),
    };
    let sub = (FAMILY, 19).into_font().color(&RGBColor(60, 60, 60));
    header.draw(&Text::new(
        format!("x axis: frame index; {span}"),
        (cx, 58),
        sub.clone().pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    let n_invalid = invalid.iter().filter(|b| **b).count();
    if panels.iter().any(|p| p.mark_invalid) {
        let note = format!(
            "= frame not watertight (volume-based value approximate): {n_invalid} of {} frames",
            frames.len()
        );
        let y = 92;
        let x = cx - 330;
        header.draw(&Cross::new((x, y), 7, INVALID_COLOR.stroke_width(3)))?;
        header.draw(&Text::new(
            note,
            (x + 16, y),
            sub.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// y range of the finite values, padded; constant and empty series get a
/// sensible range.
fn y_range(values: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.iter().copied().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= hi.abs().max(lo.abs()) * 1e-12 || span == 0.0 {
        let pad = if lo.abs() > 0.0 { lo.abs() * 0.05 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = span * 0.08;
    (lo - pad, hi + pad)
}

/// A tick label formatter for the range `[lo, hi]` with at most `n` labels:
/// it computes the ticks plotters will draw there and uses the fewest
/// decimals (or significant digits, in scientific notation for very large or
/// small magnitudes) that tell them apart exactly.
fn tick_formatter(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let ticks = RangedCoordf64::from(lo..hi).key_points(BoldPoints(n.max(1)));
    let step = match ticks.as_slice() {
        [a, b, ..] => (b - a).abs(),
        _ => ((hi - lo) / n.max(1) as f64).abs(),
    }
    .max(f64::MIN_POSITIVE);
    let mag = lo.abs().max(hi.abs());
    let scientific = !(1e-3..1e5).contains(&mag);
    let exact = |f: &dyn Fn(f64) -> String| {
        ticks.iter().all(|t| {
            f(*t)
                .parse::<f64>()
                .is_ok_and(|back| (back - t).abs() <= step * 1e-6)
        })
    };
    let digits = if scientific {
        (0..=8)
            .find(|d| exact(&|v| format!("{v:.d$e}")))
            .unwrap_or(8)
    } else {
        (0..=8)
            .find(|d| exact(&|v| format!("{v:.d$}")))
            .unwrap_or(8)
    };
    move |v: &f64| {
        let v = if v.abs() < step * 1e-6 { 0.0 } else { *v };
        if v == 0.0 {
            "0".to_string()
        } else if scientific {
            format!("{v:.digits$e}")
        } else {
            format!("{v:.digits$}")
        }
    }
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    panel: &Panel,
    invalid: &[bool],
) -> DrawResult {
    let n = panel.values.len();
    let last = n.saturating_sub(1) as f64;
    let xpad = (last * 0.04).max(0.5);
    let (y0, y1) = y_range(&panel.values);
    let has_data = panel.values.iter().any(|v| v.is_finite());

    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 22).into_font())
        .margin(10)
        .margin_right(22)
        .x_label_area_size(46)
        .y_label_area_size(86)
        .build_cartesian_2d(-xpad..last + xpad, y0..y1)?;

    let yfmt = tick_formatter(y0, y1, 6);
    let xfmt = |x: &f64| {
        if (x - x.round()).abs() < 1e-9 && *x >= 0.0 {
            format!("{}", x.round() as i64)
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_labels(n.clamp(2, 8))
        .y_labels(6)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .x_desc("frame")
        .label_style((FAMILY, 15).into_font())
        .axis_desc_style((FAMILY, 16).into_font())
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(TRANSPARENT)
        .axis_style(RGBColor(40, 40, 40))
        .draw()?;

    if !has_data {
        let mid = ((-xpad + last + xpad) / 2.0, (y0 + y1) / 2.0);
        chart.draw_series(std::iter::once(Text::new(
            "no data (all NaN)".to_string(),
            mid,
            (FAMILY, 18)
                .into_font()
                .color(&RGBColor(120, 120, 120))
                .pos(Pos::new(HPos::Center, VPos::Center)),
        )))?;
        return Ok(());
    }

    // Contiguous runs of finite values, drawn as separate lines (gaps at NaN).
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for (i, v) in panel.values.iter().enumerate() {
        if v.is_finite() {
            run.push((i as f64, *v));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    let line = SERIES_COLOR.stroke_width(2);
    for r in &runs {
        if r.len() > 1 {
            chart.draw_series(LineSeries::new(r.iter().copied(), line))?;
        }
    }
    // Markers: every point for short series, isolated points always.
    let dense = n > 60;
    chart.draw_series(
        runs.iter()
            .filter(|r| !dense || r.len() == 1)
            .flatten()
            .map(|&(x, y)| Circle::new((x, y), 3, SERIES_COLOR.filled())),
    )?;

    // Red crosses on invalid frames; at the bottom edge when the value is NaN.
    chart.draw_series(
        invalid
            .iter()
            .enumerate()
            .filter(|(_, bad)| **bad)
            .map(|(i, _)| {
                let v = panel.values[i];
                let y = if v.is_finite() { v } else { y0 };
                Cross::new((i as f64, y), 7, INVALID_COLOR.stroke_width(3))
            }),
    )?;
    Ok(())
}

/// A generic line figure (1200×800): several named series with a legend.
/// NaN values are skipped (gaps). Creates the parent directory; the path must
/// end in `.png`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), ReportError> {
    check_png_path(path)?;
    for s in series {
        if s.xs.len() != s.ys.len() {
            return Err(ReportError::invalid(
                path,
                format!(
                    "series {:?}: {} x values, {} y values",
                    s.name,
                    s.xs.len(),
                    s.ys.len()
                ),
            ));
        }
    }
    ensure_font();
    create_parent(path)?;
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&BACKGROUND).map_err(|e| plot_err(path, e))?;
    draw_line_plot(&root, title, x_label, y_label, series).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

fn draw_line_plot(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> DrawResult {
    let finite_pairs = || {
        series.iter().flat_map(|s| {
            s.xs.iter()
                .zip(&s.ys)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
        })
    };
    let xs: Vec<f64> = finite_pairs().map(|p| p.0).collect();
    let ys: Vec<f64> = finite_pairs().map(|p| p.1).collect();
    let (x0, x1) = {
        let (lo, hi) = y_range(&xs);
        // y_range pads by 8 %; x gets a lighter 2 %.
        let c = (lo + hi) / 2.0;
        let h = (hi - lo) / 2.0 / 1.16 * 1.04;
        if xs.is_empty() {
            (0.0, 1.0)
        } else {
            (c - h, c + h)
        }
    };
    let (y0, y1) = y_range(&ys);

    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 30).into_font())
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let xfmt = tick_formatter(x0, x1, 10);
    let yfmt = tick_formatter(y0, y1, 8);
    chart
        .configure_mesh()
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FAMILY, 17).into_font())
        .axis_desc_style((FAMILY, 19).into_font())
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(TRANSPARENT)
        .axis_style(RGBColor(40, 40, 40))
        .draw()?;

    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (x, y) in s.xs.iter().zip(&s.ys) {
            if x.is_finite() && y.is_finite() {
                if let Some(r) = runs.last_mut() {
                    r.push((*x, *y));
                }
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        let mut labelled = false;
        for r in runs.iter().filter(|r| !r.is_empty()) {
            let drawn = if r.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(r[0], 3, color.filled())))?
            } else {
                chart.draw_series(LineSeries::new(r.iter().copied(), color.stroke_width(2)))?
            };
            if !labelled {
                drawn.label(s.name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                });
                labelled = true;
            }
        }
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font((FAMILY, 17).into_font())
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(y_range(&[f64::NAN]), (0.0, 1.0));
        let (a, b) = y_range(&[3000.0, 3000.0]);
        assert!(a < 3000.0 && b > 3000.0);
        let (a, b) = y_range(&[0.0, 0.0]);
        assert_eq!((a, b), (-1.0, 1.0));
        let (a, b) = y_range(&[1.0, f64::NAN, 2.0]);
        assert!(a < 1.0 && b > 2.0);
    }

    #[test]
    fn ticks() {
        let f = tick_formatter(0.0, 1.0, 5);
        assert_eq!(f(&0.5), "0.5");
        let f = tick_formatter(4998.7, 5002.3, 6);
        assert_eq!(f(&5000.0), "5000");
        let f = tick_formatter(0.49, 0.56, 6);
        assert_eq!(f(&0.52), "0.52");
        let f = tick_formatter(2850.0, 3150.0, 6);
        assert_eq!(f(&3000.0), "3000");
        let f = tick_formatter(1e6, 2e6, 5);
        assert!(f(&1.5e6).contains('e'));
    }

    #[test]
    fn layout() {
        let l = SummaryLayout::for_panels(27);
        assert_eq!((l.cols, l.rows), (5, 6));
        assert_eq!(l.width, 2500);
        let l = SummaryLayout::for_panels(3);
        assert_eq!((l.cols, l.rows), (3, 1));
        assert_eq!(l.panel_rect(2).0, 1000);
    }
}
