//! The command line: the clap arguments of every command and everything that prints. Each
//! command's module parses nothing itself beyond its arguments and calls the library modules,
//! which return values and never print.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` for the command line's stdout: never panics on a closed stdout
/// ([`out::write`]).
macro_rules! outln {
    () => {
        $crate::cli::out::write(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::cli::out::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` for the command line's stdout: never panics on a closed stdout
/// ([`out::write`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::out::write(format_args!($($arg)*))
    };
}

pub mod batch;
pub mod check;
pub mod common;
pub mod fit;
pub mod fmu;
pub mod fv;
pub mod out;
pub mod paper;
pub mod recover;
pub mod response;
pub mod rig;
pub mod run;
pub mod schema;
pub mod signals;
pub mod tune;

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
    Rig(rig::RigArgs),
    /// Simulate a scenario file and print its metrics
    Run(run::RunArgs),
    /// The CVP test of dampers: peak force against peak velocity of sine strokes, as a
    /// damper dyno measures it, with the loops (any damper model)
    Fv(fv::FvArgs),
    /// Pack a damper file (any model) as an FMI 2.0 Co-Simulation FMU for Simulink, Modelica
    /// tools, Adams or fmpy
    Fmu(fmu::FmuArgs),
    /// The frequency response of a scenario's quarter car: a stepped sine on a sinusoidal
    /// road at several amplitudes, gains and phases against frequency
    Response(response::ResponseArgs),
    /// Print the JSON Schema of the scenario format (or of a fit or study file: `qcar schema
    /// fit`, `qcar schema tune`)
    Schema {
        /// Which format
        #[arg(value_enum, default_value_t = schema::Format::Scenario)]
        format: schema::Format,
    },
    /// Validate scenario files without running them
    Check {
        /// Scenario files
        #[arg(required = true)]
        files: Vec<std::path::PathBuf>,
    },
    /// Run a batch of scenario variants in parallel and compare them
    Batch(batch::BatchArgs),
    /// Join the shard results of a batch (`qcar batch --shard`) into one set of outputs
    Merge(batch::MergeArgs),
    /// Reproduce Figs. 2a, 2b, 3, 4a, 4b of the paper and check its claims
    Paper(paper::PaperArgs),
    /// Identify the twin-tube's parameters from damper dyno data (bounded least squares on
    /// the simulated rig)
    Fit(fit::FitArgs),
    /// Design the damper for a car and its roads: multi-objective optimisation (NSGA-II) of
    /// the twin-tube's parameters over road scenarios and the EUSAMA rig
    Tune(tune::TuneArgs),
    /// Rewrite the MCAP log a killed run left (`NAME.mcap.partial`) as a valid, indexed MCAP
    /// file, up to its last complete chunk
    Recover(recover::RecoverArgs),
}

/// The `qcar` binary: parses the command line, installs the signal handler, runs the
/// command and reports its error. A command stopped by a signal exits with 128 + the
/// signal's number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP) after finishing its
/// outputs; any other failure exits with 1.
pub fn main() -> ExitCode {
    // a negative number is an option's value (`--dp-t -1` reaches its check and is refused
    // there naming what is allowed, not taken for an unknown flag)
    let command = <Cli as clap::CommandFactory>::command()
        .mut_subcommands(|c| c.allow_negative_numbers(true));
    let cli = match <Cli as clap::FromArgMatches>::from_arg_matches(&command.get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    install_interrupt_handler();
    // what every command is handed: the process's flag, raised by a signal, and a new
    // record of the files it reads
    let env = qcar_core::Env::with_cancel(signals::cancel());
    let result = run(&env, &cli.command);
    out::flush();
    if let Err(e) = &result {
        out::error_line(format_args!("error: {e:#}"));
    }
    match (signals::signal(), result) {
        (Some(signo), _) => ExitCode::from(u8::try_from(128 + signo).unwrap_or(1)),
        (None, Ok(())) if !signals::interrupted() && !out::failed() => ExitCode::SUCCESS,
        _ => ExitCode::FAILURE,
    }
}

/// Runs a command with the environment `env`.
fn run(env: &qcar_core::Env, command: &Command) -> anyhow::Result<()> {
    match command {
        Command::Rig(args) => rig::run(env, args),
        Command::Paper(args) => paper::run(env, args),
        Command::Run(args) => run::run(env, args),
        Command::Fv(args) => fv::run(env, args),
        Command::Fmu(args) => fmu::run(env, args),
        Command::Response(args) => response::run(env, args),
        Command::Check { files } => check::check(env, files),
        Command::Schema { format } => schema::run(*format),
        Command::Fit(args) => fit::run(env, args),
        Command::Tune(args) => tune::run(env, args),
        Command::Batch(args) => batch::run(env, args),
        Command::Merge(args) => batch::merge(env, args),
        Command::Recover(args) => recover::run(env, args),
    }
}

/// Installs the signal handler of the command line: the first SIGINT (Ctrl-C), SIGTERM
/// (`kill`, Slurm's time limit, a pod's deletion) or SIGHUP (the terminal closed) raises the
/// process's flag ([`signals`]), so that running computations stop within one
/// integration step and every command finishes its outputs (marked interrupted); a second
/// signal exits at once with 128 + its number, without finishing them. The signals are
/// received on a thread of their own (`signal-hook`'s iterator), so the handler does no work
/// in signal context. A signal that was ignored when qcar started (`nohup` ignores SIGHUP, a
/// script's background job SIGINT) stays ignored.
pub fn install_interrupt_handler() {
    // a file-size limit (`ulimit -f`) must be a write error the outputs report (EFBIG, the
    // metrics kept), not SIGXFSZ's default action, which kills the process mid-write
    let caught = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    if let Err(e) = signal_hook::flag::register(signal_hook::consts::SIGXFSZ, caught) {
        eprintln!("warning: cannot catch SIGXFSZ ({e}); a file-size limit will kill the run");
    }
    let ignored = ignored_signals();
    let numbers: Vec<i32> = signals::SIGNALS
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| !ignored.contains(n))
        .collect();
    let mut signals = match signal_hook::iterator::Signals::new(numbers) {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "warning: cannot install the signal handler ({e}); Ctrl-C and SIGTERM will \
                 kill the run without finishing its outputs"
            );
            return;
        }
    };
    let spawned = std::thread::Builder::new()
        .name("qcar-signals".into())
        .spawn(move || {
            for signo in signals.forever() {
                let name = signals::signal_name(signo);
                if signals::interrupt_by(signo) {
                    eprintln!("second signal ({name}): exiting without finishing the outputs");
                    std::process::exit(128 + signo);
                }
                eprintln!(
                    "{name}: finishing the outputs (send it again, or press Ctrl-C again, to \
                     exit at once)"
                );
            }
        });
    if let Err(e) = spawned {
        eprintln!("warning: cannot start the signal thread ({e}); signals will kill the run");
    }
}

