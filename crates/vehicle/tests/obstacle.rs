//! The obstacle-impact path (rapier wheel) against the ODE path and its own invariants.
#![cfg(feature = "rapier")]

use damper::ode::SolverOptions;
use damper::{Damper, Linear, TwinTube};
use vehicle::obstacle::{
    Course, ObstacleError, ObstacleSettings, ObstacleSpec, ObstacleStats, simulate_obstacles,
};
use vehicle::{
    Collect, FnSink, Input, Preset, QuarterCar, QuarterCarParams, Sample, SimSettings, StopParams,
    simulate,
};

/// Every sample of a rapier run with its longitudinal hub force [N].
fn run_rapier(
    p: &QuarterCarParams,
    damper: &dyn Damper,
    course: &Course,
    speed: f64,
    settings: &ObstacleSettings,
) -> (Vec<(Sample, f64)>, ObstacleStats) {
    let mut out = Collect::default();
    let stats = simulate_obstacles(p, damper, course, speed, settings, &mut out).unwrap();
    (
        out.0
            .into_iter()
            .map(|s| {
                let fx = s.tyre_force_x_n;
                (s, fx)
            })
            .collect(),
        stats,
    )
}

/// Every sample of an ODE (point-follower) run over the course's undisturbed profile.
fn run_ode(
    p: &QuarterCarParams,
    damper: &dyn Damper,
    course: &Course,
    speed: f64,
    duration_s: f64,
) -> Vec<Sample> {
    let input = Input::Road {
        road: std::sync::Arc::new(course.clone()),
        speed_m_s: speed,
        start_m: 0.0,
    };
    let car = QuarterCar::new(p.clone(), damper, &input).unwrap();
    let settings = SimSettings {
        duration_s,
        sample_rate_hz: 1000.0,
        solver: SolverOptions::with_rtol(1e-8),
    };
    let mut out = Collect::default();
    simulate(&car, &settings, &mut out).unwrap();
    out.0
}

fn peak(samples: impl Iterator<Item = f64>) -> f64 {
    samples.fold(0.0, |m, v| m.max(v.abs()))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// 2 cm × 4 m cosine bump at 10 m from the start.
fn bump_course() -> Course {
    Course::new(
        40.0,
        vec![ObstacleSpec::CosineBump {
            position_m: 10.0,
            length_m: 4.0,
            height_m: 0.02,
        }],
    )
}

/// 8 cm kerb up at 2 m from the start.
fn kerb_course() -> Course {
    Course::new(
        20.0,
        vec![ObstacleSpec::KerbUp {
            position_m: 2.0,
            height_m: 0.08,
        }],
    )
}

/// Flat ground, car at rest: every position stays at its static value to 1e-12 m and the
/// tyre carries exactly the static wheel load (to 1e-6 N; measured: ≤ 2e-15 m, ≤ 4e-9 N),
/// for both dampers and every preset.
#[test]
fn rest_on_flat_ground_stays_at_rest() {
    let twin = TwinTube::paper();
    let linear = Linear::new(1000.0).unwrap();
    let flat = Course::new(40.0, vec![]);
    for damper in [&twin as &dyn Damper, &linear] {
        for preset in Preset::ALL {
            let p = preset.params();
            let load = p.static_wheel_load();
            let (samples, stats) = run_rapier(&p, damper, &flat, 10.0, &ObstacleSettings::new(2.0));
            assert_eq!(stats.samples, 2001);
            assert_eq!(stats.max_contacts, 1);
            let mut rest = vec![0.0; damper.n_states()];
            damper.rest_state(&mut rest);
            for (s, fx) in &samples {
                assert!(
                    s.body_z_m.abs() < 1e-12,
                    "{preset:?} t = {} z_s {}",
                    s.t,
                    s.body_z_m
                );
                assert!(s.wheel_z_m.abs() < 1e-12, "z_u {}", s.wheel_z_m);
                assert!(s.body_v_m_s.abs() < 1e-12 && s.wheel_v_m_s.abs() < 1e-12);
                assert!(
                    (s.tyre_force_n - load).abs() < 1e-6,
                    "tyre {}",
                    s.tyre_force_n
                );
                assert!(fx.abs() < 1e-6, "hub fx {fx}");
                assert!(s.contact);
                assert!(s.damper_force_n.abs() < 1e-6);
                assert_eq!(s.road_height_m, 0.0);
                for (a, b) in s.damper_states.iter().zip(&rest) {
                    assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "state {a} vs {b}");
                }
            }
            let last = &samples.last().unwrap().0;
            assert!((last.distance_m - 20.0).abs() < 1e-9);
        }
    }
}

