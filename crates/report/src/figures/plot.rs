//! Layer 4 (figures): drawing: box plots, heatmaps and line charts, each written as PNG and SVG.
//!
//! Every figure is laid out for one column of a two-column paper: [`WIDTH`] pixels standing
//! for 3.3 in, so the smallest text, [`TEXT`] (35.5 px em), prints at 8.5 pt and the titles at
//! 9.0 pt. Legends sit in a strip above the panels, never on the data. Colours carry one meaning
//! across all figures ([`PROPOSED`], [`BASELINE`], one per schedule, [`POPULATION`]).
//!
//! Text uses the DejaVu Sans font embedded in the crate (registered with plotters' `ab_glyph`
//! font table), so no system font or fontconfig is needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use evo::ScheduleKind;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use crate::error::Error;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Width of every figure in pixels: one column, 3.3 in.
pub(crate) const WIDTH: u32 = 1000;
/// Size of all labels (plotters' size; the em is size / 1.24 = 35.5 px = 8.5 pt at 3.3 in).
pub(crate) const TEXT: u32 = 44;
/// Size of panel titles (9.0 pt at 3.3 in).
pub(crate) const TITLE: u32 = 46;
/// Height of one line of text.
const LINE: i32 = 46;
/// Height of the legend strip.
const LEGEND_H: u32 = 64;

/// Register the embedded font once. Returns false if the font could not be parsed.
fn ensure_font() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
}

/// The proposed method (the generalist with the incremental schedule) in every figure.
pub(crate) const PROPOSED: RGBColor = RGBColor(0, 114, 178);
/// The averaging baseline.
pub(crate) const BASELINE: RGBColor = RGBColor(213, 94, 0);
/// The random schedule.
pub(crate) const RANDOM: RGBColor = RGBColor(0, 158, 115);
/// The random walk with step 1.
pub(crate) const WALK1: RGBColor = RGBColor(204, 121, 167);
/// The random walk with step 5.
pub(crate) const WALK5: RGBColor = RGBColor(230, 159, 0);
/// The population (as opposed to the controller a run keeps).
pub(crate) const POPULATION: RGBColor = RGBColor(110, 110, 110);
/// The learning-set outline on the heatmaps.
pub(crate) const OUTLINE: RGBColor = RGBColor(0, 200, 255);

/// The colour of a schedule (the incremental one is the proposed method's).
pub(crate) fn schedule_colour(s: ScheduleKind) -> RGBColor {
    match s {
        ScheduleKind::Incremental => PROPOSED,
        ScheduleKind::Random => RANDOM,
        ScheduleKind::Walk1 => WALK1,
        ScheduleKind::Walk5 => WALK5,
    }
}

/// One colour per group where a figure shows several groups (the body-set figures): the
/// Okabe–Ito colours, in the order of the groups, repeating after eight.
pub(crate) fn group_colour(k: usize) -> RGBColor {
    const COLOURS: [RGBColor; 8] = [
        PROPOSED,
        BASELINE,
        RANDOM,
        WALK1,
        WALK5,
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    COLOURS[k % COLOURS.len()]
}

type DrawResult = Result<(), String>;

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Approximate width in pixels of `text` at plotters size `size` (DejaVu Sans averages about
/// 0.6 em a character).
fn text_width(text: &str, size: u32) -> i32 {
    (text.chars().count() as f64 * 0.6 * size as f64 / 1.24).ceil() as i32
}

/// One box-plot panel: one box per category, the number of runs under each.
#[derive(Clone, Debug)]
pub(crate) struct BoxPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub values: Vec<Vec<f64>>,
    pub colours: Vec<RGBColor>,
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
    pub colour: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// Optional band (x, low, high) drawn translucent behind the line.
    pub band: Vec<(f64, f64, f64)>,
    /// A filled circle on every point of the line (for lines over a few discrete values).
    pub markers: bool,
    /// Single values drawn as small open circles in the series' colour (e.g. each run's).
    pub dots: Vec<(f64, f64)>,
}

impl Default for Series {
    fn default() -> Self {
        Series {
            colour: PROPOSED,
            points: Vec::new(),
            band: Vec::new(),
            markers: false,
            dots: Vec::new(),
        }
    }
}

/// One panel of body-set scores over two parameters: a value per body at its (x, y), drawn as
/// cells when the bodies fill most of a lattice of their values, else as coloured discs.
#[derive(Clone, Debug)]
pub(crate) struct PointPanel {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    /// (x, y, value; `None`: no finite value).
    pub points: Vec<(f64, f64, Option<f64>)>,
    /// Points to outline (the learning bodies on the slice).
    pub outline: Vec<(f64, f64)>,
}

/// One line-chart panel.
#[derive(Clone, Debug)]
pub(crate) struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// x positions of vertical dashed markers (restarts).
    pub vlines: Vec<f64>,
}

/// A panel of any kind.
#[derive(Clone, Debug)]
pub(crate) enum Panel {
    Box(BoxPanel),
    Line(LinePanel),
}

