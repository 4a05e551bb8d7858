//! Field paths into a scenario's JSON, `vehicle.bump_stop.clearance_m` or
//! `road.sections[2].height_m`: the one path type of the scenario errors (where a value is
//! wrong) and of the batch files (which value a case sets).

use std::fmt::Write as _;

use crate::error::{Error, Result};
use serde_json::{Map, Value};

/// One step of a path into a scenario document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathStep {
    /// An object key.
    Key(String),
    /// An array index (0-based).
    Index(usize),
}

/// Formats a path the way users write it: `road.sections[2].height_m`.
pub fn format_path(steps: &[PathStep]) -> String {
    let mut out = String::new();
    for s in steps {
        match s {
            PathStep::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            PathStep::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Parses `vehicle.bump_stop.clearance_m` or `road.sections[2].height_m`.
pub fn parse_path(path: &str) -> Result<Vec<PathStep>> {
    let bad = || Error::NotFieldPath { path: path.into() };
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err(bad());
        }
        steps.push(PathStep::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(bad)?;
            let i: usize = rest
                .get(1..close)
                .and_then(|s| s.parse().ok())
                .ok_or_else(bad)?;
            if !rest.starts_with('[') {
                return Err(bad());
            }
            steps.push(PathStep::Index(i));
            rest = &rest[close + 1..];
        }
    }
    Ok(steps)
}

/// Sets `value` at `path` in `root`, creating missing objects on the way; `null` removes the
/// field.
pub fn set_path(root: &mut Value, path: &str, value: Value) -> Result<()> {
    let steps = parse_path(path)?;
    let mut here = root;
    let mut walked = String::new();
    let (last, init) = steps.split_last().expect("a path has a step");
    for step in init {
        here = match step {
            PathStep::Key(k) => {
                let kind = kind(here);
                let obj = here.as_object_mut().ok_or_else(|| Error::PathNotObject {
                    at: walked.clone(),
                    kind,
                    key: k.clone(),
                })?;
                let _ = write!(walked, "{}{k}", if walked.is_empty() { "" } else { "." });
                obj.entry(k.clone())
                    .or_insert_with(|| Value::Object(Map::new()))
            }
            PathStep::Index(i) => {
                let kind = kind(here);
                let arr = here.as_array_mut().ok_or_else(|| Error::PathNotList {
                    at: walked.clone(),
                    kind,
                })?;
                let len = arr.len();
                let _ = write!(walked, "[{i}]");
                arr.get_mut(*i).ok_or_else(|| Error::PathIndex {
                    at: walked.clone(),
                    len,
                })?
            }
        };
    }
    match last {
        PathStep::Key(k) => {
            let kind = kind(here);
            let obj = here.as_object_mut().ok_or_else(|| Error::PathNotObject {
                at: if walked.is_empty() {
                    "the scenario".into()
                } else {
                    walked.clone()
                },
                kind,
                key: k.clone(),
            })?;
            if value.is_null() {
                obj.remove(k);
            } else {
                obj.insert(k.clone(), value);
            }
        }
        PathStep::Index(i) => {
            let kind = kind(here);
            let arr = here.as_array_mut().ok_or_else(|| Error::PathNotList {
                at: walked.clone(),
                kind,
            })?;
            let len = arr.len();
            if *i >= len {
                return Err(Error::PathIndex {
                    at: format!("{walked}[{i}]"),
                    len,
                });
            }
            if value.is_null() {
                arr.remove(*i);
            } else {
                arr[*i] = value;
            }
        }
    }
    Ok(())
}

/// What kind of JSON value `v` is, for messages ("a number", "a list", …).
pub fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_set_nested_fields_create_objects_and_null_removes() {
        let mut v: Value = serde_json::json!({"vehicle": {"preset": "hrovat"},
            "road": {"sections": [{"h": 1}, {"h": 2}]}, "speed_m_s": 3});
        set_path(&mut v, "vehicle.bump_stop.clearance_m", 0.05.into()).unwrap();
        set_path(&mut v, "road.sections[1].h", 7.into()).unwrap();
        set_path(&mut v, "speed_m_s", Value::Null).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"vehicle": {"preset": "hrovat", "bump_stop": {"clearance_m": 0.05}},
                "road": {"sections": [{"h": 1}, {"h": 7}]}})
        );
        let e = set_path(&mut v, "road.sections[5].h", 1.into()).unwrap_err();
        assert!(e.to_string().contains("only 2 entries"), "{e}");
        let e = set_path(&mut v, "vehicle.preset.x", 1.into()).unwrap_err();
        assert!(
            e.to_string().contains("`vehicle.preset` is a string"),
            "{e}"
        );
        assert!(parse_path("a..b").is_err() && parse_path("a[x]").is_err());
    }

    #[test]
    fn parsed_paths_format_back() {
        for p in [
            "vehicle.bump_stop.clearance_m",
            "road.sections[2].height_m",
            "a[0][1].b",
        ] {
            assert_eq!(format_path(&parse_path(p).unwrap()), p);
        }
    }
}
