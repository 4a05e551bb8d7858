//! `qcar tune`: the optimiser against dense samplings with known answers, infeasible and
//! failing studies, determinism, resume and ask/tell without a cluster, bad study files.

use std::path::{Path, PathBuf};
use std::process::Command;

use qcar::tune::{Study, evaluate::Evaluation, front};
use serde_json::{Value, json};

use crate::util::{qcar, qcar_err, qcar_ok, read_json, study_bump, with};

/// A study in `dir` (the shipped damper files copied there) with `extra` merged on top.
fn study(dir: &Path, extra: Value) -> PathBuf {
    for f in ["hard", "soft", "medium"] {
        std::fs::copy(
            qcar_testkit::repo_path(&format!("scenarios/dampers/{f}.json")),
            dir.join(format!("{f}.json")),
        )
        .unwrap();
    }
    let mut s = json!({
        "name": "t",
        "base_damper": "medium.json",
        "vehicle": {"preset": "golden_car"},
        "variables": [
            {"name": "rebound_valve", "params": ["a_max_ab", "a_const_ab"], "mode": "scale", "min": 0.4, "max": 2.5},
            {"name": "base_valve", "params": ["a_max_bc", "a_const_bc"], "mode": "scale", "min": 0.4, "max": 2.5}
        ],
        "scenarios": [{"label": "bump", "scenario": study_bump()}],
        "objectives": [
            {"name": "comfort", "metric": "accel_wk_rms_m_s2"},
            {"name": "road_holding", "metric": "tyre_load_rms_ratio"}
        ],
        "references": [{"label": "hard", "damper": "hard.json"}],
        "optimiser": {"population": 8, "generations": 3, "seed": 7}
    });
    if let (Some(o), Some(e)) = (s.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            o.insert(k.clone(), v.clone());
        }
    }
    let path = dir.join("study.json");
    std::fs::write(&path, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    path
}

/// The minimised objectives of the Pareto set of `evals`.
fn front_of(study: &Study, evals: &[Evaluation]) -> Vec<Vec<f64>> {
    let all: Vec<front::Evaluated> = evals.iter().map(|e| e.as_evaluated(study)).collect();
    front::pareto_set(&all)
        .into_iter()
        .map(|i| evals[i].minimised(study))
        .collect()
}

/// The optimiser's front on two variables matches the front of a dense 31 × 31 grid of the
/// same two variables: hypervolume within 1 % (same reference point), and every grid-front
/// point within 3 % of the objectives' range of the found front (the additive ε-indicator:
/// no grid-front point beats the found front by more than that in any objective). Both fronts
/// are runs of the study at its `solver_rtol` of 1e-4: the comparison is of the optimiser,
/// not of the integrator (both fronts come from runs at the same tolerance), and the 1537
/// runs take two thirds of the time they take at the default 1e-6.
#[test]
fn a_two_variable_front_matches_the_dense_grid_front() {
    let dir = tempfile::tempdir().unwrap();
    // the ISO class C road, where firmer damping holds the tyre and softer damping is
    // comfortable: a front, not a single best point
    let iso = json!({"road": {"type": "iso8608", "class": "C", "length_m": 100, "seed": 1},
                     "speed_m_s": 20, "duration_s": 4});
    let path = study(
        dir.path(),
        json!({"scenarios": [{"label": "iso_c", "scenario": iso}],
               "optimiser": {"population": 24, "generations": 24, "seed": 3},
               "solver_rtol": 1e-4}),
    );
    let out = dir.path().join("o");
    qcar_ok(dir.path(), &["tune", "study.json", "--out", "o"]);
    let study = Study::load(&qcar_core::Env::default(), &path).unwrap();
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(out.join("state.json")).unwrap()).unwrap();
    let found = front_of(&study, &state.evaluations);
    // the checkpoint's archive of the front is the Pareto set of every evaluation
    let all: Vec<front::Evaluated> = state
        .evaluations
        .iter()
        .map(|e| e.as_evaluated(&study))
        .collect();
    assert_eq!(state.pareto(), front::pareto_set(&all));
    let n = 31;
    let grid: Vec<Vec<f64>> = (0..n * n)
        .map(|k| {
            vec![
                (k / n) as f64 / (n - 1) as f64,
                (k % n) as f64 / (n - 1) as f64,
            ]
        })
        .collect();
    let evals = qcar::tune::evaluate_points(&qcar_core::Env::default(), &study, &grid)
        .unwrap()
        .unwrap();
    assert!(evals.iter().all(|e| e.error.is_none()));
    let dense = front_of(&study, &evals);
    // one reference point and one scale for both: the worst of either front plus 10 %
    let (mut lo, mut hi) = (vec![f64::INFINITY; 2], vec![f64::NEG_INFINITY; 2]);
    for p in found.iter().chain(&dense) {
        for j in 0..2 {
            lo[j] = lo[j].min(p[j]);
            hi[j] = hi[j].max(p[j]);
        }
    }
    let reference: Vec<f64> = (0..2).map(|j| hi[j] + 0.1 * (hi[j] - lo[j])).collect();
    let scaled = |f: &[Vec<f64>]| -> Vec<Vec<f64>> {
        f.iter()
            .map(|p| {
                (0..2)
                    .map(|j| (p[j] - lo[j]) / (reference[j] - lo[j]))
                    .collect()
            })
            .collect()
    };
    let (hv_found, hv_grid) = (
        front::hypervolume(&scaled(&found), &[1.0, 1.0]),
        front::hypervolume(&scaled(&dense), &[1.0, 1.0]),
    );
    // Zitzler's additive ε-indicator of each grid-front point: by how much (scaled) the
    // found front would have to improve to weakly dominate it (0: it already does)
    let (sf, sd) = (scaled(&found), scaled(&dense));
    let eps: Vec<f64> = sd
        .iter()
        .map(|g| {
            sf.iter()
                .map(|f| (f[0] - g[0]).max(f[1] - g[1]).max(0.0))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let gap = eps.iter().copied().fold(0.0, f64::max);
    if let Some(i) = eps.iter().position(|&g| g == gap) {
        eprintln!(
            "largest ε at the grid-front point {:?} (objectives)",
            dense[i]
        );
    }
    eprintln!(
        "found front {} points, hypervolume {hv_found:.5}; grid front {} points of {}, \
         hypervolume {hv_grid:.5} (ratio {:.5}); largest additive ε of a grid-front point over \
         the found front {gap:.4} (scaled)",
        found.len(),
        dense.len(),
        grid.len(),
        hv_found / hv_grid
    );
    assert!(
        (hv_found / hv_grid - 1.0).abs() < 0.01,
        "{hv_found} vs {hv_grid}"
    );
    assert!(gap < 0.03, "{gap}");
    assert!(found.len() >= 5, "{}", found.len());
}

/// One objective with a known answer: the linear damper coefficient of least tyre-load RMS
/// of the (linear, golden-car) quarter car on an ISO class B road, found by a fine scan; the
/// optimiser lands within 1 % of it.
#[test]
fn a_single_objective_finds_the_damping_of_least_tyre_load() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("linear.json"),
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    )
    .unwrap();
    let road = json!({"road": {"type": "iso8608", "class": "B", "length_m": 120, "seed": 2},
                      "speed_m_s": 20, "duration_s": 5});
    let s = json!({
        "name": "lin",
        "base_damper": "linear.json",
        "vehicle": {"preset": "golden_car"},
        "variables": [{"name": "c", "params": ["c_n_s_m"], "min": 200, "max": 8000}],
        "scenarios": [{"label": "iso_b", "scenario": road}],
        "objectives": [{"name": "road_holding", "metric": "tyre_load_rms_ratio"}],
        "optimiser": {"population": 12, "generations": 15, "seed": 5}
    });
    let path = dir.path().join("lin.json");
    std::fs::write(&path, s.to_string()).unwrap();
    qcar_ok(dir.path(), &["tune", "lin.json", "--out", "o"]);
    let study = Study::load(&qcar_core::Env::default(), &path).unwrap();
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/state.json")).unwrap())
            .unwrap();
    let best = state
        .evaluations
        .iter()
        .filter(|e| e.error.is_none())
        .min_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]))
        .unwrap();
    let c_opt = best.values[0].unwrap();
    // the scan: 41 points over the range, then 41 around the best of them
    let scan = |lo: f64, hi: f64| -> (f64, f64) {
        let xs: Vec<Vec<f64>> = (0..41)
            .map(|k| vec![lo + (hi - lo) * k as f64 / 40.0])
            .collect();
        let e = qcar::tune::evaluate_points(&qcar_core::Env::default(), &study, &xs)
            .unwrap()
            .unwrap();
        let b = e
            .iter()
            .min_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]))
            .unwrap();
        (b.x[0], b.values[0].unwrap())
    };
    let (u, _) = scan(0.0, 1.0);
    let (_, c_scan) = scan((u - 0.05).max(0.0), (u + 0.05).min(1.0));
    let lift_off = state.evaluations.iter().all(|e| e.error.is_none());
    eprintln!("optimiser c = {c_opt:.2} N s/m, scan c = {c_scan:.2} N s/m");
    assert!(lift_off);
    assert!(
        (c_opt / c_scan - 1.0).abs() < 0.01,
        "optimiser {c_opt} vs scan {c_scan}"
    );
    // the optimum is inside the range, not at a bound, and the summary names no bound
    assert!(c_scan > 300.0 && c_scan < 7000.0, "{c_scan}");
    let summary = std::fs::read_to_string(dir.path().join("o/summary.md")).unwrap();
    assert!(!summary.contains("Variables at a bound"), "{summary}");
}

