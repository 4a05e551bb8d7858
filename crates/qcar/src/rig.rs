//! The twin-tube damper on a test rig (`qcar rig`): one run with its samples, the timings of
//! repeated runs, the report, the time series CSV and the force loops.

use std::path::Path;
use std::time::Instant;

use crate::error::{Error, Result, refuse};
use damper::rig::excitation::Excitation;
use damper::rig::{self, RigSample, RigSettings, RigSummary};
use damper::{Damper, OrificeLaw};
use qcar_core::scenario::DamperSpec;
use serde::Serialize;

use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
use qcar_plot::{Chart, Series};

/// The JSON report of `qcar rig --json` (keys carry their units).
#[derive(Debug, Clone, Serialize)]
pub struct RigReport {
    /// `sine` or `stroke-file`.
    pub excitation: String,
    /// Amplitude [m] (sine only).
    pub amplitude_m: Option<f64>,
    /// Frequency [Hz] (sine, or the analysis period with a stroke file).
    pub frequency_hz: Option<f64>,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Analysis window [s].
    pub window_start_s: f64,
    /// Analysis window end [s].
    pub window_end_s: f64,
    /// Peak rebound force [N] over the window.
    pub force_max_n: f64,
    /// Peak compression force [N] over the window (negative).
    pub force_min_n: f64,
    /// Stroke at the peak rebound force [m].
    pub x_at_force_max_m: f64,
    /// Velocity at the peak rebound force [m/s].
    pub v_at_force_max_m_s: f64,
    /// Stroke at the peak compression force [m].
    pub x_at_force_min_m: f64,
    /// Velocity at the peak compression force [m/s].
    pub v_at_force_min_m_s: f64,
    /// Chamber pressure extremes over the window [Pa, absolute] (the twin-tube's; absent for
    /// a model without chamber pressures).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_a_max_pa: Option<f64>,
    /// See `p_a_max_pa`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_a_min_pa: Option<f64>,
    /// See `p_a_max_pa`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_b_max_pa: Option<f64>,
    /// See `p_a_max_pa`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_b_min_pa: Option<f64>,
    /// See `p_a_max_pa`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_c_max_pa: Option<f64>,
    /// See `p_a_max_pa`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_c_min_pa: Option<f64>,
    /// Energy dissipated over the window [J] (one cycle for a sine).
    pub energy_per_cycle_j: f64,
    /// Largest relative change of total oil mass over the run.
    pub oil_mass_drift: Option<f64>,
    /// The model's first validity warning (cavitation), if any.
    pub warning: Option<String>,
    /// Orifice law used (the twin-tube's; absent for other models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orifice_law: Option<OrificeLaw>,
    /// Relative tolerance.
    pub rtol: f64,
    /// Integration method.
    pub method: &'static str,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// LU factorisations.
    pub lu_factorizations: u64,
    /// Number of timed runs.
    pub repeat: u32,
    /// Median wall time of the integration alone [s] (`damper::rig::integrate`: no output
    /// sampling, no summary), over `repeat` solves.
    pub solve_time_median_s: f64,
    /// Shortest of the `repeat` integrations [s].
    pub solve_time_min_s: f64,
    /// Longest of the `repeat` integrations [s].
    pub solve_time_max_s: f64,
    /// Median wall time of the whole run [s]: the integration with output sampling, forces,
    /// diagnostics and summary (`damper::rig::run`), no file output.
    pub run_time_median_s: f64,
    /// Shortest of the `repeat` whole runs [s].
    pub run_time_min_s: f64,
    /// Longest of the `repeat` whole runs [s].
    pub run_time_max_s: f64,
    /// Mean wall time of the whole run [s] (kept for scripts that read it).
    pub solve_seconds_per_run: f64,
    /// Same as `run_time_median_s` (kept for scripts that read it).
    pub solve_seconds_median: f64,
    /// The resolved damper: the twin-tube's canonical parameters, or the damper of another
    /// model as its file gives it (a map with its table).
    pub damper: RigDamper,
}

/// The damper of a rig report: the twin-tube's parameters as they always were, or another
/// model's spec with its `model` key.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum RigDamper {
    /// The twin-tube's canonical parameters (SI).
    TwinTube(damper::TwinTubeParams),
    /// A damper of another model.
    Other(DamperSpec),
}

