//! `qcar response`, the stepped sine, end to end: a linear damper's gains and phases are the
//! linear quarter car's transfer functions; a point of the sweep is `qcar run` on that sine
//! road, analysed independently here from its `--csv` time series.

use std::f64::consts::TAU;
use std::path::Path;

use crate::util::{qcar_err, qcar_ok};

/// The Hrovat car with a linear damper of 1500 N s/m (any road: the sweep replaces it).
fn linear_car(dir: &Path) -> String {
    let mut s = crate::util::bump("linear_car");
    s["duration_s"] = serde_json::json!(2.0);
    std::fs::write(dir.join("car.json"), s.to_string()).unwrap();
    "car.json".into()
}

/// The rows of a CSV file as maps from column to text.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    row[k]
        .parse()
        .unwrap_or_else(|_| panic!("{k}: {:?}", row[k]))
}

/// The difference of two angles [°], wrapped into (−180, 180].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

#[test]
fn a_linear_dampers_response_is_the_analytic_transfer_function() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let car = linear_car(d);
    qcar_ok(
        d,
        &["response", &car, "--amplitudes", "0.001", "--out", "resp"],
    );
    let p = vehicle::Preset::Hrovat.params();
    let static_load = p.static_wheel_load();
    let points = rows(&d.join("resp/response.csv"));
    assert_eq!(points.len(), 30);
    let mut worst = (0.0_f64, 0.0_f64);
    for row in &points {
        let f = num(row, "frequency_hz");
        let r = vehicle::linear::response(&p, 1500.0, TAU * f);
        let w2 = r.omega * r.omega;
        // body acceleration −ω² Z_s, tyre load over the static, travel Z_s − Z_u
        let want = [
            (-w2 * r.body.re, -w2 * r.body.im),
            (r.tyre_force.re / static_load, r.tyre_force.im / static_load),
            (r.body.re - r.wheel.re, r.body.im - r.wheel.im),
        ];
        for ((gain, phase), (re, im)) in [
            ("accel_gain_1_s2", "accel_phase_deg"),
            ("tyre_load_gain_1_m", "tyre_load_phase_deg"),
            ("travel_gain", "travel_phase_deg"),
        ]
        .iter()
        .zip(want)
        {
            let (g, ph) = (num(row, gain), num(row, phase));
            let (g0, ph0) = (re.hypot(im), im.atan2(re).to_degrees());
            let rel = (g - g0).abs() / g0;
            let dph = angle_diff(ph, ph0).abs();
            worst = (worst.0.max(rel), worst.1.max(dph));
            assert!(rel < 0.005, "{gain} at {f} Hz: {g} vs {g0}");
            assert!(dph < 0.5, "{phase} at {f} Hz: {ph} vs {ph0}");
        }
        assert_eq!(row["lift_off"], "false");
    }
    eprintln!(
        "worst relative gain error {:.2e}, phase error {:.3}°",
        worst.0, worst.1
    );
    for name in ["response.json", "response.png", "response.svg"] {
        assert!(d.join("resp").join(name).is_file(), "{name}");
    }
}

#[test]
fn a_point_of_the_sweep_is_qcar_run_on_that_sine_road() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let dampers = qcar_testkit::repo_path("scenarios/dampers");
    let hard = dampers.join("hard.json");
    let car = linear_car(d);
    let (a, f) = (0.003, 4.0);
    qcar_ok(
        d,
        &[
            "response",
            &car,
            "--damper",
            hard.to_str().unwrap(),
            "--amplitudes",
            "0.003",
            "--frequencies",
            "4",
            "--out",
            "resp",
        ],
    );
    let point = &rows(&d.join("resp/response.csv"))[0];
    // the same scenario, run by `qcar run`, its samples analysed here
    let env = qcar_core::Env::default();
    let base = qcar_core::scenario::load(&env, &d.join(&car)).unwrap();
    let (_, spec) = qcar_core::scenario::damper_from_file(
        &env.files,
        Some(&hard),
        &[],
        damper::OrificeLaw::default(),
    )
    .unwrap();
    let (file, t_start) = qcar::response::point_scenario(&base.resolved, &spec, a, f);
    std::fs::write(d.join("point.json"), serde_json::to_string(&file).unwrap()).unwrap();
    qcar_ok(
        d,
        &[
            "run",
            "point.json",
            "--no-mcap",
            "--out",
            "run",
            "--csv",
            "run/series.csv",
        ],
    );
    let series = rows(&d.join("run/series.csv"));
    let (mut road, mut accel, mut travel) = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0));
    let mut n = 0;
    let rate = file.sample_rate_hz;
    for s in &series {
        let t = num(s, "t_s");
        // whole cycles: the sample at the end is the first of the next
        if t < t_start - 0.5 / rate || t >= file.duration_s.unwrap() - 0.5 / rate {
            continue;
        }
        n += 1;
        let (sin, cos) = (TAU * f * t).sin_cos();
        let add = |acc: &mut (f64, f64), y: f64| {
            acc.0 += y * sin;
            acc.1 += y * cos;
        };
        add(&mut road, num(s, "road_height_m"));
        add(&mut accel, num(s, "body_a_m_s2"));
        add(&mut travel, num(s, "suspension_travel_m"));
    }
    // a whole number of cycles of whole samples
    let per_cycle = rate / f;
    assert!(
        (f64::from(n) / per_cycle - (f64::from(n) / per_cycle).round()).abs() < 1e-9,
        "{n}"
    );
    let ratio = |y: (f64, f64)| {
        let d2 = road.0 * road.0 + road.1 * road.1;
        let re = (y.0 * road.0 + y.1 * road.1) / d2;
        let im = (y.1 * road.0 - y.0 * road.1) / d2;
        (re.hypot(im), im.atan2(re).to_degrees())
    };
    let (g, ph) = ratio(accel);
    assert!(
        (g - num(point, "accel_gain_1_s2")).abs() < 1e-9 * g,
        "{g} vs {point:?}"
    );
    assert!(
        angle_diff(ph, num(point, "accel_phase_deg")).abs() < 1e-7,
        "{ph}"
    );
    let (g, _) = ratio(travel);
    assert!((g - num(point, "travel_gain")).abs() < 1e-9 * g, "{g}");
    // the road's own first harmonic is the sine's amplitude
    let amplitude = 2.0 * road.0.hypot(road.1) / f64::from(n);
    assert!((amplitude - a).abs() < 1e-9, "{amplitude}");
}

#[test]
fn bad_response_input_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let car = linear_car(d);
    let e = qcar_err(d, &["response", &car, "--frequencies", "5,2"]);
    assert!(
        e.contains("--frequencies: 2 after 5") && e.contains("increasing"),
        "{e}"
    );
    let e = qcar_err(d, &["response", &car, "--frequencies", "0"]);
    assert!(e.contains("--frequencies: 0 Hz"), "{e}");
    let e = qcar_err(d, &["response", &car, "--amplitudes", "0.5"]);
    assert!(e.contains("--amplitudes: 0.5 m"), "{e}");
    // a negative value in a list reaches its check (clap took it for a flag)
    let e = qcar_err(d, &["response", &car, "--amplitudes", "-0.01,0.003"]);
    assert!(e.contains("--amplitudes: -0.01 m: allowed are"), "{e}");
    let e = qcar_err(d, &["response", &car, "--damper", "missing.json"]);
    assert!(e.contains("missing.json"), "{e}");
    let e = qcar_err(d, &["response", "missing.json"]);
    assert!(e.contains("missing.json"), "{e}");
}
