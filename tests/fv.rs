//! `qcar fv`, the CVP test, end to end: its numbers are `qcar rig`'s at the same settings to
//! the last bit, a linear damper's CVP is `c v`, the exported map reads back as that curve,
//! and bad input is refused by name.

use crate::util::{qcar_err, qcar_ok, read_json};
use serde_json::Value;

#[test]
fn the_cvp_is_the_rigs_sine_test_to_the_last_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let hard = qcar_testkit::repo_path("scenarios/dampers/hard.json");
    let hard = hard.to_str().unwrap();
    qcar_ok(
        d,
        &[
            "fv",
            hard,
            "--velocities",
            "0.1,0.52",
            "--amplitude",
            "0.02",
            "--out",
            "fv",
        ],
    );
    let fv = read_json(&d.join("fv/fv.json"));
    let rows = fv["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for row in rows {
        let f = row["frequency_hz"].to_string();
        let rig: Value = serde_json::from_str(
            qcar_ok(
                d,
                &[
                    "rig",
                    "--damper",
                    hard,
                    "--amplitude",
                    "0.02",
                    "--frequency",
                    &f,
                    "--json",
                ],
            )
            .trim(),
        )
        .unwrap();
        // the same JSON numbers: the same bits
        assert_eq!(row["force_rebound_n"], rig["force_max_n"], "{row}");
        assert_eq!(row["force_compression_n"], rig["force_min_n"], "{row}");
        assert_eq!(
            row["energy_per_cycle_j"], rig["energy_per_cycle_j"],
            "{row}"
        );
        let p_min = ["p_a_min_pa", "p_b_min_pa", "p_c_min_pa"]
            .iter()
            .map(|k| rig[*k].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min);
        assert_eq!(row["pressure_min_pa"].as_f64(), Some(p_min), "{row}");
        assert_eq!(row["cavitation"], Value::Bool(false));
    }
    // the rebound force grows with the velocity, and rebound is harder than compression
    let f = |i: usize, k: &str| rows[i][k].as_f64().unwrap();
    assert!(f(1, "force_rebound_n") > f(0, "force_rebound_n"));
    assert!(f(1, "force_rebound_n") > -f(1, "force_compression_n"));
    for name in ["fv.csv", "cvp.png", "cvp.svg", "loops.png", "loops.svg"] {
        assert!(d.join("fv").join(name).is_file(), "{name}");
    }
    let csv = std::fs::read_to_string(d.join("fv/fv.csv")).unwrap();
    assert!(csv.starts_with("damper,v_peak_m_s,amplitude_m,frequency_hz,force_rebound_n"));
    assert_eq!(csv.lines().count(), 3);
}

#[test]
fn a_linear_dampers_cvp_is_c_v_and_exports_as_a_map_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("lin.json"),
        r#"{"model": "linear", "c_n_s_m": 2000}"#,
    )
    .unwrap();
    let out = qcar_ok(
        d,
        &[
            "fv",
            "lin.json",
            "--velocities",
            "0.1,0.5,1",
            "--export",
            "map",
            "--out",
            "fv",
        ],
    );
    assert!(out.contains("lin_cvp_map.json"), "{out}");
    let fv = read_json(&d.join("fv/fv.json"));
    for row in fv["rows"].as_array().unwrap() {
        let v = row["v_peak_m_s"].as_f64().unwrap();
        let fr = row["force_rebound_n"].as_f64().unwrap();
        let fc = row["force_compression_n"].as_f64().unwrap();
        // the peak of c v over a sampled cycle: within the sampling of 2000 points a cycle
        assert!((fr - 2000.0 * v).abs() < 1e-5 * 2000.0 * v, "{v}: {fr}");
        assert!((fc + 2000.0 * v).abs() < 1e-5 * 2000.0 * v, "{v}: {fc}");
        assert!(row["pressure_min_pa"].is_null() && row["cavitation"].is_null());
        // the energy of a cycle, π c ω A²
        let w = std::f64::consts::TAU * row["frequency_hz"].as_f64().unwrap();
        let e = std::f64::consts::PI * 2000.0 * w * 0.025 * 0.025;
        let got = row["energy_per_cycle_j"].as_f64().unwrap();
        assert!((got - e).abs() < 1e-3 * e, "{got} vs {e}");
    }
    let map = read_json(&d.join("fv/lin_cvp_map.json"));
    assert_eq!(map["model"], "map");
    let table = map["table"].as_array().unwrap();
    assert_eq!(table.len(), 7);
    assert_eq!(table[3], serde_json::json!([0.0, 0.0]));
    // the exported map on the rig is the linear damper again
    let rig = |damper: &str| -> f64 {
        let out = qcar_ok(
            d,
            &[
                "rig",
                "--damper",
                damper,
                "--amplitude",
                "0.025",
                "--frequency",
                "2",
                "--json",
            ],
        );
        serde_json::from_str::<Value>(out.trim()).unwrap()["force_max_n"]
            .as_f64()
            .unwrap()
    };
    let (a, b) = (rig("lin.json"), rig("fv/lin_cvp_map.json"));
    assert!((a - b).abs() < 1e-4 * a, "{a} vs {b}");
}

