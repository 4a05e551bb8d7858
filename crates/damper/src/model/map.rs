//! The map damper: a damper given by its force–velocity characteristic `F(v)`, a table of
//! measured or specified points (a dyno's CVP, a vehicle model's spline), with no internal
//! states. Same sign convention as every model: `v > 0` in extension (rebound), `F > 0` in
//! rebound.
//!
//! Between the points the force is
//! - [`Interpolation::Pchip`] (the default): the monotone piecewise cubic Hermite interpolant
//!   of [`crate::pchip`], so a measured curve never overshoots between its points and the
//!   force is C¹ in `v`; the end slopes are the end segments' secants (not PCHIP's
//!   three-point end formula), so that the curve continues straight beyond the table without a
//!   kink;
//! - [`Interpolation::Linear`]: straight lines between the points (the table read as a
//!   piecewise-linear damper: a table sampled at a piecewise-linear damper's knots is that
//!   damper).
//!
//! Outside the table the force is extrapolated linearly along the end segment (its secant
//! slope): a run that reaches beyond the table leans on that extrapolation, which
//! [`FvMap::velocity_range`] lets a caller report ([`Damper::velocity_range`]).
//!
//! A table is refused ([`FvMap::new`]) unless it describes a damper: at least 3 points, all
//! finite, `v` strictly increasing, the point `(0, 0)` among them (a damper at rest gives no
//! force), `F v ≥ 0` at every point (it only dissipates) and `F` strictly increasing with `v`
//! (the damping rate is positive). With both interpolations the force is then non-decreasing
//! in `v` with `F(0) = 0`, so `F v ≥ 0` at every velocity, inside and outside the table.

use serde::{Deserialize, Serialize};

use crate::error::InvalidValue;
use crate::model::damper::{Damper, DamperJacobian};
use crate::model::equivalent::MAX_LINEAR_C_N_S_M;

/// Most points of a map (a dyno's CVP has ten to a few hundred).
pub const MAX_POINTS: usize = 100_000;

/// Largest |v| of a point [m/s]: far beyond any damper (a car's reach a few m/s).
pub const MAX_SPEED_M_S: f64 = 100.0;

/// Largest factor of [`FvMap::scaled`] on either half of a map [–].
pub const MAX_SCALE: f64 = 1000.0;

/// Largest |F| of a point [N]: 1 MN, far beyond any vehicle damper (a car's some kN).
pub const MAX_FORCE_N: f64 = 1e6;

/// How a map's force is interpolated between its points.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Monotone piecewise cubic Hermite (Fritsch & Carlson 1980; C¹, no overshoot).
    #[default]
    Pchip,
    /// Straight lines between the points (C⁰, kinks at the points).
    Linear,
}

/// A damper given by its force–velocity table (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FvMap {
    /// Stroke velocities of the points [m/s], strictly increasing.
    v: Vec<f64>,
    /// Forces at the points [N], positive in rebound.
    f: Vec<f64>,
    /// Slopes `dF/dv` at the points [N s/m] (PCHIP; the secants at the ends).
    d: Vec<f64>,
    /// The interpolation between the points.
    interpolation: Interpolation,
}

/// The `[v, F]` of point `i` as a message shows it.
fn point_text(p: [f64; 2]) -> String {
    crate::error::shorten_numbers(&format!("[{}, {}]", p[0], p[1]))
}

