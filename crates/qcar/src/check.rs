//! Validating scenario and batch files without running them (`qcar check`).

use std::path::Path;

use anyhow::{Context, Result};

use crate::scenario;

/// Whether a file is a batch file rather than a scenario: a JSON object with `base` and
/// `variants`.
pub fn is_batch(path: &Path) -> bool {
    crate::formats::input::read_json_text(path, "file")
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            v.as_object()
                .map(|o| o.contains_key("base") && o.contains_key("variants"))
        })
        .unwrap_or(false)
}

/// Validates one file — a scenario, or a batch file (`base` and `variants`), whose every
/// case is built and validated — and says what it holds; nothing is simulated.
pub fn check_file(path: &Path) -> Result<String> {
    if !is_batch(path) {
        let s = scenario::load(path)?;
        crate::session::validate(&s)
            .with_context(|| format!("invalid scenario file {}", path.display()))?;
        return Ok(format!("scenario {}", s.resolved.name));
    }
    let batch = crate::batch::load(path)?;
    let mut errors = Vec::new();
    for case in &batch.cases {
        if crate::interrupt::interrupted() {
            return Err(crate::interrupt::Interrupted::new(format!(
                "while checking case `{}` of batch {} ({} cases)",
                case.name,
                batch.name,
                batch.cases.len()
            ))
            .into());
        }
        let checked = scenario::parse_value(case.scenario.clone(), &case.dir)
            .and_then(|s| crate::session::validate(&s));
        if let Err(e) = checked {
            errors.push(format!("case `{}`: {e:#}", case.name));
        }
    }
    if !errors.is_empty() {
        anyhow::bail!(
            "{} of {} cases of batch {} are invalid:\n  {}",
            errors.len(),
            batch.cases.len(),
            batch.name,
            errors.join("\n  ")
        );
    }
    Ok(format!("batch {}, {} cases", batch.name, batch.cases.len()))
}
