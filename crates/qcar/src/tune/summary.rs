//! `summary.md` of a finished study: the recommended tunings and their table, the release
//! check, the sensitivities, the robustness bands, the accuracy check, the variables at their
//! bounds, the references the front does not beat, the constraints, the rebound ratio, the
//! generations and the failures, each a section written from the study's state and checks.

use std::fmt::Write as _;

use super::display::{COMPARE_VELOCITY, FV_AMPLITUDE_M, display_variable, unit_header};
use super::evaluate::Evaluation;
use super::front;
use super::spec::Goal;
use super::state::State;
use super::study::Study;

/// The rebound / |compression| ratio of a curve at [`COMPARE_VELOCITY`].
fn rebound_ratio(curve: &[[f64; 3]]) -> Option<(f64, f64, f64)> {
    let r = curve
        .iter()
        .find(|r| (r[0] - COMPARE_VELOCITY).abs() < 1e-12)?;
    Some((r[1], r[2], r[1] / r[2].abs()))
}

pub(super) fn summary(
    study: &Study,
    state: &State,
    pareto: &[usize],
    knee: Option<usize>,
    bests: &[Option<usize>],
    curves: &[(String, Vec<[f64; 3]>)],
    checks: &Checks<'_>,
) -> (String, String) {
    let mut s = String::new();
    let f = &study.file;
    let _ = writeln!(s, "# Study `{}`\n", f.name);
    if !f.description.is_empty() {
        let _ = writeln!(s, "{}\n", f.description);
    }
    let failed = state
        .evaluations
        .iter()
        .filter(|e| e.error.is_some())
        .count();
    let feasible = state.evaluations.iter().filter(|e| e.feasible()).count();
    let _ = writeln!(
        s,
        "NSGA-II, population {}, {} after the initial one, seed {}: {} candidates \
         evaluated on {} ({} simulations with the {} references); {} feasible, {} \
         failed; {} on the Pareto front.\n",
        f.optimiser.population,
        match state.generation().saturating_sub(1) {
            1 => "1 generation".to_string(),
            n => format!("{n} generations"),
        },
        f.optimiser.seed,
        state.evaluations.len(),
        runs_text(study),
        (state.evaluations.len() + state.references.len()) * study.scenarios.len(),
        state.references.len(),
        feasible,
        failed,
        pareto.len()
    );
    let headline = match knee {
        Some(k) => {
            let e = &state.evaluations[k];
            format!(
                "try first: the knee of the front, `{}` ({}), damper file pareto/{}.json",
                e.id,
                objective_text(study, e),
                e.id
            )
        }
        None => infeasible_text(study, state),
    };
    let _ = writeln!(s, "**{}**\n", capitalise(&headline));
    if knee.is_some() {
        let _ = writeln!(
            s,
            "The knee is the front member farthest below the line (plane) through the front's \
             extremes, each objective scaled to the front's range: the tuning where giving up \
             a little of one objective buys the most of the others.\n"
        );
    }
    tunings_table(&mut s, study, state, knee, bests);
    bounds_section(&mut s, study, state, pareto);
    if let Some(sens) = checks.sensitivity {
        sensitivity_section(&mut s, study, sens);
    }
    if let Some(bands) = checks.robustness.filter(|b| !b.is_empty()) {
        robustness_section(&mut s, study, bands);
    }
    if let Some(cases) = checks.release.filter(|r| !r.is_empty()) {
        release_section(&mut s, cases);
    }
    if let Some(acc) = checks.accuracy.filter(|a| !a.is_empty()) {
        accuracy_section(&mut s, acc);
    }
    for note in checks.notes {
        let _ = writeln!(s, "**Note:** {note}.\n");
    }
    unbeaten_references(&mut s, study, state, pareto);
    constraints_section(&mut s, study, state, failed);
    rebound_section(&mut s, study, state, bests, curves);
    generations_section(&mut s, state);
    failures_section(&mut s, state);
    let _ = writeln!(
        s,
        "Files: `evaluations.csv` (every evaluation), `pareto.csv`, `pareto.json`, \
         `pareto/<id>.json` (each Pareto tuning as a damper file for `qcar run` and `qcar \
         batch`){}{}{}{}{}{}, `state.json` (the checkpoint).",
        if study.objectives.len() >= 2 {
            ", `front.png`"
        } else {
            ""
        },
        if curves.is_empty() { "" } else { ", `fv.png`" },
        if checks.sensitivity.is_some() {
            ", `sensitivity.json`, `sensitivity.png`"
        } else {
            ""
        },
        if checks.robustness.is_some_and(|b| !b.is_empty()) {
            ", `robustness.json`"
        } else {
            ""
        },
        if checks.release.is_some_and(|r| !r.is_empty()) {
            ", `release.json`"
        } else {
            ""
        },
        if checks.accuracy.is_some_and(|a| !a.is_empty()) {
            ", `accuracy.json`"
        } else {
            ""
        }
    );
    (s, headline)
}

