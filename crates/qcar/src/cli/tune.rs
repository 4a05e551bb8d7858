//! `qcar tune`: the damper designed for a car and its roads — the arguments, the progress
//! bar and what it prints.

use qcar_core::Env;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};

use qcar::tune::{self, Asked, Ended, GenerationLog, State, Study, report};
use qcar_core::formats::file_name::file_name;

/// Arguments of `qcar tune`.
#[derive(Debug, Clone, clap::Args)]
pub struct TuneArgs {
    /// The study file (JSON, `qcar schema tune`): base damper, variables, scenarios,
    /// objectives, constraints, optimiser
    pub file: PathBuf,
    /// Output folder (default `out/<study name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue the study from its checkpoint (`DIR/state.json`): after a stop, or with more
    /// `optimiser.generations`
    #[arg(long, conflicts_with_all = ["ask", "tell"])]
    pub resume: bool,
    /// Write the next generation's candidates as a batch file
    /// (`DIR/generations/gNNNN/batch.json`) for `qcar batch --shard` on a cluster, and stop
    #[arg(long, conflicts_with = "tell")]
    pub ask: bool,
    /// Read the merged results of the asked generation (`qcar merge` of its shards: a folder
    /// holding `results.json`, or the file) and advance the study
    #[arg(long, value_name = "RESULTS")]
    pub tell: Option<PathBuf>,
    /// Run the study once per seed (2–8 seeds, `1,2,3`: `optimiser.seed` replaced), each into
    /// `DIR/seed-N`, and compare their fronts in `DIR/seeds.md` and `DIR/seeds.json`: the
    /// hypervolume of each in one common scale, so the spread says whether one run is enough;
    /// with `--resume`, the seeds with a checkpoint continue and the others start
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with_all = ["ask", "tell"]
    )]
    pub seeds: Option<Vec<u64>>,
    /// How to resume this study, for the notes (`--seeds` sets its own)
    #[arg(skip)]
    pub resume_hint: Option<String>,
}

/// Runs `qcar tune`.
pub fn run(env: &Env, args: &TuneArgs) -> Result<()> {
    let study = Study::load(env, &args.file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(file_name(&study.file.name)));
    if args.tell.is_some() && !out.join(tune::STATE_FILE).exists() {
        anyhow::bail!(
            "--tell: {} holds no study ({} is missing): start the study there with --ask, or \
             give its --out",
            out.display(),
            tune::STATE_FILE
        );
    }
    if let Some(seeds) = &args.seeds {
        return seeds_run(env, &study, args, &out, seeds);
    }
    if out.join("seeds.json").exists() || out.join("seeds.md").exists() {
        anyhow::bail!(
            "{} holds a comparison of seeds (seeds.md, seed-N/): continue it with --seeds … \
             --resume, or give another --out",
            out.display()
        );
    }
    // the folder must take files, and no output may be an input, before anything runs
    qcar::batch::report::check_writable(&env.files, &out, false)?;
    tune::check_outputs(&env.files, &out)?;
    // one study process per folder at a time (released when the process ends, however)
    let _lock = lock(&out)?;
    // the leftovers of a killed study (a plot's or a table's temporary file) are named
    super::common::warn_stale(&[out.clone(), out.join("pareto")]);
    if args.ask {
        return ask(env, &study, args, &out);
    }
    if let Some(results) = &args.tell {
        let state = tune::tell(&env.files, &study, &out, results)?;
        let log = state.history.last().cloned();
        if let Some(log) = &log {
            outln!("{}", generation_line(&study, log, None));
        }
        if state.complete(&study) {
            return finish(env, &study, &state, &out, None);
        }
        outln!(
            "next: qcar tune {} --out {} --ask",
            args.file.display(),
            out.display()
        );
        return Ok(());
    }
    local(env, &study, args, &out)
}

/// Most seeds of one `--seeds` comparison.
const MAX_SEEDS: usize = 8;

