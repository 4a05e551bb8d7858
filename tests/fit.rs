//! `qcar fit`: recovery of known parameters from synthetic dyno data (noise-free and noisy,
//! with the coverage of the reported intervals), misfit reported for data of another
//! model, the paper's figures as data, hold-out prediction, and the command end to end with
//! its errors.

use std::f64::consts::TAU;
use std::path::Path;

use damper::{Cancel, OrificeLaw, PiecewiseLinear, TwinTubeParams};
use qcar_fit::spec::{self, FitFile, FitSolver, FreeParam, RunSpec, StrokeMode};
use qcar_fit::synth::{self, SineTest};
use qcar_fit::{self as qfit, Fitted};

use crate::util::{qcar_err, qcar_ok};

fn hard() -> TwinTubeParams {
    qcar_core::formats::damper_file::resolve(
        &qcar_core::formats::files::Files::new(),
        Some(&qcar_testkit::repo_path("scenarios/dampers/hard.json")),
        &[],
    )
    .unwrap()
}

fn test_at(v: f64, a: f64, noise_n: f64, rate: f64, cycles: f64) -> SineTest {
    SineTest {
        amplitude: a,
        frequency: v / (TAU * a),
        phase: 1.1,
        lead_cycles: 2,
        cycles,
        rate,
        noise_n,
        noise_m: 0.0,
    }
}

fn free(name: &str, min: f64, max: f64) -> FreeParam {
    FreeParam {
        name: name.into(),
        min,
        max,
        scale: None,
    }
}

/// Writes `runs` (name, rows) and the starting damper into `dir` and returns the fit file.
fn fit_file(
    dir: &Path,
    runs: &[(String, Vec<[f64; 3]>)],
    start: &TwinTubeParams,
    free: Vec<FreeParam>,
    starts: u32,
) -> FitFile {
    std::fs::write(
        dir.join("start.json"),
        serde_json::to_string(start).unwrap(),
    )
    .unwrap();
    for (name, rows) in runs {
        std::fs::write(
            dir.join(format!("{name}.csv")),
            synth::to_csv("t_s,x_m,f_n", rows),
        )
        .unwrap();
    }
    let f = FitFile {
        name: "t".into(),
        start: Some("start.json".into()),
        free,
        runs: runs
            .iter()
            .map(|(name, _)| RunSpec {
                name: name.clone(),
                file: format!("{name}.csv").into(),
                stroke: StrokeMode::Sine,
                window_start_s: None,
                weight: 1.0,
                gas_force: Default::default(),
            })
            .collect(),
        peak_tables: vec![],
        starts,
        seed: 1,
        solver: FitSolver::default(),
    };
    f.validate().unwrap();
    f
}

fn run_fit(dir: &Path, f: &FitFile, holdout: &[String]) -> Fitted {
    qfit::fit(
        &qcar_core::Env::default(),
        f,
        &dir.join("fit.json"),
        holdout,
        |_, _| {},
    )
    .unwrap()
}

/// Three sine tests of the `hard` tuning, 50 mm stroke.
fn hard_runs(noise_n: f64, seed: u64, rate: f64) -> Vec<(String, Vec<[f64; 3]>)> {
    [0.1, 0.52, 1.0]
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let rows = synth::sine_run(
                &hard(),
                OrificeLaw::default(),
                &test_at(v, 0.025, noise_n, rate, 2.0),
                seed * 10 + k as u64,
            )
            .unwrap();
            (format!("v{k}"), rows)
        })
        .collect()
}

fn three_free() -> Vec<FreeParam> {
    vec![
        free("a_max_ab", 1e-6, 1e-4),
        free("a_const_bc", 1e-9, 1e-5),
        free("pk", 1e5, 1e7),
    ]
}