/// The table of the tunings to look at: the knee, the best in each objective, the references.
fn tunings_table(
    s: &mut String,
    study: &Study,
    state: &State,
    knee: Option<usize>,
    bests: &[Option<usize>],
) {
    // the table of the tunings to look at
    let mut rows: Vec<(String, &Evaluation)> = Vec::new();
    if let Some(k) = knee {
        rows.push(("knee".into(), &state.evaluations[k]));
    }
    for (j, b) in bests.iter().enumerate() {
        if let Some(b) = b {
            rows.push((
                format!("best {}", study.objectives[j].0.name),
                &state.evaluations[*b],
            ));
        }
    }
    for e in &state.references {
        rows.push((format!("reference {}", e.id.trim_start_matches("ref-")), e));
    }
    let _ = write!(s, "| | tuning |");
    let shown: Vec<_> = (0..study.n_var())
        .map(|i| display_variable(study, i))
        .collect();
    for (header, _) in &shown {
        let _ = write!(s, " {header} |");
    }
    for (m, g) in &study.objectives {
        let _ = write!(
            s,
            " {} ({}{}) |",
            unit_header(&m.name, m.metric),
            match g {
                Goal::Min => "min",
                Goal::Max => "max",
            },
            match (m.aggregate, study.file.load_cases.is_empty()) {
                (super::spec::Aggregate::Mean | super::spec::Aggregate::Each, _) => "",
                (super::spec::Aggregate::Worst, true) => ", worst scenario",
                (super::spec::Aggregate::Worst, false) => ", worst run",
            }
        );
    }
    let _ = writeln!(s, " feasible |");
    let cols = 2 + study.n_var() + study.objectives.len() + 1;
    let _ = writeln!(s, "|{}", "---|".repeat(cols));
    for (what, e) in &rows {
        let _ = write!(s, "| {what} | `{}` |", e.id);
        for (v, (_, show)) in e.values.iter().zip(&shown) {
            let _ = write!(s, " {} |", v.map(show).unwrap_or("–".into()));
        }
        for j in 0..study.objectives.len() {
            let _ = write!(
                s,
                " {} |",
                e.objectives
                    .get(j)
                    .map(|v| format!("{v:.5}"))
                    .unwrap_or("–".into())
            );
        }
        let _ = writeln!(
            s,
            " {} |",
            match (&e.error, e.feasible()) {
                (Some(_), _) => "failed".to_string(),
                (None, true) => "yes".to_string(),
                (None, false) => format!("no (violation {:.3})", e.violation),
            }
        );
    }
    let _ = writeln!(s);
}

