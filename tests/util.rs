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

/// The small scenario most CLI tests run: the `hrovat` car with a linear damper
/// (1500 N·s/m) over a 5 cm × 2 m cosine bump at 3 m, 10 m/s for 0.5 s (a few
/// milliseconds of simulation), named `name`.
pub fn bump(name: &str) -> serde_json::Value {
    serde_json::json!({
        "name": name, "vehicle": {"preset": "hrovat"},
        "damper": {"model": "linear", "c_n_s_m": 1500},
        "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2, "position_m": 3},
        "speed_m_s": 10, "duration_s": 0.5
    })
}

/// Writes [`bump`]`(name)` to `dir/file` and returns `file`.
pub fn write_bump(dir: &Path, file: &str, name: &str) -> String {
    std::fs::write(dir.join(file), bump(name).to_string()).unwrap();
    file.into()
}

/// `value` with `set` merged in at the top level (each key replaces the field).
pub fn with(mut value: serde_json::Value, set: serde_json::Value) -> serde_json::Value {
    if let (Some(o), serde_json::Value::Object(s)) = (value.as_object_mut(), set) {
        o.extend(s);
    }
    value
}

/// A batch file of [`bump`] (named `b`) with `variants` in `mode`, named `name`.
pub fn bump_batch(name: &str, mode: &str, variants: serde_json::Value) -> serde_json::Value {
    serde_json::json!({"name": name, "base": bump("b"), "mode": mode, "variants": variants})
}
