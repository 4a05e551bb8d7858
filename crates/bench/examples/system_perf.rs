//! System benchmarks of the performance issue, measured in one run and written as a markdown
//! section (`###` headings) to `target/bench/system.md`, which `make bench` appends under
//! "System benchmarks":
//!
//! 1. **batch**: N short cases (1 s of ISO 8608 class C at 20 m/s, the twin-tube damper, one
//!    road seed per case) on one thread and on all cores (local rayon pools around
//!    `qcar::batch::run_cases`), cases/s and parallel efficiency, several repeats; the results
//!    of the serial and the parallel runs compared bit for bit, and `qcar batch` run as a
//!    subprocess with `RAYON_NUM_THREADS=1` and with all cores, whose `results.json` files
//!    are compared byte for byte;
//! 2. **linear**: cost against simulated time (6 s, 60 s, 600 s) and against the number of
//!    cases (10, 100, 1000);
//! 3. **stream**: a one-hour drive at 1 kHz, `qcar run` with its MCAP log as a subprocess
//!    under `/usr/bin/time` (peak RSS), with each chunk compression, and without a log;
//! 4. **kerb**: `scenarios/kerb_strike.json` on the rapier obstacle path, × real time;
//! 5. **tune**: the design loop, the whole `qcar tune scenarios/tune_golden_car.json` command
//!    as a user runs it (all cores) under `/usr/bin/time`: wall and CPU time, candidates and
//!    simulations per second; with `--baseline PATH` (a `qcar` binary of another commit) both
//!    binaries in turn, the ratio of each pair, and how far the two studies' evaluations differ.
//!
//! ```text
//! make bench-system                                     # everything, 2–5 minutes
//! cargo run --release -p qcar-bench --example system_perf -- [--only batch,linear,stream,kerb,tune]
//!     [--quick] [--out FILE] [--qcar PATH] [--baseline PATH [--baseline-name COMMIT]]
//! ```
//! A baseline binary of an older commit: `make bench-system BASELINE=COMMIT` builds one in a
//! worktree (`target/baseline/`); by hand, `git worktree add /tmp/base COMMIT && cargo build
//! --release -p qcar --manifest-path /tmp/base/Cargo.toml`, then `--baseline
//! /tmp/base/target/release/qcar --baseline-name COMMIT`.
//! The `qcar` binary is looked up next to the example's folder (`target/release/qcar`; build
//! it first, as `make bench-system` does) unless `--qcar` or `QCAR_BIN` names it. Run from the
//! repository root. Machines are shared and noisy: every timing is a median with its min–max
//! over repeats, and the load average is printed with the results.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use qcar::batch::{self, Case};
use qcar_core::scenario;
use qcar_core::session::{Metrics, run_scenario};

/// Command line of the program.
struct Opts {
    out: PathBuf,
    only: Vec<String>,
    quick: bool,
    qcar: PathBuf,
    baseline: Option<PathBuf>,
    /// What the baseline is (a commit), for the table; `--baseline-name`.
    baseline_name: String,
    work: tempfile::TempDir,
}

fn parse_args() -> Result<Opts> {
    let mut out = PathBuf::from("target/bench/system.md");
    let mut only = vec![
        "batch".to_string(),
        "linear".into(),
        "stream".into(),
        "kerb".into(),
        "tune".into(),
    ];
    let mut quick = false;
    let mut baseline = None;
    let mut baseline_name = String::from("baseline");
    let mut qcar = std::env::var_os("QCAR_BIN").map(PathBuf::from);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().context("--out FILE")?.into(),
            "--only" => {
                only = (args.next().context("--only LIST")?)
                    .split(',')
                    .map(str::to_string)
                    .collect()
            }
            "--quick" => quick = true,
            "--qcar" => qcar = Some(args.next().context("--qcar PATH")?.into()),
            "--baseline" => baseline = Some(args.next().context("--baseline PATH")?.into()),
            "--baseline-name" => {
                baseline_name = format!("baseline {}", args.next().context("--baseline-name S")?)
            }
            other => bail!(
                "unknown argument `{other}`; usage: system_perf [--only \
                 batch,linear,stream,kerb,tune] [--quick] [--out FILE] [--qcar PATH] \
                 [--baseline PATH [--baseline-name COMMIT]]"
            ),
        }
    }
    let qcar = match qcar {
        Some(q) => q,
        None => {
            let exe = std::env::current_exe()?;
            // target/release/examples/system_perf → target/release/qcar
            let dir = exe
                .parent()
                .and_then(Path::parent)
                .context("cannot locate the target folder")?;
            dir.join(format!("qcar{}", std::env::consts::EXE_SUFFIX))
        }
    };
    if only
        .iter()
        .any(|s| s == "batch" || s == "stream" || s == "tune")
        && !qcar.exists()
    {
        bail!(
            "the qcar binary {} is missing: `cargo build --release -p qcar` first, or give \
             --qcar PATH",
            qcar.display()
        );
    }
    Ok(Opts {
        out,
        only,
        quick,
        qcar,
        baseline,
        baseline_name,
        work: tempfile::Builder::new()
            .prefix("qcar-system-perf-")
            .tempdir()?,
    })
}

