//! A damper on a test rig: the stroke is imposed (`x = a sin(2πft)` or a replayed measured
//! stroke), the internal states are integrated, and the force, pressures, flows and valve
//! openings are sampled. A summary over an analysis window (by default the last cycle, the
//! steady state) gives peak rebound and compression force, pressure extremes and the energy
//! dissipated.

use std::cell::RefCell;

use crate::damper::{Damper, DamperJacobian};
use crate::error::SimError;
use crate::excitation::Excitation;
use crate::integrator::{OdeSystem, SolverOptions, SolverStats, solve};

/// Default number of output samples per excitation cycle.
pub const DEFAULT_SAMPLES_PER_CYCLE: usize = 2000;

/// What to run on the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSettings {
    /// The imposed stroke.
    pub excitation: Excitation,
    /// Simulated time [s], from t = 0 with the damper at rest.
    pub duration: f64,
    /// Output sample interval [s].
    pub sample_dt: f64,
    /// Start of the analysis window [s]; the window ends at `duration`.
    pub window_start: f64,
    /// Integrator tolerances.
    pub solver: SolverOptions,
}

impl RigSettings {
    /// The paper's experiment: `cycles` periods of `x = a sin(2πft)`, the last one analysed,
    /// [`DEFAULT_SAMPLES_PER_CYCLE`] samples per period.
    pub fn sine(amplitude: f64, frequency: f64, cycles: u32) -> Self {
        let period = 1.0 / frequency;
        Self {
            excitation: Excitation::Sine {
                amplitude,
                frequency,
            },
            duration: f64::from(cycles) * period,
            sample_dt: period / DEFAULT_SAMPLES_PER_CYCLE as f64,
            window_start: f64::from(cycles.saturating_sub(1)) * period,
            solver: SolverOptions::default(),
        }
    }

    /// Number of output samples (including t = 0 and t = duration).
    pub fn n_samples(&self) -> usize {
        (self.duration / self.sample_dt - 1e-9).ceil() as usize + 1
    }

    /// Time of sample `k` [s]; the last sample is exactly at `duration`.
    pub fn sample_time(&self, k: usize) -> f64 {
        (k as f64 * self.sample_dt).min(self.duration)
    }

    fn validate(&self, damper: &dyn Damper) -> Result<(), SimError> {
        let setting = |field, value: f64, allowed: &str| SimError::Setting {
            field,
            value,
            allowed: allowed.into(),
        };
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(setting("duration", self.duration, "a finite time > 0 [s]"));
        }
        if !(self.sample_dt.is_finite() && self.sample_dt > 0.0) {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                "a finite interval > 0 [s]",
            ));
        }
        if self.duration / self.sample_dt > 5e7 {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                "at most 5e7 samples over the duration",
            ));
        }
        if !(self.window_start >= 0.0 && self.window_start < self.duration) {
            return Err(setting(
                "window_start",
                self.window_start,
                "a time in [0, duration) [s]",
            ));
        }
        self.solver.validate()?;
        self.excitation
            .validate(damper.stroke_limit(), self.duration)
    }
}

/// One output sample of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSample {
    /// Time [s].
    pub t: f64,
    /// Stroke [m], positive in extension.
    pub x: f64,
    /// Stroke velocity [m/s].
    pub v: f64,
    /// Damper force [N], positive in rebound.
    pub force: f64,
    /// Internal states, named by [`Damper::state_names`] (pressures [Pa] for the twin-tube).
    pub states: Vec<f64>,
    /// Diagnostics, named by [`Damper::diagnostic_names`] (flows [kg/s], openings [–]).
    pub diagnostics: Vec<f64>,
}

/// Results over the analysis window.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSummary {
    /// Start and end of the analysis window [s].
    pub window: (f64, f64),
    /// Peak rebound force (largest force) [N].
    pub force_max: f64,
    /// Peak compression force (smallest force, negative) [N].
    pub force_min: f64,
    /// Stroke [m] and velocity [m/s] where the force is largest.
    pub at_force_max: (f64, f64),
    /// Stroke [m] and velocity [m/s] where the force is smallest.
    pub at_force_min: (f64, f64),
    /// Largest value of each internal state over the window.
    pub state_max: Vec<f64>,
    /// Smallest value of each internal state over the window.
    pub state_min: Vec<f64>,
    /// Energy dissipated over the window, `∫ F v dt` [J] (trapezoidal rule on the samples).
    pub energy: f64,
    /// Largest relative change of the total oil mass from its initial value over the whole
    /// run [–]; `None` for models without oil.
    pub oil_mass_drift: Option<f64>,
    /// The first warning of the model about its validity (e.g. cavitation), if any.
    pub warning: Option<String>,
    /// Integrator statistics of the run.
    pub stats: SolverStats,
}

/// The rig as an ODE system: the damper's states driven by the imposed stroke.
struct RigSystem<'a> {
    damper: &'a dyn Damper,
    excitation: &'a Excitation,
    scratch: RefCell<DamperJacobian>,
}

impl OdeSystem for RigSystem<'_> {
    fn dim(&self) -> usize {
        self.damper.n_states()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        self.damper.derivatives(x, v, y, dy);
    }

    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        let mut scratch = self.scratch.borrow_mut();
        self.damper.jacobian(x, v, y, &mut scratch);
        jac.copy_from_slice(&scratch.ds_ds);
    }

    /// One damper Jacobian gives both: `∂ṡ/∂t = ∂ṡ/∂x · v + ∂ṡ/∂v · a` for the imposed
    /// stroke `x(t)` (saves the Rosenbrock methods a right-hand side per step).
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        let (x, v) = self.excitation.at(t);
        let a = self.excitation.acceleration(t);
        let mut scratch = self.scratch.borrow_mut();
        self.damper.jacobian(x, v, y, &mut scratch);
        jac.copy_from_slice(&scratch.ds_ds);
        for (i, d) in dfdt.iter_mut().enumerate() {
            *d = scratch.ds_dx[i] * v + scratch.ds_dv[i] * a;
        }
        true
    }

    fn check_step(&self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite { time: t, index });
        }
        Ok(())
    }
}

