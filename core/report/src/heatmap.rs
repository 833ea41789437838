//! Matrix heatmaps as PNG figures, drawn with plotters and the bundled
//! DejaVu Sans font.
//!
//! [`heatmap`] draws a `rows × cols` matrix (row-major values) as coloured
//! cells with a colour bar on the right:
//!
//! * cell `(i, j)` (row `i`, column `j`, both 0-based) is drawn at row `i`
//!   from the **top** and column `j` from the **left**, as an image of the
//!   matrix (matplotlib's `imshow` / seaborn's `heatmap` orientation), so the
//!   main diagonal runs from the top-left to the bottom-right corner;
//! * the tick labels are the 0-based row and column indices, placed at the
//!   cell centres (every index for small matrices, every 2nd, 5th, 10th, …
//!   for large ones);
//! * the default axis labels are those of a functional map
//!   `C_{t_{i-1} → t_i}` (`k2 × k1`): the column index is the source
//!   eigenfunction `j` of mesh `t_{i-1}`, the row index the target
//!   eigenfunction `i` of mesh `t_i`;
//! * the colour map is [`ColorScale::Diverging`] (matplotlib's `RdBu_r`:
//!   blue negative, white 0, red positive) over a range symmetric around 0 by
//!   default — the entries of a functional map are signed — or
//!   [`ColorScale::Sequential`] (viridis) over `[min, max]`; values outside a
//!   fixed [`HeatmapOptions::range`] take the end colours.
//!
//! Every value must be finite: a NaN or infinite cell is an error naming the
//! cell (nothing is written).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{ReportError, create_parent};

use crate::plot::{FAMILY, ensure_font};

/// Background of the figure.
const BACKGROUND: RGBColor = RGBColor(255, 255, 255);
/// Frame around the matrix and the colour bar, ticks and labels.
const INK: RGBColor = RGBColor(40, 40, 40);

/// The colour map of a [`heatmap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorScale {
    /// matplotlib's `RdBu_r` (ColorBrewer RdBu, reversed): dark blue at the
    /// low end, near-white in the middle, dark red at the high end. With the
    /// default range (`±max|v|`) the middle is exactly 0. For signed
    /// matrices.
    #[default]
    Diverging,
    /// viridis (dark purple → yellow) over `[min, max]` of the values by
    /// default. For non-negative matrices (e.g. `c_ij²`).
    Sequential,
}

/// ColorBrewer RdBu (11 classes) reversed: negative = blue, positive = red.
const RDBU_R: [(u8, u8, u8); 11] = [
    (0x05, 0x30, 0x61),
    (0x21, 0x66, 0xac),
    (0x43, 0x93, 0xc3),
    (0x92, 0xc5, 0xde),
    (0xd1, 0xe5, 0xf0),
    (0xf7, 0xf7, 0xf7),
    (0xfd, 0xdb, 0xc7),
    (0xf4, 0xa5, 0x82),
    (0xd6, 0x60, 0x4d),
    (0xb2, 0x18, 0x2b),
    (0x67, 0x00, 0x1f),
];

/// viridis sampled at 10 evenly spaced points.
const VIRIDIS: [(u8, u8, u8); 10] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x28, 0x78),
    (0x3e, 0x49, 0x89),
    (0x31, 0x68, 0x8e),
    (0x26, 0x82, 0x8e),
    (0x1f, 0x9e, 0x89),
    (0x35, 0xb7, 0x79),
    (0x6e, 0xce, 0x58),
    (0xb5, 0xde, 0x2b),
    (0xfd, 0xe7, 0x25),
];

