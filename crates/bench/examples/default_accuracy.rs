//! How accurate the default solver settings are, and how fast (issue: defaults chosen by
//! measured metric error). Every shipped scenario that the ODE path integrates (not the rapier
//! kerb, whose fixed step has no tolerance) and the rig's paper case run at a sweep of
//! relative tolerances with the default method; each run's summary metrics are compared with
//! a reference at rtol 1e-10, and the loosest tolerance whose every metric is within 1e-4 is
//! reported with its time. Written as a markdown section (`###` headings) to
//! `target/bench/defaults.md`, which `make bench` puts into `docs/performance.md`.
//!
//! ```text
//! cargo run --release -p qcar-bench --example default_accuracy -- [--out FILE] [--repeat N]
//! ```
//!
//! Errors: relative, `|m − m_ref| / |m_ref|`, except the smallest tyre load, a ratio to the
//! static load that is 0 when the wheel lifts off, whose error is absolute in units of the
//! static load. Run from the repository root.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use damper::ode::{DEFAULT_RTOL, Method};
use damper::rig::{RigSettings, run as rig_run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};
use qcar_bench::{StepCounts, median};
use qcar_core::scenario;
use qcar_core::session::run_scenario;

/// The scenarios of the sweep (`scenarios/`): every shipped run on the ODE path.
const SCENARIOS: [&str; 6] = [
    "iso_c_20ms",
    "country_road",
    "speed_bump_10ms",
    "pothole_15ms",
    "eusama",
    "eusama_hard",
];

/// The summary metrics compared (keys of `metrics.json`), as the issue lists them: a_w, VDV,
/// tyre-load RMS and minimum, travel RMS, damper force extremes, EUSAMA %, φ_min.
const METRICS: [&str; 10] = [
    "accel_wk_rms_m_s2",
    "vdv_m_s1_75",
    "tyre_load_rms_ratio",
    "tyre_load_min_ratio",
    "travel_rms_m",
    "damper_force_max_n",
    "damper_force_min_n",
    "eusama_percent",
    "phase_min_deg",
    "tyre_force_min_n",
];

/// The shipped road runs with a real-time target (issue 29, performance round 3): at their
/// own settings at least [`ROAD_TARGET_REAL_TIME`] × real time with every metric within
/// [`GOAL`] of the reference.
const ROAD_TARGET_RUNS: [&str; 2] = ["iso_c_20ms", "eusama"];
/// The real-time factor the road runs are to reach at their defaults [–].
const ROAD_TARGET_REAL_TIME: f64 = 1000.0;

/// Metrics whose error is absolute (a ratio to the static load that can be 0).
const ABSOLUTE: [&str; 1] = ["tyre_load_min_ratio"];

const RTOLS: [f64; 9] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-8];
const REFERENCE_RTOL: f64 = 1e-10;
/// The accuracy asked of the defaults.
const GOAL: f64 = 1e-4;

struct Point {
    /// Relative tolerance [–].
    rtol: f64,
    /// Largest error over the metrics [–] (relative; the smallest tyre load in units of the
    /// static load), and which metric.
    error: f64,
    worst: String,
    /// Each metric's error (as `error`), in the order of [`METRICS`]; `None` where the run
    /// has no such metric.
    by_metric: Vec<Option<f64>>,
    /// Accepted and rejected integrator steps.
    steps: u64,
    rejected: u64,
    /// Median wall time of the run [s].
    wall: f64,
}

