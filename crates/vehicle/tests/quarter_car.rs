//! The quarter car against analytic results and its invariants.

use damper::ode::SolverOptions;
use damper::{Damper, Linear, TwinTube};
use vehicle::road::{Road, RoadSpec};
use vehicle::{
    Collect, FnSink, Input, Preset, QuarterCar, QuarterCarParams, Sample, SimSettings, simulate,
};

fn run(
    params: QuarterCarParams,
    damper: &dyn Damper,
    input: Input,
    duration_s: f64,
    rate: f64,
    rtol: f64,
) -> Vec<Sample> {
    let car = QuarterCar::new(params, damper, &input).unwrap();
    let settings = SimSettings {
        duration_s,
        sample_rate_hz: rate,
        solver: SolverOptions::with_rtol(rtol),
    };
    let mut out = Collect::default();
    simulate(&car, &settings, &mut out).unwrap();
    out.0
}

fn spec_road(road: Box<dyn Road>, speed: f64) -> Input {
    Input::Road {
        road: road.into(),
        speed_m_s: speed,
        start_m: 0.0,
    }
}

#[test]
fn rest_on_a_flat_road_stays_at_rest() {
    let twin = TwinTube::paper();
    let linear = Linear::new(1000.0).unwrap();
    for damper in [&twin as &dyn Damper, &linear] {
        for preset in Preset::ALL {
            let p = preset.params();
            let load = p.static_wheel_load();
            let samples = run(
                p,
                damper,
                spec_road(RoadSpec::Flat.build().unwrap(), 20.0),
                2.0,
                100.0,
                1e-6,
            );
            for s in &samples {
                assert_eq!(s.body_z_m, 0.0, "{preset:?} t = {}", s.t);
                assert_eq!(s.wheel_z_m, 0.0);
                assert_eq!(s.body_a_m_s2, 0.0);
                assert_eq!(s.damper_force_n, 0.0);
                assert_eq!(s.tyre_force_n, load);
                assert!(s.contact);
                let mut rest = vec![0.0; damper.n_states()];
                damper.rest_state(&mut rest);
                assert_eq!(s.damper_states, rest);
            }
        }
    }
}

/// Body and wheel displacement per unit road displacement of the linear quarter car.
fn transmissibility(p: &QuarterCarParams, c: f64, f: f64) -> (f64, f64) {
    let r = vehicle::linear::response(p, c, std::f64::consts::TAU * f);
    (r.body.abs(), r.wheel.abs())
}

/// Amplitude of the component at `f` over the last `periods` whole periods.
fn amplitude(samples: &[Sample], f: f64, periods: f64, value: impl Fn(&Sample) -> f64) -> f64 {
    let t_end = samples.last().unwrap().t;
    let t0 = t_end - periods / f;
    let win: Vec<&Sample> = samples.iter().filter(|s| s.t >= t0 - 1e-9).collect();
    // trapezoid over a closed window: drop the last point (same phase as the first)
    let n = win.len() - 1;
    let (mut re, mut im) = (0.0, 0.0);
    for s in &win[..n] {
        let ph = std::f64::consts::TAU * f * s.t;
        re += value(s) * ph.cos();
        im += value(s) * ph.sin();
    }
    2.0 * re.hypot(im) / n as f64
}