/// Median, minimum and maximum.
#[derive(Debug, Clone, Copy)]
struct Spread {
    median: f64,
    min: f64,
    max: f64,
}

fn spread(v: &[f64]) -> Spread {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    };
    Spread {
        median,
        min: s[0],
        max: s[n - 1],
    }
}

impl Spread {
    /// `median (min–max)` with `digits` decimals after scaling by `k`.
    fn show(&self, k: f64, digits: usize) -> String {
        format!(
            "{:.d$} ({:.d$}–{:.d$})",
            self.median * k,
            self.min * k,
            self.max * k,
            d = digits
        )
    }
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// A batch of `n` cases: `duration_s` of ISO 8608 class C at 20 m/s, road seeds 0 … n−1.
fn iso_batch_text(n: usize, duration_s: f64) -> String {
    let seeds: Vec<String> = (0..n).map(|i| i.to_string()).collect();
    format!(
        r#"{{
  "name": "system_perf_batch",
  "description": "{n} cases of {duration_s} s on ISO 8608 class C at 20 m/s, one road seed each",
  "base": {{
    "name": "iso_c",
    "vehicle": {{ "preset": "mathworks" }},
    "damper": {{ "model": "twin_tube" }},
    "road": {{ "type": "iso8608", "class": "C", "length_m": {len}, "seed": 0 }},
    "speed_m_s": 20,
    "duration_s": {duration_s}
  }},
  "mode": "cross",
  "variants": [ {{ "path": "road.seed", "values": [{seeds}] }} ]
}}"#,
        len = 20.0 * duration_s + 10.0,
        seeds = seeds.join(", ")
    )
}

/// The metrics of a run as `results.json` holds them: its outcome, without the timing.
fn fingerprint(results: &[qcar::error::Result<Metrics>]) -> Result<Vec<String>> {
    results
        .iter()
        .map(|r| {
            let m = r.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
            Ok(serde_json::to_string(&m.outcome)?)
        })
        .collect()
}

/// Runs `cases` on a pool of `threads`; returns the wall time [s] and the results.
fn timed_batch(
    cases: &[&Case],
    threads: usize,
) -> Result<(f64, Vec<qcar::error::Result<Metrics>>)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = Instant::now();
    let results =
        pool.install(|| batch::run_cases(&qcar_core::Env::default(), cases, None, &|| {}));
    Ok((start.elapsed().as_secs_f64(), results))
}

