//! `qcar rig` and `qcar paper` end to end.

use crate::util::{qcar_err, qcar_ok};
use serde_json::Value;

#[test]
fn rig_json_is_one_object_with_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = qcar_ok(
        dir.path(),
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--json",
            "--repeat",
            "3",
        ],
    );
    assert_eq!(
        out.trim().lines().count(),
        1,
        "exactly one JSON line: {out}"
    );
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    for key in [
        "force_max_n",
        "force_min_n",
        "p_a_max_pa",
        "p_a_min_pa",
        "p_b_max_pa",
        "p_b_min_pa",
        "p_c_max_pa",
        "p_c_min_pa",
        "energy_per_cycle_j",
        "steps",
        "rhs_evals",
        "solve_seconds_per_run",
        "solve_time_median_s",
        "solve_time_min_s",
        "solve_time_max_s",
        "run_time_median_s",
        "run_time_min_s",
        "run_time_max_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let fmax = v["force_max_n"].as_f64().unwrap();
    let fmin = v["force_min_n"].as_f64().unwrap();
    assert!(fmax > 300.0 && fmax < 400.0, "{fmax}");
    assert!(
        fmin < -150.0 && fmin > -250.0,
        "compression is negative: {fmin}"
    );
    assert!(v["energy_per_cycle_j"].as_f64().unwrap() > 0.0);
    assert!(v["p_a_max_pa"].as_f64().unwrap() > v["p_a_min_pa"].as_f64().unwrap());
    assert!(v["steps"].as_u64().unwrap() > 0 && v["rhs_evals"].as_u64().unwrap() > 0);
    assert!(v["solve_seconds_per_run"].as_f64().unwrap() > 0.0);
    assert_eq!(v["repeat"].as_u64(), Some(3));
    // the spread is ordered (no assertion on the values: the machine may be loaded)
    for kind in ["solve_time", "run_time"] {
        let t = |s: &str| v[format!("{kind}_{s}_s")].as_f64().unwrap();
        assert!(
            t("min") <= t("median") && t("median") <= t("max"),
            "{kind}: {v}"
        );
        assert!(t("min") > 0.0);
    }
}

#[test]
fn rig_set_and_damper_file_change_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let base = ["rig", "--amplitude", "0.05", "--frequency", "2", "--json"];
    let run = |extra: &[&str]| -> Value {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        serde_json::from_str(qcar_ok(dir.path(), &args).trim()).unwrap()
    };
    let paper = run(&[]);
    let leaky = run(&["--set", "delta0=0.3"]);
    assert!(leaky["force_max_n"].as_f64() < paper["force_max_n"].as_f64());
    std::fs::write(dir.path().join("leaky.json"), r#"{"delta0": 0.3}"#).unwrap();
    let from_file = run(&["--damper", "leaky.json"]);
    assert_eq!(from_file["force_max_n"], leaky["force_max_n"]);
    assert_eq!(from_file["damper"]["delta0"].as_f64(), Some(0.3));
    assert_eq!(
        from_file["damper"]["pk"].as_f64(),
        Some(2e5),
        "missing fields take the paper's values"
    );
    let exact = run(&["--orifice-law", "exact"]);
    let d = exact["force_max_n"].as_f64().unwrap() - paper["force_max_n"].as_f64().unwrap();
    assert!(d.abs() < 0.05, "{d}");
}

/// `--repeat` is bounded before anything is kept (4294967295 asked for 32 GiB and aborted),
/// `--csv` and `--plot` at one path are refused (the plot replaced the time series), and so
/// is `--dp-t` with the exact orifice law (here and in `qcar fmu`).
#[test]
fn rig_refuses_an_unbounded_repeat_and_one_path_for_two_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = ["rig", "--amplitude", "0.05", "--frequency", "2"];
    for (extra, want) in [
        (
            &["--repeat", "4294967295"][..],
            "--repeat 4294967295: allowed is 1 to 100000",
        ),
        (&["--repeat", "0"][..], "--repeat 0: allowed is 1 to 100000"),
        (
            &["--csv", "x.png", "--plot", "./x.png"][..],
            "--csv x.png and --plot ./x.png are the same file",
        ),
        // a negative value reaches its check (it was taken for an unknown flag)
        (
            &["--dp-t", "-1"][..],
            "= -1: allowed is a laminar transition pressure",
        ),
        // the exact law has no transition pressure: it was ignored without a word
        (
            &["--orifice-law", "exact", "--dp-t", "5"][..],
            "--dp-t 5: the laminar transition pressure belongs to the regularized orifice law",
        ),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let e = qcar_err(d, &args);
        assert!(
            e.contains(want) && !e.contains("panicked"),
            "{extra:?}: {e}"
        );
    }
    assert!(!d.join("x.png").exists(), "nothing written");
    std::fs::write(d.join("hard.json"), "{}").unwrap();
    let e = qcar_err(
        d,
        &[
            "fmu",
            "hard.json",
            "--orifice-law",
            "exact",
            "--dp-t",
            "5",
            "--out",
            "x.fmu",
        ],
    );
    assert!(e.contains("--dp-t 5: the laminar transition"), "{e}");
    qcar_ok(
        d,
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--repeat",
            "2",
        ],
    );
}