#[test]
fn linear_car_matches_the_analytic_transmissibility() {
    let mut p = Preset::Mathworks.params();
    p.tyre_damping_n_s_m = 50.0;
    let c = 1000.0;
    let damper = Linear::new(c).unwrap();
    let amp = 1e-3;
    let speed = 20.0;
    // body resonance ≈ 1.12 Hz and wheel hop ≈ 9.3 Hz, with points around and between
    for f in [0.5_f64, 1.12, 2.0, 5.0, 9.3, 15.0] {
        let rate = 400.0 * f.max(1.0);
        let duration = 14.0_f64.max(40.0 / f).ceil();
        let samples = run(
            p.clone(),
            &damper,
            spec_road(
                RoadSpec::Sine {
                    amplitude_m: amp,
                    wavelength_m: speed / f,
                }
                .build()
                .unwrap(),
                speed,
            ),
            duration,
            rate,
            1e-9,
        );
        let periods = (4.0 * f).ceil();
        let zs = amplitude(&samples, f, periods, |s| s.body_z_m) / amp;
        let zu = amplitude(&samples, f, periods, |s| s.wheel_z_m) / amp;
        let (hs, hu) = transmissibility(&p, c, f);
        assert!((zs / hs - 1.0).abs() < 5e-3, "f = {f}: body {zs} vs {hs}");
        assert!((zu / hu - 1.0).abs() < 5e-3, "f = {f}: wheel {zu} vs {hu}");
        assert!(samples.iter().all(|s| s.contact), "no lift-off at 1 mm");
    }
}

#[test]
fn energy_balance_with_a_linear_damper() {
    // work done by the road = change of stored energy + energy dissipated (damper, tyre)
    let mut p = Preset::Hrovat.params();
    p.tyre_damping_n_s_m = 80.0;
    let c = 1500.0;
    let damper = Linear::new(c).unwrap();
    let spec = RoadSpec::CosineBump {
        height_m: 0.04,
        length_m: 2.0,
        position_m: 5.0,
    };
    let samples = run(
        p.clone(),
        &damper,
        spec_road(spec.build().unwrap(), 10.0),
        3.0,
        20_000.0,
        1e-9,
    );
    let bump = spec.build().unwrap();
    let w = p.static_wheel_load();
    let stored = |s: &Sample| {
        0.5 * p.sprung_mass_kg * s.body_v_m_s.powi(2)
            + 0.5 * p.unsprung_mass_kg * s.wheel_v_m_s.powi(2)
            + 0.5 * p.spring_rate_n_m * s.suspension_travel_m.powi(2)
            + 0.5 * p.tyre_stiffness_n_m * (s.road_height_m - s.wheel_z_m).powi(2)
    };
    let road_velocity = |s: &Sample| bump.profile(s.distance_m).1 * 10.0;
    let power_in = |s: &Sample| (s.tyre_force_n - w) * road_velocity(s);
    let power_lost = |s: &Sample| {
        c * s.damper_velocity_m_s.powi(2)
            + p.tyre_damping_n_s_m * (road_velocity(s) - s.wheel_v_m_s).powi(2)
    };
    let (mut w_in, mut lost, mut scale) = (0.0, 0.0, 0.0);
    for win in samples.windows(2) {
        let dt = win[1].t - win[0].t;
        w_in += 0.5 * (power_in(&win[0]) + power_in(&win[1])) * dt;
        lost += 0.5 * (power_lost(&win[0]) + power_lost(&win[1])) * dt;
        scale += 0.5 * (power_in(&win[0]).abs() + power_in(&win[1]).abs()) * dt;
    }
    assert!(samples.iter().all(|s| s.contact));
    let d_stored = stored(samples.last().unwrap()) - stored(&samples[0]);
    let residual = w_in - d_stored - lost;
    assert!(lost > 0.0 && scale > 1.0, "{lost} {scale}");
    assert!(
        residual.abs() < 1e-4 * scale,
        "in {w_in} J, stored {d_stored} J, lost {lost} J"
    );
}

#[test]
fn the_wheel_lifts_off_when_the_road_drops_away_and_the_tyre_never_pulls() {
    let twin = TwinTube::paper();
    let p = Preset::Mathworks.params();
    let hole = RoadSpec::Pothole {
        depth_m: 0.03,
        length_m: 3.0,
        position_m: 2.0,
        edge_m: 0.0,
    };
    let samples = run(
        p,
        &twin,
        spec_road(hole.build().unwrap(), 20.0),
        0.5,
        10_000.0,
        1e-6,
    );
    let airborne: Vec<&Sample> = samples.iter().filter(|s| !s.contact).collect();
    assert!(!airborne.is_empty(), "the wheel must leave the ground");
    // it is airborne right after the drop, and lands again
    assert!(
        airborne[0].t >= 0.1 && airborne[0].t < 0.102,
        "{}",
        airborne[0].t
    );
    assert!(samples.iter().any(|s| s.contact && s.t > airborne[0].t));
    for s in &samples {
        assert!(s.tyre_force_n >= 0.0, "t = {}: {}", s.t, s.tyre_force_n);
        if !s.contact {
            assert_eq!(s.tyre_force_n, 0.0);
        }
    }
}

