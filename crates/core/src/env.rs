//! What a command hands down to the library calls that read files, write them or run long.

use damper::Cancel;

use crate::formats::files::Files;

/// The environment of one command: its cancellation flag and its record of input files.
/// The command (the `qcar` binary, a test, a program of yours) creates it and passes it to
/// every call that needs it; no library code reads a process-wide flag or list. Clones
/// share both.
#[derive(Clone, Debug, Default)]
pub struct Env {
    /// Raised to stop: every simulation, road synthesis and loop over cases polls it and
    /// stops within one step (the `qcar` binary raises it on SIGINT, SIGTERM and SIGHUP,
    /// with the signal as its cause). The default is never raised.
    pub cancel: Cancel,
    /// The input files read so far, which no output may overwrite.
    pub files: Files,
}

impl Env {
    /// An environment stopped by `cancel`, with a new record of inputs.
    pub fn with_cancel(cancel: Cancel) -> Self {
        Self {
            cancel,
            files: Files::new(),
        }
    }
}
