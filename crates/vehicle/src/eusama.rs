//! The plate motion of a EUSAMA suspension test rig (road-holding test).
//!
//! On the rig the wheel stands on a plate driven by an eccentric at a fixed stroke (usually
//! ±3 mm); the drive is brought to about 25 Hz, switched off, and the frequency runs down
//! through wheel hop (10–15 Hz) towards a low end frequency (2–5 Hz in use; no public primary
//! source fixes it, so it is a parameter here). The rig's result, `EUSAMA % = F_min / F_static ·
//! 100`, is computed from the simulated tyre force by the runner, not here.
//!
//! The plate moves as `z(t) = amplitude · sin φ(t)` with `φ(0) = 0` and `φ` the exact integral
//! of `2π f(t)`:
//! - linear sweep `f(t) = f0 + (f1 − f0) t/T`, `φ = 2π (f0 t + (f1 − f0) t² / (2T))`;
//! - exponential sweep `f(t) = f0 (f1/f0)^(t/T)`, `φ = 2π f0 T ((f1/f0)^(t/T) − 1) / ln(f1/f0)`.
//!
//! Outside the sweep:
//! - before t = 0 the plate runs steadily at `f_start_hz` (`φ = 2π f0 t`), the state of the
//!   real rig before its drive is switched off, so a run may start at negative time to settle;
//! - after t = T the plate **stops**: it holds `z(T)` with zero velocity and acceleration.
//!   The stop is abrupt (the velocity jumps from `2π f1 · amplitude · cos φ(T)` to 0, at most
//!   0.038 m/s for ±3 mm at 2 Hz); end the analysis at T.

use std::f64::consts::TAU;

use damper::InvalidValue;
use serde::{Deserialize, Serialize};

use crate::error::check_positive;

/// How the drive frequency runs from `f_start_hz` to `f_end_hz`.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Sweep {
    /// Frequency linear in time, `f(t) = f0 + (f1 − f0) t/T`.
    #[default]
    Linear,
    /// Frequency exponential in time (constant sweep rate in octaves per second),
    /// `f(t) = f0 (f1/f0)^(t/T)`.
    Exponential,
}

/// Highest plate frequency of a run [Hz]: four times the test's 25 Hz start, far above
/// wheel hop, and at least 10 samples a cycle at the lowest sample rate (1 kHz). A
/// `f_start_hz` of 1e6 failed inside the integrator without naming the field.
pub const MAX_FREQUENCY_HZ: f64 = 100.0;

/// Largest plate amplitude [m] (0.1 m, some 30 times the test's ±3 mm).
pub const MAX_AMPLITUDE_M: f64 = 0.1;

/// Longest run-down [s]: 1e5 (the test's is 20 s).
pub const MAX_DURATION_S: f64 = 1e5;

/// Description of a EUSAMA rig run, as read from a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EusamaSpec {
    /// Plate amplitude, half the stroke [m] (default 3e-3, the usual ±3 mm), finite and > 0.
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_AMPLITUDE_M))]
    pub amplitude_m: f64,
    /// Frequency at the start of the run-down f0 [Hz] (default 25), finite and > 0.
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_FREQUENCY_HZ))]
    pub f_start_hz: f64,
    /// Frequency at the end of the run-down f1 [Hz] (default 2), finite, > 0 and at most
    /// `f_start_hz` (the drive runs down).
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_FREQUENCY_HZ))]
    pub f_end_hz: f64,
    /// Duration of the run-down T [s] (default 20), finite and > 0.
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_DURATION_S))]
    pub duration_s: f64,
    /// Shape of the sweep (default linear).
    pub sweep: Sweep,
}

impl Default for EusamaSpec {
    fn default() -> Self {
        Self {
            amplitude_m: 3e-3,
            f_start_hz: 25.0,
            f_end_hz: 2.0,
            duration_s: 20.0,
            sweep: Sweep::Linear,
        }
    }
}

/// The validated plate motion of a EUSAMA run (see the module docs for the formulas).
#[derive(Debug, Clone, PartialEq)]
pub struct EusamaPlate {
    /// Amplitude [m].
    amplitude: f64,
    /// Start frequency f0 [Hz].
    f_start: f64,
    /// End frequency f1 [Hz].
    f_end: f64,
    /// Duration T [s].
    duration: f64,
    /// Sweep shape.
    sweep: Sweep,
    /// ln(f1/f0) [–], for the exponential sweep.
    ln_ratio: f64,
}

