//! `qcar fit`: the twin-tube's parameters identified from damper dyno measurements.
//!
//! - [`spec`]: the fit file (starting damper, free parameters and bounds, data, solver).
//! - [`data`]: the dyno runs (`t, x, F`) and peak tables (`v, F_rebound, F_compression`),
//!   read and prepared for the rig ([`sine`] estimates a sine test's stroke).
//! - [`model`]: the rig simulation of every data set and the weighted residuals.
//! - [`solve`]: bounded Levenberg–Marquardt with a finite-difference Jacobian, multi-start.
//! - [`stats`]: standard errors, intervals and correlations from the Jacobian; residual
//!   diagnostics.
//! - [`report`]: the fitted damper file, `report.md`, `report.json` and the plots.
//! - [`Error`]: the one error type of the crate (the core's and the plots' errors as its
//!   variants).
//!
//! The method and its limits are in `docs/fit.md`.
//!
//! ```
//! use damper::{OrificeLaw, TwinTubeParams};
//! use qcar_fit::{sine, synth};
//!
//! // a synthetic dyno record of the paper's damper: 25 mm at 1.5 Hz, 2 kHz, 5 N of noise
//! let test = synth::SineTest {
//!     amplitude: 0.025, frequency: 1.5, phase: 0.3, lead_cycles: 2, cycles: 3.0,
//!     rate: 2000.0, noise_n: 5.0, noise_m: 0.0,
//! };
//! let run = synth::sine_run(&TwinTubeParams::paper(), OrificeLaw::default(), &test, 7)?;
//! let (t, x): (Vec<f64>, Vec<f64>) = run.iter().map(|r| (r[0], r[1])).unzip();
//! // the stroke's sine, as the fit reads it from a run's `t, x` columns
//! let s = sine::fit(&t, &x)?;
//! assert!((s.amplitude - 0.025).abs() < 1e-6 && (s.frequency - 1.5).abs() < 1e-6);
//! // rebound is positive: the largest force is in rebound, the smallest in compression
//! let f_max = run.iter().map(|r| r[2]).fold(f64::MIN, f64::max);
//! let f_min = run.iter().map(|r| r[2]).fold(f64::MAX, f64::min);
//! assert!(f_max > 0.0 && f_min < 0.0 && f_max > f_min.abs());
//! # Ok::<(), qcar_fit::Error>(())
//! ```

pub mod data;
mod error;
pub mod model;
pub mod report;
pub mod sine;
pub mod solve;
pub mod spec;
pub mod stats;
pub mod synth;

use qcar_core::Env;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use damper::{TwinTubeParams, unit_of};
use serde::Serialize;

use crate::data::DataSet;
pub use crate::error::{Error, Result};
use crate::model::{Model, cavitates};
use crate::solve::{StartOutcome, Transform};
use crate::spec::{FitFile, Scale};
use crate::stats::{STRONG_CORRELATION, Uncertainty};

/// Lag-1 autocorrelation of a data set's residuals above which its misfit is systematic.
pub const SYSTEMATIC_LAG1: f64 = 0.5;
/// Share of a sine run's residual variance explained by the stroke's phase above which its
/// misfit is systematic.
pub const SYSTEMATIC_PHASE: f64 = 0.5;
/// Largest residual over the RMS above which a data set is reported to have outliers.
pub const OUTLIER_RATIO: f64 = 8.0;

/// RMS residual, as a fraction of the data set's force amplitude, below which a fit is
/// good whatever the autocorrelation (solver noise is smooth too).
pub const GOOD_RMS_FRACTION: f64 = 0.005;

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamReport {
    /// Canonical name.
    pub name: String,
    /// Unit.
    pub unit: &'static str,
    /// Scale the fit worked in.
    pub scale: Scale,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Value of the starting damper.
    pub start: f64,
    /// Fitted value.
    pub value: f64,
    /// Standard error (linearised, delta method for a log scale; infinite: not determined).
    pub standard_error: f64,
    /// 95 % interval, lower end (the interval is in the parameter's scale).
    pub ci95_low: f64,
    /// 95 % interval, upper end.
    pub ci95_high: f64,
    /// Whether the value is at a bound (its interval is then not meaningful).
    pub at_bound: bool,
    /// Whether the data determine it: not when its 95 % interval is wider than its bounds,
    /// nor when most of its variance lies in a direction of the scaled `JᵀJ` whose eigenvalue
    /// is below 1e-8 of the largest and its standard error is above 10 % of its value (nor
    /// when it has no effect at all).
    pub determined: bool,
}