#[test]
fn noise_free_data_give_back_the_parameters_to_solver_precision() {
    let dir = tempfile::tempdir().unwrap();
    let truth = hard();
    let mut start = truth.clone();
    start.a_max_ab *= 1.5;
    start.a_const_bc = Some(truth.a_const_bc.unwrap() * 0.6);
    start.pk *= 0.7;
    let f = fit_file(
        dir.path(),
        &hard_runs(0.0, 1, 1000.0),
        &start,
        three_free(),
        1,
    );
    let r = run_fit(dir.path(), &f, &[]).report;
    for p in &r.parameters {
        let want = truth.get(&p.name).unwrap();
        let rel = (p.value / want - 1.0).abs();
        eprintln!("{}: relative error {rel:.2e}", p.name);
        assert!(rel < 1e-7, "{}: {} vs {want} ({rel:e})", p.name, p.value);
    }
    // the residual is the solvers' difference (rtol 1e-8 against 1e-10), far below a newton
    assert!(r.residual_sd_n < 1e-2, "{}", r.residual_sd_n);
    assert!(r.verdict.contains("look like noise"), "{}", r.verdict);
}

#[test]
fn intervals_cover_the_truth_about_95_percent_of_the_time() {
    // 20 noisy data sets (5 N RMS on the force), 3 free parameters: 60 intervals
    let truth = hard();
    let (mut covered, mut total, mut z2) = (0, 0, 0.0);
    for seed in 0..20 {
        let dir = tempfile::tempdir().unwrap();
        let f = fit_file(
            dir.path(),
            &hard_runs(5.0, seed, 500.0),
            &truth,
            three_free(),
            1,
        );
        let r = run_fit(dir.path(), &f, &[]).report;
        assert!(
            (r.residual_sd_n / 5.0 - 1.0).abs() < 0.1,
            "s = {}",
            r.residual_sd_n
        );
        for p in &r.parameters {
            let want = truth.get(&p.name).unwrap();
            total += 1;
            if p.ci95_low <= want && want <= p.ci95_high {
                covered += 1;
            }
            // log scale: the standard error of ln p is se / p
            z2 += ((p.value / want).ln() / (p.standard_error / p.value)).powi(2);
        }
    }
    let mean_z2 = z2 / f64::from(total);
    eprintln!("coverage: {covered} of {total} intervals hold the truth; mean z² = {mean_z2:.3}");
    // Bin(60, 0.95): P(X <= 50) = 0.003; E z² = 1 with a spread of about 0.2 over 60
    assert!(
        covered >= 51,
        "{covered} of {total} intervals hold the truth"
    );
    assert!(
        (0.55..1.6).contains(&mean_z2),
        "mean z² = {mean_z2}: the errors are not the size the intervals say"
    );
}

/// Sine runs at 0.1, 0.52 and 1.0 m/s of a piecewise-linear damper (no hysteresis, no
/// blow-off: data the twin-tube fits only roughly), 2 N of noise.
fn piecewise_runs() -> Vec<(String, Vec<[f64; 3]>)> {
    let pl = PiecewiseLinear {
        rebound_low: 3480.0,
        rebound_high: 1424.0,
        compression_low: 1072.0,
        compression_high: 909.0,
        knee: 0.26,
    };
    [0.1, 0.52, 1.0]
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let rows =
                synth::sine_run_of(&pl, &test_at(v, 0.025, 2.0, 500.0, 2.0), k as u64).unwrap();
            (format!("pl{k}"), rows)
        })
        .collect()
}

#[test]
fn data_of_another_model_are_reported_as_a_misfit() {
    // a piecewise-linear damper's loops have no hysteresis and no blow-off: the twin-tube
    // fits them only roughly, and the report must say so
    let dir = tempfile::tempdir().unwrap();
    let runs = piecewise_runs();
    let mut free = three_free();
    free.push(self::free("a_max_bc", 1e-7, 1e-4));
    let f = fit_file(dir.path(), &runs, &hard(), free, 1);
    let r = run_fit(dir.path(), &f, &[]).report;
    assert!(r.verdict.contains("SYSTEMATIC MISFIT"), "{}", r.verdict);
    assert!(r.data.iter().any(|d| d.systematic_misfit), "{:?}", r.data);
    for d in &r.data {
        // what the report states: the residual, far above the 2 N noise
        assert!(
            d.rms_n > 10.0 && d.lag1_autocorrelation.unwrap() > 0.9,
            "{d:?}"
        );
    }
}

