//! How far the fronts of one study run with different seeds differ (`qcar tune --seeds`):
//! each seed's Pareto set, and its hypervolume in one scale common to all of them — each
//! minimised objective mapped to [0, 1] from the best over every seed's front (0) to the
//! worst plus a tenth of the range (1), the reference point at 1 — beside the hypervolume of
//! the union of the fronts. The spread of those hypervolumes, and each front's share of the
//! union's, say whether one run of the study finds the front or a run is a sample of it.
//! With one objective there is no front: the seeds' best values are compared instead.

use serde::{Deserialize, Serialize};

use super::front;
use super::state::{MAX_HV_POINTS, State};
use super::study::Study;

/// One seed's front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedFront {
    /// The seed.
    pub seed: u64,
    /// Tunings on its Pareto front.
    pub front: usize,
    /// Its hypervolume in the common scale [–] (`None`: too large a front in three or more
    /// objectives for the exact computation).
    pub hypervolume: Option<f64>,
    /// Its knee's objectives, as the study states them (not minimised).
    pub knee: Option<Vec<f64>>,
}

/// The comparison of the seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedComparison {
    /// The objectives' names.
    pub objectives: Vec<String>,
    /// Each seed's front.
    pub seeds: Vec<SeedFront>,
    /// The hypervolume of the union of the fronts in the common scale [–].
    pub union_hypervolume: Option<f64>,
    /// Largest minus smallest hypervolume of the seeds [–] (one objective: of the seeds'
    /// best values, in the objective's unit).
    pub spread: Option<f64>,
    /// The spread over the mean of the seeds' hypervolumes [–] (one objective: over the
    /// magnitude of the mean best value).
    pub relative_spread: Option<f64>,
    /// Each seed's best value, with one objective (as the study states it).
    pub best: Option<Vec<f64>>,
}

