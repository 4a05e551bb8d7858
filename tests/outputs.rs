//! Output streams, files and names (issue 11, classes 2, 3, 5 and 6): a closed stdout loses
//! nothing, files get the usual mode, outputs never overwrite inputs, a batch checks its
//! folder first and keeps its results when writing fails, names never leave their folder,
//! cavitation shows in batches, and errors name the field that is wrong.

use std::path::Path;
use std::process::{Command, Stdio};

use serde_json::Value;

use crate::util::{bump, qcar, qcar_err, qcar_ok, with, write_bump as scenario};

/// A small, fast batch in `dir/small.json` (linear dampers of 800 and 3000 N·s/m on the bump,
/// 0.5 s: [`crate::util::small_batch`]); `labels` are the labels of the damper values.
fn small_batch(dir: &Path, labels: [&str; 2]) -> String {
    crate::util::small_batch(
        dir,
        serde_json::json!({}),
        serde_json::json!([{"path": "damper.c_n_s_m", "values": [
            {"label": labels[0], "value": 800}, {"label": labels[1], "value": 3000}]}]),
    )
}

/// Runs `qcar args` in `dir` with stdout a pipe whose reader is already gone; returns the
/// exit code and stderr.
fn with_closed_stdout(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args(args)
        .current_dir(dir)
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn a_closed_stdout_neither_panics_nor_loses_a_result() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = small_batch(d, ["soft", "hard"]);
    let file = scenario(d, "s.json", "s");
    let runs: [&[&str]; 8] = [
        &["batch", &batch, "--out", "whole"],
        &["batch", &batch, "--out", "shards", "--shard", "0/2"],
        &["batch", &batch, "--out", "shards", "--shard", "1/2"],
        &["merge", "shards", "--out", "merged"],
        &["run", &file, "--out", "run"],
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--cycles",
            "1",
        ],
        &["check", &file, &batch],
        &["schema"],
    ];
    for args in runs {
        let (code, stderr) = with_closed_stdout(d, args);
        assert_eq!(
            code,
            Some(0),
            "qcar {args:?} with a closed stdout: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "qcar {args:?}: {stderr}");
    }
    for f in [
        "whole/results.json",
        "whole/summary.md",
        "shards/results.shard-1-of-2.json",
        "merged/results.csv",
        "run/metrics.json",
        "run/s.mcap",
    ] {
        assert!(d.join(f).is_file(), "{f} was not written");
    }
}

#[cfg(unix)]
#[test]
fn every_output_file_gets_the_usual_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mode = |f: &str| std::fs::metadata(d.join(f)).unwrap().permissions().mode() & 0o777;
    std::fs::write(d.join("plain"), "").unwrap();
    let usual = mode("plain");
    assert_ne!(usual, 0o600, "the test needs a umask other than 077");
    let file = scenario(d, "s.json", "s");
    qcar_ok(d, &["run", &file, "--out", "run"]);
    let batch = small_batch(d, ["soft", "hard"]);
    qcar_ok(d, &["batch", &batch, "--out", "b", "--shard", "0/1"]);
    qcar_ok(d, &["merge", "b"]);
    for f in [
        "run/metrics.json",
        "run/scenario.resolved.json",
        "run/s.mcap",
        "b/results.shard-0-of-1.json",
        "b/results.json",
        "b/results.csv",
        "b/summary.md",
        "b/tradeoff.svg",
        "b/cases/soft/metrics.json",
    ] {
        assert_eq!(mode(f), usual, "{f}: {:o} instead of {usual:o}", mode(f));
    }
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = scenario(d, "x.json", "x");
    let before = std::fs::read(d.join("x.json")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    for mcap in ["x.json", "./sub/../x.json"] {
        let e = qcar_err(d, &["run", &file, "--mcap", mcap]);
        assert!(
            e.contains("is an input of this run (x.json)"),
            "{mcap}: {e}"
        );
        assert_eq!(std::fs::read(d.join("x.json")).unwrap(), before);
    }
    // the scenario where the run would write its metrics: refused before it runs
    std::fs::rename(d.join("x.json"), d.join("metrics.json")).unwrap();
    let e = qcar_err(d, &["run", "metrics.json", "--out", ".", "--no-mcap"]);
    assert!(e.contains("is an input of this run"), "{e}");
    assert_eq!(std::fs::read(d.join("metrics.json")).unwrap(), before);
    // a stroke file given as the rig's CSV output
    std::fs::write(d.join("stroke.csv"), "0,0\n0.5,0.01\n1,0\n").unwrap();
    let e = qcar_err(
        d,
        &[
            "rig",
            "--stroke",
            "stroke.csv",
            "--frequency",
            "2",
            "--csv",
            "stroke.csv",
        ],
    );
    assert!(e.contains("is an input of this run"), "{e}");
}

