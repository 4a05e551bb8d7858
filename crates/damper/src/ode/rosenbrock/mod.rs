//! Native Rosenbrock integrators for the project's small stiff systems (3 states on the rig,
//! 7 in the quarter car): **Rodas4P2** (the default method), Rodas4 and Rodas5P, all
//! stiffly accurate and L-stable, with embedded error estimates and dense output.
//!
//! # Why a Rosenbrock method
//!
//! A Rosenbrock method is linearly implicit: each step solves `s` linear systems with one
//! iteration matrix `W = I/(hγ) − J` and needs no Newton iteration, so there is nothing to
//! converge or fail but the error test. With an analytic Jacobian (which every system of the
//! project has) and `n ≤ 7`, evaluating `J` and factorising `W` at every step costs about as
//! much as one right-hand side, so a step costs its `s − 1` new right-hand sides plus one at
//! the new point. A one-step method also restarts at full order after each of the kinks of
//! the damper's right-hand side (valve openings at `Δp = 0` and `Δp = pk`, several per
//! cycle), where a multistep method drops its order. The measurement in `docs/damper.md`
//! (Integrator) chose the method.
//!
//! # Which tableau
//!
//! - [`RODAS4`] (Hairer–Wanner): the classic; on the rig its step count grows fastest with
//!   the tolerance (7500 steps at rtol 1e-8 against 4100 for Rodas4P2): the pressures follow
//!   the imposed stroke quasi-statically, a stiff non-autonomous problem of the
//!   Prothero–Robinson type `y' = −λ (y − g(t)) + g'(t)` on which Rodas4's order drops.
//! - [`RODAS4P2`] (Steinebach): the same six-stage structure with the Prothero–Robinson order
//!   conditions: fewest right-hand sides from rtol 1e-5 to 1e-8 on the rig. The default.
//! - [`RODAS5P`] (Steinebach): order 5, eight stages; fewer steps at tight tolerances but
//!   more right-hand sides per step, so slower on the rig at rtol ≥ 1e-7.
//!
//! Each is written in the transformed variables `U_i = h Σ_j γ_ij k_j` of Hairer & Wanner,
//! *Solving ODEs II*, Sect. IV.7, which avoid matrix–vector products:
//!
//! ```text
//! (I/(hγ) − J) U_i = f(t + α_i h, y + Σ_{j<i} a_ij U_j) + Σ_{j<i} (c_ij / h) U_j + h γ_i ∂f/∂t
//! ```
//!
//! The last stage's argument is the embedded solution and `y₁ = (that) + U_s`, so `U_s` is the
//! local error estimate. `∂f/∂t` comes from the system
//! ([`OdeSystem::jacobian_and_time_derivative`]; the rig gives it analytically) or from one
//! forward difference per step.
//!
//! # Step-size control
//!
//! As in Hairer's `rodas.f`: weighted RMS norm of `U_s` with `sk_i = atol_i + rtol ·
//! max(|y_i|, |y₁_i|)`, the step accepted when the norm is ≤ 1, the new step
//! `h · clamp(0.9 err^(-1/p), 0.2, 6)` combined with Gustafsson's predictive controller after
//! accepted steps, never larger than the step just rejected. A step whose result is not
//! finite (or whose iteration matrix is singular) is rejected and retried at a quarter of its
//! size. The step never exceeds `SolverOptions::max_step` (natively: no stop grid) nor the
//! time left; a rejection reuses the Jacobian and `∂f/∂t` of the step start. The starting
//! step is Hairer's (one extra right-hand side).
//!
//! # Dense output and its error control
//!
//! Outputs come from the step's interpolant (order 3; order 4 for Rodas5P) at every requested
//! time inside the step; the integrator does not stop at them. On a stiff quasi-static
//! solution the step error is tiny and the steps grow long, and the interpolant between the
//! step points can then be far less accurate than the step values (measured: 2e-3 against
//! 1e-6 on Prothero–Robinson with λ = 1e5 at rtol 1e-6). So, when an output lies inside a
//! step, the interpolant's residual at the middle of the step, mapped to a state error by
//! the iteration matrix (Steinebach's residual control, `Rodas5Pr` in OrdinaryDiffEq.jl),
//! joins the error test (`dense_error`; one right-hand side per step). The driver tells the
//! stepper the next output time ([`Stepper::step`]) for this test.
//!
//! # Kinks of the right-hand side
//!
//! A system may name switching functions ([`OdeSystem::switching`]: the damper's valve
//! pressure differences at 0 and ±pk, the tyre contact, the stops) whose sign changes are kinks
//! of `f`. At every rejected attempt the stepper checks them at the attempt's end and counts a
//! sign change (`SolverStats::rejected_at_kinks`). With `SolverOptions::kink_events` it also
//! bisects the attempt's dense output for the first sign change (to 1e-12 of the step: the part
//! of the retry past the kink is integrated with the other side's Jacobian, so the bracket must
//! be tight) and retries the step to just past it, at most three times per step; after an
//! accepted retry the next step is at least the one first tried. Off by default: on the damper
//! it does not pay (measured in `docs/performance.md`, valve kinks).
//!
//! # Linear algebra and memory
//!
//! [`DenseLu`] (a hand-written dense LU with partial pivoting) on the `n × n` iteration
//! matrix. The work arrays are sized at compile time for `N` states (`N ≤` [`MAX_DIM`],
//! chosen when `solve` is called), on the stack: nothing is allocated while stepping, and the
//! small loops unroll.
//!
//! # Files
//!
//! The tableaus are in [`tableau`]; the stepping ([`Rosenbrock`], a [`Stepper`]) is here, and
//! its outputs come from the driver loop shared with diffsol's methods
//! ([`crate::ode::drive`]).