fn main() -> Result<()> {
    let mut out = PathBuf::from("target/bench/defaults.md");
    let mut repeat = 3usize;
    let mut kinks_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().context("--out FILE")?.into(),
            "--repeat" => repeat = args.next().context("--repeat N")?.parse()?,
            "--kinks-only" => kinks_only = true,
            other => bail!(
                "unknown argument `{other}`; usage: default_accuracy [--out FILE] [--repeat N] \
                 [--kinks-only]"
            ),
        }
    }
    let repeat = repeat.max(1);
    let mut md = String::new();
    if kinks_only {
        kink_events(&mut md, repeat)?;
        print!("{md}");
        return Ok(());
    }
    writeln!(md, "### Accuracy of the default solver settings\n")?;
    writeln!(
        md,
        "`crates/bench/examples/default_accuracy.rs`: every shipped ODE-path scenario and the \
         rig's paper case (a = 5 cm, f = 2 Hz, 4 cycles) at a sweep of rtol with the default \
         method, each metric against a reference at rtol {REFERENCE_RTOL:e}. Error: the largest \
         over the metrics of the summary (a_w, VDV, tyre-load RMS and minimum, travel RMS, \
         damper force extremes, EUSAMA %, φ_min, the smallest plate force; the rig: peak \
         rebound and compression force, energy per cycle), relative except the smallest tyre \
         load, absolute in units of the static load (it is 0 when the wheel lifts off). Wall: \
         median of {repeat} runs of the whole `run_scenario` (simulation and metrics, no MCAP, \
         one thread) or `rig::run`. The current default is rtol {DEFAULT_RTOL:e}.\n"
    )?;
    let mut chosen = Vec::new();
    let mut per_metric = Vec::new();
    for name in SCENARIOS {
        let path = Path::new("scenarios").join(format!("{name}.json"));
        let base = scenario::load(&qcar_core::Env::default(), &path)
            .with_context(|| format!("{} (run from the repository root)", path.display()))?;
        let at = |rtol: f64| -> Result<(serde_json::Value, u64, u64, f64)> {
            let mut s = scenario::load(&qcar_core::Env::default(), &path)?;
            s.solver.rtol = rtol;
            let (value, counts, wall) = time_scenario(&s, repeat)?;
            Ok((value, counts.steps, counts.rejected, wall))
        };
        let (reference, ..) = at(REFERENCE_RTOL)?;
        let mut points = Vec::new();
        for rtol in RTOLS {
            let (v, steps, rejected, wall) = at(rtol)?;
            let (error, worst) = largest_error(&v, &reference);
            points.push(Point {
                rtol,
                error,
                worst,
                by_metric: METRICS
                    .iter()
                    .map(|k| metric_error(&v, &reference, k))
                    .collect(),
                steps,
                rejected,
                wall,
            });
        }
        table(
            &mut md,
            &format!("`scenarios/{name}.json` ({} s simulated)", base.duration_s),
            &points,
            Some(base.duration_s),
        )?;
        if ROAD_TARGET_RUNS.contains(&name) {
            road_target(&mut md, name, base.duration_s, base.solver.rtol, &points)?;
        }
        chosen.push((name.to_string(), loosest(&points)));
        per_metric.push((name, points));
    }
    per_metric_table(&mut md, &per_metric)?;
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let model = TwinTube::new(TwinTubeParams::paper(), law)?;
        let at = |rtol: f64| -> Result<([f64; 3], u64, u64, f64)> {
            let mut s = RigSettings::sine(0.05, 2.0, 4);
            s.solver.rtol = rtol;
            let (m, counts, wall) = time_rig(&model, &s, repeat)?;
            Ok((m, counts.steps, counts.rejected, wall))
        };
        let (reference, ..) = at(REFERENCE_RTOL)?;
        let names = [
            "peak rebound force",
            "peak compression force",
            "energy per cycle",
        ];
        let mut points = Vec::new();
        for rtol in RTOLS {
            let (m, steps, rejected, wall) = at(rtol)?;
            let (error, k) = (0..3)
                .map(|k| ((m[k] - reference[k]).abs() / reference[k].abs(), k))
                .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
            points.push(Point {
                rtol,
                error,
                worst: names[k].into(),
                by_metric: Vec::new(),
                steps,
                rejected,
                wall,
            });
        }
        let label = match law {
            OrificeLaw::Exact => "exact".to_string(),
            OrificeLaw::Regularized { dp_t } => format!("regularised, Δp_t = {dp_t} Pa"),
        };
        table(
            &mut md,
            &format!(
                "the rig, paper case, {label} orifice law (`qcar rig --amplitude 0.05 --frequency 2`)"
            ),
            &points,
            None,
        )?;
        chosen.push((format!("rig ({label})"), loosest(&points)));
    }
    writeln!(
        md,
        "#### The loosest rtol with every metric within {GOAL:e}\n"
    )?;
    writeln!(md, "| run | loosest swept rtol meeting {GOAL:e} |")?;
    writeln!(md, "|---|---|")?;
    for (name, rtol) in &chosen {
        match rtol {
            Some(r) => writeln!(md, "| {name} | {r:e} |")?,
            None => writeln!(md, "| {name} | none of the sweep |")?,
        }
    }
    let all = chosen
        .iter()
        .map(|(_, r)| r.unwrap_or(0.0))
        .fold(f64::INFINITY, f64::min);
    writeln!(md, "\nEvery run meets {GOAL:e} at rtol ≤ {all:e}.\n")?;
    kink_events(&mut md, repeat)?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&out, &md).with_context(|| out.display().to_string())?;
    print!("{md}");
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// The verdict on the real-time target of a shipped road run: at its own rtol, and at the
/// loosest swept rtol that keeps every metric within [`GOAL`] (what an accuracy contract
/// could loosen to), with the time per run the target needs.
fn road_target(
    md: &mut String,
    name: &str,
    duration: f64,
    own_rtol: f64,
    points: &[Point],
) -> Result<()> {
    let need_ms = duration / ROAD_TARGET_REAL_TIME * 1e3;
    let Some(own) = points
        .iter()
        .find(|p| (p.rtol / own_rtol - 1.0).abs() < 1e-9)
    else {
        writeln!(
            md,
            "**Target ({name} ≥ {ROAD_TARGET_REAL_TIME:.0}× real time at its rtol \
             {own_rtol:e}): not measured** (the sweep has no such rtol).\n"
        )?;
        return Ok(());
    };
    let met = duration / own.wall >= ROAD_TARGET_REAL_TIME && own.error <= GOAL;
    write!(
        md,
        "**Target (issue 29: {name} ≥ {ROAD_TARGET_REAL_TIME:.0}× real time at its rtol \
         {own_rtol:e}, every metric within {GOAL:e}): {}.** At rtol {own_rtol:e}: {:.0}× \
         ({:.2} ms for {duration} s; the target needs ≤ {need_ms:.1} ms), largest error \
         {:.1e}.",
        if met { "met" } else { "not met" },
        duration / own.wall,
        own.wall * 1e3,
        own.error,
    )?;
    match loosest(points).and_then(|r| points.iter().find(|p| p.rtol == r)) {
        Some(l) => {
            let short = l.wall * 1e3 / need_ms;
            writeln!(
                md,
                " The loosest swept rtol meeting {GOAL:e}, {:e}, runs {:.0}× ({:.2} ms, {} \
                 steps): {}.\n",
                l.rtol,
                duration / l.wall,
                l.wall * 1e3,
                l.steps,
                if short > 1.0 {
                    format!("{short:.1}× short of the target even there")
                } else {
                    "the target is met there".to_string()
                },
            )?
        }
        None => writeln!(md, " No swept rtol meets {GOAL:e}.\n")?,
    }
    Ok(())
}

