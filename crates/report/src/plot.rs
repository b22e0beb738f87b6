//! Drawing: box plots, heatmaps and line charts, each written as PNG and SVG.
//!
//! Text uses the DejaVu Sans font embedded in the crate (registered with plotters' `ab_glyph`
//! font table), so no system font or fontconfig is needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::Error;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Register the embedded font once. Returns false if the font could not be parsed.
fn ensure_font() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
}

/// Colours for series and categories (matplotlib's tab10).
pub(crate) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

type DrawResult = Result<(), String>;

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// One box-plot panel: one box per category.
#[derive(Clone, Debug)]
pub(crate) struct BoxPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub values: Vec<Vec<f64>>,
}

/// One heatmap panel over a `side × side` grid; `cells[i * side + j]`, i along x.
#[derive(Clone, Debug)]
pub(crate) struct HeatPanel {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub start: [f64; 2],
    pub step: [f64; 2],
    pub side: usize,
    pub cells: Vec<Option<f64>>,
    pub outline: Vec<(usize, usize)>,
}

/// One line series.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    pub name: String,
    pub colour: usize,
    pub points: Vec<(f64, f64)>,
    /// Optional band (x, low, high) drawn translucent behind the line.
    pub band: Vec<(f64, f64, f64)>,
}

/// One line-chart panel.
#[derive(Clone, Debug)]
pub(crate) struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// x positions of vertical markers (restarts).
    pub vlines: Vec<f64>,
}

/// A panel of any kind.
#[derive(Clone, Debug)]
pub(crate) enum Panel {
    Box(BoxPanel),
    Line(LinePanel),
}

/// A whole figure.
#[derive(Clone, Debug)]
pub(crate) enum Figure {
    /// Panels on a grid of `cols` columns.
    Grid {
        panels: Vec<Panel>,
        cols: usize,
        panel_size: (u32, u32),
    },
    /// Heatmaps side by side sharing one colour scale, with a colour bar.
    Heat {
        panels: Vec<HeatPanel>,
        colorbar_label: String,
    },
}

impl Figure {
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Grid {
                panels,
                cols,
                panel_size,
            } => {
                let cols = (*cols).max(1);
                let rows = panels.len().div_ceil(cols).max(1);
                (panel_size.0 * cols as u32, panel_size.1 * rows as u32)
            }
            Figure::Heat { panels, .. } => (560 * panels.len().max(1) as u32 + 150, 560),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(s)?;
        match self {
            Figure::Grid { panels, cols, .. } => {
                let cols = (*cols).max(1);
                let rows = panels.len().div_ceil(cols).max(1);
                let areas = root.split_evenly((rows, cols));
                for (p, a) in panels.iter().zip(areas.iter()) {
                    match p {
                        Panel::Box(b) => draw_box(a, b)?,
                        Panel::Line(l) => draw_lines(a, l)?,
                    }
                }
            }
            Figure::Heat {
                panels,
                colorbar_label,
            } => draw_heat(root, panels, colorbar_label)?,
        }
        root.present().map_err(s)
    }
}

/// Write `stem.png` and `stem.svg`; returns both paths.
pub(crate) fn save(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, Error> {
    if !ensure_font() {
        return Err(Error::Plot {
            path: stem.to_path_buf(),
            message: "the embedded font could not be loaded".into(),
        });
    }
    let size = fig.size();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        fig.draw(&root).map_err(|message| Error::Plot {
            path: png.clone(),
            message,
        })?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw(&root).map_err(|message| Error::Plot {
            path: svg.clone(),
            message,
        })?;
    }
    Ok(vec![png, svg])
}

/// A padded range covering `values` (or 0..1 when there are none).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1.0 { lo.abs() * 0.05 } else { 0.5 };
        return (lo - d, hi + d);
    }
    let pad = (hi - lo) * 0.06;
    (lo - pad, hi + pad)
}

/// A tick label: the value rounded to 6 decimals, without a trailing `.0`.
fn tick(v: &f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

fn no_data<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        title.to_string(),
        (20, 10),
        (FONT, 22).into_font(),
    ))
    .map_err(s)?;
    area.draw(&Text::new(
        "no data".to_string(),
        (w as i32 / 2 - 30, h as i32 / 2),
        (FONT, 18).into_font().color(&RGBColor(120, 120, 120)),
    ))
    .map_err(s)
}

