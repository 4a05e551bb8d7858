//! Files written from a finished run's results, beside `metrics.json`: the EUSAMA curve
//! (CSV table and figure). The metrics themselves ([`qcar_core::metrics`]) do no I/O; the
//! files written while the run streams are its sinks: the MCAP log (`qcar_log`), the sampled
//! series ([`crate::series_csv`]) and the time histories ([`crate::timeseries`]).

use std::path::{Path, PathBuf};

use qcar_plot::PlotError;

use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
use qcar_core::metrics::eusama::{Eusama, EusamaBin, PHASE_LIMIT_DEG};
use qcar_plot::{Chart, Series};

/// Why the EUSAMA curve's files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CurveError {
    /// The CSV table.
    #[error(transparent)]
    Csv(#[from] qcar_core::Error),
    /// A figure.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Writes `eusama_curve.csv` (the binned curve) and `eusama_curve.svg` / `.png` (tyre force
/// and phase against frequency, the 35° limit and φ_min marked) into `dir`; returns the
/// paths.
pub fn write_curve(files: &Files, dir: &Path, e: &Eusama) -> Result<Vec<PathBuf>, CurveError> {
    let csv = dir.join("eusama_curve.csv");
    // the bins the plate passed before any sample counted (the first 0.5 s of settling, at
    // the sweep's start) hold nothing: no row, rather than a row of NaN
    let rows: Vec<[f64; 6]> = e
        .curve
        .iter()
        .filter(|b| b.tyre_force_min_n.is_finite())
        .map(|b| {
            [
                b.frequency_hz,
                b.tyre_force_min_n,
                b.tyre_force_min_percent,
                b.tyre_force_amplitude_n,
                b.tyre_force_amplitude_percent,
                b.phase_deg,
            ]
        })
        .collect();
    atomic::write_csv(
        files,
        &csv,
        &[
            "frequency_hz",
            "tyre_force_min_n",
            "tyre_force_min_percent",
            "tyre_force_amplitude_n",
            "tyre_force_amplitude_percent",
            "phase_deg",
        ],
        rows.iter().map(|r| r.as_slice()),
    )?;
    let mut written = vec![csv];
    let charts = curve_charts(e);
    for ext in ["svg", "png"] {
        let p = dir.join(format!("eusama_curve.{ext}"));
        qcar_plot::write_figure(files, &p, &charts, (720, 540))?;
        written.push(p);
    }
    Ok(written)
}

/// The two panels of the EUSAMA figure.
fn curve_charts(e: &Eusama) -> Vec<Chart> {
    let pts = |f: fn(&EusamaBin) -> f64| -> Vec<(f64, f64)> {
        e.curve
            .iter()
            .filter(|b| f(b).is_finite())
            .map(|b| (b.frequency_hz, f(b)))
            .collect()
    };
    let f_lo = e.curve.first().map_or(0.0, |b| b.frequency_hz);
    let f_hi = e.curve.last().map_or(1.0, |b| b.frequency_hz);
    let vertical = |label: String, f: f64, y0: f64, y1: f64| Series {
        label,
        points: vec![(f, y0), (f, y1)],
        markers: false,
        color: None,
    };
    let force_max = e
        .curve
        .iter()
        .map(|b| b.tyre_force_amplitude_percent)
        .filter(|v| v.is_finite())
        .fold(100.0, f64::max);
    let mut force = Chart {
        title: format!(
            "EUSAMA: tyre force, {:.1} % ({}) at {:.2} Hz",
            e.eusama_percent, e.eusama_rating, e.frequency_at_min_hz
        ),
        x_label: "plate frequency f [Hz]".into(),
        y_label: "tyre force / static load [%]".into(),
        series: vec![
            Series {
                label: "minimum force in the bin (EUSAMA curve)".into(),
                points: pts(|b| b.tyre_force_min_percent),
                markers: false,
                color: None,
            },
            Series {
                label: "dynamic force amplitude".into(),
                points: pts(|b| b.tyre_force_amplitude_percent),
                markers: false,
                color: None,
            },
        ],
    };
    let mut phase = Chart {
        title: match (e.phase_min_deg, &e.phase_rating) {
            (Some(p), Some(r)) if e.body_resonance_hz < f_lo => format!(
                "phase shift: φ_min {p:.1}° ({r}); body resonance {:.2} Hz below the sweep",
                e.body_resonance_hz
            ),
            (Some(p), Some(r)) => format!("phase shift: φ_min {p:.1}° ({r})"),
            _ => "phase shift: no bin between the resonances".into(),
        },
        x_label: "plate frequency f [Hz]".into(),
        y_label: "phase φ = 180° − |arg(F/z)| [°]".into(),
        series: vec![
            Series {
                label: "φ".into(),
                points: pts(|b| b.phase_deg),
                markers: false,
                color: None,
            },
            Series {
                label: format!("fail limit {PHASE_LIMIT_DEG}°"),
                points: vec![(f_lo, PHASE_LIMIT_DEG), (f_hi, PHASE_LIMIT_DEG)],
                markers: false,
                color: None,
            },
        ],
    };
    if let (Some(p), Some(f)) = (e.phase_min_deg, e.frequency_at_phase_min_hz) {
        phase
            .series
            .push(vertical(format!("φ_min {p:.1}° at {f:.2} Hz"), f, 0.0, p));
    }
    for (chart, top) in [(&mut force, force_max), (&mut phase, 180.0)] {
        for (name, f) in [
            ("body", e.body_resonance_hz),
            ("wheel hop", e.wheel_resonance_hz),
        ] {
            if (f_lo..=f_hi).contains(&f) {
                chart.series.push(vertical(
                    format!("{name} resonance {f:.2} Hz (undamped)"),
                    f,
                    0.0,
                    top,
                ));
            }
        }
    }
    vec![force, phase]
}

/// The text of a CSV table written into memory.
pub(crate) fn csv_text(w: csv::Writer<Vec<u8>>) -> Result<String, csv::Error> {
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    // the rows are Rust strings: the bytes are UTF-8
    String::from_utf8(bytes)
        .map_err(|e| csv::Error::from(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}
