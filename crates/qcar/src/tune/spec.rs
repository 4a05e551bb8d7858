//! The study file format (`qcar tune STUDY.json`, `docs/tune.md`): the base tuning, the
//! design variables with their bounds, the vehicle, the scenarios with their weights, the
//! objectives, the constraints, the reference tunings and the optimiser's settings. The types
//! deserialise the file; the JSON Schema (`qcar schema tune`) is derived from them.

use qcar_core::formats::files::Files;
use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result, refuse};
use damper::{CANONICAL_NAMES, TwinTubeParams};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use qcar_core::metrics::keys::{Better, Metric};

mod validate;

/// Most design variables of a study.
pub const MAX_VARIABLES: usize = 16;
/// Most scenarios of a study.
pub const MAX_SCENARIOS: usize = 16;
/// Most objectives of a study (the hypervolume is exact, and its cost grows fast with the
/// number of objectives).
pub const MAX_OBJECTIVES: usize = 4;
/// Most constraints of a study.
pub const MAX_CONSTRAINTS: usize = 32;
/// Most reference tunings of a study.
pub const MAX_REFERENCES: usize = 8;
/// Most simulations of a whole study (candidates × scenarios over all generations, with the
/// references): checked before anything runs, so a study's memory and its checkpoint (one
/// row of about 0.7 kB per evaluation, rewritten after each generation) are bounded.
pub const MAX_SIMULATIONS: u64 = 200_000;
/// Largest population: the non-dominated sort of parents and children keeps, for each, the
/// ones it dominates (up to (2N)² / 2 indices, 64 MB at N = 2000).
pub const MAX_POPULATION: usize = 2_000;
/// Most generations.
pub const MAX_GENERATIONS: u32 = 10_000;

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Name of the study: the default output folder `out/<name>` and the prefix of its
    /// generations' batch names. 1–64 letters, digits, `_`, `-`, `.` (not first).
    pub name: String,
    /// Free text, copied into `summary.md`.
    #[serde(default)]
    pub description: String,
    /// The base tuning: a damper file relative to the study file (an object of canonical
    /// twin-tube names over the paper's values, or a damper of another model such as
    /// `{"model": "linear", "c_n_s_m": 1500}`). Every parameter that no variable sets keeps
    /// its value.
    pub base_damper: PathBuf,
    /// A scenario `vehicle` object set into every scenario (e.g. `{"preset": "golden_car"}`);
    /// absent: each scenario keeps its own vehicle.
    #[serde(default)]
    pub vehicle: Option<Value>,
    /// The design variables.
    pub variables: Vec<Variable>,
    /// The scenarios the tuning is judged on.
    pub scenarios: Vec<StudyScenario>,
    /// Load cases (e.g. driver only and fully laden): every scenario is evaluated at each,
    /// its vehicle's `payload_kg` set to the case's (`docs/vehicle.md`, "Load cases and ride
    /// height"), as the run `<scenario>-<load case>`. Absent: each scenario runs once, at
    /// its own vehicle's load.
    #[serde(default)]
    pub load_cases: Vec<LoadCase>,
    /// The objectives (1 to 4), each a metric combined over scenarios.
    pub objectives: Vec<Objective>,
    /// The constraints a tuning must meet to count as feasible.
    #[serde(default)]
    pub constraints: Vec<Constraint>,
    /// Whether a chamber pressure below the cavitation limit (`damper::CAVITATION_PA`,
    /// 0.1 bar absolute, where the model stops being valid) is allowed. Default `false`: a
    /// constraint on every scenario's lowest chamber pressure of a twin-tube damper.
    #[serde(default)]
    pub cavitation_allowed: bool,
    /// Other damper files evaluated the same way as reference points of the front plot and
    /// the summary (e.g. the shipped `hard` and `soft`); the base tuning is always one.
    #[serde(default)]
    pub references: Vec<Reference>,
    /// The optimiser (NSGA-II).
    #[serde(default)]
    pub optimiser: OptimiserSpec,
    /// The robustness check of the recommended tunings (the knee and the best in each
    /// objective) against a production spread of their variables.
    #[serde(default)]
    pub robustness: Robustness,
    /// The release check of the chosen tuning against the references at other speeds.
    #[serde(default)]
    pub release: Release,
    /// The solver's relative tolerance for every run of the study — the search, the
    /// sensitivities, the robustness bands and the release check — in place of each
    /// scenario's own `solver.rtol` (absent: each scenario's own; the shipped scenarios use
    /// 1e-6). A looser one makes the study faster; the study then proves its numbers: the
    /// knee and the best tuning in each objective are run again at
    /// [`super::accuracy::REFERENCE_RTOL`], and `accuracy.json` and `summary.md` give how far
    /// the study's objectives and constraint values are from those (`docs/tune.md`,
    /// "Accuracy"). 1e-10 to 1e-2.
    #[serde(default)]
    #[schemars(range(min = 1e-10, max = 1e-2))]
    pub solver_rtol: Option<f64>,
}