impl SeedComparison {
    /// One line for the terminal.
    pub fn headline(&self) -> String {
        if let (Some(best), Some(s), Some(r)) = (&self.best, self.spread, self.relative_spread) {
            return format!(
                "seeds {}: best {} {}; spread {s:.5} ({:.2} % of the mean)",
                self.seeds
                    .iter()
                    .map(|s| s.seed.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                self.objectives.first().map_or("", String::as_str),
                best.iter()
                    .map(|v| format!("{v:.5}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                100.0 * r
            );
        }
        match (self.spread, self.relative_spread) {
            (Some(s), Some(r)) => format!(
                "seeds {}: hypervolume spread {s:.5} ({:.2} % of the mean) in a common scale; \
                 the union of the fronts {}",
                self.seeds
                    .iter()
                    .map(|s| s.seed.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                100.0 * r,
                self.union_hypervolume
                    .map_or("–".to_string(), |u| format!("{u:.5}"))
            ),
            _ => "seeds: no hypervolume to compare (a front is empty or too large)".to_string(),
        }
    }
}

/// Compares the completed studies `runs` (seed, study with that seed, its state).
pub fn compare(runs: &[(u64, Study, State)]) -> SeedComparison {
    let objectives = runs
        .first()
        .map(|(_, s, _)| s.objectives.iter().map(|(m, _)| m.name.clone()).collect())
        .unwrap_or_default();
    // every seed's front in minimised objectives
    let fronts: Vec<Vec<Vec<f64>>> = runs
        .iter()
        .map(|(_, study, state)| {
            state
                .pareto()
                .iter()
                .map(|&i| state.evaluations[i].minimised(study))
                .collect()
        })
        .collect();
    let m = runs.first().map_or(0, |(_, s, _)| s.objectives.len());
    let (mut best, mut worst) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
    for p in fronts.iter().flatten() {
        for j in 0..m {
            best[j] = best[j].min(p[j]);
            worst[j] = worst[j].max(p[j]);
        }
    }
    let scale_ok = m > 0 && best.iter().zip(&worst).all(|(b, w)| w > b);
    let reference: Vec<f64> = best
        .iter()
        .zip(&worst)
        .map(|(b, w)| w + 0.1 * (w - b))
        .collect();
    let hv = |points: &[Vec<f64>]| -> Option<f64> {
        if !scale_ok || points.is_empty() || (m >= 3 && points.len() > MAX_HV_POINTS) {
            return None;
        }
        let unit: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                p.iter()
                    .enumerate()
                    .map(|(j, v)| (v - best[j]) / (reference[j] - best[j]))
                    .collect()
            })
            .collect();
        Some(front::hypervolume(&unit, &vec![1.0; m]))
    };
    let seeds: Vec<SeedFront> = runs
        .iter()
        .zip(&fronts)
        .map(|((seed, study, state), f)| SeedFront {
            seed: *seed,
            front: f.len(),
            hypervolume: hv(f),
            knee: super::report::knee_of(study, state, &state.pareto())
                .map(|k| state.evaluations[k].objectives.clone()),
        })
        .collect();
    let union: Vec<Vec<f64>> = {
        let all: Vec<front::Evaluated> = fronts
            .iter()
            .flatten()
            .map(|p| front::Evaluated {
                x: Vec::new(),
                objectives: p.clone(),
                violation: 0.0,
                failed: false,
            })
            .collect();
        front::pareto_set(&all)
            .into_iter()
            .map(|i| all[i].objectives.clone())
            .collect()
    };
    if m == 1 {
        // one objective: no front, the best values compare directly
        let best: Option<Vec<f64>> = runs
            .iter()
            .map(|(_, study, state)| {
                let i = super::report::best_in(study, state, 0)?;
                state.evaluations[i].objectives.first().copied()
            })
            .collect();
        let (spread, relative) = match &best {
            Some(v) if !v.is_empty() => {
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                (Some(hi - lo), (mean != 0.0).then(|| (hi - lo) / mean.abs()))
            }
            _ => (None, None),
        };
        return SeedComparison {
            objectives,
            seeds: seeds
                .into_iter()
                .map(|s| SeedFront {
                    hypervolume: None,
                    ..s
                })
                .collect(),
            union_hypervolume: None,
            spread,
            relative_spread: relative,
            best,
        };
    }
    let values: Option<Vec<f64>> = seeds.iter().map(|s| s.hypervolume).collect();
    let (spread, relative_spread) = match values {
        Some(v) if !v.is_empty() => {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (Some(hi - lo), (mean > 0.0).then(|| (hi - lo) / mean))
        }
        _ => (None, None),
    };
    SeedComparison {
        objectives,
        seeds,
        union_hypervolume: hv(&union),
        spread,
        relative_spread,
        best: None,
    }
}

/// `seeds.md`: the table of the seeds and how to read it.
pub fn markdown(study: &str, c: &SeedComparison) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    if let Some(best) = &c.best {
        // one objective: no front, the best values compared
        let name = c.objectives.first().map_or("", String::as_str);
        let _ = writeln!(s, "# Study `{study}`: the best tuning per seed\n");
        let _ = writeln!(
            s,
            "One objective, so no front: each seed's best feasible value of `{name}`. A spread of \
             a fraction of a per cent says one run finds the optimum.\n"
        );
        let _ = writeln!(s, "| seed | best {name} |\n|---|---|");
        for (f, v) in c.seeds.iter().zip(best) {
            let _ = writeln!(s, "| {} | {v:.6} |", f.seed);
        }
        let _ = writeln!(s, "\n{}", c.headline());
        return s;
    }
    let _ = writeln!(s, "# Study `{study}`: one front per seed\n");
    let _ = writeln!(
        s,
        "Each seed's hypervolume is computed in one scale common to every seed (each \
         minimised objective from the best over all the fronts, 0, to the worst plus a tenth \
         of the range, 1), so the numbers compare; the union is the Pareto set of all the \
         fronts together. A spread of a few per cent of the mean, each front near the union, \
         says one run finds the front; a larger one says a run is a sample of it (more \
         generations or a larger population).\n"
    );
    let _ = write!(s, "| seed | front | hypervolume | of the union |");
    for o in &c.objectives {
        let _ = write!(s, " knee {o} |");
    }
    let _ = writeln!(s, "\n|{}", "---|".repeat(4 + c.objectives.len()));
    for f in &c.seeds {
        let hv = f.hypervolume.map_or("–".to_string(), |v| format!("{v:.5}"));
        let share = match (f.hypervolume, c.union_hypervolume) {
            (Some(v), Some(u)) if u > 0.0 => format!("{:.1} %", 100.0 * v / u),
            _ => "–".to_string(),
        };
        let _ = write!(s, "| {} | {} | {hv} | {share} |", f.seed, f.front);
        for j in 0..c.objectives.len() {
            let v = f
                .knee
                .as_ref()
                .and_then(|k| k.get(j))
                .map_or("–".to_string(), |v| format!("{v:.5}"));
            let _ = write!(s, " {v} |");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\n{}", c.headline());
    s
}
