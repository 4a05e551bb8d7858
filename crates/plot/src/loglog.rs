//! Log–log line charts (work–precision diagrams, [`write_loglog`]).

use super::*;

/// A figure of line charts with logarithmic axes on both sides (e.g. solve time against
/// error), panels side by side, written atomically as SVG or PNG (by extension);
/// `panel_size` as in [`write_figure`]. Every point is marked; `x_marks` are drawn as thin
/// dashed vertical lines (e.g. the errors at which solvers are compared). All coordinates must
/// be finite and positive; the axes span whole decades around the data, with at least half a
/// decade below the lowest point for the legend (lower left: work–precision lines run from
/// lower right to upper left).
pub fn write_loglog(
    files: &Files,
    path: &Path,
    charts: &[Chart],
    panel_size: (u32, u32),
    x_marks: &[f64],
) -> Result<(), PlotError> {
    let ranges = |c: &Chart| -> Result<Ranges, PlotError> {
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
    };
    write_panels(files, path, charts, panel_size, ranges, |chart, r| {
        LogPanel {
            chart,
            r,
            size: panel_size,
            x_marks,
        }
    })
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
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_loglog(area, self.chart, &self.r, self.size, self.x_marks)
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
    let fonts = Fonts::for_panel((pw, ph));
    let px = |v: f64| fonts.px(v);
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, fonts.title.clone())
        .margin(px(14.0) as u32)
        .margin_right(px(22.0) as u32)
        .x_label_area_size(px(48.0) as u32)
        .y_label_area_size(px(70.0) as u32)
        .build_cartesian_2d((r.x.0..r.x.1).log_scale(), (r.y.0..r.y.1).log_scale())?;
    let fmt = |v: &f64| format_log_tick(*v);
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(fonts.desc.clone())
        .label_style(fonts.tick.clone())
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
        // work-precision lines run from lower right to upper left: lower left is free
        legend_box(
            &mut cc,
            &fonts,
            SeriesLabelPosition::LowerLeft,
            (10.0, 30.0),
        )?;
    }
    Ok(())
}