/// The loosest rtol of the sweep from which on every tighter one meets [`GOAL`] as well.
fn loosest(points: &[Point]) -> Option<f64> {
    let mut best = None;
    for p in points.iter().rev() {
        if p.error <= GOAL {
            best = Some(p.rtol);
        } else {
            break;
        }
    }
    best
}

fn table(md: &mut String, title: &str, points: &[Point], duration: Option<f64>) -> Result<()> {
    writeln!(md, "#### {title}\n")?;
    writeln!(
        md,
        "| rtol | largest error | of | steps | rejected | wall median [ms] | × real time |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for p in points {
        let rt = duration.map_or("–".to_string(), |d| format!("{:.0}×", d / p.wall));
        writeln!(
            md,
            "| {:e} | {:.1e} | {} | {} | {} ({:.0} %) | {:.3} | {rt} |",
            p.rtol,
            p.error,
            p.worst,
            p.steps,
            p.rejected,
            100.0 * p.rejected as f64 / (p.steps + p.rejected).max(1) as f64,
            p.wall * 1e3,
        )?;
    }
    writeln!(md)?;
    Ok(())
}

/// The largest error over [`METRICS`] present in both, and its metric.
fn largest_error(v: &serde_json::Value, reference: &serde_json::Value) -> (f64, String) {
    let mut worst = (0.0, String::from("–"));
    for key in METRICS {
        let Some(e) = metric_error(v, reference, key) else {
            continue;
        };
        if e > worst.0 || e.is_nan() {
            worst = (e, key.to_string());
        }
    }
    worst
}