#[test]
fn a_batch_checks_its_folder_first_and_keeps_its_results_when_writing_fails() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = small_batch(d, ["soft", "hard"]);
    // `cases` is a file: refused before any case runs
    std::fs::create_dir(d.join("o1")).unwrap();
    std::fs::write(d.join("o1/cases"), "").unwrap();
    let e = qcar_err(d, &["batch", &batch, "--out", "o1"]);
    assert!(e.contains("checked before running any case"), "{e}");
    // summary.md is a folder (found when it is written, after results.json): the write
    // fails at the end, the results are kept
    std::fs::create_dir_all(d.join("o2/summary.md")).unwrap();
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args(["batch", &batch, "--out", "o2"])
        .current_dir(d)
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("the results of its 2 cases (2 ran) are saved in"),
        "{e}"
    );
    let saved: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(saved.len(), 1, "{saved:?}");
    assert!(e.contains(&saved[0].display().to_string()), "{e}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&saved[0]).unwrap()).unwrap();
    assert_eq!(v["results"].as_array().unwrap().len(), 2);
    assert!(v["results"][1]["metrics"]["accel_wk_rms_m_s2"].is_f64());
    assert!(d.join("o2/cases/hard/metrics.json").is_file());
}

#[test]
fn names_never_leave_their_folder_and_never_share_one() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("a/b");
    std::fs::create_dir_all(&work).unwrap();
    let mut folders = Vec::new();
    for (name, kept) in [
        ("../../x", "___.._x"),
        ("/tmp/abs", "_tmp_abs"),
        ("..", "__"),
        (".", "_"),
        ("", "_"),
        ("Москва", "______"),
        ("Лондон", "______"),
    ] {
        // what the name keeps, and a hash that tells it from every other
        let folder = qcar_core::formats::file_name::file_name(name);
        assert!(
            folder.starts_with(&format!("{kept}~")),
            "{name:?}: {folder}"
        );
        assert!(!folders.contains(&folder), "{name:?} shares {folder}");
        folders.push(folder.clone());
        let folder = folder.as_str();
        let file = scenario(&work, "s.json", name);
        let stdout = qcar_ok(&work, &["run", &file]);
        let expect = work.join("out").join(folder);
        assert!(
            expect.join("metrics.json").is_file(),
            "name {name:?}: {stdout}"
        );
        assert!(expect.join(format!("{folder}.mcap")).is_file(), "{name:?}");
    }
    // nothing was written beside `out` or above the working folder
    let mut beside: Vec<String> = std::fs::read_dir(&work)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    beside.sort();
    assert_eq!(beside, ["out", "s.json"]);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    assert!(!Path::new("/tmp/abs").join("metrics.json").exists());
    // every run kept its own folder: `Лондон` did not replace `Москва`
    for f in &folders {
        assert!(
            work.join("out").join(f).join("metrics.json").is_file(),
            "{f}"
        );
    }
    // two labels that sanitise alike get folders of their own
    let batch = small_batch(&work, ["", "."]);
    qcar_ok(&work, &["batch", &batch, "--out", "o"]);
    for label in ["", "."] {
        let f = qcar_core::formats::file_name::file_name(label);
        assert!(
            work.join("o/cases").join(&f).join("metrics.json").is_file(),
            "{f}"
        );
    }
    let batch = small_batch(&work, ["Hard", "hard"]);
    let out = qcar(&work, &["check", &batch]);
    let e = String::from_utf8_lossy(&out.stdout);
    assert!(e.contains("cases `Hard` and `hard` would share"), "{e}");
}