#[test]
fn bad_fv_input_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("lin.json"),
        r#"{"model": "linear", "c_n_s_m": 2000}"#,
    )
    .unwrap();
    std::fs::write(d.join("bad.json"), r#"{"model": "linear", "c_n_s_m": -1}"#).unwrap();
    let e = qcar_err(d, &["fv", "lin.json", "--velocities", "0.5,0.1"]);
    assert!(
        e.contains("--velocities") && e.contains("increasing"),
        "{e}"
    );
    let e = qcar_err(d, &["fv", "lin.json", "--velocities", "0,0.1"]);
    assert!(e.contains("--velocities: 0 m/s"), "{e}");
    let e = qcar_err(d, &["fv", "lin.json", "--amplitude=-0.01"]);
    assert!(e.contains("--amplitude -0.01"), "{e}");
    let e = qcar_err(d, &["fv", "lin.json", "--cycles", "1"]);
    assert!(e.contains("--cycles 1"), "{e}");
    let e = qcar_err(d, &["fv", "bad.json"]);
    assert!(
        e.contains("bad.json") && e.contains("`damper.c_n_s_m` = -1"),
        "{e}"
    );
    let e = qcar_err(d, &["fv", "missing.json"]);
    assert!(e.contains("missing.json"), "{e}");
    let e = qcar_err(d, &["fv", "lin.json", "--out", "bad.json"]);
    assert!(e.contains("--out bad.json: it is a file"), "{e}");
    // a stroke beyond the twin-tube's: that test fails with its reason, the others run
    let hard = qcar_testkit::repo_path("scenarios/dampers/hard.json");
    let out = crate::util::qcar(
        d,
        &[
            "fv",
            "lin.json",
            hard.to_str().unwrap(),
            "--amplitude",
            "0.5",
            "--velocities",
            "0.5",
        ],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("1 of 2 tests failed"), "{stderr}");
    let csv = std::fs::read_to_string(d.join("out/fv/fv.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("lin,"), "{csv}");
    assert!(csv.lines().nth(2).unwrap().contains("stroke"), "{csv}");
}

#[test]
fn a_map_tested_beyond_its_table_says_so_and_hostile_names_do_no_harm() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = r#"{"model": "map", "table": [[-0.5, -500], [0, 0], [0.5, 900]]}"#;
    std::fs::write(d.join("map.json"), map).unwrap();
    // a file name that is not UTF-8 is a label like any other
    #[cfg(unix)]
    let odd = {
        use std::os::unix::ffi::OsStrExt;
        let name = std::ffi::OsStr::from_bytes(b"odd\xff.json");
        std::fs::write(d.join(name), map).unwrap();
        name.to_owned()
    };
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_qcar"));
    cmd.current_dir(d)
        .args(["fv", "map.json", "--velocities", "0.2,1", "--out", "fv"]);
    #[cfg(unix)]
    cmd.arg(&odd);
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("EXTRAPOLATED"), "{stdout}");
    let fv = read_json(&d.join("fv/fv.json"));
    let rows = fv["rows"].as_array().unwrap();
    assert_eq!(rows[0]["extrapolated"], Value::Bool(false));
    assert_eq!(rows[1]["extrapolated"], Value::Bool(true));
    // the rig warns too
    let rig: Value = serde_json::from_str(
        qcar_ok(
            d,
            &[
                "rig",
                "--damper",
                "map.json",
                "--amplitude",
                "0.025",
                "--frequency",
                "8",
                "--json",
            ],
        )
        .trim(),
    )
    .unwrap();
    assert!(
        rig["warning"]
            .as_str()
            .unwrap()
            .contains("beyond the map's table"),
        "{rig}"
    );
    // absurd forces are refused by the table's bounds, not a panic in the run
    std::fs::write(
        d.join("huge.json"),
        r#"{"model": "map", "table": [[-1, -1e70], [0, 0], [1, 1e70]]}"#,
    )
    .unwrap();
    let e = qcar_err(d, &["fv", "huge.json"]);
    assert!(e.contains("huge.json") && e.contains("|F| ≤ 1e6 N"), "{e}");
    let e = qcar_err(d, &["fv", "map.json", "--amplitude", "1e-12"]);
    assert!(e.contains("--amplitude 1e-12"), "{e}");
}

