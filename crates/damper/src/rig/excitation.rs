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
    /// `x = x0 + a sin(2π f t + φ)`: a dyno's sine test as measured, with its mean position
    /// and phase (`qcar fit` estimates the four from the recorded stroke).
    Harmonic {
        /// Mean position x0 [m] (positive in extension).
        offset: f64,
        /// Amplitude a [m].
        amplitude: f64,
        /// Frequency f [Hz].
        frequency: f64,
        /// Phase φ [rad] at t = 0.
        phase: f64,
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
            Self::Harmonic {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                let w = TAU * frequency;
                let (s, c) = (w * t + phase).sin_cos();
                (offset + amplitude * s, amplitude * w * c)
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
            Self::Harmonic {
                amplitude,
                frequency,
                phase,
                ..
            } => {
                let w = TAU * frequency;
                -amplitude * w * w * (w * t + phase).sin()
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
                    return Err(SimError::StrokeBeyondCylinder {
                        time: 0.25 / frequency,
                        x: *amplitude,
                        limit,
                    });
                }
                Ok(())
            }
            Self::Harmonic {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                Self::Sine {
                    amplitude: *amplitude,
                    frequency: *frequency,
                }
                .validate(f64::INFINITY, duration)?;
                for (field, value) in [("offset", *offset), ("phase", *phase)] {
                    if !value.is_finite() {
                        return Err(SimError::Setting(InvalidValue::new(
                            field,
                            value,
                            "a finite number",
                        )));
                    }
                }
                let reach = offset.abs() + amplitude;
                if reach >= limit {
                    // the crest on the side of the offset: sin(2πft + φ) = ±1
                    let target = if *offset >= 0.0 { 0.25 } else { 0.75 };
                    let turns = (target - phase / TAU).rem_euclid(1.0);
                    return Err(SimError::StrokeBeyondCylinder {
                        time: turns / frequency,
                        x: offset.signum() * reach,
                        limit,
                    });
                }
                Ok(())
            }
            Self::Table(table) => {
                // the interpolant is monotone between neighbouring points (shape-preserving,
                // `crate::pchip`), so the points up to `duration` and the stroke at
                // `duration` bound it
                let end = (duration, table.at(duration).0);
                let knots = table.t.iter().copied().zip(table.x.iter().copied());
                for (t, x) in knots.take_while(|&(t, _)| t <= duration).chain([end]) {
                    if x.abs() >= limit {
                        return Err(SimError::StrokeBeyondCylinder { time: t, x, limit });
                    }
                }
                Ok(())
            }
        }
    }
}

/// Smallest time step between two points of a stroke table [s] (1 ns): a rig records at
/// most at some 100 kHz, and a finer spacing would let the secant `Δx/Δt` of two nearby
/// points overflow.
pub const MIN_TABLE_STEP_S: f64 = 1e-9;

/// A measured stroke `x(t)`, interpolated by the monotone cubic Hermite interpolant of
/// Fritsch & Carlson (1980) ([`crate::pchip`]): C¹, so the velocity is continuous — a
/// piecewise-linear stroke would give a velocity with jumps at every sample, which a damper
/// turns into force spikes — and shape-preserving, so the stroke never leaves the range of
/// two neighbouring samples (an unconstrained cubic drove a stroke that stays within 1 cm
/// out of the cylinder). The velocity is the interpolant's derivative. Constant (at the last
/// value, zero velocity) after the last point.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeTable {
    t: Vec<f64>,
    x: Vec<f64>,
    slope: Vec<f64>,
}

impl StrokeTable {
    /// Builds the table from points `(t [s], x [m])`; times start at 0 and increase strictly,
    /// by at least [`MIN_TABLE_STEP_S`]. Errors: the `SimError::Table*` variants, naming the
    /// point ([`SimError::table_point`]).
    pub fn new(points: &[(f64, f64)]) -> Result<Self, SimError> {
        if points.len() < 2 {
            return Err(SimError::TableTooShort(points.len()));
        }
        for (index, &(t, x)) in points.iter().enumerate() {
            if !(t.is_finite() && x.is_finite()) {
                return Err(SimError::TableNonFinite { index, t, x });
            }
            if index > 0 && t <= points[index - 1].0 {
                return Err(SimError::TableNotIncreasing {
                    index,
                    t,
                    prev: points[index - 1].0,
                });
            }
            if t > crate::rig::MAX_DURATION_S {
                return Err(SimError::TableTooLong { index, t });
            }
            if index > 0 && t - points[index - 1].0 < MIN_TABLE_STEP_S {
                return Err(SimError::TableTooClose {
                    index,
                    t,
                    prev: points[index - 1].0,
                });
            }
        }
        if points[0].0 != 0.0 {
            return Err(SimError::TableNotFromZero(points[0].0));
        }
        let t: Vec<f64> = points.iter().map(|p| p.0).collect();
        let x: Vec<f64> = points.iter().map(|p| p.1).collect();
        let slope = crate::pchip::slopes(&t, &x);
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

    /// The shortest interval between two knots [s]: the longest step that cannot jump over
    /// a feature of the record (a stroke at rest for a second, then a 100 ms move).
    pub fn min_spacing(&self) -> f64 {
        self.t
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    }

    /// The interpolant on its interval at `t` (inside `(0, end)`): stroke [m], velocity
    /// [m/s], acceleration [m/s²].
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        let i = self
            .t
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.t[i + 1] - self.t[i];
        let u = ((t - self.t[i]) / h).clamp(0.0, 1.0);
        crate::pchip::hermite(
            self.x[i],
            self.slope[i],
            self.x[i + 1],
            self.slope[i + 1],
            h,
            u,
        )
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
        let (x, v, _) = self.eval(t);
        (x, v)
    }

