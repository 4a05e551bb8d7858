//! `qcar batch` and `qcar merge`: the shipped batch, failing cases, shards, determinism and
//! the messages of malformed batch files.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::util::{qcar, qcar_err, qcar_ok, read_json};

/// The shipped `scenarios/` folder, canonical.
fn scenarios() -> PathBuf {
    qcar_testkit::repo_path("scenarios").canonicalize().unwrap()
}

/// The shipped batch, `scenarios/batch_hard_vs_soft.json`, as a canonical path.
fn shipped() -> String {
    scenarios()
        .join("batch_hard_vs_soft.json")
        .display()
        .to_string()
}

/// The row of case `name` in a `results.json`.
fn row<'a>(results: &'a Value, name: &str) -> &'a Value {
    results["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["case"] == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

fn metric(results: &Value, case: &str, key: &str) -> f64 {
    row(results, case)["metrics"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{case}: no {key}"))
}

/// A small, fast batch: linear dampers (800, 1500, 3000 N·s/m) × two sprung masses (250,
/// 400 kg) on the bump for 1 s, in `dir/small.json` ([`crate::util::small_batch`]).
fn small_batch(dir: &Path) -> String {
    crate::util::small_batch(
        dir,
        serde_json::json!({"duration_s": 1}),
        serde_json::json!([
            {"path": "damper.c_n_s_m", "values": [800, 1500, 3000]},
            {"path": "vehicle.sprung_mass_kg", "values": [{"label": "light", "value": 250},
                                                          {"label": "heavy", "value": 400}]}
        ]),
    )
}

#[test]
fn the_shipped_batch_writes_every_file_and_shows_the_damper_tradeoff() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = qcar_ok(dir.path(), &["batch", &shipped(), "--out", "hvs"]);
    assert!(stdout.contains("12 cases in"), "{stdout}");
    let out = dir.path().join("hvs");
    for f in [
        "results.json",
        "results.csv",
        "summary.md",
        "tradeoff.svg",
        "tradeoff.png",
        "cases/soft-eusama/metrics.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let png = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("tradeoff.png")).unwrap(),
    ))
    .read_info()
    .unwrap();
    assert_eq!((png.info().width, png.info().height), (3 * 640, 480));
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    assert!(svg.contains("soft_linear") && svg.contains("road: eusama"));

    let r = read_json(&out.join("results.json"));
    let rows = r["results"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    assert!(rows.iter().all(|r| r["error"].is_null()), "{r:#}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13);
    assert!(csv.starts_with("case,label,damper,road,duration_s,accel_rms_m_s2"));

    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("## road: iso_c_20ms"), "{summary}");
    assert!(summary.contains("| damper | a_w RMS [m/s²] |"), "{summary}");
    assert!(summary.contains("EUSAMA [%]") && summary.contains("**"));
    assert!(summary.contains("Lower is better for a_w RMS"), "{summary}");

    // softer: better comfort on the ISO road, more dynamic travel; harder: more EUSAMA grip
    let m = |case: &str, key: &str| metric(&r, case, key);
    for (soft, hard) in [("soft", "hard"), ("soft_linear", "hard_linear")] {
        let iso = |d: &str, k: &str| m(&format!("{d}-iso_c_20ms"), k);
        assert!(iso(soft, "accel_wk_rms_m_s2") < iso(hard, "accel_wk_rms_m_s2"));
        assert!(iso(soft, "travel_dynamic_rms_m") > iso(hard, "travel_dynamic_rms_m"));
        assert!(
            m(&format!("{hard}-eusama"), "eusama_percent")
                > m(&format!("{soft}-eusama"), "eusama_percent") + 3.0
        );
    }
    // the twin-tube tunings (rebound ~3× compression) pack down on the rough road; their
    // symmetric linear equivalents do not
    assert!(m("hard-iso_c_20ms", "travel_mean_m") < -0.005);
    assert!(m("hard_linear-iso_c_20ms", "travel_mean_m").abs() < 0.001);

    // a case is exactly the scenario file it reproduces (speed_bump_10ms: hard, Hrovat car)
    let run = qcar_ok(
        dir.path(),
        &[
            "run",
            &scenarios()
                .join("speed_bump_10ms.json")
                .display()
                .to_string(),
            "--out",
            "single",
            "--json",
        ],
    );
    let single: Value = serde_json::from_str(&run).unwrap();
    let case = &row(&r, "hard-speed_bump_10ms")["metrics"];
    for (k, v) in case.as_object().unwrap() {
        assert_eq!(&single[k], v, "{k}");
    }
}

#[test]
fn a_broken_case_is_reported_and_the_others_finish() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"{
      "name": "broken",
      "base": {"name": "b", "vehicle": {"preset": "hrovat"},
               "damper": {"model": "linear", "c_n_s_m": 1500},
               "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 0.5},
      "mode": "cases",
      "variants": [
        {"label": "ok one", "set": {"damper.c_n_s_m": 1000}},
        {"label": "standing", "set": {"speed_m_s": 0}},
        {"label": "typo", "set": {"sped_m_s": 3}},
        {"label": "ok two", "set": {"damper.c_n_s_m": 2000}}
      ]
    }"#;
    std::fs::write(dir.path().join("b.json"), text).unwrap();
    let out = qcar(dir.path(), &["batch", "b.json", "--out", "o"]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("batch file b.json: 2 of 4 cases failed: `standing`, `typo`"),
        "{stderr}"
    );
    assert!(
        stdout.contains("FAILED  standing: case `standing`: `speed_m_s` = 0"),
        "{stdout}"
    );
    let r = read_json(&dir.path().join("o/results.json"));
    // labels with spaces keep what they can, and a hash that keeps them unique
    let ok_one = qcar_core::formats::file_name::file_name("ok one");
    assert!(ok_one.starts_with("ok_one~"), "{ok_one}");
    assert!(row(&r, &ok_one)["metrics"]["accel_wk_rms_m_s2"].is_number());
    assert!(row(&r, &qcar_core::formats::file_name::file_name("ok two"))["error"].is_null());
    let e = row(&r, "typo")["error"].as_str().unwrap();
    assert!(
        e.contains("unknown field `sped_m_s`") && e.contains("`speed_m_s`"),
        "{e}"
    );
    assert!(row(&r, "standing")["metrics"].is_null());
    assert_eq!(
        row(&r, &qcar_core::formats::file_name::file_name("ok two"))["params"]["damper.c_n_s_m"],
        "2000"
    );
    let summary = std::fs::read_to_string(dir.path().join("o/summary.md")).unwrap();
    assert!(summary.contains("4 cases, 2 ran, 2 failed"), "{summary}");
    assert!(
        summary.contains("- `typo`: case `typo`: at `sped_m_s`"),
        "{summary}"
    );
    let csv = std::fs::read_to_string(dir.path().join("o/results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
}

#[test]
fn merged_shards_equal_an_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_batch(dir.path());
    qcar_ok(dir.path(), &["batch", &file, "--out", "whole"]);
    for i in 0..4 {
        let shard = format!("{i}/4");
        let stdout = qcar_ok(
            dir.path(),
            &["batch", &file, "--out", "shared", "--shard", &shard],
        );
        assert!(
            stdout.contains(&format!("results.shard-{i}-of-4.json")),
            "{stdout}"
        );
    }
    assert!(!dir.path().join("shared/results.json").exists());
    // a missing shard is named
    std::fs::rename(
        dir.path().join("shared/results.shard-3-of-4.json"),
        dir.path().join("shard3.json"),
    )
    .unwrap();
    let e = qcar_err(dir.path(), &["merge", "shared"]);
    assert!(e.contains("shards 3/4 of batch `small` are missing"), "{e}");
    std::fs::rename(
        dir.path().join("shard3.json"),
        dir.path().join("shared/results.shard-3-of-4.json"),
    )
    .unwrap();
    qcar_ok(dir.path(), &["merge", "shared"]);
    for f in ["results.json", "results.csv", "summary.md"] {
        let a = std::fs::read_to_string(dir.path().join("whole").join(f)).unwrap();
        let b = std::fs::read_to_string(dir.path().join("shared").join(f)).unwrap();
        assert_eq!(a, b, "{f}");
    }
    assert!(dir.path().join("shared/tradeoff.png").is_file());
    // merging files names them
    let files: Vec<String> = (0..4)
        .map(|i| format!("shared/results.shard-{i}-of-4.json"))
        .collect();
    let mut args = vec!["merge", "--out", "from_files"];
    args.extend(files.iter().map(String::as_str));
    qcar_ok(dir.path(), &args);
    let a = std::fs::read_to_string(dir.path().join("whole/results.json")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("from_files/results.json")).unwrap();
    assert_eq!(a, b);
}

#[test]
fn merge_refuses_shards_of_different_batch_files() {
    // hostile pass, finding 5: B and B′ (same name, same number of cases, one value
    // changed) merged into one result set mixing both
    let dir = tempfile::tempdir().unwrap();
    let file = small_batch(dir.path());
    let text = std::fs::read_to_string(dir.path().join(&file)).unwrap();
    let changed = text.replace("[800,1500,3000]", "[900,1500,3000]");
    assert_ne!(text, changed);
    std::fs::write(dir.path().join("changed.json"), changed).unwrap();
    qcar_ok(
        dir.path(),
        &["batch", &file, "--shard", "0/2", "--out", "mb"],
    );
    qcar_ok(
        dir.path(),
        &["batch", "changed.json", "--shard", "1/2", "--out", "mb"],
    );
    let e = qcar_err(dir.path(), &["merge", "mb"]);
    assert!(
        e.contains("results.shard-1-of-2.json")
            && e.contains("results.shard-0-of-2.json")
            && e.contains("come from different batch files"),
        "{e}"
    );
    assert!(!dir.path().join("mb/results.json").exists());
    // the same batch file again merges, and the digest stays out of results.json
    qcar_ok(
        dir.path(),
        &["batch", &file, "--shard", "1/2", "--out", "mb"],
    );
    qcar_ok(dir.path(), &["merge", "mb"]);
    let merged = std::fs::read_to_string(dir.path().join("mb/results.json")).unwrap();
    assert!(!merged.contains("cases_digest"), "{merged}");
    let shard = read_json(&dir.path().join("mb/results.shard-0-of-2.json"));
    assert!(
        shard["cases_digest"]
            .as_str()
            .is_some_and(|d| d.starts_with("fnv1a64:")),
        "{shard}"
    );
}

#[test]
fn serial_and_parallel_results_are_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_qcar"))
            .args(["batch", &shipped(), "--out", out])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("on {threads} threads")));
        std::fs::read(dir.path().join(out).join("results.json")).unwrap()
    };
    // results.json prints every f64 in its shortest round-trip form: equal text, equal bits
    assert_eq!(run("1", "serial"), run("4", "parallel"));
}