/// On a gentle 2 cm × 4 m cosine bump at 10 m/s the wheel's shape hardly matters, so the
/// rapier path (1 ms step) and the ODE path agree. Measured (Mathworks preset): peak tyre
/// force within 0.02 % (of the total; 0.2 % of its dynamic part), peak body acceleration
/// within 0.7 % (linear damper) and 0.6 % (twin-tube); asserted: 0.1 % and 1.5 %.
#[test]
fn gentle_bump_agrees_with_the_ode_path() {
    let p = Preset::Mathworks.params();
    let course = bump_course();
    let twin = TwinTube::paper();
    let linear = Linear::new(1000.0).unwrap();
    for damper in [&linear as &dyn Damper, &twin] {
        let (r, _) = run_rapier(&p, damper, &course, 10.0, &ObstacleSettings::new(2.5));
        let o = run_ode(&p, damper, &course, 10.0, 2.5);
        let (rt, ot) = (
            peak(r.iter().map(|(s, _)| s.tyre_force_n)),
            peak(o.iter().map(|s| s.tyre_force_n)),
        );
        let (ra, oa) = (
            peak(r.iter().map(|(s, _)| s.body_a_m_s2)),
            peak(o.iter().map(|s| s.body_a_m_s2)),
        );
        let (rz, oz) = (
            peak(r.iter().map(|(s, _)| s.body_z_m)),
            peak(o.iter().map(|s| s.body_z_m)),
        );
        println!(
            "{}: peak tyre force rapier {rt:.2} N, ODE {ot:.2} N ({:.4} %); peak body acc \
             rapier {ra:.4}, ODE {oa:.4} m/s² ({:.3} %); peak body z {rz:.6} / {oz:.6} m",
            damper.name(),
            100.0 * rel(rt, ot),
            100.0 * rel(ra, oa)
        );
        assert!(rel(rt, ot) < 1e-3, "{}", damper.name());
        assert!(rel(ra, oa) < 0.015, "{}", damper.name());
        assert!(rel(rz, oz) < 0.015, "{}", damper.name());
        // the road height under the hub is the undisturbed profile
        let top = r
            .iter()
            .find(|(s, _)| (s.distance_m - 12.0).abs() < 1e-6)
            .unwrap();
        assert!((top.0.road_height_m - 0.02).abs() < 1e-9);
    }
}

/// Kerb 8 cm up at 5 m/s: the rapier wheel meets the edge along an arc, so its peak vertical
/// acceleration is finite and falls as the radius grows; the point follower jumps by
/// `k_t h / m_u` whatever the radius. Measured (Mathworks, linear 1000 N s/m): rapier 186,
/// 175, 165 m/s² at R = 0.25, 0.30, 0.35 m; ODE 253.3 m/s² at all three. The hub is pushed
/// back (−6.2, −5.4, −4.8 kN peak) while the wheel climbs the face.
#[test]
fn kerb_acceleration_falls_with_wheel_radius() {
    let linear = Linear::new(1000.0).unwrap();
    let course = kerb_course();
    let mut rapier_peaks = Vec::new();
    let mut ode_peaks = Vec::new();
    for radius in [0.25, 0.30, 0.35] {
        let p = QuarterCarParams {
            wheel_radius_m: radius,
            ..Preset::Mathworks.params()
        };
        let (r, stats) = run_rapier(&p, &linear, &course, 5.0, &ObstacleSettings::new(1.0));
        let o = run_ode(&p, &linear, &course, 5.0, 1.0);
        let ra = peak(r.iter().map(|(s, _)| s.wheel_a_m_s2));
        let oa = peak(o.iter().map(|s| s.wheel_a_m_s2));
        assert!(ra.is_finite());
        // climbing the face: hub within a radius before the kerb, edge pushing back
        let climbing_fx = r
            .iter()
            .filter(|(s, _)| s.distance_m > 2.0 - radius && s.distance_m < 2.0)
            .map(|(_, fx)| *fx)
            .fold(0.0, f64::min);
        println!(
            "R = {radius} m: peak wheel acc rapier {ra:.1} m/s², ODE {oa:.1} m/s²; hub fx \
             while climbing {climbing_fx:.0} N; {} contacts at most",
            stats.max_contacts
        );
        assert!(climbing_fx < -1000.0, "hub force {climbing_fx} N");
        assert_eq!(stats.max_contacts, 2, "lower ground and kerb edge");
        // after the kerb the car is on the upper level at rest again: no longitudinal force
        let (last, fx) = r.last().unwrap();
        assert!(fx.abs() < 1.0 && (last.road_height_m - 0.08).abs() < 1e-12);
        rapier_peaks.push(ra);
        ode_peaks.push(oa);
    }
    assert!(rapier_peaks[0] > rapier_peaks[1] && rapier_peaks[1] > rapier_peaks[2]);
    assert!(rapier_peaks[0] > 1.05 * rapier_peaks[2], "{rapier_peaks:?}");
    // the point follower does not see the radius
    assert!(ode_peaks[2] >= 0.999 * ode_peaks[0], "{ode_peaks:?}");
    let jump = Preset::Mathworks.params().tyre_stiffness_n_m * 0.08 / 60.0;
    assert!(rel(ode_peaks[0], jump) < 0.01);
}