// Index loops mirror the formulas (`Σ_j a_ij U_j` over state `i`).
#![allow(clippy::needless_range_loop)]

pub mod tableau;

pub use tableau::{MAX_STAGES, RODAS4, RODAS4P2, RODAS5P, TABLEAUS, Tableau};

use std::iter::Peekable;

use crate::error::{InvalidValue, SimError};
use crate::ode::Ivp;
use crate::ode::driver::{Sink, Stepper, drive};
use crate::ode::lu::DenseLu;
use crate::ode::options::SolverOptions;
use crate::ode::stats::SolverStats;
use crate::ode::system::{MAX_SWITCHING, OdeSystem};

/// Step-size ratio limits and safety factor of `rodas.f` (`FAC1 = 5`, `FAC2 = 1/6`,
/// `SAFE = 0.9`): `0.2 ≤ h_new/h ≤ 6`.
const SHRINK_MIN: f64 = 0.2;
const GROW_MAX: f64 = 6.0;
const SAFETY: f64 = 0.9;

/// Factor applied to the step after a non-finite result or a singular iteration matrix.
const NON_FINITE_SHRINK: f64 = 0.25;

/// Largest system the native methods take: the work arrays are sized at compile time (`N`
/// states), which lets the compiler unroll the small loops of the LU and the stages.
pub const MAX_DIM: usize = 12;
/// `x^(1/p)` for the step-size controller: two square roots for the order-4 methods (the
/// same value as `powf(0.25)` to within a rounding, at a fraction of a `pow`, which the
/// controller takes two to three times a step), `powf` otherwise.
#[inline]
fn root(x: f64, p: u32) -> f64 {
    match p {
        4 => x.sqrt().sqrt(),
        _ => x.powf(1.0 / f64::from(p)),
    }
}

/// The tolerances of one integration: per state the absolute `atol` (in the state's unit)
/// and the relative `rtol` [–].
#[derive(Debug, Clone, Copy)]
struct Tolerances<const N: usize> {
    atol: [f64; N],
    rtol: f64,
}

impl<const N: usize> Tolerances<N> {
    /// Weighted RMS norm `sqrt(mean((v_i / sk_i)²))`, `sk_i = atol_i + rtol · max(|a_i|,
    /// |b_i|)`.
    #[inline]
    fn norm(&self, v: &[f64; N], a: &[f64; N], b: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let e = v[i] / (self.atol[i] + self.rtol * a[i].abs().max(b[i].abs()));
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    }
}