/// `--seeds`: the study once per seed into `out/seed-N`, then the fronts compared.
fn seeds_run(env: &Env, study: &Study, args: &TuneArgs, out: &Path, seeds: &[u64]) -> Result<()> {
    if seeds.len() < 2 || seeds.len() > MAX_SEEDS {
        anyhow::bail!(
            "--seeds: {} seed{}: give 2 to {MAX_SEEDS} (`--seeds 1,2,3`)",
            seeds.len(),
            if seeds.len() == 1 { "" } else { "s" }
        );
    }
    for (i, s) in seeds.iter().enumerate() {
        if seeds[..i].contains(s) {
            anyhow::bail!("--seeds: seed {s} is listed twice");
        }
    }
    qcar::batch::report::check_writable(&env.files, out, false)?;
    if out.join(tune::STATE_FILE).exists() {
        anyhow::bail!(
            "--seeds: {} holds a study of its own ({}): the seeds go into seed-N folders of \
             a folder of their own; give another --out",
            out.display(),
            tune::STATE_FILE
        );
    }
    // every seed's study and folder checked before any runs
    let mut studies = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        let mut file = study.file.clone();
        file.optimiser.seed = seed;
        let s = Study::resolve(env, file, &study.dir)?;
        let sub = out.join(format!("seed-{seed}"));
        qcar::batch::report::check_writable(&env.files, &sub, false)?;
        tune::check_outputs(&env.files, &sub)?;
        let started = sub.join(tune::STATE_FILE).exists();
        if started && !args.resume {
            anyhow::bail!(
                "--seeds: {} already holds seed {seed}'s study: give --resume to continue the \
                 seeds, or another --out",
                sub.display()
            );
        }
        if started {
            // a checkpoint of another study, or a damaged one, is found now, not after the
            // seeds before it ran
            tune::State::load(&sub, &s)
                .with_context(|| format!("--seeds: seed {seed} in {}", sub.display()))?;
        }
        studies.push((seed, s, sub, started));
    }
    let mut runs = Vec::with_capacity(seeds.len());
    for (seed, s, sub, started) in studies {
        let _lock = lock(&sub)?;
        super::common::warn_stale(&[sub.clone(), sub.join("pareto")]);
        outln!("seed {seed}: {}", sub.display());
        // with --resume, a seed without a checkpoint starts
        let one = TuneArgs {
            seeds: None,
            resume: args.resume && started,
            resume_hint: Some(format!(
                "`--seeds {} --resume --out {}`",
                seeds
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(","),
                out.display()
            )),
            ..args.clone()
        };
        local(env, &s, &one, &sub)?;
        if env.cancel.is_cancelled() {
            anyhow::bail!(
                "interrupted by {} during seed {seed}{}; continue with --seeds … --resume",
                env.cancel.cause(),
                if runs.is_empty() {
                    String::new()
                } else {
                    format!(": the {} seed(s) before it are complete", runs.len())
                }
            );
        }
        let state = tune::State::load(&sub, &s)?;
        runs.push((seed, s, state));
    }
    let cmp = tune::seeds::compare(&runs);
    qcar_core::formats::atomic::write_json(&env.files, &out.join("seeds.json"), &cmp)?;
    let text = tune::seeds::markdown(&study.file.name, &cmp);
    qcar_core::formats::atomic::write_text(&env.files, &out.join("seeds.md"), &text)?;
    outln!("{}", cmp.headline());
    outln!("seeds:   {} (seeds.md, seeds.json, seed-N/)", out.display());
    Ok(())
}

/// Locks `out` for this process (an advisory lock on `out/.qcar-tune.lock`).
fn lock(out: &Path) -> Result<std::fs::File> {
    let path = out.join(".qcar-tune.lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(false)
        .open(&path)
        .with_context(|| format!("cannot create the lock file {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => anyhow::bail!(
            "another qcar tune is running in {} (it holds {}): wait for it, or use another --out",
            out.display(),
            path.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("cannot lock {}", path.display()))
        }
    }
}

