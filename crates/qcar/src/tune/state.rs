//! The state of a study between generations, the checkpoint `state.json`: the optimiser
//! (its parents and generation; its random numbers are derived from the seed and the
//! generation, so nothing else is needed to continue bit for bit), every evaluation so far,
//! the references, the hypervolume's normalisation and the history of the front.

use std::path::Path;

use crate::error::{Error, Place, Result, refuse};
use serde::{Deserialize, Serialize};

use super::damper::StudyDamper;
use super::evaluate::{Evaluation, interrupted_error, measure};
use super::front;
use super::nsga2::{Nsga2, Settings};
use super::study::Study;
use crate::batch::{Results, Row};

/// Version of the `state.json` format.
pub const FORMAT: u32 = 1;

/// The file name of the checkpoint in a study's output folder.
pub const STATE_FILE: &str = "state.json";

/// Largest front whose hypervolume is computed in three or more objectives.
pub const MAX_HV_POINTS: usize = 300;

/// A generation's line in the history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerationLog {
    /// Generation (0: the initial design).
    pub generation: u64,
    /// Candidates evaluated in it.
    pub evaluated: usize,
    /// Of them, failed.
    pub failed: usize,
    /// Of them, feasible.
    pub feasible: usize,
    /// Size of the Pareto set of every evaluation so far.
    pub pareto: usize,
    /// Its hypervolume in the normalised objectives (each objective's best of the initial
    /// generation → 0, the reference point → 1) [–]; `null` while the scale is not fixed or
    /// when it is not computed ([`State::hypervolume`]).
    pub hypervolume: Option<f64>,
}

/// The checkpoint of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// [`FORMAT`].
    pub format: u32,
    /// The study's name.
    pub study: String,
    /// The study's digest ([`Study::digest`]): only the same study continues.
    pub digest: String,
    /// The optimiser.
    pub optimiser: Nsga2,
    /// The reference tunings (`ref-base` first), evaluated with generation 0.
    pub references: Vec<Evaluation>,
    /// Every candidate evaluated, in order.
    pub evaluations: Vec<Evaluation>,
    /// Normalisation of the hypervolume, fixed after generation 0 (minimised objectives):
    /// each objective's best and the reference point.
    pub hv_scale: Option<(Vec<f64>, Vec<f64>)>,
    /// One line per generation told.
    pub history: Vec<GenerationLog>,
    /// Indices into `evaluations` of the Pareto set of every evaluation so far, kept as an
    /// archive: each generation is sorted against it alone, not against every evaluation
    /// (domination is transitive, so the result is the same).
    pub pareto: Vec<usize>,
}

/// What a generation asks to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Asked {
    /// The generation.
    pub generation: u64,
    /// The candidates (unit cube), in order.
    pub candidates: Vec<Vec<f64>>,
    /// Every damper of the batch, labelled: the references first in generation 0, then the
    /// candidates (`c0000`, …).
    pub dampers: Vec<(String, StudyDamper)>,
    /// How many of `dampers` are references.
    pub n_references: usize,
    /// The digest of the study, the generation and the candidates that the batch's
    /// description carries ([`Study::batch_text`]).
    pub token: String,
    /// The batch's name.
    pub batch_name: String,
    /// The batch's description, which holds a digest of the candidates: `--tell` checks it.
    pub description: String,
}

impl Asked {
    /// The batch file's text of the generation (`--ask` writes it, `--tell` compares the
    /// generation folder's with it); a run in this process runs its typed cases instead
    /// ([`Study::cases`]) and never builds it.
    pub fn batch_text(&self, study: &Study) -> String {
        study.batch_text(self.generation, &self.dampers, &self.token)
    }
}