impl RigDamper {
    /// Of a resolved damper spec ([`qcar_core::scenario::damper_from_file`]).
    pub fn of(spec: &DamperSpec) -> Self {
        match spec {
            DamperSpec::TwinTube { params } => Self::TwinTube(params.clone()),
            other => Self::Other(other.clone()),
        }
    }
}

/// Median, min and max of timings [s].
#[derive(Debug, Clone, Copy)]
pub struct Spread {
    /// Median [s].
    pub median: f64,
    /// Shortest [s].
    pub min: f64,
    /// Longest [s].
    pub max: f64,
}

impl Spread {
    /// Of a non-empty sample.
    pub fn of(times: &[f64]) -> Self {
        let mut t = times.to_vec();
        t.sort_by(f64::total_cmp);
        let n = t.len();
        let median = if n % 2 == 1 {
            t[n / 2]
        } else {
            0.5 * (t[n / 2 - 1] + t[n / 2])
        };
        Spread {
            median,
            min: t[0],
            max: t[n - 1],
        }
    }
}

/// The most timed runs `qcar rig --repeat` takes: their times are kept for the median, and
/// `--repeat 4294967295` asked for 32 GiB before the first run.
pub const MAX_REPEAT: u32 = 100_000;

/// The timings of `--repeat`.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Number of timed runs of each kind.
    pub repeat: u32,
    /// The integration alone (`damper::rig::integrate`).
    pub solve: Spread,
    /// The whole run with output sampling and summary (`damper::rig::run`).
    pub run: Spread,
    /// Mean of the whole runs [s].
    pub mean_run: f64,
}

impl Timing {
    /// Times `repeat` (≥ 1) integrations and as many whole runs of `model` on the rig,
    /// alternating the two kinds so that a change of machine load hits both alike.
    pub fn measure(model: &dyn Damper, settings: &RigSettings, repeat: u32) -> Result<Self> {
        if !(1..=MAX_REPEAT).contains(&repeat) {
            refuse!(
                "--repeat {repeat}: allowed is 1 to {MAX_REPEAT} timed runs (each keeps its two \
                 times; a run of the paper's case takes about a millisecond)"
            );
        }
        let mut solve_times = Vec::with_capacity(repeat as usize);
        let mut run_times = Vec::with_capacity(repeat as usize);
        for _ in 0..repeat {
            let start = Instant::now();
            let stats = rig::integrate(model, settings)?;
            solve_times.push(start.elapsed().as_secs_f64());
            std::hint::black_box(stats);
            let start = Instant::now();
            let s = rig::run(model, settings, |_| {})?;
            run_times.push(start.elapsed().as_secs_f64());
            std::hint::black_box(s);
        }
        Ok(Self {
            repeat,
            solve: Spread::of(&solve_times),
            run: Spread::of(&run_times),
            mean_run: run_times.iter().sum::<f64>() / run_times.len() as f64,
        })
    }
}

/// The rig's settings of a sine stroke `x = a sin(2πft)` [m] over `cycles` cycles (the
/// last one analysed), sampled `per_cycle` times per cycle: `qcar rig --amplitude a
/// --frequency f` and the tests of `qcar fv` alike.
pub fn sine_settings(a: f64, f: f64, cycles: u32, per_cycle: u32) -> RigSettings {
    let mut s = RigSettings::sine(a, f, cycles);
    s.sample_dt = 1.0 / (f * f64::from(per_cycle));
    s
}

/// Runs `model` on the rig once, keeping every sample if `keep_samples` (for the CSV and
/// the plot; empty otherwise).
pub fn simulate(
    model: &dyn Damper,
    settings: &RigSettings,
    keep_samples: bool,
) -> Result<(Vec<RigSample>, RigSummary)> {
    Ok(if keep_samples {
        rig::run_collect(model, settings)?
    } else {
        (Vec::new(), rig::run(model, settings, |_| {})?)
    })
}