/// The fit of one data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetReport {
    /// Name.
    pub name: String,
    /// `run` or `peak_table`.
    pub kind: &'static str,
    /// `fit` or `holdout` (predicted, not fitted).
    pub role: &'static str,
    /// The data file.
    pub file: PathBuf,
    /// Residuals (points of a run; two per row of a table).
    pub points: usize,
    /// RMS residual [N] (unweighted).
    pub rms_n: f64,
    /// Largest absolute residual [N].
    pub max_abs_n: f64,
    /// Half the measured force range [N].
    pub force_amplitude_n: f64,
    /// RMS residual as a percentage of the force amplitude.
    pub rms_percent: f64,
    /// Lag-1 autocorrelation of the residuals (runs; noise ≈ 0, misfit ≈ 1).
    pub lag1_autocorrelation: Option<f64>,
    /// Share of the residuals' variance that repeats with the stroke's phase (sine runs:
    /// residuals binned by phase, beyond what noise alone would put in the bins; noise ≈ 0,
    /// a misfit of the loop's shape ≈ 1). Unlike the lag-1 autocorrelation it does not
    /// need dense sampling.
    pub phase_explained: Option<f64>,
    /// Largest absolute residual over the RMS: about 4 for Gaussian noise over a few
    /// thousand points; far more is an outlier.
    pub peak_to_rms: f64,
    /// Whether the misfit is systematic: above 0.5 % of the amplitude, and correlated from
    /// sample to sample (lag-1 > 0.5) or repeating with the stroke's phase (> 0.5).
    pub systematic_misfit: bool,
    /// Lowest chamber pressure of the fitted model on this data [Pa, absolute].
    pub p_min_pa: f64,
    /// Whether a chamber fell below the cavitation limit (10 kPa).
    pub cavitation: bool,
    /// The sine fitted to a `sine` run's stroke.
    pub sine: Option<SineReport>,
}

/// A sine run's stroke.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SineReport {
    /// Amplitude [m].
    pub amplitude_m: f64,
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// Mean position [m].
    pub offset_m: f64,
    /// Peak velocity `2π f a` [m/s].
    pub peak_velocity_m_s: f64,
    /// RMS deviation of the record from the sine [m].
    pub deviation_rms_m: f64,
}

/// One start of the solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartReport {
    /// Start values (SI, in the order of `parameters`).
    pub start: Vec<f64>,
    /// Final values.
    pub values: Vec<f64>,
    /// Sum of squared weighted residuals [N²].
    pub cost: f64,
    /// Residual evaluations.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub termination: String,
    /// A failed simulation that stopped it.
    pub error: Option<String>,
    /// Whether it reached the best minimum (every parameter within 1e-3 of its range, the
    /// cost within 1e-3 of the best or 1e-12 of the data's sum of squares).
    pub at_best: bool,
}

/// Everything `report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// qcar's version.
    pub tool_version: &'static str,
    /// Name of the fit.
    pub name: String,
    /// The fit file.
    pub fit_file: PathBuf,
    /// The fitted parameters.
    pub parameters: Vec<ParamReport>,
    /// Correlation matrix of the parameters (rows and columns in `parameters` order).
    pub correlation: Vec<Vec<f64>>,
    /// Pairs with |r| > 0.95: the data cannot tell them apart.
    pub strong_correlations: Vec<(String, String, f64)>,
    /// Condition number of the scaled `JᵀJ`.
    pub condition: f64,
    /// Residual standard deviation `s` [N] (weighted units).
    pub residual_sd_n: f64,
    /// Fitted residuals.
    pub residuals: usize,
    /// Degrees of freedom.
    pub dof: usize,
    /// Sum of squared weighted residuals at the optimum [N²].
    pub cost: f64,
    /// The data sets, fitted and held out.
    pub data: Vec<SetReport>,
    /// Every start.
    pub starts: Vec<StartReport>,
    /// Starts that reached the best minimum.
    pub starts_at_best: usize,
    /// One line: how good the fit is.
    pub verdict: String,
    /// Rig simulations run.
    pub simulations: u64,
    /// Wall time of the fit [s].
    pub wall_s: f64,
    /// Relative tolerance of the rig.
    pub rtol: f64,
    /// The fitted damper (every canonical parameter).
    pub damper: TwinTubeParams,
}

