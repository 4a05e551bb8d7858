//! Line-chart figures (one or more panels side by side) written as SVG or PNG.
//!
//! The output format is chosen from the file extension (`.svg` or `.png`,
//! case-insensitive). Files are written atomically: the figure is rendered to a
//! temporary file in the destination directory and renamed over the target only
//! once rendering succeeded, so a crash never leaves a half-written plot.
//!
//! # Text
//! Text is rasterised by plotters' pure-Rust `ab_glyph` feature with DejaVu Sans, embedded
//! in the binary (`assets/`, licence in `assets/DejaVu-LICENSE.txt`), so plots need no
//! system library and no installed font.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Data points `(x, y)` in the units of the chart's axis labels.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure. Units belong in the axis labels, e.g. `"velocity v [m/s]"`.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Panel title.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Why a figure could not be written; each variant's message says what to change.
#[allow(missing_docs)] // the messages document the variants and their fields
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("unsupported plot file extension for '{}': only .svg or .png are allowed", path.display())]
    UnsupportedExtension { path: PathBuf },

    #[error("nothing to plot for '{}': the figure has no charts", path.display())]
    NoCharts { path: PathBuf },

    #[error("invalid panel size {width}x{height} px: width and height must be at least 50 px")]
    InvalidPanelSize { width: u32, height: u32 },

    #[error("chart '{title}' is empty: none of its series has any points")]
    EmptyChart { title: String },

    #[error(
        "series '{series}' in chart '{chart}' has non-finite data (NaN or infinity) at point #{index}: ({x}, {y})"
    )]
    NonFiniteData {
        chart: String,
        series: String,
        index: usize,
        x: f64,
        y: f64,
    },

    #[error("the embedded font could not be registered: {0}")]
    InvalidFont(String),

    #[error("failed to render plot '{}': {message}", path.display())]
    Backend { path: PathBuf, message: String },

    #[error("failed to write plot '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

// ---------------------------------------------------------------------------
// Fonts
// ---------------------------------------------------------------------------

/// Font family name under which the embedded font is registered with plotters.
const FAMILY: &str = "sans-serif";

static REGULAR: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");
static FONT: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), PlotError> {
    FONT.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, REGULAR)
            .map_err(|_| "regular face".to_string())?;
        plotters::style::register_font(FAMILY, FontStyle::Bold, BOLD)
            .map_err(|_| "bold face".to_string())
    })
    .clone()
    .map_err(PlotError::InvalidFont)
}

// ---------------------------------------------------------------------------
// Styling
// ---------------------------------------------------------------------------

/// Matplotlib "tab10" palette: distinct, colour-blind-friendly-ish, prints well.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4), // blue
    RGBColor(0xff, 0x7f, 0x0e), // orange
    RGBColor(0x2c, 0xa0, 0x2c), // green
    RGBColor(0xd6, 0x27, 0x28), // red
    RGBColor(0x94, 0x67, 0xbd), // purple
    RGBColor(0x8c, 0x56, 0x4b), // brown
    RGBColor(0xe3, 0x77, 0xc2), // pink
    RGBColor(0x7f, 0x7f, 0x7f), // grey
    RGBColor(0xbc, 0xbd, 0x22), // olive
    RGBColor(0x17, 0xbe, 0xcf), // cyan
];

const LINE_WIDTH: u32 = 2;
const MARGIN_FRACTION: f64 = 0.05;

fn series_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

// ---------------------------------------------------------------------------
// Public entry point
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(PlotError::UnsupportedExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// A figure of one or more charts side by side (panels in a row; e.g.
/// force-displacement and force-velocity next to each other).
///
/// `panel_size` is the size of one panel in pixels; the figure is
/// `panel_size.0 * charts.len()` wide and `panel_size.1` high.
pub fn write_figure(
    path: &Path,
    charts: &[Chart],
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let (format, size) = figure_size(path, charts.len(), panel_size)?;
    let ranges = charts.iter().map(validate).collect::<Result<Vec<_>, _>>()?;
    let panels: Vec<LinePanel> = charts
        .iter()
        .zip(ranges)
        .map(|(chart, r)| LinePanel {
            chart,
            r,
            size: panel_size,
        })
        .collect();
    render(path, format, size, &panels)
}

/// The format of `path` and the size of a figure of `n` panels of `panel_size` pixels, after
/// checking that there is a panel and that panels are at least 50 × 50 pixels.
fn figure_size(
    path: &Path,
    n: usize,
    panel_size: (u32, u32),
) -> Result<(Format, (u32, u32)), PlotError> {
    let format = format_of(path)?;
    if n == 0 {
        return Err(PlotError::NoCharts {
            path: path.to_path_buf(),
        });
    }
    let (pw, ph) = panel_size;
    let width = u32::try_from(n)
        .ok()
        .and_then(|n| pw.checked_mul(n))
        .filter(|_| pw >= 50 && ph >= 50)
        .ok_or(PlotError::InvalidPanelSize {
            width: pw,
            height: ph,
        })?;
    Ok((format, (width, ph)))
}

/// One panel of a figure: a chart with its ranges, drawn on any plotters backend.
trait Panel {
    /// The chart's title, for error messages.
    fn title(&self) -> &str;
    /// Draws the panel into `area`.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Draws `panels` side by side into a figure of `size` pixels and writes it to `path`
/// atomically (a temporary file renamed into place), as SVG or PNG.
fn render<P: Panel>(
    path: &Path,
    format: Format,
    size: (u32, u32),
    panels: &[P],
) -> Result<(), PlotError> {
    ensure_font()?;
    let tmp = TempFile::new(path, format)?;
    let backend_err = |e: String| PlotError::Backend {
        path: path.to_path_buf(),
        message: e,
    };
    match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw_panels(&root, panels).map_err(backend_err)?;
                root.present().map_err(|e| backend_err(e.to_string()))?;
            }
            std::fs::write(&tmp.path, svg.as_bytes()).map_err(|e| tmp.io_err(e))?;
        }
        Format::Png => {
            // The bitmap encoder picks the format from the extension, so the temp file
            // keeps the `.png` suffix.
            let root = BitMapBackend::new(&tmp.path, size).into_drawing_area();
            draw_panels(&root, panels).map_err(backend_err)?;
            root.present().map_err(|e| backend_err(e.to_string()))?;
        }
    }
    tmp.commit(path)
}

