//! The outputs of a fit: the fitted damper file, `report.md`, `report.json`, each run's
//! measured and fitted series as CSV, and the plots (F–x and F–v loops per run, the peak
//! force–velocity curves).

use qcar_core::formats::files::Files;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

use crate::data::DataSet;
use crate::{FitReport, Fitted};
use qcar_core::formats::atomic;
use qcar_plot::{Chart, Series};

/// The files a fit wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The fitted damper file.
    pub damper: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// `report.json`.
    pub json: PathBuf,
    /// Plots and series.
    pub others: Vec<PathBuf>,
}

/// Every file [`write`] may write for `file` into `out` (the damper file, the reports, each
/// run's CSV and loops, the peaks), known before the fit: a command checks them against its
/// inputs first.
pub fn planned_outputs(file: &crate::spec::FitFile, out: &Path) -> Vec<std::path::PathBuf> {
    let mut paths = vec![
        out.join(format!("{}.json", file.name)),
        out.join("report.json"),
        out.join("report.md"),
        out.join("peaks.png"),
    ];
    for run in &file.runs {
        paths.push(out.join(format!("run_{}.csv", run.name)));
        paths.push(out.join(format!("loops_{}.png", run.name)));
    }
    paths
}

/// Writes every output of `fitted` into `out` (created if missing).
pub fn write(files: &Files, fitted: &Fitted, out: &Path) -> Result<Written> {
    std::fs::create_dir_all(out).map_err(|cause| Error::CreateFolder {
        path: out.into(),
        cause,
    })?;
    let r = &fitted.report;
    let damper = out.join(format!("{}.json", r.name));
    atomic::write_json(files, &damper, &r.damper)?;
    // the reports first: a plot that cannot be drawn must not lose them
    let json = out.join("report.json");
    atomic::write_json(files, &json, r)?;
    let markdown = out.join("report.md");
    atomic::write_text(files, &markdown, &markdown_report(r, &damper))?;
    let mut others = Vec::new();
    for (set, _, pred) in &fitted.sets {
        if let DataSet::Run(run) = set {
            let csv = out.join(format!("run_{}.csv", run.name));
            let rows: Vec<[f64; 5]> = (0..run.t.len())
                .map(|k| [run.t[k], run.x[k], run.v[k], run.force[k], pred.values[k]])
                .collect();
            atomic::write_csv(
                files,
                &csv,
                &["t_s", "x_m", "v_m_s", "f_measured_n", "f_fitted_n"],
                rows.iter().map(|r| r.as_slice()),
            )?;
            others.push(csv);
            let png = out.join(format!("loops_{}.png", run.name));
            qcar_plot::write_figure(files, &png, &loop_charts(run, &pred.values), (640, 480))?;
            others.push(png);
        }
    }
    // peaks of sine runs and tables; replayed runs have none
    let chart = peak_chart(fitted);
    if chart.series.iter().any(|s| !s.points.is_empty()) {
        let peaks = out.join("peaks.png");
        qcar_plot::write_figure(files, &peaks, &[chart], (800, 560))?;
        others.push(peaks);
    }
    Ok(Written {
        damper,
        markdown,
        json,
        others,
    })
}

fn loop_charts(run: &crate::data::RunData, fitted: &[f64]) -> Vec<Chart> {
    let series = |f: &dyn Fn(usize) -> f64, values: &[f64], label: &str| Series {
        label: label.into(),
        points: (0..values.len()).map(|k| (f(k), values[k])).collect(),
        markers: false,
        color: None,
    };
    let x = |k: usize| run.x[k] * 1e3;
    let v = |k: usize| run.v[k];
    vec![
        Chart {
            title: format!("{}: force–displacement", run.name),
            x_label: "stroke x [mm] (+ extension)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: vec![
                series(&x, &run.force, "measured"),
                series(&x, fitted, "fitted model"),
            ],
        },
        Chart {
            title: format!("{}: force–velocity", run.name),
            x_label: "stroke velocity v [m/s] (+ rebound)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: vec![
                series(&v, &run.force, "measured"),
                series(&v, fitted, "fitted model"),
            ],
        },
    ]
}