/// Work arrays of one integration, on the stack: nothing is allocated while stepping.
struct Work<const N: usize> {
    /// State at the step start, and the new state.
    y: [f64; N],
    y_new: [f64; N],
    /// `f(t, y)` and `∂f/∂t` at the step start.
    f0: [f64; N],
    f_t: [f64; N],
    /// Argument of the last stage evaluated.
    arg: [f64; N],
    /// Stage solutions `U_i`.
    u: [[f64; N]; MAX_STAGES],
    /// Jacobian at the step start (row-major), and the LU factors of `W` of the last
    /// attempt (no usable factors after an attempt whose `W` was singular: the next attempt
    /// factorises again).
    jac: [[f64; N]; N],
    lu: DenseLu<N>,
    /// Dense-output coefficients `K₁, K₂, K₃` of the last accepted step.
    dense: [[f64; N]; 3],
}

impl<const N: usize> Work<N> {
    fn new() -> Self {
        Self {
            y: [0.0; N],
            y_new: [0.0; N],
            f0: [0.0; N],
            f_t: [0.0; N],
            arg: [0.0; N],
            u: [[0.0; N]; MAX_STAGES],
            jac: [[0.0; N]; N],
            lu: DenseLu::identity(),
            dense: [[0.0; N]; 3],
        }
    }
}
/// A native Rosenbrock method at work on one system of `N` states: the [`Stepper`] that
/// [`crate::ode::solve`] drives for [`crate::ode::Method::Rodas4`],
/// [`crate::ode::Method::Rodas4P2`] and [`crate::ode::Method::Rodas5P`]. Step-size control,
/// dense output and its error control as in the module documentation.
pub struct Rosenbrock<'a, S: OdeSystem + ?Sized, const N: usize> {
    tab: &'static Tableau,
    system: &'a S,
    tol: Tolerances<N>,
    /// `min(max_step, t_end − t0)` [s].
    h_max: f64,
    t_end: f64,
    max_steps: usize,
    st: SolverStats,
    w: Work<N>,
    /// The current time and, for the dense output, the start of the last accepted step [s].
    t: f64,
    t_old: f64,
    /// The state at the start of the last accepted step.
    y_old: [f64; N],
    /// The step to try next [s].
    h: f64,
    /// The controller's exponent `1/p` as the order `p`: the error estimate is of order
    /// `p − 1`, its size `∝ h^p` (see [`root`]).
    order: u32,
    /// Gustafsson's predictive controller: step and error of the last accepted step.
    h_acc: f64,
    err_acc: f64,
    rejected_last: bool,
    /// `w.f0` is still that of the previous step's start: evaluated at the start of the next
    /// step (after the driver's `check_step` and outputs, as the loop always did).
    f0_stale: bool,
    /// The system's switching functions (how many, at most [`MAX_SWITCHING`]) and whether
    /// a rejected step retries to the first kink inside it (`SolverOptions::kink_events`).
    n_switching: usize,
    kink_events: bool,
}

impl<'a, const N: usize> Rosenbrock<'a, dyn OdeSystem + 'a, N> {
    /// Starts the method `tab` on `ivp` (its system at `(t0, y0)` towards `t_end`): evaluates
    /// `f(t0, y0)` and Hairer's starting step (one more right-hand side). `y0` and `atol` have
    /// `N` entries; `options` gives `rtol`, `max_step` and `max_steps` (validated by the
    /// caller, as [`crate::ode::solve`] does).
    pub fn new(tab: &'static Tableau, ivp: &Ivp<'a>, options: &SolverOptions) -> Self {
        let Ivp {
            system,
            t0,
            y0,
            t_end,
            atol,
        } = *ivp;
        let tol = Tolerances {
            atol: std::array::from_fn(|i| atol[i]),
            rtol: options.rtol,
        };
        let h_max = options.max_step.unwrap_or(f64::INFINITY).min(t_end - t0);
        let mut st = SolverStats::default();
        let mut w = Work::<N>::new();
        w.y.copy_from_slice(y0);
        system.rhs(t0, &w.y, &mut w.f0);
        st.rhs_evals += 1;
        let h = initial_step(system, t0, &mut w, &tol, h_max, tab.order);
        st.rhs_evals += 1;
        Self {
            tab,
            system,
            tol,
            h_max,
            t_end,
            max_steps: options.max_steps,
            st,
            y_old: w.y,
            w,
            t: t0,
            t_old: t0,
            h,
            order: tab.order,
            h_acc: h,
            err_acc: 1.0,
            rejected_last: false,
            f0_stale: false,
            // a system with more switching functions than the stepper keeps is treated as one
            // without (no counts, no events) rather than read past its functions
            n_switching: match system.n_switching() {
                n if n <= MAX_SWITCHING => n,
                _ => 0,
            },
            kink_events: options.kink_events,
        }
    }
}