#[test]
fn rig_takes_every_damper_model_with_pressures_only_for_the_twin_tube() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("lin.json"),
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("fv.csv"),
        "v [m/s], F [N]\n-1, -1500\n0, 0\n0.2, 300\n1, 1500\n",
    )
    .unwrap();
    std::fs::write(
        d.join("map.json"),
        r#"{"model": "map", "file": "fv.csv", "interpolation": "linear"}"#,
    )
    .unwrap();
    let run = |damper: &str| -> Value {
        let args = [
            "rig",
            "--amplitude",
            "0.025",
            "--frequency",
            "3",
            "--json",
            "--damper",
            damper,
        ];
        serde_json::from_str(qcar_ok(d, &args).trim()).unwrap()
    };
    // the map is the linear damper (1500 N s/m) tabulated: the same peaks and energy, the
    // energy per cycle π c ω a²
    let (lin, map) = (run("lin.json"), run("map.json"));
    let w = std::f64::consts::TAU * 3.0;
    let energy = std::f64::consts::PI * 1500.0 * w * 0.025 * 0.025;
    for r in [&lin, &map] {
        let e = r["energy_per_cycle_j"].as_f64().unwrap();
        assert!((e - energy).abs() < 1e-3 * energy, "{e} vs {energy}");
        assert!(
            r.get("p_a_min_pa").is_none() && r.get("orifice_law").is_none(),
            "{r}"
        );
    }
    let f = |r: &Value| r["force_max_n"].as_f64().unwrap();
    assert!((f(&lin) - f(&map)).abs() < 1e-9 * f(&lin));
    assert_eq!(map["damper"]["model"], "map");
    assert_eq!(map["damper"]["table"][3], serde_json::json!([1.0, 1500.0]));
    let tt: Value = serde_json::from_str(
        qcar_ok(
            d,
            &["rig", "--amplitude", "0.025", "--frequency", "3", "--json"],
        )
        .trim(),
    )
    .unwrap();
    assert!(
        tt["p_a_min_pa"].as_f64().is_some() && tt["orifice_law"].is_object(),
        "{tt}"
    );
    let e = qcar_err(
        d,
        &[
            "rig",
            "--amplitude",
            "0.025",
            "--frequency",
            "3",
            "--damper",
            "map.json",
            "--set",
            "pk=3e5",
        ],
    );
    assert!(
        e.contains("--set pk=3e5") && e.contains("`map` damper"),
        "{e}"
    );
}

