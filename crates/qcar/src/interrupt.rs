//! The process's interruption: one [`Cancel`] flag that the `qcar` binary's signal handler
//! raises on SIGINT (Ctrl-C), SIGTERM or SIGHUP, and that this crate hands down explicitly to
//! every long computation (the integrators through `SolverOptions::cancel`, the obstacle
//! path, the ISO 8608 road synthesis, the rig, `qcar check`'s loop over a batch's cases). The
//! model crates never read it themselves.

use std::sync::LazyLock;
use std::sync::atomic::{AtomicI32, Ordering};

use damper::Cancel;

/// The flag of the process (raised once by the first signal, never lowered).
static CANCEL: LazyLock<Cancel> = LazyLock::new(Cancel::new);

/// The number of the first signal that raised [`CANCEL`] (0: none, or [`interrupt`]).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// SIGINT, SIGTERM and SIGHUP as (number, name) on every Unix qcar is built for (Linux,
/// macOS and the BSDs share these three numbers).
pub const SIGNALS: [(i32, &str); 3] = [(2, "SIGINT"), (15, "SIGTERM"), (1, "SIGHUP")];

/// The process's flag, to pass to a computation.
pub fn cancel() -> Cancel {
    CANCEL.clone()
}

/// Asks running computations to stop, as Ctrl-C does; returns whether that had been asked
/// before.
pub fn interrupt() -> bool {
    CANCEL.cancel()
}

/// [`interrupt`] on receipt of signal `signo` (remembered if it is the first).
pub fn interrupt_by(signo: i32) -> bool {
    let _ = SIGNAL.compare_exchange(0, signo, Ordering::SeqCst, Ordering::SeqCst);
    interrupt()
}

/// Whether an interruption was asked for.
pub fn interrupted() -> bool {
    CANCEL.is_cancelled()
}

/// The number of the first signal that interrupted the process, if a signal did.
pub fn signal() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// A signal's name (`SIGTERM`), or `signal N` for one not in [`SIGNALS`].
pub fn signal_name(signo: i32) -> String {
    SIGNALS.iter().find(|(n, _)| *n == signo).map_or_else(
        || format!("signal {signo}"),
        |(_, name)| (*name).to_string(),
    )
}

/// What interrupted the process, for messages: `SIGTERM`, `SIGINT (Ctrl-C)`, or `an
/// interrupt` when it was asked for without a signal.
pub fn cause() -> String {
    match signal() {
        Some(2) => "SIGINT (Ctrl-C)".into(),
        Some(s) => signal_name(s),
        None => "an interrupt".into(),
    }
}

/// The error of a computation that stopped because the process was interrupted.
#[derive(Debug, thiserror::Error)]
#[error("interrupted by {cause} {what}")]
pub struct Interrupted {
    /// What interrupted ([`cause`]).
    pub cause: String,
    /// Where it stopped, e.g. `while synthesising the ISO 8608 road; nothing was simulated`.
    pub what: String,
}

impl Interrupted {
    /// The interruption of the process, stopping `what`.
    pub fn new(what: impl Into<String>) -> Self {
        Self {
            cause: cause(),
            what: what.into(),
        }
    }
}