impl<S: OdeSystem + ?Sized, const N: usize> Stepper for Rosenbrock<'_, S, N> {
    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.w.y
    }

    fn step(&mut self, next_output: Option<f64>) -> Result<(), SimError> {
        let (tab, system, h_max, t_end, order) =
            (self.tab, self.system, self.h_max, self.t_end, self.order);
        let tol = &self.tol;
        let st = &mut self.st;
        let w = &mut self.w;
        let t = self.t;
        let mut h = self.h;
        if st.steps >= self.max_steps as u64 {
            return Err(SimError::Integrator {
                time: t,
                reason: format!("more than max_steps = {} steps needed", self.max_steps),
            });
        }
        // f (unless the start's, from `new`), the Jacobian and ∂f/∂t at the step start, in
        // one call; the Jacobian and ∂f/∂t are kept through rejections
        st.jac_evals += 1;
        let analytic_ft = if self.f0_stale {
            self.f0_stale = false;
            st.rhs_evals += 1;
            system.rhs_jacobian_and_time_derivative(
                t,
                &w.y,
                &mut w.f0,
                w.jac.as_flattened_mut(),
                &mut w.f_t,
            )
        } else {
            system.jacobian_and_time_derivative(t, &w.y, w.jac.as_flattened_mut(), &mut w.f_t)
        };
        if !analytic_ft {
            // forward difference, as in rodas.f
            let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
            let mut f1 = [0.0; N];
            system.rhs(t + dt, &w.y, &mut f1);
            st.rhs_evals += 1;
            for i in 0..N {
                w.f_t[i] = (f1[i] - w.f0[i]) / dt;
            }
        }

        // the switching functions at the step start (evaluated at the first rejection), the
        // step first tried, and whether the attempt is a retry to a located kink
        let mut g0: Option<[f64; MAX_SWITCHING]> = None;
        let mut h_first = f64::NAN;
        let mut kink_retry = false;
        let mut retries_left = MAX_KINK_RETRIES;
        let kinks = Kinks {
            n: self.n_switching,
            locate: self.kink_events,
        };
        loop {
            // the step: never over max_step, stretched to the end if that is close
            let left = t_end - t;
            h = h.min(h_max);
            if h_first.is_nan() {
                h_first = h;
            }
            let last = left <= h_max && h * 1.0001 >= left;
            if last {
                h = left;
            }
            if h <= 10.0 * f64::EPSILON * t.abs().max(h_max.min(1.0)) {
                return Err(SimError::Integrator {
                    time: t,
                    reason: format!("step size underflow (h = {h:e} s)"),
                });
            }

            let ok = attempt(tab, system, t, h, w, st);
            let err = if ok {
                tol.norm(&w.u[tab.stages - 1], &w.y, &w.y_new)
            } else {
                f64::NAN
            };
            if !(err.is_finite() && w.y_new.iter().all(|v| v.is_finite())) {
                // a singular iteration matrix or a non-finite result: retry smaller
                st.rejected_steps += 1;
                st.kink_retries_rejected += u64::from(kink_retry);
                kink_retry = false;
                self.rejected_last = true;
                h *= NON_FINITE_SHRINK;
                continue;
            }
            // h_new = h / fac, fac = clamp(err^(1/p) / SAFETY, 1/6, 5)
            let mut fac = (root(err, order) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
            if err > 1.0 {
                st.rejected_steps += 1;
                st.kink_retries_rejected += u64::from(kink_retry);
                self.rejected_last = true;
                let rejected = RejectedAttempt {
                    t,
                    h,
                    may_retry: retries_left > 0,
                    dense_ready: false,
                };
                let kink = kinks.at_rejection(tab, system, rejected, w, st, &mut g0);
                h = retry_step(kink, h, fac, &mut kink_retry, &mut retries_left);
                continue;
            }
            // dense output of the step
            dense_coefficients(tab, w);
            let output_inside = next_output.is_some_and(|to| to < t + h);
            if output_inside {
                let e = dense_error(system, t, h, w, tol, st);
                if e > 1.0 {
                    st.rejected_steps += 1;
                    st.kink_retries_rejected += u64::from(kink_retry);
                    self.rejected_last = true;
                    let rejected = RejectedAttempt {
                        t,
                        h,
                        may_retry: retries_left > 0,
                        dense_ready: true,
                    };
                    let kink = kinks.at_rejection(tab, system, rejected, w, st, &mut g0);
                    let fac_e = (root(e, order) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
                    h = retry_step(kink, h, fac_e, &mut kink_retry, &mut retries_left);
                    continue;
                }
                let q = (root(e, order) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
                fac = fac.max(q);
            }
            if st.steps > 0 {
                let gus = (self.h_acc / h) * root(err * err / self.err_acc, order) / SAFETY;
                fac = fac.max(gus.clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN));
            }
            self.h_acc = h;
            self.err_acc = err.max(1e-2);
            st.steps += 1;

            self.t_old = t;
            self.t = if last { t_end } else { t + h };
            self.y_old = w.y;
            w.y = w.y_new;
            let mut h_new = h / fac;
            if kink_retry {
                // past the kink the solution is smooth again: the step tried before it
                h_new = h_new.max(h_first);
            } else if self.rejected_last {
                h_new = h_new.min(h);
            }
            self.rejected_last = false;
            self.h = h_new;
            // f(t, y) of the next step's start: evaluated when that step begins
            self.f0_stale = true;
            return Ok(());
        }
    }

    #[inline]
    fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), SimError> {
        let (t_old, w) = (self.t_old, &self.w);
        let th = ((t - t_old) / (self.t - t_old)).clamp(0.0, 1.0);
        for i in 0..N {
            let k = w.dense[0][i] + th * (w.dense[1][i] + th * w.dense[2][i]);
            // = (1 − θ) y₀ + θ (y₁ + (1 − θ) K), written so that a state at rest
            // (y₁ = y₀, K = 0) is reproduced exactly
            y[i] = self.y_old[i] + th * ((w.y[i] - self.y_old[i]) + (1.0 - th) * k);
        }
        Ok(())
    }

    fn stats(&self) -> SolverStats {
        self.st
    }
}