/// What a legend entry looks like.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mark {
    /// A solid line.
    Line,
    /// A line with a translucent band (median and IQR).
    Band,
    /// A dashed grey line.
    Dashed,
    /// An outlined square.
    Outline,
}

/// One legend entry.
#[derive(Clone, Debug)]
pub(crate) struct LegendEntry {
    pub name: String,
    pub colour: RGBColor,
    pub mark: Mark,
}

/// A whole figure, [`WIDTH`] wide.
#[derive(Clone, Debug)]
pub(crate) enum Figure {
    /// Panels on a grid of `cols` columns, each `panel_height` high, under a legend strip
    /// (when `legend` is not empty).
    Grid {
        panels: Vec<Panel>,
        cols: usize,
        panel_height: u32,
        legend: Vec<LegendEntry>,
    },
    /// Heatmaps one above the other sharing one colour scale, a colour bar on the right, the
    /// learning-set outline explained in the legend strip.
    Heat {
        panels: Vec<HeatPanel>,
        colorbar_label: String,
    },
    /// Body-set panels over two parameters one above the other, one colour scale, a colour bar
    /// on the right; `note` (lines of text, e.g. the values held) and the outline's legend
    /// above them.
    Points {
        panels: Vec<PointPanel>,
        colorbar_label: String,
        note: Vec<String>,
    },
}

const HEAT_ROW: u32 = 640;
const BAR_W: u32 = 230;

impl Figure {
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Grid {
                panels,
                cols,
                panel_height,
                legend,
            } => {
                let rows = panels.len().div_ceil((*cols).max(1)).max(1) as u32;
                let strip = if legend.is_empty() {
                    0
                } else {
                    legend_height(legend)
                };
                (WIDTH, panel_height * rows + strip)
            }
            Figure::Heat { panels, .. } => (
                WIDTH,
                HEAT_ROW * panels.len().max(1) as u32 + legend_height(&heat_legend()),
            ),
            Figure::Points { panels, note, .. } => (
                WIDTH,
                HEAT_ROW * panels.len().max(1) as u32
                    + note_height(note)
                    + points_legend(panels).map_or(0, |l| legend_height(&l)),
            ),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(s)?;
        match self {
            Figure::Grid {
                panels,
                cols,
                legend,
                ..
            } => {
                let body = if legend.is_empty() {
                    root.clone()
                } else {
                    let (top, body) = root.split_vertically(legend_height(legend));
                    draw_legend(&top, legend)?;
                    body
                };
                let cols = (*cols).max(1);
                let rows = panels.len().div_ceil(cols).max(1);
                let areas = body.split_evenly((rows, cols));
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
            } => {
                let legend = heat_legend();
                let (top, body) = root.split_vertically(legend_height(&legend));
                draw_legend(&top, &legend)?;
                draw_heat(&body, panels, colorbar_label)?;
            }
            Figure::Points {
                panels,
                colorbar_label,
                note,
            } => {
                let (top, body) = root.split_vertically(note_height(note));
                draw_note(&top, note)?;
                let body = match points_legend(panels) {
                    Some(legend) => {
                        let (top, body) = body.split_vertically(legend_height(&legend));
                        draw_legend(&top, &legend)?;
                        body
                    }
                    None => body,
                };
                draw_points(&body, panels, colorbar_label)?;
            }
        }
        root.present().map_err(s)
    }
}

/// The lines of `note` wrapped at [`WIDTH`] (words kept whole).
fn wrap(note: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for para in note {
        let mut line = String::new();
        for word in para.split(' ') {
            let next = if line.is_empty() {
                word.to_string()
            } else {
                format!("{line} {word}")
            };
            if text_width(&next, TEXT) > WIDTH as i32 - 40 && !line.is_empty() {
                out.push(std::mem::take(&mut line));
                line = word.to_string();
            } else {
                line = next;
            }
        }
        out.push(line);
    }
    out
}

fn note_height(note: &[String]) -> u32 {
    if note.is_empty() {
        0
    } else {
        wrap(note).len() as u32 * LINE as u32 + 24
    }
}

fn draw_note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, note: &[String]) -> DrawResult {
    let style = TextStyle::from((FONT, TEXT).into_font()).pos(Pos::new(HPos::Left, VPos::Top));
    for (k, line) in wrap(note).iter().enumerate() {
        area.draw(&Text::new(
            line.clone(),
            (20, 14 + k as i32 * LINE),
            style.clone(),
        ))
        .map_err(s)?;
    }
    Ok(())
}

/// The legend of a points figure: the outline, when a panel has one.
fn points_legend(panels: &[PointPanel]) -> Option<Vec<LegendEntry>> {
    panels.iter().any(|p| !p.outline.is_empty()).then(|| {
        vec![LegendEntry {
            name: "learning body (the group trained on it)".into(),
            colour: OUTLINE,
            mark: Mark::Outline,
        }]
    })
}

