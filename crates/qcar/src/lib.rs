//! # qcar
//!
//! The `qcar` command line and everything that touches files: damper inputs, measured
//! strokes, CSV/JSON/plot outputs (written atomically), the rig command and the
//! reproduction of the paper's figures. The models live in `qcar-damper`.

pub mod batch;
pub mod damper_input;
pub mod mcap_sink;
pub mod metrics;
pub mod output;
pub mod paper;
pub mod plot;
pub mod rig_cmd;
pub mod run_cmd;
pub mod scenario;
pub mod schema;
pub mod stroke_csv;
pub mod table_csv;