fn draw_panels<DB: DrawingBackend, P: Panel>(
    root: &DrawingArea<DB, Shift>,
    panels: &[P],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((1, panels.len()));
    for (area, panel) in areas.iter().zip(panels) {
        panel
            .draw(area)
            .map_err(|e| format!("chart '{}': {e}", panel.title()))?;
    }
    Ok(())
}

/// A line chart's panel.
struct LinePanel<'a> {
    chart: &'a Chart,
    /// Its padded axis ranges.
    r: Ranges,
    /// Panel size [px].
    size: (u32, u32),
}

impl Panel for LinePanel<'_> {
    fn title(&self) -> &str {
        &self.chart.title
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_chart(area, self.chart, &self.r, self.size).map_err(|e| e.to_string())
    }
}

// ---------------------------------------------------------------------------
// Validation and ranges
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
struct Ranges {
    /// Padded axis ranges.
    x: (f64, f64),
    y: (f64, f64),
    /// Extent of the y data itself.
    raw_y: (f64, f64),
}

/// Checks the chart's data and returns its padded axis ranges.
fn validate(chart: &Chart) -> Result<Ranges, PlotError> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &chart.series {
        for (index, &(x, y)) in s.points.iter().enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(PlotError::NonFiniteData {
                    chart: chart.title.clone(),
                    series: s.label.clone(),
                    index,
                    x,
                    y,
                });
            }
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 > x1 {
        return Err(PlotError::EmptyChart {
            title: chart.title.clone(),
        });
    }
    Ok(Ranges {
        x: padded(x0, x1),
        y: padded(y0, y1),
        raw_y: (y0, y1),
    })
}

/// Data range widened by 5 % of its span on each side; a degenerate
/// (single-value) range gets a symmetric pad so the axis is still drawable.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 && span.is_finite() {
        span * MARGIN_FRACTION
    } else if lo != 0.0 {
        lo.abs() * MARGIN_FRACTION
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

fn contains_zero((lo, hi): (f64, f64)) -> bool {
    lo < 0.0 && 0.0 < hi
}

/// Number of decimals that makes tick labels of a ~10-tick axis distinct.
fn tick_decimals((lo, hi): (f64, f64)) -> usize {
    let step = (hi - lo) / 10.0;
    if step <= 0.0 || !step.is_finite() {
        return 2;
    }
    (-step.log10().floor()).clamp(0.0, 9.0) as usize
}

fn format_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // Avoid "-0" / "-0.00".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

// ---------------------------------------------------------------------------
// Legend placement
// ---------------------------------------------------------------------------

/// Where the legend goes, given its size as fractions `(w, h)` of the plot
/// area: the corner whose legend-sized box covers the fewest samples of the
/// data lines (segments are sampled so sparse lines count too). Returns the
/// corner and how many samples it covers.
fn legend_position(chart: &Chart, r: &Ranges, (w, h): (f64, f64)) -> (SeriesLabelPosition, usize) {
    let corners = [
        (SeriesLabelPosition::UpperLeft, (0.0, w), (1.0 - h, 1.0)),
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - w, 1.0),
            (1.0 - h, 1.0),
        ),
        (SeriesLabelPosition::LowerRight, (1.0 - w, 1.0), (0.0, h)),
        (SeriesLabelPosition::LowerLeft, (0.0, w), (0.0, h)),
    ];
    let norm = |(x, y): (f64, f64)| ((x - r.x.0) / (r.x.1 - r.x.0), (y - r.y.0) / (r.y.1 - r.y.0));
    let mut counts = [0usize; 4];
    let mut visit = |(x, y): (f64, f64)| {
        for (c, (_, (xa, xb), (ya, yb))) in counts.iter_mut().zip(&corners) {
            if (*xa..=*xb).contains(&x) && (*ya..=*yb).contains(&y) {
                *c += 1;
            }
        }
    };
    for s in &chart.series {
        let pts: Vec<_> = s.points.iter().copied().map(norm).collect();
        if let Some(&last) = pts.last() {
            visit(last);
        }
        for seg in pts.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 0.005)
                .ceil()
                .clamp(1.0, 400.0) as usize;
            for k in 0..steps {
                let t = k as f64 / steps as f64;
                visit((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
            }
        }
    }
    // First minimum wins, so ties prefer upper-left, then upper-right.
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    (corners[best].0.clone(), counts[best])
}

