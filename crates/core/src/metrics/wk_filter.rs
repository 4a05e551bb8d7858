//! The ISO 2631-1 frequency weighting Wk (vertical whole-body vibration) as a digital
//! filter: four second-order sections (band-limiting high and low pass, acceleration–velocity
//! transition, upward step), each discretised by the bilinear transform pre-warped at the
//! section's own characteristic frequency.
//!
//! The bilinear transform compresses frequencies near Nyquist; pre-warping makes each
//! section exact at its corner, and feeding the filter at ≥ 1 kHz (the runner samples the
//! metrics at an internal rate of at least [`MIN_RATE_HZ`]) keeps the weighting within 2 %
//! of the standard's values up to 80 Hz.

use std::f64::consts::{FRAC_1_SQRT_2, TAU};

/// Lowest sample rate the filter is specified for [Hz].
pub const MIN_RATE_HZ: f64 = 1000.0;

/// Wk parameters of ISO 2631-1, Table 3 [Hz and –].
mod wk {
    pub const F1: f64 = 0.4;
    pub const F2: f64 = 100.0;
    pub const F3: f64 = 12.5;
    pub const F4: f64 = 12.5;
    pub const Q4: f64 = 0.63;
    pub const F5: f64 = 2.37;
    pub const Q5: f64 = 0.91;
    pub const F6: f64 = 3.35;
    pub const Q6: f64 = 0.91;
}

/// A continuous second-order section `(b2 s² + b1 s + b0) / (a2 s² + a1 s + a0)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Analog {
    pub(crate) b: [f64; 3],
    pub(crate) a: [f64; 3],
    /// Frequency at which the discretisation is made exact [rad/s].
    pub(crate) warp: f64,
}

impl Analog {
    pub(crate) fn response(&self, w: f64) -> (f64, f64) {
        // evaluate at s = jw: numerator (b0 − b2 w²) + j b1 w
        let num = (self.b[0] - self.b[2] * w * w, self.b[1] * w);
        let den = (self.a[0] - self.a[2] * w * w, self.a[1] * w);
        let d = den.0 * den.0 + den.1 * den.1;
        (
            (num.0 * den.0 + num.1 * den.1) / d,
            (num.1 * den.0 - num.0 * den.1) / d,
        )
    }
}

/// The four sections of Wk, eqs. of ISO 2631-1 Annex A.
fn sections() -> [Analog; 4] {
    use wk::*;
    let (w1, w2, w3, w4, w5, w6) = (TAU * F1, TAU * F2, TAU * F3, TAU * F4, TAU * F5, TAU * F6);
    let q = FRAC_1_SQRT_2;
    [
        // high pass s² / (s² + ω1 s / Q1 + ω1²)
        Analog {
            b: [0.0, 0.0, 1.0],
            a: [w1 * w1, w1 / q, 1.0],
            warp: w1,
        },
        // low pass ω2² / (s² + ω2 s / Q2 + ω2²)
        Analog {
            b: [w2 * w2, 0.0, 0.0],
            a: [w2 * w2, w2 / q, 1.0],
            warp: w2,
        },
        // transition (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)
        Analog {
            b: [1.0, 1.0 / w3, 0.0],
            a: [1.0, 1.0 / (Q4 * w4), 1.0 / (w4 * w4)],
            warp: w4,
        },
        // upward step (ω5/ω6)² (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²)
        Analog {
            b: [
                (w5 / w6).powi(2),
                (w5 / w6).powi(2) / (Q5 * w5),
                (w5 / w6).powi(2) / (w5 * w5),
            ],
            a: [1.0, 1.0 / (Q6 * w6), 1.0 / (w6 * w6)],
            warp: (w5 * w6).sqrt(),
        },
    ]
}

/// |Wk(f)| of the continuous weighting [–].
pub fn magnitude(f: f64) -> f64 {
    cascade_magnitude(&sections(), f)
}

/// The magnitude of a cascade of continuous sections at `f` [Hz] [–].
pub(crate) fn cascade_magnitude(sections: &[Analog], f: f64) -> f64 {
    let w = TAU * f;
    sections
        .iter()
        .map(|s| {
            let (re, im) = s.response(w);
            re.hypot(im)
        })
        .product()
}

