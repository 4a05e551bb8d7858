//! Labelled points (trade-off charts): panels of points with their labels, no lines
//! ([`write_points`]).

use super::*;

/// One labelled point of a [`PointChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPoint {
    /// Text written next to the point.
    pub label: String,
    /// Horizontal coordinate, in the unit of the chart's x label.
    pub x: f64,
    /// Vertical coordinate, in the unit of the chart's y label.
    pub y: f64,
    /// The point carries a warning (a batch case whose damper cavitated): drawn with a red
    /// ring, its label followed by `(cavitates)`.
    pub warning: bool,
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
    files: &Files,
    path: &Path,
    charts: &[PointChart],
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let ranges = |c: &PointChart| -> Result<Ranges, PlotError> {
        // Same checks and padding as the line charts, with room for the labels.
        let as_lines = Chart {
            title: c.title.clone(),
            x_label: String::new(),
            y_label: String::new(),
            series: c
                .points
                .iter()
                .map(|p| Series {
                    label: point_label(p),
                    points: vec![(p.x, p.y)],
                    markers: false,
                    color: None,
                })
                .collect(),
        };
        let mut r = validate(&as_lines)?;
        let span = r.x.1 - r.x.0;
        r.x.1 += 0.25 * span;
        let span = r.y.1 - r.y.0;
        r.y.1 += 0.08 * span;
        Ok(r)
    };
    write_panels(files, path, charts, panel_size, ranges, |chart, r| {
        PointPanel {
            chart,
            r,
            size: panel_size,
        }
    })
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
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_points(area, self.chart, &self.r, self.size)
    }
}

fn draw_points<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &PointChart,
    r: &Ranges,
    (pw, ph): (u32, u32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let fonts = Fonts::for_panel((pw, ph));
    let px = |v: f64| fonts.px(v);
    let label_font = (FAMILY, px(13.0)).into_font();
    let mut cc = point_axes(
        area,
        &fonts,
        (&chart.title, &chart.x_label, &chart.y_label),
        r,
    )?;
    let radius = px(5.0) as i32;
    let offset = (px(8.0) as i32, -(px(7.0) as i32));
    for (i, p) in chart.points.iter().enumerate() {
        let color = series_color(i);
        cc.draw_series(std::iter::once(
            EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), radius, color.filled())
                + Text::new(point_label(p), offset, label_font.clone()),
        ))?;
        if p.warning {
            cc.draw_series(std::iter::once(
                EmptyElement::at((p.x, p.y)) + Circle::new((0, 0), 2 * radius, RED.stroke_width(2)),
            ))?;
        }
    }
    Ok(())
}

/// The text next to a point: its label, and `(cavitates)` for a point with a warning.
fn point_label(p: &LabelledPoint) -> String {
    if p.warning {
        format!("{} (cavitates)", p.label)
    } else {
        p.label.clone()
    }
}
