//! Numeric CSV files of a fixed number of columns (measured strokes `t, x`; dyno runs
//! `t, x, F`), with errors that name the file and the line.

use std::io::{BufRead, Read};
use std::path::Path;

use crate::error::{Error, Result};
use crate::formats::files::Files;
use crate::formats::input;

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

/// Most data rows of a table: 10 million (a 1000 s stroke at 10 kHz), about 480 MB in
/// memory with the interpolant.
pub const MAX_ROWS: usize = 10_000_000;

/// Longest line of a table [bytes] (two numbers need a few dozen).
pub const MAX_LINE_BYTES: usize = 1024;

/// Parses two numeric columns described by `columns` (e.g. `"time [s], stroke [m]"`, used
/// in messages). A first row that is not numeric is a header; blank lines and lines
/// starting with `#` are skipped.
///
/// Written by hand rather than with the `csv` crate: its record positions skip blank lines,
/// so the line numbers in error messages would be wrong after one.
pub fn parse(text: &str, columns: &str) -> Result<Table> {
    parse_reader(text.as_bytes(), columns)
}

/// As [`parse`], reading line by line from `reader` (bounded memory: at most [`MAX_ROWS`]
/// rows of at most [`MAX_LINE_BYTES`] each are held).
pub fn parse_reader(reader: impl BufRead, columns: &str) -> Result<Table> {
    let rows = parse_rows::<2>(reader, columns)?;
    Ok(Table {
        points: rows.rows.iter().map(|r| (r[0], r[1])).collect(),
        lines: rows.lines,
    })
}

/// The rows of an `N`-column CSV, with the 1-based line of each row.
#[derive(Debug, Clone, PartialEq)]
pub struct Rows<const N: usize> {
    /// The values of each row.
    pub rows: Vec<[f64; N]>,
    /// Line number of each row in the file.
    pub lines: Vec<u64>,
}

impl<const N: usize> Rows<N> {
    /// The line of row `index` (0 if out of range).
    pub fn line(&self, index: usize) -> u64 {
        self.lines.get(index).copied().unwrap_or(0)
    }
}

/// `N` in words, for messages.
fn count_word(n: usize) -> String {
    match n {
        2 => "two".into(),
        3 => "three".into(),
        n => n.to_string(),
    }
}

/// As [`parse_reader`] for `N` numeric columns.
pub fn parse_rows<const N: usize>(reader: impl BufRead, columns: &str) -> Result<Rows<N>> {
    parse_rows_limited::<N>(reader, columns, MAX_ROWS)
}

/// As [`parse_rows`], refusing a table of more than `max_rows` rows (at most [`MAX_ROWS`])
/// as soon as it reaches them: a format with a smaller limit never holds more in memory.
pub fn parse_rows_limited<const N: usize>(
    mut reader: impl BufRead,
    columns: &str,
    max_rows: usize,
) -> Result<Rows<N>> {
    let max_rows = max_rows.min(MAX_ROWS);
    let mut table = Rows::<N> {
        rows: Vec::new(),
        lines: Vec::new(),
    };
    let words = count_word(N);
    let mut seen_row = false;
    let mut buf = Vec::with_capacity(128);
    let mut line: u64 = 0;
    loop {
        buf.clear();
        let limit = MAX_LINE_BYTES as u64 + 1;
        let n = (&mut reader)
            .take(limit)
            .read_until(b'\n', &mut buf)
            .map_err(|cause| Error::ReadLine {
                line: line + 1,
                cause,
            })?;
        if n == 0 {
            break;
        }
        line += 1;
        let row_error = |message: String| Error::Row { line, message };
        if buf.last() != Some(&b'\n') && n as u64 == limit {
            return Err(row_error(format!(
                "longer than {MAX_LINE_BYTES} bytes (allowed for {words} numbers)"
            )));
        }
        if line == 1 && buf.starts_with(b"\xEF\xBB\xBF") {
            return Err(row_error(
                "the file starts with a UTF-8 byte-order mark (BOM), which would be read as \
                 part of the first row: save it as UTF-8 without BOM"
                    .into(),
            ));
        }
        let Ok(raw) = std::str::from_utf8(&buf) else {
            return Err(row_error(format!("not UTF-8 text ({columns})")));
        };
        let row = raw.trim();
        if row.is_empty() || row.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != N {
            return Err(row_error(format!(
                "expected {N} columns ({columns}), found {}",
                fields.len()
            )));
        }
        let mut values = [0.0; N];
        let parsed = fields
            .iter()
            .zip(values.iter_mut())
            .all(|(f, v)| f.parse::<f64>().map(|x| *v = x).is_ok());
        if parsed {
            if table.rows.len() == max_rows {
                return Err(row_error(format!(
                    "more than {max_rows} rows (the most a table may hold)"
                )));
            }
            table.rows.push(values);
            table.lines.push(line);
        } else if !seen_row && !looks_numeric(fields[0]) {
            // header row: free text, but a unit it names must be the column's SI unit
            header_units(&fields, columns).map_err(row_error)?;
        } else {
            return Err(row_error(format!(
                "`{}` is not {words} numbers ({columns})",
                fields.join(", ").escape_debug()
            )));
        }
        seen_row = true;
    }
    Ok(table)
}

