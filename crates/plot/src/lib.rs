//! Figures written as SVG or PNG: line charts, labelled points, log–log charts and grouped
//! bars, one or more panels side by side.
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
//!
//! ```
//! use qcar_core::formats::files::Files;
//! use qcar_plot::{Chart, Series, write_figure};
//!
//! // a linear damper's force against velocity, in the units engineers read
//! let points: Vec<(f64, f64)> = (-10..=10).map(|k| {
//!     let v = 0.1 * f64::from(k);
//!     (v, 1.5 * v) // [m/s], [kN] at 1500 N·s/m
//! }).collect();
//! let chart = Chart {
//!     title: "linear damper".into(),
//!     x_label: "velocity v [m/s]".into(),
//!     y_label: "force F [kN]".into(),
//!     series: vec![Series { label: "c = 1500 N·s/m".into(), points, markers: false, color: None }],
//! };
//! let dir = tempfile::tempdir()?;
//! for name in ["fv.svg", "fv.png"] {
//!     write_figure(&Files::new(), &dir.path().join(name), &[chart.clone()], (640, 480))?;
//! }
//! let svg = std::fs::read_to_string(dir.path().join("fv.svg"))?;
//! assert!(svg.contains("velocity v [m/s]") && svg.contains("c = 1500 N·s/m"));
//! // a missing panel is an error that says so, not an empty file
//! assert!(write_figure(&Files::new(), &dir.path().join("x.svg"), &[], (640, 480)).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use qcar_core::formats::atomic::AtomicFile;
use qcar_core::formats::files::Files;

mod bars;
mod bode;
mod front;
mod lines;
mod loglog;
mod points;

pub use bars::{BarChart, BarGroup, write_bars};
pub use bode::{BodeChart, YAxis, write_bode};
pub use front::{FrontChart, write_front};
pub use lines::{write_figure, write_stack};
pub use loglog::write_loglog;
pub use points::{LabelledPoint, PointChart, write_points};

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Data points `(x, y)` in the units of the chart's axis labels.
    pub points: Vec<(f64, f64)>,
    /// A marker (a filled circle) at every point, over the line: points that are
    /// measurements or test points (a CVP's), not a sampled curve.
    pub markers: bool,
    /// The palette index of its colour (`None`: the series' own index), so that several
    /// series draw one thing in one colour (a damper's loops at three velocities); a series
    /// with an empty label has no legend entry.
    pub color: Option<usize>,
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

    #[error("failed to render plot '{}': chart '{chart}': {message}", path.display())]
    Draw {
        path: PathBuf,
        chart: String,
        message: String,
    },

    /// The figure's file could not be written. The message holds the cause; it is not also
    /// the error's `source`, so an error chain prints it once.
    #[error("failed to write plot '{}': {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
}

// ---------------------------------------------------------------------------
// Fonts
// ---------------------------------------------------------------------------

/// Font family name under which the embedded font is registered with plotters.
const FAMILY: &str = "sans-serif";

static REGULAR: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");
/// Whether the embedded font was registered, or which face failed. The workspace's one
/// process-wide state in library code, and on purpose: plotters keeps its fonts in a
/// registry of its own, global to the process, so registering them is a once-per-process
/// fact, not a setting a caller could hand down (no flag, no input is read here).
static FONT: OnceLock<Result<(), &'static str>> = OnceLock::new();

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), PlotError> {
    let registered = *FONT.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, REGULAR)
            .map_err(|_| "regular face")?;
        plotters::style::register_font(FAMILY, FontStyle::Bold, BOLD).map_err(|_| "bold face")
    });
    registered.map_err(|face| PlotError::InvalidFont(face.into()))
}

// ---------------------------------------------------------------------------
// Styling
// ---------------------------------------------------------------------------

