//! The one error type of `qcar-fit`: the fit file's field that is refused, the data file and
//! line, the simulation of a data set that failed; the core's and the plots' errors as
//! [`Error::Core`] and [`Error::Plot`] (a stopped fit is the core's
//! [`qcar_core::Error::Interrupted`]).
//!
//! As in [`qcar_core::Error`], each message holds its causes and no cause is also a
//! `source`: an error chain prints it once.

use std::io;
use std::path::PathBuf;

use damper::{InvalidValue, SimError};
use qcar_core::error::chain;

/// The result of a `qcar-fit` call.
pub type Result<T> = std::result::Result<T, Error>;

/// Why a fit could not be read, run or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An error of the core: a file that cannot be read or written, JSON, a damper file, a
    /// CSV line, an interruption.
    #[error(transparent)]
    Core(#[from] qcar_core::Error),
    /// A plot that cannot be drawn or written.
    #[error(transparent)]
    Plot(#[from] qcar_plot::PlotError),
    /// A damper parameter outside what is allowed.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
    /// A rig simulation that failed (of synthetic data).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The fit file is refused.
    #[error("invalid fit file {}: {}", path.display(), chain(cause))]
    InvalidFile {
        /// The fit file.
        path: PathBuf,
        /// What is wrong in it.
        cause: Box<Error>,
    },
    /// A field of the fit file that is refused.
    #[error("at `{field}`: {message}")]
    Field {
        /// Its path, e.g. `free[0].min`, `solver.rtol`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A data set of the fit file that cannot be read or used.
    #[error("at `{field}` ({name}): {}", chain(cause))]
    DataSet {
        /// The data set's place in the fit file, `runs[2]` or `peak_tables[0]`.
        field: String,
        /// Its name.
        name: String,
        /// What is wrong.
        cause: Box<Error>,
    },
    /// The content of a data file that is refused: the file, the line (of the row the error
    /// is about) and what is wrong.
    #[error("{}{}: {message}", file.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Data {
        /// The data file.
        file: PathBuf,
        /// The 1-based line of the offending row.
        line: Option<u64>,
        /// What is wrong.
        message: String,
    },
    /// A sine run whose stroke's sine cannot be fitted.
    #[error("{}: {}", file.display(), chain(cause))]
    DataStroke {
        /// The data file.
        file: PathBuf,
        /// Why the sine fit failed ([`Error::SineFit`]).
        cause: Box<Error>,
    },
    /// A replayed run whose stroke is not a valid stroke table.
    #[error("{}: the stroke: {cause}", file.display())]
    StrokeTable {
        /// The data file.
        file: PathBuf,
        /// Why the stroke was refused (a `SimError::Table*` variant).
        cause: SimError,
    },
    /// The sine fit of a stroke failed.
    #[error("{0}")]
    SineFit(&'static str),
    /// The simulation of a data set failed.
    #[error("simulating `{set}`: {cause}")]
    Simulation {
        /// The data set's name.
        set: String,
        /// The simulation's error.
        cause: SimError,
    },
    /// The starting damper is not a valid damper.
    #[error("the starting damper: {}", chain(cause))]
    StartingDamper {
        /// Why.
        cause: Box<Error>,
    },
    /// A starting value outside its parameter's bounds.
    #[error(
        "the starting damper's `{name}` = {value} is outside its bounds [{min}, {max}]: widen \
         them or change the start"
    )]
    StartOutsideBounds {
        /// The parameter.
        name: String,
        /// Its starting value.
        value: f64,
        /// Its lower bound.
        min: f64,
        /// Its upper bound.
        max: f64,
    },
    /// `--holdout` names no data set of the fit file.
    #[error(
        "--holdout {name}: no data set of that name; the fit file has: {}",
        available.join(", ")
    )]
    Holdout {
        /// The name given.
        name: String,
        /// The data sets of the fit file.
        available: Vec<String>,
    },
    /// No start of the solver reached a finite cost.
    #[error("every start failed; the first: {first}")]
    EveryStartFailed {
        /// The first start's error.
        first: String,
    },
    /// The output folder could not be created.
    #[error("cannot create the output folder {}: {}", path.display(), chain(cause))]
    CreateFolder {
        /// The folder.
        path: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// A check of the fit file or the data that is a sentence (no data, too few residuals,
    /// nothing left to fit).
    #[error("{0}")]
    Message(String),
}

impl Error {
    /// The error of `field` of the fit file ([`Error::Field`]).
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Field {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The error of data file `file` (at `line`, if about one row) ([`Error::Data`]).
    pub fn data(file: impl Into<PathBuf>, line: Option<u64>, message: impl Into<String>) -> Self {
        Self::Data {
            file: file.into(),
            line,
            message: message.into(),
        }
    }
}
