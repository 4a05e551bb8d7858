//! ISO 2631-1 comfort metrics of a vertical acceleration signal, accumulated sample by
//! sample in constant memory: raw and Wk-weighted RMS, peaks, crest factor, MTVV (1 s
//! running RMS) and VDV, and the standard's comfort reaction band.

use serde::{Deserialize, Serialize};
use vehicle::{Sample, SampleSink};

use super::wk_filter::WkFilter;

/// Integration time of the running RMS for MTVV, τ [s] (ISO 2631-1, 6.3.2).
pub const RUNNING_RMS_TAU_S: f64 = 1.0;

/// Accumulates comfort metrics of a signal sampled at a fixed rate.
#[derive(Debug, Clone)]
pub struct ComfortAccumulator {
    dt: f64,
    filter: WkFilter,
    n: u64,
    sum_a2: f64,
    sum_aw2: f64,
    sum_aw4: f64,
    peak_a: f64,
    peak_aw: f64,
    /// The last τ seconds of `a_w²` (ring buffer) and their sum, for the running RMS.
    window: Vec<f64>,
    window_pos: usize,
    window_sum: f64,
    mtvv: f64,
}

/// The comfort metrics (keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comfort {
    /// RMS of the unweighted acceleration [m/s²].
    pub accel_rms_m_s2: f64,
    /// RMS of the Wk-weighted acceleration, a_w [m/s²].
    pub accel_wk_rms_m_s2: f64,
    /// Largest |unweighted acceleration| [m/s²].
    pub accel_peak_m_s2: f64,
    /// Largest |weighted acceleration| [m/s²].
    pub accel_wk_peak_m_s2: f64,
    /// Crest factor of the weighted signal, peak / RMS [–] (the basic method is valid up to 9).
    pub crest_factor: f64,
    /// Maximum transient vibration value: the largest 1 s running RMS of a_w [m/s²].
    pub mtvv_m_s2: f64,
    /// Vibration dose value `(∫ a_w⁴ dt)^(1/4)` [m/s^1.75].
    pub vdv_m_s1_75: f64,
}

impl ComfortAccumulator {
    /// An accumulator for samples every `1/rate_hz` seconds (rate ≥ 1 kHz, see
    /// [`WkFilter::new`]).
    pub fn new(rate_hz: f64) -> crate::Result<Self> {
        let filter = WkFilter::new(rate_hz)?;
        let len = (RUNNING_RMS_TAU_S * rate_hz).round().max(1.0) as usize;
        Ok(Self {
            dt: 1.0 / rate_hz,
            filter,
            n: 0,
            sum_a2: 0.0,
            sum_aw2: 0.0,
            sum_aw4: 0.0,
            peak_a: 0.0,
            peak_aw: 0.0,
            window: vec![0.0; len],
            window_pos: 0,
            window_sum: 0.0,
            mtvv: 0.0,
        })
    }

    /// Adds the next sample of unweighted acceleration [m/s²]; returns the weighted value.
    pub fn add(&mut self, a: f64) -> f64 {
        let aw = self.filter.step(a);
        let aw2 = aw * aw;
        self.n += 1;
        self.sum_a2 += a * a;
        self.sum_aw2 += aw2;
        self.sum_aw4 += aw2 * aw2;
        self.peak_a = self.peak_a.max(a.abs());
        self.peak_aw = self.peak_aw.max(aw.abs());
        // running RMS over the last τ (the signal is taken as zero before the start)
        self.window_sum += aw2 - self.window[self.window_pos];
        self.window[self.window_pos] = aw2;
        self.window_pos = (self.window_pos + 1) % self.window.len();
        let running = (self.window_sum.max(0.0) / self.window.len() as f64).sqrt();
        self.mtvv = self.mtvv.max(running);
        aw
    }

    /// The running 1 s RMS of a_w at the last sample [m/s²].
    pub fn running_rms(&self) -> f64 {
        (self.window_sum.max(0.0) / self.window.len() as f64).sqrt()
    }

    /// The metrics so far.
    pub fn finish(&self) -> Comfort {
        let n = self.n.max(1) as f64;
        let rms_w = (self.sum_aw2 / n).sqrt();
        Comfort {
            accel_rms_m_s2: (self.sum_a2 / n).sqrt(),
            accel_wk_rms_m_s2: rms_w,
            accel_peak_m_s2: self.peak_a,
            accel_wk_peak_m_s2: self.peak_aw,
            crest_factor: if rms_w > 0.0 {
                self.peak_aw / rms_w
            } else {
                0.0
            },
            mtvv_m_s2: self.mtvv,
            vdv_m_s1_75: (self.sum_aw4 * self.dt).powf(0.25),
        }
    }
}