fn heat_legend() -> Vec<LegendEntry> {
    vec![LegendEntry {
        name: "learning set (the cells trained on)".into(),
        colour: OUTLINE,
        mark: Mark::Outline,
    }]
}

/// Entry widths: mark, gap, text, spacing.
fn entry_width(e: &LegendEntry) -> i32 {
    60 + 12 + text_width(&e.name, TEXT) + 40
}

/// Lines the legend needs at [`WIDTH`].
fn legend_lines(legend: &[LegendEntry]) -> Vec<Vec<&LegendEntry>> {
    let mut lines: Vec<Vec<&LegendEntry>> = vec![Vec::new()];
    let mut x = 20;
    for e in legend {
        let w = entry_width(e);
        if x + w > WIDTH as i32 && lines.last().is_some_and(|l| !l.is_empty()) {
            lines.push(Vec::new());
            x = 20;
        }
        if let Some(l) = lines.last_mut() {
            l.push(e);
        }
        x += w;
    }
    lines
}

fn legend_height(legend: &[LegendEntry]) -> u32 {
    LEGEND_H + (legend_lines(legend).len() as u32 - 1) * LINE as u32
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    legend: &[LegendEntry],
) -> DrawResult {
    let style = TextStyle::from((FONT, TEXT).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (row, line) in legend_lines(legend).iter().enumerate() {
        let y = LEGEND_H as i32 / 2 + row as i32 * LINE;
        let mut x = 20;
        for e in line {
            let c = e.colour;
            match e.mark {
                Mark::Line => area
                    .draw(&PathElement::new(
                        vec![(x, y), (x + 60, y)],
                        c.stroke_width(5),
                    ))
                    .map_err(s)?,
                Mark::Band => {
                    area.draw(&Rectangle::new(
                        [(x, y - 14), (x + 60, y + 14)],
                        c.mix(0.25).filled(),
                    ))
                    .map_err(s)?;
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 60, y)],
                        c.stroke_width(5),
                    ))
                    .map_err(s)?;
                }
                Mark::Dashed => {
                    for k in 0..4 {
                        let a = x + k * 16;
                        area.draw(&PathElement::new(
                            vec![(a, y), (a + 9, y)],
                            POPULATION.stroke_width(3),
                        ))
                        .map_err(s)?;
                    }
                }
                Mark::Outline => area
                    .draw(&Rectangle::new(
                        [(x + 8, y - 20), (x + 52, y + 20)],
                        c.stroke_width(5),
                    ))
                    .map_err(s)?,
            }
            area.draw(&Text::new(e.name.clone(), (x + 72, y), style.clone()))
                .map_err(s)?;
            x += entry_width(e);
        }
    }
    Ok(())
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
    // Both files are written whole under a temporary name and renamed into place: a full disk
    // leaves the previous figure (or none), never a truncated one.
    let (width, height) = size;
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    draw_whole(
        fig,
        &BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area(),
        &png,
    )?;
    let encoded = encode_png(&pixels, width, height).map_err(|e| plot_error(&png, e))?;
    runfmt::atomic::write_atomic(&png, &encoded).map_err(|e| plot_error(&png, e))?;
    let mut text = String::new();
    draw_whole(
        fig,
        &SVGBackend::with_string(&mut text, size).into_drawing_area(),
        &svg,
    )?;
    runfmt::atomic::write_atomic(&svg, text.as_bytes()).map_err(|e| plot_error(&svg, e))?;
    Ok(vec![png, svg])
}

/// Draw `fig` on `root` and present it; errors name `path`, the file it is for.
fn draw_whole<DB: DrawingBackend>(
    fig: &Figure,
    root: &DrawingArea<DB, Shift>,
    path: &Path,
) -> Result<(), Error> {
    fig.draw(root).map_err(|message| Error::Plot {
        path: path.to_path_buf(),
        message,
    })?;
    root.present().map_err(|e| plot_error(path, e))
}

/// A failure drawing or writing figure file `path`.
fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// An RGB buffer as PNG, encoded as plotters' own file target (through the `image` crate)
/// did: fast compression, adaptive filtering, so figures stay byte for byte what they were.
fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_filter(png::FilterType::Sub);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(pixels)?;
        writer.finish()?;
    }
    Ok(out)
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

/// Tick labels for an axis reaching `top`: in thousands (`5k`, `20k`) from 10,000 on, so
/// that long numbers do not crowd a one-column axis.
fn ticks_up_to(top: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| {
        if top.abs() >= 10_000.0 && *v != 0.0 {
            format!("{}k", tick(&(v / 1000.0)))
        } else {
            tick(v)
        }
    }
}

fn no_data<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        title.to_string(),
        (20, 10),
        (FONT, TITLE).into_font(),
    ))
    .map_err(s)?;
    area.draw(&Text::new(
        "no data".to_string(),
        (w as i32 / 2 - 60, h as i32 / 2),
        (FONT, TEXT).into_font().color(&RGBColor(120, 120, 120)),
    ))
    .map_err(s)
}

