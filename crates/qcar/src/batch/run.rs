//! Running the cases of a batch: in parallel on all cores (rayon), results in case order and
//! independent of the thread count; a failing or panicking case is reported with its error
//! and the others finish.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;

use super::results::{Results, row};
use super::spec::{Batch, Case, Shard};
use qcar_core::Env;
use qcar_core::formats::atomic;
use qcar_core::scenario::Scenario;
use qcar_core::session::{Metrics, run_scenario_with};
use qcar_log::mcap::{McapSetup, McapSink};

/// Runs one case (with its MCAP log in `mcap`, if given); a panic in the model is reported
/// as the case's error, and so is a run stopped by `env.cancel` (a signal: SIGINT, SIGTERM,
/// SIGHUP; a case that had not started then is "not run").
fn run_case(env: &Env, case: &Case, mcap: Option<&Path>) -> Result<Metrics> {
    let run = || -> Result<Metrics> {
        if env.cancel.is_cancelled() {
            bail!(
                "not run: the batch was interrupted by {}",
                env.cancel.cause()
            );
        }
        // validated when the batch was read: an invalid case is reported with its error
        let file = case.scenario.clone().map_err(anyhow::Error::msg)?;
        let s = Scenario::from_file(env, file, &case.dir)?;
        let m = match mcap {
            None => run_scenario_with(&s, &mut (), &env.cancel)?,
            Some(path) => {
                if let Some(dir) = path.parent() {
                    std::fs::create_dir_all(dir).with_context(|| {
                        format!("cannot create output folder {}", dir.display())
                    })?;
                }
                let mut sink = McapSink::create(&env.files, path, McapSetup::from_scenario(&s)?)?;
                let mut m = run_scenario_with(&s, &mut sink, &env.cancel)?;
                // a log that cannot be written loses the log, not the metrics
                if let Err(e) = sink.close(&m.report(), !m.interrupted) {
                    m.log_failed(&e);
                }
                m
            }
        };
        if m.interrupted {
            bail!(
                "interrupted by {} at t = {:.3} s of {} s (not a result)",
                env.cancel.cause(),
                m.outcome.duration_s,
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

/// Runs `cases` in parallel (all cores, or `RAYON_NUM_THREADS`), results in the given order;
/// with `mcap_out`, each case also writes `<mcap_out>/cases/<case>/<case>.mcap`.
/// `case_done` is called (from the worker threads) after each case, e.g. for a progress bar;
/// `env.cancel` stops the runs (a case not started then is "not run").
pub fn run_cases(
    env: &Env,
    cases: &[&Case],
    mcap_out: Option<&Path>,
    case_done: &(dyn Fn() + Sync),
) -> Vec<Result<Metrics>> {
    cases
        .par_iter()
        .map(|c| {
            let mcap = mcap_out.map(|o| case_dir(o, c).join(format!("{}.mcap", c.name)));
            let r = run_case(env, c, mcap.as_deref()).with_context(|| format!("case `{}`", c.name));
            case_done();
            r
        })
        .collect()
}

/// Runs the cases of `batch` (only those of `shard`, if given) with [`run_cases`], writes
/// each case's `metrics.json` and `scenario.json` to `<out>/cases/<case>/` (and its MCAP log
/// with `mcap`), and returns the results. The batch outputs are [`super::write_outputs`]'s
/// (or, for a shard, its results file).
pub fn run_batch(
    env: &Env,
    batch: &Batch,
    out: &Path,
    shard: Option<Shard>,
    mcap: bool,
    case_done: &(dyn Fn() + Sync),
) -> Result<Results> {
    let cases: Vec<&Case> = batch
        .cases
        .iter()
        .filter(|c| shard.is_none_or(|s| c.index % s.count == s.index))
        .collect();
    let results = run_cases(env, &cases, mcap.then_some(out), case_done);
    let res = Results {
        batch: batch.name.clone(),
        description: batch.description.clone(),
        columns: batch.columns.clone(),
        cases_total: batch.cases.len(),
        shard,
        cases_digest: shard.map(|_| batch.cases_digest()),
        results: cases.iter().zip(&results).map(|(c, r)| row(c, r)).collect(),
    };
    // a failure to write a case's files keeps the results of all (in the temporary folder)
    let write_case = |c: &Case, m: &Metrics| -> Result<()> {
        let dir = case_dir(out, c);
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create output folder {}", dir.display()))?;
        atomic::write_json(&env.files, &dir.join("metrics.json"), m)?;
        atomic::write_json(
            &env.files,
            &dir.join("scenario.json"),
            &batch.files[c.index],
        )
    };
    for (c, r) in cases.iter().zip(&results) {
        if let Ok(m) = r {
            write_case(c, m).map_err(|e| super::report::keep_results(&env.files, &res, e))?;
        }
    }
    Ok(res)
}

/// The output folder of one case, `<out>/cases/<case>`.
fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.name)
}