/// The signals the process inherited as ignored, from Linux's `/proc/self/status` (`SigIgn`,
/// a hexadecimal mask with bit `n − 1` for signal `n`); none where that cannot be read.
fn ignored_signals() -> Vec<i32> {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let mask = status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .unwrap_or(0);
    (1..=64).filter(|n| mask & (1u64 << (n - 1)) != 0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use damper::Method;
    use qcar_log::mcap::Compression;

    fn parse(args: &[&str]) -> Result<Command, clap::Error> {
        Cli::try_parse_from(std::iter::once("qcar").chain(args.iter().copied())).map(|c| c.command)
    }

    fn method(args: &[&str]) -> Result<Method, clap::Error> {
        let base = ["rig", "--amplitude", "0.05", "--frequency", "2"];
        match parse(&[&base[..], args].concat())? {
            Command::Rig(a) => Ok(a.method),
            other => panic!("not rig: {other:?}"),
        }
    }

    fn compression(args: &[&str]) -> Result<Compression, clap::Error> {
        match parse(&[&["run", "s.json"][..], args].concat())? {
            Command::Run(a) => Ok(a.mcap_compression),
            other => panic!("not run: {other:?}"),
        }
    }

    #[test]
    fn method_takes_the_model_s_names_and_lists_them() {
        assert_eq!(method(&[]).unwrap(), Method::default());
        for m in Method::ALL {
            assert_eq!(method(&["--method", m.cli_name()]).unwrap(), m);
            assert_eq!(method(&["--method", m.name()]).unwrap(), m);
        }
        let e = method(&["--method", "rodas"]).unwrap_err().to_string();
        assert!(
            e.contains(
                "[possible values: rodas4p2, rodas4, rodas5p, bdf, esdirk34, tr-bdf2, tsit45]"
            ),
            "{e}"
        );
    }

    #[test]
    fn compression_takes_the_sink_s_names_and_lists_them() {
        assert_eq!(compression(&[]).unwrap(), Compression::default());
        for c in Compression::ALL {
            assert_eq!(compression(&["--mcap-compression", c.name()]).unwrap(), c);
        }
        let e = compression(&["--mcap-compression", "gzip"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[possible values: none, zstd, lz4]"), "{e}");
    }
}