/// The same misfit seen through 10 points a run: the statistics cannot judge it, and the
/// verdict says so instead of calling it noise (it said "the residuals look like noise").
#[test]
fn too_few_points_to_judge_a_misfit_are_said_so() {
    let dir = tempfile::tempdir().unwrap();
    let runs = piecewise_runs();
    let mut f = fit_file(dir.path(), &runs, &hard(), three_free(), 1);
    f.solver.max_points_per_run = 10;
    f.validate().unwrap();
    let r = run_fit(dir.path(), &f, &[]).report;
    assert!(
        r.verdict.contains("TOO FEW POINTS") || r.verdict.contains("SYSTEMATIC MISFIT"),
        "{}",
        r.verdict
    );
    assert!(!r.verdict.contains("look like noise"), "{}", r.verdict);
}

#[test]
fn a_parameter_held_wrong_shows_as_misfit_and_a_held_out_run_as_prediction_error() {
    let dir = tempfile::tempdir().unwrap();
    let truth = hard();
    let mut start = truth.clone();
    start.a_const_ba = Some(truth.a_const_ba.unwrap() * 1.5); // held wrong
    let f = fit_file(
        dir.path(),
        &hard_runs(2.0, 3, 500.0),
        &start,
        three_free(),
        1,
    );
    let fitted = run_fit(dir.path(), &f, &["v2".to_string()]);
    let r = &fitted.report;
    let held = r.data.iter().find(|d| d.name == "v2").unwrap();
    assert_eq!(held.role, "holdout");
    assert!(
        r.verdict.contains("held-out prediction error"),
        "{}",
        r.verdict
    );
    assert!(r.verdict.contains("SYSTEMATIC MISFIT"), "{}", r.verdict);
    // the two fitted runs' residuals are the misfit, not the 2 N noise
    let fitted_runs: Vec<_> = r.data.iter().filter(|d| d.role == "fit").collect();
    assert!(
        fitted_runs
            .iter()
            .all(|d| d.systematic_misfit && d.rms_n > 3.0),
        "{fitted_runs:?}"
    );
    assert!(
        fitted_runs.iter().any(|d| d.rms_n > 20.0),
        "{fitted_runs:?}"
    );
    assert_eq!(
        r.residuals,
        fitted
            .sets
            .iter()
            .filter(|s| !s.1)
            .map(|s| s.0.len())
            .sum::<usize>()
    );
}

#[test]
fn the_paper_figures_as_data_return_the_papers_parameters() {
    // Fig. 2a (f = 2 Hz, a = 2 and 5 cm) and Fig. 2b (a = 2 cm, f = 4 Hz) of the paper's
    // damper as measurements; five of its parameters started a factor 1.5–2 away
    let dir = tempfile::tempdir().unwrap();
    let paper = TwinTubeParams::paper();
    let cases = [(0.02, 2.0), (0.05, 2.0), (0.02, 4.0)];
    let runs: Vec<(String, Vec<[f64; 3]>)> = cases
        .iter()
        .enumerate()
        .map(|(k, &(a, f))| {
            let test = SineTest {
                amplitude: a,
                frequency: f,
                phase: 0.0,
                lead_cycles: 3,
                cycles: 2.0,
                rate: 1000.0,
                noise_n: 0.0,
                noise_m: 0.0,
            };
            (
                format!("fig{k}"),
                synth::sine_run(&paper, OrificeLaw::default(), &test, 0).unwrap(),
            )
        })
        .collect();
    let mut start = paper.clone();
    start.a_max_ab *= 2.0;
    start.a_max_ba *= 0.5;
    start.a_max_bc *= 1.5;
    start.delta0 *= 2.0;
    start.pk *= 0.5;
    let free = vec![
        free("a_max_ab", 1e-6, 1e-4),
        free("a_max_ba", 1e-6, 1e-4),
        free("a_max_bc", 1e-7, 1e-4),
        free("delta0", 0.01, 0.5),
        free("pk", 1e4, 1e6),
    ];
    let f = fit_file(dir.path(), &runs, &start, free, spec::DEFAULT_STARTS);
    let r = run_fit(dir.path(), &f, &[]).report;
    for p in &r.parameters {
        let want = paper.get(&p.name).unwrap();
        assert!(
            (p.value / want - 1.0).abs() < 1e-4,
            "{}: {} vs {want}",
            p.name,
            p.value
        );
    }
    assert!(
        r.starts_at_best >= 2,
        "{} starts at the best: {:#?}",
        r.starts_at_best,
        r.starts
    );
}

