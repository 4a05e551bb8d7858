//! Kinematic excitations of the rig: the paper's harmonic stroke and replayed measured
//! strokes.

use std::f64::consts::TAU;

use crate::error::{InvalidValue, SimError};

/// Where the rig's piston is at time t.
#[derive(Debug, Clone, PartialEq)]
pub enum Excitation {
    /// `x = a sin(2π f t)`, the paper's kinematic excitation (Sec. 2, after eq. (2.10)).
    Sine {
        /// Amplitude a [m].
        amplitude: f64,
        /// Frequency f [Hz].
        frequency: f64,
    },
    /// A measured stroke, interpolated (see [`StrokeTable`]).
    Table(StrokeTable),
}

impl Excitation {
    /// Stroke x [m] and stroke velocity v [m/s] at time `t` [s].
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            Self::Sine {
                amplitude,
                frequency,
            } => {
                let w = TAU * frequency;
                let (s, c) = (w * t).sin_cos();
                (amplitude * s, amplitude * w * c)
            }
            Self::Table(table) => table.at(t),
        }
    }

    /// Stroke acceleration `d²x/dt²` [m/s²] at time `t` [s] (for the integrator's `∂f/∂t`).
    #[inline]
    pub fn acceleration(&self, t: f64) -> f64 {
        match self {
            Self::Sine {
                amplitude,
                frequency,
            } => {
                let w = TAU * frequency;
                -amplitude * w * w * (w * t).sin()
            }
            Self::Table(table) => table.acceleration(t),
        }
    }

    /// Checks the settings and that the stroke stays inside `|x| < limit` over
    /// `[0, duration]`; the error names the time and value where it does not.
    pub fn validate(&self, limit: f64, duration: f64) -> Result<(), SimError> {
        match self {
            Self::Sine {
                amplitude,
                frequency,
            } => {
                if !(amplitude.is_finite() && *amplitude > 0.0) {
                    return Err(SimError::Setting(InvalidValue::new(
                        "amplitude",
                        *amplitude,
                        "a finite amplitude > 0 [m]",
                    )));
                }
                if !(frequency.is_finite() && *frequency > 0.0) {
                    return Err(SimError::Setting(InvalidValue::new(
                        "frequency",
                        *frequency,
                        "a finite frequency > 0 [Hz]",
                    )));
                }
                if *amplitude >= limit {
                    // first crest of the sine
                    return Err(SimError::StrokeExceeded {
                        time: 0.25 / frequency,
                        x: *amplitude,
                        limit,
                    });
                }
                Ok(())
            }
            Self::Table(table) => {
                for (&t, &x) in table.t.iter().zip(&table.x) {
                    if t > duration {
                        break;
                    }
                    if x.abs() >= limit {
                        return Err(SimError::StrokeExceeded { time: t, x, limit });
                    }
                }
                // the cubic may overshoot between knots: check it on a fine grid
                let n = (table.t.len() * 8).max(64);
                let t_end = duration.min(table.end_time());
                for k in 0..=n {
                    let t = t_end * k as f64 / n as f64;
                    let (x, _) = table.at(t);
                    if x.abs() >= limit {
                        return Err(SimError::StrokeExceeded { time: t, x, limit });
                    }
                }
                Ok(())
            }
        }
    }
}

/// Why a stroke table was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Fewer than two points.
    #[error("a stroke table needs at least 2 points, got {0}")]
    TooShort(usize),
    /// A non-finite time or stroke.
    #[error("point {index}: time and stroke must be finite numbers (t = {t}, x = {x})")]
    NonFinite {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
        /// Its stroke [m].
        x: f64,
    },
    /// Times not strictly increasing.
    #[error(
        "point {index}: time {t} s is not after the previous point's {prev} s (times must increase strictly)"
    )]
    NotIncreasing {
        /// Index of the point (0-based).
        index: usize,
        /// Its time [s].
        t: f64,
        /// The previous time [s].
        prev: f64,
    },
    /// The first time is not 0.
    #[error("the first point must be at t = 0 s, got {0} s")]
    NotFromZero(f64),
}

/// A measured stroke `x(t)`, interpolated by a C¹ cubic Hermite spline whose slopes are
/// the three-point (non-uniform) derivative estimates, so the velocity is continuous — a
/// piecewise-linear stroke would give a velocity with jumps at every sample, which a
/// damper turns into force spikes. Constant (at the last value, zero velocity) after the
/// last point.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeTable {
    t: Vec<f64>,
    x: Vec<f64>,
    slope: Vec<f64>,
}

impl StrokeTable {
    /// Builds the table from points `(t [s], x [m])`; times start at 0 and increase strictly.
    pub fn new(points: &[(f64, f64)]) -> Result<Self, TableError> {
        if points.len() < 2 {
            return Err(TableError::TooShort(points.len()));
        }
        for (index, &(t, x)) in points.iter().enumerate() {
            if !(t.is_finite() && x.is_finite()) {
                return Err(TableError::NonFinite { index, t, x });
            }
            if index > 0 && t <= points[index - 1].0 {
                return Err(TableError::NotIncreasing {
                    index,
                    t,
                    prev: points[index - 1].0,
                });
            }
        }
        if points[0].0 != 0.0 {
            return Err(TableError::NotFromZero(points[0].0));
        }
        let t: Vec<f64> = points.iter().map(|p| p.0).collect();
        let x: Vec<f64> = points.iter().map(|p| p.1).collect();
        let n = t.len();
        let mut slope = vec![0.0; n];
        let secant = |i: usize| (x[i + 1] - x[i]) / (t[i + 1] - t[i]);
        slope[0] = secant(0);
        slope[n - 1] = secant(n - 2);
        for i in 1..n - 1 {
            let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
            slope[i] = (h1 * secant(i - 1) + h0 * secant(i)) / (h0 + h1);
        }
        Ok(Self { t, x, slope })
    }