/// Section 1: batch scaling, efficiency and bit-identical results.
fn bench_batch(o: &Opts, md: &mut String) -> Result<()> {
    let n = if o.quick { 100 } else { 1000 };
    let repeats = 3;
    let ncores = cores();
    let b = batch::parse(
        &qcar_core::Env::default(),
        &iso_batch_text(n, 1.0),
        o.work.path(),
    )?;
    let cases: Vec<&Case> = b.cases.iter().collect();
    eprintln!("batch: {n} cases, {repeats} repeats, 1 and {ncores} threads");
    let load_before = load_average();
    timed_batch(&cases[..ncores.min(n)], ncores)?; // warm-up
    let (mut serial, mut parallel) = (Vec::new(), Vec::new());
    let mut reference: Option<Vec<String>> = None;
    let mut identical = true;
    for r in 0..repeats {
        // alternate the order so that a slow spell of the machine hits both
        let order: [usize; 2] = if r % 2 == 0 { [1, ncores] } else { [ncores, 1] };
        for threads in order {
            let (wall, results) = timed_batch(&cases, threads)?;
            let fp = fingerprint(&results)?;
            match &reference {
                None => reference = Some(fp),
                Some(f) => identical &= *f == fp,
            }
            eprintln!("  {threads} threads: {wall:.2} s");
            if threads == 1 {
                serial.push(n as f64 / wall);
            } else {
                parallel.push(n as f64 / wall);
            }
        }
    }
    let load_after = load_average();
    let (rs, rp) = (spread(&serial), spread(&parallel));
    let eff: Vec<f64> = parallel
        .iter()
        .zip(&serial)
        .map(|(p, s)| p / (ncores as f64 * s))
        .collect();
    let eff = spread(&eff);
    let eff_median = rp.median / (ncores as f64 * rs.median);

    // The command line, twice, compared byte for byte.
    let m = n.min(200);
    let file = o.work.path().join("batch_cli.json");
    std::fs::write(&file, iso_batch_text(m, 1.0))?;
    let mut cli = Vec::new();
    for threads in [1, ncores] {
        let dir = o.work.path().join(format!("cli_{threads}"));
        let start = Instant::now();
        let status = Command::new(&o.qcar)
            .arg("batch")
            .arg(&file)
            .arg("--out")
            .arg(&dir)
            .env("RAYON_NUM_THREADS", threads.to_string())
            .stdout(std::process::Stdio::null())
            .status()?;
        if !status.success() {
            bail!("qcar batch failed with {threads} threads");
        }
        cli.push((
            threads,
            start.elapsed().as_secs_f64(),
            std::fs::read(dir.join("results.json"))?,
        ));
    }
    let cli_identical = cli[0].2 == cli[1].2;

    writeln!(md, "### Batch: parallel efficiency\n")?;
    writeln!(
        md,
        "{n} cases of 1 s each (ISO 8608 class C at 20 m/s, MathWorks car, the paper's \
         twin-tube damper, road seeds 0…{}), run by `qcar batch`'s `run_cases` on a rayon pool \
         of 1 thread and of {ncores} threads (all cores), {repeats} repeats of each, \
         alternating. Median (min–max).\n",
        n - 1
    )?;
    writeln!(md, "| threads | cases/s | ms per case |")?;
    writeln!(md, "|---|---|---|")?;
    writeln!(
        md,
        "| 1 | {} | {} |",
        rs.show(1.0, 1),
        spread(&serial.iter().map(|r| 1.0 / r).collect::<Vec<_>>()).show(1e3, 2)
    )?;
    writeln!(
        md,
        "| {ncores} | {} | {} |",
        rp.show(1.0, 1),
        spread(&parallel.iter().map(|r| 1.0 / r).collect::<Vec<_>>()).show(1e3, 2)
    )?;
    writeln!(md)?;
    writeln!(
        md,
        "- parallel efficiency rate_{ncores} / ({ncores} × rate_1): **{:.1} %** from the \
         medians; per repeat pair {} % (target ≥ 90 %: {})",
        eff_median * 100.0,
        eff.show(100.0, 1),
        if eff_median >= 0.9 { "met" } else { "not met" }
    )?;
    writeln!(
        md,
        "- results of every serial and parallel run identical bit for bit (all metrics, as \
         `results.json` rows): **{}**",
        if identical { "yes" } else { "NO" }
    )?;
    writeln!(
        md,
        "- `qcar batch` on {m} of the cases as a subprocess, `RAYON_NUM_THREADS=1` in {:.2} s \
         and `RAYON_NUM_THREADS={ncores}` in {:.2} s (end to end: parsing, the runs, \
         `results.json`/`.csv`, `summary.md` and the trade-off chart): `results.json` \
         byte-identical: **{}**",
        cli[0].1,
        cli[1].1,
        if cli_identical { "yes" } else { "NO" }
    )?;
    writeln!(
        md,
        "- load average (1, 5, 15 min) before: {load_before}; after: {load_after}. On a \
         shared {ncores}-core machine the other processes take cores away from the parallel \
         run while the serial run may still find an idle one, so the efficiency measured here \
         is a lower bound of what the code achieves on an idle machine.\n"
    )?;
    writeln!(
        md,
        "Reproduce: `cargo run --release -p qcar-bench --example system_perf -- --only batch`\n"
    )?;
    if !identical || !cli_identical {
        bail!("batch results differ between serial and parallel runs");
    }
    Ok(())
}

/// An ISO 8608 class C scenario of `duration_s` at 20 m/s.
fn iso_scenario(name: &str, duration_s: f64, seed: u64) -> String {
    format!(
        r#"{{
  "name": "{name}",
  "vehicle": {{ "preset": "mathworks" }},
  "damper": {{ "model": "twin_tube" }},
  "road": {{ "type": "iso8608", "class": "C", "length_m": {len}, "seed": {seed} }},
  "speed_m_s": 20,
  "duration_s": {duration_s}
}}"#,
        len = 20.0 * duration_s + 10.0
    )
}