/// Integrates `ivp` with the Rosenbrock method `tab`, emitting every output time of
/// `outputs` (increasing) from the dense output of the step that contains it; arguments as
/// [`crate::ode::solve`], which validates them and calls this for the native methods. At most
/// [`MAX_DIM`] states.
pub(crate) fn solve<I: Iterator<Item = f64>>(
    tab: &'static Tableau,
    ivp: &Ivp<'_>,
    outputs: &mut Peekable<I>,
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    macro_rules! sized {
        ($($n:literal)*) => {
            match ivp.y0.len() {
                $($n => drive(
                    &mut Rosenbrock::<_, $n>::new(tab, ivp, options),
                    ivp, outputs, sink, &options.cancel,
                ),)*
                n => Err(SimError::Setting(InvalidValue::new("method", n, format!(
                        "a system of at most {MAX_DIM} states for {} (use Bdf)",
                        tab.name
                    )))),
            }
        };
    }
    sized!(1 2 3 4 5 6 7 8 9 10 11 12)
}

/// Fraction of a rejected step to which the located kink is bracketed. (The part of the retry past the kink is integrated with the Jacobian of its other side,
/// an error of about the jump of `f'` times the square of that part, so the bracket is
/// narrow: at rtol 1e-8 a bracket of 1/1024 of the step made every retry fail.) A rejected
/// retry may be retried again to a kink located on its own, more accurate, dense output, at
/// most [`MAX_KINK_RETRIES`] times per step.
const KINK_TOL: f64 = 1e-12;
const MAX_KINK_RETRIES: u32 = 3;
/// A kink located within this fraction of either end of a rejected step is not retried to.
const KINK_EDGE: f64 = 0.01;

