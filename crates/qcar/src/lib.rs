//! # qcar
//!
//! The `qcar` command line and everything that writes results for people: logs, plots,
//! batches, studies, fits and the paper's report. The models live in `qcar-damper` and
//! `qcar-vehicle`; scenarios, one run and its metrics in `qcar-core`.
//!
//! | module | what |
//! |---|---|
//! | [`cli`] | the commands' clap arguments and everything that prints |
//! | [`run_folder`] | one run of a scenario into a folder: its checks, MCAP log, metrics file and records (`qcar run` and every batch case) |
//! | [`outputs`] | files written from a run's results (the EUSAMA curve) |
//! | [`batch`] | batch files, running their cases, merging shards, the batch reports |
//! | [`check`] | validating scenario and batch files without running them (`qcar check`) |
//! | [`rig`] | the damper rig's report, timings and time series (`qcar rig`) |
//! | [`paper`] | the paper's figures, claims and report (`qcar paper`) |
//!
//! Library modules return values and never print; [`cli`] prints.

pub mod batch;
pub mod check;
pub mod cli;
pub mod outputs;
pub mod paper;
pub mod rig;
pub mod run_folder;
pub mod tune;
