//! `qcar tune`: the damper designed for a car and its roads — a multi-objective search
//! (NSGA-II) over the twin-tube's parameters, each candidate judged on the study's road
//! scenarios and the EUSAMA rig (`docs/tune.md`).
//!
//! A generation is every candidate damper on every scenario. Locally ([`run_local`]) its
//! typed cases ([`study::Study::cases`]) run in this process in parallel with rayon; on a
//! cluster the user runs its batch file (`qcar batch`'s format, [`study::Study::batch_text`],
//! the only place a generation is JSON text) with `qcar batch --shard` and `qcar merge`
//! ([`ask`], [`tell`]). Both paths give the same rows, turned into the same evaluations, so
//! they give the same front bit for bit (tests/tune.rs compares them). The optimiser's state is checkpointed after each
//! generation ([`state`]).
//!
//! | module | what |
//! |---|---|
//! | [`spec`] | the study file format |
//! | [`study`] | the study with its files read: candidate dampers, a generation's batch |
//! | [`evaluate`] | batch rows → objectives, constraint values, violation |
//! | [`state`] | the checkpoint: optimiser, evaluations, history |
//! | [`nsga2`] | NSGA-II in ask/tell form |
//! | [`front`] | domination, non-dominated sorting, crowding, hypervolume, knee |
//! | [`report`] | `evaluations.csv`, `pareto.*`, the plots, `summary.md`, the damper files |
//! | [`accuracy`] | a study at its own `solver_rtol`: the recommended tunings run again at 1e-10 |

pub mod accuracy;
pub mod damper;
pub mod display;
pub mod evaluate;
pub mod front;
pub mod measure_error;
pub mod nsga2;
pub mod release;
pub mod report;
pub mod robustness;
pub mod seeds;
pub mod sensitivity;
pub mod spec;
pub mod state;
pub mod study;
pub mod summary;

use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result, refuse};

use crate::batch::{Case, Results, Row, results::row};
pub use evaluate::{evaluate_points, evaluate_values};
use qcar_core::Env;
use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
pub use state::{Asked, GenerationLog, STATE_FILE, State};
pub use study::Study;

/// What a local run reports while it runs.
pub struct Progress<'a> {
    /// After each case (from worker threads).
    pub case_done: &'a (dyn Fn() + Sync),
    /// Before a generation runs.
    pub generation_start: &'a dyn Fn(&Asked),
    /// After a generation was told.
    pub generation_done: &'a dyn Fn(&GenerationLog),
    /// After a generation ran: the wall time of its runs (simulation and metrics, each
    /// case's `wall_s`) summed over its cases [s], for the share of the study's time that is
    /// simulation.
    pub runs_time: &'a dyn Fn(f64),
}

/// How a local run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Every generation ran.
    Complete,
    /// A signal stopped it; the checkpoint holds the last whole generation.
    Interrupted,
}

/// The folder of generation `g`'s batch in a study's output folder.
pub fn generation_dir(out: &Path, g: u64) -> PathBuf {
    out.join("generations").join(format!("g{g:04}"))
}

/// The checkpoint of `study` in `out`: a new one (refused when `out` holds one and not
/// `resume`), or the one there (refused when there is none and `resume`).
pub fn open_state(study: &Study, out: &Path, resume: bool) -> Result<State> {
    let exists = out.join(STATE_FILE).exists();
    match (exists, resume) {
        (true, true) => State::load(out, study),
        (false, false) => {
            refuse_foreign_outputs(out)?;
            State::new(study)
        }
        (true, false) => {
            let s = State::load(out, study).ok();
            refuse!(
                "{} already holds a study{}: give --resume to continue it, or another --out",
                out.display(),
                s.map(|s| format!(
                    " (`{}`, next generation {} of {})",
                    s.study,
                    s.generation(),
                    study.file.optimiser.generations
                ))
                .unwrap_or_default()
            )
        }
        (false, true) => refuse!(
            "--resume: {} holds no checkpoint ({STATE_FILE}); run without --resume to start",
            out.display()
        ),
    }
}