#[test]
fn the_command_fits_writes_its_outputs_and_refuses_bad_data() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let truth = hard();
    let f = fit_file(d, &hard_runs(3.0, 9, 500.0), &truth, three_free(), 2);
    std::fs::write(
        d.join("fit.json"),
        serde_json::to_string_pretty(&f).unwrap(),
    )
    .unwrap();
    let out = qcar_ok(d, &["fit", "fit.json", "--out", "o", "--holdout", "v0"]);
    assert!(out.contains("v0") && out.contains("holdout"), "{out}");
    for file in [
        "t.json",
        "report.md",
        "report.json",
        "peaks.png",
        "loops_v1.png",
        "run_v2.csv",
    ] {
        assert!(d.join("o").join(file).is_file(), "{file} missing:\n{out}");
    }
    // the fitted damper file is a damper file
    let rig = qcar_ok(
        d,
        &[
            "rig",
            "--damper",
            "o/t.json",
            "--amplitude",
            "0.02",
            "--frequency",
            "2",
            "--json",
        ],
    );
    assert!(rig.contains("force_max_n"), "{rig}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/report.json")).unwrap()).unwrap();
    assert_eq!(report["parameters"].as_array().unwrap().len(), 3);
    let md = std::fs::read_to_string(d.join("o/report.md")).unwrap();
    assert!(
        md.contains("95 % interval") && md.contains("Correlations"),
        "{md}"
    );

    // errors name the file, the line and what is allowed
    let e = qcar_err(d, &["fit", "fit.json", "--holdout", "nope"]);
    assert!(
        e.contains("--holdout nope") && e.contains("v0, v1, v2"),
        "{e}"
    );
    std::fs::write(d.join("v1.csv"), "t,x,F\n0,0,0\n0.001,0.0001,abc\n").unwrap();
    let e = qcar_err(d, &["fit", "fit.json"]);
    assert!(
        e.contains("v1.csv") && e.contains("line 3") && e.contains("not three numbers"),
        "{e}"
    );
    // a stroke that is not a sine is refused in sine mode
    let square: Vec<[f64; 3]> = (0..2000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let x = if (t * 2.0).fract() < 0.5 { 0.01 } else { -0.01 };
            [t, x, 1e5 * x]
        })
        .collect();
    std::fs::write(d.join("v1.csv"), synth::to_csv("t,x,F", &square)).unwrap();
    let e = qcar_err(d, &["fit", "fit.json"]);
    assert!(e.contains("not a sine") && e.contains("replay"), "{e}");
    // a stroke in mm
    let mm: Vec<[f64; 3]> = hard_runs(0.0, 1, 200.0)[1]
        .1
        .iter()
        .map(|r| [r[0], r[1] * 1e3, r[2]])
        .collect();
    std::fs::write(d.join("v1.csv"), synth::to_csv("t,x,F", &mm)).unwrap();
    let e = qcar_err(d, &["fit", "fit.json"]);
    assert!(e.contains("v1.csv") && e.contains("in mm?"), "{e}");
    let e = qcar_err(d, &["fit", "missing.json"]);
    assert!(e.contains("missing.json"), "{e}");
    // a starting damper that is no damper file: the fit file and its field are named, by
    // `fit` and `check` alike
    let mut f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("fit.json")).unwrap()).unwrap();
    f["start"] = "v1.csv".into();
    std::fs::write(d.join("bad_start.json"), f.to_string()).unwrap();
    let e = qcar_err(d, &["fit", "bad_start.json"]);
    let out = crate::util::qcar(d, &["check", "bad_start.json"]);
    let checked = String::from_utf8_lossy(&out.stdout);
    for text in [e.as_str(), &*checked] {
        assert!(
            text.contains("invalid fit file bad_start.json: at `start`: damper file")
                && text.contains("v1.csv"),
            "{text}"
        );
    }
}

