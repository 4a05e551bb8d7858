//! How far one attempted step of the quarter car is from its floor (issue 29, item 5): the
//! run of a shipped scenario at its own settings, its counts (attempts, right-hand sides,
//! Jacobians, factorisations, solves), and the cost of each of those operations timed alone
//! on the run's own states, so that the counted floor of an attempt (the work the method
//! needs at least: its right-hand sides, its Jacobian, its factorisation and its solves) can
//! be set against what an attempt costs in the whole run (simulation and every metric, as
//! `qcar run --no-mcap` does it). The difference is the rest: the driver and the step-size
//! control, the stage combinations, the error norms, the dense output and the samples and
//! metrics at 1 kHz (EUSAMA: the sample rate of its scenario).
//!
//! The step floor of the run is also printed: `duration / max_step`, the number of steps the
//! step limit (half the passing time of the road's shortest wavelength) alone would need.
//!
//! ```text
//! cargo run --release -p qcar-bench --example step_floor -- scenarios/iso_c_20ms.json
//! cargo run --release -p qcar-bench --example step_floor -- scenarios/eusama.json
//! ```
//!
//! Prints a markdown section. Medians of repeated timings; run from the repository root.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use damper::ode::{DenseLu, Ivp, OdeSystem, solve};
use qcar_bench::median;

/// Rodas4P2 (the default method): six stages, five of them with a right-hand side, `γ`.
const STAGES: u64 = 6;
const GAMMA: f64 = 0.25;

/// Median time [ns] per call of `f` over `items`, `rounds` passes.
fn per_call<T>(items: &[T], rounds: usize, mut f: impl FnMut(&T)) -> f64 {
    let mut times = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let t0 = Instant::now();
        for it in items {
            f(it);
        }
        times.push(t0.elapsed().as_secs_f64() * 1e9 / items.len() as f64);
    }
    median(times)
}

