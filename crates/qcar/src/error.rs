//! The one error type of the `qcar` crate's library modules: which file, which field or
//! option, which value, why.
//!
//! The other crates' errors and this crate's typed ones ([`FolderError`], [`MergeError`],
//! [`ShardError`], …) are variants of their own, with their messages unchanged. This crate's
//! checks of study, batch and command-line inputs are [`Error::Refused`] (the whole message:
//! the field or option, the value, what is allowed), placed with [`Error::At`],
//! [`Error::InvalidFile`], [`Error::Case`] and [`Error::Arg`]; a file or folder the
//! operating system refused is [`Error::Io`].
//!
//! As in `qcar-core`, a cause is a field of its variant (`cause`) printed in the message,
//! never also its [`source`](std::error::Error::source): an error chain (`{:#}` in the
//! binary's `error:` line) prints each cause once. Only the binary's command line
//! (`src/cli/`, not part of this library) turns these into `anyhow` errors.

use std::io;
use std::path::PathBuf;

use qcar_core::error::chain;

use crate::batch::invalid_case::InvalidCase;
use crate::batch::merge_error::MergeError;
use crate::batch::shard::ShardError;
use crate::outputs::CurveError;
use crate::run_folder::{FolderError, RunError};
use crate::series_csv::SeriesCsvError;
use crate::tune::measure_error::MeasureError;
use crate::tune::nsga2::Nsga2Error;

