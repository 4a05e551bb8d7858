//! Measured profiles: (distance, height) points joined by C¹ cubic Hermite interpolation
//! ([`RoadSpec::Measured`](super::RoadSpec::Measured)); the Hermite cubic is shared with the
//! ISO 8608 road's table.

use super::Road;

/// Cubic Hermite interpolation on one interval of width `dx` [m] between heights `y0`, `y1`
/// [m] with slopes `d0`, `d1` [–], at the fraction `t` in [0, 1] of the interval. Returns
/// the height [m] and slope [–]. The slope at t = 0 and t = 1 is exactly `d0` and `d1`, so
/// neighbouring intervals that share a knot join C¹.
pub(crate) fn hermite(y0: f64, d0: f64, y1: f64, d1: f64, dx: f64, t: f64) -> (f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let height = h00 * y0 + h10 * dx * d0 + h01 * y1 + h11 * dx * d1;
    let g00 = 6.0 * t2 - 6.0 * t;
    let g10 = 3.0 * t2 - 4.0 * t + 1.0;
    let g01 = -g00;
    let g11 = 3.0 * t2 - 2.0 * t;
    let slope = (g00 * y0 + g01 * y1) / dx + g10 * d0 + g11 * d1;
    (height, slope)
}

/// A measured profile with C¹ cubic Hermite interpolation.
#[derive(Debug, Clone)]
pub(super) struct MeasuredRoad {
    /// Distances [m], strictly increasing, at least 2.
    pub(super) distance: Vec<f64>,
    /// Heights [m].
    pub(super) height: Vec<f64>,
    /// Slope estimates [–] at each point.
    pub(super) slope: Vec<f64>,
}

impl MeasuredRoad {
    /// Builds the spline from validated points (at least 2, strictly increasing).
    pub(super) fn new(points: &[(f64, f64)]) -> Self {
        let distance: Vec<f64> = points.iter().map(|p| p.0).collect();
        let height: Vec<f64> = points.iter().map(|p| p.1).collect();
        let n = points.len();
        // Secant slopes of the intervals.
        let secant: Vec<f64> = (0..n - 1)
            .map(|i| (height[i + 1] - height[i]) / (distance[i + 1] - distance[i]))
            .collect();
        let width = |i: usize| distance[i + 1] - distance[i];
        let mut slope = vec![0.0; n];
        if n == 2 {
            slope[0] = secant[0];
            slope[1] = secant[0];
        } else {
            // Interior: derivative of the parabola through three neighbouring points,
            // d_i = (w_i δ_{i−1} + w_{i−1} δ_i) / (w_{i−1} + w_i), w the interval widths.
            for i in 1..n - 1 {
                let (w0, w1) = (width(i - 1), width(i));
                slope[i] = (w1 * secant[i - 1] + w0 * secant[i]) / (w0 + w1);
            }
            // Ends: one-sided derivative of the same parabola through the end three points.
            let (w0, w1) = (width(0), width(1));
            slope[0] = ((2.0 * w0 + w1) * secant[0] - w0 * secant[1]) / (w0 + w1);
            let (w0, w1) = (width(n - 3), width(n - 2));
            slope[n - 1] = ((2.0 * w1 + w0) * secant[n - 2] - w1 * secant[n - 3]) / (w0 + w1);
        }
        Self {
            distance,
            height,
            slope,
        }
    }
}

impl Road for MeasuredRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let n = self.distance.len();
        if s.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if s < self.distance[0] {
            return (self.height[0], 0.0);
        }
        if s > self.distance[n - 1] {
            return (self.height[n - 1], 0.0);
        }
        // Interval i with distance[i] <= s, clamped so that i + 1 exists.
        let i = self
            .distance
            .partition_point(|&d| d <= s)
            .saturating_sub(1)
            .min(n - 2);
        let dx = self.distance[i + 1] - self.distance[i];
        let t = (s - self.distance[i]) / dx;
        hermite(
            self.height[i],
            self.slope[i],
            self.height[i + 1],
            self.slope[i + 1],
            dx,
            t,
        )
    }

    /// Twice the median point spacing: a feature of one point (a spike, a joint) spans two
    /// intervals. The median, not the smallest spacing, so that a few close points (a
    /// repeated survey point) do not slow the whole run down.
    fn shortest_feature_m(&self) -> Option<f64> {
        let mut widths: Vec<f64> = self.distance.windows(2).map(|w| w[1] - w[0]).collect();
        let mid = widths.len() / 2;
        let (_, median, _) = widths.select_nth_unstable_by(mid, f64::total_cmp);
        Some(2.0 * *median)
    }
}
