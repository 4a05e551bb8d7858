//! `qcar schema`: prints the JSON Schema of the scenario format.

use anyhow::Result;

use crate::scenario::schema::scenario_schema;

/// Runs `qcar schema`.
pub fn run() -> Result<()> {
    outln!("{}", serde_json::to_string_pretty(&scenario_schema())?);
    Ok(())
}
