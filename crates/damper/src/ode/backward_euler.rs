//! Backward-Euler substeps of a damper's internal states with the stroke and its velocity
//! given: the damper's share of a co-simulation with a fixed physics step (a rigid-body
//! engine moves the mechanics and needs the damper force once per step; `qcar-vehicle`'s
//! obstacle path).
//!
//! Over one step `Δt` from stroke `x_n` with the velocity `v` held, `m` substeps
//! `s_{k+1} = s_k + h ṡ(x_{k+1}, v, s_{k+1})`, `h = Δt / m`, `x_{k+1} = x_n + v (k+1) h`, each
//! solved by Newton's method on `(I − h ∂ṡ/∂s) Δs = −r` with [`DenseLu`] on stack arrays
//! (sized at compile time, at most [`MAX_DAMPER_STATES`] states). The Newton matrix is kept
//! over the iterations and substeps of a step while it contracts the iteration by at least
//! [`NEWTON_CONTRACTION`] per update (simplified Newton: the residual alone from
//! [`Damper::derivatives`]); a new one, with the residual, comes from one
//! [`Damper::derivatives_and_jacobian`] call at the step's first iterate and wherever the kept
//! one fails that test, after which the substep goes on by full Newton.

// Index loops mirror the formulas (`s_i += λ Δs_i` over state `i`).
#![allow(clippy::needless_range_loop)]

use crate::error::{InvalidValue, SimError};
use crate::model::{Damper, DamperJacobian};
use crate::ode::lu::DenseLu;

/// Most Newton updates of one damper substep (an update dropped by the contraction test,
/// [`NEWTON_CONTRACTION`], does not count).
pub const MAX_NEWTON: u32 = 80;

/// Newton's convergence test: the error left after an update below this fraction of every
/// state's scale (`Damper::state_scales`; 6e-3 Pa for the twin-tube's p0 = 6e5 Pa). Full
/// Newton converges quadratically, so the error left is below its update. The simplified
/// iteration leaves θ/(1 − θ) times its update (Hairer & Wanner, Solving ODEs II, IV.8), θ
/// its rate: the larger of the ratio of its last two updates and 0.3 times the rate before,
/// [`NEWTON_CONTRACTION`] at each new matrix (CVODE's rate estimate `crate`, which keeps a
/// fast-dying component of the error from hiding a slow one). On
/// `scenarios/kerb_strike.json` this takes 18 % fewer iterations than the update itself as
/// the test (19 742 against 23 965), with every metric within 2.9e-9 of full Newton at
/// 1e-13 (the update: 3.6e-10; the ratio alone, without the memory: 5.3e-7 at 21 % fewer).
/// A tolerance of 1e-10 took 23 % more iterations on the kerb strike (full Newton) for
/// changes below 1e-10 relative in every metric.
pub const NEWTON_TOL: f64 = 1e-8;

/// The largest contraction rate `‖Δs_{k+1}‖ / ‖Δs_k‖` accepted from a kept Newton matrix
/// (simplified Newton: the matrix of an earlier iterate, substep or step, the last update
/// measured in the state scales); above it the update is dropped and the matrix made anew at
/// the current iterate. Below it the error left after an update of size `Δ` is at most about
/// `θ/(1 − θ) Δ < Δ`, so the convergence test [`NEWTON_TOL`] means what it means for full
/// Newton.
pub const NEWTON_CONTRACTION: f64 = 0.25;

/// From this Newton iteration on (0-based) the update is halved, which breaks the 2-cycles
/// that a kink of the valve law (the second stage opening at `dp = pk`) can cause between
/// two iterates on either side of it.
pub const NEWTON_DAMPED_FROM: u32 = 10;

/// Most internal damper states the backward-Euler Newton iteration takes: its arrays are
/// sized at compile time, like the native Rosenbrock methods' (the twin-tube has 3).
pub const MAX_DAMPER_STATES: usize = 8;

/// One physics step of the stroke as [`DamperStepper::step`] holds it: from time `t` the
/// stroke starts at `x` and moves at the velocity `v`, held over `dt`, in `substeps`
/// backward-Euler substeps (`x_{k+1} = x + v (k+1) dt / substeps`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldStroke {
    /// Time of the step's start [s] (named by the errors).
    pub t: f64,
    /// Stroke at the step's start [m].
    pub x: f64,
    /// Stroke velocity, held over the step [m/s].
    pub v: f64,
    /// Step [s], > 0.
    pub dt: f64,
    /// Backward-Euler substeps of the step, ≥ 1.
    pub substeps: u32,
}

/// The damper's states over one physics step: `m` backward-Euler substeps of
/// `s_{k+1} = s_k + h ṡ(x_{k+1}, v, s_{k+1})`, `h = Δt / m`, `x_{k+1} = x_n + v (k+1) h`, each
/// by Newton's method on `(I − h ∂ṡ/∂s) Δs = −r`, with [`DenseLu`] on stack arrays (see the
/// module documentation).
#[derive(Debug, Clone)]
pub struct DamperStepper {
    n: usize,
    jac: DamperJacobian,
    scales: Vec<f64>,
    state_offset: usize,
}

impl DamperStepper {
    /// A stepper for `damper`'s states; `state_offset` is the index of the damper's first
    /// state in the caller's state vector, reported by [`SimError::NonFinite`] when an update
    /// is not finite. An error if the damper has more than [`MAX_DAMPER_STATES`] states.
    pub fn new(damper: &dyn Damper, state_offset: usize) -> Result<Self, SimError> {
        let n = damper.n_states();
        if n > MAX_DAMPER_STATES {
            return Err(SimError::Setting(InvalidValue::new(
                "damper",
                n,
                format!(
                    "a damper of at most {MAX_DAMPER_STATES} internal states for the \
                     backward-Euler damper stepper"
                ),
            )));
        }
        Ok(Self {
            n,
            jac: DamperJacobian::zeros(n),
            scales: damper.state_scales(),
            state_offset,
        })
    }