/// The keys of a Chrono TSDA object that select another force functor than the velocity–force
/// damper (`ReadTSDAFunctorJSON`: a spring, a linear or degressive damper, a 2-D map).
const CHRONO_OTHER_FUNCTORS: [&str; 6] = [
    "Spring Coefficient",
    "Spring Curve Data",
    "Damping Coefficient",
    "Map Data",
    "Degressivity Compression",
    "Degressivity Expansion",
];

#[test]
fn the_cvp_exports_as_a_chrono_shock_and_a_csv_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let hard = qcar_testkit::repo_path("scenarios/dampers/hard.json");
    std::fs::copy(&hard, d.join("hard.json")).unwrap();
    let out = qcar_ok(
        d,
        &[
            "fv",
            "hard.json",
            "--export",
            "map,csv,chrono",
            "--out",
            "fv",
        ],
    );
    assert!(out.contains("hard_chrono_shock.json"), "{out}");
    let map = read_json(&d.join("fv/hard_cvp_map.json"));
    let table = map["table"].clone();
    // Chrono's own file: a "Shock" whose velocity-force table is "Damping Curve Data"
    let shipped = read_json(&qcar_testkit::repo_path(
        "tests/fixtures/chrono/DoubleWishboneCurve_Shock.json",
    ));
    let shipped_curve = &shipped["Shock"]["Damping Curve Data"];
    let chrono = read_json(&d.join("fv/hard_chrono_shock.json"));
    let obj = chrono.as_object().expect("a JSON object");
    assert_eq!(obj.keys().collect::<Vec<_>>(), ["Damping Curve Data"]);
    for key in CHRONO_OTHER_FUNCTORS {
        assert!(
            shipped["Shock"].get(key).is_none(),
            "the fixture is a curve damper"
        );
    }
    let curve = &chrono["Damping Curve Data"];
    assert_eq!(curve, &table, "the same points as the map damper");
    // the structure of the shipped table: rows of two numbers, v increasing through [0, 0],
    // F of the sign of v (Chrono negates it into the TSDA force)
    for rows in [shipped_curve, curve] {
        let rows = rows.as_array().unwrap();
        let mut last = f64::NEG_INFINITY;
        assert!(rows.iter().any(|r| r[0] == 0.0 && r[1] == 0.0));
        for r in rows {
            let r = r.as_array().unwrap();
            assert_eq!(r.len(), 2);
            let (v, f) = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap());
            assert!(v > last, "v increasing");
            assert!(f * v >= 0.0, "F of the sign of v: [{v}, {f}]");
            last = v;
        }
    }
    // pasted into the shipped Shock, it stays a curve damper with its locations
    let mut merged = shipped["Shock"].clone();
    for (k, v) in obj {
        merged[k] = v.clone();
    }
    let keys: Vec<&String> = merged.as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 3, "{keys:?}");
    // the CSV holds the same points and is a map damper's file
    let csv = std::fs::read_to_string(d.join("fv/hard_cvp_map.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("v_m_s,force_n"));
    let points: Vec<[f64; 2]> = lines
        .map(|l| {
            let (v, f) = l.split_once(',').unwrap();
            [v.parse().unwrap(), f.parse().unwrap()]
        })
        .collect();
    let want: Vec<[f64; 2]> = serde_json::from_value(table).unwrap();
    assert_eq!(
        points, want,
        "the CSV's numbers are the table's, bit for bit"
    );
    std::fs::write(
        d.join("from_csv.json"),
        r#"{"model": "map", "file": "fv/hard_cvp_map.csv"}"#,
    )
    .unwrap();
    qcar_ok(d, &["fv", "from_csv.json", "--out", "again"]);
    let first = read_json(&d.join("fv/fv.json"));
    let again = read_json(&d.join("again/fv.json"));
    // the map through its points: the CVP of the CVP is the CVP
    for (a, b) in first["rows"]
        .as_array()
        .unwrap()
        .iter()
        .zip(again["rows"].as_array().unwrap())
    {
        for key in ["force_rebound_n", "force_compression_n"] {
            let (a, b) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-6 * a.abs(), "{key}: {a} vs {b}");
        }
    }
}
