//! Cancellation of long computations: a [`Cancel`] is a shared flag that a caller (the
//! `qcar` binary's signal handler, a test, a GUI) raises and the computations poll, so that
//! an integration, a rig run, an obstacle run or the synthesis of a long ISO 8608 road stops
//! within one step of being asked.
//!
//! The flag is passed down explicitly (in [`crate::ode::SolverOptions::cancel`], the obstacle
//! settings, the road builder); no library reads a global. [`Cancel::never`] (the default)
//! is never raised and costs one branch per poll.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// A cancellation flag shared by its clones: [`Cancel::cancel`] on any clone makes
/// [`Cancel::is_cancelled`] true on all of them. Cheap to clone (one `Arc`) and to poll (one
/// relaxed atomic load). It remembers what raised it first ([`Cancel::cancel_by`], e.g.
/// `SIGTERM`), for the messages of the computations it stopped.
#[derive(Clone, Default)]
pub struct Cancel(Option<Arc<Flag>>);

/// The shared state of a [`Cancel`].
#[derive(Default)]
struct Flag {
    raised: AtomicBool,
    cause: OnceLock<String>,
}

impl Cancel {
    /// A flag that is never raised (the default).
    pub fn never() -> Self {
        Self(None)
    }

    /// A new flag, not raised; raise it with [`Cancel::cancel`] (on this value or a clone).
    pub fn new() -> Self {
        Self(Some(Arc::default()))
    }

    /// Raises the flag; returns whether it had been raised before. Does nothing (and
    /// returns `false`) on [`Cancel::never`].
    pub fn cancel(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|f| f.raised.swap(true, Ordering::SeqCst))
    }

    /// Raises the flag for `cause` (`SIGTERM`, `SIGINT (Ctrl-C)`), which [`Cancel::cause`]
    /// reports if it is the first cause given; returns whether the flag had been raised
    /// before.
    pub fn cancel_by(&self, cause: impl Into<String>) -> bool {
        if let Some(f) = &self.0 {
            let _ = f.cause.set(cause.into());
        }
        self.cancel()
    }

    /// Whether the flag was raised.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|f| f.raised.load(Ordering::Relaxed))
    }

    /// What raised the flag, for messages: the first cause given to [`Cancel::cancel_by`],
    /// or `an interrupt` when it was raised without one (or not at all).
    pub fn cause(&self) -> String {
        self.0
            .as_ref()
            .and_then(|f| f.cause.get().cloned())
            .unwrap_or_else(|| "an interrupt".into())
    }
}

impl std::fmt::Debug for Cancel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            None => f.write_str("Cancel::never"),
            Some(_) => write!(f, "Cancel({})", self.is_cancelled()),
        }
    }
}

/// Two values are equal when they are the same flag (clones of one [`Cancel::new`]) or
/// both [`Cancel::never`]: options that differ only in their flag compare by the flag.
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag_and_never_is_never_raised() {
        let c = Cancel::new();
        let d = c.clone();
        assert!(!d.is_cancelled());
        assert!(!c.cancel());
        assert!(d.is_cancelled());
        assert!(d.cancel(), "raised before");
        assert_eq!(c, d);
        assert_ne!(c, Cancel::new());
        let n = Cancel::never();
        assert!(!n.cancel());
        assert!(!n.is_cancelled());
        assert_eq!(n, Cancel::default());
    }

    #[test]
    fn the_first_cause_is_the_one_reported() {
        let c = Cancel::new();
        assert_eq!(c.cause(), "an interrupt");
        assert!(!c.clone().cancel_by("SIGTERM"));
        assert!(c.cancel_by("SIGHUP"), "raised before");
        assert_eq!(c.cause(), "SIGTERM");
        let plain = Cancel::new();
        plain.cancel();
        assert_eq!(plain.cause(), "an interrupt");
        assert!(!Cancel::never().cancel_by("SIGINT"));
        assert!(!Cancel::never().is_cancelled());
    }
}
