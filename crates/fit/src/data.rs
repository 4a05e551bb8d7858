//! The dyno data of a fit, read and prepared for simulation: each run with the rig
//! excitation that reproduces its stroke and the points whose force enters the residuals;
//! each peak table with its rows.

use qcar_core::formats::files::Files;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use damper::rig::excitation::{Excitation, StrokeTable};

use crate::error::{Error, Result};
use crate::sine::{self, SineFit};
use crate::spec::{FitFile, GasForce, MAX_PEAK_ROWS, PeakTableSpec, RunSpec, StrokeMode};
use damper::model::map::{MAX_FORCE_N, MAX_SPEED_M_S};
use qcar_core::formats::table_csv;

/// Largest RMS deviation of a `sine` run's stroke from its fitted sine, as a fraction of
/// the amplitude.
pub const MAX_SINE_DEVIATION: f64 = 0.02;

/// Frequencies a sine run or a peak-table row may have [Hz] (a dyno's range, with margin).
pub const FREQUENCY_RANGE_HZ: (f64, f64) = (1e-3, 100.0);
/// Most stroke cycles of one run: every residual evaluation simulates them all.
pub const MAX_CYCLES: f64 = 200.0;

pub use crate::spec::MAX_REPLAY_S;

/// Columns of a dyno run, for messages.
const RUN_COLUMNS: &str = "time [s], stroke [m], force [N]";
/// Columns of a peak table, for messages.
const PEAK_COLUMNS: &str = "peak velocity [m/s], rebound force [N], compression force [N]";

/// A dyno run, ready to simulate.
#[derive(Debug, Clone)]
pub struct RunData {
    /// Name of the run.
    pub name: String,
    /// The CSV it came from.
    pub file: PathBuf,
    /// The stroke imposed on the rig.
    pub excitation: Excitation,
    /// Simulated time [s] (the warm-up and the record).
    pub duration: f64,
    /// Simulation time of each point [s] (record time + warm-up).
    pub sim_times: Vec<f64>,
    /// Record time of each point [s].
    pub t: Vec<f64>,
    /// Measured stroke of each point [m].
    pub x: Vec<f64>,
    /// Stroke velocity of each point [m/s], from the excitation.
    pub v: Vec<f64>,
    /// Measured force of each point [N], positive in rebound.
    pub force: Vec<f64>,
    /// Relative weight of the residuals.
    pub weight: f64,
    /// Whether the force includes the gas force.
    pub gas: GasForce,
    /// The sine of a `sine` run.
    pub sine: Option<SineFit>,
    /// Samples of the record in the window before thinning.
    pub window_samples: usize,
}

/// A peak table, ready to simulate.
#[derive(Debug, Clone)]
pub struct PeakData {
    /// Name of the table.
    pub name: String,
    /// The CSV it came from.
    pub file: PathBuf,
    /// Stroke amplitude of the tests [m].
    pub amplitude: f64,
    /// Rows `[v, F_rebound, F_compression]` [m/s, N, N].
    pub rows: Vec<[f64; 3]>,
    /// Relative weight of the residuals.
    pub weight: f64,
    /// Whether the forces include the gas force.
    pub gas: GasForce,
}

/// A data set of a fit.
#[derive(Debug, Clone)]
pub enum DataSet {
    /// A time series.
    Run(Box<RunData>),
    /// A peak table.
    Peaks(PeakData),
}

impl DataSet {
    /// Its name.
    pub fn name(&self) -> &str {
        match self {
            Self::Run(r) => &r.name,
            Self::Peaks(p) => &p.name,
        }
    }

    /// Number of residuals it gives.
    pub fn len(&self) -> usize {
        match self {
            Self::Run(r) => r.force.len(),
            Self::Peaks(p) => 2 * p.rows.len(),
        }
    }

    /// Whether it gives no residual.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The measured values, in residual order [N].
    pub fn measured(&self) -> Vec<f64> {
        match self {
            Self::Run(r) => r.force.clone(),
            Self::Peaks(p) => p.rows.iter().flat_map(|r| [r[1], r[2]]).collect(),
        }
    }

    /// Its relative weight.
    pub fn weight(&self) -> f64 {
        match self {
            Self::Run(r) => r.weight,
            Self::Peaks(p) => p.weight,
        }
    }
}