#[test]
fn stops_engage_on_a_deep_pothole_and_keep_the_damper_inside_its_stroke() {
    let twin = TwinTube::paper();
    let p = Preset::Mathworks.params();
    let limit = twin.params().l;
    let hole = RoadSpec::Pothole {
        depth_m: 0.15,
        length_m: 1.5,
        position_m: 5.0,
        edge_m: 0.0,
    };
    let samples = run(
        p.clone(),
        &twin,
        spec_road(hole.build().unwrap(), 15.0),
        1.2,
        5_000.0,
        1e-6,
    );
    let bump = samples.iter().map(|s| s.stop_force_n).fold(0.0, f64::max);
    let rebound = samples.iter().map(|s| s.stop_force_n).fold(0.0, f64::min);
    assert!(bump > 1000.0, "bump stop force {bump}");
    assert!(rebound < -100.0, "rebound stop force {rebound}");
    let stroke = samples
        .iter()
        .map(|s| s.damper_stroke_m.abs())
        .fold(0.0, f64::max);
    assert!(stroke < limit, "{stroke}");
    assert!(
        stroke > p.bump_stop.clearance_m,
        "the stop engaged: travel beyond clearance"
    );
}

#[test]
fn bad_vehicle_input_names_field_and_allowed_values() {
    let twin = TwinTube::paper();
    let flat = spec_road(RoadSpec::Flat.build().unwrap(), 10.0);
    let cases: Vec<(QuarterCarParams, &str)> = vec![
        (
            QuarterCarParams {
                sprung_mass_kg: 0.0,
                ..Preset::Mathworks.params()
            },
            "`sprung_mass_kg` = 0: allowed is a finite value > 0 [kg]",
        ),
        (
            QuarterCarParams {
                unsprung_mass_kg: -5.0,
                ..Preset::Mathworks.params()
            },
            "`unsprung_mass_kg` = -5",
        ),
        (
            QuarterCarParams {
                spring_rate_n_m: 0.0,
                ..Preset::Mathworks.params()
            },
            "`spring_rate_n_m` = 0",
        ),
        (
            QuarterCarParams {
                tyre_stiffness_n_m: -1.0,
                ..Preset::Mathworks.params()
            },
            "`tyre_stiffness_n_m` = -1",
        ),
        (
            QuarterCarParams {
                wheel_radius_m: 0.0,
                ..Preset::Mathworks.params()
            },
            "`wheel_radius_m` = 0: allowed is a finite value > 0 [m]",
        ),
    ];
    for (p, expected) in cases {
        let e = QuarterCar::new(p, &twin, &flat).err().unwrap().to_string();
        assert!(e.contains(expected), "{e:?} should contain {expected:?}");
    }
    let mut p = Preset::Mathworks.params();
    p.bump_stop.clearance_m = 0.25;
    let e = QuarterCar::new(p, &twin, &flat).err().unwrap().to_string();
    assert!(
        e.contains("`bump_stop.clearance_m` = 0.25") && e.contains("bottoms out"),
        "{e}"
    );
    let still = spec_road(RoadSpec::Flat.build().unwrap(), 0.0);
    let e = QuarterCar::new(Preset::Mathworks.params(), &twin, &still)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("`speed_m_s` = 0") && e.contains("> 0 [m/s]"),
        "{e}"
    );
}

