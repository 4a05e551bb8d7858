//! Reading a measured stroke `t, x` from CSV, with errors that name the file and line.

use std::path::Path;

use anyhow::{Context, Result, bail};
use damper::excitation::{StrokeTable, TableError};

/// Reads `t [s], x [m]` rows. A first row that is not numeric is taken as a header; blank
/// lines and lines starting with `#` are skipped.
pub fn read(path: &Path) -> Result<StrokeTable> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read stroke file {}", path.display()))?;
    parse(&text).with_context(|| format!("invalid stroke file {}", path.display()))
}

/// Parses the text of a stroke CSV (see [`read`]).
pub fn parse(text: &str) -> Result<StrokeTable> {
    let mut points = Vec::new();
    let mut lines = Vec::new();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    for record in reader.records() {
        let record = record.context("malformed CSV")?;
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if record.len() != 2 {
            bail!(
                "line {line}: expected 2 columns `t, x` (time [s], stroke [m]), found {}",
                record.len()
            );
        }
        let t = record[0].parse::<f64>();
        let x = record[1].parse::<f64>();
        match (t, x) {
            (Ok(t), Ok(x)) => {
                points.push((t, x));
                lines.push(line);
            }
            _ if points.is_empty() && lines.is_empty() && !looks_numeric(&record[0]) => {
                // header row
                lines.push(0);
                lines.clear();
            }
            _ => bail!(
                "line {line}: `{}, {}` is not two numbers (time [s], stroke [m])",
                &record[0],
                &record[1]
            ),
        }
    }
    StrokeTable::new(&points).map_err(|e| {
        let at = |i: usize| lines.get(i).copied().unwrap_or(0);
        match e {
            TableError::NonFinite { index, .. } | TableError::NotIncreasing { index, .. } => {
                anyhow::anyhow!("line {}: {e}", at(index))
            }
            TableError::NotFromZero(_) => anyhow::anyhow!("line {}: {e}", at(0)),
            TableError::TooShort(_) => anyhow::anyhow!(e),
        }
    })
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
    fn header_comments_and_rows() {
        let t = parse("# measured\nt_s, x_m\n0, 0\n0.01, 0.001\n\n0.02, 0.002\n").unwrap();
        assert_eq!(t.times().len(), 3);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("t,x\n0,0\n0.01,abc\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "line 3: `0.01, abc` is not two numbers (time [s], stroke [m])"
        );
        let e = parse("0,0\n0.01\n").unwrap_err().to_string();
        assert!(e.starts_with("line 2: expected 2 columns"), "{e}");
        let e = parse("t,x\n0,0\n0.02,0\n0.01,0\n").unwrap_err().to_string();
        assert!(e.starts_with("line 4: point 2: time 0.01 s"), "{e}");
        let e = parse("0.5,0\n0.6,0\n").unwrap_err().to_string();
        assert!(
            e.starts_with("line 1: the first point must be at t = 0"),
            "{e}"
        );
    }
}