impl FvMap {
    /// A validated map from the points `[v [m/s], F [N]]` (module docs: what is refused).
    /// Errors name the point as `table[i]` (0-based), for a caller to put its file or field
    /// in front ([`InvalidValue::within`]) or to translate to a line of a file.
    pub fn new(points: &[[f64; 2]], interpolation: Interpolation) -> Result<Self, InvalidValue> {
        let n = points.len();
        if n < 3 {
            return Err(InvalidValue::new(
                "table",
                format!("{n} point{}", if n == 1 { "" } else { "s" }),
                "at least 3 points [v, F] (compression, the point [0, 0] and rebound)",
            ));
        }
        if n > MAX_POINTS {
            return Err(InvalidValue::new(
                "table",
                format!("{n} points"),
                format!("at most {MAX_POINTS} points"),
            ));
        }
        for (i, p) in points.iter().enumerate() {
            let field = format!("table[{i}]");
            if !(p[0].is_finite()
                && p[1].is_finite()
                && p[0].abs() <= MAX_SPEED_M_S
                && p[1].abs() <= MAX_FORCE_N)
            {
                return Err(InvalidValue::new(
                    field,
                    point_text(*p),
                    format!(
                        "finite numbers, |v| ≤ {MAX_SPEED_M_S} m/s and |F| ≤ {MAX_FORCE_N:e} N"
                    ),
                ));
            }
            if p[0] * p[1] < 0.0 {
                return Err(InvalidValue::new(
                    field,
                    point_text(*p),
                    "a point that dissipates, F v ≥ 0: a force of the sign of the velocity \
                     (rebound v > 0 with F > 0, compression v < 0 with F < 0)",
                ));
            }
            if i > 0 {
                let q = points[i - 1];
                if p[0] <= q[0] {
                    return Err(InvalidValue::new(
                        field,
                        point_text(*p),
                        format!(
                            "v strictly increasing: greater than {} m/s of table[{}]",
                            q[0],
                            i - 1
                        ),
                    ));
                }
                if p[1] <= q[1] {
                    return Err(InvalidValue::new(
                        field,
                        point_text(*p),
                        format!(
                            "F increasing with v (a positive damping rate): greater than {} N \
                             of table[{}]",
                            q[1],
                            i - 1
                        ),
                    ));
                }
                // the damping rate between two points, bounded as a linear damper's (points
                // 1e-300 m/s apart made a rate of 1e300 N s/m that stalled the integrator)
                let rate = (p[1] - q[1]) / (p[0] - q[0]);
                if rate.is_nan() || rate > MAX_LINEAR_C_N_S_M {
                    return Err(InvalidValue::new(
                        field,
                        point_text(*p),
                        format!(
                            "a damping rate of at most {MAX_LINEAR_C_N_S_M:e} N s/m from \
                             table[{}] ({rate:.3e} N s/m: points too close in v for their \
                             forces)",
                            i - 1
                        ),
                    ));
                }
            }
        }
        let Some(zero) = points.iter().position(|p| p[0] == 0.0) else {
            let (lo, hi) = (points[0][0], points[n - 1][0]);
            return Err(InvalidValue::new(
                "table",
                format!("v from {lo} to {hi} m/s without the point [0, 0]"),
                "a table with the point [0, 0] (a damper at rest gives no force) and points \
                 in compression (v < 0) and rebound (v > 0)",
            ));
        };
        if points[zero][1] != 0.0 {
            return Err(InvalidValue::new(
                format!("table[{zero}]"),
                point_text(points[zero]),
                "F = 0 at v = 0 (a damper at rest gives no force)",
            ));
        }
        if zero == 0 || zero == n - 1 {
            let side = if zero == 0 {
                "compression (v < 0)"
            } else {
                "rebound (v > 0)"
            };
            return Err(InvalidValue::new(
                "table",
                format!("v from {} to {} m/s", points[0][0], points[n - 1][0]),
                format!(
                    "points in compression and in rebound: the table has none in {side}, which \
                     linear extrapolation of the other side would invent"
                ),
            ));
        }
        let v: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let f: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let mut d = crate::pchip::slopes(&v, &f);
        d[0] = (f[1] - f[0]) / (v[1] - v[0]);
        d[n - 1] = (f[n - 1] - f[n - 2]) / (v[n - 1] - v[n - 2]);
        Ok(Self {
            v,
            f,
            d,
            interpolation,
        })
    }