#[test]
fn a_study_whose_optimum_lies_beyond_a_bound_names_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("linear.json"),
        r#"{"model": "linear", "c_n_s_m": 300}"#,
    )
    .unwrap();
    // least tyre load on the bump needs far more damping than 400 N s/m
    let s = json!({
        "name": "narrow",
        "base_damper": "linear.json",
        "vehicle": {"preset": "golden_car"},
        "variables": [{"name": "c", "params": ["c_n_s_m"], "min": 100, "max": 400}],
        "scenarios": [{"label": "bump", "scenario": study_bump()}],
        "objectives": [{"name": "road_holding", "metric": "tyre_load_rms_ratio"}],
        "optimiser": {"population": 8, "generations": 4, "seed": 3}
    });
    std::fs::write(dir.path().join("narrow.json"), s.to_string()).unwrap();
    let out = qcar_ok(dir.path(), &["tune", "narrow.json", "--out", "o"]);
    let summary = std::fs::read_to_string(dir.path().join("o/summary.md")).unwrap();
    assert!(summary.contains("## Variables at a bound"), "{summary}");
    assert!(
        summary.contains("`c` is at its upper bound (400.0 N s/m)"),
        "{summary}"
    );
    assert!(summary.contains("widen `max`"), "{summary}");
    assert!(
        out.contains("`c` is at its upper bound"),
        "stdout names it too:\n{out}"
    );
}

/// A study whose constraint no tuning can meet says so (summary, stdout), and candidates
/// whose damper is invalid (rod area a2 − a1 ≤ 0 for some combinations of the two
/// variables) are recorded as failed with the model's reason and never stop the study.
#[test]
fn an_infeasible_study_says_so_and_failed_evaluations_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    study(
        dir.path(),
        json!({
            "variables": [
                {"name": "a1", "params": ["a1"], "min": 4.0e-4, "max": 6.0e-4},
                {"name": "a2", "params": ["a2"], "min": 5.1e-4, "max": 7.0e-4}
            ],
            "constraints": [{"metric": "tyre_load_min_ratio", "min": 0.999}],
            "optimiser": {"population": 8, "generations": 2, "seed": 1}
        }),
    );
    let stdout = qcar_ok(dir.path(), &["tune", "study.json", "--out", "o"]);
    assert!(stdout.contains("INFEASIBLE"), "{stdout}");
    let summary = std::fs::read_to_string(dir.path().join("o/summary.md")).unwrap();
    assert!(summary.contains("INFEASIBLE"), "{summary}");
    assert!(
        summary.contains("tyre_load_min_ratio >= 0.999"),
        "{summary}"
    );
    let csv = std::fs::read_to_string(dir.path().join("o/evaluations.csv")).unwrap();
    let failed: Vec<&str> = csv.lines().filter(|l| l.contains("a2")).skip(1).collect();
    assert!(
        failed.iter().any(|l| l.contains("allowed is a2 > a1")),
        "no failed candidate recorded:\n{csv}"
    );
    let pareto = std::fs::read_to_string(dir.path().join("o/pareto.csv")).unwrap();
    assert_eq!(pareto.lines().count(), 1, "{pareto}");
}

fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = [
        "evaluations.csv",
        "pareto.csv",
        "pareto.json",
        "summary.md",
        "state.json",
    ]
    .iter()
    .map(|f| (f.to_string(), std::fs::read(dir.join(f)).unwrap()))
    .collect();
    let mut dampers: Vec<PathBuf> = std::fs::read_dir(dir.join("pareto"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dampers.sort();
    for p in dampers {
        files.push((
            p.file_name().unwrap().to_string_lossy().into(),
            std::fs::read(&p).unwrap(),
        ));
    }
    files
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (outputs(a), outputs(b));
    assert_eq!(x.len(), y.len());
    for ((n, p), (_, q)) in x.iter().zip(&y) {
        assert!(
            p == q,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// A generation runs in this process on typed cases: they are the cases its batch file (the
/// text `--ask` writes) parses to — names, labels, groups, parameters and every field of each
/// resolved scenario — so the local and the cluster path run the same scenarios.
#[test]
fn a_generations_typed_cases_are_the_cases_of_its_batch_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(d, json!({}));
    let env = qcar_core::Env::default();
    let s = Study::load(&env, &d.join("study.json")).unwrap();
    let mut state = qcar::tune::State::new(&s).unwrap();
    for g in 0..2 {
        let asked = state.ask(&s);
        let batch = qcar::batch::parse(&env, &asked.batch_text(&s), &s.dir).unwrap();
        let typed = s.cases(&asked.dampers);
        assert_eq!(typed.len(), asked.dampers.len() * s.scenarios.len());
        assert_eq!(typed.len(), batch.cases.len(), "generation {g}");
        for (t, b) in typed.iter().zip(&batch.cases) {
            assert!(t.scenario.is_ok(), "{}: {:?}", t.name, t.scenario);
            assert_eq!(t, b, "generation {g}, case {}", b.name);
        }
        // the next generation's candidates come from this one's results
        let rows = qcar::tune::run_generation(&env, &s, &asked, &|| {})
            .unwrap()
            .unwrap()
            .0;
        state.tell(&s, &asked, &rows).unwrap();
    }
}

/// A twin-tube base damper given as a scenario gives it (`{"model": "twin_tube", "params":
/// …}`) is the same study as its canonical-names file: the same typed candidates, the
/// cavitation constraint, variables by canonical names, and the same damper-file form.
#[test]
fn a_twin_tube_base_in_the_scenario_form_is_the_same_study() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(d, json!({}));
    let medium = read_json(&d.join("medium.json"));
    std::fs::write(
        d.join("medium_model.json"),
        json!({"model": "twin_tube", "params": medium}).to_string(),
    )
    .unwrap();
    let env = qcar_core::Env::default();
    let canonical = Study::load(&env, &d.join("study.json")).unwrap();
    study(d, json!({"base_damper": "medium_model.json"}));
    let model = Study::load(&env, &d.join("study.json")).unwrap();
    assert!(model.base.is_twin_tube());
    assert_eq!(model.constraints.len(), canonical.constraints.len());
    assert!(
        model.constraints[0]
            .measure
            .name
            .starts_with("no cavitation")
    );
    for x in [vec![0.0, 1.0], vec![0.3, 0.7]] {
        let (a, b) = (canonical.damper_at(&x), model.damper_at(&x));
        assert_eq!(a.spec, b.spec, "at {x:?}");
        assert_eq!(canonical.file_form(&a), model.file_form(&b), "at {x:?}");
        let ca = canonical.cases(&[("c".into(), a)]);
        let cb = model.cases(&[("c".into(), b)]);
        assert_eq!(ca, cb, "at {x:?}");
    }
    // a reference in that form keeps its own object in the batch text (and so in the digest),
    // `params` or not
    std::fs::write(d.join("paper.json"), r#"{"model": "twin_tube"}"#).unwrap();
    study(
        d,
        json!({"references": [{"label": "paper", "damper": "paper.json"}]}),
    );
    let s = Study::load(&env, &d.join("study.json")).unwrap();
    let asked = qcar::tune::State::new(&s).unwrap().ask(&s);
    let batch: Value = serde_json::from_str(&asked.batch_text(&s)).unwrap();
    let values = &batch["variants"][0]["values"];
    assert_eq!(values[1]["label"], "ref-paper", "{values}");
    assert_eq!(values[1]["value"], json!({"model": "twin_tube"}));
    assert_eq!(s.references[1].1.value("pk"), Some(2e5), "the paper's pk");
    // the tuned values are the variables' (a scale of the base's): not the base's
    let x = [1.0, 0.0];
    let tuned = canonical.damper_at(&x);
    let base_ab = canonical.base.value("a_max_ab").unwrap();
    assert_eq!(tuned.value("a_max_ab"), Some(base_ab * 2.5));
    assert_eq!(
        canonical.file_form(&tuned)["a_max_ab"].as_f64(),
        Some(base_ab * 2.5)
    );
}

/// Same seed, any thread count: the same study bit for bit; a study stopped after one
/// generation and resumed with more gives the files of one run of all generations; ask/tell
/// through `qcar batch --shard` and `qcar merge` gives them too.
#[test]
fn the_study_is_deterministic_resumes_and_asks_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(d, json!({}));
    let run = |out: &str, threads: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_qcar"))
            .args(["tune", "study.json", "--out", out])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run("one", "1");
    run("two", "2");
    assert_same(&d.join("one"), &d.join("two"));
    // resume: 1 generation, then the same study with 3
    let full = std::fs::read_to_string(d.join("study.json")).unwrap();
    let short = full.replace("\"generations\": 3", "\"generations\": 1");
    assert_ne!(short, full);
    std::fs::write(d.join("study.json"), &short).unwrap();
    qcar_ok(d, &["tune", "study.json", "--out", "res"]);
    std::fs::write(d.join("study.json"), &full).unwrap();
    let err = qcar_err(d, &["tune", "study.json", "--out", "res"]);
    assert!(err.contains("--resume"), "{err}");
    qcar_ok(d, &["tune", "study.json", "--out", "res", "--resume"]);
    assert_same(&d.join("one"), &d.join("res"));
    // ask/tell, each generation in two shards
    for g in 0..=3 {
        let asked = qcar_ok(d, &["tune", "study.json", "--out", "at", "--ask"]);
        let gdir = format!("at/generations/g{g:04}");
        assert!(asked.contains(&format!("{gdir}/batch.json")), "{asked}");
        for shard in ["0/2", "1/2"] {
            qcar_ok(
                d,
                &[
                    "batch",
                    &format!("{gdir}/batch.json"),
                    "--out",
                    &gdir,
                    "--shard",
                    shard,
                ],
            );
        }
        if g == 1 {
            // results of an edited copy of the batch, run into the generation's folder, are
            // refused (the shards carry the digest of the cases they ran), and so are those of
            // the edited batch file itself
            let text = std::fs::read_to_string(d.join(format!("{gdir}/batch.json"))).unwrap();
            let edited = text.replace("\"speed_m_s\": 10", "\"speed_m_s\": 12");
            assert_ne!(edited, text);
            std::fs::write(d.join("edited.json"), &edited).unwrap();
            for shard in ["0/2", "1/2"] {
                qcar(
                    d,
                    &["batch", "edited.json", "--out", &gdir, "--shard", shard],
                );
            }
            qcar(d, &["merge", &gdir]);
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("ran other cases"), "{e}");
            std::fs::write(d.join(format!("{gdir}/batch.json")), &edited).unwrap();
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("not the batch this study asked for"), "{e}");
            std::fs::write(d.join(format!("{gdir}/batch.json")), &text).unwrap();
            for shard in ["0/2", "1/2"] {
                let batch = format!("{gdir}/batch.json");
                qcar_ok(d, &["batch", &batch, "--out", &gdir, "--shard", shard]);
            }
        }
        // the shards alone are not the results
        if g == 0 {
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("qcar merge"), "{e}");
        }
        qcar_ok(d, &["merge", &gdir]);
        if g == 1 {
            // a row whose index was edited: the message says what differs
            let path = d.join(format!("{gdir}/results.json"));
            let text = std::fs::read_to_string(&path).unwrap();
            let mut v: Value = serde_json::from_str(&text).unwrap();
            v["results"][0]["index"] = json!(5);
            std::fs::write(&path, v.to_string()).unwrap();
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("its `index` is 5, not 0"), "{e}");
            // a number no run gives (a negative RMS): it moved the front without a word
            let mut v: Value = serde_json::from_str(&text).unwrap();
            v["results"][0]["metrics"]["accel_wk_rms_m_s2"] = json!(-5);
            std::fs::write(&path, v.to_string()).unwrap();
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("`accel_wk_rms_m_s2` = -5 is below zero"), "{e}");
            std::fs::write(&path, &text).unwrap();
        }
        qcar_ok(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
        if g == 0 {
            // told once: the same results again are another generation's
            let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--tell", &gdir]);
            assert!(e.contains("generation 1"), "{e}");
        }
    }
    assert_same(&d.join("one"), &d.join("at"));
    let e = qcar_err(d, &["tune", "study.json", "--out", "at", "--ask"]);
    assert!(e.contains("complete"), "{e}");
    // a changed study does not continue another's checkpoint
    std::fs::write(
        d.join("study.json"),
        full.replace("\"seed\": 7", "\"seed\": 8"),
    )
    .unwrap();
    let e = qcar_err(d, &["tune", "study.json", "--out", "res", "--resume"]);
    assert!(e.contains("other settings"), "{e}");
}