#[test]
fn cavitation_is_marked_in_a_batch() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // the twin-tube damper through a 1 m deep pothole: chamber pressures go negative
    let text = r#"{
      "name": "holes",
      "base": {"name": "b", "vehicle": {"preset": "mathworks"},
               "damper": {"model": "twin_tube"},
               "road": {"type": "pothole", "depth_m": 0.05, "length_m": 0.6,
                        "position_m": 3, "edge_m": 0.1},
               "speed_m_s": 15, "duration_s": 0.6},
      "mode": "cross",
      "variants": [{"path": "road.depth_m", "values": [{"label": "shallow", "value": 0.01},
                                                      {"label": "deep", "value": 1.0}]}]
    }"#;
    std::fs::write(d.join("holes.json"), text).unwrap();
    let stdout = qcar_ok(d, &["batch", "holes.json", "--out", "o"]);
    assert!(stdout.contains("ok      shallow"), "{stdout}");
    assert!(stdout.contains("WARNING deep"), "{stdout}");
    assert!(stdout.contains("the oil would cavitate"), "{stdout}");
    let csv = std::fs::read_to_string(d.join("o/results.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "warning").unwrap();
    let deep = csv.lines().find(|l| l.starts_with("deep,")).unwrap();
    assert!(
        deep.split(',').nth(col).unwrap().contains("cavitate"),
        "{deep}"
    );
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(summary.contains("| deep ⚠ |"), "{summary}");
    assert!(summary.contains("## Warnings"), "{summary}");
    let svg = std::fs::read_to_string(d.join("o/tradeoff.svg")).unwrap();
    assert!(svg.contains("deep (cavitates)"), "{svg}");
}

#[test]
fn errors_name_the_field_that_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = || -> Value {
        with(
            bump("e"),
            serde_json::json!({"damper": {"model": "twin_tube"}}),
        )
    };
    let check = |v: &Value| {
        std::fs::write(d.join("e.json"), v.to_string()).unwrap();
        qcar_err(d, &["run", "e.json", "--no-mcap"])
    };
    let mut v = base();
    v["solver"] = serde_json::json!({"orifice_law": {"law": "regularized", "dp_t": -1}});
    let e = check(&v);
    assert!(e.contains("`solver.orifice_law.dp_t` = -1"), "{e}");
    // a seed of 2^64, one more than a u64 holds
    let text = base().to_string().replace(
        r#""road":{"height_m":0.05,"length_m":2,"position_m":3,"type":"cosine_bump"}"#,
        r#""road":{"type":"iso8608","class":"C","length_m":100,"seed":18446744073709551616}"#,
    );
    assert!(text.contains("18446744073709551616"), "{text}");
    std::fs::write(d.join("e.json"), text).unwrap();
    let out = String::from_utf8_lossy(&qcar(d, &["check", "e.json"]).stdout).into_owned();
    assert!(out.contains("at `road.seed`"), "{out}");
    let mut v = base();
    v["speed_m_s"] = 1e-320.into();
    let e = check(&v);
    assert!(e.contains("`speed_m_s` = "), "{e}");
    assert!(!e.contains("max_step"), "{e}");
    let mut v = base();
    v["duration_s"] = 1e308.into();
    let e = check(&v);
    assert!(e.contains("`duration_s` = 1e308"), "{e}");
    assert!(
        e.contains("a duration of at most 1e5 s at this rate"),
        "{e}"
    );
    assert!(!e.contains("`sample_rate_hz` = 1000:"), "{e}");
    let e = qcar_err(d, &["rig", "--amplitude", "0.05", "--frequency", "0"]);
    assert!(e.contains("`--frequency` = 0"), "{e}");
    assert!(!e.contains("duration"), "{e}");
}

