//! Bounded nonlinear least squares of the free parameters: Levenberg–Marquardt (the
//! `levenberg-marquardt` crate, a port of MINPACK's `lmder`) on unbounded internal
//! variables, a forward-difference Jacobian of the rig solves, and multi-start from a seeded
//! Latin hypercube.
//!
//! # Bounds
//! Each free parameter `p` works in its scale `q` (`ln p` or `p`), bounded to
//! `[q_lo, q_hi]`; the solver sees `u` with `q = q_lo + (q_hi − q_lo)(1 + sin u)/2`
//! (MINUIT's transform), so every trial point is inside the bounds. A parameter at a bound
//! has `dq/du = 0` there; the report marks it.
//!
//! # Jacobian
//! Forward differences in `q` with the step `h = 1e-4 (q_hi − q_lo)`, towards the inside of
//! the bounds; each column is one set of rig solves, the columns run in parallel. The solves
//! are deterministic, so the Jacobian (and the whole fit) is the same for any thread count.

use std::cell::RefCell;

use crate::error::{Error, Result};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::data::DataSet;
use crate::model::Model;
use crate::spec::{FreeParam, Scale};

/// Relative forward-difference step in a parameter's scale, as a fraction of its range.
pub const FD_STEP: f64 = 1e-4;
/// Distance of a start from the bounds, as a fraction of the range (`dq/du` vanishes at a
/// bound).
const START_MARGIN: f64 = 1e-3;

/// A free parameter's map between its value `p`, its scale `q` and the solver's `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Lower bound of `q`.
    pub lo: f64,
    /// Upper bound of `q`.
    pub hi: f64,
    /// Whether `q = ln p`.
    pub log: bool,
}

impl Transform {
    /// The transform of `free`.
    pub fn of(free: &FreeParam) -> Self {
        let log = free.scale() == Scale::Log;
        let q = |p: f64| if log { p.ln() } else { p };
        Self {
            lo: q(free.min),
            hi: q(free.max),
            log,
        }
    }
    /// `q` of the value `p`.
    pub fn q(&self, p: f64) -> f64 {
        if self.log { p.ln() } else { p }
    }
    /// The value of `q`.
    pub fn p(&self, q: f64) -> f64 {
        if self.log { q.exp() } else { q }
    }
    /// `q` of the solver's `u`.
    pub fn q_of_u(&self, u: f64) -> f64 {
        (self.lo + (self.hi - self.lo) * (1.0 + u.sin()) / 2.0).clamp(self.lo, self.hi)
    }
    /// The solver's `u` of `q` (in `[−π/2, π/2]`), kept off the bounds by a small margin.
    pub fn u_of_q(&self, q: f64) -> f64 {
        let m = START_MARGIN * (self.hi - self.lo);
        let q = q.clamp(self.lo + m, self.hi - m);
        (2.0 * (q - self.lo) / (self.hi - self.lo) - 1.0).asin()
    }
    /// `dq/du` at `u`.
    pub fn dq_du(&self, u: f64) -> f64 {
        (self.hi - self.lo) * u.cos() / 2.0
    }
    /// The forward-difference step in `q` at `q`, towards the inside.
    pub fn step(&self, q: f64) -> f64 {
        let h = FD_STEP * (self.hi - self.lo);
        if q + h > self.hi { -h } else { h }
    }
    /// Whether `q` is at a bound (within 1e-6 of the range).
    pub fn at_bound(&self, q: f64) -> bool {
        let m = 1e-6 * (self.hi - self.lo);
        q <= self.lo + m || q >= self.hi - m
    }
}

/// The outcome of one start.
#[derive(Debug, Clone, PartialEq)]
pub struct StartOutcome {
    /// Starting values (SI).
    pub start: Vec<f64>,
    /// Final values (SI).
    pub values: Vec<f64>,
    /// Sum of squared weighted residuals at the final values [N²].
    pub cost: f64,
    /// Residual evaluations of the solver.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub termination: String,
    /// The error that stopped this start (a failed simulation), if any.
    pub error: Option<String>,
}

