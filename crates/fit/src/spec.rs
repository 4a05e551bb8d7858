//! The fit file format (`qcar fit FIT.json`): the starting damper, the free parameters with
//! their bounds, the dyno data and the solver settings. The types deserialise the file; the
//! JSON Schema (`qcar schema fit`) is derived from them.

use qcar_core::formats::files::Files;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use damper::{CANONICAL_NAMES, OrificeLaw};
use serde::{Deserialize, Serialize};

/// Default multi-start count: the starting damper and 7 points of a Latin hypercube.
pub const DEFAULT_STARTS: u32 = 8;
/// Default relative tolerance of the rig's integrator during a fit: tight, because the
/// Jacobian is a forward difference of the solves (`docs/fit.md`, *Method*).
pub const DEFAULT_FIT_RTOL: f64 = 1e-8;
/// Default number of warm-up cycles simulated before a sine run's record.
pub const DEFAULT_WARMUP_CYCLES: u32 = 2;
/// Default most samples of one run that enter the fit (evenly thinned beyond it).
pub const DEFAULT_MAX_POINTS: usize = 4000;
/// Most free parameters of a fit.
pub const MAX_FREE: usize = 12;
/// Longest replayed run [s].
pub const MAX_REPLAY_S: f64 = 600.0;
/// Most multi-starts of a fit.
pub const MAX_STARTS: u32 = 1000;
/// Most data sets (runs and peak tables) of a fit.
pub const MAX_DATA_SETS: usize = 200;
/// Most rows of a peak table.
pub const MAX_PEAK_ROWS: usize = 1000;
/// Most samples of a run that may enter the fit (`max_points_per_run`): bounds the
/// Jacobian, `(points × runs) × (free + 1)` numbers.
pub const MAX_POINTS_LIMIT: usize = 100_000;

/// A fit file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FitFile {
    /// Name of the fit: the stem of the fitted damper file (`<name>.json`); default `fit`.
    #[serde(default = "default_name")]
    pub name: String,
    /// The starting damper: a damper file of canonical twin-tube names, relative to the fit
    /// file (missing names take the paper's values); default the paper's damper. Parameters
    /// that are not free keep its values.
    #[serde(default)]
    pub start: Option<PathBuf>,
    /// The free parameters, each a canonical twin-tube name with bounds.
    pub free: Vec<FreeParam>,
    /// Dyno runs: time series of stroke and force.
    #[serde(default)]
    pub runs: Vec<RunSpec>,
    /// Peak force–velocity tables of sine tests.
    #[serde(default)]
    pub peak_tables: Vec<PeakTableSpec>,
    /// Number of starts of the least-squares solver: the starting damper, then points of a
    /// seeded Latin hypercube over the bounds (default 8, 1–1000).
    #[serde(default = "default_starts")]
    #[schemars(range(min = 1, max = MAX_STARTS))]
    pub starts: u32,
    /// Seed of the multi-start design (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The rig simulation of every run.
    #[serde(default)]
    pub solver: FitSolver,
}

fn default_name() -> String {
    "fit".into()
}
fn default_starts() -> u32 {
    DEFAULT_STARTS
}
fn default_seed() -> u64 {
    1
}

/// A free parameter and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeParam {
    /// Canonical twin-tube name (`docs/damper.md`), e.g. `a_max_ab`.
    pub name: String,
    /// Lower bound (SI, the parameter's unit).
    pub min: f64,
    /// Upper bound (SI), > `min`.
    pub max: f64,
    /// Scale the solver works in: `log` (default when `min` > 0: areas, pressures and µ
    /// span decades) or `linear`.
    #[serde(default)]
    pub scale: Option<Scale>,
}

/// Scale of a free parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// The parameter itself.
    Linear,
    /// Its natural logarithm (needs `min` > 0); the 95 % interval is then asymmetric.
    Log,
}

/// How a measured force relates to the model's force.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum GasForce {
    /// The dyno software subtracted the static gas force (the force at rest): compared with
    /// the model's force as it is, `F = (p_A − p0) A1 − (p_B − p0) A2` (eq. 2.1), which is
    /// zero at rest (default).
    #[default]
    Compensated,
    /// The raw load-cell force, with the gas force on the rod: compared with
    /// `F − (p0 − pa)(A2 − A1)` (the rod pushed out by the charge pressure is a compression
    /// force).
    Included,
}

