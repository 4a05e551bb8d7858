//! The instance's checks: the state machine's refusals, the parameters, the step, the snapshot.

use super::*;
use crate::spec::FmuDamper;

fn twin_tube() -> FmuSpec {
    FmuSpec {
        guid: "{test}".into(),
        model_name: "paper".into(),
        damper: FmuDamper::TwinTube {
            params: damper::TwinTubeParams::paper(),
            orifice_law: damper::OrificeLaw::default(),
        },
        rtol: 1e-6,
    }
}

fn stepping(spec: FmuSpec) -> Instance {
    let mut i = Instance::new(spec);
    i.setup_experiment(None, 0.0).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    i
}

#[test]
fn calls_out_of_order_are_refused_and_change_nothing() {
    let mut i = Instance::new(twin_tube());
    assert!(matches!(i.do_step(0.0, 1e-3), Err(FmuError::Usage(_))));
    assert!(i.get_real(VR_F).is_err(), "no force before initialisation");
    assert!(i.exit_initialization().is_err());
    let mut i = stepping(twin_tube());
    // a parameter is fixed once initialised; an output is never set
    let a1 = VR_PARAM0 + 1;
    assert!(i.set_real(a1, 4e-4).is_err());
    assert!(i.set_real(VR_F, 1.0).is_err());
    assert!(i.set_real(999, 1.0).is_err());
    // the steps must follow each other
    assert!(i.do_step(0.5, 1e-3).is_err());
    assert!(i.do_step(0.0, 0.0).is_err());
    assert!(i.do_step(0.0, f64::NAN).is_err());
    assert_eq!(i.phase(), Phase::StepMode);
    i.do_step(0.0, 1e-3).unwrap();
    assert_eq!(i.time(), 1e-3);
}

#[test]
fn each_refusal_is_its_kind_and_a_refused_call_changes_nothing() {
    use Misuse as M;
    let usage = |r: Result<(), FmuError>| match r {
        Err(FmuError::Usage(m)) => m,
        other => panic!("expected a refusal, got {other:?}"),
    };
    let mut i = Instance::new(twin_tube());
    assert!(matches!(
        usage(i.get_real(999).map(drop)),
        M::UnknownReference {
            kind: "Real",
            vr: 999
        }
    ));
    assert!(matches!(
        usage(i.get_real(VR_F).map(drop)),
        M::OutputNotYetKnown { name } if name == "F"
    ));
    assert!(matches!(
        usage(i.setup_experiment(None, f64::NAN)),
        M::Argument { what, value, .. } if what == "startTime" && value.is_nan()
    ));
    assert!(matches!(
        usage(i.setup_experiment(Some(0.5), 0.0)),
        M::Tolerance(e) if e.field == "rtol"
    ));
    assert!(matches!(usage(i.terminate()), M::WrongPhase(_)));
    assert!(matches!(
        usage(i.set_real(VR_F, 1.0)),
        M::NotSettable { name, .. } if name == "F"
    ));
    assert_eq!(i.phase(), Phase::Instantiated);
    let mut i = stepping(twin_tube());
    assert!(matches!(
        usage(i.set_real(VR_X, 0.3)),
        M::StrokeBeyondLimit { x: 0.3, .. }
    ));
    assert!(matches!(
        usage(i.set_input_derivative(VR_V, 0, 1.0)),
        M::DerivativeOrder { order: 0, .. }
    ));
    assert!(matches!(
        usage(i.set_input_derivative(VR_F, 1, 1.0)),
        M::NoInputDerivative { name } if name == "F"
    ));
    assert!(matches!(
        usage(i.do_step(0.5, 1e-3)),
        M::NotContinuous { t: 0.5, at: 0.0 }
    ));
    // a snapshot of another damper, and one with the stroke out of the cylinder
    let good = i.snapshot();
    let mut linear = stepping(FmuSpec {
        damper: FmuDamper::Linear { c_n_s_m: 1e3 },
        ..twin_tube()
    });
    assert!(matches!(usage(linear.restore(&good)), M::ForeignState));
    let mut bytes = good.to_bytes();
    bytes[9..17].copy_from_slice(&0.5f64.to_le_bytes());
    let out = Snapshot::from_bytes(&bytes, 3).expect("a well-formed snapshot");
    assert!(matches!(
        usage(i.restore(&out)),
        M::ImpossibleState { x: 0.5, .. }
    ));
    // none of these moved the instance: it steps on from where it was
    assert_eq!(i.phase(), Phase::StepMode);
    i.do_step(0.0, 1e-3).unwrap();
    // a stroke that leaves the cylinder during the step fails the step, with its numbers
    i.set_real(VR_X, 0.19).unwrap();
    i.set_real(VR_V, 100.0).unwrap();
    match i.do_step(1e-3, 1e-3) {
        Err(FmuError::Step(StepFailure::StrokeLeaves { reach, limit, .. })) => {
            assert!(reach > limit, "{reach} {limit}")
        }
        other => panic!("expected the stroke to leave the cylinder, got {other:?}"),
    }
}

