//! A study's outputs: after each generation `evaluations.csv`, `pareto.csv` and
//! `pareto.json`; at the end also each Pareto tuning as a damper file (`pareto/<id>.json`),
//! the front (`front.svg/.png`), the force–velocity curves of the knee, the best tuning in
//! each objective and the base tuning on the rig (`fv.svg/.png`), and `summary.md`.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result, refuse};
use serde::Serialize;
use serde_json::{Map, Value};

use super::damper::StudyDamper;
use super::evaluate::Evaluation;
use super::front;
use super::spec::Goal;
use super::state::State;
use super::study::Study;
use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
use qcar_plot::{Chart, Series};

pub use super::display::{COMPARE_VELOCITY, FV_AMPLITUDE_M, FV_VELOCITIES};
use super::display::{cell, unit_header};
use super::summary::{Checks, summary};

fn variable_header(study: &Study, i: usize) -> String {
    let v = &study.file.variables[i];
    let unit = match v.mode {
        super::spec::VariableMode::Scale => "× base".to_string(),
        super::spec::VariableMode::Value if study.base.is_twin_tube() => {
            damper::unit_of(&v.params[0]).unwrap_or("").to_string()
        }
        super::spec::VariableMode::Value => String::new(),
    };
    if unit.is_empty() || unit == "–" {
        v.name.clone()
    } else {
        format!("{} [{unit}]", v.name)
    }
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
                damper: Value::Object(study.file_form(&study.damper_at(&e.x))),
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
pub fn fv_curve(damper: &StudyDamper) -> Result<Vec<[f64; 3]>> {
    if let Some(params) = damper.twin_tube() {
        return Ok(qcar_fit::synth::peak_table(
            params,
            damper::OrificeLaw::default(),
            FV_AMPLITUDE_M,
            &FV_VELOCITIES,
            0.0,
            0,
        )?);
    }
    let model = qcar_core::scenario::damper_of(
        &Files::new(),
        &damper.spec,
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
            &Value::Object(study.file_form(&study.damper_at(&e.x))),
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