/// How a run's stroke is re-simulated.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum StrokeMode {
    /// A sine test: the sine `x0 + a sin(2πft + φ)` fitted to the recorded stroke is
    /// imposed, after warm-up cycles, so every recorded sample is in the steady state and
    /// the stroke's measurement noise does not enter the velocity (default). Refused when
    /// the stroke is not a sine within 2 % of its amplitude.
    #[default]
    Sine,
    /// The recorded stroke is replayed as measured (PCHIP between samples) from rest at its
    /// first sample; the residuals start at `window_start_s` (default one stroke period in).
    Replay,
}

/// One dyno run: a CSV of `t [s], x [m], F [N]` (t from 0, increasing; x and F positive in
/// rebound, i.e. extension and tension).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Name of the run in the report and in `--holdout` (letters, digits, `_`, `-`, `.`).
    pub name: String,
    /// The CSV file, relative to the fit file.
    pub file: PathBuf,
    /// How the stroke is re-simulated (default `sine`).
    #[serde(default)]
    pub stroke: StrokeMode,
    /// Start of the residuals [s] of a `replay` run (default: one stroke period). A `sine`
    /// run uses every sample.
    #[serde(default)]
    #[schemars(range(min = 0.0, max = MAX_REPLAY_S))]
    pub window_start_s: Option<f64>,
    /// Relative weight of this run's residuals (default 1; weights are relative
    /// precisions, 1/σ).
    #[serde(default = "default_weight")]
    #[schemars(range(min = WEIGHT_RANGE.0, max = WEIGHT_RANGE.1))]
    pub weight: f64,
    /// Whether the force includes the gas force (default `compensated`).
    #[serde(default)]
    pub gas_force: GasForce,
}

/// A peak force–velocity table of sine tests at one stroke amplitude: a CSV of
/// `v [m/s], F_rebound [N], F_compression [N]` (peak velocity > 0, the largest rebound force
/// > 0 and the largest compression force < 0 over a steady cycle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PeakTableSpec {
    /// Name of the table in the report and in `--holdout`.
    pub name: String,
    /// The CSV file, relative to the fit file.
    pub file: PathBuf,
    /// Stroke amplitude of the sine tests [m] (half the stroke: 0.025 for a 50 mm stroke);
    /// each row's frequency is `v / (2π a)`.
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = 1.0))]
    pub amplitude_m: f64,
    /// Relative weight of this table's residuals (default 1).
    #[serde(default = "default_weight")]
    #[schemars(range(min = WEIGHT_RANGE.0, max = WEIGHT_RANGE.1))]
    pub weight: f64,
    /// Whether the forces include the gas force (default `compensated`).
    #[serde(default)]
    pub gas_force: GasForce,
}

fn default_weight() -> f64 {
    1.0
}

/// The rig simulation of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FitSolver {
    /// Relative tolerance of the integrator (default 1e-8, in (0, 1e-4]).
    #[serde(default = "default_rtol")]
    #[schemars(range(min = MIN_RTOL, max = 1e-4))]
    pub rtol: f64,
    /// Orifice law (default regularized, dp_t = 100 Pa).
    #[serde(default)]
    pub orifice_law: OrificeLaw,
    /// Cycles simulated before a sine run's record and before the analysed cycle of a
    /// peak-table row (default 2, 1–20).
    #[serde(default = "default_warmup")]
    #[schemars(range(min = 1, max = 20))]
    pub warmup_cycles: u32,
    /// Most samples of one run in the fit; a longer run is thinned evenly (default 4000,
    /// 10–100 000).
    #[serde(default = "default_max_points")]
    #[schemars(range(min = 10, max = MAX_POINTS_LIMIT))]
    pub max_points_per_run: usize,
}

impl Default for FitSolver {
    fn default() -> Self {
        Self {
            rtol: default_rtol(),
            orifice_law: OrificeLaw::default(),
            warmup_cycles: default_warmup(),
            max_points_per_run: default_max_points(),
        }
    }
}

fn default_rtol() -> f64 {
    DEFAULT_FIT_RTOL
}
fn default_warmup() -> u32 {
    DEFAULT_WARMUP_CYCLES
}
fn default_max_points() -> usize {
    DEFAULT_MAX_POINTS
}

impl FreeParam {
    /// The scale in use: the given one, else `log` for `min` > 0 and `linear` otherwise.
    pub fn scale(&self) -> Scale {
        self.scale.unwrap_or(if self.min > 0.0 {
            Scale::Log
        } else {
            Scale::Linear
        })
    }
}

/// Parses fit-file text, checking everything that does not need the data files.
pub fn parse(text: &str) -> Result<FitFile> {
    let value = qcar_core::formats::json::parse(text)
        .map_err(|e| qcar_core::Error::NotJson { cause: Box::new(e) })?;
    if !value.is_object() {
        return Err(Error::Message(format!(
            "a fit file must be a JSON object of named fields (`free`, `runs`, …), found {}",
            qcar_core::formats::json_path::kind(&value)
        )));
    }
    let file: FitFile = serde_path_to_error::deserialize(&value).map_err(|e| {
        let path = e.path().to_string();
        qcar_core::Error::from(e.into_inner()).at(path)
    })?;
    file.validate()?;
    Ok(file)
}

