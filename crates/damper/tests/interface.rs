//! The promises of the damper interface and of the crate's file-edge types, checked: the
//! combined `derivatives_and_jacobian` is bit for bit the two calls, the canonical names are
//! the serialised field names, the pressure states and the cavitation limit, the method
//! names of the scenario format, and the backward-Euler damper stepper.

use damper::ode::{DamperStepper, HeldStroke, Ivp, Method, OdeSystem, SolverOptions, solve};
use damper::{
    CANONICAL_NAMES, CAVITATION_PA, Damper, DamperJacobian, Linear, OrificeLaw, PiecewiseLinear,
    SimError, TwinTube, TwinTubeParams,
};
use proptest::prelude::*;

/// `derivatives_and_jacobian` against `derivatives` + `jacobian` at one point, bit for bit.
fn assert_combined_is_bitwise(d: &dyn Damper, x: f64, v: f64, s: &[f64]) {
    let n = d.n_states();
    let (mut ds1, mut ds2) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    let (mut j1, mut j2) = (DamperJacobian::zeros(n), DamperJacobian::zeros(n));
    // different garbage in the outputs: every entry must be written by both paths
    j1.df_dx = 7.0;
    j2.df_dx = -3.0;
    d.derivatives(x, v, s, &mut ds1);
    d.jacobian(x, v, s, &mut j1);
    d.derivatives_and_jacobian(x, v, s, &mut ds2, &mut j2);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let at = format!("{} at x = {x}, v = {v}, s = {s:?}", d.name());
    assert_eq!(bits(&ds1), bits(&ds2), "ṡ of {at}");
    assert_eq!(bits(&j1.ds_ds), bits(&j2.ds_ds), "∂ṡ/∂s of {at}");
    assert_eq!(bits(&j1.ds_dx), bits(&j2.ds_dx), "∂ṡ/∂x of {at}");
    assert_eq!(bits(&j1.ds_dv), bits(&j2.ds_dv), "∂ṡ/∂v of {at}");
    assert_eq!(bits(&j1.df_ds), bits(&j2.df_ds), "∂F/∂s of {at}");
    assert_eq!(j1.df_dx.to_bits(), j2.df_dx.to_bits(), "∂F/∂x of {at}");
    assert_eq!(j1.df_dv.to_bits(), j2.df_dv.to_bits(), "∂F/∂v of {at}");
}

/// The twin-tubes of the check: both orifice laws, and explicit open areas.
fn twin_tubes() -> Vec<TwinTube> {
    let explicit = TwinTubeParams {
        a_const_ab: Some(1e-6),
        a_const_cb: Some(0.0),
        ..TwinTubeParams::paper()
    };
    vec![
        TwinTube::new(TwinTubeParams::paper(), OrificeLaw::Exact).unwrap(),
        TwinTube::new(TwinTubeParams::paper(), OrificeLaw::default()).unwrap(),
        TwinTube::new(
            TwinTubeParams::paper(),
            OrificeLaw::Regularized { dp_t: 3e3 },
        )
        .unwrap(),
        TwinTube::new(explicit, OrificeLaw::Exact).unwrap(),
    ]
}

