//! The fitted parameters' uncertainty from the Jacobian at the optimum: the covariance
//! `s² (JᵀJ)⁻¹` in each parameter's scale, standard errors, Student-t 95 % intervals and
//! correlations; and the residual diagnostics that tell noise from misfit.
//!
//! The linearised covariance assumes independent residuals of equal variance (after the
//! weights): white measurement noise on the force. Residuals that are mostly model error
//! (a lag-1 autocorrelation near 1) break that assumption, and the intervals are then too
//! narrow; the report says so.

use nalgebra::{DMatrix, SymmetricEigen};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Relative eigenvalue of the column-scaled `JᵀJ` below which a direction counts as not
/// determined by the data: 1e-8. The central-difference Jacobian of the report has a
/// relative error of about 1e-5 (the solves' noise over the step), so an exact degeneracy
/// (β against every valve area: the flows see only βA) gives an eigenvalue near 1e-10;
/// a direction above 1e-8 is determined, at worst 10⁴ times worse than a parameter alone.
pub const RANK_TOL: f64 = 1e-8;
/// Correlation above which two parameters are reported as not told apart by the data.
pub const STRONG_CORRELATION: f64 = 0.95;

/// The linearised uncertainty of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Standard error of each parameter in its scale (of `ln p` for a log-scale parameter:
    /// a relative error), over every direction the data see; infinite for a parameter the
    /// data do not depend on.
    pub se_q: Vec<f64>,
    /// Whether the data determine each parameter: most of its variance does not come from
    /// directions whose eigenvalue is below [`RANK_TOL`] of the largest (nor from an exact
    /// null direction).
    pub determined: Vec<bool>,
    /// Correlation matrix (NaN in the rows of parameters the data do not depend on).
    pub correlation: Vec<Vec<f64>>,
    /// Residual variance `s² = SSR / (m − n)` [N²].
    pub s2: f64,
    /// Degrees of freedom `m − n`.
    pub dof: usize,
    /// Two-sided 95 % Student-t quantile for `dof`.
    pub t95: f64,
    /// Condition number of the column-scaled `JᵀJ` (infinite when rank-deficient).
    pub condition: f64,
}