/// Section 2: cost linear in simulated time and in cases.
fn bench_linear(o: &Opts, md: &mut String) -> Result<()> {
    let durations: &[(f64, usize)] = if o.quick {
        &[(6.0, 3), (60.0, 3)]
    } else {
        &[(6.0, 5), (60.0, 3), (600.0, 3)]
    };
    writeln!(md, "### Linear scaling\n")?;
    writeln!(
        md,
        "Simulated time 1×, 10×, 100×: one run of ISO 8608 class C at 20 m/s (MathWorks car, \
         twin-tube damper, 1 kHz samples, metrics on, no MCAP log), on one thread. `wall` is \
         the simulation with its metrics; the road synthesis (the FFT table, when the scenario \
         is parsed) is timed separately. Median (min–max) over the repeats.\n"
    )?;
    writeln!(
        md,
        "| simulated | repeats | steps per simulated s | wall [s] | µs per simulated ms | µs per step | × real time | road synthesis [ms] |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    let mut per_ms = Vec::new();
    for &(d, repeats) in durations {
        eprintln!("linear: {d} s × {repeats}");
        let text = iso_scenario("linear", d, 1);
        let (mut walls, mut synth, mut steps) = (Vec::new(), Vec::new(), 0);
        for _ in 0..repeats {
            let t0 = Instant::now();
            let s = scenario::parse(&qcar_core::Env::default(), &text, o.work.path())?;
            synth.push(t0.elapsed().as_secs_f64());
            let t1 = Instant::now();
            steps = run_scenario(&s, &mut ())?.outcome.steps;
            walls.push(t1.elapsed().as_secs_f64());
        }
        let per_step: Vec<f64> = walls.iter().map(|w| w / steps as f64 * 1e6).collect();
        let w = spread(&walls);
        let us: Vec<f64> = walls.iter().map(|w| w / d * 1e3).collect(); // µs per ms
        let rt: Vec<f64> = walls.iter().map(|w| d / w).collect();
        per_ms.push((d, spread(&us).median));
        writeln!(
            md,
            "| {d} s | {repeats} | {:.0} | {} | {} | {} | {} | {} |",
            steps as f64 / d,
            w.show(1.0, 3),
            spread(&us).show(1.0, 2),
            spread(&per_step).show(1.0, 2),
            spread(&rt).show(1.0, 0),
            spread(&synth).show(1e3, 2)
        )?;
    }
    writeln!(md)?;
    let base = per_ms[0].1;
    let ratios: Vec<String> = per_ms
        .iter()
        .map(|(d, u)| format!("{d} s: {:.2}", u / base))
        .collect();
    writeln!(
        md,
        "Cost per simulated second relative to the shortest run: {} (flat = linear; the steps \
         per simulated second show the work, the µs per step the machine's speed during the \
         run, which on a shared machine drifts between runs).\n",
        ratios.join(", ")
    )?;

    let counts: &[(usize, usize)] = if o.quick {
        &[(10, 3), (100, 3)]
    } else {
        &[(10, 5), (100, 3), (1000, 3)]
    };
    let ncores = cores();
    writeln!(
        md,
        "Cases 1×, 10×, 100×: batches of 1 s cases (as in the batch section) on all {ncores} \
         cores.\n"
    )?;
    writeln!(md, "| cases | repeats | wall [s] | ms per case |")?;
    writeln!(md, "|---|---|---|---|")?;
    let mut per_case = Vec::new();
    for &(n, repeats) in counts {
        eprintln!("linear: {n} cases × {repeats}");
        let b = batch::parse(
            &qcar_core::Env::default(),
            &iso_batch_text(n, 1.0),
            o.work.path(),
        )?;
        let cases: Vec<&Case> = b.cases.iter().collect();
        let mut walls = Vec::new();
        for _ in 0..repeats {
            walls.push(timed_batch(&cases, ncores)?.0);
        }
        let pc: Vec<f64> = walls.iter().map(|w| w / n as f64 * 1e3).collect();
        per_case.push((n, spread(&pc).median));
        writeln!(
            md,
            "| {n} | {repeats} | {} | {} |",
            spread(&walls).show(1.0, 3),
            spread(&pc).show(1.0, 2)
        )?;
    }
    writeln!(md)?;
    let base = per_case[0].1;
    let ratios: Vec<String> = per_case
        .iter()
        .map(|(n, u)| format!("{n}: {:.2}", u / base))
        .collect();
    writeln!(
        md,
        "Cost per case relative to the smallest batch: {} (flat = linear; with 10 cases on \
         {ncores} cores the last, unevenly shared cases weigh more). Load average: {}.\n",
        ratios.join(", "),
        load_average()
    )?;
    writeln!(
        md,
        "Reproduce: `cargo run --release -p qcar-bench --example system_perf -- --only linear`\n"
    )?;
    Ok(())
}

/// One `qcar run` under `/usr/bin/time`: wall [s], peak RSS [MB], MCAP size [B].
struct StreamRun {
    wall_s: f64,
    sim_wall_s: f64,
    rss_mb: f64,
    size_b: Option<u64>,
}

fn stream_run(o: &Opts, file: &Path, codec: Option<&str>) -> Result<StreamRun> {
    let out = o.work.path().join("stream_out");
    let mcap = o.work.path().join("stream.mcap");
    let _ = std::fs::remove_file(&mcap);
    let time_out = o.work.path().join("time.txt");
    let mut cmd = Command::new("/usr/bin/time");
    cmd.arg("-f")
        .arg("%M %e")
        .arg("-o")
        .arg(&time_out)
        .arg(&o.qcar)
        .arg("run")
        .arg(file)
        .arg("--json")
        .arg("--out")
        .arg(&out);
    match codec {
        Some(c) => {
            cmd.arg("--mcap")
                .arg(&mcap)
                .arg("--mcap-compression")
                .arg(c);
        }
        None => {
            cmd.arg("--no-mcap");
        }
    }
    let start = Instant::now();
    let output = cmd
        .output()
        .context("cannot run /usr/bin/time (apt-get install time)")?;
    let wall_s = start.elapsed().as_secs_f64();
    if !output.status.success() {
        bail!(
            "qcar run failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let m: serde_json::Value = serde_json::from_slice(&output.stdout)?;
    let time = std::fs::read_to_string(&time_out)?;
    let rss_kb: f64 = time
        .split_whitespace()
        .next()
        .context("no RSS from /usr/bin/time")?
        .parse()?;
    Ok(StreamRun {
        wall_s,
        sim_wall_s: m["wall_s"].as_f64().unwrap_or(f64::NAN),
        rss_mb: rss_kb / 1024.0,
        size_b: codec
            .map(|_| std::fs::metadata(&mcap).map(|m| m.len()))
            .transpose()?,
    })
}

/// Section 3: the one-hour drive with MCAP logging.
fn bench_stream(o: &Opts, md: &mut String) -> Result<()> {
    let hours = if o.quick { 0.05 } else { 1.0 };
    let duration = 3600.0 * hours;
    let sine = o.work.path().join("sine_1h.json");
    std::fs::write(
        &sine,
        format!(
            r#"{{
  "name": "sine_1h",
  "vehicle": {{ "preset": "mathworks" }},
  "damper": {{ "model": "twin_tube" }},
  "road": {{ "type": "sine", "amplitude_m": 0.005, "wavelength_m": 5 }},
  "speed_m_s": 20,
  "duration_s": {duration}
}}"#
        ),
    )?;
    let iso = o.work.path().join("iso_c_1h.json");
    std::fs::write(&iso, iso_scenario("iso_c_1h", duration, 1))?;
    writeln!(md, "### Streaming: one hour at 1 kHz with the MCAP log\n")?;
    writeln!(
        md,
        "`qcar run FILE --json --mcap F --mcap-compression C` as a subprocess under \
         `/usr/bin/time` (peak RSS = maximum resident set size), {duration} s simulated at \
         20 m/s ({:.0} km) with 1 kHz samples (every sample on every channel: {:.1} M \
         samples), MathWorks car and twin-tube damper. `wall` is the whole process; × real \
         time = simulated / wall. Each hour-long run is made once (one run is {:.0} minutes of \
         driving); the spread of the speed is in the linear-scaling section.\n",
        20.0 * duration / 1000.0,
        duration * 1000.0 / 1e6,
        duration / 60.0
    )?;
    writeln!(
        md,
        "| road | MCAP | wall [s] | × real time | peak RSS [MB] | MCAP per simulated hour [MB] |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    let runs: &[(&str, &Path, Option<&str>)] = &[
        ("sine 5 mm / 5 m", &sine, None),
        ("sine 5 mm / 5 m", &sine, Some("none")),
        ("sine 5 mm / 5 m", &sine, Some("lz4")),
        ("sine 5 mm / 5 m", &sine, Some("zstd")),
        ("ISO 8608 class C", &iso, Some("zstd")),
    ];
    let mut rows = Vec::new();
    for &(road, file, codec) in runs {
        eprintln!("stream: {road}, {codec:?}");
        let r = match stream_run(o, file, codec) {
            Ok(r) => r,
            Err(e) => {
                let msg = format!("{e:#}").replace('\n', " ");
                writeln!(md, "| {road} | {codec:?} | failed: {msg} | | | |")?;
                continue;
            }
        };
        writeln!(
            md,
            "| {road} | {} | {:.1} (simulation {:.1}) | {:.0} | {:.1} | {} |",
            codec.map_or("off".to_string(), |c| format!("`{c}`")),
            r.wall_s,
            r.sim_wall_s,
            duration / r.wall_s,
            r.rss_mb,
            r.size_b.map_or("–".to_string(), |b| format!(
                "{:.0}",
                b as f64 / 1e6 / hours
            ))
        )?;
        rows.push((road, codec, r));
    }
    writeln!(md)?;
    let logged: Vec<&(&str, Option<&str>, StreamRun)> = rows
        .iter()
        .filter(|r| r.0.starts_with("sine") && r.1.is_some())
        .collect();
    let max_rss = logged.iter().map(|r| r.2.rss_mb).fold(0.0, f64::max);
    let min_rt = logged
        .iter()
        .map(|r| duration / r.2.wall_s)
        .fold(f64::INFINITY, f64::min);
    writeln!(
        md,
        "- logging, every codec (sine road): peak RSS at most {max_rss:.1} MB (target < 64 MB: \
         {}), at least {min_rt:.0}× real time (target ≥ 20×: {})",
        if max_rss < 64.0 { "met" } else { "not met" },
        if min_rt >= 20.0 { "met" } else { "not met" }
    )?;
    if let Some(iso) = rows.iter().find(|r| r.0.starts_with("ISO")) {
        writeln!(
            md,
            "- the ISO 8608 road adds its interpolation table, which grows with the road \
             length ({:.0} km here: heights and slopes in f32 every 1.1–2.2 cm, 0.36–0.72 MB \
             per km, built by a polyphase FFT whose scratch grows with the number of cosines, \
             not with the table; `docs/vehicle.md`): peak RSS {:.1} MB (target < 64 MB: {}). \
             The logging's own memory does not grow with the run (compare the sine road).",
            20.0 * duration / 1000.0,
            iso.2.rss_mb,
            if iso.2.rss_mb < 64.0 {
                "met"
            } else {
                "not met"
            }
        )?;
    }
    writeln!(md, "- load average: {}\n", load_average())?;
    writeln!(
        md,
        "Reproduce: `cargo run --release -p qcar-bench --example system_perf -- --only stream`\n"
    )?;
    Ok(())
}

/// Section 4: the rapier kerb.
fn bench_kerb(o: &Opts, md: &mut String) -> Result<()> {
    let repeats = if o.quick { 5 } else { 15 };
    let s = scenario::load(
        &qcar_core::Env::default(),
        Path::new("scenarios/kerb_strike.json"),
    )
    .context("run from the repository root")?;
    run_scenario(&s, &mut ())?; // warm-up
    let mut walls = Vec::new();
    let mut steps = 0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let m = run_scenario(&s, &mut ())?;
        walls.push(t0.elapsed().as_secs_f64());
        steps = m.outcome.steps;
    }
    let w = spread(&walls);
    let rt: Vec<f64> = walls.iter().map(|w| s.duration_s / w).collect();
    let rt = spread(&rt);
    let per_step: Vec<f64> = walls.iter().map(|w| w / steps as f64 * 1e6).collect();
    writeln!(md, "### Obstacle path: the rapier kerb\n")?;
    writeln!(
        md,
        "`scenarios/kerb_strike.json` (8 cm kerb at 5 m/s, {} s, 1 ms physics step, 4 damper \
         substeps, metrics on, no MCAP log), {repeats} runs in one process after a warm-up. \
         Median (min–max).\n",
        s.duration_s
    )?;
    writeln!(md, "| wall [ms] | µs per physics step | × real time |")?;
    writeln!(md, "|---|---|---|")?;
    writeln!(
        md,
        "| {} | {} | **{}** |\n",
        w.show(1e3, 2),
        spread(&per_step).show(1.0, 2),
        rt.show(1.0, 0)
    )?;
    // the physics step the 800× target of issue 29 allows [µs]
    let allowed_us = 1e6 * s.duration_s / KERB_TARGET_REAL_TIME / steps.max(1) as f64;
    writeln!(
        md,
        "Target ≥ 200× real time (round 2): {}. Target ≥ {KERB_TARGET_REAL_TIME:.0}× (issue 29, \
         round 3): {}: it allows {allowed_us:.2} µs per physics step (rapier's contact step, the \
         damper's four substeps and the metrics), {:.2}× less than the median now; the profile \
         of the kerb (Where the time goes) shows what the step is spent on. Load average: {}.\n",
        if rt.median >= 200.0 { "met" } else { "not met" },
        if rt.median >= KERB_TARGET_REAL_TIME {
            "met"
        } else {
            "not met"
        },
        spread(&per_step).median / allowed_us,
        load_average()
    )?;
    writeln!(
        md,
        "Reproduce: `cargo run --release -p qcar-bench --example system_perf -- --only kerb`, or \
         `qcar run scenarios/kerb_strike.json --no-mcap` (its `wall_s`)\n"
    )?;
    Ok(())
}

