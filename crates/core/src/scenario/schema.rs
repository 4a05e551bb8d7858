//! The JSON Schema of the scenario format (`qcar schema`), derived from the types with
//! schemars, so it cannot drift from what the parser accepts.

use std::cmp::Ordering;

use schemars::Schema;
use serde_json::Value;

use super::ScenarioFile;
use crate::formats::json_path::PathStep;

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

/// Whether `value` satisfies `schema` (`root` holds the definitions that `$ref` names).
///
/// Only the keywords that schemars writes for the scenario types are checked: `type`,
/// `const`, `enum`, `properties`, `required`, `additionalProperties`, `items`,
/// `prefixItems`, `minItems`, `maxItems`, `minimum`, `maximum`, `exclusiveMinimum`,
/// `exclusiveMaximum`, `$ref`, `allOf`, `anyOf`, `oneOf` and `not`; annotations
/// (`description`, `default`, `title`) and `format` (whose integer bounds
/// [`scenario_schema`] wrote out as `minimum` and `maximum`) are not constraints. This is
/// not a general JSON Schema validator, and need not be one: it only tells
/// [`refine_error_path`] which child of a value serde refused is the one that breaks its
/// schema, on the schema this module derives itself (a general validator, the `jsonschema`
/// crate, cost some 60 CPU-seconds and 40 crates of every build for that).
fn valid(root: &Value, schema: &Value, value: &Value) -> bool {
    valid_at(root, schema, value, 0)
}

/// [`valid`], `depth` references deep (a `$ref` cycle that does not descend into the value
/// ends at 64).
fn valid_at(root: &Value, schema: &Value, value: &Value, depth: usize) -> bool {
    let s = match schema {
        Value::Bool(b) => return *b,
        Value::Object(s) => s,
        _ => return true,
    };
    if depth > 64 {
        return true;
    }
    let ok = |sub: &Value| valid_at(root, sub, value, depth + 1);
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let target = r
            .strip_prefix("#/$defs/")
            .and_then(|name| root["$defs"].get(name));
        if target.is_some_and(|t| !ok(t)) {
            return false;
        }
    }
    let list = |key: &str| s.get(key).and_then(Value::as_array);
    if list("allOf").is_some_and(|a| !a.iter().all(ok))
        || list("anyOf").is_some_and(|a| !a.iter().any(ok))
        || list("oneOf").is_some_and(|a| a.iter().filter(|x| ok(x)).count() != 1)
        || s.get("not").is_some_and(ok)
        || s.get("const").is_some_and(|c| c != value)
        || list("enum").is_some_and(|e| !e.contains(value))
    {
        return false;
    }
    if let Some(t) = s.get("type") {
        let types: Vec<&str> = match t {
            Value::String(one) => vec![one.as_str()],
            Value::Array(many) => many.iter().filter_map(Value::as_str).collect(),
            _ => Vec::new(),
        };
        if !types.is_empty() && !types.iter().any(|t| has_type(value, t)) {
            return false;
        }
    }
    match value {
        Value::Number(n) => {
            let bound = |key: &str, holds: fn(Ordering) -> bool| {
                s.get(key)
                    .and_then(Value::as_number)
                    .is_none_or(|b| compare(n, b).is_none_or(holds))
            };
            bound("minimum", |o| o != Ordering::Less)
                && bound("maximum", |o| o != Ordering::Greater)
                && bound("exclusiveMinimum", |o| o == Ordering::Greater)
                && bound("exclusiveMaximum", |o| o == Ordering::Less)
        }
        Value::Array(items) => {
            let count = |key: &str| s.get(key).and_then(Value::as_u64);
            if count("minItems").is_some_and(|m| (items.len() as u64) < m)
                || count("maxItems").is_some_and(|m| (items.len() as u64) > m)
            {
                return false;
            }
            let prefix = list("prefixItems").map_or(&[][..], Vec::as_slice);
            items.iter().enumerate().all(|(i, item)| {
                match prefix.get(i).or_else(|| s.get("items")) {
                    Some(sub) => valid_at(root, sub, item, depth + 1),
                    None => true,
                }
            })
        }
        Value::Object(members) => {
            let properties = s.get("properties").and_then(Value::as_object);
            if list("required").is_some_and(|r| {
                r.iter()
                    .filter_map(Value::as_str)
                    .any(|k| !members.contains_key(k))
            }) {
                return false;
            }
            members.iter().all(|(k, v)| {
                match properties
                    .and_then(|p| p.get(k))
                    .or_else(|| s.get("additionalProperties"))
                {
                    Some(sub) => valid_at(root, sub, v, depth + 1),
                    None => true,
                }
            })
        }
        _ => true,
    }
}

/// Whether `value` is of the JSON Schema type `t` (an integer is a number without a
/// fractional part, `1.0` included).
fn has_type(value: &Value, t: &str) -> bool {
    match (t, value) {
        ("null", Value::Null)
        | ("boolean", Value::Bool(_))
        | ("string", Value::String(_))
        | ("array", Value::Array(_))
        | ("object", Value::Object(_))
        | ("number", Value::Number(_)) => true,
        ("integer", Value::Number(n)) => {
            n.is_i64()
                || n.is_u64()
                || n.as_f64()
                    .is_some_and(|x| x.is_finite() && x.fract() == 0.0)
        }
        _ => false,
    }
}

