//! The JSON Schema of the scenario format (`qcar schema`), derived from the types with
//! schemars, so it cannot drift from what the parser accepts.

use schemars::{Schema, SchemaGenerator, json_schema};
use serde_json::Value;

use crate::scenario::ScenarioFile;

/// The schema of a scenario file.
pub fn scenario_schema() -> Schema {
    schemars::schema_for!(ScenarioFile)
}

/// Removes `required` from a definition: the vehicle's fields fill from its preset.
fn all_optional(generator: &mut SchemaGenerator, name: &str) -> Value {
    let defs = generator.definitions_mut();
    let mut def = defs.get(name).cloned().unwrap_or(Value::Null);
    if let Some(obj) = def.as_object_mut() {
        obj.remove("required");
    }
    if let Some(slot) = defs.get_mut(name) {
        *slot = def.clone();
    }
    def
}

/// Schema of `vehicle`: a preset name and any of the quarter car's fields, each optional
/// (missing fields come from the preset; nested objects such as `bump_stop` merge).
pub(crate) fn vehicle_schema(generator: &mut SchemaGenerator) -> Schema {
    let preset = generator.subschema_for::<vehicle::Preset>();
    generator.subschema_for::<vehicle::QuarterCarParams>();
    all_optional(generator, "StopParams");
    let mut params = all_optional(generator, "QuarterCarParams");
    if let Some(props) = params.get_mut("properties").and_then(Value::as_object_mut) {
        props.insert("preset".into(), preset.to_value());
    }
    let mut schema = json_schema!({
        "description": "The quarter car: `preset` (default mathworks) and any field to override."
    });
    if let (Some(obj), Value::Object(p)) = (schema.as_object_mut(), params) {
        for (k, v) in p {
            obj.entry(k).or_insert(v);
        }
    }
    schema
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
