//! Batches (`qcar batch FILE`): many variants of one scenario, run in parallel and compared.
//!
//! A batch file names a base scenario and the values to set at field paths of its JSON
//! (`damper`, `speed_m_s`, `vehicle.bump_stop.clearance_m`, `road.sections[1].height_m`);
//! `null` removes a field. Each case is the base with its values set, parsed and validated
//! like a scenario file when the batch is read (so `qcar check` and `qcar batch` find the
//! same invalid cases, and its errors are the scenario's own); an invalid case is reported
//! with its error and the others run, from their typed files. Cases run on all
//! cores (rayon); results are kept in case order and do not depend on the thread count. A
//! failing case is reported with its error and the others finish. `--shard I/N` runs every
//! N-th case from the I-th on (0-based) and `qcar merge` joins the shard files into the same
//! outputs as an unsharded run. The format and outputs are in `docs/batch.md`.
//!
//! | module | what |
//! |---|---|
//! | [`spec`] | the batch file format and its cases |
//! | [`run`] | running cases in parallel |
//! | [`results`] | the results of a batch or a shard (`results.json`) |
//! | [`merge`] | joining shard results |
//! | [`report`] | `results.csv`, `summary.md`, the trade-off plot |

pub mod invalid_case;
pub mod merge;
pub mod merge_error;
pub mod overlay;
pub mod report;
pub mod results;
pub mod run;
pub mod shard;
pub mod spec;

pub use merge::merge_results;
pub use report::write_outputs;
pub use results::{Ordered, Results, Row};
pub use run::{BatchRun, CaseOutputs, run_batch, run_cases};
pub use spec::{Batch, Case, InvalidCase, Shard, ShardError, load, parse};