/// The table of the release check: a row per run and speed, a column per metric, each cell
/// the chosen tuning's value, the references' range and ▲ where it is worse than all of them.
fn release_section(s: &mut String, cases: &[super::release::ReleaseCase]) {
    use qcar_core::metrics::keys::Metric;
    let chosen = cases
        .first()
        .and_then(|c| c.tunings.first())
        .map_or("the chosen tuning", |t| t.label.as_str());
    let refs: Vec<&str> = cases
        .first()
        .map(|c| {
            c.tunings[1..]
                .iter()
                .map(|t| t.label.trim_start_matches("reference "))
                .collect()
        })
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "## Release check of the {chosen}\n\nEvery run of the study, each road also at other \
         speeds over the same distance. A cell is the tuning's value, then the references' \
         range ({}); **▲** marks a value worse than every reference (longer off the ground or \
         on the bump stop, deeper compression, lower EUSAMA rating, higher a_w or tyre-load \
         RMS). `release.json` holds every value in SI units.\n",
        refs.join(", ")
    );
    let columns: [(Metric, &str, f64, usize); 6] = [
        (Metric::LiftOff, "off the ground [ms]", 1e3, 1),
        (Metric::BumpStop, "on bump stop [ms]", 1e3, 1),
        (Metric::TravelMin, "min travel [mm]", 1e3, 1),
        (Metric::EusamaPercent, "EUSAMA [%]", 1.0, 1),
        (Metric::AccelWkRms, "a_w RMS [m/s²]", 1.0, 3),
        (Metric::TyreLoadRms, "tyre load RMS [× static]", 1.0, 3),
    ];
    // only the columns some case has
    let shown: Vec<_> = columns
        .iter()
        .filter(|(m, ..)| {
            cases
                .iter()
                .any(|c| c.tunings.iter().any(|t| t.get(m.key()).is_some()))
        })
        .collect();
    let _ = write!(s, "| run | speed |");
    for (_, h, ..) in &shown {
        let _ = write!(s, " {h} |");
    }
    let _ = writeln!(s, "\n|{}", "---|".repeat(2 + shown.len()));
    let mut marked = 0;
    for c in cases {
        let speed = match (c.speed_factor, c.speed_m_s) {
            (Some(f), Some(v)) => format!("{:.1} m/s ({f}×)", v),
            _ => "rig".to_string(),
        };
        let _ = write!(s, "| {} | {speed} |", c.run);
        for (m, _, scale, dec) in &shown {
            let key = m.key();
            let Some(x) = c.tunings[0].get(key) else {
                let cell = c.tunings[0].error.as_ref().map_or("–", |_| "failed");
                let _ = write!(s, " {cell} |");
                continue;
            };
            let ys: Vec<f64> = c.tunings[1..].iter().filter_map(|t| t.get(key)).collect();
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let worse = c.worse_than_all.iter().any(|k| k == key);
            marked += usize::from(worse);
            let range = if ys.is_empty() {
                String::new()
            } else if lo == hi {
                format!(" ({:.*})", dec, lo * scale)
            } else {
                format!(" ({:.*} to {:.*})", dec, lo * scale, dec, hi * scale)
            };
            let _ = write!(
                s,
                " {}{:.*}{}{range} |",
                if worse { "**" } else { "" },
                dec,
                x * scale,
                if worse { " ▲**" } else { "" }
            );
        }
        let _ = writeln!(s);
    }
    let failed: Vec<String> = cases
        .iter()
        .flat_map(|c| {
            c.tunings.iter().filter_map(move |t| {
                t.error
                    .as_ref()
                    .map(|e| format!("{} on {}: {e}", t.label, c.run))
            })
        })
        .collect();
    let _ = writeln!(
        s,
        "\n{}\n",
        match marked {
            0 => format!("The {chosen} is worse than every reference nowhere."),
            n => format!(
                "The {chosen} is worse than every reference in {n} cell{} (▲).",
                if n == 1 { "" } else { "s" }
            ),
        }
    );
    for f in failed.iter().take(5) {
        let _ = writeln!(s, "- failed: {f}");
    }
    if !failed.is_empty() {
        let _ = writeln!(s);
    }
}