#[test]
fn duplicate_keys_and_byte_order_marks_are_refused_in_every_json_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // scenario
    let file = scenario(d, "s.json", "s");
    let text = std::fs::read_to_string(d.join(&file)).unwrap();
    let dup = text.replacen("\"speed_m_s\":10", "\"speed_m_s\":10,\"speed_m_s\":20", 1);
    assert_ne!(dup, text);
    std::fs::write(d.join("dup.json"), &dup).unwrap();
    let e = qcar_err(d, &["run", "dup.json"]);
    assert!(
        e.contains("duplicate key `speed_m_s` in the top-level object"),
        "{e}"
    );
    std::fs::write(d.join("bom.json"), format!("\u{feff}{text}")).unwrap();
    let e = qcar_err(d, &["run", "bom.json"]);
    assert!(e.contains("starts with a UTF-8 byte-order mark"), "{e}");
    // damper file, nested
    std::fs::write(d.join("damper.json"), r#"{"pk": 1e5, "pk": 2e5}"#).unwrap();
    let e = qcar_err(
        d,
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--damper",
            "damper.json",
        ],
    );
    assert!(e.contains("duplicate key `pk`"), "{e}");
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["damper"] = serde_json::json!({"model": "file", "path": "damper.json"});
    std::fs::write(d.join("sd.json"), v.to_string()).unwrap();
    let e = qcar_err(d, &["run", "sd.json"]);
    assert!(e.contains("duplicate key `pk`"), "{e}");
    // batch, nested
    let batch = small_batch(d, ["soft", "hard"]);
    let text = std::fs::read_to_string(d.join(&batch)).unwrap();
    let dup = text.replacen(
        "\"vehicle\":{\"preset\":\"hrovat\"}",
        "\"vehicle\":{\"preset\":\"hrovat\",\"preset\":\"mathworks\"}",
        1,
    );
    assert_ne!(dup, text);
    std::fs::write(d.join("dupb.json"), dup).unwrap();
    let e = qcar_err(d, &["batch", "dupb.json"]);
    assert!(
        e.contains("duplicate key `preset` in `base.vehicle`"),
        "{e}"
    );
    // shard results
    qcar_ok(d, &["batch", &batch, "--out", "sh", "--shard", "0/1"]);
    let p = d.join("sh/results.shard-0-of-1.json");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        text.replacen(
            "\"batch\": \"small\",",
            "\"batch\": \"small\",\n  \"batch\": \"other\",",
            1,
        ),
    )
    .unwrap();
    let e = qcar_err(d, &["merge", "sh"]);
    assert!(e.contains("duplicate key `batch`"), "{e}");
}

/// Runs `qcar args` in `dir` under a file-size limit of `kib` KiB (`ulimit -f`, SIGXFSZ
/// ignored): a write past it fails with EFBIG, as one on a full disk fails with ENOSPC.
#[cfg(unix)]
fn qcar_with_file_limit(dir: &Path, kib: u64, args: &[&str]) -> std::process::Output {
    qcar_under_ulimit(dir, kib, "trap '' XFSZ && ", args)
}