#[test]
fn a_peak_table_alone_and_a_replayed_stroke_with_its_gas_force_fit_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let truth = hard();
    let mut start = truth.clone();
    start.a_max_ab *= 1.4;
    start.pk *= 0.8;
    std::fs::write(d.join("start.json"), serde_json::to_string(&start).unwrap()).unwrap();
    let two = vec![free("a_max_ab", 1e-6, 1e-4), free("pk", 1e5, 1e7)];

    // a peak table, noise-free
    let velocities = [0.05, 0.1, 0.2, 0.3, 0.52, 0.8, 1.0];
    let table =
        synth::peak_table(&truth, OrificeLaw::default(), 0.025, &velocities, 0.0, 0).unwrap();
    std::fs::write(d.join("peaks.csv"), synth::to_csv("v,fr,fc", &table)).unwrap();
    let text = format!(
        r#"{{"start": "start.json", "free": {}, "starts": 1,
            "peak_tables": [{{"name": "peaks", "file": "peaks.csv", "amplitude_m": 0.025}}]}}"#,
        serde_json::to_string(&two).unwrap()
    );
    let f = spec::parse(&text).unwrap();
    let r = run_fit(d, &f, &[]).report;
    for p in &r.parameters {
        let want = truth.get(&p.name).unwrap();
        assert!(
            (p.value / want - 1.0).abs() < 1e-5,
            "peaks: {}: {} vs {want}",
            p.name,
            p.value
        );
    }

    // a replayed stroke whose force includes the gas force on the rod
    let gas = (truth.p0 - truth.pa) * (truth.a2 - truth.a1);
    let rows: Vec<[f64; 3]> = synth::sine_run(
        &truth,
        OrificeLaw::default(),
        &test_at(0.52, 0.025, 0.0, 2000.0, 2.5),
        0,
    )
    .unwrap()
    .into_iter()
    .map(|[t, x, f]| [t, x, f - gas])
    .collect();
    std::fs::write(d.join("replay.csv"), synth::to_csv("t,x,f", &rows)).unwrap();
    let text = format!(
        r#"{{"start": "start.json", "free": {}, "starts": 1,
            "runs": [{{"name": "r", "file": "replay.csv", "stroke": "replay", "gas_force": "included"}}]}}"#,
        serde_json::to_string(&two).unwrap()
    );
    let f = spec::parse(&text).unwrap();
    let r = run_fit(d, &f, &[]).report;
    for p in &r.parameters {
        let want = truth.get(&p.name).unwrap();
        // the replay starts from rest mid-stroke and its PCHIP stroke differs from the sine
        // by up to 1e-7 m: close, not exact
        assert!(
            (p.value / want - 1.0).abs() < 2e-3,
            "replay: {}: {} vs {want}",
            p.name,
            p.value
        );
    }
    assert!(r.data[0].rms_n < 2.0, "{:?}", r.data[0]);
    // the same data read as gas-compensated are off by the gas force: a misfit
    let f = spec::parse(&text.replace("\"included\"", "\"compensated\"")).unwrap();
    let r = run_fit(d, &f, &[]).report;
    assert!(r.verdict.contains("SYSTEMATIC MISFIT"), "{}", r.verdict);
}