/// A finished fit: the report and what the plots need.
pub struct Fitted {
    /// The report.
    pub report: FitReport,
    /// Every data set with its role (true: held out) and its predictions at the optimum
    /// and at the start.
    pub sets: Vec<(DataSet, bool, model::Prediction)>,
}

/// Each name given to `--holdout` must be one of the fit file's data sets.
fn check_holdout(file: &FitFile, holdout: &[String]) -> Result<()> {
    let names = file.data_names();
    for h in holdout {
        if !names.contains(&h.as_str()) {
            return Err(Error::Holdout {
                name: h.clone(),
                available: names.iter().map(|n| n.to_string()).collect(),
            });
        }
    }
    Ok(())
}

/// Each start's outcome, marked `at_best` when it reached the best minimum: its parameters
/// agree with the best start's (`outcomes[best]`) to 1e-3 of their ranges (in the solver's
/// coordinates, `transforms`) and its cost exceeds the best by at most 1e-3 of it, or by
/// 1e-12 of the fitted data's own weighted sum of squares (noise-free data: both costs are
/// the solver's noise).
fn start_reports(
    outcomes: &[StartOutcome],
    best: usize,
    fit_sets: &[DataSet],
    transforms: &[Transform],
) -> Vec<StartReport> {
    let values = &outcomes[best].values;
    let data_ss: f64 = fit_sets
        .iter()
        .map(|s| {
            s.measured()
                .iter()
                .map(|v| (s.weight() * v).powi(2))
                .sum::<f64>()
        })
        .sum();
    let slack = 1e-3 * outcomes[best].cost + 1e-12 * data_ss;
    let at_best = |o: &StartOutcome| {
        o.cost.is_finite()
            && o.cost - outcomes[best].cost <= slack
            && o.values
                .iter()
                .zip(values)
                .zip(transforms)
                .all(|((a, b), tf)| (tf.q(*a) - tf.q(*b)).abs() <= 1e-3 * (tf.hi - tf.lo))
    };
    outcomes
        .iter()
        .map(|o| StartReport {
            start: o.start.clone(),
            values: o.values.clone(),
            cost: o.cost,
            evaluations: o.evaluations,
            termination: o.termination.clone(),
            error: o.error.clone(),
            at_best: at_best(o),
        })
        .collect()
}

