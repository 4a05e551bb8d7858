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
use damper::ode::DEFAULT_RTOL;
use damper::rig::{RigSettings, run as rig_run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};
use qcar::scenario;
use qcar::session::run_scenario;
use qcar_bench::median;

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
    for name in SCENARIOS {
        let path = Path::new("scenarios").join(format!("{name}.json"));
        let base = scenario::load(&path)
            .with_context(|| format!("{} (run from the repository root)", path.display()))?;
        let at = |rtol: f64| -> Result<(serde_json::Value, u64, u64, f64)> {
            let mut s = scenario::load(&path)?;
            s.solver.rtol = rtol;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..repeat {
                let mut counts = Counts::default();
                let t0 = Instant::now();
                let m = run_scenario(&s, &mut counts)?;
                walls.push(t0.elapsed().as_secs_f64());
                last = Some((m, counts));
            }
            let (m, counts) = last.expect("at least one run");
            let value = serde_json::to_value(&m.outcome)?;
            Ok((value, counts.steps, counts.rejected, median(walls)))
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
        chosen.push((name.to_string(), loosest(&points)));
    }
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let model = TwinTube::new(TwinTubeParams::paper(), law)?;
        let at = |rtol: f64| -> Result<([f64; 3], u64, u64, f64)> {
            let mut s = RigSettings::sine(0.05, 2.0, 4);
            s.solver.rtol = rtol;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..repeat.max(5) {
                let t0 = Instant::now();
                last = Some(rig_run(&model, &s, |_| {})?);
                walls.push(t0.elapsed().as_secs_f64());
            }
            let r = last.expect("at least one run");
            Ok((
                [r.force_max, r.force_min, r.energy],
                r.stats.steps,
                r.stats.rejected_steps,
                median(walls),
            ))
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

/// The integrator's accepted and rejected steps of a run, summed over its integrations (the
/// EUSAMA sweep has several), from each [`vehicle::RunEnd`].
#[derive(Default)]
struct Counts {
    steps: u64,
    rejected: u64,
    /// Rejected attempts with a kink inside, and retries to a located kink.
    at_kinks: u64,
    retries: u64,
    /// Retries rejected in their turn, and retries to a kink in the first 1 % of the step.
    retries_rejected: u64,
    kinks_at_start: u64,
}

impl vehicle::SampleSink for Counts {
    fn push(&mut self, _sample: &vehicle::Sample) -> Result<(), String> {
        Ok(())
    }

    fn finish(&mut self, end: &vehicle::RunEnd) -> Result<(), String> {
        self.steps += end.stats.steps;
        self.rejected += end.stats.rejected_steps;
        self.at_kinks += end.stats.rejected_at_kinks;
        self.retries += end.stats.kink_retries;
        self.retries_rejected += end.stats.kink_retries_rejected;
        self.kinks_at_start += end.stats.kinks_at_start;
        Ok(())
    }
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
        let (Some(a), Some(b)) = (find(v, key), find(reference, key)) else {
            continue;
        };
        let e = if ABSOLUTE.contains(&key) {
            (a - b).abs()
        } else if a == b {
            0.0
        } else {
            (a - b).abs() / b.abs()
        };
        if e > worst.0 || e.is_nan() {
            worst = (e, key.to_string());
        }
    }
    worst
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

/// The tolerances of the kink-event comparison: the default and the loosest that meets
/// [`GOAL`] on the ISO road.
const KINK_RTOLS: [f64; 2] = [1e-6, 3e-4];

/// One run of the kink comparison: counts, largest metric error and median wall time.
struct KinkRun {
    counts: Counts,
    error: f64,
    wall: f64,
}

/// The section on `SolverOptions::kink_events`: each scenario and the rig's two laws at
/// [`KINK_RTOLS`], without and with the kinks located as events.
fn kink_events(md: &mut String, repeat: usize) -> Result<()> {
    writeln!(
        md,
        "#### Valve kinks located as events (`solver.kink_events`)\n"
    )?;
    writeln!(
        md,
        "The same runs with the default method, without (off) and with (on) the kinks of the \
         right-hand side located as events: a rejected step over which a switching function \
         changed sign (valve Δp = 0, ±pk; tyre contact; stops) is retried to just past the \
         first sign change on its dense output. Rejected: all rejected attempts; at kinks: \
         those with a sign change inside; retries: attempts shortened to a located kink, and \
         of them the ones rejected in their turn; at start: sign changes located in the first \
         1 % of the step (a switching function at zero there), left to the error controller, \
         as are those in the last 1 %. \
         Error: the largest metric error against the reference (rtol {REFERENCE_RTOL:e}, \
         events off). Wall: median of {repeat} runs (scenarios) and {} runs (rig).\n",
        repeat.max(5)
    )?;
    writeln!(
        md,
        "| run | rtol | events | steps | rejected | at kinks | retries (rejected) | at start | \
         attempts | largest error | wall median [ms] |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|")?;
    // per run and tolerance: wall and attempts with events over without; and the retries'
    // outcome summed
    let mut ratios: Vec<(f64, f64)> = Vec::new();
    let mut off: Option<(f64, u64)> = None;
    let (mut retries, mut retries_rejected, mut kinks_at_start) = (0u64, 0u64, 0u64);
    let mut row = |md: &mut String, name: &str, rtol: f64, on: bool, r: &KinkRun| -> Result<()> {
        let c = &r.counts;
        let attempts = c.steps + c.rejected;
        if on {
            let (wall_off, attempts_off) = off.take().expect("the run without events first");
            ratios.push((r.wall / wall_off, attempts as f64 / attempts_off as f64));
            retries += c.retries;
            retries_rejected += c.retries_rejected;
            kinks_at_start += c.kinks_at_start;
        } else {
            off = Some((r.wall, attempts));
        }
        writeln!(
            md,
            "| {name} | {rtol:e} | {} | {} | {} ({:.0} %) | {} | {} ({}) | {} | {} | {:.1e} | {:.3} |",
            if on { "on" } else { "off" },
            c.steps,
            c.rejected,
            100.0 * c.rejected as f64 / (c.steps + c.rejected).max(1) as f64,
            c.at_kinks,
            c.retries,
            c.retries_rejected,
            c.kinks_at_start,
            attempts,
            r.error,
            r.wall * 1e3
        )?;
        Ok(())
    };
    for name in ["iso_c_20ms", "country_road", "pothole_15ms", "eusama"] {
        let path = Path::new("scenarios").join(format!("{name}.json"));
        let at = |rtol: f64, on: bool| -> Result<(serde_json::Value, Counts, f64)> {
            let mut s = scenario::load(&path)
                .with_context(|| format!("{} (run from the repository root)", path.display()))?;
            s.solver.rtol = rtol;
            s.solver.kink_events = on;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..repeat {
                let mut counts = Counts::default();
                let t0 = Instant::now();
                let m = run_scenario(&s, &mut counts)?;
                walls.push(t0.elapsed().as_secs_f64());
                last = Some((m, counts));
            }
            let (m, counts) = last.expect("at least one run");
            Ok((serde_json::to_value(&m.outcome)?, counts, median(walls)))
        };
        let (reference, ..) = at(REFERENCE_RTOL, false)?;
        for rtol in KINK_RTOLS {
            for on in [false, true] {
                let (v, counts, wall) = at(rtol, on)?;
                let run = KinkRun {
                    counts,
                    error: largest_error(&v, &reference).0,
                    wall,
                };
                row(md, &format!("`{name}`"), rtol, on, &run)?;
            }
        }
    }
    for law in [OrificeLaw::default(), OrificeLaw::Exact] {
        let model = TwinTube::new(TwinTubeParams::paper(), law)?;
        let at = |rtol: f64, on: bool| -> Result<([f64; 3], Counts, f64)> {
            let mut s = RigSettings::sine(0.05, 2.0, 4);
            s.solver.rtol = rtol;
            s.solver.kink_events = on;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..repeat.max(5) {
                let t0 = Instant::now();
                last = Some(rig_run(&model, &s, |_| {})?);
                walls.push(t0.elapsed().as_secs_f64());
            }
            let r = last.expect("at least one run");
            let counts = Counts {
                steps: r.stats.steps,
                rejected: r.stats.rejected_steps,
                at_kinks: r.stats.rejected_at_kinks,
                retries: r.stats.kink_retries,
                retries_rejected: r.stats.kink_retries_rejected,
                kinks_at_start: r.stats.kinks_at_start,
            };
            Ok(([r.force_max, r.force_min, r.energy], counts, median(walls)))
        };
        let (reference, ..) = at(REFERENCE_RTOL, false)?;
        let label = match law {
            OrificeLaw::Exact => "rig, exact law",
            OrificeLaw::Regularized { .. } => "rig, regularised law",
        };
        for rtol in KINK_RTOLS {
            for on in [false, true] {
                let (m, counts, wall) = at(rtol, on)?;
                let error = (0..3)
                    .map(|k| (m[k] - reference[k]).abs() / reference[k].abs())
                    .fold(0.0, f64::max);
                row(
                    md,
                    label,
                    rtol,
                    on,
                    &KinkRun {
                        counts,
                        error,
                        wall,
                    },
                )?;
            }
        }
    }
    let walls: Vec<f64> = ratios.iter().map(|r| r.0).collect();
    let attempts: Vec<f64> = ratios.iter().map(|r| r.1).collect();
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(0.0, f64::max);
        format!("{:.2} ({lo:.2}–{hi:.2})", median(v.to_vec()))
    };
    let share = |n: u64| 100.0 * n as f64 / retries.max(1) as f64;
    writeln!(
        md,
        "\nWith the events, over these {} runs: wall time on/off {}, attempted steps on/off {} \
         (median, min–max). Of the {retries} retries, {:.0} % were rejected in their turn; \
         {kinks_at_start} more sign changes lay in the first 1 % of a step. {}\n",
        ratios.len(),
        range(&walls),
        range(&attempts),
        share(retries_rejected),
        if median(walls.clone()) < 0.95 {
            "Locating the kinks pays on these runs."
        } else {
            "Locating the kinks does not pay on these runs: `kink_events` stays off by default."
        }
    )?;
    Ok(())
}
