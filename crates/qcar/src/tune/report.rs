//! A study's outputs: after each generation `evaluations.csv`, `pareto.csv` and
//! `pareto.json`; at the end also each Pareto tuning as a damper file (`pareto/<id>.json`),
//! the front (`front.svg/.png`), the force–velocity curves of the knee, the best tuning in
//! each objective and the base tuning on the rig (`fv.svg/.png`), and `summary.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result, refuse};
use serde::Serialize;
use serde_json::{Map, Value};

use super::evaluate::Evaluation;
use super::front;
use super::spec::Goal;
use super::state::State;
use super::study::{DamperJson, Study};
use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
use qcar_plot::{Chart, Series};

/// Peak velocities of the force–velocity curves [m/s] (a sine stroke of ±25 mm, the peak
/// force at each), the range of a damper dyno's standard test.
pub const FV_VELOCITIES: [f64; 9] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.52, 0.7, 0.85, 1.0];
/// Stroke amplitude of the force–velocity curves [m].
pub const FV_AMPLITUDE_M: f64 = 0.025;
/// The velocity at which rebound and compression are compared in the summary [m/s].
pub const COMPARE_VELOCITY: f64 = 0.52;

/// The header of a metric column: the objective's or constraint's name and its unit.
fn unit_header(name: &str, metric: qcar_core::metrics::keys::Metric) -> String {
    // the stored value's unit (SI), not the table's display unit
    let unit = match metric.unit() {
        "mm" => "m",
        u => u,
    };
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

fn variable_header(study: &Study, i: usize) -> String {
    let v = &study.file.variables[i];
    let unit = match v.mode {
        super::spec::VariableMode::Scale => "× base".to_string(),
        super::spec::VariableMode::Value => match &study.base {
            DamperJson::TwinTube(_) => damper::unit_of(&v.params[0]).unwrap_or("").to_string(),
            DamperJson::Other(_) => String::new(),
        },
    };
    if unit.is_empty() || unit == "–" {
        v.name.clone()
    } else {
        format!("{} [{unit}]", v.name)
    }
}

/// How the summary shows variable `i` (the CSV and JSON files keep SI and full precision):
/// its column header with the unit people read, and its value in that unit (pressures in
/// bar, areas in mm², volumes in cm³, lengths in mm, factors with three decimals).
fn display_variable(study: &Study, i: usize) -> (String, impl Fn(f64) -> String) {
    let v = &study.file.variables[i];
    let si = match (&v.mode, &study.base) {
        (super::spec::VariableMode::Scale, _) => "× base",
        (super::spec::VariableMode::Value, DamperJson::TwinTube(_)) => {
            damper::unit_of(&v.params[0]).unwrap_or("")
        }
        (super::spec::VariableMode::Value, DamperJson::Other(_)) => match v.params[0].as_str() {
            "c_n_s_m" | "rebound_low" | "rebound_high" | "compression_low" | "compression_high" => {
                "N s/m"
            }
            "knee" => "m/s",
            _ => "",
        },
    };
    let (unit, factor, decimals): (&str, f64, usize) = match si {
        "Pa" | "Pa (absolute)" => ("bar", 1e-5, 2),
        "m²" => ("mm²", 1e6, 4),
        "m³" => ("cm³", 1e6, 3),
        "m" => ("mm", 1e3, 2),
        "× base" => ("× base", 1.0, 3),
        "N s/m" => ("N s/m", 1.0, 1),
        "m/s" => ("m/s", 1.0, 4),
        "–" | "" => ("", 1.0, 4),
        other => (other, 1.0, 4),
    };
    let header = if unit.is_empty() {
        v.name.clone()
    } else {
        format!("{} [{unit}]", v.name)
    };
    (header, move |x: f64| format!("{:.*}", decimals, x * factor))
}

/// `{v:e}` for a number, empty for none.
fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{v:e}")).unwrap_or_default()
}

