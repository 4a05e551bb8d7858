//! Invariants and reference checks of the twin-tube model and the rig.

use damper::reference::{LinearOnSine, at_rest, paper_case};
use damper::rig::{RigSettings, RigSummary, run, run_collect};
use damper::{
    Damper, DamperJacobian, OrificeLaw, PiecewiseLinear, SimError, TwinTube, TwinTubeParams,
};
use proptest::prelude::*;

fn paper_run(params: TwinTubeParams, law: OrificeLaw, a: f64, f: f64, rtol: f64) -> RigSummary {
    let model = TwinTube::new(params, law).unwrap();
    let mut s = RigSettings::sine(a, f, 4);
    s.solver.rtol = rtol;
    run(&model, &s, |_| {}).unwrap()
}

#[test]
fn rest_stays_at_rest() {
    let model = TwinTube::paper();
    for x in [0.0, 0.1, -0.15] {
        let mut ds = [1.0; 3];
        let p0 = model.params().p0;
        model.derivatives(x, 0.0, &[p0; 3], &mut ds);
        assert_eq!(ds, [0.0; 3], "derivatives at rest, x = {x}");
        let (samples, summary) = run_collect(&model, &at_rest(x, 1.0).unwrap()).unwrap();
        for s in &samples {
            assert_eq!(s.force, 0.0, "force at t = {}", s.t);
            assert_eq!(s.states, vec![p0; 3], "pressures at t = {}", s.t);
        }
        assert_eq!(summary.energy, 0.0);
    }
}

#[test]
fn oil_mass_is_conserved_over_many_cycles() {
    // 20 cycles of the paper's case; the drift is an integration error and shrinks with rtol
    let model = TwinTube::paper();
    let mut drifts = Vec::new();
    for rtol in [1e-5, 1e-7, 1e-9] {
        let summary = run(&model, &paper_case(20, rtol), |_| {}).unwrap();
        drifts.push(summary.oil_mass_drift.unwrap());
    }
    // the tolerance reached (documented in docs/damper.md): < 1e-6 relative at rtol 1e-7
    assert!(drifts[1] < 1e-6, "{drifts:?}");
    assert!(drifts[2] < 2e-8, "{drifts:?}");
    assert!(drifts[2] < drifts[1] && drifts[1] < drifts[0], "{drifts:?}");
}