/// Most speed factors of the release check.
pub const MAX_SPEED_FACTORS: usize = 6;

/// The release check (`docs/tune.md`, "Release check"): the chosen tuning (the knee, else
/// the best in the first objective) and the references on every run of the study, each
/// road scenario also at these factors of its speed over the same distance, with the time
/// off the ground, the time on the bump stop, the deepest compression and the EUSAMA rating.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Release {
    /// Factors on each road scenario's speed [–] (default `[0.5, 1, 1.5]`; each in
    /// [0.1, 4], at most 6; an empty list turns the check off).
    #[serde(default = "default_speed_factors")]
    #[schemars(inner(range(min = 0.1, max = 4.0)))]
    pub speed_factors: Vec<f64>,
}

fn default_speed_factors() -> Vec<f64> {
    vec![0.5, 1.0, 1.5]
}

impl Default for Release {
    fn default() -> Self {
        Self {
            speed_factors: default_speed_factors(),
        }
    }
}

/// Most corners of the robustness check.
pub const MAX_CORNERS: u32 = 64;

/// The robustness check: every variable of a recommended tuning moved by ±`tolerance` of its
/// value, one at a time, and `corners` seeded corners (each variable at +`tolerance` or
/// −`tolerance`), beyond the variables' bounds if need be (a production spread does not
/// know them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Robustness {
    /// The relative spread of every variable [–] (default 0.05: ±5 %, a production spread
    /// of valve areas; 1e-4 to 0.5); 0 turns the check off.
    #[serde(default = "default_tolerance")]
    #[schemars(range(min = 0.0, max = 0.5))]
    pub tolerance: f64,
    /// Seeded corners besides the one-at-a-time points (default 8, at most 64).
    #[serde(default = "default_corners")]
    #[schemars(range(max = MAX_CORNERS))]
    pub corners: u32,
}

fn default_tolerance() -> f64 {
    0.05
}

fn default_corners() -> u32 {
    8
}

impl Default for Robustness {
    fn default() -> Self {
        Self {
            tolerance: default_tolerance(),
            corners: default_corners(),
        }
    }
}

/// A design variable: one number the optimiser chooses, setting one or more parameters of
/// the damper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// Name of the variable: a column of `evaluations.csv` and `pareto.csv`.
    pub name: String,
    /// The parameters it sets: canonical twin-tube names (`docs/damper.md`), or numeric
    /// fields of a base damper of another model (`c_n_s_m`). With `delta1` (or `delta2`),
    /// the other follows as `1 −` it.
    pub params: Vec<String>,
    /// `value` (default): every listed parameter is set to the variable (tied);
    /// `scale`: the variable is a factor on each parameter's base value (a group scaled
    /// together, e.g. a valve's maximum and constant areas).
    #[serde(default)]
    pub mode: VariableMode,
    /// Lower bound: the parameter's value [its SI unit], or the factor for `scale`.
    pub min: f64,
    /// Upper bound, > `min`.
    pub max: f64,
    /// Spacing the optimiser searches in: `log` (default when `min` > 0: areas and
    /// pressures span decades) or `linear`.
    #[serde(default)]
    pub spacing: Option<Spacing>,
}

/// How a variable sets its parameters.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum VariableMode {
    /// Each parameter is set to the variable.
    #[default]
    Value,
    /// Each parameter is its base value times the variable.
    Scale,
}

/// Spacing of a variable's search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    /// Uniform in the variable.
    Linear,
    /// Uniform in its logarithm (needs `min` > 0).
    Log,
}

impl Variable {
    /// The spacing in use: the given one, else `log` for `min` > 0, `linear` otherwise.
    pub fn spacing(&self) -> Spacing {
        self.spacing.unwrap_or(if self.min > 0.0 {
            Spacing::Log
        } else {
            Spacing::Linear
        })
    }

