//! Running the cases of a batch: in parallel on all cores (rayon), results in case order and
//! independent of the thread count; a failing or panicking case is reported with its error
//! and the others finish.

use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result, refuse};
use rayon::prelude::*;

use super::results::{Results, row};
use super::spec::{Batch, Case, Shard};
use crate::run_folder::{RunError, RunFolder, ScenarioRecord, run_into_with_series};
use crate::timeseries::TimeSeries;
use qcar_core::Env;
use qcar_core::scenario::Scenario;
use qcar_core::session::{Metrics, run_scenario_with};
use qcar_log::mcap::Compression;

/// Runs one case — into `folder` ([`run_into`]: its MCAP log and files), or with no output —
/// and returns its metrics; a panic in the model is reported as the case's error, and so is a
/// run stopped by `env.cancel` (a signal: SIGINT, SIGTERM, SIGHUP; a case that had not
/// started then is "not run"). A file of the case that cannot be written keeps the metrics,
/// with the error ([`Metrics::log_error`]).
fn run_case(
    env: &Env,
    case: &Case,
    folder: Option<&RunFolder>,
    series: Option<&KeptSeries>,
) -> Result<Metrics> {
    let run = || -> Result<Metrics> {
        // a case writes only inside the output folder, and its folder holds this run's
        // outputs or none (also when it is invalid or not run)
        if let Some(f) = folder {
            refuse_linked_folder(f)?;
            f.remove_earlier()?;
        }
        if env.cancel.is_cancelled() {
            return Err(Error::NotRun {
                by: env.cancel.cause(),
            });
        }
        // validated when the batch was read: an invalid case is reported with its error
        let file = case.scenario.clone()?;
        let s = Scenario::from_file(env, file, &case.dir)?;
        let m = match folder {
            None => run_scenario_with(&s, &mut (), &env.cancel)?,
            Some(folder) => match run_into_with_series(env, &s, folder) {
                Ok((m, ts)) => {
                    if let (Some(ts), Some(keep)) = (ts, series)
                        && !m.interrupted
                        && let Ok(mut kept) = keep.lock()
                    {
                        kept.push((case.index, ts));
                    }
                    m
                }
                Err(RunError::Files { metrics, .. }) => *metrics,
                Err(RunError::Run(e)) => return Err(e.into()),
            },
        };
        if m.interrupted {
            return Err(Error::CaseInterrupted {
                by: env.cancel.cause(),
                t_s: m.outcome.duration_s,
                duration_s: s.duration_s,
            });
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
            Err(Error::Panicked(msg))
        }
    }
}

/// The time histories kept for the overlays, by case index (filled from the worker threads).
pub type KeptSeries = std::sync::Mutex<Vec<(usize, TimeSeries)>>;

/// Where the cases of a batch write: `<out>/cases/<case>/` (`metrics.json`, `scenario.json`),
/// with `mcap` also `<case>.mcap` there.
#[derive(Debug, Clone, Copy)]
pub struct CaseOutputs<'a> {
    /// The batch's output folder.
    pub out: &'a Path,
    /// Whether each case writes its MCAP log.
    pub mcap: bool,
    /// Each case's scenario JSON, by case index ([`Batch::files`]).
    pub files: &'a [serde_json::Value],
    /// The cases (by index) whose time histories are kept for the batch's overlays (each
    /// also draws its own, `cases/<case>/timeseries.png`), and where they are kept.
    pub overlay: Option<(&'a [bool], &'a KeptSeries)>,
}

impl CaseOutputs<'_> {
    /// The case's `scenario.json`: its scenario as the batch gives it; the run writes the
    /// damper that ran in place of its `damper` (a file's parameters, a map's table, not a
    /// path relative to the batch), so that the record runs again from anywhere.
    fn record(&self, case: &Case) -> serde_json::Value {
        self.files
            .get(case.index)
            .cloned()
            .unwrap_or(serde_json::Value::Null)
    }

    /// The folder of `case`.
    fn folder(&self, case: &Case) -> RunFolder {
        let dir = case_dir(self.out, case);
        RunFolder {
            mcap: self.mcap.then(|| dir.join(format!("{}.mcap", case.name))),
            dir,
            compression: Compression::default(),
            record: ScenarioRecord::Case(self.record(case)),
            eusama_curve: false,
            csv: None,
            plot: self
                .overlay
                .is_some_and(|(keep, _)| keep.get(case.index).copied().unwrap_or(false)),
        }
    }
}