impl State {
    /// A new study, before generation 0.
    pub fn new(study: &Study) -> Result<Self> {
        let o = &study.file.optimiser;
        let settings = Settings {
            population: o.population,
            crossover_probability: o.crossover_probability,
            crossover_eta: o.crossover_eta,
            mutation_probability: o.mutation_probability,
            mutation_eta: o.mutation_eta,
            seed: o.seed,
        };
        let initial: Vec<Vec<f64>> = study.base_point().into_iter().collect();
        let optimiser = Nsga2::new(settings, study.n_var(), study.objectives.len(), initial)
            .map_err(|e| Error::from(e).at("optimiser"))?;
        Ok(Self {
            format: FORMAT,
            study: study.file.name.clone(),
            digest: study.digest.clone(),
            optimiser,
            references: Vec::new(),
            evaluations: Vec::new(),
            hv_scale: None,
            history: Vec::new(),
            pareto: Vec::new(),
        })
    }

    /// Reads `dir/state.json` and checks that it belongs to `study`.
    pub fn load(dir: &Path, study: &Study) -> Result<Self> {
        let path = dir.join(STATE_FILE);
        let text = qcar_core::formats::input::read_own_output(&path, "study checkpoint", 1 << 30)?;
        let state: Self = serde_json::from_str(&text).not_a("a qcar tune checkpoint", &path)?;
        if state.format != FORMAT {
            refuse!(
                "{}: checkpoint format {} (this qcar writes {FORMAT})",
                path.display(),
                state.format
            );
        }
        if state.digest != study.digest {
            refuse!(
                "{} holds study `{}` with other settings, variables, scenarios or files \
                 (digest {} vs {} of this study file); only `optimiser.generations` may change \
                 on --resume: use another --out for a changed study",
                path.display(),
                state.study,
                state.digest,
                study.digest
            );
        }
        state.check(study).map_err(|problem| {
            Error::refused(format!(
                "{}: {problem}; the checkpoint was changed or damaged since this qcar wrote it \
                 (use another --out, or the study's last good copy)",
                path.display()
            ))
        })?;
        Ok(state)
    }

    /// That the checkpoint's parts agree with each other and with `study` (its digest already
    /// does): one history line per generation told, every evaluation of the study's shape, the
    /// Pareto archive indices of evaluations. A hand-edited checkpoint otherwise panicked on
    /// an index (the report) or finished a study it never ran (a generation past its
    /// history).
    fn check(&self, study: &Study) -> std::result::Result<(), String> {
        let told = self.history.len() as u64;
        if self.generation() != told {
            return Err(format!(
                "`optimiser.generation` = {} but `history` has {told} generation(s) told",
                self.generation()
            ));
        }
        for (i, h) in self.history.iter().enumerate() {
            if h.generation != i as u64 {
                return Err(format!(
                    "`history[{i}].generation` = {}, expected {i}",
                    h.generation
                ));
            }
        }
        let references = if told == 0 { 0 } else { study.references.len() };
        if self.references.len() != references {
            return Err(format!(
                "`references` holds {} tuning(s), the study has {references} after {told} \
                 generation(s)",
                self.references.len()
            ));
        }
        let (n_var, n_obj, n_con) = (
            study.file.variables.len(),
            study.objectives.len(),
            study.constraints.len(),
        );
        let shaped = |e: &Evaluation, reference: bool| -> std::result::Result<(), String> {
            if !reference && e.x.len() != n_var {
                return Err(format!(
                    "`x` has {} values, the study {n_var} variables",
                    e.x.len()
                ));
            }
            if e.values.len() != n_var {
                return Err(format!(
                    "`values` has {} values, the study {n_var} variables",
                    e.values.len()
                ));
            }
            let ran = e.error.is_none();
            let (objectives, constraints) = if ran { (n_obj, n_con) } else { (0, 0) };
            if e.objectives.len() != objectives || e.constraints.len() != constraints {
                return Err(format!(
                    "{} objective(s) and {} constraint value(s), a{} evaluation of this study \
                     has {objectives} and {constraints}",
                    e.objectives.len(),
                    e.constraints.len(),
                    if ran { "n" } else { " failed" }
                ));
            }
            if e.generation >= told {
                return Err(format!(
                    "`generation` = {}, but {told} generation(s) were told (0 to {})",
                    e.generation,
                    told.saturating_sub(1)
                ));
            }
            Ok(())
        };
        let sets = [
            ("references", &self.references),
            ("evaluations", &self.evaluations),
        ];
        for (field, list) in sets {
            for (i, e) in list.iter().enumerate() {
                shaped(e, field == "references")
                    .map_err(|p| format!("`{field}[{i}]` ({}): {p}", e.id))?;
            }
        }
        let n = self.evaluations.len();
        for (k, pair) in self.pareto.windows(2).enumerate() {
            if pair[0] >= pair[1] {
                return Err(format!(
                    "`pareto[{}]` = {} after {}: the archive's indices increase",
                    k + 1,
                    pair[1],
                    pair[0]
                ));
            }
        }
        if let Some((k, &i)) = self.pareto.iter().enumerate().find(|&(_, &i)| i >= n) {
            return Err(format!(
                "`pareto[{k}]` = {i}, but there are {n} evaluations"
            ));
        }
        // the archive holds feasible evaluations with finite objectives only (the report
        // plots them: a failed one's empty objectives panicked there)
        for (k, &i) in self.pareto.iter().enumerate() {
            let e = &self.evaluations[i];
            if !e.feasible() || !e.objectives.iter().all(|v| v.is_finite()) {
                return Err(format!(
                    "`pareto[{k}]` = {i} is evaluation `{}`, which failed or is infeasible: the \
                     Pareto set holds feasible evaluations only",
                    e.id
                ));
            }
        }
        Ok(())
    }