/// Raises the top of the y range so the data stays below a legend that takes
/// the fraction `h` of the plot height (used when every corner has data).
fn with_headroom(r: &Ranges, h: f64) -> Ranges {
    let free = 1.0 - h - 0.02;
    let y1 = r.y.0 + (r.raw_y.1 - r.y.0) / free;
    Ranges {
        y: (r.y.0, y1.max(r.y.1)),
        ..*r
    }
}

// ---------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    r: &Ranges,
    (pw, ph): (u32, u32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    // Scale text with the panel; 1.0 for a 640x480 panel.
    let s = (f64::from(pw.min(ph * 4 / 3)) / 640.0).clamp(0.75, 3.0);
    let px = |v: f64| (v * s).round().max(1.0);
    // Note: `FontDesc::style()` keeps the previously resolved face in plotters
    // 0.3.7, so the bold style must be given when the font is created.
    let title_font = (FAMILY, px(20.0), FontStyle::Bold).into_font();
    let desc_font = (FAMILY, px(16.0)).into_font();
    let tick_font = (FAMILY, px(14.0)).into_font();
    let legend_font = (FAMILY, px(14.0)).into_font();

    let tick_width = |r: &Ranges| {
        let yd = tick_decimals(r.y);
        [r.y.0, r.y.1, (r.y.0 + r.y.1) / 2.0]
            .iter()
            .map(|&v| format_tick(v, yd).len())
            .max()
            .unwrap_or(4) as f64
    };
    let margin = px(14.0);
    let margin_right = px(22.0);
    let x_label_area = px(48.0);
    let y_label_area = px(30.0 + 8.0 * tick_width(r));
    let legend_margin = px(10.0);
    let legend_sample = px(30.0);

    // Legend size (as plotters lays it out) relative to the estimated plot area.
    let labels: Vec<&str> = chart.series.iter().map(|s| s.label.as_str()).collect();
    let has_legend = labels.iter().any(|l| !l.is_empty());
    let text_w = labels
        .iter()
        .map(|l| {
            legend_font
                .box_size(l)
                .map(|(w, _)| f64::from(w))
                .unwrap_or(0.6 * px(14.0) * l.len() as f64)
        })
        .fold(0.0, f64::max);
    let line_h = px(14.0);
    let legend_w = text_w + legend_sample + 2.0 * legend_margin + 5.0;
    let legend_h =
        (labels.len().max(1) - 1) as f64 * 1.25 * line_h + line_h + 2.0 * legend_margin + 5.0;
    let title_h = if chart.title.is_empty() {
        0.0
    } else {
        1.3 * px(20.0)
    };
    let area_w = (f64::from(pw) - 2.0 * margin - (margin_right - margin) - y_label_area).max(1.0);
    let area_h = (f64::from(ph) - 2.0 * margin - title_h - x_label_area).max(1.0);
    let legend_frac = ((legend_w + 8.0) / area_w, (legend_h + 8.0) / area_h);

    let (mut legend_pos, covered) = legend_position(chart, r, legend_frac);
    // Every corner has data under it: a short legend gets room above the
    // data; a tall one (many series) goes outside, right of the plot area.
    let outside =
        has_legend && covered > 0 && legend_frac.1 >= 0.35 && legend_w < 0.4 * f64::from(pw);
    let r = &if has_legend && covered > 0 && !outside {
        legend_pos = SeriesLabelPosition::UpperLeft;
        with_headroom(r, legend_frac.1)
    } else {
        *r
    };
    let legend_gap = px(12.0);
    let margin_right = if outside {
        margin_right + legend_w + legend_gap
    } else {
        margin_right
    };

    let xd = tick_decimals(r.x);
    let yd = tick_decimals(r.y);
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, title_font)
        .margin(margin as u32)
        .margin_right(margin_right as u32)
        .x_label_area_size(x_label_area as u32)
        .y_label_area_size(y_label_area as u32)
        .build_cartesian_2d(r.x.0..r.x.1, r.y.0..r.y.1)?;
    let x_fmt = move |v: &f64| format_tick(*v, xd);
    let y_fmt = move |v: &f64| format_tick(*v, yd);
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(desc_font)
        .label_style(tick_font)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
        .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
        .max_light_lines(4)
        .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
        .draw()?;

    // Zero lines (thin, under the data) where the origin is inside the range.
    let zero_style = RGBColor(0x30, 0x30, 0x30).mix(0.7).stroke_width(1);
    if contains_zero(r.y) {
        cc.draw_series(std::iter::once(PathElement::new(
            vec![(r.x.0, 0.0), (r.x.1, 0.0)],
            zero_style,
        )))?;
    }
    if contains_zero(r.x) {
        cc.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, r.y.0), (0.0, r.y.1)],
            zero_style,
        )))?;
    }

    let legend_line = px(22.0) as i32;
    for (i, series) in chart.series.iter().enumerate() {
        let color = series_color(i);
        cc.draw_series(LineSeries::new(
            series.points.iter().copied(),
            color.stroke_width(LINE_WIDTH),
        ))?
        .label(series.label.as_str())
        .legend(move |(x, y)| {
            PathElement::new(
                vec![(x, y), (x + legend_line, y)],
                color.stroke_width(LINE_WIDTH),
            )
        });
    }

    let legend_bg = WHITE.mix(0.85);
    let legend_border = RGBColor(0x80, 0x80, 0x80).stroke_width(1);
    if outside {
        // Plotters clips series-label boxes to the plot area, so an outside
        // legend is drawn by hand on the panel, right of the plot area.
        let (px_range, py_range) = cc.plotting_area().get_pixel_range();
        let (bx, by) = area.get_base_pixel();
        let x0 = px_range.end - bx + legend_gap as i32;
        let y0 = py_range.start - by;
        let (m, sample) = (legend_margin as i32, legend_sample as i32);
        let (w, h) = ((legend_w - 5.0) as i32, (legend_h - 5.0) as i32);
        area.draw(&Rectangle::new(
            [(x0, y0), (x0 + w, y0 + h)],
            legend_bg.filled(),
        ))?;
        area.draw(&Rectangle::new([(x0, y0), (x0 + w, y0 + h)], legend_border))?;
        for (i, label) in labels.iter().enumerate() {
            let top = y0 + m + (i as f64 * 1.25 * line_h).round() as i32;
            let mid = top + (line_h / 2.0) as i32;
            let color = series_color(i);
            area.draw(&PathElement::new(
                vec![(x0 + m, mid), (x0 + m + legend_line, mid)],
                color.stroke_width(LINE_WIDTH),
            ))?;
            area.draw(&Text::new(
                label.to_string(),
                (x0 + m + sample, top),
                legend_font.clone(),
            ))?;
        }
    } else if has_legend {
        cc.configure_series_labels()
            .position(legend_pos)
            .margin(legend_margin as u32)
            .legend_area_size(legend_sample as u32)
            .label_font(legend_font)
            .background_style(legend_bg)
            .border_style(legend_border)
            .draw()?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Labelled points (trade-off charts)
// ---------------------------------------------------------------------------

/// One labelled point of a [`PointChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPoint {
    /// Text written next to the point.
    pub label: String,
    /// Horizontal coordinate, in the unit of the chart's x label.
    pub x: f64,
    /// Vertical coordinate, in the unit of the chart's y label.
    pub y: f64,
}

