//! Validation and first timings of the SUNDIALS CVODE peer (`benches/cvode/`) against the Rust
//! solver (diffsol BDF behind `damper::ode::solve`), on the same equations.
//!
//! ```text
//! benches/cvode/build.sh                          # builds $CARGO_TARGET_DIR/cvode/cvode_peer
//! cargo run --release -p qcar-vehicle --example export_road -- scenarios/iso_c_20ms.json road.bin
//! cargo run --release -p qcar-bench --example cvode_peer -- check [--bin B] [--road R]
//! cargo run --release -p qcar-bench --example cvode_peer -- table [--bin B] [--road R] [--repeat N]
//! ```
//! (`benches/cvode/check.sh` does all of it.)
//!
//! `check` runs both at rtol 1e-10 and compares, with the project's own metric code, the rig's
//! peak rebound and compression force and energy per cycle over the last cycle (both orifice
//! laws; tolerance 1e-6 relative) and the quarter car's peak tyre force and Wk-weighted RMS
//! body acceleration on `scenarios/iso_c_20ms.json` (tolerance 1e-5 relative). It fails
//! (exit 1) when they disagree and is skipped (exit 0, with the reason printed) when the CVODE
//! binary or the road file is missing.
//!
//! `table` prints, for rtol 1e-3 … 1e-9, steps, right-hand-side evaluations, median solve
//! time and the error against the tight Rust reference, of CVODE and of diffsol BDF.
//! (`work_precision` is the full study over every method.)
use std::path::PathBuf;

use damper::OrificeLaw;
use damper::ode::Method;

use qcar_bench::*;

/// Tolerance of the tight runs of `check`.
const TIGHT_RTOL: f64 = 1e-10;
/// Required agreement of the rig metrics [–, relative].
const RIG_AGREEMENT: f64 = 1e-6;
/// Required agreement of the quarter-car metrics [–, relative].
const QCAR_AGREEMENT: f64 = 1e-5;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map(String::as_str).unwrap_or("check");
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let bin = PathBuf::from(opt("--bin").unwrap_or_else(|| format!("{target}/cvode/cvode_peer")));
    let road = PathBuf::from(opt("--road").unwrap_or_else(|| format!("{target}/cvode/road.bin")));
    if !bin.exists() {
        println!(
            "CVODE check skipped: no peer binary at {} (build it with benches/cvode/build.sh)",
            bin.display()
        );
        return;
    }
    if !road.exists() {
        println!(
            "CVODE check skipped: no road file at {} (export it with `cargo run --release -p \
             qcar-vehicle --example export_road -- {SCENARIO} {}`)",
            road.display(),
            road.display()
        );
        return;
    }
    let peer = Peer { bin, road };
    let result = match mode {
        "check" => check(&peer),
        "table" => {
            let repeat = opt("--repeat").and_then(|r| r.parse().ok()).unwrap_or(7);
            table(&peer, repeat)
        }
        other => Err(format!("unknown mode `{other}` (check or table)")),
    };
    if let Err(e) = result {
        eprintln!("cvode_peer: {e}");
        std::process::exit(1);
    }
}

/// Largest difference of two series relative to the largest magnitude of the second.
fn series_rel_diff(a: &[(f64, f64)], b: &[(f64, f64)], pick: impl Fn(&(f64, f64)) -> f64) -> f64 {
    let scale = b.iter().map(|x| pick(x).abs()).fold(0.0, f64::max);
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (pick(x) - pick(y)).abs())
        .fold(0.0, f64::max);
    diff / scale
}

// ----------------------------------------------------------------------------------------
// check
// ----------------------------------------------------------------------------------------

fn check(peer: &Peer) -> Result<(), String> {
    let rtol = vec!["--rtol".to_string(), TIGHT_RTOL.to_string()];
    let mut ok = true;
    println!("CVODE peer vs Rust (diffsol BDF), both at rtol {TIGHT_RTOL:e}");
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let settings = rig_settings(TIGHT_RTOL);
        let (rust, rust_samples, _) = rust_rig(law, Method::Bdf, TIGHT_RTOL)?;
        // the metric code of this check reproduces rig::run's summary exactly
        let again = RigMetrics::from_samples(&settings, rust_samples.iter().copied());
        if again.rel_diff(&rust) != [0.0; 3] {
            return Err(format!("rig metric replica differs: {again:?} vs {rust:?}"));
        }
        let run = peer.run("rig", &[law_arg(law), rtol.clone()].concat())?;
        if run.rows.len() != rust_samples.len()
            || run.rows.iter().zip(&rust_samples).any(|(r, s)| r[0] != s.0)
        {
            return Err("rig: the peer's sample times differ from Rust's".into());
        }
        let cv = peer_rig_metrics(&run, &settings)?;
        let d = cv.rel_diff(&rust);
        let pass = d.iter().all(|&x| x <= RIG_AGREEMENT);
        ok &= pass;
        println!(
            "rig, {}: F_max {:.9} vs {:.9} N (rel {:.1e}), F_min {:.9} vs {:.9} N (rel {:.1e}), \
             energy {:.9} vs {:.9} J (rel {:.1e}) -> {}",
            law_name(law),
            cv.force_max,
            rust.force_max,
            d[0],
            cv.force_min,
            rust.force_min,
            d[1],
            cv.energy,
            rust.energy,
            d[2],
            if pass { "ok" } else { "DISAGREE" }
        );
    }
    let sc = scenario()?;
    let law = OrificeLaw::default();
    let (rust, rust_series, _) = rust_qcar(&sc, law, Method::Bdf, TIGHT_RTOL)?;
    let run = peer.run("qcar", &[law_arg(law), rtol].concat())?;
    if run.rows.len() != rust_series.len() {
        return Err(format!(
            "qcar: {} peer samples, {} Rust samples",
            run.rows.len(),
            rust_series.len()
        ));
    }
    let (cv, cv_series) = peer_qcar_metrics(&run, &sc)?;
    let d_tyre = rel(cv.tyre_force_max, rust.tyre_force_max);
    let d_wk = rel(cv.accel_wk_rms, rust.accel_wk_rms);
    let pass = d_tyre <= QCAR_AGREEMENT && d_wk <= QCAR_AGREEMENT;
    ok &= pass;
    println!(
        "qcar ({SCENARIO}, {}): peak tyre force {:.6} vs {:.6} N (rel {:.1e}), Wk RMS body \
         acceleration {:.9} vs {:.9} m/s² (rel {:.1e}) -> {}",
        law_name(law),
        cv.tyre_force_max,
        rust.tyre_force_max,
        d_tyre,
        cv.accel_wk_rms,
        rust.accel_wk_rms,
        d_wk,
        if pass { "ok" } else { "DISAGREE" }
    );
    println!(
        "  also: unweighted RMS rel {:.1e}, dynamic tyre load RMS rel {:.1e}, damper energy rel \
         {:.1e}; whole series: body acceleration {:.1e}, tyre force {:.1e} (max |diff| / max |value|)",
        rel(cv.accel_rms, rust.accel_rms),
        rel(cv.tyre_load_rms_ratio, rust.tyre_load_rms_ratio),
        rel(cv.damper_energy, rust.damper_energy),
        series_rel_diff(&cv_series, &rust_series, |x| x.0),
        series_rel_diff(&cv_series, &rust_series, |x| x.1),
    );
    if ok {
        println!("CVODE peer agrees with the Rust model");
        Ok(())
    } else {
        Err("the CVODE peer and the Rust model disagree".into())
    }
}

