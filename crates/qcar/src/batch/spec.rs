//! The batch file format (`base`, `mode`, `variants`; `docs/batch.md`) and the cases it
//! expands to: the base scenario with each case's values set at their field paths.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result, refuse};
use serde::Deserialize;
use serde_json::{Map, Value};

use qcar_core::Env;
use qcar_core::formats::file_name::{collision_key, file_name};
use qcar_core::formats::files::Files;
use qcar_core::formats::json;
use qcar_core::formats::json_path::{parse_path, set_path};
use qcar_core::scenario::ScenarioFile;
use rayon::prelude::*;

pub use super::invalid_case::InvalidCase;
pub use super::shard::{MAX_SHARDS, Shard, ShardError};

/// Most cases a batch may hold (100 000): the cross product is counted (with overflow
/// checks) before it is expanded, so a batch of 10¹² cases is refused at once, not after
/// filling the memory.
pub const MAX_CASES: usize = 100_000;

/// Most bytes of scenario JSON all cases of a batch may hold together (256 MiB): each case
/// is the base scenario with its values set, so a large base (an inline measured road)
/// allows fewer cases.
pub const MAX_CASES_JSON_BYTES: usize = 256 << 20;

/// One case of a batch: the base scenario with the case's values set, validated when the
/// batch was read.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the batch (0-based), the order of results.
    pub index: usize,
    /// Unique name, the case's labels made a file name by
    /// [`qcar_core::formats::file_name::file_name`] (per-case output `cases/<name>/`).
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
    /// The scenario, parsed and validated completely when the batch was read
    /// ([`qcar_core::session::check_value`]): its resolved file, built again when the case
    /// runs, or why the case is invalid (that case's error; the other cases run).
    pub scenario: Result<ScenarioFile, InvalidCase>,
    /// Folder that relative paths in the scenario (damper files) resolve against.
    pub dir: PathBuf,
}

/// A parsed batch file, every case validated.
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
    /// Each case's scenario as a file holds it (the base with the case's values set), in
    /// case order: written to `cases/<case>/scenario.json` and hashed into
    /// [`Batch::cases_digest`]. The runs use the typed [`Case::scenario`].
    pub files: Vec<Value>,
}

impl Batch {
    /// A digest of the expanded cases (64-bit FNV-1a of every case's index, name, label and
    /// scenario JSON, in case order), written into each shard's results file so that
    /// `qcar merge` joins only shards of the same batch: two batch files with the same name
    /// and number of cases but one value changed give different digests. Files the scenarios
    /// name (a damper file) are not read for it.
    pub fn cases_digest(&self) -> String {
        digest(
            self.cases
                .iter()
                .zip(&self.files)
                .map(|(c, v)| (c.index, c.name.as_str(), c.label.as_str(), v)),
        )
    }

    /// The invalid cases with their errors (`check` lists them; `run` reports each as that
    /// case's error).
    pub fn invalid(&self) -> impl Iterator<Item = (&Case, &InvalidCase)> {
        self.cases
            .iter()
            .filter_map(|c| c.scenario.as_ref().err().map(|e| (c, e)))
    }
}

/// [`Batch::cases_digest`] of cases given as (index, name, label, scenario JSON).
fn digest<'a>(cases: impl Iterator<Item = (usize, &'a str, &'a str, &'a Value)>) -> String {
    // each part is length-prefixed, so no two different cases hash the same text
    let texts: Vec<[String; 4]> = cases
        .map(|(index, name, label, v)| {
            [index.to_string(), name.into(), label.into(), v.to_string()]
        })
        .collect();
    let parts: Vec<&[u8]> = texts.iter().flatten().map(String::as_bytes).collect();
    qcar_core::formats::digest::fnv1a64(&parts)
}

