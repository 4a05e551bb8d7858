//! A linear quarter car on an ISO 8608 road: the simulated RMS body acceleration and dynamic
//! tyre load equal what the frequency response and the road PSD predict,
//! `σ² = ∫ |H(2π n V)|² G_d(n) dn` over the road's band.

use damper::Linear;
use damper::ode::SolverOptions;
use qcar_core::metrics::comfort::ComfortAccumulator;
use qcar_core::metrics::road_holding::RoadHoldingAccumulator;
use vehicle::{
    FnSink, Input, Iso8608Class, Iso8608Road, Iso8608Spec, Preset, QuarterCar, QuarterCarParams,
    SampleSink, SimSettings, simulate,
};

/// (|body acceleration|, |dynamic tyre force|) per unit road displacement at ω [rad/s]
/// (`vehicle::linear`).
fn response(p: &QuarterCarParams, c: f64, w: f64) -> (f64, f64) {
    let r = vehicle::linear::response(p, c, w);
    (r.body_acceleration(), r.tyre_force.abs())
}

#[test]
fn linear_car_on_an_iso_road_matches_the_psd_prediction() {
    let p = Preset::Mathworks.params();
    let c = 1000.0;
    let speed = 20.0;
    let spec = Iso8608Spec::new(Iso8608Class::B, 420.0);
    let iso = Iso8608Road::new(&spec).unwrap();
    // prediction: ∫ |H|² G_d dn over the band (fine midpoint rule)
    let (n1, n2) = iso.band();
    let m = 200_000;
    let dn = (n2 - n1) / m as f64;
    let (mut var_a, mut var_f) = (0.0, 0.0);
    for i in 0..m {
        let n = n1 + (i as f64 + 0.5) * dn;
        let (ha, hf) = response(&p, c, std::f64::consts::TAU * n * speed);
        var_a += ha * ha * iso.gd(n) * dn;
        var_f += hf * hf * iso.gd(n) * dn;
    }
    let load = p.static_wheel_load();
    let damper = Linear::new(c).unwrap();
    let input = Input::Road {
        road: std::sync::Arc::new(iso),
        speed_m_s: speed,
        start_m: 0.0,
    };
    let car = QuarterCar::new(p.clone(), &damper, &input).unwrap();
    let rate = 1000.0;
    let settings = SimSettings {
        duration_s: 20.0,
        sample_rate_hz: rate,
        solver: SolverOptions::with_rtol(1e-7),
    };
    // skip the first 2 s (start-up transient)
    let mut comfort = ComfortAccumulator::new(rate).unwrap();
    let mut holding = RoadHoldingAccumulator::new(rate, load);
    let mut always_linear = true;
    simulate(
        &car,
        &settings,
        &mut FnSink::new(|s| {
            always_linear &= s.contact && s.stop_force_n == 0.0;
            if s.t >= 2.0 {
                comfort.push(s)?;
                holding.push(s)?;
            }
            Ok(())
        }),
    )
    .unwrap();
    assert!(
        always_linear,
        "the check needs contact and no stops throughout"
    );
    let rms_a = comfort.finish().accel_rms_m_s2;
    let rms_f = holding.finish().tyre_load_rms_ratio * load;
    let (pred_a, pred_f) = (var_a.sqrt(), var_f.sqrt());
    println!(
        "body acceleration RMS {rms_a:.4} m/s² vs predicted {pred_a:.4} ({:+.2} %); dynamic tyre \
         load RMS {rms_f:.1} N vs predicted {pred_f:.1} ({:+.2} %)",
        100.0 * (rms_a / pred_a - 1.0),
        100.0 * (rms_f / pred_f - 1.0)
    );
    assert!(
        (rms_a / pred_a - 1.0).abs() < 0.05,
        "body acc RMS {rms_a} vs {pred_a}"
    );
    assert!(
        (rms_f / pred_f - 1.0).abs() < 0.05,
        "tyre load RMS {rms_f} vs {pred_f}"
    );
}
