//! `qcar batch FILE`: many variants of one scenario, run in parallel and compared.
//!
//! A batch file names a base scenario and the values to set at field paths of its JSON
//! (`damper`, `speed_m_s`, `vehicle.bump_stop.clearance_m`, `road.sections[1].height_m`);
//! `null` removes a field. Each case is the base with its values set, then parsed and
//! validated like a scenario file, so its errors are the scenario's own. Cases run on all
//! cores (rayon); results are kept in case order and do not depend on the thread count. A
//! failing case is reported with its error and the others finish. `--shard I/N` runs every
//! N-th case from the I-th on (0-based) and `qcar merge` joins the shard files into the same
//! outputs as an unsharded run. The format and outputs are in `docs/batch.md`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::damper_input::kind;
use crate::mcap_sink::{McapSetup, McapSink};
use crate::output;
use crate::plot::{self, LabelledPoint, PointChart};
use crate::run_cmd::{Metrics, run_scenario, run_scenario_with};
use crate::scenario;

/// Arguments of `qcar batch`.
#[derive(Debug, Clone, clap::Args)]
pub struct BatchArgs {
    /// The batch file (JSON)
    pub file: PathBuf,
    /// Output folder (default `out/<batch name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only the I-th of N slices of the cases (0-based: cases I, I+N, I+2N, …) and write
    /// `results.shard-I-of-N.json`; join the shards with `qcar merge`
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Also write an MCAP log of every case, `cases/<case>/<case>.mcap` (zstd-compressed,
    /// about 20 MB per simulated minute at 1 kHz)
    #[arg(long)]
    pub mcap: bool,
}

/// Arguments of `qcar merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// A folder holding `results.shard-*-of-*.json`, or the shard files themselves
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder (default: the folder of the shard files)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// A slice of a batch: the cases whose index `i` has `i % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, 0-based (`0 ≤ index < count`).
    pub index: usize,
    /// Number of slices (≥ 1).
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            format!(
                "`{s}`: give I/N with 0 <= I < N, e.g. 0/4 … 3/4 (0-based, as \
                 $SLURM_ARRAY_TASK_ID with --array=0-3 or $JOB_COMPLETION_INDEX)"
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// One case of a batch: the base scenario with the case's values set.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the batch (0-based), the order of results.
    pub index: usize,
    /// Unique name, safe as a folder name (per-case output `cases/<name>/`).
    pub name: String,
    /// Readable label, e.g. `hard / iso_c`.
    pub label: String,
    /// The cases compared in one table of the summary share a group (cross mode: the labels
    /// of every variant but the first; empty otherwise).
    pub group: String,
    /// The label within the group (cross mode: the first variant's label).
    pub variant: String,
    /// The varied parameters, column → value, in column order.
    pub params: Vec<(String, String)>,
    /// The scenario JSON with the values set (parsed and validated when the case runs).
    pub scenario: Value,
    /// Folder that relative paths in the scenario (damper files) resolve against.
    pub dir: PathBuf,
}

/// A parsed batch file.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// Batch name (default output folder `out/<name>`).
    pub name: String,
    /// Free text.
    pub description: String,
    /// The varied-parameter columns (cross mode: one per variant; cases mode: the paths).
    pub columns: Vec<String>,
    /// The cases, in order.
    pub cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchSpec {
    name: String,
    #[serde(default)]
    description: String,
    base: Value,
    mode: Mode,
    variants: Value,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Mode {
    Cross,
    Cases,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    path: Option<String>,
    values: Vec<Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseSpec {
    label: String,
    set: Map<String, Value>,
}

/// One value of a cross-mode variant: a label and the paths it sets.
struct Choice {
    label: String,
    set: Vec<(String, Value)>,
}

/// Deserialises with the field path in the message (`at `variants[1].values``).
fn typed<T: serde::de::DeserializeOwned>(value: Value, prefix: &str) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let path = match (prefix, path.as_str()) {
            (p, ".") => p.to_string(),
            ("", q) => q.to_string(),
            (p, q) if q.starts_with('[') => format!("{p}{q}"),
            (p, q) => format!("{p}.{q}"),
        };
        anyhow!("at `{path}`: {}", e.into_inner())
    })
}

/// Reads a batch file.
pub fn load(path: &Path) -> Result<Batch> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read batch file {}", path.display()))?;
    parse(&text, path.parent().unwrap_or(Path::new(".")))
        .with_context(|| format!("invalid batch file {}", path.display()))
}