/// The JSON Schema (Draft 2020-12) of the batch file (`qcar schema batch`), written by hand
/// beside `BatchSpec`, which the reader deserialises (its `variants` are read by hand as
/// axes or cases, `docs/batch.md`); a test validates the shipped batch file against it with
/// an independent implementation.
pub fn batch_schema() -> Value {
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "qcar batch file",
        "description": "Many variants of one scenario, run in parallel (docs/batch.md).",
        "type": "object",
        "additionalProperties": false,
        "required": ["name", "base", "mode", "variants"],
        "properties": {
            "$schema": {"type": "string", "description": "The JSON Schema of this file (for editors; qcar ignores it)."},
            "name": {"type": "string", "description": "Batch name; default output folder out/<name>."},
            "description": {"type": "string", "description": "Free text, copied into summary.md."},
            "base": {
                "description": "The scenario every case starts from: a scenario file relative to the batch file, or an inline scenario (qcar schema).",
                "anyOf": [{"type": "string"}, {"type": "object"}]
            },
            "mode": {"enum": ["cross", "cases"], "description": "cross: every combination of the axes' values; cases: an explicit list."},
            "variants": {
                "type": "array",
                "minItems": 1,
                "items": {"anyOf": [{"$ref": "#/$defs/axis"}, {"$ref": "#/$defs/case"}]}
            }
        },
        "$defs": {
            "axis": {
                "description": "cross mode: one axis, a path with its values, or named cases of several paths each.",
                "type": "object",
                "additionalProperties": false,
                "required": ["values"],
                "properties": {
                    "name": {"type": "string", "description": "The axis's column name."},
                    "path": {"type": "string", "description": "A field path of the scenario JSON (road.sections[1].height_m)."},
                    "values": {
                        "type": "array",
                        "minItems": 1,
                        "items": {"anyOf": [
                            {"type": "object", "additionalProperties": false, "required": ["label", "value"],
                             "properties": {"label": {"type": "string"}, "value": {}}},
                            {"$ref": "#/$defs/case"},
                            {"not": {"type": "object", "required": ["label"]}}
                        ]}
                    }
                }
            },
            "case": {
                "description": "A labelled case: field paths and the values set there (null removes the field).",
                "type": "object",
                "additionalProperties": false,
                "required": ["label", "set"],
                "properties": {
                    "label": {"type": "string"},
                    "set": {"type": "object"}
                }
            }
        }
    })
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
        Error::from(e.into_inner()).at(path)
    })
}

/// Reads a batch file (and the base scenario file it names) through `env.files` and
/// validates every case ([`parse`]).
pub fn load(env: &Env, path: &Path) -> Result<Batch> {
    let text = qcar_core::formats::input::read_json_text(&env.files, path, "batch file")?;
    parse(env, &text, path.parent().unwrap_or(Path::new("."))).map_err(|e| {
        // a stopped validation says so, not that the file is invalid
        e.in_file("batch file", path)
    })
}

/// Parses batch text and validates every case on all cores (an invalid case keeps its
/// error, [`Case::scenario`]; the file's own errors refuse the batch); a `base` path
/// resolves against `dir`, files are read through `env.files`, and `env.cancel` stops the
/// validation (an [`qcar_core::Error::Interrupted`] error).
pub fn parse(env: &Env, text: &str, dir: &Path) -> Result<Batch> {
    let x = expand(&env.files, &env.cancel, text, dir)?;
    let cases: Vec<Case> = x
        .cases
        .par_iter()
        .zip(&x.files)
        .map(|(c, v)| {
            // once interrupted, the cases left are not checked (and the batch is refused)
            let scenario = if env.cancel.is_cancelled() {
                Err(InvalidCase::not_checked())
            } else {
                qcar_core::session::check_value(env, v.clone(), &x.dir).map_err(InvalidCase::new)
            };
            Case {
                scenario,
                ..c.clone()
            }
        })
        .collect();
    if env.cancel.is_cancelled() {
        return Err(qcar_core::Error::interrupted(
            &env.cancel,
            format!(
                "while checking the {} cases of batch {}",
                cases.len(),
                x.name
            ),
        )
        .into());
    }
    Ok(Batch {
        name: x.name,
        description: x.description,
        columns: x.columns,
        cases,
        files: x.files,
    })
}

/// The [`Batch::cases_digest`] of batch text, without validating its cases (`qcar tune
/// --tell` checks that shards ran the asked cases).
pub fn cases_digest_of(files: &Files, text: &str, dir: &Path) -> Result<String> {
    let x = expand(files, &damper::Cancel::never(), text, dir)?;
    Ok(digest(x.cases.iter().zip(&x.files).map(|(c, v)| {
        (c.index, c.name.as_str(), c.label.as_str(), v)
    })))
}

/// A batch file expanded into its cases' scenario JSON, not yet validated.
#[derive(Debug)]
struct Expanded {
    name: String,
    description: String,
    columns: Vec<String>,
    /// The cases, their scenarios not yet checked.
    cases: Vec<Case>,
    /// Each case's scenario JSON.
    files: Vec<Value>,
    /// Folder the scenarios' relative paths resolve against.
    dir: PathBuf,
}