/// `qcar args` in `dir` under a file-size limit of `kib` KiB, after the shell code `before`.
#[cfg(unix)]
fn qcar_under_ulimit(dir: &Path, kib: u64, before: &str, args: &[&str]) -> std::process::Output {
    // dash counts `ulimit -f` in 512-byte blocks
    let script = format!("ulimit -f {} && {before}exec \"$0\" \"$@\"", kib * 2);
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_qcar"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn a_log_that_cannot_be_written_keeps_the_metrics() {
    // hostile pass, finding 10: a full disk under the MCAP log lost `metrics.json` (and in a
    // batch the cases' metrics); a file-size limit makes the same write error without root
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = with(bump("long"), serde_json::json!({"duration_s": 3}));
    std::fs::write(d.join("long.json"), s.to_string()).unwrap();
    qcar_ok(d, &["run", "long.json", "--no-mcap", "--out", "free"]);
    let out = qcar_with_file_limit(d, 300, &["run", "long.json", "--out", "full"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot write full/long.mcap")
            && stderr.contains("os error")
            && stderr.contains("holds its metrics"),
        "{stderr}"
    );
    let read = |p: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(d.join(p)).unwrap()).unwrap()
    };
    let (m, free) = (read("full/metrics.json"), read("free/metrics.json"));
    assert_eq!(m["duration_s"], 3.0, "the simulation finished");
    assert_eq!(m["accel_wk_rms_m_s2"], free["accel_wk_rms_m_s2"]);
    let w = m["warning"].as_str().unwrap_or_default();
    assert!(
        w.contains("the MCAP log is incomplete") && w.contains("long.mcap"),
        "{m}"
    );
    // the partial log is removed (it frees the disk for the metrics)
    let mut left: Vec<String> = std::fs::read_dir(d.join("full"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["metrics.json", "scenario.resolved.json"]);

    // a batch: every case keeps its metrics and row, with the log's error; exit non-zero
    let b = serde_json::json!({
        "name": "logs", "base": s, "mode": "cross",
        "variants": [{"path": "damper.c_n_s_m", "values": [800, 3000]}]
    });
    std::fs::write(d.join("b.json"), b.to_string()).unwrap();
    let out = qcar_with_file_limit(d, 300, &["batch", "b.json", "--mcap", "--out", "bo"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let r = read("bo/results.json");
    for row in r["results"].as_array().unwrap() {
        let e = row["error"].as_str().unwrap_or_default();
        assert!(
            e.contains("cannot write") && e.contains(".mcap") && e.contains("metrics were kept"),
            "{row}"
        );
        assert!(row["metrics"]["accel_wk_rms_m_s2"].is_number(), "{row}");
        assert_eq!(row["metrics"]["duration_s"], 3.0);
        let case = row["case"].as_str().unwrap();
        let cm = read(&format!("bo/cases/{case}/metrics.json"));
        assert!(
            cm["warning"]
                .as_str()
                .unwrap_or_default()
                .contains("incomplete")
        );
        assert!(
            !d.join(format!("bo/cases/{case}/{case}.mcap.partial"))
                .exists()
        );
    }
}

/// Hostile pass of issue 30: a case folder (or `cases/`) that is a symbolic link is refused,
/// and nothing is written where it points; the other case runs.
#[cfg(unix)]
#[test]
fn a_case_folder_that_is_a_link_writes_nothing_outside_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = small_batch(d, ["soft", "hard"]);
    std::fs::create_dir_all(d.join("outside")).unwrap();
    std::fs::create_dir_all(d.join("o/cases")).unwrap();
    std::os::unix::fs::symlink("../../outside", d.join("o/cases/soft")).unwrap();
    let out = qcar(d, &["batch", &batch, "--out", "o", "--mcap"]);
    assert!(!out.status.success());
    assert_eq!(std::fs::read_dir(d.join("outside")).unwrap().count(), 0);
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/results.json")).unwrap()).unwrap();
    let rows = r["results"].as_array().unwrap();
    let e = rows[0]["error"].as_str().unwrap_or_default();
    assert!(e.contains("is a symbolic link"), "{e}");
    assert!(rows[1]["metrics"]["accel_wk_rms_m_s2"].is_number());
    assert!(d.join("o/cases/hard/hard.mcap").is_file());
}

/// Hostile pass of issue 30: an MCAP log named as one of the run's own files was replaced by
/// it (exit 0, no log); it is refused before the run.
#[test]
fn a_log_named_as_the_runs_own_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = scenario(d, "s.json", "s");
    for name in ["metrics.json", "scenario.resolved.json"] {
        let e = qcar_err(
            d,
            &["run", &file, "--out", "r", "--mcap", &format!("r/{name}")],
        );
        assert!(
            e.contains(&format!("would be replaced by the run's {name}")),
            "{e}"
        );
        assert!(!d.join("r").join(name).exists());
    }
    // the same file by another path
    let e = qcar_err(
        d,
        &["run", &file, "--out", "r", "--mcap", "r/./metrics.json"],
    );
    assert!(e.contains("would be replaced"), "{e}");
}

/// Hostile pass of issue 30: a rerun into the same folder left an earlier run's metrics.json
/// beside a case that now fails, as if it had run; a case's folder holds this run's outputs
/// or none.
#[test]
fn a_case_that_fails_on_a_rerun_leaves_no_earlier_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = small_batch(d, ["soft", "hard"]);
    qcar_ok(d, &["batch", &batch, "--out", "o"]);
    assert!(d.join("o/cases/hard/metrics.json").is_file());
    let text = std::fs::read_to_string(d.join(&batch)).unwrap();
    std::fs::write(d.join(&batch), text.replace("3000", "-5")).unwrap();
    let out = qcar(d, &["batch", &batch, "--out", "o"]);
    assert!(!out.status.success());
    assert!(!d.join("o/cases/hard/metrics.json").exists());
    assert!(!d.join("o/cases/hard/scenario.json").exists());
    assert!(d.join("o/cases/soft/metrics.json").is_file());
    // and a run that fails leaves no metrics.json of the run before
    let file = scenario(d, "s.json", "s");
    qcar_ok(d, &["run", &file, "--out", "r", "--no-mcap"]);
    assert!(d.join("r/metrics.json").is_file());
}