/// The table of the sensitivities at the knee: a row per variable, a column per objective.
fn sensitivity_section(s: &mut String, study: &Study, sens: &super::sensitivity::Sensitivity) {
    let _ = writeln!(
        s,
        "## Sensitivity at the knee `{}`\n\nEach variable moved by ±{:.0} % of its value, the \
         others held: the objective's relative change over the variable's, `(∂f/∂p) (p/f)` \
         (0.5: 1 % more of the variable, 0.5 % more of the objective; one-sided at a bound).\n",
        sens.id,
        super::sensitivity::STEP * 100.0
    );
    let _ = write!(s, "| variable |");
    for (m, _) in &study.objectives {
        let _ = write!(s, " {} |", m.name);
    }
    let _ = writeln!(s, "\n|{}", "---|".repeat(1 + study.objectives.len()));
    for (j, v) in study.file.variables.iter().enumerate() {
        let _ = write!(s, "| {} |", v.name);
        for i in 0..study.objectives.len() {
            let cell = sens
                .values
                .get(j)
                .and_then(|r| r.get(i))
                .copied()
                .flatten()
                .map_or("–".to_string(), |x| format!("{x:+.3}"));
            let _ = write!(s, " {cell} |");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
}

/// What the command ran on the study's result before the summary is written: the
/// sensitivities at the knee and the robustness bands of the recommended tunings (`None`
/// when not run or stopped by a signal).
#[derive(Debug, Clone, Copy, Default)]
pub struct Checks<'a> {
    /// [`super::sensitivity::at`] of the knee.
    pub sensitivity: Option<&'a super::sensitivity::Sensitivity>,
    /// [`super::robustness::bands`] of the recommended tunings.
    pub robustness: Option<&'a [super::robustness::Band]>,
    /// [`super::release::check`] of the chosen tuning.
    pub release: Option<&'a [super::release::ReleaseCase]>,
    /// [`super::accuracy::check`] of the recommended tunings (a study with `solver_rtol`).
    pub accuracy: Option<&'a [super::accuracy::Accuracy]>,
    /// What did not run or failed (a signal stopped the checks, no feasible tuning), for
    /// the summary.
    pub notes: &'a [String],
}

/// The accuracy check of a study run at its own `solver_rtol`: each recommended tuning's
/// largest difference from its re-run at the reference tolerance, and the value it is in.
fn accuracy_section(s: &mut String, acc: &[super::accuracy::Accuracy]) {
    let _ = writeln!(
        s,
        "## Accuracy (the study at rtol {}, the re-run at rtol {})

The study's runs used \
         `solver_rtol` = {} in place of the scenarios' own tolerance. Each recommended tuning was \
         run again on every run of the study at rtol {}: the largest difference of its \
         objectives and constraint values from the study's, relative to the larger magnitude \
         (within the study's accuracy: at most {}).\n",
        sci(acc[0].study_rtol),
        sci(acc[0].reference_rtol),
        sci(acc[0].study_rtol),
        sci(acc[0].reference_rtol),
        sci(super::accuracy::TOLERANCE),
    );
    let _ = writeln!(s, "| tuning | largest difference | in | verdict |");
    let _ = writeln!(s, "|---|---|---|---|");
    for a in acc {
        let worst = a
            .values
            .iter()
            .max_by(|x, y| x.difference.total_cmp(&y.difference));
        let (at, verdict) = match (&a.error, worst) {
            (Some(e), _) => ("–".to_string(), format!("the re-run failed: {e}")),
            (None, Some(w)) => (
                format!("{} ({} vs {})", w.name, sig7(w.study), sig7(w.reference)),
                if a.within {
                    "within".to_string()
                } else {
                    "**outside**: run the study at a tighter `solver_rtol`".to_string()
                },
            ),
            (None, None) => ("–".to_string(), "nothing to compare".to_string()),
        };
        let _ = writeln!(
            s,
            "| {} `{}` | {} | {at} | {verdict} |",
            a.role,
            a.id,
            sci(a.largest)
        );
    }
    let _ = writeln!(s);
}

/// `x` with seven significant digits (`0.1466346`, `1.004231`), enough to show a difference
/// of 1e-6.
fn sig7(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (6 - x.abs().log10().floor() as i32).clamp(0, 17) as usize;
    format!("{x:.decimals$}")
}

/// `x` in scientific notation with two significant digits (`1.2e-5`).
fn sci(x: f64) -> String {
    format!("{x:.1e}")
}

