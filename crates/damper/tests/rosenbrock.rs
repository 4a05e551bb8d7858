//! Correctness gates of the native Rosenbrock methods (`damper::ode::rosenbrock`):
//! convergence order on the reference problems with known solutions (`damper::reference`),
//! the paper's rig case against a tight BDF reference, rest, oil mass, the exact orifice law,
//! `max_step`, and error propagation.

use std::cell::RefCell;

use damper::ode::{Ivp, Method, OdeSystem, SolverOptions, SolverStats, solve};
use damper::reference::{Forced, ProtheroRobinson};
use damper::rig::{Excitation, RigSettings, RigSummary, StrokeTable, run, run_collect};
use damper::{OrificeLaw, SimError, TwinTube, TwinTubeParams};

const NATIVE: [Method; 3] = [Method::Rodas4, Method::Rodas4P2, Method::Rodas5P];

/// Classical order of each native method.
fn order(m: Method) -> f64 {
    match m {
        Method::Rodas5P => 5.0,
        _ => 4.0,
    }
}

/// Runs `system` to `t_end` and returns the states at `times`.
fn states_at(
    system: &dyn OdeSystem,
    y0: &[f64],
    t_end: f64,
    times: &[f64],
    atol: &[f64],
    options: &SolverOptions,
) -> (Vec<Vec<f64>>, SolverStats) {
    let mut out = Vec::new();
    let st = solve(
        &Ivp {
            system,
            t0: 0.0,
            y0,
            t_end,
            atol,
        },
        times.iter().copied(),
        options,
        &mut |_t, y| {
            out.push(y.to_vec());
            Ok(())
        },
    )
    .unwrap();
    (out, st)
}

/// Fixed steps `h`: a tolerance so loose that every step is accepted, `max_step = h`.
fn fixed(method: Method, h: f64) -> SolverOptions {
    SolverOptions {
        rtol: 0.09,
        max_step: Some(h),
        method,
        ..SolverOptions::default()
    }
}

#[test]
fn fixed_step_order_matches_the_tableau() {
    // the observed order of the end value and of the dense output half-way through each
    // step, from steps 1/20 and 1/40 over [0, 2]
    for m in NATIVE {
        let mut end_err = Vec::new();
        let mut mid_err = Vec::new();
        for steps in [20u32, 40] {
            let h = 2.0 / f64::from(steps);
            let mids: Vec<f64> = (0..steps).map(|k| (f64::from(k) + 0.5) * h).collect();
            let mut times = mids.clone();
            times.push(2.0);
            let (out, st) = states_at(&Forced, &[0.0, 0.0], 2.0, &times, &[1e3; 2], &fixed(m, h));
            // after a few growing steps from the initial step
            assert!(
                st.steps >= u64::from(steps) && st.steps <= u64::from(steps) + 8,
                "{m:?}: {} steps",
                st.steps
            );
            assert_eq!(st.rejected_steps, 0);
            let e = Forced::exact(2.0);
            let last = out.last().unwrap();
            end_err.push((last[0] - e[0]).abs().max((last[1] - e[1]).abs()));
            let worst_mid = mids
                .iter()
                .zip(&out)
                .map(|(&t, y)| (y[0] - Forced::exact(t)[0]).abs())
                .fold(0.0, f64::max);
            mid_err.push(worst_mid);
        }
        let p_end = (end_err[0] / end_err[1]).log2();
        let p_mid = (mid_err[0] / mid_err[1]).log2();
        let p = order(m);
        assert!(
            (p_end - p).abs() < 0.4,
            "{m:?}: observed order {p_end}, tableau {p} ({end_err:?})"
        );
        // the dense output is of order p − 1 (local error h^p)
        assert!(
            p_mid > p - 1.4,
            "{m:?}: dense output order {p_mid} ({mid_err:?})"
        );
    }
}

