//! Measured profiles: (distance, height) points joined by the monotone cubic Hermite
//! interpolant of Fritsch & Carlson (1980), [`damper::pchip`]
//! ([`RoadSpec::Measured`](super::RoadSpec::Measured)). The ISO 8608 road's table keeps the
//! Hermite cubic [`hermite`] here, with the exact slopes of its synthesised profile.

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

/// A measured profile, interpolated by the shape-preserving monotone cubic
/// ([`damper::pchip`], Fritsch & Carlson 1980): C¹, and between two points the height never
/// leaves the range of their two heights (the unconstrained three-point cubic used before
/// turned a 1 cm step `[[0,0],[10,0],[10.01,0.01],[100,0.01]]` into a 22.5 m hill). The
/// slope is the interpolant's derivative.
#[derive(Debug, Clone)]
pub(super) struct MeasuredRoad {
    /// Distances [m], strictly increasing, at least 2.
    pub(super) distance: Vec<f64>,
    /// Heights [m].
    pub(super) height: Vec<f64>,
    /// Knot slopes [–] of the interpolant.
    pub(super) slope: Vec<f64>,
}

impl MeasuredRoad {
    /// Builds the interpolant from validated points (at least 2, strictly increasing, with
    /// bounded heights and spacing so that the secants are finite).
    pub(super) fn new(points: &[(f64, f64)]) -> Self {
        let distance: Vec<f64> = points.iter().map(|p| p.0).collect();
        let height: Vec<f64> = points.iter().map(|p| p.1).collect();
        let slope = damper::pchip::slopes(&distance, &height);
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
        let t = ((s - self.distance[i]) / dx).clamp(0.0, 1.0);
        let (height, slope, _) = damper::pchip::hermite(
            self.height[i],
            self.slope[i],
            self.height[i + 1],
            self.slope[i + 1],
            dx,
            t,
        );
        (height, slope)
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
