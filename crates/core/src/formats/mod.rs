//! File formats: writing result files atomically (`atomic`), and reading the input files
//! (bounded and regular files only, `input`; the strict JSON reader of every JSON input,
//! `json`, with the field paths of its errors and of batch variants, `json_path`; damper JSON files with `--set` overrides, CSV tables of measured strokes
//! and of map dampers' force–velocity curves (`map_csv`); the one
//! content digest, `digest`; the rule by which names become file names, `file_name`). A
//! command's record of the files it read, which no output may overwrite, is [`files::Files`].

pub mod atomic;
pub mod damper_file;
pub mod digest;
pub mod file_name;
pub mod files;
pub mod input;
pub mod json;
pub mod json_path;
pub mod map_csv;
pub mod ordered;
pub mod stroke_csv;
pub mod table_csv;