/// Halving the physics step halves the error: first order (docs/ecosystem.md). Reference:
/// the same run at 1/64 ms. Measured on the bump (Mathworks preset), linear / twin-tube
/// damper, at 1 ms: peak body acceleration 0.45 % / 0.34 % high, peak tyre force 0.045 % /
/// 0.020 % low (1.8 N / 0.8 N), body position off by 35 µm / 26 µm at worst (0.17 % / 0.12 %
/// of its 21 mm peak); each halving of the step halves these.
#[test]
fn bump_error_falls_first_order_with_the_step() {
    let p = Preset::Mathworks.params();
    let linear = Linear::new(1000.0).unwrap();
    let twin = TwinTube::paper();
    let course = bump_course();
    for damper in [&linear as &dyn Damper, &twin] {
        let go = |dt: f64| {
            let settings = ObstacleSettings {
                step_s: dt,
                ..ObstacleSettings::new(2.5)
            };
            run_rapier(&p, damper, &course, 10.0, &settings).0
        };
        let reference = go(1.0e-3 / 64.0);
        let ref_a = peak(reference.iter().map(|(s, _)| s.body_a_m_s2));
        let ref_f = peak(reference.iter().map(|(s, _)| s.tyre_force_n));
        let ref_z = peak(reference.iter().map(|(s, _)| s.body_z_m));
        let mut errors = Vec::new();
        for dt in [1.0e-3, 0.5e-3, 0.25e-3] {
            let r = go(dt);
            assert_eq!(r.len(), reference.len());
            let z_err = r
                .iter()
                .zip(&reference)
                .map(|((a, _), (b, _))| (a.body_z_m - b.body_z_m).abs())
                .fold(0.0, f64::max);
            let a_err = rel(peak(r.iter().map(|(s, _)| s.body_a_m_s2)), ref_a);
            let f_err = rel(peak(r.iter().map(|(s, _)| s.tyre_force_n)), ref_f);
            println!(
                "{} dt = {} ms: peak body acc {:.3} %, peak tyre force {:.4} %, max body z \
                 error {:.3e} m ({:.2} % of peak)",
                damper.name(),
                dt * 1e3,
                100.0 * a_err,
                100.0 * f_err,
                z_err,
                100.0 * z_err / ref_z
            );
            errors.push((z_err, a_err, f_err));
        }
        for w in errors.windows(2) {
            let (ratio_z, ratio_a) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
            // first order: each halving divides the error by ≈ 2 (the 1/64 ms reference
            // makes the last ratio a little higher)
            assert!(
                (1.6..2.8).contains(&ratio_z),
                "{} z ratio {ratio_z}",
                damper.name()
            );
            assert!(
                (1.6..2.8).contains(&ratio_a),
                "{} a ratio {ratio_a}",
                damper.name()
            );
        }
        assert!(errors[0].1 < 0.01, "1 ms peak body acceleration within 1 %");
        assert!(errors[0].2 < 0.002, "1 ms peak tyre force within 0.2 %");
    }
}

