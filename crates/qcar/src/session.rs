//! `qcar run FILE`: simulate a scenario, accumulate the metrics from the sample stream, print
//! them as a table or one JSON object, and write them to the output folder.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;
use vehicle::{QuarterCar, SimSettings, simulate, simulate_without_diagnostics};

use crate::mcap_sink::{Compression, McapSetup, McapSink};
use crate::metrics::comfort::{Comfort, ComfortAccumulator, comfort_reaction};
use crate::metrics::eusama::{Eusama, EusamaAccumulator};
use crate::metrics::road_holding::{RoadHolding, RoadHoldingAccumulator};
use crate::output;
use crate::scenario::{self, Scenario};

/// Arguments of `qcar run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scenario file (JSON)
    pub file: PathBuf,
    /// Output folder for metrics.json (default `out/<scenario name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table
    #[arg(long)]
    pub json: bool,
    /// MCAP log of the run for Foxglove and rerun (default `<out>/<scenario name>.mcap`)
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Do not write the MCAP log
    #[arg(long, conflicts_with = "mcap")]
    pub no_mcap: bool,
    /// Chunk compression of the MCAP log (docs/viewing.md: zstd 2.4× smaller than none, LZ4
    /// 1.7×; none is the fastest)
    #[arg(long, value_enum, default_value_t = Compression::default(), value_name = "CODEC")]
    pub mcap_compression: Compression,
}

/// The metrics of one run (stable keys, units in the names).
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Comfort of the body acceleration (ISO 2631-1).
    #[serde(flatten)]
    pub comfort: Comfort,
    /// ISO 2631-1 comfort reaction for the weighted RMS.
    pub comfort_reaction: &'static str,
    /// Road holding, packaging, damper.
    #[serde(flatten)]
    pub road_holding: RoadHolding,
    /// The EUSAMA result (runs on the test plate only).
    #[serde(flatten)]
    pub eusama: Option<Eusama>,
    /// The obstacle path's result (obstacle courses only).
    #[serde(flatten)]
    pub obstacle: Option<ObstacleMetrics>,
    /// A cavitation warning when a chamber pressure fell near zero absolute.
    pub warning: Option<String>,
    /// Integrator steps.
    pub steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Wall time of the simulation and metrics [s].
    pub wall_s: f64,
    /// The run was stopped by Ctrl-C: the metrics cover `duration_s`, the part simulated.
    pub interrupted: bool,
}

/// What the obstacle path adds to the metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObstacleMetrics {
    /// Most negative longitudinal force of the tyre on the hub [N] (≤ 0: the largest force
    /// opposing the motion, the kerb-strike load the hub and its bearings see).
    pub hub_force_x_min_n: f64,
    /// Most road colliders touching the wheel at once (2 at a kerb: ground and edge).
    pub contacts_max: usize,
    /// Physics step of the co-simulation [s].
    pub physics_step_s: f64,
}

/// Set by Ctrl-C (SIGINT, SIGTERM): running simulations stop at their next sample.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The message a simulation stops with when interrupted.
const INTERRUPT_MSG: &str = "interrupted by Ctrl-C";

/// Installs the Ctrl-C handler of the command line: the first Ctrl-C (or SIGTERM) asks
/// running simulations to stop at their next sample, so that logs are finished cleanly and
/// marked interrupted; a second one exits at once.
pub fn install_interrupt_handler() {
    let result = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            eprintln!("second interrupt: exiting without finishing the outputs");
            std::process::exit(130);
        }
        eprintln!("interrupt: finishing the outputs (press Ctrl-C again to exit at once)");
    });
    if let Err(e) = result {
        eprintln!("warning: cannot install the Ctrl-C handler ({e}); Ctrl-C will kill the run");
    }
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// Cavitation threshold for the warning [Pa, absolute].
const CAVITATION_PA: f64 = 1.0e4;

/// Simulates `s` and computes its metrics.
pub fn run_scenario(s: &Scenario) -> Result<Metrics> {
    run_scenario_with(s, None)
}