/// The table of the robustness bands: each recommended tuning's objectives over the spread
/// of its variables, and the constraints a point of the band breaks.
fn robustness_section(s: &mut String, study: &Study, bands: &[super::robustness::Band]) {
    let r = &study.file.robustness;
    let _ = writeln!(
        s,
        "## Robustness (every variable ±{} %)\n\nEach recommended tuning re-run with each \
         variable at −{t} % and +{t} % of its value alone and at {} seeded corners (every \
         variable at ±{t} %), beyond the bounds if need be: each objective's nominal value \
         and its range over the band, and the constraints a point of the band breaks.\n",
        pct(r.tolerance),
        r.corners,
        t = pct(r.tolerance)
    );
    let _ = write!(s, "| tuning |");
    for (m, _) in &study.objectives {
        let _ = write!(s, " {} |", unit_header(&m.name, m.metric));
    }
    let _ = writeln!(s, " worst violation | in the band |");
    let _ = writeln!(s, "|{}", "---|".repeat(3 + study.objectives.len()));
    for b in bands {
        let _ = write!(s, "| {} `{}` |", b.role, b.id);
        for i in 0..b.nominal.len() {
            let spread = (b.max[i] - b.min[i]) / b.nominal[i].abs().max(f64::MIN_POSITIVE);
            let _ = write!(
                s,
                " {:.5} ({:.5} to {:.5}, {:.1} %) |",
                b.nominal[i],
                b.min[i],
                b.max[i],
                spread * 100.0
            );
        }
        let verdict = if !b.broken.is_empty() {
            format!("**breaks** {}", b.broken.join(", "))
        } else if b.failed > 0 {
            format!("{} of {} points failed", b.failed, b.points)
        } else {
            format!("all {} points feasible", b.points)
        };
        let _ = writeln!(s, " {:.3} | {verdict} |", b.worst_violation);
    }
    let _ = writeln!(s);
}

/// How close to a bound a front member must be, in the variable's own spacing (a fraction
/// of its range), to count as at the bound.
pub const AT_BOUND: f64 = 0.01;

/// The variables at or within [`AT_BOUND`] of a bound on most of the front, with the bound
/// in the units people read: the optimum may lie beyond it, and the study should widen it.
pub fn variables_at_bounds(study: &Study, state: &State, pareto: &[usize]) -> Vec<String> {
    let mut notes = Vec::new();
    if pareto.is_empty() {
        return notes;
    }
    for (i, v) in study.file.variables.iter().enumerate() {
        let (header, show) = display_variable(study, i);
        let unit = header
            .strip_prefix(&v.name)
            .map(|u| u.trim().trim_start_matches('[').trim_end_matches(']'))
            .unwrap_or("");
        for (side, bound, key) in [(0.0, v.min, "min"), (1.0, v.max, "max")] {
            let n = pareto
                .iter()
                .filter(|&&k| {
                    state.evaluations[k]
                        .values
                        .get(i)
                        .copied()
                        .flatten()
                        .and_then(|x| v.unit_of(x))
                        .is_some_and(|u| (u - side).abs() <= AT_BOUND)
                })
                .count();
            if 2 * n > pareto.len() {
                let at = if unit.is_empty() {
                    show(bound)
                } else {
                    format!("{} {unit}", show(bound))
                };
                notes.push(format!(
                    "`{}` is at its {} bound ({at}) for {n} of the {} front members: the best \
                     tunings may lie beyond it; widen `{key}` and run the study again",
                    v.name,
                    if key == "min" { "lower" } else { "upper" },
                    pareto.len()
                ));
            }
        }
    }
    notes
}

/// The section of [`variables_at_bounds`], when there is one.
fn bounds_section(s: &mut String, study: &Study, state: &State, pareto: &[usize]) {
    let notes = variables_at_bounds(study, state, pareto);
    if notes.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## Variables at a bound
"
    );
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    let _ = writeln!(s);
}

/// A note for each feasible reference no tuning of the front dominates: the variables do not
/// reach it.
fn unbeaten_references(s: &mut String, study: &Study, state: &State, pareto: &[usize]) {
    // a reference the front does not beat: the variables do not reach it
    let front_pts: Vec<front::Evaluated> = pareto
        .iter()
        .map(|&i| state.evaluations[i].as_evaluated(study))
        .collect();
    for r in state.references.iter().filter(|r| r.feasible()) {
        let me = r.as_evaluated(study);
        let beaten = front_pts.iter().any(|p| front::dominates(p, &me));
        if !beaten && !front_pts.is_empty() {
            let _ = writeln!(
                s,
                "**Note:** the reference `{}` is not beaten by any tuning of the front ({}): \
                 the variables' ranges do not reach it, or it differs in parameters that are \
                 not variables. Compare it before trusting the front's recommendation.\n",
                r.id,
                objective_text(study, r)
            );
        }
    }
}

