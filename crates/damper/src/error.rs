//! Errors of the damper crate: structured, with the numbers a user needs.
//!
//! [`InvalidValue`] is the one "value outside what is allowed" error of the workspace: the
//! damper's parameter checks return it, [`SimError::Setting`] carries it, and the vehicle crate
//! uses it for road, course and vehicle parameters. A caller that read the value from a file
//! puts the file's path in front of the field with [`InvalidValue::within`].

use std::error::Error as StdError;
use std::fmt::{self, Display};
use std::sync::Arc;

use thiserror::Error;

use crate::ode::stats::SolverStats;

/// A value outside what is allowed: which field, which value, what would be accepted.
///
/// Displayed as ``"`sections[2].height_m` = -0.1: allowed is finite and > 0 [m]"``. The field
/// is a path as a user writes it: nested entries appear as `sections[2].`, list rows as
/// `points[17].` (0-based); an enclosing description adds its own part with
/// [`within`](Self::within).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Error)]
#[error("`{field}` = {value}: allowed is {allowed}")]
pub struct InvalidValue {
    /// Path of the offending field, e.g. `a1`, `sections[2].height_m` or `damper.params.a1`.
    pub field: String,
    /// The offending value as given (numbers in Rust's shortest round-trip form).
    pub value: String,
    /// What the field may hold, in words and with its unit, e.g. `a finite value > 0 [m²]`.
    pub allowed: String,
}

/// Whether `value` is a positive physical quantity: finite, > 0 and a normal float. A
/// subnormal positive (below `f64::MIN_POSITIVE` ≈ 2.2e-308, e.g. 1e-320 as a gravity or a
/// tyre stiffness) passed a `> 0` check before and turned products with it into zeros and the
/// metrics into nulls; it is refused with every other non-positive value.
pub fn is_positive_quantity(value: f64) -> bool {
    value.is_normal() && value > 0.0
}

/// A refused quantity as it reads in a message: in exponent form when its decimal form would
/// be long (`1e-320` for a subnormal, whose decimal form has 320 digits, `1e308` for a huge
/// one), else the number as given.
pub fn positive_value(value: f64) -> String {
    let long = value != 0.0 && value.is_finite() && !(1e-6..1e16).contains(&value.abs());
    if long {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// `text` with every number that reads long — 25 characters or more, as `1e300` printed in
/// full has 301 — in exponent form (`1e300`), the rest untouched: the one place every
/// message passes before a user reads it, so no path that formats a number with `{}` prints
/// 300 digits.
pub fn shorten_numbers(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        // a number: optional sign, digits, an optional fraction
        let mut j = i;
        if j < bytes.len() && bytes[j] == b'-' {
            j += 1;
        }
        let digits = j;
        while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.') {
            j += 1;
        }
        let preceded =
            start > 0 && (bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'_');
        if j > digits && !preceded {
            let token = &text[start..j];
            match token.parse::<f64>() {
                Ok(x) if token.len() >= 25 && x.is_finite() => out.push_str(&format!("{x:e}")),
                _ => out.push_str(token),
            }
            i = j;
        } else {
            // one character (UTF-8 aware)
            let c = text[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// The words `allowed` for a positive quantity that `value` fails: `allowed` (e.g. `finite
/// and > 0 [m]`), with the normal-float bound added for a subnormal `value`.
pub fn positive_allowed(value: f64, allowed: String) -> String {
    if value > 0.0 && value.is_finite() {
        format!(
            "{allowed}, a normal number (at least {:e}; a subnormal number is refused)",
            f64::MIN_POSITIVE
        )
    } else {
        allowed
    }
}

/// `Ok` if `value` is a positive physical quantity ([`is_positive_quantity`]), else the
/// error for `field`, with the value as it reads in a message ([`positive_value`]) and
/// `allowed` (e.g. `a finite value > 0 [m]`) extended for a subnormal ([`positive_allowed`]).
/// The one `> 0` check of the workspace's parameter validation.
pub fn check_positive(
    field: impl Into<String>,
    value: f64,
    allowed: String,
) -> Result<(), InvalidValue> {
    if is_positive_quantity(value) {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            positive_value(value),
            positive_allowed(value, allowed),
        ))
    }
}

impl InvalidValue {
    /// A violation of `field`, which held `value`; `allowed` says what would be accepted.
    ///
    /// A number whose decimal form is long (`1e308` would print 309 digits, `1e-310` over
    /// 300 zeros) is shown in exponent form.
    pub fn new(field: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        let mut value = value.to_string();
        if value.len() > 24
            && let Ok(x) = value.parse::<f64>()
        {
            value = format!("{x:e}");
        }
        Self {
            field: field.into(),
            value,
            allowed: allowed.into(),
        }
    }

    /// The same error seen from an enclosing description: `prefix` is put in front of the
    /// field path (`height_m` within `sections[2]` becomes `sections[2].height_m`). An empty
    /// prefix leaves the path as it is.
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.field = format!("{prefix}.{}", self.field);
        }
        self
    }
}