/// Peak rebound and compression force against peak velocity, measured and fitted: each
/// sine run's extremes and each peak table's rows.
fn peak_chart(fitted: &Fitted) -> Chart {
    // (v, measured rebound, measured compression, fitted rebound, fitted compression)
    let mut rows: Vec<[f64; 5]> = Vec::new();
    for (set, _, pred) in &fitted.sets {
        match set {
            DataSet::Run(run) => {
                let Some(s) = run.sine else { continue };
                let ext = |v: &[f64]| {
                    v.iter()
                        .fold((f64::NEG_INFINITY, f64::INFINITY), |(h, l), &f| {
                            (h.max(f), l.min(f))
                        })
                };
                let (mh, ml) = ext(&run.force);
                let (fh, fl) = ext(&pred.values);
                rows.push([
                    std::f64::consts::TAU * s.frequency * s.amplitude,
                    mh,
                    ml,
                    fh,
                    fl,
                ]);
            }
            DataSet::Peaks(p) => {
                for (k, r) in p.rows.iter().enumerate() {
                    rows.push([r[0], r[1], r[2], pred.values[2 * k], pred.values[2 * k + 1]]);
                }
            }
        }
    }
    rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let col = |c: usize, label: &str| Series {
        label: label.into(),
        points: rows.iter().map(|r| (r[0], r[c])).collect(),
        markers: false,
        color: None,
    };
    Chart {
        title: "Peak force–velocity".into(),
        x_label: "peak velocity [m/s]".into(),
        y_label: "peak force [N] (+ rebound, − compression)".into(),
        series: vec![
            col(1, "measured rebound"),
            col(3, "fitted rebound"),
            col(2, "measured compression"),
            col(4, "fitted compression"),
        ],
    }
}

/// `report.md`.
pub fn markdown_report(r: &FitReport, damper: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Fit `{}`\n", r.name);
    let _ = writeln!(s, "**Verdict:** {}.\n", r.verdict);
    let _ = writeln!(
        s,
        "Fitted damper: `{}` (every canonical parameter; `qcar rig --damper`, a scenario's \
         `damper.path`). Fit file: `{}`.\n",
        damper
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default(),
        r.fit_file.display()
    );
    parameters_section(&mut s, r);
    correlations_section(&mut s, r);
    data_section(&mut s, r);
    starts_section(&mut s, r);
    let _ = writeln!(
        s,
        "\n{} rig simulations in {:.1} s (rtol {:e}).",
        r.simulations, r.wall_s, r.rtol
    );
    s
}

/// The parameters' table: start, fitted value, standard error, 95 % interval, bounds.
fn parameters_section(s: &mut String, r: &FitReport) {
    let _ = writeln!(s, "## Parameters\n");
    let _ = writeln!(
        s,
        "| name | unit | start | fitted | std. error | 95 % interval | bounds | note |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---|---|---|");
    for p in &r.parameters {
        let note = match (p.determined, p.at_bound) {
            (false, _) => "not determined by the data",
            (true, true) => "at a bound: interval not meaningful",
            _ => "",
        };
        let interval = if p.determined {
            format!("[{:.4e}, {:.4e}]", p.ci95_low, p.ci95_high)
        } else {
            "–".into()
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.4e} | {:.5e} | {:.2e} ({:.2} %) | {} | [{:.3e}, {:.3e}] {:?} | {} |",
            p.name,
            p.unit,
            p.start,
            p.value,
            p.standard_error,
            100.0 * p.standard_error / p.value.abs(),
            interval,
            p.min,
            p.max,
            p.scale,
            note
        );
    }
    let _ = writeln!(
        s,
        "\nStandard errors from the Jacobian at the optimum, `s² (JᵀJ)⁻¹` with `s` = {:.4} N \
         over {} residuals ({} degrees of freedom; condition number of the scaled `JᵀJ` \
         {:.3e}); the 95 % interval is Student-t in the parameter's scale (asymmetric for a \
         log scale). They assume independent force noise of one size: a systematic misfit \
         makes them too narrow.\n",
        r.residual_sd_n, r.residuals, r.dof, r.condition
    );
}

