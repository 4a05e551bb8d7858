//! Faults found by the final hostile pass of issue 11: outputs that are not regular files,
//! a failed (not closed) stdout, rig runs with no end, damaged logs.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{bump_batch, qcar, qcar_err, write_bump as scenario};

/// An output that exists and is a symbolic link, a FIFO or a device is refused before the
/// run, and left as it was (it used to be replaced by a regular file: as root, `/dev/null`).
#[cfg(unix)]
#[test]
fn outputs_that_are_links_fifos_or_devices_are_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = scenario(d, "s.json", "s");
    let elsewhere = d.join("elsewhere.json");
    std::fs::write(&elsewhere, "kept").unwrap();
    std::os::unix::fs::symlink(&elsewhere, d.join("link.mcap")).unwrap();
    let e = qcar_err(d, &["run", &s, "--out", "o", "--mcap", "link.mcap"]);
    assert!(e.contains("is a symbolic link"), "{e}");
    assert!(
        std::fs::symlink_metadata(d.join("link.mcap"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "kept");

    let fifo = d.join("fifo.csv");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let e = qcar_err(
            d,
            &[
                "rig",
                "--amplitude",
                "0.01",
                "--frequency",
                "1",
                "--csv",
                "fifo.csv",
            ],
        );
        assert!(e.contains("not a regular file"), "{e}");
        use std::os::unix::fs::FileTypeExt;
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
    }
    // a linked metrics.json is refused before the run, not after it (its metrics were lost)
    std::fs::create_dir_all(d.join("o2")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, d.join("o2/metrics.json")).unwrap();
    let e = qcar_err(d, &["run", &s, "--out", "o2"]);
    assert!(e.contains("is a symbolic link"), "{e}");
    assert!(
        !d.join("o2/s.mcap").exists(),
        "refused before the run: no log"
    );
    assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "kept");
    // a device: the one every Unix has, reached through a link so nothing is at risk
    std::os::unix::fs::symlink("/dev/null", d.join("null.json")).unwrap();
    let e = qcar_err(d, &["run", &s, "--out", "o", "--mcap", "null.json"]);
    assert!(e.contains("is a symbolic link (to /dev/null)"), "{e}");
}

/// A write to stdout that fails for another reason than a closed reader (a full disk behind
/// `qcar schema > schema.json`) loses the command's product: it exits with 1, not 0.
#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_fails_the_command() {
    let dir = tempfile::tempdir().unwrap();
    let full = std::fs::File::options().write(true).open("/dev/full");
    let Ok(full) = full else {
        panic!("/dev/full exists on every Linux system");
    };
    let out = Command::new(env!("CARGO_BIN_EXE_qcar"))
        .arg("schema")
        .current_dir(dir.path())
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write to stdout"), "{err}");
}

/// A sine so slow that the run would never end is refused at once, naming `--frequency`
/// (it integrated for ever: the step budget grows with the duration).
#[test]
fn a_rig_run_with_no_end_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    for f in ["1e-20", "1e-300", "1e-6"] {
        let start = Instant::now();
        let e = qcar_err(
            dir.path(),
            &["rig", "--amplitude", "0.01", "--frequency", f],
        );
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{f}: took too long"
        );
        assert!(e.contains("`--frequency` = "), "{e}");
        assert!(e.contains("at most 1e5 s"), "{e}");
        assert!(e.len() < 400, "a short message, not 300 digits: {e}");
    }
    // a slow sine well inside the limit still runs
    let out = qcar(
        dir.path(),
        &[
            "rig",
            "--amplitude",
            "0.01",
            "--frequency",
            "0.01",
            "--cycles",
            "1",
            "--samples",
            "8",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A run shorter than a few samples is refused (it printed zero metrics, "not
/// uncomfortable", and a status "interrupted" for a run nobody interrupted).
#[test]
fn a_run_of_a_few_samples_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join(scenario(d, "s.json", "s"))).unwrap())
            .unwrap();
    v["duration_s"] = 1e-4.into();
    std::fs::write(d.join("short.json"), v.to_string()).unwrap();
    for cmd in ["check", "run"] {
        let out = qcar(d, &[cmd, "short.json"]);
        assert!(!out.status.success(), "{cmd} accepted a 0.1 ms run");
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(text.contains("at least 10 samples"), "{text}");
    }
}

/// Names and labels with control characters or bidirectional overrides are refused: they
/// recoloured the terminal, forged lines, broke `summary.md` and made the SVG ill-formed.
#[test]
fn names_with_control_characters_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    scenario(d, "e.json", "\u{1b}[31mRED\r\nFAKE ok line\u{202e}");
    let e = qcar_err(d, &["run", "e.json"]);
    assert!(e.contains("`name` = ") && e.contains("U+001B"), "{e}");
    assert!(
        !e.contains('\u{1b}'),
        "the name is escaped in the error: {e}"
    );
}