/// Gap between a panel's title and its plotting area: half a line of label text, since the
/// topmost y tick label sits centred on its tick and so reaches that far above the plot (with
/// plotters' own 5 px the "(b) local" title ran into its "-100").
const TITLE_GAP: i32 = LINE / 2 + 6;

/// `area` less its margin, with `title` centred at the top; returns the area under the title
/// and the gap, on which the panel's chart is built (with no caption of its own).
fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let body = area
        .margin(14, 14, 14, 14)
        .titled(title, (FONT, TITLE))
        .map_err(s)?;
    Ok(body.margin(TITLE_GAP, 0, 0, 0))
}

/// A categorical x axis over f64: category k sits at x = k, the axis spans −0.5 .. n − 0.5.
/// Its tick labels are drawn by [`draw_box`] (staggered when they would collide).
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

/// Width of the y-label area for tick labels like `-1000` and a rotated description.
const Y_AREA: u32 = 175;

/// Box plot in matplotlib's style: box Q1–Q3 (numpy linear percentiles), median line,
/// whiskers to the furthest values within 1.5·IQR, points beyond them drawn as circles; under
/// each box its category and its number of runs.
fn draw_box<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &BoxPanel) -> DrawResult {
    let n = p.categories.len();
    if n == 0 || p.values.iter().all(|v| v.is_empty()) {
        return no_data(area, &p.title);
    }
    let (w, _) = area.dim_in_pixel();
    let spacing = (w as i32 - Y_AREA as i32 - 30) / n as i32;
    let widest = p
        .categories
        .iter()
        .map(|c| text_width(c, TEXT))
        .max()
        .unwrap_or(0);
    let stagger = widest + 12 > spacing;
    let counts: Vec<String> = p.values.iter().map(|v| v.len().to_string()).collect();
    let long_counts = counts
        .iter()
        .all(|c| text_width(&format!("n = {c}"), TEXT) + 12 <= spacing);
    let label_rows = if stagger { 2 } else { 1 };
    let x_area = (LINE * (label_rows + 2) + 14) as u32;
    let (lo, hi) = padded_range(p.values.iter().flatten().copied());
    let body = titled(area, &p.title)?;
    let mut chart = ChartBuilder::on(&body)
        .x_label_area_size(x_area)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(CategoryAxis { n }, lo..hi)
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&|_| String::new())
        .y_label_formatter(&tick)
        .y_labels(5)
        .light_line_style(RGBColor(238, 238, 238))
        .label_style((FONT, TEXT))
        .axis_desc_style((FONT, TEXT))
        .draw()
        .map_err(s)?;
    // Category labels and run counts under the axis.
    let base = area.get_base_pixel();
    let centre = TextStyle::from((FONT, TEXT).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    let grey = centre.color(&RGBColor(90, 90, 90));
    for (k, cat) in p.categories.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(k as f64, lo));
        let (x, y) = (x - base.0, y - base.1 + 8);
        let row = if stagger { (k % 2) as i32 } else { 0 };
        area.draw(&Text::new(cat.clone(), (x, y + row * LINE), centre.clone()))
            .map_err(s)?;
        let count = if long_counts {
            format!("n = {}", counts[k])
        } else {
            counts[k].clone()
        };
        area.draw(&Text::new(count, (x, y + label_rows * LINE), grey.clone()))
            .map_err(s)?;
    }
    if !long_counts {
        let (x, y) = chart.backend_coord(&(-0.5, lo));
        let right = TextStyle::from((FONT, TEXT).into_font())
            .pos(Pos::new(HPos::Right, VPos::Top))
            .color(&RGBColor(90, 90, 90));
        area.draw(&Text::new(
            "n".to_string(),
            (x - base.0 - 14, y - base.1 + 8 + label_rows * LINE),
            right,
        ))
        .map_err(s)?;
    }
    for (k, vals) in p.values.iter().enumerate() {
        let Some([q1, q2, q3]) = crate::stats::quartiles(vals) else {
            continue;
        };
        let x = k as f64;
        let c = p.colours.get(k).copied().unwrap_or(PROPOSED);
        let iqr = q3 - q1;
        let inside: Vec<f64> = vals
            .iter()
            .copied()
            .filter(|v| *v >= q1 - 1.5 * iqr && *v <= q3 + 1.5 * iqr)
            .collect();
        let wlo = inside.iter().copied().fold(q1, f64::min);
        let whi = inside.iter().copied().fold(q3, f64::max);
        let bw = 0.3;
        chart
            .draw_series([
                Rectangle::new([(x - bw, q1), (x + bw, q3)], c.mix(0.35).filled()),
                Rectangle::new([(x - bw, q1), (x + bw, q3)], c.stroke_width(3)),
            ])
            .map_err(s)?;
        chart
            .draw_series([
                PathElement::new(vec![(x - bw, q2), (x + bw, q2)], BLACK.stroke_width(4)),
                PathElement::new(vec![(x, q1), (x, wlo)], c.stroke_width(3)),
                PathElement::new(vec![(x, q3), (x, whi)], c.stroke_width(3)),
                PathElement::new(
                    vec![(x - bw / 2.0, wlo), (x + bw / 2.0, wlo)],
                    c.stroke_width(3),
                ),
                PathElement::new(
                    vec![(x - bw / 2.0, whi), (x + bw / 2.0, whi)],
                    c.stroke_width(3),
                ),
            ])
            .map_err(s)?;
        chart
            .draw_series(
                vals.iter()
                    .filter(|v| **v < wlo || **v > whi)
                    .map(|v| Circle::new((x, *v), 6, c.stroke_width(2))),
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
            .chain(s.dots.iter().map(|q| q.1))
    }));
    let body = titled(area, &p.title)?;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(40 - 14)
        .x_label_area_size((2 * LINE + 14) as u32)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(s)?;
    let x_ticks = ticks_up_to(x1.abs().max(x0.abs()));
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&x_ticks)
        .y_label_formatter(&tick)
        .x_labels(5)
        .y_labels(5)
        .light_line_style(RGBColor(238, 238, 238))
        .label_style((FONT, TEXT))
        .axis_desc_style((FONT, TEXT))
        .draw()
        .map_err(s)?;
    for &x in &p.vlines {
        chart
            .draw_series(DashedLineSeries::new(
                [(x, y0), (x, y1)],
                9,
                7,
                POPULATION.stroke_width(3),
            ))
            .map_err(s)?;
    }
    for ser in &p.series {
        let c = ser.colour;
        if !ser.band.is_empty() {
            let mut poly: Vec<(f64, f64)> = ser.band.iter().map(|b| (b.0, b.2)).collect();
            poly.extend(ser.band.iter().rev().map(|b| (b.0, b.1)));
            chart
                .draw_series([Polygon::new(poly, c.mix(0.22).filled())])
                .map_err(s)?;
        }
        chart
            .draw_series(LineSeries::new(
                ser.points.iter().copied(),
                c.stroke_width(4),
            ))
            .map_err(s)?;
        if ser.markers {
            chart
                .draw_series(ser.points.iter().map(|&q| Circle::new(q, 9, c.filled())))
                .map_err(s)?;
        }
        chart
            .draw_series(
                ser.dots
                    .iter()
                    .map(|&q| Circle::new(q, 7, c.mix(0.8).stroke_width(2))),
            )
            .map_err(s)?;
    }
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

