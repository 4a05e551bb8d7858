//! The one error type of `qcar-core`: which file, which line or field, which value, why.
//!
//! Every variant's message is the whole message, its causes included — *invalid scenario file
//! s.json: at `damper.path`: cannot read damper file d.json: No such file or directory (os
//! error 2)* is an [`Error::InvalidFile`] holding an [`Error::At`] holding an [`Error::Read`].
//! A cause is a field of its variant (`cause`), never also its
//! [`source`](std::error::Error::source), so that an error chain (`{:#}` in the binary's
//! `error:` line) prints it once. The model crates' errors are variants of their own
//! ([`Error::Invalid`], [`Error::Sim`]) with their messages unchanged.

use std::io;
use std::path::PathBuf;

use damper::{Cancel, InvalidValue, SimError};

/// The result of a `qcar-core` call.
pub type Result<T> = std::result::Result<T, Error>;

/// The message of a JSON file that starts with a UTF-8 byte-order mark.
pub const BOM_MESSAGE: &str = "the file starts with a UTF-8 byte-order mark (BOM), which JSON \
     does not allow (RFC 8259, section 8.1): save it as UTF-8 without BOM";

/// Why a `qcar-core` call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file could not be opened or read (`what` names it: `scenario file`).
    #[error("cannot read {what} {}: {}", path.display(), chain(cause))]
    Read {
        /// What the file is, e.g. `scenario file`.
        what: String,
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        cause: io::Error,
    },
    /// An input file could not be read as UTF-8 text.
    #[error("cannot read {what} {} (as UTF-8 text): {}", path.display(), chain(cause))]
    ReadText {
        /// What the file is.
        what: String,
        /// The file.
        path: PathBuf,
        /// The read error (invalid UTF-8 is an `InvalidData` error).
        cause: io::Error,
    },
    /// An input is a directory, device, FIFO or socket.
    #[error(
        "cannot read {what} {}: not a regular file (a directory, device, FIFO or socket); \
         give a file",
        path.display()
    )]
    NotRegularFile {
        /// What the file is.
        what: String,
        /// The path given.
        path: PathBuf,
    },
    /// An input file is larger than its format allows.
    #[error(
        "cannot read {what} {}: it is {bytes} bytes, allowed are at most {max_bytes} bytes",
        path.display()
    )]
    TooLarge {
        /// What the file is.
        what: String,
        /// The file.
        path: PathBuf,
        /// Its size [bytes].
        bytes: u64,
        /// The largest size allowed [bytes].
        max_bytes: u64,
    },
    /// An input file grew beyond its limit while it was read.
    #[error(
        "cannot read {what} {}: it grew beyond {max_bytes} bytes while being read",
        path.display()
    )]
    GrewWhileRead {
        /// What the file is.
        what: String,
        /// The file.
        path: PathBuf,
        /// The largest size allowed [bytes].
        max_bytes: u64,
    },
    /// An input file was read but its content is refused.
    #[error("invalid {what} {}: {}", path.display(), chain(cause))]
    InvalidFile {
        /// What the file is, e.g. `scenario file`, `stroke file`.
        what: String,
        /// The file.
        path: PathBuf,
        /// What is wrong in it.
        cause: Box<Error>,
    },
    /// JSON text that starts with a UTF-8 byte-order mark
    /// ([`BOM_MESSAGE`]).
    #[error("{}", BOM_MESSAGE)]
    JsonBom,
    /// A JSON syntax error (with its line and column), a duplicate key, or a value of the
    /// wrong type, as serde_json reports it.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// Text that should be JSON is not.
    #[error("not valid JSON: {}", chain(cause))]
    NotJson {
        /// The JSON error.
        cause: Box<Error>,
    },
    /// A file that should hold JSON does not.
    #[error("{what} {} is not valid JSON: {}", path.display(), chain(cause))]
    FileNotJson {
        /// What the file is, e.g. `damper file`.
        what: String,
        /// The file.
        path: PathBuf,
        /// The JSON error.
        cause: Box<Error>,
    },
    /// An error at a field of a document: `field` is its path (`road.sections[2].height_m`).
    #[error("at `{field}`: {}", chain(cause))]
    At {
        /// The field path.
        field: String,
        /// What is wrong there.
        cause: Box<Error>,
    },
    /// An error in a damper file that names its `model`.
    #[error("damper file {}: {}", path.display(), chain(cause))]
    DamperFile {
        /// The damper file.
        path: PathBuf,
        /// What is wrong in it.
        cause: Box<Error>,
    },
    /// A damper file that names another damper file.
    #[error("damper file {}: a damper file cannot point to another file", path.display())]
    NestedDamperFile {
        /// The damper file.
        path: PathBuf,
    },
    /// A damper file that does not hold a JSON object.
    #[error(
        "damper file {} must hold a JSON object of canonical parameter names, found {found}",
        path.display()
    )]
    DamperFileNotObject {
        /// The damper file.
        path: PathBuf,
        /// What it holds instead (the JSON kind, e.g. `a list`).
        found: &'static str,
    },
    /// Damper parameters from `--set` overrides alone that are refused.
    #[error("invalid --set overrides: {}", chain(cause))]
    InvalidSets {
        /// What is wrong.
        cause: Box<Error>,
    },
    /// A `--set NAME=VALUE` that cannot be applied.
    #[error("--set {set:?}: {problem}")]
    Set {
        /// The override as given.
        set: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Text that is not a field path (`vehicle.bump_stop.clearance_m`).
    #[error(
        "`{path}` is not a field path: give keys separated by dots with optional list \
         indices, e.g. `vehicle.bump_stop.clearance_m` or `road.sections[2].height_m`"
    )]
    NotFieldPath {
        /// The text given.
        path: String,
    },
    /// A field path that steps into a value that is not an object.
    #[error("`{at}` is {kind}, not an object with a field `{key}`")]
    PathNotObject {
        /// The path walked so far (`the scenario` at the top).
        at: String,
        /// What the value there is (the JSON kind, e.g. `a number`).
        kind: &'static str,
        /// The key the path asks for.
        key: String,
    },
    /// A field path that indexes a value that is not a list.
    #[error("`{at}` is {kind}, not a list")]
    PathNotList {
        /// The path walked so far.
        at: String,
        /// What the value there is.
        kind: &'static str,
    },
    /// A field path whose list index is out of range.
    #[error("`{at}`: the list has only {len} entries")]
    PathIndex {
        /// The path with the index, `road.sections[5]`.
        at: String,
        /// The length of the list.
        len: usize,
    },
    /// A line of a CSV table that cannot be read.
    #[error("cannot read line {line}: {}", chain(cause))]
    ReadLine {
        /// The 1-based line.
        line: u64,
        /// The read error.
        cause: io::Error,
    },
    /// A row of a CSV table that is refused (too long, not UTF-8, not numbers, …).
    #[error("line {line}: {message}")]
    Row {
        /// The 1-based line.
        line: u64,
        /// What is wrong with it.
        message: String,
    },
    /// A measured stroke that is refused, with the line of the offending point (none for a
    /// table that is too short).
    #[error("{}{cause}", line_prefix(*line))]
    StrokeTable {
        /// The 1-based line of the point the error is about.
        line: Option<u64>,
        /// Why the points were refused (a `SimError::Table*` variant).
        cause: SimError,
    },
    /// The temporary file of an atomic write could not be created.
    #[error("cannot create a file in {}: {}", folder.display(), chain(cause))]
    CreateOutput {
        /// The output's folder.
        folder: PathBuf,
        /// The operating system's error (or why the target is refused: an input of the run,
        /// not a regular file).
        cause: io::Error,
    },
    /// An output file could not be written.
    #[error("cannot write {}: {}", path.display(), chain(cause))]
    Write {
        /// The output file.
        path: PathBuf,
        /// The write error.
        cause: io::Error,
    },
    /// A metric of a finished run came out NaN or infinite.
    #[error(
        "the run's `{key}` ({label}) came out {}: the inputs are outside the model's range \
         (check the vehicle, damper and road or plate values against the limits of \
         docs/reliability.md); no metrics are reported",
        if *nan { "NaN (not a number)" } else { "infinite" }
    )]
    NonFiniteMetric {
        /// The metric's key ([`crate::metrics::keys::Metric::key`]).
        key: &'static str,
        /// Its label.
        label: &'static str,
        /// NaN (else infinite).
        nan: bool,
    },
    /// A sample rate below what the ISO 2631 Wk filter needs.
    #[error(
        "the Wk filter needs samples at >= {} Hz, got {rate_hz} Hz",
        crate::metrics::wk_filter::MIN_RATE_HZ
    )]
    SampleRate {
        /// The rate given [Hz].
        rate_hz: f64,
    },
    /// A value outside what is allowed (a parameter, road, rig, vehicle or scenario field).
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
    /// A simulation that failed (on either path).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A computation stopped by its cancellation flag ([`Cancel`]), before it had a result.
    #[error("interrupted by {by} {what}")]
    Interrupted {
        /// What interrupted ([`Cancel::cause`]: `SIGTERM`, `SIGINT (Ctrl-C)`, `an
        /// interrupt`).
        by: String,
        /// Where it stopped, e.g. `while synthesising the ISO 8608 road; nothing was
        /// simulated`.
        what: String,
    },
    /// A check of a scenario that is not about one value: which fields conflict, what is
    /// missing, what to do.
    #[error("{0}")]
    Message(String),
}

