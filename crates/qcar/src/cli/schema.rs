//! `qcar schema`: prints the JSON Schema of the scenario format, or of the fit, study or
//! batch file.

use anyhow::Result;

use qcar_core::scenario::schema::scenario_schema;

/// Which file format's schema to print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Scenario files (`qcar run`, `qcar check`)
    Scenario,
    /// Fit files (`qcar fit`)
    Fit,
    /// Study files (`qcar tune`)
    Tune,
    /// Batch files (`qcar batch`)
    Batch,
}

/// Runs `qcar schema`.
pub fn run(format: Format) -> Result<()> {
    let schema = match format {
        Format::Scenario => scenario_schema(),
        Format::Fit => schemars::schema_for!(qcar_fit::spec::FitFile),
        Format::Tune => schemars::schema_for!(qcar::tune::spec::StudyFile),
        Format::Batch => {
            // the batch file is read by hand (`batch::spec`), so its schema is written here
            outln!(
                "{}",
                serde_json::to_string_pretty(&qcar::batch::spec::batch_schema())?
            );
            return Ok(());
        }
    };
    // every input file may link its schema (`"$schema": "scenario.schema.json"`)
    let mut schema = serde_json::to_value(&schema)?;
    if let Some(props) = schema
        .get_mut("properties")
        .and_then(serde_json::Value::as_object_mut)
    {
        props.insert(
            "$schema".into(),
            serde_json::json!({
                "description": "The JSON Schema of this file (for editors; qcar ignores it).",
                "type": "string"
            }),
        );
    }
    outln!("{}", serde_json::to_string_pretty(&schema)?);
    Ok(())
}