/// The files a study writes into its output folder (besides `pareto/` and `generations/`).
pub const OUTPUTS: &[&str] = &[
    STATE_FILE,
    "evaluations.csv",
    "pareto.csv",
    "pareto.json",
    "summary.md",
    "front.svg",
    "front.png",
    "fv.svg",
    "fv.png",
];

/// A new study may not start in a folder that holds another study's outputs without its
/// checkpoint: its `pareto/` damper files and tables would mix with the new ones.
fn refuse_foreign_outputs(out: &Path) -> Result<()> {
    let found: Vec<&str> = OUTPUTS
        .iter()
        .copied()
        .chain(["pareto", "generations"])
        .filter(|f| out.join(f).exists())
        .collect();
    if !found.is_empty() {
        refuse!(
            "{} holds outputs of a study ({}) but no checkpoint ({STATE_FILE}): a new study \
             there would mix its files with them; choose another --out or remove them",
            out.display(),
            found.join(", ")
        );
    }
    Ok(())
}

/// Refuses to start when an output of the study would overwrite one of its inputs (a study
/// or damper file kept in the output folder, recorded in `files`), before anything is
/// simulated.
pub fn check_outputs(files: &Files, out: &Path) -> Result<()> {
    for f in OUTPUTS {
        if *f == STATE_FILE {
            continue;
        }
        let target = out.join(f);
        files
            .refuse_input(&target)
            .map_err(|cause| Error::OutputIsInput {
                path: target.clone(),
                cause,
            })?;
    }
    Ok(())
}

/// Writes the checkpoint atomically.
pub fn save(files: &Files, out: &Path, state: &State) -> Result<()> {
    Ok(atomic::write_json(files, &out.join(STATE_FILE), state)?)
}

/// Runs the cases of a generation's batch in this process (all cores) and returns its rows,
/// as `qcar batch` writes them, with the wall time of its runs summed over the cases [s];
/// `None` when `env.cancel` stopped it.
pub fn run_generation(
    env: &Env,
    study: &Study,
    asked: &Asked,
    case_done: &(dyn Fn() + Sync),
) -> Result<Option<(Vec<Row>, f64)>> {
    // the asked batch's cases, typed: its text is for the cluster (`--ask`)
    let typed = study.cases(&asked.dampers);
    let cases: Vec<&Case> = typed.iter().collect();
    let results = crate::batch::run_cases(env, &cases, None, case_done);
    if env.cancel.is_cancelled() {
        return Ok(None);
    }
    let runs: f64 = results.iter().flatten().map(|m| m.wall_s).sum();
    Ok(Some((
        cases.iter().zip(&results).map(|(c, r)| row(c, r)).collect(),
        runs,
    )))
}

/// Runs the study in this process from its checkpoint (or from the start), a checkpoint and
/// the tables after each generation, and the whole report at the end; `env.cancel` stops it
/// after the last whole generation.
pub fn run_local(
    env: &Env,
    study: &Study,
    out: &Path,
    resume: bool,
    progress: &Progress,
) -> Result<(State, Ended)> {
    let mut state = open_state(study, out, resume)?;
    if !resume {
        save(&env.files, out, &state)?;
    } else if !state.complete(study) {
        report::remove_final(&state, out)?;
    }
    while !state.complete(study) {
        let asked = state.ask(study);
        (progress.generation_start)(&asked);
        let Some((rows, runs)) = run_generation(env, study, &asked, progress.case_done)? else {
            report::write_tables(&env.files, study, &state, out)?;
            return Ok((state, Ended::Interrupted));
        };
        (progress.runs_time)(runs);
        state.tell(study, &asked, &rows)?;
        save(&env.files, out, &state)?;
        report::write_tables(&env.files, study, &state, out)?;
        if let Some(log) = state.history.last() {
            (progress.generation_done)(log);
        }
    }
    Ok((state, Ended::Complete))
}