    /// The variable's value at `u` in [0, 1] of its range.
    pub fn value_at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let v = match self.spacing() {
            Spacing::Linear => self.min + u * (self.max - self.min),
            Spacing::Log => (self.min.ln() + u * (self.max.ln() - self.min.ln())).exp(),
        };
        // exp(ln) can leave the bounds by an ulp
        v.clamp(self.min, self.max)
    }

    /// Where `value` lies in [0, 1] of the range (`None` outside the bounds).
    pub fn unit_of(&self, value: f64) -> Option<f64> {
        if !(value >= self.min && value <= self.max) {
            return None;
        }
        Some(match self.spacing() {
            Spacing::Linear => (value - self.min) / (self.max - self.min),
            Spacing::Log => (value.ln() - self.min.ln()) / (self.max.ln() - self.min.ln()),
        })
    }
}

/// A scenario of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudyScenario {
    /// Label: a column of the results and the name of the scenario in objectives and
    /// constraints. 1–64 letters, digits, `_`, `-`, `.` (not first).
    pub label: String,
    /// A scenario file path relative to the study file, or an inline scenario object
    /// (`docs/scenarios.md`). Its `damper` is replaced by each candidate's.
    #[schemars(with = "Value")]
    pub scenario: Value,
    /// Values set at field paths of the scenario before it is parsed, as in a batch's
    /// `cases` (`{"duration_s": 5}`); `null` removes a field.
    #[serde(default)]
    #[schemars(with = "Map<String, Value>")]
    pub set: Map<String, Value>,
    /// Weight of the scenario in the objectives that combine it with others (default 1;
    /// an objective is the weighted mean over its scenarios).
    #[serde(default = "one")]
    #[schemars(range(min = 1e-6, max = 1e6))]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// Most load cases of a study.
pub const MAX_LOAD_CASES: usize = 4;

/// A load case of the study: the payload every scenario's vehicle carries in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadCase {
    /// Name (e.g. `driver`, `laden`): the suffix of the runs' labels and the name objectives
    /// and constraints select it by. 1–32 letters, digits, `_`, `-`, `.` (not first).
    pub name: String,
    /// Mass added to the corner's design load [kg] (`vehicle.payload_kg`; negative:
    /// lighter than the design load).
    #[schemars(range(min = -1e4, max = 1e4))]
    pub payload_kg: f64,
    /// Weight of the load case in the objectives that combine it with others (default 1;
    /// a run's weight is its scenario's times its load case's).
    #[serde(default = "one")]
    #[schemars(range(min = 1e-6, max = 1e6))]
    pub weight: f64,
}

/// An objective: a metric, combined over scenarios as their weighted mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// Name (e.g. `comfort`): a column of the outputs.
    pub name: String,
    /// A metric key of `qcar run` (`docs/scenarios.md`), e.g. `accel_wk_rms_m_s2`,
    /// `vdv_m_s1_75`, `tyre_load_rms_ratio`, `eusama_percent`, `travel_rms_m`.
    pub metric: String,
    /// `min` or `max`; default the metric's better direction (lower a_w, higher EUSAMA %).
    #[serde(default)]
    pub goal: Option<Goal>,
    /// The labels of the scenarios it is taken over (default all).
    #[serde(default)]
    pub scenarios: Option<Vec<String>>,
    /// The names of the load cases it is taken over (default all).
    #[serde(default)]
    pub load_cases: Option<Vec<String>>,
    /// How the scenarios' values combine: `mean` (default), their mean weighted by the
    /// scenarios' `weight`s; `worst`, the worst scenario's value (the largest for `min`, the
    /// smallest for `max`), which a release needs: a good mean hides a bad case; `each`, one
    /// objective per scenario (`<name>_<label>`). With load cases the runs are the scenarios
    /// at each load case (`<label>-<load case>`), and each run counts as a scenario here.
    #[serde(default)]
    pub aggregate: Aggregate,
}

/// How an objective combines the values of its scenarios.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// The mean weighted by the scenarios' `weight`s.
    #[default]
    Mean,
    /// The worst scenario's value: the largest for `min`, the smallest for `max`.
    Worst,
    /// One objective per scenario, named `<name>_<label>` (all of them count against the
    /// limit of 4 objectives): the trade-off between the scenarios on the front itself.
    Each,
}

/// Which way an objective is optimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// Lower is better.
    Min,
    /// Higher is better.
    Max,
}

/// A constraint: a metric bounded on every scenario it names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// Name (default `<metric> >= <min>` or `<= <max>`): a column of the outputs.
    #[serde(default)]
    pub name: Option<String>,
    /// A metric key of `qcar run`, e.g. `eusama_percent`, `phase_min_deg`, `bump_stop_s`,
    /// `travel_min_m`.
    pub metric: String,
    /// The metric must be at least this on each of the scenarios [the metric's unit].
    #[serde(default)]
    pub min: Option<f64>,
    /// The metric must be at most this on each of the scenarios.
    #[serde(default)]
    pub max: Option<f64>,
    /// The labels of the scenarios it applies to (default all).
    #[serde(default)]
    pub scenarios: Option<Vec<String>>,
    /// The names of the load cases it applies to (default all).
    #[serde(default)]
    pub load_cases: Option<Vec<String>>,
}

