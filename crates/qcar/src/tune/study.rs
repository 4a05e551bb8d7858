//! A study as it runs: the study file with every file it names read and checked — the base
//! damper, the references, the scenarios with their `set` and the study's vehicle applied —
//! and the two things built from it: a candidate's damper, and a generation's batch file
//! (the same text runs locally and on a cluster, so both give the same numbers).

use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result, refuse};
use serde_json::{Map, Value, json};

use super::damper::{Origin, StudyDamper};
use super::spec::{self, Goal, StudyFile, VariableMode};
use qcar_core::Env;
use qcar_core::formats::file_name::file_name;
use qcar_core::formats::files::Files;
use qcar_core::formats::json_path::set_path;
use qcar_core::metrics::keys::Metric;
use qcar_core::scenario::{DamperSpec, ScenarioFile};

use crate::batch::Case;

/// A damper file as read: the damper, typed and checked; the file's object in the canonical
/// form the outputs that write a damper file start from (a map's table read into it; a
/// twin-tube given as `{"model": "twin_tube", "params": …}` as its `params`); and its value
/// as a scenario's `damper` (the batch text and the digest hold it: the file's object, a
/// canonical twin-tube's under `params`).
type ReadDamper = (StudyDamper, Map<String, Value>, Value);

/// Reads a damper file through `files` ([`ReadDamper`]).
fn read_damper(files: &Files, path: &Path, at: &str, index: usize) -> Result<ReadDamper> {
    let text = qcar_core::formats::input::read_json_text(files, path, "damper file")
        .at(|| at.to_string())?;
    let value = qcar_core::formats::json::parse(&text)
        .map_err(|e| qcar_core::Error::FileNotJson {
            what: "damper file".into(),
            path: path.to_path_buf(),
            cause: Box::new(e),
        })
        .at(|| at.to_string())?;
    let Value::Object(map) = value else {
        refuse!(
            "at `{at}`: damper file {} must hold a JSON object (canonical twin-tube names, or \
             {{\"model\": \"linear\", \"c_n_s_m\": …}})",
            path.display()
        );
    };
    // a twin-tube's fields are under `params` in a file that names its model (a canonical
    // file is checked by its names above, before the typed check below)
    let names_model = map.contains_key("model");
    let (spec, map, value) = match map.get("model") {
        None => {
            let params = spec::twin_tube_of(&map)
                .in_file("damper file", path)
                .at(|| at.to_string())?;
            let value = json!({"model": "twin_tube", "params": Value::Object(map.clone())});
            (DamperSpec::TwinTube { params }, map, value)
        }
        Some(_) => {
            // the scenario format checks it
            let spec: DamperSpec = serde_json::from_value(Value::Object(map.clone()))
                .in_file("damper file", path)
                .at(|| at.to_string())?;
            // a map's CSV (relative to the damper file) read into its table: the candidates'
            // dampers are written into other folders' scenarios
            let mut spec = spec;
            let dir = path.parent().unwrap_or(Path::new("."));
            qcar_core::scenario::resolve_map(files, &mut spec, dir)
                .map_err(|e| qcar_core::Error::DamperFile {
                    path: path.to_path_buf(),
                    cause: Box::new(e),
                })
                .at(|| at.to_string())?;
            let (form, value) = match (&spec, serde_json::to_value(&spec)?) {
                (DamperSpec::File { .. }, _) => refuse!(
                    "at `{at}`: damper file {} names another file: give the damper itself",
                    path.display()
                ),
                (DamperSpec::Map(_), Value::Object(m)) => (m.clone(), Value::Object(m)),
                // the canonical names, as a twin-tube damper file gives them; the file's own
                // object in the batch text and the digest
                (DamperSpec::TwinTube { .. }, _) => match map.get("params") {
                    Some(Value::Object(p)) => (p.clone(), Value::Object(map)),
                    _ => (Map::new(), Value::Object(map)),
                },
                _ => (map.clone(), Value::Object(map)),
            };
            (spec, form, value)
        }
    };
    let within = match spec {
        DamperSpec::TwinTube { .. } if names_model => Some("params"),
        _ => None,
    };
    let d = StudyDamper {
        spec,
        origin: Origin::File(index),
    };
    d.validate()
        .map_err(|e| match within {
            Some(w) => e.within(w),
            None => e,
        })
        .map_err(Error::from)
        .in_file("damper file", path)
        .at(|| at.to_string())?;
    Ok((d, map, value))
}