/// A shard row with neither metrics nor an error (a hand-edited file) is refused by
/// `merge`; it was listed ok with no numbers. So are a case name or label with a terminal
/// escape (it reached the terminal and `results.csv` raw), two rows of one case name and a
/// metric no run gives (a negative time on the bump stop).
#[test]
fn merge_refuses_a_row_with_neither_metrics_nor_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = bump_batch(
        "small",
        "cross",
        serde_json::json!([{"path": "damper.c_n_s_m", "values": [800, 3000]}]),
    );
    std::fs::write(d.join("small.json"), batch.to_string()).unwrap();
    for shard in ["0/2", "1/2"] {
        crate::util::qcar_ok(d, &["batch", "small.json", "--shard", shard, "--out", "o"]);
    }
    let shards: Vec<_> = std::fs::read_dir(d.join("o"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("shard"))
        .collect();
    assert_eq!(shards.len(), 2, "{shards:?}");
    let good = std::fs::read_to_string(&shards[0]).unwrap();
    let other: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&shards[1]).unwrap()).unwrap();
    let other_case = other["results"][0]["case"].clone();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| {
                v["results"][0]["metrics"] = serde_json::Value::Null;
                v["results"][0]["error"] = serde_json::Value::Null;
            }),
            "at `results[0]`: neither `metrics` nor `error`",
        ),
        (
            Box::new(|v| v["results"][0]["case"] = "y\u{1b}]0;pwn\u{7}".into()),
            "`results[0].case` = ",
        ),
        (
            Box::new(|v| v["results"][0]["label"] = "x\u{1b}[31m\nok fake".into()),
            "`results[0].label` = ",
        ),
        (
            Box::new(move |v| v["results"][0]["case"] = other_case.clone()),
            "are both case",
        ),
        (
            Box::new(|v| v["results"][0]["metrics"]["bump_stop_s"] = (-1).into()),
            "at `results[0].metrics.bump_stop_s`: -1 is below zero",
        ),
    ];
    for (edit, want) in edits {
        let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
        edit(&mut v);
        std::fs::write(&shards[0], v.to_string()).unwrap();
        let out = qcar(d, &["merge", "o"]);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(want), "{want}: {e}");
        assert!(
            !e.contains('\u{1b}') && !out.stdout.contains(&0x1b),
            "escaped: {e}"
        );
        assert!(!d.join("o/results.csv").exists(), "{want}: nothing merged");
    }
    std::fs::write(&shards[0], &good).unwrap();
    crate::util::qcar_ok(d, &["merge", "o"]);
}

/// An obstacle of a course that the drive never reaches is refused (the run gave all-zero
/// metrics, "not uncomfortable", at exit 0), by `check` as by `run`.
#[cfg(feature = "rapier")]
#[test]
fn a_course_obstacle_beyond_the_drive_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shipped = qcar_testkit::repo_path("scenarios/kerb_strike.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shipped).unwrap()).unwrap();
    v["course"]["obstacles"][0]["position_m"] = 15.0.into();
    v["damper"] = serde_json::json!({"model": "linear", "c_n_s_m": 1500});
    std::fs::write(d.join("far.json"), v.to_string()).unwrap();
    for cmd in ["check", "run"] {
        let out = qcar(d, &[cmd, "far.json"]);
        assert!(
            !out.status.success(),
            "{cmd} accepted an obstacle beyond the drive"
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(
            text.contains("`course.obstacles[0].position_m` = 15 m lies beyond the drive"),
            "{text}"
        );
    }
}

/// Every temporary file has one name rule, so the leftover of a killed write — a plot's, a
/// table's, an FMU's — is named by the next command on that folder: `tune` (and `--resume`),
/// `rig`, `run` (the plot writer's `.NAME.png.*.tmp.png` was matched by none of them).
#[test]
fn leftovers_of_killed_writes_are_named_by_every_command_that_writes_there() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // what a killed plot write leaves: the prefix every temporary file has now
    let leftover = format!(
        "{}front.png.Ab12Cd.tmp.png",
        qcar_core::formats::atomic::TMP_PREFIX
    );
    // the rig beside its plot
    std::fs::create_dir_all(d.join("rig")).unwrap();
    std::fs::write(d.join("rig").join(&leftover), b"half a png").unwrap();
    let out = crate::util::qcar(
        d,
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--plot",
            "rig/loops.png",
        ],
    );
    assert!(out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains(&leftover) && e.contains("temporary file of a write"),
        "{e}"
    );
    // a study's folder, at the start and on --resume
    std::fs::write(
        d.join("linear.json"),
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    )
    .unwrap();
    let study = serde_json::json!({
        "name": "t", "base_damper": "linear.json", "vehicle": {"preset": "golden_car"},
        "variables": [{"name": "c", "params": ["c_n_s_m"], "min": 300, "max": 6000}],
        "scenarios": [{"label": "bump", "scenario": crate::util::study_bump()}],
        "objectives": [{"name": "comfort", "metric": "accel_wk_rms_m_s2"}],
        "optimiser": {"population": 4, "generations": 1},
        "release": {"speed_factors": []}, "robustness": {"tolerance": 0}
    });
    std::fs::write(d.join("study.json"), study.to_string()).unwrap();
    std::fs::create_dir_all(d.join("o")).unwrap();
    std::fs::write(d.join("o").join(&leftover), b"half a png").unwrap();
    for args in [
        &["tune", "study.json", "--out", "o"][..],
        &["tune", "study.json", "--out", "o", "--resume"][..],
    ] {
        let out = crate::util::qcar(d, args);
        assert!(out.status.success(), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(&leftover), "{args:?}: {e}");
    }
    // and the plot writer's own temporary files carry the prefix
    let files = qcar_core::formats::files::Files::new();
    let tmp = qcar_core::formats::atomic::AtomicFile::create(
        &files,
        &d.join("x.png"),
        ".x.png.",
        ".tmp.png",
    )
    .unwrap();
    let name = tmp
        .path()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(
        name.starts_with(qcar_core::formats::atomic::TMP_PREFIX),
        "{name}"
    );
}
