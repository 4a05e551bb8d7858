//! Scenario files: the shipped ones run, and bad ones give the message a user needs.

use std::path::Path;

use qcar_core::Env;
use qcar_core::scenario::{self, load};
use qcar_core::session::run_scenario;

/// Parses scenario text with a new environment.
fn parse(text: &str, dir: &Path) -> qcar_core::Result<qcar_core::scenario::Scenario> {
    scenario::parse(&Env::default(), text, dir)
}

fn err(text: &str) -> String {
    match parse(text, Path::new(".")) {
        Ok(_) => panic!("should fail: {text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// Whether the scenario file at `path` is an obstacle course (the `rapier` feature's).
fn on_course(path: &Path) -> bool {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.get("course").is_some()
}

#[test]
fn shipped_scenarios_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut ran = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let batch = path.file_name().is_some_and(|n| {
            let n = n.to_string_lossy();
            n.starts_with("batch_") || n.starts_with("tune_")
        });
        if path.extension().is_some_and(|e| e == "json") && !batch {
            // a course needs the obstacle path: without the feature its fields (`course`,
            // `co_simulation`) are unknown
            if !cfg!(feature = "rapier") && on_course(&path) {
                let Err(e) = load(&Env::default(), &path) else {
                    panic!("{}: ran without the obstacle path", path.display());
                };
                assert!(format!("{e:#}").contains("unknown field `"), "{e:#}");
                continue;
            }
            let s = load(&Env::default(), &path)
                .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            let m =
                run_scenario(&s, &mut ()).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            assert!(
                m.outcome.comfort.accel_wk_rms_m_s2 > 0.0,
                "{}",
                path.display()
            );
            ran += 1;
        }
    }
    assert!(ran >= 1);
}

#[test]
fn bad_scenarios_name_the_field_and_the_allowed_values() {
    let base = |extra: &str| {
        format!(
            r#"{{"name": "x", "vehicle": {{"preset": "hrovat"}}, "damper": {{"model": "linear", "c_n_s_m": 1500}},
               "road": {{"type": "flat"}}, "speed_m_s": 10, "duration_s": 1 {extra}}}"#
        )
    };
    assert!(parse(&base(""), Path::new(".")).is_ok());
    let e = err(&base(r#", "sped_m_s": 3"#));
    assert!(
        e.contains("unknown field `sped_m_s`") && e.contains("`speed_m_s`"),
        "{e}"
    );
    let e = err(
        r#"{"name": "x", "vehicle": {"preset": "hrovat", "sprung_mass_kg": -3}, "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 1}"#,
    );
    assert!(
        e.contains("`vehicle.sprung_mass_kg` = -3") && e.contains("> 0 [kg]"),
        "{e}"
    );
    let e = err(
        r#"{"name": "x", "vehicle": {"preset": "porsche"}, "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 1}"#,
    );
    assert!(
        e.contains("`vehicle.preset`") && e.contains("\"golden_car\""),
        "{e}"
    );
    let e = err(
        r#"{"name": "x", "vehicle": {}, "damper": {"model": "linear", "c_n_s_m": 1500},
            "road": {"type": "sequence", "sections": [
               {"type": "cosine_bump", "height_m": 0.05, "length_m": 1, "position_m": 5},
               {"type": "pothole", "depth_m": -0.1, "length_m": 1, "position_m": 9}]},
            "speed_m_s": 10, "duration_s": 1}"#,
    );
    assert!(
        e.contains("`road.sections[1].depth_m` = -0.1") && e.contains("> 0 [m]"),
        "{e}"
    );
    // errors inside tagged enums (a road inside a sequence) name the full field path
    let seq = |third: &str| {
        format!(
            r#"{{"name": "x", "vehicle": {{}}, "damper": {{"model": "linear", "c_n_s_m": 1500}},
            "road": {{"type": "sequence", "sections": [{{"type": "flat"}},
               {{"type": "sequence", "sections": [{{"type": "flat"}}, {third}]}}]}},
            "speed_m_s": 10, "duration_s": 1}}"#
        )
    };
    let e = err(&seq(
        r#"{"type": "cosine_bump", "height_m": "5 cm", "length_m": 1, "position_m": 5}"#,
    ));
    assert!(
        e.contains("at `road.sections[1].sections[1].height_m`: invalid type: string \"5 cm\""),
        "{e}"
    );
    let e = err(&seq(
        r#"{"type": "cosine_bump", "heigth_m": 0.05, "length_m": 1, "position_m": 5}"#,
    ));
    assert!(
        e.contains("at `road.sections[1].sections[1]`: unknown field `heigth_m`")
            && e.contains("`height_m`"),
        "{e}"
    );
    let e = err(&seq(
        r#"{"type": "cosine_bump", "length_m": 1, "position_m": 5}"#,
    ));
    assert!(
        e.contains("at `road.sections[1].sections[1]`: missing field `height_m`"),
        "{e}"
    );
    let e = err(&seq(r#"{"type": "cosine_bunp", "height_m": 0.05}"#));
    assert!(
        e.contains("unknown variant `cosine_bunp`") && e.contains("`cosine_bump`"),
        "{e}"
    );
    let e = err(
        r#"{"name": "x", "vehicle": {}, "damper": {"model": "twin_tube", "params": {"pk": 1e5, "bta": 1}},
            "road": {"type": "flat"}, "speed_m_s": 10, "duration_s": 1}"#,
    );
    assert!(
        e.contains("at `damper.params`: unknown field `bta`") && e.contains("`beta`"),
        "{e}"
    );
    let e = err(&base("").replace(r#""speed_m_s": 10"#, r#""speed_m_s": 0"#));
    assert!(
        e.contains("`speed_m_s` = 0") && e.contains("> 0 [m/s]"),
        "{e}"
    );
    let e = err(&base(r#", "sample_rate_hz": 200"#));
    assert!(
        e.contains("`sample_rate_hz` = 200") && e.contains(">= 1000 Hz"),
        "{e}"
    );
    let e = err(&base(r#", "eusama": {}"#));
    assert!(e.contains("either `road` or `eusama`"), "{e}");
    let e = err(&base("").replace(r#""class""#, "x").replace(
        r#"{"type": "flat"}"#,
        r#"{"type": "iso8608", "class": "Z", "length_m": 100}"#,
    ));
    assert!(
        e.contains("road") && e.contains("`Z`") && e.contains("`A`"),
        "{e}"
    );
}

#[test]
fn the_hard_tuning_holds_the_road_better_on_the_eusama_rig() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let pct = |name: &str| {
        let s = load(&Env::default(), &dir.join(name)).unwrap();
        let m = run_scenario(&s, &mut ()).unwrap();
        let e = m.outcome.eusama.expect("a plate run has a EUSAMA result");
        assert!(
            e.frequency_at_min_hz > 8.0 && e.frequency_at_min_hz < 16.0,
            "{e:?}"
        );
        (
            e.eusama_percent,
            e.phase_min_deg.expect("bins between the resonances"),
        )
    };
    let ((hard, hard_phase), (soft, soft_phase)) = (pct("eusama_hard.json"), pct("eusama.json"));
    assert!(hard > soft + 3.0, "hard {hard} % vs soft {soft} %");
    assert!(
        hard_phase > soft_phase + 2.0,
        "φ_min hard {hard_phase}° vs soft {soft_phase}°"
    );
    assert!((0.0..=100.0).contains(&soft) && hard <= 100.0);
}

#[test]
fn the_schema_validates_every_shipped_scenario_and_rejects_typos() {
    let schema = qcar_core::scenario::schema::scenario_schema().to_value();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut names = Vec::new();
    let mut instances = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        // batch files by their name (the folder may be called anything, `wt-batch`)
        if path.extension().is_some_and(|e| e == "json")
            && !path.file_name().is_some_and(|n| {
                let n = n.to_string_lossy();
                n.starts_with("batch_") || n.starts_with("tune_")
            })
            && (cfg!(feature = "rapier") || !on_course(&path))
        {
            instances.push(serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap());
            names.push(path.display().to_string());
        }
    }
    assert!(names.len() >= 5, "{names:?}");
    // a typo in the vehicle, and a road whose tagged variant has a field of the wrong type
    instances.push(
        serde_json::json!({"name": "x", "vehicle": {"preset": "hrovat", "sprung_mas_kg": 3},
        "damper": {"model": "linear", "c_n_s_m": 1000}, "road": {"type": "flat"}, "speed_m_s": 10}),
    );
    instances.push(
        serde_json::json!({"name": "x", "road": {"type": "cosine_bump", "height_m": "5 cm",
        "length_m": 2, "position_m": 1}, "speed_m_s": 10}),
    );
    let Some(errors) = qcar_testkit::schema_errors(
        "the_schema_validates_every_shipped_scenario_and_rejects_typos",
        &schema,
        &instances,
    ) else {
        return;
    };
    for (name, e) in names.iter().zip(&errors) {
        assert!(e.is_empty(), "{name}: {e:?}");
    }
    let n = names.len();
    assert!(
        errors[n].iter().any(|e| e.contains("sprung_mas_kg")),
        "{:?}",
        errors[n]
    );
    assert!(
        !errors[n + 1].is_empty(),
        "a string height validates: {:?}",
        errors[n + 1]
    );
}

/// The schema's defaults are the models' own: `solver.method` the integrator's default
/// method (its description names it too), `solver.rtol` the integrator's default tolerance,
/// `sample_rate_hz` the vehicle's default rate, and the co-simulation's those of the
/// obstacle path.
#[test]
fn the_schema_defaults_are_the_models_defaults() {
    let schema = qcar_core::scenario::schema::scenario_schema().to_value();
    let solver = &schema["$defs"]["SolverSpec"]["properties"];
    let method = damper::Method::default().name();
    assert_eq!(solver["method"]["default"], serde_json::json!(method));
    let described = solver["method"]["description"].as_str().unwrap();
    assert!(
        described.contains(&format!("default {method}")),
        "{described}"
    );
    assert_eq!(
        solver["rtol"]["default"],
        serde_json::json!(damper::ode::DEFAULT_RTOL)
    );
    assert_eq!(
        schema["properties"]["sample_rate_hz"]["default"],
        serde_json::json!(vehicle::DEFAULT_SAMPLE_RATE_HZ)
    );
    #[cfg(feature = "rapier")]
    {
        let co = &schema["$defs"]["CoSimulationSpec"]["properties"];
        assert_eq!(
            co["step_s"]["default"],
            serde_json::json!(vehicle::obstacle::DEFAULT_STEP_S)
        );
        assert_eq!(
            co["damper_substeps"]["default"],
            serde_json::json!(vehicle::obstacle::DEFAULT_DAMPER_SUBSTEPS)
        );
    }
}

/// The shipped kerb strike takes the rapier path: the wheel meets the kerb edge ahead of the
/// hub (two contacts, ground and edge; a backward hub force), so the rigid cylinder climbs
/// more gently than the point-follower tyre on the same 8 cm step, which sees an
/// instantaneous jump in tyre deflection.
#[cfg(feature = "rapier")]
#[test]
fn the_kerb_strike_runs_on_the_rapier_path_and_is_gentler_than_a_point_follower() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let file = dir.join("kerb_strike.json");
    let rigid = run_scenario(&load(&Env::default(), &file).unwrap(), &mut ()).unwrap();
    let o = rigid
        .outcome
        .obstacle
        .expect("a course runs on the obstacle path");
    assert_eq!(o.contacts_max, 2, "{o:?}");
    assert!(o.hub_force_x_min_n < -1000.0, "{o:?}");
    assert_eq!(rigid.outcome.steps, 2000, "1 ms physics steps over 2 s");
    // the same kerb as a sharp step under a point-follower tyre (the ODE path)
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("course");
    o.remove("co_simulation");
    o.insert(
        "road".into(),
        serde_json::json!({"type": "step", "height_m": 0.08, "position_m": 3.0}),
    );
    let point = run_scenario(
        &qcar_core::scenario::parse_value(&Env::default(), v, &dir).unwrap(),
        &mut (),
    )
    .unwrap();
    assert!(point.outcome.obstacle.is_none());
    let (r, p) = (&rigid.outcome.road_holding, &point.outcome.road_holding);
    assert!(
        r.damper_force_min_n > 0.8 * p.damper_force_min_n,
        "compression peak rigid {} N vs point {} N",
        r.damper_force_min_n,
        p.damper_force_min_n
    );
    assert!(
        rigid.outcome.comfort.accel_wk_rms_m_s2 < 0.9 * point.outcome.comfort.accel_wk_rms_m_s2,
        "rigid {} vs point {}",
        rigid.outcome.comfort.accel_wk_rms_m_s2,
        point.outcome.comfort.accel_wk_rms_m_s2
    );
    // both climbed the kerb: the body ends near 8 cm up
    assert!(r.travel_min_m < -0.05 && p.travel_min_m < -0.05);
}

#[cfg(feature = "rapier")]
#[test]
fn obstacle_course_errors_name_the_field() {
    let base = r#"{"name": "k", "vehicle": {}, "damper": {"model": "linear", "c_n_s_m": 1500},
        "course": {"length_m": 20, "obstacles": [{"type": "kerb_up", "position_m": 3, "height_m": 0.08}]},
        "speed_m_s": 5, "duration_s": 2}"#;
    let e = err(&base.replace(r#""height_m": 0.08"#, r#""height_m": -0.08"#));
    assert!(
        e.contains("`course.obstacles[0].height_m` = -0.08: allowed is"),
        "{e}"
    );
    // a step up the wheel cannot climb: its edge at or above the static hub height (the
    // default car's wheel: 0.3 m radius); one just below it runs
    for (obstacle, field) in [
        (
            r#""type": "kerb_up", "position_m": 3, "height_m": 1.5"#,
            "height_m` = 1.5",
        ),
        (
            r#""type": "cleat", "position_m": 3, "length_m": 0.1, "height_m": 0.3"#,
            "height_m` = 0.3",
        ),
        (
            r#""type": "pothole", "position_m": 3, "length_m": 1, "depth_m": 0.4"#,
            "depth_m` = 0.4",
        ),
    ] {
        let sc = base.replace(
            r#""type": "kerb_up", "position_m": 3, "height_m": 0.08"#,
            obstacle,
        );
        let e = err(&sc);
        assert!(
            e.contains(&format!("`course.obstacles[0].{field}")) && e.contains("static hub height"),
            "{e}"
        );
    }
    // just below the hub a kerb is climbable, and a pothole shorter than the wheel is
    // bridged whatever its depth (the wheel sinks R − √(R² − (L/2)²) into it)
    let car = qcar_core::scenario::parse(&Env::default(), base, Path::new("."))
        .unwrap()
        .vehicle;
    let hub = car.wheel_radius_m - car.static_tyre_deflection();
    for obstacle in [
        format!(
            r#""type": "kerb_up", "position_m": 3, "height_m": {}"#,
            hub - 1e-3
        ),
        r#""type": "pothole", "position_m": 3, "length_m": 0.3, "depth_m": 0.4"#.to_string(),
    ] {
        let sc = base.replace(
            r#""type": "kerb_up", "position_m": 3, "height_m": 0.08"#,
            &obstacle,
        );
        parse(&sc, Path::new(".")).unwrap_or_else(|e| panic!("{obstacle}: {e:#}"));
    }
    let e = err(&base.replace(r#""height_m": 0.08"#, r#""heigt_m": 0.08"#));
    assert!(
        e.contains("at `course.obstacles[0]`: unknown field `heigt_m`"),
        "{e}"
    );
    let e = err(&base.replace(r#""duration_s": 2"#, r#""duration_s": 5"#));
    assert!(
        e.contains("`duration_s` = 5: the hub would leave the course") && e.contains("at most 4 s"),
        "{e}"
    );
    let e = err(&base.replace(
        r#""duration_s": 2"#,
        r#""duration_s": 2, "co_simulation": {"step_s": 0.002}"#,
    ));
    assert!(
        e.contains("`co_simulation.step_s` = 0.002") && e.contains("<= 0.001 s"),
        "{e}"
    );
    let e = err(&base.replace(
        r#""duration_s": 2"#,
        r#""duration_s": 2, "road": {"type": "flat"}"#,
    ));
    assert!(e.contains("either `road` or `course`"), "{e}");
}

/// The shipped linear and asymmetric equivalents are what their documented rule gives for the
/// shipped twin-tube tunings (docs/damper.md, "Shipped tunings"): the linear one dissipates the
/// same energy per cycle on the rig at f = 1.5 Hz and peak velocity 0.26 m/s; the asymmetric
/// one matches the peak rebound and compression forces at 0.26 and 1.0 m/s.
#[test]
fn the_shipped_equivalent_dampers_match_their_twin_tube_tunings() {
    use damper::rig::{RigSettings, run};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/dampers");
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    for tuning in ["hard", "soft"] {
        let params = qcar_core::formats::damper_file::resolve(
            &qcar_core::formats::files::Files::new(),
            Some(&dir.join(format!("{tuning}.json"))),
            &[],
        )
        .unwrap();
        let tt = damper::TwinTube::new(params, damper::OrificeLaw::default()).unwrap();
        let f = 1.5;
        let at = |v: f64| {
            let a = v / (std::f64::consts::TAU * f);
            (run(&tt, &RigSettings::sine(a, f, 4), |_| {}).unwrap(), a)
        };
        let ((low, a), (high, _)) = (at(0.26), at(1.0));
        let w = std::f64::consts::TAU * f;
        let c_eq = low.energy / (std::f64::consts::PI * w * a * a);
        let linear = read(&format!("{tuning}_linear.json"));
        let c = linear["c_n_s_m"].as_f64().unwrap();
        assert!((c - c_eq).abs() < 0.005 * c_eq, "{tuning}: {c} vs {c_eq}");
        let asym = read(&format!("{tuning}_asymmetric.json"));
        let g = |k: &str| asym[k].as_f64().unwrap();
        let close = |x: f64, y: f64| (x - y).abs() < 0.005 * y.abs();
        assert!(close(g("rebound_low") * 0.26, low.force_max), "{tuning}");
        assert!(
            close(g("compression_low") * 0.26, -low.force_min),
            "{tuning}"
        );
        assert!(
            close(
                g("rebound_low") * 0.26 + g("rebound_high") * 0.74,
                high.force_max
            ),
            "{tuning}"
        );
        // a realistic passenger-car level, rebound about three times compression
        assert!(low.force_max > 500.0 && low.force_max < 1500.0, "{tuning}");
        assert!(low.force_max > 2.5 * -low.force_min, "{tuning}");
    }
}