/// A local study stopped by SIGINT keeps its whole generations (exit 130) and `--resume`
/// finishes it with the files of an uninterrupted run.
#[test]
fn an_interrupted_study_resumes_to_the_same_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(
        d,
        json!({"optimiser": {"population": 8, "generations": 40, "seed": 7}}),
    );
    qcar_ok(d, &["tune", "study.json", "--out", "full"]);
    let child = Command::new(env!("CARGO_BIN_EXE_qcar"))
        .args(["tune", "study.json", "--out", "cut"])
        .current_dir(d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait for the checkpoint of a few generations, then interrupt
    let start = std::time::Instant::now();
    loop {
        let told = std::fs::read_to_string(d.join("cut/state.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .map_or(0, |v| v["history"].as_array().map_or(0, Vec::len));
        if told >= 3 || start.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    qcar_ok(d, &["tune", "study.json", "--out", "cut", "--resume"]);
    assert_same(&d.join("full"), &d.join("cut"));
}

/// Bad study files are refused before anything runs, naming the field and what is allowed.
#[test]
fn bad_study_files_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // damper files that are no valid damper, refused when the study is read, by their field
    std::fs::write(
        d.join("lin_neg.json"),
        r#"{"model": "linear", "c_n_s_m": -5}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("tt_bad.json"),
        r#"{"model": "twin_tube", "params": {"a2": 1e-4}}"#,
    )
    .unwrap();
    let cases: Vec<(Value, &str)> = vec![
        (
            json!({"references": [{"label": "l", "damper": "lin_neg.json"}]}),
            "at `references[0].damper`: invalid damper file lin_neg.json: `c_n_s_m` = -5",
        ),
        (
            json!({"base_damper": "tt_bad.json"}),
            "at `base_damper`: invalid damper file tt_bad.json: `params.a2` = 0.0001",
        ),
        (
            json!({"variables": [{"name": "x", "params": ["a_max_xx"], "min": 1e-6, "max": 1e-5}]}),
            "variables[0].params[0]`: unknown twin-tube parameter `a_max_xx`",
        ),
        (
            json!({"variables": [{"name": "x", "params": ["pk"], "min": -1e6, "max": 1e6}]}),
            "variables[0].min`",
        ),
        (
            json!({"variables": [{"name": "x", "params": ["pk"], "min": 2e6, "max": 1e6}]}),
            "allowed are finite min < max",
        ),
        (
            json!({"objectives": [{"name": "c", "metric": "accel_wk_rms"}]}),
            "unknown metric `accel_wk_rms`",
        ),
        (
            json!({"scenarios": [
                       {"label": "a", "scenario": study_bump()}, {"label": "b", "scenario": study_bump()},
                       {"label": "c", "scenario": study_bump()}],
                   "objectives": [
                       {"name": "comfort", "metric": "accel_wk_rms_m_s2", "aggregate": "each"},
                       {"name": "rh", "metric": "tyre_load_rms_ratio", "aggregate": "each"}]}),
            "6 objectives once `each` gives one per scenario: at most 4",
        ),
        (
            json!({"objectives": [{"name": "c", "metric": "accel_wk_rms_m_s2", "aggregate": "max"}]}),
            "unknown variant `max`, expected one of `mean`, `worst`, `each`",
        ),
        (
            json!({"robustness": {"tolerance": 0.9}}),
            "at `robustness.tolerance`: 0.9: allowed is a relative spread in [1e-4, 0.5]",
        ),
        (
            json!({"objectives": [{"name": "e", "metric": "eusama_percent"}]}),
            "result of the EUSAMA rig, and scenario `bump` is a road",
        ),
        (
            json!({"objectives": [{"name": "c", "metric": "accel_wk_rms_m_s2", "scenarios": ["iso"]}]}),
            "no scenario `iso`",
        ),
        (
            json!({"optimiser": {"population": 7}}),
            "optimiser.population`: 7: allowed is an even number",
        ),
        (
            json!({"optimiser": {"population": 2000, "generations": 10000}}),
            "simulations: at most",
        ),
        (json!({"base_damper": "nowhere.json"}), "base_damper"),
        (json!({"speed": 3}), "unknown field `speed`"),
        (
            json!({"constraints": [{"metric": "bump_stop_s"}]}),
            "give `min`, `max` or both",
        ),
    ];
    for (extra, want) in cases {
        study(d, extra.clone());
        let o = qcar(d, &["check", "study.json"]);
        assert!(!o.status.success(), "{extra}");
        let e = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(e.contains(want), "{extra}: {e}");
        let e = qcar_err(d, &["tune", "study.json", "--out", "o"]);
        assert!(e.contains(want), "{extra}: {e}");
        assert!(!d.join("o/state.json").exists(), "{extra}");
    }
    study(d, json!({}));
    let e = qcar_err(d, &["tune", "study.json", "--out", "o", "--resume"]);
    assert!(e.contains("holds no checkpoint"), "{e}");
    let e = qcar_err(d, &["tune", "study.json", "--out", "o", "--tell", "o"]);
    assert!(e.contains("state.json"), "{e}");
    let o = qcar(d, &["check", "study.json"]);
    assert!(o.status.success());
}

/// A checkpoint edited by hand or damaged is refused on `--resume` with the file and the
/// field, never a panic (a Pareto index past the evaluations panicked in the report), and a
/// generation past the history is not taken as a finished study; the untouched checkpoint
/// still resumes.
#[test]
fn a_tampered_checkpoint_is_refused_naming_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(
        d,
        json!({"optimiser": {"population": 4, "generations": 1, "seed": 7}}),
    );
    qcar_ok(d, &["tune", "study.json", "--out", "o"]);
    let path = d.join("o/state.json");
    let good = std::fs::read_to_string(&path).unwrap();
    let state: Value = serde_json::from_str(&good).unwrap();
    let n = state["evaluations"].as_array().unwrap().len();
    type Edit = fn(&mut Value);
    let edits: [(Edit, &str); 7] = [
        (
            |s| s["pareto"] = json!([0, 99999]),
            "`pareto[1]` = 99999, but there are",
        ),
        (|s| s["pareto"] = json!([1, 0]), "`pareto[1]` = 0 after 1"),
        (
            |s| s["optimiser"]["generation"] = json!(4294967295u64),
            "`optimiser.generation` = 4294967295 but `history` has 2 generation(s) told",
        ),
        (
            |s| s["evaluations"][2]["values"] = json!([1]),
            "`evaluations[2]`",
        ),
        (
            |s| s["evaluations"][0]["objectives"] = json!([0.5]),
            "1 objective(s)",
        ),
        (
            |s| s["evaluations"][1]["generation"] = json!(7),
            "`generation` = 7",
        ),
        (
            |s| {
                let i = s["pareto"][0].as_u64().unwrap() as usize;
                let e = &mut s["evaluations"][i];
                e["error"] = json!("x");
                e["objectives"] = json!([]);
                e["constraints"] = json!([]);
            },
            "which failed or is infeasible",
        ),
    ];
    for (edit, want) in edits {
        let mut s = state.clone();
        edit(&mut s);
        std::fs::write(&path, serde_json::to_string(&s).unwrap()).unwrap();
        let e = qcar_err(d, &["tune", "study.json", "--out", "o", "--resume"]);
        assert!(!e.contains("panicked"), "{want}: {e}");
        assert!(e.contains("state.json") && e.contains(want), "{want}: {e}");
        assert!(e.contains("changed or damaged"), "{e}");
    }
    assert!(n > 2, "{n} evaluations");
    std::fs::write(&path, &good).unwrap();
    qcar_ok(d, &["tune", "study.json", "--out", "o", "--resume"]);
}

/// The shipped study is valid and its schema is printed.
#[test]
fn the_shipped_study_checks_and_has_a_schema() {
    let out = qcar_ok(
        &qcar_testkit::repo_path("."),
        &["check", "scenarios/tune_golden_car.json"],
    );
    assert!(out.contains("study tune_golden_car: 5 variables"), "{out}");
    let schema = qcar_ok(&qcar_testkit::repo_path("."), &["schema", "tune"]);
    let v: Value = serde_json::from_str(&schema).unwrap();
    assert!(v["properties"]["variables"].is_object(), "{schema}");
}

/// Hostile pass of issue 30: a scenario's `set` of a vehicle field was silently replaced by
/// the study's `vehicle` (the study ran as if it were not there); it is refused.
#[test]
fn a_vehicle_set_that_the_studys_vehicle_would_replace_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(
        d,
        json!({"scenarios": [{"label": "bump", "scenario": study_bump(),
                              "set": {"vehicle.sprung_mass_kg": 1e9}}]}),
    );
    let out = qcar(d, &["check", "study.json"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stdout);
    assert!(
        e.contains("at `scenarios[0].set.vehicle.sprung_mass_kg`")
            && e.contains("the study's `vehicle` replaces"),
        "{e}"
    );
}

/// A map damper as the base: its halves are the variables, the Pareto tunings are map files
/// with their scales, and `fv.png` shows their curves.
#[test]
fn a_map_base_damper_tunes_its_halves_and_draws_their_curves() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    study(d, json!({}));
    std::fs::write(
        d.join("fv.csv"),
        "v [m/s], F [N]\n-1.5, -1400\n-0.5, -700\n0, 0\n0.5, 1500\n1.5, 2600\n",
    )
    .unwrap();
    std::fs::write(d.join("map.json"), r#"{"model": "map", "file": "fv.csv"}"#).unwrap();
    let mut s: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("study.json")).unwrap()).unwrap();
    s["base_damper"] = json!("map.json");
    s["variables"] = json!([
        {"name": "rebound", "params": ["rebound_scale"], "mode": "scale", "min": 0.5, "max": 2},
        {"name": "compression", "params": ["compression_scale"], "mode": "scale", "min": 0.5, "max": 2}
    ]);
    s["references"] = json!([]);
    s["optimiser"] = json!({"population": 8, "generations": 1, "seed": 1});
    std::fs::write(d.join("study.json"), s.to_string()).unwrap();
    qcar_ok(d, &["tune", "study.json", "--out", "o"]);
    assert!(d.join("o/fv.png").is_file() && d.join("o/fv.svg").is_file());
    let pareto: Vec<PathBuf> = std::fs::read_dir(d.join("o/pareto"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(!pareto.is_empty());
    for p in &pareto {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        assert_eq!(v["model"], "map", "{v}");
        assert_eq!(v["table"][4], json!([1.5, 2600.0]), "{v}");
        let k = v["rebound_scale"].as_f64().unwrap();
        assert!((0.5..=2.0).contains(&k), "{v}");
        // the tuning runs again from its own file, with its scales
        qcar_ok(
            d,
            &[
                "rig",
                "--damper",
                p.to_str().unwrap(),
                "--amplitude",
                "0.02",
                "--frequency",
                "2",
            ],
        );
    }
}

#[test]
fn a_linear_reference_in_a_twin_tube_study_is_evaluated_and_pressures_read_in_bar() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        qcar_testkit::repo_path("scenarios/dampers/hard_linear.json"),
        d.join("hard_linear.json"),
    )
    .unwrap();
    let path = study(
        d,
        json!({
            "variables": [
                {"name": "rebound_valve", "params": ["a_max_ab", "a_const_ab"], "mode": "scale", "min": 0.4, "max": 2.5},
                {"name": "pk", "params": ["pk"], "min": 1.0e6, "max": 5.0e6}
            ],
            "references": [
                {"label": "hard", "damper": "hard.json"},
                {"label": "lin", "damper": "hard_linear.json"}
            ],
            "optimiser": {"population": 8, "generations": 1, "seed": 7}
        }),
    );
    qcar_ok(d, &["check", path.to_str().unwrap()]);
    qcar_ok(d, &["tune", path.to_str().unwrap(), "--out", "out"]);
    let csv = std::fs::read_to_string(d.join("out/evaluations.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let lin: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("ref-lin,"))
        .expect("the linear reference's row")
        .split(',')
        .collect();
    let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
    // the no-cavitation bound does not apply to a damper without chambers: no value, and the
    // reference is feasible with its metrics
    assert_eq!(lin[col("no cavitation")], "NaN", "{csv}");
    assert_eq!(lin[col("feasible")], "true", "{csv}");
    assert!(lin[col("comfort")].parse::<f64>().unwrap() > 0.0);
    let twin: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("ref-hard,"))
        .unwrap()
        .split(',')
        .collect();
    assert!(
        twin[col("no cavitation")].parse::<f64>().unwrap() > 1e4,
        "the twin-tube has a value"
    );
    // the summary shows pk in bar and the scales with three decimals (the CSV keeps SI)
    let summary = std::fs::read_to_string(d.join("out/summary.md")).unwrap();
    assert!(summary.contains("pk [bar]"), "{summary}");
    assert!(
        summary.contains("| 30.00 |"),
        "hard's pk of 30 bar:\n{summary}"
    );
    assert!(header.contains(&"pk [Pa]"), "{header:?}");
    // its checkpoint, whose bound that does not apply is `null`, resumes to a second
    // generation (it was refused as "not a qcar tune checkpoint": a null read as a number)
    let state = std::fs::read_to_string(d.join("out/state.json")).unwrap();
    assert!(
        state.contains("null"),
        "the linear reference's bound: {state}"
    );
    let told = serde_json::from_str::<qcar::tune::State>(&state)
        .unwrap()
        .generation();
    let mut file = read_json(&path);
    file["optimiser"]["generations"] = json!(2);
    std::fs::write(&path, file.to_string()).unwrap();
    qcar_ok(
        d,
        &["tune", path.to_str().unwrap(), "--out", "out", "--resume"],
    );
    let resumed: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/state.json")).unwrap()).unwrap();
    assert_eq!(resumed.generation(), told + 1);
    let lin = resumed
        .references
        .iter()
        .find(|e| e.id == "ref-lin")
        .unwrap();
    assert!(lin.constraints[0].is_nan(), "{:?}", lin.constraints);
}