/// Runs the fit of `file` (read from `path`) with the data sets named in `holdout` left out
/// of the fit and predicted; `progress(k, outcome)` is called as each start finishes. The
/// data files are read through `env.files`; `env.cancel` stops the fit (with no result).
pub fn fit(
    env: &Env,
    file: &FitFile,
    path: &Path,
    holdout: &[String],
    progress: impl Fn(usize, &StartOutcome) + Sync,
) -> Result<Fitted> {
    let started = Instant::now();
    check_holdout(file, holdout)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let base = start_damper(&env.files, file, path)?;
    let all = data::read_all(&env.files, file, dir, stroke_limit(file, &base))?;
    let (fit_sets, held): (Vec<DataSet>, Vec<DataSet>) = all
        .iter()
        .cloned()
        .partition(|s| !holdout.iter().any(|h| h == s.name()));
    if fit_sets.is_empty() {
        return Err(Error::Message(
            "--holdout leaves no data to fit: hold out fewer data sets".into(),
        ));
    }
    let m: usize = fit_sets.iter().map(DataSet::len).sum();
    let n = file.free.len();
    if m <= n {
        return Err(Error::Message(format!(
            "{m} residuals for {n} free parameters: the data must give more residuals than there are parameters"
        )));
    }
    let model = Model {
        base,
        free: file.free.clone(),
        law: file.solver.orifice_law,
        rtol: file.solver.rtol,
        warmup: file.solver.warmup_cycles,
        cancel: env.cancel.clone(),
        simulations: AtomicU64::new(0),
    };
    // the starting damper must be valid and simulate
    model
        .damper(&model.start())
        .map_err(|e| Error::StartingDamper { cause: Box::new(e) })?;
    let transforms: Vec<Transform> = file.free.iter().map(Transform::of).collect();
    let starts = solve::starts(
        &file.free,
        &transforms,
        &model.start(),
        file.starts,
        file.seed,
    )?;
    let solved = solve::multi_start(&model, &fit_sets, &transforms, &starts, progress);
    if env.cancel.is_cancelled() {
        return Err(qcar_core::Error::interrupted(
            &env.cancel,
            "during the fit; nothing was written (a fit stopped part-way has no result)",
        )
        .into());
    }
    let (outcomes, best) = solved?;
    let values = outcomes[best].values.clone();
    let r0 = model.residuals(&values, &fit_sets)?;
    let ssr: f64 = r0.iter().map(|v| v * v).sum();
    let jq = solve::jacobian_q_central(&model, &fit_sets, &transforms, &values, &r0)?;
    let unc = stats::uncertainty(&jq, ssr);
    let parameters = parameter_reports(file, &model, &transforms, &values, &unc);
    let strong_correlations = strong_pairs(&parameters, &unc);
    let start_reports = start_reports(&outcomes, best, &fit_sets, &transforms);
    let starts_at_best = start_reports.iter().filter(|s| s.at_best).count();
    // predictions at the optimum, of every set in file order
    let predictions = model.predict(&values, &all)?;
    let mut sets = Vec::new();
    let mut set_reports = Vec::new();
    for (set, pred) in all.into_iter().zip(predictions) {
        let held_out = held.iter().any(|h| h.name() == set.name());
        set_reports.push(set_report(&set, &pred, held_out));
        sets.push((set, held_out, pred));
    }
    let converged = outcomes[best].termination.starts_with("converged");
    let verdict = verdict(
        &set_reports,
        &parameters,
        &strong_correlations,
        starts_at_best,
        file.starts,
        converged,
    );
    let damper = model.params(&values);
    let report = FitReport {
        tool_version: env!("CARGO_PKG_VERSION"),
        name: file.name.clone(),
        fit_file: path.to_path_buf(),
        parameters,
        correlation: unc.correlation.clone(),
        strong_correlations,
        condition: unc.condition,
        residual_sd_n: unc.s2.sqrt(),
        residuals: m,
        dof: unc.dof,
        cost: ssr,
        data: set_reports,
        starts: start_reports,
        starts_at_best,
        verdict,
        simulations: model.simulations.load(Ordering::Relaxed),
        wall_s: started.elapsed().as_secs_f64(),
        rtol: file.solver.rtol,
        damper,
    };
    Ok(Fitted { report, sets })
}

fn parameter_reports(
    file: &FitFile,
    model: &Model,
    transforms: &[Transform],
    values: &[f64],
    unc: &Uncertainty,
) -> Vec<ParamReport> {
    let start = model.start();
    file.free
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let tf = &transforms[j];
            let q = tf.q(values[j]);
            let se_q = unc.se_q[j];
            let half = unc.t95 * se_q;
            let standard_error = if tf.log { values[j] * se_q } else { se_q };
            ParamReport {
                name: f.name.clone(),
                unit: unit_of(&f.name).unwrap_or("–"),
                scale: f.scale(),
                min: f.min,
                max: f.max,
                start: start[j],
                value: values[j],
                standard_error,
                ci95_low: tf.p(q - half),
                ci95_high: tf.p(q + half),
                at_bound: tf.at_bound(q),
                // most of its variance in a direction the data barely see, and a
                // relative standard error above 10 %
                // or a 95 % interval wider than the bounds themselves
                determined: se_q.is_finite()
                    && (unc.determined[j] || standard_error <= 0.1 * values[j].abs())
                    && 2.0 * half <= tf.hi - tf.lo,
            }
        })
        .collect()
}

