//! The EUSAMA road-holding result of a run on the test plate, and the phase-shift criterion.
//!
//! # EUSAMA %
//!
//! `EUSAMA % = F_min / F_static · 100`, with `F_min` the minimum tyre–plate force during the
//! sweep (`standards.md`; the inverted formula `(F_static − F_min) / F_static` that circulates
//! is not used). Rating: 0–20 % poor, 20–40 % acceptable, > 40 % good.
//!
//! # Phase shift φ (EGEA SPECSUS2018, after Tsymberov, SAE 960735)
//!
//! φ is the phase between the plate position and the tyre force; `φ_min`, its lowest value
//! between the body and the wheel-hop resonance, fails below 35°.
//!
//! **Estimate.** The sweep is cut into a fixed number of frequency bins (0.25 Hz wide, at
//! most [`MAX_BINS`]). Each bin fits the dynamic tyre force `F − F_static` by weighted least
//! squares to `a sin θ + b cos θ + c`, with `θ(t)` the plate's phase (`z = A sin θ`,
//! [`vehicle::EusamaPlate::phase_rad`]) and a Hann window in time centred where the plate
//! frequency equals the bin's, at least [`WINDOW_CYCLES`] plate cycles long. That is lock-in
//! demodulation that stays exact over a non-integer number of cycles; `c` absorbs slow drift.
//! Each sample updates the normal equations (nine sums) of the bins whose window holds it, so
//! memory does not grow with the run. The first [`SETTLE_S`] s (the start from rest, already
//! at 25 Hz) are left out of the fit and of the minimum force: a real rig lets the start
//! transient die out at 25 Hz before the run-down, and with a well-damped wheel the transient's
//! dip would otherwise be the minimum (seen at 24.97 Hz with the hard tuning).
//!
//! **Sign convention.** Plate position `z` positive up, tyre force `F` positive in
//! compression. The fit gives the force's amplitude `√(a² + b²)` and its phase relative to the
//! plate, `ψ = atan2(b, a) = arg(F̂/ẑ)` in (−180°, 180°]. The criterion's φ is
//!
//! ```text
//! φ = 180° − |ψ|   ∈ [0°, 180°],
//! ```
//!
//! i.e. the phase between the plate position and the dynamic wheel-load *reduction*
//! `F_static − F`. Why: for the linear quarter car
//! `F̂/ẑ = −ω² (m_s H_s + m_u H_u)` (the dynamic tyre force accelerates both masses). Without
//! damping this is real; its sign changes at the body resonance, at the anti-resonance
//! `ω² = k_s (1/m_s + 1/m_u)` (the masses swing against each other around a still centre of
//! mass: about 3.5 Hz for the golden car, the force vanishes) and at wheel hop. Between the
//! anti-resonance and wheel hop — most of the band between the two resonances, where the
//! criterion's minimum lies — the compression force is in *anti*-phase with the plate
//! (`ψ = 180°`), so φ = 0° for an undamped car; damping makes the response complex and lifts
//! φ (golden car, linear damper: φ_min 0.1° at c = 1 N s/m, 7° at 100, 35° at 500, 62° at
//! 1000, 80° at 1500). Above wheel hop φ tends to 180° (tyre compressed as the plate rises),
//! at the wheel-hop resonance it passes 90°. With the other sign (φ = |ψ|) the minimum would
//! not measure damping: φ_min would fall again with stronger damping already at 1500 N s/m.
//! `standards.md` does not fix the sign; this one is the one under which the criterion does
//! what it is meant to (a test checks it against the transfer function).
//!
//! **Resonances.** The band of `φ_min` is bounded by the undamped natural frequencies of the
//! linearised quarter car (sprung and unsprung mass, spring rate at the wheel, tyre stiffness;
//! no damper, no stops): `m_s m_u ω⁴ − (m_s (k_s + k_t) + m_u k_s) ω² + k_s k_t = 0`. They are
//! used rather than peaks of the measured force amplitude because the body resonance (about
//! 1.2 Hz) lies below the usual 2 Hz end of the sweep and, with ordinary damping, the force
//! amplitude has no body peak at all (it rises monotonically from 1 to 4 Hz). The band is
//! `[max(f_body, lowest bin), f_wheel]`; with strong damping φ has no dip in it and `φ_min`
//! sits at the band's low edge (golden car, c = 3000 N s/m: 60° at 2 Hz, below the 80° of
//! c = 1500 — φ_min does not grow without bound with damping; the criterion only asks ≥ 35°).
//!
//! The sweep's rate is finite, so the estimate is a swept-sine, not a steady-state, response;
//! for the default sweep (25 → 2 Hz in 20 s) it agrees with the transfer function within a few
//! degrees between 3 and 20 Hz (test `phase_and_amplitude_match_the_linear_transfer_function`).

