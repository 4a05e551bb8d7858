//! Body control: how much the body moves relative to the road in the primary-ride band, the
//! body's float and heave that a damper too soft at the body resonance lets through.
//!
//! `body_control_rms_m` is the RMS of `z_s − z_r` (body displacement from its static
//! position minus the road height under the tyre [m]) band-passed from
//! [`LOW_HZ`] to [`HIGH_HZ`]: a second-order Butterworth high pass at 0.5 Hz followed by a
//! second-order Butterworth low pass at 2 Hz,
//!
//! `H(s) = s² / (s² + √2 ω_l s + ω_l²) · ω_h² / (s² + √2 ω_h s + ω_h²)`,
//!
//! each section discretised by the bilinear transform pre-warped at its corner (as the Wk
//! filter, [`super::wk_filter`]). The band holds the body resonance of every passenger car
//! (1–1.5 Hz) and leaves out the static offset, slow drift and the wheel hop (10–15 Hz).
//! The mean over the run is the RMS over every sample from the first, the filter starting
//! at rest (so is the car).

use std::f64::consts::{SQRT_2, TAU};

use super::wk_filter::{Analog, Biquad};

/// Lower edge of the band [Hz].
pub const LOW_HZ: f64 = 0.5;
/// Upper edge of the band [Hz].
pub const HIGH_HZ: f64 = 2.0;

fn sections() -> [Analog; 2] {
    let (wl, wh) = (TAU * LOW_HZ, TAU * HIGH_HZ);
    [
        Analog {
            b: [0.0, 0.0, 1.0],
            a: [wl * wl, SQRT_2 * wl, 1.0],
            warp: wl,
        },
        Analog {
            b: [wh * wh, 0.0, 0.0],
            a: [wh * wh, SQRT_2 * wh, 1.0],
            warp: wh,
        },
    ]
}

/// |H(f)| of the continuous band pass [–].
pub fn magnitude(f: f64) -> f64 {
    super::wk_filter::cascade_magnitude(&sections(), f)
}

/// The band-pass filter and the running sum of squares of its output.
#[derive(Debug, Clone)]
pub struct BodyControl {
    stages: [Biquad; 2],
    sum2: f64,
    n: u64,
}

impl BodyControl {
    /// For samples at `rate_hz` (the metrics' rate, ≥ 1 kHz).
    pub fn new(rate_hz: f64) -> Self {
        let s = sections();
        Self {
            stages: [
                Biquad::from_analog(&s[0], rate_hz),
                Biquad::from_analog(&s[1], rate_hz),
            ],
            sum2: 0.0,
            n: 0,
        }
    }

    /// Adds the body's displacement relative to the road [m] of the next sample.
    #[inline]
    pub fn add(&mut self, relative_m: f64) {
        let y = self.stages.iter_mut().fold(relative_m, |x, s| s.step(x));
        self.sum2 += y * y;
        self.n += 1;
    }

    /// The band-passed RMS so far [m] (0 before any sample).
    pub fn rms(&self) -> f64 {
        (self.sum2 / self.n.max(1) as f64).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Butterworth magnitudes: `1 / √(1 + (f_l/f)⁴)` and `1 / √(1 + (f/f_h)⁴)`.
    fn butterworth(f: f64) -> f64 {
        1.0 / (1.0 + (LOW_HZ / f).powi(4)).sqrt() / (1.0 + (f / HIGH_HZ).powi(4)).sqrt()
    }

    #[test]
    fn the_band_pass_passes_the_body_resonance_and_stops_drift_and_wheel_hop() {
        for f in [0.1, 0.5, 1.0, 1.3, 2.0, 5.0, 12.0] {
            assert!(
                (magnitude(f) / butterworth(f) - 1.0).abs() < 1e-12,
                "{f} Hz"
            );
        }
        let rate = 1000.0;
        for (f, amp) in [(0.1, 0.02), (1.2, 0.01), (2.0, 0.01), (12.0, 0.005)] {
            let mut b = BodyControl::new(rate);
            // settle 20 s, then measure whole periods
            let settle = (20.0 * rate) as usize;
            let mut tail = BodyControl::new(rate);
            let n = settle + (10.0 / f * rate).round() as usize;
            for k in 0..n {
                let x = amp * (TAU * f * k as f64 / rate).sin();
                let y = b.stages.iter_mut().fold(x, |x, s| s.step(x));
                if k >= settle {
                    tail.sum2 += y * y;
                    tail.n += 1;
                }
            }
            let gain = tail.rms() / (amp / SQRT_2);
            assert!(
                (gain / butterworth(f) - 1.0).abs() < 0.01,
                "{f} Hz: gain {gain}, Butterworth {}",
                butterworth(f)
            );
        }
        // a constant offset (a static sag) gives nothing once settled
        let mut b = BodyControl::new(rate);
        for _ in 0..(30.0 * rate) as usize {
            b.add(-0.05);
        }
        let mut late = b.clone();
        late.sum2 = 0.0;
        late.n = 0;
        for _ in 0..1000 {
            late.add(-0.05);
        }
        assert!(late.rms() < 1e-6, "{}", late.rms());
    }
}
