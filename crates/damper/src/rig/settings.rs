//! What to run on the rig: the imposed stroke, duration, output sampling, analysis window and
//! solver options.

use crate::error::{InvalidValue, SimError};
use crate::model::Damper;
use crate::ode::SolverOptions;
use crate::rig::excitation::{Excitation, StrokeTable};

/// Default number of output samples per excitation cycle.
pub const DEFAULT_SAMPLES_PER_CYCLE: usize = 2000;

/// Fewest output samples in the analysis window (the same 8 that a sine needs per cycle):
/// peaks, pressures and the energy of a window of one or two samples would be noise.
pub const MIN_WINDOW_SAMPLES: usize = 8;

/// Integrator steps allowed per simulated second of a rig run, beyond the default
/// 10 million in all: a measured stroke at 10 kHz takes some 46 000 steps per second (one or
/// more per sample interval, where the stroke's acceleration jumps), so a fixed budget
/// stopped a 500 s record at 215 s. Four times that still stops a runaway solve.
pub const MAX_STEPS_PER_S: f64 = 200_000.0;

/// The shortest largest step a stroke table imposes [s]: 5 steps of the budget's
/// [`MAX_STEPS_PER_S`], so that a record with two points a nanosecond apart still runs
/// within its step budget.
pub const MIN_TABLE_MAX_STEP_S: f64 = 5.0 / MAX_STEPS_PER_S;

/// Longest rig run [s]: 10⁵ s (about 28 h), far beyond any dyno record (a 500 s stroke at
/// 10 kHz is a long one). Bounds the work of a run, whose step budget grows with its
/// duration: a sine of 1e-20 Hz would otherwise integrate for ever.
pub const MAX_DURATION_S: f64 = 1e5;

/// Most output samples of a rig run: 5e7 (a 500 s stroke record at 10 kHz is 5e6).
pub const MAX_SAMPLES: usize = 50_000_000;

/// The step budget of a rig run of `duration` [s]: the default `max_steps`, or
/// [`MAX_STEPS_PER_S`] per simulated second if that is more.
pub fn step_budget(duration: f64) -> usize {
    let scaled = (duration * MAX_STEPS_PER_S).ceil();
    let default = SolverOptions::default().max_steps;
    if scaled.is_finite() && scaled > default as f64 {
        // bounded by the 5e7 samples of `validate` times the rate of a short duration
        scaled.min(usize::MAX as f64) as usize
    } else {
        default
    }
}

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
            solver: SolverOptions {
                max_steps: step_budget(f64::from(cycles) * period),
                ..SolverOptions::default()
            },
        }
    }

    /// Replays the measured stroke `table` to its last point, sampled every `sample_dt` [s],
    /// analysed from `window_start` [s]; the step budget scales with the record's length
    /// ([`step_budget`]).
    ///
    /// The integrator's step is at most the table's shortest knot interval
    /// ([`StrokeTable::min_spacing`], but not below [`MIN_TABLE_MAX_STEP_S`]): an adaptive
    /// step grown over a second of rest would otherwise jump over the move that follows (9
    /// steps for 2 s, the move never seen, peak force 0).
    pub fn stroke(table: StrokeTable, sample_dt: f64, window_start: f64) -> Self {
        let duration = table.end_time();
        let max_step = table.min_spacing().max(MIN_TABLE_MAX_STEP_S);
        Self {
            excitation: Excitation::Table(table),
            duration,
            sample_dt,
            window_start,
            solver: SolverOptions {
                max_steps: step_budget(duration),
                max_step: Some(max_step),
                ..SolverOptions::default()
            },
        }
    }

    /// Number of output samples in the analysis window `[window_start, duration]`.
    pub fn window_samples(&self) -> usize {
        let first = (self.window_start / self.sample_dt - 1e-9).ceil().max(0.0) as usize;
        self.n_samples().saturating_sub(first)
    }

    /// Number of output samples (including t = 0 and t = duration).
    pub fn n_samples(&self) -> usize {
        // saturating: a duration the checks refuse must not overflow before they run
        ((self.duration / self.sample_dt - 1e-9).ceil() as usize).saturating_add(1)
    }

    /// Time of sample `k` [s]; the last sample is exactly at `duration`.
    pub fn sample_time(&self, k: usize) -> f64 {
        (k as f64 * self.sample_dt).min(self.duration)
    }

    /// Checks the duration, the solver options and the excitation against the damper's
    /// stroke limit: what a run needs whatever its output times.
    pub(crate) fn validate_run(&self, damper: &dyn Damper) -> Result<(), SimError> {
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= MAX_DURATION_S) {
            return Err(SimError::Setting(InvalidValue::new(
                "duration",
                self.duration,
                format!("a time > 0 and at most {MAX_DURATION_S:e} s"),
            )));
        }
        self.solver.validate()?;
        self.excitation
            .validate(damper.stroke_limit(), self.duration)
    }

    /// Checks every setting, and the excitation against the damper's stroke limit.
    pub(crate) fn validate(&self, damper: &dyn Damper) -> Result<(), SimError> {
        let setting = |field, value: f64, allowed: &str| {
            SimError::Setting(InvalidValue::new(field, value, allowed))
        };
        self.validate_run(damper)?;
        if !(self.sample_dt.is_finite() && self.sample_dt > 0.0) {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                "a finite interval > 0 [s]",
            ));
        }
        if self.duration / self.sample_dt > MAX_SAMPLES as f64 {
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
        if self.window_samples() < MIN_WINDOW_SAMPLES {
            return Err(setting(
                "sample_dt",
                self.sample_dt,
                &format!(
                    "at most {} s: at least {MIN_WINDOW_SAMPLES} samples in the analysis window \
                     [{}, {}] s",
                    (self.duration - self.window_start) / MIN_WINDOW_SAMPLES as f64,
                    self.window_start,
                    self.duration
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TwinTube;

    #[test]
    fn the_step_budget_grows_with_the_record() {
        // issue 11: a 500 s stroke at 10 kHz took ~46 500 steps per second and stopped at
        // 215 s on the fixed 10 million
        let table = StrokeTable::new(&[(0.0, 0.0), (500.0, 0.0)]).unwrap();
        let s = RigSettings::stroke(table, 1e-4, 499.5);
        assert!(s.solver.max_steps as f64 >= 500.0 * 46_500.0 * 2.0);
        assert_eq!(step_budget(1.0), SolverOptions::default().max_steps);
        assert_eq!(RigSettings::sine(0.05, 2.0, 4).solver.max_steps, 10_000_000);
    }

    #[test]
    fn a_window_needs_eight_samples() {
        let table = StrokeTable::new(&[(0.0, 0.0), (1.0, 0.01), (2.0, 0.0)]).unwrap();
        let damper = TwinTube::paper();
        // one sample per second, a 0.5 s window: at most one sample in it
        let s = RigSettings::stroke(table.clone(), 1.0, 1.5);
        let e = s.validate(&damper).unwrap_err().to_string();
        assert!(
            e.contains("at least 8 samples in the analysis window"),
            "{e}"
        );
        let s = RigSettings::stroke(table, 0.5 / 8.0, 1.5);
        assert_eq!(s.window_samples(), 9);
        assert!(s.validate(&damper).is_ok());
        let mut sine = RigSettings::sine(0.05, 2.0, 4);
        sine.sample_dt = 0.5 / 8.0;
        assert!(sine.validate(&damper).is_ok(), "8 samples per cycle pass");
    }
}
