//! Reading a measured road profile `distance, height` from CSV into a road description, with
//! errors that name the file and the line.

use std::path::Path;

use anyhow::{Context, Result};
use vehicle::RoadSpec;

use crate::table_csv::{self, Table};

const COLUMNS: &str = "distance [m], height [m]";

/// Reads `distance [m], height [m]` rows (see [`table_csv::parse`] for the format) and
/// validates them as a measured profile.
pub fn read(path: &Path) -> Result<RoadSpec> {
    let table = table_csv::read(path, "road profile", COLUMNS)?;
    build(&table).with_context(|| format!("invalid road profile file {}", path.display()))
}

/// Parses the text of a road profile CSV.
pub fn parse(text: &str) -> Result<RoadSpec> {
    build(&table_csv::parse(text, COLUMNS)?)
}

fn build(table: &Table) -> Result<RoadSpec> {
    let spec = RoadSpec::Measured {
        points: table.points.clone(),
    };
    spec.validate().map_err(|e| match e.point_index() {
        Some(i) => anyhow::anyhow!("line {}: {e}", table.line(i)),
        None => anyhow::anyhow!(e),
    })?;
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_profile_is_read_and_interpolated() {
        let spec = parse("distance_m,height_m\n0,0\n1,0.01\n2,0\n").unwrap();
        let road = spec.build().unwrap();
        assert!((road.profile(1.0).0 - 0.01).abs() < 1e-12);
    }

    #[test]
    fn unsorted_or_malformed_rows_name_the_line() {
        let e = parse("distance_m,height_m\n0,0\n2,0.01\n1,0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("line 4: invalid road `points[2].distance_m` = 1"),
            "{e}"
        );
        let e = parse("distance_m,height_m\n0,0\n\n1,x\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "line 4: `1, x` is not two numbers (distance [m], height [m])"
        );
        let e = parse("0,0\n1,inf\n").unwrap_err().to_string();
        assert!(
            e.starts_with("line 2: invalid road `points[1].height_m`"),
            "{e}"
        );
        let e = parse("0,0\n").unwrap_err().to_string();
        assert!(e.contains("points") && e.contains("2"), "{e}");
    }
}
