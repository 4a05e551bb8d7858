//! diffsol's methods behind `damper::ode::solve` — BDF, ESDIRK34, TR-BDF2 and Tsit45 —
//! converge on the reference problems with known solutions, and on the rig with the
//! twin-tube agree with the default Rodas4P2.
#![cfg(feature = "diffsol")]

use damper::ode::{Ivp, Method, OdeSystem, SolverOptions, SolverStats, solve};
use damper::reference::{Exponential, Forced, ProtheroRobinson, paper_case};
use damper::rig::{RigSummary, run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

const DIFFSOL: [Method; 4] = [
    Method::Bdf,
    Method::Esdirk34,
    Method::TrBdf2,
    Method::Tsit45,
];

/// The states of `system` at `times`, with `method` at `rtol` (`atol = rtol · scale`).
fn states_at(
    system: &dyn OdeSystem,
    y0: &[f64],
    t_end: f64,
    times: &[f64],
    method: Method,
    rtol: f64,
    scale: f64,
) -> (Vec<Vec<f64>>, SolverStats) {
    let mut out = Vec::new();
    let options = SolverOptions {
        rtol,
        method,
        ..SolverOptions::default()
    };
    let atol = vec![rtol * scale; y0.len()];
    let st = solve(
        &Ivp {
            system,
            t0: 0.0,
            y0,
            t_end,
            atol: &atol,
        },
        times.iter().copied(),
        &options,
        &mut |_t, y| {
            out.push(y.to_vec());
            Ok(())
        },
    )
    .unwrap();
    (out, st)
}

#[test]
fn every_diffsol_method_converges_on_the_forced_oscillator() {
    let times: Vec<f64> = (0..=40).map(|k| 0.25 * f64::from(k)).collect();
    for m in DIFFSOL {
        let mut errors = Vec::new();
        for rtol in [1e-4, 1e-6, 1e-8] {
            let (out, st) = states_at(&Forced, &[0.0, 0.0], 10.0, &times, m, rtol, 1.0);
            assert_eq!(out.len(), times.len());
            assert_eq!(out[0], vec![0.0, 0.0], "{m:?}: the start is exact");
            let err = times
                .iter()
                .zip(&out)
                .map(|(&t, y)| (y[0] - Forced::exact(t)[0]).abs())
                .fold(0.0, f64::max);
            println!("{m:?} rtol {rtol:e}: {} steps, error {err:.2e}", st.steps);
            errors.push(err);
        }
        // the error falls with the tolerance, and is within a small multiple of it
        assert!(
            errors[1] < errors[0] / 10.0 && errors[2] < errors[1] / 10.0,
            "{m:?}: {errors:?}"
        );
        assert!(errors[2] < 1e-5, "{m:?}: {errors:?}");
    }
}

#[test]
fn every_diffsol_method_follows_an_exponential() {
    // a mildly stiff decay the explicit method can still take
    let sys = Exponential { lambda: -50.0 };
    let times = [0.01, 0.02, 0.05, 0.1];
    for m in DIFFSOL {
        let (out, _) = states_at(&sys, &[1.0], 0.1, &times, m, 1e-8, 1.0);
        for (&t, y) in times.iter().zip(&out) {
            let e = sys.exact(1.0, t);
            assert!((y[0] - e).abs() < 1e-6, "{m:?} t = {t}: {} vs {e}", y[0]);
        }
    }
}

#[test]
fn the_implicit_diffsol_methods_take_the_stiff_prothero_robinson_problem() {
    let pr = ProtheroRobinson(1e5);
    let times: Vec<f64> = (1..=20).map(|k| 0.05 * f64::from(k)).collect();
    for m in [Method::Bdf, Method::Esdirk34, Method::TrBdf2] {
        let (out, st) = states_at(&pr, &[1.0], 1.0, &times, m, 1e-7, 1.0);
        let err = times
            .iter()
            .zip(&out)
            .map(|(&t, y)| (y[0] - pr.exact(t)).abs())
            .fold(0.0, f64::max);
        println!("{m:?}: {} steps, error {err:.2e}", st.steps);
        // measured 4e-8 (BDF), 9e-5 (ESDIRK34), 3e-5 (TR-BDF2): the SDIRK methods' dense
        // output between long steps on this stiff problem is far less accurate than rtol
        assert!(err < 1e-3, "{m:?}: {err:e}");
    }
}

fn rig(law: OrificeLaw, method: Method, rtol: f64) -> RigSummary {
    let model = TwinTube::new(TwinTubeParams::paper(), law).unwrap();
    let mut s = paper_case(2, rtol);
    s.solver.method = method;
    run(&model, &s, |_| {}).unwrap()
}

#[test]
fn on_the_rig_every_diffsol_method_agrees_with_rodas4p2() {
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let reference = rig(law, Method::Rodas4P2, 1e-9);
        for m in DIFFSOL {
            let s = rig(law, m, 1e-6);
            let peak = (s.force_max - reference.force_max)
                .abs()
                .max((s.force_min - reference.force_min).abs());
            let energy = ((s.energy - reference.energy) / reference.energy).abs();
            println!(
                "{law:?} {m:?}: {} steps, {} rhs, peak error {peak:.2e} N, energy error \
                 {energy:.2e}",
                s.stats.steps, s.stats.rhs_evals
            );
            // measured at most 2e-3 N and 6e-7 (peaks of about 1 kN)
            assert!(
                peak < 0.05 && energy < 1e-5,
                "{law:?} {m:?}: {peak} N, {energy}"
            );
            assert!(s.oil_mass_drift.unwrap() < 1e-5, "{law:?} {m:?}");
        }
    }
}