fn strong_pairs(parameters: &[ParamReport], unc: &Uncertainty) -> Vec<(String, String, f64)> {
    let mut pairs = Vec::new();
    for i in 0..parameters.len() {
        for j in i + 1..parameters.len() {
            let r = unc.correlation[i][j];
            if r.abs() > STRONG_CORRELATION {
                pairs.push((parameters[i].name.clone(), parameters[j].name.clone(), r));
            }
        }
    }
    pairs
}

fn set_report(set: &DataSet, pred: &model::Prediction, held_out: bool) -> SetReport {
    let measured = set.measured();
    let r: Vec<f64> = pred
        .values
        .iter()
        .zip(&measured)
        .map(|(p, m)| p - m)
        .collect();
    let (lo, hi) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let amplitude = (hi - lo) / 2.0;
    let rms = stats::rms(&r);
    let (kind, lag1, sine, file) = match set {
        DataSet::Run(run) => (
            "run",
            Some(stats::lag1_autocorrelation(&r)),
            run.sine.map(|s| SineReport {
                amplitude_m: s.amplitude,
                frequency_hz: s.frequency,
                offset_m: s.offset,
                peak_velocity_m_s: std::f64::consts::TAU * s.frequency * s.amplitude,
                deviation_rms_m: s.rms,
            }),
            run.file.clone(),
        ),
        DataSet::Peaks(p) => ("peak_table", None, None, p.file.clone()),
    };
    let phase_explained = match set {
        DataSet::Run(run) => run
            .sine
            .map(|s| stats::phase_explained(&run.t, &r, s.frequency, s.phase)),
        DataSet::Peaks(_) => None,
    };
    // NaN (a constant measured force has no amplitude) counts as large
    let large = !matches!(
        rms.partial_cmp(&(GOOD_RMS_FRACTION * amplitude)),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    );
    let correlated = lag1.is_none_or(|l| l > SYSTEMATIC_LAG1)
        || phase_explained.is_some_and(|p| p > SYSTEMATIC_PHASE);
    let systematic = large && correlated;
    let max_abs = r.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
    SetReport {
        name: set.name().to_string(),
        kind,
        role: if held_out { "holdout" } else { "fit" },
        file,
        points: r.len(),
        rms_n: rms,
        max_abs_n: max_abs,
        force_amplitude_n: amplitude,
        rms_percent: 100.0 * rms / amplitude,
        lag1_autocorrelation: lag1,
        phase_explained,
        peak_to_rms: if rms > 0.0 { max_abs / rms } else { 0.0 },
        systematic_misfit: systematic,
        p_min_pa: pred.p_min,
        cavitation: cavitates(pred.p_min),
        sine,
    }
}

/// Fewest residual points of a run for its misfit statistics (the lag-1 autocorrelation, the
/// phase-binned share) to tell a systematic misfit from noise; below, a residual above
/// [`GOOD_RMS_FRACTION`] of the amplitude gets no verdict.
pub const MIN_POINTS_TO_JUDGE: usize = 200;

