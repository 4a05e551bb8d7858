//! Errors of the vehicle crate: which field, which value, what is allowed.

use thiserror::Error;

/// A vehicle parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid vehicle parameter `{field}` = {value}: allowed is {allowed}")]
pub struct VehicleError {
    /// Name (path) of the offending field, e.g. `bump_stop.clearance_m`.
    pub field: String,
    /// The value given.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl VehicleError {
    /// A violation of `field`.
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}
