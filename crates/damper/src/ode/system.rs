//! The problem an integrator solves: an ODE system `ẏ = f(t, y)` with a dense analytic
//! Jacobian.

use crate::error::SimError;

/// Most switching functions a system may declare ([`OdeSystem::n_switching`]): the
/// integrator keeps them on the stack.
pub const MAX_SWITCHING: usize = 16;

/// An ODE system `ẏ = f(t, y)` with a dense Jacobian.
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;

    /// Right-hand side `dy = f(t, y)`.
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);

    /// Dense Jacobian `∂f_i/∂y_j`, row-major `dim × dim`, written into `jac`.
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]);

    /// The Jacobian (as [`OdeSystem::jacobian`]) and, if the system can give it cheaply,
    /// `∂f/∂t` into `dfdt`, returning `true`. The Rosenbrock methods need `∂f/∂t` (the
    /// systems are driven by time: an imposed stroke, a road). The default evaluates the
    /// Jacobian and returns `false`, and the integrator takes a forward difference instead
    /// (one more right-hand side per step).
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        _dfdt: &mut [f64],
    ) -> bool {
        self.jacobian(t, y, jac);
        false
    }

    /// `f(t, y)` into `dy` and [`OdeSystem::jacobian_and_time_derivative`] at the same point,
    /// in one call, with the same results as the two calls (bit for bit): a system overrides
    /// it to evaluate what both need once (the damper's valve flows). The Rosenbrock methods
    /// call it at the start of every step but the first. The default makes the two calls.
    fn rhs_jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        self.rhs(t, y, dy);
        self.jacobian_and_time_derivative(t, y, jac, dfdt)
    }

    /// Number of switching functions of [`OdeSystem::switching`] (default 0), at most
    /// [`MAX_SWITCHING`].
    fn n_switching(&self) -> usize {
        0
    }

    /// The switching functions `g_k(t, y)` into `g`: `f` has a kink (a jump of its
    /// derivative) or a jump where one changes sign (a valve that opens; a tyre that lifts
    /// off, or lands with a damping force). A system with more than [`MAX_SWITCHING`] is
    /// integrated as one without (no counts, no events). The
    /// native Rosenbrock methods count the rejected steps across one and, with
    /// [`crate::ode::SolverOptions::kink_events`], locate the first on the step's dense
    /// output and retry the step to just past it.
    fn switching(&self, _t: f64, _y: &[f64], _g: &mut [f64]) {}

    /// Called after every accepted step; an error stops the integration (e.g. the piston
    /// left the cylinder).
    fn check_step(&self, _t: f64, _y: &[f64]) -> Result<(), SimError> {
        Ok(())
    }
}