/// The error of metric `key` of `v` against `reference` (relative; absolute for
/// [`ABSOLUTE`]), `None` where either run has no such metric.
fn metric_error(v: &serde_json::Value, reference: &serde_json::Value, key: &str) -> Option<f64> {
    let (a, b) = (find(v, key)?, find(reference, key)?);
    Some(if ABSOLUTE.contains(&key) {
        (a - b).abs()
    } else if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs()
    })
}

/// Per metric and scenario, the loosest swept rtol from which on every tighter one keeps that
/// metric within [`GOAL`]: what an accuracy contract per metric (a run asked only for some
/// metrics, as a study asks) could loosen to, against the one tolerance every metric needs.
fn per_metric_table(md: &mut String, runs: &[(&str, Vec<Point>)]) -> Result<()> {
    writeln!(md, "#### The loosest rtol per metric\n")?;
    writeln!(
        md,
        "Each metric of the sweeps above on its own: the loosest swept rtol from which on \
         every tighter one keeps it within {GOAL:e} of the reference (– where the run has no \
         such metric).\n"
    )?;
    write!(md, "| metric |")?;
    for (name, _) in runs {
        write!(md, " {name} |")?;
    }
    writeln!(md)?;
    writeln!(md, "|---|{}", "---|".repeat(runs.len()))?;
    for (m, key) in METRICS.iter().enumerate() {
        write!(md, "| `{key}` |")?;
        for (_, points) in runs {
            let mut best: Option<Option<f64>> = None;
            for p in points.iter().rev() {
                match p.by_metric.get(m).copied().flatten() {
                    None => {
                        best = None;
                        break;
                    }
                    Some(e) if e <= GOAL => best = Some(Some(p.rtol)),
                    Some(_) => {
                        best.get_or_insert(None);
                        break;
                    }
                }
            }
            match best {
                None => write!(md, " – |")?,
                Some(None) => write!(md, " none of the sweep |")?,
                Some(Some(r)) => write!(md, " {r:e} |")?,
            }
        }
        writeln!(md)?;
    }
    writeln!(md)?;
    Ok(())
}

/// A number under `key` anywhere in `v` (the outcome nests EUSAMA's metrics).
fn find(v: &serde_json::Value, key: &str) -> Option<f64> {
    match v {
        serde_json::Value::Object(map) => map
            .get(key)
            .and_then(serde_json::Value::as_f64)
            .or_else(|| map.values().find_map(|x| find(x, key))),
        _ => None,
    }
}

/// One scenario run `repeat` times (the whole `run_scenario`: simulation and metrics, no
/// MCAP, one thread): the last run's outcome as JSON, its step counts and the median wall
/// time [s].
fn time_scenario(
    s: &scenario::Scenario,
    repeat: usize,
) -> Result<(serde_json::Value, StepCounts, f64)> {
    let mut walls = Vec::new();
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let mut counts = StepCounts::default();
        let t0 = Instant::now();
        let m = run_scenario(s, &mut counts)?;
        walls.push(t0.elapsed().as_secs_f64());
        last = Some((m, counts));
    }
    let (m, counts) = last.expect("at least one run");
    Ok((serde_json::to_value(&m.outcome)?, counts, median(walls)))
}

/// The rig's whole run (`rig::run`) at least 5 times, at least `repeat`: peak rebound force,
/// peak compression force and energy per cycle of the last run, its step counts and the
/// median wall time [s].
fn time_rig(
    model: &TwinTube,
    s: &RigSettings,
    repeat: usize,
) -> Result<([f64; 3], StepCounts, f64)> {
    let mut walls = Vec::new();
    let mut last = None;
    for _ in 0..repeat.max(5) {
        let t0 = Instant::now();
        last = Some(rig_run(model, s, |_| {})?);
        walls.push(t0.elapsed().as_secs_f64());
    }
    let r = last.expect("at least one run");
    let counts = StepCounts::of(&r.stats);
    Ok(([r.force_max, r.force_min, r.energy], counts, median(walls)))
}

/// The tolerances of the kink-event comparison: the default and the loosest that meets
/// [`GOAL`] on the ISO road.
const KINK_RTOLS: [f64; 2] = [1e-6, 3e-4];