#[test]
fn a_worst_case_objective_is_the_largest_value_over_its_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let slow = with(study_bump(), json!({"speed_m_s": 5, "duration_s": 3}));
    // the same study over one scenario, the other, and both: mean and worst
    let run = |name: &str, scenarios: Value, aggregate: &str| -> Vec<f64> {
        let sub = d.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let path = study(
            &sub,
            json!({
                "scenarios": scenarios,
                "objectives": [
                    {"name": "comfort", "metric": "accel_wk_rms_m_s2", "aggregate": aggregate},
                    {"name": "road_holding", "metric": "tyre_load_rms_ratio", "aggregate": aggregate}
                ],
                "optimiser": {"population": 4, "generations": 1, "seed": 7}
            }),
        );
        qcar_ok(&sub, &["tune", path.to_str().unwrap(), "--out", "o"]);
        let state: qcar::tune::State =
            serde_json::from_str(&std::fs::read_to_string(sub.join("o/state.json")).unwrap())
                .unwrap();
        // the references are the same dampers in every study: compare them
        state
            .references
            .iter()
            .flat_map(|r| r.objectives.clone())
            .collect()
    };
    let fast = run(
        "fast",
        json!([{"label": "fast", "scenario": study_bump()}]),
        "mean",
    );
    let slow_only = run("slow", json!([{"label": "slow", "scenario": slow}]), "mean");
    let both =
        json!([{"label": "fast", "scenario": study_bump()}, {"label": "slow", "scenario": slow}]);
    let worst = run("worst", both.clone(), "worst");
    let mean = run("mean", both.clone(), "mean");
    // `each`: one objective per scenario, comfort_fast, comfort_slow, road_holding_fast, ...
    let each = run("each", both, "each");
    assert_eq!(each.len(), 2 * fast.len());
    for r in 0..fast.len() / 2 {
        let (f, sl) = (&fast[2 * r..2 * r + 2], &slow_only[2 * r..2 * r + 2]);
        assert_eq!(
            each[4 * r..4 * r + 4],
            [f[0], sl[0], f[1], sl[1]],
            "reference {r}"
        );
    }
    let summary = std::fs::read_to_string(d.join("each/o/summary.md")).unwrap();
    assert!(summary.contains("comfort_slow"), "{summary}");
    assert_eq!(worst.len(), fast.len());
    for k in 0..worst.len() {
        assert_eq!(worst[k], fast[k].max(slow_only[k]), "objective {k}");
        assert_eq!(mean[k], 0.5 * (fast[k] + slow_only[k]), "objective {k}");
        assert!(fast[k] != slow_only[k], "the two scenarios differ");
    }
    let summary = std::fs::read_to_string(d.join("worst/o/summary.md")).unwrap();
    assert!(summary.contains("(min, worst scenario)"), "{summary}");
}

#[test]
fn the_knees_sensitivities_are_the_runs_at_one_percent_either_side() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(d, json!({}));
    let sens = read_json(&d.join("o/sensitivity.json"));
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap()).unwrap();
    let knee = state
        .evaluations
        .iter()
        .find(|e| e.id == sens["id"].as_str().unwrap())
        .expect("the knee");
    let c = knee.values[0].unwrap();
    // the same car and bump as a plain scenario, run by `qcar run` at 0.99 c, c and 1.01 c
    let metric = |c_value: f64, key: &str| linear_bump_metrics(d, c_value)[key].as_f64().unwrap();
    for (i, key) in ["accel_wk_rms_m_s2", "tyre_load_rms_ratio"]
        .iter()
        .enumerate()
    {
        let (lo, hi) = (c * 0.99, c * 1.01);
        let want = (metric(hi, key) - metric(lo, key)) / (hi - lo) * c / metric(c, key);
        let got = sens["values"][0][i].as_f64().unwrap();
        eprintln!("S({key}, c = {c:.1} N s/m) = {got:.4} (qcar run: {want:.4})");
        assert!(
            (got - want).abs() < 1e-6 * want.abs().max(1e-3),
            "{key}: {got} vs {want}"
        );
    }
    // more damping: a harsher ride
    assert!(sens["values"][0][0].as_f64().unwrap() > 0.0);
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(summary.contains("## Sensitivity at the knee"), "{summary}");
}

/// A JSON file.
/// The evaluation of `state` whose id is the JSON string `id`.
fn evaluation<'a>(state: &'a qcar::tune::State, id: &Value) -> &'a Evaluation {
    let id = id.as_str().unwrap();
    state.evaluations.iter().find(|e| e.id == id).unwrap()
}

#[test]
fn a_linear_dampers_robustness_band_is_its_metrics_at_minus_and_plus_five_percent() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(
        d,
        json!({"constraints": [{"metric": "travel_max_m", "max": 1.0}],
               "robustness": {"tolerance": 0.05, "corners": 2}}),
    );
    let bands = read_json(&d.join("o/robustness.json"));
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap()).unwrap();
    let metric = |c_value: f64, key: &str| linear_bump_metrics(d, c_value)[key].as_f64().unwrap();
    for band in bands.as_array().unwrap() {
        let e = evaluation(&state, &band["id"]);
        let c = e.values[0].unwrap();
        // one variable: every point of the band is 0.95 c or 1.05 c
        assert_eq!(band["points"], 4);
        for (i, key) in ["accel_wk_rms_m_s2", "tyre_load_rms_ratio"]
            .iter()
            .enumerate()
        {
            let runs = [metric(0.95 * c, key), metric(c, key), metric(1.05 * c, key)];
            let lo = runs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = runs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (bl, bh) = (
                band["min"][i].as_f64().unwrap(),
                band["max"][i].as_f64().unwrap(),
            );
            assert!((bl - lo).abs() <= 1e-9 * lo, "{key} min: {bl} vs {lo}");
            assert!((bh - hi).abs() <= 1e-9 * hi, "{key} max: {bh} vs {hi}");
            assert!(bh > bl, "the band has a width");
        }
        assert_eq!(band["broken"], json!([]), "a 1 m travel bound holds");
    }
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(
        summary.contains("## Robustness (every variable ±5 %)"),
        "{summary}"
    );
    assert!(summary.contains("all 4 points feasible"), "{summary}");
}