/// Reads the batch file's own fields and expands its cases (every limit checked before the
/// cross product is built); `cancel` stops the expansion of a large batch.
fn expand(files: &Files, cancel: &damper::Cancel, text: &str, dir: &Path) -> Result<Expanded> {
    let value: Value =
        json::parse(text).map_err(|e| qcar_core::Error::NotJson { cause: Box::new(e) })?;
    if !value.is_object() {
        refuse!(
            "a batch must be a JSON object: {{\"name\", \"base\", \"mode\": \"cross\" | \"cases\", \"variants\"}}"
        );
    }
    let spec: BatchSpec = typed(value, "")?;
    let (base, base_dir) = match spec.base {
        Value::String(p) => {
            let full = dir.join(&p);
            let text = qcar_core::formats::input::read_json_text(files, &full, "scenario file")
                .at(|| "base".into())?;
            let v: Value = json::parse(&text).map_err(|e| {
                Error::NotJson {
                    path: full.clone(),
                    cause: Box::new(e.into()),
                }
                .at("base")
            })?;
            (v, full.parent().unwrap_or(Path::new(".")).to_path_buf())
        }
        v @ Value::Object(_) => (v, dir.to_path_buf()),
        other => refuse!(
            "at `base`: {other} — give a scenario file path (relative to the batch file) or an \
             inline scenario object"
        ),
    };
    if !base.is_object() {
        refuse!("at `base`: a scenario must be a JSON object");
    }
    qcar_core::formats::file_name::check_printable("name", &spec.name)?;
    let (columns, mut cases) = match spec.mode {
        Mode::Cross => cross_cases(spec.variants)?,
        Mode::Cases => listed_cases(spec.variants)?,
    };
    for c in &cases {
        qcar_core::formats::file_name::check_printable("variants (a case's label)", &c.label)?;
    }
    let base_bytes = serde_json::to_string(&base).map_or(0, |t| t.len());
    if cases.len().saturating_mul(base_bytes) > MAX_CASES_JSON_BYTES {
        refuse!(
            "at `variants`: {} cases of a {base_bytes}-byte base scenario would hold more than \
             {MAX_CASES_JSON_BYTES} bytes of scenarios; allowed are at most {} cases of this base",
            cases.len(),
            MAX_CASES_JSON_BYTES / base_bytes.max(1)
        );
    }
    // file names that differ only in case are one folder on macOS and Windows
    let mut seen: BTreeMap<String, (String, String)> = BTreeMap::new();
    let mut scenarios = Vec::with_capacity(cases.len());
    let n = cases.len();
    for (i, c) in cases.iter_mut().enumerate() {
        if cancel.is_cancelled() {
            return Err(qcar_core::Error::interrupted(
                cancel,
                format!("while expanding batch {} (case {i} of {n})", spec.name),
            )
            .into());
        }
        c.index = i;
        let key = collision_key(&c.name);
        if let Some((label, name)) = seen.insert(key, (c.label.clone(), c.name.clone())) {
            let case = if name == c.name {
                String::new()
            } else {
                format!(", as `{}` differs only in case", c.name)
            };
            refuse!(
                "cases `{label}` and `{}` would share the output folder `cases/{name}`{case} \
                 (labels become folder names by the rule of docs/batch.md): give them labels \
                 that differ in letters, digits, `_`, `-` or `.`",
                c.label
            );
        }
        let mut s = base.clone();
        for (path, value) in &c.params_set {
            set_path(&mut s, path, value.clone()).map_err(|e| {
                Error::CannotSet {
                    path: path.clone(),
                    cause: Box::new(e.into()),
                }
                .in_case(c.label.clone())
            })?;
        }
        if let Some(obj) = s.as_object_mut() {
            obj.insert("name".into(), Value::String(c.name.clone()));
        }
        scenarios.push(s);
    }
    Ok(Expanded {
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
        files: scenarios,
        dir: base_dir,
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
            scenario: Err(InvalidCase::not_checked()),
            dir: PathBuf::new(),
        },
        params_set: set,
    }
}