#[test]
fn rig_writes_csv_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = qcar_ok(
        dir.path(),
        &[
            "rig",
            "--amplitude",
            "0.03",
            "--frequency",
            "3",
            "--cycles",
            "2",
            "--csv",
            "ts.csv",
            "--plot",
            "loops.svg",
        ],
    );
    assert!(out.contains("peak rebound force"), "{out}");
    let csv = std::fs::read_to_string(dir.path().join("ts.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,x_m,v_m_s,force_n,p_a_pa,p_b_pa,p_c_pa,m_ab_kg_s,m_ba_kg_s,m_bc_kg_s,m_cb_kg_s,\
         opening_ab,opening_ba,opening_bc,opening_cb"
    );
    assert_eq!(csv.lines().count(), 1 + 2 * 2000 + 1);
    let svg = std::fs::read_to_string(dir.path().join("loops.svg")).unwrap();
    assert!(svg.contains("Force–velocity") && svg.contains("stroke velocity v [m/s]"));
    qcar_ok(
        dir.path(),
        &[
            "rig",
            "--amplitude",
            "0.03",
            "--frequency",
            "3",
            "--cycles",
            "1",
            "--plot",
            "l.png",
        ],
    );
    let png = std::fs::read(dir.path().join("l.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn rig_replays_a_measured_stroke() {
    let dir = tempfile::tempdir().unwrap();
    // the paper's sine, sampled at 2 kHz, replayed: the same peaks as the analytic sine
    let mut text = String::from("t_s,x_m\n");
    for k in 0..=4000 {
        let t = k as f64 / 2000.0;
        text += &format!("{t},{}\n", 0.05 * (std::f64::consts::TAU * 2.0 * t).sin());
    }
    std::fs::write(dir.path().join("stroke.csv"), text).unwrap();
    let replay: Value = serde_json::from_str(
        qcar_ok(
            dir.path(),
            &[
                "rig",
                "--stroke",
                "stroke.csv",
                "--frequency",
                "2",
                "--json",
            ],
        )
        .trim(),
    )
    .unwrap();
    let sine: Value = serde_json::from_str(
        qcar_ok(
            dir.path(),
            &["rig", "--amplitude", "0.05", "--frequency", "2", "--json"],
        )
        .trim(),
    )
    .unwrap();
    for key in ["force_max_n", "force_min_n", "energy_per_cycle_j"] {
        let (a, b) = (replay[key].as_f64().unwrap(), sine[key].as_f64().unwrap());
        assert!((a / b - 1.0).abs() < 2e-3, "{key}: {a} vs {b}");
    }
    assert_eq!(replay["excitation"], "stroke-file");
}

/// A measured stroke at rest for a second before it moves: the integrator may not step over
/// the move (it took 9 steps for 2 s and reported a peak force of 0 N); the peaks equal the
/// same move after a short rest.
#[test]
fn rig_sees_a_measured_move_after_a_long_rest() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |name: &str, points: &[(f64, f64)]| -> Value {
        let mut text = String::from("t_s,x_m\n");
        for (t, x) in points {
            text += &format!("{t},{x}\n");
        }
        std::fs::write(d.join(name), text).unwrap();
        serde_json::from_str(qcar_ok(d, &["rig", "--stroke", name, "--json"]).trim()).unwrap()
    };
    let late = run(
        "late.csv",
        &[(0.0, 0.0), (1.0, 0.0), (1.1, 0.01), (2.0, 0.01)],
    );
    // the same move after 0.1 s of rest (the interpolant's slopes at the move's ends are the
    // same: zero beside the rest and the hold)
    let early = run(
        "early.csv",
        &[(0.0, 0.0), (0.1, 0.0), (0.2, 0.01), (1.1, 0.01)],
    );
    for key in ["force_max_n", "force_min_n"] {
        let (a, b) = (late[key].as_f64().unwrap(), early[key].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-3 * b.abs().max(1.0),
            "{key}: {a} after the rest, {b} from t = 0"
        );
    }
    assert!(late["force_max_n"].as_f64().unwrap() > 50.0, "{late}");
}

#[test]
fn bad_input_gets_the_message_a_user_needs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rig = ["rig", "--amplitude", "0.05", "--frequency", "2"];
    let with = |extra: &[&str]| -> String {
        let args: Vec<&str> = rig.iter().chain(extra).copied().collect();
        qcar_err(d, &args)
    };
    let e = with(&["--set", "deltaO=0.2"]);
    assert!(
        e.contains("unknown parameter `deltaO`") && e.contains("delta0, delta1"),
        "{e}"
    );
    let e = with(&["--set", "a1=-5e-4"]);
    assert!(e.contains("`a1` = -0.0005") && e.contains("> 0"), "{e}");
    std::fs::write(d.join("typo.json"), r#"{"a_max_ab": 1e-5, "betta": 0.7}"#).unwrap();
    let e = with(&["--damper", "typo.json"]);
    assert!(
        e.contains("typo.json") && e.contains("unknown field `betta`") && e.contains("`beta`"),
        "{e}"
    );
    std::fs::write(d.join("bad.json"), "{\"pk\": }").unwrap();
    let e = with(&["--damper", "bad.json"]);
    assert!(
        e.contains("bad.json is not valid JSON") && e.contains("line 1"),
        "{e}"
    );
    let e = with(&["--damper", "missing.json"]);
    assert!(e.contains("cannot read damper file missing.json"), "{e}");
    let e = qcar_err(d, &["rig", "--amplitude", "0.3", "--frequency", "2"]);
    assert!(
        e.contains("the stroke leaves the cylinder: x = 0.3 m at t = 0.125 s")
            && e.contains("refused before the run"),
        "{e}"
    );
    let e = with(&["--plot", "loops.jpg"]);
    assert!(e.contains("only .svg or .png"), "{e}");
    std::fs::write(d.join("s.csv"), "t,x\n0,0\n0.1,0.01\n0.2,oops\n").unwrap();
    let e = qcar_err(d, &["rig", "--stroke", "s.csv"]);
    assert!(e.contains("s.csv") && e.contains("line 4"), "{e}");
    let e = with(&["--rtol", "0"]);
    assert!(
        e.contains("rtol") && e.contains("from 1e-14 to below 0.1"),
        "{e}"
    );
}

#[test]
fn paper_writes_its_figures_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = qcar_ok(dir.path(), &["paper", "--out", "figs"]);
    assert!(
        out.contains("| claim | measured | criterion | holds |"),
        "{out}"
    );
    for fig in ["fig2a", "fig2b", "fig3", "fig4a", "fig4b"] {
        for ext in ["svg", "png", "csv"] {
            let p = dir.path().join("figs").join(format!("{fig}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("figs/report.json")).unwrap(),
    )
    .unwrap();
    assert!(report.as_array().unwrap().len() >= 10);
    let csv = std::fs::read_to_string(dir.path().join("figs/fig4a.csv")).unwrap();
    assert!(csv.starts_with("pk_pa,t_s,x_m,v_m_s,force_n,p_a_pa,p_b_pa,p_c_pa\n"));
    // no temporary files left behind
    for e in std::fs::read_dir(dir.path().join("figs")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.starts_with('.'), "{name}");
    }
}

#[test]
fn check_validates_files_and_run_prints_one_json_object() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = qcar_testkit::repo_path("scenarios");
    let good = scenarios.join("speed_bump_10ms.json");
    let good = good.to_str().unwrap();
    std::fs::write(
        dir.path().join("bad.json"),
        r#"{"name": "b", "vehicle": {}, "damper": {"model": "linear", "c_n_s_m": 1000},
            "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 1, "sample_rate": 1000}"#,
    )
    .unwrap();
    let out = qcar_ok(dir.path(), &["check", good]);
    assert!(out.starts_with("ok "), "{out}");
    let out = crate::util::qcar(dir.path(), &["check", good, "bad.json"]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("INVALID bad.json") && stdout.contains("unknown field `sample_rate`"),
        "{stdout}"
    );
    let json = qcar_ok(dir.path(), &["run", good, "--json", "--out", "res"]);
    assert_eq!(json.trim().lines().count(), 1);
    let v: Value = serde_json::from_str(json.trim()).unwrap();
    assert!(v["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
    assert!(v["tyre_load_min_ratio"].as_f64().unwrap() < 1.0);
    let written: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("res/metrics.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(written["accel_wk_rms_m_s2"], v["accel_wk_rms_m_s2"]);
}

#[test]
fn run_takes_stdin_a_damper_file_and_field_sets_and_files_may_link_their_schema() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut scenario = crate::util::bump("b");
    scenario["$schema"] = serde_json::json!("scenario.schema.json");
    let text = scenario.to_string();
    std::fs::write(d.join("b.json"), &text).unwrap();
    std::fs::write(
        d.join("lin.json"),
        r#"{"model": "linear", "c_n_s_m": 3000}"#,
    )
    .unwrap();
    let json = |out: &str| -> Value { serde_json::from_str(out.trim()).unwrap() };
    let base = json(&qcar_ok(
        d,
        &["run", "b.json", "--json", "--no-mcap", "--out", "o"],
    ));
    // the same scenario on standard input
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_qcar"))
        .current_dir(d)
        .args(["run", "-", "--json", "--no-mcap", "--out", "o2"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let piped = json(&String::from_utf8_lossy(&out.stdout));
    assert_eq!(piped["accel_wk_rms_m_s2"], base["accel_wk_rms_m_s2"]);
    // --damper and --set: the file with those fields
    let stiffer = json(&qcar_ok(
        d,
        &[
            "run",
            "b.json",
            "--damper",
            "lin.json",
            "--json",
            "--no-mcap",
            "--out",
            "o3",
        ],
    ));
    let mut edited = scenario.clone();
    edited["damper"] = serde_json::json!({"model": "linear", "c_n_s_m": 3000});
    edited["road"]["height_m"] = serde_json::json!(0.03);
    std::fs::write(d.join("edited.json"), edited.to_string()).unwrap();
    let by_file = json(&qcar_ok(
        d,
        &["run", "edited.json", "--json", "--no-mcap", "--out", "o4"],
    ));
    let by_set = json(&qcar_ok(
        d,
        &[
            "run",
            "b.json",
            "--damper",
            "lin.json",
            "--set",
            "road.height_m=0.03",
            "--json",
            "--no-mcap",
            "--out",
            "o5",
        ],
    ));
    assert_eq!(by_set["accel_wk_rms_m_s2"], by_file["accel_wk_rms_m_s2"]);
    assert_ne!(stiffer["accel_wk_rms_m_s2"], base["accel_wk_rms_m_s2"]);
    let e = qcar_err(
        d,
        &["run", "b.json", "--set", "road.hieght_m=1", "--no-mcap"],
    );
    assert!(e.contains("unknown field `hieght_m`"), "{e}");
    // the error names the option that set the field, not the file alone
    assert!(
        e.contains("scenario file b.json with --set road.hieght_m=1: at `road`"),
        "{e}"
    );
    let e = qcar_err(d, &["run", "b.json", "--set", "nothing", "--no-mcap"]);
    assert!(e.contains("PATH=VALUE"), "{e}");
    // the schema names `$schema`; qcar check takes fit files
    let schema = json(&qcar_ok(d, &["schema"]));
    assert_eq!(schema["properties"]["$schema"]["type"], "string");
    let fit = qcar_testkit::repo_path("scenarios/dyno/fit_hard.json");
    let out = qcar_ok(d, &["check", fit.to_str().unwrap()]);
    assert!(
        out.contains("fit file") && out.contains("free parameters"),
        "{out}"
    );
}

/// `body_control_rms_m` of the golden car with a linear damper over a sine road at its body
/// resonance against the linear model's steady state: `A |Z_s/Z_r − 1| |H(f)| / √2`, `H` the
/// 0.5–2 Hz Butterworth band pass; less damping, more body motion relative to the road.
#[test]
fn body_control_is_the_band_passed_body_motion_relative_to_the_road() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = vehicle::Preset::GoldenCar.params();
    let (f_body, _) = vehicle::linear::natural_frequencies(&p);
    let (amplitude, speed) = (0.01, 10.0);
    let mut last = f64::INFINITY;
    for c in [3000.0, 1500.0, 700.0] {
        let sc = serde_json::json!({
            "name": "sine", "vehicle": {"preset": "golden_car"},
            "damper": {"model": "linear", "c_n_s_m": c},
            "road": {"type": "sine", "amplitude_m": amplitude, "wavelength_m": speed / f_body},
            "speed_m_s": speed, "duration_s": 120
        });
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let out = qcar_ok(d, &["run", "s.json", "--no-mcap", "--json", "--out", "o"]);
        let m: Value = serde_json::from_str(out.trim()).unwrap();
        let got = m["body_control_rms_m"].as_f64().unwrap();
        let r = vehicle::linear::response(&p, c, std::f64::consts::TAU * f_body);
        let relative = vehicle::linear::Complex::new(r.body.re - 1.0, r.body.im).abs();
        let band =
            1.0 / (1.0 + (0.5 / f_body).powi(4)).sqrt() / (1.0 + (f_body / 2.0).powi(4)).sqrt();
        let want = amplitude * relative * band / 2f64.sqrt();
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "c = {c} N s/m: body control {got} m, linear steady state {want} m"
        );
        assert!(got > 0.0 && got.is_finite());
        if last.is_finite() {
            assert!(
                got > last,
                "less damping must give more body motion ({got} vs {last})"
            );
        }
        last = got;
    }
}

/// A speed in km/h typed as m/s is refused by `check` and `run`, naming the field, and the
/// schema gives editors the range.
#[test]
fn a_speed_beyond_any_road_car_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (speed, ok) in [
        (360.0, false),
        (120.5, false),
        (0.001, false),
        (120.0, true),
        (0.01, true),
    ] {
        let mut sc = crate::util::bump("s");
        sc["speed_m_s"] = serde_json::json!(speed);
        // the bump over 5 m at any speed
        sc.as_object_mut().unwrap().remove("duration_s");
        sc["distance_m"] = serde_json::json!(5.5);
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let out = crate::util::qcar(d, &["check", "s.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert_eq!(out.status.success(), ok, "{speed} m/s: {text}");
        if !ok {
            assert!(
                text.contains(&format!("`speed_m_s` = {speed}"))
                    && text.contains("0.01 to 120 m/s"),
                "{text}"
            );
            let e = qcar_err(d, &["run", "s.json", "--no-mcap"]);
            assert!(e.contains("`speed_m_s`"), "{e}");
        }
    }
    let schema = qcar_ok(d, &["schema", "scenario"]);
    let v: Value = serde_json::from_str(&schema).unwrap();
    assert_eq!(
        v["properties"]["speed_m_s"]["maximum"], 120.0,
        "{}",
        v["properties"]["speed_m_s"]
    );
}

/// No message prints a number of 300 digits, whatever path formatted it (the last round
/// found `rig --amplitude 1e300`, `--set a1=1e300`, an ISO road of 1e300 m).
#[test]
fn no_message_prints_a_number_of_hundreds_of_digits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut sc = crate::util::bump("s");
    sc["road"] = serde_json::json!({"type": "iso8608", "class": "C", "length_m": 1e300, "seed": 1});
    std::fs::write(d.join("iso.json"), sc.to_string()).unwrap();
    let long = |text: &str| {
        let mut run = 0usize;
        text.chars().any(|c| {
            run = if c.is_ascii_digit() { run + 1 } else { 0 };
            run >= 25
        })
    };
    for args in [
        &["rig", "--amplitude", "1e300", "--frequency", "2"][..],
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--set",
            "a1=1e300",
        ][..],
        &["check", "iso.json"][..],
        &["run", "iso.json", "--no-mcap"][..],
    ] {
        let out = crate::util::qcar(d, args);
        assert!(!out.status.success(), "{args:?}");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!long(&text), "{args:?}: {text}");
        assert!(
            text.contains("1e300") || text.contains("1e-300"),
            "{args:?}: {text}"
        );
    }
}

/// Fields that had no range passed `check` and failed at t = 0 with "step size underflow",
/// naming no field: each is refused by `check` now, naming it.
#[test]
fn fields_that_stalled_the_integrator_have_a_range_that_check_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let twin = |k: &str, v: f64| serde_json::json!({"model": "twin_tube", "params": {k: v}});
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        ("damper", twin("p0", 1e300), "p0"),
        ("damper", twin("p0", 10.0), "p0"),
        ("damper", twin("v0", 1e300), "v0"),
        ("damper", twin("bulk_modulus", 1e300), "bulk_modulus"),
        (
            "damper",
            serde_json::json!({"model": "linear", "c_n_s_m": 1e300}),
            "c_n_s_m",
        ),
        (
            "road",
            serde_json::json!({"type": "iso8608", "gd_n0_m3": 1e300, "length_m": 100, "seed": 1}),
            "gd_n0_m3",
        ),
        (
            "road",
            serde_json::json!({"type": "iso8608", "class": "C", "waviness": 100, "length_m": 100, "seed": 1}),
            "waviness",
        ),
        (
            "solver",
            serde_json::json!({"orifice_law": {"law": "regularized", "dp_t": 1e300}}),
            "dp_t",
        ),
        ("solver", serde_json::json!({"rtol": 1e-300}), "rtol"),
        // the hostile pass's further fields
        ("damper", twin("a1", 1e-300), "a1"),
        ("damper", twin("a_max_ab", 1e300), "a_max_ab"),
        ("damper", twin("a_const_ab", 1e6), "a_const_ab"),
        ("damper", twin("mu", 1e6), "mu"),
        ("damper", twin("l", 1e300), "`damper.params.l`"),
        ("damper", twin("pk", 1e300), "`damper.params.pk`"),
        // a map whose velocities are 1e-300 apart: a damping rate of 1e300 N s/m
        (
            "damper",
            serde_json::json!({"model": "map", "table": [[-1, -1000], [0, 0], [1e-300, 10], [1, 1000]]}),
            "table[2]",
        ),
        (
            "damper",
            serde_json::json!({"model": "piecewise_linear", "rebound_low": 1e300, "rebound_high": 1400,
                               "compression_low": 1000, "compression_high": 900, "knee": 0.26}),
            "rebound_low",
        ),
    ];
    for (key, value, field) in cases {
        let mut sc = crate::util::bump("s");
        sc[key] = value.clone();
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let out = crate::util::qcar(d, &["check", "s.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(!out.status.success(), "{key} = {value}: {text}");
        assert!(
            text.contains(field) && !text.contains("underflow"),
            "{key} = {value}: {text}"
        );
    }
    // the shipped scenarios, dampers and studies stay inside
    let repo = qcar_testkit::repo_path("scenarios");
    for e in std::fs::read_dir(&repo).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            let out = crate::util::qcar(&repo, &["check", p.to_str().unwrap()]);
            assert!(
                out.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&out.stdout)
            );
        }
    }
}