/// One digital biquad in transposed direct form II.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// Bilinear transform `s = K (1 − z⁻¹)/(1 + z⁻¹)` with `K = ω_w / tan(ω_w / (2 fs))`.
    pub(crate) fn from_analog(s: &Analog, fs: f64) -> Self {
        let k = s.warp / (s.warp / (2.0 * fs)).tan();
        let k2 = k * k;
        let [b0, b1, b2] = s.b;
        let [a0, a1, a2] = s.a;
        let n0 = b2 * k2 + b1 * k + b0;
        let n1 = 2.0 * (b0 - b2 * k2);
        let n2 = b2 * k2 - b1 * k + b0;
        let d0 = a2 * k2 + a1 * k + a0;
        let d1 = 2.0 * (a0 - a2 * k2);
        let d2 = a2 * k2 - a1 * k + a0;
        Self {
            b: [n0 / d0, n1 / d0, n2 / d0],
            a: [d1 / d0, d2 / d0],
            z: [0.0; 2],
        }
    }

    #[inline]
    pub(crate) fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// The Wk weighting filter at a fixed sample rate; constant memory.
#[derive(Debug, Clone)]
pub struct WkFilter {
    stages: [Biquad; 4],
}

impl WkFilter {
    /// A filter for samples at `rate_hz` (≥ [`MIN_RATE_HZ`]; lower rates are refused since the
    /// 100 Hz band limit would sit at or above Nyquist).
    pub fn new(rate_hz: f64) -> crate::Result<Self> {
        if !(rate_hz.is_finite() && rate_hz >= MIN_RATE_HZ) {
            return Err(crate::Error::SampleRate { rate_hz });
        }
        let s = sections();
        Ok(Self {
            stages: std::array::from_fn(|i| Biquad::from_analog(&s[i], rate_hz)),
        })
    }

    /// Weighted acceleration for the next unweighted sample [m/s²].
    #[inline]
    pub fn step(&mut self, a: f64) -> f64 {
        self.stages.iter_mut().fold(a, |x, s| s.step(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1 check values of |Wk| (standards.md).
    const CHECK: [(f64, f64); 14] = [
        (0.5, 0.418),
        (1.0, 0.482),
        (2.0, 0.531),
        (4.0, 0.967),
        (5.0, 1.039),
        (6.3, 1.054),
        (8.0, 1.036),
        (10.0, 0.988),
        (12.5, 0.902),
        (16.0, 0.768),
        (20.0, 0.636),
        (31.5, 0.405),
        (63.0, 0.186),
        (80.0, 0.132),
    ];

    #[test]
    fn continuous_weighting_matches_the_check_values() {
        for (f, w) in CHECK {
            let m = magnitude(f);
            assert!((m / w - 1.0).abs() < 0.01, "{f} Hz: {m} vs {w}");
        }
    }

    #[test]
    fn digital_filter_matches_the_check_values_at_any_rate() {
        for rate in [1000.0, 1500.0, 2000.0, 4096.0, 10_000.0] {
            for (f, w) in CHECK {
                let mut filt = WkFilter::new(rate).unwrap();
                // settle for 30 s or 20 periods, then measure the RMS gain over whole periods
                let settle = (30.0_f64).max(20.0 / f);
                let periods = (10.0 * f).ceil().max(5.0);
                let n_settle = (settle * rate) as usize;
                let n_meas = (periods / f * rate).round() as usize;
                let (mut sin2, mut out2) = (0.0, 0.0);
                for k in 0..n_settle + n_meas {
                    let x = (TAU * f * k as f64 / rate).sin();
                    let y = filt.step(x);
                    if k >= n_settle {
                        sin2 += x * x;
                        out2 += y * y;
                    }
                }
                let gain = (out2 / sin2).sqrt();
                assert!(
                    (gain / w - 1.0).abs() < 0.02,
                    "{rate} Hz, f = {f}: {gain} vs {w}"
                );
            }
        }
    }

    #[test]
    fn too_low_a_rate_is_refused() {
        let e = WkFilter::new(250.0).unwrap_err().to_string();
        assert_eq!(e, "the Wk filter needs samples at >= 1000 Hz, got 250 Hz");
    }
}