/// One run of every tuning: a scenario at a load case.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Label: the scenario's, with `-<load case>` when the study has load cases.
    pub label: String,
    /// Index of the scenario in the study's `scenarios`.
    pub scenario: usize,
    /// Index of the load case in the study's `load_cases`.
    pub load: Option<usize>,
    /// Weight in a `mean` objective: the scenario's times the load case's.
    pub weight: f64,
}

/// A reference tuning evaluated the same way as the candidates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Label in the plot and the summary.
    pub label: String,
    /// Its damper file, relative to the study file.
    pub damper: PathBuf,
}

/// The optimiser's settings: NSGA-II (Deb et al. 2002) with SBX crossover and polynomial
/// mutation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiserSpec {
    /// Candidates per generation (even, 4–2000; default 24).
    #[serde(default = "default_population")]
    #[schemars(range(min = 4, max = MAX_POPULATION))]
    pub population: usize,
    /// Generations after the initial one (default 10; 0 evaluates the initial design only).
    #[serde(default = "default_generations")]
    #[schemars(range(max = MAX_GENERATIONS))]
    pub generations: u32,
    /// Seed of every random choice (default 1): the same seed gives the same study for any
    /// thread count.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Probability that a pair of parents is crossed (default 0.9).
    #[serde(default = "default_crossover_probability")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub crossover_probability: f64,
    /// Distribution index of the SBX crossover (default 15; larger: children nearer their
    /// parents).
    #[serde(default = "default_crossover_eta")]
    #[schemars(range(min = 0.0, max = 1000.0))]
    pub crossover_eta: f64,
    /// Probability that a variable is mutated (default 1 / number of variables).
    #[serde(default)]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub mutation_probability: Option<f64>,
    /// Distribution index of the polynomial mutation (default 20).
    #[serde(default = "default_mutation_eta")]
    #[schemars(range(min = 0.0, max = 1000.0))]
    pub mutation_eta: f64,
}

impl Default for OptimiserSpec {
    fn default() -> Self {
        Self {
            population: default_population(),
            generations: default_generations(),
            seed: default_seed(),
            crossover_probability: default_crossover_probability(),
            crossover_eta: default_crossover_eta(),
            mutation_probability: None,
            mutation_eta: default_mutation_eta(),
        }
    }
}

fn default_population() -> usize {
    24
}
fn default_generations() -> u32 {
    10
}
fn default_seed() -> u64 {
    1
}
fn default_crossover_probability() -> f64 {
    0.9
}
fn default_crossover_eta() -> f64 {
    15.0
}
fn default_mutation_eta() -> f64 {
    20.0
}

/// A number as messages show it (exponent form when its decimal form would be long).
fn num(v: f64) -> String {
    damper::error::positive_value(v)
}

pub(crate) fn check_name(at: &str, name: &str) -> Result<()> {
    if !qcar_core::formats::file_name::is_plain_name(name) {
        refuse!("at `{at}`: {name:?}: allowed are 1–64 letters, digits, `_`, `-`, `.` (not first)");
    }
    Ok(())
}

/// Names in `names` must be unique, ignoring case (they name columns and files).
fn check_unique<'a>(what: &str, names: impl Iterator<Item = (String, &'a str)>) -> Result<()> {
    let mut seen: Vec<(String, String)> = Vec::new();
    for (at, name) in names {
        let key = name.to_ascii_lowercase();
        if let Some((first, _)) = seen.iter().find(|(_, k)| *k == key) {
            refuse!(
                "at `{at}`: {what} `{name}` is also the name at `{first}` (names may not differ only in case)"
            );
        }
        seen.push((at, key));
    }
    Ok(())
}

/// The metric named `key`, which must be a number (not a text such as a rating).
pub fn numeric_metric(at: &str, key: &str) -> Result<Metric> {
    let numeric: Vec<&str> = Metric::ALL
        .iter()
        .filter(|m| is_numeric(**m))
        .map(|m| m.key())
        .collect();
    match Metric::ALL.iter().find(|m| m.key() == key) {
        Some(m) if is_numeric(*m) => Ok(*m),
        Some(Metric::Steps | Metric::RhsEvals) => refuse!(
            "at `{at}`: `{key}` is a count of the integrator's work, not a property of the \
             tuning; metrics are: {}",
            numeric.join(", ")
        ),
        Some(_) => refuse!(
            "at `{at}`: `{key}` is a text, not a number; numeric metrics are: {}",
            numeric.join(", ")
        ),
        None => refuse!(
            "at `{at}`: unknown metric `{key}`; numeric metrics are: {}",
            numeric.join(", ")
        ),
    }
}

