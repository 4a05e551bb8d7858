//! Shape-preserving interpolation of measured tables: the monotone piecewise cubic Hermite
//! interpolant (PCHIP) of Fritsch & Carlson, used for the rig's measured strokes
//! ([`crate::rig::excitation::StrokeTable`]) and the vehicle crate's measured road profiles.
//!
//! Between two points the interpolant is the cubic Hermite polynomial through their values
//! with the knot slopes `d_i`; the slopes are chosen so that on every interval the cubic is
//! monotone, hence never leaves the range of its two end values (no overshoot: a step of
//! 1 cm in a measured road stays a step of 1 cm, not a 22 m hill as with the unconstrained
//! three-point slopes used before). The interpolant is C¹: height and slope are continuous,
//! the second derivative is piecewise linear with jumps at the knots.
//!
//! Slopes (`slopes`):
//! - interior knot `i` with secants `δ_{i−1} = Δy_{i−1}/h_{i−1}`, `δ_i = Δy_i/h_i`: `d_i = 0` if
//!   they differ in sign or one is zero (a local extremum of the data is a flat point of the
//!   interpolant), else the weighted harmonic mean
//!   `(w1 + w2)/d_i = w1/δ_{i−1} + w2/δ_i`, `w1 = 2h_i + h_{i−1}`, `w2 = h_i + 2h_{i−1}`
//!   (Fritsch & Butland 1984, the choice of SLATEC's PCHIM and SciPy's `PchipInterpolator`).
//!   It lies between the two secants and below three times the smaller one, so the ratios
//!   `α = d_i/δ`, `β = d_{i+1}/δ` of every interval satisfy `0 ≤ α, β ≤ 3`, inside the
//!   monotonicity region of Fritsch & Carlson (1980), their eq. (5) and Fig. 2;
//! - end knots: the one-sided three-point formula, set to 0 if its sign differs from the
//!   end secant, and limited to three times the end secant where the data turn at the
//!   neighbouring knot (the same region);
//! - two points: both slopes the secant (a straight line).
//!
//! Why by hand: the Rust crates with a PCHIP (`scirs2-interpolate`, part of a large
//! framework on `ndarray`; `slatec`, a 0.1 binding to the Fortran library; small crates with
//! one release) would add a heavy or young dependency for thirty lines whose properties the
//! tests below check (range, monotonicity, the derivative of the interpolant).
//!
//! # References
//!
//! - F. N. Fritsch, R. E. Carlson, *Monotone piecewise cubic interpolation*, SIAM Journal on
//!   Numerical Analysis 17(2), 238–246, 1980.
//! - F. N. Fritsch, J. Butland, *A method for constructing local monotone piecewise cubic
//!   interpolants*, SIAM Journal on Scientific and Statistical Computing 5(2), 300–304, 1984.

/// The knot slopes `d_i` [unit of y per unit of x] of the monotone cubic through the points
/// `(x_i, y_i)` (module docs). `x` must increase strictly and hold at least 2 values, and
/// `y` the same number; the secants `Δy/Δx` must be finite (callers bound the values and the
/// spacing). Returns an empty vector if fewer than 2 points are given.
pub fn slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return Vec::new();
    }
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    if n == 2 {
        return vec![delta[0]; 2];
    }
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (d0, d1) = (delta[i - 1], delta[i]);
        if d0 * d1 > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            d[i] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    d[0] = end_slope(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// The shape-preserving one-sided slope at an end knot: `h0`, `delta0` of the end interval,
/// `h1`, `delta1` of its neighbour.
fn end_slope(h0: f64, h1: f64, delta0: f64, delta1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * delta0 - h0 * delta1) / (h0 + h1);
    if d.signum() != delta0.signum() || delta0 == 0.0 {
        0.0
    } else if delta0.signum() != delta1.signum() && d.abs() > 3.0 * delta0.abs() {
        3.0 * delta0
    } else {
        d
    }
}

