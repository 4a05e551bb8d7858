//! Frequency-response figures: panels with a logarithmic frequency axis, gains on a
//! logarithmic and phases on a linear axis, in a grid of rows and columns
//! ([`write_bode`]), with labelled vertical marks (natural frequencies).

use plotters::coord::combinators::IntoLogRange;

use super::*;

/// The y axis of a frequency-response panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YAxis {
    /// Logarithmic: a gain (every value must be > 0).
    Log,
    /// Linear: a phase [°].
    Linear,
}

/// One panel: a chart (x is the frequency [Hz], > 0) and its y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeChart {
    /// The chart: its title, axis labels and lines; only labelled series get a legend entry.
    pub chart: Chart,
    /// How its y axis is drawn.
    pub y: YAxis,
}

/// Writes a grid of `rows` rows of frequency-response panels (`charts` row by row, each row
/// as long; each panel `panel_size` pixels) to `path` (.svg or .png, atomically), with a
/// dashed vertical line and its label at every `(frequency, label)` of `marks` in every panel.
pub fn write_bode(
    files: &Files,
    path: &Path,
    charts: &[BodeChart],
    rows: usize,
    panel_size: (u32, u32),
    marks: &[(f64, String)],
) -> Result<(), PlotError> {
    if rows == 0 || charts.is_empty() || !charts.len().is_multiple_of(rows) {
        return Err(PlotError::NoCharts {
            path: path.to_path_buf(),
        });
    }
    let cols = charts.len() / rows;
    let mut columns = Vec::with_capacity(cols);
    for c in 0..cols {
        let mut panels = Vec::with_capacity(rows);
        for r in 0..rows {
            let b = &charts[r * cols + c];
            panels.push((b, ranges(b)?));
        }
        columns.push(Column {
            panels,
            size: panel_size,
            marks,
        });
    }
    let (format, _) = figure_size(path, cols, panel_size)?;
    let height = u32::try_from(rows)
        .ok()
        .and_then(|r| panel_size.1.checked_mul(r))
        .ok_or(PlotError::InvalidPanelSize {
            width: panel_size.0,
            height: panel_size.1,
        })?;
    let width = panel_size.0 * cols as u32;
    render(files, path, format, (width, height), &columns)
}

/// The axis ranges of a panel: the frequencies out to whole decades' tenths, a gain's out to
/// whole decades, a phase's padded.
fn ranges(b: &BodeChart) -> Result<Ranges, PlotError> {
    let r = validate(&b.chart)?;
    for s in &b.chart.series {
        let bad = s
            .points
            .iter()
            .enumerate()
            .find(|(_, (x, y))| *x <= 0.0 || (b.y == YAxis::Log && *y <= 0.0));
        if let Some((index, &(x, y))) = bad {
            return Err(PlotError::NonFiniteData {
                chart: b.chart.title.clone(),
                series: format!("{} (not positive on a log axis)", s.label),
                index,
                x,
                y,
            });
        }
    }
    let unpad = |(lo, hi): (f64, f64)| {
        let span = (hi - lo) / (1.0 + 2.0 * MARGIN_FRACTION);
        (lo + MARGIN_FRACTION * span, hi - MARGIN_FRACTION * span)
    };
    let (x0, x1) = unpad(r.x);
    let x = (x0 / 1.15, x1 * 1.15);
    let y = match b.y {
        YAxis::Log => {
            let (lo, hi) = r.raw_y;
            let lo = 10f64.powf(lo.log10().floor());
            let mut hi = 10f64.powf(hi.log10().ceil());
            if hi <= lo {
                hi = lo * 10.0;
            }
            (lo, hi)
        }
        YAxis::Linear => r.y,
    };
    Ok(Ranges { x, y, raw_y: y })
}

/// A column of the grid: its panels top to bottom.
struct Column<'a> {
    panels: Vec<(&'a BodeChart, Ranges)>,
    size: (u32, u32),
    marks: &'a [(f64, String)],
}