/// The step to try after a rejected attempt of size `h`: the retry to a located kink (one of
/// the step's retries used up), or the controller's `h / fac`; `kink_retry` records which.
#[inline]
fn retry_step(
    kink: Option<f64>,
    h: f64,
    fac: f64,
    kink_retry: &mut bool,
    retries_left: &mut u32,
) -> f64 {
    *kink_retry = kink.is_some();
    match kink {
        Some(h_kink) => {
            *retries_left -= 1;
            h_kink
        }
        None => h / fac,
    }
}

/// A rejected attempt as [`Kinks::at_rejection`] reads it.
#[derive(Debug, Clone, Copy)]
struct RejectedAttempt {
    /// Its start [s].
    t: f64,
    /// Its step [s].
    h: f64,
    /// Whether a retry to a kink inside it may still be made.
    may_retry: bool,
    /// Whether the attempt's dense-output coefficients are in the work arrays.
    dense_ready: bool,
}

/// What the stepper does about the system's switching functions.
struct Kinks {
    /// How many the system has.
    n: usize,
    /// Whether a rejected step is retried to the first kink inside it.
    locate: bool,
}

impl Kinks {
    /// At the rejected attempt `a` (stages and `w.y_new` in `w`; the dense coefficients too
    /// if `a.dense_ready`): counts it in `rejected_at_kinks` if a switching function changed
    /// sign over it, and, when kinks are located and `a.may_retry`, returns the step to
    /// retry: to just past a sign change on the attempt's dense output (the first, unless a
    /// function changes sign twice inside it), bracketed by bisection to [`KINK_TOL`] of the
    /// step; `None` for a change within [`KINK_EDGE`] of either end.
    /// `g0` caches the switching functions at `(a.t, w.y)`.
    fn at_rejection<const N: usize, S: OdeSystem + ?Sized>(
        &self,
        tab: &Tableau,
        system: &S,
        a: RejectedAttempt,
        w: &mut Work<N>,
        st: &mut SolverStats,
        g0: &mut Option<[f64; MAX_SWITCHING]>,
    ) -> Option<f64> {
        let RejectedAttempt {
            t,
            h,
            may_retry,
            dense_ready,
        } = a;
        let n = self.n;
        if n == 0 || !w.y_new.iter().all(|v| v.is_finite()) {
            return None;
        }
        let g_start = *g0.get_or_insert_with(|| {
            let mut g = [0.0; MAX_SWITCHING];
            system.switching(t, &w.y, &mut g[..n]);
            g
        });
        let mut g = [0.0; MAX_SWITCHING];
        let changed = |g: &[f64; MAX_SWITCHING]| (0..n).any(|k| (g[k] > 0.0) != (g_start[k] > 0.0));
        system.switching(t + h, &w.y_new, &mut g[..n]);
        if !changed(&g) {
            return None;
        }
        st.rejected_at_kinks += 1;
        if !(self.locate && may_retry) {
            return None;
        }
        if !dense_ready {
            dense_coefficients(tab, w);
        }
        // bisection for a change of sign of any function on the dense output
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut y = [0.0; N];
        while hi - lo > KINK_TOL {
            let mid = 0.5 * (lo + hi);
            dense_state(w, mid, &mut y);
            system.switching(t + mid * h, &y, &mut g[..n]);
            if changed(&g) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        // a kink at the very start (a switching function at zero there) or at the very end
        // is left to the error controller: a retry would be a hundredth of the step, or the
        // same step again
        if hi < KINK_EDGE {
            st.kinks_at_start += 1;
            return None;
        }
        if hi > 1.0 - KINK_EDGE {
            return None;
        }
        st.kink_retries += 1;
        Some(hi * h)
    }
}

/// The dense output `y(θ)` of the attempt in `w` (from `w.y` to `w.y_new`, coefficients
/// `w.dense`) at the fraction `th` of the step.
#[inline]
fn dense_state<const N: usize>(w: &Work<N>, th: f64, y: &mut [f64; N]) {
    for i in 0..N {
        let k = w.dense[0][i] + th * (w.dense[1][i] + th * w.dense[2][i]);
        y[i] = w.y[i] + th * ((w.y_new[i] - w.y[i]) + (1.0 - th) * k);
    }
}

/// The dense-output coefficients `K₁, K₂, K₃` of the step just computed.
fn dense_coefficients<const N: usize>(tab: &Tableau, w: &mut Work<N>) {
    for (k, weights) in tab.dense.iter().enumerate() {
        let mut d = [0.0; N];
        for (j, &c) in weights[..tab.stages].iter().enumerate() {
            if c != 0.0 {
                for i in 0..N {
                    d[i] += c * w.u[j][i];
                }
            }
        }
        w.dense[k] = d;
    }
}

/// Error estimate of the dense output at the middle of the step, in the norm of the step
/// error: the residual `r = f(t + h/2, y(½)) − ẏ(½)` of the interpolant, mapped to a state
/// error by the iteration matrix, `W⁻¹ r` (≈ `r/λ` for a stiff component, `hγ r` for a
/// slow one), as in Steinebach's residual control of Rodas5P (`Rodas5Pr`). One right-hand
/// side and one solve per step.
fn dense_error<const N: usize, S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    h: f64,
    w: &mut Work<N>,
    tol: &Tolerances<N>,
    st: &mut SolverStats,
) -> f64 {
    // y(θ) = y₀ + θ (Δ + (1 − θ) K(θ)), K(θ) = K₁ + θ K₂ + θ² K₃, Δ = y₁ − y₀; at θ = ½:
    // y = y₀ + Δ/2 + (K₁ + K₂/2 + K₃/4)/4, dy/dθ = Δ + (K₂ + K₃)/4
    let [k1, k2, k3] = w.dense;
    let mut y_mid = [0.0; N];
    let mut r = [0.0; N];
    for i in 0..N {
        let d = w.y_new[i] - w.y[i];
        y_mid[i] = w.y[i] + 0.5 * d + 0.25 * (k1[i] + 0.5 * k2[i] + 0.25 * k3[i]);
        r[i] = (d + 0.25 * (k2[i] + k3[i])) / h;
    }
    let mut f = [0.0; N];
    system.rhs(t + 0.5 * h, &y_mid, &mut f);
    st.rhs_evals += 1;
    for i in 0..N {
        r[i] = f[i] - r[i];
    }
    w.lu.solve(&mut r);
    tol.norm(&r, &w.y, &y_mid)
}