/// The cubic Hermite polynomial on one interval of width `dx` between values `y0`, `y1` with
/// slopes `d0`, `d1`, at the fraction `t` in [0, 1] of the interval: the value, its first and
/// its second derivative with respect to the abscissa (`d/dx`, `d²/dx²`).
///
/// The slope at t = 0 and t = 1 is exactly `d0` and `d1`, so neighbouring intervals that
/// share a knot join C¹.
#[inline]
pub fn hermite(y0: f64, d0: f64, y1: f64, d1: f64, dx: f64, t: f64) -> (f64, f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let (m0, m1) = (d0 * dx, d1 * dx);
    let value = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1;
    let first = (6.0 * t2 - 6.0 * t) * (y0 - y1) / dx
        + (3.0 * t2 - 4.0 * t + 1.0) * d0
        + (3.0 * t2 - 2.0 * t) * d1;
    let second =
        ((12.0 * t - 6.0) * (y0 - y1) + (6.0 * t - 4.0) * m0 + (6.0 * t - 2.0) * m1) / (dx * dx);
    (value, first, second)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The interpolant on interval `i` at fraction `t`.
    fn eval(x: &[f64], y: &[f64], d: &[f64], i: usize, t: f64) -> (f64, f64, f64) {
        hermite(y[i], d[i], y[i + 1], d[i + 1], x[i + 1] - x[i], t)
    }

    /// Largest excursion of the interpolant outside `[min(y_i, y_{i+1}), max(...)]` over a
    /// fine grid of every interval (0 if it never leaves).
    fn excursion(x: &[f64], y: &[f64]) -> f64 {
        let d = slopes(x, y);
        let mut worst = 0.0_f64;
        for i in 0..x.len() - 1 {
            let (lo, hi) = (y[i].min(y[i + 1]), y[i].max(y[i + 1]));
            for k in 0..=200 {
                let v = eval(x, y, &d, i, f64::from(k) / 200.0).0;
                worst = worst.max(lo - v).max(v - hi);
            }
        }
        worst
    }

    #[test]
    fn the_step_of_the_issue_stays_a_step() {
        // issue 11: the three-point cubic made this 1 cm step a 22.5 m hill
        let x = [0.0, 10.0, 10.01, 100.0];
        let y = [0.0, 0.0, 0.01, 0.01];
        assert!(excursion(&x, &y) < 1e-15, "{}", excursion(&x, &y));
        let d = slopes(&x, &y);
        assert_eq!((d[0], d[1], d[2], d[3]), (0.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn straight_lines_and_two_points_are_reproduced() {
        let x = [0.0, 0.3, 1.0, 2.5];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
        for (d, want) in slopes(&x, &y).iter().zip([2.0; 4]) {
            assert!((d - want).abs() < 1e-12, "{d}");
        }
        assert_eq!(slopes(&[0.0, 2.0], &[1.0, 0.0]), vec![-0.5, -0.5]);
        assert!(slopes(&[0.0], &[1.0]).is_empty());
    }

    #[test]
    fn derivatives_are_those_of_the_interpolant() {
        let x = [0.0, 0.3, 0.5, 1.0, 1.1];
        let y = [0.0, 0.02, -0.01, 0.03, 0.031];
        let d = slopes(&x, &y);
        for i in 0..x.len() - 1 {
            let dx = x[i + 1] - x[i];
            for t in [0.1, 0.37, 0.5, 0.81] {
                let e = 1e-6;
                let (_, first, second) = eval(&x, &y, &d, i, t);
                let fd1 =
                    (eval(&x, &y, &d, i, t + e).0 - eval(&x, &y, &d, i, t - e).0) / (2.0 * e * dx);
                let fd2 =
                    (eval(&x, &y, &d, i, t + e).1 - eval(&x, &y, &d, i, t - e).1) / (2.0 * e * dx);
                assert!(
                    (fd1 - first).abs() < 1e-6 * (1.0 + first.abs()),
                    "{fd1} {first}"
                );
                assert!(
                    (fd2 - second).abs() < 1e-5 * (1.0 + second.abs()),
                    "{fd2} {second}"
                );
            }
        }
    }

    /// Strictly increasing abscissae and values from proptest: widths in [1e-3, 10], values
    /// in [-1, 1].
    fn table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
        proptest::collection::vec((1e-3..10.0_f64, -1.0..1.0_f64), 2..40).prop_map(|rows| {
            let mut x = Vec::with_capacity(rows.len());
            let mut at = 0.0;
            for (w, _) in &rows {
                x.push(at);
                at += w;
            }
            (x, rows.into_iter().map(|r| r.1).collect())
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Random (non-monotone) data: each interval stays within its two end values.
        #[test]
        fn never_leaves_the_range_of_each_interval((x, y) in table()) {
            prop_assert!(excursion(&x, &y) <= 1e-15);
        }

        /// Monotone data give a monotone interpolant (non-negative slope everywhere).
        #[test]
        fn monotone_data_give_a_monotone_interpolant((x, y) in table()) {
            let mut y = y;
            y.iter_mut().for_each(|v| *v = v.abs());
            let mut acc = 0.0;
            for v in &mut y {
                acc += *v;
                *v = acc;
            }
            let d = slopes(&x, &y);
            for i in 0..x.len() - 1 {
                for k in 0..=50 {
                    let s = eval(&x, &y, &d, i, f64::from(k) / 50.0).1;
                    prop_assert!(s >= -1e-12, "slope {s} on interval {i}");
                }
            }
        }
    }
}
