//! Speed of the 7-state quarter car (the paper's twin-tube damper) on 10 s of an ISO 8608
//! class C road at 20 m/s, 1 kHz samples, with the comfort and road-holding metrics, for
//! each implicit method: steps, right-hand sides, the median wall time of 15 runs and the
//! real-time factor. The performance target is ≥ 5000× real time (2 ms per run).
//!
//! `cargo run --release -p qcar-bench --example road_speed`
use std::time::Instant;

use damper::TwinTube;
use damper::ode::{Method, SolverOptions, SolverStats};
use qcar_core::metrics::comfort::ComfortAccumulator;
use qcar_core::metrics::road_holding::RoadHoldingAccumulator;
use vehicle::{Input, Iso8608Class, Iso8608Road, Iso8608Spec, Preset, QuarterCar, SimSettings};

fn main() {
    let p = Preset::Mathworks.params();
    let damper = TwinTube::paper();
    let (speed, duration, rate) = (20.0, 10.0, 1000.0);
    let iso = Iso8608Road::new(&Iso8608Spec::new(Iso8608Class::C, speed * duration + 20.0))
        .expect("ISO road");
    let input = Input::Road {
        road: std::sync::Arc::new(iso),
        speed_m_s: speed,
        start_m: 0.0,
    };
    let car = QuarterCar::new(p.clone(), &damper, &input).expect("quarter car");
    let load = p.static_wheel_load();
    println!(
        "| method | rtol | steps | rejected | rhs evals | Jacobians | body acc RMS [m/s²] | \
         median time [ms] | × real time |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for method in [
        Method::Rodas4P2,
        Method::Rodas4,
        Method::Rodas5P,
        Method::Bdf,
    ] {
        for rtol in [3e-2, 1e-4, 1e-6] {
            let settings = SimSettings {
                duration_s: duration,
                sample_rate_hz: rate,
                solver: SolverOptions {
                    rtol,
                    method,
                    ..SolverOptions::default()
                },
            };
            let run = || -> (SolverStats, f64) {
                let mut comfort = ComfortAccumulator::new(rate).expect("rate");
                let mut holding = RoadHoldingAccumulator::new(rate, load);
                let st = vehicle::simulate(&car, &settings, &mut (&mut comfort, &mut holding))
                    .expect("runs");
                std::hint::black_box(holding.finish());
                (st, comfort.finish().accel_rms_m_s2)
            };
            let (st, rms) = run();
            let mut times: Vec<f64> = (0..15)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(run());
                    t.elapsed().as_secs_f64()
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let t = times[times.len() / 2];
            println!(
                "| {method:?} | {rtol:e} | {} | {} | {} | {} | {rms:.5} | {:.2} | {:.0} |",
                st.steps,
                st.rejected_steps,
                st.rhs_evals,
                st.jac_evals,
                t * 1e3,
                duration / t
            );
        }
    }
}