#[test]
fn analytic_jacobian_of_the_car_matches_finite_differences() {
    use damper::ode::OdeSystem;
    let twin = TwinTube::paper();
    let mut p = Preset::Hrovat.params();
    p.tyre_damping_n_s_m = 100.0;
    p.motion_ratio = 0.8;
    let input = spec_road(
        RoadSpec::Sine {
            amplitude_m: 0.01,
            wavelength_m: 3.0,
        }
        .build()
        .unwrap(),
        12.0,
    );
    let car = QuarterCar::new(p, &twin, &input).unwrap();
    let n = car.dim();
    // states away from the kinks: in contact, off the stops, valves not at Δp = 0 or pk
    let states = [
        [0.01, 0.3, 0.004, -0.2, 7.1e5, 5.2e5, 6.1e5],
        [-0.03, -0.5, 0.01, 0.8, 4.0e5, 9.5e5, 6.6e5],
        [0.05, 0.1, -0.002, 0.4, 1.3e6, 3.1e5, 5.8e5],
        // bump stop engaged (travel −0.09 m, clearance 0.07 m), wheel moving up fast
        [-0.08, -0.2, 0.01, 1.5, 3.0e5, 1.1e6, 6.3e5],
    ];
    for (k, y) in states.iter().enumerate() {
        let t = 0.37 + 0.1 * k as f64;
        let mut jac = vec![0.0; n * n];
        car.jacobian(t, y, &mut jac);
        for c in 0..n {
            let h = 1e-7 * y[c].abs().max(1e-3);
            let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
            yp[c] += h;
            ym[c] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            car.rhs(t, &yp, &mut fp);
            car.rhs(t, &ym, &mut fm);
            for r in 0..n {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let row_scale = (0..n)
                    .map(|j| jac[r * n + j].abs() * y[j].abs().max(1e-3))
                    .fold(1e-12, f64::max);
                let err = (fd - jac[r * n + c]).abs() * y[c].abs().max(1e-3) / row_scale;
                assert!(
                    err < 1e-5,
                    "state {k}: ∂f{r}/∂y{c} = {} vs {fd}",
                    jac[r * n + c]
                );
            }
        }
    }
}

#[test]
fn on_the_eusama_plate_the_tyre_load_dips_at_wheel_hop() {
    use vehicle::{EusamaPlate, EusamaSpec};
    let spec = EusamaSpec::default();
    let plate = EusamaPlate::new(&spec).unwrap();
    let twin = TwinTube::paper();
    let p = Preset::Mathworks.params();
    let load = p.static_wheel_load();
    let wheel_hop_hz = ((p.spring_rate_n_m + p.tyre_stiffness_n_m) / p.unsprung_mass_kg).sqrt()
        / std::f64::consts::TAU;
    let samples = run(
        p,
        &twin,
        Input::Plate(plate.clone()),
        spec.duration_s,
        2000.0,
        1e-6,
    );
    let min = samples
        .iter()
        .min_by(|a, b| a.tyre_force_n.total_cmp(&b.tyre_force_n))
        .unwrap();
    let f_at_min = plate.frequency(min.t);
    assert!(
        min.tyre_force_n >= 0.0 && min.tyre_force_n < load,
        "{}",
        min.tyre_force_n
    );
    assert!(
        (f_at_min / wheel_hop_hz - 1.0).abs() < 0.35,
        "minimum at {f_at_min} Hz, wheel hop {wheel_hop_hz} Hz"
    );
    // the plate's motion reaches the wheel: the tyre load swings at 25 Hz too
    assert!(samples.iter().all(|s| s.distance_m == 0.0));
}

