//! `qcar check FILE...`: validates scenario and batch files without running them and prints
//! one line per file.

use std::path::PathBuf;

use anyhow::Result;

use qcar_core::Env;

use qcar::check::check_file;

/// Runs `qcar check`: validates every file — a scenario, or a batch file (`base` and
/// `variants`), whose every case is built and validated — reports each, fails if any is
/// invalid. Nothing is simulated.
pub fn check(env: &Env, files: &[PathBuf]) -> Result<()> {
    let mut bad = 0;
    for f in files {
        let result = check_file(env, f);
        if env.cancel.is_cancelled() {
            // not a verdict on this file or the ones after it
            anyhow::bail!(qcar_core::Error::interrupted(
                &env.cancel,
                format!(
                    "while checking {}; it and the files after it were not checked",
                    f.display()
                )
            ));
        }
        match result {
            Ok(what) => outln!("ok      {} ({what})", f.display()),
            Err(e) => {
                bad += 1;
                outln!(
                    "INVALID {}: {}",
                    f.display(),
                    damper::error::shorten_numbers(&format!("{e:#}"))
                );
            }
        }
    }
    if bad > 0 {
        anyhow::bail!("{bad} of {} files are invalid", files.len());
    }
    Ok(())
}