#[test]
fn prothero_robinson_error_falls_with_the_tolerance() {
    // stiff (λ = 1e5) and mildly stiff (λ = 50): adaptive error at t = 1 against the exact
    // solution falls with rtol, and stays within a small multiple of the tolerance
    for lambda in [50.0, 1e5] {
        let pr = ProtheroRobinson(lambda);
        for m in NATIVE {
            let mut errs = Vec::new();
            for rtol in [1e-4, 1e-6, 1e-8] {
                let o = SolverOptions {
                    rtol,
                    method: m,
                    ..SolverOptions::default()
                };
                let (out, _) = states_at(&pr, &[1.0], 1.0, &[0.5, 1.0], &[rtol], &o);
                let e = |t: f64, y: f64| (y - (10.0 * t).sin() - (-lambda * t).exp()).abs();
                errs.push(e(0.5, out[0][0]).max(e(1.0, out[1][0])));
            }
            println!("{m:?} λ = {lambda}: {errs:?}");
            assert!(
                errs[1] < errs[0] && errs[2] < errs[1],
                "{m:?} λ = {lambda}: {errs:?}"
            );
            // Rodas4 is not built for the stiff Prothero–Robinson problem (order reduction)
            let bound = if m == Method::Rodas4 { 1e-3 } else { 1e-6 };
            assert!(
                errs[1] < 100.0 * 1e-6 && errs[2] < bound,
                "{m:?} λ = {lambda}: {errs:?}"
            );
        }
    }
}

#[test]
fn stiff_prothero_robinson_keeps_its_order_with_rodas4p2_and_rodas5p() {
    // λ h = 1e3…1e4: Rodas4 loses order here (it was not built for the Prothero–Robinson
    // conditions); Rodas4P2 and Rodas5P keep at least order 3
    let pr = ProtheroRobinson(1e5);
    let err = |m: Method, h: f64| {
        let (out, _) = states_at(&pr, &[(0.0f64).sin()], 1.0, &[1.0], &[1e3], &fixed(m, h));
        (out[0][0] - (10.0f64).sin()).abs()
    };
    for m in [Method::Rodas4P2, Method::Rodas5P] {
        let (e1, e2) = (err(m, 0.1), err(m, 0.05));
        let p = (e1 / e2).log2();
        assert!(p > 2.6, "{m:?}: observed order {p} ({e1:e}, {e2:e})");
    }
}

fn paper(law: OrificeLaw, method: Method, rtol: f64, cycles: u32) -> RigSummary {
    let model = TwinTube::new(TwinTubeParams::paper(), law).unwrap();
    let mut s = RigSettings::sine(0.05, 2.0, cycles);
    s.solver.rtol = rtol;
    s.solver.method = method;
    run(&model, &s, |_| {}).unwrap()
}

/// (The reference is diffsol's BDF, an independent method: with the `diffsol` feature,
/// which `make test` enables.)
#[cfg(feature = "diffsol")]
#[test]
fn papers_case_matches_the_tight_bdf_reference() {
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let reference = paper(law, Method::Bdf, 1e-10, 4);
        for m in NATIVE {
            let mut errors = Vec::new();
            for rtol in [1e-4, 1e-6, 1e-8] {
                let s = paper(law, m, rtol, 4);
                let peak = (s.force_max - reference.force_max)
                    .abs()
                    .max((s.force_min - reference.force_min).abs());
                let energy = ((s.energy - reference.energy) / reference.energy).abs();
                println!(
                    "{law:?} {m:?} rtol {rtol:e}: {} steps, {} rejected, {} rhs, peak error \
                     {peak:.2e} N, energy error {energy:.2e}",
                    s.stats.steps, s.stats.rejected_steps, s.stats.rhs_evals
                );
                errors.push((peak, energy));
            }
            // as the BDF test peak_forces_converge_as_the_tolerance_tightens
            let [(p4, e4), (p6, e6), (p8, e8)] = errors[..] else {
                unreachable!()
            };
            assert!(
                p4 < 0.5 && p6 < 0.01 && p8 < 1e-3,
                "{law:?} {m:?}: {errors:?}"
            );
            assert!(
                e4 < 1e-3 && e6 < 1e-5 && e8 < 1e-6,
                "{law:?} {m:?}: {errors:?}"
            );
        }
    }
}

#[test]
fn rest_stays_exactly_at_rest() {
    let model = TwinTube::paper();
    let p0 = model.params().p0;
    for m in NATIVE {
        for x in [0.0, 0.1, -0.15] {
            let table = StrokeTable::new(&[(0.0, x), (1.0, x)]).unwrap();
            let mut s = RigSettings {
                excitation: Excitation::Table(table),
                duration: 1.0,
                sample_dt: 1e-3,
                window_start: 0.0,
                solver: SolverOptions::default(),
            };
            s.solver.method = m;
            let (samples, summary) = run_collect(&model, &s).unwrap();
            assert_eq!(samples.len(), 1001);
            for smp in &samples {
                assert_eq!(smp.states, vec![p0; 3], "{m:?} x = {x} t = {}", smp.t);
                assert_eq!(smp.force, 0.0);
            }
            assert_eq!(summary.energy, 0.0);
            assert_eq!(summary.stats.rejected_steps, 0, "{m:?}");
        }
    }
}

