//! Errors of the damper crate: structured, with the numbers a user needs.

use thiserror::Error;

/// A parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid damper parameter `{field}` = {value}: allowed is {allowed}")]
pub struct ParamError {
    /// Canonical name of the offending field.
    pub field: &'static str,
    /// The value that was given.
    pub value: f64,
    /// What is allowed, in words.
    pub allowed: String,
}

impl ParamError {
    /// A violation of `field`, which had `value`; `allowed` says what would be accepted.
    pub fn new(field: &'static str, value: f64, allowed: impl Into<String>) -> Self {
        Self {
            field,
            value,
            allowed: allowed.into(),
        }
    }
}

/// Failures of a simulation.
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
    /// Invalid solver or rig settings.
    #[error("invalid setting `{field}` = {value}: allowed is {allowed}")]
    Setting {
        /// Name of the setting.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A sink asked to stop with an error of its own.
    #[error("{0}")]
    Sink(String),
}
