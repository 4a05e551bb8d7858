//! One run of a scenario: the simulation on its path (the ODE quarter car, or the rapier
//! obstacle path) drives one sample stream into the metrics ([`RunMetrics`]) and any other
//! [`SampleSink`] (an MCAP log, a CSV, a test's collector); the Ctrl-C flag stops running
//! simulations cleanly at their next sample.
//!
//! ```text
//! Scenario ──▶ run_scenario ──▶ vehicle::simulate | vehicle::obstacle::simulate_obstacles
//!                                   │ begin · push(&Sample)… · finish(&RunEnd)
//!                                   ▼
//!                    (Interrupt, RunMetrics, your sink) ──▶ Metrics
//! ```

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Result;
use damper::ode::SolverStats;
use serde::{Deserialize, Serialize};
use vehicle::{QuarterCar, Sample, SampleSink, SimSettings, simulate};

use crate::metrics::RunMetrics;
use crate::metrics::comfort::{Comfort, comfort_reaction};
use crate::metrics::eusama::Eusama;
use crate::metrics::road_holding::RoadHolding;
use crate::scenario::Scenario;

/// The metrics of one run (stable keys, units in the names): the run's [`Outcome`] between
/// what only this run has, its scenario name, wall time and interruption flag.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// Every metric that does not depend on the run: the same scenario gives the same
    /// outcome (a batch row, [`crate::batch::Row::metrics`]).
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Wall time of the simulation and metrics [s].
    pub wall_s: f64,
    /// The run was stopped by Ctrl-C: the metrics cover `duration_s`, the part simulated.
    pub interrupted: bool,
}

/// What a run measured: its metrics but for the scenario name, the wall time and the
/// interruption flag of [`Metrics`]. Its keys are [`crate::metrics::keys::Metric`]'s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Simulated time [s].
    pub duration_s: f64,
    /// Comfort of the body acceleration (ISO 2631-1).
    #[serde(flatten)]
    pub comfort: Comfort,
    /// ISO 2631-1 comfort reaction for the weighted RMS.
    pub comfort_reaction: Cow<'static, str>,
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
}

/// What the obstacle path adds to the metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// Stops the run at the next sample once Ctrl-C (or [`interrupt`]) was asked for.
struct Interrupt;

impl SampleSink for Interrupt {
    fn push(&mut self, _sample: &Sample) -> Result<(), String> {
        if interrupted() {
            Err(INTERRUPT_MSG.to_string())
        } else {
            Ok(())
        }
    }
}

/// Every check a run of `s` makes before it simulates, without simulating: the quarter car
/// against its damper and input and the simulation settings (the scenario's own checks ran
/// when it was loaded). `qcar check` calls it so that it accepts exactly what `qcar run`
/// accepts.
pub fn validate(s: &Scenario) -> Result<()> {
    #[cfg(feature = "rapier")]
    if s.course.is_some() {
        // the course and its co-simulation settings were validated by `scenario::load`
        return Ok(());
    }
    QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input)?;
    SimSettings {
        duration_s: s.duration_s,
        sample_rate_hz: s.sample_rate_hz,
        solver: s.solver.clone(),
    }
    .validate()?;
    Ok(())
}

/// Simulates `s` on its path, feeds every sample to the metrics and to `sink` (`&mut ()`
/// for none; the damper's diagnostics are computed only if `sink` wants them), and returns
/// the metrics. A run stopped by Ctrl-C returns the metrics of the part simulated, marked
/// `interrupted`; any other failure is an error.
pub fn run_scenario(s: &Scenario, sink: &mut impl SampleSink) -> Result<Metrics> {
    let start = Instant::now();
    let mut metrics = RunMetrics::new(s)?;
    let mut t_reached = 0.0;
    let result = {
        let mut track = vehicle::FnSink::new(|sample: &Sample| {
            t_reached = sample.t;
            Ok(())
        });
        let mut all = (Interrupt, &mut metrics, &mut track, sink);
        simulate_path(s, &mut all)?
    };
    let (stats, obstacle, interrupted, duration_s) = match result {
        Ok((stats, obstacle)) => (stats, obstacle, false, s.duration_s),
        Err(_) if interrupted() => (SolverStats::default(), None, true, t_reached),
        Err(e) => return Err(e),
    };
    let (comfort, road_holding, eusama) = metrics.finish();
    let obstacle = obstacle.map(|contacts_max| ObstacleMetrics {
        hub_force_x_min_n: metrics.hub_force.map_or(0.0, |h| h.min_n()),
        contacts_max,
        physics_step_s: s.course.as_ref().map_or(0.0, |c| c.settings.step_s),
    });
    let warning = road_holding
        .pressure_min_pa
        .filter(|p| *p < damper::CAVITATION_PA)
        .map(|p| {
            format!(
                "a damper chamber pressure fell to {p:.0} Pa absolute: the oil would cavitate, \
                 which the model does not include"
            )
        });
    Ok(Metrics {
        scenario: s.resolved.name.clone(),
        outcome: Outcome {
            duration_s,
            comfort_reaction: comfort_reaction(comfort.accel_wk_rms_m_s2).into(),
            comfort,
            road_holding,
            eusama,
            obstacle,
            warning,
            steps: stats.steps,
            rhs_evals: stats.rhs_evals,
        },
        wall_s: start.elapsed().as_secs_f64(),
        interrupted,
    })
}

/// Runs the simulation of `s` on its path — the ODE quarter car on a road or the plate, or
/// the rapier obstacle path on a course — feeding every sample to `sink`. The outer error is
/// a setup error; the inner one the run's (possibly an interruption). The obstacle path
/// reports its physics steps as `steps`, its damper Newton iterations as `rhs_evals`, and
/// the most colliders in contact at once.
fn simulate_path(
    s: &Scenario,
    sink: &mut impl SampleSink,
) -> Result<Result<(SolverStats, Option<usize>)>> {
    #[cfg(feature = "rapier")]
    if let Some(c) = &s.course {
        let r = vehicle::obstacle::simulate_obstacles(
            &s.vehicle,
            s.damper.as_ref(),
            &c.course,
            c.speed_m_s,
            &c.settings,
            sink,
        );
        return Ok(r
            .map(|st| {
                (
                    SolverStats {
                        steps: st.steps,
                        rhs_evals: st.newton_iterations,
                        ..SolverStats::default()
                    },
                    Some(st.max_contacts),
                )
            })
            .map_err(Into::into));
    }
    let car = QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input)?;
    let settings = SimSettings {
        duration_s: s.duration_s,
        sample_rate_hz: s.sample_rate_hz,
        solver: s.solver.clone(),
    };
    Ok(simulate(&car, &settings, sink)
        .map(|st| (st, None))
        .map_err(Into::into))
}
