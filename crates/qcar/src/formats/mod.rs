//! File formats: writing result files atomically, and reading the input files (bounded and
//! regular files only, `input`; the strict JSON reader of every JSON input, `json`; damper
//! JSON files with `--set` overrides, CSV tables of
//! measured strokes; the one content digest, `digest`).

pub mod atomic;
pub mod damper_file;
pub mod digest;
pub mod file_name;
pub mod input;
pub mod json;
pub mod stroke_csv;
pub mod table_csv;