fn ask(env: &Env, study: &Study, args: &TuneArgs, out: &Path) -> Result<()> {
    let (asked, path) = tune::ask(&env.files, study, out)?;
    let dir = tune::generation_dir(out, asked.generation);
    let cases = asked.dampers.len() * study.scenarios.len();
    outln!(
        "generation {} of {}: {} dampers × {} scenarios = {cases} cases in {}",
        asked.generation,
        study.file.optimiser.generations,
        asked.dampers.len(),
        study.scenarios.len(),
        path.display()
    );
    outln!("run them (all at once, or as N shards: a Slurm array job, docs/tune.md), then tell:");
    outln!(
        "  qcar batch {} --out {} --shard I/N",
        path.display(),
        dir.display()
    );
    outln!("  qcar merge {}", dir.display());
    outln!(
        "  qcar tune {} --out {} --tell {}",
        args.file.display(),
        out.display(),
        dir.display()
    );
    Ok(())
}

fn generation_line(study: &Study, log: &GenerationLog, rate: Option<f64>) -> String {
    format!(
        "generation {}/{}: {} candidates{}, {} feasible, {} failed; front {} tunings, \
         hypervolume {}",
        log.generation,
        study.file.optimiser.generations,
        log.evaluated,
        rate.map(|r| format!(" ({r:.1} evaluations/s)"))
            .unwrap_or_default(),
        log.feasible,
        log.failed,
        log.pareto,
        log.hypervolume
            .map_or("–".to_string(), |v| format!("{v:.5}"))
    )
}

fn local(env: &Env, study: &Study, args: &TuneArgs, out: &Path) -> Result<()> {
    let pb = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(0)
    } else {
        indicatif::ProgressBar::hidden()
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "generation {prefix} {bar:30} {pos}/{len} cases  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // shared with rayon's threads: atomics only (the generation's start as nanoseconds
    // since `epoch`, the last hypervolume as f64 bits)
    let epoch = Instant::now();
    let started = AtomicU64::new(0);
    let last_hv = AtomicU64::new(f64::NAN.to_bits());
    let cases_done = AtomicU64::new(0);
    let candidates = AtomicU64::new(0);
    let scenarios = study.scenarios.len() as u64;
    let elapsed = || {
        let now = epoch.elapsed().as_nanos() as u64;
        now.saturating_sub(started.load(Ordering::Relaxed)) as f64 * 1e-9
    };
    let hv_text = || {
        let hv = f64::from_bits(last_hv.load(Ordering::Relaxed));
        if hv.is_finite() {
            format!(", hypervolume {hv:.5}")
        } else {
            String::new()
        }
    };
    let start = |a: &Asked| {
        started.store(epoch.elapsed().as_nanos() as u64, Ordering::Relaxed);
        candidates.store(a.dampers.len() as u64, Ordering::Relaxed);
        cases_done.store(0, Ordering::Relaxed);
        pb.set_length((a.dampers.len() * study.scenarios.len()) as u64);
        pb.set_position(0);
        pb.set_prefix(format!(
            "{}/{}",
            a.generation, study.file.optimiser.generations
        ));
        pb.set_message(hv_text().trim_start_matches(", ").to_string());
    };
    let case_done = || {
        let done = cases_done.fetch_add(1, Ordering::Relaxed) + 1;
        pb.inc(1);
        let s = elapsed();
        if done.is_multiple_of(scenarios) && s > 0.0 {
            pb.set_message(format!(
                "{:.1} evaluations/s{}",
                (done / scenarios) as f64 / s,
                hv_text()
            ));
        }
    };
    let done = |log: &GenerationLog| {
        let s = elapsed();
        let rate = (s > 0.0).then(|| candidates.load(Ordering::Relaxed) as f64 / s);
        last_hv.store(
            log.hypervolume.unwrap_or(f64::NAN).to_bits(),
            Ordering::Relaxed,
        );
        pb.suspend(|| eprintln!("{}", generation_line(study, log, rate)));
    };
    let runs = std::cell::Cell::new(0.0);
    let runs_time = |s: f64| runs.set(runs.get() + s);
    let progress = tune::Progress {
        case_done: &case_done,
        generation_start: &start,
        generation_done: &done,
        runs_time: &runs_time,
    };
    let (state, ended) = tune::run_local(env, study, out, args.resume, &progress)?;
    pb.finish_and_clear();
    // where the time went: the runs (simulation and metrics) against the workers' time
    let (wall, threads) = (epoch.elapsed().as_secs_f64(), rayon::current_num_threads());
    if wall > 0.0 {
        eprintln!(
            "time: {wall:.1} s on {threads} thread{}; the runs (simulation and metrics) took \
             {:.1} s, {:.0} % of wall × threads",
            if threads == 1 { "" } else { "s" },
            runs.get(),
            100.0 * runs.get() / (wall * threads as f64)
        );
    }
    match ended {
        Ended::Interrupted => {
            eprintln!(
                "interrupted by {}: the checkpoint {} holds {} whole generation{} (the \
                 generation that was running is not kept); continue with --resume",
                env.cancel.cause(),
                out.join(tune::STATE_FILE).display(),
                state.generation(),
                if state.generation() == 1 { "" } else { "s" }
            );
            outln!(
                "partial results: {} (evaluations.csv, pareto.csv, pareto.json)",
                out.display()
            );
            Ok(())
        }
        Ended::Complete => finish(env, study, &state, out, args.resume_hint.as_deref()),
    }
}