#[test]
fn load_cases_run_every_scenario_at_each_payload_and_measures_choose_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(
        d,
        json!({
            "load_cases": [{"name": "driver", "payload_kg": 0}, {"name": "laden", "payload_kg": 90}],
            "objectives": [
                {"name": "comfort", "metric": "accel_wk_rms_m_s2", "aggregate": "each"},
                {"name": "road_holding", "metric": "tyre_load_rms_ratio", "aggregate": "worst",
                 "load_cases": ["laden"]}
            ],
            "constraints": [{"name": "stop", "metric": "bump_stop_s", "max": 0.5,
                             "load_cases": ["laden"]}],
            "optimiser": {"population": 4, "generations": 1, "seed": 4}
        }),
    );
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap()).unwrap();
    // the base tuning (c = 1500 N s/m) against plain runs at 0 and 90 kg
    let base = &state.references[0];
    let (driver, laden) = (
        linear_bump_metrics_at(d, 1500.0, 0.0),
        linear_bump_metrics_at(d, 1500.0, 90.0),
    );
    let m = |v: &Value, k: &str| v[k].as_f64().unwrap();
    assert_eq!(
        base.objectives,
        vec![
            m(&driver, "accel_wk_rms_m_s2"),
            m(&laden, "accel_wk_rms_m_s2"),
            m(&laden, "tyre_load_rms_ratio"),
        ]
    );
    // the payload changes the car: the laden run is another run
    assert_ne!(
        m(&driver, "accel_wk_rms_m_s2"),
        m(&laden, "accel_wk_rms_m_s2")
    );
    // the laden car, 56 mm lower, reaches its bump stop on the 7 cm bump
    assert!(m(&laden, "bump_stop_s") > 0.0 && m(&driver, "bump_stop_s") == 0.0);
    assert_eq!(base.constraints, vec![m(&laden, "bump_stop_s")]);
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(
        summary.contains("comfort_bump-laden") && summary.contains("1 scenario at 2 load cases"),
        "{summary}"
    );
    // a load case the study lacks, and a run whose payload puts the car on its stop
    let study_json = read_json(&d.join("study.json"));
    let bad = |name: &str, edit: &dyn Fn(&mut Value)| -> String {
        let mut s = study_json.clone();
        edit(&mut s);
        std::fs::write(d.join(name), s.to_string()).unwrap();
        let out = qcar(d, &["check", name]);
        assert!(!out.status.success(), "{name} must be invalid");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let e = bad("b1.json", &|s| {
        s["constraints"][0]["load_cases"] = json!(["full"]);
    });
    assert!(
        e.contains("constraints[0].load_cases[0]") && e.contains("driver, laden"),
        "{e}"
    );
    let e = bad("b2.json", &|s| {
        s["load_cases"][1]["payload_kg"] = json!(150);
    });
    assert!(
        e.contains("at load case `laden` (150 kg)") && e.contains("`vehicle.payload_kg` = 150"),
        "{e}"
    );
    let e = bad("b3.json", &|s| {
        s["load_cases"][1]["payload_kg"] = json!(90000);
    });
    assert!(e.contains("load_cases[1].payload_kg"), "{e}");
    // the name rule said once; a payload in the study's vehicle named there
    let e = bad("b4.json", &|s| {
        s["load_cases"][1]["name"] = json!("a".repeat(33));
    });
    assert!(e.contains("1–32 letters"), "{e}");
    let e = bad("b5.json", &|s| {
        s["vehicle"]["payload_kg"] = json!(20);
    });
    assert!(e.contains("at `vehicle.payload_kg`"), "{e}");
    // two runs with one label: both named
    let e = bad("b6.json", &|s| {
        s["scenarios"] = json!([
            {"label": "a-b", "scenario": study_bump()},
            {"label": "a", "scenario": study_bump()}
        ]);
        s["load_cases"] =
            json!([{"name": "c", "payload_kg": 0}, {"name": "b-c", "payload_kg": 10}]);
        s["objectives"] = json!([{"name": "comfort", "metric": "accel_wk_rms_m_s2"}]);
        s["constraints"] = json!([]);
    });
    assert!(
        e.contains("scenario `a` at load case `b-c`")
            && e.contains("scenario `a-b` at load case `c`"),
        "{e}"
    );
    // a release run that cannot run is refused when the study is read, not failed at its end
    let e = bad("b7.json", &|s| {
        s["scenarios"][0]["scenario"]["duration_s"] = json!(11000);
        s["release"] = json!({"speed_factors": [0.1, 1]});
    });
    assert!(
        e.contains("release.speed_factors[0]") && e.contains("bump-driver"),
        "{e}"
    );
    // a tolerance in the message as a number people read, and a silly one refused
    for t in ["1e300", "1e-300"] {
        let e = bad("b8.json", &|s| {
            s["robustness"] = json!({"tolerance": t.parse::<f64>().unwrap()});
        });
        assert!(
            e.contains("robustness.tolerance") && !e.contains("00000000"),
            "{e}"
        );
    }
}

#[test]
fn the_release_check_runs_the_chosen_tuning_and_the_references_at_other_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("hard.json"),
        r#"{"model": "linear", "c_n_s_m": 4000}"#,
    )
    .unwrap();
    linear_comfort_study(
        d,
        json!({"references": [{"label": "hard", "damper": "hard.json"}],
               "release": {"speed_factors": [0.5, 1.5]}}),
    );
    let cases = read_json(&d.join("o/release.json"));
    let cases = cases.as_array().unwrap();
    assert_eq!(cases.len(), 2, "one road scenario at two speeds");
    let knee_c = {
        let state: qcar::tune::State =
            serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap())
                .unwrap();
        let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
        let id = summary
            .split("## Release check of the knee ")
            .nth(1)
            .expect("a release section")
            .split_whitespace()
            .next()
            .unwrap()
            .to_string();
        state
            .evaluations
            .iter()
            .find(|e| e.id == id)
            .unwrap()
            .values[0]
            .unwrap()
    };
    for case in cases {
        let factor = case["speed_factor"].as_f64().unwrap();
        assert_eq!(case["speed_m_s"].as_f64().unwrap(), 10.0 * factor);
        // each tuning against a plain run at that speed over the same distance (20 m)
        let tunings = case["tunings"].as_array().unwrap();
        let labels: Vec<&str> = tunings
            .iter()
            .map(|t| t["label"].as_str().unwrap())
            .collect();
        assert!(labels[0].starts_with("knee "), "{labels:?}");
        assert_eq!(labels[1..], ["reference base", "reference hard"]);
        let mut worse = Vec::new();
        for (t, c) in tunings.iter().zip([knee_c, 1500.0, 4000.0]) {
            let mut sc = study_bump();
            sc["name"] = json!("s");
            sc["vehicle"] = json!({"preset": "golden_car"});
            sc["damper"] = json!({"model": "linear", "c_n_s_m": c});
            sc["speed_m_s"] = json!(10.0 * factor);
            sc["duration_s"] = json!(2.0 / factor);
            std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
            qcar_ok(d, &["run", "s.json", "--no-mcap", "--out", "r"]);
            let m = read_json(&d.join("r/metrics.json"));
            let metrics: std::collections::BTreeMap<String, f64> = t["metrics"]
                .as_array()
                .unwrap()
                .iter()
                .map(|kv| (kv[0].as_str().unwrap().to_string(), kv[1].as_f64().unwrap()))
                .collect();
            for key in [
                "lift_off_s",
                "bump_stop_s",
                "travel_min_m",
                "tyre_load_rms_ratio",
            ] {
                assert_eq!(
                    metrics[key],
                    m[key].as_f64().unwrap(),
                    "{key} at {factor}× of c = {c}"
                );
            }
            worse.push(metrics);
        }
        // a marked metric is worse than both references, an unmarked one is not
        let marked: Vec<&str> = case["worse_than_all"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_str().unwrap())
            .collect();
        for (key, larger_worse) in [("tyre_load_rms_ratio", true), ("travel_min_m", false)] {
            let (x, a, b) = (worse[0][key], worse[1][key], worse[2][key]);
            let is_worse = if larger_worse {
                x > a && x > b
            } else {
                x < a && x < b
            };
            assert_eq!(marked.contains(&key), is_worse, "{key}: {x} vs {a}, {b}");
        }
    }
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(summary.contains("| bump | 15.0 m/s (1.5×) |"), "{summary}");
}

/// The 2-D hypervolume of `points` (minimised) below `reference`, by a sweep in the first
/// objective: an independent computation of what `front::hypervolume` gives.
fn hypervolume_2d(points: &[(f64, f64)], reference: (f64, f64)) -> f64 {
    let mut p: Vec<(f64, f64)> = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut area, mut y_prev) = (0.0, reference.1);
    for (x, y) in p {
        if y < y_prev {
            area += (reference.0 - x) * (y_prev - y);
            y_prev = y;
        }
    }
    area
}

