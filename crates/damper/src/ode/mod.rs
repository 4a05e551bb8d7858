//! The one integrator adapter of the project: stiff, adaptive solvers behind a small
//! interface, used by the rig and the quarter car alike, and the backward-Euler stepper of a
//! damper's states for co-simulations with a fixed physics step.
//!
//! - [`OdeSystem`] ([`system`]): a system states its dimension, right-hand side and dense
//!   analytic Jacobian.
//! - [`SolverOptions`], [`SolverStats`] ([`options`]): tolerances and limits; step and
//!   evaluation counts.
//! - [`Method`] ([`method`]): the native Rosenbrock methods ([`rosenbrock`], the default
//!   Rodas4P2) and diffsol's BDF and SDIRK methods, kept selectable for comparison with the
//!   cargo feature `diffsol` (`diffsol_adapter`; without it those methods are refused with
//!   that advice).
//! - [`Ivp`] (here): the initial-value problem, system, start, end and tolerances.
//! - [`Stepper`] and [`drive`] ([`driver`]): every method as a stepper (accepted steps, dense
//!   output, counts) under one loop that checks each step and hands the outputs to a sink.
//! - [`solve`] (here): validates a problem, picks the method's stepper and drives it.
//! - [`DamperStepper`] ([`backward_euler`]): backward-Euler substeps of a damper's states with
//!   the stroke and its velocity given, by Newton's method (the obstacle path's
//!   co-simulation). Not a [`Stepper`]: it has no error control and no outputs, the caller
//!   steps it with the stroke of its own fixed step.
//! - [`DenseLu`] ([`lu`]): the small dense LU of the Rosenbrock methods and of the
//!   backward-Euler Newton iteration.

pub mod backward_euler;
#[cfg(feature = "diffsol")]
pub mod diffsol_adapter;
pub mod driver;
pub mod lu;
pub mod method;
pub mod options;
pub mod rosenbrock;
pub mod stats;
pub mod system;

pub use backward_euler::{DamperStepper, HeldStroke};
pub use driver::{Sink, Stepper, drive};
pub use lu::{DenseLu, SingularMatrix};
pub use method::{Method, ParseMethodError};
pub use options::{DEFAULT_RTOL, SolverOptions};
pub use stats::SolverStats;
pub use system::{MAX_SWITCHING, OdeSystem};

use crate::error::{InvalidValue, SimError};

/// An initial-value problem: the system, its state `y0` at `t0` [s], the end `t_end` [s] of
/// the integration and one absolute tolerance per state (in the states' units). The system
/// is taken behind `dyn`: the solvers are compiled once, in this crate, not again for every
/// caller's system type.
#[derive(Clone, Copy)]
pub struct Ivp<'a> {
    /// The system: dimension, right-hand side, Jacobian.
    pub system: &'a dyn OdeSystem,
    /// Start time [s].
    pub t0: f64,
    /// The state at `t0`, one value per state.
    pub y0: &'a [f64],
    /// End time [s], after `t0`.
    pub t_end: f64,
    /// Absolute tolerance of each state (its units).
    pub atol: &'a [f64],
}

/// Integrates `ivp` with the adaptive method of `options` (the native Rodas4P2 by default),
/// and calls `sink(t, y)` at every time of `outputs` (increasing, within `[t0, t_end]`;
/// values come from the method's dense output, the integrator does not stop at them).
///
/// The sink may stop the run with an error; so may [`OdeSystem::check_step`] after each
/// accepted step.
///
/// The system and the output times are taken behind `dyn` (a thin generic shim over one
/// compiled solver): each method's steppers, twelve state dimensions for the Rosenbrock
/// methods and diffsol's four methods, are compiled once, in this crate, not again for every
/// caller's system, output iterator and sink type. The arithmetic is the same; a virtual call
/// per right-hand side and per output is the price.
pub fn solve(
    ivp: &Ivp<'_>,
    outputs: impl IntoIterator<Item = f64>,
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    let mut outputs = outputs.into_iter();
    solve_erased(ivp, &mut outputs, options, sink)
}

/// [`solve`] with the output times behind `dyn`: the one instance of the solvers.
fn solve_erased(
    ivp: &Ivp<'_>,
    outputs: &mut dyn Iterator<Item = f64>,
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    options.validate()?;
    let Ivp {
        system,
        t0,
        y0,
        t_end,
        atol,
    } = *ivp;
    let n = system.dim();
    if y0.len() != n || atol.len() != n {
        return Err(SimError::Setting(InvalidValue::new(
            "y0/atol",
            y0.len(),
            format!("{n} initial values and {n} absolute tolerances"),
        )));
    }
    if !t_end.is_finite() || t_end <= t0 {
        return Err(SimError::Setting(InvalidValue::new(
            "t_end",
            t_end,
            format!("a time after t0 = {t0} s"),
        )));
    }
    let mut outputs = outputs.peekable();
    if n == 0 {
        // a model without internal states (an equivalent damper): nothing to integrate
        for t in outputs {
            sink(t, &[])?;
        }
        return Ok(SolverStats::default());
    }
    match options.method.tableau() {
        Some(tab) => rosenbrock::solve(tab, ivp, &mut outputs, options, sink),
        #[cfg(feature = "diffsol")]
        None => diffsol_adapter::solve(options.method, ivp, &mut outputs, options, sink),
        // refused by `options.validate()` above
        #[cfg(not(feature = "diffsol"))]
        None => Err(SimError::Setting(options.method.unavailable())),
    }
}
