//! Running the rig: the damper's states integrated under the imposed stroke, sampled at the
//! output times, with the summary ([`run`], [`run_collect`]) or without it ([`integrate`],
//! [`integrate_sampled`]).

use crate::error::{InvalidValue, SimError};
use crate::model::Damper;
use crate::ode::{Ivp, SolverStats, solve};
use crate::rig::driven::DrivenDamper;
use crate::rig::excitation::GridStroke;
use crate::rig::sample::RigSample;
use crate::rig::settings::RigSettings;
use crate::rig::summary::{RigSummary, SummaryAccumulator};

/// The rig's ODE system, initial state (the damper at rest) and absolute tolerances, after
/// validating the settings: shared by [`run`], [`integrate`] and [`integrate_sampled`].
fn setup<'a>(
    damper: &'a dyn Damper,
    settings: &'a RigSettings,
) -> Result<(DrivenDamper<'a>, Vec<f64>, Vec<f64>), SimError> {
    settings.validate(damper)?;
    build(damper, settings)
}

/// The rig's ODE system, initial state and absolute tolerances of validated settings.
fn build<'a>(
    damper: &'a dyn Damper,
    settings: &'a RigSettings,
) -> Result<(DrivenDamper<'a>, Vec<f64>, Vec<f64>), SimError> {
    let n = damper.n_states();
    let system = DrivenDamper::new(damper, &settings.excitation);
    let mut y0 = vec![0.0; n];
    damper.rest_state(&mut y0);
    let atol = settings.solver.atol_for(&damper.state_scales());
    if atol.len() != n {
        return Err(SimError::Setting(InvalidValue::new(
            "atol",
            atol.len(),
            format!("one absolute tolerance per state ({n})"),
        )));
    }
    Ok((system, y0, atol))
}

/// Runs the rig and hands every sample to `sink`; returns the summary. The samples carry no
/// diagnostics (`RigSample::diagnostics` is empty): the summary does not read them, and
/// computing the flows and valve openings at every output was 38 % of a plain `qcar rig` run
/// at rtol 1e-3 (`docs/performance.md`). [`run_with_diagnostics`] computes them. Each
/// sample's stroke and velocity come from [`GridStroke`] (the sine's phase rotated from
/// sample to sample, exact every [`crate::rig::GRID_RESYNC`] samples: within the rounding
/// of [`Excitation::at`]'s own phase argument, without a `sin_cos` per sample).
pub fn run(
    damper: &dyn Damper,
    settings: &RigSettings,
    mut sink: impl FnMut(&RigSample),
) -> Result<RigSummary, SimError> {
    run_inner(damper, settings, false, &mut sink)
}

/// [`run`] with each sample's diagnostics ([`Damper::diagnostics`]: flows [kg/s], valve
/// openings [–]) computed, for a sink that reads them (the CSV time series).
pub fn run_with_diagnostics(
    damper: &dyn Damper,
    settings: &RigSettings,
    mut sink: impl FnMut(&RigSample),
) -> Result<RigSummary, SimError> {
    run_inner(damper, settings, true, &mut sink)
}

/// The one body of [`run`] and [`run_with_diagnostics`] (the sink behind `dyn`, so that it
/// is compiled once).
fn run_inner(
    damper: &dyn Damper,
    settings: &RigSettings,
    diagnostics: bool,
    sink: &mut dyn FnMut(&RigSample),
) -> Result<RigSummary, SimError> {
    let (mut system, y0, atol) = setup(damper, settings)?;
    system.track_oil(settings.excitation.at(0.0).0, &y0);
    let n = damper.n_states();
    let mut summary = SummaryAccumulator::new(damper, settings);
    let mut sample = RigSample {
        t: 0.0,
        x: 0.0,
        v: 0.0,
        force: 0.0,
        states: vec![0.0; n],
        diagnostics: if diagnostics {
            vec![0.0; damper.diagnostic_names().len()]
        } else {
            Vec::new()
        },
    };
    // the k-th output is sample k of the settings' grid
    let mut stroke = GridStroke::new(&settings.excitation, settings.sample_dt);
    let mut k = 0;
    let stats = solve_sampled(&system, &y0, &atol, settings, |t, y| {
        let (x, v) = stroke.at(k, t);
        k += 1;
        sample.t = t;
        sample.x = x;
        sample.v = v;
        sample.force = damper.force(x, v, y);
        sample.states.copy_from_slice(y);
        if diagnostics {
            damper.diagnostics(x, v, y, &mut sample.diagnostics);
        }
        summary.push(&sample);
        sink(&sample);
    })?;
    let drift = system.oil_drift();
    Ok(summary.finish(stats, drift))
}

