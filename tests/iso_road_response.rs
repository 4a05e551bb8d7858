//! A linear quarter car on an ISO 8608 road: the simulated RMS body acceleration and dynamic
//! tyre load equal what the frequency response and the road PSD predict,
//! `σ² = ∫ |H(2π n V)|² G_d(n) dn` over the road's band.

use damper::Linear;
use damper::integrator::SolverOptions;
use qcar::metrics::comfort::ComfortAccumulator;
use qcar::metrics::road_holding::RoadHoldingAccumulator;
use vehicle::{
    Input, Iso8608Class, Iso8608Road, Iso8608Spec, Preset, QuarterCar, QuarterCarParams,
    SimSettings, simulate,
};

/// (|body acceleration|, |dynamic tyre force|) per unit road displacement at ω [rad/s].
fn response(p: &QuarterCarParams, c: f64, w: f64) -> (f64, f64) {
    type C = (f64, f64);
    let mul = |a: C, b: C| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: C, b: C| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let abs = |a: C| a.0.hypot(a.1);
    let susp = (p.spring_rate_n_m, c * w);
    let tyre = (p.tyre_stiffness_n_m, p.tyre_damping_n_s_m * w);
    let a11 = (susp.0 - p.sprung_mass_kg * w * w, susp.1);
    let a22 = (
        susp.0 + tyre.0 - p.unsprung_mass_kg * w * w,
        susp.1 + tyre.1,
    );
    let d1 = mul(a11, a22);
    let d2 = mul(susp, susp);
    let det = (d1.0 - d2.0, d1.1 - d2.1);
    let zs = div(mul(susp, tyre), det);
    let zu = div(mul(a11, tyre), det);
    // tyre force per unit road input: (k_t + i c_t ω)(1 − Z_u)
    let f = mul(tyre, (1.0 - zu.0, -zu.1));
    (w * w * abs(zs), abs(f))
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
        road: Box::new(iso),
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
    simulate(&car, &settings, |s| {
        always_linear &= s.contact && s.stop_force_n == 0.0;
        if s.t >= 2.0 {
            comfort.push(s.body_a_m_s2);
            holding.push(s, false);
        }
        Ok(())
    })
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