impl EusamaPlate {
    /// Validates `spec` and returns the plate motion.
    ///
    /// # Errors
    ///
    /// A [`InvalidValue`] naming the first invalid field, its value and what is allowed.
    pub fn new(spec: &EusamaSpec) -> Result<Self, InvalidValue> {
        check_positive("amplitude_m", spec.amplitude_m, "[m]")?;
        check_positive("f_start_hz", spec.f_start_hz, "[Hz]")?;
        check_positive("f_end_hz", spec.f_end_hz, "[Hz]")?;
        check_positive("duration_s", spec.duration_s, "[s]")?;
        for (field, f) in [("f_start_hz", spec.f_start_hz), ("f_end_hz", spec.f_end_hz)] {
            if f > MAX_FREQUENCY_HZ {
                return Err(InvalidValue::new(
                    field,
                    damper::error::positive_value(f),
                    format!(
                        "a plate frequency of at most {MAX_FREQUENCY_HZ} [Hz] (the test starts \
                         at 25 Hz; wheel hop is some 10–15 Hz)"
                    ),
                ));
            }
        }
        if spec.duration_s > MAX_DURATION_S {
            return Err(InvalidValue::new(
                "duration_s",
                damper::error::positive_value(spec.duration_s),
                format!(
                    "a run-down of at most {MAX_DURATION_S:e} s (the test's is 20 s; a scenario \
                     holds at most 1e8 samples, 1e5 s at its lowest rate)"
                ),
            ));
        }
        if spec.amplitude_m > MAX_AMPLITUDE_M {
            return Err(InvalidValue::new(
                "amplitude_m",
                damper::error::positive_value(spec.amplitude_m),
                format!(
                    "a plate amplitude of at most {MAX_AMPLITUDE_M} [m] (the test's is 3e-3 m)"
                ),
            ));
        }
        if spec.f_end_hz > spec.f_start_hz {
            // the rig's drive is switched off at f_start and runs down: an upward sweep is
            // another test (equal frequencies, a steady sine, are allowed)
            return Err(InvalidValue::new(
                "f_end_hz",
                spec.f_end_hz,
                format!(
                    "at most f_start_hz = {} [Hz] (the EUSAMA drive runs down, from f_start_hz \
                     to f_end_hz)",
                    spec.f_start_hz
                ),
            ));
        }
        Ok(Self {
            amplitude: spec.amplitude_m,
            f_start: spec.f_start_hz,
            f_end: spec.f_end_hz,
            duration: spec.duration_s,
            sweep: spec.sweep,
            ln_ratio: libm::log(spec.f_end_hz / spec.f_start_hz),
        })
    }

    /// Plate amplitude, half the stroke [m].
    pub fn amplitude_m(&self) -> f64 {
        self.amplitude
    }

    /// Duration of the sweep T [s].
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The highest drive frequency of the run, max(f_start, f_end) [Hz].
    pub fn max_frequency_hz(&self) -> f64 {
        self.f_start.max(self.f_end)
    }

    /// Instantaneous drive frequency `(1/2π) dφ/dt` [Hz] at time `t` [s]: `f_start_hz`
    /// before 0, the sweep on [0, T], 0 after T (the plate has stopped).
    pub fn frequency(&self, t: f64) -> f64 {
        if t < 0.0 {
            self.f_start
        } else if t > self.duration {
            0.0
        } else {
            self.sweep_frequency(t)
        }
    }

    /// Phase angle φ(t) [rad] of the plate, `z = amplitude · sin φ`: `2π f_start_hz · t`
    /// before 0, the sweep's exact integral on [0, T], held at φ(T) after T (the plate has
    /// stopped). For lock-in demodulation of a response against the plate motion.
    pub fn phase_rad(&self, t: f64) -> f64 {
        if t < 0.0 {
            TAU * self.f_start * t
        } else {
            self.phase(t.min(self.duration))
        }
    }