/// Reads every data set of `file` (paths relative to `dir`), in file order: runs, then
/// peak tables.
///
/// `stroke_limit` [m] is the starting damper's half-length `l` (`None` when `l` is free): a
/// run whose stroke reaches it is refused before anything else is read from it (a stroke
/// in mm, one sample beyond, would otherwise fail the sine fit with another message).
pub fn read_all(
    files: &Files,
    file: &FitFile,
    dir: &Path,
    stroke_limit: Option<f64>,
) -> Result<Vec<DataSet>> {
    let mut sets = Vec::new();
    for (i, r) in file.runs.iter().enumerate() {
        let run = read_run(
            files,
            r,
            dir,
            (file.solver.warmup_cycles, file.solver.max_points_per_run),
            stroke_limit,
        )
        .map_err(|e| Error::DataSet {
            field: format!("runs[{i}]"),
            name: r.name.clone(),
            cause: Box::new(e),
        })?;
        sets.push(DataSet::Run(Box::new(run)));
    }
    for (i, t) in file.peak_tables.iter().enumerate() {
        let table = read_peaks(files, t, dir).map_err(|e| Error::DataSet {
            field: format!("peak_tables[{i}]"),
            name: t.name.clone(),
            cause: Box::new(e),
        })?;
        sets.push(DataSet::Peaks(table));
    }
    Ok(sets)
}

/// Reads and prepares one dyno run.
pub fn read_run(
    files: &Files,
    spec: &RunSpec,
    dir: &Path,
    (warmup, max_points): (u32, usize),
    stroke_limit: Option<f64>,
) -> Result<RunData> {
    let path = dir.join(&spec.file);
    let rows = table_csv::read_rows::<3>(files, &path, "dyno run", RUN_COLUMNS)?;
    check_rows(&rows, &path)?;
    let t: Vec<f64> = rows.rows.iter().map(|r| r[0]).collect();
    let x: Vec<f64> = rows.rows.iter().map(|r| r[1]).collect();
    let f: Vec<f64> = rows.rows.iter().map(|r| r[2]).collect();
    check_signals(&x, &f, stroke_limit, &path)?;
    let end = t[t.len() - 1];
    let drive = match spec.stroke {
        StrokeMode::Sine => sine_drive(&t, &x, warmup, &path, |k| rows.line(k))?,
        StrokeMode::Replay => replay_drive(spec, &t, &x, &path)?,
    };
    let in_file = |message: String| Error::data(&path, None, message);
    let window_start = drive.window_start;
    let first = t.partition_point(|&ti| ti < window_start);
    let window_samples = t.len() - first;
    if window_samples < 8 {
        return Err(in_file(format!(
            "{window_samples} samples after the window start {window_start} s: at least 8"
        )));
    }
    let stride = window_samples.div_ceil(max_points);
    let keep: Vec<usize> = (first..t.len()).step_by(stride).collect();
    let sim_times: Vec<f64> = keep.iter().map(|&k| t[k] + drive.offset_time).collect();
    let v = sim_times
        .iter()
        .map(|&s| drive.excitation.at(s).1)
        .collect();
    Ok(RunData {
        name: spec.name.clone(),
        file: path,
        duration: end + drive.offset_time,
        sim_times,
        t: keep.iter().map(|&k| t[k]).collect(),
        x: keep.iter().map(|&k| x[k]).collect(),
        v,
        force: keep.iter().map(|&k| f[k]).collect(),
        excitation: drive.excitation,
        weight: spec.weight,
        gas: spec.gas_force,
        sine: drive.sine,
        window_samples,
    })
}

/// The rows of a dyno run: at least 16, finite, forces within [`MAX_FORCE_N`], times that
/// increase from 0.
fn check_rows(rows: &table_csv::Rows<3>, path: &Path) -> Result<()> {
    let at_row = |k: usize, message: String| Error::data(path, Some(rows.line(k)), message);
    if rows.rows.len() < 16 {
        return Err(Error::data(
            path,
            None,
            format!("{} samples: a dyno run needs at least 16", rows.rows.len()),
        ));
    }
    for (k, r) in rows.rows.iter().enumerate() {
        if let Some(c) = r.iter().position(|v| !v.is_finite()) {
            return Err(at_row(
                k,
                format!("column {} is not a finite number", c + 1),
            ));
        }
        if r[2].abs() > MAX_FORCE_N {
            return Err(at_row(
                k,
                format!(
                    "force {} N: allowed is |F| ≤ {MAX_FORCE_N:e} N (1 MN, far beyond a \
                     vehicle damper's kN: forces are in newtons)",
                    damper::error::positive_value(r[2])
                ),
            ));
        }
        if k > 0 && r[0] <= rows.rows[k - 1][0] {
            return Err(at_row(
                k,
                format!(
                    "time {} s does not increase (previous {} s)",
                    r[0],
                    rows.rows[k - 1][0]
                ),
            ));
        }
    }
    if rows.rows[0][0] != 0.0 {
        return Err(at_row(
            0,
            format!(
                "the first sample must be at t = 0, found {} s",
                rows.rows[0][0]
            ),
        ));
    }
    Ok(())
}

