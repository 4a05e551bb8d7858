//! The process's interruption: the one [`Cancel`] flag of the `qcar` binary, which its
//! signal handler ([`super::install_interrupt_handler`]) raises on SIGINT (Ctrl-C), SIGTERM or
//! SIGHUP with the signal as its cause, and which [`super::main`] hands down to every command
//! in its [`qcar_core::Env`]. The libraries never read it: they poll the flag they are given.

use std::sync::LazyLock;
use std::sync::atomic::{AtomicI32, Ordering};

use damper::Cancel;

/// The flag of the process (raised once by the first signal, never lowered).
static CANCEL: LazyLock<Cancel> = LazyLock::new(Cancel::new);

/// The number of the first signal that raised [`CANCEL`] (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// SIGINT, SIGTERM and SIGHUP as (number, name) on every Unix qcar is built for (Linux,
/// macOS and the BSDs share these three numbers).
pub const SIGNALS: [(i32, &str); 3] = [(2, "SIGINT"), (15, "SIGTERM"), (1, "SIGHUP")];

/// The process's flag, to hand down to the commands.
pub fn cancel() -> Cancel {
    CANCEL.clone()
}

/// Raises the process's flag on receipt of signal `signo` (remembered if it is the first);
/// returns whether it had been raised before.
pub fn interrupt_by(signo: i32) -> bool {
    let _ = SIGNAL.compare_exchange(0, signo, Ordering::SeqCst, Ordering::SeqCst);
    CANCEL.cancel_by(cause(signo))
}

/// Whether the process was interrupted.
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

/// What signal `signo` is called in messages: `SIGTERM`, `SIGINT (Ctrl-C)`.
fn cause(signo: i32) -> String {
    match signo {
        2 => "SIGINT (Ctrl-C)".into(),
        s => signal_name(s),
    }
}
