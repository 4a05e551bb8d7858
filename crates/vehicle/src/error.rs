//! Errors of the vehicle crate — road and rig descriptions, vehicle parameters: which field,
//! which value, what is allowed.

use std::fmt::Display;

/// A road (or rig) description that failed validation.
///
/// Displayed as ``invalid road `sections[2].height_m` = -0.1: allowed is …``. The field is a
/// path into the description as written in a scenario file, so a user can find it: nested
/// sections appear as `sections[2].`, rows of a measured profile as `points[17].` (0-based, so a
/// caller that read the rows from a CSV file maps index 17 to its line; see
/// [`RoadError::point_index`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid road `{field}` = {value}: allowed is {allowed}")]
pub struct RoadError {
    /// Path of the offending field, e.g. `sections[2].height_m` or `points[17].distance_m`.
    pub field: String,
    /// The offending value as written (numbers in Rust's shortest round-trip form).
    pub value: String,
    /// What the field may hold, with its unit, e.g. `finite and > 0 [m]`.
    pub allowed: String,
}

impl RoadError {
    /// A new error for `field` holding `value`, where `allowed` says what is permitted.
    pub fn new(field: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The same error seen from an enclosing description: `prefix` is put in front of the
    /// field path (`height_m` within `sections[2]` becomes `sections[2].height_m`).
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.field = format!("{prefix}.{}", self.field);
        }
        self
    }

    /// The 0-based index of the measured-profile row the error is about (the innermost
    /// `points[i]` in the field path), or `None` if it is not about one row.
    pub fn point_index(&self) -> Option<usize> {
        let start = self.field.rfind("points[")? + "points[".len();
        let len = self.field[start..].find(']')?;
        self.field[start..start + len].parse().ok()
    }
}

/// `value` must be finite and `> 0`; `unit` is shown in the message, e.g. `[m]`.
pub(crate) fn check_positive(field: &str, value: f64, unit: &str) -> Result<(), RoadError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RoadError::new(
            field,
            value,
            format!("finite and > 0 {unit}"),
        ))
    }
}

/// `value` must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &str, value: f64, unit: &str) -> Result<(), RoadError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(RoadError::new(
            field,
            value,
            format!("finite and >= 0 {unit}"),
        ))
    }
}

/// `value` must be finite and non-zero (either sign).
pub(crate) fn check_non_zero(field: &str, value: f64, unit: &str) -> Result<(), RoadError> {
    if value.is_finite() && value != 0.0 {
        Ok(())
    } else {
        Err(RoadError::new(
            field,
            value,
            format!("finite and non-zero {unit} (either sign)"),
        ))
    }
}

/// `value` must be finite (any sign, zero included).
pub(crate) fn check_finite(field: &str, value: f64, unit: &str) -> Result<(), RoadError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(RoadError::new(field, value, format!("finite {unit}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_field_value_and_allowed() {
        let e = RoadError::new("height_m", -0.1, "finite and > 0 [m]").within("sections[2]");
        assert_eq!(
            e.to_string(),
            "invalid road `sections[2].height_m` = -0.1: allowed is finite and > 0 [m]"
        );
    }

    #[test]
    fn point_index_is_read_from_the_innermost_points_entry() {
        let e = RoadError::new("points[17].distance_m", 1.0, "x").within("sections[3]");
        assert_eq!(e.point_index(), Some(17));
        assert_eq!(RoadError::new("points", 1, "x").point_index(), None);
        assert_eq!(RoadError::new("height_m", 1, "x").point_index(), None);
    }
}

/// A vehicle parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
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