/// `a` against `b`, exactly for integers (a seed of 2⁶⁴ read as a float is above
/// `u64::MAX`, which the same float equals); `None` if either is not a finite number.
fn compare(a: &serde_json::Number, b: &serde_json::Number) -> Option<Ordering> {
    fn exact(n: &serde_json::Number) -> Option<Result<i128, f64>> {
        if let Some(u) = n.as_u64() {
            return Some(Ok(i128::from(u)));
        }
        if let Some(i) = n.as_i64() {
            return Some(Ok(i128::from(i)));
        }
        let x = n.as_f64().filter(|x| x.is_finite())?;
        // every float of magnitude below 2^126 with no fraction is an exact i128
        Some(if x.fract() == 0.0 && x.abs() < 2f64.powi(126) {
            Ok(x as i128)
        } else {
            Err(x)
        })
    }
    let as_f64 = |e: Result<i128, f64>| match e {
        Ok(i) => i as f64,
        Err(x) => x,
    };
    match (exact(a)?, exact(b)?) {
        (Ok(x), Ok(y)) => Some(x.cmp(&y)),
        (x, y) => as_f64(x).partial_cmp(&as_f64(y)),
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

    /// The subset validator of the error-path refinement, keyword by keyword, on the
    /// schemas schemars writes: each check can fail.
    #[test]
    fn the_validator_checks_each_keyword_schemars_writes() {
        use serde_json::json;
        let root = json!({"$defs": {"Bump": {
            "type": "object",
            "properties": {
                "type": {"type": "string", "const": "cosine_bump"},
                "height_m": {"type": "number", "minimum": 0.0},
                "seed": {"type": "integer", "format": "uint64", "minimum": 0, "maximum": u64::MAX},
                "knots": {"type": "array", "items": {"type": "number"}, "maxItems": 2},
                "pair": {"type": "array", "prefixItems": [{"type": "string"}, {"type": "integer"}], "minItems": 2}
            },
            "required": ["type"],
            "additionalProperties": false
        }}});
        let road = json!({"oneOf": [{"$ref": "#/$defs/Bump"}, {"type": "null"}]});
        let ok = |v: Value| valid(&root, &road, &v);
        assert!(ok(json!({"type": "cosine_bump", "height_m": 0.05})));
        assert!(ok(Value::Null));
        assert!(ok(json!({"type": "cosine_bump", "seed": u64::MAX})));
        assert!(
            ok(json!({"type": "cosine_bump", "pair": ["a", 1.0]})),
            "1.0 is an integer"
        );
        // each of these breaks exactly one keyword
        assert!(!ok(json!({"type": "pothole"})), "const");
        assert!(!ok(json!({"height_m": 0.05})), "required");
        assert!(
            !ok(json!({"type": "cosine_bump", "heigth_m": 0.05})),
            "additionalProperties"
        );
        assert!(
            !ok(json!({"type": "cosine_bump", "height_m": "5 cm"})),
            "type"
        );
        assert!(
            !ok(json!({"type": "cosine_bump", "height_m": -0.01})),
            "minimum"
        );
        assert!(!ok(json!({"type": "cosine_bump", "seed": 1.5})), "integer");
        assert!(
            !ok(json!({"type": "cosine_bump", "knots": [1, 2, 3]})),
            "maxItems"
        );
        assert!(
            !ok(json!({"type": "cosine_bump", "knots": [1, "x"]})),
            "items"
        );
        assert!(
            !ok(json!({"type": "cosine_bump", "pair": ["a"]})),
            "minItems"
        );
        assert!(
            !ok(json!({"type": "cosine_bump", "pair": [1, 1]})),
            "prefixItems"
        );
        assert!(!ok(json!(3)), "oneOf: neither");
        // a seed of 2^64 parses as a float equal to u64::MAX as a float, yet is above it
        let seed: Value =
            serde_json::from_str(r#"{"type": "cosine_bump", "seed": 18446744073709551616}"#)
                .unwrap();
        assert!(!ok(seed), "maximum, exactly");
        assert!(!valid(
            &root,
            &json!({"anyOf": [{"type": "string"}, {"type": "null"}]}),
            &json!(1)
        ));
        assert!(valid(
            &root,
            &json!({"allOf": [{"minimum": 1}, {"maximum": 3}]}),
            &json!(2)
        ));
        assert!(!valid(
            &root,
            &json!({"allOf": [{"minimum": 1}, {"maximum": 3}]}),
            &json!(4)
        ));
        assert!(!valid(&root, &json!({"exclusiveMinimum": 0}), &json!(0)));
        assert!(!valid(&root, &json!({"enum": ["a", "b"]}), &json!("c")));
        assert!(!valid(
            &root,
            &json!({"not": {"type": "null"}}),
            &Value::Null
        ));
        assert!(!valid(&root, &Value::Bool(false), &Value::Null));
    }

    /// Where serde could only say `road`, the refinement names the field inside the tagged
    /// road that breaks the scenario's own schema.
    #[test]
    fn the_refinement_names_the_field_inside_a_tagged_road() {
        use serde_json::json;
        let v = json!({"name": "x", "road": {"type": "cosine_bump", "height_m": "5 cm", "length_m": 2.0, "position_m": 1.0}});
        let path = refine_error_path(&v, &[PathStep::Key("road".into())]);
        assert_eq!(
            path,
            [
                PathStep::Key("road".into()),
                PathStep::Key("height_m".into())
            ]
        );
    }
}
