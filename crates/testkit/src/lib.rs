//! # qcar-testkit
//!
//! What the tests of the qcar crates share, so that no test binary keeps its own copy: the
//! repository's paths ([`repo_path`]), the checks of qcar's files against independent
//! implementations of their formats ([`schema_errors`]: python's `jsonschema`), and the small
//! MCAP log the recovery tests damage ([`small_mcap`], feature `mcap`: the core's tests
//! build no MCAP crate). Not published; a dev-dependency only.
//!
//! ```
//! // the fixture of the recovery tests: a valid MCAP file (magic at both ends) that a test
//! // then cuts or overwrites, and a shipped scenario by its repository path
//! # #[cfg(feature = "mcap")] {
//! let log = qcar_testkit::small_mcap(100);
//! assert!(log.starts_with(b"\x89MCAP0\r\n") && log.ends_with(b"\x89MCAP0\r\n"));
//! # }
//! assert!(qcar_testkit::repo_path("scenarios/iso_c_20ms.json").is_file());
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;

/// `rel` (`scenarios/iso_c_20ms.json`) in the repository's top folder.
pub fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// Each of `instances` validated against `schema` by the python `jsonschema` package (an
/// independent JSON Schema implementation; `tests/tools/schema_check.py`): the errors of
/// each, none for a valid one. `None`, with a SKIPPED message naming `test`, when python3
/// or the package is missing (`.ci/run` installs `jsonschema==4.26.0`).
pub fn schema_errors(
    test: &str,
    schema: &serde_json::Value,
    instances: &[serde_json::Value],
) -> Option<Vec<Vec<String>>> {
    let probe = Command::new("python3")
        .args(["-c", "import jsonschema"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!(
            "SKIPPED {test}: python3 with `jsonschema` is not installed \
             (`python3 -m pip install jsonschema==4.26.0`)"
        );
        return None;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let schema_path = dir.path().join("schema.json");
    std::fs::write(&schema_path, schema.to_string()).expect("the schema is written");
    let paths: Vec<String> = instances
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let p = dir.path().join(format!("instance{i}.json"));
            std::fs::write(&p, v.to_string()).expect("the instance is written");
            p.display().to_string()
        })
        .collect();
    let script = repo_path("tests/tools/schema_check.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&schema_path)
        .args(&paths)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "schema_check.py failed (is the schema a valid JSON Schema?):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(&out.stdout).expect("schema_check.py prints JSON");
    Some(
        paths
            .iter()
            .map(|p| {
                report[p]
                    .as_array()
                    .expect("a list of errors")
                    .iter()
                    .map(|e| e.as_str().unwrap_or_default().to_string())
                    .collect()
            })
            .collect(),
    )
}

/// Whether `python3` can import `module` (an independent tool a test checks qcar's files
/// with); when not, prints a SKIPPED message naming `test` and how to install it
/// (`install`, e.g. `python3 -m pip install fmpy==0.3.32`; `.ci/run` does).
pub fn python_has(test: &str, module: &str, install: &str) -> bool {
    let probe = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output();
    if probe.is_ok_and(|o| o.status.success()) {
        return true;
    }
    eprintln!("SKIPPED {test}: python3 with `{module}` is not installed (`{install}`)");
    false
}

/// Runs the python script `script` (relative to the repository) with `args`, asserts that
/// it succeeded and returns its stdout parsed as JSON.
pub fn python_json(script: &str, args: &[&str]) -> serde_json::Value {
    let out = Command::new("python3")
        .arg(repo_path(script))
        .args(args)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "{script} {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{script} prints JSON ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// A small MCAP log of `n` JSON messages on one channel `/x` (message `i` at `i` ms), in
/// uncompressed chunks of about 1 kB, as bytes: the fixture of the `qcar recover` tests,
/// which damage it (feature `mcap`).
#[cfg(feature = "mcap")]
pub fn small_mcap(n: u64) -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(1024))
        .create(&mut buf)
        .expect("an in-memory MCAP writer");
    let schema = w.add_schema("s", "jsonschema", b"{}").expect("a schema");
    let channel = w
        .add_channel(schema, "/x", "json", &Default::default())
        .expect("a channel");
    for i in 0..n {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: i as u32,
            log_time: i * 1_000_000,
            publish_time: i * 1_000_000,
        };
        w.write_to_known_channel(&header, format!("{{\"i\": {i:08}}}").as_bytes())
            .expect("a message");
    }
    w.finish().expect("a finished log");
    drop(w);
    buf.into_inner()
}
