//! `qcar schema`: prints the JSON Schema of the scenario format, or of the fit file.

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
}

/// Runs `qcar schema`.
pub fn run(format: Format) -> Result<()> {
    let schema = match format {
        Format::Scenario => scenario_schema(),
        Format::Fit => schemars::schema_for!(qcar_fit::spec::FitFile),
        Format::Tune => schemars::schema_for!(crate::tune::spec::StudyFile),
    };
    outln!("{}", serde_json::to_string_pretty(&schema)?);
    Ok(())
}