    /// The next generation (0 before any was told).
    pub fn generation(&self) -> u64 {
        self.optimiser.generation()
    }

    /// Whether every generation of `study` was told.
    pub fn complete(&self, study: &Study) -> bool {
        self.generation() > u64::from(study.file.optimiser.generations)
    }

    /// The batch of the next generation.
    pub fn ask(&self, study: &Study) -> Asked {
        let g = self.generation();
        let candidates = self.optimiser.ask();
        let mut dampers = Vec::new();
        if g == 0 {
            for (label, d) in &study.references {
                dampers.push((format!("ref-{label}"), d.clone()));
            }
        }
        let n_references = dampers.len();
        for (k, x) in candidates.iter().enumerate() {
            dampers.push((format!("c{k:04}"), study.damper_at(x)));
        }
        let mut parts: Vec<Vec<u8>> =
            vec![study.digest.as_bytes().to_vec(), g.to_le_bytes().to_vec()];
        for x in &candidates {
            parts.push(x.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect());
        }
        let refs: Vec<&[u8]> = parts.iter().map(Vec::as_slice).collect();
        let token = qcar_core::formats::digest::fnv1a64(&refs);
        Asked {
            generation: g,
            candidates,
            dampers,
            n_references,
            batch_name: study.batch_name(g),
            description: study.batch_description(g, &token),
            token,
        }
    }