/// Central-difference Jacobian of the damper's derivatives and force.
fn numeric_jacobian(m: &TwinTube, x: f64, v: f64, p: &[f64; 3]) -> DamperJacobian {
    let mut j = DamperJacobian::zeros(3);
    let f = |x: f64, v: f64, p: &[f64; 3]| {
        let mut d = [0.0; 3];
        m.derivatives(x, v, p, &mut d);
        (d, m.force(x, v, p))
    };
    for c in 0..3 {
        let h = 1e-7 * p[c];
        let (mut pp, mut pm) = (*p, *p);
        pp[c] += h;
        pm[c] -= h;
        let ((dp, fp), (dm, fm)) = (f(x, v, &pp), f(x, v, &pm));
        for r in 0..3 {
            j.ds_ds[3 * r + c] = (dp[r] - dm[r]) / (2.0 * h);
        }
        j.df_ds[c] = (fp - fm) / (2.0 * h);
    }
    let (hx, hv) = (1e-7, 1e-7);
    let ((dp, _), (dm, _)) = (f(x + hx, v, p), f(x - hx, v, p));
    let ((vp, _), (vm, _)) = (f(x, v + hv, p), f(x, v - hv, p));
    for r in 0..3 {
        j.ds_dx[r] = (dp[r] - dm[r]) / (2.0 * hx);
        j.ds_dv[r] = (vp[r] - vm[r]) / (2.0 * hv);
    }
    j
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The analytic Jacobian matches central differences over random states, for both laws,
    /// away from the kinks of the valve law (Δp = 0 and Δp = pk), where a difference quotient
    /// straddles two branches.
    #[test]
    fn analytic_jacobian_matches_finite_differences(
        pa in 1.5e5f64..3e6, pb in 1.5e5f64..3e6, pc in 3e5f64..1.2e6,
        xr in -0.9f64..0.9, v in -2.0f64..2.0, exact in any::<bool>(),
    ) {
        let law = if exact { OrificeLaw::Exact } else { OrificeLaw::default() };
        let m = TwinTube::new(TwinTubeParams::paper(), law).unwrap();
        let pk = m.params().pk;
        let p = [pa, pb, pc];
        for (i, j) in [(0, 1), (1, 2)] {
            let dp = (p[i] - p[j]).abs();
            prop_assume!(dp > 2e3 && (dp - pk).abs() > 2e3);
        }
        let x = xr * m.params().l;
        let mut an = DamperJacobian::zeros(3);
        m.jacobian(x, v, &p, &mut an);
        let num = numeric_jacobian(&m, x, v, &p);
        for r in 0..3 {
            let row: Vec<f64> = (0..3).map(|c| an.ds_ds[3 * r + c]).collect();
            let scale = row.iter().map(|a| a.abs()).fold(1e-9, f64::max);
            for c in 0..3 {
                let e = (an.ds_ds[3 * r + c] - num.ds_ds[3 * r + c]).abs() / scale;
                prop_assert!(e < 1e-5, "∂f{r}/∂p{c}: {} vs {}", an.ds_ds[3 * r + c], num.ds_ds[3 * r + c]);
            }
            let sx = an.ds_dx[r].abs().max(1.0);
            prop_assert!((an.ds_dx[r] - num.ds_dx[r]).abs() / sx < 1e-5, "∂f{r}/∂x");
            let sv = an.ds_dv[r].abs().max(1.0);
            prop_assert!((an.ds_dv[r] - num.ds_dv[r]).abs() / sv < 1e-5, "∂f{r}/∂v");
            prop_assert!((an.df_ds[r] - num.df_ds[r]).abs() < 1e-6, "∂F/∂p{r}");
        }
    }
}

#[test]
fn peak_forces_converge_as_the_tolerance_tightens() {
    let p = TwinTubeParams::paper();
    let reference = paper_run(p.clone(), OrificeLaw::default(), 0.05, 2.0, 1e-11);
    let errors: Vec<f64> = [1e-4, 1e-6, 1e-8]
        .iter()
        .map(|&rtol| {
            let s = paper_run(p.clone(), OrificeLaw::default(), 0.05, 2.0, rtol);
            (s.force_max - reference.force_max)
                .abs()
                .max((s.force_min - reference.force_min).abs())
        })
        .collect();
    assert!(errors[0] < 0.5, "{errors:?}");
    assert!(errors[1] < 0.01, "{errors:?}");
    assert!(errors[2] < 1e-3, "{errors:?}");
    assert!(errors[2] <= errors[0], "{errors:?}");
}

#[test]
fn exact_and_regularized_laws_agree_on_the_papers_cases() {
    for (pk, delta0, a, f) in [
        (2e5, 0.1, 0.05, 2.0),
        (0.0, 0.1, 0.05, 2.0),
        (2e5, 0.3, 0.05, 2.0),
        (2e5, 0.1, 0.02, 2.0),
        (2e5, 0.1, 0.02, 5.0),
    ] {
        let p = TwinTubeParams {
            pk,
            delta0,
            ..TwinTubeParams::paper()
        };
        let e = paper_run(p.clone(), OrificeLaw::Exact, a, f, 1e-9);
        let r = paper_run(p, OrificeLaw::Regularized { dp_t: 100.0 }, a, f, 1e-9);
        let case = format!("pk {pk} δ0 {delta0} a {a} f {f}");
        assert!(
            (e.force_max - r.force_max).abs() < 0.02,
            "{case}: {} vs {}",
            e.force_max,
            r.force_max
        );
        assert!(
            (e.force_min - r.force_min).abs() < 0.02,
            "{case}: {} vs {}",
            e.force_min,
            r.force_min
        );
        assert!((e.energy / r.energy - 1.0).abs() < 1e-4, "{case}");
    }
}

