//! One run of a scenario into a folder: the one call `qcar run` and every case of a batch make
//! ([`run_into`]). It checks the outputs before anything is computed, creates the MCAP log,
//! runs the scenario into it, finishes the log (a log that cannot be written loses the log,
//! not the metrics), and writes `metrics.json`, the scenario's record and, for an EUSAMA run,
//! its curve — every file atomically, none over an input.

use std::io;
use std::path::{Path, PathBuf};

use serde_json::Value;

use qcar_core::Env;
use qcar_core::error::chain;
use qcar_core::formats::atomic;
use qcar_core::scenario::Scenario;
use qcar_core::session::{Metrics, run_scenario_with};
use qcar_log::mcap::{Compression, McapSetup, McapSink};

/// The scenario's record beside `metrics.json`.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioRecord {
    /// `scenario.resolved.json`: the scenario as it ran, every default filled (`qcar run`).
    Resolved,
    /// `scenario.json`: the scenario as a batch file set it (a batch case's JSON).
    Case(Value),
}

impl ScenarioRecord {
    /// The record's file name.
    pub fn file_name(&self) -> &'static str {
        match self {
            Self::Resolved => "scenario.resolved.json",
            Self::Case(_) => "scenario.json",
        }
    }
}

/// Where one run writes, and what.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFolder {
    /// The run's folder, created if missing: `metrics.json`, the scenario's record, the
    /// EUSAMA curve.
    pub dir: PathBuf,
    /// The MCAP log (in any folder, which must exist or is created), or `None` for none.
    pub mcap: Option<PathBuf>,
    /// The log's chunk compression.
    pub compression: Compression,
    /// The scenario's record.
    pub record: ScenarioRecord,
    /// Whether an EUSAMA run writes its curve (`eusama_curve.csv`, `.svg`, `.png`).
    pub eusama_curve: bool,
    /// The sampled time series as CSV ([`crate::series_csv`]), in any folder that exists,
    /// or `None` for none.
    pub csv: Option<PathBuf>,
    /// Whether the run draws its time histories (`timeseries.png`, `.svg`,
    /// [`crate::timeseries`]).
    pub plot: bool,
}

impl RunFolder {
    /// Removes the files an earlier run left in [`RunFolder::dir`] under this run's names
    /// (regular files only; a missing folder has none): the folder then holds this run's
    /// outputs or none, and an earlier run's metrics never pass for those of a run that
    /// failed or was stopped before it wrote its own. [`run_into`] calls it before the run;
    /// a batch also for a case that does not run.
    pub fn remove_earlier(&self) -> Result<(), FolderError> {
        for name in self.file_names() {
            let path = self.dir.join(name);
            if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_file()) {
                std::fs::remove_file(&path)
                    .map_err(|cause| FolderError::RemoveEarlier { path, cause })?;
            }
        }
        Ok(())
    }

    /// The files written into [`RunFolder::dir`], by name.
    pub fn file_names(&self) -> Vec<&'static str> {
        let mut names = vec!["metrics.json", self.record.file_name()];
        if self.eusama_curve {
            names.extend(["eusama_curve.csv", "eusama_curve.svg", "eusama_curve.png"]);
        }
        if self.plot {
            names.extend(["timeseries.png", "timeseries.svg"]);
        }
        names
    }
}