/// `## Constraints`: each constraint, the scenarios it is taken on and how many candidates met
/// it (`failed`: the candidates that did not run).
fn constraints_section(s: &mut String, study: &Study, state: &State, failed: usize) {
    // constraints
    if !study.constraints.is_empty() {
        let _ = writeln!(s, "## Constraints\n");
        for (j, c) in study.constraints.iter().enumerate() {
            let on = c
                .measure
                .scenarios
                .iter()
                .map(|&k| study.runs[k].label.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            let met = state
                .evaluations
                .iter()
                .filter(|e| e.error.is_none() && meets(c, e.constraints[j]))
                .count();
            let ran = state.evaluations.len() - failed;
            let _ = writeln!(
                s,
                "- `{}` on {on}: met by {met} of {ran} candidates that ran",
                c.measure.name
            );
        }
        let _ = writeln!(s);
    }
}

/// `## Rebound and compression`: the rig's peak forces of the tunings shown, and what the
/// best-comfort tuning's ratio says against the paper's conclusion.
fn rebound_section(
    s: &mut String,
    study: &Study,
    state: &State,
    bests: &[Option<usize>],
    curves: &[(String, Vec<[f64; 3]>)],
) {
    // rebound against compression
    if !curves.is_empty() {
        let _ = writeln!(s, "## Rebound and compression\n");
        let _ = writeln!(
            s,
            "Peak forces on the rig at {COMPARE_VELOCITY} m/s (sine, ±{:.0} mm; `fv.png`):\n",
            FV_AMPLITUDE_M * 1e3
        );
        let _ = writeln!(
            s,
            "| tuning | rebound [N] | compression [N] | rebound / compression |"
        );
        let _ = writeln!(s, "|---|---|---|---|");
        for (label, c) in curves {
            if let Some((r, cpr, ratio)) = rebound_ratio(c) {
                let _ = writeln!(s, "| {label} | {r:.0} | {cpr:.0} | {ratio:.2} |");
            }
        }
        let _ = writeln!(s);
        let comfort = study.objectives.iter().position(|(m, _)| {
            matches!(
                m.metric,
                qcar_core::metrics::keys::Metric::AccelWkRms
                    | qcar_core::metrics::keys::Metric::Vdv
            )
        });
        if let Some(j) = comfort
            && let Some(b) = bests[j]
        {
            let label_prefix = format!("best {} ", study.objectives[j].0.name);
            let id = &state.evaluations[b].id;
            let curve = curves
                .iter()
                .find(|(l, _)| l.starts_with(&label_prefix) || l == &format!("knee {id}"))
                .filter(|(l, _)| l.ends_with(id.as_str()));
            if let Some((_, c)) = curve
                && let Some((_, _, ratio)) = rebound_ratio(c)
            {
                let _ = writeln!(
                    s,
                    "The best-comfort tuning `{id}` has rebound {ratio:.2} × compression at \
                     {COMPARE_VELOCITY} m/s: {}.\n",
                    if (ratio - 1.0).abs() < 0.005 {
                        "rebound and compression equal (a symmetric damper), where the paper's \
                         conclusion says rebound should be the stronger"
                    } else if ratio > 1.0 {
                        "rebound stronger than compression, as the paper's conclusion says a \
                         comfortable damper should"
                    } else {
                        "compression at least as strong as rebound, against the paper's \
                         conclusion (rebound should be the stronger)"
                    }
                );
            }
        }
    }
}

/// `## Generations`: the history, with how the hypervolume is scaled.
fn generations_section(s: &mut String, state: &State) {
    // history
    let _ = writeln!(s, "## Generations\n");
    let _ = writeln!(
        s,
        "| generation | evaluated | failed | feasible | Pareto set | hypervolume [–] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for h in &state.history {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            h.generation,
            h.evaluated,
            h.failed,
            h.feasible,
            h.pareto,
            h.hypervolume.map_or("–".to_string(), |v| format!("{v:.5}"))
        );
    }
    let _ = writeln!(
        s,
        "\nThe hypervolume is that of the Pareto set of every evaluation so far, each objective \
         scaled so that the best of the first generation with a range in every objective \
         (usually the initial one) is 0 and the reference point (its worst plus a tenth of the \
         range) is 1; – while no generation had a range in every \
         objective, or for a front of more than 300 tunings in three or more objectives.\n"
    );
}

