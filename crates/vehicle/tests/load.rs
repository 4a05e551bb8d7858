//! Load cases: a payload lowers the static ride height by the spring's deflection, and the
//! stops, defined at the design load, keep their place on the car.

use damper::Linear;
use damper::ode::SolverOptions;
use vehicle::road::RoadSpec;
use vehicle::{
    Collect, Input, Preset, QuarterCar, QuarterCarParams, Sample, SimSettings, simulate, suspension,
};

/// A golden-car corner with a damper geometry that is not the trivial one.
fn corner(payload_kg: f64) -> QuarterCarParams {
    QuarterCarParams {
        payload_kg,
        motion_ratio: 0.7,
        damper_static_stroke_m: 0.01,
        ..Preset::GoldenCar.params()
    }
}

const STROKE_LIMIT_M: f64 = 0.12;

fn run(params: QuarterCarParams, road: RoadSpec, speed: f64, duration_s: f64) -> Vec<Sample> {
    let damper = Linear::new(1500.0).unwrap();
    let input = Input::Road {
        road: road.build().unwrap().into(),
        speed_m_s: speed,
        start_m: 0.0,
    };
    let car = QuarterCar::new(params, &damper, &input).unwrap();
    let settings = SimSettings {
        duration_s,
        sample_rate_hz: 2000.0,
        solver: SolverOptions::with_rtol(1e-8),
    };
    let mut out = Collect::default();
    simulate(&car, &settings, &mut out).unwrap();
    out.0
}

#[test]
fn the_static_travel_change_is_the_payload_weight_over_the_wheel_rate() {
    for payload in [-40.0, 0.0, 35.0, 60.0, 100.0] {
        let design = corner(payload);
        let laden = design.at_load(STROKE_LIMIT_M).unwrap();
        let (m, g, k) = (
            design.sprung_mass_kg,
            design.gravity_m_s2,
            design.spring_rate_n_m,
        );
        // the spring carries the payload's weight over Δd: k Δd = ΔM g
        let sag = payload * g / k;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * (1.0 + b.abs());
        assert!(close(laden.sprung_mass_kg, m + payload));
        assert!(close(
            laden.bump_stop.clearance_m,
            design.bump_stop.clearance_m - sag
        ));
        assert!(close(
            laden.rebound_stop.clearance_m,
            design.rebound_stop.clearance_m + sag
        ));
        // the damper's stroke moves by the motion ratio times the wheel travel
        assert!(close(laden.damper_static_stroke_m, 0.01 - 0.7 * sag));
        assert_eq!(laden.payload_kg, 0.0);
        // the design car's spring, compressed by Δd, holds the laden body's weight
        let f = suspension::forces(&design, -sag, 0.0);
        assert!(
            (f.spring - (m + payload) * g).abs() < 1e-9 * m * g,
            "{payload} kg: spring {} N",
            f.spring
        );
        // and the laden car rests there: the run on a flat road stays at rest, its tyre
        // carrying the laden weight and its damper at the moved static stroke
        let samples = run(design.clone(), RoadSpec::Flat, 10.0, 1.0);
        let weight = (m + payload + design.unsprung_mass_kg) * g;
        for s in &samples {
            assert_eq!(s.body_z_m, 0.0);
            assert_eq!(s.body_a_m_s2, 0.0);
            assert_eq!(s.tyre_force_n, weight, "{payload} kg at t = {}", s.t);
            assert_eq!(s.spring_force_n, (m + payload) * g);
            assert_eq!(s.damper_stroke_m, laden.damper_static_stroke_m);
        }
    }
    // zero payload is the design car, bit for bit (the goldens rest on it)
    let design = corner(0.0);
    assert_eq!(design.at_load(STROKE_LIMIT_M).unwrap(), design);
    let minus_zero = corner(-0.0).at_load(STROKE_LIMIT_M).unwrap();
    assert_eq!(minus_zero.payload_kg.to_bits(), 0.0f64.to_bits());
}

/// The first sample on the bump stop, and the travel of every sample with the stop's force.
fn stop_contact(samples: &[Sample]) -> (Option<&Sample>, Vec<(f64, f64)>) {
    let first = samples.iter().find(|s| s.stop_force_n > 0.0);
    let pairs = samples
        .iter()
        .map(|s| (s.suspension_travel_m, s.stop_force_n))
        .collect();
    (first, pairs)
}