/// Matplotlib "tab10" palette (distinct, colour-blind-friendly-ish, prints well), then four
/// dark colours unlike any of it, so that a chart of up to 14 series (the work–precision
/// diagrams: every method and four CVODE set-ups) repeats no colour.
const PALETTE: [RGBColor; 14] = [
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
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0x8b, 0x00, 0x00), // dark red
    RGBColor(0x00, 0x5f, 0x5f), // dark teal
    RGBColor(0xb8, 0x86, 0x0b), // dark gold
];

const LINE_WIDTH: u32 = 2;
const MARGIN_FRACTION: f64 = 0.05;

fn series_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The text scale of a panel and the fonts every chart type uses, in one place.
struct Fonts {
    /// Text scale: 1.0 for a 640×480 panel, within 0.75–3.0.
    scale: f64,
    /// Panel title (bold, 20 px at scale 1).
    title: FontDesc<'static>,
    /// Axis descriptions (16 px).
    desc: FontDesc<'static>,
    /// Tick labels (14 px).
    tick: FontDesc<'static>,
    /// Legend text (14 px).
    legend: FontDesc<'static>,
}

impl Fonts {
    /// The scale and fonts of a panel of `(w, h)` pixels.
    fn for_panel((pw, ph): (u32, u32)) -> Self {
        // Scale text with the panel; 1.0 for a 640x480 panel.
        let scale = (f64::from(pw.min(ph * 4 / 3)) / 640.0).clamp(0.75, 3.0);
        let px = |v: f64| (v * scale).round().max(1.0);
        // Note: `FontDesc::style()` keeps the previously resolved face in plotters
        // 0.3.7, so the bold style must be given when the font is created.
        Self {
            scale,
            title: (FAMILY, px(20.0), FontStyle::Bold).into_font(),
            desc: (FAMILY, px(16.0)).into_font(),
            tick: (FAMILY, px(14.0)).into_font(),
            legend: (FAMILY, px(14.0)).into_font(),
        }
    }

    /// `v` pixels at scale 1, scaled and rounded (at least 1).
    fn px(&self, v: f64) -> f64 {
        (v * self.scale).round().max(1.0)
    }
}

// ---------------------------------------------------------------------------
// Output format and figure size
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
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Checks `charts` (`ranges` gives each chart's axis ranges, or why it cannot be drawn),
/// makes each a panel of `panel_size` pixels with `panel`, and writes the figure to `path`.
fn write_panels<'a, C, P: Panel>(
    files: &Files,
    path: &Path,
    charts: &'a [C],
    panel_size: (u32, u32),
    ranges: impl Fn(&C) -> Result<Ranges, PlotError>,
    panel: impl Fn(&'a C, Ranges) -> P,
) -> Result<(), PlotError> {
    let (format, size) = figure_size(path, charts.len(), panel_size)?;
    let ranges = charts.iter().map(ranges).collect::<Result<Vec<_>, _>>()?;
    let panels: Vec<P> = charts
        .iter()
        .zip(ranges)
        .map(|(c, r)| panel(c, r))
        .collect();
    render(files, path, format, size, &panels)
}

/// Draws `panels` side by side into a figure of `size` pixels and writes it to `path`
/// atomically (a temporary file renamed into place), as SVG or PNG.
fn render<P: Panel>(
    files: &Files,
    path: &Path,
    format: Format,
    size: (u32, u32),
    panels: &[P],
) -> Result<(), PlotError> {
    ensure_font()?;
    let io_err = |cause| PlotError::Io {
        path: path.to_path_buf(),
        cause,
    };
    // the temporary file keeps the figure's extension (a viewer that opens it sees its kind)
    let stem = path.file_name().and_then(|n| n.to_str()).unwrap_or("plot");
    let ext = match format {
        Format::Svg => "svg",
        Format::Png => "png",
    };
    let mut tmp = AtomicFile::create(files, path, &format!(".{stem}."), &format!(".tmp.{ext}"))
        .map_err(io_err)?;
    let backend_err = |e: String| PlotError::Backend {
        path: path.to_path_buf(),
        message: e,
    };
    match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw_panels(&root, panels, path)?;
                root.present().map_err(|e| backend_err(e.to_string()))?;
            }
            tmp.file_mut().write_all(svg.as_bytes()).map_err(io_err)?;
        }
        Format::Png => {
            // drawn into an RGB buffer, then encoded by the `png` crate (plotters' own
            // encoder goes through `image`, with JPEG, BMP and GIF codecs nothing here uses)
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                draw_panels(&root, panels, path)?;
                root.present().map_err(|e| backend_err(e.to_string()))?;
            }
            let mut png =
                png::Encoder::new(std::io::BufWriter::new(tmp.file_mut()), size.0, size.1);
            png.set_color(png::ColorType::Rgb);
            png.set_depth(png::BitDepth::Eight);
            let encode = |e: png::EncodingError| backend_err(format!("PNG encoding: {e}"));
            let mut w = png.write_header().map_err(encode)?;
            w.write_image_data(&rgb).map_err(encode)?;
            w.finish().map_err(encode)?;
        }
    }
    tmp.commit().map_err(io_err)
}

