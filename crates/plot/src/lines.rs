//! Line charts: one or more panels of lines side by side ([`write_figure`]).

use super::*;

/// A figure of one or more charts side by side (panels in a row; e.g.
/// force-displacement and force-velocity next to each other).
///
/// `panel_size` is the size of one panel in pixels; the figure is
/// `panel_size.0 * charts.len()` wide and `panel_size.1` high.
pub fn write_figure(
    files: &Files,
    path: &Path,
    charts: &[Chart],
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    write_panels(files, path, charts, panel_size, validate, |chart, r| {
        LinePanel {
            chart,
            r,
            size: panel_size,
        }
    })
}

/// A figure of line charts stacked top to bottom (time histories on one time axis), each
/// panel `panel_size` pixels; the figure is `panel_size.0` wide and `panel_size.1 *
/// charts.len()` high.
pub fn write_stack(
    files: &Files,
    path: &Path,
    charts: &[Chart],
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let (format, _) = figure_size(path, charts.len(), panel_size)?;
    let height = u32::try_from(charts.len())
        .ok()
        .and_then(|n| panel_size.1.checked_mul(n))
        .ok_or(PlotError::InvalidPanelSize {
            width: panel_size.0,
            height: panel_size.1,
        })?;
    let panels = charts
        .iter()
        .map(|chart| {
            Ok(LinePanel {
                chart,
                r: validate(chart)?,
                size: panel_size,
            })
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    render(
        files,
        path,
        format,
        (panel_size.0, height),
        &[Stack { panels }],
    )
}

/// Line panels stacked top to bottom.
struct Stack<'a> {
    panels: Vec<LinePanel<'a>>,
}

impl Panel for Stack<'_> {
    fn title(&self) -> &str {
        self.panels.first().map_or("", |p| p.chart.title.as_str())
    }
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let areas = area.split_evenly((self.panels.len(), 1));
        for (a, p) in areas.iter().zip(&self.panels) {
            p.draw(a)?;
        }
        Ok(())
    }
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
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_chart(area, self.chart, &self.r, self.size)
    }
}

/// Splits a polyline where it turns by more than 90° on the panel of `size` pixels with the
/// axis ranges `r`. plotters joins the segments of a wide line with unlimited miters (a spike
/// of `w / sin(θ/2)` at an interior angle θ), so a near-reversal (the noise of a measured loop
/// at a stroke end, the min/max envelope of a long time history) drew a spike far outside the
/// data; pieces that meet at a point draw no join, and a turn of at most 90° has a miter of at
/// most 1.4 line widths.
fn split_at_reversals(points: &[(f64, f64)], r: &Ranges, size: (u32, u32)) -> Vec<Vec<(f64, f64)>> {
    let sx = f64::from(size.0) / (r.x.1 - r.x.0);
    let sy = f64::from(size.1) / (r.y.1 - r.y.0);
    let cos_limit = (90.0_f64).to_radians().cos();
    let mut pieces = vec![Vec::new()];
    for (k, &p) in points.iter().enumerate() {
        let piece = pieces.last_mut().expect("one piece");
        piece.push(p);
        if k == 0 || k + 1 == points.len() {
            continue;
        }
        let (a, b) = (points[k - 1], points[k + 1]);
        let (ux, uy) = ((p.0 - a.0) * sx, (p.1 - a.1) * sy);
        let (vx, vy) = ((b.0 - p.0) * sx, (b.1 - p.1) * sy);
        let norm = (ux * ux + uy * uy).sqrt() * (vx * vx + vy * vy).sqrt();
        if norm > 0.0 && (ux * vx + uy * vy) / norm < cos_limit {
            pieces.push(vec![p]);
        }
    }
    pieces
}

