//! The map damper in a scenario: a map sampled from a linear or a piecewise-linear damper
//! gives that damper's quarter-car metrics; tables that are no damper are refused by file,
//! line or field; a run beyond the table says so.

use std::path::Path;

use qcar_core::Env;
use qcar_core::metrics::keys::Metric;
use qcar_core::metrics::record::Outcome;
use qcar_core::scenario;
use qcar_core::session::run_scenario;

/// A 7 cm, 1 m cosine bump at 10 m/s on the Hrovat car (the tyre lifts off, the bump stop
/// is hit), integrated to rtol 1e-10: two dampers that are the same function to rounding give
/// the same metrics to about that tolerance (at the default 1e-6 the step sequences of the
/// non-smooth contact events part by 2e-8) with `damper` (a JSON object).
fn bump(damper: &str) -> String {
    format!(
        r#"{{"name": "bump", "vehicle": {{"preset": "hrovat"}}, "damper": {damper},
            "road": {{"type": "cosine_bump", "height_m": 0.07, "length_m": 1, "position_m": 2}},
            "speed_m_s": 10, "duration_s": 1.5, "solver": {{"rtol": 1e-10}}}}"#
    )
}

fn outcome(text: &str, dir: &Path) -> Outcome {
    let s = scenario::parse(&Env::default(), text, dir).unwrap_or_else(|e| panic!("{e:#}"));
    run_scenario(&s, &mut ()).unwrap().outcome
}