/// The stroke `x` [m] within the cylinder's half-length `stroke_limit` [m] (a stroke beyond
/// it is a unit error far more often than a real record) and a force `f` [N] that changes
/// (a constant force is no measurement of a damper: it gave "inf % of amplitude").
fn check_signals(x: &[f64], f: &[f64], stroke_limit: Option<f64>, path: &Path) -> Result<()> {
    let in_file = |message: String| Error::data(path, None, message);
    if let Some(l) = stroke_limit {
        let reach = x.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if reach >= l {
            return Err(in_file(format!(
                "the stroke reaches {} m, beyond the cylinder's half-length l = {l} m of the \
                 starting damper: strokes are in metres (is this one in mm?)",
                damper::error::positive_value(reach)
            )));
        }
    }
    let (fmin, fmax) = f
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if fmax - fmin <= 0.0 {
        return Err(in_file(format!(
            "the force is {} N in every sample: a dyno run needs the measured damper force \
             (column 3, N), which changes with the stroke",
            damper::error::positive_value(fmin)
        )));
    }
    Ok(())
}

/// How a run's stroke is simulated.
struct Drive {
    /// The stroke the rig drives.
    excitation: Excitation,
    /// Simulation time less record time [s] (a sine's warm-up cycles before t = 0).
    offset_time: f64,
    /// Where the fitted window starts [s of record time].
    window_start: f64,
    /// The sine fitted to the stroke (sine runs).
    sine: Option<SineFit>,
}

/// A sine run's drive: the best sine through the stroke (evenly sampled, within
/// [`MAX_SINE_DEVIATION`] of it, its frequency in [`FREQUENCY_RANGE_HZ`], at most
/// [`MAX_CYCLES`]), `warmup` whole cycles before t = 0 (the sine at simulation time τ is
/// the one of the record at τ − warmup/f), the window from the record's start. `line(k)`
/// is the file's line of sample `k`.
fn sine_drive(
    t: &[f64],
    x: &[f64],
    warmup: u32,
    path: &Path,
    line: impl Fn(usize) -> u64,
) -> Result<Drive> {
    let in_file = |message: String| Error::data(path, None, message);
    let end = t[t.len() - 1];
    // a gap in the record (lost samples) is said as such, not as "not a sine"
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    if let Some(k) = t.windows(2).position(|w| w[1] - w[0] > 5.0 * median) {
        return Err(Error::data(
            path,
            Some(line(k + 1)),
            format!(
                "a gap in the record: the time jumps from {} s to {} s, {:.0} times the usual \
                 step of {median:e} s; a sine run must be sampled evenly (fill the gap, cut \
                 the record before it, or set `\"stroke\": \"replay\"`)",
                t[k],
                t[k + 1],
                (t[k + 1] - t[k]) / median
            ),
        ));
    }
    let s = sine::fit(t, x).map_err(|e| Error::DataStroke {
        file: path.to_path_buf(),
        cause: Box::new(e),
    })?;
    if s.rms > MAX_SINE_DEVIATION * s.amplitude {
        return Err(in_file(format!(
            "the stroke is not a sine: it deviates from the best sine (a = {:.4} mm, f = \
             {:.5} Hz) by {:.4} mm RMS, {:.1} % of the amplitude (allowed {} %); set \
             `\"stroke\": \"replay\"` to replay it as measured",
            s.amplitude * 1e3,
            s.frequency,
            s.rms * 1e3,
            100.0 * s.rms / s.amplitude,
            100.0 * MAX_SINE_DEVIATION
        )));
    }
    let (flo, fhi) = FREQUENCY_RANGE_HZ;
    if !(flo..=fhi).contains(&s.frequency) {
        return Err(in_file(format!(
            "the stroke's frequency is {:e} Hz: allowed are {flo}–{fhi} Hz (check the time \
             column's unit: seconds)",
            s.frequency
        )));
    }
    if end * s.frequency > MAX_CYCLES {
        return Err(in_file(format!(
            "{:.0} stroke cycles: at most {MAX_CYCLES} per run (each evaluation of the fit \
             simulates them all; cut the record to its steady cycles)",
            end * s.frequency
        )));
    }
    Ok(Drive {
        excitation: Excitation::Harmonic {
            offset: s.offset,
            amplitude: s.amplitude,
            frequency: s.frequency,
            phase: s.phase,
        },
        offset_time: f64::from(warmup) / s.frequency,
        window_start: 0.0,
        sine: Some(s),
    })
}

