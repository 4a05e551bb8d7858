//! The plots' checks: the SVG and PNG files with their text, ticks, margins and legends, and the
//! refusals (an empty chart, another format, a missing folder: nothing written; a NaN: the old
//! file kept).

use super::*;

/// A PNG file's size in pixels and its RGB bytes, decoded by the `png` crate.
fn decode(bytes: &[u8]) -> ((u32, u32), Vec<u8>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG header");
    let mut rgb = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut rgb).expect("PNG decodes");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    rgb.truncate(info.buffer_size());
    ((info.width, info.height), rgb)
}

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
                markers: false,
                color: None,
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
                    markers: false,
                    color: None,
                },
                Series {
                    label: "linear fit".into(),
                    points: vec![(-0.1, -0.5), (0.1, 0.5)],
                    markers: false,
                    color: None,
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
    write_figure(&Files::new(), &path, &sample_charts(), (640, 480)).unwrap();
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
                markers: false,
                color: None,
            },
            Series {
                label: "solver B".into(),
                points: pts.iter().map(|&(x, y)| (x, 3.0 * y)).collect(),
                markers: false,
                color: None,
            },
        ],
    };
    let pts = vec![(3e-3, 0.8), (2e-5, 2.0), (4e-8, 6.0)];
    write_loglog(
        &Files::new(),
        &path,
        &[chart(pts.clone())],
        (640, 480),
        &[1e-3, 1e-5],
    )
    .unwrap();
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
    write_loglog(&Files::new(), &png, &[chart(pts)], (640, 480), &[]).unwrap();
    assert_eq!(decode(&std::fs::read(&png).unwrap()).0, (640, 480));
    let bad = write_loglog(
        &Files::new(),
        &path,
        &[chart(vec![(0.0, 1.0)])],
        (640, 480),
        &[],
    );
    assert!(bad.is_err());
    assert!(leftover_temp_files(dir.path()).is_empty());
}

#[test]
fn writes_png_that_decodes_and_has_rendered_text() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fig.PNG"); // extension match is case-insensitive
    write_figure(&Files::new(), &path, &sample_charts(), (600, 400)).unwrap();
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
    let ((width, height), rgb) = decode(&bytes);
    assert_eq!((width, height), (1200, 400));
    let pixel = |x: usize, y: usize| &rgb[3 * (y * 1200 + x)..3 * (y * 1200 + x) + 3];
    let dark_in_title = (0..1200)
        .flat_map(|x| (0..30).map(move |y| (x, y)))
        .filter(|&(x, y)| pixel(x, y).iter().all(|&c| c < 100))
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
    write_figure(&Files::new(), &path, &sample_charts()[..1], (400, 300)).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains("Force vs displacement"));
    assert!(!svg.contains("Force vs velocity"));
    assert!(leftover_temp_files(dir.path()).is_empty());
}

#[test]
fn rejects_jpg_extension() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fig.jpg");
    let err = write_figure(&Files::new(), &path, &sample_charts(), (640, 480)).unwrap_err();
    assert!(
        matches!(err, PlotError::UnsupportedExtension { .. }),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains("fig.jpg"), "{msg}");
    assert!(msg.contains(".svg") && msg.contains(".png"), "{msg}");
    assert!(!path.exists());
    // No extension at all is rejected the same way.
    let err = write_figure(
        &Files::new(),
        &dir.path().join("fig"),
        &sample_charts(),
        (640, 480),
    )
    .unwrap_err();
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
    let err = write_figure(&Files::new(), &path, &charts, (640, 480)).unwrap_err();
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
    let msg = write_figure(&Files::new(), &path, &charts, (640, 480))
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
        markers: false,
        color: None,
    }];
    let err = write_figure(&Files::new(), &path, &charts, (640, 480)).unwrap_err();
    assert!(matches!(err, PlotError::EmptyChart { .. }), "{err:?}");
    assert!(
        err.to_string().contains("'Force vs velocity' is empty"),
        "{err}"
    );
    charts[1].series.clear();
    assert!(matches!(
        write_figure(&Files::new(), &path, &charts, (640, 480)),
        Err(PlotError::EmptyChart { .. })
    ));
    assert!(matches!(
        write_figure(&Files::new(), &path, &[], (640, 480)),
        Err(PlotError::NoCharts { .. })
    ));
    assert!(matches!(
        write_figure(&Files::new(), &path, &sample_charts(), (0, 480)),
        Err(PlotError::InvalidPanelSize { .. })
    ));
    assert!(!path.exists());
}

#[test]
fn missing_directory_is_an_io_error_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/fig.svg");
    let err = write_figure(&Files::new(), &path, &sample_charts(), (640, 480)).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no/such/dir/fig.svg"), "{err}");
    // the cause is in the message, not also the source: an error chain prints it once
    assert!(std::error::Error::source(&err).is_none(), "{err:?}");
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
            markers: false,
            color: None,
        })
        .collect();
    let charts = [Chart {
        title: "many".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        series,
    }];
    let svg_path = dir.path().join("many.svg");
    write_figure(&Files::new(), &svg_path, &charts, (640, 480)).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    for k in 0..9 {
        assert!(
            svg.contains(&format!("run {k}")),
            "missing legend label run {k}"
        );
    }
    write_figure(
        &Files::new(),
        &dir.path().join("many.png"),
        &charts,
        (640, 480),
    )
    .unwrap();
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
            markers: false,
            color: None,
        }],
    }];
    write_figure(
        &Files::new(),
        &dir.path().join("one.svg"),
        &charts,
        (300, 200),
    )
    .unwrap();
    write_figure(
        &Files::new(),
        &dir.path().join("one.png"),
        &charts,
        (300, 200),
    )
    .unwrap();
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
            markers: false,
            color: None,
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
            markers: false,
            color: None,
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
            markers: false,
            color: None,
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