    /// Advances `s` over one step of the held motion `m` (its `substeps` backward-Euler
    /// substeps); returns the Newton iterations used. The errors name `m.t`: a singular
    /// Newton matrix, a non-finite update, or no convergence in [`MAX_NEWTON`] iterations.
    pub fn step(
        &mut self,
        damper: &dyn Damper,
        m: &HeldStroke,
        s: &mut [f64],
    ) -> Result<u64, SimError> {
        macro_rules! sized {
            ($($n:literal)*) => {
                match self.n {
                    0 => Ok(0),
                    $($n => self.step_n::<$n>(damper, m, s),)*
                    _ => unreachable!("checked in DamperStepper::new"),
                }
            };
        }
        sized!(1 2 3 4 5 6 7 8)
    }

    /// [`DamperStepper::step`] for a damper of `N` states.
    fn step_n<const N: usize>(
        &mut self,
        damper: &dyn Damper,
        m: &HeldStroke,
        s: &mut [f64],
    ) -> Result<u64, SimError> {
        let HeldStroke {
            t,
            x,
            v,
            dt,
            substeps,
        } = *m;
        let h = dt / f64::from(substeps);
        // the updates are measured in the state scales (their inverses: a product per state)
        let inv_scales: [f64; N] = std::array::from_fn(|i| 1.0 / self.scales[i]);
        // the damper's derivatives ṡ at the current iterate
        let mut f = [0.0; N];
        let mut s_old: [f64; N] = std::array::from_fn(|i| s[i]);
        let mut iters = 0;
        // the factorised Newton matrix I − h ∂ṡ/∂s, kept over the iterations and substeps of
        // this step while the iteration contracts (simplified Newton; made anew at each step:
        // kept over the steps as well, the kerb strike ran slower, its velocity changing at
        // every step); None: make a new one
        let mut newton: Option<DenseLu<N>> = None;
        let mut rate = NEWTON_CONTRACTION;
        for k in 0..substeps {
            let xk = x + v * h * f64::from(k + 1);
            let mut s_new = s_old;
            let mut converged = false;
            // the size of the last update applied, for the contraction rate
            let mut last = f64::INFINITY;
            // full Newton (a new matrix at every iterate) for the rest of this substep, once a
            // kept matrix failed the contraction test
            let mut full = false;
            // Newton's method; from the NEWTON_DAMPED_FROM-th update on the update is halved
            // (2-cycles at a kink of the valve law)
            let mut applied = 0;
            while applied < MAX_NEWTON {
                iters += 1;
                if full {
                    newton = None;
                }
                let (lu, fresh) = match newton {
                    Some(lu) => {
                        damper.derivatives(xk, v, &s_new, &mut f);
                        (lu, false)
                    }
                    None => {
                        damper.derivatives_and_jacobian(xk, v, &s_new, &mut f, &mut self.jac);
                        let a: [[f64; N]; N] = std::array::from_fn(|i| {
                            std::array::from_fn(|j| {
                                let id = if i == j { 1.0 } else { 0.0 };
                                id - h * self.jac.ds_ds[i * N + j]
                            })
                        });
                        let Ok(lu) = DenseLu::factor(a) else {
                            return Err(SimError::Integrator {
                                time: t,
                                reason: "singular Newton matrix in the damper's backward-Euler \
                                         substep"
                                    .into(),
                            });
                        };
                        newton = Some(lu);
                        rate = NEWTON_CONTRACTION;
                        (lu, true)
                    }
                };
                let mut r: [f64; N] = std::array::from_fn(|i| -(s_new[i] - s_old[i] - h * f[i]));
                lu.solve(&mut r);
                let worst = (0..N).fold(0.0_f64, |w, i| w.max(r[i].abs() * inv_scales[i]));
                if !worst.is_finite() {
                    return Err(SimError::NonFinite {
                        time: t,
                        index: self.state_offset,
                    });
                }
                if !fresh && worst > NEWTON_CONTRACTION * last {
                    // the kept matrix no longer contracts the iteration fast enough (a valve
                    // opened or closed since it was made): drop this update and go on by full
                    // Newton from the same iterate
                    full = true;
                    continue;
                }
                let lambda = if applied < NEWTON_DAMPED_FROM {
                    1.0
                } else {
                    0.5
                };
                for i in 0..N {
                    s_new[i] += lambda * r[i];
                }
                applied += 1;
                // the error left after this update: by full Newton (quadratic) below the
                // update; by a kept matrix, θ/(1 − θ) times the update, θ the rate estimate
                // (see NEWTON_TOL); a kept matrix's first update of a substep has no rate yet
                // (a matrix far from the current one can make it small without the iterate
                // being close); none after a zero update (a zero residual: the iterate solves
                // the substep whatever the matrix)
                let left = if fresh || worst == 0.0 {
                    worst
                } else if last.is_finite() {
                    rate = (0.3 * rate).max(worst / last);
                    rate / (1.0 - rate) * worst
                } else {
                    f64::INFINITY
                };
                last = worst;
                if left < NEWTON_TOL {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return Err(SimError::Integrator {
                    time: t,
                    reason: format!(
                        "damper Newton iteration did not converge in {MAX_NEWTON} iterations"
                    ),
                });
            }
            s_old = s_new;
        }
        s.copy_from_slice(&s_old);
        Ok(iters)
    }
}