fn main() -> Result<()> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenarios/iso_c_20ms.json".into());
    let s = qcar_core::scenario::load(&qcar_core::Env::default(), Path::new(&path))
        .with_context(|| format!("{path} (run from the repository root)"))?;
    if s.on_course() {
        bail!("{path} runs on the obstacle path: this analysis is of the ODE path");
    }
    let car = vehicle::QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input)?;
    let n = car.dim();
    if n != 7 {
        bail!("{path}: {n} states; this analysis is written for the twin-tube quarter car (7)");
    }

    // the whole run as a user makes it (simulation and metrics), median of 5
    let mut walls = Vec::new();
    let mut stats = None;
    for _ in 0..5 {
        let t0 = Instant::now();
        let m = qcar_core::session::run_scenario(&s, &mut ())?;
        walls.push(t0.elapsed().as_secs_f64());
        stats = Some((m.outcome.steps, m.outcome.rhs_evals));
    }
    let run_s = median(walls);
    let (steps_reported, rhs_reported) = stats.context("no run")?;

    // the same integration, its states recorded at the outputs and its counts
    let y0 = car.initial_state();
    let atol = s.solver.atol_for(&car.state_scales());
    let mut solver = s.solver.clone();
    solver.max_step = car.max_step(solver.max_step);
    let dt = 1.0 / s.sample_rate_hz;
    let samples = (s.duration_s * s.sample_rate_hz).round() as u64 + 1;
    let mut states: Vec<(f64, [f64; 7])> = Vec::with_capacity(samples as usize);
    let st = solve(
        &Ivp {
            system: &car,
            t0: 0.0,
            y0: &y0,
            t_end: s.duration_s,
            atol: &atol,
        },
        (0..samples).map(|k| (k as f64 * dt).min(s.duration_s)),
        &solver,
        &mut |t, y| {
            states.push((t, std::array::from_fn(|i| y[i])));
            Ok(())
        },
    )?;
    let attempts = st.steps + st.rejected_steps;
    // right-hand sides: 5 per attempt in the stages, one with each Jacobian at a step's
    // start (the first step's from the start), the dense-output error check of the steps
    // with an output inside (one each), two at the start (f and the starting step)
    let stage_rhs = (STAGES - 1) * st.lu_factorizations;
    let dense_checks = st.rhs_evals.saturating_sub(stage_rhs + st.jac_evals + 1);
    let solves = STAGES * st.lu_factorizations + dense_checks;

    // each operation alone, on the run's own states
    let h = s.duration_s / st.steps as f64;
    let c = 1.0 / (h * GAMMA);
    let mut dy = [0.0; 7];
    let mut jac = [0.0; 49];
    let mut ft = [0.0; 7];
    let rounds = 15;
    let rhs_ns = per_call(&states, rounds, |(t, y)| {
        car.rhs(*t, y, &mut dy);
        black_box(&dy);
    });
    let rhs_jac_ns = per_call(&states, rounds, |(t, y)| {
        car.rhs_jacobian_and_time_derivative(*t, y, &mut dy, &mut jac, &mut ft);
        black_box(&jac);
    });
    let jacs: Vec<[[f64; 7]; 7]> = states
        .iter()
        .map(|(t, y)| {
            car.jacobian_and_time_derivative(*t, y, &mut jac, &mut ft);
            std::array::from_fn(|i| std::array::from_fn(|j| jac[i * 7 + j]))
        })
        .collect();
    let mut lu = DenseLu::<7>::identity();
    let factor_ns = per_call(&jacs, rounds, |j| {
        let _ = black_box(lu.factor_shifted(j, c));
    });
    let lus: Vec<DenseLu<7>> = jacs
        .iter()
        .filter_map(|j| {
            let mut l = DenseLu::identity();
            l.factor_shifted(j, c).ok().map(|()| l)
        })
        .collect();
    let solve_ns = per_call(&lus, rounds, |l| {
        let mut b = [1.0, -0.5, 0.25, 2.0, 1e3, -2e3, 5e2];
        l.solve(&mut b);
        black_box(&b);
    });
    // the libm calls of the model, alone (per call, on a spread of arguments)
    let args: Vec<f64> = (0..4096).map(|k| 0.1 + f64::from(k) * 7.3e-3).collect();
    let atan_ns = per_call(&args, rounds, |x| {
        black_box(black_box(*x).atan());
    });
    let pow_ns = per_call(&args, rounds, |x| {
        black_box(black_box(*x).powf(0.714_285_714));
    });
    let sqrt_ns = per_call(&args, rounds, |x| {
        black_box(black_box(*x).sqrt());
    });

    let ns = |x: u64, each: f64| x as f64 * each;
    let parts = [
        (
            "right-hand sides in the stages and the dense checks",
            stage_rhs + dense_checks,
            rhs_ns,
        ),
        (
            "right-hand side with the Jacobian at a step's start",
            st.jac_evals,
            rhs_jac_ns,
        ),
        (
            "LU factorisations of W (7 × 7)",
            st.lu_factorizations,
            factor_ns,
        ),
        ("LU solves", solves, solve_ns),
    ];
    let floor_ns: f64 = parts.iter().map(|(_, k, e)| ns(*k, *e)).sum();
    let run_ns = run_s * 1e9;
    let step_floor = (s.duration_s / solver.max_step.unwrap_or(f64::INFINITY)).ceil();

    println!("#### `{path}` ({} s simulated)\n", s.duration_s);
    println!(
        "The whole run (simulation and metrics, no MCAP, one thread): {:.2} ms, median of 5; \
         {} steps and {} rejected attempts ({attempts} attempts; `qcar run` reports {} steps \
         and {} right-hand sides), {:.2} µs per attempt. The step limit alone \
         (`max_step` = {:.2} ms) would need {step_floor:.0} steps: the run takes {:.1}× that.\n",
        run_s * 1e3,
        st.steps,
        st.rejected_steps,
        steps_reported,
        rhs_reported,
        run_ns / attempts as f64 / 1e3,
        solver.max_step.unwrap_or(f64::NAN) * 1e3,
        st.steps as f64 / step_floor,
    );
    println!("| operation | count | each [ns] | per attempt [ns] | share of the run |");
    println!("|---|---|---|---|---|");
    for (name, k, each) in parts {
        println!(
            "| {name} | {k} | {each:.1} | {:.0} | {:.1} % |",
            ns(k, each) / attempts as f64,
            100.0 * ns(k, each) / run_ns
        );
    }
    println!(
        "| **counted floor** | | | **{:.0}** | **{:.1} %** |",
        floor_ns / attempts as f64,
        100.0 * floor_ns / run_ns
    );
    println!(
        "| the rest: driver, step control, stage sums, error norms, dense output, samples \
         and metrics | | | {:.0} | {:.1} % |\n",
        (run_ns - floor_ns) / attempts as f64,
        100.0 * (run_ns - floor_ns) / run_ns
    );
    println!(
        "The operations were timed alone over the run's {} output states ({rounds} passes, \
         median), the factorisation at `1/(γh)` of the run's mean step. The model's libm \
         calls alone: `atan` {atan_ns:.1} ns (eq. (2.9), one per valve term open: at most \
         four per right-hand side), `pow` {pow_ns:.1} ns (the gas law, eq. (2.12), one per \
         right-hand side), `sqrt` {sqrt_ns:.1} ns (eq. (2.5), one per open channel and one per \
         regularised orifice law).\n",
        states.len()
    );
    // issue 29's target: 1000× real time; what one attempt may cost at this step count
    let target_ns = s.duration_s / REAL_TIME_TARGET * 1e9;
    let allowed = target_ns / attempts as f64;
    let floor_per_attempt = floor_ns / attempts as f64;
    println!(
        "**What the factor to {REAL_TIME_TARGET:.0}× real time is spent on.** That target \
         ({:.1} ms for this run) allows {allowed:.0} ns per attempt at this run's \
         {attempts} attempts: {}. The steps are the tolerance's: the run takes {:.1}× the \
         step limit's floor, and at that floor the run's cost per attempt would take \
         {:.2} ms.\n",
        target_ns * 1e-6,
        if allowed < floor_per_attempt {
            format!(
                "{:.1}× below the counted floor of {floor_per_attempt:.0} ns, so no cheaper \
                 step reaches it without fewer steps (the rest, {:.0} ns, is {:.0} % of an \
                 attempt)",
                floor_per_attempt / allowed,
                (run_ns - floor_ns) / attempts as f64,
                100.0 * (run_ns - floor_ns) / run_ns
            )
        } else {
            format!(
                "above the counted floor of {floor_per_attempt:.0} ns: a step without the \
                 rest ({:.0} ns) would reach it",
                (run_ns - floor_ns) / attempts as f64
            )
        },
        st.steps as f64 / step_floor,
        step_floor * run_ns / attempts as f64 * 1e-6,
    );
    Ok(())
}

/// The real-time factor issue 29 asks of the shipped road runs at their defaults [–].
const REAL_TIME_TARGET: f64 = 1000.0;
