//! The release check: the chosen tuning (the knee, else the best in the first objective) and
//! the references on every run of the study (each scenario at each load case), every road
//! scenario also at the study's `release.speed_factors` of its speed (the distance kept), with
//! the metrics a release is judged on — the time off the ground, the time on the bump stop,
//! the deepest compression and, on the EUSAMA rig, the EUSAMA rating — and, per case and
//! metric, whether the tuning is worse than every reference.

use crate::error::Result;
use qcar_core::Env;
use qcar_core::metrics::keys::Metric;
use serde::{Deserialize, Serialize};

use super::damper::StudyDamper;
use super::study::Study;
use crate::batch::Case;

/// The metrics of the release check and which way is worse: `true` when a larger value is
/// worse (time off the ground, time on the bump stop), `false` when a smaller one is (the
/// deepest compression, negative; the EUSAMA rating).
pub const METRICS: [(Metric, bool); 6] = [
    (Metric::LiftOff, true),
    (Metric::BumpStop, true),
    (Metric::TravelMin, false),
    (Metric::EusamaPercent, false),
    (Metric::AccelWkRms, true),
    (Metric::TyreLoadRms, true),
];

/// One case of the release check: a run of the study at a speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReleaseCase {
    /// The run's label (`iso_c-laden`).
    pub run: String,
    /// The factor on the scenario's speed (`None`: the EUSAMA rig, which has no speed).
    pub speed_factor: Option<f64>,
    /// The forward speed [m/s] (`None` on the EUSAMA rig).
    pub speed_m_s: Option<f64>,
    /// Per tuning (the chosen one first, then the references), the metrics of [`METRICS`]
    /// by key (a metric the run does not define is left out), or why the run failed.
    pub tunings: Vec<ReleaseTuning>,
    /// The keys of the metrics where the chosen tuning is worse than every reference.
    pub worse_than_all: Vec<String>,
}

/// One tuning's results on a release case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReleaseTuning {
    /// `knee g0012-c0022`, `reference hard`.
    pub label: String,
    /// The metrics by key, SI units.
    pub metrics: Vec<(String, f64)>,
    /// Why the run failed.
    pub error: Option<String>,
}

impl ReleaseTuning {
    /// The value of `key`, if the run has it.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.metrics.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }
}

/// The release check of `chosen` (label, damper) against the study's references. `None` when
/// `env.cancel` stopped it; empty when the study's `release.speed_factors` is empty.
pub fn check(
    env: &Env,
    study: &Study,
    chosen: (String, StudyDamper),
) -> Result<Option<Vec<ReleaseCase>>> {
    let factors = &study.file.release.speed_factors;
    if factors.is_empty() {
        return Ok(Some(Vec::new()));
    }
    let mut dampers = vec![chosen];
    for (label, d) in &study.references {
        dampers.push((format!("reference {label}"), d.clone()));
    }
    let ids: Vec<(String, StudyDamper)> = dampers
        .iter()
        .enumerate()
        .map(|(k, (_, d))| (format!("r{k}"), d.clone()))
        .collect();
    // every damper on every run (damper k, run r: k · R + r), then each road run at the speeds
    let base = study.cases(&ids);
    let n_runs = study.runs.len();
    // (run, factor) of each release case, in order
    let mut keys: Vec<(usize, Option<f64>)> = Vec::new();
    for (r, typed) in study.typed.iter().enumerate() {
        if typed.eusama.is_some() || typed.speed_m_s.is_none() {
            keys.push((r, None));
        } else {
            keys.extend(factors.iter().map(|&f| (r, Some(f))));
        }
    }
    let mut cases: Vec<Case> = Vec::with_capacity(keys.len() * dampers.len());
    for (k, _) in dampers.iter().enumerate() {
        for &(r, factor) in &keys {
            let mut c = base[k * n_runs + r].clone();
            if let (Some(f), Ok(file)) = (factor, c.scenario.as_mut()) {
                file.at_speed(f);
            }
            c.index = cases.len();
            c.name = format!("{}-x{}", c.name, factor.unwrap_or(1.0));
            cases.push(c);
        }
    }
    let refs: Vec<&Case> = cases.iter().collect();
    let results = crate::batch::run_cases(env, &refs, None, &|| {});
    if env.cancel.is_cancelled() {
        return Ok(None);
    }
    let mut out = Vec::with_capacity(keys.len());
    for (i, &(r, factor)) in keys.iter().enumerate() {
        let tunings: Vec<ReleaseTuning> = dampers
            .iter()
            .enumerate()
            .map(|(k, (label, _))| {
                let result = &results[k * keys.len() + i];
                match result {
                    Ok(m) => ReleaseTuning {
                        label: label.clone(),
                        metrics: METRICS
                            .iter()
                            .filter_map(|(metric, _)| {
                                let v = metric.value(&m.outcome)?;
                                v.is_finite().then(|| (metric.key().to_string(), v))
                            })
                            .collect(),
                        error: None,
                    },
                    Err(e) => ReleaseTuning {
                        label: label.clone(),
                        metrics: Vec::new(),
                        error: Some(format!("{e:#}")),
                    },
                }
            })
            .collect();
        let worse_than_all = METRICS
            .iter()
            .filter(|(metric, larger_worse)| {
                let key = metric.key();
                let Some(x) = tunings[0].get(key) else {
                    return false;
                };
                let refs: Vec<f64> = tunings[1..].iter().filter_map(|t| t.get(key)).collect();
                !refs.is_empty()
                    && refs.len() == tunings.len() - 1
                    && refs
                        .iter()
                        .all(|&y| if *larger_worse { x > y } else { x < y })
            })
            .map(|(m, _)| m.key().to_string())
            .collect();
        let speed = study.typed[r]
            .speed_m_s
            .filter(|_| factor.is_some())
            .map(|v| v * factor.unwrap_or(1.0));
        out.push(ReleaseCase {
            run: study.runs[r].label.clone(),
            speed_factor: factor,
            speed_m_s: speed,
            tunings,
            worse_than_all,
        });
    }
    Ok(Some(out))
}
