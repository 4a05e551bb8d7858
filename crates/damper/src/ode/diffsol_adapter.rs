//! diffsol's methods (BDF, ESDIRK34, TR-BDF2, Tsit45) behind the project's [`OdeSystem`]:
//! the problem is built from the system's right-hand side and its dense Jacobian (cached, so
//! that diffsol's column-by-column `J·v` probing costs one evaluation instead of `dim`), and
//! each solver is wrapped as a [`Stepper`] for the shared driver loop ([`drive`]).
//!
//! diffsol has no largest step, so `SolverOptions::max_step` is a stop grid: the solver is
//! stopped (`set_stop_time`) at `t0 + k·max_step`, the last stop snapped to `t_end` exactly.

use std::cell::RefCell;
use std::iter::Peekable;
use std::marker::PhantomData;

use diffsol::{OdeBuilder, OdeEquations, OdeSolverMethod, OdeSolverStopReason, Op, Vector};

use crate::error::SimError;
use crate::ode::Ivp;
use crate::ode::driver::{Sink, Stepper, drive};
use crate::ode::method::Method;
use crate::ode::options::SolverOptions;
use crate::ode::stats::SolverStats;

type V = diffsol::NalgebraVec<f64>;
type M = diffsol::NalgebraMat<f64>;
type Lu = diffsol::NalgebraLU<f64>;

/// The last Jacobian evaluated, so that diffsol's column-by-column `J·v` probing of a dense
/// Jacobian costs one evaluation instead of `dim`.
struct JacobianCache {
    t: f64,
    y: Vec<f64>,
    jac: Vec<f64>,
    valid: bool,
    evals: u64,
}

/// Maps a diffsol error at `time` to ours.
fn fail(time: f64) -> impl Fn(diffsol::error::DiffsolError) -> SimError {
    move |e| SimError::Integrator {
        time,
        reason: e.to_string(),
    }
}

/// Integrates `ivp` with the diffsol method `method` (not a native one); arguments as
/// [`crate::ode::solve`], which validates them and calls this for diffsol's methods.
pub(crate) fn solve<I: Iterator<Item = f64>>(
    method: Method,
    ivp: &Ivp<'_>,
    outputs: &mut Peekable<I>,
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    let Ivp {
        system,
        t0,
        y0,
        t_end,
        atol,
    } = *ivp;
    let n = y0.len();
    let cache = RefCell::new(JacobianCache {
        t: f64::NAN,
        y: vec![0.0; n],
        jac: vec![0.0; n * n],
        valid: false,
        evals: 0,
    });
    let rhs = |y: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| system.rhs(t, y, dy);
    let jv = |y: &[f64], _p: &[f64], t: f64, v: &[f64], out: &mut [f64]| {
        let mut c = cache.borrow_mut();
        if !(c.valid && c.t == t && c.y == y) {
            let JacobianCache { jac, .. } = &mut *c;
            system.jacobian(t, y, jac);
            c.t = t;
            c.y.copy_from_slice(y);
            c.valid = true;
            c.evals += 1;
        }
        for (i, o) in out.iter_mut().enumerate() {
            let row = &c.jac[i * n..(i + 1) * n];
            *o = row.iter().zip(v).map(|(a, b)| a * b).sum();
        }
    };
    let init = |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(y0);
    let mut problem = OdeBuilder::<M>::new()
        .t0(t0)
        .rtol(options.rtol)
        .atol(atol.iter().copied())
        .rhs_implicit(rhs, jv)
        .init(init, n)
        .build()
        .map_err(fail(t0))?;
    problem.ode_options.max_number_timesteps = options.max_steps;
    macro_rules! run {
        ($solver:expr) => {{
            let mut stepper =
                DiffsolStepper::new($solver.map_err(fail(t0))?, &cache, t0, t_end, options)?;
            drive(&mut stepper, ivp, outputs, sink, &options.cancel)
        }};
    }
    match method {
        Method::Rodas4 | Method::Rodas4P2 | Method::Rodas5P => {
            unreachable!("the Rosenbrock methods are integrated natively")
        }
        Method::Bdf => run!(problem.bdf::<Lu>()),
        Method::Esdirk34 => run!(problem.esdirk34::<Lu>()),
        Method::TrBdf2 => run!(problem.tr_bdf2::<Lu>()),
        Method::Tsit45 => run!(problem.tsit45()),
    }
}