#[test]
fn a_laden_car_reaches_the_bump_stop_at_the_travel_the_geometry_says() {
    // a 4 cm bump at 12 m/s: the design car stays off its stop, the laden one hits it
    let bump = RoadSpec::CosineBump {
        height_m: 0.04,
        length_m: 1.2,
        position_m: 2.0,
    };
    let design = corner(0.0);
    let payload = 100.0;
    let laden = corner(payload);
    let sag = payload * laden.gravity_m_s2 / laden.spring_rate_n_m;
    let clearance = design.bump_stop.clearance_m;

    let empty = run(design.clone(), bump.clone(), 12.0, 1.5);
    let (first, _) = stop_contact(&empty);
    let deepest = empty
        .iter()
        .map(|s| s.suspension_travel_m)
        .fold(f64::INFINITY, f64::min);
    assert!(
        first.is_none() && deepest < -(clearance - sag),
        "the design car must stay off the stop and compress further than the laden car's \
         clearance (deepest travel {deepest} m)"
    );

    let full = run(laden, bump, 12.0, 1.5);
    let (first, pairs) = stop_contact(&full);
    assert!(first.is_some(), "the laden car must reach its bump stop");
    // the stop engages exactly at the design clearance less the sag, measured from the laden
    // static position: force where the travel is beyond it, none where it is not
    let engage = -(clearance - sag);
    for (travel, force) in pairs {
        if travel < engage - 1e-9 {
            assert!(
                force > 0.0,
                "travel {travel} m beyond {engage} m with no stop force"
            );
        }
        if travel > engage + 1e-9 {
            assert_eq!(force, 0.0, "stop force {force} N at travel {travel} m");
        }
    }
}

#[test]
fn a_payload_that_puts_the_car_on_a_stop_is_refused_naming_it() {
    let p = Preset::GoldenCar.params();
    // 70 mm of bump clearance at 15.8 kN/m carries at most 112.77 kg (rounded down)
    let limit = ((p.bump_stop.clearance_m - 1e-6) * p.spring_rate_n_m / p.gravity_m_s2 * 100.0)
        .floor()
        / 100.0;
    assert_eq!(format!("{limit:.2}"), "112.77");
    let e = QuarterCarParams {
        payload_kg: 120.0,
        ..p.clone()
    }
    .at_load(STROKE_LIMIT_M)
    .unwrap_err()
    .to_string();
    assert!(e.contains("`payload_kg` = 120"), "{e}");
    assert!(e.contains(&format!("at most {limit:.2} kg")), "{e}");
    assert!(e.contains("bump stop"), "{e}");
    // just short of the stop: still the payload named, not the laden clearance it leaves
    for payload in [112.78, 112.7806] {
        let e = QuarterCarParams {
            payload_kg: payload,
            ..p.clone()
        }
        .at_load(STROKE_LIMIT_M);
        if let Err(e) = e {
            let e = e.to_string();
            assert!(
                e.contains("`payload_kg`") && !e.contains("clearance_m"),
                "{e}"
            );
        }
    }
    assert!(
        QuarterCarParams {
            payload_kg: limit,
            ..p.clone()
        }
        .at_load(STROKE_LIMIT_M)
        .is_ok(),
        "the stated limit itself is allowed"
    );
    let e = QuarterCarParams {
        payload_kg: -200.0,
        ..p.clone()
    }
    .at_load(STROKE_LIMIT_M)
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`payload_kg` = -200") && e.contains("rebound stop"),
        "{e}"
    );
    let e = QuarterCarParams {
        payload_kg: -249.5,
        ..p.clone()
    }
    .at_load(STROKE_LIMIT_M)
    .unwrap_err()
    .to_string();
    assert!(e.contains("sprung mass from 1"), "{e}");
    let e = QuarterCarParams {
        payload_kg: f64::NAN,
        ..p
    }
    .at_load(STROKE_LIMIT_M)
    .unwrap_err()
    .to_string();
    assert!(e.contains("payload_kg"), "{e}");
}