fn finish(
    env: &Env,
    study: &Study,
    state: &State,
    out: &Path,
    resume_hint: Option<&str>,
) -> Result<()> {
    let pareto = state.pareto();
    let tunings = recommended(study, state, &pareto);
    let after = run_checks(env, study, state, &pareto, &tunings, out)?;
    let clock = Instant::now();
    let notes = after.notes(env, out, resume_hint, tunings.is_empty());
    let checks = qcar::tune::summary::Checks {
        sensitivity: after.sens.as_ref(),
        robustness: after.bands.as_deref(),
        release: after.release.as_deref(),
        accuracy: after.accuracy.as_deref(),
        notes: &notes,
    };
    let written = report::write_final(&env.files, study, state, out, &checks)?;
    // where the rest of the command's time went, after the optimisation's `time:` line
    let mut parts: Vec<String> = after
        .timings
        .iter()
        .map(|(what, s, ran)| format!("{what} {s:.1} s ({ran})"))
        .collect();
    parts.push(format!(
        "summary and plots {:.1} s",
        clock.elapsed().as_secs_f64()
    ));
    eprintln!("checks: {}", parts.join(", "));
    outln!("{}", written.headline);
    for note in qcar::tune::summary::variables_at_bounds(study, state, &state.pareto())
        .iter()
        .chain(&notes)
    {
        outln!("note: {note}");
    }
    outln!("summary: {}", out.join("summary.md").display());
    let mut names: Vec<String> = vec![
        "evaluations.csv".into(),
        "pareto.csv".into(),
        "pareto.json".into(),
        "pareto/".into(),
    ];
    names.extend(after.files().map(str::to_string));
    for f in &written.files {
        if let Some(n) = f.file_name().map(|n| n.to_string_lossy().into_owned())
            && f.parent() == Some(out)
            && n.ends_with(".png")
        {
            names.push(n);
        }
    }
    names.push(tune::STATE_FILE.into());
    outln!("files:   {} ({})", out.display(), names.join(", "));
    Ok(())
}