/// A panel of labelled points (no lines), e.g. comfort against road holding per damper.
#[derive(Debug, Clone, PartialEq)]
pub struct PointChart {
    /// Panel title.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// The points.
    pub points: Vec<LabelledPoint>,
}

/// A figure of labelled-point panels side by side, written atomically as SVG or PNG (by
/// extension); `panel_size` as in [`write_figure`].
pub fn write_points(
    path: &Path,
    charts: &[PointChart],
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let (format, size) = figure_size(path, charts.len(), panel_size)?;
    let ranges = charts
        .iter()
        .map(|c| {
            // Same checks and padding as the line charts, with room for the labels.
            let as_lines = Chart {
                title: c.title.clone(),
                x_label: String::new(),
                y_label: String::new(),
                series: c
                    .points
                    .iter()
                    .map(|p| Series {
                        label: p.label.clone(),
                        points: vec![(p.x, p.y)],
                    })
                    .collect(),
            };
            let mut r = validate(&as_lines)?;
            let span = r.x.1 - r.x.0;
            r.x.1 += 0.25 * span;
            let span = r.y.1 - r.y.0;
            r.y.1 += 0.08 * span;
            Ok(r)
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    let panels: Vec<PointPanel> = charts
        .iter()
        .zip(ranges)
        .map(|(chart, r)| PointPanel {
            chart,
            r,
            size: panel_size,
        })
        .collect();
    render(path, format, size, &panels)
}

/// A labelled-point chart's panel.
struct PointPanel<'a> {
    chart: &'a PointChart,
    /// Its padded axis ranges.
    r: Ranges,
    /// Panel size [px].
    size: (u32, u32),
}

impl Panel for PointPanel<'_> {
    fn title(&self) -> &str {
        &self.chart.title
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_points(area, self.chart, &self.r, self.size).map_err(|e| e.to_string())
    }
}

fn draw_points<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &PointChart,
    r: &Ranges,
    (pw, ph): (u32, u32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = (f64::from(pw.min(ph * 4 / 3)) / 640.0).clamp(0.75, 3.0);
    let px = |v: f64| (v * s).round().max(1.0);
    let title_font = (FAMILY, px(20.0), FontStyle::Bold).into_font();
    let desc_font = (FAMILY, px(16.0)).into_font();
    let tick_font = (FAMILY, px(14.0)).into_font();
    let label_font = (FAMILY, px(13.0)).into_font();
    let xd = tick_decimals(r.x);
    let yd = tick_decimals(r.y);
    let y_width = [r.y.0, r.y.1]
        .iter()
        .map(|&v| format_tick(v, yd).len())
        .max()
        .unwrap_or(4) as f64;
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, title_font)
        .margin(px(14.0) as u32)
        .margin_right(px(22.0) as u32)
        .x_label_area_size(px(48.0) as u32)
        .y_label_area_size(px(30.0 + 8.0 * y_width) as u32)
        .build_cartesian_2d(r.x.0..r.x.1, r.y.0..r.y.1)?;
    let x_fmt = move |v: &f64| format_tick(*v, xd);
    let y_fmt = move |v: &f64| format_tick(*v, yd);
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(desc_font)
        .label_style(tick_font)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
        .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
        .max_light_lines(4)
        .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
        .draw()?;
    let radius = px(5.0) as i32;
    let offset = (px(8.0) as i32, -(px(7.0) as i32));
    for (i, p) in chart.points.iter().enumerate() {
        let color = series_color(i);
        cc.draw_series(std::iter::once(
            EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), radius, color.filled())
                + Text::new(p.label.clone(), offset, label_font.clone()),
        ))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Log–log line charts (work–precision diagrams)