/// One step of size `h` from `(t, w.y)` with `w.f0`, `w.jac`, `w.f_t` of that point: fills
/// the stages `w.u` and `w.y_new`. Returns `false` if the iteration matrix is singular.
fn attempt<const N: usize, S: OdeSystem + ?Sized>(
    tab: &Tableau,
    system: &S,
    t: f64,
    h: f64,
    w: &mut Work<N>,
    st: &mut SolverStats,
) -> bool {
    // W = I/(hγ) − J
    st.lu_factorizations += 1;
    if w.lu.factor_shifted(&w.jac, 1.0 / (h * tab.gamma)).is_err() {
        return false;
    }
    let inv_h = 1.0 / h;
    for s in 0..tab.stages {
        let mut us = [0.0; N];
        if s == 0 {
            us = w.f0;
        } else {
            let mut arg = w.y;
            for j in 0..s {
                let a = tab.a[s][j];
                if a != 0.0 {
                    for i in 0..N {
                        arg[i] += a * w.u[j][i];
                    }
                }
            }
            system.rhs(t + tab.alpha[s] * h, &arg, &mut us);
            st.rhs_evals += 1;
            for j in 0..s {
                let c = tab.c[s][j] * inv_h;
                for i in 0..N {
                    us[i] += c * w.u[j][i];
                }
            }
            w.arg = arg;
        }
        if tab.gamma_i[s] != 0.0 {
            let hd = h * tab.gamma_i[s];
            for i in 0..N {
                us[i] += hd * w.f_t[i];
            }
        }
        w.lu.solve(&mut us);
        w.u[s] = us;
    }
    // y₁ = (argument of the last stage) + U_s
    let last = &w.u[tab.stages - 1];
    for i in 0..N {
        w.y_new[i] = w.arg[i] + last[i];
    }
    true
}