/// Parses batch text; a `base` path resolves against `dir`.
pub fn parse(text: &str, dir: &Path) -> Result<Batch> {
    let value: Value = serde_json::from_str(text).context("not valid JSON")?;
    if !value.is_object() {
        bail!(
            "a batch must be a JSON object: {{\"name\", \"base\", \"mode\": \"cross\" | \"cases\", \"variants\"}}"
        );
    }
    let spec: BatchSpec = typed(value, "")?;
    let (base, base_dir) = match spec.base {
        Value::String(p) => {
            let full = dir.join(&p);
            let text = std::fs::read_to_string(&full).with_context(|| {
                format!("at `base`: cannot read scenario file {}", full.display())
            })?;
            let v: Value = serde_json::from_str(&text)
                .with_context(|| format!("at `base`: {} is not valid JSON", full.display()))?;
            (v, full.parent().unwrap_or(Path::new(".")).to_path_buf())
        }
        v @ Value::Object(_) => (v, dir.to_path_buf()),
        other => bail!(
            "at `base`: {other} — give a scenario file path (relative to the batch file) or an \
             inline scenario object"
        ),
    };
    if !base.is_object() {
        bail!("at `base`: a scenario must be a JSON object");
    }
    let (columns, mut cases) = match spec.mode {
        Mode::Cross => cross_cases(spec.variants)?,
        Mode::Cases => listed_cases(spec.variants)?,
    };
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for (i, c) in cases.iter_mut().enumerate() {
        c.index = i;
        if let Some(other) = seen.insert(c.name.clone(), c.label.clone()) {
            bail!(
                "cases `{other}` and `{}` both get the output name `{}`: give them distinct labels",
                c.label,
                c.name
            );
        }
        let mut s = base.clone();
        for (path, value) in &c.params_set {
            set_path(&mut s, path, value.clone())
                .with_context(|| format!("case `{}`: cannot set `{path}`", c.label))?;
        }
        if let Some(obj) = s.as_object_mut() {
            obj.insert("name".into(), Value::String(c.name.clone()));
        }
        c.scenario = s;
    }
    Ok(Batch {
        name: spec.name,
        description: spec.description,
        columns,
        cases: cases
            .into_iter()
            .map(|c| Case {
                dir: base_dir.clone(),
                ..c.case
            })
            .collect(),
    })
}

/// A case before the base is applied.
struct Pending {
    case: Case,
    params_set: Vec<(String, Value)>,
}

impl std::ops::Deref for Pending {
    type Target = Case;
    fn deref(&self) -> &Case {
        &self.case
    }
}

impl std::ops::DerefMut for Pending {
    fn deref_mut(&mut self) -> &mut Case {
        &mut self.case
    }
}

fn pending(
    label: String,
    group: String,
    variant: String,
    name: String,
    params: Vec<(String, String)>,
    set: Vec<(String, Value)>,
) -> Pending {
    Pending {
        case: Case {
            index: 0,
            name,
            label,
            group,
            variant,
            params,
            scenario: Value::Null,
            dir: PathBuf::new(),
        },
        params_set: set,
    }
}

