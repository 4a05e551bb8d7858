//! One run of a scenario: the simulation on its path (the ODE quarter car, or the rapier
//! obstacle path) drives one sample stream into the metrics ([`RunMetrics`]) and any other
//! [`SampleSink`] (an MCAP log, a CSV, a test's collector); a [`damper::Cancel`] (the `qcar`
//! binary raises its flag on SIGINT, SIGTERM or SIGHUP) stops a running simulation within one
//! integration step, with the metrics of the part simulated.
//!
//! ```text
//! Scenario ──▶ run_scenario ──▶ vehicle::simulate | vehicle::obstacle::simulate_obstacles
//!                                   │ begin · push(&Sample)… · finish(&RunEnd)
//!                                   ▼
//!                    (RunMetrics, your sink) ──▶ Metrics
//! ```

use std::time::Instant;

use damper::SimError;
use damper::ode::SolverStats;
use vehicle::{QuarterCar, Sample, SampleSink, SimSettings, simulate};

use crate::error::{Error, Result};
use crate::metrics::RunMetrics;
use crate::metrics::comfort::comfort_reaction;
use crate::metrics::keys::check_finite;
pub use crate::metrics::record::{Metrics, ObstacleMetrics, Outcome};
use crate::scenario::Scenario;

/// The statistics of a simulation error that is a cancellation (of the obstacle path too).
fn cancelled(e: &Error) -> Option<SolverStats> {
    match e {
        Error::Sim(SimError::Cancelled { stats, .. }) => Some(*stats),
        _ => None,
    }
}