use std::borrow::Cow;

use serde::{Deserialize, Serialize};
use vehicle::{EusamaPlate, QuarterCarParams, Sample, SampleSink};

/// Nominal width of the frequency bins of the phase estimate [Hz].
pub const BIN_WIDTH_HZ: f64 = 0.25;
/// Most bins; a wider sweep gets wider bins.
pub const MAX_BINS: usize = 400;
/// Each bin's fit window spans at least this many plate cycles (Hann-weighted).
pub const WINDOW_CYCLES: f64 = 4.0;
/// Samples before this time [s] are left out of the phase fit and of the minimum tyre force
/// (start transient); at most a tenth of the sweep.
pub const SETTLE_S: f64 = 0.5;
/// The phase-shift criterion fails below this φ_min [°].
pub const PHASE_LIMIT_DEG: f64 = 35.0;
/// A bin's fit needs samples spanning at least this many plate cycles.
const MIN_FIT_CYCLES: f64 = 1.5;

/// One frequency bin's lock-in sums and its minimum force.
#[derive(Debug, Clone)]
struct Bin {
    /// Centre frequency [Hz].
    f_hz: f64,
    /// Time at which the plate runs at `f_hz` [s].
    t_centre: f64,
    /// Half length of the fit window [s].
    half_window: f64,
    /// Weighted sums of sin², sin·cos, cos², sin, cos, 1, F·sin, F·cos, F.
    sums: [f64; 9],
    /// First and last time that entered the fit [s].
    t_first: f64,
    t_last: f64,
    /// Minimum tyre force while the plate frequency was in this bin [N].
    min_force: f64,
}

/// Accumulates the minimum tyre–plate force, when it occurred, and the tyre force's
/// amplitude and phase against the plate per frequency bin.
#[derive(Debug, Clone)]
pub struct EusamaAccumulator {
    plate: EusamaPlate,
    static_load: f64,
    sweep_end_s: f64,
    settle_s: f64,
    min_force: f64,
    t_at_min: f64,
    /// Lowest and highest sweep frequency [Hz], and the bin width [Hz].
    f_lo: f64,
    f_hi: f64,
    width: f64,
    bins: Vec<Bin>,
    /// The bins by the start of their fit window, `t_centre − half_window` [s] (`by_start`:
    /// the bin indices, `starts`: those times), and the longest window [s] with a margin: a
    /// sample at `t` can only be inside the windows that start in `[t − reach, t + margin]`.
    by_start: Vec<usize>,
    starts: Vec<f64>,
    reach: f64,
    margin: f64,
    body_hz: f64,
    wheel_hz: f64,
    /// The time [s] of the last sample of a run that stopped before its end (`RunEnd`:
    /// interrupted, or an error): its sweep is not the whole test, and is not rated.
    cut_at_s: Option<f64>,
}

/// The tyre force and phase in one frequency bin (a row of `eusama_curve.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EusamaBin {
    /// Bin centre frequency [Hz].
    pub frequency_hz: f64,
    /// Minimum tyre force while the plate ran in the bin [N] (NaN if no sample fell in it).
    pub tyre_force_min_n: f64,
    /// The same over the static load [%] (the rig's EUSAMA curve).
    pub tyre_force_min_percent: f64,
    /// Amplitude of the dynamic tyre force at the plate frequency [N] (NaN: no fit).
    pub tyre_force_amplitude_n: f64,
    /// The same over the static load [%].
    pub tyre_force_amplitude_percent: f64,
    /// Phase shift φ = 180° − |arg(F̂/ẑ)| [°] (module docs; NaN: no fit).
    pub phase_deg: f64,
}

/// The EUSAMA result (keys carry their units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Eusama {
    /// Minimum tyre–plate force over the static wheel load, in percent.
    pub eusama_percent: f64,
    /// Rating band of `eusama_percent`: 0–20 poor, 20–40 acceptable, > 40 good; on a sweep
    /// that is not the test's ([`is_rated_sweep`]), [`NOT_RATED`]; on a plate amplitude that
    /// is not the test's ([`is_rated_amplitude`]), [`NOT_RATED_AMPLITUDE`].
    pub eusama_rating: Cow<'static, str>,
    /// Minimum tyre–plate force during the sweep [N].
    pub tyre_force_min_n: f64,
    /// Plate frequency at the minimum [Hz].
    pub frequency_at_min_hz: f64,
    /// Lowest phase shift φ between the body and wheel-hop resonances [°] (`None` if no bin
    /// of the sweep lies between them).
    pub phase_min_deg: Option<f64>,
    /// `"pass"` if `phase_min_deg` ≥ 35°, else `"fail"`; on a run that is not the test (its
    /// sweep or its amplitude), the same "not rated" text as `eusama_rating`.
    pub phase_rating: Option<Cow<'static, str>>,
    /// Bin frequency at `phase_min_deg` [Hz].
    pub frequency_at_phase_min_hz: Option<f64>,
    /// Body resonance bounding the φ_min band: undamped natural frequency [Hz].
    pub body_resonance_hz: f64,
    /// Wheel-hop resonance bounding the φ_min band: undamped natural frequency [Hz].
    pub wheel_resonance_hz: f64,
    /// The binned curve, by increasing frequency (for the plots; not a metric key).
    #[serde(skip)]
    pub curve: Vec<EusamaBin>,
}