/// Obstacle courses that `run` refused passed `check`: a 10 m wide tyre, a course 1e-300 m
/// wide, a kerb of 1e6 m. `check` refuses each now, naming the field with its path.
#[test]
fn obstacle_courses_that_run_refuses_are_refused_by_check_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let course = |width: f64, height: f64| {
        serde_json::json!({"length_m": 20, "width_m": width,
            "obstacles": [{"type": "kerb_up", "position_m": 3.0, "height_m": height}]})
    };
    let cases = [
        (
            course(2.0, 0.08),
            serde_json::json!(10.0),
            "vehicle.wheel_width_m",
        ),
        (
            course(1e-300, 0.08),
            serde_json::json!(0.205),
            "course.width_m",
        ),
        (
            course(2.0, 1e6),
            serde_json::json!(0.205),
            "course.obstacles[0].height_m",
        ),
        // a kerb above the hub: it ran to a tyre load of -70 x static (a hostile pass)
        (
            course(2.0, 1.5),
            serde_json::json!(0.205),
            "course.obstacles[0].height_m",
        ),
    ];
    for (c, tyre, field) in cases {
        let sc = serde_json::json!({
            "name": "k", "vehicle": {"preset": "hrovat", "wheel_width_m": tyre},
            "damper": {"model": "linear", "c_n_s_m": 1500},
            "course": c, "speed_m_s": 5, "duration_s": 2
        });
        std::fs::write(d.join("k.json"), sc.to_string()).unwrap();
        let out = crate::util::qcar(d, &["check", "k.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(!out.status.success(), "{field}: {text}");
        assert!(text.contains(&format!("`{field}`")), "{field}: {text}");
        let e = qcar_err(d, &["run", "k.json", "--no-mcap"]);
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
    }
}

/// An ISO road far longer than its drive (741 km for 40 m cost 423 MB and 9.4 s, per case
/// and thread) is refused before it is synthesised, naming `road.length_m`; 25 km (or a
/// hundred times the drive) is accepted.
#[test]
fn an_iso_road_far_longer_than_its_drive_is_refused_before_synthesis() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (length, ok) in [(741_000.0, false), (25_001.0, false), (25_000.0, true)] {
        let mut sc = crate::util::bump("s");
        sc["road"] =
            serde_json::json!({"type": "iso8608", "class": "C", "length_m": length, "seed": 1});
        sc["speed_m_s"] = serde_json::json!(10);
        sc["duration_s"] = serde_json::json!(4);
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let start = std::time::Instant::now();
        let out = crate::util::qcar(d, &["check", "s.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert_eq!(out.status.success(), ok, "{length} m: {text}");
        if !ok {
            assert!(
                text.contains("`road.length_m`") && text.contains("at most 25000 m"),
                "{text}"
            );
            // refused before the synthesis, not after
            assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
        }
    }
}

/// `qcar rig --csv` writes its rows as the run goes: the memory of a run of 500 000 samples
/// stays small (it held every sample: 180 MB here, 17 GB at the largest number of samples),
/// and the CSV holds every row.
#[test]
fn the_rig_csv_is_streamed_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args([
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--cycles",
            "50",
            "--samples",
            "10000",
            "--csv",
            "s.csv",
        ])
        .current_dir(d)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // the peak resident memory (VmHWM only grows) until the process ends
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0u64;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status_file)
            && let Some(kb) = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak_kb = peak_kb.max(kb);
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(child.wait().unwrap().success());
    assert!(peak_kb > 0, "no memory reading");
    assert!(peak_kb < 80_000, "peak {peak_kb} kB for 500 000 samples");
    let rows = std::io::BufRead::lines(std::io::BufReader::new(
        std::fs::File::open(d.join("s.csv")).unwrap(),
    ))
    .count();
    assert_eq!(rows, 500_001 + 1, "header and every sample");
}

