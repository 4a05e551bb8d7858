//! The JSON Schema of the scenario format (`qcar schema`), derived from the types with
//! schemars, so it cannot drift from what the parser accepts.

use schemars::Schema;
use serde_json::Value;

use super::ScenarioFile;
use super::json_path::PathStep;

/// The schema of a scenario file. Integers carry the bounds of their Rust type (`format`
/// `uint64` gets `maximum` 18446744073709551615), so that the schema refuses what the parser
/// refuses and [`refine_error_path`] finds an out-of-range `road.seed`.
pub fn scenario_schema() -> Schema {
    let mut schema = schemars::schema_for!(ScenarioFile);
    for v in schema.ensure_object().values_mut() {
        bound_integers(v);
    }
    schema
}

/// Adds `minimum` and `maximum` to every integer schema whose `format` names a Rust integer
/// type, where they are missing.
fn bound_integers(v: &mut Value) {
    match v {
        Value::Object(o) => {
            let bounds: Option<(Value, Value)> = match o.get("format").and_then(Value::as_str) {
                Some("uint8") => Some((0.into(), u8::MAX.into())),
                Some("uint16") => Some((0.into(), u16::MAX.into())),
                Some("uint32") => Some((0.into(), u32::MAX.into())),
                Some("uint64") => Some((0.into(), u64::MAX.into())),
                Some("uint") => Some((0.into(), (usize::MAX as u64).into())),
                Some("int8") => Some((i8::MIN.into(), i8::MAX.into())),
                Some("int16") => Some((i16::MIN.into(), i16::MAX.into())),
                Some("int32") => Some((i32::MIN.into(), i32::MAX.into())),
                Some("int64") => Some((i64::MIN.into(), i64::MAX.into())),
                Some("int") => Some(((isize::MIN as i64).into(), (isize::MAX as i64).into())),
                _ => None,
            };
            if let Some((lo, hi)) = bounds {
                o.entry("minimum").or_insert(lo);
                o.entry("maximum").or_insert(hi);
            }
            for child in o.values_mut() {
                bound_integers(child);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(bound_integers),
        _ => {}
    }
}

/// Refines the location of a scenario error that serde could only place at `path` (serde
/// buffers internally tagged enums such as a road, which hides where inside them the error
/// is): from `path`, walks the value and the schema together — a tagged `oneOf` picks the
/// variant named by its tag — and descends into the first child that does not match its
/// schema, as deep as that goes. Returns the refined path, e.g. `road.sections[2].height_m`
/// for `road`.
pub fn refine_error_path(value: &Value, path: &[PathStep]) -> Vec<PathStep> {
    let root = scenario_schema().to_value();
    let mut steps = path.to_vec();
    let mut schema = root.clone();
    let mut node = value;
    for step in path {
        let Some(next) = child(&root, &schema, node, step) else {
            return steps;
        };
        schema = next.0;
        node = next.1;
    }
    // descend while exactly where the value breaks its schema can be narrowed down
    for _ in 0..64 {
        let Some((step, s, n)) = failing_child(&root, &schema, node) else {
            break;
        };
        steps.push(step);
        schema = s;
        node = n;
    }
    steps
}

/// `schema` with `$ref` and `allOf` folded in (siblings win), and a tagged `oneOf` / `anyOf`
/// resolved to the alternative `value` selects.
fn resolve(root: &Value, schema: &Value, value: &Value) -> Value {
    let mut s = schema.clone();
    for _ in 0..16 {
        let Some(obj) = s.as_object().cloned() else {
            return s;
        };
        if let Some(r) = obj.get("$ref").and_then(Value::as_str) {
            let target = r
                .strip_prefix("#/$defs/")
                .and_then(|name| root["$defs"].get(name))
                .cloned()
                .unwrap_or(Value::Bool(true));
            let mut merged = target.as_object().cloned().unwrap_or_default();
            for (k, v) in obj {
                if k != "$ref" {
                    merged.insert(k, v);
                }
            }
            s = Value::Object(merged);
            continue;
        }
        if let Some(all) = obj.get("allOf").and_then(Value::as_array) {
            let mut merged = obj.clone();
            merged.remove("allOf");
            for part in all {
                let part = resolve(root, part, value);
                for (k, v) in part.as_object().cloned().unwrap_or_default() {
                    match (merged.get_mut(&k), v) {
                        (Some(Value::Object(a)), Value::Object(b)) => a.extend(b),
                        (_, v) => {
                            merged.insert(k, v);
                        }
                    }
                }
            }
            s = Value::Object(merged);
            continue;
        }
        let alternatives = obj
            .get("oneOf")
            .or_else(|| obj.get("anyOf"))
            .and_then(Value::as_array);
        if let Some(alts) = alternatives {
            let resolved: Vec<Value> = alts.iter().map(|a| resolve(root, a, value)).collect();
            if let Some(c) = resolved.iter().find(|a| selects(a, value)) {
                return c.clone();
            }
            // an unknown tag cannot be narrowed down; an untagged option (`T` or null) can
            if !resolved.iter().any(|a| !tags(a).is_empty())
                && let Some(c) = resolved
                    .iter()
                    .find(|a| a.get("type") != Some(&"null".into()))
            {
                return c.clone();
            }
            return s;
        }
        return s;
    }
    s
}

/// Whether `alternative` is the one `value` selects: its tag (a property with a `const`)
/// matches, or (untagged) it accepts the value.
fn selects(alternative: &Value, value: &Value) -> bool {
    let tags = tags(alternative);
    if tags.is_empty() {
        return value.is_object() && alternative.get("type") == Some(&Value::from("object"));
    }
    tags.iter().all(|(k, c)| value.get(k.as_str()) == Some(*c))
}

/// The tag properties of an alternative: `(key, const value)`.
fn tags(alternative: &Value) -> Vec<(&String, &Value)> {
    alternative
        .get("properties")
        .and_then(Value::as_object)
        .map(|p| {
            p.iter()
                .filter_map(|(k, v)| v.get("const").map(|c| (k, c)))
                .collect()
        })
        .unwrap_or_default()
}

/// The schema and value one step down.
fn child<'v>(
    root: &Value,
    schema: &Value,
    value: &'v Value,
    step: &PathStep,
) -> Option<(Value, &'v Value)> {
    let s = resolve(root, schema, value);
    match step {
        PathStep::Key(k) => {
            let v = value.get(k.as_str())?;
            let sub = s.get("properties").and_then(|p| p.get(k.as_str()))?;
            Some((sub.clone(), v))
        }
        PathStep::Index(i) => {
            let v = value.get(*i)?;
            let sub = s
                .get("prefixItems")
                .and_then(|p| p.get(*i))
                .or_else(|| s.get("items"))?;
            Some((sub.clone(), v))
        }
    }
}

/// Whether `value` satisfies `schema` (with the root's definitions in scope).
fn valid(root: &Value, schema: &Value, value: &Value) -> bool {
    let mut doc = match schema {
        Value::Object(o) => o.clone(),
        Value::Bool(b) => return *b,
        _ => return true,
    };
    doc.insert("$defs".into(), root["$defs"].clone());
    if let Some(s) = root.get("$schema") {
        doc.insert("$schema".into(), s.clone());
    }
    match jsonschema::validator_for(&Value::Object(doc)) {
        Ok(v) => v.is_valid(value),
        Err(_) => true,
    }
}

/// The first child of `value` (object member or array element) that breaks its schema.
fn failing_child<'v>(
    root: &Value,
    schema: &Value,
    value: &'v Value,
) -> Option<(PathStep, Value, &'v Value)> {
    let steps: Vec<PathStep> = match value {
        Value::Object(o) => o.keys().cloned().map(PathStep::Key).collect(),
        Value::Array(a) => (0..a.len()).map(PathStep::Index).collect(),
        _ => return None,
    };
    steps.into_iter().find_map(|step| {
        let (s, v) = child(root, schema, value, &step)?;
        (!valid(root, &s, v)).then_some((step, s, v))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_names_every_top_level_field() {
        let s = scenario_schema().to_value();
        let props = s["properties"].as_object().unwrap();
        for key in [
            "name",
            "vehicle",
            "damper",
            "road",
            "eusama",
            "speed_m_s",
            "solver",
        ] {
            assert!(props.contains_key(key), "{key}");
        }
        assert_eq!(s["additionalProperties"], Value::Bool(false));
    }
}