/// Where a line chart's parts go in a panel of `(pw, ph)` pixels: the margins, the label
/// areas and the legend (in a free corner, above the data with headroom, or outside, right
/// of the plot area), each size in pixels.
struct Layout<'a> {
    margin: f64,
    margin_right: f64,
    x_label_area: f64,
    y_label_area: f64,
    legend_margin: f64,
    legend_sample: f64,
    legend_gap: f64,
    legend_w: f64,
    legend_h: f64,
    line_h: f64,
    /// The labelled series, with their colours.
    entries: Vec<(&'a str, RGBColor)>,
    has_legend: bool,
    /// The legend right of the plot area, drawn by hand.
    outside: bool,
    legend_pos: SeriesLabelPosition,
    /// The axis ranges, with headroom for a legend above the data.
    ranges: Ranges,
}

impl<'a> Layout<'a> {
    fn new(chart: &'a Chart, r: &Ranges, fonts: &Fonts, (pw, ph): (u32, u32)) -> Self {
        let px = |v: f64| fonts.px(v);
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
        let entries: Vec<(&str, RGBColor)> = chart
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.label.is_empty())
            .map(|(i, s)| (s.label.as_str(), series_color(s.color.unwrap_or(i))))
            .collect();
        let labels: Vec<&str> = entries.iter().map(|(l, _)| *l).collect();
        let has_legend = labels.iter().any(|l| !l.is_empty());
        let text_w = labels
            .iter()
            .map(|l| {
                fonts
                    .legend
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
        let area_w =
            (f64::from(pw) - 2.0 * margin - (margin_right - margin) - y_label_area).max(1.0);
        let area_h = (f64::from(ph) - 2.0 * margin - title_h - x_label_area).max(1.0);
        let legend_frac = ((legend_w + 8.0) / area_w, (legend_h + 8.0) / area_h);

        let (mut legend_pos, covered) = legend_position(chart, r, legend_frac);
        // Every corner has data under it: a short legend gets room above the
        // data; a tall one (many series) goes outside, right of the plot area.
        let outside =
            has_legend && covered > 0 && legend_frac.1 >= 0.35 && legend_w < 0.4 * f64::from(pw);
        let ranges = if has_legend && covered > 0 && !outside {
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
        Self {
            margin,
            margin_right,
            x_label_area,
            y_label_area,
            legend_margin,
            legend_sample,
            legend_gap,
            legend_w,
            legend_h,
            line_h,
            entries,
            has_legend,
            outside,
            legend_pos,
            ranges,
        }
    }
}

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    r: &Ranges,
    (pw, ph): (u32, u32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let fonts = Fonts::for_panel((pw, ph));
    let layout = Layout::new(chart, r, &fonts, (pw, ph));
    let r = &layout.ranges;
    let xd = tick_decimals(r.x);
    let yd = tick_decimals(r.y);
    let mut cc = ChartBuilder::on(area)
        .caption(&chart.title, fonts.title.clone())
        .margin(layout.margin as u32)
        .margin_right(layout.margin_right as u32)
        .x_label_area_size(layout.x_label_area as u32)
        .y_label_area_size(layout.y_label_area as u32)
        .build_cartesian_2d(r.x.0..r.x.1, r.y.0..r.y.1)?;
    let x_fmt = move |v: &f64| format_tick(*v, xd);
    let y_fmt = move |v: &f64| format_tick(*v, yd);
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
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

    let legend_line = fonts.px(22.0) as i32;
    draw_lines(&mut cc, chart, r, &fonts, (pw, ph), legend_line)?;

    if layout.outside {
        // Plotters clips series-label boxes to the plot area, so an outside
        // legend is drawn by hand on the panel, right of the plot area.
        let (px_range, py_range) = cc.plotting_area().get_pixel_range();
        let (bx, by) = area.get_base_pixel();
        let origin = (
            px_range.end - bx + layout.legend_gap as i32,
            py_range.start - by,
        );
        draw_outside_legend(area, &layout, &fonts, origin, legend_line)?;
    } else if layout.has_legend {
        let legend_bg = WHITE.mix(0.85);
        let legend_border = RGBColor(0x80, 0x80, 0x80).stroke_width(1);
        cc.configure_series_labels()
            .position(layout.legend_pos)
            .margin(layout.legend_margin as u32)
            .legend_area_size(layout.legend_sample as u32)
            .label_font(fonts.legend.clone())
            .background_style(legend_bg)
            .border_style(legend_border)
            .draw()?;
    }
    Ok(())
}

/// Each series of `chart` as lines (split where the line turns back), its markers, and its
/// legend entry (a line `legend_line` pixels long) when it is labelled.
fn draw_lines<DB: DrawingBackend>(
    cc: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    chart: &Chart,
    r: &Ranges,
    fonts: &Fonts,
    (pw, ph): (u32, u32),
    legend_line: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (i, series) in chart.series.iter().enumerate() {
        let color = series_color(series.color.unwrap_or(i));
        let mut pieces = split_at_reversals(&series.points, r, (pw, ph)).into_iter();
        let first = pieces.next().unwrap_or_default();
        for piece in pieces {
            cc.draw_series(LineSeries::new(
                piece.iter().copied(),
                color.stroke_width(LINE_WIDTH),
            ))?;
        }
        if series.markers {
            let radius = fonts.px(3.5) as i32;
            cc.draw_series(
                series
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, radius, color.filled())),
            )?;
        }
        let drawn = cc.draw_series(LineSeries::new(
            first.iter().copied(),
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
    }
    Ok(())
}

/// The legend drawn by hand on the panel with its top left corner at `(x0, y0)` [px]
/// (plotters clips series-label boxes to the plot area).
fn draw_outside_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    layout: &Layout<'_>,
    fonts: &Fonts,
    (x0, y0): (i32, i32),
    legend_line: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let legend_bg = WHITE.mix(0.85);
    let legend_border = RGBColor(0x80, 0x80, 0x80).stroke_width(1);
    let (m, sample) = (layout.legend_margin as i32, layout.legend_sample as i32);
    let (w, h) = (
        (layout.legend_w - 5.0) as i32,
        (layout.legend_h - 5.0) as i32,
    );
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        legend_bg.filled(),
    ))?;
    area.draw(&Rectangle::new([(x0, y0), (x0 + w, y0 + h)], legend_border))?;
    for (i, (label, color)) in layout.entries.iter().enumerate() {
        let top = y0 + m + (i as f64 * 1.25 * layout.line_h).round() as i32;
        let mid = top + (layout.line_h / 2.0) as i32;
        let color = *color;
        area.draw(&PathElement::new(
            vec![(x0 + m, mid), (x0 + m + legend_line, mid)],
            color.stroke_width(LINE_WIDTH),
        ))?;
        area.draw(&Text::new(
            label.to_string(),
            (x0 + m + sample, top),
            fonts.legend.clone(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_split_where_it_turns_back_and_nowhere_else() {
        let r = Ranges {
            x: (0.0, 10.0),
            y: (-1.0, 1.0),
            raw_y: (-1.0, 1.0),
        };
        // a stroke end: out to x = 10 and straight back, 0.001 lower
        let back = [(8.0, 0.0), (10.0, 0.0), (8.0, -0.001)];
        let pieces = split_at_reversals(&back, &r, (640, 480));
        assert_eq!(
            pieces,
            vec![
                vec![(8.0, 0.0), (10.0, 0.0)],
                vec![(10.0, 0.0), (8.0, -0.001)]
            ]
        );
        // a circle of 100 points turns by 3.6° at each: one piece
        let circle: Vec<(f64, f64)> = (0..=100)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 100.0;
                (5.0 + 4.0 * a.cos(), 0.8 * a.sin())
            })
            .collect();
        assert_eq!(split_at_reversals(&circle, &r, (640, 480)).len(), 1);
        assert_eq!(
            split_at_reversals(&[], &r, (640, 480)),
            vec![Vec::<(f64, f64)>::new()]
        );
    }
}