/// Writes `evaluations.csv`, `pareto.csv` and `pareto.json` (after every generation).
pub fn write_tables(files: &Files, study: &Study, state: &State, out: &Path) -> Result<()> {
    let pareto = state.pareto();
    let mut header: Vec<String> = vec!["id".into(), "generation".into(), "kind".into()];
    header.extend((0..study.n_var()).map(|i| variable_header(study, i)));
    header.extend(
        study
            .objectives
            .iter()
            .map(|(m, _)| unit_header(&m.name, m.metric)),
    );
    header.extend(
        study
            .constraints
            .iter()
            .map(|c| unit_header(&c.measure.name, c.measure.metric)),
    );
    header.extend(["violation", "feasible", "pareto", "error"].map(String::from));
    let record = |e: &Evaluation, kind: &str, on_front: bool| -> Vec<String> {
        let mut r = vec![e.id.clone(), e.generation.to_string(), kind.to_string()];
        r.extend(e.values.iter().map(|v| cell(*v)));
        let n_obj = study.objectives.len();
        let n_con = study.constraints.len();
        r.extend((0..n_obj).map(|j| cell(e.objectives.get(j).copied())));
        r.extend((0..n_con).map(|j| cell(e.constraints.get(j).copied())));
        r.push(if e.error.is_some() {
            String::new()
        } else {
            format!("{:e}", e.violation)
        });
        r.push(e.feasible().to_string());
        r.push(on_front.to_string());
        r.push(e.error.clone().unwrap_or_default());
        r
    };
    let write = |path: &Path, rows: Vec<Vec<String>>| -> Result<()> {
        Ok(atomic::write_atomic(files, path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            csv.write_record(&header)?;
            for r in rows {
                csv.write_record(r)?;
            }
            csv.flush()?;
            Ok(())
        })?)
    };
    let mut rows: Vec<Vec<String>> = state
        .references
        .iter()
        .map(|e| record(e, "reference", false))
        .collect();
    rows.extend(
        state
            .evaluations
            .iter()
            .enumerate()
            .map(|(i, e)| record(e, "candidate", pareto.contains(&i))),
    );
    write(&out.join("evaluations.csv"), rows)?;
    write(
        &out.join("pareto.csv"),
        pareto
            .iter()
            .map(|&i| record(&state.evaluations[i], "candidate", true))
            .collect(),
    )?;
    atomic::write_json(
        files,
        &out.join("pareto.json"),
        &pareto_json(study, state, &pareto),
    )?;
    Ok(())
}

/// One tuning of `pareto.json`.
#[derive(Debug, Serialize)]
struct Member {
    id: String,
    generation: u64,
    variables: Map<String, Value>,
    objectives: Map<String, Value>,
    constraints: Map<String, Value>,
    /// The damper file written at the end (`pareto/<id>.json`).
    damper_file: String,
    damper: Value,
}

/// `pareto.json`.
#[derive(Debug, Serialize)]
struct ParetoJson {
    study: String,
    generations_told: u64,
    evaluations: usize,
    objectives: Vec<Value>,
    /// The knee of the front (`null` when the front is empty).
    knee: Option<String>,
    /// Hypervolume of the front in the normalised objectives [–] (`null`: not computed).
    hypervolume: Option<f64>,
    members: Vec<Member>,
}

fn named(names: impl Iterator<Item = String>, values: &[f64]) -> Map<String, Value> {
    names
        .zip(values)
        .map(|(n, v)| (n, Value::from(*v)))
        .collect()
}

fn pareto_json(study: &Study, state: &State, pareto: &[usize]) -> ParetoJson {
    let knee = knee_of(study, state, pareto);
    let members = pareto
        .iter()
        .map(|&i| {
            let e = &state.evaluations[i];
            let values: Vec<f64> = e.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
            Member {
                id: e.id.clone(),
                generation: e.generation,
                variables: named(study.file.variables.iter().map(|v| v.name.clone()), &values),
                objectives: named(
                    study.objectives.iter().map(|(m, _)| m.name.clone()),
                    &e.objectives,
                ),
                constraints: named(
                    study.constraints.iter().map(|c| c.measure.name.clone()),
                    &e.constraints,
                ),
                damper_file: format!("pareto/{}.json", e.id),
                damper: Value::Object(study.damper_at(&e.x).map().clone()),
            }
        })
        .collect();
    ParetoJson {
        study: study.file.name.clone(),
        generations_told: state.generation(),
        evaluations: state.evaluations.len(),
        objectives: study
            .objectives
            .iter()
            .map(|(m, g)| {
                serde_json::json!({
                    "name": m.name,
                    "metric": m.metric.key(),
                    "goal": match g { Goal::Min => "min", Goal::Max => "max" },
                    "scenarios": m.scenarios.iter().map(|&s| study.runs[s].label.clone()).collect::<Vec<_>>(),
                })
            })
            .collect(),
        knee: knee.map(|i| state.evaluations[i].id.clone()),
        hypervolume: state.hypervolume(study, pareto),
        members,
    }
}