/// A value as it reads in a table: strings without quotes, everything else compact JSON.
fn display(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A label as a file name: anything but letters, digits, `_`, `-`, `.` becomes `_`.
fn file_name(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn cross_cases(variants: Value) -> Result<(Vec<String>, Vec<Pending>)> {
    let axes: Vec<AxisSpec> = typed(variants, "variants")?;
    if axes.is_empty() {
        bail!(
            "at `variants`: the list is empty — give at least one {{\"path\": \"damper\", \"values\": [...]}}"
        );
    }
    let mut columns = Vec::new();
    let mut choices: Vec<Vec<Choice>> = Vec::new();
    for (a, axis) in axes.into_iter().enumerate() {
        let at = format!("variants[{a}]");
        if let Some(p) = &axis.path {
            parse_path(p).with_context(|| format!("at `{at}.path`"))?;
        }
        let name = match (&axis.name, &axis.path) {
            (Some(n), _) => n.clone(),
            (None, Some(p)) => p.clone(),
            (None, None) => bail!(
                "at `{at}`: give a `path` (the field to vary) or a `name` with values of the form \
                 {{\"label\": ..., \"set\": {{path: value, ...}}}}"
            ),
        };
        if axis.values.is_empty() {
            bail!("at `{at}.values` (`{name}`): the list is empty");
        }
        let mut list = Vec::new();
        for (k, v) in axis.values.into_iter().enumerate() {
            let at = format!("{at}.values[{k}]");
            let labelled = v.as_object().is_some_and(|o| o.contains_key("label"));
            let choice = match (&axis.path, labelled) {
                (Some(path), false) => Choice {
                    label: display(&v),
                    set: vec![(path.clone(), v)],
                },
                (Some(path), true) => {
                    #[derive(Deserialize)]
                    #[serde(deny_unknown_fields)]
                    struct Labelled {
                        label: String,
                        value: Value,
                    }
                    let l: Labelled = typed(v, &at)?;
                    Choice {
                        label: l.label,
                        set: vec![(path.clone(), l.value)],
                    }
                }
                (None, true) => {
                    let c: CaseSpec = typed(v, &at)?;
                    for p in c.set.keys() {
                        parse_path(p).with_context(|| format!("at `{at}.set`"))?;
                    }
                    Choice {
                        label: c.label,
                        set: c.set.into_iter().collect(),
                    }
                }
                (None, false) => bail!(
                    "at `{at}`: `{name}` has no `path`, so each value must be \
                     {{\"label\": ..., \"set\": {{path: value, ...}}}}"
                ),
            };
            list.push(choice);
        }
        columns.push(name);
        choices.push(list);
    }
    // the cross product, the first variant varying slowest
    let mut combos: Vec<Vec<usize>> = vec![vec![]];
    for list in &choices {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (0..list.len()).map(move |k| {
                    let mut c = c.clone();
                    c.push(k);
                    c
                })
            })
            .collect();
    }
    let cases = combos
        .into_iter()
        .map(|combo| {
            let picked: Vec<&Choice> = combo.iter().zip(&choices).map(|(&k, l)| &l[k]).collect();
            let labels: Vec<&str> = picked.iter().map(|c| c.label.as_str()).collect();
            let group = columns
                .iter()
                .zip(&labels)
                .skip(1)
                .map(|(c, l)| format!("{c}: {l}"))
                .collect::<Vec<_>>()
                .join(", ");
            pending(
                labels.join(" / "),
                group,
                labels[0].to_string(),
                labels
                    .iter()
                    .map(|l| file_name(l))
                    .collect::<Vec<_>>()
                    .join("-"),
                columns
                    .iter()
                    .zip(&labels)
                    .map(|(c, l)| (c.clone(), l.to_string()))
                    .collect(),
                picked.iter().flat_map(|c| c.set.iter().cloned()).collect(),
            )
        })
        .collect();
    Ok((columns, cases))
}

fn listed_cases(variants: Value) -> Result<(Vec<String>, Vec<Pending>)> {
    let specs: Vec<CaseSpec> = typed(variants, "variants")?;
    if specs.is_empty() {
        bail!(
            "at `variants`: the list is empty — give at least one {{\"label\": ..., \"set\": {{path: value}}}}"
        );
    }
    let mut columns: Vec<String> = Vec::new();
    for (k, c) in specs.iter().enumerate() {
        for p in c.set.keys() {
            parse_path(p).with_context(|| format!("at `variants[{k}].set`"))?;
            if !columns.contains(p) {
                columns.push(p.clone());
            }
        }
    }
    let cases = specs
        .into_iter()
        .map(|c| {
            let params = columns
                .iter()
                .map(|p| (p.clone(), c.set.get(p).map(display).unwrap_or_default()))
                .collect();
            pending(
                c.label.clone(),
                String::new(),
                c.label.clone(),
                file_name(&c.label),
                params,
                c.set.into_iter().collect(),
            )
        })
        .collect();
    Ok((columns, cases))
}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Parses `vehicle.bump_stop.clearance_m` or `road.sections[2].height_m`.
fn parse_path(path: &str) -> Result<Vec<Step>> {
    let bad = || {
        anyhow!(
            "`{path}` is not a field path: give keys separated by dots with optional list \
             indices, e.g. `vehicle.bump_stop.clearance_m` or `road.sections[2].height_m`"
        )
    };
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err(bad());
        }
        steps.push(Step::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(bad)?;
            let i: usize = rest
                .get(1..close)
                .and_then(|s| s.parse().ok())
                .ok_or_else(bad)?;
            if !rest.starts_with('[') {
                return Err(bad());
            }
            steps.push(Step::Index(i));
            rest = &rest[close + 1..];
        }
    }
    Ok(steps)
}

