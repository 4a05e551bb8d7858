//! # qcar
//!
//! The `qcar` command line and everything that touches files. The models live in
//! `qcar-damper` and `qcar-vehicle`; this crate reads scenarios, runs them, computes the
//! metrics and writes the outputs.
//!
//! | module | what |
//! |---|---|
//! | [`cli`] | the commands' clap arguments and everything that prints |
//! | [`scenario`] | scenario files: format, JSON Schema, field paths, parsing and validation |
//! | [`session`] | one run of a scenario: the simulation, its metrics |
//! | [`interrupt`] | the process's interrupt flag (SIGINT, SIGTERM, SIGHUP), passed to every long computation |
//! | [`metrics`] | metrics computed from the sample stream with constant memory |
//! | [`sinks`] | sample sinks that write logs (MCAP) |
//! | [`outputs`] | files written from a run's results (the EUSAMA curve) |
//! | [`batch`] | batch files, running their cases, merging shards, the batch reports |
//! | [`check`] | validating scenario and batch files without running them (`qcar check`) |
//! | [`rig`] | the damper rig's report, timings and time series (`qcar rig`) |
//! | [`paper`] | the paper's figures, claims and report (`qcar paper`) |
//! | [`fit`] | the twin-tube's parameters identified from dyno data (`qcar fit`) |
//! | [`plot`] | SVG/PNG figures |
//! | [`formats`] | atomic file writing and the input formats (damper files, CSV tables) |
//!
//! Library modules return values and never print; [`cli`] prints.

pub mod batch;
pub mod check;
pub mod cli;
pub mod fit;
pub mod formats;
pub mod interrupt;
pub mod metrics;
pub mod outputs;
pub mod paper;
pub mod plot;
pub mod rig;
pub mod scenario;
pub mod session;
pub mod sinks;
pub mod tune;