/// A value as it reads in a table: strings without quotes, everything else compact JSON.
pub(crate) fn display(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn cross_cases(variants: Value) -> Result<(Vec<String>, Vec<Pending>)> {
    let axes: Vec<AxisSpec> = typed(variants, "variants")?;
    if axes.is_empty() {
        refuse!(
            "at `variants`: the list is empty — give at least one {{\"path\": \"damper\", \"values\": [...]}}"
        );
    }
    let mut columns = Vec::new();
    let mut choices: Vec<Vec<Choice>> = Vec::new();
    for (a, axis) in axes.into_iter().enumerate() {
        let at = format!("variants[{a}]");
        if let Some(p) = &axis.path {
            parse_path(p).at(|| format!("{at}.path"))?;
        }
        let name = match (&axis.name, &axis.path) {
            (Some(n), _) => n.clone(),
            (None, Some(p)) => p.clone(),
            (None, None) => refuse!(
                "at `{at}`: give a `path` (the field to vary) or a `name` with values of the form \
                 {{\"label\": ..., \"set\": {{path: value, ...}}}}"
            ),
        };
        if axis.values.is_empty() {
            refuse!("at `{at}.values` (`{name}`): the list is empty");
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
                        parse_path(p).at(|| format!("{at}.set"))?;
                    }
                    nested_paths(&format!("{at}.set"), c.set.keys())?;
                    Choice {
                        label: c.label,
                        set: c.set.into_iter().collect(),
                    }
                }
                (None, false) => refuse!(
                    "at `{at}`: `{name}` has no `path`, so each value must be \
                     {{\"label\": ..., \"set\": {{path: value, ...}}}}"
                ),
            };
            list.push(choice);
        }
        columns.push(name);
        choices.push(list);
    }
    overlapping_axes(&columns, &choices)?;
    // the size of the cross product, counted before it is expanded
    let mut total: usize = 1;
    for (list, name) in choices.iter().zip(&columns) {
        total = total
            .checked_mul(list.len())
            .filter(|&t| t <= MAX_CASES)
            .ok_or_else(|| {
                let sizes: Vec<String> = choices.iter().map(|l| l.len().to_string()).collect();
                Error::refused(format!(
                    "at `variants`: the cross product of {} values has more than {MAX_CASES} \
                     cases (the most a batch may hold; at `{name}`); split the batch or use \
                     fewer values",
                    sizes.join(" × ")
                ))
            })?;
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
                file_name(&labels.join("-")),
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

/// Refuses one `set` that sets a field and an object holding it (`road` and
/// `road.height_m`): one value would override the other, and the results' columns would show
/// one that never ran.
fn nested_paths<'a>(at: &str, paths: impl Iterator<Item = &'a String>) -> Result<()> {
    let parsed: Vec<(&String, Vec<qcar_core::formats::json_path::PathStep>)> = paths
        .map(|p| (p, parse_path(p).unwrap_or_default()))
        .collect();
    for (i, (pa, sa)) in parsed.iter().enumerate() {
        for (pb, sb) in &parsed[i + 1..] {
            let n = sa.len().min(sb.len());
            if sa[..n] == sb[..n] {
                let (outer, inner) = if sa.len() <= sb.len() {
                    (pa, pb)
                } else {
                    (pb, pa)
                };
                refuse!(
                    "at `{at}`: sets both `{outer}` and `{inner}`, which lies inside it: one \
                     value would override the other, and the results would show one that never \
                     ran; set the field in one place"
                );
            }
        }
    }
    Ok(())
}