/// Sets `value` at `path` in `root`, creating missing objects on the way; `null` removes the
/// field.
fn set_path(root: &mut Value, path: &str, value: Value) -> Result<()> {
    let steps = parse_path(path)?;
    let mut here = root;
    let mut walked = String::new();
    let (last, init) = steps.split_last().expect("a path has a step");
    for step in init {
        here = match step {
            Step::Key(k) => {
                let kind = kind(here);
                let obj = here.as_object_mut().ok_or_else(|| {
                    anyhow!("`{walked}` is {kind}, not an object with a field `{k}`")
                })?;
                let _ = write!(walked, "{}{k}", if walked.is_empty() { "" } else { "." });
                obj.entry(k.clone())
                    .or_insert_with(|| Value::Object(Map::new()))
            }
            Step::Index(i) => {
                let kind = kind(here);
                let arr = here
                    .as_array_mut()
                    .ok_or_else(|| anyhow!("`{walked}` is {kind}, not a list"))?;
                let len = arr.len();
                let _ = write!(walked, "[{i}]");
                arr.get_mut(*i)
                    .ok_or_else(|| anyhow!("`{walked}`: the list has only {len} entries"))?
            }
        };
    }
    match last {
        Step::Key(k) => {
            let kind = kind(here);
            let obj = here.as_object_mut().ok_or_else(|| {
                anyhow!(
                    "`{}` is {kind}, not an object with a field `{k}`",
                    if walked.is_empty() {
                        "the scenario"
                    } else {
                        &walked
                    }
                )
            })?;
            if value.is_null() {
                obj.remove(k);
            } else {
                obj.insert(k.clone(), value);
            }
        }
        Step::Index(i) => {
            let kind = kind(here);
            let arr = here
                .as_array_mut()
                .ok_or_else(|| anyhow!("`{walked}` is {kind}, not a list"))?;
            let len = arr.len();
            if *i >= len {
                bail!("`{walked}[{i}]`: the list has only {len} entries");
            }
            if value.is_null() {
                arr.remove(*i);
            } else {
                arr[*i] = value;
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Results
// ---------------------------------------------------------------------------

/// A JSON object that keeps its keys in order (serde_json's map sorts them).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V> Ordered<V> {
    /// The value of `key`.
    pub fn get(&self, key: &str) -> Option<&V> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Visit<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = a.next_entry()? {
                    out.push(entry);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(Visit(std::marker::PhantomData))
    }
}

/// The result of one case: one row of `results.csv`/`results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    /// Position in the batch (0-based).
    pub index: usize,
    /// Unique case name.
    pub case: String,
    /// Readable label.
    pub label: String,
    /// Summary table of the case (see [`Case::group`]).
    pub group: String,
    /// Label within the group.
    pub variant: String,
    /// Varied parameters, column → value.
    pub params: Ordered<String>,
    /// Why the case failed (invalid scenario or simulation error); `null` when it ran.
    pub error: Option<String>,
    /// Every metric of `qcar run` but `scenario` (the case name) and `wall_s` (a timing,
    /// which would make results differ between identical runs); `null` when it failed.
    pub metrics: Option<Ordered<Value>>,
}

/// `results.json` or a shard's `results.shard-I-of-N.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Batch name.
    pub batch: String,
    /// Batch description.
    pub description: String,
    /// Varied-parameter columns.
    pub columns: Vec<String>,
    /// Number of cases of the whole batch.
    pub cases_total: usize,
    /// The shard this file holds; `null` for all cases.
    pub shard: Option<Shard>,
    /// One row per case, in case order.
    pub results: Vec<Row>,
}

/// Runs one case (with its MCAP log in `mcap`, if given); a panic in the model is reported
/// as the case's error, and so is a run stopped by Ctrl-C.
fn run_case(case: &Case, mcap: Option<&Path>) -> Result<Metrics> {
    let run = || -> Result<Metrics> {
        if crate::run_cmd::interrupted() {
            bail!("not run: the batch was interrupted by Ctrl-C");
        }
        let s = scenario::parse_value(case.scenario.clone(), &case.dir)?;
        let m = match mcap {
            None => run_scenario(&s)?,
            Some(path) => {
                if let Some(dir) = path.parent() {
                    std::fs::create_dir_all(dir).with_context(|| {
                        format!("cannot create output folder {}", dir.display())
                    })?;
                }
                let mut sink = McapSink::create(path, McapSetup::from_scenario(&s)?)?;
                let m = run_scenario_with(&s, Some(&mut sink))?;
                sink.finish(&m, !m.interrupted)?;
                m
            }
        };
        if m.interrupted {
            bail!(
                "interrupted by Ctrl-C at t = {:.3} s of {} s",
                m.duration_s,
                s.duration_s
            );
        }
        Ok(m)
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            bail!("the simulation panicked: {msg}")
        }
    }
}

