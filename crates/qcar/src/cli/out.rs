//! Everything the command line prints on stdout goes through [`write`] (the `outln!` and
//! `out!` macros), so that a closed stdout (`qcar batch … | head -1`) never panics and never
//! stops a command before its results files are written: the first `BrokenPipe` marks stdout
//! closed, later output is dropped, and the command finishes its work and exits with its own
//! code (0 when it succeeded; a closed reader is not a failure of the command). Any other
//! write error (a full disk behind `> file`) is reported once on stderr, the rest of the
//! output is dropped, the command finishes its work, and it exits with 1 ([`failed`]): what
//! it printed may be its product (`qcar schema > schema.json`). Results files never depend on stdout: the commands write them first.

use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once stdout cannot be written to any more.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Set when a write to stdout failed for another reason than a reader that went away (a
/// full disk behind `> schema.json`): the output is lost, so the command fails.
static FAILED: AtomicBool = AtomicBool::new(false);

/// Whether a write to stdout failed for another reason than a closed pipe: the command then
/// exits with 1 (its printed output, which may be its product, `qcar schema > file`, is
/// incomplete).
pub fn failed() -> bool {
    FAILED.load(Ordering::Relaxed)
}

/// Writes `args` to stdout; after the first failed write, nothing more is written.
pub fn write(args: std::fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_fmt(args) {
        closed(&e);
    }
}

/// Flushes stdout (at the end of a command), with the same handling of errors as [`write`].
pub fn flush() {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = io::stdout().lock().flush() {
        closed(&e);
    }
}

/// Marks stdout closed after the error `e`; says so on stderr unless the reader went away.
fn closed(e: &io::Error) {
    if !CLOSED.swap(true, Ordering::Relaxed) && e.kind() != io::ErrorKind::BrokenPipe {
        FAILED.store(true, Ordering::Relaxed);
        // stderr may be gone too: ignore its error rather than panic as eprintln! would
        let _ = writeln!(
            io::stderr(),
            "warning: cannot write to stdout ({e}); the rest of the output is dropped"
        );
    }
}

/// Writes one line to stderr, ignoring a closed stderr (as [`write`] does for stdout).
pub fn error_line(args: std::fmt::Arguments) {
    // no number of 300 digits, whatever path formatted it (`damper::error::shorten_numbers`)
    let text = damper::error::shorten_numbers(&args.to_string());
    let mut err = io::stderr().lock();
    let _ = err
        .write_all(text.as_bytes())
        .and_then(|()| err.write_all(b"\n"));
}