/// One whole `qcar tune` of the shipped study by `qcar`: wall and CPU (user + system) time
/// [s], and its evaluations (`evaluations.csv`: a header and one row per candidate).
struct TuneRun {
    wall_s: f64,
    cpu_s: f64,
    evaluations: Vec<Vec<String>>,
    header: Vec<String>,
    /// The command's own account of its time on stderr: the optimisation's `time:` line and
    /// the `checks:` line of the checks after it (a binary older than the `checks:` line has
    /// only the first).
    account: Vec<String>,
}

fn tune_run(o: &Opts, qcar: &Path, tag: &str) -> Result<TuneRun> {
    let out = o.work.path().join(format!("tune_{tag}"));
    let _ = std::fs::remove_dir_all(&out);
    let time_out = o.work.path().join("tune_time.txt");
    let output = Command::new("/usr/bin/time")
        .arg("-f")
        .arg("%e %U %S")
        .arg("-o")
        .arg(&time_out)
        .arg(qcar)
        .arg("tune")
        .arg("scenarios/tune_golden_car.json")
        .arg("--out")
        .arg(&out)
        .output()
        .context("cannot run /usr/bin/time (apt-get install time)")?;
    if !output.status.success() {
        bail!(
            "{} tune failed: {}",
            qcar.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let time = std::fs::read_to_string(&time_out)?;
    let t: Vec<f64> = time
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .with_context(|| format!("/usr/bin/time wrote `{time}`"))?;
    let [wall_s, user, sys] = t[..] else {
        bail!("/usr/bin/time wrote `{time}`");
    };
    let csv = std::fs::read_to_string(out.join("evaluations.csv"))?;
    let mut rows = csv
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect());
    let header = rows.next().context("an empty evaluations.csv")?;
    let account = String::from_utf8_lossy(&output.stderr)
        .lines()
        .filter(|l| l.starts_with("time: ") || l.starts_with("checks: "))
        .map(str::to_string)
        .collect();
    Ok(TuneRun {
        wall_s,
        cpu_s: user + sys,
        evaluations: rows.collect(),
        header,
        account,
    })
}

/// The largest relative difference `|a − b| / max(|a|, |b|)` of the numeric cells of two
/// studies' evaluations, with the column, and whether both evaluated the same candidates.
fn evaluations_difference(a: &TuneRun, b: &TuneRun) -> (bool, f64, String) {
    let same = a.evaluations.len() == b.evaluations.len()
        && a.evaluations
            .iter()
            .zip(&b.evaluations)
            .all(|(x, y)| x[0] == y[0]);
    let mut worst = (0.0, String::new());
    for (x, y) in a.evaluations.iter().zip(&b.evaluations) {
        for ((u, v), name) in x.iter().zip(y).zip(&a.header) {
            let (Ok(u), Ok(v)) = (u.parse::<f64>(), v.parse::<f64>()) else {
                continue;
            };
            let scale = u.abs().max(v.abs());
            let d = if scale == 0.0 {
                0.0
            } else {
                (u - v).abs() / scale
            };
            if d > worst.0 {
                worst = (d, name.clone());
            }
        }
    }
    (same, worst.0, worst.1)
}

/// One evaluation's simulations of the shipped study, each timed alone: every run of the
/// study (scenario × load case) with the base tuning, `run_scenario` on this thread, median
/// of `repeats`. `(label, simulated [s], wall [s])`.
fn study_runs(repeats: usize) -> Result<Vec<(String, f64, f64)>> {
    let env = qcar_core::Env::default();
    let study = qcar::tune::study::Study::load(&env, Path::new("scenarios/tune_golden_car.json"))?;
    let mut out = Vec::new();
    for (run, file) in study.runs.iter().zip(&study.typed) {
        let s = scenario::Scenario::from_file(&env, file.clone(), &study.dir)?;
        let mut walls = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let t0 = Instant::now();
            std::hint::black_box(run_scenario(&s, &mut ())?);
            walls.push(t0.elapsed().as_secs_f64());
        }
        out.push((run.label.clone(), s.duration_s, qcar_bench::median(walls)));
    }
    Ok(out)
}