/// What failed in a run into a folder: the folder, its files or the log could not be set
/// up or written, or the run itself failed. Each message holds its cause.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The run's folder (or the log's) could not be created.
    #[error("cannot create output folder {}: {cause}", dir.display())]
    CreateDir {
        /// The folder.
        dir: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// An earlier run's file under one of this run's names could not be removed.
    #[error("cannot remove the earlier output {}: {cause}", path.display())]
    RemoveEarlier {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// An output that would replace an input of the command, or that exists as something
    /// other than a regular file (a link, a FIFO); the cause names it.
    #[error("{cause}")]
    Refused {
        /// The output's path.
        path: PathBuf,
        /// Why it is refused.
        cause: io::Error,
    },
    /// The MCAP log is one of the folder's own files.
    #[error(
        "the MCAP log {} would be replaced by the run's {name}: give the log another name \
         (default <out>/<scenario>.mcap)",
        log.display()
    )]
    LogIsOutput {
        /// The log's path.
        log: PathBuf,
        /// The folder's file it would be.
        name: &'static str,
    },
    /// The CSV time series is one of the folder's own files.
    #[error(
        "the time series {} would be replaced by the run's {name}: give it another name",
        csv.display()
    )]
    CsvIsOutput {
        /// The CSV's path.
        csv: PathBuf,
        /// The folder's file it would be.
        name: &'static str,
    },
    /// The CSV time series and the MCAP log are the same file.
    #[error(
        "the time series {} is the MCAP log's file too: give the CSV another name",
        csv.display()
    )]
    CsvIsLog {
        /// The CSV's path.
        csv: PathBuf,
    },
    /// The scenario's run, or a file the core writes (the metrics, the record).
    #[error(transparent)]
    Core(#[from] qcar_core::Error),
    /// The MCAP log could not be set up.
    #[error(transparent)]
    Log(#[from] qcar_log::Error),
    /// The CSV time series could not be created.
    #[error(transparent)]
    Csv(#[from] crate::series_csv::SeriesCsvError),
    /// The EUSAMA curve's table or figure could not be written.
    #[error(transparent)]
    Curve(#[from] crate::outputs::CurveError),
    /// The time histories' figure could not be written.
    #[error(transparent)]
    Plot(#[from] qcar_plot::PlotError),
}

/// Why [`run_into`] failed. Its message is the failure's with every source
/// ([`qcar_core::error::chain`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Nothing was kept: the outputs or the log could not be set up, or the simulation
    /// failed.
    #[error("{}", chain(.0))]
    Run(FolderError),
    /// The run finished (or was interrupted) but a file of its folder could not be written:
    /// the metrics are kept here.
    #[error("{}", chain(error))]
    Files {
        /// The run's metrics.
        metrics: Box<Metrics>,
        /// The write that failed.
        error: FolderError,
    },
}

/// Runs `s` into `folder` (module doc) and returns its metrics. A run stopped by
/// `env.cancel` returns its metrics marked interrupted, with its files written (they cover
/// the part simulated); a log that could not be written is [`Metrics::log_error`], its
/// warning in the metrics file.
pub fn run_into(env: &Env, s: &Scenario, folder: &RunFolder) -> Result<Metrics, RunError> {
    run_into_with_series(env, s, folder).map(|(m, _)| m)
}

/// [`run_into`], returning with the metrics the run's time histories when
/// [`RunFolder::plot`] is set (for a batch's overlay of its cases).
pub fn run_into_with_series(
    env: &Env,
    s: &Scenario,
    folder: &RunFolder,
) -> Result<(Metrics, Option<crate::timeseries::TimeSeries>), RunError> {
    let (mut m, series) = run_logged(env, s, folder).map_err(RunError::Run)?;
    let written = (|| -> Result<(), FolderError> {
        let dir = &folder.dir;
        atomic::write_json(&env.files, &dir.join("metrics.json"), &m.report())?;
        let record = dir.join(folder.record.file_name());
        match &folder.record {
            ScenarioRecord::Resolved => atomic::write_json(&env.files, &record, &s.resolved)?,
            ScenarioRecord::Case(v) => {
                // the damper that ran (a file's parameters, a map's table), not a path
                // relative to the batch file: the record runs again from anywhere
                let mut v = v.clone();
                if let (Some(obj), Ok(damper)) =
                    (v.as_object_mut(), serde_json::to_value(&s.resolved.damper))
                {
                    obj.insert("damper".into(), damper);
                }
                atomic::write_json(&env.files, &record, &v)?
            }
        }
        if folder.eusama_curve
            && let Some(e) = m.outcome.eusama.as_ref().filter(|_| m.has_samples())
        {
            crate::outputs::write_curve(&env.files, dir, e)?;
        }
        if let Some(ts) = series.as_ref().filter(|t| !t.is_empty()) {
            crate::timeseries::write(&env.files, dir, &ts.charts(&s.resolved.name))?;
        }
        Ok(())
    })();
    match written {
        Ok(()) => Ok((m, series)),
        Err(error) => {
            if m.log_error.is_none() {
                m.log_error = Some(chain(&error).to_string());
            }
            Err(RunError::Files {
                metrics: Box::new(m),
                error,
            })
        }
    }
}

/// The folder and the log set up, the run, the log finished.
fn run_logged(
    env: &Env,
    s: &Scenario,
    folder: &RunFolder,
) -> Result<(Metrics, Option<crate::timeseries::TimeSeries>), FolderError> {
    create_dir(&folder.dir)?;
    // no output may overwrite an input or replace what is not a regular file (a link, a
    // FIFO): checked before the run, so its metrics are never computed and then lost (the
    // MCAP log is checked when it is created)
    let names = folder.file_names();
    for name in &names {
        let path = folder.dir.join(name);
        env.files
            .refuse_input(&path)
            .and_then(|()| atomic::refuse_non_regular(&path))
            .map_err(|cause| FolderError::Refused { path, cause })?;
    }
    // the log must not be one of the folder's files: it would be replaced by it
    if let Some(log) = &folder.mcap
        && let Some(name) = names.iter().find(|n| same_file(log, &folder.dir.join(n)))
    {
        return Err(FolderError::LogIsOutput {
            log: log.clone(),
            name,
        });
    }
    folder.remove_earlier()?;
    let mut mcap = match &folder.mcap {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                create_dir(dir)?;
            }
            let setup = McapSetup {
                compression: folder.compression,
                ..McapSetup::from_scenario(s)?
            };
            Some(McapSink::create(&env.files, path, setup)?)
        }
        None => None,
    };
    if let Some(csv) = &folder.csv
        && let Some(name) = names.iter().find(|n| same_file(csv, &folder.dir.join(n)))
    {
        return Err(FolderError::CsvIsOutput {
            csv: csv.clone(),
            name,
        });
    }
    if let (Some(csv), Some(log)) = (&folder.csv, &folder.mcap)
        && same_file(csv, log)
    {
        return Err(FolderError::CsvIsLog { csv: csv.clone() });
    }
    let mut csv = match &folder.csv {
        Some(path) => Some(crate::series_csv::SeriesCsv::create(&env.files, path)?),
        None => None,
    };
    let mut series = folder.plot.then(crate::timeseries::TimeSeries::new);
    let mut m = run_scenario_with(s, &mut (&mut mcap, &mut csv, &mut series), &env.cancel)?;
    // a log that cannot be written (a full disk) loses the log, not the metrics
    if let Some(sink) = mcap
        && let Err(e) = sink.close(&m.report(), !m.interrupted)
    {
        m.log_failed(&e);
    }
    Ok((m, series))
}

/// Whether `a` and `b` name the same file: the same name in the same folder (the folders
/// compared as the file system resolves them, so `out/./x` is `out/x`). `qcar rig` checks its
/// `--csv` and `--plot` with it too.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let parent = |p: &Path| {
        let d = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf())
    };
    a.file_name() == b.file_name() && parent(a) == parent(b)
}