/// An objective or constraint resolved: its metric and scenario indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    /// Name (a column).
    pub name: String,
    /// The metric.
    pub metric: Metric,
    /// The scenarios it is taken over (indices into [`Study::scenarios`]).
    pub scenarios: Vec<usize>,
    /// How an objective combines them (a constraint holds on each).
    pub aggregate: spec::Aggregate,
}

/// A constraint resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// What it bounds.
    pub measure: Measure,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}

/// A study, loaded and checked.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file.
    pub file: StudyFile,
    /// Its folder (relative paths resolve against it).
    pub dir: PathBuf,
    /// The base tuning.
    pub base: StudyDamper,
    /// The reference tunings: `base` first, then the file's `references`.
    pub references: Vec<(String, StudyDamper)>,
    /// The damper files' objects as read (the base first, then the references): what the
    /// file form of a damper starts from ([`Study::file_form`]).
    damper_files: Vec<Map<String, Value>>,
    /// The same files' values as a scenario's `damper` ([`Study::scenario_value`]).
    damper_values: Vec<Value>,
    /// The runs of every tuning: each scenario at each load case ([`StudyFile::runs`]);
    /// `scenarios`, `typed` and the measures' indices follow this order.
    pub runs: Vec<spec::Run>,
    /// Each run's scenario JSON with its `set`, the vehicle and the load case's payload
    /// applied and no `damper`: the form a generation's batch file holds (`--ask`) and the
    /// digest hashes.
    pub scenarios: Vec<Value>,
    /// Each scenario parsed and validated with the base damper (its resolved file): the
    /// typed form a generation's cases are built from in this process ([`Study::cases`]).
    pub typed: Vec<ScenarioFile>,
    /// The objectives, with their goals.
    pub objectives: Vec<(Measure, Goal)>,
    /// The constraints: the cavitation limit first (twin-tube, unless allowed), then the
    /// file's.
    pub constraints: Vec<Bound>,
    /// Digest of everything that decides the study's numbers (not `optimiser.generations`,
    /// which `--resume` may raise, nor the `robustness` and `release` checks run after the
    /// optimisation): a checkpoint is continued only by the same study.
    pub digest: String,
}

/// A study's objectives with their goals, its constraints, and each objective's column name
/// with where in the file it comes from ([`Study::resolve`]).
type Measures = (Vec<(Measure, Goal)>, Vec<Bound>, Vec<(String, String)>);

/// The metrics defined only on the EUSAMA rig.
const EUSAMA_ONLY: &[Metric] = &[
    Metric::EusamaPercent,
    Metric::EusamaTyreForceMin,
    Metric::FrequencyAtMin,
    Metric::PhaseMin,
    Metric::FrequencyAtPhaseMin,
    Metric::BodyResonance,
    Metric::WheelResonance,
];

impl Study {
    /// Reads `path` and every file it names (through `env.files`), and checks each scenario
    /// with the base tuning.
    pub fn load(env: &Env, path: &Path) -> Result<Self> {
        let file = spec::load(&env.files, path)?;
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::resolve(env, file, &dir).in_file("study file", path)
    }

    /// Resolves a parsed study whose relative paths resolve against `dir`.
    pub fn resolve(env: &Env, file: StudyFile, dir: &Path) -> Result<Self> {
        let (base, base_file, base_value) =
            read_damper(&env.files, &dir.join(&file.base_damper), "base_damper", 0)?;
        let mut references = vec![("base".to_string(), base.clone())];
        let mut damper_files = vec![base_file];
        let mut damper_values = vec![base_value];
        for (i, r) in file.references.iter().enumerate() {
            let (d, map, value) = read_damper(
                &env.files,
                &dir.join(&r.damper),
                &format!("references[{i}].damper"),
                i + 1,
            )?;
            references.push((r.label.clone(), d));
            damper_files.push(map);
            damper_values.push(value);
        }
        Self::check_variables(&file, &base)?;
        let (scenarios, typed, eusama) = Self::resolve_runs(env, &file, dir, &base)?;
        let runs = file.runs();
        Self::check_release_runs(env, &file, dir, &typed, &runs)?;
        let (objectives, constraints, objective_names) =
            Self::resolve_measures(&file, &base, &runs, &eusama)?;
        Self::check_column_names(&file, objective_names, &constraints)?;
        let batch_cases = file.optimiser.population.max(references.len()) * scenarios.len();
        if batch_cases + references.len() * scenarios.len() > crate::batch::spec::MAX_CASES {
            refuse!(
                "at `optimiser.population`: {} candidates × {} scenarios is more cases than one \
                 batch may hold ({})",
                file.optimiser.population,
                scenarios.len(),
                crate::batch::spec::MAX_CASES
            );
        }
        let mut study = Self {
            file,
            dir: dir.to_path_buf(),
            base,
            references,
            damper_files,
            damper_values,
            runs,
            scenarios,
            typed,
            objectives,
            constraints,
            digest: String::new(),
        };
        study.digest = study.compute_digest();
        Ok(study)
    }

