//! File formats: writing result files atomically, and reading the input files (the strict
//! JSON reader of every JSON input, damper JSON files with `--set` overrides, CSV tables of
//! measured strokes).

pub mod atomic;
pub mod damper_file;
pub mod file_name;
pub mod json;
pub mod stroke_csv;
pub mod table_csv;
