//! Two-column numeric CSV files (measured strokes `t, x`), with errors that name the file and
//! the line.

use std::path::Path;

use anyhow::{Context, Result, bail};

/// The rows of a two-column CSV, with the 1-based line of each row.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// `(first, second)` column values.
    pub points: Vec<(f64, f64)>,
    /// Line number of each point in the file.
    pub lines: Vec<u64>,
}

impl Table {
    /// The line of point `index` (0 if out of range).
    pub fn line(&self, index: usize) -> u64 {
        self.lines.get(index).copied().unwrap_or(0)
    }
}

/// Parses two numeric columns described by `columns` (e.g. `"time [s], stroke [m]"`, used
/// in messages). A first row that is not numeric is a header; blank lines and lines
/// starting with `#` are skipped.
///
/// Written by hand rather than with the `csv` crate: its record positions skip blank lines,
/// so the line numbers in error messages would be wrong after one.
pub fn parse(text: &str, columns: &str) -> Result<Table> {
    let mut table = Table {
        points: Vec::new(),
        lines: Vec::new(),
    };
    let mut seen_row = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i as u64 + 1;
        let row = raw.trim();
        if row.is_empty() || row.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            bail!(
                "line {line}: expected 2 columns ({columns}), found {}",
                fields.len()
            );
        }
        match (fields[0].parse::<f64>(), fields[1].parse::<f64>()) {
            (Ok(a), Ok(b)) => {
                table.points.push((a, b));
                table.lines.push(line);
            }
            _ if !seen_row && !looks_numeric(fields[0]) => {} // header row
            _ => bail!(
                "line {line}: `{}, {}` is not two numbers ({columns})",
                fields[0],
                fields[1]
            ),
        }
        seen_row = true;
    }
    Ok(table)
}

/// Reads and parses a two-column CSV file.
pub fn read(path: &Path, what: &str, columns: &str) -> Result<Table> {
    crate::formats::atomic::register_input(path);
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read {what} file {}", path.display()))?;
    parse(&text, columns).with_context(|| format!("invalid {what} file {}", path.display()))
}

fn looks_numeric(s: &str) -> bool {
    s.chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '+' || c == '.')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_comments_and_rows_with_their_lines() {
        let t = parse(
            "# measured\nt_s, x_m\n0, 0\n0.01, 0.001\n\n0.02, 0.002\n",
            "t, x",
        )
        .unwrap();
        assert_eq!(t.points.len(), 3);
        assert_eq!(t.lines, vec![3, 4, 6]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("t,x\n0,0\n0.01,abc\n", "time [s], stroke [m]")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "line 3: `0.01, abc` is not two numbers (time [s], stroke [m])"
        );
        let e = parse("0,0\n0.01\n", "t, x").unwrap_err().to_string();
        assert!(e.starts_with("line 2: expected 2 columns"), "{e}");
    }
}