/// A Jacobian in the scales `q` at `values`, one column per free parameter, computed in
/// parallel: `column(j, q, at)` differences the residuals `at(dq)` of parameter `j` moved
/// from its scale value `q` by `dq`.
fn jacobian_by(
    model: &Model,
    data: &[DataSet],
    transforms: &[Transform],
    values: &[f64],
    rows: usize,
    column: impl Fn(usize, f64, &dyn Fn(f64) -> Result<Vec<f64>>) -> Result<Vec<f64>> + Sync,
) -> Result<DMatrix<f64>> {
    let columns: Vec<Vec<f64>> = (0..values.len())
        .into_par_iter()
        .map(|j| {
            let tf = &transforms[j];
            let q = tf.q(values[j]);
            let at = |dq: f64| -> Result<Vec<f64>> {
                let mut shifted = values.to_vec();
                shifted[j] = tf.p(q + dq);
                model.residuals(&shifted, data)
            };
            column(j, q, &at)
        })
        .collect::<Result<_>>()?;
    Ok(DMatrix::from_fn(rows, values.len(), |i, j| columns[j][i]))
}

/// Forward-difference Jacobian in the scales `q` of the residuals at `values` (`r0` the
/// residuals there): one column per free parameter, computed in parallel.
pub fn jacobian_q(
    model: &Model,
    data: &[DataSet],
    transforms: &[Transform],
    values: &[f64],
    r0: &[f64],
) -> Result<DMatrix<f64>> {
    jacobian_by(model, data, transforms, values, r0.len(), |j, q, at| {
        let h = transforms[j].step(q);
        let r = at(h)?;
        Ok(r.iter().zip(r0).map(|(a, b)| (a - b) / h).collect())
    })
}

/// Central-difference Jacobian in the scales `q` at `values` (one-sided where a step would
/// leave the bounds), for the uncertainty at the optimum: its truncation error is `O(h²)`,
/// so an exact degeneracy of the model (β against every valve area) shows as a zero
/// eigenvalue, where the forward difference's `O(h)` error (about 5e-4 relative) would hide
/// it. Twice the solves of [`jacobian_q`], once per fit.
pub fn jacobian_q_central(
    model: &Model,
    data: &[DataSet],
    transforms: &[Transform],
    values: &[f64],
    r0: &[f64],
) -> Result<DMatrix<f64>> {
    jacobian_by(model, data, transforms, values, r0.len(), |j, q, at| {
        let tf = &transforms[j];
        let h = tf.step(q).abs();
        Ok(match (q + h <= tf.hi, q - h >= tf.lo) {
            (true, true) => {
                let (a, b) = (at(h)?, at(-h)?);
                a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * h)).collect()
            }
            (true, false) => {
                let a = at(h)?;
                a.iter().zip(r0).map(|(a, b)| (a - b) / h).collect()
            }
            _ => {
                let b = at(-h)?;
                r0.iter().zip(&b).map(|(a, b)| (a - b) / h).collect()
            }
        })
    })
}

/// The least-squares problem in the solver's variables `u`.
struct Problem<'a> {
    model: &'a Model,
    data: &'a [DataSet],
    transforms: &'a [Transform],
    u: DVector<f64>,
    /// The residuals of the last `u` evaluated (the solver re-sets a rejected step's `u`).
    cache: RefCell<Vec<(Vec<f64>, DVector<f64>)>>,
    /// The first failure of a simulation.
    error: RefCell<Option<String>>,
}

impl Problem<'_> {
    fn values(&self, u: &DVector<f64>) -> Vec<f64> {
        u.iter()
            .zip(self.transforms)
            .map(|(&u, tf)| tf.p(tf.q_of_u(u)))
            .collect()
    }

    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>> {
        let key: Vec<f64> = u.iter().copied().collect();
        if let Some((_, r)) = self.cache.borrow().iter().find(|(k, _)| *k == key) {
            return Some(r.clone());
        }
        match self.model.residuals(&self.values(u), self.data) {
            Ok(r) => {
                let r = DVector::from_vec(r);
                let mut cache = self.cache.borrow_mut();
                if cache.len() == 2 {
                    cache.remove(0);
                }
                cache.push((key, r.clone()));
                Some(r)
            }
            Err(e) => {
                self.error
                    .borrow_mut()
                    .get_or_insert(qcar_core::error::chain(&e).to_string());
                None
            }
        }
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.u)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals_at(&self.u)?;
        let values = self.values(&self.u);
        match jacobian_q(
            self.model,
            self.data,
            self.transforms,
            &values,
            r0.as_slice(),
        ) {
            Ok(mut j) => {
                for (c, (&u, tf)) in self.u.iter().zip(self.transforms).enumerate() {
                    let d = tf.dq_du(u);
                    j.column_mut(c).scale_mut(d);
                }
                Some(j)
            }
            Err(e) => {
                self.error
                    .borrow_mut()
                    .get_or_insert(qcar_core::error::chain(&e).to_string());
                None
            }
        }
    }
}

