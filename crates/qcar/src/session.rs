//! One run of a scenario: the simulation on its path (the ODE quarter car, or the rapier
//! obstacle path), the metrics accumulated from the sample stream, an optional MCAP sink fed
//! every sample, and the Ctrl-C flag that stops running simulations cleanly.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use vehicle::{QuarterCar, SimSettings, simulate, simulate_without_diagnostics};

use crate::metrics::comfort::{Comfort, ComfortAccumulator, comfort_reaction};
use crate::metrics::eusama::{Eusama, EusamaAccumulator};
use crate::metrics::road_holding::{RoadHolding, RoadHoldingAccumulator};
use crate::scenario::Scenario;
use crate::sinks::mcap::McapSink;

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

/// Asks running simulations to stop at their next sample, as Ctrl-C does; returns whether
/// that had been asked before.
pub fn interrupt() -> bool {
    INTERRUPTED.swap(true, Ordering::SeqCst)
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