/// A road run that ran out of steps names the road feature that limits its step (`check`
/// refuses the runs whose least number of steps is beyond the budget, but a solve can take
/// more steps than that estimate): the field, its length and the step limit it sets.
fn with_step_hint(s: &Scenario, e: Error) -> Error {
    let Error::Sim(SimError::Integrator { time, reason }) = &e else {
        return e;
    };
    let (vehicle::Input::Road { speed_m_s, .. }, Some(limit)) = (&s.input, s.input.max_step_s())
    else {
        return e;
    };
    if !reason.contains("max_steps") {
        return e;
    }
    let road = s.resolved.road.as_ref();
    let feature = road
        .and_then(|r| r.shortest_sine())
        .or_else(|| road.and_then(|r| r.shortest_feature()));
    let Some((field, length)) = feature else {
        return e;
    };
    Error::Sim(SimError::Integrator {
        time: *time,
        reason: format!(
            "{reason}: `road.{field}` = {length} m at `speed_m_s` = {speed_m_s} m/s (the step \
             is at most {limit:.3e} s) makes the solve take many steps a second; a longer \
             feature, a lower speed or a shorter drive needs fewer"
        ),
    })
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

/// Validates a scenario given as a JSON value completely — parsed, its models and road
/// built, and checked as the session will run it ([`validate`]) — and keeps
/// its resolved file, not the built models: [`Scenario::from_file`] builds it again when it
/// runs. For many scenarios read at once (a batch's cases): each is refused or accepted when
/// the file is read, and the memory holds typed files, not a built road per case.
pub fn check_value(
    env: &crate::Env,
    value: serde_json::Value,
    dir: &std::path::Path,
) -> Result<crate::scenario::ScenarioFile> {
    let s = crate::scenario::parse_value(env, value, dir)?;
    validate(&s)?;
    Ok(s.resolved)
}

/// Simulates `s` on its path, feeds every sample to the metrics and to `sink` (`&mut ()`
/// for none; the damper's diagnostics are computed only if `sink` wants them), and returns
/// the metrics; any failure is an error. Nothing stops it before its end: a command that
/// stops on a signal calls [`run_scenario_with`].
pub fn run_scenario(s: &Scenario, sink: &mut dyn SampleSink) -> Result<Metrics> {
    run_scenario_with(s, sink, &damper::Cancel::never())
}

/// [`run_scenario`] stopped by `cancel`: polled after every integration or physics step, it
/// stops the run with the metrics of the part simulated, marked `interrupted` with the
/// cancellation's cause, and the real step counts. Raised before the run starts, nothing is
/// simulated.
pub fn run_scenario_with(
    s: &Scenario,
    sink: &mut dyn SampleSink,
    cancel: &damper::Cancel,
) -> Result<Metrics> {
    let start = Instant::now();
    let mut metrics = RunMetrics::new(s)?;
    let mut t_reached = 0.0;
    let mut samples = 0u64;
    let result = if cancel.is_cancelled() {
        Ok(Err(SimError::Cancelled {
            time: 0.0,
            stats: SolverStats::default(),
        }
        .into()))
    } else {
        let mut track = vehicle::FnSink::new(|sample: &Sample| {
            t_reached = sample.t;
            samples += 1;
            Ok(())
        });
        let mut all = (&mut metrics, &mut track, sink);
        simulate_path(s, cancel, &mut all)
    }?;
    let (stats, obstacle, interrupted, duration_s) = match result {
        Ok((stats, obstacle)) => (stats, obstacle, false, s.duration_s),
        Err(e) => match cancelled(&e) {
            Some(stats) => (stats, None, true, t_reached),
            None => return Err(with_step_hint(s, e)),
        },
    };
    let simulated = t_reached > 0.0;
    let reason = interrupted.then(|| {
        let cause = cancel.cause();
        if !simulated {
            format!("stopped by {cause} before the first sample: nothing to report")
        } else {
            format!(
                "stopped by {cause} at t = {t_reached:.3} s of {} s: the metrics cover the \
                 part simulated",
                s.duration_s
            )
        }
    });
    let (comfort, road_holding, eusama) = metrics.finish();
    let obstacle = obstacle.map(|contacts_max| ObstacleMetrics {
        hub_force_x_min_n: metrics.hub_force.map_or(0.0, |h| h.min_n()),
        contacts_max,
        physics_step_s: s.physics_step_s(),
    });
    let cavitation = road_holding
        .pressure_min_pa
        .filter(|p| *p < damper::CAVITATION_PA)
        .map(|p| {
            format!(
                "a damper chamber pressure fell to {p:.0} Pa absolute: the oil would cavitate, \
                 which the model does not include"
            )
        });
    let map_range = metrics.map_range.as_ref().map(|m| m.finish());
    let warnings: Vec<String> = cavitation
        .into_iter()
        .chain(map_range.and_then(|m| m.warning()))
        .collect();
    let warning = (!warnings.is_empty()).then(|| warnings.join("; "));
    let outcome = Outcome {
        duration_s,
        comfort_reaction: comfort_reaction(comfort.accel_wk_rms_m_s2).into(),
        comfort,
        road_holding,
        eusama,
        obstacle,
        map_range,
        warning,
        steps: stats.steps,
        rhs_evals: stats.rhs_evals,
    };
    if !interrupted {
        check_finite(&outcome)?;
    }
    Ok(Metrics {
        scenario: s.resolved.name.clone(),
        outcome,
        wall_s: start.elapsed().as_secs_f64(),
        interrupted,
        status: interrupted.then_some("interrupted"),
        reason,
        samples: if simulated { samples } else { 0 },
        log_error: None,
    })
}

/// Runs the simulation of `s` on its path — the ODE quarter car on a road or the plate, or
/// the rapier obstacle path on a course — feeding every sample to `sink`. The outer error is
/// a setup error; the inner one the run's (possibly a cancellation by `cancel`,
/// [`SimError::Cancelled`], polled after every step). The obstacle path reports its physics
/// steps as `steps`, its damper Newton iterations as `rhs_evals`, and the most colliders in
/// contact at once.
fn simulate_path(
    s: &Scenario,
    cancel: &damper::Cancel,
    sink: &mut dyn SampleSink,
) -> Result<Result<(SolverStats, Option<usize>)>> {
    #[cfg(feature = "rapier")]
    if let Some(c) = &s.course {
        let settings = vehicle::obstacle::ObstacleSettings {
            cancel: cancel.clone(),
            ..c.settings.clone()
        };
        let r = vehicle::obstacle::simulate_obstacles(
            &s.vehicle,
            s.damper.as_ref(),
            &c.course,
            c.speed_m_s,
            &settings,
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
        solver: damper::ode::SolverOptions {
            cancel: cancel.clone(),
            ..s.solver.clone()
        },
    };
    Ok(simulate(&car, &settings, sink)
        .map(|st| (st, None))
        .map_err(Into::into))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2 s over a 5 cm cosine bump at 10 m/s, 1 kHz, the twin-tube damper.
    const BUMP: &str = r#"{"name": "bump", "vehicle": {"preset": "hrovat"},
        "damper": {"model": "twin_tube"},
        "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2},
        "speed_m_s": 10, "duration_s": 2, "sample_rate_hz": 1000}"#;

    /// A run cancelled half way reports the steps and evaluations it took (not 0), the time
    /// reached, and its status and reason; the metrics cover the part simulated.
    #[test]
    fn an_interrupted_run_reports_the_real_step_counts_and_why_it_stopped() {
        let dir = tempfile::tempdir().unwrap();
        let s = crate::scenario::parse(&crate::Env::default(), BUMP, dir.path()).unwrap();
        let full = run_scenario_with(&s, &mut (), &damper::Cancel::new()).unwrap();
        let cancel = damper::Cancel::new();
        let flag = cancel.clone();
        let mut at_half = vehicle::FnSink::new(move |x: &Sample| {
            if x.t >= 1.0 {
                flag.cancel();
            }
            Ok(())
        });
        let m = run_scenario_with(&s, &mut at_half, &cancel).unwrap();
        assert!(m.interrupted);
        assert!(m.has_samples());
        let o = &m.outcome;
        assert!((o.duration_s - 1.0).abs() < 0.01, "{}", o.duration_s);
        assert!(
            o.steps > 10 && o.steps < full.outcome.steps,
            "{} of {}",
            o.steps,
            full.outcome.steps
        );
        assert!(o.rhs_evals > o.steps, "{}", o.rhs_evals);
        let r = m.report();
        assert_eq!(r["status"], "interrupted");
        assert!(r["reason"].as_str().unwrap().contains("at t = 1.0"), "{r}");
        assert_eq!(r["steps"], o.steps);
        assert!(r["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
        // a complete run has neither field
        let r = full.report();
        assert!(
            r.get("status").is_none() && r.get("reason").is_none(),
            "{r}"
        );
        assert_eq!(r["interrupted"], false);
    }

    /// Hostile pass, finding 7: a run whose metrics come out NaN or infinite is an error
    /// naming the metric, not `null` in `metrics.json` at exit 0. (A sprung mass of 1e308,
    /// which did that, is now refused by the vehicle's limits, also by `QuarterCar::new`;
    /// this is the net under any combination the limits miss.)
    #[test]
    fn a_run_with_a_non_finite_metric_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        // the check itself, metric by metric
        let mut o = run_scenario_with(
            &crate::scenario::parse(&crate::Env::default(), BUMP, dir.path()).unwrap(),
            &mut (),
            &damper::Cancel::new(),
        )
        .unwrap()
        .outcome;
        check_finite(&o).unwrap();
        o.road_holding.tyre_load_rms_ratio = f64::NAN;
        let e = check_finite(&o).unwrap_err().to_string();
        assert!(
            e.contains("`tyre_load_rms_ratio` (tyre load RMS) came out NaN"),
            "{e}"
        );
        o.road_holding.tyre_load_rms_ratio = 0.1;
        o.comfort.accel_wk_rms_m_s2 = f64::INFINITY;
        let e = check_finite(&o).unwrap_err().to_string();
        assert!(
            e.contains("`accel_wk_rms_m_s2` (a_w RMS) came out infinite"),
            "{e}"
        );
    }

    /// A run interrupted before it simulated anything says so: no metrics at all (no null
    /// comfort, no comfort rating), the status, the reason and the counts.
    #[test]
    fn a_run_interrupted_before_its_first_sample_reports_no_metrics() {
        let dir = tempfile::tempdir().unwrap();
        let s = crate::scenario::parse(&crate::Env::default(), BUMP, dir.path()).unwrap();
        let cancel = damper::Cancel::new();
        cancel.cancel();
        let m = run_scenario_with(&s, &mut (), &cancel).unwrap();
        assert!(m.interrupted && !m.has_samples());
        let r = m.report();
        let keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "duration_s",
                "interrupted",
                "reason",
                "rhs_evals",
                "scenario",
                "status",
                "steps",
                "wall_s"
            ],
            "{r}"
        );
        assert_eq!(r["status"], "interrupted");
        assert!(
            r["reason"]
                .as_str()
                .unwrap()
                .contains("before the first sample"),
            "{r}"
        );
    }

    /// A road run that runs out of steps names the road feature that makes it take them
    /// (`check`'s estimate passed it): the field, its length and the step limit.
    #[test]
    fn a_run_out_of_steps_names_the_road_feature() {
        let dir = tempfile::tempdir().unwrap();
        let s = crate::scenario::parse(&crate::Env::default(), BUMP, dir.path()).unwrap();
        let out = |reason: &str| {
            let e = Error::Sim(SimError::Integrator {
                time: 1.5,
                reason: reason.into(),
            });
            with_step_hint(&s, e).to_string()
        };
        let e = out("more than max_steps = 10000000 steps needed");
        assert!(
            e.contains("at t = 1.5 s: more than max_steps") && e.contains("`road.length_m` = 2 m"),
            "{e}"
        );
        assert!(e.contains("(the step is at most 1.000e-1 s)"), "{e}");
        // other failures are left as they are
        let e = out("step size underflow");
        assert!(!e.contains("road."), "{e}");
    }
}