/// Reads a fit file through `files`; relative paths in it resolve against its folder.
pub fn load(files: &Files, path: &Path) -> Result<FitFile> {
    let text = qcar_core::formats::input::read_json_text(files, path, "fit file")?;
    parse(&text).map_err(|e| Error::InvalidFile {
        path: path.into(),
        cause: Box::new(e),
    })
}

/// A number as messages show it (exponent form when its decimal form would be long).
fn num(v: f64) -> String {
    damper::error::positive_value(v)
}

/// Lightest and heaviest weight of a data set: weights are relative precisions, and beyond
/// 1e±6 the squared residuals leave the range where their sum keeps its digits.
pub const WEIGHT_RANGE: (f64, f64) = (1e-6, 1e6);
/// Tightest `solver.rtol`: below it the integrator's steps underflow.
pub const MIN_RTOL: f64 = 1e-12;

impl FitFile {
    /// Checks the fields of the file (not the data files, read later).
    pub fn validate(&self) -> Result<()> {
        if !qcar_core::formats::file_name::is_plain_name(&self.name) {
            return Err(Error::field(
                "name",
                format!(
                    "{:?}: allowed are 1–64 letters, digits, `_`, `-`, `.` (not first)",
                    self.name
                ),
            ));
        }
        if self.name.eq_ignore_ascii_case("report") {
            return Err(Error::field(
                "name",
                format!(
                    "{:?}: the fitted damper file would be `report.json`, the report's own \
                 file: choose another name",
                    self.name
                ),
            ));
        }
        self.validate_free()?;
        self.validate_data()?;
        self.validate_settings()
    }

    /// The free parameters: names, bounds, starts, each once (δ1 and δ2 not both).
    fn validate_free(&self) -> Result<()> {
        if self.free.is_empty() {
            return Err(Error::field(
                "free",
                "no free parameter: name at least one canonical parameter to fit",
            ));
        }
        if self.free.len() > MAX_FREE {
            return Err(Error::field(
                "free",
                format!("{} free parameters: at most {MAX_FREE}", self.free.len()),
            ));
        }
        for (i, p) in self.free.iter().enumerate() {
            let at = format!("free[{i}]");
            if !CANONICAL_NAMES.contains(&p.name.as_str()) {
                return Err(Error::field(
                    format!("{at}.name"),
                    format!(
                        "unknown parameter `{}`; valid names are: {}",
                        p.name,
                        CANONICAL_NAMES.join(", ")
                    ),
                ));
            }
            if self.free[..i].iter().any(|q| q.name == p.name) {
                return Err(Error::field(
                    format!("{at}.name"),
                    format!("`{}` is free twice", p.name),
                ));
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
                return Err(Error::field(
                    at,
                    format!(
                        "bounds [{}, {}] of `{}`: allowed are finite min < max",
                        num(p.min),
                        num(p.max),
                        p.name
                    ),
                ));
            }
            // both bounds must be valid values of the parameter (alone, on the paper's damper)
            for (end, v) in [("min", p.min), ("max", p.max)] {
                let mut params = damper::TwinTubeParams::paper();
                params.set(&p.name, v);
                match p.name.as_str() {
                    "delta1" => params.delta2 = 1.0 - v,
                    "delta2" => params.delta1 = 1.0 - v,
                    "a1" => params.a2 = params.a2.max(2.0 * v),
                    "a2" => params.a1 = params.a1.min(0.5 * v),
                    _ => {}
                }
                if let Err(e) = params.validate()
                    && e.field == p.name
                {
                    return Err(Error::field(
                        format!("{at}.{end}"),
                        format!("{} is not a valid `{}`: {e}", num(v), p.name),
                    ));
                }
            }
            if p.scale() == Scale::Log && p.min <= 0.0 {
                return Err(Error::field(
                    format!("{at}.scale"),
                    format!(
                        "log scale needs min > 0 (`{}` has min = {})",
                        p.name,
                        num(p.min)
                    ),
                ));
            }
        }
        let names: Vec<&str> = self.free.iter().map(|p| p.name.as_str()).collect();
        if names.contains(&"delta1") && names.contains(&"delta2") {
            return Err(Error::field(
                "free",
                "`delta1` and `delta2` are both free, but delta1 + delta2 = 1: free \
                 one of them, the other follows",
            ));
        }
        Ok(())
    }