fn err(text: &str, dir: &Path) -> String {
    match scenario::parse(&Env::default(), text, dir) {
        Ok(_) => panic!("should fail: {text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// Every numeric metric of `a` equals `b`'s to `rel` (relative, or absolute below 1e-12),
/// the keys of a map damper's velocity range aside.
fn assert_same_metrics(a: &Outcome, b: &Outcome, rel: f64, what: &str) {
    let mut compared = 0;
    for m in Metric::ALL {
        let (Some(x), Some(y)) = (m.value(a), m.value(b)) else {
            continue;
        };
        if matches!(*m, Metric::Steps | Metric::RhsEvals) {
            continue;
        }
        let tol = rel * x.abs().max(y.abs()).max(1e-12 / rel);
        assert!((x - y).abs() <= tol, "{what}: {}: {x} vs {y}", m.key());
        compared += 1;
    }
    assert!(compared > 15, "{what}: {compared} metrics compared");
}

/// `[v, F]` rows of `d` at the velocities `vs`, as JSON.
fn table(d: &dyn damper::Damper, vs: &[f64]) -> String {
    let rows: Vec<String> = vs
        .iter()
        .map(|&v| format!("[{v:?}, {:?}]", d.force(0.0, v, &[])))
        .collect();
    format!("[{}]", rows.join(", "))
}

#[test]
fn a_map_sampled_from_a_linear_damper_gives_its_metrics() {
    let lin = damper::Linear::new(1500.0).unwrap();
    let want = outcome(
        &bump(r#"{"model": "linear", "c_n_s_m": 1500}"#),
        Path::new("."),
    );
    let vs = [-3.0, -1.0, -0.25, 0.0, 0.1, 0.5, 3.0];
    for interp in ["pchip", "linear"] {
        let map = format!(
            r#"{{"model": "map", "interpolation": "{interp}", "table": {}}}"#,
            table(&lin, &vs)
        );
        let got = outcome(&bump(&map), Path::new("."));
        assert_same_metrics(&got, &want, 1e-9, interp);
        let r = got.map_range.expect("a map run reports its velocity range");
        assert_eq!(
            (r.map_velocity_min_m_s, r.map_velocity_max_m_s),
            (-3.0, 3.0)
        );
        assert!(r.damper_velocity_max_m_s > 0.1 && r.damper_velocity_min_m_s < -0.1);
        assert!(got.warning.is_none(), "{:?}", got.warning);
    }
    assert!(want.map_range.is_none());
}

#[test]
fn a_linear_map_at_a_piecewise_dampers_knots_gives_its_metrics() {
    let p = damper::PiecewiseLinear {
        rebound_low: 3000.0,
        rebound_high: 1000.0,
        compression_low: 1500.0,
        compression_high: 500.0,
        knee: 0.1,
    };
    let want = outcome(
        &bump(
            r#"{"model": "piecewise_linear", "rebound_low": 3000, "rebound_high": 1000,
                "compression_low": 1500, "compression_high": 500, "knee": 0.1}"#,
        ),
        Path::new("."),
    );
    // the knots, and one point beyond each: the extrapolation continues the high slopes
    let map = format!(
        r#"{{"model": "map", "interpolation": "linear", "table": {}}}"#,
        table(&p, &[-0.6, -0.1, 0.0, 0.1, 0.6])
    );
    let got = outcome(&bump(&map), Path::new("."));
    assert_same_metrics(&got, &want, 1e-9, "piecewise");
    // the bump drives the damper beyond ±0.6 m/s: the run says it left the table
    let r = got.map_range.unwrap();
    assert!(r.extrapolated(), "{r:?}");
    let w = got.warning.unwrap();
    assert!(
        w.contains("beyond the map's table (-0.6 to 0.6 m/s)"),
        "{w}"
    );
}

#[test]
fn a_map_file_reads_relative_to_its_scenario_and_scales_its_halves() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("fv.csv"),
        "v [m/s], F [N]\n-1.5, -1500\n-0.5, -600\n0, 0\n0.5, 1200\n1.5, 2500\n",
    )
    .unwrap();
    let base = outcome(&bump(r#"{"model": "map", "file": "fv.csv"}"#), dir.path());
    let s = scenario::parse(
        &Env::default(),
        &bump(r#"{"model": "map", "file": "fv.csv"}"#),
        dir.path(),
    )
    .unwrap();
    // the resolved scenario holds the table, not the file
    let resolved = serde_json::to_value(&s.resolved).unwrap();
    assert!(resolved["damper"].get("file").is_none(), "{resolved}");
    assert_eq!(
        resolved["damper"]["table"][4],
        serde_json::json!([1.5, 2500.0])
    );
    // doubling the rebound half doubles the rebound forces only
    let hard = scenario::parse(
        &Env::default(),
        &bump(r#"{"model": "map", "file": "fv.csv", "rebound_scale": 2}"#),
        dir.path(),
    )
    .unwrap();
    for (v, f) in [
        (0.5, 2400.0),
        (1.5, 5000.0),
        (-0.5, -600.0),
        (-1.5, -1500.0),
    ] {
        assert_eq!(hard.damper.force(0.0, v, &[]), f, "v = {v}");
    }
    assert!(base.road_holding.damper_force_max_n > 0.0);
}

#[test]
fn tables_that_are_no_damper_are_refused_by_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let csv = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    csv("short.csv", "v [m/s], F [N]\n-1, -900\n1, 900\n");
    csv(
        "back.csv",
        "v [m/s], F [N]\n-1, -900\n0, 0\n0.5, 800\n0.4, 900\n",
    );
    csv(
        "soft.csv",
        "v [m/s], F [N]\n-1, -900\n0, 0\n0.5, 800\n1, 700\n",
    );
    csv("nan.csv", "v [m/s], F [N]\n-1, -900\n0, 0\n1, NaN\n");
    csv("wrong.csv", "v [m/s], F [N]\n-1, 900\n0, 0\n1, 900\n");
    let at = |file: &str| {
        err(
            &bump(&format!(r#"{{"model": "map", "file": "{file}"}}"#)),
            dir.path(),
        )
    };
    let e = at("short.csv");
    assert!(
        e.contains("short.csv") && e.contains("2 points") && e.contains("at least 3"),
        "{e}"
    );
    let e = at("back.csv");
    assert!(
        e.contains("back.csv") && e.contains("line 5") && e.contains("[0.4, 900]"),
        "{e}"
    );
    assert!(e.contains("strictly increasing"), "{e}");
    let e = at("soft.csv");
    assert!(
        e.contains("line 5") && e.contains("F increasing with v"),
        "{e}"
    );
    let e = at("nan.csv");
    assert!(e.contains("nan.csv") && e.contains("line 4"), "{e}");
    let e = at("wrong.csv");
    assert!(e.contains("line 2") && e.contains("dissipates"), "{e}");
    let e = at("missing.csv");
    assert!(e.contains("missing.csv") && e.contains("at `file`"), "{e}");
    // inline tables name the field
    let e = err(
        &bump(r#"{"model": "map", "table": [[-1, -900], [0, 0], [1, -5]]}"#),
        Path::new("."),
    );
    assert!(e.contains("`damper.table[2]` = [1, -5]"), "{e}");
    let e = err(
        &bump(r#"{"model": "map", "table": [[-1, -900], [1, 900]], "file": "x.csv"}"#),
        Path::new("."),
    );
    assert!(e.contains("not both"), "{e}");
    let e = err(&bump(r#"{"model": "map"}"#), Path::new("."));
    assert!(e.contains("needs its points"), "{e}");
    let e = err(
        &bump(r#"{"model": "map", "table": [[-1, -900], [0, 0], [1, 900]], "rebound_scale": 0}"#),
        Path::new("."),
    );
    assert!(e.contains("`damper.rebound_scale` = 0"), "{e}");
    let e = err(&bump(r#"{"model": "map", "tabel": []}"#), Path::new("."));
    assert!(e.contains("unknown field `tabel`"), "{e}");
}