/// The colour bar's value axis: linear from `lo` to `hi`, ticked at `ticks` (see
/// [`bar_ticks`]) instead of plotters' round values alone.
#[derive(Clone, Debug)]
struct BarAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for BarAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = if self.hi > self.lo {
            (value - self.lo) / (self.hi - self.lo)
        } else {
            0.5
        };
        limit.0 + ((limit.1 - limit.0) as f64 * t).round() as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Bold points only: the bar has no light grid lines.
        if hint.max_num_points() == 0 || hint.weight().allow_light_points() {
            return Vec::new();
        }
        self.ticks.clone()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// The colour bar's ticks: its two ends (the lowest and the highest value drawn, so the scale
/// can be read off at both), and round values between them at least an eighth of the range
/// away from either end, so that no two labels touch.
fn bar_ticks(vmin: f64, vmax: f64) -> Vec<f64> {
    let range = vmax - vmin;
    let mut out = vec![vmin];
    if range > 0.0 && range.is_finite() {
        let raw = range / 5.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * mag);
        let gap = range / 8.0;
        let first = (vmin / step).ceil() as i64;
        let last = (vmax / step).floor() as i64;
        out.extend(
            (first..=last)
                .map(|k| k as f64 * step)
                .filter(|v| *v > vmin + gap && *v < vmax - gap),
        );
    }
    out.push(vmax);
    out
}

/// A colour-bar label: round to the decimals the bar's range needs (none for a range of 10 or
/// more, one below that, …), so that the end labels are as short as the round ones.
fn bar_tick(v: f64, vmin: f64, vmax: f64) -> String {
    let range = (vmax - vmin).abs();
    let decimals = if range > 0.0 && range.is_finite() {
        (1.0 - range.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        2
    };
    let t = format!("{v:.decimals$}");
    // No "-0".
    if t.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        t.trim_start_matches('-').to_string()
    } else {
        t
    }
}

const MISSING: RGBColor = RGBColor(200, 200, 200);