#[test]
fn malformed_batch_files_say_what_to_fix() {
    let dir = tempfile::tempdir().unwrap();
    let base = r#"{"name": "b", "vehicle": {}, "damper": {"model": "linear", "c_n_s_m": 1500},
                   "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 0.2}"#;
    let err = |body: &str| {
        std::fs::write(dir.path().join("bad.json"), body).unwrap();
        qcar_err(dir.path(), &["batch", "bad.json"])
    };
    let cross = |variants: &str| {
        err(&format!(
            r#"{{"name": "x", "base": {base}, "mode": "cross", "variants": {variants}}}"#
        ))
    };
    let e = err("{\"name\": ");
    assert!(
        e.contains("invalid batch file bad.json: not valid JSON"),
        "{e}"
    );
    let e = err(&format!(
        r#"{{"name": "x", "base": {base}, "mode": "crosss", "variants": []}}"#
    ));
    assert!(
        e.contains("at `mode`: unknown variant `crosss`, expected `cross` or `cases`"),
        "{e}"
    );
    let e = err(r#"{"name": "x", "mode": "cross", "variants": []}"#);
    assert!(e.contains("missing field `base`"), "{e}");
    let e = err(r#"{"name": "x", "base": "nope.json", "mode": "cross", "variants": []}"#);
    assert!(
        e.contains("at `base`: cannot read scenario file") && e.contains("nope.json"),
        "{e}"
    );
    let e = cross("[]");
    assert!(e.contains("at `variants`: the list is empty"), "{e}");
    let e = cross(r#"[{"path": "damper", "values": []}]"#);
    assert!(
        e.contains("at `variants[0].values` (`damper`): the list is empty"),
        "{e}"
    );
    let e = cross(r#"[{"path": "vehicle..sprung_mass_kg", "values": [1]}]"#);
    assert!(
        e.contains("at `variants[0].path`: `vehicle..sprung_mass_kg` is not a field path"),
        "{e}"
    );
    let e = cross(r#"[{"path": "speed_m_s", "values": [{"label": "fast", "valeu": 30}]}]"#);
    assert!(
        e.contains(
            "at `variants[0].values[0].valeu`: unknown field `valeu`, expected `label` or `value`"
        ),
        "{e}"
    );
    let e = cross(r#"[{"name": "road", "values": [3]}]"#);
    assert!(
        e.contains("`road` has no `path`") && e.contains("\"set\""),
        "{e}"
    );
    let e = cross(r#"[{"path": "speed_m_s.x", "values": [1]}]"#);
    assert!(
        e.contains("case `1`: cannot set `speed_m_s.x`: `speed_m_s` is a number"),
        "{e}"
    );
    // labels that differ only in case would share a folder where the file system ignores
    // case (labels that sanitise alike, `a b` and `a/b`, get folders of their own)
    let e = err(&format!(
        r#"{{"name": "x", "base": {base}, "mode": "cases",
            "variants": [{{"label": "Ab", "set": {{}}}}, {{"label": "ab", "set": {{}}}}]}}"#
    ));
    assert!(
        e.contains("cases `Ab` and `ab` would share the output folder `cases/Ab`"),
        "{e}"
    );
    // two axes that set one field: the later would override the earlier in every case
    let e = cross(
        r#"[{"path": "speed_m_s", "values": [10, 11]},
            {"name": "fast", "values": [{"label": "f", "set": {"speed_m_s": 12}}]}]"#,
    );
    assert!(
        e.contains(
            "at `variants[1]`: `fast` sets `speed_m_s`, which `variants[0]` (`speed_m_s`) sets too"
        ),
        "{e}"
    );
    // one case that sets an object and a field inside it
    let e = err(&format!(
        r#"{{"name": "x", "base": {base}, "mode": "cases",
            "variants": [{{"label": "a", "set": {{"road.height_m": 0.02, "road": {{"type": "flat"}}}}}}]}}"#
    ));
    assert!(
        e.contains("at `variants[0].set`: sets both `road` and `road.height_m`"),
        "{e}"
    );
    let e = cross(
        r#"[{"path": "road.height_m", "values": [0.05]},
            {"path": "road", "values": [{"type": "flat"}]}]"#,
    );
    assert!(
        e.contains("`road` replaces `road`, which holds `road.height_m` of `variants[0]`"),
        "{e}"
    );
    let e = err(&format!(
        r#"{{"name": "x", "base": {base}, "mode": "cases", "variants": [{{"label": "a"}}]}}"#
    ));
    assert!(e.contains("at `variants[0]`: missing field `set`"), "{e}");
    let file = small_batch(dir.path());
    let e = qcar_err(dir.path(), &["batch", &file, "--shard", "4/4"]);
    assert!(e.contains("0 <= I < N"), "{e}");
}

#[test]
fn check_validates_every_case_of_a_batch_and_mcap_writes_one_log_per_case() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_batch(dir.path());
    let out = qcar_ok(dir.path(), &["check", &file]);
    assert!(
        out.contains("ok      small.json (batch small, 6 cases)"),
        "{out}"
    );
    // a variant value that breaks its case: check names the case and the field
    let text = std::fs::read_to_string(dir.path().join(&file))
        .unwrap()
        .replace("[800,1500,3000]", "[800,-5]");
    std::fs::write(dir.path().join("bad.json"), text).unwrap();
    let out = qcar(dir.path(), &["check", "bad.json"]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("INVALID bad.json: 2 of 4 cases of batch small are invalid")
            && stdout.contains("case `-5-light`: `damper.c_n_s_m` = -5: allowed is"),
        "{stdout}"
    );
    qcar_ok(dir.path(), &["batch", &file, "--out", "o", "--mcap"]);
    let cases = dir.path().join("o/cases");
    let mut logs = 0;
    for e in std::fs::read_dir(&cases).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        let bytes = std::fs::read(e.path().join(format!("{name}.mcap"))).unwrap();
        let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
        let n: u64 = summary.stats.unwrap().message_count;
        assert!(n > 1000, "{name}: {n} messages");
        logs += 1;
    }
    assert_eq!(logs, 6);
}