    /// Second derivative of the interpolant [m/s²] at `t` [s] (piecewise linear, with jumps
    /// at the knots; at a knot, the segment after it); 0 after the last point.
    pub fn acceleration(&self, t: f64) -> f64 {
        let n = self.t.len();
        if t >= self.t[n - 1] {
            return 0.0;
        }
        self.eval(t.max(0.0)).2
    }
}

/// Outputs between two exact evaluations of the sine by [`GridStroke`]. The rotation's
/// rounding grows by about an ulp per output, so the stroke and velocity stay within about
/// `(32 + 4 ω t) ε` of [`Excitation::at`]'s, relative to the amplitude (the `ω t` part is
/// the rounding of `Excitation::at`'s own argument `ω t + φ`, which grows with `t`).
pub const GRID_RESYNC: usize = 32;

/// The stroke and velocity at a run's uniform output times `t_k = k Δt`, for the samples of
/// [`crate::rig::run`]: for the sine excitations each output's `(sin, cos)` of the phase is
/// the previous one rotated by the phase step `ω Δt` (two multiplications and an addition
/// each, instead of a `sin_cos`), evaluated exactly every [`GRID_RESYNC`] outputs and at
/// any output off the grid (the last one when the duration is not a whole number of
/// steps). A measured stroke is interpolated as by [`Excitation::at`].
#[derive(Debug, Clone)]
pub struct GridStroke<'a> {
    kind: GridKind<'a>,
    /// Output interval Δt [s].
    dt: f64,
    /// `sin(ω Δt)`, `cos(ω Δt)` of the sine excitations.
    step: (f64, f64),
    /// The index of the last output (`usize::MAX` before the first), and the sine and
    /// cosine of its phase.
    last: (usize, f64, f64),
}

/// What [`GridStroke`] evaluates: a sine's constants, or a measured stroke.
#[derive(Debug, Clone)]
enum GridKind<'a> {
    /// `x0 + a sin(ω t + φ)` with `ω = 2π f`; `φ = None` for [`Excitation::Sine`] (whose
    /// argument is `ω t` alone).
    Sine {
        /// Mean position x0 [m].
        offset: f64,
        /// Amplitude a [m].
        amplitude: f64,
        /// Angular frequency ω [rad/s].
        w: f64,
        /// Phase φ [rad] at t = 0.
        phase: Option<f64>,
    },
    /// A measured stroke.
    Table(&'a StrokeTable),
}

impl<'a> GridStroke<'a> {
    /// The sampler of `excitation` on the grid `t_k = k dt` (`dt` [s], > 0).
    pub fn new(excitation: &'a Excitation, dt: f64) -> Self {
        let kind = match excitation {
            Excitation::Sine {
                amplitude,
                frequency,
            } => GridKind::Sine {
                offset: 0.0,
                amplitude: *amplitude,
                w: TAU * frequency,
                phase: None,
            },
            Excitation::Harmonic {
                offset,
                amplitude,
                frequency,
                phase,
            } => GridKind::Sine {
                offset: *offset,
                amplitude: *amplitude,
                w: TAU * frequency,
                phase: Some(*phase),
            },
            Excitation::Table(table) => GridKind::Table(table),
        };
        let step = match &kind {
            // the phase step from the frequency as `Excitation::at` forms ω
            GridKind::Sine { w, .. } => (w * dt).sin_cos(),
            GridKind::Table(_) => (0.0, 1.0),
        };
        Self {
            kind,
            dt,
            step,
            last: (usize::MAX, 0.0, 1.0),
        }
    }