#[test]
fn seeds_compare_their_fronts_in_one_scale() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(d, json!({"release": {"speed_factors": []}}));
    qcar_ok(d, &["tune", "study.json", "--seeds", "4,5", "--out", "s"]);
    // each seed's folder is the study run with that seed
    let mut s5 = read_json(&d.join("study.json"));
    s5["optimiser"]["seed"] = json!(5);
    std::fs::write(d.join("study5.json"), s5.to_string()).unwrap();
    qcar_ok(d, &["tune", "study5.json", "--out", "p5"]);
    assert_eq!(
        std::fs::read(d.join("s/seed-5/pareto.csv")).unwrap(),
        std::fs::read(d.join("p5/pareto.csv")).unwrap()
    );
    // the hypervolumes in the common scale, computed here from the two fronts
    let front = |seed: u64| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(d.join(format!("s/seed-{seed}/pareto.csv"))).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
        let (pareto, comfort, holding) = (col("pareto"), col("comfort"), col("road_holding"));
        lines
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f[pareto] == "true")
            .map(|f| (f[comfort].parse().unwrap(), f[holding].parse().unwrap()))
            .collect()
    };
    let (a, b) = (front(4), front(5));
    assert!(!a.is_empty() && !b.is_empty());
    let all: Vec<(f64, f64)> = a.iter().chain(&b).copied().collect();
    let lo = |k: usize| {
        all.iter()
            .map(|p| if k == 0 { p.0 } else { p.1 })
            .fold(f64::INFINITY, f64::min)
    };
    let hi = |k: usize| {
        all.iter()
            .map(|p| if k == 0 { p.0 } else { p.1 })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (best, worst) = ((lo(0), lo(1)), (hi(0), hi(1)));
    let reference = (
        worst.0 + 0.1 * (worst.0 - best.0),
        worst.1 + 0.1 * (worst.1 - best.1),
    );
    let unit = |f: &[(f64, f64)]| -> Vec<(f64, f64)> {
        f.iter()
            .map(|p| {
                (
                    (p.0 - best.0) / (reference.0 - best.0),
                    (p.1 - best.1) / (reference.1 - best.1),
                )
            })
            .collect()
    };
    let cmp = read_json(&d.join("s/seeds.json"));
    let hv: Vec<f64> = cmp["seeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["hypervolume"].as_f64().unwrap())
        .collect();
    let want = [
        hypervolume_2d(&unit(&a), (1.0, 1.0)),
        hypervolume_2d(&unit(&b), (1.0, 1.0)),
    ];
    for (h, w) in hv.iter().zip(want) {
        assert!((h - w).abs() < 1e-12, "hypervolume {h} vs {w}");
    }
    let union = hypervolume_2d(&unit(&all), (1.0, 1.0));
    assert!((cmp["union_hypervolume"].as_f64().unwrap() - union).abs() < 1e-12);
    assert!((cmp["spread"].as_f64().unwrap() - (hv[0] - hv[1]).abs()).abs() < 1e-15);
    assert!(
        union >= hv[0].max(hv[1]) - 1e-15,
        "the union holds both fronts"
    );
    let md = std::fs::read_to_string(d.join("s/seeds.md")).unwrap();
    assert!(md.contains("| 4 |") && md.contains("| 5 |"), "{md}");
    // a seed's folder lost (a run stopped before it started): --resume finishes the seeds,
    // the seed that had a checkpoint continued, the lost one started, the comparison the same
    let before = std::fs::read(d.join("s/seeds.json")).unwrap();
    std::fs::remove_dir_all(d.join("s/seed-5")).unwrap();
    std::fs::remove_file(d.join("s/seeds.json")).unwrap();
    let e = qcar_err(d, &["tune", "study.json", "--seeds", "4,5", "--out", "s"]);
    assert!(e.contains("give --resume"), "{e}");
    qcar_ok(
        d,
        &[
            "tune",
            "study.json",
            "--seeds",
            "4,5",
            "--out",
            "s",
            "--resume",
        ],
    );
    assert_eq!(std::fs::read(d.join("s/seeds.json")).unwrap(), before);
    // not into a study's own folder, nor a study into the seeds' folder
    let e = qcar_err(d, &["tune", "study.json", "--seeds", "4,5", "--out", "p5"]);
    assert!(e.contains("holds a study of its own"), "{e}");
    let e = qcar_err(d, &["tune", "study.json", "--out", "s"]);
    assert!(e.contains("holds a comparison of seeds"), "{e}");
    // a damaged checkpoint of the last seed is found before any seed runs
    let seed4 = std::fs::read(d.join("s/seed-4/state.json")).unwrap();
    std::fs::write(d.join("s/seed-5/state.json"), "garbage").unwrap();
    let e = qcar_err(
        d,
        &[
            "tune",
            "study.json",
            "--seeds",
            "4,5",
            "--out",
            "s",
            "--resume",
        ],
    );
    assert!(e.contains("seed 5"), "{e}");
    assert_eq!(std::fs::read(d.join("s/seed-4/state.json")).unwrap(), seed4);
    // one objective: the seeds' best values, no hypervolume
    let mut one = read_json(&d.join("study.json"));
    one["objectives"] = json!([{"name": "comfort", "metric": "accel_wk_rms_m_s2"}]);
    std::fs::write(d.join("one.json"), one.to_string()).unwrap();
    qcar_ok(d, &["tune", "one.json", "--seeds", "4,5", "--out", "s1"]);
    let md = std::fs::read_to_string(d.join("s1/seeds.md")).unwrap();
    assert!(
        md.contains("| seed | best comfort |") && !md.contains("hypervolume"),
        "{md}"
    );
    // one seed, a repeated one
    let e = qcar_err(d, &["tune", "study.json", "--seeds", "4", "--out", "t"]);
    assert!(e.contains("1 seed: give 2 to 8"), "{e}");
    let e = qcar_err(d, &["tune", "study.json", "--seeds", "4,4", "--out", "t"]);
    assert!(e.contains("listed twice"), "{e}");
}

#[test]
fn a_band_that_breaks_a_constraint_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("linear.json"),
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    )
    .unwrap();
    // a bound the nominal tunings meet by a hair: the optimiser's best travel, 1 % slack
    let s = json!({
        "name": "tight",
        "base_damper": "linear.json",
        "vehicle": {"preset": "golden_car"},
        "variables": [{"name": "c", "params": ["c_n_s_m"], "min": 1000, "max": 1001}],
        "scenarios": [{"label": "bump", "scenario": study_bump()}],
        "objectives": [{"name": "road_holding", "metric": "tyre_load_rms_ratio"}],
        "robustness": {"tolerance": 0.3, "corners": 0},
        "optimiser": {"population": 4, "generations": 1, "seed": 4}
    });
    std::fs::write(d.join("tight.json"), s.to_string()).unwrap();
    qcar_ok(d, &["tune", "tight.json", "--out", "o"]);
    let travel = read_json(&d.join("o/robustness.json"));
    assert_eq!(travel[0]["points"], 2, "{travel}");
    // the same study with a travel bound between the nominal and the -30 % point's
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap()).unwrap();
    let knee = &state.evaluations[0];
    let c = knee.values[0].unwrap();
    let at = |c_value: f64| {
        linear_bump_metrics(d, c_value)["travel_max_m"]
            .as_f64()
            .unwrap()
    };
    let (nominal, soft) = (at(c), at(0.7 * c));
    assert!(
        soft > nominal,
        "less damping, more travel: {soft} vs {nominal}"
    );
    let mut s2 = s.clone();
    s2["constraints"] = json!([{"name": "travel", "metric": "travel_max_m", "max": 0.5 * (nominal + soft) + 0.05 * (soft - nominal)}]);
    s2["variables"] = json!([{"name": "c", "params": ["c_n_s_m"], "min": 1000, "max": 1001}]);
    std::fs::write(d.join("tight2.json"), s2.to_string()).unwrap();
    qcar_ok(d, &["tune", "tight2.json", "--out", "o2"]);
    let bands = read_json(&d.join("o2/robustness.json"));
    assert!(
        bands
            .as_array()
            .unwrap()
            .iter()
            .any(|b| b["broken"] == json!(["travel"])),
        "{bands}"
    );
    let summary = std::fs::read_to_string(d.join("o2/summary.md")).unwrap();
    assert!(summary.contains("**breaks** travel"), "{summary}");
}

