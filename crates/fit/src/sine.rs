//! The sine of a dyno's sine test, estimated from its recorded stroke: the sine
//! `x = x0 + a sin(2πft + φ)` by nonlinear least squares (Gauss–Newton on
//! `x0 + A sin ωt + B cos ωt`, started from the period between mean crossings).

use crate::error::{Error, Result};
use nalgebra::{Matrix4, Vector4};

/// A sine fitted to a recorded stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineFit {
    /// Mean position x0 [m].
    pub offset: f64,
    /// Amplitude a [m].
    pub amplitude: f64,
    /// Frequency f [Hz].
    pub frequency: f64,
    /// Phase φ [rad] at t = 0.
    pub phase: f64,
    /// RMS deviation of the record from the sine [m].
    pub rms: f64,
    /// Number of whole cycles in the record.
    pub cycles: usize,
}

/// Times [s] at which `x` crosses its mean, rising or falling, with a hysteresis of ±20 % of
/// the half range (noise near the mean does not count twice): the first sample beyond the
/// band on the other side. Successive crossings are half a period apart.
pub fn crossing_times(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let band = 0.2 * (hi - lo) / 2.0;
    let mut above: Option<bool> = None;
    let mut times = Vec::new();
    for (&ti, &xi) in t.iter().zip(x) {
        let side = if xi > mean + band {
            Some(true)
        } else if xi < mean - band {
            Some(false)
        } else {
            None
        };
        if let Some(side) = side {
            if above.is_some_and(|a| a != side) {
                times.push(ti);
            }
            above = Some(side);
        }
    }
    times
}

/// The stroke period [s] from the mean crossings, if the record holds at least three (a
/// whole period between the first and the third).
pub fn crossing_period(t: &[f64], x: &[f64]) -> Option<f64> {
    let c = crossing_times(t, x);
    (c.len() >= 3).then(|| 2.0 * (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64)
}

/// Fits `x0 + a sin(2πft + φ)` to the samples `(t, x)`. Needs at least two rising mean
/// crossings (more than one cycle) in the record.
pub fn fit(t: &[f64], x: &[f64]) -> Result<SineFit> {
    let Some(period) = crossing_period(t, x) else {
        return Err(Error::SineFit(
            "the stroke crosses its mean fewer than three times: a sine run needs more than \
             one whole cycle",
        ));
    };
    let mut w = std::f64::consts::TAU / period;
    let (mut x0, mut a, mut b) = linear_fit(t, x, w);
    for _ in 0..50 {
        // Gauss–Newton on (x0, A, B, ω)
        let mut jtj = Matrix4::<f64>::zeros();
        let mut jtr = Vector4::<f64>::zeros();
        for (&ti, &xi) in t.iter().zip(x) {
            let (s, c) = (w * ti).sin_cos();
            let r = xi - (x0 + a * s + b * c);
            let j = Vector4::new(1.0, s, c, ti * (a * c - b * s));
            jtj += j * j.transpose();
            jtr += j * r;
        }
        let Some(step) = jtj.lu().solve(&jtr) else {
            return Err(Error::SineFit(
                "the stroke's sine fit is singular (a constant stroke?)",
            ));
        };
        x0 += step[0];
        a += step[1];
        b += step[2];
        w += step[3];
        if step[3].abs() <= 1e-13 * w && step[1].abs().max(step[2].abs()) <= 1e-12 * a.hypot(b) {
            break;
        }
    }
    let amplitude = a.hypot(b);
    let ss: f64 = t
        .iter()
        .zip(x)
        .map(|(&ti, &xi)| {
            let (s, c) = (w * ti).sin_cos();
            (xi - (x0 + a * s + b * c)).powi(2)
        })
        .sum();
    let frequency = w / std::f64::consts::TAU;
    if !(frequency.is_finite() && frequency > 0.0 && amplitude > 0.0) {
        return Err(Error::SineFit(
            "the stroke's sine fit did not converge (is the stroke a sine?)",
        ));
    }
    let duration = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    Ok(SineFit {
        offset: x0,
        amplitude,
        frequency,
        // A sin ωt + B cos ωt = R sin(ωt + φ), R cos φ = A, R sin φ = B
        phase: b.atan2(a),
        rms: (ss / t.len() as f64).sqrt(),
        cycles: (duration * frequency).floor() as usize,
    })
}

/// Least squares of `x0 + A sin ωt + B cos ωt` for a given ω.
fn linear_fit(t: &[f64], x: &[f64], w: f64) -> (f64, f64, f64) {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for (&ti, &xi) in t.iter().zip(x) {
        let (s, c) = (w * ti).sin_cos();
        let j = nalgebra::Vector3::new(1.0, s, c);
        m += j * j.transpose();
        r += j * xi;
    }
    let sol = m.lu().solve(&r).unwrap_or_else(nalgebra::Vector3::zeros);
    (sol[0], sol[1], sol[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn recovers_a_noisy_sine() {
        let (x0, a, f, phase) = (0.002, 0.025, 1.37, -2.2);
        let t: Vec<f64> = (0..4000).map(|k| k as f64 * 1e-3).collect();
        // deterministic ±0.1 mm "noise"
        let x: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(k, &ti)| {
                x0 + a * (TAU * f * ti + phase).sin()
                    + 1e-4 * ((k * 7919 % 200) as f64 / 100.0 - 1.0)
            })
            .collect();
        let s = fit(&t, &x).unwrap();
        assert!((s.frequency - f).abs() < 1e-4 * f, "{s:?}");
        assert!((s.amplitude - a).abs() < 2e-6, "{s:?}");
        assert!((s.offset - x0).abs() < 2e-6, "{s:?}");
        let dphi = (s.phase - phase).rem_euclid(TAU);
        assert!(dphi.min(TAU - dphi) < 1e-3, "{s:?}");
        assert!(s.rms > 4e-5 && s.rms < 7e-5, "{s:?}");
        assert_eq!(s.cycles, 5);
    }

    #[test]
    fn less_than_a_cycle_is_refused() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|&ti| 0.01 * (TAU * ti).sin()).collect();
        let e = fit(&t, &x).unwrap_err().to_string();
        assert!(e.contains("more than one"), "{e}");
    }
}