fn row(case: &Case, result: &Result<Metrics>) -> Result<Row> {
    let (error, metrics) = match result {
        Ok(m) => {
            let mut o: Ordered<Value> = serde_json::from_str(&serde_json::to_string(m)?)?;
            o.0.retain(|(k, _)| k != "scenario" && k != "wall_s" && k != "interrupted");
            (None, Some(o))
        }
        Err(e) => (Some(format!("{e:#}")), None),
    };
    Ok(Row {
        index: case.index,
        case: case.name.clone(),
        label: case.label.clone(),
        group: case.group.clone(),
        variant: case.variant.clone(),
        params: Ordered(case.params.clone()),
        error,
        metrics,
    })
}

/// Runs `cases` in parallel (all cores, or `RAYON_NUM_THREADS`), results in the given order;
/// with `mcap_out`, each case also writes `<mcap_out>/cases/<case>/<case>.mcap`.
pub fn run_cases(cases: &[&Case], progress: bool, mcap_out: Option<&Path>) -> Vec<Result<Metrics>> {
    let pb = if progress {
        indicatif::ProgressBar::new(cases.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results = cases
        .par_iter()
        .map(|c| {
            let mcap = mcap_out.map(|o| case_dir(o, c).join(format!("{}.mcap", c.name)));
            let r = run_case(c, mcap.as_deref()).with_context(|| format!("case `{}`", c.name));
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    results
}

/// Runs `qcar batch`.
pub fn run(args: &BatchArgs) -> Result<()> {
    let start = Instant::now();
    let batch = load(&args.file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&batch.name));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    let cases: Vec<&Case> = batch
        .cases
        .iter()
        .filter(|c| args.shard.is_none_or(|s| c.index % s.count == s.index))
        .collect();
    let results = run_cases(
        &cases,
        std::io::stdout().is_terminal(),
        args.mcap.then_some(out.as_path()),
    );
    let mut rows = Vec::new();
    for (c, r) in cases.iter().zip(&results) {
        if let Ok(m) = r {
            let dir = case_dir(&out, c);
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create output folder {}", dir.display()))?;
            output::write_json(&dir.join("metrics.json"), m)?;
            output::write_json(&dir.join("scenario.json"), &c.scenario)?;
        }
        rows.push(row(c, r)?);
    }
    let res = Results {
        batch: batch.name.clone(),
        description: batch.description.clone(),
        columns: batch.columns.clone(),
        cases_total: batch.cases.len(),
        shard: args.shard,
        results: rows,
    };
    report(&res);
    match args.shard {
        Some(s) => {
            let path = out.join(shard_file_name(s));
            output::write_json(&path, &res)?;
            println!("shard results: {}", path.display());
        }
        None => write_outputs(&out, &res)?,
    }
    println!(
        "{} cases in {:.1} s on {} threads",
        res.results.len(),
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    fail_if_any_failed(&format!("batch file {}", args.file.display()), &res)
}

/// The output folder of one case, `<out>/cases/<case>`.
fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.name)
}

/// `results.shard-I-of-N.json`.
pub fn shard_file_name(s: Shard) -> String {
    format!("results.shard-{}-of-{}.json", s.index, s.count)
}

fn report(res: &Results) {
    for r in &res.results {
        match (&r.error, &r.metrics) {
            (Some(e), _) => println!("FAILED  {}: {e}", r.case),
            (None, Some(m)) => {
                let num = |k: &str| m.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
                println!(
                    "ok      {:<32} a_w {:.4} m/s²  tyre load RMS {:.4}",
                    r.case,
                    num("accel_wk_rms_m_s2"),
                    num("tyre_load_rms_ratio")
                );
            }
            (None, None) => println!("ok      {}", r.case),
        }
    }
}

fn fail_if_any_failed(source: &str, res: &Results) -> Result<()> {
    let failed: Vec<String> = res
        .results
        .iter()
        .filter(|r| r.error.is_some())
        .map(|r| format!("`{}`", r.case))
        .collect();
    if !failed.is_empty() {
        bail!(
            "{source}: {} of {} cases failed: {} (their errors are above and in the results)",
            failed.len(),
            res.results.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

/// Runs `qcar merge`.
pub fn merge(args: &MergeArgs) -> Result<()> {
    let mut files = Vec::new();
    for input in &args.inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("cannot read folder {}", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("results.shard-") && n.ends_with(".json"))
                })
                .collect();
            if found.is_empty() {
                bail!(
                    "no shard results (results.shard-I-of-N.json) in {}",
                    input.display()
                );
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    let mut shards = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f)
            .with_context(|| format!("cannot read shard results {}", f.display()))?;
        // straight from the text: a `Value` would sort the metric keys
        let r: Results =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
                .map_err(|e| {
                    let path = e.path().to_string();
                    anyhow!("at `{path}`: {}", e.into_inner())
                })
                .with_context(|| format!("invalid shard results {}", f.display()))?;
        shards.push((f.clone(), r));
    }
    let merged = merge_results(&shards)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let first = &args.inputs[0];
        if first.is_dir() {
            first.clone()
        } else {
            first.parent().unwrap_or(Path::new(".")).to_path_buf()
        }
    });
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    report(&merged);
    write_outputs(&out, &merged)?;
    fail_if_any_failed(&format!("batch `{}`", merged.batch), &merged)
}