/// `## Failed evaluations`: the first 20, with their errors.
fn failures_section(s: &mut String, state: &State) {
    let failures: Vec<&Evaluation> = state
        .evaluations
        .iter()
        .chain(&state.references)
        .filter(|e| e.error.is_some())
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(s, "## Failed evaluations ({})\n", failures.len());
        for e in failures.iter().take(20) {
            let _ = writeln!(s, "- `{}`: {}", e.id, e.error.as_deref().unwrap_or(""));
        }
        if failures.len() > 20 {
            let _ = writeln!(
                s,
                "- … and {} more (`evaluations.csv`)",
                failures.len() - 20
            );
        }
        let _ = writeln!(s);
    }
}

fn meets(c: &super::study::Bound, v: f64) -> bool {
    c.min.is_none_or(|lo| v >= lo) && c.max.is_none_or(|hi| v <= hi)
}

fn objective_text(study: &Study, e: &Evaluation) -> String {
    study
        .objectives
        .iter()
        .zip(&e.objectives)
        .map(|((m, _), v)| format!("{} {v:.4}", m.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// Why no tuning is feasible: the constraints and the best violation found.
fn infeasible_text(study: &Study, state: &State) -> String {
    let ran: Vec<&Evaluation> = state
        .evaluations
        .iter()
        .filter(|e| e.error.is_none())
        .collect();
    if ran.is_empty() {
        return format!(
            "INFEASIBLE: none of the {} candidates ran (see the failed evaluations)",
            state.evaluations.len()
        );
    }
    let never: Vec<String> = study
        .constraints
        .iter()
        .enumerate()
        .filter(|(j, c)| !ran.iter().any(|e| meets(c, e.constraints[*j])))
        .map(|(_, c)| {
            let bound = match (c.min, c.max) {
                (Some(lo), Some(hi)) => format!("{} in [{lo}, {hi}]", c.measure.metric.key()),
                (Some(lo), None) => format!("{} >= {lo}", c.measure.metric.key()),
                (None, Some(hi)) => format!("{} <= {hi}", c.measure.metric.key()),
                (None, None) => c.measure.metric.key().to_string(),
            };
            if bound == c.measure.name {
                format!("`{bound}`")
            } else {
                format!("`{}` ({bound})", c.measure.name)
            }
        })
        .collect();
    let least = ran
        .iter()
        .min_by(|a, b| a.violation.total_cmp(&b.violation))
        .map(|e| format!("`{}` (violation {:.3})", e.id, e.violation))
        .unwrap_or_default();
    format!(
        "INFEASIBLE: no candidate of {} meets every constraint; never met: {}; closest: {least}. \
         Widen the variables' bounds or relax the constraints",
        ran.len(),
        if never.is_empty() {
            "each is met by some candidate, never all together".to_string()
        } else {
            never.join(", ")
        }
    )
}

/// The runs of each tuning in words: `3 scenarios`, or `3 scenarios at 2 load cases (6 runs)`.
pub(crate) fn runs_text(study: &Study) -> String {
    let n = study.file.scenarios.len();
    let scenarios = if n == 1 {
        "1 scenario".to_string()
    } else {
        format!("{n} scenarios")
    };
    match study.file.load_cases.len() {
        0 => scenarios,
        l => format!("{scenarios} at {l} load cases ({} runs)", study.runs.len()),
    }
}

/// A relative tolerance as a percentage in the fewest decimals that show it (`5`, `0.5`,
/// `0.01`).
fn pct(t: f64) -> String {
    let p = t * 100.0;
    for d in 0..4 {
        let text = format!("{p:.d$}");
        if (text.parse::<f64>().unwrap_or(f64::NAN) - p).abs() <= 1e-9 * p.abs().max(1e-12) {
            return text;
        }
    }
    format!("{p:.4}")
}