/// The units a header may name for a column whose SI unit is `si` (as `columns` writes it:
/// `m/s`, `N`, `s`, `m`): the SI unit's spellings and the other units of its dimension,
/// lower case, `/` as `_`. A unit outside these (or none) is not read as one.
fn units_of(si: &str) -> Option<(&'static [&'static str], &'static [&'static str])> {
    Some(match si {
        "m/s" => (
            &["m_s", "mps"][..],
            &[
                "mm_s", "cm_s", "km_h", "kmh", "kph", "in_s", "ips", "ft_s", "mph",
            ][..],
        ),
        "N" => (
            &["n"][..],
            &["kn", "lbf", "lb", "lbs", "kgf", "dan", "kip"][..],
        ),
        "s" => (&["s", "sec"][..], &["ms", "us", "µs", "min", "h", "hr"][..]),
        "m" => (
            &["m"][..],
            &["mm", "cm", "um", "µm", "in", "inch", "ft"][..],
        ),
        _ => return None,
    })
}

/// Refuses a header that names a unit other than its column's SI unit (`F_kN`, `x [mm]`,
/// `t_ms`: the numbers would be read as newtons, metres and seconds, silently 1000 times off).
/// The unit is read from brackets (`F [kN]`, `v (mm/s)`) or a suffix after `_` (`f_kn`,
/// `v_m_s`); a header naming no unit of the column's dimension is free text.
fn header_units(fields: &[&str], columns: &str) -> std::result::Result<(), String> {
    for (k, (field, column)) in fields.iter().zip(columns.split(',')).enumerate() {
        let Some(si) = column
            .split_once('[')
            .and_then(|(_, r)| r.split_once(']'))
            .map(|(u, _)| u)
        else {
            continue;
        };
        let Some((si_names, others)) = units_of(si) else {
            continue;
        };
        let lower = field.to_lowercase().replace('/', "_");
        let bracketed = lower
            .split_once(['[', '('])
            .and_then(|(_, r)| r.split_once([']', ')']))
            .map(|(u, _)| u.replace(' ', ""));
        let mut names: Vec<&str> = si_names.iter().chain(others).copied().collect();
        names.sort_by_key(|n| std::cmp::Reverse(n.len()));
        // a suffix that is also a word (`x_in`: input; `t_min`; `f_lb`) names a unit only in
        // brackets
        const WORDS: [&str; 9] = ["in", "inch", "ft", "min", "h", "hr", "us", "lb", "dan"];
        let unit = match &bracketed {
            Some(u) => names.iter().find(|n| *n == u).copied(),
            None => names
                .iter()
                .filter(|n| !WORDS.contains(n))
                .find(|n| lower.ends_with(&format!("_{n}")))
                .copied(),
        };
        if let Some(u) = unit.filter(|u| others.contains(u)) {
            // the unit as written (`kN`, `mm/s`), where the lower case kept the bytes
            let written = if bracketed.is_some() {
                field
                    .split_once(['[', '('])
                    .and_then(|(_, r)| r.split_once([']', ')']))
                    .map(|(w, _)| w.trim())
            } else {
                field.get(field.len().saturating_sub(u.len())..)
            };
            let u = written.filter(|w| !w.is_empty()).unwrap_or(u);
            return Err(format!(
                "column {} of the header, `{}`, names the unit {u}, but the file is read in SI \
                 units ({}): convert the column to {si}",
                k + 1,
                field.escape_debug(),
                columns.trim()
            ));
        }
    }
    Ok(())
}

/// Reads and parses an `N`-column CSV file as a stream of rows (a regular file of at most
/// [`input::MAX_CSV_BYTES`]).
pub fn read_rows<const N: usize>(
    files: &Files,
    path: &Path,
    what: &str,
    columns: &str,
) -> Result<Rows<N>> {
    let reader = input::open(files, path, &format!("{what} file"), input::MAX_CSV_BYTES)?;
    parse_rows::<N>(reader, columns).map_err(|e| e.in_file(format!("{what} file"), path))
}