/// Simulates `s`, computes its metrics and feeds every sample to `mcap` (if any).
pub fn run_scenario_with(s: &Scenario, mut mcap: Option<&mut McapSink>) -> Result<Metrics> {
    let start = Instant::now();
    let mut comfort = ComfortAccumulator::new(s.sample_rate_hz).map_err(anyhow::Error::msg)?;
    let mut holding = RoadHoldingAccumulator::new(s.sample_rate_hz, s.vehicle.static_wheel_load());
    let pressures =
        s.damper.state_names().iter().all(|n| n.ends_with("_pa")) && s.damper.n_states() > 0;
    let plate = match &s.input {
        vehicle::Input::Plate(p) => Some(p),
        vehicle::Input::Road { .. } => None,
    };
    let mut eusama = plate.map(|p| EusamaAccumulator::new(&s.vehicle, p));
    let mut t_reached = 0.0;
    // the damper's diagnostics (flows, valve openings) go only to the log
    let diagnostics = mcap.is_some();
    let on_sample = |sample: &vehicle::Sample| {
        if interrupted() {
            return Err(INTERRUPT_MSG.to_string());
        }
        t_reached = sample.t;
        comfort.push(sample.body_a_m_s2);
        holding.push(sample, pressures);
        if let Some(e) = eusama.as_mut() {
            e.push(sample.t, sample.tyre_force_n);
        }
        match mcap.as_mut() {
            Some(m) => m.push(sample).map_err(|e| format!("{e:#}")),
            None => Ok(()),
        }
    };
    let (result, obstacle) = drive(s, diagnostics, on_sample)?;
    let (stats, interrupted, duration_s) = match result {
        Ok(stats) => (stats, false, s.duration_s),
        Err(_) if interrupted() => (Default::default(), true, t_reached),
        Err(e) => return Err(e),
    };
    let eusama = eusama.map(|e| e.finish());
    let comfort = comfort.finish();
    let road_holding = holding.finish();
    let warning = road_holding
        .pressure_min_pa
        .filter(|p| *p < CAVITATION_PA)
        .map(|p| {
            format!(
                "a damper chamber pressure fell to {p:.0} Pa absolute: the oil would cavitate, \
                 which the model does not include"
            )
        });
    Ok(Metrics {
        scenario: s.resolved.name.clone(),
        duration_s,
        comfort_reaction: comfort_reaction(comfort.accel_wk_rms_m_s2),
        comfort,
        road_holding,
        eusama,
        obstacle,
        warning,
        steps: stats.steps,
        rhs_evals: stats.rhs_evals,
        wall_s: start.elapsed().as_secs_f64(),
        interrupted,
    })
}

/// Runs the simulation of `s` on its path — the ODE quarter car on a road or the plate, or
/// the rapier obstacle path on a course — feeding every sample to `on_sample`, with the
/// damper's diagnostics if `diagnostics` (the ODE path; the obstacle path always has them).
/// The outer error is a setup error; the inner one the run's (possibly an interruption).
#[allow(clippy::type_complexity)]
fn drive(
    s: &Scenario,
    diagnostics: bool,
    on_sample: impl FnMut(&vehicle::Sample) -> Result<(), String>,
) -> Result<(
    Result<damper::integrator::SolverStats>,
    Option<ObstacleMetrics>,
)> {
    #[cfg(feature = "rapier")]
    if let Some(c) = &s.course {
        let mut on_sample = on_sample;
        let mut fx_min = 0.0_f64;
        let r = vehicle::obstacle::simulate_obstacles(
            &s.vehicle,
            s.damper.as_ref(),
            &c.course,
            c.speed_m_s,
            &c.settings,
            |sample, fx| {
                fx_min = fx_min.min(fx);
                on_sample(sample)
            },
        );
        return Ok(match r {
            Ok(st) => (
                Ok(damper::integrator::SolverStats {
                    steps: st.steps,
                    rhs_evals: st.newton_iterations,
                    ..Default::default()
                }),
                Some(ObstacleMetrics {
                    hub_force_x_min_n: fx_min,
                    contacts_max: st.max_contacts,
                    physics_step_s: c.settings.step_s,
                }),
            ),
            Err(e) => (Err(e.into()), None),
        });
    }
    let car = QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input)?;
    let settings = SimSettings {
        duration_s: s.duration_s,
        sample_rate_hz: s.sample_rate_hz,
        solver: s.solver.clone(),
    };
    Ok((
        if diagnostics {
            simulate(&car, &settings, on_sample)
        } else {
            simulate_without_diagnostics(&car, &settings, on_sample)
        }
        .map_err(Into::into),
        None,
    ))
}