/// Hostile pass of issue 30: `check` called a batch file with broken JSON an invalid
/// scenario file; it names the kind of file by its keys, as `batch` does.
#[test]
fn check_names_a_broken_batch_file_a_batch_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("b.json"),
        r#"{"name": "x", "base": {}, "mode": "cross", "variants": ["#,
    )
    .unwrap();
    let out = qcar(d, &["check", "b.json"]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("invalid batch file") && !stdout.contains("scenario file"),
        "{stdout}"
    );
}

/// Hostile pass of issue 30: a label with `|` broke its row of the summary's table, and a
/// batch in which no case ran kept an earlier batch's trade-off plot and named it as written.
#[test]
fn labels_stay_in_their_cells_and_no_stale_plot_is_left() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = crate::util::bump_batch(
        "pipes",
        "cross",
        serde_json::json!([{"path": "damper.c_n_s_m", "values": [
            {"label": "soft|rebound", "value": 800}, {"label": "hard", "value": 3000}]}]),
    );
    std::fs::write(d.join("p.json"), batch.to_string()).unwrap();
    qcar_ok(d, &["batch", "p.json", "--out", "o"]);
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    let row = summary
        .lines()
        .find(|l| l.contains("soft"))
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(row.starts_with("| soft\\|rebound"), "{row}");
    assert!(d.join("o/tradeoff.png").is_file());
    // the same folder, every case invalid: no plot of the earlier batch is left
    std::fs::write(
        d.join("p.json"),
        batch.to_string().replace("800", "-1").replace("3000", "-2"),
    )
    .unwrap();
    let out = qcar(d, &["batch", "p.json", "--out", "o"]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("no case ran, so no trade-off plot"),
        "{stdout}"
    );
    assert!(!d.join("o/tradeoff.png").exists() && !d.join("o/tradeoff.svg").exists());
}

