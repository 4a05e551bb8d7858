//! One output sample of the rig: what [`crate::rig::run`] hands to its sink and the summary
//! accumulates.

/// One output sample of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSample {
    /// Time [s].
    pub t: f64,
    /// Stroke [m], positive in extension.
    pub x: f64,
    /// Stroke velocity [m/s].
    pub v: f64,
    /// Damper force [N], positive in rebound.
    pub force: f64,
    /// Internal states, named by [`crate::Damper::state_names`] (pressures [Pa] for the twin-tube).
    pub states: Vec<f64>,
    /// Diagnostics, named by [`crate::Damper::diagnostic_names`] (flows [kg/s], openings [–]);
    /// empty unless the run computes them ([`crate::rig::run_with_diagnostics`],
    /// [`crate::rig::run_collect`]).
    pub diagnostics: Vec<f64>,
}