/// Why a sink (the consumer of a run's samples: a log, a metric, a CSV writer) stopped the
/// run: the sink's own error, kept with its type, so that a caller can tell a log that could
/// not be written from a limit reached ([`SinkError::downcast_ref`]).
///
/// Displayed as the error with its sources, `error: source: …` (the sources are in the
/// message, and none is also a `source()` of this error: an error chain prints each once, as
/// elsewhere in the workspace). Cloning shares the error. Two sink errors are equal when
/// their messages are (the equality [`SimError`]'s tests compare by).
#[derive(Clone)]
pub struct SinkError(Arc<dyn StdError + Send + Sync + 'static>);

impl SinkError {
    /// The sink's error `e`, kept with its type.
    pub fn new(e: impl StdError + Send + Sync + 'static) -> Self {
        Self(Arc::new(e))
    }

    /// A sink error that is only a message, for a sink without an error type of its own (a
    /// test's sink, a limit).
    pub fn message(text: impl Into<String>) -> Self {
        Self(Arc::from(Box::<dyn StdError + Send + Sync>::from(
            text.into(),
        )))
    }

    /// The sink's error as `E`, if it is one.
    pub fn downcast_ref<E: StdError + 'static>(&self) -> Option<&E> {
        let e: &(dyn StdError + 'static) = &*self.0;
        e.downcast_ref::<E>()
    }
}

impl Display for SinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", Chain(&*self.0))
    }
}

/// An error with its sources, `error: source: source's source`, as an error chain prints it
/// (`anyhow`'s `{:#}`): the text of a cause inside a message, and of an error kept as text (a
/// sink's error here; a log's failure or a batch row's error above). See [`chain`].
#[derive(Clone, Copy)]
pub struct Chain<'a>(&'a (dyn StdError + 'static));

impl fmt::Display for Chain<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        let mut source = self.0.source();
        while let Some(s) = source {
            write!(f, ": {s}")?;
            source = s.source();
        }
        Ok(())
    }
}

/// `e` with its sources ([`Chain`]): `format!("{}", chain(&e))`.
pub fn chain<'a>(e: &'a (dyn StdError + 'static)) -> Chain<'a> {
    Chain(e)
}

impl fmt::Debug for SinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("SinkError").field(&self.0).finish()
    }
}

impl StdError for SinkError {}

impl PartialEq for SinkError {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.to_string() == other.to_string()
    }
}

impl From<String> for SinkError {
    fn from(message: String) -> Self {
        Self::message(message)
    }
}

impl From<&str> for SinkError {
    fn from(message: &str) -> Self {
        Self::message(message)
    }
}