#[test]
fn a_short_bump_after_a_long_flat_stretch_is_not_stepped_over() {
    // on the flat the solution is constant and an adaptive step grows without bound; the
    // step limit (half the bump's passing time, `Input::max_step_s`) makes the integrator
    // see the bump
    let twin = TwinTube::paper();
    let bump = RoadSpec::CosineBump {
        height_m: 0.03,
        length_m: 0.4,
        position_m: 80.0,
    };
    let samples = run(
        Preset::Mathworks.params(),
        &twin,
        spec_road(bump.build().unwrap(), 10.0),
        10.0,
        1000.0,
        1e-6,
    );
    let peak = samples
        .iter()
        .map(|s| s.body_a_m_s2.abs())
        .fold(0.0, f64::max);
    assert!(peak > 0.5, "peak body acceleration {peak} m/s²");
    let first = samples.iter().find(|s| s.body_a_m_s2 != 0.0).unwrap();
    assert!(
        (first.t - 8.0).abs() < 2e-3,
        "response starts at the bump: {}",
        first.t
    );
}

#[test]
fn time_derivative_of_the_car_matches_finite_differences() {
    use damper::ode::OdeSystem;
    let twin = TwinTube::paper();
    let mut p = Preset::Hrovat.params();
    p.tyre_damping_n_s_m = 300.0;
    let sine = RoadSpec::Sine {
        amplitude_m: 0.01,
        wavelength_m: 3.0,
    };
    let plate = vehicle::EusamaPlate::new(&vehicle::EusamaSpec::default()).unwrap();
    for input in [spec_road(sine.build().unwrap(), 12.0), Input::Plate(plate)] {
        let car = QuarterCar::new(p.clone(), &twin, &input).unwrap();
        let n = car.dim();
        // in contact (the wheel at the ground), and in the air (the wheel 5 cm up)
        for (y, in_contact) in [
            ([0.01, 0.3, 0.004, -0.2, 7.1e5, 5.2e5, 6.1e5], true),
            ([0.06, 0.1, 0.05, 0.4, 7.1e5, 5.2e5, 6.1e5], false),
        ] {
            for t in [0.37, 1.91, 4.2] {
                let (mut jac, mut dfdt) = (vec![0.0; n * n], vec![f64::NAN; n]);
                assert!(car.jacobian_and_time_derivative(t, &y, &mut jac, &mut dfdt));
                let h = 1e-6;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                car.rhs(t + h, &y, &mut fp);
                car.rhs(t - h, &y, &mut fm);
                let scale = dfdt.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
                for r in 0..n {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    assert!(
                        (fd - dfdt[r]).abs() < 1e-5 * scale,
                        "t = {t}, row {r}: ∂f/∂t = {} vs {fd}",
                        dfdt[r]
                    );
                }
                assert_eq!(dfdt[3] != 0.0, in_contact, "t = {t}: {dfdt:?}");
            }
        }
    }
}

/// The step limit comes from the road, not from the output interval: a short bump after
/// a long flat stretch is not stepped over even when samples are 0.1 s apart, and the
/// samples at a low rate equal those at a high rate at the same times.
#[test]
fn a_short_bump_is_seen_at_any_sample_rate() {
    let twin = TwinTube::paper();
    let bump = || {
        spec_road(
            RoadSpec::CosineBump {
                height_m: 0.03,
                length_m: 0.3,
                position_m: 40.0,
            }
            .build()
            .unwrap(),
            20.0,
        )
    };
    let input = bump();
    let car = QuarterCar::new(Preset::Mathworks.params(), &twin, &input).unwrap();
    // 0.3 m at 20 m/s passes in 15 ms; half of it
    assert!((car.max_step(None).unwrap() - 0.0075).abs() < 1e-15);
    assert_eq!(car.max_step(Some(1e-3)), Some(1e-3));
    let fast = run(Preset::Mathworks.params(), &twin, bump(), 4.0, 1000.0, 1e-6);
    let slow = run(Preset::Mathworks.params(), &twin, bump(), 4.0, 10.0, 1e-6);
    assert_eq!(slow.len(), 41);
    let moved = slow.iter().map(|s| s.body_z_m.abs()).fold(0.0, f64::max);
    assert!(moved > 1e-3, "the bump was missed: |body z| ≤ {moved} m");
    for s in &slow {
        let f = &fast[(s.t * 1000.0).round() as usize];
        assert!((f.t - s.t).abs() < 1e-12);
        assert!(
            (f.body_z_m - s.body_z_m).abs() < 1e-6 * 0.03 + 1e-4 * f.body_z_m.abs(),
            "t = {}: body z {} at 1 kHz vs {} at 10 Hz",
            s.t,
            f.body_z_m,
            s.body_z_m
        );
    }
}

