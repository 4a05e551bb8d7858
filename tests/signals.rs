//! Signals and crashed runs (issue 11, class 1): real signals sent to the real binary.
//! SIGTERM and SIGHUP finish the outputs as Ctrl-C does, every long computation answers
//! within a fraction of a second, and a run killed with SIGKILL leaves a partial log that
//! `qcar recover` turns into a valid, indexed MCAP file. The latencies are printed
//! (`--nocapture`) and asserted against a generous bound, since CI machines are noisy.
#![cfg(unix)]

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::util::qcar;

/// The bound a signal's answer must meet [s]: the design is ~0.1 s (one integration step, one
/// ISO synthesis residue, one checked case), the bound allows for a loaded CI machine.
const ANSWER_S: f64 = 1.0;

/// An hour on a 20 km ISO road (far longer than any test waits), linear damper.
const LONG: &str = r#"{"name": "long", "vehicle": {"preset": "mathworks"},
    "damper": {"model": "linear", "c_n_s_m": 1500},
    "road": {"type": "iso8608", "class": "C", "length_m": 20000, "seed": 3},
    "speed_m_s": 5, "duration_s": 3600}"#;

fn spawn(dir: &Path, args: &[&str], threads: Option<&str>) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_qcar"));
    c.args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(n) = threads {
        c.env("RAYON_NUM_THREADS", n);
    }
    c.spawn().expect("the qcar binary runs")
}

/// Sends `signal` (`TERM`, `INT`, …) to the child with `/bin/kill`.
fn send(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(ok.success(), "kill -{signal}");
}