// ---------------------------------------------------------------------------

/// A figure of line charts with logarithmic axes on both sides (e.g. solve time against
/// error), panels side by side, written atomically as SVG or PNG (by extension);
/// `panel_size` as in [`write_figure`]. Every point is marked; `x_marks` are drawn as thin
/// dashed vertical lines (e.g. the errors at which solvers are compared). All coordinates must
/// be finite and positive; the axes span whole decades around the data, with at least half a
/// decade below the lowest point for the legend (lower left: work–precision lines run from
/// lower right to upper left).
pub fn write_loglog(
    path: &Path,
    charts: &[Chart],
    panel_size: (u32, u32),
    x_marks: &[f64],
) -> Result<(), PlotError> {
    let (format, size) = figure_size(path, charts.len(), panel_size)?;
    let ranges = charts
        .iter()
        .map(|c| {
            let r = validate(c)?;
            for s in &c.series {
                if let Some((index, &(x, y))) = s
                    .points
                    .iter()
                    .enumerate()
                    .find(|(_, (x, y))| *x <= 0.0 || *y <= 0.0)
                {
                    return Err(PlotError::NonFiniteData {
                        chart: c.title.clone(),
                        series: format!("{} (not positive on a log axis)", s.label),
                        index,
                        x,
                        y,
                    });
                }
            }
            // back from the padded to the data range, then out to whole decades
            let unpad = |(lo, hi): (f64, f64)| {
                let span = (hi - lo) / (1.0 + 2.0 * MARGIN_FRACTION);
                (lo + MARGIN_FRACTION * span, hi - MARGIN_FRACTION * span)
            };
            let decades = |(lo, hi): (f64, f64)| {
                let lo = 10f64.powf(lo.max(f64::MIN_POSITIVE).log10().floor());
                let mut hi = 10f64.powf(hi.log10().ceil());
                if hi <= lo {
                    hi = lo * 10.0;
                }
                (lo, hi)
            };
            let (x, y) = (
                decades(unpad(r.x)),
                decades((r.raw_y.0 / 10f64.sqrt(), r.raw_y.1)),
            );
            Ok(Ranges { x, y, raw_y: y })
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    let panels: Vec<LogPanel> = charts
        .iter()
        .zip(ranges)
        .map(|(chart, r)| LogPanel {
            chart,
            r,
            size: panel_size,
            x_marks,
        })
        .collect();
    render(path, format, size, &panels)
}

/// A log–log chart's panel, with vertical marks at `x_marks`.
struct LogPanel<'a> {
    chart: &'a Chart,
    /// Its padded axis ranges.
    r: Ranges,
    /// Panel size [px].
    size: (u32, u32),
    /// x of the vertical marks.
    x_marks: &'a [f64],
}

impl Panel for LogPanel<'_> {
    fn title(&self) -> &str {
        &self.chart.title
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_loglog(area, self.chart, &self.r, self.size, self.x_marks).map_err(|e| e.to_string())
    }
}

/// Tick label of a log axis: `1e-5`, `0.01`, `1`, `100`.
fn format_log_tick(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() > 1e-6 {
        return String::new(); // only decades are labelled
    }
    let e = e.round() as i32;
    if (-2..=3).contains(&e) {
        format!("{}", 10f64.powi(e))
    } else {
        format!("1e{e}")
    }
}