/// `--ask`: writes the next generation's batch file into `out/generations/gNNNN/batch.json`
/// (creating the checkpoint on first use) and returns it with its path.
pub fn ask(files: &Files, study: &Study, out: &Path) -> Result<(Asked, PathBuf)> {
    let state = if out.join(STATE_FILE).exists() {
        State::load(out, study)?
    } else {
        refuse_foreign_outputs(out)?;
        let s = State::new(study)?;
        save(files, out, &s)?;
        s
    };
    if state.complete(study) {
        refuse!(
            "study `{}` is complete ({} generations told): its outputs are in {}",
            study.file.name,
            state.generation(),
            out.display()
        );
    }
    let asked = state.ask(study);
    let dir = generation_dir(out, asked.generation);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io("create the folder", &dir, e))?;
    let path = dir.join("batch.json");
    atomic::write_text(files, &path, &asked.batch_text(study))?;
    Ok((asked, path))
}

/// `--tell DIR`: reads the merged results of the asked generation (`DIR/results.json`, or
/// the file itself), checks they are the ones asked for, and advances the study.
pub fn tell(files: &Files, study: &Study, out: &Path, results: &Path) -> Result<State> {
    let mut state = State::load(out, study)?;
    if state.complete(study) {
        refuse!(
            "study `{}` is complete: no generation waits for results",
            study.file.name
        );
    }
    let file = if results.is_dir() {
        results.join("results.json")
    } else {
        results.to_path_buf()
    };
    let text = qcar_core::formats::input::read_to_string(files, &file, "batch results", 1 << 30)
        .map_err(|e| Error::NoMergedResults {
            results: results.to_path_buf(),
            cause: Box::new(e.into()),
        })?;
    let res: Results = serde_json::from_str(&text).not_a("a batch's results.json", &file)?;
    let asked = state.ask(study);
    State::check_results(study, &asked, &res).for_arg(|| format!("--tell {}", file.display()))?;
    let dir = file.parent().unwrap_or(Path::new("."));
    check_cases_ran(files, study, &asked, dir).for_arg(|| format!("--tell {}", file.display()))?;
    state.tell(study, &asked, &res.results)?;
    save(files, out, &state)?;
    report::write_tables(files, study, &state, out)?;
    if !state.complete(study) {
        report::remove_final(&state, out)?;
    }
    Ok(state)
}

/// The results' rows name their damper and scenario, not what ran: that the cases that ran
/// are the asked ones is checked on what the generation's folder holds — its `batch.json`
/// must be the asked text, and every shard file there must carry the asked cases' digest
/// (`qcar batch --shard` writes the digest of the cases it expanded). Results that can be
/// checked neither way (an unsharded run of a batch file kept elsewhere) are refused.
fn check_cases_ran(files: &Files, study: &Study, asked: &Asked, dir: &Path) -> Result<()> {
    let batch_file = dir.join("batch.json");
    let asked_text = asked.batch_text(study);
    let batch_ok = match qcar_core::formats::input::read_json_text(files, &batch_file, "batch file")
    {
        Ok(text) if text == asked_text => true,
        Ok(_) => refuse!(
            "{} is not the batch this study asked for (it was edited, or another generation's): \
             its results may come from other dampers or scenarios; ask again with --ask and run \
             the batch as written",
            batch_file.display()
        ),
        Err(_) => false,
    };
    let expected = crate::batch::spec::cases_digest_of(files, &asked_text, &study.dir)?;
    let mut shards = 0;
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut names: Vec<std::path::PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("results.shard-") && n.ends_with(".json"))
            })
            .collect();
        names.sort();
        for path in names {
            let text = qcar_core::formats::input::read_json_text(files, &path, "shard results")?;
            let r: Results = serde_json::from_str(&text).not_a("a shard's results", &path)?;
            if r.cases_digest.as_deref() != Some(expected.as_str()) {
                refuse!(
                    "{} ran other cases than the ones this study asked for (cases digest {} vs \
                     {expected}): the batch file was edited before it ran; ask again and run the \
                     batch as written",
                    path.display(),
                    r.cases_digest.as_deref().unwrap_or("none")
                );
            }
            shards += 1;
        }
    }
    if !batch_ok && shards == 0 {
        refuse!(
            "cannot check that these results come from the asked batch: {} has neither the \
             asked batch.json nor shard files; run the batch into its generation folder \
             (`qcar batch {} --out {}`)",
            dir.display(),
            batch_file.display(),
            dir.display()
        );
    }
    Ok(())
}