fn create_dir(dir: &Path) -> Result<(), FolderError> {
    std::fs::create_dir_all(dir).map_err(|cause| FolderError::CreateDir {
        dir: dir.to_path_buf(),
        cause,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(dir: PathBuf) -> RunFolder {
        RunFolder {
            dir,
            mcap: None,
            compression: Compression::None,
            record: ScenarioRecord::Resolved,
            eusama_curve: false,
            csv: None,
            plot: false,
        }
    }

    #[test]
    fn a_folder_that_cannot_be_set_up_is_its_kind_and_nothing_runs() {
        let env = Env::default();
        let s = qcar_core::scenario::load(
            &env,
            &qcar_testkit::repo_path("scenarios/speed_bump_10ms.json"),
        )
        .unwrap();
        let tmp = tempfile::tempdir().unwrap();
        // the CSV and the log the same file
        let same = tmp.path().join("run.mcap");
        let f = RunFolder {
            mcap: Some(same.clone()),
            csv: Some(same.clone()),
            ..folder(tmp.path().join("a"))
        };
        match run_into(&env, &s, &f) {
            Err(RunError::Run(FolderError::CsvIsLog { csv })) => assert_eq!(csv, same),
            other => panic!("expected the CSV refused as the log's file, got {other:?}"),
        }
        assert!(!f.dir.join("metrics.json").exists(), "nothing was computed");
        // a folder under a regular file
        std::fs::write(tmp.path().join("file"), "x").unwrap();
        let f = folder(tmp.path().join("file").join("b"));
        match run_into(&env, &s, &f) {
            Err(e @ RunError::Run(FolderError::CreateDir { .. })) => {
                let text = e.to_string();
                assert!(text.starts_with("cannot create output folder "), "{text}");
                assert!(
                    text.contains("/file/b: "),
                    "the folder and its cause: {text}"
                );
            }
            other => panic!("expected the folder refused, got {other:?}"),
        }
        // the log one of the folder's files
        let dir = tmp.path().join("c");
        let f = RunFolder {
            mcap: Some(dir.join("metrics.json")),
            ..folder(dir)
        };
        assert!(matches!(
            run_into(&env, &s, &f),
            Err(RunError::Run(FolderError::LogIsOutput {
                name: "metrics.json",
                ..
            }))
        ));
    }
}