/// The rig's ODE system, initial state (the damper at rest) and absolute tolerances, after
/// validating the settings: shared by [`run`], [`integrate`] and [`integrate_sampled`].
fn setup<'a>(
    damper: &'a dyn Damper,
    settings: &'a RigSettings,
) -> Result<(RigSystem<'a>, Vec<f64>, Vec<f64>), SimError> {
    settings.validate(damper)?;
    let n = damper.n_states();
    let system = RigSystem {
        damper,
        excitation: &settings.excitation,
        scratch: RefCell::new(DamperJacobian::zeros(n)),
    };
    let mut y0 = vec![0.0; n];
    damper.rest_state(&mut y0);
    let atol = settings.solver.atol_for(&damper.state_scales());
    if atol.len() != n {
        return Err(SimError::Setting {
            field: "atol",
            value: atol.len() as f64,
            allowed: format!("one absolute tolerance per state ({n})"),
        });
    }
    Ok((system, y0, atol))
}

/// Runs the rig and hands every sample to `sink`; returns the summary.
pub fn run(
    damper: &dyn Damper,
    settings: &RigSettings,
    mut sink: impl FnMut(&RigSample),
) -> Result<RigSummary, SimError> {
    let (system, y0, atol) = setup(damper, settings)?;
    let n = damper.n_states();

    let mass0 = damper.oil_mass(settings.excitation.at(0.0).0, &y0);
    let mut summary = RigSummary {
        window: (settings.window_start, settings.duration),
        force_max: f64::NEG_INFINITY,
        force_min: f64::INFINITY,
        at_force_max: (0.0, 0.0),
        at_force_min: (0.0, 0.0),
        state_max: vec![f64::NEG_INFINITY; n],
        state_min: vec![f64::INFINITY; n],
        energy: 0.0,
        oil_mass_drift: mass0.map(|_| 0.0),
        warning: None,
        stats: SolverStats::default(),
    };
    let mut sample = RigSample {
        t: 0.0,
        x: 0.0,
        v: 0.0,
        force: 0.0,
        states: vec![0.0; n],
        diagnostics: vec![0.0; damper.diagnostic_names().len()],
    };
    // previous power sample inside the window, for the trapezoidal energy
    let mut prev_power: Option<(f64, f64)> = None;
    let window_start = settings.window_start - 1e-9 * settings.sample_dt;
    let stats = solve_sampled(&system, &y0, &atol, settings, |t, y| {
        let (x, v) = settings.excitation.at(t);
        sample.t = t;
        sample.x = x;
        sample.v = v;
        sample.force = damper.force(x, v, y);
        sample.states.copy_from_slice(y);
        damper.diagnostics(x, v, y, &mut sample.diagnostics);
        if let (Some(m0), Some(m)) = (mass0, damper.oil_mass(x, y))
            && let Some(drift) = summary.oil_mass_drift.as_mut()
        {
            *drift = drift.max(((m - m0) / m0).abs());
        }
        if summary.warning.is_none()
            && let Some(w) = damper.state_warning(x, y)
        {
            summary.warning = Some(format!("t = {t:.6} s: {w}"));
        }
        if t >= window_start {
            let f = sample.force;
            if f > summary.force_max {
                summary.force_max = f;
                summary.at_force_max = (x, v);
            }
            if f < summary.force_min {
                summary.force_min = f;
                summary.at_force_min = (x, v);
            }
            for (i, &s) in y.iter().enumerate() {
                summary.state_max[i] = summary.state_max[i].max(s);
                summary.state_min[i] = summary.state_min[i].min(s);
            }
            let power = f * v;
            if let Some((tp, pp)) = prev_power {
                summary.energy += 0.5 * (power + pp) * (t - tp);
            }
            prev_power = Some((t, power));
        }
        sink(&sample);
    })?;
    summary.stats = stats;
    Ok(summary)
}

/// Integrates the rig without sampling: the same system, tolerances and method as [`run`],
/// with a single output at the end and no summary. For timing the integration alone (`qcar
/// rig --repeat`); [`run`] adds the output sampling, forces, diagnostics and summary.
pub fn integrate(damper: &dyn Damper, settings: &RigSettings) -> Result<SolverStats, SimError> {
    let (system, y0, atol) = setup(damper, settings)?;
    solve(
        &system,
        0.0,
        &y0,
        settings.duration,
        std::iter::once(settings.duration),
        &atol,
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

/// Integrates `system` from `y0` over the settings' duration, emitting every sample time.
fn solve_sampled(
    system: &RigSystem<'_>,
    y0: &[f64],
    atol: &[f64],
    settings: &RigSettings,
    mut sink: impl FnMut(f64, &[f64]),
) -> Result<SolverStats, SimError> {
    let times = (0..settings.n_samples()).map(|k| settings.sample_time(k));
    solve(
        system,
        0.0,
        y0,
        settings.duration,
        times,
        atol,
        &settings.solver,
        &mut |t, y| {
            sink(t, y);
            Ok(())
        },
    )
}

/// Runs the rig and keeps every sample.
pub fn run_collect(
    damper: &dyn Damper,
    settings: &RigSettings,
) -> Result<(Vec<RigSample>, RigSummary), SimError> {
    let mut samples = Vec::with_capacity(settings.n_samples());
    let summary = run(damper, settings, |s| samples.push(s.clone()))?;
    Ok((samples, summary))
}
