//! The measurement behind the choice of integrator: every method of the adapter on the
//! paper's rig case (a = 5 cm, f = 2 Hz, 4 cycles, 2000 samples per cycle), both orifice
//! laws, several tolerances: steps, right-hand-side evaluations, error of the peak forces
//! against a tight reference, and the median wall time of 15 runs.
//!
//! `cargo run --release -p qcar-damper --example methods`
use std::time::Instant;

use damper::integrator::Method;
use damper::rig::{RigSettings, RigSummary, run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

fn solve(law: OrificeLaw, method: Method, rtol: f64) -> Result<RigSummary, damper::SimError> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).expect("paper parameters");
    let mut s = RigSettings::sine(0.05, 2.0, 4);
    s.solver.rtol = rtol;
    s.solver.method = method;
    s.solver.max_steps = 2_000_000;
    run(&model, &s, |_| {})
}

fn main() {
    println!(
        "| law | method | rtol | steps | rhs evals | LU | peak-force error [N] | median time [ms] |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let reference = solve(law, Method::Bdf, 1e-11).expect("reference run");
        for method in Method::ALL {
            for rtol in [1e-4, 1e-6, 1e-8] {
                let Ok(first) = solve(law, method, rtol) else {
                    println!("| {law:?} | {method:?} | {rtol:e} | failed | | | | |");
                    continue;
                };
                let err = (first.force_max - reference.force_max)
                    .abs()
                    .max((first.force_min - reference.force_min).abs());
                let mut times: Vec<f64> = (0..15)
                    .map(|_| {
                        let t = Instant::now();
                        std::hint::black_box(solve(law, method, rtol).ok());
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .collect();
                times.sort_by(f64::total_cmp);
                let law_name = match law {
                    OrificeLaw::Exact => "exact".to_string(),
                    OrificeLaw::Regularized { dp_t } => format!("regularized {dp_t} Pa"),
                };
                println!(
                    "| {law_name} | {method:?} | {rtol:e} | {} | {} | {} | {err:.2e} | {:.2} |",
                    first.stats.steps,
                    first.stats.rhs_evals,
                    first.stats.lu_factorizations,
                    times[times.len() / 2]
                );
            }
        }
    }
}
