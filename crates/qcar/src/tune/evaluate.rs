//! From a generation's batch results to evaluations: each damper's objectives (weighted
//! means over their scenarios), constraint values (the worst over their scenarios) and total
//! violation, or the reason it failed. The same rows come from a local run (in memory) and
//! from `qcar batch`/`qcar merge` on a cluster (`results.json`, every number read back to its
//! bits), so both give the same evaluations.

use serde::{Deserialize, Serialize};

use super::damper::StudyDamper;
use super::front::Evaluated;
use super::spec::{Aggregate, Goal};
use super::study::{Bound, Study};
use crate::batch::{Case, Row, results::row};
use crate::error::Result;
use qcar_core::Env;

pub use super::measure_error::MeasureError;

/// One evaluated damper: a candidate of a generation or a reference tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// `g0003-c0007` (generation 3, candidate 7) or `ref-<label>`.
    pub id: String,
    /// The generation it was evaluated in (references: 0).
    pub generation: u64,
    /// Its point in the unit cube of the variables (empty for a reference).
    pub x: Vec<f64>,
    /// The variables' values [their units] (a reference: its value where a `value`
    /// variable's first parameter or a `scale` variable's ratio to the base can be read).
    pub values: Vec<Option<f64>>,
    /// The objectives in the study's order and units, as the user reads them (a `max`
    /// objective is not negated); empty when the evaluation failed.
    pub objectives: Vec<f64>,
    /// Each constraint's worst value over its scenarios (the lowest for a `min` bound, the
    /// highest for a `max` bound); empty when the evaluation failed. NaN for a bound that does
    /// not apply (a chamber pressure of a damper without chambers), `null` in the checkpoint.
    #[serde(with = "nan_as_null")]
    pub constraints: Vec<f64>,
    /// Total constraint violation, each bound's shortfall over the bound's magnitude summed
    /// over its scenarios [–]; 0: feasible.
    pub violation: f64,
    /// Why it failed (an invalid damper, a simulation error, a metric not defined); `null`
    /// when it ran.
    pub error: Option<String>,
}

/// A list of numbers whose NaN (a value that does not apply) is JSON's `null`, both ways:
/// serde_json writes a NaN as `null` and would refuse to read it back as a number.
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let v: Vec<Option<f64>> = v.iter().map(|x| Some(*x).filter(|x| !x.is_nan())).collect();
        v.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v = Vec::<Option<f64>>::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

impl Evaluation {
    /// Whether it ran and meets every constraint.
    pub fn feasible(&self) -> bool {
        self.error.is_none() && self.violation == 0.0
    }

    /// The optimiser's view: the objectives minimised (a `max` objective negated).
    pub fn as_evaluated(&self, study: &Study) -> Evaluated {
        Evaluated {
            x: self.x.clone(),
            objectives: self.minimised(study),
            violation: self.violation,
            failed: self.error.is_some(),
        }
    }

    /// The objectives as minimised quantities (`max` objectives negated); empty on failure.
    pub fn minimised(&self, study: &Study) -> Vec<f64> {
        self.objectives
            .iter()
            .zip(&study.objectives)
            .map(|(v, (_, goal))| match goal {
                Goal::Min => *v,
                Goal::Max => -*v,
            })
            .collect()
    }
}

/// Whether a batch row's error says the case was stopped or skipped by a signal (not a
/// result: the case must be run again).
pub fn interrupted_error(e: &str) -> bool {
    e.contains(": not run: the batch was interrupted") || e.contains(": interrupted by ")
}

/// The objectives, constraint values and violation of damper `k` from its rows (one per
/// scenario, in the study's order), or why it failed.
pub fn measure(study: &Study, rows: &[Row]) -> Result<(Vec<f64>, Vec<f64>, f64), MeasureError> {
    let n = study.scenarios.len();
    if rows.len() != n {
        return Err(MeasureError::RowCount {
            rows: rows.len(),
            scenarios: n,
        });
    }
    for (row, s) in rows.iter().zip(&study.runs) {
        if let Some(e) = &row.error {
            return Err(MeasureError::RunFailed {
                label: s.label.clone(),
                error: e.clone(),
            });
        }
    }
    let value = |s: usize, m: qcar_core::metrics::keys::Metric| -> Result<f64, MeasureError> {
        let label = || study.runs[s].label.clone();
        let outcome = rows[s]
            .metrics
            .as_ref()
            .ok_or_else(|| MeasureError::NoMetrics { label: label() })?;
        match m.value(outcome) {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(MeasureError::Undefined {
                label: label(),
                metric: m.key(),
            }),
        }
    };
    let mut objectives = Vec::with_capacity(study.objectives.len());
    for (m, goal) in &study.objectives {
        match m.aggregate {
            // `each` was expanded into one `mean` objective per scenario
            Aggregate::Mean | Aggregate::Each => {
                let (mut sum, mut weights) = (0.0, 0.0);
                for &s in &m.scenarios {
                    let w = study.runs[s].weight;
                    sum += w * value(s, m.metric)?;
                    weights += w;
                }
                objectives.push(sum / weights);
            }
            Aggregate::Worst => {
                let mut worst: Option<f64> = None;
                for &s in &m.scenarios {
                    let v = value(s, m.metric)?;
                    worst = Some(match (worst, goal) {
                        (None, _) => v,
                        (Some(w), Goal::Min) => w.max(v),
                        (Some(w), Goal::Max) => w.min(v),
                    });
                }
                objectives.push(worst.unwrap_or(f64::NAN));
            }
        }
    }
    let mut constraints = Vec::with_capacity(study.constraints.len());
    let mut violation = 0.0;
    for c in &study.constraints {
        // a bound on the chamber pressures does not apply to a damper that has none (a
        // linear or map reference in a twin-tube study): no value, no violation
        if is_pressure(c.measure.metric)
            && c.measure.scenarios.iter().all(|&s| {
                rows[s]
                    .metrics
                    .as_ref()
                    .is_some_and(|o| c.measure.metric.value(o).is_none())
            })
        {
            constraints.push(f64::NAN);
            continue;
        }
        let (worst, v) = bound_violation(c, |s| value(s, c.measure.metric))?;
        constraints.push(worst);
        violation += v;
    }
    Ok((objectives, constraints, violation))
}