    /// Each scenario at each load case as a run: its JSON (the study's `vehicle`, the
    /// scenario's `set`, the payload, the name and `solver_rtol` applied, no damper), parsed
    /// and validated with the base tuning, and whether it is the EUSAMA rig.
    fn resolve_runs(
        env: &Env,
        file: &StudyFile,
        dir: &Path,
        base: &StudyDamper,
    ) -> Result<(Vec<Value>, Vec<ScenarioFile>, Vec<bool>)> {
        if !file.load_cases.is_empty()
            && file
                .vehicle
                .as_ref()
                .is_some_and(|v| v.get("payload_kg").is_some())
        {
            refuse!(
                "at `vehicle.payload_kg`: the study's `load_cases` set every scenario's payload: \
                 give the payloads in `load_cases` only"
            );
        }
        let mut scenarios = Vec::new();
        let mut typed = Vec::new();
        let mut eusama = Vec::new();
        for (i, s) in file.scenarios.iter().enumerate() {
            let at = format!("scenarios[{i}]");
            let mut value = match &s.scenario {
                Value::String(p) => {
                    let full = dir.join(p);
                    let text = qcar_core::formats::input::read_json_text(
                        &env.files,
                        &full,
                        "scenario file",
                    )
                    .at(|| format!("{at}.scenario"))?;
                    qcar_core::formats::json::parse(&text).map_err(|e| {
                        Error::NotJson {
                            path: full.clone(),
                            cause: Box::new(e.into()),
                        }
                        .at(format!("{at}.scenario"))
                    })?
                }
                v => v.clone(),
            };
            if !value.is_object() {
                refuse!("at `{at}.scenario`: a scenario must be a JSON object");
            }
            for (path, v) in &s.set {
                // the study's `vehicle` replaces the scenario's whole vehicle below, so a set
                // inside it would be lost without a word
                if file.vehicle.is_some() && (path == "vehicle" || path.starts_with("vehicle.")) {
                    refuse!(
                        "at `{at}.set.{path}`: the study's `vehicle` replaces every scenario's \
                         vehicle, so this set would be lost; set the field in the study's \
                         `vehicle`, or remove the study's `vehicle` and give each scenario its own"
                    );
                }
                set_path(&mut value, path, v.clone()).at(|| format!("{at}.set.{path}"))?;
            }
            if let Some(vehicle) = &file.vehicle {
                set_path(&mut value, "vehicle", vehicle.clone()).at(|| "vehicle".into())?;
            }
            let obj = value
                .as_object_mut()
                .ok_or_else(|| Error::refused(format!("at `{at}.scenario`: not an object")))?;
            obj.remove("damper");
            let loads: Vec<Option<&spec::LoadCase>> = if file.load_cases.is_empty() {
                vec![None]
            } else {
                if value.pointer("/vehicle/payload_kg").is_some() {
                    refuse!(
                        "at `{at}`: its vehicle has a `payload_kg`, and the study's `load_cases` \
                         set it: give the payloads in `load_cases` only"
                    );
                }
                file.load_cases.iter().map(Some).collect()
            };
            for load in loads {
                let mut value = value.clone();
                let label = match load {
                    None => s.label.clone(),
                    Some(l) => {
                        set_path(&mut value, "vehicle.payload_kg", Value::from(l.payload_kg))?;
                        format!("{}-{}", s.label, l.name)
                    }
                };
                if let Some(obj) = value.as_object_mut() {
                    obj.insert("name".into(), Value::from(label.clone()));
                }
                // the study's solver tolerance over the scenario's own (the batch text and
                // the typed cases both come from this value)
                if let Some(rtol) = file.solver_rtol {
                    set_path(&mut value, "solver.rtol", Value::from(rtol))?;
                }
                // the scenario must run with the base tuning (its own errors, named)
                let mut with_base = value.clone();
                set_path(&mut with_base, "damper", serde_json::to_value(&base.spec)?)?;
                let parsed = qcar_core::scenario::parse_value(env, with_base, dir)
                    .and_then(|sc| qcar_core::session::validate(&sc).map(|()| sc))
                    .map_err(|e| Error::WithBase {
                        at: at.clone(),
                        run: s.label.clone(),
                        load: load.map(|l| (l.name.clone(), l.payload_kg)),
                        cause: Box::new(e.into()),
                    })?;
                eusama.push(parsed.resolved.eusama.is_some());
                scenarios.push(value);
                typed.push(parsed.resolved);
            }
        }
        Ok((scenarios, typed, eusama))
    }

