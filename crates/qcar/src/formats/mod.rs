//! File formats: writing result files atomically, and reading the input files (damper JSON
//! files with `--set` overrides, CSV tables of measured strokes).

pub mod atomic;
pub mod damper_file;
pub mod stroke_csv;
pub mod table_csv;