// ----------------------------------------------------------------------------------------
// table
// ----------------------------------------------------------------------------------------

const RTOLS: [f64; 7] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];

fn table(peer: &Peer, repeat: usize) -> Result<(), String> {
    println!(
        "| case | rtol | CVODE steps | CVODE rhs | CVODE ms | CVODE err | diffsol steps | \
         diffsol rhs | diffsol ms | diffsol err |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let reps = vec!["--repeat".to_string(), repeat.to_string()];
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let (reference, _, _) = rust_rig(law, Method::Bdf, TIGHT_RTOL)?;
        let err = |m: &RigMetrics| m.rel_diff(&reference).into_iter().fold(0.0, f64::max);
        for rtol in RTOLS {
            let args = [
                law_arg(law),
                vec!["--rtol".into(), rtol.to_string()],
                reps.clone(),
            ];
            let settings = rig_settings(rtol);
            let cv = match peer.run("rig", &args.concat()) {
                Ok(run) => {
                    let m = peer_rig_metrics(&run, &settings)?;
                    format!(
                        "{} | {} | {:.3} | {:.1e}",
                        run.stat("steps"),
                        run.stat("rhs_evals"),
                        run.json["solve_time_median_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
                        err(&m)
                    )
                }
                Err(e) => format!("failed: {e} | | |"),
            };
            let rs = match rust_rig(law, Method::Bdf, rtol) {
                Ok((m, _, stats)) => {
                    let times: Vec<f64> = (0..repeat)
                        .map(|_| time_rust_rig(law, Method::Bdf, rtol).map(|t| t * 1e3))
                        .collect::<Result<_, _>>()?;
                    format!(
                        "{} | {} | {:.3} | {:.1e}",
                        stats.steps,
                        stats.rhs_evals,
                        median(times),
                        err(&m)
                    )
                }
                Err(e) => format!("failed: {e} | | |"),
            };
            println!("| rig, {} | {rtol:.0e} | {cv} | {rs} |", law_name(law));
        }
    }
    let sc = scenario()?;
    let law = OrificeLaw::default();
    let (reference, _, _) = rust_qcar(&sc, law, Method::Bdf, TIGHT_RTOL)?;
    let err = |m: &QcarMetrics| {
        rel(m.tyre_force_max, reference.tyre_force_max)
            .max(rel(m.accel_wk_rms, reference.accel_wk_rms))
    };
    let qrepeat = repeat.div_ceil(2).max(1);
    for rtol in RTOLS {
        let args = [
            law_arg(law),
            vec!["--rtol".into(), rtol.to_string()],
            vec!["--repeat".into(), qrepeat.to_string()],
        ];
        let cv = match peer.run("qcar", &args.concat()) {
            Ok(run) => {
                let (m, _) = peer_qcar_metrics(&run, &sc)?;
                format!(
                    "{} | {} | {:.2} | {:.1e}",
                    run.stat("steps"),
                    run.stat("rhs_evals"),
                    run.json["solve_time_median_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
                    err(&m)
                )
            }
            Err(e) => format!("failed: {e} | | |"),
        };
        let rs = match rust_qcar(&sc, law, Method::Bdf, rtol) {
            Ok((m, _, stats)) => {
                let times: Vec<f64> = (0..qrepeat)
                    .map(|_| time_rust_qcar(&sc, law, Method::Bdf, rtol).map(|t| t * 1e3))
                    .collect::<Result<_, _>>()?;
                format!(
                    "{} | {} | {:.2} | {:.1e}",
                    stats.steps,
                    stats.rhs_evals,
                    median(times),
                    err(&m)
                )
            }
            Err(e) => format!("failed: {e} | | |"),
        };
        println!(
            "| qcar {SCENARIO}, {} | {rtol:.0e} | {cv} | {rs} |",
            law_name(law)
        );
    }
    Ok(())
}