    /// Time of the last point [s].
    pub fn end_time(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The knot times [s].
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// Stroke [m] and velocity [m/s] at `t` [s].
    pub fn at(&self, t: f64) -> (f64, f64) {
        let n = self.t.len();
        if t >= self.t[n - 1] {
            return (self.x[n - 1], 0.0);
        }
        if t <= 0.0 {
            return (self.x[0], self.slope[0]);
        }
        let i = self.t.partition_point(|&ti| ti <= t) - 1;
        let h = self.t[i + 1] - self.t[i];
        let u = (t - self.t[i]) / h;
        let (u2, u3) = (u * u, u * u * u);
        let (x0, x1, m0, m1) = (
            self.x[i],
            self.x[i + 1],
            self.slope[i] * h,
            self.slope[i + 1] * h,
        );
        let x = (2.0 * u3 - 3.0 * u2 + 1.0) * x0
            + (u3 - 2.0 * u2 + u) * m0
            + (-2.0 * u3 + 3.0 * u2) * x1
            + (u3 - u2) * m1;
        let dx = (6.0 * u2 - 6.0 * u) * x0
            + (3.0 * u2 - 4.0 * u + 1.0) * m0
            + (-6.0 * u2 + 6.0 * u) * x1
            + (3.0 * u2 - 2.0 * u) * m1;
        (x, dx / h)
    }

    /// Second derivative of the spline [m/s²] at `t` [s] (piecewise linear, with jumps at
    /// the knots; at a knot, the segment after it); 0 after the last point.
    pub fn acceleration(&self, t: f64) -> f64 {
        let n = self.t.len();
        if t >= self.t[n - 1] {
            return 0.0;
        }
        let i = if t <= 0.0 {
            0
        } else {
            self.t.partition_point(|&ti| ti <= t) - 1
        };
        let h = self.t[i + 1] - self.t[i];
        let u = ((t - self.t[i]) / h).max(0.0);
        let (x0, x1, m0, m1) = (
            self.x[i],
            self.x[i + 1],
            self.slope[i] * h,
            self.slope[i + 1] * h,
        );
        let ddx = (12.0 * u - 6.0) * x0
            + (6.0 * u - 4.0) * m0
            + (-12.0 * u + 6.0) * x1
            + (6.0 * u - 2.0) * m1;
        ddx / (h * h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_reproduces_a_sampled_sine() {
        let (a, f) = (0.02, 2.0);
        let pts: Vec<(f64, f64)> = (0..=1000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, a * (TAU * f * t).sin())
            })
            .collect();
        let table = StrokeTable::new(&pts).unwrap();
        let sine = Excitation::Sine {
            amplitude: a,
            frequency: f,
        };
        for k in 1..997 {
            let t = k as f64 * 1e-3 + 3.3e-4;
            let (xs, vs) = sine.at(t);
            let (xt, vt) = table.at(t);
            assert!((xs - xt).abs() < 1e-8, "x at {t}");
            assert!((vs - vt).abs() < 1e-4, "v at {t}");
        }
    }

    #[test]
    fn acceleration_is_the_derivative_of_the_velocity() {
        let table =
            StrokeTable::new(&[(0.0, 0.0), (0.3, 0.02), (0.5, -0.01), (1.0, 0.03)]).unwrap();
        let sine = Excitation::Sine {
            amplitude: 0.05,
            frequency: 2.0,
        };
        for ex in [Excitation::Table(table), sine] {
            for t in [0.05, 0.29, 0.31, 0.42, 0.77, 0.99] {
                let d = 1e-6;
                let fd = (ex.at(t + d).1 - ex.at(t - d).1) / (2.0 * d);
                let a = ex.acceleration(t);
                assert!(
                    (fd - a).abs() < 1e-5 * (1.0 + a.abs()),
                    "t = {t}: {fd} vs {a}"
                );
            }
            assert!(ex.acceleration(2.0).abs() < 1e-9 || matches!(ex, Excitation::Sine { .. }));
        }
    }

    #[test]
    fn bad_tables_name_the_point() {
        let e = StrokeTable::new(&[(0.0, 0.0), (0.1, 0.0), (0.1, 0.01)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "point 2: time 0.1 s is not after the previous point's 0.1 s (times must increase strictly)"
        );
        let e = StrokeTable::new(&[(0.0, 0.0), (0.1, f64::NAN)]).unwrap_err();
        assert!(matches!(e, TableError::NonFinite { index: 1, .. }));
        assert!(matches!(
            StrokeTable::new(&[(0.0, 0.0)]),
            Err(TableError::TooShort(1))
        ));
    }

    #[test]
    fn stroke_beyond_the_cylinder_is_an_error_with_time_and_value() {
        let table = StrokeTable::new(&[(0.0, 0.0), (0.5, 0.1), (1.0, 0.25)]).unwrap();
        let e = Excitation::Table(table).validate(0.195, 2.0).unwrap_err();
        match e {
            SimError::StrokeExceeded { time, x, limit } => {
                assert!(x.abs() >= 0.195 && time > 0.5 && time <= 1.0);
                assert_eq!(limit, 0.195);
            }
            other => panic!("{other}"),
        }
        let sine = Excitation::Sine {
            amplitude: 0.2,
            frequency: 1.0,
        };
        assert!(
            sine.validate(0.195, 1.0)
                .unwrap_err()
                .to_string()
                .contains("x = 0.2 m")
        );
    }
}