/// Refuses two axes that set one field (or one sets a field inside an object the other
/// replaces): in every case the later axis's value would win, and the summary would compare
/// the earlier axis's values although they never ran.
fn overlapping_axes(columns: &[String], choices: &[Vec<Choice>]) -> Result<()> {
    use qcar_core::formats::json_path::PathStep;
    let paths: Vec<Vec<(String, Vec<PathStep>)>> = choices
        .iter()
        .map(|list| {
            let mut seen: Vec<(String, Vec<PathStep>)> = Vec::new();
            for (p, _) in list.iter().flat_map(|c| &c.set) {
                if !seen.iter().any(|(q, _)| q == p) {
                    // parsed before (a bad path was refused at its value)
                    let steps = parse_path(p).unwrap_or_default();
                    seen.push((p.clone(), steps));
                }
            }
            seen
        })
        .collect();
    for b in 0..paths.len() {
        for a in 0..b {
            for (pa, sa) in &paths[a] {
                for (pb, sb) in &paths[b] {
                    let n = sa.len().min(sb.len());
                    if sa[..n] == sb[..n] {
                        let how = if sa.len() == sb.len() {
                            format!(
                                "sets `{pb}`, which `variants[{a}]` (`{}`) sets too",
                                columns[a]
                            )
                        } else if sa.len() < sb.len() {
                            format!(
                                "sets `{pb}`, inside `{pa}`, which `variants[{a}]` (`{}`) \
                                 replaces",
                                columns[a]
                            )
                        } else {
                            format!(
                                "replaces `{pb}`, which holds `{pa}` of `variants[{a}]` (`{}`)",
                                columns[a]
                            )
                        };
                        refuse!(
                            "at `variants[{b}]`: `{}` {how}: in every case one axis's value \
                             would override the other's, and the summary would compare values \
                             that never ran; vary each field on one axis",
                            columns[b]
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

fn listed_cases(variants: Value) -> Result<(Vec<String>, Vec<Pending>)> {
    let specs: Vec<CaseSpec> = typed(variants, "variants")?;
    if specs.len() > MAX_CASES {
        refuse!(
            "at `variants`: {} cases, allowed are at most {MAX_CASES} (the most a batch may hold)",
            specs.len()
        );
    }
    if specs.is_empty() {
        refuse!(
            "at `variants`: the list is empty — give at least one {{\"label\": ..., \"set\": {{path: value}}}}"
        );
    }
    let mut columns: Vec<String> = Vec::new();
    for (k, c) in specs.iter().enumerate() {
        for p in c.set.keys() {
            parse_path(p).at(|| format!("variants[{k}].set"))?;
            if !columns.contains(p) {
                columns.push(p.clone());
            }
        }
        nested_paths(&format!("variants[{k}].set"), c.set.keys())?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_case_keeps_the_cores_error_with_its_type() {
        let text = r#"{"name": "two", "mode": "cross",
            "base": {"name": "b", "vehicle": {"preset": "hrovat"},
                     "damper": {"model": "linear", "c_n_s_m": 1500},
                     "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 0.5},
            "variants": [{"path": "damper.c_n_s_m", "values": [800, -5]}]}"#;
        let batch = parse(&Env::default(), text, Path::new(".")).unwrap();
        let invalid: Vec<_> = batch.invalid().collect();
        assert_eq!(invalid.len(), 1);
        let (case, e) = invalid[0];
        assert_eq!(case.index, 1);
        assert!(e.to_string().contains("`damper.c_n_s_m` = -5"), "{e}");
        let mut err: &qcar_core::Error = e.error();
        while let qcar_core::Error::At { cause, .. } = err {
            err = cause;
        }
        assert!(
            matches!(err, qcar_core::Error::Invalid(v) if v.value == "-5"),
            "{err:?}"
        );
        // the clone of a case shares its error and compares equal
        assert_eq!(batch.cases[1].clone(), batch.cases[1]);
    }

    #[test]
    fn a_huge_cross_product_is_refused_before_it_is_expanded() {
        // issue 11: 10¹² cases made `check` and `batch` allocate until abort
        let values: Vec<String> = (0..1000).map(|k| k.to_string()).collect();
        let axis = |p: &str| format!(r#"{{"path": "{p}", "values": [{}]}}"#, values.join(","));
        let text = format!(
            r#"{{"name": "huge", "base": {{"name": "b"}}, "mode": "cross", "variants": [{}, {}, {}, {}]}}"#,
            axis("speed_m_s"),
            axis("duration_s"),
            axis("sample_rate_hz"),
            axis("road.seed")
        );
        let e = format!(
            "{:#}",
            expand(
                &Files::new(),
                &damper::Cancel::never(),
                &text,
                Path::new(".")
            )
            .unwrap_err()
        );
        assert!(
            e.contains("1000 × 1000 × 1000 × 1000") && e.contains("100000"),
            "{e}"
        );
        let big = format!(
            r#"{{"name": "b", "base": {{"pad": "{}"}}, "mode": "cross", "variants": [{}]}}"#,
            "x".repeat(1 << 20),
            axis("speed_m_s")
        );
        let e = format!(
            "{:#}",
            expand(
                &Files::new(),
                &damper::Cancel::never(),
                &big,
                Path::new(".")
            )
            .unwrap_err()
        );
        assert!(
            e.contains("allowed are at most 255 cases of this base"),
            "{e}"
        );
    }

    #[test]
    fn shards_parse_zero_based() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        assert!(
            "4/4"
                .parse::<Shard>()
                .unwrap_err()
                .to_string()
                .contains("0 <= I < N")
        );
        assert_eq!(
            Shard { index: 4, count: 4 }.validate(),
            Err(ShardError::Index { index: 4, count: 4 })
        );
        assert_eq!(
            Shard { index: 0, count: 0 }.validate(),
            Err(ShardError::Count { count: 0 })
        );
        // a hand-made error of no shards displays (its range is empty, not an overflow)
        assert!(
            ShardError::Index { index: 0, count: 0 }
                .to_string()
                .contains("allowed is 0 to 0")
        );
        assert!("0/0".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
        // issue 11: 2^64 − 1 and 1e12 shards were accepted, and fatal in `merge`
        assert!("0/18446744073709551615".parse::<Shard>().is_err());
        assert!("0/1000000000000".parse::<Shard>().is_err());
        assert!(
            "0/100001"
                .parse::<Shard>()
                .unwrap_err()
                .to_string()
                .contains("N <= 100000")
        );
        assert!("99999/100000".parse::<Shard>().is_ok());
    }
}