/// Joins shard results into the results of the whole batch, checking that every shard is
/// there once and that all belong to the same batch.
pub fn merge_results(shards: &[(PathBuf, Results)]) -> Result<Results> {
    let Some((first_path, first)) = shards.first() else {
        bail!("no shard results to merge");
    };
    let Some(count) = first.shard.map(|s| s.count) else {
        bail!(
            "{} holds the results of a whole batch, not of a shard",
            first_path.display()
        );
    };
    let mut seen = vec![None::<&Path>; count];
    let mut rows = Vec::new();
    for (path, r) in shards {
        let Some(s) = r.shard else {
            bail!(
                "{} holds the results of a whole batch, not of a shard",
                path.display()
            );
        };
        if r.batch != first.batch
            || r.cases_total != first.cases_total
            || r.columns != first.columns
            || s.count != count
        {
            bail!(
                "{} (batch `{}`, shard {}/{}, {} cases) does not belong with {} (batch `{}`, \
                 {count} shards, {} cases)",
                path.display(),
                r.batch,
                s.index,
                s.count,
                r.cases_total,
                first_path.display(),
                first.batch,
                first.cases_total
            );
        }
        if let Some(prev) = seen[s.index] {
            bail!(
                "shard {}/{count} is given twice: {} and {}",
                s.index,
                prev.display(),
                path.display()
            );
        }
        seen[s.index] = Some(path);
        rows.extend(r.results.iter().cloned());
    }
    let missing: Vec<String> = (0..count)
        .filter(|&i| seen[i].is_none())
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "shards {} of batch `{}` are missing (run `qcar batch FILE --shard I/{count}` for them)",
            missing.join(", "),
            first.batch
        );
    }
    rows.sort_by_key(|r| r.index);
    if rows.len() != first.cases_total || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        bail!(
            "the shards of batch `{}` hold {} rows, not its {} cases once each",
            first.batch,
            rows.len(),
            first.cases_total
        );
    }
    Ok(Results {
        batch: first.batch.clone(),
        description: first.description.clone(),
        columns: first.columns.clone(),
        cases_total: first.cases_total,
        shard: None,
        results: rows,
    })
}

// ---------------------------------------------------------------------------
// Outputs
// ---------------------------------------------------------------------------

/// Writes `results.json`, `results.csv`, `summary.md` and `tradeoff.svg`/`.png` into `out`.
pub fn write_outputs(out: &Path, res: &Results) -> Result<()> {
    output::write_json(&out.join("results.json"), res)?;
    write_csv(&out.join("results.csv"), res)?;
    output::write_text(&out.join("summary.md"), &summary(res))?;
    let charts = tradeoff_charts(res);
    if !charts.is_empty() {
        for ext in ["svg", "png"] {
            let path = out.join(format!("tradeoff.{ext}"));
            plot::write_points(&path, &charts, (640, 480))
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    println!(
        "results: {} (results.csv, summary.md, tradeoff.svg/.png)",
        out.join("results.json").display()
    );
    Ok(())
}

/// Metric keys of all rows, in the order of `Metrics` (keys only some cases have, such as
/// the EUSAMA result, are placed after the key they follow).
fn metric_keys(res: &Results) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for m in res.results.iter().filter_map(|r| r.metrics.as_ref()) {
        let mut at = 0;
        for (k, _) in &m.0 {
            match keys.iter().position(|x| x == k) {
                Some(p) => at = p + 1,
                None => {
                    keys.insert(at, k.clone());
                    at += 1;
                }
            }
        }
    }
    keys
}

fn write_csv(path: &Path, res: &Results) -> Result<()> {
    let keys = metric_keys(res);
    output::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let mut header = vec!["case".to_string(), "label".to_string()];
        header.extend(res.columns.iter().cloned());
        header.extend(keys.iter().cloned());
        header.push("error".into());
        csv.write_record(&header)?;
        for r in &res.results {
            let mut rec = vec![r.case.clone(), r.label.clone()];
            rec.extend(
                res.columns
                    .iter()
                    .map(|c| r.params.get(c).cloned().unwrap_or_default()),
            );
            rec.extend(
                keys.iter()
                    .map(|k| match r.metrics.as_ref().and_then(|m| m.get(k)) {
                        None | Some(Value::Null) => String::new(),
                        Some(v) => display(v),
                    }),
            );
            rec.push(r.error.clone().unwrap_or_default());
            csv.write_record(&rec)?;
        }
        csv.flush()?;
        Ok(())
    })
}