impl ColorScale {
    /// The colour at position `t` of the map (`0` = low end, `1` = high end,
    /// `0.5` = the middle); `t` is clamped to `[0, 1]`, NaN gives the middle.
    /// Linear interpolation between the map's stops.
    pub fn color_at(self, t: f64) -> (u8, u8, u8) {
        let stops: &[(u8, u8, u8)] = match self {
            ColorScale::Diverging => &RDBU_R,
            ColorScale::Sequential => &VIRIDIS,
        };
        let t = if t.is_nan() { 0.5 } else { t.clamp(0.0, 1.0) };
        let pos = t * (stops.len() - 1) as f64;
        let k = (pos.floor() as usize).min(stops.len() - 2);
        let f = pos - k as f64;
        let (a, b) = (stops[k], stops[k + 1]);
        let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
        (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    /// The colour of `value` on the range `[lo, hi]` (clamped to the ends).
    pub fn color_of(self, value: f64, lo: f64, hi: f64) -> (u8, u8, u8) {
        let t = if hi > lo {
            (value - lo) / (hi - lo)
        } else {
            0.5
        };
        self.color_at(t)
    }
}

/// Options of [`heatmap`]. The [`Default`] is a functional-map figure:
/// 1100×900 pixels, [`ColorScale::Diverging`] symmetric around 0, the axis
/// labels naming the source (column) and target (row) eigenfunctions.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapOptions {
    /// Label of the x axis (the column index).
    pub x_label: String,
    /// Label of the y axis (the row index).
    pub y_label: String,
    /// Label beside the colour bar.
    pub colorbar_label: String,
    /// A second, smaller line under the title (e.g. the metrics of the
    /// matrix); `None` for none.
    pub subtitle: Option<String>,
    pub scale: ColorScale,
    /// The value range `(lo, hi)` of the colour map, `lo < hi`, both finite;
    /// values outside take the end colours. `None`: `±max|v|` for
    /// [`ColorScale::Diverging`] (`±1` when every value is 0), `[min, max]`
    /// for [`ColorScale::Sequential`] (padded when constant). Pass a common
    /// range to make the heatmaps of a sequence comparable.
    pub range: Option<(f64, f64)>,
    /// Write each value (2 decimals) in its cell when the cells are large
    /// enough (at least 34 pixels); ignored otherwise.
    pub annotate: bool,
    /// Figure size in pixels (at least 400×300).
    pub width: u32,
    pub height: u32,
}

impl Default for HeatmapOptions {
    fn default() -> Self {
        HeatmapOptions {
            x_label: "j: source eigenfunction (mesh t_{i-1})".to_string(),
            y_label: "i: target eigenfunction (mesh t_i)".to_string(),
            colorbar_label: "c_ij".to_string(),
            subtitle: None,
            scale: ColorScale::Diverging,
            range: None,
            annotate: false,
            width: 1100,
            height: 900,
        }
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The colour range actually used for `values` under `options` (see
/// [`HeatmapOptions::range`]). `values` must be finite.
pub fn heatmap_range(values: &[f64], options: &HeatmapOptions) -> (f64, f64) {
    if let Some(r) = options.range {
        return r;
    }
    match options.scale {
        ColorScale::Diverging => {
            let m = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if m > 0.0 { (-m, m) } else { (-1.0, 1.0) }
        }
        ColorScale::Sequential => {
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                });
            if lo > hi {
                (0.0, 1.0)
            } else if hi - lo <= hi.abs().max(lo.abs()) * 1e-12 {
                let pad = if lo != 0.0 { lo.abs() * 0.05 } else { 1.0 };
                (lo - pad, hi + pad)
            } else {
                (lo, hi)
            }
        }
    }
}

/// Draws the `rows × cols` matrix `values` (row-major: cell `(i, j)` is
/// `values[i * cols + j]`) as a heatmap PNG at `path` with `title` on top and
/// a colour bar on the right (see the module documentation for the
/// orientation and the colour maps). Creates the parent directory.
///
/// Errors ([`ReportError::Invalid`], nothing written): the path does not end
/// in `.png`; `rows` or `cols` is 0; `values.len() != rows * cols`; a value
/// is NaN or infinite (the message names the first such cell); an invalid
/// [`HeatmapOptions::range`] or a figure smaller than 400×300.
pub fn heatmap(
    path: &Path,
    title: &str,
    rows: usize,
    cols: usize,
    values: &[f64],
    options: &HeatmapOptions,
) -> Result<(), ReportError> {
    let ok_ext = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !ok_ext {
        return Err(ReportError::invalid(
            path,
            "a plot file name must end in .png",
        ));
    }
    if rows == 0 || cols == 0 {
        return Err(ReportError::invalid(
            path,
            format!("cannot draw an empty {rows}×{cols} matrix"),
        ));
    }
    if rows.checked_mul(cols) != Some(values.len()) {
        return Err(ReportError::invalid(
            path,
            format!(
                "{} values for a {rows}×{cols} matrix (expected {})",
                values.len(),
                rows.saturating_mul(cols)
            ),
        ));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(ReportError::invalid(
            path,
            format!(
                "cell ({}, {}) is {} (a heatmap needs finite values)",
                k / cols,
                k % cols,
                values[k]
            ),
        ));
    }
    let bad_range = options
        .range
        .filter(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo < hi));
    if let Some((lo, hi)) = bad_range {
        return Err(ReportError::invalid(
            path,
            format!("colour range ({lo}, {hi}) must be finite with lo < hi"),
        ));
    }
    if options.width < 400 || options.height < 300 {
        return Err(ReportError::invalid(
            path,
            format!(
                "figure size {}×{} is below the minimum 400×300",
                options.width, options.height
            ),
        ));
    }
    ensure_font();
    create_parent(path)?;
    let root = BitMapBackend::new(path, (options.width, options.height)).into_drawing_area();
    root.fill(&BACKGROUND).map_err(|e| plot_err(path, e))?;
    let range = heatmap_range(values, options);
    draw_heatmap(&root, title, rows, cols, values, options, range)
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// Pixel layout of a heatmap figure.
struct Layout {
    /// Top-left corner of the matrix.
    x0: i32,
    y0: i32,
    /// Size of one cell (pixels, fractional).
    cell: f64,
    /// Colour bar rectangle.
    bar: (i32, i32, i32, i32),
}

const LEFT: i32 = 120;
const RIGHT: i32 = 190;
const TOP_NO_SUB: i32 = 70;
const TOP_SUB: i32 = 100;
const BOTTOM: i32 = 95;

fn layout(w: i32, h: i32, rows: usize, cols: usize, has_subtitle: bool) -> Layout {
    let top = if has_subtitle { TOP_SUB } else { TOP_NO_SUB };
    let avail_w = f64::from((w - LEFT - RIGHT).max(50));
    let avail_h = f64::from((h - top - BOTTOM).max(50));
    let cell = (avail_w / cols as f64).min(avail_h / rows as f64);
    let mw = (cell * cols as f64).round() as i32;
    let mh = (cell * rows as f64).round() as i32;
    // Centre the matrix in the free area (left of the colour bar).
    let x0 = LEFT + ((avail_w as i32 - mw) / 2).max(0);
    let y0 = top + ((avail_h as i32 - mh) / 2).max(0);
    let bar_h = mh.max(240).min(avail_h as i32);
    let bar_y0 = y0 + mh / 2 - bar_h / 2;
    let bar_x0 = x0 + mw + 30;
    Layout {
        x0,
        y0,
        cell,
        bar: (bar_x0, bar_y0, bar_x0 + 28, bar_y0 + bar_h),
    }
}

/// Tick step over `n` cells so that labels are at least `min_px` apart.
fn index_step(n: usize, cell: f64, min_px: f64) -> usize {
    let mut base = 1usize;
    loop {
        for m in [1, 2, 5] {
            let step = base * m;
            if step as f64 * cell >= min_px || step >= n {
                return step.max(1);
            }
        }
        base = base.saturating_mul(10);
    }
}

/// "Nice" ticks in `[lo, hi]`: about `target` of them, at multiples of
/// 1, 2 or 5 × 10^k; returned with the number of decimals that shows them.
fn value_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return (vec![lo], 2);
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks: Vec<f64> = (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 { 0.0 } else { v }
        })
        .collect();
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    (ticks, decimals)
}