/// Waits until `ready` holds (at most 60 s); panics if it never does.
fn wait_until(what: &str, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "waited 60 s for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Sends `signal` and waits for the exit: the output and the time from the signal to the
/// exit [s]. A child still running after 20 s is killed and the test fails.
fn answer(mut child: Child, signal: &str, what: &str) -> (Output, f64) {
    let start = Instant::now();
    send(&child, signal);
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "{what}: no answer to SIG{signal} within 20 s; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let latency = start.elapsed().as_secs_f64();
    eprintln!("latency {what} SIG{signal}: {:.0} ms", latency * 1e3);
    (child.wait_with_output().expect("output"), latency)
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Asserts `bytes` are a complete, indexed MCAP file (summary with statistics) whose
/// messages all read back with log times that never decrease; returns the message count and
/// the metadata record `qcar`.
fn check_indexed_mcap(bytes: &[u8]) -> (u64, std::collections::BTreeMap<String, String>) {
    let summary = mcap::read::Summary::read(bytes)
        .expect("an MCAP file")
        .expect("with a summary");
    assert!(!summary.chunk_indexes.is_empty(), "chunk indexes");
    let stats = summary.stats.as_ref().expect("statistics");
    let mut n = 0u64;
    let mut last = 0u64;
    for m in mcap::MessageStream::new(bytes).expect("an MCAP file") {
        let m = m.expect("a message");
        assert!(
            m.log_time >= last,
            "log time went back: {} < {last}",
            m.log_time
        );
        last = m.log_time;
        n += 1;
    }
    assert_eq!(n, stats.message_count);
    let meta = summary
        .metadata_indexes
        .iter()
        .find(|i| i.name == "qcar")
        .map(|i| mcap::read::metadata(bytes, i).unwrap().metadata)
        .unwrap_or_default();
    (n, meta)
}

/// SIGTERM and SIGHUP do what Ctrl-C does to `qcar run`: the MCAP log is finished (indexed,
/// readable, marked interrupted, no `.partial` left), metrics.json is marked interrupted and
/// reports the real step counts, and the exit code is 128 + the signal's number.
#[test]
fn sigterm_and_sighup_finish_a_run_like_ctrl_c() {
    for (signal, code) in [("TERM", 143), ("HUP", 129), ("INT", 130)] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("long.json"), LONG).unwrap();
        let child = spawn(dir.path(), &["run", "long.json", "--out", "o"], None);
        let partial = dir.path().join("o/long.mcap.partial");
        wait_until("the run's partial log", || partial.exists());
        std::thread::sleep(Duration::from_millis(300));
        let (out, latency) = answer(child, signal, "qcar run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "SIG{signal}: {stderr}");
        assert!(latency < ANSWER_S, "SIG{signal}: {latency} s");
        assert!(
            stderr.contains(&format!("interrupted by SIG{signal}")),
            "{stderr}"
        );
        let m = json(&dir.path().join("o/metrics.json"));
        assert_eq!(m["interrupted"], true);
        assert_eq!(m["status"], "interrupted");
        assert!(
            m["reason"]
                .as_str()
                .unwrap()
                .contains(&format!("SIG{signal}")),
            "{m}"
        );
        let reached = m["duration_s"].as_f64().unwrap();
        assert!(reached > 0.0 && reached < 3600.0, "{reached}");
        assert!(m["steps"].as_u64().unwrap() > 10, "{m}");
        assert!(
            m["rhs_evals"].as_u64().unwrap() > m["steps"].as_u64().unwrap(),
            "{m}"
        );
        let bytes = std::fs::read(dir.path().join("o/long.mcap")).unwrap();
        let (n, meta) = check_indexed_mcap(&bytes);
        assert!(n > 100, "{n}");
        assert_eq!(meta["status"], "interrupted");
        assert!(!partial.exists(), "no partial log left");
    }
}

/// A batch stopped by SIGTERM (a Slurm time limit) writes results.json/csv and summary.md:
/// the finished case with its metrics, the interrupted one and the one not run as errors,
/// never as ok; the exit code is 143.
#[test]
fn sigterm_stops_a_batch_and_keeps_the_finished_cases() {
    let dir = tempfile::tempdir().unwrap();
    let batch = format!(
        r#"{{"name": "slurm", "base": {LONG}, "mode": "cases", "variants": [
            {{"label": "quick", "set": {{"duration_s": 0.2}}}},
            {{"label": "long", "set": {{"duration_s": 3600}}}},
            {{"label": "later", "set": {{"duration_s": 0.3}}}}
        ]}}"#
    );
    std::fs::write(dir.path().join("b.json"), batch).unwrap();
    let child = spawn(
        dir.path(),
        &["batch", "b.json", "--out", "o", "--mcap"],
        Some("1"),
    );
    let partial = dir.path().join("o/cases/long/long.mcap.partial");
    wait_until("the long case's partial log", || partial.exists());
    std::thread::sleep(Duration::from_millis(200));
    let (out, latency) = answer(child, "TERM", "qcar batch");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(latency < ANSWER_S, "{latency} s");
    let res = json(&dir.path().join("o/results.json"));
    let rows = res["results"].as_array().unwrap();
    assert_eq!(rows.len(), 3, "{res}");
    assert_eq!(rows[0]["case"], "quick");
    assert!(rows[0]["error"].is_null(), "{}", rows[0]);
    assert!(rows[0]["metrics"]["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
    let long = rows[1]["error"].as_str().unwrap();
    assert!(long.contains("interrupted by SIGTERM at t = "), "{long}");
    assert!(rows[1]["metrics"].is_null());
    let later = rows[2]["error"].as_str().unwrap();
    assert!(
        later.contains("not run: the batch was interrupted by SIGTERM"),
        "{later}"
    );
    let csv = std::fs::read_to_string(dir.path().join("o/results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let summary = std::fs::read_to_string(dir.path().join("o/summary.md")).unwrap();
    assert!(summary.contains("not run"), "{summary}");
    assert!(dir.path().join("o/cases/quick/metrics.json").exists());
    // the interrupted case's log is finished too
    let bytes = std::fs::read(dir.path().join("o/cases/long/long.mcap")).unwrap();
    assert_eq!(check_indexed_mcap(&bytes).1["status"], "interrupted");
}

/// Ctrl-C is answered within a fraction of a second by every long computation: a long
/// `qcar rig` (which did not look at Ctrl-C at all), `qcar check` of a large batch (every
/// case builds a long ISO road), and the synthesis of a very long ISO road (polled inside
/// each residue and FFT stage). The per-step poll of a solve whose outputs are far apart is
/// `damper::ode::driver`'s `a_raised_cancel_stops_after_the_step_with_the_counts_so_far`.
#[test]
fn ctrl_c_is_answered_promptly_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("check.json"),
        r#"{"name": "big", "base": {"name": "b", "vehicle": {"preset": "mathworks"},
            "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "iso8608", "class": "C", "length_m": 60000, "seed": 1},
            "speed_m_s": 20, "duration_s": 2900},
          "mode": "cross",
          "variants": [
            {"path": "damper.c_n_s_m", "values": [1000, 1100, 1200, 1300, 1400, 1500, 1600, 1700]},
            {"path": "road.seed", "values": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]}
          ]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("iso.json"),
        r#"{"name": "iso", "vehicle": {"preset": "mathworks"},
            "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "iso8608", "class": "C", "length_m": 700000, "seed": 1},
            "speed_m_s": 30, "duration_s": 23000}"#,
    )
    .unwrap();
    let runs: [(&str, &[&str]); 4] = [
        (
            "qcar rig",
            &[
                "rig",
                "--amplitude",
                "0.05",
                "--frequency",
                "2",
                "--cycles",
                "20000",
            ],
        ),
        ("qcar check (batch)", &["check", "check.json"]),
        (
            "qcar check (scenario)",
            &["check", "iso.json", "check.json"],
        ),
        (
            "qcar run (ISO synthesis)",
            &["run", "iso.json", "--out", "iso", "--no-mcap"],
        ),
    ];
    for (what, args) in runs {
        let child = spawn(d, args, None);
        // well into the computation (each of them takes far longer than the test waits)
        std::thread::sleep(Duration::from_millis(700));
        let (out, latency) = answer(child, "INT", what);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{what}: {stderr}");
        assert!(latency < ANSWER_S, "{what}: {latency} s; {stderr}");
        assert!(stderr.contains("SIGINT"), "{what}: {stderr}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            !stdout.contains("INVALID"),
            "{what}: an interruption is no verdict: {stdout}"
        );
    }
}