fn draw_loglog<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    r: &Ranges,
    (pw, ph): (u32, u32),
    x_marks: &[f64],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    use plotters::coord::combinators::IntoLogRange;
    let s = (f64::from(pw.min(ph * 4 / 3)) / 640.0).clamp(0.75, 3.0);
    let px = |v: f64| (v * s).round().max(1.0);
    let title_font = (FAMILY, px(20.0), FontStyle::Bold).into_font();
    let desc_font = (FAMILY, px(16.0)).into_font();
    let tick_font = (FAMILY, px(14.0)).into_font();
    let legend_font = (FAMILY, px(14.0)).into_font();
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, title_font)
        .margin(px(14.0) as u32)
        .margin_right(px(22.0) as u32)
        .x_label_area_size(px(48.0) as u32)
        .y_label_area_size(px(70.0) as u32)
        .build_cartesian_2d((r.x.0..r.x.1).log_scale(), (r.y.0..r.y.1).log_scale())?;
    let fmt = |v: &f64| format_log_tick(*v);
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(desc_font)
        .label_style(tick_font)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
        .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
        .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
        .draw()?;
    let mark_style = RGBColor(0x60, 0x60, 0x60).stroke_width(1);
    for &x in x_marks.iter().filter(|x| (r.x.0..=r.x.1).contains(*x)) {
        cc.draw_series(DashedLineSeries::new(
            [(x, r.y.0), (x, r.y.1)],
            px(6.0) as u32,
            px(4.0) as u32,
            mark_style,
        ))?;
    }
    let radius = px(3.5) as i32;
    let legend_line = px(22.0) as i32;
    for (i, series) in chart.series.iter().enumerate() {
        let color = series_color(i);
        cc.draw_series(LineSeries::new(
            series.points.iter().copied(),
            color.stroke_width(LINE_WIDTH),
        ))?
        .label(series.label.as_str())
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(
                    vec![(0, 0), (legend_line, 0)],
                    color.stroke_width(LINE_WIDTH),
                )
                + Circle::new((legend_line / 2, 0), radius, color.filled())
        });
        cc.draw_series(
            series
                .points
                .iter()
                .map(|&p| Circle::new(p, radius, color.filled())),
        )?;
    }
    if chart.series.iter().any(|s| !s.label.is_empty()) {
        cc.configure_series_labels()
            // work-precision lines run from lower right to upper left: lower left is free
            .position(SeriesLabelPosition::LowerLeft)
            .margin(px(10.0) as u32)
            .legend_area_size(px(30.0) as u32)
            .label_font(legend_font)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0x80, 0x80, 0x80).stroke_width(1))
            .draw()?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Atomic write
// ---------------------------------------------------------------------------

/// A temp file next to the target; removed on drop unless committed.
struct TempFile {
    path: PathBuf,
    /// The final file; named in error messages.
    target: PathBuf,
    committed: bool,
}