/// A categorical x axis over f64: category k sits at x = k, the axis spans −0.5 .. n − 0.5,
/// and the key points (ticks) are exactly the categories.
#[derive(Clone, Copy, Debug)]
struct CategoryAxis {
    n: usize,
}

impl Ranged for CategoryAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value + 0.5) / self.n.max(1) as f64;
        limit.0 + ((limit.1 - limit.0) as f64 * t).round() as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.max_num_points() == 0 {
            return Vec::new();
        }
        (0..self.n).map(|k| k as f64).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.n as f64 - 0.5
    }
}

/// Box plot in matplotlib's style: box Q1–Q3 (numpy linear percentiles), median line,
/// whiskers to the furthest values within 1.5·IQR, points beyond them drawn as circles.
fn draw_box<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &BoxPanel) -> DrawResult {
    let n = p.categories.len();
    if n == 0 || p.values.iter().all(|v| v.is_empty()) {
        return no_data(area, &p.title);
    }
    let (lo, hi) = padded_range(p.values.iter().flatten().copied());
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(CategoryAxis { n }, lo..hi)
        .map_err(s)?;
    let cats = p.categories.clone();
    let fmt = move |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < cats.len() {
            cats[k as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&fmt)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(238, 238, 238))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(s)?;
    for (k, vals) in p.values.iter().enumerate() {
        let Some([q1, q2, q3]) = crate::stats::quartiles(vals) else {
            continue;
        };
        let x = k as f64;
        let c = colour(k);
        let iqr = q3 - q1;
        let inside: Vec<f64> = vals
            .iter()
            .copied()
            .filter(|v| *v >= q1 - 1.5 * iqr && *v <= q3 + 1.5 * iqr)
            .collect();
        let wlo = inside.iter().copied().fold(q1, f64::min);
        let whi = inside.iter().copied().fold(q3, f64::max);
        let w = 0.3;
        chart
            .draw_series([
                Rectangle::new([(x - w, q1), (x + w, q3)], c.mix(0.35).filled()),
                Rectangle::new([(x - w, q1), (x + w, q3)], c.stroke_width(2)),
            ])
            .map_err(s)?;
        chart
            .draw_series([
                PathElement::new(vec![(x - w, q2), (x + w, q2)], BLACK.stroke_width(3)),
                PathElement::new(vec![(x, q1), (x, wlo)], c.stroke_width(2)),
                PathElement::new(vec![(x, q3), (x, whi)], c.stroke_width(2)),
                PathElement::new(
                    vec![(x - w / 2.0, wlo), (x + w / 2.0, wlo)],
                    c.stroke_width(2),
                ),
                PathElement::new(
                    vec![(x - w / 2.0, whi), (x + w / 2.0, whi)],
                    c.stroke_width(2),
                ),
            ])
            .map_err(s)?;
        chart
            .draw_series(
                vals.iter()
                    .filter(|v| **v < wlo || **v > whi)
                    .map(|v| Circle::new((x, *v), 4, c.stroke_width(1))),
            )
            .map_err(s)?;
    }
    Ok(())
}