fn err_text(
    p: &QuarterCarParams,
    course: &Course,
    speed: f64,
    settings: &ObstacleSettings,
) -> String {
    let linear = Linear::new(1000.0).unwrap();
    let e = simulate_obstacles(
        p,
        &linear,
        course,
        speed,
        settings,
        &mut FnSink::new(|_| Ok(())),
    )
    .unwrap_err();
    assert!(matches!(e, ObstacleError::Invalid(_)), "{e:?}");
    e.to_string()
}

#[test]
fn bad_input_names_the_field_and_what_is_allowed() {
    let p = Preset::Mathworks.params();
    let course = bump_course();
    let ok = ObstacleSettings::new(1.0);

    let t = err_text(
        &p,
        &course,
        10.0,
        &ObstacleSettings {
            step_s: 2e-3,
            ..ok.clone()
        },
    );
    assert!(
        t.contains("`step_s` = 0.002") && t.contains("1e-5 <= step_s <= 0.001 s"),
        "{t}"
    );
    // a floor: 1e-9 s made a kerb strike of a few seconds a half-hour run
    let t = err_text(
        &p,
        &course,
        10.0,
        &ObstacleSettings {
            step_s: 1e-9,
            ..ok.clone()
        },
    );
    assert!(t.contains("`step_s`") && t.contains("1e-5 <="), "{t}");
    // the work bound: 1000 s at 10 µs with 4 substeps is 4e8 substeps (allowed), 1001 s not
    let long = |duration_s: f64| ObstacleSettings {
        step_s: 1e-5,
        ..ObstacleSettings::new(duration_s)
    };
    assert!(long(1000.0).validate().is_ok());
    let e = long(1001.0).validate().unwrap_err().to_string();
    assert!(e.contains("`duration_s`") && e.contains("4e8"), "{e}");

    let t = err_text(&p, &course, 0.0, &ok);
    assert!(
        t.contains("`speed_m_s` = 0") && t.contains("> 0 [m/s]"),
        "{t}"
    );

    let t = err_text(
        &p,
        &course,
        10.0,
        &ObstacleSettings {
            sample_rate_hz: 300.0,
            ..ok.clone()
        },
    );
    assert!(
        t.contains("`sample_rate_hz` = 300") && t.contains("1000 Hz, 500 Hz, 100 Hz"),
        "{t}"
    );

    let t = err_text(
        &p,
        &course,
        10.0,
        &ObstacleSettings {
            damper_substeps: 0,
            ..ok.clone()
        },
    );
    assert!(
        t.contains("`damper_substeps` = 0") && t.contains("1 to 1000"),
        "{t}"
    );

    let t = err_text(&p, &course, 50.0, &ok);
    assert!(
        t.contains("`duration_s` = 1") && t.contains("length_m = 40 m"),
        "{t}"
    );

    let overlapping = Course::new(
        40.0,
        vec![
            ObstacleSpec::Cleat {
                position_m: 5.0,
                length_m: 0.05,
                height_m: 0.01,
            },
            ObstacleSpec::CosineBump {
                position_m: 10.0,
                length_m: 4.0,
                height_m: 0.02,
            },
            ObstacleSpec::KerbUp {
                position_m: 12.0,
                height_m: 0.1,
            },
        ],
    );
    let t = err_text(&p, &overlapping, 10.0, &ok);
    assert!(
        t.contains("`obstacles[2].position_m` = 12")
            && t.contains("does not overlap obstacles[1]")
            && t.contains("from 10 m to 14 m"),
        "{t}"
    );

    let zero_height = Course::new(
        40.0,
        vec![
            ObstacleSpec::KerbUp {
                position_m: 5.0,
                height_m: 0.1,
            },
            ObstacleSpec::Cleat {
                position_m: 8.0,
                length_m: 0.05,
                height_m: 0.0,
            },
        ],
    );
    let t = err_text(&p, &zero_height, 10.0, &ok);
    assert!(
        t.contains("`obstacles[1].height_m` = 0") && t.contains("from 1e-6 to 2 m"),
        "{t}"
    );

    let negative_length = Course::new(
        40.0,
        vec![ObstacleSpec::Block {
            position_m: 5.0,
            length_m: -0.2,
            width_m: 0.3,
            height_m: 0.1,
        }],
    );
    let t = err_text(&p, &negative_length, 10.0, &ok);
    assert!(
        t.contains("`obstacles[0].length_m` = -0.2") && t.contains("from 1e-6 to 10000 m"),
        "{t}"
    );

    let wide = Course::new(
        40.0,
        vec![ObstacleSpec::Block {
            position_m: 5.0,
            length_m: 0.2,
            width_m: 3.0,
            height_m: 0.1,
        }],
    );
    let t = err_text(&p, &wide, 10.0, &ok);
    assert!(
        t.contains("`obstacles[0].width_m` = 3") && t.contains("<= 2 m"),
        "{t}"
    );

    let ramp = Course::new(
        40.0,
        vec![ObstacleSpec::TrapezoidBump {
            position_m: 5.0,
            length_m: 1.0,
            height_m: 0.1,
            ramp_length_m: 0.6,
        }],
    );
    let t = err_text(&p, &ramp, 10.0, &ok);
    assert!(
        t.contains("`obstacles[0].ramp_length_m` = 0.6") && t.contains("<= 0.5 m"),
        "{t}"
    );

    let no_radius = QuarterCarParams {
        wheel_radius_m: 0.0,
        ..p.clone()
    };
    let t = err_text(&no_radius, &course, 10.0, &ok);
    assert!(t.contains("`wheel_radius_m` = 0"), "{t}");
}

