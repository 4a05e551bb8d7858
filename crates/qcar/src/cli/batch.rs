//! `qcar batch FILE` and `qcar merge`: the arguments, the progress bar and what they print.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;

use qcar::batch::{self, Results, Shard, results::fail_if_any_failed};
use qcar_core::formats::atomic;
use qcar_core::formats::file_name::file_name;
use qcar_core::metrics::keys::Metric;

/// Arguments of `qcar batch`.
#[derive(Debug, Clone, clap::Args)]
pub struct BatchArgs {
    /// The batch file (JSON)
    pub file: PathBuf,
    /// Output folder (default `out/<batch name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only the I-th of N slices of the cases (0-based: cases I, I+N, I+2N, …) and write
    /// `results.shard-I-of-N.json`; join the shards with `qcar merge`
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Also write an MCAP log of every case, `cases/<case>/<case>.mcap` (zstd-compressed,
    /// about 20 MB per simulated minute at 1 kHz)
    #[arg(long)]
    pub mcap: bool,
}

/// Arguments of `qcar merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// A folder holding `results.shard-*-of-*.json`, or the shard files themselves
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder (default: the folder of the shard files)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs `qcar batch`.
pub fn run(env: &qcar_core::Env, args: &BatchArgs) -> Result<()> {
    let start = Instant::now();
    let batch = batch::load(env, &args.file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(file_name(&batch.name)));
    // before anything is computed: the folder takes files, and no output is an input
    batch::report::check_writable(&env.files, &out, true)?;
    let cases = batch
        .cases
        .iter()
        .filter(|c| args.shard.is_none_or(|s| c.index % s.count == s.index))
        .count();
    let pb = if std::io::stdout().is_terminal() {
        indicatif::ProgressBar::new(cases as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let res = batch::run_batch(env, &batch, &out, args.shard, args.mcap, &|| pb.inc(1));
    pb.finish_and_clear();
    let batch::BatchRun {
        results: res,
        notices,
    } = res?;
    for n in &notices {
        eprintln!("{n}");
    }
    // the results files first, then what is printed (stdout may be a closed pipe)
    let written = match args.shard {
        Some(s) => {
            let path = out.join(batch::results::shard_file_name(s));
            atomic::write_json(&env.files, &path, &res)
                .map(|()| format!("shard results: {}", path.display()))
                .map_err(qcar::error::Error::from)
        }
        None => batch::write_outputs(&env.files, &out, &res).map(|()| written_line(&out, &res)),
    };
    let written = written
        .map_err(|e| batch::report::keep_results(&env.files, &std::env::temp_dir(), &res, e))?;
    print_rows(&res);
    outln!("{written}");
    outln!(
        "{} cases in {:.1} s on {} threads",
        res.results.len(),
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    let mut folders = vec![out.clone()];
    if let Ok(cases) = std::fs::read_dir(out.join("cases")) {
        folders.extend(cases.filter_map(|e| e.ok()).map(|e| e.path()));
    }
    super::common::warn_stale(&folders);
    Ok(fail_if_any_failed(
        &format!("batch file {}", args.file.display()),
        &res,
    )?)
}

/// Runs `qcar merge`.
pub fn merge(env: &qcar_core::Env, args: &MergeArgs) -> Result<()> {
    let paths = batch::merge::shard_files(&args.inputs)?;
    let shards = batch::merge::read_shards(&env.files, &paths)?;
    let merged = batch::merge_results(&shards)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| batch::merge::default_out(&args.inputs));
    batch::report::check_writable(&env.files, &out, false)?;
    batch::write_outputs(&env.files, &out, &merged)
        .map_err(|e| batch::report::keep_results(&env.files, &std::env::temp_dir(), &merged, e))?;
    print_rows(&merged);
    outln!("{}", written_line(&out, &merged));
    Ok(fail_if_any_failed(
        &format!("batch `{}`", merged.batch),
        &merged,
    )?)
}

/// The line that says where the batch outputs are.
fn written_line(out: &std::path::Path, res: &Results) -> String {
    format!(
        "results: {} (results.csv, summary.md{})",
        out.join("results.json").display(),
        if batch::report::has_tradeoff(res) {
            ", tradeoff.svg/.png"
        } else {
            "; no case ran, so no trade-off plot"
        }
    )
}

/// Prints one line per case: `ok` with its key metrics, `WARNING` with them and its warning
/// (a cavitating damper), or `FAILED` with its error.
fn print_rows(res: &Results) {
    for r in &res.results {
        match (&r.error, &r.metrics) {
            (Some(e), _) => outln!("FAILED  {}: {e}", r.case),
            (None, Some(m)) => {
                let num = |k: Metric| k.value(m).unwrap_or(f64::NAN);
                let status = if m.warning.is_some() { "WARNING" } else { "ok" };
                outln!(
                    "{status:<7} {:<32} a_w {:.4} m/s²  tyre load RMS {:.4}",
                    r.case,
                    num(Metric::AccelWkRms),
                    num(Metric::TyreLoadRms)
                );
                if let Some(w) = &m.warning {
                    outln!("        {w}");
                }
            }
            (None, None) => outln!("ok      {}", r.case),
        }
    }
}