/// Writes the force–displacement and force–velocity loops of the analysis window of a run
/// (`samples` from [`simulate`]) to `path` (.svg or .png).
pub fn write_loops(
    files: &Files,
    path: &Path,
    settings: &RigSettings,
    samples: &[RigSample],
    summary: &RigSummary,
) -> Result<()> {
    let window: Vec<&RigSample> = samples
        .iter()
        .filter(|s| s.t >= summary.window.0 - 1e-12)
        .collect();
    let label = match &settings.excitation {
        Excitation::Sine {
            amplitude,
            frequency,
        } => format!("a = {} mm, f = {frequency} Hz", amplitude * 1e3),
        Excitation::Harmonic {
            amplitude,
            frequency,
            ..
        } => format!("a = {} mm, f = {frequency} Hz (phased)", amplitude * 1e3),
        Excitation::Table(_) => "measured stroke".to_string(),
    };
    qcar_plot::write_figure(files, path, &loop_charts(&[(label, window)]), (640, 480))?;
    Ok(())
}

/// The report of a run: `s` its summary, `timing` its timings, `analysis_frequency` the
/// analysed period's frequency given with a stroke file (a sine has its own).
pub fn report(
    settings: &RigSettings,
    (model, spec): (&dyn Damper, &DamperSpec),
    law: OrificeLaw,
    s: &RigSummary,
    timing: &Timing,
    analysis_frequency: Option<f64>,
) -> RigReport {
    let (excitation, amplitude, frequency) = match &settings.excitation {
        Excitation::Sine {
            amplitude,
            frequency,
        } => ("sine", Some(*amplitude), Some(*frequency)),
        Excitation::Harmonic {
            amplitude,
            frequency,
            ..
        } => ("sine", Some(*amplitude), Some(*frequency)),
        Excitation::Table(_) => ("stroke-file", None, analysis_frequency),
    };
    // the chamber pressures p_A, p_B, p_C are the twin-tube's states 0, 1, 2
    let twin_tube = matches!(spec, DamperSpec::TwinTube { .. });
    let pressures = model.pressure_states();
    let pressure = |extremes: &[f64], i: usize| {
        pressures
            .get(i)
            .filter(|_| twin_tube)
            .and_then(|&k| extremes.get(k).copied())
    };
    RigReport {
        excitation: excitation.into(),
        amplitude_m: amplitude,
        frequency_hz: frequency,
        duration_s: settings.duration,
        window_start_s: s.window.0,
        window_end_s: s.window.1,
        force_max_n: s.force_max,
        force_min_n: s.force_min,
        x_at_force_max_m: s.at_force_max.0,
        v_at_force_max_m_s: s.at_force_max.1,
        x_at_force_min_m: s.at_force_min.0,
        v_at_force_min_m_s: s.at_force_min.1,
        p_a_max_pa: pressure(&s.state_max, 0),
        p_a_min_pa: pressure(&s.state_min, 0),
        p_b_max_pa: pressure(&s.state_max, 1),
        p_b_min_pa: pressure(&s.state_min, 1),
        p_c_max_pa: pressure(&s.state_max, 2),
        p_c_min_pa: pressure(&s.state_min, 2),
        energy_per_cycle_j: s.energy,
        oil_mass_drift: s.oil_mass_drift,
        warning: s.warning.clone().or_else(|| beyond_table(model, settings)),
        orifice_law: twin_tube.then_some(law),
        rtol: settings.solver.rtol,
        method: settings.solver.method.describe(),
        steps: s.stats.steps,
        rejected_steps: s.stats.rejected_steps,
        rhs_evals: s.stats.rhs_evals,
        jac_evals: s.stats.jac_evals,
        lu_factorizations: s.stats.lu_factorizations,
        repeat: timing.repeat,
        solve_time_median_s: timing.solve.median,
        solve_time_min_s: timing.solve.min,
        solve_time_max_s: timing.solve.max,
        run_time_median_s: timing.run.median,
        run_time_min_s: timing.run.min,
        run_time_max_s: timing.run.max,
        solve_seconds_per_run: timing.mean_run,
        solve_seconds_median: timing.run.median,
        damper: RigDamper::of(spec),
    }
}