/// `rig --amplitude` has the range of `fv --amplitude` (1e-300 printed 300 zeros and ran at
/// exit 0 with every result 0).
#[test]
fn the_rig_amplitude_has_a_range() {
    let dir = tempfile::tempdir().unwrap();
    for a in ["1e-300", "1e-20", "2"] {
        let e = qcar_err(dir.path(), &["rig", "--amplitude", a, "--frequency", "1"]);
        assert!(
            e.contains("--amplitude") && e.contains("0.1 mm"),
            "{a}: {e}"
        );
        assert!(!e.contains("00000000"), "{a}: {e}");
    }
}

/// A stroke record of 1e300 s overflowed the sample count (a panic) and a frequency of 1e300 Hz
/// stalled the integrator at t = 0: both are refused, naming the record's line or the option.
#[test]
fn the_rig_refuses_a_record_or_a_frequency_beyond_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.csv"), "t,x\n0,0\n1e300,0.01\n").unwrap();
    let e = crate::util::qcar_err(d, &["rig", "--stroke", "s.csv"]);
    assert!(e.contains("s.csv: line 3") && e.contains("1e5 s"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for f in ["1e300", "501"] {
        let e = crate::util::qcar_err(d, &["rig", "--amplitude", "0.01", "--frequency", f]);
        assert!(
            e.contains("--frequency") && e.contains("500 Hz"),
            "{f}: {e}"
        );
    }
    // the second hostile pass: 2^32 - 1 cycles blamed the frequency with an empty range; a
    // record of 1e5 s at the default rate named `sample_dt`, which is no option
    let e = crate::util::qcar_err(
        d,
        &[
            "rig",
            "--amplitude",
            "0.01",
            "--frequency",
            "2",
            "--cycles",
            "4294967295",
        ],
    );
    assert!(
        e.contains("--cycles 4294967295") && e.contains("5e7 cycles"),
        "{e}"
    );
    // ... and 1e5 cycles of 2000 samples named `sample_dt` too
    let e = crate::util::qcar_err(
        d,
        &[
            "rig",
            "--amplitude",
            "0.001",
            "--frequency",
            "1",
            "--cycles",
            "100000",
        ],
    );
    assert!(
        e.contains("--cycles 100000 × --samples 2000") && e.contains("--cycles 25000 or less"),
        "{e}"
    );
    let rows: String = (0..20)
        .map(|i| {
            format!(
                "{},{}\n",
                f64::from(i) * 1e5 / 19.0,
                0.01 * f64::from(i % 2)
            )
        })
        .collect();
    std::fs::write(d.join("long.csv"), format!("t,x\n{rows}")).unwrap();
    let e = crate::util::qcar_err(d, &["rig", "--stroke", "long.csv", "--frequency", "2"]);
    assert!(
        e.contains("--samples 10000") && e.contains("--samples 500 or less"),
        "{e}"
    );
}

/// A run that cannot end within its step budget is refused by `check` before it starts,
/// naming the field: a 1 mm sine at 100 m/s for 1000 s limits the step to 5 µs and needs at
/// least 2e8 steps (the budget 5e7); a co-simulation step of 1e-9 s (a half-hour kerb strike)
/// and 1e-5 s with 20 damper substeps over 2 km (4e7 physics steps × 20 = 8e8, the bound
/// 4e8).
#[test]
fn a_run_beyond_its_step_budget_is_refused_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let long_sine = crate::util::with(
        crate::util::bump("s"),
        serde_json::json!({
            "road": {"type": "sequence", "sections": [
                {"type": "cosine_bump", "height_m": 0.05, "length_m": 2, "position_m": 3},
                {"type": "sine", "amplitude_m": 0.001, "wavelength_m": 0.001}]},
            "speed_m_s": 100, "duration_s": 1000
        }),
    );
    let kerb = || {
        let mut v = crate::util::read_json(&qcar_testkit::repo_path("scenarios/kerb_strike.json"));
        v["damper"] = serde_json::json!({"model": "linear", "c_n_s_m": 1500});
        v
    };
    let mut tiny_step = kerb();
    tiny_step["co_simulation"]["step_s"] = serde_json::json!(1e-9);
    let mut long_course = kerb();
    long_course["co_simulation"]["step_s"] = serde_json::json!(1e-5);
    long_course["course"]["length_m"] = serde_json::json!(2100);
    long_course["co_simulation"]["damper_substeps"] = serde_json::json!(20);
    long_course["duration_s"] = serde_json::json!(400);
    // the second hostile pass: a least count under the budget, but not three times it (ran
    // 50 s into "more than max_steps")
    let trap = serde_json::json!({"name": "trap", "vehicle": {"preset": "hrovat"},
        "damper": {"model": "twin_tube"},
        "road": {"type": "sine", "wavelength_m": 0.001, "amplitude_m": 0.001},
        "speed_m_s": 20, "duration_s": 200});
    // ... and 8 times it (6 m/s: 1e7 steps by t = 102 s of 200, after a minute)
    let slow_trap = crate::util::with(
        trap.clone(),
        serde_json::json!({"speed_m_s": 6, "name": "slow_trap"}),
    );
    // the review: a bump a little shorter than a sine set the step limit and the margin of
    // 4, though the sine needs its ten steps a period whatever sets the limit
    let bump_and_sine = serde_json::json!({"name": "mixed", "vehicle": {"preset": "hrovat"},
        "damper": {"model": "twin_tube"},
        "road": {"type": "sequence", "sections": [
            {"type": "cosine_bump", "height_m": 0.01, "length_m": 0.0036, "position_m": 3},
            {"type": "sine", "amplitude_m": 0.001, "wavelength_m": 0.004}]},
        "speed_m_s": 15, "distance_m": 3000});
    for (sc, field, says) in [
        (
            bump_and_sine,
            "`road.sections[1].wavelength_m`",
            "margin of 16",
        ),
        (long_sine, "`road.sections[1].wavelength_m`", "budget"),
        (trap, "`road.wavelength_m`", "margin of 16"),
        (slow_trap, "`road.wavelength_m`", "margin of 16"),
        (tiny_step, "co_simulation.step_s", "1e-5"),
        (long_course, "duration_s", "4e8"),
    ] {
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let start = std::time::Instant::now();
        let out = crate::util::qcar(d, &["check", "s.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(!out.status.success(), "{field}: {text}");
        assert!(
            text.contains(field) && text.contains(says),
            "{field}: {text}"
        );
        assert!(start.elapsed().as_secs_f64() < 5.0);
        // `run` refuses it as `check` does, before any step
        let e = crate::util::qcar_err(d, &["run", "s.json", "--no-mcap", "--out", "o"]);
        assert!(e.contains(field), "{field}: {e}");
    }
}

/// A road feature far shorter than a tyre's contact patch (a bump of 1e-12 m, a sine of 1e-9
/// m wavelength) is refused by `check`, naming its field, instead of running into the step
/// limit for up to two minutes.
#[test]
fn road_features_have_a_shortest_length() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (road, field) in [
        (
            serde_json::json!({"type": "cosine_bump", "height_m": 0.05, "length_m": 1e-12, "position_m": 3}),
            "road.length_m",
        ),
        (
            serde_json::json!({"type": "sine", "amplitude_m": 0.01, "wavelength_m": 1e-9}),
            "road.wavelength_m",
        ),
        (
            serde_json::json!({"type": "pothole", "depth_m": 0.05, "length_m": 1e-7, "position_m": 3}),
            "road.length_m",
        ),
    ] {
        let mut sc = crate::util::bump("s");
        sc["road"] = road.clone();
        std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
        let start = std::time::Instant::now();
        let out = crate::util::qcar(d, &["check", "s.json"]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(!out.status.success(), "{road}: {text}");
        assert!(
            text.contains(&format!("`{field}`")) && text.contains("1 mm"),
            "{road}: {text}"
        );
        assert!(start.elapsed().as_secs_f64() < 5.0);
    }
}