/// The correlation matrix of the parameters, and the pairs the data cannot tell apart.
fn correlations_section(s: &mut String, r: &FitReport) {
    let _ = writeln!(s, "### Correlations\n");
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    let _ = writeln!(
        s,
        "| | {} |",
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|{}", "---:|".repeat(names.len()));
    for (i, row) in r.correlation.iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|c| format!("{c:.3}")).collect();
        let _ = writeln!(s, "| `{}` | {} |", names[i], cells.join(" | "));
    }
    if r.strong_correlations.is_empty() {
        let _ = writeln!(s, "\nNo pair has |r| > 0.95.\n");
    } else {
        let _ = writeln!(
            s,
            "\n**Warning: the data cannot tell these pairs apart** (|r| > 0.95):\n"
        );
        for (a, b, c) in &r.strong_correlations {
            let _ = writeln!(s, "- `{a}` and `{b}`: r = {c:.4}");
        }
        let _ = writeln!(s);
    }
}

/// The residuals of each data set, their misfit flags and the stroke fitted to it.
fn data_section(s: &mut String, r: &FitReport) {
    let _ = writeln!(s, "## Data\n");
    let _ = writeln!(
        s,
        "| data | kind | role | points | RMS residual [N] | max residual [N] | RMS / amplitude | lag-1 autocorr. | phase share | lowest pressure [kPa] | stroke |"
    );
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|");
    for d in &r.data {
        let lag = d
            .lag1_autocorrelation
            .map_or("–".into(), |l| format!("{l:.3}"));
        let phase = d.phase_explained.map_or("–".into(), |p| format!("{p:.3}"));
        let stroke = d.sine.as_ref().map_or("–".into(), |s| {
            format!(
                "sine a = {:.2} mm, f = {:.4} Hz, v = {:.3} m/s (deviation {:.3} mm RMS)",
                s.amplitude_m * 1e3,
                s.frequency_hz,
                s.peak_velocity_m_s,
                s.deviation_rms_m * 1e3
            )
        });
        let flags = match (d.systematic_misfit, d.cavitation) {
            (true, true) => " ⚠ misfit, cavitation",
            (true, false) => " ⚠ misfit",
            (false, true) => " ⚠ cavitation",
            _ => "",
        };
        let _ = writeln!(
            s,
            "| `{}`{} | {} | {} | {} | {:.3} | {:.3} | {:.3} % | {} | {} | {:.1} | {} |",
            d.name,
            flags,
            d.kind,
            d.role,
            d.points,
            d.rms_n,
            d.max_abs_n,
            d.rms_percent,
            lag,
            phase,
            d.p_min_pa / 1e3,
            stroke
        );
    }
    let _ = writeln!(
        s,
        "\nA `holdout` set was not fitted: its residuals are a prediction error. A lag-1 \
         autocorrelation near 0 is noise, near 1 a smooth misfit; the phase share is the part \
         of the residuals' variance that repeats with the stroke's phase (0 for noise, 1 for a \
         misfit of the loop's shape, at any sampling rate). Either above 0.5, with an RMS \
         above 0.5 % of the amplitude, is flagged as a systematic misfit.\n"
    );
}

/// The starts of the multi-start search and where each stopped.
fn starts_section(s: &mut String, r: &FitReport) {
    let _ = writeln!(s, "## Starts\n");
    let _ = writeln!(
        s,
        "{} of {} starts reached the best minimum.\n",
        r.starts_at_best,
        r.starts.len()
    );
    let _ = writeln!(s, "| start | cost [N²] | evaluations | stopped | best |");
    let _ = writeln!(s, "|---:|---:|---:|---|---|");
    for (k, st) in r.starts.iter().enumerate() {
        let stopped = st.error.as_deref().unwrap_or(&st.termination);
        let _ = writeln!(
            s,
            "| {k} | {:.6e} | {} | {} | {} |",
            st.cost,
            st.evaluations,
            stopped.replace('|', "/"),
            if st.at_best { "yes" } else { "" }
        );
    }
}
