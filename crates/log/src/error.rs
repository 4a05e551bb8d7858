//! The one error type of `qcar-log`: the log that cannot be created or written, the partial
//! file that cannot be recovered; the core's errors (atomic writes, the metrics) as
//! [`Error::Core`].
//!
//! As in [`qcar_core::Error`], each message holds its causes, written with their sources
//! ([`qcar_core::error::chain`]), and no cause is also a `source`: an error chain prints it
//! once.

use std::io;
use std::path::PathBuf;

use qcar_core::error::chain;

/// The result of a `qcar-log` call.
pub type Result<T> = std::result::Result<T, Error>;

/// Why a log could not be written or recovered.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An error of the core: an atomic write, a metric's setup.
    #[error(transparent)]
    Core(#[from] qcar_core::Error),
    /// The run's metrics or its scenario could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A metric sink of the log refused a sample.
    #[error(transparent)]
    Sink(#[from] vehicle::SinkError),
    /// The log's partial file (`NAME.mcap.partial`) could not be created.
    #[error("cannot create {}: {}", path.display(), chain(cause))]
    CreatePartial {
        /// The partial file.
        path: PathBuf,
        /// The operating system's error, or why the file is refused (an input of the run, a
        /// file another qcar is writing, not a regular file).
        cause: io::Error,
    },
    /// A log file could not be written.
    #[error("cannot write {}: {}", path.display(), chain(cause))]
    Write {
        /// The log (its target, `NAME.mcap`).
        path: PathBuf,
        /// The write error.
        cause: io::Error,
    },
    /// The MCAP writer of a run's log failed.
    #[error("cannot write {}: {}", path.display(), chain(cause))]
    WriteLog {
        /// The log.
        path: PathBuf,
        /// The writer's error.
        cause: foxglove::FoxgloveError,
    },
    /// The MCAP writer of a recovered log failed.
    #[error("cannot write {}: {}", path.display(), chain(cause))]
    WriteMcap {
        /// The recovered log.
        path: PathBuf,
        /// The writer's error.
        cause: mcap::McapError,
    },
    /// The log's file failed while the channels wrote to it (they report no errors: the file
    /// keeps its first one, as text).
    #[error("cannot write {}: {message}", path.display())]
    WriteLatched {
        /// The log.
        path: PathBuf,
        /// The first I/O error of its file.
        message: String,
    },
    /// A log that failed during the run: it was no longer written, its partial file removed.
    #[error(
        "{failure}: the log was stopped there and its partial file {} removed",
        partial.display()
    )]
    Stopped {
        /// The first failure, `cannot write PATH: …`.
        failure: String,
        /// The partial file, removed.
        partial: PathBuf,
    },
    /// The output of a recovery exists (it is never overwritten).
    #[error(
        "{} exists: give another output with -o (recover does not overwrite a file)",
        path.display()
    )]
    OutputExists {
        /// The output.
        path: PathBuf,
    },
    /// The partial file to recover could not be read.
    #[error("cannot read {}: {}", path.display(), chain(cause))]
    Read {
        /// The partial file.
        path: PathBuf,
        /// The read error.
        cause: io::Error,
    },
    /// The file to recover is a directory, device, FIFO or socket.
    #[error("{}: not a regular file", path.display())]
    NotRegularFile {
        /// The path given.
        path: PathBuf,
    },
    /// The file to recover does not start with the MCAP magic bytes.
    #[error(
        "{}: not an MCAP file (it does not start with the MCAP magic bytes)",
        path.display()
    )]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file to recover is the live log of a running qcar (it holds the file's lock).
    #[error(
        "{} is still being written by a running qcar process (it holds the file's lock): \
         recover it once that run has ended",
        path.display()
    )]
    StillWritten {
        /// The partial file.
        path: PathBuf,
    },
}
