//! Orifice flow laws: the paper's turbulent square root, eqs. (2.5)–(2.6), and a regularised
//! variant with a laminar transition (see `docs/damper.md`, Numerics).
//!
//! Both laws are written as `m = β A(Δp) sqrt(2 ρ_i) s(Δp)` for `Δp = p_i − p_j > 0`
//! (and `m = 0` for `Δp <= 0`: the opposite channel carries the reverse flow), since
//! `ρ_i sqrt(2 Δp / ρ_i) = sqrt(2 ρ_i) sqrt(Δp)`. Only the shape `s(Δp)` differs.

use serde::{Deserialize, Serialize};

/// Default laminar transition pressure of the regularised law, Δp_t [Pa].
pub const DEFAULT_DP_T: f64 = 100.0;

/// Which orifice law the flows use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrificeLaw {
    /// The paper's law, eqs. (2.5)–(2.6): `s(Δp) = sqrt(Δp)`. Its derivative is infinite at
    /// `Δp = 0`, which every flow reversal crosses.
    Exact,
    /// `s(Δp) = Δp / (Δp² + Δp_t²)^(1/4)`: equal to the paper's law for `Δp >> Δp_t`,
    /// linear (laminar) below, so the right-hand side is Lipschitz. The default.
    Regularized {
        /// Laminar transition pressure Δp_t [Pa] (default 100).
        #[schemars(range(min = DP_T_PA.0, max = DP_T_PA.1))]
        dp_t: f64,
    },
}

/// The range of the regularised law's laminar transition pressure `dp_t` [Pa]: 0.1 Pa to
/// 10 MPa (100 bar), around the default's hundreds of pascals; beyond, the law is no
/// orifice (1e300 stalled the integrator at t = 0 with "step size underflow").
pub const DP_T_PA: (f64, f64) = (0.1, 1e7);

impl Default for OrificeLaw {
    fn default() -> Self {
        Self::Regularized { dp_t: DEFAULT_DP_T }
    }
}

impl OrificeLaw {
    /// The flow shape `s(Δp)` [Pa^½] and its derivative `ds/dΔp` [Pa^-½] for `Δp > 0`;
    /// `(0, 0)` for `Δp <= 0` (Heaviside factor of eqs. (2.5)–(2.6)).
    ///
    /// For the exact law the derivative at `Δp → 0⁺` is unbounded; it is returned as is
    /// (finite for every `Δp > 0`).
    #[inline]
    pub fn shape(self, dp: f64) -> (f64, f64) {
        if dp <= 0.0 {
            return (0.0, 0.0);
        }
        match self {
            Self::Exact => {
                let s = dp.sqrt();
                (s, 0.5 / s)
            }
            Self::Regularized { dp_t } => {
                let q = dp * dp + dp_t * dp_t;
                let q14 = q.sqrt().sqrt();
                let s = dp / q14;
                // d/dΔp [Δp q^-1/4] = q^-1/4 − Δp² q^-5/4 / 2 = (Δp²/2 + Δp_t²) q^-5/4
                let ds = (0.5 * dp * dp + dp_t * dp_t) / (q * q14);
                (s, ds)
            }
        }
    }

    /// Checks the law's own parameter: `dp_t` within [`DP_T_PA`].
    pub fn validate(self) -> Result<(), crate::InvalidValue> {
        match self {
            Self::Exact => Ok(()),
            Self::Regularized { dp_t } if (DP_T_PA.0..=DP_T_PA.1).contains(&dp_t) => Ok(()),
            Self::Regularized { dp_t } => Err(crate::InvalidValue::new(
                "dp_t",
                crate::error::positive_value(dp_t),
                format!(
                    "a laminar transition pressure from {:e} to {:e} Pa (the paper's pressures \
                     are bars: 1e5 Pa)",
                    DP_T_PA.0, DP_T_PA.1
                ),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regularized_tends_to_exact_above_transition() {
        let reg = OrificeLaw::Regularized { dp_t: 100.0 };
        for dp in [1e4, 1e5, 1e6] {
            let (se, _) = OrificeLaw::Exact.shape(dp);
            let (sr, _) = reg.shape(dp);
            // s_r / s_e = (1 + (dp_t/dp)²)^(-1/4) ≈ 1 − (dp_t/dp)²/4
            assert!(
                (sr / se - 1.0).abs() < 0.3 * (100.0 / dp).powi(2),
                "dp = {dp}"
            );
        }
    }

    #[test]
    fn regularized_is_linear_near_zero() {
        let dp_t = 100.0;
        let reg = OrificeLaw::Regularized { dp_t };
        let (s, ds) = reg.shape(1e-3);
        assert!((s / 1e-3 - dp_t.powf(-0.5)).abs() < 1e-9);
        assert!((ds - dp_t.powf(-0.5)).abs() < 1e-9);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for law in [OrificeLaw::Exact, OrificeLaw::Regularized { dp_t: 100.0 }] {
            for dp in [0.5, 30.0, 100.0, 2e3, 4e5] {
                let h = dp * 1e-6;
                let fd = (law.shape(dp + h).0 - law.shape(dp - h).0) / (2.0 * h);
                let (_, ds) = law.shape(dp);
                assert!((fd - ds).abs() <= 1e-6 * ds.abs(), "{law:?} dp = {dp}");
            }
        }
    }

    #[test]
    fn no_flow_against_the_pressure_difference() {
        for law in [OrificeLaw::Exact, OrificeLaw::Regularized { dp_t: 100.0 }] {
            assert_eq!(law.shape(0.0), (0.0, 0.0));
            assert_eq!(law.shape(-5e5), (0.0, 0.0));
        }
    }
}