    /// Stroke x [m] and velocity v [m/s] at output `k`, time `t` [s] (`k dt`, or an output
    /// off the grid, which is evaluated exactly).
    #[inline]
    pub fn at(&mut self, k: usize, t: f64) -> (f64, f64) {
        let (offset, amplitude, w, phase) = match self.kind {
            GridKind::Sine {
                offset,
                amplitude,
                w,
                phase,
            } => (offset, amplitude, w, phase),
            GridKind::Table(table) => return table.at(t),
        };
        let (kl, s, c) = self.last;
        let (s, c) =
            if kl.wrapping_add(1) == k && !k.is_multiple_of(GRID_RESYNC) && t == k as f64 * self.dt
            {
                let (sd, cd) = self.step;
                (s * cd + c * sd, c * cd - s * sd)
            } else {
                // the same arguments as `Excitation::at`, so the same values
                match phase {
                    None => (w * t).sin_cos(),
                    Some(phase) => (w * t + phase).sin_cos(),
                }
            };
        self.last = (k, s, c);
        match phase {
            None => (amplitude * s, amplitude * w * c),
            Some(_) => (offset + amplitude * s, amplitude * w * c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_stroke_is_the_exact_stroke_to_a_few_ulps_and_exact_at_resyncs() {
        let table = Excitation::Table(
            StrokeTable::new(
                &(0..=200)
                    .map(|k| (f64::from(k) * 0.01, 0.01 * (f64::from(k) * 0.1).sin()))
                    .collect::<Vec<_>>(),
            )
            .unwrap(),
        );
        for excitation in [
            Excitation::Sine {
                amplitude: 0.05,
                frequency: 2.0,
            },
            Excitation::Harmonic {
                offset: 0.004,
                amplitude: 0.03,
                frequency: 7.3,
                phase: 1.1,
            },
            table,
        ] {
            let dt = 1.0 / 4000.0;
            let duration: f64 = 1.999_99; // not a whole number of outputs: the last is off the grid
            let n = (duration / dt - 1e-9).ceil() as usize + 1;
            let mut grid = GridStroke::new(&excitation, dt);
            let (mut worst_x, mut worst_v) = (0.0f64, 0.0f64);
            for k in 0..n {
                let t = (k as f64 * dt).min(duration);
                let (x, v) = grid.at(k, t);
                let (xe, ve) = excitation.at(t);
                if k.is_multiple_of(GRID_RESYNC) || k == n - 1 {
                    assert_eq!((x, v), (xe, ve), "output {k} of {excitation:?}");
                }
                worst_x = worst_x.max((x - xe).abs());
                worst_v = worst_v.max((v - ve).abs());
            }
            // the rotation's rounding (about an ulp per output, 32 outputs) and that of the
            // exact evaluation's own argument ω t + φ (an ulp of up to ω × duration + |φ|)
            let (a, aw, arg) = match &excitation {
                Excitation::Sine {
                    amplitude,
                    frequency,
                } => (
                    *amplitude,
                    amplitude * TAU * frequency,
                    TAU * frequency * duration,
                ),
                Excitation::Harmonic {
                    amplitude,
                    frequency,
                    phase,
                    ..
                } => (
                    *amplitude,
                    amplitude * TAU * frequency,
                    TAU * frequency * duration + phase.abs(),
                ),
                Excitation::Table(_) => (0.0, 0.0, 0.0),
            };
            let bound = (64.0 + 4.0 * arg) * f64::EPSILON;
            assert!(worst_x <= a * bound, "{worst_x:e} for {excitation:?}");
            assert!(worst_v <= aw * bound, "{worst_v:e} for {excitation:?}");
            if a > 0.0 {
                // the rotation is used: not every output is the exact one
                assert!(worst_x > 0.0 || worst_v > 0.0, "{excitation:?}");
            }
        }
    }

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
            // the monotone slopes are first-order accurate near the crests (the harmonic
            // mean of unequal secants): 1.2e-7 m and 2.6e-4 m/s at worst here, against 1e-8
            // and 1e-4 of the unconstrained three-point cubic that could overshoot
            assert!((xs - xt).abs() < 2e-7, "x at {t}");
            assert!((vs - vt).abs() < 4e-4, "v at {t}");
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
        let harmonic = Excitation::Harmonic {
            offset: -0.004,
            amplitude: 0.025,
            frequency: 1.7,
            phase: 2.1,
        };
        for ex in [Excitation::Table(table), sine, harmonic] {
            for t in [0.05, 0.29, 0.31, 0.42, 0.77, 0.99] {
                let d = 1e-6;
                let fd = (ex.at(t + d).1 - ex.at(t - d).1) / (2.0 * d);
                let a = ex.acceleration(t);
                assert!(
                    (fd - a).abs() < 1e-5 * (1.0 + a.abs()),
                    "t = {t}: {fd} vs {a}"
                );
                let fx = (ex.at(t + d).0 - ex.at(t - d).0) / (2.0 * d);
                let v = ex.at(t).1;
                assert!(
                    (fx - v).abs() < 1e-6 * (1.0 + v.abs()),
                    "t = {t}: {fx} vs {v}"
                );
            }
            assert!(ex.acceleration(2.0).abs() < 1e-9 || !matches!(ex, Excitation::Table(_)),);
        }
    }

    #[test]
    fn a_harmonic_is_the_sine_shifted_and_offset() {
        let (a, f, phase, x0) = (0.02, 1.3, 0.7, 0.003);
        let h = Excitation::Harmonic {
            offset: x0,
            amplitude: a,
            frequency: f,
            phase,
        };
        let sine = Excitation::Sine {
            amplitude: a,
            frequency: f,
        };
        // x0 + a sin(ωt + φ) is the phase-free sine φ/ω later
        let shift = phase / (TAU * f);
        for t in [0.0, 0.1, 0.37, 0.9] {
            let (xh, vh) = h.at(t);
            let (xs, vs) = sine.at(t + shift);
            assert!(
                (xh - x0 - xs).abs() < 1e-15 && (vh - vs).abs() < 1e-13,
                "t = {t}"
            );
        }
        // its reach is |x0| + a: 0.19 + 0.01 leaves a 0.195 m cylinder, at the first crest
        let far = Excitation::Harmonic {
            offset: 0.19,
            amplitude: 0.01,
            frequency: 1.0,
            phase: 0.0,
        };
        match far.validate(0.195, 1.0).unwrap_err() {
            SimError::StrokeBeyondCylinder { time, x, .. } => {
                assert!(
                    (time - 0.25).abs() < 1e-12 && (x - 0.2).abs() < 1e-12,
                    "{time} {x}"
                );
            }
            other => panic!("{other}"),
        }
        assert!(h.validate(0.195, 1.0).is_ok());
        let bad = Excitation::Harmonic {
            offset: f64::NAN,
            amplitude: a,
            frequency: f,
            phase,
        };
        assert!(
            bad.validate(0.195, 1.0)
                .unwrap_err()
                .to_string()
                .contains("offset")
        );
    }

    #[test]
    fn a_stroke_never_leaves_the_range_of_its_samples() {
        // issue 11: a stroke within 1 cm drove the piston out of the cylinder
        let table =
            StrokeTable::new(&[(0.0, 0.0), (10.0, 0.0), (10.01, 0.01), (100.0, 0.01)]).unwrap();
        for k in 0..=100_000 {
            let t = 100.0 * f64::from(k) / 100_000.0;
            let (x, _) = table.at(t);
            assert!((0.0..=0.01 + 1e-17).contains(&x), "x({t}) = {x}");
        }
        for t in [10.001, 10.005, 10.009] {
            let d = 1e-7;
            let fd = (table.at(t + d).0 - table.at(t - d).0) / (2.0 * d);
            let v = table.at(t).1;
            assert!(
                (fd - v).abs() < 1e-6 * (1.0 + v.abs()),
                "t = {t}: {fd} vs {v}"
            );
        }
        assert!(Excitation::Table(table).validate(0.0105, 100.0).is_ok());
    }

    #[test]
    fn bad_tables_name_the_point() {
        let e = StrokeTable::new(&[(0.0, 0.0), (0.1, 0.0), (0.1, 0.01)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "point 2: time 0.1 s is not after the previous point's 0.1 s (times must increase strictly)"
        );
        let e = StrokeTable::new(&[(0.0, 0.0), (0.1, f64::NAN)]).unwrap_err();
        assert!(matches!(e, SimError::TableNonFinite { index: 1, .. }));
        assert_eq!(e.table_point(), Some(1));
        assert!(matches!(
            StrokeTable::new(&[(0.0, 0.0)]),
            Err(SimError::TableTooShort(1))
        ));
        // a record of 1e300 s overflowed the sample count (a panic) before any check
        let e = StrokeTable::new(&[(0.0, 0.0), (1e300, 0.01)]).unwrap_err();
        assert_eq!(e.table_point(), Some(1));
        assert!(
            e.to_string().contains("1e300 s") && e.to_string().contains("1e5 s"),
            "{e}"
        );
        let e = StrokeTable::new(&[(0.0, 0.0), (1e-12, 0.0)]).unwrap_err();
        assert!(matches!(e, SimError::TableTooClose { index: 1, .. }), "{e}");
        let e = StrokeTable::new(&[(0.5, 0.0), (1.0, 0.0)]).unwrap_err();
        assert_eq!(e.table_point(), Some(0));
    }

    #[test]
    fn stroke_beyond_the_cylinder_is_an_error_with_time_and_value() {
        let table = StrokeTable::new(&[(0.0, 0.0), (0.5, 0.1), (1.0, 0.25)]).unwrap();
        let e = Excitation::Table(table).validate(0.195, 2.0).unwrap_err();
        match e {
            SimError::StrokeBeyondCylinder { time, x, limit } => {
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
