//! Simple equivalent dampers with no internal states, for quick hard/soft comparisons and
//! analytic tests. Same sign convention as the twin-tube: force positive in rebound
//! (`v > 0`, extension).

use serde::{Deserialize, Serialize};

use crate::error::InvalidValue;
use crate::model::damper::{Damper, DamperJacobian};

fn positive(field: &'static str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    crate::error::check_positive(field, value, format!("a finite value > 0 [{unit}]"))
}

/// The largest linear damping coefficient accepted [N s/m]: 1e7, a hundred times a heavy
/// truck's damper (1e300 stalled the integrator at t = 0).
pub const MAX_LINEAR_C_N_S_M: f64 = 1e7;

/// The largest knee velocity of a piecewise-linear damper [m/s]: 100 (a car's dampers knee
/// at some 0.1 m/s).
pub const MAX_KNEE_M_S: f64 = 100.0;

/// Linear viscous damper `F = c v`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Linear {
    /// Damping coefficient c [N s/m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LINEAR_C_N_S_M))]
    pub c: f64,
}

impl Linear {
    /// A validated linear damper.
    pub fn new(c: f64) -> Result<Self, InvalidValue> {
        positive("c", c, "N s/m")?;
        if c > MAX_LINEAR_C_N_S_M {
            return Err(InvalidValue::new(
                "c",
                crate::error::positive_value(c),
                format!(
                    "a damping coefficient of at most {MAX_LINEAR_C_N_S_M:e} N s/m (a heavy \
                     truck's damper is some 1e5)"
                ),
            ));
        }
        Ok(Self { c })
    }
}

impl Damper for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }
    fn force(&self, _x: f64, v: f64, _s: &[f64]) -> f64 {
        self.c * v
    }
    fn jacobian(&self, _x: f64, _v: f64, _s: &[f64], jac: &mut DamperJacobian) {
        jac.df_dx = 0.0;
        jac.df_dv = self.c;
    }
}

/// Asymmetric piecewise-linear damper: a low-speed slope up to a knee velocity and a
/// high-speed slope beyond it, separately in rebound (`v > 0`) and compression (`v < 0`).
/// Continuous in `v`; force positive in rebound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PiecewiseLinear {
    /// Rebound slope below the knee [N s/m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LINEAR_C_N_S_M))]
    pub rebound_low: f64,
    /// Rebound slope above the knee [N s/m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LINEAR_C_N_S_M))]
    pub rebound_high: f64,
    /// Compression slope below the knee [N s/m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LINEAR_C_N_S_M))]
    pub compression_low: f64,
    /// Compression slope above the knee [N s/m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LINEAR_C_N_S_M))]
    pub compression_high: f64,
    /// Knee velocity, the same magnitude in rebound and compression [m/s].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_KNEE_M_S))]
    pub knee: f64,
}

impl PiecewiseLinear {
    /// Checks every slope and the knee (all > 0).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        positive("rebound_low", self.rebound_low, "N s/m")?;
        positive("rebound_high", self.rebound_high, "N s/m")?;
        positive("compression_low", self.compression_low, "N s/m")?;
        positive("compression_high", self.compression_high, "N s/m")?;
        positive("knee", self.knee, "m/s")?;
        // the linear damper's range for each slope (1e300 stalled the integrator at t = 0)
        for (field, c) in [
            ("rebound_low", self.rebound_low),
            ("rebound_high", self.rebound_high),
            ("compression_low", self.compression_low),
            ("compression_high", self.compression_high),
        ] {
            if c > MAX_LINEAR_C_N_S_M {
                return Err(InvalidValue::new(
                    field,
                    crate::error::positive_value(c),
                    format!("a slope of at most {MAX_LINEAR_C_N_S_M:e} N s/m"),
                ));
            }
        }
        if self.knee > MAX_KNEE_M_S {
            return Err(InvalidValue::new(
                "knee",
                crate::error::positive_value(self.knee),
                "a knee velocity of at most 100 m/s",
            ));
        }
        Ok(())
    }

    /// Force [N] and slope `dF/dv` [N s/m] at stroke velocity `v`.
    #[inline]
    pub fn force_and_slope(&self, v: f64) -> (f64, f64) {
        let (low, high) = if v >= 0.0 {
            (self.rebound_low, self.rebound_high)
        } else {
            (self.compression_low, self.compression_high)
        };
        let speed = v.abs();
        let (magnitude, slope) = if speed <= self.knee {
            (low * speed, low)
        } else {
            (low * self.knee + high * (speed - self.knee), high)
        };
        (magnitude.copysign(v), slope)
    }
}

impl Damper for PiecewiseLinear {
    fn name(&self) -> &'static str {
        "piecewise-linear"
    }
    fn force(&self, _x: f64, v: f64, _s: &[f64]) -> f64 {
        if v == 0.0 {
            return 0.0;
        }
        self.force_and_slope(v).0
    }
    fn jacobian(&self, _x: f64, v: f64, _s: &[f64], jac: &mut DamperJacobian) {
        jac.df_dx = 0.0;
        jac.df_dv = self.force_and_slope(v).1;
    }
    /// The slope changes at `v = 0` (rebound to compression) and at `|v|` = the knee.
    fn n_switching(&self) -> usize {
        3
    }
    /// `[v, v − knee, v + knee]` [m/s].
    fn switching(&self, _x: f64, v: f64, _s: &[f64], g: &mut [f64]) {
        g[..3].copy_from_slice(&[v, v - self.knee, v + self.knee]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asym() -> PiecewiseLinear {
        PiecewiseLinear {
            rebound_low: 3000.0,
            rebound_high: 1000.0,
            compression_low: 1500.0,
            compression_high: 500.0,
            knee: 0.1,
        }
    }

    #[test]
    fn piecewise_is_continuous_at_the_knee_and_asymmetric() {
        let d = asym();
        let below = d.force(0.0, 0.1 - 1e-9, &[]);
        let above = d.force(0.0, 0.1 + 1e-9, &[]);
        assert!((below - above).abs() < 1e-4);
        assert!((d.force(0.0, 0.3, &[]) - (300.0 + 200.0)).abs() < 1e-9);
        assert!((d.force(0.0, -0.3, &[]) + (150.0 + 100.0)).abs() < 1e-9);
    }

    #[test]
    fn equivalents_only_dissipate() {
        let d = asym();
        let l = Linear::new(1500.0).unwrap();
        for i in -100..=100 {
            let v = f64::from(i) * 0.02;
            assert!(d.force(0.0, v, &[]) * v >= 0.0);
            assert!(l.force(0.0, v, &[]) * v >= 0.0);
        }
    }

    #[test]
    fn invalid_equivalents_are_rejected_by_name() {
        let e = Linear::new(0.0).unwrap_err();
        assert_eq!(e.field, "c");
        let mut d = asym();
        d.knee = -1.0;
        let e = d.validate().unwrap_err();
        assert!(e.to_string().contains("`knee` = -1"), "{e}");
    }
}
