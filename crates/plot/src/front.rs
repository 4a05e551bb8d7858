//! The Pareto front of a study (`qcar tune`): every feasible evaluation as a small grey
//! point, infeasible ones as small red crosses, the front as a blue line through its
//! members, the reference tunings labelled, the knee marked ([`write_front`]).

use super::*;

/// A front chart.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontChart {
    /// Panel title.
    pub title: String,
    /// Horizontal axis label (the first objective, with its unit).
    pub x_label: String,
    /// Vertical axis label (the second objective).
    pub y_label: String,
    /// Feasible evaluations `(x, y)`.
    pub feasible: Vec<(f64, f64)>,
    /// Evaluations that ran but violate a constraint.
    pub infeasible: Vec<(f64, f64)>,
    /// The Pareto set, sorted by `x`.
    pub front: Vec<(f64, f64)>,
    /// Reference tunings, labelled.
    pub references: Vec<LabelledPoint>,
    /// The knee, labelled.
    pub knee: Option<LabelledPoint>,
}

/// Writes a front chart atomically as SVG or PNG (by extension).
pub fn write_front(
    files: &Files,
    path: &Path,
    chart: &FrontChart,
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    let ranges = |c: &FrontChart| -> Result<Ranges, PlotError> {
        let mut series = vec![
            Series {
                label: "feasible".into(),
                points: c.feasible.clone(),
                markers: false,
                color: None,
            },
            Series {
                label: "infeasible".into(),
                points: c.infeasible.clone(),
                markers: false,
                color: None,
            },
            Series {
                label: "front".into(),
                points: c.front.clone(),
                markers: false,
                color: None,
            },
        ];
        for p in c.references.iter().chain(&c.knee) {
            series.push(Series {
                label: p.label.clone(),
                points: vec![(p.x, p.y)],
                markers: false,
                color: None,
            });
        }
        let mut r = validate(&Chart {
            title: c.title.clone(),
            x_label: String::new(),
            y_label: String::new(),
            series,
        })?;
        // room for the labels on the right
        let span = r.x.1 - r.x.0;
        r.x.1 += 0.18 * span;
        Ok(r)
    };
    write_panels(
        files,
        path,
        std::slice::from_ref(chart),
        panel_size,
        ranges,
        |chart, r| FrontPanel {
            chart,
            r,
            size: panel_size,
        },
    )
}

struct FrontPanel<'a> {
    chart: &'a FrontChart,
    r: Ranges,
    size: (u32, u32),
}

impl Panel for FrontPanel<'_> {
    fn title(&self) -> &str {
        &self.chart.title
    }
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_front(area, self.chart, &self.r, self.size)
    }
}

/// The corner of the plot whose legend-sized box (a third of the width, a fifth of the
/// height) covers the fewest points; upper right first on ties.
fn legend_corner(chart: &FrontChart, r: &Ranges) -> SeriesLabelPosition {
    let (w, h) = (0.34, 0.2);
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - w, 1.0),
            (1.0 - h, 1.0),
        ),
        (SeriesLabelPosition::UpperLeft, (0.0, w), (1.0 - h, 1.0)),
        (SeriesLabelPosition::LowerLeft, (0.0, w), (0.0, h)),
        (SeriesLabelPosition::LowerRight, (1.0 - w, 1.0), (0.0, h)),
    ];
    let points: Vec<(f64, f64)> = chart
        .feasible
        .iter()
        .chain(&chart.infeasible)
        .chain(&chart.front)
        .copied()
        .chain(
            chart
                .references
                .iter()
                .chain(&chart.knee)
                .map(|p| (p.x, p.y)),
        )
        .map(|(x, y)| ((x - r.x.0) / (r.x.1 - r.x.0), (y - r.y.0) / (r.y.1 - r.y.0)))
        .collect();
    let covered = |(xs, ys): ((f64, f64), (f64, f64))| {
        points
            .iter()
            .filter(|(x, y)| (xs.0..=xs.1).contains(x) && (ys.0..=ys.1).contains(y))
            .count()
    };
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (pos, xs, ys) in corners {
        let n = covered((xs, ys));
        if n < best.1 {
            best = (pos, n);
        }
    }
    best.0
}

fn draw_front<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &FrontChart,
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
    let small = px(2.5) as i32;
    let grey = RGBColor(0x9a, 0x9a, 0x9a);
    let pale_red = RGBColor(0xe8, 0x9a, 0x9a);
    cc.draw_series(
        chart
            .infeasible
            .iter()
            .map(|&p| Cross::new(p, small + 1, pale_red.stroke_width(1))),
    )?
    .label("violates a constraint")
    .legend(move |(x, y)| Cross::new((x + 10, y), 4, pale_red.stroke_width(1)));
    cc.draw_series(
        chart
            .feasible
            .iter()
            .map(|&p| Circle::new(p, small, grey.filled())),
    )?
    .label("feasible evaluation")
    .legend(move |(x, y)| Circle::new((x + 10, y), 3, grey.filled()));
    let blue = PALETTE[0];
    cc.draw_series(LineSeries::new(
        chart.front.iter().copied(),
        blue.stroke_width(LINE_WIDTH),
    ))?
    .label("Pareto front")
    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
    cc.draw_series(
        chart
            .front
            .iter()
            .map(|&p| Circle::new(p, small + 1, blue.filled())),
    )?;
    let radius = px(6.0) as i32;
    let offset = (px(9.0) as i32, -(px(7.0) as i32));
    for (i, p) in chart.references.iter().enumerate() {
        // reference colours after the front's blue
        let color = series_color(i + 1);
        cc.draw_series(std::iter::once(
            EmptyElement::at((p.x, p.y))
                + TriangleMarker::new((0, 0), radius, color.filled())
                + Text::new(p.label.clone(), offset, label_font.clone()),
        ))?;
    }
    if let Some(k) = &chart.knee {
        let red = PALETTE[3];
        cc.draw_series(std::iter::once(
            EmptyElement::at((k.x, k.y))
                + Circle::new((0, 0), radius + 2, red.stroke_width(3))
                + Text::new(
                    k.label.clone(),
                    (offset.0 + 4, offset.1 + px(20.0) as i32),
                    label_font.clone(),
                ),
        ))?;
    }
    cc.configure_series_labels()
        .position(legend_corner(chart, r))
        .label_font(fonts.legend.clone())
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0xbb, 0xbb, 0xbb))
        .draw()?;
    Ok(())
}