#[test]
fn a_parameter_the_damper_refuses_is_named_at_initialisation() {
    let mut i = Instance::new(twin_tube());
    i.set_real(VR_PARAM0 + 2, 1e-4).unwrap(); // a2 < a1
    i.enter_initialization().unwrap();
    let e = i.exit_initialization().unwrap_err().to_string();
    assert!(e.contains("`a2`"), "{e}");
    assert!(e.contains("a2 > a1"), "{e}");
    let mut i = Instance::new(twin_tube());
    i.set_real(VR_RTOL, 0.5).unwrap();
    i.enter_initialization().unwrap();
    assert!(
        i.exit_initialization()
            .unwrap_err()
            .to_string()
            .contains("rtol")
    );
}

#[test]
fn a_stroke_beyond_the_cylinder_is_an_error_not_a_crash() {
    let mut i = stepping(twin_tube());
    let e = i.set_real(VR_X, 0.3).unwrap_err().to_string();
    assert!(e.contains("stroke limit"), "{e}");
    // moving out during the step
    i.set_real(VR_X, 0.19).unwrap();
    i.set_real(VR_V, 100.0).unwrap();
    let e = i.do_step(0.0, 1e-3).unwrap_err();
    assert!(matches!(e, FmuError::Step(_)), "{e}");
}