/// The stop `k` of the grid `t0 + k·max_step`, the last one snapped to `t_end` exactly
/// (`t_end` itself without `max_step`).
fn grid(t0: f64, t_end: f64, max_step: Option<f64>, k: u64) -> f64 {
    match max_step {
        Some(h) => {
            let t = t0 + k as f64 * h;
            if t_end - t < 1e-6 * h { t_end } else { t }
        }
        None => t_end,
    }
}

/// A diffsol solver as a [`Stepper`], with the stop grid of `max_step`.
struct DiffsolStepper<'a, 'c, Eqn, Solver> {
    solver: Solver,
    cache: &'c RefCell<JacobianCache>,
    t0: f64,
    t_end: f64,
    max_step: Option<f64>,
    /// Index and time of the current stop of the grid.
    k: u64,
    stop: f64,
    /// The stop was reached: the next one is set at the start of the next step, after the
    /// driver's outputs of this one, as the loop always did (setting a stop time can shorten
    /// the step diffsol has planned, which rescales BDF's history, from which the outputs
    /// are interpolated).
    restop: bool,
    /// Time of the current state [s], for the errors of the next step.
    t_prev: f64,
    /// Interpolation buffer.
    y: V,
    _eqn: PhantomData<&'a Eqn>,
}

impl<'a, 'c, Eqn, Solver> DiffsolStepper<'a, 'c, Eqn, Solver>
where
    Eqn: OdeEquations<T = f64, V = V> + 'a,
    Solver: OdeSolverMethod<'a, Eqn>,
{
    /// Wraps `solver` (at `t0`) and sets its first stop.
    fn new(
        mut solver: Solver,
        cache: &'c RefCell<JacobianCache>,
        t0: f64,
        t_end: f64,
        options: &SolverOptions,
    ) -> Result<Self, SimError> {
        let stop = grid(t0, t_end, options.max_step, 1);
        solver.set_stop_time(stop).map_err(fail(t0))?;
        let n = solver.state().y.len();
        Ok(Self {
            solver,
            cache,
            t0,
            t_end,
            max_step: options.max_step,
            k: 1,
            stop,
            restop: false,
            t_prev: t0,
            y: V::zeros(n, Default::default()),
            _eqn: PhantomData,
        })
    }
}

impl<'a, Eqn, Solver> Stepper for DiffsolStepper<'a, '_, Eqn, Solver>
where
    Eqn: OdeEquations<T = f64, V = V> + 'a,
    Solver: OdeSolverMethod<'a, Eqn>,
{
    fn t(&self) -> f64 {
        self.solver.state().t
    }

    fn y(&self) -> &[f64] {
        self.solver.state().y.batch_as_slice(0)
    }

    fn step(&mut self, _next_output: Option<f64>) -> Result<(), SimError> {
        let t_prev = self.t_prev;
        if self.restop {
            while self.stop <= t_prev {
                self.k += 1;
                self.stop = grid(self.t0, self.t_end, self.max_step, self.k);
            }
            self.solver.set_stop_time(self.stop).map_err(fail(t_prev))?;
            self.restop = false;
        }
        let reason = self.solver.step().map_err(fail(t_prev))?;
        let t = self.solver.state().t;
        self.t_prev = t;
        if t < self.t_end && (matches!(reason, OdeSolverStopReason::TstopReached) || t >= self.stop)
        {
            self.restop = true;
        }
        Ok(())
    }

    fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), SimError> {
        self.solver
            .interpolate_inplace(t, &mut self.y)
            .map_err(fail(t))?;
        y.copy_from_slice(self.y.batch_as_slice(0));
        Ok(())
    }

    fn stats(&self) -> SolverStats {
        let st = self.solver.get_statistics();
        let rhs_stats = self.solver.problem().eqn.rhs().statistics();
        SolverStats {
            steps: st.number_of_steps as u64,
            rejected_steps: (st.number_of_error_test_failures + st.number_of_nonlinear_solver_fails)
                as u64,
            rhs_evals: rhs_stats.number_of_calls as u64,
            jac_evals: self.cache.borrow().evals,
            lu_factorizations: st.number_of_linear_solver_setups as u64,
            ..SolverStats::default()
        }
    }
}
