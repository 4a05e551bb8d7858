//! Tolerances and limits of an integration ([`SolverOptions`]) and what it cost
//! ([`SolverStats`]).

use crate::cancel::Cancel;
use crate::error::InvalidValue;
use crate::ode::method::Method;

/// The default relative tolerance [–] of [`SolverOptions`] (1e-6), also the default of a
/// scenario's `solver.rtol` and of `qcar rig --rtol`.
pub const DEFAULT_RTOL: f64 = 1e-6;

/// The tightest relative tolerance accepted: 1e-14, some 50 ulps of a double (1e-300 stalled
/// the integrator at t = 0 with "step size underflow").
pub const MIN_RTOL: f64 = 1e-14;

/// User-settable tolerances and limits.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    /// Relative tolerance [–] (default [`DEFAULT_RTOL`], 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of each state, in the state's unit. `None`: `rtol` times the
    /// system's state scales (for the damper: `rtol · p0`).
    pub atol: Option<Vec<f64>>,
    /// Largest number of steps before giving up (default 10 000 000).
    pub max_steps: usize,
    /// Largest step [s] (default `None`: no limit). An adaptive method on a solution that is
    /// momentarily constant (a car on a flat road) grows its step without bound and can step
    /// over a short feature ahead (a bump) without ever evaluating it; a limit prevents that.
    /// The native Rosenbrock methods never take a longer step; the diffsol methods, which have no such
    /// limit, are stopped at least every `max_step` (which costs them extra steps).
    pub max_step: Option<f64>,
    /// The integration method (default [`Method::Rodas4P2`]).
    pub method: Method,
    /// Locate the kinks of the right-hand side as events (native Rosenbrock methods only;
    /// default `false`): when a step is rejected and one of the system's switching functions
    /// ([`crate::ode::OdeSystem::switching`]) changed sign inside it, the first sign change is
    /// found on the step's dense output and the step is retried to just past it, instead of
    /// the error controller's blind shrink. See `docs/performance.md` (valve kinks).
    pub kink_events: bool,
    /// Polled after every accepted step: once raised, the integration stops with
    /// [`crate::SimError::Cancelled`] (default [`Cancel::never`]).
    pub cancel: Cancel,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            rtol: DEFAULT_RTOL,
            atol: None,
            max_steps: 10_000_000,
            max_step: None,
            method: Method::default(),
            kink_events: false,
            cancel: Cancel::never(),
        }
    }
}

impl SolverOptions {
    /// Options with the given relative tolerance and the default rest.
    pub fn with_rtol(rtol: f64) -> Self {
        Self {
            rtol,
            ..Self::default()
        }
    }

    /// Checks the tolerances: `rtol` in [[`MIN_RTOL`], 0.1).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if !(self.rtol.is_finite() && self.rtol >= MIN_RTOL && self.rtol < 0.1) {
            return Err(InvalidValue::new(
                "rtol",
                crate::error::positive_value(self.rtol),
                format!(
                    "a relative tolerance from {MIN_RTOL:e} to below 0.1 (below, rounding \
                     stalls every step)"
                ),
            ));
        }
        if let Some(atol) = &self.atol
            && let Some(&bad) = atol.iter().find(|a| !(a.is_finite() && **a > 0.0))
        {
            return Err(InvalidValue::new(
                "atol",
                bad,
                "finite absolute tolerances > 0",
            ));
        }
        if let Some(h) = self.max_step
            && !(h.is_finite() && h > 0.0)
        {
            return Err(InvalidValue::new("max_step", h, "a finite step > 0 [s]"));
        }
        if self.max_steps == 0 {
            return Err(InvalidValue::new("max_steps", self.max_steps, "at least 1"));
        }
        if !self.method.available() {
            return Err(self.method.unavailable());
        }
        Ok(())
    }

    /// The absolute tolerance vector for a system with the given state scales.
    pub fn atol_for(&self, scales: &[f64]) -> Vec<f64> {
        match &self.atol {
            Some(a) => a.clone(),
            None => scales.iter().map(|s| self.rtol * s).collect(),
        }
    }
}