fn draw_heat<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[HeatPanel],
    colorbar_label: &str,
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (maps, bar) = root.split_horizontally(w.saturating_sub(BAR_W));
    let (vmin, vmax) = colour_range(
        panels
            .iter()
            .flat_map(|p| p.cells.iter().flatten().copied()),
    );
    let areas = maps.split_evenly((panels.len().max(1), 1));
    for (p, a) in panels.iter().zip(areas.iter()) {
        let edge = |axis: usize, k: f64| p.start[axis] + (k - 0.5) * p.step[axis];
        let side = p.side as f64;
        let body = titled(a, &p.title)?;
        let mut chart = ChartBuilder::on(&body)
            .x_label_area_size((2 * LINE + 14) as u32)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(edge(0, 0.0)..edge(0, side), edge(1, 0.0)..edge(1, side))
            .map_err(s)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&p.x_name)
            .y_desc(&p.y_name)
            .x_labels(6)
            .y_labels(5)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style((FONT, TEXT))
            .axis_desc_style((FONT, TEXT))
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
                            Some(v) if v.is_finite() => fitness_colour(v, vmin, vmax),
                            Some(_) => magma(0.0),
                            None => MISSING,
                        };
                        Rectangle::new(cell(i, j), c.filled())
                    }),
            )
            .map_err(s)?;
        // Outline the learning set: every cell side that borders a non-learning cell.
        let segs = outline_segments(&p.outline, cell);
        chart
            .draw_series(
                segs.into_iter()
                    .map(|v| PathElement::new(v, OUTLINE.stroke_width(5))),
            )
            .map_err(s)?;
    }
    draw_colour_bar(&bar, vmin, vmax, colorbar_label)
}

/// The lowest and highest finite value of `values`, widened when they are equal ((0, 1) when
/// there is none): the ends of a colour scale.
fn colour_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

/// The colour bar from `vmin` to `vmax` in `bar`, labelled `label`.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    vmin: f64,
    vmax: f64,
    label: &str,
) -> DrawResult {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(70)
        .margin_bottom(120)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(BAR_W - 60)
        .build_cartesian_2d(
            0.0f64..1.0,
            BarAxis {
                lo: vmin,
                hi: vmax,
                ticks: bar_ticks(vmin, vmax),
            },
        )
        .map_err(s)?;
    let bar_label = |v: &f64| bar_tick(*v, vmin, vmax);
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&bar_label)
        .label_style((FONT, TEXT))
        .axis_desc_style((FONT, TEXT))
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

/// Cell edges of the sorted distinct `values`: midway between neighbours, the outer edges as
/// far out as the nearest inner one (a single value gets a cell of ±5 % of itself, or ±0.5).
fn edges(values: &[f64]) -> Vec<f64> {
    match values {
        [] => Vec::new(),
        [v] => {
            let d = if v.abs() > 1e-9 { v.abs() * 0.05 } else { 0.5 };
            vec![v - d, v + d]
        }
        _ => {
            let n = values.len();
            let mut e = vec![values[0] - (values[1] - values[0]) / 2.0];
            e.extend(values.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(values[n - 1] + (values[n - 1] - values[n - 2]) / 2.0);
            e
        }
    }
}

/// At most `n` of the sorted `values`, evenly spaced, the first and last among them.
fn thinned(values: &[f64], n: usize) -> Vec<f64> {
    if values.len() <= n || n < 2 {
        return values.to_vec();
    }
    let mut out: Vec<f64> = (0..n)
        .map(|k| values[k * (values.len() - 1) / (n - 1)])
        .collect();
    out.dedup();
    out
}

/// Round values (1, 2 or 5 × a power of ten apart, about five of them) inside `[lo, hi]`.
fn round_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let range = hi - lo;
    if !(range > 0.0 && range.is_finite()) {
        return vec![lo];
    }
    let raw = range / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The sorted distinct values of `v`.
fn distinct_sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Body-set panels: cells over the bodies' own values when they fill at least half of the
/// lattice those values span (and it has at most 900 cells), else a disc per body; one
/// colour scale (bright = low fitness = good), grey for a body without a finite value.
fn draw_points<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[PointPanel],
    colorbar_label: &str,
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (maps, bar) = root.split_horizontally(w.saturating_sub(BAR_W));
    let (vmin, vmax) = colour_range(
        panels
            .iter()
            .flat_map(|p| p.points.iter().filter_map(|q| q.2)),
    );
    let areas = maps.split_evenly((panels.len().max(1), 1));
    for (p, a) in panels.iter().zip(areas.iter()) {
        let xs = distinct_sorted(p.points.iter().map(|q| q.0));
        let ys = distinct_sorted(p.points.iter().map(|q| q.1));
        let cells = p.points.len() * 2 >= xs.len() * ys.len() && xs.len() * ys.len() <= 900;
        // Cells are ticked at the bodies' own values; discs at round values.
        let ((xr, xt), (yr, yt)) = if cells {
            let axis = |v: &[f64]| {
                let e = edges(v);
                ((e[0], e[e.len() - 1]), thinned(v, 7))
            };
            (axis(&xs), axis(&ys))
        } else {
            let axis = |v: &[f64]| {
                let r = padded_range(v.iter().copied());
                (r, round_ticks(r.0, r.1))
            };
            (axis(&xs), axis(&ys))
        };
        let body = titled(a, &p.title)?;
        let mut chart = ChartBuilder::on(&body)
            .x_label_area_size((2 * LINE + 14) as u32)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(
                BarAxis {
                    lo: xr.0,
                    hi: xr.1,
                    ticks: xt,
                },
                BarAxis {
                    lo: yr.0,
                    hi: yr.1,
                    ticks: yt,
                },
            )
            .map_err(s)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&p.x_name)
            .y_desc(&p.y_name)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style((FONT, TEXT))
            .axis_desc_style((FONT, TEXT))
            .draw()
            .map_err(s)?;
        let colour = |v: Option<f64>| match v {
            Some(v) if v.is_finite() => fitness_colour(v, vmin, vmax),
            Some(_) => magma(0.0),
            None => MISSING,
        };
        if cells {
            let (ex, ey) = (edges(&xs), edges(&ys));
            let cell = |x: f64, y: f64| {
                let i = xs.iter().position(|&v| v == x).unwrap_or(0);
                let j = ys.iter().position(|&v| v == y).unwrap_or(0);
                [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])]
            };
            chart
                .draw_series(
                    p.points
                        .iter()
                        .map(|&(x, y, v)| Rectangle::new(cell(x, y), colour(v).filled())),
                )
                .map_err(s)?;
            // The outline of the learning bodies' cells: every side not shared with another
            // outlined cell.
            let idx = |o: &(f64, f64)| {
                Some((
                    xs.iter().position(|&v| v == o.0)?,
                    ys.iter().position(|&v| v == o.1)?,
                ))
            };
            let inside: Vec<(usize, usize)> = p.outline.iter().filter_map(idx).collect();
            let segs = outline_segments(&inside, |i, j| [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])]);
            chart
                .draw_series(
                    segs.into_iter()
                        .map(|v| PathElement::new(v, OUTLINE.stroke_width(5))),
                )
                .map_err(s)?;
        } else {
            chart
                .draw_series(p.points.iter().map(|&(x, y, v)| {
                    EmptyElement::at((x, y))
                        + Circle::new((0, 0), 16, colour(v).filled())
                        + Circle::new((0, 0), 16, RGBColor(60, 60, 60).stroke_width(2))
                }))
                .map_err(s)?;
            chart
                .draw_series(
                    p.outline
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 23, OUTLINE.stroke_width(5))),
                )
                .map_err(s)?;
        }
    }
    draw_colour_bar(&bar, vmin, vmax, colorbar_label)
}