fn draw_lines<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &LinePanel) -> DrawResult {
    if p.series.iter().all(|s| s.points.is_empty()) {
        return no_data(area, &p.title);
    }
    let (x0, x1) = {
        let xs = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0));
        let (lo, hi) = padded_range(xs);
        (lo.min(hi - 1e-9), hi)
    };
    let (y0, y1) = padded_range(p.series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|q| q.1)
            .chain(s.band.iter().flat_map(|b| [b.1, b.2]))
    }));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(238, 238, 238))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(s)?;
    for &x in &p.vlines {
        chart
            .draw_series(DashedLineSeries::new(
                [(x, y0), (x, y1)],
                6,
                4,
                RGBColor(110, 110, 110).stroke_width(1),
            ))
            .map_err(s)?;
    }
    for ser in &p.series {
        let c = colour(ser.colour);
        if !ser.band.is_empty() {
            let mut poly: Vec<(f64, f64)> = ser.band.iter().map(|b| (b.0, b.2)).collect();
            poly.extend(ser.band.iter().rev().map(|b| (b.0, b.1)));
            chart
                .draw_series([Polygon::new(poly, c.mix(0.2).filled())])
                .map_err(s)?;
        }
        chart
            .draw_series(LineSeries::new(
                ser.points.iter().copied(),
                c.stroke_width(2),
            ))
            .map_err(s)?
            .label(ser.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(s)?;
    Ok(())
}

/// Matplotlib's magma at t = 0, 0.1, …, 1.
const MAGMA: [(u8, u8, u8); 11] = [
    (0x00, 0x00, 0x04),
    (0x14, 0x0e, 0x36),
    (0x3b, 0x0f, 0x70),
    (0x64, 0x1a, 0x80),
    (0x8c, 0x29, 0x81),
    (0xb7, 0x37, 0x79),
    (0xde, 0x49, 0x68),
    (0xf7, 0x70, 0x5c),
    (0xfe, 0x9f, 0x6d),
    (0xfe, 0xcf, 0x92),
    (0xfc, 0xfd, 0xbf),
];

/// Magma at t ∈ [0, 1], linearly interpolated between the table's stops.
pub(crate) fn magma(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 10.0;
    let k = (x.floor() as usize).min(9);
    let f = x - k as f64;
    let (a, b) = (MAGMA[k], MAGMA[k + 1]);
    let l = |u: u8, v: u8| (u as f64 + f * (v as f64 - u as f64)).round() as u8;
    RGBColor(l(a.0, b.0), l(a.1, b.1), l(a.2, b.2))
}

/// Colour of a fitness value: reversed magma, so low (better) fitness is bright.
fn fitness_colour(v: f64, vmin: f64, vmax: f64) -> RGBColor {
    let t = if vmax > vmin {
        (vmax - v) / (vmax - vmin)
    } else {
        0.5
    };
    magma(t)
}

const MISSING: RGBColor = RGBColor(200, 200, 200);

fn draw_heat<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[HeatPanel],
    colorbar_label: &str,
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (maps, bar) = root.split_horizontally(w.saturating_sub(150));
    let (vmin, vmax) = {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in panels.iter().flat_map(|p| p.cells.iter().flatten()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    };
    let areas = maps.split_evenly((1, panels.len().max(1)));
    for (p, a) in panels.iter().zip(areas.iter()) {
        let edge = |axis: usize, k: f64| p.start[axis] + (k - 0.5) * p.step[axis];
        let side = p.side as f64;
        let mut chart = ChartBuilder::on(a)
            .caption(&p.title, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(edge(0, 0.0)..edge(0, side), edge(1, 0.0)..edge(1, side))
            .map_err(s)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&p.x_name)
            .y_desc(&p.y_name)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(s)?;
        let cell = |i: usize, j: usize| {
            [
                (edge(0, i as f64), edge(1, j as f64)),
                (edge(0, i as f64 + 1.0), edge(1, j as f64 + 1.0)),
            ]
        };
        chart
            .draw_series(
                (0..p.side)
                    .flat_map(|i| (0..p.side).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        let c = match p.cells.get(i * p.side + j).copied().flatten() {
                            Some(v) => fitness_colour(v, vmin, vmax),
                            None => MISSING,
                        };
                        Rectangle::new(cell(i, j), c.filled())
                    }),
            )
            .map_err(s)?;
        // Outline the learning set: every cell side that borders a non-learning cell.
        let inset = |i: usize, j: usize| p.outline.contains(&(i, j));
        let mut segs = Vec::new();
        for &(i, j) in &p.outline {
            let [(xa, ya), (xb, yb)] = cell(i, j);
            if i == 0 || !inset(i - 1, j) {
                segs.push(vec![(xa, ya), (xa, yb)]);
            }
            if !inset(i + 1, j) {
                segs.push(vec![(xb, ya), (xb, yb)]);
            }
            if j == 0 || !inset(i, j - 1) {
                segs.push(vec![(xa, ya), (xb, ya)]);
            }
            if !inset(i, j + 1) {
                segs.push(vec![(xa, yb), (xb, yb)]);
            }
        }
        chart
            .draw_series(
                segs.into_iter()
                    .map(|v| PathElement::new(v, RGBColor(0, 200, 255).stroke_width(3))),
            )
            .map_err(s)?;
    }
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(57)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0f64..1.0, vmin..vmax)
        .map_err(s)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(colorbar_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(s)?;
    let n = 120;
    cb.draw_series((0..n).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / n as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            fitness_colour((a + b) / 2.0, vmin, vmax).filled(),
        )
    }))
    .map_err(s)?;
    Ok(())
}