/// Integrates the rig without sampling: the same system, tolerances and method as [`run`],
/// with a single output at the end and no summary. For timing the integration alone (`qcar
/// rig --repeat`); [`run`] adds the output sampling, forces, diagnostics and summary.
pub fn integrate(damper: &dyn Damper, settings: &RigSettings) -> Result<SolverStats, SimError> {
    let (system, y0, atol) = setup(damper, settings)?;
    solve(
        &Ivp {
            system: &system,
            t0: 0.0,
            y0: &y0,
            t_end: settings.duration,
            atol: &atol,
        },
        std::iter::once(settings.duration),
        &settings.solver,
        &mut |_, _| Ok(()),
    )
}

/// Integrates the rig with the same system, tolerances, method and output times as [`run`],
/// handing each output's time [s] and damper state to `sink`, without the samples' forces,
/// diagnostics and the summary: for sinks that need only some of them (the work–precision
/// benchmark computes the force at each output, as its CVODE peer does).
pub fn integrate_sampled(
    damper: &dyn Damper,
    settings: &RigSettings,
    sink: impl FnMut(f64, &[f64]),
) -> Result<SolverStats, SimError> {
    let (system, y0, atol) = setup(damper, settings)?;
    solve_sampled(&system, &y0, &atol, settings, sink)
}

/// Integrates the rig with the same system, tolerances and method as [`run`], handing the
/// stroke [m], velocity [m/s] and damper state at each of `times` [s] (increasing, within
/// `[0, duration]`) to `sink(t, x, v, state)`: for outputs at measured sample times (`qcar
/// fit` compares the force at a dyno's sample times). The settings' own sample grid is not
/// used, so it is not checked either.
pub fn integrate_at(
    damper: &dyn Damper,
    settings: &RigSettings,
    times: &[f64],
    mut sink: impl FnMut(f64, f64, f64, &[f64]),
) -> Result<SolverStats, SimError> {
    settings.validate_run(damper)?;
    if let Some(k) = times
        .windows(2)
        .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        .map(|k| k + 1)
        .or_else(|| {
            times
                .iter()
                .position(|t| !(0.0..=settings.duration).contains(t))
        })
    {
        return Err(SimError::Setting(InvalidValue::new(
            "output time",
            times[k],
            format!(
                "increasing times in [0, {}] s (output {k})",
                settings.duration
            ),
        )));
    }
    let (system, y0, atol) = build(damper, settings)?;
    solve(
        &Ivp {
            system: &system,
            t0: 0.0,
            y0: &y0,
            t_end: settings.duration,
            atol: &atol,
        },
        times.iter().copied(),
        &settings.solver,
        &mut |t, y| {
            let (x, v) = settings.excitation.at(t);
            sink(t, x, v, y);
            Ok(())
        },
    )
}

/// Integrates `system` from `y0` over the settings' duration, emitting every sample time.
fn solve_sampled(
    system: &DrivenDamper<'_>,
    y0: &[f64],
    atol: &[f64],
    settings: &RigSettings,
    mut sink: impl FnMut(f64, &[f64]),
) -> Result<SolverStats, SimError> {
    let times = (0..settings.n_samples()).map(|k| settings.sample_time(k));
    solve(
        &Ivp {
            system,
            t0: 0.0,
            y0,
            t_end: settings.duration,
            atol,
        },
        times,
        &settings.solver,
        &mut |t, y| {
            sink(t, y);
            Ok(())
        },
    )
}

/// Runs the rig and keeps every sample, with its diagnostics.
pub fn run_collect(
    damper: &dyn Damper,
    settings: &RigSettings,
) -> Result<(Vec<RigSample>, RigSummary), SimError> {
    let mut samples = Vec::with_capacity(settings.n_samples());
    let summary = run_with_diagnostics(damper, settings, |s| samples.push(s.clone()))?;
    Ok((samples, summary))
}
