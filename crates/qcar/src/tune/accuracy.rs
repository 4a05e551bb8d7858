//! The accuracy check of a study run at its own solver tolerance (`solver_rtol`, looser than
//! its scenarios' to be faster): the recommended tunings (the knee and the best in each
//! objective) run again on every run of the study at [`REFERENCE_RTOL`], and per tuning each
//! objective's and constraint value's difference from the study's, relative to the larger
//! of the two magnitudes (0 when both are 0: a constraint such as the time on the bump stop
//! is often exactly 0). The study's numbers are within its accuracy when every difference is
//! at most [`TOLERANCE`].

use crate::error::Result;
use qcar_core::Env;
use serde::{Deserialize, Serialize};

use super::evaluate::Evaluation;
use super::study::Study;

/// The tolerance the recommended tunings are run again at: the reference solutions of
/// `docs/performance.md` use it too.
pub const REFERENCE_RTOL: f64 = 1e-10;

/// The largest relative difference from the reference that counts as within the study's
/// accuracy [–]: what a design decision needs (issue 29).
pub const TOLERANCE: f64 = 1e-4;

/// One value of a tuning, in the study and at the reference tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Compared {
    /// The objective's or constraint's name.
    pub name: String,
    /// The study's value (its units).
    pub study: f64,
    /// The value at [`REFERENCE_RTOL`].
    pub reference: f64,
    /// `|study − reference| / max(|study|, |reference|)` (0 when both are 0) [–].
    pub difference: f64,
}

/// The accuracy of one recommended tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Accuracy {
    /// The tuning's id (`g0012-c0022`).
    pub id: String,
    /// What it is in the summary (`knee`, `best comfort`).
    pub role: String,
    /// The study's solver tolerance (`solver_rtol`).
    pub study_rtol: f64,
    /// The tolerance of the re-run, [`REFERENCE_RTOL`].
    pub reference_rtol: f64,
    /// The objectives, then the constraints, compared.
    pub values: Vec<Compared>,
    /// The largest difference of `values` [–].
    pub largest: f64,
    /// Whether `largest` ≤ [`TOLERANCE`].
    pub within: bool,
    /// Why the re-run failed.
    pub error: Option<String>,
}

/// The relative difference of `a` from `b`: `|a − b| / max(|a|, |b|)`, 0 when both are 0.
pub fn difference(a: f64, b: f64) -> f64 {
    let scale = a.abs().max(b.abs());
    if scale == 0.0 {
        0.0
    } else {
        (a - b).abs() / scale
    }
}

/// The accuracy of `tunings` (`(role, evaluation)`, candidates evaluated without error). Empty
/// when the study has no `solver_rtol` (its runs are the scenarios' own); `None` when
/// `env.cancel` stopped it.
pub fn check(
    env: &Env,
    study: &Study,
    tunings: &[(String, &Evaluation)],
) -> Result<Option<Vec<Accuracy>>> {
    let Some(study_rtol) = study.file.solver_rtol else {
        return Ok(Some(Vec::new()));
    };
    if tunings.is_empty() {
        return Ok(Some(Vec::new()));
    }
    let mut reference = study.clone();
    for file in &mut reference.typed {
        file.solver.rtol = REFERENCE_RTOL;
    }
    let xs: Vec<Vec<f64>> = tunings.iter().map(|(_, e)| e.x.clone()).collect();
    let Some(evals) = super::evaluate::evaluate_points(env, &reference, &xs)? else {
        return Ok(None);
    };
    let names = study
        .objectives
        .iter()
        .map(|(m, _)| m.name.clone())
        .chain(study.constraints.iter().map(|c| c.measure.name.clone()));
    let names: Vec<String> = names.collect();
    Ok(Some(
        tunings
            .iter()
            .zip(&evals)
            .map(|((role, e), r)| {
                let values: Vec<Compared> = if r.error.is_some() {
                    Vec::new()
                } else {
                    names
                        .iter()
                        .zip(e.objectives.iter().chain(&e.constraints))
                        .zip(r.objectives.iter().chain(&r.constraints))
                        .map(|((name, &a), &b)| Compared {
                            name: name.clone(),
                            study: a,
                            reference: b,
                            difference: difference(a, b),
                        })
                        .collect()
                };
                let largest = values.iter().map(|v| v.difference).fold(0.0, f64::max);
                Accuracy {
                    id: e.id.clone(),
                    role: role.clone(),
                    study_rtol,
                    reference_rtol: REFERENCE_RTOL,
                    within: r.error.is_none() && largest <= TOLERANCE,
                    values,
                    largest,
                    error: r.error.clone(),
                }
            })
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_difference_is_relative_to_the_larger_magnitude() {
        assert_eq!(difference(0.0, 0.0), 0.0);
        assert_eq!(difference(1.0, 1.0), 0.0);
        assert!((difference(1.0001, 1.0) - 1e-4 / 1.0001).abs() < 1e-15);
        assert_eq!(difference(-2.0, 2.0), 2.0);
        // a constraint at 0 in one run and not the other: the whole of it
        assert_eq!(difference(0.0, 0.003), 1.0);
    }
}