#[test]
fn oil_mass_is_conserved_over_many_cycles() {
    for m in NATIVE {
        let drifts: Vec<f64> = [1e-5, 1e-7, 1e-9]
            .iter()
            .map(|&rtol| {
                paper(OrificeLaw::default(), m, rtol, 20)
                    .oil_mass_drift
                    .unwrap()
            })
            .collect();
        // the bounds of the BDF test oil_mass_is_conserved_over_many_cycles
        assert!(drifts[1] < 1e-6, "{m:?}: {drifts:?}");
        assert!(drifts[2] < 2e-8, "{m:?}: {drifts:?}");
        assert!(
            drifts[2] < drifts[1] && drifts[1] < drifts[0],
            "{m:?}: {drifts:?}"
        );
    }
}

/// The rig's equations, recording the time of every accepted step.
struct Recorded<'a> {
    model: &'a TwinTube,
    excitation: Excitation,
    steps: RefCell<Vec<f64>>,
    /// `check_step` fails after this time.
    stop_after: f64,
}

impl OdeSystem for Recorded<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        damper::Damper::derivatives(self.model, x, v, y, dy);
    }
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        let mut j = damper::DamperJacobian::zeros(3);
        damper::Damper::jacobian(self.model, x, v, y, &mut j);
        jac.copy_from_slice(&j.ds_ds);
    }
    fn check_step(&self, t: f64, _y: &[f64]) -> Result<(), SimError> {
        let mut s = self.steps.borrow_mut();
        s.push(t);
        if t > self.stop_after {
            return Err(SimError::Sink(format!("stopped at {t}").into()));
        }
        Ok(())
    }
}

#[test]
fn no_accepted_step_exceeds_max_step() {
    let model = TwinTube::paper();
    let sys = Recorded {
        model: &model,
        excitation: Excitation::Sine {
            amplitude: 0.05,
            frequency: 2.0,
        },
        steps: RefCell::new(vec![0.0]),
        stop_after: f64::INFINITY,
    };
    let y0 = [model.params().p0; 3];
    for m in NATIVE {
        for max_step in [1e-3, 2.5e-4] {
            sys.steps.replace(vec![0.0]);
            let o = SolverOptions {
                max_step: Some(max_step),
                method: m,
                ..SolverOptions::default()
            };
            let (_, st) = states_at(&sys, &y0, 1.0, &[1.0], &[0.1; 3], &o);
            let steps = sys.steps.borrow();
            assert_eq!(steps.len() as u64, st.steps + 1);
            assert_eq!(*steps.last().unwrap(), 1.0);
            let longest = steps.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
            assert!(longest <= max_step * (1.0 + 1e-12), "{m:?}: {longest}");
            // the limit is native: no more steps than the limit needs, plus rejections'
            // worth of slack near the kinks (a stop grid would cost many more)
            assert!(st.steps as f64 >= 1.0 / max_step, "{m:?}: {}", st.steps);
        }
    }
}

#[test]
fn a_short_feature_is_not_stepped_over_with_max_step() {
    // y' = pulse(t) with a 1 ms pulse at t = 0.7 on an otherwise constant solution: without
    // a limit the step grows past it; with max_step = 0.5 ms the integral is caught
    struct Pulse;
    impl OdeSystem for Pulse {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, _y: &[f64], dy: &mut [f64]) {
            dy[0] = if (0.7..0.701).contains(&t) {
                1000.0
            } else {
                0.0
            };
        }
        fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut [f64]) {
            jac[0] = 0.0;
        }
    }
    for m in NATIVE {
        let o = SolverOptions {
            max_step: Some(5e-4),
            method: m,
            ..SolverOptions::default()
        };
        let (out, _) = states_at(&Pulse, &[0.0], 1.0, &[1.0], &[1e-6], &o);
        assert!((out[0][0] - 1.0).abs() < 1e-3, "{m:?}: {}", out[0][0]);
    }
}