#[test]
fn an_interrupted_fit_says_so_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let f = fit_file(
        dir.path(),
        &hard_runs(1.0, 2, 500.0),
        &hard(),
        three_free(),
        2,
    );
    let cancel = Cancel::new();
    cancel.cancel();
    let env = qcar_core::Env::with_cancel(cancel);
    let e = qfit::fit(&env, &f, &dir.path().join("fit.json"), &[], |_, _| {})
        .err()
        .expect("an interrupted fit fails");
    let e = format!("{e:#}");
    assert!(
        e.contains("interrupted") && e.contains("nothing was written"),
        "{e}"
    );
}

#[test]
fn the_shipped_dyno_data_are_what_their_generator_writes() {
    let dir = qcar_testkit::repo_path("scenarios/dyno");
    for (name, text) in synth::shipped(&hard()).unwrap() {
        let shipped = std::fs::read_to_string(dir.join(&name)).unwrap();
        assert!(
            shipped == text,
            "scenarios/dyno/{name} differs from its generator: run \
             `cargo run --release -p qcar --example synth_dyno -- scenarios/dyno`"
        );
    }
}

#[test]
fn the_shipped_fit_recovers_the_hard_tuning_from_the_soft_one() {
    // one start (the soft tuning), v052 held out: the truth is scenarios/dampers/hard.json
    let dir = tempfile::tempdir().unwrap();
    let fit = qcar_testkit::repo_path("scenarios/dyno/fit_hard.json");
    let out = qcar_ok(
        dir.path(),
        &[
            "fit",
            fit.to_str().unwrap(),
            "--out",
            "o",
            "--holdout",
            "v052",
            "--starts",
            "1",
        ],
    );
    assert!(out.contains("look like noise"), "{out}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/report.json")).unwrap())
            .unwrap();
    let truth = hard();
    let mut inside = 0;
    for p in report["parameters"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let (lo, hi) = (
            p["ci95_low"].as_f64().unwrap(),
            p["ci95_high"].as_f64().unwrap(),
        );
        let want = truth.get(name).unwrap();
        assert!(
            (p["value"].as_f64().unwrap() / want - 1.0).abs() < 0.05,
            "{name}: {p}"
        );
        inside += usize::from(lo <= want && want <= hi);
    }
    assert!(
        inside >= 6,
        "{inside} of 7 intervals hold the truth: {report}"
    );
    let v052 = report["data"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"] == "v052")
        .unwrap();
    assert_eq!(v052["role"], "holdout");
    // the held-out run is predicted to within its 5 N noise
    assert!(v052["rms_n"].as_f64().unwrap() < 5.5, "{v052}");
}