impl EusamaAccumulator {
    /// For the car `params` on `plate`; samples after the sweep (the plate has stopped) are
    /// ignored.
    pub fn new(params: &QuarterCarParams, plate: &EusamaPlate) -> Self {
        let t_end = plate.duration();
        let (f0, f1) = (plate.frequency(0.0), plate.frequency(t_end));
        let (f_lo, f_hi) = (f0.min(f1), f0.max(f1));
        let range = f_hi - f_lo;
        let n = ((range / BIN_WIDTH_HZ).ceil() as usize).clamp(1, MAX_BINS);
        let width = range / n as f64;
        let bins = (0..n)
            .map(|k| {
                let f = f_lo + (k as f64 + 0.5) * width;
                let (t_centre, rate) = if width > 0.0 {
                    time_at(plate, f)
                } else {
                    (0.5 * t_end, 0.0) // a steady sine: one bin over the whole run
                };
                let span = if width > 0.0 && rate > 0.0 {
                    width / rate
                } else {
                    t_end
                };
                let half_window = 0.5 * span.max(WINDOW_CYCLES / f);
                Bin {
                    f_hz: f,
                    t_centre,
                    half_window,
                    sums: [0.0; 9],
                    t_first: f64::INFINITY,
                    t_last: f64::NEG_INFINITY,
                    min_force: f64::INFINITY,
                }
            })
            .collect::<Vec<Bin>>();
        let start = |b: &Bin| b.t_centre - b.half_window;
        let mut by_start: Vec<usize> = (0..bins.len()).collect();
        by_start.sort_by(|&a, &b| start(&bins[a]).total_cmp(&start(&bins[b])));
        let starts = by_start.iter().map(|&k| start(&bins[k])).collect();
        let longest = bins.iter().map(|b| 2.0 * b.half_window).fold(0.0, f64::max);
        // far more than the rounding of `(t − t_centre) / half_window` near ±1
        let margin = 1e-9 * (t_end.abs() + longest);
        let (body_hz, wheel_hz) = vehicle::linear::natural_frequencies(params);
        Self {
            by_start,
            starts,
            reach: longest + margin,
            margin,
            plate: plate.clone(),
            static_load: params.static_wheel_load(),
            sweep_end_s: t_end,
            settle_s: SETTLE_S.min(0.1 * t_end),
            min_force: f64::INFINITY,
            t_at_min: 0.0,
            f_lo,
            f_hi,
            width,
            bins,
            body_hz,
            wheel_hz,
            cut_at_s: None,
        }
    }

    /// Adds the tyre force [N] at time `t` [s].
    pub fn add(&mut self, t: f64, tyre_force_n: f64) {
        // before `settle_s` the car is still in the transient of its start from rest, which
        // a real rig lets die out at 25 Hz before the run-down: left out of everything
        if !(self.settle_s..=self.sweep_end_s).contains(&t) {
            return;
        }
        if tyre_force_n < self.min_force {
            self.min_force = tyre_force_n;
            self.t_at_min = t;
        }
        let f = self.plate.frequency(t);
        let k = if self.width > 0.0 {
            (((f - self.f_lo) / self.width).floor().max(0.0) as usize).min(self.bins.len() - 1)
        } else {
            0
        };
        let bin = &mut self.bins[k];
        bin.min_force = bin.min_force.min(tyre_force_n);
        let theta = self.plate.phase_rad(t);
        let (s, c) = theta.sin_cos();
        let y = tyre_force_n - self.static_load;
        // only the windows that can hold `t` (the test below decides, as for every bin)
        let first = self.starts.partition_point(|&s| s < t - self.reach);
        let end = self.starts.partition_point(|&s| s <= t + self.margin);
        for &k in &self.by_start[first..end.max(first)] {
            let b = &mut self.bins[k];
            let u = (t - b.t_centre) / b.half_window;
            if u.abs() >= 1.0 {
                continue;
            }
            let w = 0.5 * (1.0 + (std::f64::consts::PI * u).cos());
            let terms = [s * s, s * c, c * c, s, c, 1.0, y * s, y * c, y];
            for (sum, v) in b.sums.iter_mut().zip(terms) {
                *sum += w * v;
            }
            b.t_first = b.t_first.min(t);
            b.t_last = b.t_last.max(t);
        }
    }