/// The warning of a sine test whose peak velocity `2π f a` lies beyond the table of a damper
/// given by data (a map), `None` otherwise (a measured stroke is not checked).
fn beyond_table(model: &dyn Damper, settings: &RigSettings) -> Option<String> {
    let (lo, hi) = model.velocity_range()?;
    let (a, f) = match settings.excitation {
        Excitation::Sine {
            amplitude,
            frequency,
        }
        | Excitation::Harmonic {
            amplitude,
            frequency,
            ..
        } => (amplitude, frequency),
        Excitation::Table(_) => return None,
    };
    let v = std::f64::consts::TAU * f * a;
    (v > hi || -v < lo).then(|| {
        format!(
            "the peak velocity {v:.3} m/s lies beyond the map's table ({lo} to {hi} m/s): the \
             force there is extrapolated along the table's end segments"
        )
    })
}

/// Column names of the rig's time series CSV.
pub fn series_header(model: &dyn Damper) -> Vec<String> {
    let mut h: Vec<String> = ["t_s", "x_m", "v_m_s", "force_n"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(model.state_names().iter().map(|s| s.to_string()));
    h.extend(model.diagnostic_names().iter().map(|s| s.to_string()));
    h
}

/// The rig's time series written as the run goes (`qcar rig --csv`): one row per sample into
/// a temporary file beside the target, renamed over it by [`SeriesCsv::finish`] — memory
/// does not grow with the run (it held every sample, 350 bytes each: 17 GB at the largest
/// number of samples), and a stopped or failed run leaves no file.
pub struct SeriesCsv {
    tmp: atomic::AtomicFile,
    out: csv::Writer<std::io::BufWriter<std::fs::File>>,
    path: std::path::PathBuf,
    row: Vec<String>,
    error: Option<std::io::Error>,
}

impl SeriesCsv {
    /// Opens the temporary file for `path` and writes the header of `model`'s series.
    pub fn create(files: &Files, path: &Path, model: &dyn Damper) -> Result<Self> {
        let tmp = atomic::AtomicFile::create(files, path, ".series.", ".tmp.csv")
            .map_err(|e| Error::io("write the time series", path, e))?;
        let file = tmp
            .file()
            .try_clone()
            .map_err(|e| Error::io("write the time series", path, e))?;
        let mut out = csv::Writer::from_writer(std::io::BufWriter::new(file));
        out.write_record(series_header(model))
            .map_err(|e| Error::io("write the time series", path, e.into()))?;
        Ok(Self {
            tmp,
            out,
            path: path.to_path_buf(),
            row: Vec::new(),
            error: None,
        })
    }

    /// Writes the row of `s` (after a write error, nothing more: [`SeriesCsv::finish`]
    /// reports it).
    pub fn push(&mut self, s: &RigSample) {
        if self.error.is_some() {
            return;
        }
        self.row.clear();
        for v in [s.t, s.x, s.v, s.force]
            .iter()
            .chain(&s.states)
            .chain(&s.diagnostics)
        {
            self.row.push(format!("{v:e}"));
        }
        if let Err(e) = self.out.write_record(&self.row) {
            self.error = Some(e.into());
        }
    }

    /// Flushes the rows and renames the file over its target, or reports the first error.
    pub fn finish(mut self) -> Result<()> {
        let fail = |e: std::io::Error| Error::io("write the time series", &self.path, e);
        if let Some(e) = self.error.take() {
            return Err(fail(e));
        }
        self.out.flush().map_err(&fail)?;
        drop(self.out);
        self.tmp.commit().map_err(&fail)?;
        Ok(())
    }
}

/// Force–displacement and force–velocity charts of labelled sample windows.
pub fn loop_charts(windows: &[(String, Vec<&RigSample>)]) -> Vec<Chart> {
    let fx = windows
        .iter()
        .map(|(label, w)| Series {
            label: label.clone(),
            points: w.iter().map(|s| (s.x * 1e3, s.force)).collect(),
            markers: false,
            color: None,
        })
        .collect();
    let fv = windows
        .iter()
        .map(|(label, w)| Series {
            label: label.clone(),
            points: w.iter().map(|s| (s.v, s.force)).collect(),
            markers: false,
            color: None,
        })
        .collect();
    vec![
        Chart {
            title: "Force–displacement".into(),
            x_label: "stroke x [mm] (+ extension)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: fx,
        },
        Chart {
            title: "Force–velocity".into(),
            x_label: "stroke velocity v [m/s] (+ rebound)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: fv,
        },
    ]
}