/// Starting step after Hairer, Nørsett & Wanner, *Solving ODEs I*, Sect. II.4: the step for
/// which an explicit Euler step would make a local error of 1 % of the tolerance, with one
/// extra right-hand side (the caller counts it), capped by `h_max`.
fn initial_step<const N: usize, S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    w: &mut Work<N>,
    tol: &Tolerances<N>,
    h_max: f64,
    order: u32,
) -> f64 {
    // the step-error norm, its scale from the state at the start alone (for y, f and their
    // difference alike)
    let y = w.y;
    let norm = |v: &[f64; N]| tol.norm(v, &y, &y);
    let d0 = norm(&w.y);
    let d1 = norm(&w.f0);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(h_max);
    let mut arg = [0.0; N];
    for i in 0..N {
        arg[i] = w.y[i] + h0 * w.f0[i];
    }
    let mut f1 = [0.0; N];
    system.rhs(t + h0, &arg, &mut f1);
    for i in 0..N {
        f1[i] -= w.f0[i];
    }
    let d2 = norm(&f1) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / f64::from(order + 1))
    };
    let h = (100.0 * h0).min(h1).min(h_max);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6f64.min(h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::Exponential;

    /// One step of size 1 on `y' = z y` from `y = 1`: the stability function `R(z)`.
    fn stability(tab: &'static Tableau, z: f64) -> f64 {
        let sys = Exponential { lambda: z };
        let mut w = Work::<1>::new();
        w.y[0] = 1.0;
        w.f0[0] = z;
        w.jac[0][0] = z;
        assert!(attempt(
            tab,
            &sys,
            0.0,
            1.0,
            &mut w,
            &mut SolverStats::default()
        ));
        w.y_new[0]
    }

    #[test]
    fn the_controllers_root_is_the_power_to_within_a_rounding() {
        for x in [1e-12_f64, 3.7e-5, 0.5, 1.0, 2.0, 81.0, 6.2e7] {
            for p in [3, 4, 5] {
                let exact = x.powf(1.0 / f64::from(p));
                let r = root(x, p);
                assert!(
                    (r - exact).abs() <= 4.0 * f64::EPSILON * exact,
                    "{x} {p}: {r} {exact}"
                );
            }
        }
        assert_eq!(root(16.0, 4), 2.0);
    }

    #[test]
    fn the_stability_functions_have_the_order_and_vanish_at_infinity() {
        for tab in TABLEAUS {
            // R(z) − e^z = O(z^(p+1)): halving z divides the error by at least 2^(p+1)
            // (Rodas5P's R matches e^z one order further than required)
            let (z1, z2) = (-0.2, -0.1);
            let e1 = (stability(tab, z1) - z1.exp()).abs();
            let e2 = (stability(tab, z2) - z2.exp()).abs();
            let order = (e1 / e2).log2() - 1.0;
            assert!(
                order > f64::from(tab.order) - 0.3 && order < f64::from(tab.order) + 1.3,
                "{}: order {order}",
                tab.name
            );
            // L-stable (stiffly accurate): R(−∞) = 0, and |R| < 1 on the negative axis
            assert!(stability(tab, -1e12).abs() < 1e-9, "{}", tab.name);
            for z in [-0.5, -2.0, -10.0, -100.0] {
                assert!(stability(tab, z).abs() < 1.0, "{} at {z}", tab.name);
            }
        }
    }
}