#[test]
fn the_step_count_does_not_grow_with_the_sample_rate() {
    let twin = TwinTube::paper();
    let steps = |rate: f64| {
        let input = spec_road(
            vehicle::Iso8608Road::new(&vehicle::Iso8608Spec {
                seed: 3,
                ..vehicle::Iso8608Spec::new(vehicle::Iso8608Class::C, 60.0)
            })
            .map(|r| Box::new(r) as Box<dyn Road>)
            .unwrap(),
            20.0,
        );
        let car = QuarterCar::new(Preset::Mathworks.params(), &twin, &input).unwrap();
        let settings = SimSettings {
            duration_s: 2.0,
            sample_rate_hz: rate,
            solver: SolverOptions::with_rtol(1e-4),
        };
        simulate(&car, &settings, &mut FnSink::new(|_| Ok(())))
            .unwrap()
            .steps
    };
    let (s100, s1k, s10k) = (steps(100.0), steps(1000.0), steps(10_000.0));
    // 2 s of road at 20 m/s: the step limit (8.8 ms) alone allows ≥ 227 steps; 10 kHz
    // output under an output-interval limit would have forced ≥ 20 000
    assert!(s100 >= 227, "{s100}");
    for s in [s1k, s10k] {
        assert!(
            (s as f64) < 1.5 * s100 as f64,
            "{s100} steps at 100 Hz, {s1k} at 1 kHz, {s10k} at 10 kHz"
        );
    }
}

/// The lean sample stream (for metrics) is the full one without the damper's diagnostics:
/// same states and forces, bit for bit.
#[test]
fn samples_without_diagnostics_equal_the_full_samples() {
    let twin = TwinTube::paper();
    let input = spec_road(
        RoadSpec::CosineBump {
            height_m: 0.03,
            length_m: 0.5,
            position_m: 2.0,
        }
        .build()
        .unwrap(),
        10.0,
    );
    let car = QuarterCar::new(Preset::Mathworks.params(), &twin, &input).unwrap();
    let settings = SimSettings {
        duration_s: 0.6,
        sample_rate_hz: 1000.0,
        solver: SolverOptions::with_rtol(1e-6),
    };
    let (mut full, mut lean) = (Collect::default(), Vec::new());
    simulate(&car, &settings, &mut full).unwrap();
    let full = full.0;
    simulate(
        &car,
        &settings,
        &mut FnSink::new(|s| {
            lean.push(s.clone());
            Ok(())
        }),
    )
    .unwrap();
    assert_eq!(full.len(), lean.len());
    assert!(full.iter().all(|s| s.damper_diagnostics.len() == 8));
    for (f, l) in full.iter().zip(&lean) {
        assert!(l.damper_diagnostics.is_empty());
        let mut f = f.clone();
        f.damper_diagnostics.clear();
        assert_eq!(&f, l);
    }
}

