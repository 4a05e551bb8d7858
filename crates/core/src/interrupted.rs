//! The error of a computation that stopped because its [`damper::Cancel`] was raised.

use damper::Cancel;

/// A computation stopped by its cancellation flag, before it had a result.
#[derive(Debug, thiserror::Error)]
#[error("interrupted by {cause} {what}")]
pub struct Interrupted {
    /// What interrupted ([`Cancel::cause`]: `SIGTERM`, `SIGINT (Ctrl-C)`, `an interrupt`).
    pub cause: String,
    /// Where it stopped, e.g. `while synthesising the ISO 8608 road; nothing was simulated`.
    pub what: String,
}

impl Interrupted {
    /// The interruption by `cancel`'s cause, stopping `what`.
    pub fn new(cancel: &Cancel, what: impl Into<String>) -> Self {
        Self {
            cause: cancel.cause(),
            what: what.into(),
        }
    }
}
