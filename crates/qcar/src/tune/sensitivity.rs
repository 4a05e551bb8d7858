//! The sensitivity of a study's objectives to its variables at a tuning (the knee): each
//! variable moved by ±[`STEP`] of its value, the others held, and the objectives'
//! normalised derivatives `S_ij = (∂f_i / ∂p_j) (p_j / f_i)`, central differences (one-sided
//! at a bound). `S = 0.5` reads: 1 % more of the variable, 0.5 % more of the objective.

use crate::error::Result;
use qcar_core::Env;
use serde::{Deserialize, Serialize};

use super::evaluate::Evaluation;
use super::study::Study;

/// The relative step of each variable [–]: 1 % of its value.
pub const STEP: f64 = 0.01;

/// The sensitivities at one tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    /// The tuning's id.
    pub id: String,
    /// `values[j][i]`: the normalised sensitivity of objective `i` to variable `j` [–]
    /// (`None` where a run failed or the objective is zero).
    pub values: Vec<Vec<Option<f64>>>,
}

/// The sensitivities of every objective to every variable at `at` (an evaluated tuning):
/// `2 · n_var` further evaluations of the study's scenarios. `None` when `env.cancel`
/// stopped it.
pub fn at(env: &Env, study: &Study, at: &Evaluation) -> Result<Option<Sensitivity>> {
    let n = study.n_var();
    let base: Vec<f64> = at.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    // the two points of each variable, in the unit cube, and their values
    let mut xs = Vec::with_capacity(2 * n);
    let mut steps = Vec::with_capacity(n);
    for (j, v) in study.file.variables.iter().enumerate() {
        let p = base[j];
        let lo = (p * (1.0 - STEP)).clamp(v.min, v.max);
        let hi = (p * (1.0 + STEP)).clamp(v.min, v.max);
        for value in [lo, hi] {
            let mut x = at.x.clone();
            x[j] = v.unit_of(value).unwrap_or(at.x[j]);
            xs.push(x);
        }
        steps.push((lo, hi));
    }
    let Some(evals) = super::evaluate::evaluate_points(env, study, &xs)? else {
        return Ok(None);
    };
    let mut values = Vec::with_capacity(n);
    for (j, (lo, hi)) in steps.iter().enumerate() {
        let (a, b) = (&evals[2 * j], &evals[2 * j + 1]);
        let row = (0..study.objectives.len())
            .map(|i| {
                let f = *at.objectives.get(i)?;
                let (fa, fb) = (*a.objectives.get(i)?, *b.objectives.get(i)?);
                let dp = hi - lo;
                (f != 0.0 && dp > 0.0 && a.error.is_none() && b.error.is_none())
                    .then(|| (fb - fa) / dp * base[j] / f)
            })
            .collect();
        values.push(row);
    }
    Ok(Some(Sensitivity {
        id: at.id.clone(),
        values,
    }))
}