    /// The result.
    pub fn finish(&self) -> Eusama {
        let pct = 100.0 * self.min_force / self.static_load;
        let curve: Vec<EusamaBin> = self
            .bins
            .iter()
            .map(|b| {
                let (amp, phase) = fit(b).unwrap_or((f64::NAN, f64::NAN));
                let min = if b.min_force.is_finite() {
                    b.min_force
                } else {
                    f64::NAN
                };
                EusamaBin {
                    frequency_hz: b.f_hz,
                    tyre_force_min_n: min,
                    tyre_force_min_percent: 100.0 * min / self.static_load,
                    tyre_force_amplitude_n: amp,
                    tyre_force_amplitude_percent: 100.0 * amp / self.static_load,
                    phase_deg: phase,
                }
            })
            .collect();
        let band_lo = self.body_hz.max(self.f_lo);
        let band_hi = self.wheel_hz.min(self.f_hi);
        let at_min = curve
            .iter()
            .filter(|b| (band_lo..=band_hi).contains(&b.frequency_hz) && b.phase_deg.is_finite())
            .min_by(|a, b| a.phase_deg.total_cmp(&b.phase_deg));
        let (f0, f1) = (
            self.plate.frequency(0.0),
            self.plate.frequency(self.sweep_end_s),
        );
        let not_rated = if let Some(t) = self.cut_at_s {
            Some(Cow::Owned(format!(
                "not rated (the run stopped at t = {t:.3} s, at {:.1} Hz, before the sweep's \
                 end at {} s: a partial sweep)",
                self.plate.frequency(t),
                self.sweep_end_s
            )))
        } else if !is_rated_sweep(f0, f1, self.sweep_end_s) {
            Some(Cow::Borrowed(NOT_RATED))
        } else if !is_rated_amplitude(self.plate.amplitude_m()) {
            Some(Cow::Borrowed(NOT_RATED_AMPLITUDE))
        } else {
            None
        };
        Eusama {
            eusama_percent: pct,
            eusama_rating: not_rated
                .clone()
                .unwrap_or_else(|| Cow::Borrowed(rating(pct))),
            tyre_force_min_n: self.min_force,
            frequency_at_min_hz: self.plate.frequency(self.t_at_min),
            phase_min_deg: at_min.map(|b| b.phase_deg),
            // the phase-shift criterion, like the band, is the test's: no pass/fail off it
            phase_rating: at_min.map(|b| {
                not_rated
                    .clone()
                    .unwrap_or_else(|| Cow::Borrowed(phase_rating(b.phase_deg)))
            }),
            frequency_at_phase_min_hz: at_min.map(|b| b.frequency_hz),
            body_resonance_hz: self.body_hz,
            wheel_resonance_hz: self.wheel_hz,
            curve,
        }
    }
}

/// The EUSAMA test reads the tyre force against time.
impl SampleSink for EusamaAccumulator {
    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.add(s.t, s.tyre_force_n);
        Ok(())
    }

    fn finish(&mut self, end: &vehicle::RunEnd) -> Result<(), vehicle::SinkError> {
        self.cut_at_s =
            (!end.completed && end.t_reached_s < self.sweep_end_s).then_some(end.t_reached_s);
        Ok(())
    }
}

/// The time [s] at which the plate runs at `f` [Hz] (bisection; the sweep is monotonic) and
/// the sweep rate |df/dt| there [Hz/s].
fn time_at(plate: &EusamaPlate, f: f64) -> (f64, f64) {
    let t_end = plate.duration();
    let (f0, f1) = (plate.frequency(0.0), plate.frequency(t_end));
    let sign = if f1 >= f0 { 1.0 } else { -1.0 };
    let (mut lo, mut hi) = (0.0, t_end);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if sign * (plate.frequency(mid) - f) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    let h = 1e-3 * t_end;
    let (ta, tb) = ((t - h).max(0.0), (t + h).min(t_end));
    let rate = (plate.frequency(tb) - plate.frequency(ta)).abs() / (tb - ta);
    (t, rate)
}

/// Amplitude [N] and phase φ [°] of a bin's fit `a sin θ + b cos θ + c`, if its samples span
/// enough cycles.
fn fit(b: &Bin) -> Option<(f64, f64)> {
    if (b.t_last - b.t_first) * b.f_hz < MIN_FIT_CYCLES {
        return None;
    }
    let [ss, sc, cc, s1, c1, w, ys, yc, y1] = b.sums;
    let m = [[ss, sc, s1], [sc, cc, c1], [s1, c1, w]];
    let [a, bb, _] = solve3(m, [ys, yc, y1])?;
    let psi = bb.atan2(a).to_degrees();
    Some((a.hypot(bb), 180.0 - psi.abs()))
}

