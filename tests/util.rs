//! Helpers: run the `qcar` binary in a temporary folder.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `qcar` with `args` in `dir`.
pub fn qcar(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the qcar binary runs")
}

/// Runs `qcar`, asserts success and returns stdout.
pub fn qcar_ok(dir: &Path, args: &[&str]) -> String {
    let out = qcar(dir, args);
    assert!(
        out.status.success(),
        "qcar {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// Runs `qcar`, asserts failure and returns stderr.
pub fn qcar_err(dir: &Path, args: &[&str]) -> String {
    let out = qcar(dir, args);
    assert!(
        !out.status.success(),
        "qcar {args:?} should have failed, printed:\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8(out.stderr).expect("utf-8 output")
}