/// Runs `cases` in parallel (all cores, or `RAYON_NUM_THREADS`), results in the given order;
/// with `outputs`, each case runs into its folder ([`CaseOutputs`]), else it writes nothing.
/// `case_done` is called (from the worker threads) after each case, e.g. for a progress bar;
/// `env.cancel` stops the runs (a case not started then is "not run").
pub fn run_cases(
    env: &Env,
    cases: &[&Case],
    outputs: Option<CaseOutputs>,
    case_done: &(dyn Fn() + Sync),
) -> Vec<Result<Metrics>> {
    cases
        .par_iter()
        .map(|c| {
            let folder = outputs.map(|o| o.folder(c));
            let kept = outputs.and_then(|o| o.overlay).map(|(_, kept)| kept);
            let r = run_case(env, c, folder.as_ref(), kept).in_case(|| c.name.clone());
            case_done();
            r
        })
        .collect()
}

/// Runs the cases of `batch` (only those of `shard`, if given) with [`run_cases`], each into
/// `<out>/cases/<case>/` (`metrics.json`, `scenario.json`, with `mcap` its MCAP log), and
/// returns the results with the notes of the overlays ([`BatchRun`]). The batch outputs are [`super::write_outputs`]'s (or, for a shard,
/// its results file).
pub fn run_batch(
    env: &Env,
    batch: &Batch,
    out: &Path,
    shard: Option<Shard>,
    mcap: bool,
    case_done: &(dyn Fn() + Sync),
) -> Result<BatchRun> {
    let cases: Vec<&Case> = batch
        .cases
        .iter()
        .filter(|c| shard.is_none_or(|s| c.index % s.count == s.index))
        .collect();
    // the overlays of the cases' time histories: a whole batch only (a shard's cases are
    // overlaid by no one), groups of at most MAX_OVERLAY_CASES, at most MAX_OVERLAY_GROUPS
    let (plan, mut notices) = super::overlay::plan(&cases, shard.is_none());
    let kept = std::sync::Mutex::new(Vec::new());
    let outputs = CaseOutputs {
        out,
        mcap,
        files: &batch.files,
        overlay: plan
            .as_ref()
            .map(|p| (p.keep.as_slice(), &kept))
            .filter(|(keep, _)| keep.iter().any(|k| *k)),
    };
    let results = run_cases(env, &cases, Some(outputs), case_done);
    if let Some(p) = &plan {
        let series = kept.into_inner().unwrap_or_default();
        notices.extend(super::overlay::write(env, out, &cases, p, series));
    }
    let results = Results {
        batch: batch.name.clone(),
        description: batch.description.clone(),
        columns: batch.columns.clone(),
        cases_total: batch.cases.len(),
        shard,
        cases_digest: shard.map(|_| batch.cases_digest()),
        results: cases.iter().zip(&results).map(|(c, r)| row(c, r)).collect(),
    };
    Ok(BatchRun { results, notices })
}

/// What [`run_batch`] returns: the results, and what the user is told beside them (the
/// overlays not drawn or not written).
#[derive(Debug, Clone)]
pub struct BatchRun {
    /// The results of the cases run.
    pub results: Results,
    /// The notes and warnings, in the order they arose.
    pub notices: Vec<super::overlay::Notice>,
}

/// A case's folder, `<out>/cases/<case>`, and `<out>/cases` must be folders, not symbolic
/// links: a link would write the case's files outside the batch's output folder.
fn refuse_linked_folder(folder: &RunFolder) -> Result<()> {
    let dir = &folder.dir;
    for d in [dir.parent(), Some(dir.as_path())].into_iter().flatten() {
        if std::fs::symlink_metadata(d).is_ok_and(|m| m.file_type().is_symlink()) {
            refuse!(
                "the case folder {} is a symbolic link (to {}): a case writes only inside the \
                 batch's output folder; remove the link or give another --out",
                d.display(),
                std::fs::read_link(d).map_or_else(|_| "?".into(), |t| t.display().to_string())
            );
        }
    }
    Ok(())
}

/// The output folder of one case, `<out>/cases/<case>`.
fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.name)
}