fn is_numeric(m: Metric) -> bool {
    !matches!(
        m,
        Metric::ComfortReaction
            | Metric::EusamaRating
            | Metric::PhaseRating
            | Metric::Warning
            | Metric::Steps
            | Metric::RhsEvals
    )
}

impl Objective {
    /// The goal in use: the given one, else the metric's better direction.
    pub fn goal(&self) -> Goal {
        self.goal.unwrap_or_else(
            || match Metric::ALL.iter().find(|m| m.key() == self.metric) {
                Some(m) if m.better() == Better::Higher => Goal::Max,
                _ => Goal::Min,
            },
        )
    }
}

impl Constraint {
    /// The name in use: the given one, else `<metric> >= <min>` / `<= <max>`.
    pub fn name(&self) -> String {
        if let Some(n) = &self.name {
            return n.clone();
        }
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("{} in [{lo}, {hi}]", self.metric),
            (Some(lo), None) => format!("{} >= {lo}", self.metric),
            (None, Some(hi)) => format!("{} <= {hi}", self.metric),
            (None, None) => self.metric.clone(),
        }
    }
}

/// Parses study text, checking everything that needs no other file.
pub fn parse(text: &str) -> Result<StudyFile> {
    let value = qcar_core::formats::json::parse(text)
        .map_err(|e| qcar_core::Error::NotJson { cause: Box::new(e) })?;
    if !value.is_object() {
        refuse!(
            "a study file must be a JSON object of named fields (`base_damper`, `variables`, \
             `scenarios`, `objectives`, …), found {}",
            qcar_core::formats::json_path::kind(&value)
        );
    }
    let file: StudyFile = serde_path_to_error::deserialize(&value).map_err(|e| {
        let path = e.path().to_string();
        Error::from(e.into_inner()).at(path)
    })?;
    file.validate()?;
    Ok(file)
}

/// Reads a study file through `files` (relative paths in it resolve against its folder).
pub fn load(files: &Files, path: &Path) -> Result<StudyFile> {
    let text = qcar_core::formats::input::read_json_text(files, path, "study file")?;
    parse(&text).in_file("study file", path)
}

impl StudyFile {
    /// Number of runs per tuning: every scenario at every load case (once without them).
    pub fn n_runs(&self) -> usize {
        self.scenarios.len() * self.load_cases.len().max(1)
    }

    /// The runs of every tuning, in order: scenario `i` at load case `j` is run
    /// `i · L + j` (`L` the number of load cases, 1 without them).
    pub fn runs(&self) -> Vec<Run> {
        let mut runs = Vec::with_capacity(self.n_runs());
        for (i, s) in self.scenarios.iter().enumerate() {
            if self.load_cases.is_empty() {
                runs.push(Run {
                    label: s.label.clone(),
                    scenario: i,
                    load: None,
                    weight: s.weight,
                });
            }
            for (j, l) in self.load_cases.iter().enumerate() {
                runs.push(Run {
                    label: format!("{}-{}", s.label, l.name),
                    scenario: i,
                    load: Some(j),
                    weight: s.weight * l.weight,
                });
            }
        }
        runs
    }

    /// The indices of the runs of the scenarios `labels` at the load cases `loads` (all for
    /// `None`), in the study's order.
    pub fn run_indices(&self, labels: Option<&[String]>, loads: Option<&[String]>) -> Vec<usize> {
        self.runs()
            .iter()
            .enumerate()
            .filter(|(_, r)| {
                labels.is_none_or(|l| l.contains(&self.scenarios[r.scenario].label))
                    && r.load.is_none_or(|j| {
                        loads.is_none_or(|names| names.contains(&self.load_cases[j].name))
                    })
            })
            .map(|(k, _)| k)
            .collect()
    }
}

/// Whether `name` is a canonical twin-tube parameter.
pub fn is_canonical(name: &str) -> bool {
    CANONICAL_NAMES.contains(&name)
}

/// The twin-tube parameters of a damper-file object of canonical names (missing: the
/// paper's values), validated.
pub fn twin_tube_of(map: &Map<String, Value>) -> Result<TwinTubeParams> {
    let params: TwinTubeParams = serde_json::from_value(Value::Object(map.clone()))?;
    params.validate()?;
    Ok(params)
}
