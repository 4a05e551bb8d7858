//! Grouped horizontal bars ([`write_bars`]): one row per category (a study's variables),
//! one bar per group (its objectives) in each row, from zero to the value: the
//! sensitivities of a tuning.

use super::*;

/// One group of bars: a value per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text.
    pub label: String,
    /// A value per category, in the unit of the chart's value label (`None`: no bar).
    pub values: Vec<Option<f64>>,
}

/// A chart of grouped horizontal bars.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// Panel title.
    pub title: String,
    /// Label of the value axis, with its unit.
    pub value_label: String,
    /// The rows, top to bottom.
    pub categories: Vec<String>,
    /// The groups: one bar in each row per group.
    pub groups: Vec<BarGroup>,
}

/// Writes a bar chart atomically as SVG or PNG (by extension). Refused: a chart without
/// rows, groups or any value, a group with another number of values than rows, a value
/// that is not finite.
pub fn write_bars(
    files: &Files,
    path: &Path,
    chart: &BarChart,
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let ranges = |c: &BarChart| -> Result<Ranges, PlotError> {
        let mut hi: f64 = 0.0;
        let mut any = false;
        for g in &c.groups {
            if g.values.len() != c.categories.len() {
                return Err(PlotError::Draw {
                    path: path.to_path_buf(),
                    chart: c.title.clone(),
                    message: format!(
                        "group '{}' has {} values for {} rows",
                        g.label,
                        g.values.len(),
                        c.categories.len()
                    ),
                });
            }
            for (index, v) in g.values.iter().enumerate() {
                let Some(v) = *v else { continue };
                if !v.is_finite() {
                    return Err(PlotError::NonFiniteData {
                        chart: c.title.clone(),
                        series: g.label.clone(),
                        index,
                        x: v,
                        y: index as f64,
                    });
                }
                hi = hi.max(v.abs());
                any = true;
            }
        }
        if !any {
            return Err(PlotError::EmptyChart {
                title: c.title.clone(),
            });
        }
        // symmetric about zero, so that the sign reads at a glance, with room for the legend
        // beyond the longest bar
        let m = if hi > 0.0 { 1.45 * hi } else { 1.0 };
        let n = c.categories.len() as f64;
        Ok(Ranges {
            x: (-m, m),
            y: (0.0, n),
            raw_y: (0.0, n),
        })
    };
    write_panels(
        files,
        path,
        std::slice::from_ref(chart),
        panel_size,
        ranges,
        |chart, r| BarPanel {
            chart,
            r,
            size: panel_size,
        },
    )
}

struct BarPanel<'a> {
    chart: &'a BarChart,
    r: Ranges,
    size: (u32, u32),
}

impl Panel for BarPanel<'_> {
    fn title(&self) -> &str {
        &self.chart.title
    }
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let c = self.chart;
        let r = &self.r;
        let fonts = Fonts::for_panel(self.size);
        let px = |v: f64| fonts.px(v);
        let longest = c
            .categories
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(4) as f64;
        let xd = tick_decimals(r.x);
        let mut cc = ChartBuilder::on(area)
            .caption(&c.title, fonts.title.clone())
            .margin(px(14.0) as u32)
            .margin_right(px(22.0) as u32)
            .x_label_area_size(px(48.0) as u32)
            .y_label_area_size(px(16.0 + 8.5 * longest) as u32)
            .build_cartesian_2d(r.x.0..r.x.1, r.y.0..r.y.1)?;
        let x_fmt = move |v: &f64| format_tick(*v, xd);
        cc.configure_mesh()
            .x_desc(c.value_label.as_str())
            .axis_desc_style(fonts.desc.clone())
            .label_style(fonts.tick.clone())
            .x_labels(9)
            .y_labels(0)
            .disable_y_mesh()
            .x_label_formatter(&x_fmt)
            .bold_line_style(RGBColor(0xd0, 0xd0, 0xd0).stroke_width(1))
            .light_line_style(RGBColor(0xee, 0xee, 0xee).stroke_width(1))
            .max_light_lines(4)
            .axis_style(RGBColor(0x40, 0x40, 0x40).stroke_width(1))
            .draw()?;
        let n = c.categories.len();
        let g = c.groups.len().max(1) as f64;
        let band = 0.8 / g;
        for (j, group) in c.groups.iter().enumerate() {
            let color = series_color(j);
            let bars = group.values.iter().enumerate().filter_map(|(i, v)| {
                let v = (*v)?;
                // row i from the top: its band is [n − i − 1, n − i]
                let top = (n - i) as f64 - 0.1 - band * j as f64;
                Some(Rectangle::new(
                    [(0.0, top - band * 0.92), (v, top)],
                    color.filled(),
                ))
            });
            cc.draw_series(bars)?
                .label(group.label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], color.filled())
                });
        }
        // the zero line
        cc.draw_series(LineSeries::new(
            [(0.0, r.y.0), (0.0, r.y.1)],
            RGBColor(0x40, 0x40, 0x40).stroke_width(1),
        ))?;
        // the row names left of the axis, at each row's middle
        let style =
            fonts
                .tick
                .clone()
                .into_text_style(area)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Right,
                    plotters::style::text_anchor::VPos::Center,
                ));
        for (i, name) in c.categories.iter().enumerate() {
            let (x, y) = cc.backend_coord(&(r.x.0, (n - i) as f64 - 0.5));
            let (ox, oy) = area.get_base_pixel();
            area.draw(&Text::new(
                name.clone(),
                (x - ox - px(8.0) as i32, y - oy),
                style.clone(),
            ))?;
        }
        legend_box(&mut cc, &fonts, legend_corner(c), (8.0, 20.0))
    }
}

/// The corner whose row (the top or bottom one) has the shortest bars on its side (right
/// for positive values, left for negative ones): where the legend covers the least.
fn legend_corner(c: &BarChart) -> SeriesLabelPosition {
    let reach = |row: usize, positive: bool| -> f64 {
        c.groups
            .iter()
            .filter_map(|g| g.values.get(row).copied().flatten())
            .map(|v| if positive { v.max(0.0) } else { (-v).max(0.0) })
            .fold(0.0, f64::max)
    };
    let last = c.categories.len().saturating_sub(1);
    let corners = [
        (SeriesLabelPosition::UpperRight, 0, true),
        (SeriesLabelPosition::LowerRight, last, true),
        (SeriesLabelPosition::UpperLeft, 0, false),
        (SeriesLabelPosition::LowerLeft, last, false),
    ];
    let mut best = (SeriesLabelPosition::UpperRight, f64::INFINITY);
    for (pos, row, positive) in corners {
        let r = reach(row, positive);
        if r < best.1 {
            best = (pos, r);
        }
    }
    best.0
}