/// Reads and parses a two-column CSV file as a stream of rows (a regular file of at most
/// [`input::MAX_CSV_BYTES`]).
pub fn read(files: &Files, path: &Path, what: &str, columns: &str) -> Result<Table> {
    let reader = input::open(files, path, &format!("{what} file"), input::MAX_CSV_BYTES)?;
    parse_reader(reader, columns).map_err(|e| e.in_file(format!("{what} file"), path))
}

/// As [`read`], refusing more than `max_rows` rows as soon as they are read.
pub fn read_limited(
    files: &Files,
    path: &Path,
    what: &str,
    columns: &str,
    max_rows: usize,
) -> Result<Table> {
    let reader = input::open(files, path, &format!("{what} file"), input::MAX_CSV_BYTES)?;
    parse_rows_limited::<2>(reader, columns, max_rows)
        .map(|rows| Table {
            points: rows.rows.iter().map(|r| (r[0], r[1])).collect(),
            lines: rows.lines,
        })
        .map_err(|e| e.in_file(format!("{what} file"), path))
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
    fn a_byte_order_mark_has_its_own_message() {
        let e = parse("\u{feff}t,x\n0,0\n0.001,0.01\n", "t [s], x [m]").unwrap_err();
        assert!(format!("{e:#}").contains("byte-order mark"), "{e:#}");
        let e = parse("\u{feff}0,0\n0.001,0.01\n", "t [s], x [m]").unwrap_err();
        assert!(format!("{e:#}").contains("byte-order mark"), "{e:#}");
    }

    /// A header naming another unit than the column's SI one is refused (a map in kN was
    /// read as newtons: a damper 1000 times too soft; a dyno run in ms and mm passed `check`);
    /// SI units and free text pass.
    #[test]
    fn a_header_in_other_units_is_refused_naming_the_column() {
        let map = "v [m/s], F [N]";
        for header in [
            "v [m/s], F [N]",
            "v_m_s,f_n",
            "velocity,force",
            "v (m/s), F (N)",
            "v,F",
            "v_ms,f_lb",
        ] {
            let t = parse(&format!("{header}\n-1,-900\n0,0\n1,900\n"), map).unwrap();
            assert_eq!(t.points.len(), 3, "{header}");
        }
        for (header, column, unit) in [
            ("v_m_s,F_kN", 2, "kN"),
            ("v [mm/s], F [N]", 1, "mm/s"),
            ("v (km/h), F [N]", 1, "km/h"),
            ("v, F [lbf]", 2, "lbf"),
        ] {
            let e = format!(
                "{:#}",
                parse(&format!("{header}\n-1,-1\n0,0\n1,1.5\n"), map).unwrap_err()
            );
            assert!(
                e.starts_with(&format!("line 1: column {column} of the header"))
                    && e.contains(&format!(
                        "names the unit {unit}, but the file is read in SI"
                    )),
                "{header}: {e}"
            );
        }
        let run = "time [s], stroke [m], force [N]";
        let e = parse_rows::<3>("t_ms,x_mm,f_kn\n0,1,2\n".as_bytes(), run).unwrap_err();
        assert!(
            format!("{e:#}").contains("column 1 of the header, `t_ms`, names the unit ms"),
            "{e:#}"
        );
        let e = parse_rows::<3>("t_s,x_mm,f_n\n0,1,2\n".as_bytes(), run).unwrap_err();
        assert!(
            format!("{e:#}").contains("convert the column to m"),
            "{e:#}"
        );
        assert!(parse_rows::<3>("t_s,x_m,f_n\n0,1,2\n".as_bytes(), run).is_ok());
        // a suffix that is also a word is no unit (`x_in` an input); in brackets it is one
        assert!(parse_rows::<3>("t_min,x_in,f_dan\n0,1,2\n".as_bytes(), run).is_ok());
        let e = parse_rows::<3>("t [min],x,f\n0,1,2\n".as_bytes(), run).unwrap_err();
        assert!(format!("{e:#}").contains("names the unit min"), "{e:#}");
    }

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
        let long = format!("0,0\n{}\n", "1".repeat(5000));
        let e = parse(&long, "t, x").unwrap_err().to_string();
        assert!(e.starts_with("line 2: longer than 1024 bytes"), "{e}");
        let e = parse_reader(&b"0,0\n\xff,1\n"[..], "t, x")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("line 2: not UTF-8"), "{e}");
    }
}
