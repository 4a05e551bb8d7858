//! `qcar fit`: the twin-tube's parameters identified from dyno data — the arguments, the
//! progress lines and the summary it prints.

use std::path::PathBuf;

use anyhow::{Context, Result};

use qcar_fit::report;

/// Arguments of `qcar fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// The fit file (JSON, `qcar schema fit`): starting damper, free parameters, dyno data
    pub file: PathBuf,
    /// Output folder (default `out/<fit name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Leave a run or peak table out of the fit and report the error of its prediction
    /// (repeatable)
    #[arg(long, value_name = "NAME")]
    pub holdout: Vec<String>,
    /// Number of starts (overrides the file's `starts`)
    #[arg(long, value_name = "N")]
    pub starts: Option<u32>,
}

/// Runs `qcar fit`.
pub fn run(env: &qcar_core::Env, args: &FitArgs) -> Result<()> {
    let mut file = qcar_fit::spec::load(&env.files, &args.file)?;
    if let Some(n) = args.starts {
        file.starts = n;
        file.validate()?;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&file.name));
    // the output folder must take files before the fit runs, not after
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    tempfile::Builder::new()
        .prefix(&format!(
            "{}fit-probe.",
            qcar_core::formats::atomic::TMP_PREFIX
        ))
        .tempfile_in(&out)
        .with_context(|| format!("cannot write into the output folder {}", out.display()))?;
    // no output may overwrite an input (the fit file, the start damper, a data file), checked
    // before the fit runs, not after it wrote the damper file (docs/fit.md)
    let dir = args
        .file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    for input in file
        .start
        .iter()
        .chain(file.runs.iter().map(|r| &r.file))
        .chain(file.peak_tables.iter().map(|p| &p.file))
    {
        env.files.record_input(&dir.join(input));
    }
    for path in report::planned_outputs(&file, &out) {
        env.files
            .refuse_input(&path)
            .with_context(|| format!("before fitting: {}", path.display()))?;
    }
    let total = file.starts;
    eprintln!(
        "fitting {} free parameter(s) to {} data set(s), {} start(s)",
        file.free.len(),
        file.runs.len() + file.peak_tables.len(),
        total
    );
    let fitted = qcar_fit::fit(env, &file, &args.file, &args.holdout, |k, o| {
        let how = o.error.as_deref().unwrap_or(&o.termination);
        eprintln!(
            "start {}/{total}: cost {:.6e} N² after {} evaluations ({how})",
            k + 1,
            o.cost,
            o.evaluations
        );
    })?;
    let written = report::write(&env.files, &fitted, &out)?;
    let r = &fitted.report;
    outln!("fit `{}`: {}", r.name, r.verdict);
    outln!();
    outln!(
        "{:<14} {:>13} {:>13} {:>10}  95 % interval",
        "parameter",
        "start",
        "fitted",
        "std. err."
    );
    for p in &r.parameters {
        outln!(
            "{:<14} {:>13.5e} {:>13.5e} {:>9.2} %  [{:.4e}, {:.4e}]{}",
            p.name,
            p.start,
            p.value,
            100.0 * p.standard_error / p.value.abs(),
            p.ci95_low,
            p.ci95_high,
            if p.at_bound { "  at a bound" } else { "" }
        );
    }
    outln!();
    for d in &r.data {
        outln!(
            "{:<14} {:<10} {:<8} RMS {:>9.3} N ({:.3} % of amplitude), max {:>9.3} N",
            d.name,
            d.kind,
            d.role,
            d.rms_n,
            d.rms_percent,
            d.max_abs_n
        );
    }
    outln!();
    outln!(
        "{} of {} starts reached the best minimum; {} rig simulations in {:.1} s",
        r.starts_at_best,
        r.starts.len(),
        r.simulations,
        r.wall_s
    );
    outln!("damper file: {}", written.damper.display());
    outln!("report:      {}", written.markdown.display());
    outln!("             {}", written.json.display());
    outln!(
        "plots:       {}",
        written
            .others
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