/// The tunings the checks after the optimisation look at, each with its role: the knee, and
/// the best in each objective (one entry per evaluation, its roles joined: `knee, best
/// comfort`).
fn recommended<'a>(
    study: &Study,
    state: &'a State,
    pareto: &[usize],
) -> Vec<(String, &'a tune::evaluate::Evaluation)> {
    let mut tunings: Vec<(String, &tune::evaluate::Evaluation)> = Vec::new();
    if let Some(k) = report::knee_of(study, state, pareto) {
        tunings.push(("knee".into(), &state.evaluations[k]));
    }
    for (j, (m, _)) in study.objectives.iter().enumerate() {
        if let Some(b) = report::best_in(study, state, j) {
            let e = &state.evaluations[b];
            match tunings.iter_mut().find(|t| t.1.id == e.id) {
                Some(t) => t.0.push_str(&format!(", best {}", m.name)),
                None => tunings.push((format!("best {}", m.name), e)),
            }
        }
    }
    tunings
}

/// The checks after the optimisation, each `None` where it did not run (a signal stopped
/// it; no feasible tuning; the sensitivities also without a knee).
struct AfterChecks {
    sens: Option<tune::sensitivity::Sensitivity>,
    bands: Option<Vec<tune::robustness::Band>>,
    release: Option<Vec<tune::release::ReleaseCase>>,
    accuracy: Option<Vec<tune::accuracy::Accuracy>>,
    /// Wall time [s] of each check that ran, with what it ran, in the order they ran: for
    /// the command's `checks:` line (the optimisation's own `time:` line leaves them out).
    timings: Vec<(&'static str, f64, String)>,
}

/// Runs the checks after the optimisation and writes each one's file into `out`: the
/// sensitivities at the knee (2 runs of the scenarios per variable), the robustness of the
/// `tunings`, the release check of the chosen one (the knee, else the best in the first
/// objective), and the accuracy of the `tunings` when the study ran at its own
/// `solver_rtol`.
fn run_checks(
    env: &Env,
    study: &Study,
    state: &State,
    pareto: &[usize],
    tunings: &[(String, &tune::evaluate::Evaluation)],
    out: &Path,
) -> Result<AfterChecks> {
    let mut timings = Vec::new();
    let clock = Instant::now();
    let sens = match report::knee_of(study, state, pareto) {
        Some(k) => tune::sensitivity::at(env, study, &state.evaluations[k])?,
        None => None,
    };
    if let Some(sens) = &sens {
        qcar_core::formats::atomic::write_json(&env.files, &out.join("sensitivity.json"), sens)?;
        let n = 2 * study.n_var();
        timings.push((
            "sensitivities",
            clock.elapsed().as_secs_f64(),
            format!("{n} evaluation{}", plural(n)),
        ));
    }
    let clock = Instant::now();
    let bands = tune::robustness::bands(env, study, tunings)?;
    if let Some(bands) = bands.as_ref().filter(|b| !b.is_empty()) {
        qcar_core::formats::atomic::write_json(&env.files, &out.join("robustness.json"), bands)?;
        let n: usize = bands.iter().map(|b| b.points).sum();
        timings.push((
            "robustness bands",
            clock.elapsed().as_secs_f64(),
            format!(
                "{n} evaluation{} of {} tuning{}",
                plural(n),
                bands.len(),
                plural(bands.len())
            ),
        ));
    }
    let clock = Instant::now();
    let chosen = tunings.first().map(|(role, e)| {
        (
            format!("{} {}", role.split(',').next().unwrap_or("knee"), e.id),
            study.damper_at(&e.x),
        )
    });
    let release = match chosen {
        Some(c) => tune::release::check(env, study, c)?,
        None => None,
    };
    if let Some(r) = release.as_ref().filter(|r| !r.is_empty()) {
        qcar_core::formats::atomic::write_json(&env.files, &out.join("release.json"), r)?;
        let n: usize = r.iter().map(|c| c.tunings.len()).sum();
        timings.push((
            "release check",
            clock.elapsed().as_secs_f64(),
            format!("{n} run{}", plural(n)),
        ));
    }
    let clock = Instant::now();
    let accuracy = tune::accuracy::check(env, study, tunings)?;
    if let Some(a) = accuracy.as_ref().filter(|a| !a.is_empty()) {
        qcar_core::formats::atomic::write_json(&env.files, &out.join("accuracy.json"), a)?;
        timings.push((
            "accuracy check",
            clock.elapsed().as_secs_f64(),
            format!(
                "{} tuning{} again at rtol {:e}",
                a.len(),
                plural(a.len()),
                tune::accuracy::REFERENCE_RTOL
            ),
        ));
    }
    Ok(AfterChecks {
        sens,
        bands,
        release,
        accuracy,
        timings,
    })
}

/// `"s"` unless `n` is 1.
fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

impl AfterChecks {
    /// What did not run or failed, for the summary and stdout: the checks a signal stopped
    /// (and how to run them: `resume_hint`, else the study with `--resume`), no feasible
    /// tuning (`none_feasible`), failed release runs, accuracy re-runs that failed or lie
    /// outside the tolerance.
    fn notes(
        &self,
        env: &Env,
        out: &Path,
        resume_hint: Option<&str>,
        none_feasible: bool,
    ) -> Vec<String> {
        let mut notes = Vec::new();
        if env.cancel.is_cancelled() {
            notes.push(format!(
                "the checks after the optimisation were stopped by {}: {} missing; {} runs them",
                env.cancel.cause(),
                [
                    (self.sens.is_none(), "the sensitivities"),
                    (self.bands.is_none(), "the robustness bands"),
                    (self.release.is_none(), "the release check"),
                    (self.accuracy.is_none(), "the accuracy check"),
                ]
                .iter()
                .filter(|(missing, _)| *missing)
                .map(|(_, what)| *what)
                .collect::<Vec<_>>()
                .join(", "),
                resume_hint.map_or_else(
                    || format!("the study with `--out {} --resume`", out.display()),
                    str::to_string
                )
            ));
        } else if none_feasible {
            notes.push(
                "no sensitivities, robustness bands or release check: no feasible tuning to check"
                    .to_string(),
            );
        }
        if let Some(r) = &self.release {
            let failed: usize = r
                .iter()
                .map(|c| c.tunings.iter().filter(|t| t.error.is_some()).count())
                .sum();
            if failed > 0 {
                notes.push(format!(
                    "the release check has {failed} failed runs (summary.md, release.json)"
                ));
            }
        }
        if let Some(a) = &self.accuracy {
            let outside: Vec<String> = a
                .iter()
                .filter(|t| !t.within && t.error.is_none())
                .map(|t| format!("{} {} ({:.1e})", t.role, t.id, t.largest))
                .collect();
            let failed: Vec<String> = a
                .iter()
                .filter(|t| t.error.is_some())
                .map(|t| format!("{} {}", t.role, t.id))
                .collect();
            if !failed.is_empty() {
                notes.push(format!(
                    "the accuracy check's re-run at rtol {:.0e} failed for {} (summary.md, \
                     accuracy.json): the study's numbers of these are not proven",
                    tune::accuracy::REFERENCE_RTOL,
                    failed.join(", ")
                ));
            }
            if !outside.is_empty() {
                notes.push(format!(
                    "at `solver_rtol` = {:.0e}, the study's numbers of {} are more than {:.0e} \
                     from their re-run at rtol {:.0e}: run the study at a tighter \
                     `solver_rtol` (summary.md, accuracy.json)",
                    a[0].study_rtol,
                    outside.join(", "),
                    tune::accuracy::TOLERANCE,
                    tune::accuracy::REFERENCE_RTOL
                ));
            }
        }
        notes
    }

    /// The files the checks wrote into the output folder, in this order.
    fn files(&self) -> impl Iterator<Item = &'static str> {
        [
            (self.sens.is_some(), "sensitivity.json"),
            (
                self.bands.as_ref().is_some_and(|b| !b.is_empty()),
                "robustness.json",
            ),
            (
                self.release.as_ref().is_some_and(|r| !r.is_empty()),
                "release.json",
            ),
            (
                self.accuracy.as_ref().is_some_and(|a| !a.is_empty()),
                "accuracy.json",
            ),
        ]
        .into_iter()
        .filter(|(written, _)| *written)
        .map(|(_, name)| name)
    }
}
