//! Each of the paper's qualitative claims as its own test, on the figures' simulations.

use std::sync::OnceLock;

use damper::OrificeLaw;
use qcar::paper::{Claim, PaperRun, claims, simulate};

fn all() -> &'static [Claim] {
    static CLAIMS: OnceLock<Vec<Claim>> = OnceLock::new();
    CLAIMS.get_or_init(|| {
        claims(
            &simulate(&PaperRun::new(OrificeLaw::default(), 1e-7)).expect("the figures simulate"),
        )
    })
}

fn check(id: &str) {
    let c = all()
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no claim {id}"));
    assert!(
        c.holds,
        "{}: {} — measured: {} (criterion: {})",
        c.id, c.claim, c.measured, c.criterion
    );
}

#[test]
fn peaks_near_mid_stroke() {
    check("peaks_near_mid_stroke");
}

#[test]
fn peak_force_depends_on_omega_a() {
    check("peak_force_depends_on_omega_a");
}

#[test]
fn rebound_about_twice_compression() {
    check("rebound_about_twice_compression");
}

#[test]
fn pc_nearly_harmonic_small_swing() {
    check("pc_nearly_harmonic_small_swing");
}

#[test]
fn pa_pb_kinks_at_pk() {
    check("pa_pb_kinks_at_pk");
}

#[test]
fn fv_loop_narrow() {
    check("fv_loop_narrow");
}

#[test]
fn fv_asymmetric_more_rebound() {
    check("fv_asymmetric_more_rebound");
}

#[test]
fn pk0_progressive() {
    check("pk0_progressive");
}

#[test]
fn pk_positive_inflections() {
    check("pk_positive_inflections");
}

#[test]
fn delta0_reduces_asymmetry() {
    check("delta0_reduces_asymmetry");
}

#[test]
fn delta0_lowers_rebound_peak() {
    check("delta0_lowers_rebound_peak");
}

#[test]
fn delta0_degressive() {
    check("delta0_degressive");
}

#[test]
fn every_claim_has_a_test() {
    let tested = [
        "peaks_near_mid_stroke",
        "peak_force_depends_on_omega_a",
        "rebound_about_twice_compression",
        "pc_nearly_harmonic_small_swing",
        "pa_pb_kinks_at_pk",
        "fv_loop_narrow",
        "fv_asymmetric_more_rebound",
        "pk0_progressive",
        "pk_positive_inflections",
        "delta0_reduces_asymmetry",
        "delta0_lowers_rebound_peak",
        "delta0_degressive",
    ];
    for c in all() {
        assert!(tested.contains(&c.id), "claim {} has no test", c.id);
    }
}
