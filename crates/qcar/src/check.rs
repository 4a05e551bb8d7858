//! Validating scenario and batch files without running them (`qcar check`).

use std::path::Path;

use crate::error::{Place, Result, refuse};

use qcar_core::formats::files::Files;
use qcar_core::{Env, scenario};

/// Whether a file is a batch file rather than a scenario: a JSON object with `base` and
/// `variants`.
pub fn is_batch(files: &Files, path: &Path) -> bool {
    has_keys(files, path, ["base", "variants"])
}

/// Whether a file is a study file (`qcar tune`) rather than a scenario: a JSON object with
/// `variables` and `objectives`.
pub fn is_study(files: &Files, path: &Path) -> bool {
    has_keys(files, path, ["variables", "objectives"])
}

/// Whether a file is a fit file (`qcar fit`) rather than a scenario: a JSON object with
/// `name` and `free`.
pub fn is_fit(files: &Files, path: &Path) -> bool {
    has_keys(files, path, ["name", "free"])
}

/// Whether the file is a JSON object with both `keys` (malformed JSON: whether its text
/// names both, so that the error names the right kind of file).
fn has_keys(files: &Files, path: &Path, keys: [&str; 2]) -> bool {
    let Ok(text) = qcar_core::formats::input::read_json_text(files, path, "file") else {
        return false;
    };
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(v) => v
            .as_object()
            .is_some_and(|o| keys.iter().all(|k| o.contains_key(*k))),
        Err(_) => keys.iter().all(|k| text.contains(&format!("\"{k}\""))),
    }
}

/// Validates one file — a scenario, a batch file (`base` and `variants`), whose every case
/// is built and validated, or a study file (`qcar tune`), whose files are read and every
/// scenario checked with the base damper — and says what it holds; nothing is simulated.
/// `env.cancel` stops it between the cases of a batch.
pub fn check_file(env: &Env, path: &Path) -> Result<String> {
    if is_fit(&env.files, path) {
        // the file, its starting damper and every data file, as `qcar fit` reads them
        let f = qcar_fit::spec::load(&env.files, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let start = qcar_fit::start_damper(&env.files, &f, path)?;
        let limit = qcar_fit::stroke_limit(&f, &start);
        let sets = qcar_fit::data::read_all(&env.files, &f, dir, limit)?;
        let samples: usize = sets.iter().map(qcar_fit::data::DataSet::len).sum();
        return Ok(format!(
            "fit file {}: {} free parameters, {} data sets ({samples} residuals)",
            f.name,
            f.free.len(),
            sets.len()
        ));
    }
    if is_study(&env.files, path) {
        let s = crate::tune::Study::load(env, path)?;
        let o = &s.file.optimiser;
        let sims = (o.population as u64 * (u64::from(o.generations) + 1)
            + s.references.len() as u64)
            * s.scenarios.len() as u64;
        return Ok(format!(
            "study {}: {} variables, {}, {} objectives, {} constraints; {} simulations ({} \
             candidates × {} generations + {} references, on every run)",
            s.file.name,
            s.n_var(),
            crate::tune::summary::runs_text(&s),
            s.objectives.len(),
            s.constraints.len(),
            sims,
            o.population,
            u64::from(o.generations) + 1,
            s.references.len()
        ));
    }
    if !is_batch(&env.files, path) {
        let s = scenario::load(env, path)?;
        qcar_core::session::validate(&s).in_file("scenario file", path)?;
        return Ok(format!("scenario {}", s.resolved.name));
    }
    // every case is validated when the batch is read, as `qcar batch` reads it
    let batch = crate::batch::load(env, path)?;
    let errors: Vec<String> = batch
        .invalid()
        .map(|(case, e)| format!("case `{}`: {e}", case.name))
        .collect();
    if !errors.is_empty() {
        refuse!(
            "{} of {} cases of batch {} are invalid:\n  {}",
            errors.len(),
            batch.cases.len(),
            batch.name,
            errors.join("\n  ")
        );
    }
    Ok(format!("batch {}, {} cases", batch.name, batch.cases.len()))
}