fn verdict(
    sets: &[SetReport],
    parameters: &[ParamReport],
    strong: &[(String, String, f64)],
    at_best: usize,
    starts: u32,
    converged: bool,
) -> String {
    let mut notes = Vec::new();
    if !converged {
        notes.push(
            "THE BEST START DID NOT CONVERGE (it stopped at the evaluation limit): the values \
             below are not a minimum"
                .to_string(),
        );
    }
    let misfit: Vec<&str> = sets
        .iter()
        .filter(|s| s.systematic_misfit && s.role == "fit")
        .map(|s| s.name.as_str())
        .collect();
    // a large residual in a run too short for the statistics to tell misfit from noise: no
    // verdict either way (10 points called a 7.8 % misfit noise)
    let unjudged: Vec<String> = sets
        .iter()
        .filter(|s| {
            s.role == "fit"
                && s.kind == "run"
                && !s.systematic_misfit
                && s.points < MIN_POINTS_TO_JUDGE
                && s.rms_n
                    .partial_cmp(&(GOOD_RMS_FRACTION * s.force_amplitude_n))
                    != Some(std::cmp::Ordering::Less)
                && s.rms_n != GOOD_RMS_FRACTION * s.force_amplitude_n
        })
        .map(|s| {
            format!(
                "{} ({} points, residual {:.2} % of amplitude)",
                s.name, s.points, s.rms_percent
            )
        })
        .collect();
    if !unjudged.is_empty() {
        notes.push(format!(
            "TOO FEW POINTS to tell misfit from noise in {}: the residual statistics need at \
             least {MIN_POINTS_TO_JUDGE} points per run (raise `solver.max_points_per_run`)",
            unjudged.join(", ")
        ));
    }
    if misfit.is_empty() {
        if unjudged.is_empty() {
            notes.push("the residuals look like noise (no systematic misfit)".to_string());
        }
    } else {
        notes.push(format!(
            "SYSTEMATIC MISFIT in {}: the model does not represent these data within their \
             noise, and the intervals (which assume it does) are too narrow",
            misfit.join(", ")
        ));
    }
    let outliers: Vec<String> = sets
        .iter()
        .filter(|s| s.peak_to_rms > OUTLIER_RATIO)
        .map(|s| format!("{} ({:.0}× its RMS)", s.name, s.peak_to_rms))
        .collect();
    if !outliers.is_empty() {
        notes.push(format!(
            "OUTLIERS: the largest residual is far beyond the rest in {}",
            outliers.join(", ")
        ));
    }
    let held: Vec<String> = sets
        .iter()
        .filter(|s| s.role == "holdout")
        .map(|s| format!("{} {:.2} %", s.name, s.rms_percent))
        .collect();
    if !held.is_empty() {
        notes.push(format!(
            "held-out prediction error (RMS of amplitude): {}",
            held.join(", ")
        ));
    }
    let undetermined: Vec<&str> = parameters
        .iter()
        .filter(|p| !p.determined)
        .map(|p| p.name.as_str())
        .collect();
    if !undetermined.is_empty() {
        notes.push(format!(
            "not determined by the data: {}",
            undetermined.join(", ")
        ));
    }
    if !strong.is_empty() {
        notes.push(format!(
            "{} pair(s) with |r| > {STRONG_CORRELATION}: the data cannot tell them apart",
            strong.len()
        ));
    }
    let bound: Vec<&str> = parameters
        .iter()
        .filter(|p| p.at_bound)
        .map(|p| p.name.as_str())
        .collect();
    if !bound.is_empty() {
        notes.push(format!("at a bound: {} (widen it?)", bound.join(", ")));
    }
    if sets.iter().any(|s| s.cavitation) {
        notes.push("the fitted damper cavitates on some data (a chamber below 10 kPa)".into());
    }
    if starts > 1 && at_best < 2 {
        notes.push(format!(
            "only {at_best} of {starts} starts reached the best minimum: run more starts"
        ));
    }
    notes.join("; ")
}

/// The fit's starting damper: the damper file `start` of the fit file at `path` names
/// (relative to it), or the paper's parameters; its error is the fit file's, at `start`
/// (`qcar fit` and `qcar check` read it alike).
pub fn start_damper(
    files: &qcar_core::formats::files::Files,
    file: &FitFile,
    path: &Path,
) -> Result<TwinTubeParams> {
    let dir = path.parent().unwrap_or(Path::new("."));
    match &file.start {
        Some(p) => qcar_core::formats::damper_file::resolve(files, Some(&dir.join(p)), &[])
            .map_err(|e| e.at("start").in_file("fit file", path).into()),
        None => Ok(TwinTubeParams::paper()),
    }
}

/// The stroke limit the data are checked against: the starting damper's half-length `l`,
/// unless `l` is free.
pub fn stroke_limit(file: &FitFile, start: &TwinTubeParams) -> Option<f64> {
    (!file.free.iter().any(|f| f.name == "l")).then_some(start.l)
}