#[test]
fn peak_force_depends_on_omega_a() {
    // ωa = 2π · 0.1 m/s three ways
    let runs: Vec<RigSummary> = [(0.05, 2.0), (0.02, 5.0), (0.04, 2.5)]
        .iter()
        .map(|&(a, f)| paper_run(TwinTubeParams::paper(), OrificeLaw::default(), a, f, 1e-8))
        .collect();
    for r in &runs[1..] {
        assert!((r.force_max / runs[0].force_max - 1.0).abs() < 0.01);
        assert!((r.force_min / runs[0].force_min - 1.0).abs() < 0.01);
    }
    // and not on a alone: the same amplitude at another frequency differs a lot
    let other = paper_run(
        TwinTubeParams::paper(),
        OrificeLaw::default(),
        0.05,
        1.0,
        1e-8,
    );
    assert!(other.force_max < 0.7 * runs[0].force_max);
}

#[test]
fn energy_per_cycle_is_positive_and_leakage_lowers_the_rebound_peak() {
    let mut last_peak = f64::INFINITY;
    for delta0 in [0.0, 0.05, 0.1, 0.2, 0.3] {
        let p = TwinTubeParams {
            delta0,
            ..TwinTubeParams::paper()
        };
        let s = paper_run(p, OrificeLaw::default(), 0.05, 2.0, 1e-7);
        assert!(s.energy > 0.0, "δ0 = {delta0}: {}", s.energy);
        assert!(s.force_max < last_peak, "δ0 = {delta0}");
        last_peak = s.force_max;
    }
}

#[test]
fn energy_equals_the_loop_area() {
    // ∫F v dt over the cycle equals ∮F dx (trapezoids on the same samples)
    let model = TwinTube::paper();
    let s = RigSettings::sine(0.05, 2.0, 4);
    let (samples, summary) = run_collect(&model, &s).unwrap();
    let cycle: Vec<_> = samples.iter().filter(|x| x.t >= 1.5 - 1e-9).collect();
    let area: f64 = cycle
        .windows(2)
        .map(|w| 0.5 * (w[0].force + w[1].force) * (w[1].x - w[0].x))
        .sum();
    assert!(
        (area / summary.energy - 1.0).abs() < 1e-4,
        "{area} vs {}",
        summary.energy
    );
}

#[test]
fn linear_damper_on_the_rig_dissipates_pi_c_omega_a_squared() {
    let case = LinearOnSine {
        c: 1500.0,
        amplitude: 0.03,
        frequency: 1.5,
    };
    let s = case.settings(2);
    let (samples, summary) = run_collect(&case.damper().unwrap(), &s).unwrap();
    let expected = case.energy_per_cycle();
    assert!(
        (summary.energy / expected - 1.0).abs() < 1e-5,
        "{} vs {expected}",
        summary.energy
    );
    let peak = case.peak_force();
    assert!((summary.force_max - peak).abs() < 1e-6 * peak);
    for smp in &samples {
        assert!(
            (smp.force - case.force(smp.t)).abs() < 1e-9 * peak,
            "t = {}",
            smp.t
        );
    }
    let (a, w) = (case.amplitude, case.omega());
    let asym = PiecewiseLinear {
        rebound_low: 3000.0,
        rebound_high: 1000.0,
        compression_low: 1500.0,
        compression_high: 500.0,
        knee: 0.1,
    };
    let s = run(&asym, &s, |_| {}).unwrap();
    let vmax = w * a;
    assert!((s.force_max - (300.0 + 1000.0 * (vmax - 0.1))).abs() < 1e-6);
    assert!((s.force_min + (150.0 + 500.0 * (vmax - 0.1))).abs() < 1e-6);
}