/// The knee of the Pareto set (an index into the evaluations).
pub fn knee_of(study: &Study, state: &State, pareto: &[usize]) -> Option<usize> {
    let points: Vec<Vec<f64>> = pareto
        .iter()
        .map(|&i| state.evaluations[i].minimised(study))
        .collect();
    front::knee(&points).map(|k| pareto[k])
}

/// The best feasible evaluation in objective `j` (lowest index on ties).
pub fn best_in(study: &Study, state: &State, j: usize) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, e) in state.evaluations.iter().enumerate() {
        if !e.feasible() {
            continue;
        }
        let v = e.minimised(study)[j];
        if best.is_none_or(|(_, b)| v < b) {
            best = Some((i, v));
        }
    }
    best.map(|(i, _)| i)
}

/// What [`write_final`] wrote.
#[derive(Debug, Clone, Default)]
pub struct Written {
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// The summary's headline: the tuning to try first, or why there is none.
    pub headline: String,
}

/// A peak force–velocity curve of a damper on the rig: `(v, F_rebound, F_compression)` at
/// [`FV_VELOCITIES`] (a twin-tube's by [`qcar_fit::synth::peak_table`]; a damper of another
/// model, a map's included, on the same sine tests).
pub fn fv_curve(damper: &DamperJson) -> Result<Vec<[f64; 3]>> {
    if let Some(params) = damper.twin_tube() {
        return Ok(qcar_fit::synth::peak_table(
            &params,
            damper::OrificeLaw::default(),
            FV_AMPLITUDE_M,
            &FV_VELOCITIES,
            0.0,
            0,
        )?);
    }
    let spec: qcar_core::scenario::DamperSpec =
        serde_json::from_value(Value::Object(damper.map().clone()))
            .map_err(|e| Error::FvDamper(Box::new(e.into())))?;
    let model = qcar_core::scenario::damper_of(
        &Files::new(),
        &spec,
        damper::OrificeLaw::default(),
        Path::new("."),
        "damper",
    )?;
    FV_VELOCITIES
        .iter()
        .map(|&v| {
            let a = FV_AMPLITUDE_M;
            let mut s = damper::rig::RigSettings::sine(a, v / (std::f64::consts::TAU * a), 3);
            s.solver.rtol = 1e-10;
            let summary = damper::rig::run(model.as_ref(), &s, |_| {})?;
            Ok([v, summary.force_max, summary.force_min])
        })
        .collect()
}