/// A replayed run's drive: the stroke as measured (at most [`MAX_REPLAY_S`]), the window
/// from `window_start_s` or the first stroke period.
fn replay_drive(spec: &RunSpec, t: &[f64], x: &[f64], path: &Path) -> Result<Drive> {
    let in_file = |message: String| Error::data(path, None, message);
    let end = t[t.len() - 1];
    let table = StrokeTable::new(&t.iter().copied().zip(x.iter().copied()).collect::<Vec<_>>())
        .map_err(|cause| Error::StrokeTable {
            file: path.to_path_buf(),
            cause,
        })?;
    let start = match spec.window_start_s {
        Some(w) => w,
        None => sine::crossing_period(t, x).ok_or_else(|| {
            in_file(
                "no stroke period found (the stroke crosses its mean fewer than three times): \
                 set `window_start_s`"
                    .into(),
            )
        })?,
    };
    if start >= end {
        return Err(in_file(format!(
            "the window starts at {start} s, after the record's end at {end} s"
        )));
    }
    if end > MAX_REPLAY_S {
        return Err(in_file(format!(
            "the record is {end} s long: a replayed run may be at most {} s (each evaluation \
             of the fit replays it all)",
            MAX_REPLAY_S
        )));
    }
    Ok(Drive {
        excitation: Excitation::Table(table),
        offset_time: 0.0,
        window_start: start,
        sine: None,
    })
}

/// Reads one peak table.
pub fn read_peaks(files: &Files, spec: &PeakTableSpec, dir: &Path) -> Result<PeakData> {
    let path = dir.join(&spec.file);
    let rows = table_csv::read_rows::<3>(files, &path, "peak table", PEAK_COLUMNS)?;
    if rows.rows.is_empty() {
        return Err(Error::data(&path, None, "no rows"));
    }
    if rows.rows.len() > MAX_PEAK_ROWS {
        return Err(Error::data(
            &path,
            None,
            format!("{} rows: at most {MAX_PEAK_ROWS}", rows.rows.len()),
        ));
    }
    for (k, r) in rows.rows.iter().enumerate() {
        let at = |message: String| Error::data(&path, Some(rows.line(k)), message);
        let [v, fr, fc] = *r;
        if !(v.is_finite() && v > 0.0) {
            return Err(at(format!(
                "peak velocity {v}: allowed is a velocity > 0 [m/s]"
            )));
        }
        if !(fr.is_finite() && fc.is_finite()) {
            return Err(at("the forces must be finite numbers".into()));
        }
        if fr.abs().max(fc.abs()) > MAX_FORCE_N || v > MAX_SPEED_M_S {
            return Err(at(format!(
                "peak velocity {} m/s, forces {} N and {} N: allowed are velocities up to \
                 {MAX_SPEED_M_S} m/s and |F| ≤ {MAX_FORCE_N:e} N (units: m/s and N)",
                damper::error::positive_value(v),
                damper::error::positive_value(fr),
                damper::error::positive_value(fc)
            )));
        }
        if !(fr > 0.0 && fc < 0.0) {
            return Err(at(format!(
                "rebound force {fr} N and compression force {fc} N: the rebound peak must be > \
                 0 and the compression peak < 0 (forces are positive in rebound)"
            )));
        }
        let f = v / (TAU * spec.amplitude_m);
        let (flo, fhi) = FREQUENCY_RANGE_HZ;
        if !(flo..=fhi).contains(&f) {
            return Err(at(format!(
                "peak velocity {v} m/s at amplitude {} m is a test at {f:.4} Hz: allowed are \
                 0.001–100 Hz",
                spec.amplitude_m
            )));
        }
    }
    Ok(PeakData {
        name: spec.name.clone(),
        file: path,
        amplitude: spec.amplitude_m,
        rows: rows.rows,
        weight: spec.weight,
        gas: spec.gas_force,
    })
}