fn equivalents() -> Vec<Box<dyn Damper>> {
    vec![
        Box::new(Linear::new(1500.0).unwrap()),
        Box::new(PiecewiseLinear {
            rebound_low: 3000.0,
            rebound_high: 1000.0,
            compression_low: 1500.0,
            compression_high: 500.0,
            knee: 0.1,
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn derivatives_and_jacobian_is_bitwise_the_two_calls(
        x in -0.19f64..0.19,
        v in -3.0f64..3.0,
        pa in 1e3f64..8e6,
        pb in 1e3f64..8e6,
        pc in 1e3f64..3e6,
    ) {
        for m in twin_tubes() {
            assert_combined_is_bitwise(&m, x, v, &[pa, pb, pc]);
        }
        for d in equivalents() {
            assert_combined_is_bitwise(d.as_ref(), x, v, &[]);
        }
    }
}

#[test]
fn derivatives_and_jacobian_is_bitwise_the_two_calls_at_the_kinks() {
    // equal pressures (Δp = 0: no flow, the laws' kink), Δp = pk exactly (the second valve
    // stage), at rest, and a velocity of exactly 0 (the piecewise damper's sign switch)
    let p0 = TwinTubeParams::paper().p0;
    let pk = TwinTubeParams::paper().pk;
    let states = [
        [p0, p0, p0],
        [p0 + pk, p0, p0],
        [p0, p0 + pk, p0],
        [p0, p0 + pk, p0 + 2.0 * pk],
        [p0 + pk, p0 + pk, p0],
        [CAVITATION_PA, 3e6, p0],
    ];
    for m in twin_tubes() {
        for s in &states {
            for (x, v) in [(0.0, 0.0), (0.1, -1.0), (-0.15, 2.0)] {
                assert_combined_is_bitwise(&m, x, v, s);
            }
        }
    }
    for d in equivalents() {
        for v in [0.0, -0.0, 0.1, -0.1, 1e-300, 2.0] {
            assert_combined_is_bitwise(d.as_ref(), 0.0, v, &[]);
        }
    }
}

#[test]
fn canonical_names_are_the_serialised_field_names_in_order() {
    // every optional field set, so that each is serialised
    let p = TwinTubeParams {
        a_const_ab: Some(1e-6),
        a_const_ba: Some(2e-6),
        a_const_bc: Some(3e-6),
        a_const_cb: Some(4e-6),
        ..TwinTubeParams::paper()
    };
    let value = serde_json::to_value(&p).unwrap();
    let keys: std::collections::BTreeSet<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let names: std::collections::BTreeSet<&str> = CANONICAL_NAMES.iter().copied().collect();
    assert_eq!(keys, names);
    assert_eq!(names.len(), CANONICAL_NAMES.len(), "a name twice");
    // the order of the table is the order of the fields
    let text = serde_json::to_string(&p).unwrap();
    let positions: Vec<usize> = CANONICAL_NAMES
        .iter()
        .map(|n| text.find(&format!("\"{n}\":")).unwrap())
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{text}");
    // and each name is accepted alone in a file
    for n in CANONICAL_NAMES {
        let one = format!("{{\"{n}\": {}}}", value[*n]);
        let back: TwinTubeParams = serde_json::from_str(&one).unwrap();
        assert_eq!(serde_json::to_value(&back).unwrap()[*n], value[*n], "{n}");
    }
}

#[test]
fn the_twin_tubes_states_are_its_three_pressures() {
    let m = TwinTube::paper();
    assert_eq!(m.pressure_states(), &[0, 1, 2]);
    // today's rule of the runner (a `_pa` suffix) gives the same answer
    for (i, name) in m.state_names().iter().enumerate() {
        assert_eq!(
            m.pressure_states().contains(&i),
            name.ends_with("_pa"),
            "{name}"
        );
    }
    for d in equivalents() {
        assert_eq!(d.n_states(), 0);
        assert!(d.pressure_states().is_empty(), "{}", d.name());
    }
}

#[test]
fn cavitation_is_warned_below_the_limit_only() {
    assert_eq!(CAVITATION_PA, 1.0e4);
    let m = TwinTube::paper();
    let p0 = m.params().p0;
    assert_eq!(m.state_warning(0.0, &[p0; 3]), None);
    assert_eq!(m.state_warning(0.0, &[CAVITATION_PA, p0, p0]), None);
    for c in 0..3 {
        let mut s = [p0; 3];
        s[c] = CAVITATION_PA * 0.99;
        let w = m.state_warning(0.0, &s).expect("a warning");
        assert!(w.contains("cavitate") && w.contains("10000 Pa"), "{w}");
    }
}

/// The names of the scenario format (its `solver.method` is this `Method`) and of the command line.
const FILE_NAMES: [(&str, Method); 7] = [
    ("rodas4p2", Method::Rodas4P2),
    ("rodas4", Method::Rodas4),
    ("rodas5p", Method::Rodas5P),
    ("bdf", Method::Bdf),
    ("esdirk34", Method::Esdirk34),
    ("tr_bdf2", Method::TrBdf2),
    ("tsit45", Method::Tsit45),
];

#[test]
fn methods_serialise_with_the_scenario_names() {
    for (name, m) in FILE_NAMES {
        assert_eq!(serde_json::to_value(m).unwrap(), serde_json::json!(name));
        let back: Method = serde_json::from_str(&format!("\"{name}\"")).unwrap();
        assert_eq!(back, m);
        assert_eq!(m.name(), name);
        assert_eq!(m.to_string(), name);
        assert_eq!(name.parse::<Method>().unwrap(), m);
    }
    assert_eq!(Method::default(), Method::Rodas4P2);
    // every method once
    let mut all: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    all.sort_unstable();
    all.dedup();
    assert_eq!(all.len(), FILE_NAMES.len());
    // the schema lists the names
    let schema = serde_json::to_string(&schemars::schema_for!(Method)).unwrap();
    for (name, _) in FILE_NAMES {
        assert!(schema.contains(&format!("\"{name}\"")), "{name}: {schema}");
    }
    // a file takes only the file names
    assert!(serde_json::from_str::<Method>("\"tr-bdf2\"").is_err());
    assert!(serde_json::from_str::<Method>("\"Rodas4P2\"").is_err());
}

/// A diffsol method integrates with the `diffsol` feature, and without it is refused when
/// the options are validated, naming the field, the method and the feature to build with.
#[test]
fn a_diffsol_method_runs_with_its_feature_and_is_refused_naming_it_without() {
    let options = SolverOptions {
        method: Method::Bdf,
        ..SolverOptions::default()
    };
    assert!(Method::Rodas4P2.available() && SolverOptions::default().validate().is_ok());
    if cfg!(feature = "diffsol") {
        assert!(Method::Bdf.available());
        options.validate().unwrap();
    } else {
        assert!(!Method::Bdf.available());
        let e = options.validate().unwrap_err().to_string();
        assert!(
            e.contains("`method`") && e.contains("bdf") && e.contains("--features diffsol"),
            "{e}"
        );
    }
}

#[test]
fn methods_parse_the_command_line_spellings_and_list_the_valid_names() {
    assert_eq!("tr-bdf2".parse::<Method>().unwrap(), Method::TrBdf2);
    for m in Method::ALL {
        assert_eq!(m.cli_name().parse::<Method>().unwrap(), m);
    }
    let e = "rodas".parse::<Method>().unwrap_err();
    assert_eq!(e.given, "rodas");
    let msg = e.to_string();
    assert!(msg.contains("`rodas`"), "{msg}");
    for (name, _) in FILE_NAMES {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(msg.contains("tr-bdf2"), "{msg}");
}

#[test]
fn backward_euler_keeps_a_damper_at_rest_exactly() {
    let m = TwinTube::paper();
    let p0 = m.params().p0;
    let mut stepper = DamperStepper::new(&m, 4).unwrap();
    let mut s = [p0; 3];
    for n in 0..100 {
        let it = stepper
            .step(
                &m,
                &HeldStroke {
                    t: f64::from(n) * 1e-3,
                    x: 0.05,
                    v: 0.0,
                    dt: 1e-3,
                    substeps: 4,
                },
                &mut s,
            )
            .unwrap();
        // every substep converges at its first update: at rest the residual is exactly
        // zero, and so is the update whatever the (non-singular) matrix, so the kept
        // matrix's first update needs no measured rate to be trusted
        assert_eq!(it, 4, "Newton iterations of four substeps at rest");
        assert_eq!(s, [p0; 3]);
    }
    // no states, nothing to do
    let l = Linear::new(1000.0).unwrap();
    let mut none: [f64; 0] = [];
    let mut st = DamperStepper::new(&l, 4).unwrap();
    assert_eq!(
        st.step(
            &l,
            &HeldStroke {
                t: 0.0,
                x: 0.0,
                v: 1.0,
                dt: 1e-3,
                substeps: 4
            },
            &mut none
        )
        .unwrap(),
        0
    );
}

/// The twin-tube's states under the stroke `x = x0 + v t`.
struct Ramp<'a> {
    model: &'a TwinTube,
    x0: f64,
    v: f64,
}

impl OdeSystem for Ramp<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.derivatives(self.x0 + self.v * t, self.v, y, dy);
    }
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        let mut j = DamperJacobian::zeros(3);
        self.model.jacobian(self.x0 + self.v * t, self.v, y, &mut j);
        jac.copy_from_slice(&j.ds_ds);
    }
}