/// Writes the end-of-study outputs: the Pareto dampers, the plots and `summary.md`.
pub fn write_final(
    files: &Files,
    study: &Study,
    state: &State,
    out: &Path,
    checks: &Checks<'_>,
) -> Result<Written> {
    let mut w = Written::default();
    let pareto = state.pareto();
    let dir = pareto_dir(out)?;
    let mut members = Vec::new();
    for &i in &pareto {
        let e = &state.evaluations[i];
        let name = format!("{}.json", e.id);
        let path = dir.join(&name);
        atomic::write_json(
            files,
            &path,
            &Value::Object(study.damper_at(&e.x).map().clone()),
        )?;
        w.files.push(path);
        members.push(name);
    }
    // a study resumed with more generations: members that left the front leave pareto/
    remove_members(state, &dir, &members)?;
    let knee = knee_of(study, state, &pareto);
    let bests: Vec<Option<usize>> = (0..study.objectives.len())
        .map(|j| best_in(study, state, j))
        .collect();
    // the front
    if study.objectives.len() >= 2 {
        for ext in ["svg", "png"] {
            let path = out.join(format!("front.{ext}"));
            qcar_plot::write_front(
                files,
                &path,
                &front_chart(study, state, &pareto, knee),
                (900, 640),
            )?;
            w.files.push(path);
        }
    }
    // force–velocity curves of the knee, the best in each objective and the base
    let mut curves: Vec<(String, Vec<[f64; 3]>)> = Vec::new();
    {
        let mut picked: Vec<(String, usize)> = Vec::new();
        if let Some(k) = knee {
            picked.push((format!("knee {}", state.evaluations[k].id), k));
        }
        for (j, b) in bests.iter().enumerate() {
            if let Some(b) = *b
                && !picked.iter().any(|(_, i)| *i == b)
            {
                picked.push((
                    format!(
                        "best {} {}",
                        study.objectives[j].0.name, state.evaluations[b].id
                    ),
                    b,
                ));
            }
        }
        for (label, i) in picked {
            let d = study.damper_at(&state.evaluations[i].x);
            curves.push((label, fv_curve(&d)?));
        }
        curves.push(("base".into(), fv_curve(&study.base)?));
        for ext in ["svg", "png"] {
            let path = out.join(format!("fv.{ext}"));
            qcar_plot::write_figure(files, &path, &[fv_chart(&curves)], (900, 640))?;
            w.files.push(path);
        }
    }
    // the sensitivities at the knee as bars: a row per variable, a bar per objective
    if let Some(sens) = checks.sensitivity
        && sens.values.iter().flatten().any(Option::is_some)
    {
        let chart = qcar_plot::BarChart {
            title: format!("sensitivity at the knee {}", sens.id),
            value_label: "normalised sensitivity (∂f/∂p)(p/f) [–]".into(),
            categories: study
                .file
                .variables
                .iter()
                .map(|v| v.name.clone())
                .collect(),
            groups: study
                .objectives
                .iter()
                .enumerate()
                .map(|(i, (m, _))| qcar_plot::BarGroup {
                    label: m.name.clone(),
                    values: sens
                        .values
                        .iter()
                        .map(|row| row.get(i).copied().flatten())
                        .collect(),
                })
                .collect(),
        };
        for ext in ["svg", "png"] {
            let path = out.join(format!("sensitivity.{ext}"));
            let height = (220 + 70 * study.n_var() as u32).min(1400);
            qcar_plot::write_bars(files, &path, &chart, (900, height))?;
            w.files.push(path);
        }
    }
    let (text, headline) = summary(study, state, &pareto, knee, &bests, &curves, checks);
    let path = out.join("summary.md");
    atomic::write_text(files, &path, &text)?;
    w.files.push(path);
    w.headline = headline;
    Ok(w)
}

/// `out/pareto`, created; refused when it is a symbolic link (the damper files would be
/// written, and former ones removed, outside the output folder).
fn pareto_dir(out: &Path) -> Result<PathBuf> {
    let dir = out.join("pareto");
    if std::fs::symlink_metadata(&dir).is_ok_and(|m| m.file_type().is_symlink()) {
        refuse!(
            "{} is a symbolic link: the front's damper files are written only into the output \
             folder itself; remove the link",
            dir.display()
        );
    }
    std::fs::create_dir_all(&dir).map_err(|e| Error::io("create the folder", &dir, e))?;
    Ok(dir)
}

/// Removes from `dir` the damper files of this study's evaluations (`<id>.json`) that are
/// not in `keep`; other files are left alone.
fn remove_members(state: &State, dir: &Path, keep: &[String]) -> Result<()> {
    for e in &state.evaluations {
        let name = format!("{}.json", e.id);
        let path = dir.join(&name);
        if !keep.contains(&name) && path.is_file() {
            std::fs::remove_file(&path)
                .map_err(|e| Error::io("remove the former front member", &path, e))?;
        }
    }
    Ok(())
}