#[test]
fn leaving_the_cylinder_is_an_error_with_time_and_value() {
    let model = TwinTube::paper();
    let e = run(&model, &RigSettings::sine(0.2, 2.0, 2), |_| {}).unwrap_err();
    assert!(matches!(e, SimError::StrokeBeyondCylinder { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("t = 0.125 s") && msg.contains("x = 0.2 m") && msg.contains("l = 0.195 m"),
        "{msg}"
    );
}

#[test]
fn invalid_parameter_sets_name_field_value_and_rule() {
    let paper = TwinTubeParams::paper;
    let cases: Vec<(TwinTubeParams, &str)> = vec![
        (
            TwinTubeParams { a1: 0.0, ..paper() },
            "`a1` = 0: allowed is a finite value > 0 [m²]",
        ),
        (
            TwinTubeParams {
                a_max_cb: -1e-6,
                ..paper()
            },
            "`a_max_cb` = -0.000001",
        ),
        (
            TwinTubeParams { v0: 0.0, ..paper() },
            "`v0` = 0: allowed is a finite value > 0 [m³]",
        ),
        (
            TwinTubeParams {
                rho0: -980.0,
                ..paper()
            },
            "`rho0` = -980",
        ),
        (
            TwinTubeParams {
                bulk_modulus: 0.0,
                ..paper()
            },
            "`bulk_modulus` = 0",
        ),
        (TwinTubeParams { mu: 0.0, ..paper() }, "`mu` = 0"),
        (
            TwinTubeParams {
                p0: -1.0,
                ..paper()
            },
            "`p0` = -1: allowed is a finite value > 0 [Pa (absolute)]",
        ),
        (
            TwinTubeParams {
                a2: 4e-4,
                ..paper()
            },
            "`a2` = 0.0004: allowed is a2 > a1 = 0.000503 m²",
        ),
        (
            TwinTubeParams {
                delta2: 0.5,
                ..paper()
            },
            "`delta2` = 0.5: allowed is delta1 + delta2 = 1 (delta1 = 0.4, so delta2 = 0.6)",
        ),
        (
            TwinTubeParams {
                delta0: -0.1,
                ..paper()
            },
            "`delta0` = -0.1: allowed is a finite value >= 0",
        ),
        (
            TwinTubeParams { n: 0.9, ..paper() },
            "`n` = 0.9: allowed is a polytropic index in [1, 5/3]",
        ),
        (
            TwinTubeParams {
                beta: 1.2,
                ..paper()
            },
            "`beta` = 1.2: allowed is a discharge coefficient in (0, 1]",
        ),
        (
            TwinTubeParams {
                pk: f64::NAN,
                ..paper()
            },
            "`pk` = NaN",
        ),
        (
            TwinTubeParams {
                a_const_ab: Some(-1.0),
                ..paper()
            },
            "`a_const_ab` = -1",
        ),
    ];
    for (p, expected) in cases {
        let e = TwinTube::new(p, OrificeLaw::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{e:?} should contain {expected:?}");
        assert!(e.starts_with('`'), "{e}");
    }
    let e = TwinTube::new(paper(), OrificeLaw::Regularized { dp_t: 0.0 }).unwrap_err();
    assert_eq!(e.field, "dp_t");
}

#[test]
fn the_delta0_rule_sets_the_open_areas_unless_given() {
    let p = TwinTubeParams::paper();
    let [ab, ba, bc, cb] = p.const_areas();
    assert_eq!(ab, 0.1 * 2.04e-5);
    assert_eq!(
        ba,
        0.1 * 2.04e-5,
        "both piston constants use Amax_BA, as in the paper"
    );
    assert_eq!(bc, 0.1 * 6.79e-6);
    assert_eq!(cb, bc);
    let q = TwinTubeParams {
        a_const_bc: Some(1e-7),
        ..p
    };
    assert_eq!(q.const_areas()[2], 1e-7);
    assert_eq!(q.const_areas()[3], 0.1 * 6.79e-6);
}

#[test]
fn params_round_trip_through_json_and_reject_unknown_fields() {
    let p = TwinTubeParams::paper();
    let text = serde_json::to_string(&p).unwrap();
    let back: TwinTubeParams = serde_json::from_str(&text).unwrap();
    assert_eq!(back, p);
    let partial: TwinTubeParams = serde_json::from_str(r#"{"pk": 0}"#).unwrap();
    assert_eq!(partial, TwinTubeParams { pk: 0.0, ..p });
    let e = serde_json::from_str::<TwinTubeParams>(r#"{"pkk": 0}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown field `pkk`, expected one of `l`, `a1`"),
        "{e}"
    );
}

/// The lean sampled integration is `run`'s integration: the same states at the same output
/// times, bit for bit, and the same solver statistics.
#[test]
fn integrate_sampled_gives_the_states_of_run() {
    let model = TwinTube::paper();
    let s = RigSettings::sine(0.05, 2.0, 2);
    let (samples, summary) = run_collect(&model, &s).unwrap();
    let mut lean = Vec::new();
    let stats =
        damper::rig::integrate_sampled(&model, &s, |t, y| lean.push((t, y.to_vec()))).unwrap();
    assert_eq!(lean.len(), samples.len());
    for (a, (t, y)) in samples.iter().zip(&lean) {
        assert_eq!(a.t, *t);
        assert_eq!(&a.states, y);
    }
    assert_eq!(stats.steps, summary.stats.steps);
    assert!(stats.steps > 10);
}

/// `run` computes no diagnostics (nothing of its summary reads them); `run_collect` (the CSV)
/// does, and the summaries agree to the bit: the diagnostics feed nothing else.
#[test]
fn diagnostics_only_for_a_sink_that_reads_them() {
    let model = TwinTube::new(TwinTubeParams::paper(), OrificeLaw::default()).unwrap();
    let s = RigSettings::sine(0.05, 2.0, 2);
    let mut lengths = Vec::new();
    let plain = run(&model, &s, |x| lengths.push(x.diagnostics.len())).unwrap();
    let (samples, collected) = run_collect(&model, &s).unwrap();
    assert_eq!(lengths.len(), samples.len());
    assert!(lengths.iter().all(|&n| n == 0));
    let names = model.diagnostic_names().len();
    assert_eq!(names, 8);
    assert!(samples.iter().all(|x| x.diagnostics.len() == names));
    // the flows are real numbers, not the zeros of an unfilled buffer
    assert!(samples.iter().any(|x| x.diagnostics[0] != 0.0));
    assert_eq!(plain, collected);
}

/// The reservoir-empty warning switches where the oil volume of eqs. (2.11)–(2.12) changes
/// sign (the state check skips the power law away from that pressure).
#[test]
fn reservoir_empty_warning_at_the_pressure_where_its_oil_runs_out() {
    let model = TwinTube::new(TwinTubeParams::paper(), OrificeLaw::default()).unwrap();
    let p = model.params().clone();
    let p_empty = p.p0 * (p.v0 / (p.vc0 + p.v0)).powf(p.n);
    assert!(p_empty > damper::CAVITATION_PA);
    for (pc, empty) in [
        (p_empty * 0.999, true),
        (p_empty * 1.001, false),
        (p.p0, false),
    ] {
        assert_eq!(model.reservoir_oil_volume(pc) <= 0.0, empty, "{pc}");
        let w = model.state_warning(0.0, &[p.p0, p.p0, pc]);
        assert_eq!(
            w.as_deref()
                .is_some_and(|w| w.contains("reservoir ran out")),
            empty,
            "{pc}: {w:?}"
        );
    }
}

#[test]
fn the_twin_tubes_switching_functions_change_sign_where_its_valves_kink() {
    let model = TwinTube::paper();
    assert_eq!(model.n_switching(), 6);
    let p0 = model.params().p0;
    // Δp over the piston valve (A → B) or the base valve (B → C), the other at zero
    let state = |dp: f64, piston: bool| {
        if piston {
            [p0 + dp, p0, p0]
        } else {
            [p0 + dp, p0 + dp, p0]
        }
    };
    let g = |dp: f64, piston: bool| {
        let mut g = [0.0; 6];
        model.switching(0.0, 0.0, &state(dp, piston), &mut g);
        g
    };
    assert_eq!(g(0.0, true), g(0.0, false), "at rest");
    let pk = -g(0.0, true)[1];
    assert!(pk > 0.0 && g(0.0, true)[2] == pk && g(0.0, true)[0] == 0.0);
    // the slope of a channel's opening just below and above a zero of its function
    let slope = |dp: f64, piston: bool, channel: usize| {
        model.valve_openings(&state(dp + 0.5, piston))[channel]
            - model.valve_openings(&state(dp - 0.5, piston))[channel]
    };
    // (function, Δp at its zero, channel that opens there [AB, BA, BC, CB], which valve)
    for (k, at, channel, piston) in [
        (0, 0.0, 0, true),
        (1, pk, 0, true),
        (2, -pk, 1, true),
        (3, 0.0, 2, false),
        (4, pk, 2, false),
        (5, -pk, 3, false),
    ] {
        let (below, above) = (at - 50.0, at + 50.0);
        let (gb, ga) = (g(below, piston)[k], g(above, piston)[k]);
        assert!(gb < 0.0 && ga > 0.0, "g[{k}]: {gb} → {ga}");
        let (s_below, s_above) = (slope(below, piston, channel), slope(above, piston, channel));
        assert!(
            (s_above - s_below).abs() > 0.1 * s_above.abs().max(s_below.abs()),
            "channel {channel}: the opening's slope does not jump where g[{k}] = 0: \
             {s_below} → {s_above}"
        );
    }
}

/// Each sample of a rig run carries the stroke and velocity of its own time: exactly
/// `Excitation::at`'s at every `GRID_RESYNC`-th sample and at the last, within the rounding
/// of its phase argument elsewhere (`GridStroke`, counted by output in `rig::run`), also
/// when the duration is not a whole number of sample intervals.
#[test]
fn each_rig_sample_has_the_stroke_of_its_own_time() {
    use damper::rig::GRID_RESYNC;
    let model = TwinTube::paper();
    for duration in [None, Some(1.234_567)] {
        let mut s = RigSettings::sine(0.05, 2.0, 4);
        s.solver.rtol = 1e-4;
        if let Some(d) = duration {
            s.duration = d;
            s.window_start = 0.5;
        }
        let (samples, _) = run_collect(&model, &s).unwrap();
        assert_eq!(samples.len(), s.n_samples());
        let w = std::f64::consts::TAU * 2.0;
        let bound = 0.05 * (64.0 + 4.0 * w * s.duration) * f64::EPSILON;
        let mut rotated = 0;
        for (k, sample) in samples.iter().enumerate() {
            assert_eq!(sample.t, s.sample_time(k));
            let (x, v) = s.excitation.at(sample.t);
            if k.is_multiple_of(GRID_RESYNC) || k + 1 == samples.len() {
                assert_eq!((sample.x, sample.v), (x, v), "sample {k}");
            } else {
                assert!(
                    (sample.x - x).abs() <= bound,
                    "sample {k}: {} vs {x}",
                    sample.x
                );
                assert!(
                    (sample.v - v).abs() <= w * bound,
                    "sample {k}: {} vs {v}",
                    sample.v
                );
                rotated += usize::from((sample.x, sample.v) != (x, v));
            }
        }
        assert!(rotated > 0, "the rotation was not used");
    }
}