/// Failures of a simulation, and the inputs it refuses: its settings ([`SimError::Setting`])
/// and a measured stroke table (the `Table*` variants, from
/// [`crate::rig::StrokeTable::new`]). The one error type of the damper crate, beside the
/// [`InvalidValue`] that every parameter check returns and [`SimError::Setting`] carries.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The piston left the cylinder: `|x| >= l`.
    #[error(
        "piston left the cylinder at t = {time} s: stroke x = {x} m, allowed |x| < l = {limit} m"
    )]
    StrokeExceeded {
        /// Simulation time [s].
        time: f64,
        /// Stroke position [m].
        x: f64,
        /// Stroke limit l [m].
        limit: f64,
    },
    /// The prescribed stroke of a rig run leaves the cylinder (`|x| >= l` at `time`), found
    /// from the stroke itself before the run: nothing was simulated.
    #[error(
        "the stroke leaves the cylinder: x = {x} m at t = {time} s, allowed |x| < l = {limit} \
         m; refused before the run (a smaller amplitude or offset, or a longer cylinder)"
    )]
    StrokeBeyondCylinder {
        /// The first time the stroke reaches `x` [s].
        time: f64,
        /// The stroke there [m].
        x: f64,
        /// Stroke limit l [m].
        limit: f64,
    },
    /// The integrator could not continue (step size underflow, Newton failure, step budget).
    #[error("integrator failed at t = {time} s: {reason}")]
    Integrator {
        /// Simulation time reached [s].
        time: f64,
        /// What went wrong.
        reason: String,
    },
    /// A state became NaN or infinite.
    #[error("state {index} became non-finite at t = {time} s")]
    NonFinite {
        /// Simulation time [s].
        time: f64,
        /// Index of the offending state.
        index: usize,
    },
    /// Invalid solver or rig settings: the setting, the value given and what is allowed.
    /// (The setting is shown in the message and is not also its `source`, so that an error
    /// chain, `{e:#}`, does not print it twice.)
    #[error("invalid setting {0}")]
    Setting(InvalidValue),
    /// A sink asked to stop with an error of its own (kept with its type: [`SinkError`]).
    #[error(transparent)]
    Sink(#[from] SinkError),
    /// A stroke table with fewer than two points.
    #[error("a stroke table needs at least 2 points, got {0}")]
    TableTooShort(usize),
    /// A stroke table's point with a non-finite time or stroke.
    #[error("point {index}: time and stroke must be finite numbers (t = {t}, x = {x})")]
    TableNonFinite {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
        /// Its stroke [m].
        x: f64,
    },
    /// A stroke table's times that do not increase strictly.
    #[error(
        "point {index}: time {t} s is not after the previous point's {prev} s (times must increase strictly)"
    )]
    TableNotIncreasing {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
        /// The previous time [s].
        prev: f64,
    },
    /// A stroke table whose first time is not 0.
    #[error("the first point must be at t = 0 s, got {0} s")]
    TableNotFromZero(f64),
    /// A stroke table's two times closer than [`crate::rig::excitation::MIN_TABLE_STEP_S`].
    #[error(
        "point {index}: time {t} s is less than 1e-9 s after the previous point's {prev} s \
         (allowed is a time step of at least 1e-9 s)"
    )]
    TableTooClose {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
        /// The previous time [s].
        prev: f64,
    },
    /// A stroke table's time beyond the longest rig run, [`crate::rig::MAX_DURATION_S`].
    #[error(
        "point {index}: time {t:e} s is beyond the longest rig run (allowed is a record of at \
         most 1e5 s, about 28 h)"
    )]
    TableTooLong {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
    },
    /// The computation was cancelled ([`crate::Cancel`]) after the step that ended at
    /// `time`; `stats` counts the work done until then.
    #[error("cancelled at t = {time} s")]
    Cancelled {
        /// Time reached [s].
        time: f64,
        /// Steps and evaluations until the cancellation.
        stats: SolverStats,
    },
}

impl SimError {
    /// The 0-based index of the stroke-table point a `Table*` error is about (the first point
    /// for [`SimError::TableNotFromZero`]); `None` for a table too short and for every other
    /// error. A reader of a table file maps it to the point's line.
    pub fn table_point(&self) -> Option<usize> {
        match self {
            Self::TableNonFinite { index, .. }
            | Self::TableNotIncreasing { index, .. }
            | Self::TableTooClose { index, .. }
            | Self::TableTooLong { index, .. } => Some(*index),
            Self::TableNotFromZero(_) => Some(0),
            _ => None,
        }
    }
}