    /// Position z [m] (positive up), velocity ż [m/s] and acceleration z̈ [m/s²] of the plate
    /// at time `t` [s]. After T the plate holds z(T) at rest.
    pub fn position(&self, t: f64) -> (f64, f64, f64) {
        if t > self.duration {
            let (z, _, _) = self.position(self.duration);
            return (z, 0.0, 0.0);
        }
        // ż = A cos φ · φ̇, z̈ = −A sin φ · φ̇² + A cos φ · φ̈, φ̇ = 2π f, φ̈ = 2π ḟ.
        let (phase, f, df) = if t < 0.0 {
            (TAU * self.f_start * t, self.f_start, 0.0)
        } else {
            (self.phase(t), self.sweep_frequency(t), self.sweep_rate(t))
        };
        // one argument reduction for both (bit for bit `libm::sin`, `libm::cos`: tested)
        let (sin, cos) = libm::sincos(phase);
        let omega = TAU * f;
        (
            self.amplitude * sin,
            self.amplitude * cos * omega,
            -self.amplitude * sin * omega * omega + self.amplitude * cos * TAU * df,
        )
    }

    /// f(t) [Hz] of the sweep, t in [0, T].
    fn sweep_frequency(&self, t: f64) -> f64 {
        match self.sweep {
            Sweep::Linear => self.f_start + (self.f_end - self.f_start) * t / self.duration,
            Sweep::Exponential => self.f_start * libm::exp(self.ln_ratio * t / self.duration),
        }
    }

    /// df/dt [Hz/s] of the sweep, t in [0, T].
    fn sweep_rate(&self, t: f64) -> f64 {
        match self.sweep {
            Sweep::Linear => (self.f_end - self.f_start) / self.duration,
            Sweep::Exponential => self.sweep_frequency(t) * self.ln_ratio / self.duration,
        }
    }

    /// φ(t) [rad] = ∫₀ᵗ 2π f dt, t in [0, T].
    fn phase(&self, t: f64) -> f64 {
        let cycles = match self.sweep {
            Sweep::Linear => {
                self.f_start * t + 0.5 * (self.f_end - self.f_start) * t * t / self.duration
            }
            Sweep::Exponential => {
                // f0 T (r^(t/T) − 1)/ln r, written with expm1 so that r → 1 stays exact.
                let x = self.ln_ratio * t / self.duration;
                if x == 0.0 {
                    self.f_start * t
                } else {
                    self.f_start * t * libm::expm1(x) / x
                }
            }
        };
        TAU * cycles
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn libms_sincos_is_bit_for_bit_its_sin_and_cos() {
        // the plate's phases: up to 2π · 25 Hz · 20 s and beyond, and negative (before 0)
        let mut x = -50.0f64;
        while x < 5000.0 {
            let (s, c) = libm::sincos(x);
            assert_eq!(s.to_bits(), libm::sin(x).to_bits(), "sin {x}");
            assert_eq!(c.to_bits(), libm::cos(x).to_bits(), "cos {x}");
            x += 0.000_731;
        }
    }

    #[test]
    fn phase_is_the_integral_of_the_frequency() {
        for sweep in [Sweep::Linear, Sweep::Exponential] {
            let plate = EusamaPlate::new(&EusamaSpec {
                sweep,
                ..EusamaSpec::default()
            })
            .expect("valid spec");
            // Simpson's rule of 2π f over [0, t].
            let t = 13.7;
            let n = 2000;
            let h = t / f64::from(n);
            let mut sum = plate.sweep_frequency(0.0) + plate.sweep_frequency(t);
            for i in 1..n {
                let w = if i % 2 == 1 { 4.0 } else { 2.0 };
                sum += w * plate.sweep_frequency(f64::from(i) * h);
            }
            let integral = TAU * sum * h / 3.0;
            assert!(
                (plate.phase(t) - integral).abs() < 1e-9 * integral,
                "{sweep:?}: {} vs {integral}",
                plate.phase(t)
            );
        }
    }

    #[test]
    fn equal_start_and_end_frequency_is_a_steady_sine() {
        let plate = EusamaPlate::new(&EusamaSpec {
            f_start_hz: 10.0,
            f_end_hz: 10.0,
            sweep: Sweep::Exponential,
            ..EusamaSpec::default()
        })
        .expect("valid spec");
        let t = 1.0 / 40.0; // quarter period: sin = 1
        assert!((plate.position(t).0 - 3e-3).abs() < 1e-15);
        for t in [-0.3, 0.01, 0.7, 25.0] {
            let z = plate.position(t).0;
            assert!(
                (z - 3e-3 * libm::sin(plate.phase_rad(t))).abs() < 1e-15,
                "t = {t}"
            );
        }
    }
}
