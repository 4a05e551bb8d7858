//! Building a twin-tube parameter set from a damper JSON file and `--set NAME=VALUE`
//! overrides: one path for both, so the same names are accepted and the same errors given.

use std::path::Path;

use damper::{CANONICAL_NAMES, TwinTubeParams};
use serde_json::{Map, Value};

use super::files::Files;
use crate::error::{Error, Result};

/// Reads `file` (a JSON object of canonical names; missing fields take the paper's values)
/// and applies `sets` (`NAME=VALUE`, SI) on top. Unknown names are errors that list the
/// valid ones; the result is validated. The file is read through `files`.
pub fn resolve(files: &Files, file: Option<&Path>, sets: &[String]) -> Result<TwinTubeParams> {
    let mut map = match file {
        Some(path) => read_object(files, path)?,
        None => Map::new(),
    };
    for set in sets {
        let (name, value) = parse_set(set)?;
        map.insert(name.to_string(), Value::from(value));
    }
    let invalid = |e: Error| match file {
        Some(p) => e.in_file("damper file", p),
        None => Error::InvalidSets { cause: Box::new(e) },
    };
    let params: TwinTubeParams =
        serde_json::from_value(Value::Object(map)).map_err(|e| invalid(e.into()))?;
    params.validate().map_err(|e| invalid(e.into()))?;
    Ok(params)
}

fn read_object(files: &Files, path: &Path) -> Result<Map<String, Value>> {
    let text = crate::formats::input::read_json_text(files, path, "damper file")?;
    let value: Value = crate::formats::json::parse(&text).map_err(|e| Error::FileNotJson {
        what: "damper file".into(),
        path: path.into(),
        cause: Box::new(e),
    })?;
    match value {
        Value::Object(map) => Ok(map),
        other => Err(Error::DamperFileNotObject {
            path: path.into(),
            found: crate::formats::json_path::kind(&other),
        }),
    }
}

/// Splits `NAME=VALUE`, checks the name is canonical and the value a finite number.
pub fn parse_set(set: &str) -> Result<(&str, f64)> {
    let refused = |problem: String| Error::Set {
        set: set.into(),
        problem,
    };
    let Some((name, value)) = set.split_once('=') else {
        return Err(refused("expected NAME=VALUE, e.g. --set pk=0".into()));
    };
    let name = name.trim();
    if !CANONICAL_NAMES.contains(&name) {
        return Err(refused(format!(
            "unknown parameter `{name}`; valid names are: {}",
            CANONICAL_NAMES.join(", ")
        )));
    }
    let v: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| refused(format!("value {value:?} is not a finite number (SI units)")))?;
    Ok((name, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_override_and_unknown_names_list_the_valid_ones() {
        let p = resolve(&Files::new(), None, &["pk=0".into(), "delta0 = 0.2".into()]).unwrap();
        assert_eq!(p.pk, 0.0);
        assert_eq!(p.delta0, 0.2);
        let e = resolve(&Files::new(), None, &["pkk=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown parameter `pkk`"), "{e}");
        assert!(e.contains("a_max_ba") && e.contains("bulk_modulus"), "{e}");
        let e = resolve(&Files::new(), None, &["pk=abc".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a finite number"), "{e}");
        let e = resolve(&Files::new(), None, &["pk".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected NAME=VALUE"), "{e}");
    }

    #[test]
    fn invalid_values_name_field_value_and_range() {
        let e = format!(
            "{:#}",
            resolve(&Files::new(), None, &["a1=-1e-4".into()]).unwrap_err()
        );
        assert!(e.contains("`a1` = -0.0001"), "{e}");
        assert!(e.contains("> 0"), "{e}");
    }

    #[test]
    fn files_fill_from_the_paper_and_reject_typos() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("soft.json");
        std::fs::write(&good, r#"{"pk": 1e5, "a_max_ab": 1.5e-5}"#).unwrap();
        let p = resolve(&Files::new(), Some(&good), &["pk=3e5".into()]).unwrap();
        assert_eq!(p.pk, 3e5, "--set wins over the file");
        assert_eq!(p.a_max_ab, 1.5e-5);
        assert_eq!(p.l, TwinTubeParams::paper().l);

        let typo = dir.path().join("typo.json");
        std::fs::write(&typo, r#"{"deltaO": 0.1}"#).unwrap();
        let e = format!(
            "{:#}",
            resolve(&Files::new(), Some(&typo), &[]).unwrap_err()
        );
        assert!(e.contains("typo.json"), "{e}");
        assert!(e.contains("unknown field `deltaO`"), "{e}");
        assert!(e.contains("`delta0`"), "{e}");

        let broken = dir.path().join("broken.json");
        std::fs::write(&broken, "{\"pk\": 1e5,\n  \"l\": }").unwrap();
        let e = format!(
            "{:#}",
            resolve(&Files::new(), Some(&broken), &[]).unwrap_err()
        );
        assert!(e.contains("broken.json") && e.contains("line 2"), "{e}");

        let array = dir.path().join("array.json");
        std::fs::write(&array, "[1, 2]").unwrap();
        let e = format!(
            "{:#}",
            resolve(&Files::new(), Some(&array), &[]).unwrap_err()
        );
        assert!(e.contains("must hold a JSON object"), "{e}");
    }
}
