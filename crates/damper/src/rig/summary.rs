//! The results over the analysis window ([`RigSummary`]), accumulated sample by sample
//! ([`SummaryAccumulator`]): peak forces, state extremes, dissipated energy and the model's
//! first validity warning; the oil mass drift comes from the integrator's steps
//! ([`crate::rig::run()`] tracks it).

use crate::model::{Damper, DissipatedEnergy};
use crate::ode::SolverStats;
use crate::rig::sample::RigSample;
use crate::rig::settings::RigSettings;

/// Results over the analysis window.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSummary {
    /// Start and end of the analysis window [s].
    pub window: (f64, f64),
    /// Peak rebound force (largest force) [N].
    pub force_max: f64,
    /// Peak compression force (smallest force, negative) [N].
    pub force_min: f64,
    /// Stroke [m] and velocity [m/s] where the force is largest.
    pub at_force_max: (f64, f64),
    /// Stroke [m] and velocity [m/s] where the force is smallest.
    pub at_force_min: (f64, f64),
    /// Largest value of each internal state over the window.
    pub state_max: Vec<f64>,
    /// Smallest value of each internal state over the window.
    pub state_min: Vec<f64>,
    /// Energy dissipated over the window, `∫ F v dt` [J] (trapezoidal rule on the samples).
    pub energy: f64,
    /// Largest relative change of the total oil mass from its initial value over the whole
    /// run [–], at the integrator's accepted steps (the states it computed; the outputs in
    /// between are interpolated); `None` for models without oil.
    pub oil_mass_drift: Option<f64>,
    /// The first warning of the model about its validity (e.g. cavitation), if any.
    pub warning: Option<String>,
    /// Integrator statistics of the run.
    pub stats: SolverStats,
}

/// Builds a [`RigSummary`] from the samples of a run, one [`SummaryAccumulator::push`] per
/// sample in time order; [`crate::rig::run()`] uses it, and so can any other sink of
/// [`RigSample`]s.
pub struct SummaryAccumulator<'a> {
    damper: &'a dyn Damper,
    summary: RigSummary,
    /// Start of the window, less a margin of 1e-9 sample intervals for rounding [s].
    window_start: f64,
    /// The energy dissipated inside the window.
    energy: DissipatedEnergy,
}

impl<'a> SummaryAccumulator<'a> {
    /// An empty summary of `damper` on the rig of `settings`.
    pub fn new(damper: &'a dyn Damper, settings: &RigSettings) -> Self {
        let n = damper.n_states();
        Self {
            damper,
            summary: RigSummary {
                window: (settings.window_start, settings.duration),
                force_max: f64::NEG_INFINITY,
                force_min: f64::INFINITY,
                at_force_max: (0.0, 0.0),
                at_force_min: (0.0, 0.0),
                state_max: vec![f64::NEG_INFINITY; n],
                state_min: vec![f64::INFINITY; n],
                energy: 0.0,
                oil_mass_drift: None,
                warning: None,
                stats: SolverStats::default(),
            },
            window_start: settings.window_start - 1e-9 * settings.sample_dt,
            energy: DissipatedEnergy::default(),
        }
    }

    /// Adds the next sample (later than the previous one).
    pub fn push(&mut self, sample: &RigSample) {
        let (t, x, v, y) = (sample.t, sample.x, sample.v, &sample.states[..]);
        let summary = &mut self.summary;
        if summary.warning.is_none()
            && let Some(w) = self.damper.state_warning(x, y)
        {
            summary.warning = Some(format!("t = {t:.6} s: {w}"));
        }
        if t >= self.window_start {
            let f = sample.force;
            if f > summary.force_max {
                summary.force_max = f;
                summary.at_force_max = (x, v);
            }
            if f < summary.force_min {
                summary.force_min = f;
                summary.at_force_min = (x, v);
            }
            for ((hi, lo), &s) in summary
                .state_max
                .iter_mut()
                .zip(summary.state_min.iter_mut())
                .zip(y)
            {
                *hi = hi.max(s);
                *lo = lo.min(s);
            }
            self.energy.add(t, f * v);
        }
    }

    /// The summary, with the integrator's statistics of the run and the oil mass drift over
    /// its steps (`None` for a model without oil).
    pub fn finish(self, stats: SolverStats, oil_mass_drift: Option<f64>) -> RigSummary {
        RigSummary {
            stats,
            oil_mass_drift,
            energy: self.energy.joules(),
            ..self.summary
        }
    }
}