#[test]
fn errors_of_check_step_and_sink_stop_the_run() {
    let model = TwinTube::paper();
    let sys = Recorded {
        model: &model,
        excitation: Excitation::Table(StrokeTable::new(&[(0.0, -0.01), (1.0, 0.01)]).unwrap()),
        steps: RefCell::new(vec![]),
        stop_after: 0.3,
    };
    let y0 = [model.params().p0; 3];
    for m in NATIVE {
        let o = SolverOptions {
            method: m,
            ..SolverOptions::default()
        };
        let mut sink = |_t: f64, _y: &[f64]| Ok(());
        let e = solve(
            &Ivp {
                system: &sys,
                t0: 0.0,
                y0: &y0,
                t_end: 1.0,
                atol: &[1.0; 3],
            },
            [1.0],
            &o,
            &mut sink,
        )
        .unwrap_err();
        assert!(
            matches!(e, SimError::Sink(ref s) if s.to_string().starts_with("stopped at")),
            "{e}"
        );
        let mut count = 0;
        let mut sink = |t: f64, _y: &[f64]| {
            count += 1;
            if t >= 0.1 {
                Err(SimError::Sink("enough".into()))
            } else {
                Ok(())
            }
        };
        let times = (0..=100).map(|k| f64::from(k) * 0.01);
        let e = solve(
            &Ivp {
                system: &sys,
                t0: 0.0,
                y0: &y0,
                t_end: 0.25,
                atol: &[1.0; 3],
            },
            times,
            &o,
            &mut sink,
        )
        .unwrap_err();
        assert_eq!(e, SimError::Sink("enough".into()));
        assert_eq!(count, 11);
    }
}

#[test]
fn outputs_at_the_start_and_end_are_exact() {
    for m in NATIVE {
        let o = SolverOptions {
            method: m,
            ..SolverOptions::default()
        };
        let times = [0.0, 0.0, 0.5, 2.0];
        let (out, _) = states_at(&Forced, &[0.0, 0.0], 2.0, &times, &[1e-9; 2], &o);
        assert_eq!(out.len(), 4);
        assert_eq!(out[0], vec![0.0, 0.0]);
        assert_eq!(out[1], vec![0.0, 0.0]);
        let e = Forced::exact(2.0);
        assert!((out[3][0] - e[0]).abs() < 1e-6, "{m:?}");
    }
}

/// `x' = 1`, `y' = λ max(0, x − ½)`: a kink of `f` at `x = ½` (its switching function
/// `x − ½`), `y(1) = λ/8`. Records the accepted step times.
struct Kinked {
    lambda: f64,
    steps: RefCell<Vec<f64>>,
}

impl OdeSystem for Kinked {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = 1.0;
        dy[1] = self.lambda * (y[0] - 0.5).max(0.0);
    }
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        if y[0] > 0.5 {
            jac[2] = self.lambda;
        }
    }
    fn n_switching(&self) -> usize {
        1
    }
    fn switching(&self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - 0.5;
    }
    fn check_step(&self, t: f64, _y: &[f64]) -> Result<(), SimError> {
        self.steps.borrow_mut().push(t);
        Ok(())
    }
}

#[test]
fn a_kink_is_located_and_the_step_retried_to_just_past_it() {
    for m in NATIVE {
        let (mut counted, mut steps_off) = (0, 0);
        for kink_events in [false, true] {
            let sys = Kinked {
                lambda: 8.0,
                steps: RefCell::new(Vec::new()),
            };
            let o = SolverOptions {
                rtol: 1e-8,
                method: m,
                kink_events,
                ..SolverOptions::default()
            };
            let (out, st) = states_at(&sys, &[0.0, 0.0], 1.0, &[1.0], &[1e-10; 2], &o);
            let y1 = out[0][1];
            assert!(
                (y1 - 1.0).abs() < 1e-6,
                "{m:?} events {kink_events}: y(1) = {y1}"
            );
            assert!(st.rejected_at_kinks >= 1, "{m:?}: {st:?}");
            let steps = sys.steps.borrow();
            if kink_events {
                assert!(st.kink_retries >= 1, "{m:?}: {st:?}");
                // a step ends just past the kink: within the bisection's bracket of the
                // rejected attempt it was found on (the attempt was at most this long)
                let longest = steps.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
                let landed = steps
                    .iter()
                    .any(|&t| t >= 0.5 && t <= 0.5 + longest / 512.0);
                assert!(landed, "{m:?}: no step ends at the kink: {steps:?}");
                assert!(
                    st.rejected_at_kinks <= counted,
                    "{m:?}: more rejections at the kink with events ({}) than without ({counted})",
                    st.rejected_at_kinks
                );
                // the controller's approach to the kink by shrinking steps is gone
                assert!(
                    2 * st.steps < steps_off,
                    "{m:?}: {} steps with events, {steps_off} without",
                    st.steps
                );
            } else {
                assert_eq!(st.kink_retries, 0);
                counted = st.rejected_at_kinks;
                steps_off = st.steps;
            }
        }
    }
}