impl Error {
    /// The interruption by `cancel`'s cause, stopping `what`.
    pub fn interrupted(cancel: &Cancel, what: impl Into<String>) -> Self {
        Self::Interrupted {
            by: cancel.cause(),
            what: what.into(),
        }
    }

    /// Whether this is an [`Error::Interrupted`]: a stopped computation, not a failed one.
    pub fn is_interrupted(&self) -> bool {
        matches!(self, Self::Interrupted { .. })
    }

    /// This error at the field `field` of a document ([`Error::At`]).
    pub fn at(self, field: impl Into<String>) -> Self {
        Self::At {
            field: field.into(),
            cause: Box::new(self),
        }
    }

    /// This error as the content of the file `path` ([`Error::InvalidFile`]; `what` names
    /// the file, e.g. `scenario file`).
    pub fn in_file(self, what: impl Into<String>, path: impl Into<PathBuf>) -> Self {
        // a stopped computation is not an invalid file: a signal during the road's synthesis
        // is reported as the interruption it is
        if self.is_interrupted() {
            return self;
        }
        Self::InvalidFile {
            what: what.into(),
            path: path.into(),
            cause: Box::new(self),
        }
    }

    /// A free-form check's message ([`Error::Message`]).
    pub fn message(text: impl Into<String>) -> Self {
        Self::Message(text.into())
    }
}

