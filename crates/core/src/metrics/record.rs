//! The record of a run's metrics: [`Outcome`], what a run measured (the same scenario gives
//! the same outcome; a batch row holds it), and [`Metrics`], the outcome with what only this
//! run has (its scenario name, wall time, interruption). Their keys, labels and units are
//! [`super::keys::Metric`]'s (the keys know the record, the record not the keys).

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use super::comfort::Comfort;
use super::eusama::Eusama;
use super::map_range::MapRange;
use super::road_holding::RoadHolding;

/// The metrics of one run (stable keys, units in the names): the run's [`Outcome`] between
/// what only this run has, its scenario name, wall time and interruption flag.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// Every metric that does not depend on the run: the same scenario gives the same
    /// outcome (a batch row's metrics).
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Wall time of the simulation and metrics [s].
    pub wall_s: f64,
    /// The run was stopped by a signal (SIGINT, SIGTERM, SIGHUP): the metrics cover
    /// `duration_s`, the part simulated.
    pub interrupted: bool,
    /// `interrupted` for an interrupted run (absent for a complete one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<&'static str>,
    /// Why and where an interrupted run stopped, e.g. `stopped by SIGTERM at t = 12.3 s of
    /// 60 s` (absent for a complete run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Samples the metrics were computed from (0: the run was interrupted before its first
    /// sample after t = 0, so that it simulated nothing and [`Metrics::report`] holds no
    /// metrics).
    #[serde(skip)]
    pub samples: u64,
    /// Why an output of the run could not be written — its MCAP log (a full disk; the
    /// metrics' `warning` then says the log is incomplete) or a file of its folder: the run
    /// finished and these metrics are whole, but the command fails (a batch row gets this
    /// as its error and keeps its metrics).
    #[serde(skip)]
    pub log_error: Option<String>,
}

/// What `metrics.json` holds for a run interrupted before its first sample: no metrics at
/// all (not zeros, not nulls, not a comfort rating), the status, the reason and the work
/// done.
#[derive(Debug, Clone, Serialize)]
struct NotStarted<'a> {
    scenario: &'a str,
    status: &'static str,
    reason: &'a str,
    interrupted: bool,
    duration_s: f64,
    steps: u64,
    rhs_evals: u64,
    wall_s: f64,
}

impl Metrics {
    /// Records that the MCAP log could not be written (`e`, with its sources): a warning in
    /// the metrics and [`Metrics::log_error`].
    pub fn log_failed(&mut self, e: &(dyn std::error::Error + 'static)) {
        let e = crate::error::chain(e).to_string();
        let w = format!("the MCAP log is incomplete and was not kept: {e}");
        self.outcome.warning = Some(match self.outcome.warning.take() {
            Some(old) => format!("{old}; {w}"),
            None => w,
        });
        self.log_error = Some(e);
    }

    /// Whether the metrics were computed from at least one sample.
    pub fn has_samples(&self) -> bool {
        self.samples > 0
    }

    /// The run's report as `metrics.json` and the MCAP metadata hold it: these metrics, or,
    /// for a run interrupted before its first sample, only its status, reason and counts.
    pub fn report(&self) -> serde_json::Value {
        let value = if self.has_samples() {
            serde_json::to_value(self)
        } else {
            serde_json::to_value(NotStarted {
                scenario: &self.scenario,
                status: "interrupted",
                reason: self
                    .reason
                    .as_deref()
                    .unwrap_or("stopped before the first sample"),
                interrupted: self.interrupted,
                duration_s: 0.0,
                steps: self.outcome.steps,
                rhs_evals: self.outcome.rhs_evals,
                wall_s: self.wall_s,
            })
        };
        value.unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }))
    }
}

/// What a run measured: its metrics but for the scenario name, the wall time and the
/// interruption flag of [`Metrics`]. Its keys are [`super::keys::Metric`]'s.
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
    /// The damper velocities against the table (map dampers only).
    #[serde(flatten)]
    pub map_range: Option<MapRange>,
    /// A cavitation warning when a chamber pressure fell near zero absolute, a map damper's
    /// run beyond its table ([`MapRange::warning`]); several joined by `; `.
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

impl Outcome {
    /// An outcome with every key and a distinct, exactly printable value in each (1.25,
    /// 2.5, …): a fixture for the tests of code that serialises, tabulates or reads back
    /// outcomes (batch rows, shard merges). Not a result of any run.
    pub fn example() -> Self {
        let mut x = 0.0;
        let mut next = || {
            x += 1.25;
            x
        };
        Self {
            duration_s: next(),
            comfort: Comfort {
                accel_rms_m_s2: next(),
                accel_wk_rms_m_s2: next(),
                accel_peak_m_s2: next(),
                accel_wk_peak_m_s2: next(),
                crest_factor: next(),
                mtvv_m_s2: next(),
                vdv_m_s1_75: next(),
            },
            comfort_reaction: "fairly uncomfortable".into(),
            road_holding: RoadHolding {
                tyre_load_rms_ratio: next(),
                tyre_load_min_ratio: next(),
                lift_off_s: next(),
                travel_rms_m: next(),
                travel_mean_m: next(),
                travel_dynamic_rms_m: next(),
                travel_max_m: next(),
                travel_min_m: next(),
                bump_stop_s: next(),
                rebound_stop_s: next(),
                body_control_rms_m: next(),
                damper_force_max_n: next(),
                damper_force_min_n: next(),
                damper_energy_j: next(),
                pressure_max_pa: Some(next()),
                pressure_min_pa: Some(next()),
            },
            eusama: Some(Eusama {
                eusama_percent: next(),
                eusama_rating: "good".into(),
                tyre_force_min_n: next(),
                frequency_at_min_hz: next(),
                phase_min_deg: Some(next()),
                phase_rating: Some("pass".into()),
                frequency_at_phase_min_hz: Some(next()),
                body_resonance_hz: next(),
                wheel_resonance_hz: next(),
                curve: Vec::new(),
            }),
            obstacle: Some(ObstacleMetrics {
                hub_force_x_min_n: next(),
                contacts_max: 2,
                physics_step_s: next(),
            }),
            map_range: Some(MapRange {
                damper_velocity_min_m_s: -next(),
                damper_velocity_max_m_s: next(),
                map_velocity_min_m_s: -next(),
                map_velocity_max_m_s: next(),
            }),
            warning: Some("cavitation".into()),
            steps: 1234,
            rhs_evals: 5678,
        }
    }
}