#[test]
fn the_cars_switching_functions_change_sign_at_lift_off_and_at_the_stops() {
    use damper::ode::OdeSystem;
    let twin = TwinTube::paper();
    let p = Preset::Mathworks.params();
    let flat = spec_road(RoadSpec::Flat.build().unwrap(), 10.0);
    let car = QuarterCar::new(p.clone(), &twin, &flat).unwrap();
    let nd = twin.n_switching();
    assert_eq!(car.n_switching(), nd + 4);
    let g = |y: &[f64]| {
        let mut g = vec![0.0; nd + 4];
        car.switching(0.0, y, &mut g);
        g
    };
    let rest = car.initial_state();
    let g0 = g(&rest);
    assert!(
        g0[nd] > 0.0 && g0[nd + 1] > 0.0,
        "in contact at rest: {g0:?}"
    );
    assert!(
        g0[nd + 2] < 0.0 && g0[nd + 3] < 0.0,
        "stops free at rest: {g0:?}"
    );
    // the wheel lifted (with the body) by more than the static tyre deflection: no contact
    let lift = p.static_tyre_deflection() * 1.01;
    let mut up = rest.clone();
    up[0] += lift;
    up[2] += lift;
    let g1 = g(&up);
    assert!(g1[nd] < 0.0 && g1[nd + 1] < 0.0, "airborne: {g1:?}");
    // travel beyond each stop's clearance engages it
    let mut bump = rest.clone();
    bump[0] -= p.bump_stop.clearance_m * 1.01;
    assert!(g(&bump)[nd + 2] > 0.0);
    let mut rebound = rest.clone();
    rebound[0] += p.rebound_stop.clearance_m * 1.01;
    assert!(g(&rebound)[nd + 3] > 0.0);
}

#[test]
fn the_cars_combined_step_start_call_is_bit_for_bit_the_two_calls() {
    use damper::ode::OdeSystem;
    let twin = TwinTube::paper();
    let p = Preset::Mathworks.params();
    let input = spec_road(RoadSpec::Flat.build().unwrap(), 10.0);
    let car = QuarterCar::new(p.clone(), &twin, &input).unwrap();
    let n = car.dim();
    let rest = car.initial_state();
    let p0 = rest[4];
    // in contact (moving, valves open both ways), and airborne
    let mut moving = rest.clone();
    moving[1] = 0.4;
    moving[3] = -0.3;
    moving[4] = p0 + 3e5;
    moving[5] = p0 - 1e5;
    let mut airborne = moving.clone();
    let lift = p.static_tyre_deflection() * 1.5;
    airborne[0] += lift;
    airborne[2] += lift;
    for y in [rest, moving, airborne] {
        let (mut f1, mut j1, mut t1) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
        let (mut f2, mut j2, mut t2) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
        car.rhs(0.3, &y, &mut f1);
        let a1 = car.jacobian_and_time_derivative(0.3, &y, &mut j1, &mut t1);
        let a2 = car.rhs_jacobian_and_time_derivative(0.3, &y, &mut f2, &mut j2, &mut t2);
        assert_eq!(a1, a2);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&f1), bits(&f2), "f at {y:?}");
        assert_eq!(bits(&j1), bits(&j2), "J at {y:?}");
        assert_eq!(bits(&t1), bits(&t2), "df/dt at {y:?}");
    }
}

/// A sink's own error, to be found again in the run's error.
#[derive(Debug, thiserror::Error)]
#[error("the log is full after {0} samples")]
struct Full(u64);

#[test]
fn a_sinks_error_stops_the_run_and_comes_back_with_its_type() {
    let twin = TwinTube::paper();
    let flat = spec_road(RoadSpec::Flat.build().unwrap(), 10.0);
    let car = QuarterCar::new(Preset::Mathworks.params(), &twin, &flat).unwrap();
    let settings = SimSettings {
        duration_s: 1.0,
        sample_rate_hz: 1000.0,
        solver: SolverOptions::with_rtol(1e-6),
    };
    let mut pushed = 0u64;
    let e = simulate(
        &car,
        &settings,
        &mut FnSink::new(|_| {
            pushed += 1;
            if pushed == 100 {
                return Err(vehicle::SinkError::new(Full(pushed)));
            }
            Ok(())
        }),
    )
    .unwrap_err();
    assert_eq!(pushed, 100, "the run stopped at the sink's error");
    assert_eq!(e.to_string(), "the log is full after 100 samples");
    let damper::SimError::Sink(sink) = &e else {
        panic!("not a sink error: {e:?}")
    };
    assert_eq!(sink.downcast_ref::<Full>().map(|f| f.0), Some(100));
}
