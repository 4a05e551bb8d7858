//! What to run on the rig: the imposed stroke, duration, output sampling, analysis window and
//! solver options.

use crate::error::{InvalidValue, SimError};
use crate::model::Damper;
use crate::ode::SolverOptions;
use crate::rig::excitation::Excitation;

/// Default number of output samples per excitation cycle.
pub const DEFAULT_SAMPLES_PER_CYCLE: usize = 2000;

/// What to run on the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSettings {
    /// The imposed stroke.
    pub excitation: Excitation,
    /// Simulated time [s], from t = 0 with the damper at rest.
    pub duration: f64,
    /// Output sample interval [s].
    pub sample_dt: f64,
    /// Start of the analysis window [s]; the window ends at `duration`.
    pub window_start: f64,
    /// Integrator tolerances.
    pub solver: SolverOptions,
}

impl RigSettings {
    /// The paper's experiment: `cycles` periods of `x = a sin(2πft)`, the last one analysed,
    /// [`DEFAULT_SAMPLES_PER_CYCLE`] samples per period.
    pub fn sine(amplitude: f64, frequency: f64, cycles: u32) -> Self {
        let period = 1.0 / frequency;
        Self {
            excitation: Excitation::Sine {
                amplitude,
                frequency,
            },
            duration: f64::from(cycles) * period,
            sample_dt: period / DEFAULT_SAMPLES_PER_CYCLE as f64,
            window_start: f64::from(cycles.saturating_sub(1)) * period,
            solver: SolverOptions::default(),
        }
    }

    /// Number of output samples (including t = 0 and t = duration).
    pub fn n_samples(&self) -> usize {
        (self.duration / self.sample_dt - 1e-9).ceil() as usize + 1
    }

    /// Time of sample `k` [s]; the last sample is exactly at `duration`.
    pub fn sample_time(&self, k: usize) -> f64 {
        (k as f64 * self.sample_dt).min(self.duration)
    }

    /// Checks every setting, and the excitation against the damper's stroke limit.
    pub(crate) fn validate(&self, damper: &dyn Damper) -> Result<(), SimError> {
        let setting = |field, value: f64, allowed: &str| {
            SimError::Setting(InvalidValue::new(field, value, allowed))
        };
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(setting("duration", self.duration, "a finite time > 0 [s]"));
        }
        if !(self.sample_dt.is_finite() && self.sample_dt > 0.0) {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                "a finite interval > 0 [s]",
            ));
        }
        if self.duration / self.sample_dt > 5e7 {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                "at most 5e7 samples over the duration",
            ));
        }
        if !(self.window_start >= 0.0 && self.window_start < self.duration) {
            return Err(setting(
                "window_start",
                self.window_start,
                "a time in [0, duration) [s]",
            ));
        }
        self.solver.validate()?;
        self.excitation
            .validate(damper.stroke_limit(), self.duration)
    }
}