/// The metrics of `qcar run` (in `d`) of the golden car with a linear damper of `c` [N s/m]
/// over the studies' bump: the plain-scenario path beside a study's evaluation.
fn linear_bump_metrics(d: &Path, c: f64) -> Value {
    linear_bump_metrics_at(d, c, 0.0)
}

/// [`linear_bump_metrics`] with `payload_kg` on the golden car.
fn linear_bump_metrics_at(d: &Path, c: f64, payload_kg: f64) -> Value {
    let mut sc = study_bump();
    sc["name"] = json!("s");
    sc["vehicle"] = json!({"preset": "golden_car", "payload_kg": payload_kg});
    sc["damper"] = json!({"model": "linear", "c_n_s_m": c});
    std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
    qcar_ok(d, &["run", "s.json", "--no-mcap", "--out", "r"]);
    read_json(&d.join("r/metrics.json"))
}

/// Runs `qcar tune` in `d` on a study of the golden car's linear damper `c` (300 to 6000 N s/m,
/// from 1500) over the bump, comfort against road holding, with `extra` merged on top; its
/// outputs go to `d/o`.
fn linear_comfort_study(d: &Path, extra: Value) {
    std::fs::write(
        d.join("linear.json"),
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    )
    .unwrap();
    let mut s = json!({
        "name": "linear_c",
        "base_damper": "linear.json",
        "vehicle": {"preset": "golden_car"},
        "variables": [{"name": "c", "params": ["c_n_s_m"], "min": 300, "max": 6000}],
        "scenarios": [{"label": "bump", "scenario": study_bump()}],
        "objectives": [
            {"name": "comfort", "metric": "accel_wk_rms_m_s2"},
            {"name": "road_holding", "metric": "tyre_load_rms_ratio"}
        ],
        "optimiser": {"population": 8, "generations": 2, "seed": 4}
    });
    for (k, v) in extra.as_object().unwrap() {
        s[k] = v.clone();
    }
    std::fs::write(d.join("study.json"), s.to_string()).unwrap();
    qcar_ok(d, &["tune", "study.json", "--out", "o"]);
}

/// A study at its own `solver_rtol` proves its numbers: each recommended tuning is run again
/// at rtol 1e-10, and `accuracy.json` holds the study's values (those of the runs at the
/// study's tolerance), the re-run's (those of `qcar run` of the same scenario at 1e-10) and
/// their relative difference; the summary says whether they are within 1e-4.
#[test]
fn a_study_at_its_own_solver_rtol_reports_its_accuracy_against_a_tight_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(d, json!({"solver_rtol": 1e-3}));
    let acc = read_json(&d.join("o/accuracy.json"));
    let acc = acc.as_array().unwrap();
    assert!(!acc.is_empty());
    let state: qcar::tune::State =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/state.json")).unwrap()).unwrap();
    let mut largest: f64 = 0.0;
    for a in acc {
        assert_eq!(a["study_rtol"], json!(1e-3));
        assert_eq!(a["reference_rtol"], json!(1e-10));
        let e = evaluation(&state, &a["id"]);
        let c = e.values[0].unwrap();
        let at = |rtol: f64| {
            let mut sc = study_bump();
            sc["name"] = json!("s");
            sc["vehicle"] = json!({"preset": "golden_car"});
            sc["damper"] = json!({"model": "linear", "c_n_s_m": c});
            sc["solver"] = json!({"rtol": rtol});
            std::fs::write(d.join("s.json"), sc.to_string()).unwrap();
            qcar_ok(d, &["run", "s.json", "--no-mcap", "--out", "r"]);
            read_json(&d.join("r/metrics.json"))
        };
        let (loose, tight) = (at(1e-3), at(1e-10));
        // the study has no constraints (a linear damper: no cavitation bound): two values
        assert_eq!(a["values"].as_array().unwrap().len(), 2);
        let mut mine: f64 = 0.0;
        for (i, key) in ["accel_wk_rms_m_s2", "tyre_load_rms_ratio"]
            .iter()
            .enumerate()
        {
            let v = &a["values"][i];
            let (s, r) = (
                v["study"].as_f64().unwrap(),
                v["reference"].as_f64().unwrap(),
            );
            assert_eq!(s, e.objectives[i], "{key}: the study's own value");
            assert_eq!(s, loose[key].as_f64().unwrap(), "{key} at 1e-3");
            assert_eq!(r, tight[key].as_f64().unwrap(), "{key} at 1e-10");
            let diff = (s - r).abs() / s.abs().max(r.abs());
            assert_eq!(v["difference"].as_f64().unwrap(), diff);
            mine = mine.max(diff);
        }
        assert_eq!(a["largest"].as_f64().unwrap(), mine);
        largest = largest.max(mine);
        assert_eq!(
            a["within"],
            json!(a["largest"].as_f64().unwrap() <= qcar::tune::accuracy::TOLERANCE)
        );
    }
    // 1e-3 is not 1e-10: the check measures a difference
    assert!(largest > 0.0, "{acc:?}");
    let summary = std::fs::read_to_string(d.join("o/summary.md")).unwrap();
    assert!(
        summary.contains("## Accuracy (the study at rtol 1.0e-3, the re-run at rtol 1.0e-10)"),
        "{summary}"
    );
}

/// The command says where the time after the optimisation went (its `time:` line covers the
/// optimisation only): one `checks:` line with each check's wall time and what it ran, the
/// counts those of the checks' own files; the accuracy check only in a study at its own
/// `solver_rtol`.
#[test]
fn the_checks_line_counts_what_each_check_ran() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    linear_comfort_study(
        d,
        json!({"robustness": {"tolerance": 0.05, "corners": 3},
               "release": {"speed_factors": [0.5, 1.5]}}),
    );
    // the study again (the same seed: the same checks), for its stderr
    let line = checks_line(d, "study.json", "again");
    let bands = read_json(&d.join("again/robustness.json"));
    let bands = bands.as_array().unwrap();
    let points: u64 = bands.iter().map(|b| b["points"].as_u64().unwrap()).sum();
    // one variable, the point at either side of the knee; 2 + 3 points per band
    assert_eq!(points, 5 * bands.len() as u64);
    let release = read_json(&d.join("again/release.json"));
    let runs: usize = release
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["tunings"].as_array().unwrap().len())
        .sum();
    assert!(runs > 0);
    for part in [
        "sensitivities ".to_string(),
        " s (2 evaluations), robustness bands ".into(),
        format!(
            " s ({points} evaluations of {} tuning{}), release check ",
            bands.len(),
            if bands.len() == 1 { "" } else { "s" }
        ),
        format!(" s ({runs} runs), summary and plots "),
    ] {
        assert!(line.contains(&part), "{part:?} not in {line:?}");
    }
    // one time per part, each a number of seconds
    let words: Vec<&str> = line.split_whitespace().collect();
    let secs: Vec<f64> = words
        .windows(2)
        .filter(|w| w[1] == "s")
        .map(|w| w[0].parse().unwrap())
        .collect();
    assert_eq!(secs.len(), 4, "{line}");
    assert!(secs.iter().all(|s| *s >= 0.0), "{line}");
    assert!(!line.contains("accuracy check"), "no solver_rtol: {line}");
    // at its own solver_rtol the study also proves its tunings, and says what that cost
    let mut study = read_json(&d.join("study.json"));
    study["solver_rtol"] = json!(1e-4);
    std::fs::write(d.join("loose.json"), study.to_string()).unwrap();
    let line = checks_line(d, "loose.json", "loose");
    let checked = read_json(&d.join("loose/accuracy.json"));
    let n = checked.as_array().unwrap().len();
    assert!(n > 0);
    assert!(line.contains(", accuracy check "), "{line}");
    let tail = format!(
        " s ({n} tuning{} again at rtol 1e-10), summary and plots ",
        if n == 1 { "" } else { "s" }
    );
    assert!(line.contains(&tail), "{tail:?} not in {line:?}");
}

/// The `checks:` line `qcar tune STUDY --out OUT` prints on stderr (run in `d`).
fn checks_line(d: &Path, study: &str, out: &str) -> String {
    let run = qcar(d, &["tune", study, "--out", out]);
    let stderr = String::from_utf8(run.stderr).unwrap();
    assert!(run.status.success(), "{stderr}");
    stderr
        .lines()
        .find(|l| l.starts_with("checks: "))
        .unwrap_or_else(|| panic!("no checks: line in\n{stderr}"))
        .to_string()
}