/// Runs the solver from `start` (SI values, inside the bounds).
pub fn solve_from(
    model: &Model,
    data: &[DataSet],
    transforms: &[Transform],
    start: &[f64],
) -> StartOutcome {
    let u0 = DVector::from_iterator(
        start.len(),
        start
            .iter()
            .zip(transforms)
            .map(|(&p, tf)| tf.u_of_q(tf.q(p))),
    );
    let problem = Problem {
        model,
        data,
        transforms,
        u: u0,
        cache: RefCell::new(Vec::new()),
        error: RefCell::new(None),
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-10)
        .with_xtol(1e-9)
        .with_gtol(1e-10)
        .with_patience(40)
        .minimize(problem);
    let values = problem.values(&problem.u);
    let error = problem.error.borrow().clone();
    let cost = match problem.residuals_at(&problem.u) {
        Some(r) if error.is_none() => r.norm_squared(),
        _ => f64::INFINITY,
    };
    StartOutcome {
        start: start.to_vec(),
        values,
        cost,
        evaluations: report.number_of_evaluations,
        termination: describe(&report.termination),
        error,
    }
}

/// Why the solver stopped, in words.
fn describe(t: &TerminationReason) -> String {
    match t {
        TerminationReason::Converged { ftol: true, .. } => "converged (cost)".into(),
        TerminationReason::Converged { .. } => "converged (step)".into(),
        TerminationReason::Orthogonal => "converged (gradient)".into(),
        TerminationReason::ResidualsZero => "converged (zero residuals)".into(),
        TerminationReason::LostPatience => "stopped: evaluation limit (40 (n + 1))".into(),
        TerminationReason::User(_) => "stopped: a simulation failed".into(),
        other => format!("stopped: {other:?}"),
    }
}

/// The starts of a fit: the starting damper's values, then `count − 1` points of a Latin
/// hypercube over the bounds in each parameter's scale, drawn with `seed`.
pub fn starts(
    free: &[FreeParam],
    transforms: &[Transform],
    first: &[f64],
    count: u32,
    seed: u64,
) -> Result<Vec<Vec<f64>>> {
    for (f, &v) in free.iter().zip(first) {
        if !(v >= f.min && v <= f.max) {
            return Err(Error::StartOutsideBounds {
                name: f.name.clone(),
                value: v,
                min: f.min,
                max: f.max,
            });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = (count as usize).saturating_sub(1);
    let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    // one stratum per start and parameter, shuffled per parameter
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(free.len());
    for tf in transforms {
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = ((unit() * (i + 1) as f64) as usize).min(i);
            strata.swap(i, j);
        }
        columns.push(
            strata
                .iter()
                .map(|&s| tf.p(tf.lo + (tf.hi - tf.lo) * (s as f64 + unit()) / n as f64))
                .collect(),
        );
    }
    let mut all = vec![first.to_vec()];
    all.extend((0..n).map(|k| columns.iter().map(|c| c[k]).collect()));
    Ok(all)
}

/// Runs every start in parallel; returns the outcomes in start order and the index of the
/// best (smallest cost; the first of equals).
pub fn multi_start(
    model: &Model,
    data: &[DataSet],
    transforms: &[Transform],
    starts: &[Vec<f64>],
    on_done: impl Fn(usize, &StartOutcome) + Sync,
) -> Result<(Vec<StartOutcome>, usize)> {
    let outcomes: Vec<StartOutcome> = starts
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let o = solve_from(model, data, transforms, s);
            on_done(k, &o);
            o
        })
        .collect();
    let best = outcomes
        .iter()
        .enumerate()
        .filter(|(_, o)| o.cost.is_finite())
        .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
        .map(|(k, _)| k)
        .ok_or_else(|| Error::EveryStartFailed {
            first: outcomes[0]
                .error
                .as_deref()
                .unwrap_or("no finite cost")
                .into(),
        })?;
    Ok((outcomes, best))
}
