//! `qcar fmu`: the damper FMUs checked in fmpy (an FMI 2.0 implementation independent of
//! qcar; `tests/tools/fmu_check.py`): its validation, the paper's rig case against `qcar rig`,
//! a quarter car written in python around the FMU against `qcar run`, the refusal of a bad
//! parameter, and the saved and serialised state. They skip, with a message, only where
//! python3 or fmpy is missing (`.ci/run` installs fmpy 0.3.32).

use std::path::Path;

use qcar_testkit::{python_has, python_json, repo_path};

use crate::util::{qcar_err, qcar_ok};

const SCRIPT: &str = "tests/tools/fmu_check.py";
const INSTALL: &str = "python3 -m pip install fmpy==0.3.32";

/// Packs the shipped damper `name` (`scenarios/dampers/<name>.json`) into `dir/<name>.fmu`.
fn pack(dir: &Path, name: &str) -> String {
    let damper = repo_path(&format!("scenarios/dampers/{name}.json"));
    let out = dir.join(format!("{name}.fmu"));
    let printed = qcar_ok(
        dir,
        &[
            "fmu",
            damper.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(printed.contains("FMI 2.0 Co-Simulation"), "{printed}");
    out.display().to_string()
}

/// A column of a CSV file with a header.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let mut reader = csv::Reader::from_path(path).expect("a CSV file");
    let at = reader
        .headers()
        .expect("a header")
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    reader
        .records()
        .map(|r| r.expect("a row")[at].parse().expect("a number"))
        .collect()
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("a list")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

#[test]
fn every_damper_model_packs_into_an_fmu_that_fmpy_validates_and_runs() {
    if !python_has("fmu validation", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, params) in [("hard", 24), ("hard_linear", 1), ("hard_asymmetric", 5)] {
        let fmu = pack(dir.path(), name);
        let report = python_json(SCRIPT, &["validate", &fmu]);
        assert_eq!(
            report["problems"],
            serde_json::json!([]),
            "{name}: {report}"
        );
        // fmpy's own driver ran the default experiment: 0.1 s at 1 ms
        assert_eq!(report["simulated"], 101, "{name}: {report}");
        assert_eq!(report["model_identifier"], format!("qcar_{name}"));
        assert_eq!(report["can_get_and_set_fmu_state"], true);
        let vars: Vec<&str> = report["variables"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(&vars[..4], ["x", "v", "F", "power"], "{name}");
        let twin = name == "hard";
        // the twin-tube adds p_A, p_B, p_C, p_min, cavitation and rtol
        assert_eq!(
            vars.len(),
            4 + params + if twin { 6 } else { 0 },
            "{vars:?}"
        );
        assert_eq!(vars.contains(&"p_A"), twin, "{vars:?}");
    }
}

#[test]
fn the_twin_tube_fmu_on_the_papers_rig_case_gives_the_force_of_qcar_rig() {
    if !python_has("fmu rig case", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fmu = pack(dir.path(), "hard");
    // x = 5 cm sin(2π 2 Hz t), 4 cycles; the rig samples every 1 ms (500 per cycle)
    let csv = dir.path().join("rig.csv");
    let damper = repo_path("scenarios/dampers/hard.json");
    qcar_ok(
        dir.path(),
        &[
            "rig",
            "--damper",
            damper.to_str().unwrap(),
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--cycles",
            "4",
            "--samples",
            "500",
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    let rig_t = column(&csv, "t_s");
    let rig_f = column(&csv, "force_n");
    let fmu_run = python_json(SCRIPT, &["rig", &fmu, "0.05", "2", "4", "0.001"]);
    let (t, f) = (numbers(&fmu_run["t"]), numbers(&fmu_run["F"]));
    assert_eq!(t.len(), rig_t.len());
    let peak = rig_f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 1000.0, "the hard damper's peak force is {peak} N");
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        assert!(
            (t[k] - rig_t[k]).abs() < 1e-9,
            "sample {k}: {} s vs {} s",
            t[k],
            rig_t[k]
        );
        worst = worst.max((f[k] - rig_f[k]).abs());
    }
    eprintln!(
        "fmu vs qcar rig: worst |ΔF| {worst:.4} N of a {peak:.1} N peak ({:.2e})",
        worst / peak
    );
    assert!(
        worst <= 0.005 * peak,
        "worst |ΔF| = {worst} N, peak {peak} N"
    );
    // the pressures came through: nothing near cavitation on this case
    let p_min = numbers(&fmu_run["p_min"]);
    assert!(
        p_min.iter().all(|p| *p > 1e5),
        "lowest p_min {:?}",
        p_min.iter().cloned().fold(f64::INFINITY, f64::min)
    );
}

#[test]
fn a_python_quarter_car_around_the_fmu_gives_the_metrics_of_qcar_run() {
    if !python_has("fmu quarter car", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fmu = pack(dir.path(), "hard");
    let scenario = repo_path("scenarios/speed_bump_10ms.json");
    let out = dir.path().join("run");
    qcar_ok(
        dir.path(),
        &[
            "run",
            scenario.to_str().unwrap(),
            "--no-mcap",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let resolved = out.join("scenario.resolved.json");
    // the host steps the masses at 0.5 ms (RK4), the FMU's force between its points
    let host = python_json(
        SCRIPT,
        &["quarter-car", &fmu, resolved.to_str().unwrap(), "0.0005"],
    );
    for key in ["accel_wk_rms_m_s2", "tyre_load_rms_ratio"] {
        let want = metrics[key].as_f64().expect(key);
        let got = host[key].as_f64().expect(key);
        eprintln!("{key}: qcar run {want:.6}, fmpy quarter car {got:.6}");
        assert!(
            (got - want).abs() <= 0.01 * want,
            "{key}: fmpy quarter car {got}, qcar run {want}"
        );
    }
}

#[test]
fn a_negative_area_is_refused_at_initialisation_naming_the_field() {
    if !python_has("fmu bad parameter", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fmu = pack(dir.path(), "hard");
    let r = python_json(SCRIPT, &["bad-parameter", &fmu, "a1", "-5e-4"]);
    let status = r["status"].as_str().unwrap();
    assert!(status.starts_with("refused"), "{r}");
    let log = r["log"].to_string();
    assert!(log.contains("`a1` = -0.0005"), "{log}");
    assert!(log.contains("> 0"), "{log}");
    // a good value is accepted
    let ok = python_json(SCRIPT, &["bad-parameter", &fmu, "a1", "4.5e-4"]);
    assert_eq!(ok["status"], "accepted", "{ok}");
}

#[test]
fn a_saved_and_a_serialised_state_repeat_the_step_exactly() {
    if !python_has("fmu state", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fmu = pack(dir.path(), "hard");
    let r = python_json(SCRIPT, &["state", &fmu]);
    let first = r["first"].as_f64().unwrap();
    assert!(first.abs() > 10.0, "{r}");
    assert_eq!(r["again"].as_f64().unwrap(), first, "{r}");
    assert_eq!(r["serialised"].as_f64().unwrap(), first, "{r}");
}

#[test]
fn qcar_fmu_refuses_what_it_cannot_pack() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"a1": -1}"#).unwrap();
    let err = qcar_err(dir.path(), &["fmu", bad.to_str().unwrap()]);
    assert!(err.contains("a1"), "{err}");
    let damper = repo_path("scenarios/dampers/hard.json");
    let err = qcar_err(
        dir.path(),
        &[
            "fmu",
            damper.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ],
    );
    assert!(err.contains("it is a folder"), "{err}");
    let err = qcar_err(
        dir.path(),
        &[
            "fmu",
            damper.to_str().unwrap(),
            "--library",
            "/nonexistent/libqcar_fmu.so",
        ],
    );
    assert!(err.contains("no such file"), "{err}");
    let err = qcar_err(
        dir.path(),
        &["fmu", damper.to_str().unwrap(), "--rtol", "2"],
    );
    assert!(err.contains("rtol"), "{err}");
    // nothing but an FMU is replaced: not a link (as root, not a device), not an input
    let link = dir.path().join("link.fmu");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let err = qcar_err(
        dir.path(),
        &[
            "fmu",
            damper.to_str().unwrap(),
            "--out",
            link.to_str().unwrap(),
        ],
    );
    assert!(err.contains("symbolic link"), "{err}");
    let own = dir.path().join("own.json");
    std::fs::copy(&damper, &own).unwrap();
    let err = qcar_err(
        dir.path(),
        &["fmu", own.to_str().unwrap(), "--out", own.to_str().unwrap()],
    );
    assert!(err.contains("it is the input"), "{err}");
    assert!(
        std::fs::read_to_string(&own).unwrap().starts_with('{'),
        "the damper file is intact"
    );
    // a binary that is no shared object
    let err = qcar_err(
        dir.path(),
        &[
            "fmu",
            damper.to_str().unwrap(),
            "--library",
            own.to_str().unwrap(),
        ],
    );
    assert!(err.contains("not an ELF file"), "{err}");
    // an executable is an ELF file too (a position-independent one even a shared object):
    // it exports no fmi2 function
    let exe = env!("CARGO_BIN_EXE_qcar");
    let err = qcar_err(
        dir.path(),
        &["fmu", damper.to_str().unwrap(), "--library", exe],
    );
    assert!(
        err.contains("it exports no function fmi2Instantiate")
            || err.contains("an ELF file that is not a shared object"),
        "{err}"
    );
    assert!(
        err.contains("needs an FMI 2.0 Co-Simulation binary"),
        "{err}"
    );
}

#[test]
fn a_map_damper_fmu_interpolates_its_table_and_scales_it_by_parameter() {
    if !python_has("fmu map damper", "fmpy", INSTALL) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("map.json");
    std::fs::write(
        &map,
        r#"{"model": "map", "interpolation": "linear",
            "table": [[-1.0, -800.0], [0.0, 0.0], [1.0, 2000.0]]}"#,
    )
    .unwrap();
    let fmu = dir.path().join("map.fmu");
    qcar_ok(
        dir.path(),
        &["fmu", map.to_str().unwrap(), "--out", fmu.to_str().unwrap()],
    );
    let fmu = fmu.to_str().unwrap();
    let f = |v: &str, sets: &[&str]| -> f64 {
        let mut args = vec!["force", fmu, v];
        args.extend_from_slice(sets);
        python_json(SCRIPT, &args)["F"].as_f64().unwrap()
    };
    assert_eq!(f("0.5", &[]), 1000.0);
    assert_eq!(f("-0.5", &[]), -400.0);
    assert_eq!(f("0.5", &["rebound_scale=2"]), 2000.0);
    assert_eq!(
        f("-0.5", &["rebound_scale=2"]),
        -400.0,
        "only the rebound half"
    );
    // beyond the table: along the end segment, as qcar's map damper
    assert_eq!(f("1.5", &[]), 3000.0);
}