    /// Checks that `results` are the results of `asked` (name, description, rows).
    pub fn check_results(study: &Study, asked: &Asked, results: &Results) -> Result<()> {
        if results.batch != asked.batch_name {
            refuse!(
                "these are the results of batch `{}`, but the study waits for generation {}, \
                 batch `{}`",
                results.batch,
                asked.generation,
                asked.batch_name
            );
        }
        if results.description != asked.description {
            refuse!(
                "the results of `{}` come from other candidates than the ones this study asked \
                 for (their description differs: was the batch file edited, or the study's \
                 checkpoint replaced?): ask again with --ask",
                results.batch
            );
        }
        if results.shard.is_some() {
            refuse!("these are one shard's results: join the shards with `qcar merge` first");
        }
        let n = asked.dampers.len() * study.scenarios.len();
        if results.results.len() != n || results.cases_total != n {
            refuse!(
                "{} result rows of {} cases, but generation {} has {n} cases (every damper on \
                 every scenario)",
                results.results.len(),
                results.cases_total,
                asked.generation
            );
        }
        let s = study.scenarios.len();
        for (i, row) in results.results.iter().enumerate() {
            let (label, scenario) = (&asked.dampers[i / s].0, &study.runs[i % s].label);
            let ok = row.index == i
                && row.params.get("damper") == Some(label)
                && row.params.get("scenario") == Some(scenario);
            if !ok {
                // what differs: the position, the damper, the scenario
                let mut what = Vec::new();
                if row.index != i {
                    what.push(format!("its `index` is {}, not {i}", row.index));
                }
                if row.params.get("damper") != Some(label) {
                    what.push(format!(
                        "its damper is `{}`, not `{label}`",
                        row.params.get("damper").map_or("none", String::as_str)
                    ));
                }
                if row.params.get("scenario") != Some(scenario) {
                    what.push(format!(
                        "its scenario is `{}`, not `{scenario}`",
                        row.params.get("scenario").map_or("none", String::as_str)
                    ));
                }
                refuse!(
                    "result row {i} (case `{}`) is not the case asked there, damper `{label}` \
                     on scenario `{scenario}`: {}",
                    row.case,
                    what.join("; ")
                );
            }
            if let Some(m) = &row.metrics
                && let Err((metric, v)) = qcar_core::metrics::keys::check_physical(m)
            {
                refuse!(
                    "result row {i} (case `{}`): `{}` = {v} is below zero, which no run gives \
                     it: the results were edited or damaged; run the batch again",
                    row.case,
                    metric.key()
                );
            }
            if let Some(e) = &row.error
                && interrupted_error(e)
            {
                refuse!(
                    "case `{}` was interrupted or not run ({e}): run the batch again (its \
                     other shards can stay) before --tell",
                    row.case
                );
            }
        }
        Ok(())
    }

    /// Records the results of `asked` (one row per case, in case order) and advances the
    /// optimiser by one generation.
    pub fn tell(&mut self, study: &Study, asked: &Asked, rows: &[Row]) -> Result<()> {
        let s = study.scenarios.len();
        let g = asked.generation;
        let mut evaluations = Vec::with_capacity(asked.dampers.len());
        for (k, (label, damper)) in asked.dampers.iter().enumerate() {
            let rows = &rows[k * s..(k + 1) * s];
            let (x, values, id) = if k < asked.n_references {
                (Vec::new(), reference_values(study, damper), label.clone())
            } else {
                let x = asked.candidates[k - asked.n_references].clone();
                let values = study.values_at(&x).into_iter().map(Some).collect();
                (x, values, format!("g{g:04}-{label}"))
            };
            let e = match measure(study, rows) {
                Ok((objectives, constraints, violation)) => Evaluation {
                    id,
                    generation: g,
                    x,
                    values,
                    objectives,
                    constraints,
                    violation,
                    error: None,
                },
                Err(error) => Evaluation {
                    id,
                    generation: g,
                    x,
                    values,
                    objectives: Vec::new(),
                    constraints: Vec::new(),
                    violation: 0.0,
                    error: Some(error.to_string()),
                },
            };
            evaluations.push(e);
        }
        let candidates = evaluations.split_off(asked.n_references);
        let told: Vec<front::Evaluated> =
            candidates.iter().map(|e| e.as_evaluated(study)).collect();
        self.optimiser
            .tell(&asked.candidates, told)
            .map_err(|e| Error::Generation {
                generation: g,
                cause: Box::new(e.into()),
            })?;
        if g == 0 {
            self.references = evaluations;
        }
        let failed = candidates.iter().filter(|e| e.error.is_some()).count();
        let feasible = candidates.iter().filter(|e| e.feasible()).count();
        let evaluated = candidates.len();
        let first_new = self.evaluations.len();
        self.evaluations.extend(candidates);
        let pool: Vec<usize> = self
            .pareto
            .iter()
            .copied()
            .chain(first_new..self.evaluations.len())
            .collect();
        let points: Vec<front::Evaluated> = pool
            .iter()
            .map(|&i| self.evaluations[i].as_evaluated(study))
            .collect();
        self.pareto = front::pareto_set(&points)
            .into_iter()
            .map(|k| pool[k])
            .collect();
        if self.hv_scale.is_none() {
            // fixed once: the first generation where every objective has a range
            self.hv_scale = hv_scale(study, self.references.iter().chain(&self.evaluations));
        }
        let pareto = self.pareto();
        let hypervolume = self.hypervolume(study, &pareto);
        self.history.push(GenerationLog {
            generation: g,
            evaluated,
            failed,
            feasible,
            pareto: pareto.len(),
            hypervolume,
        });
        Ok(())
    }