#[test]
fn a_batch_overlays_its_cases_time_histories_per_group_up_to_eight_cases() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let dampers = |n: usize| -> serde_json::Value {
        (0..n)
            .map(|k| {
                serde_json::json!({"label": format!("c{k}"),
                    "value": {"model": "linear", "c_n_s_m": 1000 + 200 * k}})
            })
            .collect()
    };
    let roads = serde_json::json!({"name": "road", "values": [
        {"label": "low", "set": {"road": {"type": "cosine_bump", "height_m": 0.03, "length_m": 2, "position_m": 3}}},
        {"label": "high", "set": {"road": {"type": "cosine_bump", "height_m": 0.06, "length_m": 2, "position_m": 3}}}]});
    let small = crate::util::bump_batch(
        "small",
        "cross",
        serde_json::json!([{"path": "damper", "values": dampers(3)}, roads]),
    );
    std::fs::write(d.join("small.json"), small.to_string()).unwrap();
    crate::util::qcar_ok(d, &["batch", "small.json", "--out", "s"]);
    for name in ["timeseries_low.png", "timeseries_high.svg"] {
        assert!(d.join("s").join(name).is_file(), "{name}");
    }
    // each case of an overlay draws its own too
    assert!(d.join("s/cases/c0-low/timeseries.png").is_file());
    let svg = std::fs::read_to_string(d.join("s/timeseries_low.svg")).unwrap();
    assert!(svg.contains("c0") && svg.contains("c2") && svg.contains("Wk-weighted"));
    // nine cases a group: no overlay, and a note says why
    let big = crate::util::bump_batch(
        "big",
        "cross",
        serde_json::json!([{"path": "damper", "values": dampers(9)}]),
    );
    std::fs::write(d.join("big.json"), big.to_string()).unwrap();
    let out = crate::util::qcar(d, &["batch", "big.json", "--out", "b"]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no timeseries overlay") && stderr.contains("9 cases"),
        "{stderr}"
    );
    assert!(!d.join("b/timeseries_all.png").exists());
}

#[test]
fn the_batch_schema_accepts_the_shipped_batch_and_refuses_a_typo() {
    let repo = qcar_testkit::repo_path(".");
    let schema: serde_json::Value =
        serde_json::from_str(&crate::util::qcar_ok(&repo, &["schema", "batch"])).unwrap();
    let shipped: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo.join("scenarios/batch_hard_vs_soft.json")).unwrap(),
    )
    .unwrap();
    let mut typo = shipped.clone();
    typo["mdoe"] = serde_json::json!("cross");
    let mut bad_mode = shipped.clone();
    bad_mode["mode"] = serde_json::json!("grid");
    let Some(errors) = qcar_testkit::schema_errors(
        "the_batch_schema_accepts_the_shipped_batch_and_refuses_a_typo",
        &schema,
        &[shipped, typo, bad_mode],
    ) else {
        return;
    };
    assert!(errors[0].is_empty(), "{:?}", errors[0]);
    assert!(
        errors[1].iter().any(|e| e.contains("mdoe")),
        "{:?}",
        errors[1]
    );
    assert!(!errors[2].is_empty());
}