impl Panel for Column<'_> {
    fn title(&self) -> &str {
        self.panels
            .first()
            .map_or("", |(b, _)| b.chart.title.as_str())
    }
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let areas = area.split_evenly((self.panels.len(), 1));
        for (a, (b, r)) in areas.iter().zip(&self.panels) {
            match b.y {
                YAxis::Log => draw(a, b, (r.y.0..r.y.1).log_scale(), r, self.size, self.marks)?,
                YAxis::Linear => draw(a, b, r.y.0..r.y.1, r, self.size, self.marks)?,
            }
        }
        Ok(())
    }
}

/// Tick label of the frequency axis: 0.5, 1, 2, 5, 10, 20 … (other ticks unlabelled).
fn format_freq_tick(v: f64) -> String {
    let e = v.log10().floor();
    let m = v / 10f64.powf(e);
    if [1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6) {
        format!("{}", (v * 1e6).round() / 1e6)
    } else {
        String::new()
    }
}

/// Tick label of a log gain axis: decades only.
fn format_gain_tick(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() > 1e-6 {
        return String::new();
    }
    let e = e.round() as i32;
    if (-2..=4).contains(&e) {
        format!("{}", 10f64.powi(e))
    } else {
        format!("1e{e}")
    }
}

fn draw<DB, Y>(
    area: &DrawingArea<DB, Shift>,
    b: &BodeChart,
    y_range: Y,
    r: &Ranges,
    (pw, ph): (u32, u32),
    marks: &[(f64, String)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let chart = &b.chart;
    let fonts = Fonts::for_panel((pw, ph));
    let px = |v: f64| fonts.px(v);
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, fonts.title.clone())
        .margin(px(12.0) as u32)
        .margin_right(px(20.0) as u32)
        .x_label_area_size(px(44.0) as u32)
        .y_label_area_size(px(64.0) as u32)
        .build_cartesian_2d((r.x.0..r.x.1).log_scale(), y_range)?;
    let xf = |v: &f64| format_freq_tick(*v);
    let yd = tick_decimals(r.y);
    let log_y = b.y == YAxis::Log;
    let yf = move |v: &f64| {
        if log_y {
            format_gain_tick(*v)
        } else {
            format_tick(*v, yd)
        }
    };
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(fonts.desc.clone())
        .label_style(fonts.tick.clone())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .y_labels(8)
        .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
        .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
        .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
        .draw()?;
    let mark_style = RGBColor(0x60, 0x60, 0x60).stroke_width(1);
    for (x, label) in marks.iter().filter(|(x, _)| (r.x.0..=r.x.1).contains(x)) {
        cc.draw_series(DashedLineSeries::new(
            [(*x, r.y.0), (*x, r.y.1)],
            px(6.0) as u32,
            px(4.0) as u32,
            mark_style,
        ))?;
        cc.draw_series(std::iter::once(Text::new(
            label.clone(),
            (*x * 1.03, r.y.1),
            fonts.tick.clone(),
        )))?;
    }
    let radius = px(3.0) as i32;
    let legend_line = px(22.0) as i32;
    for (i, series) in chart.series.iter().enumerate() {
        let color = series_color(series.color.unwrap_or(i));
        let drawn = cc.draw_series(LineSeries::new(
            series.points.iter().copied(),
            color.stroke_width(LINE_WIDTH),
        ))?;
        if !series.label.is_empty() {
            drawn.label(series.label.as_str()).legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + legend_line, y)],
                    color.stroke_width(LINE_WIDTH),
                )
            });
        }
        if series.markers {
            cc.draw_series(
                series
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, radius, color.filled())),
            )?;
        }
    }
    if chart.series.iter().any(|s| !s.label.is_empty()) {
        legend_box(&mut cc, &fonts, SeriesLabelPosition::LowerLeft, (8.0, 28.0))?;
    }
    Ok(())
}