#[test]
fn backward_euler_converges_to_the_ode_solution_at_first_order() {
    // one 1 ms physics step of a stroke at 0.5 m/s from rest, against Rodas4P2 at rtol 1e-10
    let m = TwinTube::paper();
    let p0 = m.params().p0;
    let (x0, v, dt) = (0.02, 0.5, 1e-3);
    let mut exact = vec![];
    let options = SolverOptions::with_rtol(1e-10);
    solve(
        &Ivp {
            system: &Ramp { model: &m, x0, v },
            t0: 0.0,
            y0: &[p0; 3],
            t_end: dt,
            atol: &[1e-10 * p0; 3],
        },
        [dt],
        &options,
        &mut |_, y| {
            exact = y.to_vec();
            Ok(())
        },
    )
    .unwrap();
    let mut stepper = DamperStepper::new(&m, 0).unwrap();
    let errors: Vec<f64> = [4u32, 16, 64, 256]
        .iter()
        .map(|&sub| {
            let mut s = [p0; 3];
            stepper
                .step(
                    &m,
                    &HeldStroke {
                        t: 0.0,
                        x: x0,
                        v,
                        dt,
                        substeps: sub,
                    },
                    &mut s,
                )
                .unwrap();
            (0..3).map(|i| (s[i] - exact[i]).abs()).fold(0.0, f64::max)
        })
        .collect();
    // first order: 4× the substeps, about a quarter of the error once resolved
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
    assert!(errors[3] < errors[2] / 3.0, "{errors:?}");
    assert!(errors[3] < 1e-3 * p0, "{errors:?}");
}

#[test]
fn backward_euler_reports_where_it_fails() {
    let m = TwinTube::paper();
    let mut stepper = DamperStepper::new(&m, 4).unwrap();
    let mut s = [f64::NAN; 3];
    let e = stepper
        .step(
            &m,
            &HeldStroke {
                t: 0.5,
                x: 0.0,
                v: 0.1,
                dt: 1e-3,
                substeps: 1,
            },
            &mut s,
        )
        .unwrap_err();
    assert!(
        matches!(
            e,
            SimError::NonFinite {
                time: 0.5,
                index: 4
            } | SimError::Integrator { time: 0.5, .. }
        ),
        "{e}"
    );
}