/// The comfort of the body: its acceleration [`Sample::body_a_m_s2`].
impl SampleSink for ComfortAccumulator {
    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.add(s.body_a_m_s2);
        Ok(())
    }
}

/// The comfort reaction of ISO 2631-1, Annex C.2.3, for a weighted RMS `a_w` [m/s²]. The
/// standard's bands overlap; the reaction named is the highest band whose lower limit `a_w`
/// reaches.
pub fn comfort_reaction(aw: f64) -> &'static str {
    match aw {
        a if a > 2.0 => "extremely uncomfortable",
        a if a >= 1.25 => "very uncomfortable",
        a if a >= 0.8 => "uncomfortable",
        a if a >= 0.5 => "fairly uncomfortable",
        a if a >= 0.315 => "a little uncomfortable",
        _ => "not uncomfortable",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn feed(rate: f64, secs: f64, f: f64, amp: f64) -> (ComfortAccumulator, f64) {
        let mut acc = ComfortAccumulator::new(rate).unwrap();
        let n = (secs * rate).round() as usize;
        for k in 0..n {
            acc.add(amp * (TAU * f * k as f64 / rate).sin());
        }
        (acc, n as f64 / rate)
    }

    #[test]
    fn a_pure_sine_gives_rms_crest_factor_and_vdv_by_their_formulas() {
        let (amp, f, rate) = (1.5, 4.0, 2000.0);
        let (acc, t) = feed(rate, 60.0, f, amp);
        let c = acc.finish();
        assert!((c.accel_rms_m_s2 / (amp / 2f64.sqrt()) - 1.0).abs() < 1e-6);
        assert!((c.accel_peak_m_s2 / amp - 1.0).abs() < 1e-6);
        // weighted: |Wk(4 Hz)| = 0.967 (check value, ±2 %)
        let wk = super::super::wk_filter::magnitude(f);
        assert!((c.accel_wk_rms_m_s2 / (wk * amp / 2f64.sqrt()) - 1.0).abs() < 0.01);
        // crest factor of a sine √2; the weighting filter's start-up transient overshoots the
        // steady peak by about 3 % in the first cycles
        assert!(
            (c.crest_factor / 2f64.sqrt() - 1.0).abs() < 0.04,
            "{}",
            c.crest_factor
        );
        // VDV of a sine: (∫ (A sin)^4 dt)^(1/4) = A_w (3 T / 8)^(1/4)
        let expected = wk * amp * (3.0 * t / 8.0).powf(0.25);
        assert!(
            (c.vdv_m_s1_75 / expected - 1.0).abs() < 0.01,
            "{} vs {expected}",
            c.vdv_m_s1_75
        );
        // a steady sine: the 1 s running RMS equals the overall RMS
        assert!((c.mtvv_m_s2 / c.accel_wk_rms_m_s2 - 1.0).abs() < 0.02);
    }

    #[test]
    fn mtvv_catches_a_short_burst_that_the_rms_averages_away() {
        let rate = 1000.0;
        let mut acc = ComfortAccumulator::new(rate).unwrap();
        for k in 0..(20.0 * rate) as usize {
            let t = k as f64 / rate;
            let a = if (10.0..11.0).contains(&t) {
                3.0 * (TAU * 5.0 * t).sin()
            } else {
                0.0
            };
            acc.add(a);
        }
        let c = acc.finish();
        assert!(c.mtvv_m_s2 > 3.0 * c.accel_wk_rms_m_s2, "{c:?}");
        assert!(c.crest_factor > 4.0);
    }

    #[test]
    fn reactions_follow_the_standard() {
        assert_eq!(comfort_reaction(0.2), "not uncomfortable");
        assert_eq!(comfort_reaction(0.4), "a little uncomfortable");
        assert_eq!(comfort_reaction(0.7), "fairly uncomfortable");
        assert_eq!(comfort_reaction(1.0), "uncomfortable");
        assert_eq!(comfort_reaction(2.0), "very uncomfortable");
        assert_eq!(comfort_reaction(2.5), "extremely uncomfortable");
    }
}
