//! The robustness of the recommended tunings (the knee and the best in each objective): each
//! tuning re-run with its variables spread by the study's `robustness.tolerance` (default
//! ±5 %, a production spread of valve areas) — every variable alone at −tol and +tol, then
//! `robustness.corners` seeded corners with every variable at ±tol — and, per objective,
//! the range over the band; per tuning, the worst constraint violation and the constraints a
//! point of the band breaks.

use crate::error::Result;
use qcar_core::Env;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::evaluate::Evaluation;
use super::study::Study;

/// The band of one tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// The tuning's id (`g0012-c0022`).
    pub id: String,
    /// What it is in the summary (`knee`, `best comfort`).
    pub role: String,
    /// The tuning's objectives (nominal).
    pub nominal: Vec<f64>,
    /// Each objective's lowest value over the band, the nominal point included.
    pub min: Vec<f64>,
    /// Each objective's highest value over the band.
    pub max: Vec<f64>,
    /// Points of the band evaluated (2 · n_var + corners) and how many failed.
    pub points: usize,
    /// Points that failed (their reason in `errors`).
    pub failed: usize,
    /// The largest total constraint violation over the band (0: every point feasible).
    pub worst_violation: f64,
    /// The constraints some point of the band breaks, by name.
    pub broken: Vec<String>,
    /// The first errors of failed points.
    pub errors: Vec<String>,
}

/// The points of the band around `values` (in the variables' units).
pub fn band_points(values: &[f64], tolerance: f64, corners: u32, seed: u64) -> Vec<Vec<f64>> {
    let n = values.len();
    let mut points = Vec::with_capacity(2 * n + corners as usize);
    for j in 0..n {
        for sign in [-1.0, 1.0] {
            let mut p = values.to_vec();
            p[j] *= 1.0 + sign * tolerance;
            points.push(p);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..corners {
        points.push(
            values
                .iter()
                .map(|v| {
                    let sign = if rng.next_u32() & 1 == 0 { -1.0 } else { 1.0 };
                    v * (1.0 + sign * tolerance)
                })
                .collect(),
        );
    }
    points
}

/// The bands of `tunings` (`(role, evaluation)`, each evaluated without error). `None`
/// when `env.cancel` stopped it; empty when the study's tolerance is 0.
pub fn bands(
    env: &Env,
    study: &Study,
    tunings: &[(String, &Evaluation)],
) -> Result<Option<Vec<Band>>> {
    let r = &study.file.robustness;
    if r.tolerance == 0.0 || tunings.is_empty() {
        return Ok(Some(Vec::new()));
    }
    let mut all = Vec::new();
    let mut spans = Vec::new();
    for (_, e) in tunings {
        let values: Vec<f64> = e.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        let points = band_points(&values, r.tolerance, r.corners, study.file.optimiser.seed);
        spans.push((all.len(), points.len()));
        all.extend(points);
    }
    let Some(evals) = super::evaluate::evaluate_values(env, study, &all)? else {
        return Ok(None);
    };
    let mut out = Vec::with_capacity(tunings.len());
    for ((role, e), (start, len)) in tunings.iter().zip(spans) {
        let band = &evals[start..start + len];
        let mut min = e.objectives.clone();
        let mut max = e.objectives.clone();
        let mut failed = 0;
        let mut worst_violation: f64 = 0.0;
        let mut broken = Vec::new();
        let mut errors = Vec::new();
        for b in band {
            if let Some(err) = &b.error {
                failed += 1;
                if errors.len() < 3 {
                    errors.push(err.clone());
                }
                continue;
            }
            for (i, f) in b.objectives.iter().enumerate() {
                min[i] = min[i].min(*f);
                max[i] = max[i].max(*f);
            }
            worst_violation = worst_violation.max(b.violation);
            for (c, v) in study.constraints.iter().zip(&b.constraints) {
                let out_of = c.min.is_some_and(|lo| *v < lo) || c.max.is_some_and(|hi| *v > hi);
                if out_of && !broken.contains(&c.measure.name) {
                    broken.push(c.measure.name.clone());
                }
            }
        }
        out.push(Band {
            id: e.id.clone(),
            role: role.clone(),
            nominal: e.objectives.clone(),
            min,
            max,
            points: len,
            failed,
            worst_violation,
            broken,
            errors,
        });
    }
    Ok(Some(out))
}