/// Solves the symmetric 3×3 system `m x = r` by Cramer's rule (`None` if singular).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let scale = m[0][0] * m[1][1] * m[2][2];
    if d.is_nan() || d.abs() <= 1e-12 * scale.abs() {
        return None;
    }
    let mut x = [0.0; 3];
    for (i, xi) in x.iter_mut().enumerate() {
        let mut mi = m;
        for (row, ri) in mi.iter_mut().zip(r) {
            row[i] = ri;
        }
        *xi = det(&mi) / d;
    }
    Some(x)
}

/// A EUSAMA run is rated (`good`, `acceptable`, `poor`) only on the sweep of the test
/// (`docs/scenarios.md`, EUSAMA; `standards.md`): downward from at least this frequency
/// [Hz] ...
pub const EUSAMA_RATED_START_HZ: f64 = 25.0;

/// ... to at most this one [Hz] (2–5 Hz are in use), ...
pub const EUSAMA_RATED_END_HZ: f64 = 5.0;

/// ... over at least this sweep duration [s] (the wheel-hop band 10–15 Hz then lasts some
/// 25 plate cycles, enough for the hop resonance to build up).
pub const EUSAMA_RATED_MIN_SWEEP_S: f64 = 10.0;

/// The rating of a run that is not the EUSAMA test (see [`EUSAMA_RATED_START_HZ`]).
pub const NOT_RATED: &str = "not rated (not the EUSAMA sweep)";

/// The plate amplitudes [m] of the EUSAMA test: ±3 mm (6 mm peak to peak, `standards.md`)
/// within ±0.5 mm. The dynamic tyre load grows in proportion to the amplitude, so the
/// tolerance keeps the percentage within some ±17 % of its dynamic part — rigs quoted as
/// "about 6 mm" stroke pass, a 0.5 mm or a 20 mm plate (another test) does not.
pub const EUSAMA_RATED_AMPLITUDE_M: std::ops::RangeInclusive<f64> = 2.5e-3..=3.5e-3;

/// The rating of a run whose plate amplitude is not the EUSAMA test's
/// ([`EUSAMA_RATED_AMPLITUDE_M`]).
pub const NOT_RATED_AMPLITUDE: &str =
    "not rated (not the EUSAMA test: amplitude_m outside 2.5–3.5 mm, the test is ±3 mm)";

/// Whether a plate amplitude [m] is the EUSAMA test's.
pub fn is_rated_amplitude(amplitude_m: f64) -> bool {
    EUSAMA_RATED_AMPLITUDE_M.contains(&amplitude_m)
}

/// Whether a sweep from `f_start_hz` to `f_end_hz` [Hz] over `duration_s` [s] is the EUSAMA
/// test, whose result may be rated.
pub fn is_rated_sweep(f_start_hz: f64, f_end_hz: f64, duration_s: f64) -> bool {
    f_start_hz >= EUSAMA_RATED_START_HZ
        && f_end_hz <= EUSAMA_RATED_END_HZ
        && f_end_hz < f_start_hz
        && duration_s >= EUSAMA_RATED_MIN_SWEEP_S
}

/// The rating band in use for a EUSAMA percentage.
pub fn rating(percent: f64) -> &'static str {
    if percent > 40.0 {
        "good"
    } else if percent > 20.0 {
        "acceptable"
    } else {
        "poor"
    }
}

/// The phase-shift criterion: `"pass"` if φ_min ≥ 35°, else `"fail"`.
pub fn phase_rating(phase_min_deg: f64) -> &'static str {
    if phase_min_deg >= PHASE_LIMIT_DEG {
        "pass"
    } else {
        "fail"
    }
}

