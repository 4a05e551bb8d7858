//! The runs the performance targets are about, repeated in one process so that a
//! profiler (`benches/profile.sh`, perf) sees them and not the process start:
//!
//! - `iso N`: `qcar run scenarios/iso_c_20ms.json --no-mcap` as `run_scenario` does it
//!   (simulation and every metric, no sink), N times, at the scenario's own settings;
//! - `eusama N`: `qcar run scenarios/eusama.json --no-mcap`, the EUSAMA plate's 20 s sweep
//!   with its rating and phase, N times;
//! - `kerb N`: `qcar run scenarios/kerb_strike.json --no-mcap`, the rapier obstacle path
//!   (the wheel as a rigid body meeting the kerb, the damper sub-stepped), N times;
//! - `rig RTOL N`: `qcar rig --amplitude 0.05 --frequency 2 --rtol RTOL` as `rig::run` does
//!   it (the integration, each output's stroke, force and states, the summary), N times.
//!
//! ```text
//! cargo run --release -p qcar-bench --example user_runs -- iso 30
//! cargo run --release -p qcar-bench --example user_runs -- eusama 20
//! cargo run --release -p qcar-bench --example user_runs -- kerb 10
//! cargo run --release -p qcar-bench --example user_runs -- rig 1e-4 400
//! ```
//!
//! Prints the median wall time of one run [ms]. Run from the repository root.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use damper::rig::{RigSettings, run as rig_run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};
use qcar_bench::median;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count = |s: Option<&String>| -> Result<usize> {
        Ok(s.context("the number of runs")?.parse::<usize>()?.max(1))
    };
    let mut walls = Vec::new();
    match args.first().map(String::as_str) {
        Some(which @ ("iso" | "eusama" | "kerb")) => {
            let path = Path::new(match which {
                "iso" => "scenarios/iso_c_20ms.json",
                "eusama" => "scenarios/eusama.json",
                _ => "scenarios/kerb_strike.json",
            });
            let s = qcar_core::scenario::load(&qcar_core::Env::default(), path)
                .with_context(|| format!("{} (run from the repository root)", path.display()))?;
            for _ in 0..count(args.get(1))? {
                let t0 = Instant::now();
                std::hint::black_box(qcar_core::session::run_scenario(&s, &mut ())?);
                walls.push(t0.elapsed().as_secs_f64());
            }
        }
        Some("rig") => {
            let rtol: f64 = args.get(1).context("the rtol")?.parse()?;
            let model = TwinTube::new(TwinTubeParams::paper(), OrificeLaw::default())?;
            let mut s = RigSettings::sine(0.05, 2.0, 4);
            s.solver.rtol = rtol;
            for _ in 0..count(args.get(2))? {
                let t0 = Instant::now();
                std::hint::black_box(rig_run(&model, &s, |_| {})?);
                walls.push(t0.elapsed().as_secs_f64());
            }
        }
        _ => bail!(
            "usage: user_runs iso N | user_runs eusama N | user_runs kerb N | user_runs rig RTOL N"
        ),
    }
    println!(
        "median {:.3} ms over {} runs",
        median(walls.clone()) * 1e3,
        walls.len()
    );
    Ok(())
}