/// Runs `qcar run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let s = scenario::load(&args.file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&s.resolved.name));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    let mcap_path = (!args.no_mcap).then(|| {
        (args.mcap.clone()).unwrap_or_else(|| out.join(format!("{}.mcap", s.resolved.name)))
    });
    let mut mcap = match &mcap_path {
        Some(p) => Some(McapSink::create(
            p,
            McapSetup {
                compression: args.mcap_compression,
                ..McapSetup::from_scenario(&s)?
            },
        )?),
        None => None,
    };
    let m = run_scenario_with(&s, mcap.as_mut())
        .with_context(|| format!("scenario {}", args.file.display()))?;
    if let Some(sink) = mcap {
        sink.finish(&m, !m.interrupted)?;
    }
    output::write_json(&out.join("metrics.json"), &m)?;
    output::write_json(&out.join("scenario.resolved.json"), &s.resolved)?;
    if let Some(e) = &m.eusama {
        crate::metrics::eusama::write_curve(&out, e)?;
    }
    if m.interrupted {
        anyhow::bail!(
            "interrupted by Ctrl-C at t = {:.3} s of {} s; metrics.json{} cover the part \
             simulated and are marked interrupted",
            m.duration_s,
            s.duration_s,
            match &mcap_path {
                Some(p) => format!(" and {}", p.display()),
                None => String::new(),
            }
        );
    }
    if args.json {
        println!("{}", serde_json::to_string(&m)?);
        return Ok(());
    }
    let c = &m.comfort;
    let r = &m.road_holding;
    println!("scenario {} ({} s simulated)", m.scenario, m.duration_s);
    println!("  comfort (ISO 2631-1, body)");
    println!("    accel RMS               {:10.4} m/s²", c.accel_rms_m_s2);
    println!(
        "    accel RMS, Wk-weighted  {:10.4} m/s²  ({})",
        c.accel_wk_rms_m_s2, m.comfort_reaction
    );
    println!(
        "    peak / crest factor     {:10.4} m/s² / {:.2}",
        c.accel_wk_peak_m_s2, c.crest_factor
    );
    println!("    MTVV (1 s)              {:10.4} m/s²", c.mtvv_m_s2);
    println!(
        "    VDV                     {:10.4} m/s^1.75",
        c.vdv_m_s1_75
    );
    println!("  road holding");
    println!(
        "    dynamic tyre load RMS   {:10.4} × static",
        r.tyre_load_rms_ratio
    );
    println!(
        "    minimum tyre load       {:10.4} × static",
        r.tyre_load_min_ratio
    );
    println!("    time off the ground     {:10.4} s", r.lift_off_s);
    println!("  packaging");
    println!(
        "    travel RMS / max / min  {:10.2} / {:.2} / {:.2} mm",
        r.travel_rms_m * 1e3,
        r.travel_max_m * 1e3,
        r.travel_min_m * 1e3
    );
    println!(
        "    on bump / rebound stop  {:10.4} / {:.4} s",
        r.bump_stop_s, r.rebound_stop_s
    );
    println!("  damper");
    println!(
        "    peak rebound / compr.   {:10.1} / {:.1} N",
        r.damper_force_max_n, r.damper_force_min_n
    );
    println!("    energy dissipated       {:10.2} J", r.damper_energy_j);
    if let (Some(lo), Some(hi)) = (r.pressure_min_pa, r.pressure_max_pa) {
        println!(
            "    pressures               {:10.3} … {:.3} bar (absolute)",
            lo / 1e5,
            hi / 1e5
        );
    }
    if let Some(e) = &m.eusama {
        println!("  EUSAMA test");
        println!(
            "    EUSAMA                  {:10.1} %  ({}), minimum tyre force {:.0} N at {:.2} Hz",
            e.eusama_percent, e.eusama_rating, e.tyre_force_min_n, e.frequency_at_min_hz
        );
        println!("    {}", crate::metrics::eusama::phase_line(e));
        println!(
            "    curve (csv, svg, png) {}",
            out.join("eusama_curve.*").display()
        );
    }
    if let Some(o) = &m.obstacle {
        println!(
            "  obstacle path (rapier wheel, {} ms physics step)",
            o.physics_step_s * 1e3
        );
        println!(
            "    hub force x, min        {:10.1} N (at most {} contacts at once)",
            o.hub_force_x_min_n, o.contacts_max
        );
    }
    if let Some(w) = &m.warning {
        println!("  WARNING: {w}");
    }
    match &m.obstacle {
        Some(_) => println!(
            "  co-simulation: {} physics steps, {} damper Newton iterations, {:.3} s wall",
            m.steps, m.rhs_evals, m.wall_s
        ),
        None => println!(
            "  solver: {} steps, {} rhs evaluations, {:.3} s wall",
            m.steps, m.rhs_evals, m.wall_s
        ),
    }
    println!("metrics: {}", out.join("metrics.json").display());
    if let Some(p) = &mcap_path {
        println!("mcap:    {}", p.display());
    }
    Ok(())
}

/// Runs `qcar check`: validates every file — a scenario, or a batch file (`base` and
/// `variants`), whose every case is built and validated — reports each, fails if any is
/// invalid. Nothing is simulated.
pub fn check(files: &[PathBuf]) -> Result<()> {
    let mut bad = 0;
    for f in files {
        match check_file(f) {
            Ok(what) => println!("ok      {} ({what})", f.display()),
            Err(e) => {
                bad += 1;
                println!("INVALID {}: {e:#}", f.display());
            }
        }
    }
    if bad > 0 {
        anyhow::bail!("{bad} of {} files are invalid", files.len());
    }
    Ok(())
}

/// Whether a file is a batch file rather than a scenario: a JSON object with `base` and
/// `variants`.
fn is_batch(path: &std::path::Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            v.as_object()
                .map(|o| o.contains_key("base") && o.contains_key("variants"))
        })
        .unwrap_or(false)
}

/// Validates one file; says what it holds.
fn check_file(path: &std::path::Path) -> Result<String> {
    if !is_batch(path) {
        let s = scenario::load(path)?;
        return Ok(format!("scenario {}", s.resolved.name));
    }
    let batch = crate::batch::load(path)?;
    let mut errors = Vec::new();
    for case in &batch.cases {
        if let Err(e) = scenario::parse_value(case.scenario.clone(), &case.dir) {
            errors.push(format!("case `{}`: {e:#}", case.name));
        }
    }
    if !errors.is_empty() {
        anyhow::bail!(
            "{} of {} cases of batch {} are invalid:\n  {}",
            errors.len(),
            batch.cases.len(),
            batch.name,
            errors.join("\n  ")
        );
    }
    Ok(format!("batch {}, {} cases", batch.name, batch.cases.len()))
}