/// The `qcar run` table line of the phase-shift criterion.
pub fn phase_line(e: &Eusama) -> String {
    let band = format!(
        "between the resonances {:.2} and {:.2} Hz",
        e.body_resonance_hz, e.wheel_resonance_hz
    );
    match (
        e.phase_min_deg,
        &e.phase_rating,
        e.frequency_at_phase_min_hz,
    ) {
        (Some(p), Some(r), Some(f)) if r == "pass" || r == "fail" => {
            format!("phase shift φ_min       {p:10.1} °  ({r}, ≥ 35°), at {f:.2} Hz, {band}")
        }
        (Some(p), Some(r), Some(f)) => {
            format!("phase shift φ_min       {p:10.1} °  ({r}), at {f:.2} Hz, {band}")
        }
        _ => format!("phase shift φ_min                –     (no bin of the sweep {band})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle::{EusamaSpec, Preset};

    fn plate() -> EusamaPlate {
        EusamaPlate::new(&EusamaSpec::default()).expect("valid spec")
    }

    #[test]
    fn only_the_test_sweep_is_rated() {
        assert!(is_rated_sweep(25.0, 2.0, 20.0));
        assert!(is_rated_sweep(30.0, 5.0, 10.0));
        assert!(!is_rated_sweep(25.0, 2.0, 0.1), "a 0.1 s sweep");
        assert!(!is_rated_sweep(20.0, 2.0, 20.0), "starts below 25 Hz");
        assert!(
            !is_rated_sweep(25.0, 10.0, 20.0),
            "stops above wheel hop's band end"
        );
        assert!(!is_rated_sweep(25.0, 25.0, 20.0), "a steady sine");
        // issue 11: a 0.1 s sweep rated "good"
        let (m, _) = run_linear(1500.0, 0.5);
        let e = m.outcome.eusama.expect("a plate run");
        assert_eq!(e.eusama_rating, NOT_RATED);
        assert!(e.eusama_percent.is_finite());
        let (m, _) = run_linear(1500.0, 20.0);
        assert_ne!(
            m.outcome.eusama.expect("a plate run").eusama_rating,
            NOT_RATED
        );
    }

    /// A run stopped part-way (a signal) is not rated, neither its EUSAMA % nor its phase:
    /// its sweep did not run down to the test's end (stopped at 15 s of 20 s, the plate near
    /// 7.8 Hz; a partial sweep was once rated "good"), while a run whose whole sweep was
    /// simulated is.
    #[test]
    fn a_run_stopped_before_the_sweep_ends_is_not_rated() {
        let json = serde_json::json!({
            "name": "cut",
            "vehicle": { "preset": "golden_car" },
            "damper": { "model": "linear", "c_n_s_m": 1500.0 },
            "eusama": { "amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 2, "duration_s": 20 },
            "sample_rate_hz": 1000
        });
        let s =
            crate::scenario::parse_value(&crate::Env::default(), json, std::path::Path::new("."))
                .expect("valid scenario");
        let cancel = damper::Cancel::new();
        let flag = cancel.clone();
        let mut at_15_s = vehicle::FnSink::new(move |x: &Sample| {
            if x.t >= 15.0 {
                flag.cancel();
            }
            Ok(())
        });
        let m = crate::session::run_scenario_with(&s, &mut at_15_s, &cancel).expect("runs");
        assert!(m.interrupted);
        let e = m.outcome.eusama.expect("a plate run");
        assert!(e.eusama_percent.is_finite());
        assert!(
            e.eusama_rating
                .starts_with("not rated (the run stopped at t = 15.0"),
            "{}",
            e.eusama_rating
        );
        assert!(
            e.eusama_rating.contains("before the sweep's end at 20 s"),
            "{}",
            e.eusama_rating
        );
        assert_eq!(e.phase_rating.as_deref(), Some(&*e.eusama_rating));
        let (full, _) = run_linear(1500.0, 20.0);
        let e = full.outcome.eusama.expect("a plate run");
        assert!(
            !e.eusama_rating.starts_with("not rated"),
            "{}",
            e.eusama_rating
        );
    }

    #[test]
    fn percent_is_the_minimum_over_static_not_the_inverted_formula() {
        let mut p = Preset::GoldenCar.params();
        p.gravity_m_s2 = 4000.0 / (p.sprung_mass_kg + p.unsprung_mass_kg);
        let mut acc = EusamaAccumulator::new(&p, &plate());
        for (t, f) in [(1.0, 3500.0), (5.0, 1000.0), (9.0, 2500.0), (21.0, 0.0)] {
            acc.add(t, f);
        }
        let r = acc.finish();
        assert!((r.eusama_percent - 25.0).abs() < 1e-12);
        assert_eq!(r.eusama_rating, "acceptable");
        // 25 Hz − 23/20 Hz/s · 5 s
        assert!((r.frequency_at_min_hz - 19.25).abs() < 1e-12);
        assert_eq!(rating(45.0), "good");
        assert_eq!(rating(15.0), "poor");
        assert_eq!(phase_rating(35.0), "pass");
        assert_eq!(phase_rating(34.9), "fail");
        // four samples are no fit: no phase
        assert_eq!(r.phase_min_deg, None);
    }

    #[test]
    fn natural_frequencies_of_the_golden_car() {
        let (fb, fw) = vehicle::linear::natural_frequencies(&Preset::GoldenCar.params());
        assert!((fb - 1.2073).abs() < 1e-3, "{fb}");
        assert!((fw - 10.9963).abs() < 1e-3, "{fw}");
    }

    /// A synthetic force `F_static + R sin(θ + ψ)` on the plate's phase is demodulated
    /// exactly, for every sign of ψ.
    #[test]
    fn lock_in_recovers_amplitude_and_phase_of_a_synthetic_force() {
        let p = Preset::GoldenCar.params();
        let plate = plate();
        let static_load = p.static_wheel_load();
        for psi_deg in [-170.0_f64, -90.0, -20.0, 0.0, 45.0, 135.0, 180.0] {
            let mut acc = EusamaAccumulator::new(&p, &plate);
            let psi = psi_deg.to_radians();
            for k in 0..=20_000 {
                let t = f64::from(k) * 1e-3;
                let theta = plate.phase_rad(t);
                acc.add(t, static_load + 300.0 + 200.0 * (theta + psi).sin());
            }
            let r = acc.finish();
            for b in &r.curve {
                if b.phase_deg.is_nan() {
                    continue;
                }
                assert!((b.tyre_force_amplitude_n - 200.0).abs() < 1e-6, "{b:?}");
                let want = 180.0 - psi_deg.abs();
                assert!((b.phase_deg - want).abs() < 1e-6, "ψ {psi_deg}: {b:?}");
            }
            let fitted = r.curve.iter().filter(|b| b.phase_deg.is_finite()).count();
            assert!(fitted >= r.curve.len() - 3, "{fitted} of {}", r.curve.len());
        }
    }

    /// `F̂/ẑ` of the linear quarter car (damper `c` at the damper, through the motion ratio;
    /// tyre spring and damping) at `f` [Hz]: amplitude per metre [N/m] and φ [°].
    fn analytic(p: &QuarterCarParams, c: f64, f: f64) -> (f64, f64) {
        #[derive(Clone, Copy)]
        struct C(f64, f64);
        impl std::ops::Mul for C {
            type Output = C;
            fn mul(self, o: C) -> C {
                C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
            }
        }
        impl std::ops::Sub for C {
            type Output = C;
            fn sub(self, o: C) -> C {
                C(self.0 - o.0, self.1 - o.1)
            }
        }
        impl std::ops::Div for C {
            type Output = C;
            fn div(self, o: C) -> C {
                let d = o.0 * o.0 + o.1 * o.1;
                C(
                    (self.0 * o.0 + self.1 * o.1) / d,
                    (self.1 * o.0 - self.0 * o.1) / d,
                )
            }
        }
        let w = std::f64::consts::TAU * f;
        let cw = c * p.motion_ratio * p.motion_ratio;
        let susp = C(p.spring_rate_n_m, w * cw); // k_s + c s
        let tyre = C(p.tyre_stiffness_n_m, w * p.tyre_damping_n_s_m); // k_t + c_t s
        let body = C(p.spring_rate_n_m - p.laden_sprung_mass() * w * w, w * cw);
        let wheel = C(
            p.spring_rate_n_m + p.tyre_stiffness_n_m - p.unsprung_mass_kg * w * w,
            w * (cw + p.tyre_damping_n_s_m),
        );
        // [body, −susp; −susp, wheel] (Z_s, Z_u) = (0, tyre Z_r): Z_u/Z_r = body·tyre/det
        let det = body * wheel - susp * susp;
        let hu = body * tyre / det;
        let force = tyre * (C(1.0, 0.0) - hu);
        let psi = force.1.atan2(force.0).to_degrees();
        (force.0.hypot(force.1), 180.0 - psi.abs())
    }

    fn run_linear(c: f64, duration_s: f64) -> (crate::session::Metrics, QuarterCarParams) {
        let json = serde_json::json!({
            "name": format!("linear_{c}"),
            "vehicle": { "preset": "golden_car" },
            "damper": { "model": "linear", "c_n_s_m": c },
            "eusama": { "amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 2, "duration_s": duration_s },
            "sample_rate_hz": 1000
        });
        let s =
            crate::scenario::parse_value(&crate::Env::default(), json, std::path::Path::new("."))
                .expect("valid scenario");
        let m = crate::session::run_scenario(&s, &mut ()).expect("runs");
        (m, s.vehicle)
    }

    /// The analytic check: on the plate, a linear quarter car's estimated tyre-force
    /// amplitude and phase match `F̂/ẑ` of the transfer function within 3 % and 3°, φ_min
    /// matches the transfer function's minimum over the same band within 3°, rises with the
    /// damping up to 1500 N s/m, and a nearly undamped car fails the 35° criterion.
    /// The bin nearest `f` [Hz].
    fn bin_at(e: &Eusama, f: f64) -> EusamaBin {
        *e.curve
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .expect("bins")
    }

    /// Largest amplitude [relative] and phase [°] deviations from the transfer function over
    /// the bins with centres in `[lo, hi]` Hz.
    fn deviation(e: &Eusama, p: &QuarterCarParams, c: f64, lo: f64, hi: f64) -> (f64, f64) {
        let mut worst = (0.0_f64, 0.0_f64);
        for b in e
            .curve
            .iter()
            .filter(|b| (lo..=hi).contains(&b.frequency_hz))
        {
            let (amp, phase) = analytic(p, c, b.frequency_hz);
            let rel = b.tyre_force_amplitude_n / (amp * 0.003) - 1.0;
            worst = (
                worst.0.max(rel.abs()),
                worst.1.max((b.phase_deg - phase).abs()),
            );
        }
        worst
    }

    /// φ_min of the transfer function over the band of `e` (0.01 Hz steps).
    fn analytic_phase_min(e: &Eusama, p: &QuarterCarParams, c: f64) -> f64 {
        let lo = e.body_resonance_hz.max(e.curve[0].frequency_hz);
        let n = ((e.wheel_resonance_hz - lo) / 0.01) as usize;
        (0..=n)
            .map(|k| analytic(p, c, lo + 0.01 * k as f64).1)
            .fold(f64::INFINITY, f64::min)
    }

    /// The analytic check, part 1, the estimator: on a slow sweep (25 → 2 Hz in 80 s, close
    /// to steady state) a linear quarter car's estimated tyre-force amplitude and phase match
    /// `F̂/ẑ` of the transfer function within 5 % and 3° in every bin from 3 to 24 Hz, and
    /// φ_min matches the transfer function's minimum over the same band within 2°.
    #[test]
    fn phase_and_amplitude_match_the_linear_transfer_function() {
        for c in [500.0, 1500.0, 3000.0] {
            let (m, p) = run_linear(c, 80.0);
            assert_eq!(
                m.outcome.road_holding.lift_off_s, 0.0,
                "c = {c}: stays linear"
            );
            let e = m.outcome.eusama.expect("a plate run has a EUSAMA result");
            let (amp, phase) = deviation(&e, &p, c, 3.0, 24.0);
            let got = e.phase_min_deg.expect("bins in the band");
            let want = analytic_phase_min(&e, &p, c);
            println!(
                "80 s sweep, c = {c}: worst amplitude {:.2} %, phase {phase:.2}°; \
                 φ_min {got:.2}° vs {want:.2}°",
                100.0 * amp
            );
            assert!(amp < 0.05 && phase < 3.0, "c = {c}: {amp}, {phase}°");
            assert!((got - want).abs() < 2.0, "c = {c}: φ_min {got} vs {want}");
        }
    }

    /// The analytic check, part 2, the rig's sweep (25 → 2 Hz in 20 s, 1.15 Hz/s): where the
    /// response is quasi-steady (4–8 and 14–20 Hz) amplitude and phase match the transfer
    /// function within 3 % and 3° (near a lightly damped wheel hop the sweep is too fast for
    /// steady state: c = 500 N s/m deviates by up to 14 % / 6° at 10–11 Hz, see the module
    /// docs); φ_min rises with the damping up to 1500 N s/m, a nearly undamped car
    /// (100 N s/m) fails the 35° criterion, and at 3000 N s/m φ_min falls again but passes.
    #[test]
    fn phase_min_on_the_rig_sweep_rises_with_damping_and_fails_undamped() {
        let mut phase_min = Vec::new();
        for c in [100.0, 500.0, 1500.0, 3000.0] {
            let (m, p) = run_linear(c, 20.0);
            let e = m.outcome.eusama.expect("a plate run has a EUSAMA result");
            if c >= 500.0 {
                for (lo, hi) in [(4.0, 8.0), (14.0, 20.0)] {
                    let (amp, phase) = deviation(&e, &p, c, lo, hi);
                    assert!(
                        amp < 0.03 && phase < 3.0,
                        "c = {c}, {lo}–{hi} Hz: {amp}, {phase}°"
                    );
                }
            }
            let b = bin_at(&e, e.frequency_at_phase_min_hz.expect("bins in the band"));
            println!(
                "20 s sweep, c = {c}: φ_min {:.2}° ({:?}) at {:.3} Hz; transfer function {:.2}°",
                b.phase_deg,
                e.phase_rating,
                b.frequency_hz,
                analytic_phase_min(&e, &p, c)
            );
            phase_min.push(e.phase_min_deg.expect("bins in the band"));
        }
        assert!(phase_min[0] < 20.0, "{phase_min:?}");
        assert!(
            phase_min[0] < phase_min[1] && phase_min[1] < phase_min[2],
            "{phase_min:?}"
        );
        assert!(
            phase_min[3] < phase_min[2] && phase_min[3] > 60.0,
            "{phase_min:?}"
        );
        assert_eq!(phase_rating(phase_min[0]), "fail");
        assert_eq!(phase_rating(phase_min[2]), "pass");
    }
}