/// The obstacle path's errors are the model crates' (an invalid value or a failed
/// simulation), with their messages.
#[cfg(feature = "rapier")]
impl From<vehicle::obstacle::ObstacleError> for Error {
    fn from(e: vehicle::obstacle::ObstacleError) -> Self {
        match e {
            vehicle::obstacle::ObstacleError::Invalid(v) => Self::Invalid(v),
            vehicle::obstacle::ObstacleError::Sim(s) => Self::Sim(s),
        }
    }
}

/// `line N: ` for a line, nothing without one.
fn line_prefix(line: Option<u64>) -> String {
    line.map(|l| format!("line {l}: ")).unwrap_or_default()
}

/// An error with its sources, as an error chain prints it (defined by the damper crate, whose
/// [`damper::SinkError`] prints so too).
pub use damper::error::{Chain, chain};

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as StdError;

    #[test]
    fn causes_are_in_the_message_once() {
        let e = Error::Read {
            what: "scenario file".into(),
            path: "s.json".into(),
            cause: io::Error::new(io::ErrorKind::NotFound, "gone"),
        }
        .at("damper.path")
        .in_file("scenario file", "x.json");
        let text = "invalid scenario file x.json: at `damper.path`: cannot read scenario file \
                    s.json: gone";
        assert_eq!(e.to_string(), text);
        assert!(e.source().is_none());
        assert_eq!(chain(&e).to_string(), text);
    }

    #[test]
    fn a_chain_lists_every_source() {
        #[derive(Debug, thiserror::Error)]
        #[error("outer")]
        struct Outer(#[source] io::Error);
        let e = Outer(io::Error::other("inner"));
        assert_eq!(chain(&e).to_string(), "outer: inner");
    }
}