/// The methods that can locate kinks (the native Rosenbrock methods; the diffsol ones have
/// no event location of this kind), the default first.
const KINK_METHODS: [Method; 3] = [Method::Rodas4P2, Method::Rodas4, Method::Rodas5P];

/// One run of the kink comparison: counts, largest metric error and median wall time.
struct KinkRun {
    counts: StepCounts,
    error: f64,
    wall: f64,
}

impl KinkRun {
    fn attempts(&self) -> u64 {
        self.counts.steps + self.counts.rejected
    }
}

/// One row of the kink comparison: the run, its tolerance and method, without and with the
/// events.
struct KinkPair {
    run: String,
    rtol: f64,
    method: Method,
    off: KinkRun,
    on: KinkRun,
}

/// The section on `SolverOptions::kink_events`: each scenario and the rig's two laws at
/// [`KINK_RTOLS`] with each of [`KINK_METHODS`], without and with the kinks located as
/// events; a summary per method, then every run.
fn kink_events(md: &mut String, repeat: usize) -> Result<()> {
    let mut pairs: Vec<KinkPair> = Vec::new();
    for name in ["iso_c_20ms", "country_road", "pothole_15ms", "eusama"] {
        let path = Path::new("scenarios").join(format!("{name}.json"));
        let load = || {
            scenario::load(&qcar_core::Env::default(), &path)
                .with_context(|| format!("{} (run from the repository root)", path.display()))
        };
        let mut s = load()?;
        s.solver.rtol = REFERENCE_RTOL;
        let (reference, ..) = time_scenario(&s, 1)?;
        for method in KINK_METHODS {
            for rtol in KINK_RTOLS {
                let at = |on: bool| -> Result<KinkRun> {
                    let mut s = load()?;
                    s.solver.rtol = rtol;
                    s.solver.method = method;
                    s.solver.kink_events = on;
                    let (v, counts, wall) = time_scenario(&s, repeat)?;
                    Ok(KinkRun {
                        counts,
                        error: largest_error(&v, &reference).0,
                        wall,
                    })
                };
                pairs.push(KinkPair {
                    run: format!("`{name}`"),
                    rtol,
                    method,
                    off: at(false)?,
                    on: at(true)?,
                });
            }
        }
    }
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let model = TwinTube::new(TwinTubeParams::paper(), law)?;
        let mut s = RigSettings::sine(0.05, 2.0, 4);
        s.solver.rtol = REFERENCE_RTOL;
        let (reference, ..) = time_rig(&model, &s, 1)?;
        let label = match law {
            OrificeLaw::Exact => "rig, exact law",
            OrificeLaw::Regularized { .. } => "rig, regularised law",
        };
        for method in KINK_METHODS {
            for rtol in KINK_RTOLS {
                let at = |on: bool| -> Result<KinkRun> {
                    let mut s = RigSettings::sine(0.05, 2.0, 4);
                    s.solver.rtol = rtol;
                    s.solver.method = method;
                    s.solver.kink_events = on;
                    let (m, counts, wall) = time_rig(&model, &s, repeat)?;
                    let error = (0..3)
                        .map(|k| (m[k] - reference[k]).abs() / reference[k].abs())
                        .fold(0.0, f64::max);
                    Ok(KinkRun {
                        counts,
                        error,
                        wall,
                    })
                };
                pairs.push(KinkPair {
                    run: label.into(),
                    rtol,
                    method,
                    off: at(false)?,
                    on: at(true)?,
                });
            }
        }
    }
    kink_tables(md, &pairs, repeat)
}

/// Median with min–max of `v`, two decimals.
fn median_range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    format!("{:.2} ({lo:.2}–{hi:.2})", median(v.to_vec()))
}