/// The result of a `qcar` library call.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a `qcar` library call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The core's error: a scenario or damper file, a run, its metrics or a file it writes.
    #[error(transparent)]
    Core(#[from] qcar_core::Error),
    /// A run into a folder ([`crate::run_folder::run_into`]).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run folder's outputs.
    #[error(transparent)]
    Folder(#[from] FolderError),
    /// Shard results that cannot be merged.
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// A `--shard` that is not one of the batch's shards.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// A batch case whose scenario is invalid.
    #[error(transparent)]
    InvalidCase(#[from] InvalidCase),
    /// The EUSAMA curve's table or figure.
    #[error(transparent)]
    Curve(#[from] CurveError),
    /// A CSV time series.
    #[error(transparent)]
    SeriesCsv(#[from] SeriesCsvError),
    /// A figure.
    #[error(transparent)]
    Plot(#[from] qcar_plot::PlotError),
    /// An MCAP log.
    #[error(transparent)]
    Log(#[from] qcar_log::Error),
    /// The optimiser of a study refused a setting, a point or a result.
    #[error(transparent)]
    Optimiser(#[from] Nsga2Error),
    /// A candidate's evaluation in a study.
    #[error(transparent)]
    Measure(#[from] MeasureError),
    /// A fit's spec, data or fit.
    #[error(transparent)]
    Fit(#[from] qcar_fit::Error),
    /// A model's invalid value.
    #[error(transparent)]
    Invalid(#[from] damper::InvalidValue),
    /// A simulation that failed.
    #[error(transparent)]
    Sim(#[from] damper::SimError),
    /// JSON that could not be read or written, as serde_json reports it.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A CSV table that could not be written, as the `csv` crate reports it.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// An input this crate refuses (a study's, a batch's or a command's field or option):
    /// the whole message, with what is wrong and what is allowed.
    #[error("{0}")]
    Refused(String),
    /// An error at a field of a document: `field` is its path (`variables[2].min`).
    #[error("at `{field}`: {}", chain(cause))]
    At {
        /// The field path.
        field: String,
        /// What is wrong there.
        cause: Box<Error>,
    },
    /// An input file whose content is refused (`what` names it: `study file`).
    #[error("invalid {what} {}: {}", path.display(), chain(cause))]
    InvalidFile {
        /// What the file is, e.g. `study file`.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// What is wrong in it.
        cause: Box<Error>,
    },
    /// A file that is not what it is given as (`what`: `a qcar tune checkpoint`).
    #[error("{} is not {what}: {}", path.display(), chain(cause))]
    NotA {
        /// The file.
        path: PathBuf,
        /// What it should be, e.g. `a qcar tune checkpoint`.
        what: &'static str,
        /// Why it is not.
        cause: Box<Error>,
    },
    /// A file whose text is not JSON.
    #[error("{} is not valid JSON: {}", path.display(), chain(cause))]
    NotJson {
        /// The file.
        path: PathBuf,
        /// The JSON error.
        cause: Box<Error>,
    },
    /// A case's value that cannot be set at its field path in the base scenario.
    #[error("cannot set `{path}`: {}", chain(cause))]
    CannotSet {
        /// The field path.
        path: String,
        /// Why not.
        cause: Box<Error>,
    },
    /// A batch's output folder that cannot be created or written, checked before any case
    /// runs.
    #[error(
        "cannot {check} output folder {} (checked before running any case): {}",
        path.display(),
        chain(cause)
    )]
    OutputFolder {
        /// What failed: `create` or `write into`.
        check: &'static str,
        /// The folder.
        path: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// A batch's outputs that could not be written, and where its results were saved
    /// instead (or why they could not be).
    #[error("{}: {}", kept_text(*cases, *ran, saved, how), chain(cause))]
    OutputsNotWritten {
        /// The batch's cases.
        cases: usize,
        /// The cases that ran.
        ran: usize,
        /// The file the results were saved in, or the file and why not.
        saved: std::result::Result<PathBuf, (PathBuf, Box<Error>)>,
        /// How to use the saved file.
        how: &'static str,
        /// Why the outputs could not be written.
        cause: Box<Error>,
    },
    /// A file (a figure, a table) that could not be written.
    #[error("cannot write {}: {}", path.display(), chain(cause))]
    WriteFile {
        /// The file.
        path: PathBuf,
        /// Why not.
        cause: Box<Error>,
    },
    /// A batch case not run: the batch was interrupted before it started.
    #[error("not run: the batch was interrupted by {by}")]
    NotRun {
        /// What interrupted ([`damper::Cancel::cause`]).
        by: String,
    },
    /// A batch case stopped by an interruption: not a result.
    #[error("interrupted by {by} at t = {t_s:.3} s of {duration_s} s (not a result)")]
    CaseInterrupted {
        /// What interrupted ([`damper::Cancel::cause`]).
        by: String,
        /// The simulated time reached [s].
        t_s: f64,
        /// The scenario's duration [s].
        duration_s: f64,
    },
    /// A study's scenario that does not run with the base damper.
    #[error(
        "at `{at}` (`{run}`{}, with the base damper): {}",
        load_text(load),
        chain(cause)
    )]
    WithBase {
        /// The scenario's field path (`scenarios[1]`).
        at: String,
        /// The run's label.
        run: String,
        /// The load case: its name and payload [kg].
        load: Option<(String, f64)>,
        /// Why it does not run.
        cause: Box<Error>,
    },
    /// A run of a study's release check (a road run at another speed) that does not run
    /// with the base damper.
    #[error(
        "at `release.speed_factors[{index}]`: run `{run}` at {factor} × its speed (the release \
         check, with the base damper): {}",
        chain(cause)
    )]
    ReleaseRun {
        /// The speed factor's index.
        index: usize,
        /// The run's label.
        run: String,
        /// The speed factor.
        factor: f64,
        /// Why it does not run.
        cause: Box<Error>,
    },
    /// An output of a study that is one of its inputs.
    #[error("cannot write {}: choose another --out: {}", path.display(), chain(cause))]
    OutputIsInput {
        /// The output.
        path: PathBuf,
        /// The refusal, naming the input.
        cause: io::Error,
    },
    /// `qcar tune --tell` given a folder or file without merged results.
    #[error(
        "--tell: no merged results (`qcar merge {}` joins the shards into results.json): {}",
        results.display(),
        chain(cause)
    )]
    NoMergedResults {
        /// The folder or file given.
        results: PathBuf,
        /// Why the results could not be read.
        cause: Box<Error>,
    },
    /// A generation of a study whose results the optimiser refuses.
    #[error("generation {generation}: {}", chain(cause))]
    Generation {
        /// The generation.
        generation: u64,
        /// The optimiser's refusal.
        cause: Box<Error>,
    },
    /// An error of one case of a batch (its label or name).
    #[error("case `{case}`: {}", chain(cause))]
    Case {
        /// The case's label or name.
        case: String,
        /// What failed.
        cause: Box<Error>,
    },
    /// An error of one case of the paper's figures (its label, e.g. `Fig. 2a A=0.02 m`).
    #[error("case {case}: {}", chain(cause))]
    PaperCase {
        /// The case's label.
        case: String,
        /// What failed.
        cause: Box<Error>,
    },
    /// An error about a command-line argument: `arg` is the option with its value
    /// (`--tell results.json`).
    #[error("{arg}: {}", chain(cause))]
    Arg {
        /// The option and its value.
        arg: String,
        /// What is wrong.
        cause: Box<Error>,
    },
    /// A file or folder the operating system refused: `cannot {action} {path}: {cause}`.
    #[error("cannot {action} {}: {}", path.display(), chain(cause))]
    Io {
        /// What was done, e.g. `create the folder`, `write`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// An FMU's zip file could not be written.
    #[error("cannot write {}: {cause}", path.display())]
    Zip {
        /// The FMU file.
        path: PathBuf,
        /// The zip writer's error.
        cause: zip::result::ZipError,
    },
    /// The operating system's error as it is, its message the whole message (a refused
    /// output that names the file itself; with [`Error::Arg`], the option that names it).
    #[error("{}", chain(.0))]
    System(io::Error),
    /// A simulation that was interrupted (the reason its metrics give), where a finished one
    /// is needed.
    #[error("interrupted: {0}")]
    RunInterrupted(String),
    /// A simulation that panicked (a bug in a model): the panic's message.
    #[error("the simulation panicked: {0}")]
    Panicked(String),
}

impl Error {
    /// A refused input's message ([`Error::Refused`]).
    pub fn refused(text: impl Into<String>) -> Self {
        Self::Refused(text.into())
    }

    /// This error at the field `field` of a document ([`Error::At`]).
    pub fn at(self, field: impl Into<String>) -> Self {
        Self::At {
            field: field.into(),
            cause: Box::new(self),
        }
    }

    /// This error as the content of the file `path` ([`Error::InvalidFile`]); a stopped
    /// computation ([`Error::is_interrupted`]) is returned as it is, not as an invalid file
    /// (as [`qcar_core::Error::in_file`] does).
    pub fn in_file(self, what: &'static str, path: impl Into<PathBuf>) -> Self {
        if self.is_interrupted() {
            return self;
        }
        Self::InvalidFile {
            what,
            path: path.into(),
            cause: Box::new(self),
        }
    }

    /// This error as the reason `path` is not `what` ([`Error::NotA`]).
    pub fn not_a(self, what: &'static str, path: impl Into<PathBuf>) -> Self {
        Self::NotA {
            path: path.into(),
            what,
            cause: Box::new(self),
        }
    }

    /// This error in the batch case `case` ([`Error::Case`]).
    pub fn in_case(self, case: impl Into<String>) -> Self {
        Self::Case {
            case: case.into(),
            cause: Box::new(self),
        }
    }

    /// This error about the command-line argument `arg` ([`Error::Arg`]).
    pub fn for_arg(self, arg: impl Into<String>) -> Self {
        Self::Arg {
            arg: arg.into(),
            cause: Box::new(self),
        }
    }

    /// The operating system's `cause` for `action` on `path` ([`Error::Io`]).
    pub fn io(action: &'static str, path: impl Into<PathBuf>, cause: io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            cause,
        }
    }

    /// The error this one wraps as its cause (the variants that place an error: at a field,
    /// in a file, a case, a run), if any.
    pub fn cause(&self) -> Option<&Error> {
        match self {
            Self::At { cause, .. }
            | Self::InvalidFile { cause, .. }
            | Self::NotA { cause, .. }
            | Self::NotJson { cause, .. }
            | Self::CannotSet { cause, .. }
            | Self::Case { cause, .. }
            | Self::PaperCase { cause, .. }
            | Self::Arg { cause, .. }
            | Self::WithBase { cause, .. }
            | Self::ReleaseRun { cause, .. }
            | Self::NoMergedResults { cause, .. }
            | Self::Generation { cause, .. }
            | Self::WriteFile { cause, .. }
            | Self::OutputsNotWritten { cause, .. } => Some(cause),
            _ => None,
        }
    }

    /// The core's error, when this is one or wraps one as its cause, at any depth.
    pub fn core(&self) -> Option<&qcar_core::Error> {
        match self {
            Self::Core(e) => Some(e),
            other => other.cause().and_then(Error::core),
        }
    }

    /// Whether this is, or wraps, a computation stopped by its cancellation flag
    /// ([`qcar_core::Error::Interrupted`]), not a failed one.
    pub fn is_interrupted(&self) -> bool {
        self.core().is_some_and(qcar_core::Error::is_interrupted)
    }
}

/// ` at load case `laden` (80 kg)` for a load case, nothing without one.
fn load_text(load: &Option<(String, f64)>) -> String {
    load.as_ref()
        .map(|(name, kg)| format!(" at load case `{name}` ({kg} kg)"))
        .unwrap_or_default()
}

/// The first part of [`Error::OutputsNotWritten`]'s message.
fn kept_text(
    cases: usize,
    ran: usize,
    saved: &std::result::Result<PathBuf, (PathBuf, Box<Error>)>,
    how: &str,
) -> String {
    match saved {
        Ok(path) => format!(
            "cannot write the batch outputs; the results of its {cases} cases ({ran} ran) are \
             saved in {} ({how})",
            path.display()
        ),
        Err((path, e2)) => format!(
            "cannot write the batch outputs, and the results of its {cases} cases ({ran} ran) \
             could not be saved in {} either ({})",
            path.display(),
            chain(&**e2)
        ),
    }
}

/// Places an error: `.at(field)`, `.in_file(what, path)`, … on a `Result` whose error
/// becomes an [`Error`].
pub trait Place<T> {
    /// The error at the field `field` ([`Error::At`]).
    fn at(self, field: impl FnOnce() -> String) -> Result<T>;
    /// The error as the content of `path` ([`Error::InvalidFile`]).
    fn in_file(self, what: &'static str, path: impl Into<PathBuf>) -> Result<T>;
    /// The error in the batch case `case` ([`Error::Case`]).
    fn in_case(self, case: impl FnOnce() -> String) -> Result<T>;
    /// The error about the command-line argument `arg` ([`Error::Arg`]).
    fn for_arg(self, arg: impl FnOnce() -> String) -> Result<T>;
    /// The error as the reason `path` is not `what` ([`Error::NotA`]).
    fn not_a(self, what: &'static str, path: impl Into<PathBuf>) -> Result<T>;
}

impl<T, E: Into<Error>> Place<T> for std::result::Result<T, E> {
    fn at(self, field: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| e.into().at(field()))
    }
    fn in_file(self, what: &'static str, path: impl Into<PathBuf>) -> Result<T> {
        self.map_err(|e| e.into().in_file(what, path))
    }
    fn in_case(self, case: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| e.into().in_case(case()))
    }
    fn for_arg(self, arg: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| e.into().for_arg(arg()))
    }
    fn not_a(self, what: &'static str, path: impl Into<PathBuf>) -> Result<T> {
        self.map_err(|e| e.into().not_a(what, path))
    }
}

/// Returns early with an [`Error::Refused`] of the formatted message (this crate's
/// `bail!`).
macro_rules! refuse {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::refused(format!($($arg)*)).into())
    };
}
pub(crate) use refuse;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as StdError;

    #[test]
    fn causes_are_in_the_message_once() {
        let e = Error::refused("1: allowed is 2")
            .at("variables[0].min")
            .in_file("study file", "s.json");
        let text = "invalid study file s.json: at `variables[0].min`: 1: allowed is 2";
        assert_eq!(e.to_string(), text);
        assert!(e.source().is_none());
        assert_eq!(chain(&e).to_string(), text);
        assert!(matches!(&e, Error::InvalidFile { cause, .. }
            if matches!(&**cause, Error::At { cause, .. } if matches!(&**cause, Error::Refused(_)))));
    }

    #[test]
    fn the_core_error_is_found_inside_its_places() {
        let cancel = damper::Cancel::new();
        cancel.cancel();
        let e = Error::from(qcar_core::Error::interrupted(&cancel, "while checking")).in_case("a");
        assert!(e.core().is_some_and(qcar_core::Error::is_interrupted));
        assert!(e.is_interrupted(), "an interruption in a case is one");
        // a stopped computation is not an invalid file
        assert!(matches!(
            e.in_file("study file", "s.json"),
            Error::Case { .. }
        ));
        let io = Error::io("write", "x.csv", io::Error::other("disk full"));
        assert_eq!(io.to_string(), "cannot write x.csv: disk full");
        assert!(io.core().is_none());
    }
}