/// The uncertainty of a fit with Jacobian `jq` (in the parameters' scales) and sum of
/// squared residuals `ssr`.
pub fn uncertainty(jq: &DMatrix<f64>, ssr: f64) -> Uncertainty {
    let (m, n) = jq.shape();
    let dof = m.saturating_sub(n);
    let s2 = if dof > 0 { ssr / dof as f64 } else { f64::NAN };
    let t95 = if dof > 0 {
        StudentsT::new(0.0, 1.0, dof as f64)
            .map(|t| t.inverse_cdf(0.975))
            .unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    // column scaling: A = D⁻¹ JᵀJ D⁻¹ has a unit diagonal
    let jtj = jq.transpose() * jq;
    let d: Vec<f64> = (0..n).map(|j| jtj[(j, j)].sqrt()).collect();
    let mut undetermined = vec![false; n];
    let a = DMatrix::from_fn(n, n, |i, j| {
        if d[i] > 0.0 && d[j] > 0.0 {
            jtj[(i, j)] / (d[i] * d[j])
        } else if i == j {
            1.0
        } else {
            0.0
        }
    });
    for (j, &dj) in d.iter().enumerate() {
        if !(dj.is_finite() && dj > 0.0) {
            undetermined[j] = true; // the data do not depend on it at all
        }
    }
    let eig = SymmetricEigen::new(a);
    let lmax = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let lmin = eig
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // the full inverse over every direction the data see at all (λ > 0), and the share of
    // each parameter's variance that comes from the directions below RANK_TOL
    let mut inv = DMatrix::<f64>::zeros(n, n);
    let mut weak = vec![0.0; n];
    let mut rank_deficient = false;
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        let v = eig.eigenvectors.column(k);
        if l.is_finite() && l > 0.0 {
            inv += v * v.transpose() / l;
            if l <= RANK_TOL * lmax {
                rank_deficient = true;
                for j in 0..n {
                    weak[j] += v[j] * v[j] / l;
                }
            }
        } else {
            rank_deficient = true;
            for j in 0..n {
                if v[j].abs() > 1e-3 {
                    undetermined[j] = true; // an exact null direction
                }
            }
        }
    }
    for j in 0..n {
        if weak[j] > 0.5 * inv[(j, j)] {
            undetermined[j] = true;
        }
    }
    let cov = |i: usize, j: usize| s2 * inv[(i, j)] / (d[i] * d[j]);
    let se_q: Vec<f64> = (0..n)
        .map(|j| {
            if d[j] > 0.0 && inv[(j, j)] > 0.0 {
                cov(j, j).sqrt()
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let correlation = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if se_q[i].is_finite() && se_q[j].is_finite() {
                        cov(i, j) / (se_q[i] * se_q[j])
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    Uncertainty {
        se_q,
        determined: undetermined.iter().map(|u| !u).collect(),
        correlation,
        s2,
        dof,
        t95,
        condition: if rank_deficient || !(lmin.is_finite() && lmin > 0.0) {
            f64::INFINITY
        } else {
            lmax / lmin
        },
    }
}

/// Lag-1 autocorrelation of a residual sequence in time order: about 0 for white noise,
/// near 1 for a smooth misfit.
pub fn lag1_autocorrelation(r: &[f64]) -> f64 {
    let ss: f64 = r.iter().map(|v| v * v).sum();
    if !(ss.is_finite() && ss > 0.0) {
        return 0.0;
    }
    r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss
}

/// Share of the variance of residuals `r` at times `t` [s] that a function of the stroke's
/// phase `2π f t + φ` explains, beyond what noise alone would: the residuals are binned by
/// phase (`K` = 2–50 bins, about 4 residuals per bin), `R² = Σ n_k m_k² / Σ r²`, and the
/// result is `(R² − K/n) / (1 − K/n)` (0 for white noise, whose bin means carry `K/n` of the
/// variance; 1 for a misfit that repeats every cycle). Works at any sampling density, as long
/// as the record has more samples than bins.
pub fn phase_explained(t: &[f64], r: &[f64], frequency: f64, phase: f64) -> f64 {
    let n = r.len();
    let k = (n / 4).clamp(2, 50);
    if n <= k {
        return 0.0;
    }
    let mut sum = vec![0.0; k];
    let mut count = vec![0usize; k];
    for (&ti, &ri) in t.iter().zip(r) {
        let turn = (frequency * ti + phase / std::f64::consts::TAU).rem_euclid(1.0);
        let b = ((turn * k as f64) as usize).min(k - 1);
        sum[b] += ri;
        count[b] += 1;
    }
    let total: f64 = r.iter().map(|v| v * v).sum();
    if !(total.is_finite() && total > 0.0) {
        return 0.0;
    }
    let between: f64 = sum
        .iter()
        .zip(&count)
        .filter(|(_, c)| **c > 0)
        .map(|(s, &c)| s * s / c as f64)
        .sum();
    let expected = k as f64 / n as f64;
    ((between / total - expected) / (1.0 - expected)).clamp(0.0, 1.0)
}

/// RMS of a sequence.
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_line_has_the_textbook_errors() {
        // y = a + b x on x = 0..9, residuals ±1 alternating: s² = 10/8
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let j = DMatrix::from_fn(10, 2, |i, c| if c == 0 { 1.0 } else { x[i] });
        let u = uncertainty(&j, 10.0);
        let sxx: f64 = x.iter().map(|v| (v - 4.5).powi(2)).sum();
        let s2 = 10.0 / 8.0;
        assert!((u.s2 - s2).abs() < 1e-12);
        assert!(
            (u.se_q[1] - (s2 / sxx).sqrt()).abs() < 1e-12,
            "{:?}",
            u.se_q
        );
        let se_a = (s2 * (1.0 / 10.0 + 4.5 * 4.5 / sxx)).sqrt();
        assert!((u.se_q[0] - se_a).abs() < 1e-12, "{:?}", u.se_q);
        // t(0.975, 8) = 2.306
        assert!((u.t95 - 2.306).abs() < 1e-3, "{}", u.t95);
        let r = u.correlation[0][1];
        assert!(
            (r - (-4.5 / (4.5f64.powi(2) + sxx / 10.0).sqrt())).abs() < 1e-12,
            "{r}"
        );
    }

    #[test]
    fn collinear_and_dead_parameters_are_undetermined() {
        // column 1 = 2 × column 0; column 2 does not matter
        let j = DMatrix::from_fn(6, 3, |i, c| match c {
            0 => i as f64 + 1.0,
            1 => 2.0 * (i as f64 + 1.0),
            _ => 0.0,
        });
        let u = uncertainty(&j, 1.0);
        assert_eq!(u.determined, vec![false; 3], "{:?}", u.se_q);
        assert!(u.se_q[2].is_infinite(), "{:?}", u.se_q);
        assert!(u.condition.is_infinite());
    }

    #[test]
    fn the_phase_share_tells_noise_from_a_repeating_misfit_at_any_sampling() {
        // 16 samples per cycle over 3 cycles (a 6 Hz test logged at 100 Hz)
        let f = 6.25;
        let t: Vec<f64> = (0..48).map(|k| f64::from(k) / 100.0).collect();
        let misfit: Vec<f64> = t
            .iter()
            .map(|&ti| (std::f64::consts::TAU * f * ti).sin())
            .collect();
        assert!(lag1_autocorrelation(&misfit) < 0.95);
        assert!(
            phase_explained(&t, &misfit, f, 0.0) > 0.8,
            "{}",
            phase_explained(&t, &misfit, f, 0.0)
        );
        // deterministic pseudo-noise
        let noise: Vec<f64> = (0..4000u64)
            .map(|k| ((k.wrapping_mul(2654435761) % 1000) as f64 / 500.0) - 1.0)
            .collect();
        let tn: Vec<f64> = (0..4000).map(|k| f64::from(k) * 1e-3).collect();
        assert!(
            phase_explained(&tn, &noise, 1.3, 0.2) < 0.05,
            "{}",
            phase_explained(&tn, &noise, 1.3, 0.2)
        );
    }

    #[test]
    fn autocorrelation_tells_noise_from_misfit() {
        let smooth: Vec<f64> = (0..1000).map(|k| (k as f64 / 100.0).sin()).collect();
        assert!(lag1_autocorrelation(&smooth) > 0.99);
        let alternating: Vec<f64> = (0..1000)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!(lag1_autocorrelation(&alternating) < -0.99);
        assert_eq!(lag1_autocorrelation(&[0.0, 0.0]), 0.0);
    }
}