    /// The map of `points` with its rebound forces (`v > 0`) multiplied by `rebound_scale`
    /// and its compression forces (`v < 0`) by `compression_scale` (each finite, > 0 and at
    /// most [`MAX_SCALE`]; errors name `rebound_scale` or `compression_scale`), then
    /// [`FvMap::new`]: a tuning's or an FMU's knobs on a measured map.
    pub fn scaled(
        points: &[[f64; 2]],
        interpolation: Interpolation,
        rebound_scale: f64,
        compression_scale: f64,
    ) -> Result<Self, InvalidValue> {
        let allowed = format!("a finite factor > 0 and ≤ {MAX_SCALE} [–]");
        for (field, x) in [
            ("rebound_scale", rebound_scale),
            ("compression_scale", compression_scale),
        ] {
            crate::error::check_positive(field, x, allowed.clone())?;
            if x > MAX_SCALE {
                return Err(InvalidValue::new(field, x, allowed));
            }
        }
        let scale_of = |v: f64| {
            if v > 0.0 {
                Some(("rebound_scale", rebound_scale))
            } else if v < 0.0 {
                Some(("compression_scale", compression_scale))
            } else {
                None
            }
        };
        let scaled: Vec<[f64; 2]> = points
            .iter()
            .map(|&[v, f]| [v, f * scale_of(v).map_or(1.0, |(_, k)| k)])
            .collect();
        // a scaled point's error names the scale: the value it shows is not the file's
        Self::new(&scaled, interpolation).map_err(|mut e| {
            let point = e
                .field
                .strip_prefix("table[")
                .and_then(|r| r.strip_suffix(']'))
                .and_then(|i| i.parse::<usize>().ok())
                .and_then(|i| points.get(i));
            if let Some(&[v, f]) = point
                && let Some((name, k)) = scale_of(v).filter(|&(_, k)| k != 1.0)
            {
                e.allowed = format!(
                    "{} (the point is the table's [{v}, {f}] with `{name}` = {k} applied)",
                    e.allowed
                );
            }
            e
        })
    }

    /// The table's velocity range `(v_min, v_max)` [m/s]: beyond it the force is
    /// extrapolated.
    pub fn velocity_range(&self) -> (f64, f64) {
        (self.v[0], self.v[self.v.len() - 1])
    }

    /// The interpolation between the points.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The points `[v [m/s], F [N]]`.
    pub fn points(&self) -> Vec<[f64; 2]> {
        self.v.iter().zip(&self.f).map(|(v, f)| [*v, *f]).collect()
    }

    /// Force [N] and slope `dF/dv` [N s/m] at stroke velocity `v` [m/s].
    pub fn force_and_slope(&self, v: f64) -> (f64, f64) {
        let n = self.v.len();
        if v.is_nan() {
            // a failed integration's velocity: the force says so, the integrator stops
            return (f64::NAN, f64::NAN);
        }
        if v <= self.v[0] {
            let s = self.d[0];
            return (self.f[0] + s * (v - self.v[0]), s);
        }
        if v >= self.v[n - 1] {
            let s = self.d[n - 1];
            return (self.f[n - 1] + s * (v - self.v[n - 1]), s);
        }
        // the interval [v_i, v_{i+1}) holding v: v_0 < v < v_{n-1}, so 1 ≤ i + 1 ≤ n − 1
        let i = self.v.partition_point(|&x| x <= v) - 1;
        let h = self.v[i + 1] - self.v[i];
        match self.interpolation {
            Interpolation::Linear => {
                let s = (self.f[i + 1] - self.f[i]) / h;
                (self.f[i] + s * (v - self.v[i]), s)
            }
            Interpolation::Pchip => {
                let t = (v - self.v[i]) / h;
                let (value, slope, _) =
                    crate::pchip::hermite(self.f[i], self.d[i], self.f[i + 1], self.d[i + 1], h, t);
                (value, slope)
            }
        }
    }
}

