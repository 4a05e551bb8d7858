//! `qcar run` writes an MCAP log by default, `--no-mcap` turns it off, a failed write leaves
//! nothing behind, and an independent reader (the python `mcap` package) opens the file.

use std::process::Command;

use crate::util::{qcar_err, qcar_ok};

/// The shipped `scenarios/speed_bump_10ms.json`, as a path string for the command line.
fn bump() -> String {
    let s = qcar_testkit::repo_path("scenarios/speed_bump_10ms.json");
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
    // The target is a folder: refused before the run, nothing written.
    std::fs::create_dir(dir.path().join("busy.mcap")).unwrap();
    std::fs::write(dir.path().join("busy.mcap/keep"), "").unwrap();
    let e = qcar_err(
        dir.path(),
        &["run", &bump(), "--out", "o", "--mcap", "busy.mcap"],
    );
    assert!(e.contains("the output busy.mcap is a folder"), "{e}");
    assert!(dir.path().join("busy.mcap/keep").exists());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.starts_with(".qcar-") && !n.ends_with(".partial")),
        "{names:?}"
    );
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
            "metadata qcar metrics scenario status tool_version",
        ]
    );
    assert!(text.contains("/log protobuf foxglove.Log "), "{text}");
}

/// Ctrl-C (SIGINT) during a long run: the MCAP log is finished, readable and marked
/// interrupted, metrics.json covers the part simulated, and the exit code says it failed.
#[cfg(unix)]
#[test]
fn ctrl_c_finishes_the_mcap_and_marks_the_run_interrupted() {
    use std::collections::BTreeMap;
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    // an hour on an ISO road: far longer than the test waits
    std::fs::write(
        dir.path().join("long.json"),
        r#"{"name": "long", "vehicle": {"preset": "mathworks"},
            "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "iso8608", "class": "C", "length_m": 20000, "seed": 3},
            "speed_m_s": 5, "duration_s": 3600}"#,
    )
    .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args(["run", "long.json", "--out", "o"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait until the run is under way (the temporary MCAP file exists), then interrupt
    let start = Instant::now();
    loop {
        let busy = std::fs::read_dir(dir.path().join("o"))
            .map(|d| d.count() > 0)
            .unwrap_or(false);
        if busy || start.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("interrupted by SIGINT (Ctrl-C) at t = "),
        "{stderr}"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/metrics.json")).unwrap())
            .unwrap();
    assert_eq!(metrics["interrupted"], true);
    let reached = metrics["duration_s"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 3600.0, "{reached}");
    assert!(metrics["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
    // a complete, indexed MCAP file: summary, metadata, and one message per sample reached
    let bytes = std::fs::read(dir.path().join("o/long.mcap")).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    let meta: BTreeMap<_, _> = meta.metadata;
    assert_eq!(meta["status"], "interrupted");
    let state = summary
        .channels
        .values()
        .find(|c| c.topic == "/quarter_car/state")
        .unwrap()
        .id;
    let n = summary.stats.as_ref().unwrap().channel_message_counts[&state];
    let expected = (reached * 1000.0).round() as u64 + 1;
    assert!(
        n.abs_diff(expected) <= 1,
        "{n} messages for t = {reached} s"
    );
    // no temporary file left behind
    for e in std::fs::read_dir(dir.path().join("o")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.starts_with('.'), "{name}");
    }
}
