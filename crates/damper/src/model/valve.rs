//! Pressure-opened valve areas, eqs. (2.8)–(2.9).

use std::f64::consts::FRAC_2_PI;

/// `ϑ(Δp, pk) = (2/π) arctan(µ (Δp − pk)) H(Δp − pk)` and its derivative `dϑ/dΔp` [1/Pa],
/// eq. (2.9). Rises from 0 at `Δp = pk` towards 1.
#[inline]
pub fn theta(dp: f64, pk: f64, mu: f64) -> (f64, f64) {
    let e = dp - pk;
    if e <= 0.0 {
        return (0.0, 0.0);
    }
    let u = mu * e;
    (FRAC_2_PI * u.atan(), FRAC_2_PI * mu / (1.0 + u * u))
}

/// One valve channel (one flow direction) of eq. (2.8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    /// Permanently open area Aconst [m²].
    pub a_const: f64,
    /// Maximum variable area Amax [m²].
    pub a_max: f64,
}

/// Shared opening law of every channel, eqs. (2.8)–(2.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpeningLaw {
    /// Fraction opening from Δp = 0, δ1 [–].
    pub delta1: f64,
    /// Fraction opening from Δp = pk, δ2 [–].
    pub delta2: f64,
    /// Critical pressure difference pk [Pa].
    pub pk: f64,
    /// Disc compliance µ [1/Pa].
    pub mu: f64,
}

impl OpeningLaw {
    /// Opened fraction of the variable area, `δ1 ϑ(Δp, 0) + δ2 ϑ(Δp, pk)` in [0, 1), and its
    /// derivative [1/Pa], eq. (2.8).
    #[inline]
    pub fn opening(&self, dp: f64) -> (f64, f64) {
        let (t1, d1) = theta(dp, 0.0, self.mu);
        let (t2, d2) = theta(dp, self.pk, self.mu);
        (
            self.delta1 * t1 + self.delta2 * t2,
            self.delta1 * d1 + self.delta2 * d2,
        )
    }
}

impl Valve {
    /// Flow area `A(Δp) = Aconst + Amax [δ1 ϑ(Δp, 0) + δ2 ϑ(Δp, pk)]` [m²] and `dA/dΔp`
    /// [m²/Pa], eq. (2.8).
    #[inline]
    pub fn area(&self, law: &OpeningLaw, dp: f64) -> (f64, f64) {
        let (o, d) = law.opening(dp);
        (self.a_const + self.a_max * o, self.a_max * d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theta_is_zero_below_pk_and_tends_to_one() {
        assert_eq!(theta(1e5, 2e5, 1e-5).0, 0.0);
        assert_eq!(theta(2e5, 2e5, 1e-5).0, 0.0);
        assert!(theta(1e9, 2e5, 1e-5).0 > 0.9999);
        // one bar above pk with µ = 1 bar⁻¹: (2/π) atan(1) = 0.5
        assert!((theta(3e5, 2e5, 1e-5).0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn area_derivative_matches_finite_differences() {
        let law = OpeningLaw {
            delta1: 0.4,
            delta2: 0.6,
            pk: 2e5,
            mu: 1e-5,
        };
        let v = Valve {
            a_const: 2e-6,
            a_max: 2e-5,
        };
        for dp in [1e3, 5e4, 1.9e5, 2.1e5, 8e5] {
            let h = 1.0;
            let fd = (v.area(&law, dp + h).0 - v.area(&law, dp - h).0) / (2.0 * h);
            let d = v.area(&law, dp).1;
            assert!((fd - d).abs() < 1e-6 * d.abs(), "dp = {dp}: {fd} vs {d}");
        }
    }
}