impl Damper for FvMap {
    fn name(&self) -> &'static str {
        "map"
    }
    fn force(&self, _x: f64, v: f64, _s: &[f64]) -> f64 {
        self.force_and_slope(v).0
    }
    fn jacobian(&self, _x: f64, v: f64, _s: &[f64], jac: &mut DamperJacobian) {
        jac.df_dx = 0.0;
        jac.df_dv = self.force_and_slope(v).1;
    }
    fn velocity_range(&self) -> Option<(f64, f64)> {
        Some(FvMap::velocity_range(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Linear, PiecewiseLinear};

    fn piecewise() -> PiecewiseLinear {
        PiecewiseLinear {
            rebound_low: 3000.0,
            rebound_high: 1000.0,
            compression_low: 1500.0,
            compression_high: 500.0,
            knee: 0.1,
        }
    }

    /// The points of `d` at the velocities `vs`.
    fn sampled(d: &dyn Damper, vs: &[f64]) -> Vec<[f64; 2]> {
        vs.iter().map(|&v| [v, d.force(0.0, v, &[])]).collect()
    }

    /// A scaled point out of range names the scale that put it there: the value the error
    /// shows is not the table's (a hostile pass read `[-1, -1e9]` for a table holding -1e6).
    #[test]
    fn a_scaled_point_out_of_range_names_its_scale() {
        let table = [[-1.0, -1e6], [0.0, 0.0], [0.1, 1e3]];
        let e = FvMap::scaled(&table, Interpolation::Linear, 1.0, 1000.0).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.value.as_str()),
            ("table[0]", "[-1, -1000000000]")
        );
        assert!(
            e.allowed.ends_with(
                "(the point is the table's [-1, -1000000] with `compression_scale` = 1000 applied)"
            ),
            "{e}"
        );
        // unscaled, an out-of-range point is the table's own: no note
        let e = FvMap::scaled(
            &[[-1.0, -2e6], [0.0, 0.0], [1.0, 1.0]],
            Interpolation::Linear,
            1.0,
            1.0,
        )
        .unwrap_err();
        assert!(!e.allowed.contains("applied"), "{e}");
    }

    #[test]
    fn a_map_of_a_linear_damper_is_that_damper_inside_and_outside_the_table() {
        let lin = Linear::new(1500.0).unwrap();
        for interp in [Interpolation::Pchip, Interpolation::Linear] {
            let map =
                FvMap::new(&sampled(&lin, &[-1.0, -0.3, 0.0, 0.2, 0.5, 1.0]), interp).unwrap();
            for k in -300..=300 {
                let v = f64::from(k) * 0.01;
                let (f, s) = map.force_and_slope(v);
                assert!((f - 1500.0 * v).abs() < 1e-9, "{interp:?} v = {v}: {f}");
                assert!((s - 1500.0).abs() < 1e-9, "{interp:?} v = {v}: {s}");
            }
        }
    }

    #[test]
    fn a_linear_map_at_a_piecewise_dampers_knots_is_that_damper() {
        let p = piecewise();
        let map = FvMap::new(
            &sampled(&p, &[-0.5, -0.1, 0.0, 0.1, 0.5]),
            Interpolation::Linear,
        )
        .unwrap();
        for k in -300..=300 {
            let v = f64::from(k) * 0.01;
            let want = p.force(0.0, v, &[]);
            assert!((map.force(0.0, v, &[]) - want).abs() < 1e-9 * want.abs().max(1.0));
        }
    }

    #[test]
    fn the_pchip_map_never_overshoots_and_only_dissipates() {
        // a blow-off curve: steep at low speed, nearly flat above the knee
        let pts = [
            [-1.5, -1200.0],
            [-0.3, -1000.0],
            [-0.05, -600.0],
            [0.0, 0.0],
            [0.05, 1500.0],
            [0.3, 2000.0],
            [1.5, 2300.0],
        ];
        let map = FvMap::new(&pts, Interpolation::Pchip).unwrap();
        for w in pts.windows(2) {
            for k in 0..=100 {
                let v = w[0][0] + (w[1][0] - w[0][0]) * f64::from(k) / 100.0;
                let (f, s) = map.force_and_slope(v);
                assert!(f >= w[0][1] - 1e-9 && f <= w[1][1] + 1e-9, "v = {v}: {f}");
                assert!(s >= 0.0 && f * v >= 0.0, "v = {v}: F = {f}, dF/dv = {s}");
            }
        }
        // C¹ at the table's ends: the extrapolation continues the end secants
        let (f, s) = map.force_and_slope(2.5);
        assert!((s - 300.0 / 1.2).abs() < 1e-9 && (f - (2300.0 + s)).abs() < 1e-9);
        let below = map.force_and_slope(-1.5 - 1e-9).1;
        let above = map.force_and_slope(-1.5 + 1e-9).1;
        assert!((below - above).abs() < 1e-3 * below, "{below} {above}");
    }

    #[test]
    fn a_table_that_is_no_damper_is_refused_by_point() {
        let bad = |pts: &[[f64; 2]]| {
            FvMap::new(pts, Interpolation::Pchip)
                .unwrap_err()
                .to_string()
        };
        let e = bad(&[[-1.0, -10.0], [1.0, 10.0]]);
        assert!(
            e.contains("`table` = 2 points") && e.contains("at least 3"),
            "{e}"
        );
        let e = bad(&[[-1.0, -10.0], [0.0, 0.0], [f64::NAN, 10.0]]);
        assert!(
            e.contains("`table[2]` = [NaN, 10]") && e.contains("finite"),
            "{e}"
        );
        let e = bad(&[[-1.0, -10.0], [0.0, 0.0], [0.0, 10.0]]);
        assert!(
            e.contains("`table[2]`") && e.contains("strictly increasing"),
            "{e}"
        );
        let e = bad(&[[-1.0, -10.0], [0.0, 0.0], [0.5, 10.0], [1.0, 8.0]]);
        assert!(
            e.contains("`table[3]` = [1, 8]") && e.contains("F increasing"),
            "{e}"
        );
        // velocities 1e-300 apart: a rate of 1e301 N s/m (it stalled the integrator at t = 0)
        let e = bad(&[[-1.0, -10.0], [0.0, 0.0], [1e-300, 1.0], [1.0, 10.0]]);
        assert!(
            e.contains("`table[2]`") && e.contains("damping rate of at most 1e7"),
            "{e}"
        );
        assert!(e.len() < 300, "{e}");
        let e = bad(&[[-1.0, 10.0], [0.0, 0.0], [1.0, 10.0]]);
        assert!(
            e.contains("`table[0]` = [-1, 10]") && e.contains("dissipates"),
            "{e}"
        );
        let e = bad(&[[-1.0, -10.0], [-0.5, -1.0], [1.0, 10.0]]);
        assert!(e.contains("without the point [0, 0]"), "{e}");
        let e = bad(&[[-1.0, -10.0], [0.0, 5.0], [1.0, 10.0]]);
        assert!(
            e.contains("`table[1]` = [0, 5]") && e.contains("F = 0 at v = 0"),
            "{e}"
        );
        let e = bad(&[[0.0, 0.0], [0.5, 5.0], [1.0, 10.0]]);
        assert!(e.contains("none in compression"), "{e}");
        let e = bad(&[[-1.0, -1e70], [0.0, 0.0], [1.0, 1e70]]);
        assert!(e.contains("`table[0]`") && e.contains("|F| ≤ 1e6 N"), "{e}");
        // a NaN velocity (a failed step) gives a NaN force, not a panic
        let map = FvMap::new(
            &[[-1.0, -10.0], [0.0, 0.0], [1.0, 10.0]],
            Interpolation::Pchip,
        )
        .unwrap();
        assert!(map.force_and_slope(f64::NAN).0.is_nan());
    }
}