/// Whether `m` is a chamber-pressure metric, which a damper without chambers does not have.
fn is_pressure(m: qcar_core::metrics::keys::Metric) -> bool {
    use qcar_core::metrics::keys::Metric;
    matches!(m, Metric::PressureMin | Metric::PressureMax)
}

/// A bound's worst value over its scenarios and its violation there.
fn bound_violation(
    c: &Bound,
    value: impl Fn(usize) -> Result<f64, MeasureError>,
) -> Result<(f64, f64), MeasureError> {
    let norm = |b: f64| if b == 0.0 { 1.0 } else { b.abs() };
    let mut worst: Option<(f64, f64)> = None; // (value, how far out)
    let mut violation = 0.0;
    for &s in &c.measure.scenarios {
        let v = value(s)?;
        let mut out = 0.0;
        if let Some(lo) = c.min {
            out += (lo - v).max(0.0) / norm(lo);
        }
        if let Some(hi) = c.max {
            out += (v - hi).max(0.0) / norm(hi);
        }
        violation += out;
        // the reported value: the one farthest out, else the nearest to a bound
        let closeness = match (c.min, c.max) {
            (Some(lo), None) => lo - v,
            (None, Some(hi)) => v - hi,
            (Some(lo), Some(hi)) => ((lo - v) / norm(lo)).max((v - hi) / norm(hi)),
            (None, None) => 0.0,
        };
        if worst.is_none_or(|(_, w)| closeness > w) {
            worst = Some((v, closeness));
        }
    }
    Ok((worst.map_or(f64::NAN, |(v, _)| v), violation))
}

/// Evaluates the dampers with the variables at `values` (in their units, beyond the bounds
/// if need be) the way a generation's candidates are evaluated, in this process: each
/// evaluation's `x` is empty. `None` when `env.cancel` stopped it.
pub fn evaluate_values(
    env: &Env,
    study: &Study,
    values: &[Vec<f64>],
) -> Result<Option<Vec<Evaluation>>> {
    let points = values
        .iter()
        .enumerate()
        .map(|(k, v)| Point {
            id: format!("v{k:06}"),
            damper: study.damper_with_values(v),
            x: Vec::new(),
            values: v.clone(),
        })
        .collect();
    evaluate_in_process(env, study, points)
}

/// Evaluates the points `xs` of the unit cube (a grid, a scan) the way a generation's
/// candidates are evaluated — the same batch, cases and measures — in this process. For
/// checks of the optimiser against a dense sampling; `None` when `env.cancel` stopped it.
pub fn evaluate_points(
    env: &Env,
    study: &Study,
    xs: &[Vec<f64>],
) -> Result<Option<Vec<Evaluation>>> {
    let points = xs
        .iter()
        .enumerate()
        .map(|(k, x)| Point {
            id: format!("p{k:06}"),
            damper: study.damper_at(x),
            x: x.clone(),
            values: study.values_at(x),
        })
        .collect();
    evaluate_in_process(env, study, points)
}

/// A damper to evaluate outside a generation: its id, the damper, its point in the unit
/// cube (empty beyond the bounds) and its variables' values.
struct Point {
    id: String,
    damper: StudyDamper,
    x: Vec<f64>,
    values: Vec<f64>,
}

/// The one body of [`evaluate_values`] and [`evaluate_points`]: every point on every
/// scenario as one batch of typed cases, measured as a generation's candidates are.
fn evaluate_in_process(
    env: &Env,
    study: &Study,
    points: Vec<Point>,
) -> Result<Option<Vec<Evaluation>>> {
    let dampers: Vec<(String, StudyDamper)> = points
        .iter()
        .map(|p| (p.id.clone(), p.damper.clone()))
        .collect();
    let typed = study.cases(&dampers);
    let cases: Vec<&Case> = typed.iter().collect();
    let results = crate::batch::run_cases(env, &cases, None, &|| {});
    if env.cancel.is_cancelled() {
        return Ok(None);
    }
    let rows: Vec<Row> = cases.iter().zip(&results).map(|(c, r)| row(c, r)).collect();
    let s = study.scenarios.len();
    Ok(Some(
        points
            .into_iter()
            .enumerate()
            .map(|(k, p)| {
                let (objectives, constraints, violation, error) =
                    match measure(study, &rows[k * s..(k + 1) * s]) {
                        Ok((o, c, viol)) => (o, c, viol, None),
                        Err(e) => (Vec::new(), Vec::new(), 0.0, Some(e.to_string())),
                    };
                Evaluation {
                    id: p.id,
                    generation: 0,
                    x: p.x,
                    values: p.values.into_iter().map(Some).collect(),
                    objectives,
                    constraints,
                    violation,
                    error,
                }
            })
            .collect(),
    ))
}