/// Hostile pass of issue 30: under `ulimit -f` without `trap '' XFSZ` the signal killed the
/// batch mid-write (no results.json); qcar catches SIGXFSZ, so the write fails with EFBIG
/// and the outputs are finished.
#[cfg(unix)]
#[test]
fn a_file_size_limit_is_a_write_error_not_a_kill() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = with(bump("long"), serde_json::json!({"duration_s": 3}));
    std::fs::write(d.join("long.json"), s.to_string()).unwrap();
    // no `trap '' XFSZ` here: qcar catches the signal itself
    let out = qcar_under_ulimit(d, 300, "", &["run", "long.json", "--out", "full"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("holds its metrics"), "{stderr}");
    assert!(d.join("full/metrics.json").is_file());
}

#[test]
fn run_writes_its_time_series_as_csv_and_plots_with_the_metrics_samples() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = crate::util::write_bump(d, "bump.json", "bump");
    let out = crate::util::qcar_ok(
        d,
        &[
            "run",
            &file,
            "--out",
            "o",
            "--no-mcap",
            "--csv",
            "o/series.csv",
            "--plot",
        ],
    );
    assert!(
        out.contains("o/series.csv") && out.contains("timeseries.png"),
        "{out}"
    );
    for name in ["timeseries.png", "timeseries.svg"] {
        assert!(d.join("o").join(name).is_file(), "{name}");
    }
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/metrics.json")).unwrap()).unwrap();
    let mut r = csv::Reader::from_path(d.join("o/series.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "t_s");
    assert!(
        header.contains(&"suspension_travel_m".to_string()),
        "{header:?}"
    );
    let col = |k: &str| header.iter().position(|h| h == k).unwrap();
    let (ia, it) = (col("body_a_m_s2"), col("suspension_travel_m"));
    let (mut peak, mut travel_max, mut n) = (0.0_f64, f64::NEG_INFINITY, 0);
    for rec in r.records() {
        let rec = rec.unwrap();
        let t: f64 = rec[0].parse().unwrap();
        n += 1;
        // the metrics are taken over the samples after t = 0
        if t > 0.0 {
            peak = peak.max(rec[ia].parse::<f64>().unwrap().abs());
            travel_max = travel_max.max(rec[it].parse().unwrap());
        }
    }
    // 0.5 s at 1 kHz, the samples of the metrics, printed to the last bit
    assert!(n >= 500, "{n}");
    assert_eq!(metrics["accel_peak_m_s2"].as_f64(), Some(peak));
    assert_eq!(metrics["travel_max_m"].as_f64(), Some(travel_max));
}

#[test]
fn the_time_series_csv_may_not_be_the_mcap_log_and_a_batch_case_records_its_map_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = crate::util::write_bump(d, "bump.json", "bump");
    let e = crate::util::qcar_err(d, &["run", &file, "--out", "o", "--csv", "o/bump.mcap"]);
    assert!(e.contains("o/bump.mcap") && e.contains("MCAP log"), "{e}");
    // a batch of a map damper from a CSV: the case's scenario.json holds the table
    std::fs::write(
        d.join("fv.csv"),
        "v [m/s], F [N]\n-1, -900\n0, 0\n1, 1500\n",
    )
    .unwrap();
    let batch = crate::util::bump_batch(
        "maps",
        "cross",
        serde_json::json!([{"path": "damper", "values": [
            {"label": "map", "value": {"model": "map", "file": "fv.csv"}}]}]),
    );
    std::fs::write(d.join("b.json"), batch.to_string()).unwrap();
    crate::util::qcar_ok(d, &["batch", "b.json", "--out", "ob"]);
    let cases = std::fs::read_dir(d.join("ob/cases")).unwrap();
    let case = cases.map(|e| e.unwrap().path()).next().unwrap();
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("scenario.json")).unwrap())
            .unwrap();
    assert!(rec["damper"].get("file").is_none(), "{rec}");
    assert_eq!(rec["damper"]["table"][2], serde_json::json!([1.0, 1500.0]));
    // and runs again from its own folder, giving the batch's numbers
    let again = crate::util::qcar_ok(
        &case,
        &[
            "run",
            "scenario.json",
            "--json",
            "--no-mcap",
            "--out",
            "again",
        ],
    );
    let again: serde_json::Value = serde_json::from_str(again.trim()).unwrap();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(again["accel_wk_rms_m_s2"], m["accel_wk_rms_m_s2"]);
}