#[test]
fn the_damper_at_rest_gives_no_force_and_the_chamber_pressures_are_p0() {
    let mut i = stepping(twin_tube());
    for k in 0..10 {
        i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(i.get_real(VR_F).unwrap(), 0.0);
    for vr in VR_P {
        assert_eq!(i.get_real(vr).unwrap(), 6.0e5);
    }
    assert!(!i.get_boolean(VR_CAVITATION).unwrap());
}

#[test]
fn a_linear_damper_gives_c_v_and_dissipates() {
    let spec = FmuSpec {
        damper: FmuDamper::Linear { c_n_s_m: 1500.0 },
        ..twin_tube()
    };
    let mut i = stepping(spec);
    i.set_real(VR_V, -0.4).unwrap();
    assert_eq!(i.get_real(VR_F).unwrap(), -600.0);
    assert_eq!(i.get_real(VR_POWER).unwrap(), 240.0);
    assert!(i.get_boolean(VR_CAVITATION).is_err(), "no pressures");
}

#[test]
fn unset_constant_areas_follow_delta0_and_set_ones_stay() {
    // a_const_ab follows δ0 · a_max_ba unless the host sets it
    let mut i = Instance::new(twin_tube());
    let delta0 = VR_PARAM0 + 11;
    i.set_real(delta0, 0.2).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let names: Vec<&str> = i.spec.damper.parameters().iter().map(|p| p.0).collect();
    assert_eq!(names[11], "delta0");
    let moved = i
        .model
        .as_ref()
        .unwrap()
        .force(0.0, 0.0, &[6.1e5, 6.0e5, 6.0e5]);
    let mut j = Instance::new(twin_tube());
    j.set_real(delta0, 0.2).unwrap();
    j.set_real(VR_PARAM0 + 7, 0.1 * 2.04e-5).unwrap(); // a_const_ab as the paper's
    j.enter_initialization().unwrap();
    j.exit_initialization().unwrap();
    // the force depends on the pressures only: the same here, the flows differ
    let kept = j
        .model
        .as_ref()
        .unwrap()
        .force(0.0, 0.0, &[6.1e5, 6.0e5, 6.0e5]);
    assert_eq!(moved, kept);
    let mut d1 = [0.0; 3];
    let mut d2 = [0.0; 3];
    let s = [6.1e5, 6.0e5, 6.0e5];
    i.model.as_ref().unwrap().derivatives(0.0, 0.0, &s, &mut d1);
    j.model.as_ref().unwrap().derivatives(0.0, 0.0, &s, &mut d2);
    assert!(
        d1[0] != d2[0],
        "a_const_ab followed delta0 in one, not the other"
    );
}

#[test]
fn outputs_are_known_in_initialisation_mode_from_the_parameters_there() {
    let mut i = Instance::new(twin_tube());
    assert!(i.get_real(VR_F).is_err(), "not before initialisation mode");
    i.enter_initialization().unwrap();
    assert_eq!(i.get_real(VR_F).unwrap(), 0.0);
    assert_eq!(i.get_real(VR_P[0]).unwrap(), 6.0e5);
    i.set_real(VR_PARAM0 + 18, 3.0e5).unwrap(); // p0
    assert_eq!(i.get_real(VR_P_MIN).unwrap(), 3.0e5);
    assert!(!i.get_boolean(VR_CAVITATION).unwrap());
    i.set_real(VR_PARAM0 + 1, -1.0).unwrap(); // a1 < 0: the outputs say why
    assert!(i.get_real(VR_F).unwrap_err().to_string().contains("`a1`"));
}

#[test]
fn a_hosts_tolerance_tightens_rtol_but_never_loosens_it() {
    for (host, want) in [(Some(1e-3), 1e-6), (Some(1e-8), 1e-8), (None, 1e-6)] {
        let mut i = Instance::new(twin_tube());
        i.setup_experiment(host, 0.0).unwrap();
        i.enter_initialization().unwrap();
        i.exit_initialization().unwrap();
        assert_eq!(i.get_real(VR_RTOL).unwrap(), want, "{host:?}");
    }
    let mut i = Instance::new(twin_tube());
    i.set_real(VR_RTOL, 0.1).unwrap();
    i.enter_initialization().unwrap();
    let e = i.exit_initialization().unwrap_err().to_string();
    assert!(
        e.contains("rtol") && e.contains("from 1e-14 to below 0.1"),
        "{e}"
    );
}

#[test]
fn constant_areas_written_back_at_their_start_values_still_follow_delta0() {
    // the paper's damper: no explicit constant area, so a_const_ab = δ0 · a_max_ba
    let mut i = Instance::new(twin_tube());
    let names = damper::CANONICAL_NAMES;
    let starts: Vec<f64> = (0..names.len())
        .map(|k| i.get_real(VR_PARAM0 + k as u32).unwrap())
        .collect();
    // a host that writes every parameter back, delta0 changed
    for (k, v) in starts.iter().enumerate() {
        let v = if names[k] == "delta0" { 0.3 } else { *v };
        i.set_real(VR_PARAM0 + k as u32, v).unwrap();
    }
    let ab = VR_PARAM0 + 7;
    assert_eq!(names[7], "a_const_ab");
    assert_eq!(
        i.get_real(ab).unwrap(),
        0.3 * 2.04e-5,
        "follows the new delta0"
    );
    // a value of the host's own stays
    i.set_real(ab, 1e-6).unwrap();
    i.set_real(VR_PARAM0 + 11, 0.2).unwrap();
    assert_eq!(i.get_real(ab).unwrap(), 1e-6);
}

#[test]
fn cavitation_is_reported_once_on_entry_and_a_bad_state_is_not_restored() {
    let mut i = stepping(twin_tube());
    let good = i.snapshot();
    i.set_real(VR_V, -10.0).unwrap(); // a hard compression: chamber A drops
    i.set_input_derivative(VR_V, 1, 0.0).unwrap();
    i.do_step(0.0, 1e-3).unwrap();
    assert!(i.get_boolean(VR_CAVITATION).unwrap());
    assert!(i.entered_cavitation().is_some());
    i.set_input_derivative(VR_V, 1, 0.0).unwrap();
    i.do_step(1e-3, 1e-4).unwrap();
    assert!(
        i.entered_cavitation().is_none(),
        "told once, not at every step"
    );
    let mut bad = good.clone();
    bad.states[0] = f64::NAN;
    assert!(i.restore(&bad).is_err());
    i.restore(&good).unwrap();
}

#[test]
fn a_stroke_that_leaves_the_cylinder_inside_a_step_is_refused_by_its_reach() {
    let mut i = stepping(twin_tube());
    i.set_real(VR_X, 0.18).unwrap();
    i.set_real(VR_V, 4.0).unwrap();
    i.set_input_derivative(VR_V, 1, -400.0).unwrap();
    // x(τ) = 0.18 + 4 τ − 200 τ²: 0.2 m at τ = 10 ms, back to 0.18 m at 20 ms
    let e = i.do_step(0.0, 0.02).unwrap_err().to_string();
    assert!(
        e.contains("reaches 0.2") && e.contains("stroke limit"),
        "{e}"
    );
}

#[test]
fn a_snapshot_restores_the_step_bit_for_bit_and_survives_bytes() {
    let mut i = stepping(twin_tube());
    i.set_real(VR_V, 0.3).unwrap();
    i.do_step(0.0, 1e-3).unwrap();
    let snap = i.snapshot();
    i.do_step(1e-3, 1e-3).unwrap();
    let f = i.get_real(VR_F).unwrap();
    i.restore(&snap).unwrap();
    i.do_step(1e-3, 1e-3).unwrap();
    assert_eq!(i.get_real(VR_F).unwrap(), f);
    let bytes = snap.to_bytes();
    let back = Snapshot::from_bytes(&bytes, 3).unwrap();
    assert_eq!(back, snap);
    assert!(Snapshot::from_bytes(&bytes, 2).is_none());
    assert!(Snapshot::from_bytes(&bytes[1..], 3).is_none());
}