    /// The release check's runs of the road scenarios at the other speeds, each built and
    /// validated with the base tuning.
    fn check_release_runs(
        env: &Env,
        file: &StudyFile,
        dir: &Path,
        typed: &[ScenarioFile],
        runs: &[spec::Run],
    ) -> Result<()> {
        // the release check's runs at the other speeds must run too (with the base damper),
        // refused now rather than reported failed at the end of the study
        for (r, typed_run) in typed.iter().enumerate() {
            if typed_run.eusama.is_some() || typed_run.speed_m_s.is_none() {
                continue;
            }
            for (j, &f) in file.release.speed_factors.iter().enumerate() {
                let mut sc = typed_run.clone();
                sc.at_speed(f);
                qcar_core::scenario::Scenario::from_file(env, sc, dir)
                    .and_then(|s| qcar_core::session::validate(&s).map(|()| s))
                    .map_err(|e| Error::ReleaseRun {
                        index: j,
                        run: runs[r].label.clone(),
                        factor: f,
                        cause: Box::new(e.into()),
                    })?;
            }
        }
        Ok(())
    }

    /// The objectives (with `each` expanded) and the constraints (the cavitation limit first
    /// for a twin-tube), each on its runs; and each objective's column name with where it
    /// comes from.
    fn resolve_measures(
        file: &StudyFile,
        base: &StudyDamper,
        runs: &[spec::Run],
        eusama: &[bool],
    ) -> Result<Measures> {
        let measure = |at: &str,
                       name: String,
                       key: &str,
                       labels: Option<&[String]>,
                       loads: Option<&[String]>|
         -> Result<Measure> {
            let metric = spec::numeric_metric(&format!("{at}.metric"), key)?;
            let idx = file.run_indices(labels, loads);
            if EUSAMA_ONLY.contains(&metric)
                && let Some(&bad) = idx.iter().find(|&&k| !eusama[k])
            {
                refuse!(
                    "at `{at}`: `{key}` is a result of the EUSAMA rig, and scenario `{}` is a \
                     road: list the EUSAMA scenarios in `scenarios`",
                    file.scenarios[runs[bad].scenario].label
                );
            }
            if matches!(metric, Metric::PressureMin | Metric::PressureMax) && !base.is_twin_tube() {
                refuse!("at `{at}`: `{key}` needs a twin-tube damper (a chamber pressure)");
            }
            if matches!(
                metric,
                Metric::HubForceXMin | Metric::ContactsMax | Metric::PhysicsStep
            ) {
                refuse!("at `{at}`: `{key}` is a result of the obstacle path, not used in a study");
            }
            Ok(Measure {
                name,
                metric,
                scenarios: idx,
                aggregate: spec::Aggregate::Worst,
            })
        };
        let mut objectives = Vec::new();
        // each objective's column name and where it comes from (`each` makes several)
        let mut objective_names = Vec::new();
        for (i, o) in file.objectives.iter().enumerate() {
            let at = format!("objectives[{i}]");
            let mut m = measure(
                &at,
                o.name.clone(),
                &o.metric,
                o.scenarios.as_deref(),
                o.load_cases.as_deref(),
            )?;
            if o.aggregate == spec::Aggregate::Each {
                for &k in &m.scenarios {
                    let name = format!("{}_{}", o.name, runs[k].label);
                    spec::check_name(&format!("{at}.name (with `each`: {name})"), &name)?;
                    objective_names.push((name.to_ascii_lowercase(), at.clone()));
                    let one = Measure {
                        name,
                        metric: m.metric,
                        scenarios: vec![k],
                        aggregate: spec::Aggregate::Mean,
                    };
                    objectives.push((one, o.goal()));
                }
            } else {
                m.aggregate = o.aggregate;
                objective_names.push((o.name.to_ascii_lowercase(), at.clone()));
                objectives.push((m, o.goal()));
            }
        }
        if objectives.len() > spec::MAX_OBJECTIVES {
            refuse!(
                "at `objectives`: {} objectives once `each` gives one per scenario: at most {}",
                objectives.len(),
                spec::MAX_OBJECTIVES
            );
        }
        let mut constraints = Vec::new();
        if !file.cavitation_allowed && base.is_twin_tube() {
            constraints.push(Bound {
                measure: Measure {
                    name: format!(
                        "no cavitation (pressure_min_pa >= {})",
                        damper::CAVITATION_PA
                    ),
                    metric: Metric::PressureMin,
                    scenarios: (0..runs.len()).collect(),
                    aggregate: spec::Aggregate::Worst,
                },
                min: Some(damper::CAVITATION_PA),
                max: None,
            });
        }
        for (i, c) in file.constraints.iter().enumerate() {
            let at = format!("constraints[{i}]");
            constraints.push(Bound {
                measure: measure(
                    &at,
                    c.name(),
                    &c.metric,
                    c.scenarios.as_deref(),
                    c.load_cases.as_deref(),
                )?,
                min: c.min,
                max: c.max,
            });
        }
        Ok((objectives, constraints, objective_names))
    }