    /// Indices into [`State::evaluations`] of the Pareto set of every evaluation so far
    /// (feasible, non-dominated, duplicates once), ascending.
    pub fn pareto(&self) -> Vec<usize> {
        self.pareto.clone()
    }

    /// The hypervolume of the evaluations `set` in the normalised objectives; `None` before
    /// its scale is fixed, and for a front of more than [`MAX_HV_POINTS`] tunings in three or
    /// more objectives (its exact cost grows with the cube of the front's size).
    pub fn hypervolume(&self, study: &Study, set: &[usize]) -> Option<f64> {
        let (best, reference) = self.hv_scale.as_ref()?;
        if best.len() >= 3 && set.len() > MAX_HV_POINTS {
            return None;
        }
        let points: Vec<Vec<f64>> = set
            .iter()
            .map(|&i| normalise(&self.evaluations[i].minimised(study), best, reference))
            .collect();
        Some(front::hypervolume(&points, &vec![1.0; best.len()]))
    }
}

/// Each objective's best and the reference point (the worst plus a tenth of the range) over
/// `evaluations` that ran, in minimised objectives.
fn hv_scale<'a>(
    study: &Study,
    evaluations: impl Iterator<Item = &'a Evaluation>,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let m = study.objectives.len();
    let (mut best, mut worst) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
    let mut any = false;
    for e in evaluations.filter(|e| e.error.is_none()) {
        any = true;
        for (j, v) in e.minimised(study).into_iter().enumerate() {
            best[j] = best[j].min(v);
            worst[j] = worst[j].max(v);
        }
    }
    // a degenerate range (one tuning ran, or all gave the same value) leaves the scale
    // undefined: it is fixed at the first generation where every objective has a range
    if !any
        || best
            .iter()
            .zip(&worst)
            .any(|(b, w)| w.partial_cmp(b) != Some(std::cmp::Ordering::Greater))
    {
        return None;
    }
    let reference = best
        .iter()
        .zip(&worst)
        .map(|(b, w)| {
            let span = w - b;
            w + if span > 0.0 {
                0.1 * span
            } else {
                0.1 * w.abs().max(1e-12)
            }
        })
        .collect();
    Some((best, reference))
}

/// `f` scaled so that `best` → 0 and `reference` → 1.
fn normalise(f: &[f64], best: &[f64], reference: &[f64]) -> Vec<f64> {
    f.iter()
        .zip(best.iter().zip(reference))
        .map(|(v, (b, r))| (v - b) / (r - b))
        .collect()
}

/// A reference damper's value of each variable, where it can be read.
fn reference_values(study: &Study, damper: &StudyDamper) -> Vec<Option<f64>> {
    study
        .file
        .variables
        .iter()
        .map(|v| {
            let p = &v.params[0];
            match v.mode {
                super::spec::VariableMode::Value => damper.value(p),
                super::spec::VariableMode::Scale => {
                    Some(damper.value(p)? / study.base.value(p)?).filter(|r| r.is_finite())
                }
            }
        })
        .collect()
}