/// Removes the end-of-study outputs (`summary.md`, the plots, the front's damper files) of
/// an earlier completion, when the study goes on (resumed with more generations): they would
/// describe a front that is no longer the study's. They are written again at its end.
pub fn remove_final(state: &State, out: &Path) -> Result<()> {
    for f in ["summary.md", "front.svg", "front.png", "fv.svg", "fv.png"] {
        let path = out.join(f);
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|e| Error::io("remove the outdated", &path, e))?;
        }
    }
    let dir = out.join("pareto");
    if dir.is_dir() && !std::fs::symlink_metadata(&dir).is_ok_and(|m| m.file_type().is_symlink()) {
        remove_members(state, &dir, &[])?;
    }
    Ok(())
}

fn fv_chart(curves: &[(String, Vec<[f64; 3]>)]) -> Chart {
    Chart {
        title: format!(
            "Peak force–velocity on the rig (sine, ±{:.0} mm)",
            FV_AMPLITUDE_M * 1e3
        ),
        x_label: "peak velocity v [m/s] (compression < 0 < rebound)".into(),
        y_label: "peak force F [N]".into(),
        series: curves
            .iter()
            .map(|(label, rows)| {
                let mut points: Vec<(f64, f64)> =
                    rows.iter().rev().map(|r| (-r[0], r[2])).collect();
                points.push((0.0, 0.0));
                points.extend(rows.iter().map(|r| (r[0], r[1])));
                Series {
                    label: label.clone(),
                    points,
                    markers: false,
                    color: None,
                }
            })
            .collect(),
    }
}

fn front_chart(
    study: &Study,
    state: &State,
    pareto: &[usize],
    knee: Option<usize>,
) -> qcar_plot::FrontChart {
    let xy = |e: &Evaluation| (e.objectives[0], e.objectives[1]);
    let (m0, m1) = (&study.objectives[0].0, &study.objectives[1].0);
    let label = |m: &super::study::Measure, g: Goal| {
        let unit = match m.metric.unit() {
            "mm" => "m",
            u => u,
        };
        let dir = match g {
            Goal::Min => "lower is better",
            Goal::Max => "higher is better",
        };
        let key = match m.aggregate {
            super::spec::Aggregate::Mean | super::spec::Aggregate::Each => {
                m.metric.key().to_string()
            }
            super::spec::Aggregate::Worst => format!("worst {}", m.metric.key()),
        };
        if unit.is_empty() {
            format!("{} ({key}, {dir})", m.name)
        } else {
            format!("{} ({key}) [{unit}], {dir}", m.name)
        }
    };
    let mut front: Vec<(f64, f64)> = pareto.iter().map(|&i| xy(&state.evaluations[i])).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    qcar_plot::FrontChart {
        title: format!(
            "{}: {} evaluations, {} on the front",
            study.file.name,
            state.evaluations.len(),
            pareto.len()
        ),
        x_label: label(m0, study.objectives[0].1),
        y_label: label(m1, study.objectives[1].1),
        feasible: state
            .evaluations
            .iter()
            .filter(|e| e.feasible())
            .map(xy)
            .collect(),
        infeasible: state
            .evaluations
            .iter()
            .filter(|e| e.error.is_none() && !e.feasible())
            .map(xy)
            .collect(),
        front,
        references: state
            .references
            .iter()
            .filter(|e| e.error.is_none())
            .map(|e| qcar_plot::LabelledPoint {
                label: format!(
                    "{}{}",
                    e.id.trim_start_matches("ref-"),
                    if e.feasible() { "" } else { " (infeasible)" }
                ),
                x: e.objectives[0],
                y: e.objectives[1],
                warning: false,
            })
            .collect(),
        knee: knee.map(|k| {
            let e = &state.evaluations[k];
            qcar_plot::LabelledPoint {
                label: format!("knee {}", e.id),
                x: e.objectives[0],
                y: e.objectives[1],
                warning: false,
            }
        }),
    }
}

/// The rebound / |compression| ratio of a curve at [`COMPARE_VELOCITY`].
fn rebound_ratio(curve: &[[f64; 3]]) -> Option<(f64, f64, f64)> {
    let r = curve
        .iter()
        .find(|r| (r[0] - COMPARE_VELOCITY).abs() < 1e-12)?;
    Some((r[1], r[2], r[1] / r[2].abs()))
}

fn summary(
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