impl TempFile {
    fn new(target: &Path, format: Format) -> Result<Self, PlotError> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let stem = target
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("plot");
        let ext = match format {
            Format::Svg => "svg",
            Format::Png => "png",
        };
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let mut name = String::new();
        let _ = write!(
            name,
            ".{stem}.{}-{}-{nanos}.tmp.{ext}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        );
        let path = dir.join(name);
        // Reserve the name (fails if the directory is missing or not writable).
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|source| PlotError::Io {
                path: target.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    fn io_err(&self, source: std::io::Error) -> PlotError {
        PlotError::Io {
            path: self.target.clone(),
            source,
        }
    }

    /// Flushes the temp file to disk and renames it over `target`.
    fn commit(mut self, target: &Path) -> Result<(), PlotError> {
        let file = std::fs::File::open(&self.path).map_err(|e| self.io_err(e))?;
        file.sync_all().map_err(|e| self.io_err(e))?;
        drop(file);
        std::fs::rename(&self.path, target).map_err(|source| PlotError::Io {
            path: target.to_path_buf(),
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_charts() -> Vec<Chart> {
        let n = 200;
        let mut fd = Vec::new();
        let mut fv = Vec::new();
        for i in 0..=n {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let x = 0.05 * t.sin(); // displacement [m]
            let v = 0.05 * 2.0 * t.cos(); // velocity [m/s]
            let f = 1.5 * v + 0.4 * v.signum() * (v.abs() / 0.1).sqrt(); // force [kN]
            fd.push((x * 1000.0, f));
            fv.push((v, f));
        }
        vec![
            Chart {
                title: "Force vs displacement".into(),
                x_label: "displacement x [mm]".into(),
                y_label: "force F [kN]".into(),
                series: vec![Series {
                    label: "damper A".into(),
                    points: fd,
                }],
            },
            Chart {
                title: "Force vs velocity".into(),
                x_label: "velocity v [m/s]".into(),
                y_label: "force F [kN]".into(),
                series: vec![
                    Series {
                        label: "damper A".into(),
                        points: fv.clone(),
                    },
                    Series {
                        label: "linear fit".into(),
                        points: vec![(-0.1, -0.5), (0.1, 0.5)],
                    },
                ],
            },
        ]
    }

    fn leftover_temp_files(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp."))
            .collect()
    }

    #[test]
    fn writes_svg_with_title_labels_and_legend_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.svg");
        write_figure(&path, &sample_charts(), (640, 480)).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(
            svg.len() > 2_000,
            "SVG suspiciously small: {} bytes",
            svg.len()
        );
        assert!(
            svg.starts_with("<svg"),
            "not an SVG: {}",
            &svg[..svg.len().min(80)]
        );
        assert!(svg.contains(r#"width="1280""#) && svg.contains(r#"height="480""#));
        for text in [
            "Force vs displacement",
            "Force vs velocity",
            "displacement x [mm]",
            "velocity v [m/s]",
            "force F [kN]",
        ] {
            assert!(svg.contains(text), "SVG lacks text {text:?}");
        }
        // Legend labels are the whole content of <text> elements.
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .map(|t| {
                let body = &t[t.find('>').unwrap() + 1..];
                body[..body.find("</text>").unwrap()].trim()
            })
            .collect();
        for label in ["damper A", "linear fit"] {
            assert!(
                texts.contains(&label),
                "legend label {label:?} not in {texts:?}"
            );
        }
        assert!(leftover_temp_files(dir.path()).is_empty());
    }

    #[test]
    fn loglog_writes_decade_ticks_and_legend_and_rejects_non_positive() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wp.svg");
        let chart = |pts: Vec<(f64, f64)>| Chart {
            title: "Work-precision".into(),
            x_label: "error [-]".into(),
            y_label: "solve time [ms]".into(),
            series: vec![
                Series {
                    label: "solver A".into(),
                    points: pts.clone(),
                },
                Series {
                    label: "solver B".into(),
                    points: pts.iter().map(|&(x, y)| (x, 3.0 * y)).collect(),
                },
            ],
        };
        let pts = vec![(3e-3, 0.8), (2e-5, 2.0), (4e-8, 6.0)];
        write_loglog(&path, &[chart(pts.clone())], (640, 480), &[1e-3, 1e-5]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for text in [
            "Work-precision",
            "error [-]",
            "solver A",
            "solver B",
            "1e-5",
            "10",
        ] {
            assert!(svg.contains(text), "SVG lacks {text:?}");
        }
        let png = dir.path().join("wp.png");
        write_loglog(&png, &[chart(pts)], (640, 480), &[]).unwrap();
        assert!(image::open(&png).is_ok());
        let bad = write_loglog(&path, &[chart(vec![(0.0, 1.0)])], (640, 480), &[]);
        assert!(bad.is_err());
        assert!(leftover_temp_files(dir.path()).is_empty());
    }

    #[test]
    fn writes_png_that_decodes_and_has_rendered_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.PNG"); // extension match is case-insensitive
        write_figure(&path, &sample_charts(), (600, 400)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(
            bytes.len() > 5_000,
            "PNG suspiciously small: {} bytes",
            bytes.len()
        );
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (1200, 400));

        // Decode fully and check that the title band (above the plot area,
        // where only the caption is drawn) contains dark pixels, i.e. text.
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .expect("PNG decodes")
            .to_rgb8();
        assert_eq!(img.dimensions(), (1200, 400));
        let dark_in_title = (0..1200)
            .flat_map(|x| (0..30).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100))
            .count();
        assert!(
            dark_in_title > 100,
            "no title text rendered ({dark_in_title} dark px)"
        );
        assert!(leftover_temp_files(dir.path()).is_empty());
    }

    #[test]
    fn overwrites_existing_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.svg");
        std::fs::write(&path, "old").unwrap();
        write_figure(&path, &sample_charts()[..1], (400, 300)).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("Force vs displacement"));
        assert!(!svg.contains("Force vs velocity"));
        assert!(leftover_temp_files(dir.path()).is_empty());
    }

    #[test]
    fn rejects_jpg_extension() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.jpg");
        let err = write_figure(&path, &sample_charts(), (640, 480)).unwrap_err();
        assert!(
            matches!(err, PlotError::UnsupportedExtension { .. }),
            "{err:?}"
        );
        let msg = err.to_string();
        assert!(msg.contains("fig.jpg"), "{msg}");
        assert!(msg.contains(".svg") && msg.contains(".png"), "{msg}");
        assert!(!path.exists());
        // No extension at all is rejected the same way.
        let err = write_figure(&dir.path().join("fig"), &sample_charts(), (640, 480)).unwrap_err();
        assert!(
            matches!(err, PlotError::UnsupportedExtension { .. }),
            "{err:?}"
        );
    }

    #[test]
    fn rejects_nan_naming_the_series_and_keeps_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.png");
        std::fs::write(&path, "old").unwrap();
        let mut charts = sample_charts();
        charts[1].series[1].points[1].1 = f64::NAN;
        let err = write_figure(&path, &charts, (640, 480)).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, PlotError::NonFiniteData { index: 1, .. }),
            "{err:?}"
        );
        assert!(
            msg.contains("'linear fit'") && msg.contains("'Force vs velocity'"),
            "{msg}"
        );
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert!(leftover_temp_files(dir.path()).is_empty());

        charts[1].series[1].points[1].1 = 0.0;
        charts[0].series[0].points[7].0 = f64::INFINITY;
        let msg = write_figure(&path, &charts, (640, 480))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("'damper A'") && msg.contains("#7"), "{msg}");
    }

    #[test]
    fn rejects_empty_chart_and_empty_figure() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.svg");
        let mut charts = sample_charts();
        charts[1].series = vec![Series {
            label: "nothing".into(),
            points: vec![],
        }];
        let err = write_figure(&path, &charts, (640, 480)).unwrap_err();
        assert!(matches!(err, PlotError::EmptyChart { .. }), "{err:?}");
        assert!(
            err.to_string().contains("'Force vs velocity' is empty"),
            "{err}"
        );
        charts[1].series.clear();
        assert!(matches!(
            write_figure(&path, &charts, (640, 480)),
            Err(PlotError::EmptyChart { .. })
        ));
        assert!(matches!(
            write_figure(&path, &[], (640, 480)),
            Err(PlotError::NoCharts { .. })
        ));
        assert!(matches!(
            write_figure(&path, &sample_charts(), (0, 480)),
            Err(PlotError::InvalidPanelSize { .. })
        ));
        assert!(!path.exists());
    }

    #[test]
    fn missing_directory_is_an_io_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/fig.svg");
        let err = write_figure(&path, &sample_charts(), (640, 480)).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
        assert!(err.to_string().contains("no/such/dir/fig.svg"), "{err}");
    }

    #[test]
    fn many_series_get_an_outside_legend_with_all_labels() {
        let dir = tempfile::tempdir().unwrap();
        let series: Vec<_> = (0..9)
            .map(|k| Series {
                label: format!("run {k}"),
                points: (0..=40)
                    .map(|i| {
                        let t = i as f64 / 40.0 * std::f64::consts::TAU;
                        let a = 1.0 - 0.08 * k as f64;
                        (
                            a * t.cos().signum() * t.cos().abs().powf(0.3),
                            a * t.sin().signum() * t.sin().abs().powf(0.3),
                        )
                    })
                    .collect(),
            })
            .collect();
        let charts = [Chart {
            title: "many".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series,
        }];
        let svg_path = dir.path().join("many.svg");
        write_figure(&svg_path, &charts, (640, 480)).unwrap();
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        for k in 0..9 {
            assert!(
                svg.contains(&format!("run {k}")),
                "missing legend label run {k}"
            );
        }
        write_figure(&dir.path().join("many.png"), &charts, (640, 480)).unwrap();
    }

    #[test]
    fn single_point_and_constant_series_plot() {
        let dir = tempfile::tempdir().unwrap();
        let charts = [Chart {
            title: "one point".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "p".into(),
                points: vec![(0.0, 3.0)],
            }],
        }];
        write_figure(&dir.path().join("one.svg"), &charts, (300, 200)).unwrap();
        write_figure(&dir.path().join("one.png"), &charts, (300, 200)).unwrap();
    }

    #[test]
    fn ranges_have_five_percent_margin() {
        assert_eq!(padded(0.0, 100.0), (-5.0, 105.0));
        assert_eq!(padded(-2.0, 2.0), (-2.2, 2.2));
        assert_eq!(padded(10.0, 10.0), (9.5, 10.5));
        assert_eq!(padded(0.0, 0.0), (-1.0, 1.0));
        assert!(contains_zero(padded(-1.0, 1.0)));
        assert!(!contains_zero(padded(1.0, 2.0)));
        let r = validate(&sample_charts()[1]).unwrap();
        assert!(
            (r.x.0 + 0.11).abs() < 1e-9 && (r.x.1 - 0.11).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn tick_labels_are_tidy() {
        assert_eq!(format_tick(-0.0001, 2), "0.00");
        assert_eq!(
            format_tick(1500.0, tick_decimals((-2000.0, 2000.0))),
            "1500"
        );
        assert_eq!(format_tick(0.05, tick_decimals((-0.11, 0.11))), "0.05");
        assert_eq!(format_tick(0.005, tick_decimals((-0.011, 0.011))), "0.005");
    }

    #[test]
    fn legend_avoids_the_data() {
        // Rising F-v curve through the origin: the upper-left and lower-right
        // corners are empty, the other two are crossed by the line.
        let chart = Chart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: vec![Series {
                label: "a".into(),
                points: vec![(-1.0, -1.0), (1.0, 1.0)],
            }],
        };
        let r = validate(&chart).unwrap();
        let (pos, covered) = legend_position(&chart, &r, (0.3, 0.2));
        assert!(
            matches!(pos, SeriesLabelPosition::UpperLeft) && covered == 0,
            "{pos:?} {covered}"
        );
        let falling = Chart {
            series: vec![Series {
                label: "a".into(),
                points: vec![(-1.0, 1.0), (1.0, -1.0)],
            }],
            ..chart
        };
        let r = validate(&falling).unwrap();
        let (pos, covered) = legend_position(&falling, &r, (0.3, 0.2));
        assert!(
            matches!(pos, SeriesLabelPosition::UpperRight) && covered == 0,
            "{pos:?} {covered}"
        );

        // A loop filling the whole area covers every corner; headroom then
        // lifts the top of the range so the data stays below the legend.
        let lp: Vec<_> = (0..=100)
            .map(|i| {
                let t = i as f64 / 100.0 * std::f64::consts::TAU;
                (
                    t.cos().signum() * t.cos().abs().powf(0.2),
                    t.sin().signum() * t.sin().abs().powf(0.2),
                )
            })
            .collect();
        let square = Chart {
            series: vec![Series {
                label: "loop".into(),
                points: lp,
            }],
            ..falling
        };
        let r = validate(&square).unwrap();
        let (_, covered) = legend_position(&square, &r, (0.3, 0.2));
        assert!(covered > 0);
        let lifted = with_headroom(&r, 0.2);
        assert_eq!(lifted.y.0, r.y.0);
        let (pos, covered) = legend_position(&square, &lifted, (0.3, 0.2));
        assert!(
            matches!(pos, SeriesLabelPosition::UpperLeft) && covered == 0,
            "{pos:?} {covered}"
        );
    }

    #[test]
    fn palette_is_distinct() {
        let mut seen = std::collections::HashSet::new();
        for i in 0..PALETTE.len() {
            let RGBColor(r, g, b) = series_color(i);
            assert!(seen.insert((r, g, b)));
        }
        assert!(PALETTE.len() >= 8);
    }
}