    /// The data: at least one sine run or peak table, at most `MAX_DATA_SETS`, each name
    /// once, each run's and table's fields.
    fn validate_data(&self) -> Result<()> {
        if self.runs.is_empty() && self.peak_tables.is_empty() {
            return Err(Error::Message(
                "no data: give `runs` (dyno time series) and/or `peak_tables`".into(),
            ));
        }
        let n_sets = self.runs.len() + self.peak_tables.len();
        if n_sets > MAX_DATA_SETS {
            return Err(Error::Message(format!(
                "{n_sets} data sets (runs and peak tables): at most {MAX_DATA_SETS}"
            )));
        }
        let set_names: Vec<(&str, String)> = self
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.name.as_str(), format!("runs[{i}]")))
            .chain(
                self.peak_tables
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (t.name.as_str(), format!("peak_tables[{i}]"))),
            )
            .collect();
        for (k, (name, at)) in set_names.iter().enumerate() {
            if !qcar_core::formats::file_name::is_plain_name(name) {
                return Err(Error::field(
                    format!("{at}.name"),
                    format!(
                        "{name:?}: allowed are 1–64 letters, digits, `_`, `-`, `.` \
                     (not first)"
                    ),
                ));
            }
            // names differing only in case would share their plot files on macOS and Windows
            let key = name.to_ascii_lowercase();
            if let Some((other, first)) = set_names[..k]
                .iter()
                .find(|(n, _)| n.to_ascii_lowercase() == key)
            {
                return Err(Error::field(
                    format!("{at}.name"),
                    format!(
                        "`{name}` is also the name of `{first}` (`{other}`; names \
                     may not differ only in case: they name output files)"
                    ),
                ));
            }
        }
        for (i, r) in self.runs.iter().enumerate() {
            check_weight(&format!("runs[{i}].weight"), r.weight)?;
            if let Some(w) = r.window_start_s {
                if r.stroke == StrokeMode::Sine {
                    return Err(Error::field(
                        format!("runs[{i}].window_start_s"),
                        "a `sine` run uses every sample (its \
                         warm-up is simulated before the record); set `\"stroke\": \"replay\"` \
                         to replay the stroke with a window",
                    ));
                }
                if !(w.is_finite() && (0.0..=MAX_REPLAY_S).contains(&w)) {
                    return Err(Error::field(
                        format!("runs[{i}].window_start_s"),
                        format!(
                            "{}: allowed is a time from 0 to {} s (the longest replayed record)",
                            num(w),
                            MAX_REPLAY_S
                        ),
                    ));
                }
            }
        }
        for (i, t) in self.peak_tables.iter().enumerate() {
            check_weight(&format!("peak_tables[{i}].weight"), t.weight)?;
            if !(t.amplitude_m.is_finite() && t.amplitude_m > 0.0 && t.amplitude_m <= 1.0) {
                return Err(Error::field(
                    format!("peak_tables[{i}].amplitude_m"),
                    format!(
                        "{}: allowed is an amplitude > 0 and at most 1 m [m]",
                        num(t.amplitude_m)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The multi-start count and the solver's settings (rtol, the orifice law's transition,
    /// the warm-up cycles, the points per run).
    fn validate_settings(&self) -> Result<()> {
        if !(1..=MAX_STARTS).contains(&self.starts) {
            return Err(Error::field(
                "starts",
                format!("{}: allowed is 1–{MAX_STARTS}", self.starts),
            ));
        }
        let s = &self.solver;
        if !(s.rtol.is_finite() && (MIN_RTOL..=1e-4).contains(&s.rtol)) {
            return Err(Error::field(
                "solver.rtol",
                format!(
                    "{}: allowed is [{MIN_RTOL:e}, 1e-4] (the Jacobian is a finite \
                 difference of the solves; tighter, the integrator's steps underflow)",
                    num(s.rtol)
                ),
            ));
        }
        let (lo, hi) = damper::model::orifice::DP_T_PA;
        if let OrificeLaw::Regularized { dp_t } = s.orifice_law
            && !(dp_t.is_finite() && (lo..=hi).contains(&dp_t))
        {
            return Err(Error::field(
                "solver.orifice_law.dp_t",
                format!(
                    "{}: allowed is a laminar transition pressure from {lo} Pa to {hi:e} Pa \
                     (as a scenario's)",
                    num(dp_t)
                ),
            ));
        }
        if !(1..=20).contains(&s.warmup_cycles) {
            return Err(Error::field(
                "solver.warmup_cycles",
                format!("{}: allowed is 1–20", s.warmup_cycles),
            ));
        }
        if !(10..=MAX_POINTS_LIMIT).contains(&s.max_points_per_run) {
            return Err(Error::field(
                "solver.max_points_per_run",
                format!("{}: allowed is 10–{MAX_POINTS_LIMIT}", s.max_points_per_run),
            ));
        }
        Ok(())
    }

    /// The names of every data set, runs first.
    pub fn data_names(&self) -> Vec<&str> {
        self.runs
            .iter()
            .map(|r| r.name.as_str())
            .chain(self.peak_tables.iter().map(|t| t.name.as_str()))
            .collect()
    }
}

fn check_weight(at: &str, w: f64) -> Result<()> {
    let (lo, hi) = WEIGHT_RANGE;
    if !(w.is_finite() && (lo..=hi).contains(&w)) {
        return Err(Error::field(
            at,
            format!("{}: allowed is a weight in [{lo:e}, {hi:e}]", num(w)),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
        "free": [{"name": "a_max_ab", "min": 1e-6, "max": 1e-4}],
        "runs": [{"name": "v05", "file": "v05.csv"}]
    }"#;

    #[test]
    fn a_minimal_file_takes_the_defaults() {
        let f = parse(GOOD).unwrap();
        assert_eq!(f.name, "fit");
        assert_eq!(f.starts, DEFAULT_STARTS);
        assert_eq!(f.solver.rtol, DEFAULT_FIT_RTOL);
        assert_eq!(f.free[0].scale(), Scale::Log);
        assert_eq!(f.runs[0].stroke, StrokeMode::Sine);
        assert_eq!(f.runs[0].gas_force, GasForce::Compensated);
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                r#""free": [{"name": "a_max_xy", "min": 1, "max": 2}]"#,
                "free[0].name",
            ),
            (
                r#""free": [{"name": "pk", "min": 2, "max": 1}]"#,
                "bounds [2, 1]",
            ),
            (
                r#""free": [{"name": "pk", "min": 0, "max": 1e6, "scale": "log"}]"#,
                "min > 0",
            ),
            (
                r#""free": [{"name": "delta1", "min": 0, "max": 1}, {"name": "delta2", "min": 0, "max": 1}]"#,
                "both free",
            ),
            (r#""free": []"#, "no free parameter"),
            (
                r#""free": [{"name": "pk", "min": 0, "max": 1e6, "typo": 1}]"#,
                "unknown field `typo`",
            ),
        ];
        for (free, want) in cases {
            let text = format!(r#"{{{free}, "runs": [{{"name": "a", "file": "a.csv"}}]}}"#);
            let e = format!("{:#}", parse(&text).unwrap_err());
            assert!(e.contains(want), "{free}: {e}");
        }
        // bounds outside the parameter's own range
        let text = r#"{"free": [{"name": "delta1", "min": -0.5, "max": 1.5}], "runs": [{"name": "a", "file": "a.csv"}]}"#;
        let e = format!("{:#}", parse(text).unwrap_err());
        assert!(e.contains("free[0].min") && e.contains("delta1"), "{e}");
        // a JSON array is not a fit file (serde would read a struct from one)
        let e = format!("{:#}", parse("[\"fit\", null, []]").unwrap_err());
        assert!(e.contains("JSON object"), "{e}");
        let free = r#""free": [{"name": "pk", "min": 0, "max": 1e6}]"#;
        let cases = [
            (r#""runs": []"#, "no data"),
            (
                r#""runs": [{"name": "a", "file": "a.csv"}, {"name": "a", "file": "b.csv"}]"#,
                "runs[1].name",
            ),
            (
                r#""runs": [{"name": "../x", "file": "a.csv"}]"#,
                "runs[0].name",
            ),
            (
                r#""runs": [{"name": "a", "file": "a.csv", "weight": 0}]"#,
                "runs[0].weight",
            ),
            (
                r#""runs": [{"name": "a", "file": "a.csv", "window_start_s": 1}]"#,
                "replay",
            ),
            (
                r#""peak_tables": [{"name": "p", "file": "p.csv", "amplitude_m": -0.02}]"#,
                "amplitude_m",
            ),
            (
                r#""runs": [{"name": "a", "file": "a.csv"}], "starts": 0"#,
                "`starts`",
            ),
            (
                r#""runs": [{"name": "a", "file": "a.csv"}], "solver": {"rtol": 0.1}"#,
                "solver.rtol",
            ),
        ];
        for (data, want) in cases {
            let text = format!("{{{free}, {data}}}");
            let e = format!("{:#}", parse(&text).unwrap_err());
            assert!(e.contains(want), "{data}: {e}");
        }
    }
}