/// The kink section's text and tables from the measured pairs.
fn kink_tables(md: &mut String, pairs: &[KinkPair], repeat: usize) -> Result<()> {
    writeln!(
        md,
        "#### Valve kinks located as events (`solver.kink_events`)\n"
    )?;
    writeln!(
        md,
        "The runs above with each native Rosenbrock method, without (off) and with (on) the \
         kinks of the right-hand side located as events: a rejected step over which a \
         switching function changed sign (valve Δp = 0, ±pk; tyre contact; stops) is retried \
         to just past the first sign change on its dense output. Rejected: all rejected \
         attempts; at kinks: those with a sign change inside; retries: attempts shortened to a \
         located kink, and of them the ones rejected in their turn; at start: sign changes \
         located in the first 1 % of the step (a switching function at zero there), left to \
         the error controller, as are those in the last 1 %. Error: the largest metric error \
         against the reference (rtol {REFERENCE_RTOL:e}, default method, events off). Wall: \
         median of {repeat} runs (scenarios) and {} runs (rig).\n",
        repeat.max(5)
    )?;
    writeln!(
        md,
        "Per method, over its {} runs, each without and with the events (median, min–max of \
         the runs' ratios on/off; sums of the counts):\n",
        pairs.len() / KINK_METHODS.len()
    )?;
    writeln!(
        md,
        "| method | steps off → on | rejected off → on | attempts on/off | wall on/off | retries (rejected in turn) | verdict |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    let mut all_walls = Vec::new();
    let mut default_walls = Vec::new();
    for method in KINK_METHODS {
        let mine: Vec<&KinkPair> = pairs.iter().filter(|p| p.method == method).collect();
        let sum = |f: &dyn Fn(&KinkPair) -> u64| mine.iter().map(|p| f(p)).sum::<u64>();
        let walls: Vec<f64> = mine.iter().map(|p| p.on.wall / p.off.wall).collect();
        let attempts: Vec<f64> = mine
            .iter()
            .map(|p| p.on.attempts() as f64 / p.off.attempts().max(1) as f64)
            .collect();
        let verdict = if median(walls.clone()) < 0.95 {
            "pays"
        } else {
            "does not pay"
        };
        all_walls.extend_from_slice(&walls);
        if method == Method::default() {
            default_walls = walls.clone();
        }
        writeln!(
            md,
            "| {} | {} → {} | {} → {} | {} | {} | {} ({}) | {verdict} |",
            method.name(),
            sum(&|p| p.off.counts.steps),
            sum(&|p| p.on.counts.steps),
            sum(&|p| p.off.counts.rejected),
            sum(&|p| p.on.counts.rejected),
            median_range(&attempts),
            median_range(&walls),
            sum(&|p| p.on.counts.retries),
            sum(&|p| p.on.counts.retries_rejected),
        )?;
    }
    writeln!(md)?;
    writeln!(
        md,
        "| run | rtol | method | events | steps | rejected | at kinks | retries (rejected) | at start | \
         attempts | largest error | wall median [ms] |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    for p in pairs {
        for (on, r) in [(false, &p.off), (true, &p.on)] {
            let c = &r.counts;
            writeln!(
                md,
                "| {} | {:e} | {} | {} | {} | {} ({:.0} %) | {} | {} ({}) | {} | {} | {:.1e} | {:.3} |",
                p.run,
                p.rtol,
                p.method.name(),
                if on { "on" } else { "off" },
                c.steps,
                c.rejected,
                100.0 * c.rejected as f64 / r.attempts().max(1) as f64,
                c.at_kinks,
                c.retries,
                c.retries_rejected,
                c.kinks_at_start,
                r.attempts(),
                r.error,
                r.wall * 1e3
            )?;
        }
    }
    let retries: u64 = pairs.iter().map(|p| p.on.counts.retries).sum();
    let retries_rejected: u64 = pairs.iter().map(|p| p.on.counts.retries_rejected).sum();
    let at_start: u64 = pairs.iter().map(|p| p.on.counts.kinks_at_start).sum();
    writeln!(
        md,
        "\nOver all {} runs and methods: wall time on/off {}. Of the {retries} retries, {:.0} % \
         were rejected in their turn; {at_start} more sign changes lay in the first 1 % of a \
         step. {}\n",
        pairs.len(),
        median_range(&all_walls),
        100.0 * retries_rejected as f64 / retries.max(1) as f64,
        if median(default_walls.clone()) < 0.95 {
            format!(
                "With the default method ({}), locating the kinks pays on these runs.",
                Method::default().name()
            )
        } else {
            format!(
                "With the default method ({}), locating the kinks does not pay on these runs \
                 (wall on/off {}): `kink_events` stays off by default.",
                Method::default().name(),
                median_range(&default_walls)
            )
        }
    )?;
    Ok(())
}
