//! # qcar
//!
//! Everything of the `qcar` command that writes results for people, as a library: runs into
//! folders, time histories, batches, studies, the CVP test and the frequency response, FMUs,
//! the rig's and the paper's reports. The models live in `qcar-damper` and `qcar-vehicle`;
//! scenarios, one run and its metrics in `qcar-core`; the logs, the plots and the fit in
//! `qcar-log`, `qcar-plot` and `qcar-fit`.
//!
//! | module | what |
//! |---|---|
//! | [`run_folder`] | one run of a scenario into a folder: its checks, MCAP log, metrics file and records (`qcar run` and every batch case) |
//! | [`outputs`] | files written from a run's results (the EUSAMA curve) |
//! | [`timeseries`], [`series_csv`] | a run's time histories: the figure (`--plot`) and the CSV file (`--csv`) |
//! | [`batch`] | batch files, running their cases, merging shards, the batch reports |
//! | [`check`] | validating scenario, batch, study and fit files without running them (`qcar check`) |
//! | [`rig`] | the damper rig's report, timings and time series (`qcar rig`) |
//! | [`paper`] | the paper's figures, claims and report (`qcar paper`) |
//! | [`tune`] | damper studies: the optimiser, load cases, the front, robustness, sensitivity, the release check (`qcar tune`) |
//! | [`fv`], [`response`] | the CVP test and the frequency response (`qcar fv`, `qcar response`) |
//! | [`fmu`] | a damper file packed as an FMI 2.0 Co-Simulation FMU (`qcar fmu`) |
//! | [`error`] | the one error type of these modules, [`error::Error`] |
//!
//! Library modules return values and never print (a batch's notes are
//! [`batch::BatchRun::notices`]). They fail with [`error::Error`], or with one of its
//! variants' types where a caller keeps the error as a value (the run into a folder's
//! [`run_folder::RunError`], which holds its metrics; a merge's, a curve's, a CSV's error).
//! The command line (clap's arguments, everything that prints, the signal handling, `anyhow`)
//! is the binary's own code, `src/cli/`, on top of this library; the crate's
//! `[dependencies]` still list clap, indicatif, signal-hook and anyhow for it (cargo has no
//! dependencies of a binary alone), but no library module uses them.
//!
//! ```
//! use qcar_core::Env;
//!
//! // two dampers on a bump: a batch is validated when it is read, each invalid case with
//! // its own error, and the valid cases run in parallel
//! let text = r#"{"name": "two", "mode": "cross",
//!     "base": {"name": "b", "vehicle": {"preset": "hrovat"},
//!              "damper": {"model": "linear", "c_n_s_m": 1500},
//!              "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2, "position_m": 3},
//!              "speed_m_s": 10, "duration_s": 0.5},
//!     "variants": [{"path": "damper.c_n_s_m", "values": [800, 3000, -5]}]}"#;
//! let env = Env::default();
//! let batch = qcar::batch::parse(&env, text, std::path::Path::new("."))?;
//! let invalid: Vec<_> = batch.invalid().map(|(c, e)| (c.name.clone(), e.to_string())).collect();
//! assert_eq!(invalid.len(), 1);
//! assert!(invalid[0].0 == "-5" && invalid[0].1.contains("`damper.c_n_s_m` = -5"));
//! let cases: Vec<_> = batch.cases.iter().collect();
//! let results = qcar::batch::run_cases(&env, &cases, None, &|| {});
//! let wk = |i: usize| results[i].as_ref().map(|m| m.outcome.comfort.accel_wk_rms_m_s2).ok();
//! // the harder damper passes more of the bump to the body; the invalid case did not run
//! assert!(wk(1) > wk(0) && wk(0).is_some() && results[2].is_err());
//! # Ok::<(), qcar::error::Error>(())
//! ```

pub mod batch;
pub mod check;
pub mod error;
pub mod fmu;
pub mod fv;
pub mod outputs;
pub mod paper;
pub mod response;
pub mod rig;
pub mod run_folder;
pub mod series_csv;
pub mod timeseries;
pub mod tune;