#[test]
fn course_json_is_strict_and_tagged() {
    let json = r#"{"length_m": 30, "obstacles": [
        {"type": "kerb_up", "position_m": 5, "height_m": 0.1},
        {"type": "trapezoid_bump", "position_m": 10, "length_m": 3, "height_m": 0.07,
         "ramp_length_m": 0.5},
        {"type": "pothole", "position_m": 15, "length_m": 0.6, "depth_m": 0.05},
        {"type": "block", "position_m": 20, "length_m": 0.3, "width_m": 0.4, "height_m": 0.05}
    ]}"#;
    let c: Course = serde_json::from_str(json).unwrap();
    c.validate().unwrap();
    assert_eq!(c.width_m, 2.0);
    assert_eq!(c.profile(4.9).0, 0.0);
    assert!((c.profile(11.0).0 - 0.17).abs() < 1e-12);
    assert!((c.profile(15.3).0 - 0.05).abs() < 1e-12);
    let bad = r#"{"length_m": 30, "obstacles": [{"type": "kerb_up", "position_m": 5,
        "height": 0.1}]}"#;
    let e = serde_json::from_str::<Course>(bad).unwrap_err().to_string();
    assert!(e.contains("unknown field `height`"), "{e}");
    let bad = r#"{"length_m": 30, "obstacles": [{"type": "speed_hump", "position_m": 5}]}"#;
    let e = serde_json::from_str::<Course>(bad).unwrap_err().to_string();
    assert!(
        e.contains("unknown variant `speed_hump`") && e.contains("cosine_bump"),
        "{e}"
    );
}

/// Every obstacle kind drives without error; a pothole and a cleat load the tyre at two
/// edges at once (two colliders).
#[test]
fn every_obstacle_kind_runs() {
    let p = Preset::Mathworks.params();
    let twin = TwinTube::paper();
    let course = Course::new(
        40.0,
        vec![
            ObstacleSpec::KerbUp {
                position_m: 3.0,
                height_m: 0.05,
            },
            ObstacleSpec::TrapezoidBump {
                position_m: 6.0,
                length_m: 2.0,
                height_m: 0.06,
                ramp_length_m: 0.5,
            },
            ObstacleSpec::Pothole {
                position_m: 10.0,
                length_m: 0.5,
                depth_m: 0.05,
            },
            ObstacleSpec::Cleat {
                position_m: 13.0,
                length_m: 0.05,
                height_m: 0.02,
            },
            ObstacleSpec::Block {
                position_m: 16.0,
                length_m: 0.3,
                width_m: 1.0,
                height_m: 0.03,
            },
            ObstacleSpec::CosineBump {
                position_m: 19.0,
                length_m: 1.0,
                height_m: 0.05,
            },
            ObstacleSpec::KerbDown {
                position_m: 22.0,
                height_m: 0.05,
            },
        ],
    );
    let (r, stats) = run_rapier(&p, &twin, &course, 5.0, &ObstacleSettings::new(5.0));
    assert_eq!(stats.max_contacts, 2);
    assert!(
        r.iter()
            .all(|(s, fx)| s.wheel_a_m_s2.is_finite() && fx.is_finite())
    );
    assert!(stats.newton_iterations >= 4 * stats.steps);
}