impl From<InvalidValue> for SimError {
    fn from(e: InvalidValue) -> Self {
        Self::Setting(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sink's error with a source of its own.
    #[derive(Debug, thiserror::Error)]
    #[error("cannot write log.mcap")]
    struct Disk(#[source] std::io::Error);

    #[test]
    fn a_sink_error_keeps_its_type_and_prints_its_sources_once() {
        let e = SimError::from(SinkError::new(Disk(std::io::Error::other("disk full"))));
        assert_eq!(e.to_string(), "cannot write log.mcap: disk full");
        // the sources are in the message, not also the error's sources
        assert!(StdError::source(&e).is_none());
        let SimError::Sink(sink) = &e else {
            panic!("not a sink error: {e:?}")
        };
        let disk = sink.downcast_ref::<Disk>().expect("the sink's own type");
        assert_eq!(disk.0.kind(), std::io::ErrorKind::Other);
        assert!(sink.downcast_ref::<InvalidValue>().is_none());
        // a clone shares the error; equal messages compare equal
        assert_eq!(e.clone(), e);
        assert_eq!(
            SinkError::from("cannot write log.mcap: disk full"),
            sink.clone()
        );
        assert_ne!(SinkError::from("enough"), sink.clone());
        assert_eq!(SinkError::message("enough").to_string(), "enough");
    }

    #[test]
    fn long_numbers_read_in_exponent_form_and_the_rest_is_kept() {
        let long = format!("{}", 1e300);
        let text = format!(
            "x = {long} m, a1 = {}, path out/12/a1.csv, -{long}, 0.195",
            1e-300
        );
        let short = shorten_numbers(&text);
        assert_eq!(
            short,
            "x = 1e300 m, a1 = 1e-300, path out/12/a1.csv, -1e300, 0.195"
        );
        assert_eq!(
            shorten_numbers("Москва 1.5 … 25 digits"),
            "Москва 1.5 … 25 digits"
        );
    }

    #[test]
    fn long_numbers_are_shown_in_exponent_form() {
        let e = InvalidValue::new("n", 1e308, "at most 10");
        assert_eq!(e.to_string(), "`n` = 1e308: allowed is at most 10");
        assert_eq!(InvalidValue::new("t", 1e-310, "x").value, "1e-310");
        assert_eq!(InvalidValue::new("t", 0.25, "x").value, "0.25");
        assert_eq!(InvalidValue::new("t", -3.5e-5, "x").value, "-0.000035");
        assert_eq!(InvalidValue::new("t", "abc", "x").value, "abc");
    }

    #[test]
    fn display_names_field_value_and_allowed() {
        let e = InvalidValue::new("height_m", -0.1, "finite and > 0 [m]").within("sections[2]");
        assert_eq!(
            e.to_string(),
            "`sections[2].height_m` = -0.1: allowed is finite and > 0 [m]"
        );
        assert_eq!(e.clone().within(""), e);
        assert_eq!(
            SimError::from(InvalidValue::new(
                "rtol",
                0.5,
                "a relative tolerance in (0, 0.1)"
            ))
            .to_string(),
            "invalid setting `rtol` = 0.5: allowed is a relative tolerance in (0, 0.1)"
        );
        let chained = anyhow_like_chain(&SimError::from(InvalidValue::new("a", 0, "b")));
        assert_eq!(chained, "invalid setting `a` = 0: allowed is b");
    }

    /// The message and its sources, as `anyhow` prints `{e:#}`.
    fn anyhow_like_chain(e: &dyn std::error::Error) -> String {
        let mut text = e.to_string();
        let mut source = e.source();
        while let Some(s) = source {
            text += &format!(": {s}");
            source = s.source();
        }
        text
    }
}