#[test]
fn the_fit_schema_validates_the_shipped_fit_file_and_rejects_a_typo() {
    let schema = serde_json::to_value(schemars::schema_for!(FitFile)).unwrap();
    let path = qcar_testkit::repo_path("scenarios/dyno/fit_hard.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    spec::load(&qcar_core::formats::files::Files::new(), &path).unwrap();
    let mut typo = v.clone();
    typo["free"][0]["mn"] = serde_json::json!(1e-6);
    let Some(errors) = qcar_testkit::schema_errors(
        "the_fit_schema_validates_the_shipped_fit_file_and_rejects_a_typo",
        &schema,
        &[v, typo],
    ) else {
        return;
    };
    assert!(errors[0].is_empty(), "{:?}", errors[0]);
    assert!(
        errors[1].iter().any(|e| e.contains("mn")),
        "{:?}",
        errors[1]
    );
}

#[test]
fn a_misfit_of_coarsely_logged_data_an_outlier_and_a_parameter_without_effect_are_reported() {
    // hostile pass: the soft tuning with only pk free, on data logged at 100 Hz, was called
    // "noise" at 11 % RMS; so was a single 3000 N outlier; and a_max_cb alone (the intake
    // valve hardly opens) got a ±1390 % interval without a flag
    let dir = tempfile::tempdir().unwrap();
    let soft = qcar_core::formats::damper_file::resolve(
        &qcar_core::formats::files::Files::new(),
        Some(&qcar_testkit::repo_path("scenarios/dampers/soft.json")),
        &[],
    )
    .unwrap();
    let coarse = hard_runs(5.0, 4, 100.0);
    let f = fit_file(dir.path(), &coarse, &soft, vec![free("pk", 1e5, 1e7)], 1);
    let r = run_fit(dir.path(), &f, &[]).report;
    assert!(r.verdict.contains("SYSTEMATIC MISFIT"), "{}", r.verdict);
    // every run with a few samples per phase bin; the 1 m/s run has 32 samples in all
    assert!(
        r.data
            .iter()
            .filter(|d| d.points >= 60)
            .all(|d| d.systematic_misfit && d.phase_explained.unwrap() > 0.5),
        "{:?}",
        r.data
    );

    let mut spiked = hard_runs(5.0, 5, 500.0);
    spiked[1].1[100][2] += 3000.0;
    let f = fit_file(
        dir.path(),
        &spiked,
        &hard(),
        vec![free("a_max_cb", 1e-7, 1e-4)],
        1,
    );
    let r = run_fit(dir.path(), &f, &[]).report;
    assert!(
        r.verdict.contains("OUTLIERS") && r.verdict.contains("v1"),
        "{}",
        r.verdict
    );
    assert!(!r.parameters[0].determined, "{:?}", r.parameters[0]);
    assert!(
        r.verdict.contains("not determined by the data: a_max_cb"),
        "{}",
        r.verdict
    );
}

#[test]
fn a_replayed_run_alone_writes_every_report_and_a_bad_out_is_refused_before_the_fit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows = synth::sine_run(
        &hard(),
        OrificeLaw::default(),
        &test_at(0.52, 0.025, 2.0, 1000.0, 2.5),
        1,
    )
    .unwrap();
    std::fs::write(d.join("r.csv"), synth::to_csv("t,x,f", &rows)).unwrap();
    std::fs::write(
        d.join("start.json"),
        serde_json::to_string(&hard()).unwrap(),
    )
    .unwrap();
    std::fs::write(
        d.join("fit.json"),
        r#"{"name": "r", "start": "start.json", "starts": 1,
            "free": [{"name": "pk", "min": 1e5, "max": 1e7}],
            "runs": [{"name": "r", "file": "r.csv", "stroke": "replay"}]}"#,
    )
    .unwrap();
    qcar_ok(d, &["fit", "fit.json", "--out", "o"]);
    for file in ["r.json", "report.md", "report.json", "loops_r.png"] {
        assert!(d.join("o").join(file).is_file(), "{file}");
    }
    assert!(
        !d.join("o/peaks.png").exists(),
        "a replayed run has no peaks to draw"
    );
    // an output "folder" that is a file: refused at once, not after the fit
    std::fs::write(d.join("taken"), "").unwrap();
    let started = std::time::Instant::now();
    let e = qcar_err(d, &["fit", "fit.json", "--out", "taken"]);
    assert!(e.contains("output folder") && e.contains("taken"), "{e}");
    assert!(started.elapsed().as_secs_f64() < 5.0);
}

