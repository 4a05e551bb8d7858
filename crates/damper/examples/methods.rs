//! The measurement behind the choice of integrator: every method of the adapter on the
//! paper's rig case (a = 5 cm, f = 2 Hz, 4 cycles, 2000 samples per cycle), both orifice
//! laws, several tolerances: accepted and rejected steps, right-hand-side evaluations, LU
//! factorisations, error of the peak forces against a tight reference (BDF at rtol 1e-11),
//! and two median wall times of 15 runs: the whole rig run (`rig::run`, whose per-sample
//! force, flows, openings, oil mass and summary are part of it) and the solve alone (the
//! same equations and output times through `rig::integrate_sampled` with an empty sink).
//!
//! `cargo run --release -p qcar-damper --example methods` (all methods);
//! `... --example methods -- Rodas4 Bdf` (only these).
use std::time::Instant;

use damper::ode::Method;
use damper::rig::{RigSettings, RigSummary, integrate_sampled, run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

fn settings(method: Method, rtol: f64) -> RigSettings {
    let mut s = RigSettings::sine(0.05, 2.0, 4);
    s.solver.rtol = rtol;
    s.solver.method = method;
    s.solver.max_steps = 2_000_000;
    s
}

fn rig(model: &TwinTube, method: Method, rtol: f64) -> Result<RigSummary, damper::SimError> {
    run(model, &settings(method, rtol), |_| {})
}

/// The solve alone: the rig's own system, tolerances and output times
/// (`rig::integrate_sampled`), empty sink.
fn solve_only(model: &TwinTube, s: &RigSettings) {
    integrate_sampled(model, s, |_t, y| {
        std::hint::black_box(y);
    })
    .expect("solves");
}

fn median_ms(mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    let only: Vec<String> = std::env::args().skip(1).collect();
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| only.is_empty() || only.iter().any(|o| *o == format!("{m:?}")))
        .collect();
    println!(
        "| law | method | rtol | steps | rejected | rhs evals | LU | peak-force error [N] | \
         rig run [ms] | solve only [ms] | µs per step |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let model = TwinTube::new(TwinTubeParams::paper(), law).expect("paper parameters");
        let reference = rig(&model, Method::Bdf, 1e-11).expect("reference run");
        let law_name = match law {
            OrificeLaw::Exact => "exact".to_string(),
            OrificeLaw::Regularized { dp_t } => format!("regularized {dp_t} Pa"),
        };
        for &method in &methods {
            for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
                let Ok(first) = rig(&model, method, rtol) else {
                    println!("| {law_name} | {method:?} | {rtol:e} | failed | | | | | | | |");
                    continue;
                };
                let err = (first.force_max - reference.force_max)
                    .abs()
                    .max((first.force_min - reference.force_min).abs());
                let t_rig = median_ms(|| {
                    std::hint::black_box(rig(&model, method, rtol).ok());
                });
                let s = settings(method, rtol);
                let t_solve = median_ms(|| solve_only(&model, &s));
                let st = first.stats;
                println!(
                    "| {law_name} | {method:?} | {rtol:e} | {} | {} | {} | {} | {err:.2e} | \
                     {t_rig:.2} | {t_solve:.3} | {:.2} |",
                    st.steps,
                    st.rejected_steps,
                    st.rhs_evals,
                    st.lu_factorizations,
                    t_solve * 1e3 / (st.steps + st.rejected_steps) as f64,
                );
            }
        }
    }
}