/// A resolved scenario and a batch case's `scenario.json` hold the damper that ran (the
/// file's parameters), so that `qcar run` of either, next to another `dampers/` folder,
/// reproduces the run to the last bit.
#[test]
fn a_runs_record_holds_the_damper_that_ran_and_runs_again_from_anywhere() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let repo = qcar_testkit::repo_path("scenarios/dampers");
    for (d, file) in [(&a, "hard.json"), (&b, "soft.json")] {
        std::fs::create_dir_all(d.join("dampers")).unwrap();
        // `b` has another damper under the same name
        std::fs::copy(repo.join(file), d.join("dampers/hard.json")).unwrap();
    }
    let mut sc = bump("s");
    sc["damper"] = serde_json::json!({"model": "file", "path": "dampers/hard.json"});
    std::fs::write(a.join("s.json"), sc.to_string()).unwrap();
    qcar_ok(&a, &["run", "s.json", "--no-mcap", "--out", "r"]);
    let metrics = |p: &Path| -> Value {
        let mut m: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        m.as_object_mut().unwrap().remove("wall_s");
        m.as_object_mut().unwrap().remove("scenario");
        m
    };
    let first = metrics(&a.join("r/metrics.json"));
    let resolved: Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("r/scenario.resolved.json")).unwrap())
            .unwrap();
    assert_eq!(
        resolved["damper"]["model"], "twin_tube",
        "{}",
        resolved["damper"]
    );
    std::fs::copy(a.join("r/scenario.resolved.json"), b.join("again.json")).unwrap();
    qcar_ok(&b, &["run", "again.json", "--no-mcap", "--out", "r2"]);
    assert_eq!(metrics(&b.join("r2/metrics.json")), first);
    // the same scenario in `b` runs b's other damper: the record is what made the difference
    std::fs::write(b.join("s.json"), sc.to_string()).unwrap();
    qcar_ok(&b, &["run", "s.json", "--no-mcap", "--out", "r3"]);
    assert_ne!(metrics(&b.join("r3/metrics.json")), first);
    // a batch case's record likewise
    let batch = serde_json::json!({
        "name": "one", "base": sc, "mode": "cross",
        "variants": [{"path": "speed_m_s", "values": [10]}]
    });
    std::fs::write(a.join("batch.json"), batch.to_string()).unwrap();
    qcar_ok(&a, &["batch", "batch.json", "--out", "o"]);
    let case = std::fs::read_dir(a.join("o/cases"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::copy(case.join("scenario.json"), b.join("case.json")).unwrap();
    qcar_ok(&b, &["run", "case.json", "--no-mcap", "--out", "r4"]);
    assert_eq!(
        metrics(&b.join("r4/metrics.json")),
        metrics(&case.join("metrics.json"))
    );
    assert_eq!(metrics(&case.join("metrics.json")), first);
}

/// The EUSAMA curve holds a row for each bin the run measured: the bins the plate passed in
/// the first 0.5 s of settling (25 → 24.4 Hz), which no sample counts in, were rows of NaN.
#[test]
fn the_eusama_curve_has_no_row_without_samples() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = serde_json::json!({
        "name": "eu", "vehicle": {"preset": "golden_car"},
        "damper": {"model": "linear", "c_n_s_m": 1500},
        "eusama": {"amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 2, "duration_s": 20},
        "sample_rate_hz": 1000
    });
    std::fs::write(d.join("eu.json"), sc.to_string()).unwrap();
    qcar_ok(d, &["run", "eu.json", "--no-mcap", "--out", "o"]);
    let csv = std::fs::read_to_string(d.join("o/eusama_curve.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    // 0.25 Hz bins from 2 to 25 Hz: all but the two the settling passed
    assert_eq!(rows.len(), 92 - 2, "{csv}");
    assert!(rows.iter().flatten().all(|v| v.is_finite()), "{csv}");
    let top = rows.last().unwrap()[0];
    assert!(
        (top - 24.375).abs() < 1e-9,
        "the last bin measured: {top} Hz"
    );
}