/// The real-time factor issue 29 asks of the rapier kerb [–].
const KERB_TARGET_REAL_TIME: f64 = 800.0;
/// How many times faster than the baseline issue 29 asks the shipped study to run [–].
const TUNE_TARGET_RATIO: f64 = 4.0;

/// Section 5: the design loop, `qcar tune` of the shipped study.
fn bench_tune(o: &Opts, md: &mut String) -> Result<()> {
    let repeats = if o.quick { 1 } else { 2 };
    let load_start = load_average();
    let (mut walls, mut cpus, mut ratios_wall, mut ratios_cpu) = (vec![], vec![], vec![], vec![]);
    let (mut base_walls, mut base_cpus) = (vec![], vec![]);
    let mut last = None;
    let mut last_base = None;
    for _ in 0..repeats {
        let a = tune_run(o, &o.qcar, "a")?;
        walls.push(a.wall_s);
        cpus.push(a.cpu_s);
        if let Some(base) = &o.baseline {
            let b = tune_run(o, base, "b")?;
            ratios_wall.push(b.wall_s / a.wall_s);
            ratios_cpu.push(b.cpu_s / a.cpu_s);
            base_walls.push(b.wall_s);
            base_cpus.push(b.cpu_s);
            last_base = Some(b);
        }
        last = Some(a);
    }
    let a = last.context("no run")?;
    let candidates = a.evaluations.len();
    // each candidate on every run of the study (3 scenarios × 2 load cases)
    let sims = candidates * 6;
    let (w, c) = (spread(&walls), spread(&cpus));
    writeln!(md, "### Tune: the design loop\n")?;
    writeln!(
        md,
        "The whole `qcar tune scenarios/tune_golden_car.json` as a user runs it ({} cores, \
         under `/usr/bin/time`): {candidates} candidates and references on 3 scenarios at 2 \
         load cases ({sims} simulations), then the sensitivities, the robustness bands and the \
         release check. {repeats} run(s); median (min–max).\n",
        cores()
    )?;
    writeln!(
        md,
        "| binary | wall [s] | CPU [s] | candidates / s (wall) | CPU per candidate [ms] |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    let row = |md: &mut String, name: &str, w: Spread, c: Spread| -> Result<()> {
        writeln!(
            md,
            "| {name} | {} | {} | {:.2} | {:.0} |",
            w.show(1.0, 1),
            c.show(1.0, 1),
            candidates as f64 / w.median,
            c.median / candidates as f64 * 1e3
        )?;
        Ok(())
    };
    row(md, "this commit", w, c)?;
    if let Some(b) = &last_base {
        row(
            md,
            &o.baseline_name,
            spread(&base_walls),
            spread(&base_cpus),
        )?;
        let (same, diff, column) = evaluations_difference(&a, b);
        let cpu_ratio = spread(&ratios_cpu);
        writeln!(
            md,
            "\nBaseline over this commit, pair by pair (the runs alternate): wall **{}×**, CPU \
             **{}×**. The two studies evaluated {} candidates; their largest relative \
             difference in any value of `evaluations.csv` is {diff:.1e} ({column}).",
            spread(&ratios_wall).show(1.0, 2),
            cpu_ratio.show(1.0, 2),
            if same { "the same" } else { "different" },
        )?;
        writeln!(
            md,
            "\nTarget (issue 29): the study at least {TUNE_TARGET_RATIO:.0}× faster than the \
             baseline: {} (CPU {:.2}×).",
            if cpu_ratio.median >= TUNE_TARGET_RATIO {
                "met"
            } else {
                "not met"
            },
            cpu_ratio.median,
        )?;
        // what bounds it: one evaluation's simulations (the study's runs), each timed alone
        let repeats = if o.quick { 1 } else { 5 };
        let runs = study_runs(repeats)?;
        let one: f64 = runs.iter().map(|r| r.2).sum();
        let rig: f64 = runs
            .iter()
            .filter(|r| r.0.starts_with("eusama"))
            .map(|r| r.2)
            .sum();
        let per_candidate = c.median / candidates as f64;
        // the CPU per candidate a study TUNE_TARGET_RATIO times faster than the baseline's
        // would take (the baseline's own candidates)
        let budget = spread(&base_cpus).median / b.evaluations.len() as f64 / TUNE_TARGET_RATIO;
        writeln!(
            md,
            "\n**What bounds it.** One evaluation is {} simulations, the study's runs; each \
             timed alone (`run_scenario` of the run with the base tuning, one thread, median of \
             {repeats}):\n",
            runs.len()
        )?;
        writeln!(md, "| run | simulated [s] | wall [ms] | share |")?;
        writeln!(md, "|---|---|---|---|")?;
        for (label, sim, wall) in &runs {
            writeln!(
                md,
                "| {label} | {sim} | {:.1} | {:.0} % |",
                wall * 1e3,
                wall / one * 100.0
            )?;
        }
        writeln!(
            md,
            "\nTogether {:.0} ms, against {:.0} ms of CPU per candidate in the whole study (the \
             rest: the sensitivities, the robustness bands and the release check, which add \
             evaluations after the optimisation, their times in the `checks:` line below; the \
             optimiser and the files). A {:.0}× study \
             allows {:.0} ms of CPU per candidate (the baseline's over {:.0}), and that budget \
             pays for those checks too.",
            one * 1e3,
            per_candidate * 1e3,
            TUNE_TARGET_RATIO,
            budget * 1e3,
            TUNE_TARGET_RATIO,
        )?;
        if rig > budget {
            writeln!(
                md,
                "The EUSAMA sweeps alone take {:.0} ms, {:.1}× that budget: even with the roads \
                 and the checks free, the sweep would have to run at least {:.1}× faster at the \
                 same accuracy (the floor analysis of the sweep in Where the time goes: what \
                 its steps and an attempt cost).",
                rig * 1e3,
                rig / budget,
                rig / budget,
            )?;
        } else if one > budget {
            writeln!(
                md,
                "The study's runs together are {:.1}× that budget (the EUSAMA sweeps {:.0} ms of \
                 them).",
                one / budget,
                rig * 1e3,
            )?;
        }
    }
    if !a.account.is_empty() {
        // where the last run of this commit says its time went: the optimisation, then each
        // check after it
        writeln!(
            md,
            "\nWhere the last run of this commit says its time went, on its stderr (the \
             optimisation, then the checks after it):\n\n```text\n{}\n```",
            a.account.join("\n")
        )?;
    }
    writeln!(
        md,
        "\nLoad average: {load_start} at the start, {} at the end.\n",
        load_average()
    )?;
    writeln!(
        md,
        "Reproduce: `cargo run --release -p qcar-bench --example system_perf -- --only tune \
         [--baseline OLD/target/release/qcar]`, or `make bench-tune` (1 and 2 threads)\n"
    )?;
    Ok(())
}

fn main() -> Result<()> {
    let o = parse_args()?;
    let mut md = String::new();
    let started = Instant::now();
    writeln!(
        md,
        "Measured by `make bench-system` ({}; {} cores, load average {} at the start).\n",
        if o.quick { "quick mode" } else { "full" },
        cores(),
        load_average()
    )?;
    for section in &o.only {
        match section.as_str() {
            "batch" => bench_batch(&o, &mut md)?,
            "linear" => bench_linear(&o, &mut md)?,
            "stream" => bench_stream(&o, &mut md)?,
            "kerb" => bench_kerb(&o, &mut md)?,
            "tune" => bench_tune(&o, &mut md)?,
            other => bail!("unknown section `{other}` (batch, linear, stream, kerb, tune)"),
        }
    }
    writeln!(
        md,
        "_All sections took {:.0} s._",
        started.elapsed().as_secs_f64()
    )?;
    if let Some(dir) = o.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&o.out, &md)?;
    print!("{md}");
    eprintln!("written: {}", o.out.display());
    Ok(())
}