/// An `--out` whose outputs would overwrite an input (here the folder of the data, where the
/// run `v052` writes `run_v052.csv`, the data file; or the fit's own damper file would replace
/// its start damper) is refused before the fit runs, with nothing written.
#[test]
fn an_output_that_would_overwrite_an_input_is_refused_before_the_fit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let repo = qcar_testkit::repo_path("scenarios");
    std::fs::copy(repo.join("dyno/hard_v052.csv"), d.join("run_v052.csv")).unwrap();
    std::fs::copy(repo.join("dampers/soft.json"), d.join("start.json")).unwrap();
    let fit = |name: &str| {
        serde_json::json!({
            "name": name, "start": "start.json",
            "free": [{"name": "a_max_ab", "min": 1e-6, "max": 1e-4}],
            "runs": [{"name": "v052", "file": "run_v052.csv"}],
            "starts": 1
        })
        .to_string()
    };
    // the run's CSV output is the data file
    std::fs::write(d.join("f.json"), fit("fitted")).unwrap();
    let before = std::fs::read(d.join("run_v052.csv")).unwrap();
    let out = crate::util::qcar(d, &["fit", "f.json", "--out", "."]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("run_v052.csv is an input of this run"), "{e}");
    assert!(
        !e.contains("start 1/1"),
        "the fit ran before the refusal: {e}"
    );
    assert!(
        !d.join("fitted.json").exists(),
        "the damper file was written"
    );
    assert_eq!(std::fs::read(d.join("run_v052.csv")).unwrap(), before);
    // the fitted damper file is the start damper
    std::fs::write(d.join("g.json"), fit("start")).unwrap();
    std::fs::rename(d.join("run_v052.csv"), d.join("data.csv")).unwrap();
    let text = std::fs::read_to_string(d.join("g.json"))
        .unwrap()
        .replace("run_v052.csv", "data.csv");
    std::fs::write(d.join("g.json"), text).unwrap();
    let e = qcar_err(d, &["fit", "g.json", "--out", "."]);
    assert!(
        e.contains("start.json is an input of this run") && !e.contains("start 1/1"),
        "{e}"
    );
}

/// Dyno data that are wrong in one way get the message of that way: a force that is 0 N
/// everywhere (was "inf % of amplitude"), one stroke sample in mm (was "crosses its mean
/// fewer than three times"), a sine record with a gap (was "not a sine"), forces × 1e290
/// (passed `check`).
#[test]
fn wrong_dyno_data_get_the_message_of_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let repo = qcar_testkit::repo_path("scenarios");
    let data = std::fs::read_to_string(repo.join("dyno/hard_v052.csv")).unwrap();
    let (header, rows): (Vec<&str>, Vec<&str>) = data
        .lines()
        .partition(|l| l.starts_with('#') || l.starts_with('t'));
    std::fs::copy(repo.join("dampers/soft.json"), d.join("start.json")).unwrap();
    let check = |name: &str, rows: Vec<String>| -> String {
        let text = header
            .iter()
            .map(|s| s.to_string())
            .chain(rows)
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(d.join(format!("{name}.csv")), text + "\n").unwrap();
        let fit = serde_json::json!({
            "name": name, "start": "start.json",
            "free": [{"name": "a_max_ab", "min": 1e-6, "max": 1e-4}],
            "runs": [{"name": "r", "file": format!("{name}.csv")}]
        });
        std::fs::write(d.join(format!("{name}.json")), fit.to_string()).unwrap();
        let out = crate::util::qcar(d, &["check", &format!("{name}.json")]);
        assert!(!out.status.success(), "{name}");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let cols = |r: &str| -> Vec<String> { r.split(',').map(str::to_string).collect() };
    let zero: Vec<String> = rows
        .iter()
        .map(|r| {
            let c = cols(r);
            format!("{},{},0", c[0], c[1])
        })
        .collect();
    let e = check("zero", zero);
    assert!(e.contains("the force is 0 N in every sample"), "{e}");
    let mut mm: Vec<String> = rows.iter().map(|r| r.to_string()).collect();
    let c = cols(&mm[40]);
    mm[40] = format!("{},25.0,{}", c[0], c[2]);
    let e = check("mm", mm);
    assert!(e.contains("is this one in mm?"), "{e}");
    let gap: Vec<String> = rows
        .iter()
        .enumerate()
        .filter(|(k, _)| !(100..300).contains(k))
        .map(|(_, r)| r.to_string())
        .collect();
    let e = check("gap", gap);
    assert!(e.contains("a gap in the record"), "{e}");
    // forces × 1e290 passed `check` (a unit slip of any size must not)
    let huge: Vec<String> = rows
        .iter()
        .map(|r| {
            let c = cols(r);
            let f: f64 = c[2].trim().parse().unwrap();
            format!("{},{},{:e}", c[0], c[1], f * 1e290)
        })
        .collect();
    let e = check("huge", huge);
    assert!(e.contains("huge.csv") && e.contains("1e6 N"), "{e}");
    assert!(!e.contains("0000000000"), "{e}");
}
