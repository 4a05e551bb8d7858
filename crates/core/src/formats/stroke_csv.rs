//! Reading a measured stroke `t, x` from CSV, with errors that name the file and line.

use std::path::Path;

use damper::rig::excitation::StrokeTable;

use crate::error::{Error, Result};
use crate::formats::files::Files;
use crate::formats::table_csv::{self, Table};

const COLUMNS: &str = "time [s], stroke [m]";

/// Reads `t [s], x [m]` rows (see [`table_csv::parse`] for the format), through `files`.
pub fn read(files: &Files, path: &Path) -> Result<StrokeTable> {
    let table = table_csv::read(files, path, "stroke", COLUMNS)?;
    build(&table).map_err(|e| e.in_file("stroke file", path))
}

/// Parses the text of a stroke CSV.
pub fn parse(text: &str) -> Result<StrokeTable> {
    build(&table_csv::parse(text, COLUMNS)?)
}

fn build(table: &Table) -> Result<StrokeTable> {
    StrokeTable::new(&table.points).map_err(|cause| Error::StrokeTable {
        line: cause.table_point().map(|i| table.line(i)),
        cause,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line() {
        let e = parse("t,x\n0,0\n0.02,0\n0.01,0\n").unwrap_err().to_string();
        assert!(e.starts_with("line 4: point 2: time 0.01 s"), "{e}");
        let e = parse("0.5,0\n0.6,0\n").unwrap_err().to_string();
        assert!(
            e.starts_with("line 1: the first point must be at t = 0"),
            "{e}"
        );
        assert_eq!(parse("t,x\n0,0\n0.01,0.001\n").unwrap().times().len(), 2);
    }
}