/// Draws `panels` side by side on `root`, the figure of `path` (for errors).
fn draw_panels<DB: DrawingBackend, P: Panel>(
    root: &DrawingArea<DB, Shift>,
    panels: &[P],
    path: &Path,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(|e| PlotError::Backend {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let areas = root.split_evenly((1, panels.len()));
    for (area, panel) in areas.iter().zip(panels) {
        panel.draw(area).map_err(|e| PlotError::Draw {
            path: path.to_path_buf(),
            chart: panel.title().to_string(),
            message: e.to_string(),
        })?;
    }
    Ok(())
}

/// The legend box of a chart's labelled series at `position`, in the figures' one style
/// (white at 85 %, a grey border), `margin` and `sample` [px at scale 1] its padding and the
/// width of a series' sample line: the one copy for the log–log and frequency-response
/// panels.
fn legend_box<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    cc: &mut ChartContext<'a, DB, CT>,
    fonts: &Fonts,
    position: SeriesLabelPosition,
    (margin, sample): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    cc.configure_series_labels()
        .position(position)
        .margin(fonts.px(margin) as u32)
        .legend_area_size(fonts.px(sample) as u32)
        .label_font(fonts.legend.clone())
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0x80, 0x80, 0x80).stroke_width(1))
        .draw()
}

/// The panel's axes as the point charts draw them (title, margins, tick labels in the
/// decimals the ranges need, the grid): the one copy for the labelled-point and front charts.
#[allow(clippy::type_complexity)]
fn point_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    fonts: &Fonts,
    (title, x_label, y_label): (&str, &str, &str),
    r: &Ranges,
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    DrawingAreaErrorKind<DB::ErrorType>,
> {
    let px = |v: f64| fonts.px(v);
    let xd = tick_decimals(r.x);
    let yd = tick_decimals(r.y);
    let y_width = [r.y.0, r.y.1]
        .iter()
        .map(|&v| format_tick(v, yd).len())
        .max()
        .unwrap_or(4) as f64;
    let mut cc = ChartBuilder::on(area)
        .caption(title, fonts.title.clone())
        .margin(px(14.0) as u32)
        .margin_right(px(22.0) as u32)
        .x_label_area_size(px(48.0) as u32)
        .y_label_area_size(px(30.0 + 8.0 * y_width) as u32)
        .build_cartesian_2d(r.x.0..r.x.1, r.y.0..r.y.1)?;
    let x_fmt = move |v: &f64| format_tick(*v, xd);
    let y_fmt = move |v: &f64| format_tick(*v, yd);
    cc.configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style(fonts.desc.clone())
        .label_style(fonts.tick.clone())
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
        .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
        .max_light_lines(4)
        .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
        .draw()?;
    Ok(cc)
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
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests;