/// A 0.5 m drop with a feeble rebound stop pulls the twin-tube's piston out of its
/// cylinder: a structured error with time and stroke.
#[test]
fn stroke_limit_is_an_error() {
    let p = QuarterCarParams {
        rebound_stop: StopParams {
            clearance_m: 0.08,
            k_lin_n_m: 1.0,
            k_cubic_n_m3: 0.0,
        },
        ..Preset::Mathworks.params()
    };
    let twin = TwinTube::paper();
    let course = Course::new(
        20.0,
        vec![ObstacleSpec::KerbDown {
            position_m: 2.0,
            height_m: 0.5,
        }],
    );
    let e = simulate_obstacles(
        &p,
        &twin,
        &course,
        5.0,
        &ObstacleSettings::new(2.0),
        &mut FnSink::new(|_| Ok(())),
    )
    .unwrap_err();
    match e {
        ObstacleError::Sim(damper::SimError::StrokeExceeded { time, x, limit }) => {
            assert!(
                time > 0.3 && time < 2.0 && x >= limit && limit == 0.195,
                "{time} {x}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Speed of the kerb run at 1 ms relative to real time; run with
/// `cargo test --release --features rapier --test obstacle -- --ignored --nocapture`.
#[test]
#[ignore = "timing; run in release"]
fn kerb_real_time_factor() {
    let p = Preset::Mathworks.params();
    let course = kerb_course();
    let twin = TwinTube::paper();
    let linear = Linear::new(1000.0).unwrap();
    for damper in [&linear as &dyn Damper, &twin] {
        let settings = ObstacleSettings::new(3.0);
        let start = std::time::Instant::now();
        let mut n = 0;
        simulate_obstacles(
            &p,
            damper,
            &course,
            5.0,
            &settings,
            &mut FnSink::new(|_| {
                n += 1;
                Ok(())
            }),
        )
        .unwrap();
        let wall = start.elapsed().as_secs_f64();
        println!(
            "{}: 3 s simulated in {:.1} ms: {:.0}× real time ({:.2} µs per step)",
            damper.name(),
            wall * 1e3,
            3.0 / wall,
            wall / 3000.0 * 1e6
        );
    }
}

/// The flows and valve openings are computed only for a sink that reads them, as on the ODE
/// path: without them every other number of every sample is the same.
#[test]
fn the_obstacle_path_computes_diagnostics_only_for_a_sink_that_reads_them() {
    let p = Preset::Mathworks.params();
    let twin = TwinTube::paper();
    let course = Course::new(
        6.0,
        vec![ObstacleSpec::KerbUp {
            position_m: 2.0,
            height_m: 0.05,
        }],
    );
    let settings = ObstacleSettings::new(1.0);
    let (full, _) = run_rapier(&p, &twin, &course, 5.0, &settings);
    let mut lean = Vec::new();
    simulate_obstacles(
        &p,
        &twin,
        &course,
        5.0,
        &settings,
        &mut FnSink::new(|s| {
            lean.push(s.clone());
            Ok(())
        }),
    )
    .unwrap();
    assert_eq!(full.len(), lean.len());
    assert!(full.iter().all(|(s, _)| s.damper_diagnostics.len() == 8));
    // the kerb strike opens the valves: the diagnostics are not all zero
    assert!(
        full.iter()
            .any(|(s, _)| s.damper_diagnostics.iter().any(|d| *d != 0.0))
    );
    for ((f, _), l) in full.iter().zip(&lean) {
        assert!(l.damper_diagnostics.is_empty());
        let mut f = f.clone();
        f.damper_diagnostics.clear();
        assert_eq!(&f, l);
    }
}
