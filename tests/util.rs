//! Helpers: run the `qcar` binary in a temporary folder, read its JSON files, and the
//! scenario and batch fixtures the test modules share (the repository's paths are
//! [`qcar_testkit::repo_path`]).

use std::path::Path;
use std::process::{Command, Output};

/// The JSON file at `path`, parsed; panics naming the file when it cannot be read.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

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

/// `value` with `set` at the nested field `path` (`["vehicle", "gravity_m_s2"]`; the last
/// key is added or replaced, the keys before it must lead to objects).
pub fn with_at(
    mut value: serde_json::Value,
    path: &[&str],
    set: serde_json::Value,
) -> serde_json::Value {
    let mut slot = &mut value;
    for key in &path[..path.len() - 1] {
        slot = &mut slot[*key];
    }
    slot[path[path.len() - 1]] = set;
    value
}

/// A small, fast batch file `dir/small.json` (named `small`, mode `cross`): the base is
/// [`bump`] (named `b`, 0.5 s) with `set` merged in ([`with`]; `{}` keeps it, `{"duration_s":
/// 1}` runs 1 s), over `variants`. Returns the file name, `small.json`.
pub fn small_batch(dir: &Path, set: serde_json::Value, variants: serde_json::Value) -> String {
    let mut batch = bump_batch("small", "cross", variants);
    batch["base"] = with(batch["base"].take(), set);
    std::fs::write(dir.join("small.json"), batch.to_string()).unwrap();
    "small.json".into()
}

/// The scenario of the `qcar tune` studies: a 7 cm × 3 m cosine bump at 5 m, driven at
/// 10 m/s for 2 s (a few milliseconds of simulation); no car and no damper (a study gives
/// them).
pub fn study_bump() -> serde_json::Value {
    serde_json::json!({
        "road": {"type": "cosine_bump", "height_m": 0.07, "length_m": 3.0, "position_m": 5},
        "speed_m_s": 10, "duration_s": 2
    })
}
