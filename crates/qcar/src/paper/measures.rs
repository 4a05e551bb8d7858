//! Measures on a steady-state sine cycle of the rig: the force–velocity branches and their
//! shape, harmonic distortion, pressure crossings.

use std::f64::consts::TAU;

use damper::rig::RigSample;
use serde::Serialize;

/// The force–velocity characteristic of a sine cycle, split into its two branches.
///
/// With `x = a sin φ`, `v = aω cos φ`, phases `φ` and `2π − φ` have the same velocity and
/// opposite strokes; pairing samples `k` and `N − k` of the cycle gives the two branches at
/// the same velocity without interpolation.
#[derive(Debug, Clone)]
pub struct FvCurve {
    /// Velocities [m/s], from `+aω` down to `−aω`.
    pub v: Vec<f64>,
    /// Mean of the two branches [N].
    pub mean: Vec<f64>,
    /// Width `|F(x > 0) − F(x < 0)|` between the branches [N].
    pub width: Vec<f64>,
}

/// Splits a cycle of `N + 1` samples (first and last at the same phase, starting at
/// `φ = 0`) into its force–velocity branches.
pub fn fv_curve(cycle: &[RigSample]) -> FvCurve {
    let n = cycle.len() - 1;
    let mut c = FvCurve {
        v: Vec::new(),
        mean: Vec::new(),
        width: Vec::new(),
    };
    for k in 0..=n / 2 {
        let (p, q) = (&cycle[k], &cycle[n - k]);
        c.v.push(0.5 * (p.v + q.v));
        c.mean.push(0.5 * (p.force + q.force));
        c.width.push((p.force - q.force).abs());
    }
    c
}

/// Shape of one branch (rebound `v > 0` or compression `v < 0`) of the mean F–v curve:
/// the share of the velocity range where it is convex in |v| (progressive: the slope grows
/// with speed) and the number of inflection points, from second differences on a grid of
/// `points` velocities.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BranchShape {
    /// Share of the branch's speed range where `d²|F|/dv² > 0` [–].
    pub progressive_share: f64,
    /// Number of sign changes of `d²|F|/dv²` (inflection points).
    pub inflections: usize,
    /// Share where it is concave at the top quarter of the speed range [–].
    pub degressive_share_at_high_speed: f64,
    /// Progressivity index `|F(v_max)| / (2 |F(v_max / 2)|)` [–]: 1 for a linear
    /// characteristic, > 1 progressive, < 1 degressive.
    pub progressivity: f64,
}

/// The shape of the rebound (`rebound = true`) or compression branch of a mean F–v curve.
pub fn branch_shape(c: &FvCurve, rebound: bool, points: usize) -> BranchShape {
    // |F| against speed |v| on the branch, from 0 to the peak speed
    let mut pts: Vec<(f64, f64)> =
        c.v.iter()
            .zip(&c.mean)
            .filter(|(v, _)| if rebound { **v >= 0.0 } else { **v <= 0.0 })
            .map(|(v, f)| (v.abs(), f.abs()))
            .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let vmax = pts.last().map_or(0.0, |p| p.0);
    // resample on a uniform speed grid by linear interpolation
    let grid: Vec<(f64, f64)> = (0..points)
        .map(|i| {
            let s = vmax * i as f64 / (points - 1) as f64;
            let j = pts.partition_point(|p| p.0 < s).clamp(1, pts.len() - 1);
            let (a, b) = (pts[j - 1], pts[j]);
            let w = if b.0 > a.0 {
                (s - a.0) / (b.0 - a.0)
            } else {
                0.0
            };
            (s, a.1 + w * (b.1 - a.1))
        })
        .collect();
    let h = vmax / (points - 1) as f64;
    let second: Vec<f64> = (1..points - 1)
        .map(|i| (grid[i + 1].1 - 2.0 * grid[i].1 + grid[i - 1].1) / (h * h))
        .collect();
    let scale = second.iter().map(|s| s.abs()).fold(0.0, f64::max);
    let significant: Vec<f64> = second
        .iter()
        .copied()
        .filter(|s| s.abs() > 0.02 * scale)
        .collect();
    let inflections = significant
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    let progressive_share =
        second.iter().filter(|s| **s > 0.0).count() as f64 / second.len() as f64;
    let top = &second[second.len() * 3 / 4..];
    let degressive_share_at_high_speed =
        top.iter().filter(|s| **s < 0.0).count() as f64 / top.len() as f64;
    let progressivity = grid[points - 1].1 / (2.0 * grid[(points - 1) / 2].1);
    BranchShape {
        progressive_share,
        inflections,
        degressive_share_at_high_speed,
        progressivity,
    }
}

/// Amplitude of the fundamental of a sampled periodic signal and the total harmonic
/// distortion `sqrt(Σ_{k≥2} |c_k|²) / |c_1|` (harmonics up to `kmax`).
pub fn harmonic_distortion(signal: &[f64], kmax: usize) -> (f64, f64) {
    // drop the duplicated end point of the closed cycle
    let s = &signal[..signal.len() - 1];
    let n = s.len() as f64;
    let coef = |k: usize| {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, v) in s.iter().enumerate() {
            let ph = TAU * k as f64 * i as f64 / n;
            re += v * ph.cos();
            im += v * ph.sin();
        }
        2.0 * (re * re + im * im).sqrt() / n
    };
    let c1 = coef(1);
    let h: f64 = (2..=kmax).map(|k| coef(k).powi(2)).sum();
    (c1, h.sqrt() / c1)
}

/// Times [s] in the cycle where `dp` crosses `level` (either way).
pub fn crossings(cycle: &[RigSample], dp: impl Fn(&RigSample) -> f64, level: f64) -> Vec<f64> {
    cycle
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (dp(&w[0]) - level, dp(&w[1]) - level);
            (a.signum() != b.signum() && a != 0.0).then(|| {
                let u = a / (a - b);
                w[0].t + u * (w[1].t - w[0].t)
            })
        })
        .collect()
}