/// The outline of a set of grid cells: every side of a cell that borders a cell outside the
/// set, as a two-point path; `corners(i, j)` is cell `(i, j)`'s lower and upper corner.
fn outline_segments(
    cells: &[(usize, usize)],
    corners: impl Fn(usize, usize) -> [(f64, f64); 2],
) -> Vec<Vec<(f64, f64)>> {
    let inside = |i: usize, j: usize| cells.contains(&(i, j));
    let mut segs = Vec::new();
    for &(i, j) in cells {
        let [(xa, ya), (xb, yb)] = corners(i, j);
        if i == 0 || !inside(i - 1, j) {
            segs.push(vec![(xa, ya), (xa, yb)]);
        }
        if !inside(i + 1, j) {
            segs.push(vec![(xb, ya), (xb, yb)]);
        }
        if j == 0 || !inside(i, j - 1) {
            segs.push(vec![(xa, ya), (xb, ya)]);
        }
        if !inside(i, j + 1) {
            segs.push(vec![(xa, yb), (xb, yb)]);
        }
    }
    segs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(&0.0), "0");
        assert_eq!(tick(&0.30000000000000004), "0.3");
        assert_eq!(tick(&23040.0), "23040");
        assert_eq!(tick(&-800.0), "-800");
        let big = ticks_up_to(23040.0);
        assert_eq!(
            (big(&5000.0), big(&20000.0), big(&0.0)),
            ("5k".into(), "20k".into(), "0".into())
        );
        assert_eq!(ticks_up_to(2000.0)(&1500.0), "1500");
    }

    /// `fig` drawn as SVG text.
    fn svg(fig: &Figure) -> String {
        assert!(ensure_font());
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
            fig.draw(&root).unwrap();
        }
        text
    }

    /// Every unrotated `<text>` of an SVG as plotters writes it, with its box
    /// `[left, top, right, bottom]` in pixels: width from the same 0.6 em a character as
    /// [`text_width`], height one em, placed by its `text-anchor` and its `dy` (`0.76em`: `y`
    /// is the top, `0.5ex`: the middle, `-0.5ex`: the bottom).
    fn text_boxes(svg: &str) -> Vec<(String, [f64; 4])> {
        let attr = |tag: &str, name: &str| -> Option<String> {
            let key = format!(" {name}=\"");
            let at = tag.find(&key)? + key.len();
            Some(tag[at..at + tag[at..].find('"')?].to_string())
        };
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let close = t.find('>')?;
                let tag = &t[..close];
                if tag.contains("transform=") {
                    return None;
                }
                let body = t[close + 1..t.find("</text>")?].trim().to_string();
                let num = |n: &str| attr(tag, n)?.parse::<f64>().ok();
                let (x, y, em) = (num("x")?, num("y")?, num("font-size")?);
                let w = body.chars().count() as f64 * 0.6 * em;
                let left = match attr(tag, "text-anchor").as_deref() {
                    Some("middle") => x - w / 2.0,
                    Some("end") => x - w,
                    _ => x,
                };
                let top = match attr(tag, "dy").as_deref() {
                    Some("0.76em") => y,
                    Some("-0.5ex") => y - em,
                    _ => y - em / 2.0,
                };
                Some((body, [left, top, left + w, top + em]))
            })
            .collect()
    }

    fn overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
        a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
    }

    #[test]
    fn a_panel_title_clears_its_topmost_tick_label() {
        // Two panels side by side, as the sets figure; the local values pad to a top of
        // -99.99, so the -100 tick (and its label) sits on the top edge of the plot, right
        // under the title "(b) local".
        let panel = |title: &str, values: Vec<f64>| {
            Panel::Box(BoxPanel {
                title: title.into(),
                x_label: "learning set size".into(),
                y_label: "fitness (−reward)".into(),
                categories: vec!["1".into(), "16".into()],
                values: vec![values.clone(), values],
                colours: vec![PROPOSED; 2],
            })
        };
        let fig = Figure::Grid {
            panels: vec![
                panel("(a) default", vec![-130.0, -120.0, -40.0]),
                panel("(b) local", vec![-130.0, -115.0, -101.69]),
            ],
            cols: 2,
            panel_height: 700,
            legend: Vec::new(),
        };
        let boxes = text_boxes(&svg(&fig));
        let tick = boxes
            .iter()
            .find(|(t, b)| t == "-100" && b[2] > WIDTH as f64 / 2.0)
            .expect("a -100 tick in panel (b)");
        let title = boxes.iter().find(|(t, _)| t == "(b) local").unwrap();
        // The case the test is about: the label right under the title, within a line of it.
        assert!(
            overlap(&title.1, &[tick.1[0], title.1[1], tick.1[2], title.1[3]])
                && tick.1[1] < title.1[3] + LINE as f64,
            "the -100 label is not under the title: {tick:?} {title:?}"
        );
        for (t, b) in boxes.iter().filter(|(t, _)| t.starts_with('(')) {
            for (u, c) in boxes.iter().filter(|(u, _)| u != t) {
                assert!(!overlap(b, c), "title {t:?} {b:?} runs into {u:?} {c:?}");
            }
        }
    }

    #[test]
    fn the_colour_bar_is_labelled_at_both_ends() {
        let side = 3;
        let cells: Vec<Option<f64>> = (0..side * side)
            .map(|k| Some(-141.3 + 63.1 * k as f64 / (side * side - 1) as f64))
            .collect();
        let fig = Figure::Heat {
            panels: vec![HeatPanel {
                title: "(f) |M| = 16".into(),
                x_name: "x".into(),
                y_name: "y".into(),
                start: [0.0, 0.0],
                step: [1.0, 1.0],
                side,
                cells,
                outline: vec![(0, 0)],
            }],
            colorbar_label: "fitness (−reward)".into(),
        };
        let boxes = text_boxes(&svg(&fig));
        let (w, _) = fig.size();
        // The bar's labels: right of the heatmaps.
        let bar: Vec<&(String, [f64; 4])> = boxes
            .iter()
            .filter(|(_, b)| b[0] > (w - BAR_W) as f64)
            .collect();
        let labels: Vec<&str> = bar.iter().map(|(t, _)| t.as_str()).collect();
        // Range 63.1: whole numbers; the ends are -141.3 and -78.2.
        for end in ["-141", "-78"] {
            assert!(labels.contains(&end), "no end label {end}: {labels:?}");
        }
        let top = bar.iter().find(|(t, _)| t == "-78").unwrap().1;
        let bottom = bar.iter().find(|(t, _)| t == "-141").unwrap().1;
        assert!(top[1] < bottom[1], "the highest value at the top");
        for (k, (t, b)) in bar.iter().enumerate() {
            for (u, c) in &bar[k + 1..] {
                assert!(!overlap(b, c), "bar labels {t:?} and {u:?} touch");
            }
        }
    }

    #[test]
    fn bar_ticks_keep_the_ends_and_round_values_clear_of_them() {
        assert_eq!(
            bar_ticks(-141.3, -78.2),
            vec![-141.3, -120.0, -100.0, -78.2]
        );
        assert_eq!(
            bar_ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(bar_ticks(5.0, 5.0), vec![5.0, 5.0]);
        assert_eq!(bar_tick(-141.3, -141.3, -78.2), "-141");
        assert_eq!(bar_tick(0.25, 0.0, 0.5), "0.25");
        assert_eq!(bar_tick(0.6000000000000001, 0.0, 1.0), "0.6");
        assert_eq!(bar_tick(-0.001, -0.5, 0.5), "0.0");
    }

    #[test]
    fn the_text_is_at_least_8_pt_at_one_column() {
        let pt = |size: u32| size as f64 / 1.24 / WIDTH as f64 * 3.3 * 72.0;
        assert!(pt(TEXT) >= 8.0 && pt(TITLE) >= pt(TEXT), "{}", pt(TEXT));
    }
}
