//! `qcar run` writes an MCAP log by default, `--no-mcap` turns it off, a failed write leaves
//! nothing behind, and an independent reader (the python `mcap` package) opens the file.

use std::path::Path;
use std::process::Command;

use crate::util::{qcar_err, qcar_ok};

fn bump() -> String {
    let s = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/speed_bump_10ms.json");
    s.to_str().unwrap().to_string()
}

#[test]
fn run_writes_the_mcap_by_default_and_no_mcap_turns_it_off() {
    let dir = tempfile::tempdir().unwrap();
    let out = qcar_ok(dir.path(), &["run", &bump(), "--out", "a"]);
    assert!(out.contains("a/speed_bump_10ms.mcap"), "{out}");
    let bytes = std::fs::read(dir.path().join("a/speed_bump_10ms.mcap")).unwrap();
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"));
    qcar_ok(dir.path(), &["run", &bump(), "--out", "b", "--no-mcap"]);
    assert!(dir.path().join("b/metrics.json").exists());
    assert!(!dir.path().join("b/speed_bump_10ms.mcap").exists());
    qcar_ok(
        dir.path(),
        &["run", &bump(), "--out", "c", "--mcap", "x.mcap"],
    );
    assert!(dir.path().join("x.mcap").exists());
    assert!(!dir.path().join("c/speed_bump_10ms.mcap").exists());
}

#[test]
fn a_failed_mcap_write_leaves_no_file_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    // The target is a folder: renaming the finished file over it fails.
    std::fs::create_dir(dir.path().join("busy.mcap")).unwrap();
    std::fs::write(dir.path().join("busy.mcap/keep"), "").unwrap();
    let e = qcar_err(
        dir.path(),
        &["run", &bump(), "--out", "o", "--mcap", "busy.mcap"],
    );
    assert!(e.contains("cannot write busy.mcap"), "{e}");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with(".qcar-")), "{names:?}");
}

/// The python `mcap` package as an independent reader; skipped (with a message) when python
/// or the package is missing.
#[test]
fn python_mcap_lists_the_channels() {
    let probe = Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("SKIPPED python_mcap_lists_the_channels: python3 with `mcap` is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    qcar_ok(
        dir.path(),
        &["run", &bump(), "--out", "o", "--mcap", "r.mcap"],
    );
    let script = r#"
import sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    r = make_reader(f)
    s = r.get_summary()
    for c in sorted(s.channels.values(), key=lambda c: c.topic):
        print(c.topic, c.message_encoding, s.schemas[c.schema_id].name,
              s.statistics.channel_message_counts[c.id])
    for m in r.iter_metadata():
        print("metadata", m.name, " ".join(sorted(m.metadata)))
"#;
    let out = Command::new("python3")
        .args(["-c", script, "r.mcap"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<_> = text.lines().filter(|l| !l.starts_with("/log ")).collect();
    // speed_bump_10ms: 3 s at the default 1 kHz → 3001 samples.
    assert_eq!(
        lines,
        [
            "/damper/state protobuf damperstate.DamperState 3001",
            "/metrics protobuf runningmetrics.RunningMetrics 31",
            "/quarter_car/state protobuf quartercarstate.QuarterCarState 3001",
            "/road protobuf roadstate.RoadState 3001",
            "/scene protobuf foxglove.SceneUpdate 31",
            "/tf protobuf foxglove.FrameTransform 6002",
            "metadata qcar metrics scenario tool_version",
        ]
    );
    assert!(text.contains("/log protobuf foxglove.Log "), "{text}");
}