    /// Every column name of the tables once (variables, objectives, constraints), none of
    /// them a reserved column.
    fn check_column_names(
        file: &StudyFile,
        objective_names: Vec<(String, String)>,
        constraints: &[Bound],
    ) -> Result<()> {
        // every column name once: variables, objectives and constraints share the tables
        let mut names: Vec<(String, String)> = file
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.to_ascii_lowercase(), format!("variables[{i}]")))
            .chain(objective_names)
            .collect();
        let offset = constraints.len() - file.constraints.len();
        for (k, c) in constraints.iter().enumerate() {
            let at = if k < offset {
                "the cavitation constraint".to_string()
            } else {
                format!("constraints[{}]", k - offset)
            };
            names.push((c.measure.name.to_ascii_lowercase(), at));
        }
        const RESERVED: &[&str] = &[
            "id",
            "generation",
            "kind",
            "violation",
            "feasible",
            "pareto",
            "error",
        ];
        for (n, at) in &names {
            if RESERVED.contains(&n.as_str()) {
                refuse!(
                    "at `{at}`: the name `{n}` is a column of the tables already ({}): choose \
                     another",
                    RESERVED.join(", ")
                );
            }
        }
        for (k, (n, at)) in names.iter().enumerate() {
            if let Some((_, first)) = names[..k].iter().find(|(m, _)| m == n) {
                refuse!(
                    "at `{at}`: the name `{n}` is also the name of `{first}` (a column of the \
                     tables; names may not repeat, ignoring case): give each a distinct `name`"
                );
            }
        }
        Ok(())
    }

    /// Every variable's parameters must exist in the base damper, and the bounds give valid
    /// values there (a bound that is no valid value would fail half the candidates).
    fn check_variables(file: &StudyFile, base: &StudyDamper) -> Result<()> {
        for (i, v) in file.variables.iter().enumerate() {
            let at = format!("variables[{i}]");
            for (j, p) in v.params.iter().enumerate() {
                if base.is_twin_tube() {
                    if !spec::is_canonical(p) {
                        refuse!(
                            "at `{at}.params[{j}]`: unknown twin-tube parameter `{p}`; valid \
                             names are: {}",
                            damper::CANONICAL_NAMES.join(", ")
                        );
                    }
                } else {
                    let numbers: Vec<&str> = base.numbers().into_iter().map(|(n, _)| n).collect();
                    if !numbers.contains(&p.as_str()) {
                        refuse!(
                            "at `{at}.params[{j}]`: `{p}` is not a number of the base damper \
                             (a `{}` damper); its numbers are: {}",
                            base.spec.model_name(),
                            numbers.join(", ")
                        );
                    }
                }
            }
            for (end, x) in [("min", v.min), ("max", v.max)] {
                let mut d = base.clone();
                apply(base, &mut d, v, x);
                if let Err(e) = d.validate() {
                    refuse!(
                        "at `{at}.{end}`: {} gives no valid damper (with the other parameters \
                         at the base's values): {e:#}",
                        damper::error::positive_value(x)
                    );
                }
            }
        }
        Ok(())
    }

    /// Number of design variables.
    pub fn n_var(&self) -> usize {
        self.file.variables.len()
    }

    /// The variables' values at the point `x` of the unit cube (the base tuning's own values
    /// at its point, not their round trip through the logarithm).
    pub fn values_at(&self, x: &[f64]) -> Vec<f64> {
        if let Some(v) = self.base_values().filter(|_| self.is_base_point(x)) {
            return v;
        }
        self.file
            .variables
            .iter()
            .zip(x)
            .map(|(v, &u)| v.value_at(u))
            .collect()
    }

    /// The base tuning's values of the variables (a `value` variable reads its first
    /// parameter; a `scale` variable is 1).
    fn base_values(&self) -> Option<Vec<f64>> {
        self.file
            .variables
            .iter()
            .map(|v| match v.mode {
                VariableMode::Scale => Some(1.0),
                VariableMode::Value => self.base.value(&v.params[0]),
            })
            .collect()
    }

    /// The base tuning's point in the unit cube, if every variable's base value lies within
    /// its bounds and the base is that point (tied parameters equal).
    pub fn base_point(&self) -> Option<Vec<f64>> {
        let values = self.base_values()?;
        let tied = self.file.variables.iter().zip(&values).all(|(v, &x)| {
            v.mode == VariableMode::Scale || v.params.iter().all(|p| self.base.value(p) == Some(x))
        });
        if !tied {
            return None;
        }
        self.file
            .variables
            .iter()
            .zip(values)
            .map(|(v, x)| v.unit_of(x))
            .collect()
    }

    /// Whether `x` is the base tuning's point, bit for bit.
    fn is_base_point(&self, x: &[f64]) -> bool {
        self.base_point().is_some_and(|b| {
            b.len() == x.len() && b.iter().zip(x).all(|(p, q)| p.to_bits() == q.to_bits())
        })
    }

    /// The damper of the candidate at `x` (unit cube): the base damper with the variables'
    /// parameters set.
    pub fn damper_at(&self, x: &[f64]) -> StudyDamper {
        // the base point is the base tuning itself, not its round trip through the logarithm
        if self.is_base_point(x) {
            return self.base.clone();
        }
        self.damper_with_values(&self.values_at(x))
    }

    /// The damper with the variables at `values` (in their units, beyond their bounds if
    /// need be: the robustness check's production spread).
    pub fn damper_with_values(&self, values: &[f64]) -> StudyDamper {
        // `file_form` writes every variable's parameters
        debug_assert_eq!(values.len(), self.n_var(), "one value per variable");
        let mut d = StudyDamper {
            origin: Origin::Tuned,
            ..self.base.clone()
        };
        for (v, &value) in self.file.variables.iter().zip(values) {
            apply(&self.base, &mut d, v, value);
        }
        d
    }

    /// The damper file's object of `d` (the form `pareto.json` and the Pareto damper files
    /// hold): its file's as read, or for a candidate the base's with the value of each
    /// variable's parameters (a twin-tube's `delta1` with `delta2`).
    pub fn file_form(&self, d: &StudyDamper) -> Map<String, Value> {
        let i = match d.origin {
            Origin::File(i) => return self.damper_files[i].clone(),
            Origin::Tuned => 0,
        };
        let mut map = self.damper_files[i].clone();
        for v in &self.file.variables {
            for p in &v.params {
                let partner = match p.as_str() {
                    "delta1" if d.is_twin_tube() => Some("delta2"),
                    "delta2" if d.is_twin_tube() => Some("delta1"),
                    _ => None,
                };
                for name in std::iter::once(p.as_str()).chain(partner) {
                    map.insert(
                        name.to_string(),
                        Value::from(d.value(name).unwrap_or(f64::NAN)),
                    );
                }
            }
        }
        map
    }

    /// The scenario's `damper` value of `d` (the batch text and the digest hold it): a damper
    /// file's as the file gives it, a candidate's from its file form.
    fn scenario_value(&self, d: &StudyDamper) -> Value {
        if let Origin::File(i) = d.origin {
            return self.damper_values[i].clone();
        }
        let map = Value::Object(self.file_form(d));
        if d.is_twin_tube() {
            json!({"model": "twin_tube", "params": map})
        } else {
            map
        }
    }

    /// The batch name of generation `g`.
    pub fn batch_name(&self, g: u64) -> String {
        format!("{}-g{g:04}", self.file.name)
    }

    /// The description of generation `g`'s batch, with the digest `token` of the study and
    /// its candidates (`--tell` checks it).
    pub fn batch_description(&self, g: u64, token: &str) -> String {
        format!(
            "qcar tune study `{}`, generation {g} ({token}): every candidate damper on every \
             scenario of the study",
            self.file.name
        )
    }

    /// The batch file (JSON text) of generation `g`: every damper of `dampers` (label,
    /// damper) on every scenario, `cross` mode, the dampers varying slowest: case `k · S + s`
    /// is damper `k` on scenario `s`. Its `description` holds `token`, which `--tell` checks.
    pub fn batch_text(&self, g: u64, dampers: &[(String, StudyDamper)], token: &str) -> String {
        let damper_values: Vec<Value> = dampers
            .iter()
            .map(|(label, d)| json!({"label": label, "value": self.scenario_value(d)}))
            .collect();
        let scenario_values: Vec<Value> = self
            .runs
            .iter()
            .zip(&self.scenarios)
            .map(|(r, v)| json!({"label": r.label, "set": v}))
            .collect();
        let batch = json!({
            "name": self.batch_name(g),
            "description": self.batch_description(g, token),
            "base": {},
            "mode": "cross",
            "variants": [
                {"path": "damper", "values": damper_values},
                {"name": "scenario", "values": scenario_values},
            ],
        });
        serde_json::to_string_pretty(&batch).unwrap_or_default()
    }

    /// The cases of a generation, typed, for a run in this process: the same cases
    /// [`Study::batch_text`]'s batch expands to (names, labels, groups, parameters, case
    /// `k · S + s` damper `k` on scenario `s`), each scenario the study's typed one with the
    /// candidate's damper and the case's name — what the batch file's case parses to, without
    /// the text in between (a test runs both and compares the rows bit for bit).
    pub fn cases(&self, dampers: &[(String, StudyDamper)]) -> Vec<Case> {
        let mut cases = Vec::with_capacity(dampers.len() * self.typed.len());
        for (label, d) in dampers {
            for (s, file) in self.runs.iter().zip(&self.typed) {
                let name = file_name(&format!("{label}-{}", s.label));
                let scenario = Ok(ScenarioFile {
                    name: name.clone(),
                    damper: d.spec.clone(),
                    ..file.clone()
                });
                cases.push(Case {
                    index: cases.len(),
                    name,
                    label: format!("{label} / {}", s.label),
                    group: format!("scenario: {}", s.label),
                    variant: label.clone(),
                    params: vec![
                        ("damper".into(), label.clone()),
                        ("scenario".into(), s.label.clone()),
                    ],
                    scenario,
                    dir: self.dir.clone(),
                });
            }
        }
        cases
    }

    fn compute_digest(&self) -> String {
        let mut file = serde_json::to_value(&self.file).unwrap_or_default();
        if let Some(o) = file.get_mut("optimiser").and_then(Value::as_object_mut) {
            o.remove("generations");
        }
        // the checks after the optimisation do not decide its numbers: a resumed study may
        // change them
        if let Some(o) = file.as_object_mut() {
            o.remove("robustness");
            o.remove("release");
        }
        let refs: Vec<Value> = self
            .references
            .iter()
            .map(|(l, d)| json!([l, self.scenario_value(d)]))
            .collect();
        let all = json!({"file": file, "references": refs, "scenarios": self.scenarios});
        qcar_core::formats::digest::fnv1a64(&[all.to_string().as_bytes()])
    }
}

/// Sets variable `v`'s parameters to `value` in `d` (a `scale` variable multiplies `base`'s
/// values).
fn apply(base: &StudyDamper, d: &mut StudyDamper, v: &spec::Variable, value: f64) {
    for p in &v.params {
        let x = match v.mode {
            VariableMode::Value => value,
            VariableMode::Scale => base.value(p).unwrap_or(f64::NAN) * value,
        };
        // the names were checked against the base's when the study was read
        d.set(p, x);
    }
}
