//! Reading a map damper's force–velocity table `v, F` from CSV, with errors that name the
//! file and the line.

use std::path::Path;

use damper::{FvMap, Interpolation, InvalidValue};

use crate::error::{Error, Result};

use crate::formats::files::Files;
use crate::formats::table_csv::{self, Table};

/// The columns of a map file, as its header names them.
pub const COLUMNS: &str = "v [m/s], F [N]";

/// Reads the points `[v [m/s], F [N]]` of a map file (see [`table_csv::parse`] for the
/// format) through `files`, checked as a damper's table ([`FvMap::new`]): an error names the
/// file and the line of the offending point.
pub fn read(files: &Files, path: &Path) -> Result<Vec<[f64; 2]>> {
    // a map holds at most MAX_POINTS points: refused when the file reaches them
    let table = table_csv::read_limited(
        files,
        path,
        "F–v map",
        COLUMNS,
        damper::model::map::MAX_POINTS,
    )?;
    points(&table).map_err(|e| e.in_file("F–v map file", path))
}

/// Parses the text of a map file (as [`read`]).
pub fn parse(text: &str) -> Result<Vec<[f64; 2]>> {
    points(&table_csv::parse(text, COLUMNS)?)
}

/// The points of `table`, checked; an error of point `i` names its line.
fn points(table: &Table) -> Result<Vec<[f64; 2]>> {
    let points: Vec<[f64; 2]> = table.points.iter().map(|&(v, f)| [v, f]).collect();
    FvMap::new(&points, Interpolation::default()).map_err(|e| at_line(table, e))?;
    Ok(points)
}

/// `e` of the table's point `table[i]` as the line of the file that holds it (`line 7: v, F =
/// [0.3, -5]: allowed is …`); an error of the whole table as it is.
fn at_line(table: &Table, e: InvalidValue) -> Error {
    let index = e
        .field
        .strip_prefix("table[")
        .and_then(|rest| rest.strip_suffix(']'))
        .and_then(|i| i.parse::<usize>().ok());
    match index {
        Some(i) => Error::Row {
            line: table.line(i),
            message: format!("`v, F` = {}: allowed is {}", e.value, e.allowed),
        },
        None => Error::message(format!(
            "{} ({} data rows): allowed is {}",
            e.value,
            table.points.len(),
            e.allowed
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_map_file_reads_with_its_header_and_refuses_a_bad_point_by_line() {
        let pts = parse("v [m/s], F [N]\n-1, -900\n0, 0\n\n# rebound\n1, 1500\n").unwrap();
        assert_eq!(pts, vec![[-1.0, -900.0], [0.0, 0.0], [1.0, 1500.0]]);
        let e = parse("v [m/s], F [N]\n-1, -900\n0, 0\n0.5, 1500\n1, 1200\n").unwrap_err();
        let e = format!("{e:#}");
        assert!(e.starts_with("line 5: `v, F` = [1, 1200]"), "{e}");
        assert!(e.contains("F increasing with v"), "{e}");
        let e = format!("{:#}", parse("v, F\n-1, -900\n1, 900\n").unwrap_err());
        assert!(
            e.contains("2 points (2 data rows)") && e.contains("at least 3"),
            "{e}"
        );
    }
}
