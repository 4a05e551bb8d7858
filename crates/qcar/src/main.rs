//! `qcar`: quarter-car suspension simulator with a physics-based twin-tube damper.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Quarter-car suspension simulator with a physics-based twin-tube hydraulic damper
/// (Ferdek & Łuczko 2012). SI units everywhere; pressures absolute; stroke and force
/// positive in rebound (extension).
#[derive(Debug, Parser)]
#[command(name = "qcar", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the twin-tube damper on a test rig (sine stroke or a measured stroke file)
    Rig(qcar::rig_cmd::RigArgs),
    /// Simulate a scenario file and print its metrics
    Run(qcar::run_cmd::RunArgs),
    /// Print the JSON Schema of the scenario format
    Schema,
    /// Validate scenario files without running them
    Check {
        /// Scenario files
        #[arg(required = true)]
        files: Vec<std::path::PathBuf>,
    },
    /// Run a batch of scenario variants in parallel and compare them
    Batch(qcar::batch::BatchArgs),
    /// Join the shard results of a batch (`qcar batch --shard`) into one set of outputs
    Merge(qcar::batch::MergeArgs),
    /// Reproduce Figs. 2a, 2b, 3, 4a, 4b of the paper and check its claims
    Paper(qcar::paper::PaperArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    qcar::run_cmd::install_interrupt_handler();
    let result = match &cli.command {
        Command::Rig(args) => qcar::rig_cmd::run(args),
        Command::Paper(args) => qcar::paper::run(args),
        Command::Run(args) => qcar::run_cmd::run(args),
        Command::Check { files } => qcar::run_cmd::check(files),
        Command::Schema => serde_json::to_string_pretty(&qcar::schema::scenario_schema())
            .map(|s| println!("{s}"))
            .map_err(Into::into),
        Command::Batch(args) => qcar::batch::run(args),
        Command::Merge(args) => qcar::batch::merge(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