fn format_tick(v: f64, decimals: usize) -> String {
    let mag = v.abs();
    if v != 0.0 && !(1e-4..1e6).contains(&mag) {
        format!("{v:.2e}")
    } else {
        format!("{v:.decimals$}")
    }
}

fn draw_heatmap(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    rows: usize,
    cols: usize,
    values: &[f64],
    options: &HeatmapOptions,
    (lo, hi): (f64, f64),
) -> DrawResult {
    let (w, h) = (options.width as i32, options.height as i32);
    let lay = layout(w, h, rows, cols, options.subtitle.is_some());
    let scale = options.scale;
    let rgb = |c: (u8, u8, u8)| RGBColor(c.0, c.1, c.2);

    // Title and subtitle.
    root.draw(&Text::new(
        title.to_string(),
        (w / 2, 16),
        (FAMILY, 30)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    if let Some(sub) = &options.subtitle {
        root.draw(&Text::new(
            sub.clone(),
            (w / 2, 56),
            (FAMILY, 19)
                .into_font()
                .color(&RGBColor(60, 60, 60))
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }

    // Cells: pixel edges rounded from the fractional cell size so that the
    // cells tile the matrix area exactly.
    let edge_x = |j: usize| lay.x0 + (j as f64 * lay.cell).round() as i32;
    let edge_y = |i: usize| lay.y0 + (i as f64 * lay.cell).round() as i32;
    let (mx1, my1) = (edge_x(cols), edge_y(rows));
    for i in 0..rows {
        let (ya, yb) = (edge_y(i), edge_y(i + 1));
        if yb <= ya {
            continue;
        }
        for j in 0..cols {
            let (xa, xb) = (edge_x(j), edge_x(j + 1));
            if xb <= xa {
                continue;
            }
            let color = rgb(scale.color_of(values[i * cols + j], lo, hi));
            // plotters fills `[x0, x1) × [y0, y1)` on the bitmap backend.
            root.draw(&Rectangle::new([(xa, ya), (xb, yb)], color.filled()))?;
        }
    }
    if options.annotate && lay.cell >= 34.0 {
        let size = (lay.cell * 0.3).clamp(11.0, 18.0) as u32;
        for i in 0..rows {
            for j in 0..cols {
                let v = values[i * cols + j];
                let (r, g, b) = scale.color_of(v, lo, hi);
                let lum = 0.299 * f64::from(r) + 0.587 * f64::from(g) + 0.114 * f64::from(b);
                let ink = if lum < 128.0 { WHITE } else { BLACK };
                let cx = (edge_x(j) + edge_x(j + 1)) / 2;
                let cy = (edge_y(i) + edge_y(i + 1)) / 2;
                let text = format!("{v:.2}");
                // "-0.00" for a tiny negative value reads as noise.
                let text = if text == "-0.00" {
                    "0.00".to_string()
                } else {
                    text
                };
                root.draw(&Text::new(
                    text,
                    (cx, cy),
                    (FAMILY, size)
                        .into_font()
                        .color(&ink)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                ))?;
            }
        }
    }
    // Frame around the matrix.
    root.draw(&Rectangle::new(
        [(lay.x0 - 1, lay.y0 - 1), (mx1, my1)],
        INK.stroke_width(1),
    ))?;

    // Index ticks at the cell centres.
    let tick_font = (FAMILY, 16).into_font().color(&INK);
    let xstep = index_step(cols, lay.cell, 34.0);
    for j in (0..cols).step_by(xstep) {
        let cx = (edge_x(j) + edge_x(j + 1)) / 2;
        root.draw(&PathElement::new(vec![(cx, my1), (cx, my1 + 5)], INK))?;
        root.draw(&Text::new(
            j.to_string(),
            (cx, my1 + 8),
            tick_font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    let ystep = index_step(rows, lay.cell, 22.0);
    for i in (0..rows).step_by(ystep) {
        let cy = (edge_y(i) + edge_y(i + 1)) / 2;
        root.draw(&PathElement::new(
            vec![(lay.x0 - 6, cy), (lay.x0 - 1, cy)],
            INK,
        ))?;
        root.draw(&Text::new(
            i.to_string(),
            (lay.x0 - 9, cy),
            tick_font.clone().pos(Pos::new(HPos::Right, VPos::Center)),
        ))?;
    }
    // Axis descriptions.
    let desc = (FAMILY, 19).into_font().color(&BLACK);
    root.draw(&Text::new(
        options.x_label.clone(),
        ((lay.x0 + mx1) / 2, my1 + 40),
        desc.clone().pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    root.draw(&Text::new(
        options.y_label.clone(),
        ((lay.x0 - 75).max(14), (lay.y0 + my1) / 2),
        desc.clone()
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;

    // Colour bar: one row of pixels per colour, high values at the top.
    let (bx0, by0, bx1, by1) = lay.bar;
    let bh = (by1 - by0).max(1);
    for y in by0..by1 {
        let t = 1.0 - (f64::from(y - by0) + 0.5) / f64::from(bh);
        let color = rgb(scale.color_at(t));
        root.draw(&Rectangle::new([(bx0, y), (bx1, y + 1)], color.filled()))?;
    }
    root.draw(&Rectangle::new(
        [(bx0 - 1, by0 - 1), (bx1, by1)],
        INK.stroke_width(1),
    ))?;
    let (ticks, decimals) = value_ticks(lo, hi, 6);
    for v in ticks {
        let y = by1 - ((v - lo) / (hi - lo) * f64::from(bh)).round() as i32;
        root.draw(&PathElement::new(vec![(bx1, y), (bx1 + 5, y)], INK))?;
        root.draw(&Text::new(
            format_tick(v, decimals),
            (bx1 + 8, y),
            tick_font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    root.draw(&Text::new(
        options.colorbar_label.clone(),
        (bx1 + 80, (by0 + by1) / 2),
        desc.transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let bytes = std::fs::read(path).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let rgb = match info.color_type {
            png::ColorType::Rgb => buf[..info.buffer_size()].to_vec(),
            png::ColorType::Rgba => buf[..info.buffer_size()]
                .chunks(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
            other => panic!("unexpected colour type {other:?}"),
        };
        (info.width, info.height, rgb)
    }

    fn pixel(img: &(u32, u32, Vec<u8>), x: i32, y: i32) -> (u8, u8, u8) {
        let i = ((y as u32 * img.0 + x as u32) * 3) as usize;
        (img.2[i], img.2[i + 1], img.2[i + 2])
    }

    #[test]
    fn colour_maps() {
        let d = ColorScale::Diverging;
        assert_eq!(d.color_at(0.0), RDBU_R[0]);
        assert_eq!(d.color_at(0.5), RDBU_R[5]);
        assert_eq!(d.color_at(1.0), RDBU_R[10]);
        assert_eq!(d.color_at(7.0), RDBU_R[10]);
        assert_eq!(d.color_at(f64::NAN), RDBU_R[5]);
        // Symmetric range: 0 is the middle, the sign picks blue or red.
        assert_eq!(d.color_of(0.0, -2.0, 2.0), RDBU_R[5]);
        let (r, _, b) = d.color_of(1.5, -2.0, 2.0);
        assert!(r > b);
        let (r, _, b) = d.color_of(-1.5, -2.0, 2.0);
        assert!(b > r);
        let s = ColorScale::Sequential;
        assert_eq!(s.color_at(0.0), VIRIDIS[0]);
        assert_eq!(s.color_at(1.0), VIRIDIS[9]);
    }

    #[test]
    fn ranges() {
        let o = HeatmapOptions::default();
        assert_eq!(heatmap_range(&[0.5, -2.0, 1.0], &o), (-2.0, 2.0));
        assert_eq!(heatmap_range(&[0.0, 0.0], &o), (-1.0, 1.0));
        let s = HeatmapOptions {
            scale: ColorScale::Sequential,
            ..HeatmapOptions::default()
        };
        assert_eq!(heatmap_range(&[0.5, 2.0, 1.0], &s), (0.5, 2.0));
        let (a, b) = heatmap_range(&[3.0, 3.0], &s);
        assert!(a < 3.0 && b > 3.0);
        let f = HeatmapOptions {
            range: Some((-1.0, 1.0)),
            ..HeatmapOptions::default()
        };
        assert_eq!(heatmap_range(&[5.0], &f), (-1.0, 1.0));
    }

    #[test]
    fn ticks() {
        assert_eq!(index_step(10, 80.0, 34.0), 1);
        assert_eq!(index_step(100, 7.0, 34.0), 5);
        assert_eq!(index_step(1000, 0.7, 34.0), 50);
        assert_eq!(index_step(3, 1.0, 34.0), 5);
        let (t, d) = value_ticks(-1.0, 1.0, 6);
        assert_eq!(t, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(d, 1);
        assert_eq!(format_tick(0.5, 1), "0.5");
        assert_eq!(format_tick(0.0, 3), "0.000");
    }

    #[test]
    fn draws_cells_in_matrix_orientation() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join("h.png");
        // 2×3: top-left strongly positive (red), bottom-right strongly
        // negative (blue), the rest 0 (near white).
        let values = [1.0, 0.0, 0.0, 0.0, 0.0, -1.0];
        heatmap(&path, "test", 2, 3, &values, &HeatmapOptions::default()).unwrap();
        let img = decode(&path);
        assert_eq!((img.0, img.1), (1100, 900));
        let lay = layout(1100, 900, 2, 3, false);
        let c = lay.cell;
        let centre = |i: usize, j: usize| {
            (
                lay.x0 + ((j as f64 + 0.5) * c) as i32,
                lay.y0 + ((i as f64 + 0.5) * c) as i32,
            )
        };
        let (x, y) = centre(0, 0);
        assert_eq!(pixel(&img, x, y), RDBU_R[10]);
        let (x, y) = centre(1, 2);
        assert_eq!(pixel(&img, x, y), RDBU_R[0]);
        let (x, y) = centre(0, 1);
        assert_eq!(pixel(&img, x, y), RDBU_R[5]);
    }

    #[test]
    fn annotated_and_sequential_and_large() {
        let dir = tempfile::tempdir().unwrap();
        let n = 6;
        let values: Vec<f64> = (0..n * n).map(|k| (k as f64).sin()).collect();
        let o = HeatmapOptions {
            annotate: true,
            subtitle: Some("subtitle".into()),
            ..HeatmapOptions::default()
        };
        heatmap(&dir.path().join("a.png"), "annotated", n, n, &values, &o).unwrap();
        let s = HeatmapOptions {
            scale: ColorScale::Sequential,
            width: 500,
            height: 400,
            ..HeatmapOptions::default()
        };
        let sq: Vec<f64> = values.iter().map(|v| v * v).collect();
        heatmap(&dir.path().join("s.png"), "sequential", n, n, &sq, &s).unwrap();
        assert_eq!(decode(&dir.path().join("s.png")).0, 500);
        // Much larger than the pixel area, and very flat.
        let big = vec![0.25; 300 * 400];
        heatmap(&dir.path().join("b.png"), "big", 300, 400, &big, &s).unwrap();
        heatmap(&dir.path().join("f.png"), "flat", 1, 100, &big[..100], &s).unwrap();
        decode(&dir.path().join("b.png"));
        decode(&dir.path().join("f.png"));
    }

    #[test]
    fn rejects_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let o = HeatmapOptions::default();
        let e = heatmap(&p, "t", 2, 2, &[1.0, f64::NAN, 0.0, 0.0], &o).unwrap_err();
        assert!(e.to_string().contains("cell (0, 1)"), "{e}");
        assert!(heatmap(&p, "t", 1, 1, &[f64::INFINITY], &o).is_err());
        assert!(heatmap(&p, "t", 2, 2, &[1.0; 3], &o).is_err());
        assert!(heatmap(&p, "t", 0, 2, &[], &o).is_err());
        assert!(heatmap(&dir.path().join("x.jpg"), "t", 1, 1, &[1.0], &o).is_err());
        let bad = HeatmapOptions {
            range: Some((1.0, 1.0)),
            ..HeatmapOptions::default()
        };
        assert!(heatmap(&p, "t", 1, 1, &[1.0], &bad).is_err());
        let small = HeatmapOptions {
            width: 10,
            ..HeatmapOptions::default()
        };
        assert!(heatmap(&p, "t", 1, 1, &[1.0], &small).is_err());
        assert!(!p.exists());
    }
}
