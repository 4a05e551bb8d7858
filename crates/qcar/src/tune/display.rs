//! How a study's reports show its numbers: a metric column's header with its unit, a
//! variable in the unit people read (bar, mm², cm³, mm), a table cell, and the test points of
//! the force–velocity curves. Shared by the tables and damper files (`report.rs`) and the
//! summary (`summary.rs`).

use super::study::Study;

/// Peak velocities of the force–velocity curves [m/s] (a sine stroke of ±25 mm, the peak
/// force at each), the range of a damper dyno's standard test.
pub const FV_VELOCITIES: [f64; 9] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.52, 0.7, 0.85, 1.0];
/// Stroke amplitude of the force–velocity curves [m].
pub const FV_AMPLITUDE_M: f64 = 0.025;
/// The velocity at which rebound and compression are compared in the summary [m/s].
pub const COMPARE_VELOCITY: f64 = 0.52;

/// The header of a metric column: the objective's or constraint's name and its unit.
pub(super) fn unit_header(name: &str, metric: qcar_core::metrics::keys::Metric) -> String {
    // the stored value's unit (SI), not the table's display unit
    let unit = match metric.unit() {
        "mm" => "m",
        u => u,
    };
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// How the summary shows variable `i` (the CSV and JSON files keep SI and full precision):
/// its column header with the unit people read, and its value in that unit (pressures in
/// bar, areas in mm², volumes in cm³, lengths in mm, factors with three decimals).
pub(super) fn display_variable(study: &Study, i: usize) -> (String, impl Fn(f64) -> String) {
    let v = &study.file.variables[i];
    let si = match v.mode {
        super::spec::VariableMode::Scale => "× base",
        super::spec::VariableMode::Value => study.base.unit(&v.params[0]),
    };
    let (unit, factor, decimals): (&str, f64, usize) = match si {
        "Pa" | "Pa (absolute)" => ("bar", 1e-5, 2),
        "m²" => ("mm²", 1e6, 4),
        "m³" => ("cm³", 1e6, 3),
        "m" => ("mm", 1e3, 2),
        "× base" => ("× base", 1.0, 3),
        "N s/m" => ("N s/m", 1.0, 1),
        "m/s" => ("m/s", 1.0, 4),
        "–" | "" => ("", 1.0, 4),
        other => (other, 1.0, 4),
    };
    let header = if unit.is_empty() {
        v.name.clone()
    } else {
        format!("{} [{unit}]", v.name)
    };
    (header, move |x: f64| format!("{:.*}", decimals, x * factor))
}

/// `{v:e}` for a number, empty for none.
pub(super) fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{v:e}")).unwrap_or_default()
}