/// A run killed with SIGKILL leaves `NAME.mcap.partial`; `qcar recover` rewrites it as a
/// valid, indexed MCAP file (messages, summary, monotone log times) and says what it kept. A
/// later run of the same output moves the stale partial log aside and warns about it.
#[test]
fn a_killed_run_leaves_a_partial_log_that_recover_makes_readable() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("long.json"), LONG).unwrap();
    let mut child = spawn(d, &["run", "long.json", "--out", "o"], None);
    let partial = d.join("o/long.mcap.partial");
    wait_until("the run's partial log", || partial.exists());
    std::thread::sleep(Duration::from_millis(2000));
    send(&child, "KILL");
    let status = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9)
    );
    assert!(partial.exists());
    assert!(!d.join("o/long.mcap").exists());
    // the partial file is not a readable MCAP file as it is
    let raw = std::fs::read(&partial).unwrap();
    assert!(mcap::read::Summary::read(&raw).map_or(true, |s| s.is_none()));

    let out = qcar(d, &["recover", "o/long.mcap.partial"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("recovered "), "{stdout}");
    let bytes = std::fs::read(d.join("o/long.mcap")).unwrap();
    let (n, meta) = check_indexed_mcap(&bytes);
    assert_eq!(meta["status"], "recovered");
    // the run's messages, and qcar recover's own `/log` entry at the end saying it was killed
    assert!(
        stdout.contains(&format!("recovered {} messages", n - 1)),
        "{stdout}"
    );
    assert!(stdout.contains("its /log ends in an entry that says the run was killed"));
    let last_log = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/log")
        .last()
        .expect("a /log entry");
    let text = String::from_utf8_lossy(&last_log.data);
    assert!(
        text.contains("run killed: this log was recovered by qcar recover"),
        "{text}"
    );
    // at least a second of the two the run had: at most about a chunk is lost
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    let span = (stats.message_end_time - stats.message_start_time) as f64 * 1e-9;
    assert!(span > 0.5, "{span} s recovered");
    // the killed run's tail is called torn, never damage, and the log says what was dropped
    assert!(stdout.contains("the run was killed writing it"), "{stdout}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("damaged"));
    assert!(
        meta.get("dropped").is_some_and(|m| m.contains("bytes")),
        "{meta:?}"
    );
    // recover does not overwrite
    let again = qcar(d, &["recover", "o/long.mcap.partial"]);
    assert!(!again.status.success());

    // 4 KiB of zeros over a record boundary in the middle of the same partial log: damage,
    // said as such with the byte it is at, everything before it kept (it was called the
    // killed run's tail, exit 0, half the log dropped without a warning)
    let mut at = 8;
    let mut boundaries = Vec::new();
    while at + 9 <= raw.len() {
        let len = u64::from_le_bytes(raw[at + 1..at + 9].try_into().unwrap());
        if len == u64::MAX || at as u64 + 9 + len > raw.len() as u64 {
            break;
        }
        boundaries.push(at);
        at += 9 + len as usize;
    }
    assert!(boundaries.len() > 10, "{} records", boundaries.len());
    let mid = boundaries[boundaries.len() / 2];
    let mut zeroed = raw.clone();
    zeroed[mid - 100..mid + 3996].fill(0);
    std::fs::write(d.join("o/zeroed.mcap.partial"), &zeroed).unwrap();
    let out = qcar(d, &["recover", "o/zeroed.mcap.partial"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("zeroed.mcap.partial is damaged (at byte "),
        "{stderr}"
    );
    let bytes = std::fs::read(d.join("o/zeroed.mcap")).unwrap();
    let (kept, meta) = check_indexed_mcap(&bytes);
    assert!(kept > 0 && kept < n, "{kept} of {n}");
    assert!(
        meta.get("damaged").is_some_and(|m| m.contains("at byte")),
        "{meta:?}"
    );

    // the next run of the same output: the stale partial log is moved aside and reported
    std::fs::remove_file(d.join("o/long.mcap")).unwrap();
    std::fs::write(
        d.join("long.json"),
        LONG.replace(r#""duration_s": 3600"#, r#""duration_s": 0.2"#),
    )
    .unwrap();
    let out = qcar(d, &["run", "long.json", "--out", "o"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let moved = d.join("o/long.crashed-1.mcap.partial");
    assert!(moved.exists());
    assert!(stderr.contains("long.crashed-1.mcap.partial"), "{stderr}");
    assert!(stderr.contains("qcar recover"), "{stderr}");
    assert!(d.join("o/long.mcap").exists());
    assert!(!partial.exists());
}

/// A signal ignored when qcar starts stays ignored: under `nohup` (SIGHUP ignored, here by
/// the shell's `trap '' HUP` before `exec`) closing the terminal does not stop the run; a
/// SIGTERM still does.
#[test]
fn a_signal_ignored_at_start_stays_ignored() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("long.json"), LONG).unwrap();
    let mut child = Command::new("sh")
        .args([
            "-c",
            &format!(
                "trap '' HUP; exec '{}' run long.json --out o",
                env!("CARGO_BIN_EXE_qcar")
            ),
        ])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.path().join("o/long.mcap.partial");
    wait_until("the run's partial log", || partial.exists());
    send(&child, "HUP");
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "SIGHUP stopped a nohup run"
    );
    let (out, _) = answer(child, "TERM", "qcar run under nohup");
    assert_eq!(
        out.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A signal while a long ISO 8608 road is synthesised is reported as the interruption it
/// is, not as an invalid scenario file (the last round's message).
#[test]
fn a_signal_during_road_synthesis_is_an_interruption_not_an_invalid_file() {
    let dir = tempfile::tempdir().unwrap();
    // about 740 km of road: seconds of synthesis before the first step
    let text = r#"{"name": "far", "vehicle": {"preset": "golden_car"},
        "damper": {"model": "linear", "c_n_s_m": 1500},
        "road": {"type": "iso8608", "class": "C", "length_m": 740000, "seed": 3},
        "speed_m_s": 20, "duration_s": 30000}"#;
    std::fs::write(dir.path().join("far.json"), text).unwrap();
    let child = spawn(dir.path(), &["run", "far.json", "--no-mcap"], None);
    std::thread::sleep(Duration::from_millis(400));
    let (out, _) = answer(child, "INT", "road synthesis");
    assert_eq!(out.status.code(), Some(130));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("interrupted by SIGINT"), "{e}");
    assert!(!e.contains("invalid scenario file"), "{e}");
}
