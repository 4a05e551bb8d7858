//! `qcar recover FILE.mcap.partial [-o OUT]`: rewrites the MCAP log a killed run left as a
//! valid, indexed MCAP file up to its last complete chunk, and says what it kept.

use std::path::PathBuf;

use anyhow::Result;

use qcar_log::partial;

/// Arguments of `qcar recover`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecoverArgs {
    /// The partial log (`NAME.mcap.partial`, or `NAME.crashed-N.mcap.partial`)
    pub file: PathBuf,
    /// The recovered MCAP file (default: the input without `.partial`, `NAME.mcap`); never
    /// overwritten
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
}

/// Runs `qcar recover`.
pub fn run(env: &qcar_core::Env, args: &RecoverArgs) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| partial::default_output(&args.file));
    let r = partial::recover(&env.files, &args.file, &output)?;
    match r.span_ns {
        Some((first, last)) => outln!(
            "recovered {} messages, log time {:.3} s … {:.3} s ({:.3} s of simulated time)",
            r.messages,
            first as f64 * 1e-9,
            last as f64 * 1e-9,
            (last - first) as f64 * 1e-9
        ),
        None if r.damaged.is_none() => {
            outln!("recovered no messages: the run was killed before its first chunk")
        }
        None => outln!("recovered no messages"),
    }
    if let Some(why) = &r.damaged {
        crate::cli::out::error_line(format_args!(
            "warning: {} is damaged ({why}): reading stopped there, so nothing after the last \
             message above was recovered",
            args.file.display()
        ));
    } else if r.dropped_bytes > 0 {
        outln!(
            "dropped the last {} bytes ({})",
            r.dropped_bytes,
            r.tail.describe()
        );
    }
    if r.noted {
        outln!(
            "its /log ends in an entry that says the run was killed, where both viewers show it"
        );
    }
    outln!("mcap:    {}", r.output.display());
    Ok(())
}