/// The key metrics of the summary: key, column header, whether higher is better.
const KEY_METRICS: [(&str, &str, bool); 8] = [
    ("accel_wk_rms_m_s2", "a_w RMS [m/s²]", false),
    ("vdv_m_s1_75", "VDV [m/s^1.75]", false),
    ("tyre_load_rms_ratio", "tyre load RMS [× static]", false),
    ("tyre_load_min_ratio", "min tyre load [× static]", true),
    ("lift_off_s", "lift-off [s]", false),
    ("travel_rms_m", "travel RMS [mm]", false),
    ("eusama_percent", "EUSAMA [%]", true),
    ("phase_min_deg", "φ_min [°]", true),
];

/// Four significant digits, no exponent for the magnitudes of these metrics.
fn fmt_metric(key: &str, v: f64) -> String {
    let v = if key == "travel_rms_m" { v * 1e3 } else { v };
    if v == 0.0 {
        return "0".into();
    }
    let decimals = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

fn summary(res: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Batch `{}`\n", res.batch);
    if !res.description.is_empty() {
        let _ = writeln!(s, "{}\n", res.description);
    }
    let failed: Vec<&Row> = res.results.iter().filter(|r| r.error.is_some()).collect();
    let _ = writeln!(
        s,
        "{} cases, {} ran, {} failed. The best case per metric{} is in **bold**.\n",
        res.results.len(),
        res.results.len() - failed.len(),
        failed.len(),
        if res.results.iter().any(|r| !r.group.is_empty()) {
            " within each table"
        } else {
            ""
        }
    );
    let mut groups: Vec<&str> = Vec::new();
    for r in &res.results {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let num = |r: &Row, k: &str| {
        r.metrics
            .as_ref()
            .and_then(|m| m.get(k))
            .and_then(Value::as_f64)
    };
    let case_header = res.columns.first().map_or("case", String::as_str);
    let mut used = Vec::new();
    for g in &groups {
        let rows: Vec<&Row> = res
            .results
            .iter()
            .filter(|r| r.group == *g && r.metrics.is_some())
            .collect();
        if !g.is_empty() {
            let _ = writeln!(s, "## {g}\n");
        }
        if rows.is_empty() {
            let _ = writeln!(s, "No case of this table ran.\n");
            continue;
        }
        let cols: Vec<_> = KEY_METRICS
            .iter()
            .filter(|(k, _, _)| rows.iter().any(|r| num(r, k).is_some()))
            .collect();
        for c in &cols {
            if !used.contains(&c.0) {
                used.push(c.0);
            }
        }
        let _ = write!(s, "| {case_header} |");
        for (_, h, _) in &cols {
            let _ = write!(s, " {h} |");
        }
        let _ = write!(s, "\n|---|");
        for _ in &cols {
            let _ = write!(s, "---:|");
        }
        s.push('\n');
        let best: Vec<Option<f64>> = cols
            .iter()
            .map(|(k, _, higher)| {
                let vals: Vec<f64> = rows.iter().filter_map(|r| num(r, k)).collect();
                let b = vals.iter().copied().fold(None, |acc: Option<f64>, v| {
                    Some(match acc {
                        None => v,
                        Some(a) if *higher => a.max(v),
                        Some(a) => a.min(v),
                    })
                })?;
                // no best when every case has the same value
                (vals.len() > 1 && vals.iter().any(|v| *v != b)).then_some(b)
            })
            .collect();
        for r in &rows {
            let _ = write!(s, "| {} |", r.variant);
            for ((k, _, _), b) in cols.iter().zip(&best) {
                match num(r, k) {
                    None => s.push_str(" – |"),
                    Some(v) if Some(v) == *b => {
                        let _ = write!(s, " **{}** |", fmt_metric(k, v));
                    }
                    Some(v) => {
                        let _ = write!(s, " {} |", fmt_metric(k, v));
                    }
                }
            }
            s.push('\n');
        }
        s.push('\n');
    }
    let lower: Vec<&str> = KEY_METRICS
        .iter()
        .filter(|(k, _, higher)| !higher && used.contains(k))
        .map(|(_, h, _)| *h)
        .collect();
    let higher: Vec<&str> = KEY_METRICS
        .iter()
        .filter(|(k, _, higher)| *higher && used.contains(k))
        .map(|(_, h, _)| *h)
        .collect();
    if !used.is_empty() {
        let _ = writeln!(
            s,
            "Lower is better for {} (comfort: ISO 2631-1 weighted body acceleration and vibration \
             dose; road holding: smaller dynamic tyre load and less time off the ground; \
             packaging: less suspension travel).{}\n",
            lower.join(", "),
            if higher.is_empty() {
                String::new()
            } else {
                format!(
                    " Higher is better for {} (the tyre stays further from lift-off; EUSAMA > 40 % \
                     is rated good, a phase shift φ_min ≥ 35° passes).",
                    higher.join(", ")
                )
            }
        );
    }
    if !failed.is_empty() {
        let _ = writeln!(s, "## Failed cases\n");
        for r in failed {
            let _ = writeln!(
                s,
                "- `{}`: {}",
                r.case,
                r.error.as_deref().unwrap_or_default()
            );
        }
        s.push('\n');
    }
    s
}

/// Comfort against road holding: one panel per summary table (one in all when there are more
/// than four tables), one labelled point per case that ran.
fn tradeoff_charts(res: &Results) -> Vec<PointChart> {
    let point = |r: &Row, label: &str| {
        let m = r.metrics.as_ref()?;
        let x = m.get("accel_wk_rms_m_s2")?.as_f64()?;
        let y = m.get("tyre_load_rms_ratio")?.as_f64()?;
        (x.is_finite() && y.is_finite()).then(|| LabelledPoint {
            label: label.to_string(),
            x,
            y,
        })
    };
    let chart = |title: String, points: Vec<LabelledPoint>| PointChart {
        title,
        x_label: "comfort: weighted body accel. RMS a_w [m/s²]".into(),
        y_label: "road holding: dynamic tyre load RMS [× static]".into(),
        points,
    };
    let mut groups: Vec<&str> = Vec::new();
    for r in &res.results {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let charts: Vec<PointChart> = if groups.len() <= 4 {
        groups
            .iter()
            .map(|g| {
                let pts = res
                    .results
                    .iter()
                    .filter(|r| r.group == *g)
                    .filter_map(|r| point(r, &r.variant))
                    .collect();
                let title = if g.is_empty() {
                    res.batch.clone()
                } else {
                    g.to_string()
                };
                chart(title, pts)
            })
            .collect()
    } else {
        vec![chart(
            res.batch.clone(),
            res.results
                .iter()
                .filter_map(|r| point(r, &r.label))
                .collect(),
        )]
    };
    charts
        .into_iter()
        .filter(|c| !c.points.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_set_nested_fields_create_objects_and_null_removes() {
        let mut v: Value = serde_json::json!({"vehicle": {"preset": "hrovat"},
            "road": {"sections": [{"h": 1}, {"h": 2}]}, "speed_m_s": 3});
        set_path(&mut v, "vehicle.bump_stop.clearance_m", 0.05.into()).unwrap();
        set_path(&mut v, "road.sections[1].h", 7.into()).unwrap();
        set_path(&mut v, "speed_m_s", Value::Null).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"vehicle": {"preset": "hrovat", "bump_stop": {"clearance_m": 0.05}},
                "road": {"sections": [{"h": 1}, {"h": 7}]}})
        );
        let e = set_path(&mut v, "road.sections[5].h", 1.into()).unwrap_err();
        assert!(e.to_string().contains("only 2 entries"), "{e}");
        let e = set_path(&mut v, "vehicle.preset.x", 1.into()).unwrap_err();
        assert!(
            e.to_string().contains("`vehicle.preset` is a string"),
            "{e}"
        );
        assert!(parse_path("a..b").is_err() && parse_path("a[x]").is_err());
    }

    #[test]
    fn shards_parse_zero_based() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        assert!("4/4".parse::<Shard>().unwrap_err().contains("0 <= I < N"));
        assert!("0/0".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
    }
}
