//! Validation helpers of the vehicle crate. Road, rig, course and vehicle parameters that fail
//! validation are [`InvalidValue`]s (defined once, in the damper crate): which field, which
//! value, what is allowed.
//!
//! The field is a path into the description as written in a scenario file, so a user can find
//! it: nested sections appear as `sections[2].`, rows of a measured profile as `points[17].`
//! (0-based, so a caller that read the rows from a CSV file maps index 17 to its line; see
//! [`point_index`]). An enclosing description adds its part with [`InvalidValue::within`].

use damper::InvalidValue;

/// The 0-based index of the measured-profile row `e` is about (the innermost `points[i]` in
/// its field path), or `None` if it is not about one row.
pub fn point_index(e: &InvalidValue) -> Option<usize> {
    let start = e.field.rfind("points[")? + "points[".len();
    let len = e.field[start..].find(']')?;
    e.field[start..start + len].parse().ok()
}

/// `value` must be finite and `> 0`; `unit` is shown in the message, e.g. `[m]`.
/// A subnormal positive value is refused ([`damper::error::is_positive_quantity`]).
pub(crate) fn check_positive(field: &str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    damper::error::check_positive(field, value, format!("finite and > 0 {unit}"))
}

/// `value` must be finite and `>= 0`.
pub(crate) fn check_non_negative(field: &str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            value,
            format!("finite and >= 0 {unit}"),
        ))
    }
}

/// `value` must be finite and non-zero (either sign).
pub(crate) fn check_non_zero(field: &str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    if value.is_finite() && value != 0.0 {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            value,
            format!("finite and non-zero {unit} (either sign)"),
        ))
    }
}

/// `value` must be finite (any sign, zero included).
pub(crate) fn check_finite(field: &str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InvalidValue::new(field, value, format!("finite {unit}")))
    }
}

/// `|value|` must be at most `max` (`value` already checked finite); `what` says what the
/// limit is, e.g. `a feature height [m]`.
pub(crate) fn check_at_most(
    field: &str,
    value: f64,
    max: f64,
    what: &str,
) -> Result<(), InvalidValue> {
    if value.abs() <= max {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            damper::error::positive_value(value),
            format!("{what} of at most {max} in size"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_index_is_read_from_the_innermost_points_entry() {
        let e = InvalidValue::new("points[17].distance_m", 1.0, "x").within("sections[3]");
        assert_eq!(point_index(&e), Some(17));
        assert_eq!(point_index(&InvalidValue::new("points", 1, "x")), None);
        assert_eq!(point_index(&InvalidValue::new("height_m", 1, "x")), None);
    }
}
