//! The frequency response of the quarter car (`qcar response`): a stepped sine. For each
//! damper, road amplitude `Z_r` and frequency `f`, the scenario's car drives a sinusoidal
//! road `z_r = Z_r sin(2π f t)` (the scenario's own path: [`qcar_core::session`], so a point
//! of the sweep is `qcar run` on that sine road); after the transient has died out the first
//! harmonic of each output is taken by a Fourier fit over whole cycles and divided by the
//! road's own:
//!
//! - body acceleration per road displacement, `A_s / Z_r` [1/s²];
//! - dynamic tyre load over the static load per road displacement, `(F_t − F_static) /
//!   (F_static Z_r)` [1/m];
//! - suspension travel per road displacement, `(z_s − z_u) / Z_r` [–];
//!
//! each as a gain and a phase [°] against the road. A nonlinear damper's response depends on
//! the amplitude, hence several. Beside them: the linear car with the damper's
//! energy-equivalent coefficient ([`equivalent_c`]; [`vehicle::linear::response`]), the
//! undamped natural frequencies, and the ISO 2631-1 Wk weighting.
//!
//! Settling: each frequency runs [`SETTLE_CYCLES`] cycles and at least [`SETTLE_S`] seconds
//! before the analysed [`ANALYSIS_CYCLES`] cycles (at least [`ANALYSIS_S`] seconds): the body
//! mode's transient, `e^{−ζ ω_b t}` with `ζ ω_b` ≈ 1.5 /s on a passenger car, has decayed to
//! below 1e-4 by then. The sample rate is a whole number of samples per cycle (at least
//! [`SAMPLES_PER_CYCLE`], and the Wk filter's 1 kHz), so that the analysed window is a
//! whole number of cycles of whole samples.

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

use crate::error::{Error, Result, refuse};
use damper::Damper;
use damper::rig::RigSettings;
use rayon::prelude::*;
use serde::Serialize;
use vehicle::{QuarterCarParams, RoadSpec, Sample, SampleSink};

use qcar_core::Env;
use qcar_core::scenario::{Scenario, ScenarioFile};

/// Cycles before the analysed ones, at the least.
pub const SETTLE_CYCLES: u32 = 8;
/// Seconds before the analysed cycles, at the least [s].
pub const SETTLE_S: f64 = 6.0;
/// Analysed cycles, at the least.
pub const ANALYSIS_CYCLES: u32 = 4;
/// Seconds of analysed cycles, at the least [s].
pub const ANALYSIS_S: f64 = 1.0;
/// Samples per cycle, at the least.
pub const SAMPLES_PER_CYCLE: u32 = 64;
/// The forward speed of the stepped sine [m/s]: the road's wavelength is `speed / f` (the
/// quarter car responds to the road's time history only).
pub const SPEED_M_S: f64 = 10.0;
/// The default road amplitudes [m]: 1, 3 and 10 mm.
pub const DEFAULT_AMPLITUDES_M: [f64; 3] = [0.001, 0.003, 0.01];
/// The default band [Hz] and its number of log-spaced points.
pub const DEFAULT_BAND_HZ: (f64, f64, usize) = (0.5, 25.0, 30);
/// Most frequencies, amplitudes and dampers of one sweep.
pub const MAX_FREQUENCIES: usize = 400;
/// See [`MAX_FREQUENCIES`].
pub const MAX_AMPLITUDES: usize = 20;
/// See [`MAX_FREQUENCIES`].
pub const MAX_DAMPERS: usize = 20;

/// The default frequencies: [`DEFAULT_BAND_HZ`] log-spaced.
pub fn default_frequencies() -> Vec<f64> {
    let (lo, hi, n) = DEFAULT_BAND_HZ;
    (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// The peak velocity [m/s] and frequency [Hz] of the rig test that defines a damper's
/// energy-equivalent coefficient (`docs/damper.md`, the shipped linear equivalents).
pub const EQUIVALENT_AT: (f64, f64) = (0.26, 1.5);

/// The linear coefficient [N s/m] that dissipates the energy `E` per cycle of `model` on the
/// rig at [`EQUIVALENT_AT`] (a sine of amplitude `a = v / ω`): `c = E / (π ω a²)`.
pub fn equivalent_c(model: &dyn Damper) -> Result<f64> {
    let (v, f) = EQUIVALENT_AT;
    let w = TAU * f;
    let a = v / w;
    let s = damper::rig::run(model, &RigSettings::sine(a, f, 4), |_| {})?;
    Ok(s.energy / (PI * w * a * a))
}

/// The damper of a sweep: its label and the scenario's `damper` value.
#[derive(Debug, Clone)]
pub struct SweepDamper {
    /// The label of its curves.
    pub label: String,
    /// Where it came from (a damper file, or the scenario's own damper).
    pub source: String,
    /// The spec the scenario runs with.
    pub spec: qcar_core::scenario::DamperSpec,
}

/// One point of the sweep (keys carry their units).
#[derive(Debug, Clone, Serialize)]
pub struct ResponsePoint {
    /// The damper's label.
    pub damper: String,
    /// Road amplitude [m].
    pub amplitude_m: f64,
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// |body acceleration| per road displacement [1/s²].
    pub accel_gain_1_s2: Option<f64>,
    /// Phase of the body acceleration against the road [°], in (−180, 180].
    pub accel_phase_deg: Option<f64>,
    /// |dynamic tyre load / static load| per road displacement [1/m].
    pub tyre_load_gain_1_m: Option<f64>,
    /// Phase of the dynamic tyre load against the road [°].
    pub tyre_load_phase_deg: Option<f64>,
    /// |suspension travel| per road displacement [–].
    pub travel_gain: Option<f64>,
    /// Phase of the suspension travel against the road [°].
    pub travel_phase_deg: Option<f64>,
    /// The tyre left the road in the analysed cycles (the response is no longer linear).
    pub lift_off: Option<bool>,
    /// A stop was touched in the analysed cycles.
    pub stop_contact: Option<bool>,
    /// The damper velocity went beyond the table of a damper given by data (a map), so
    /// its force was extrapolated (`None` for a model without a table).
    pub extrapolated: Option<bool>,
    /// Why this point failed (the others ran).
    pub error: Option<String>,
}

/// The Fourier sums of one output over the analysed window.
#[derive(Debug, Clone, Copy, Default)]
struct Harmonic {
    cos: f64,
    sin: f64,
}

impl Harmonic {
    fn add(&mut self, y: f64, c: f64, s: f64) {
        self.cos += y * c;
        self.sin += y * s;
    }

    /// The complex amplitude `b + i a` of `a cos ωt + b sin ωt` (times `N/2`).
    fn complex(&self) -> (f64, f64) {
        (self.sin, self.cos)
    }
}

/// `y / r` of two complex amplitudes, as (gain, phase [°]).
fn ratio(y: (f64, f64), r: (f64, f64)) -> (f64, f64) {
    let d = r.0 * r.0 + r.1 * r.1;
    let re = (y.0 * r.0 + y.1 * r.1) / d;
    let im = (y.1 * r.0 - y.0 * r.1) / d;
    (re.hypot(im), im.atan2(re).to_degrees())
}

/// The sink of one point: the first harmonics of the road and the outputs over the samples
/// from `t_start` on.
struct FourierSink {
    omega: f64,
    t_start: f64,
    t_end: f64,
    static_load: f64,
    n: u64,
    road: Harmonic,
    accel: Harmonic,
    tyre: Harmonic,
    travel: Harmonic,
    lift_off: bool,
    stop: bool,
}

impl SampleSink for FourierSink {
    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        if s.t < self.t_start || s.t >= self.t_end {
            return Ok(());
        }
        let (sin, cos) = (self.omega * s.t).sin_cos();
        self.n += 1;
        self.road.add(s.road_height_m, cos, sin);
        self.accel.add(s.body_a_m_s2, cos, sin);
        self.tyre.add(
            (s.tyre_force_n - self.static_load) / self.static_load,
            cos,
            sin,
        );
        self.travel.add(s.suspension_travel_m, cos, sin);
        self.lift_off |= !s.contact;
        self.stop |= s.stop_force_n != 0.0;
        Ok(())
    }
}

/// The scenario of one point: `base` with the damper `spec`, a sine road of amplitude `a`
/// [m] and frequency `f` [Hz] at [`SPEED_M_S`], the settling and analysed cycles and a whole
/// number of samples per cycle. Returns it with the start of the analysed window [s].
pub fn point_scenario(
    base: &ScenarioFile,
    spec: &qcar_core::scenario::DamperSpec,
    a: f64,
    f: f64,
) -> (ScenarioFile, f64) {
    let settle = SETTLE_CYCLES.max((SETTLE_S * f).ceil() as u32);
    let analysed = ANALYSIS_CYCLES.max((ANALYSIS_S * f).ceil() as u32);
    let per_cycle =
        SAMPLES_PER_CYCLE.max((qcar_core::metrics::wk_filter::MIN_RATE_HZ / f).ceil() as u32);
    let mut file = base.clone();
    file.damper = spec.clone();
    file.road = Some(RoadSpec::Sine {
        amplitude_m: a,
        wavelength_m: SPEED_M_S / f,
    });
    file.eusama = None;
    #[cfg(feature = "rapier")]
    {
        file.course = None;
        file.co_simulation = None;
    }
    file.speed_m_s = Some(SPEED_M_S);
    file.distance_m = None;
    file.duration_s = Some(f64::from(settle + analysed) / f);
    file.sample_rate_hz = f * f64::from(per_cycle);
    (file, f64::from(settle) / f)
}

/// One point of the sweep.
fn point(
    env: &Env,
    base: &ScenarioFile,
    dir: &std::path::Path,
    d: &SweepDamper,
    a: f64,
    f: f64,
) -> ResponsePoint {
    let mut p = ResponsePoint {
        damper: d.label.clone(),
        amplitude_m: a,
        frequency_hz: f,
        accel_gain_1_s2: None,
        accel_phase_deg: None,
        tyre_load_gain_1_m: None,
        tyre_load_phase_deg: None,
        travel_gain: None,
        travel_phase_deg: None,
        lift_off: None,
        stop_contact: None,
        extrapolated: None,
        error: None,
    };
    if env.cancel.is_cancelled() {
        p.error = Some(format!("not run: {}", env.cancel.cause()));
        return p;
    }
    let run = || -> Result<(FourierSink, Option<bool>)> {
        let (file, t_start) = point_scenario(base, &d.spec, a, f);
        let s = Scenario::from_file(env, file, dir)?;
        let mut sink = FourierSink {
            omega: TAU * f,
            // half a sample early: the first sample of the window is at t_start; the last
            // sample, at the end, is the first of the next cycle
            t_start: t_start - 0.5 / s.sample_rate_hz,
            t_end: s.duration_s - 0.5 / s.sample_rate_hz,
            static_load: s.vehicle.static_wheel_load(),
            n: 0,
            road: Harmonic::default(),
            accel: Harmonic::default(),
            tyre: Harmonic::default(),
            travel: Harmonic::default(),
            lift_off: false,
            stop: false,
        };
        let m = qcar_core::session::run_scenario_with(&s, &mut sink, &env.cancel)?;
        if m.interrupted {
            return Err(Error::RunInterrupted(m.reason.unwrap_or_default()));
        }
        Ok((sink, m.outcome.map_range.map(|r| r.extrapolated())))
    };
    // a panic in the model is this point's error; the other points run
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Err(Error::Panicked(msg))
    });
    match result {
        Ok((sink, extrapolated)) if sink.n > 0 => {
            p.extrapolated = extrapolated;
            let road = sink.road.complex();
            let (g, ph) = ratio(sink.accel.complex(), road);
            p.accel_gain_1_s2 = Some(g);
            p.accel_phase_deg = Some(ph);
            let (g, ph) = ratio(sink.tyre.complex(), road);
            p.tyre_load_gain_1_m = Some(g);
            p.tyre_load_phase_deg = Some(ph);
            let (g, ph) = ratio(sink.travel.complex(), road);
            p.travel_gain = Some(g);
            p.travel_phase_deg = Some(ph);
            p.lift_off = Some(sink.lift_off);
            p.stop_contact = Some(sink.stop);
        }
        Ok(_) => p.error = Some("no sample in the analysed cycles".into()),
        Err(e) => p.error = Some(format!("{e:#}")),
    }
    p
}

/// The linear car's response with coefficient `c` [N s/m] at `f` [Hz]: the three gains and
/// phases as [`ResponsePoint`] defines them.
pub fn linear_point(car: &QuarterCarParams, c: f64, f: f64) -> [(f64, f64); 3] {
    let r = vehicle::linear::response(car, c, TAU * f);
    let deg = |im: f64, re: f64| im.atan2(re).to_degrees();
    let w2 = r.omega * r.omega;
    // body acceleration −ω² Z_s; the tyre load over the static; the travel Z_s − Z_u
    let (ar, ai) = (-w2 * r.body.re, -w2 * r.body.im);
    let st = car.static_wheel_load();
    let (tr, ti) = (r.tyre_force.re / st, r.tyre_force.im / st);
    let (sr, si) = (r.body.re - r.wheel.re, r.body.im - r.wheel.im);
    [
        (ar.hypot(ai), deg(ai, ar)),
        (tr.hypot(ti), deg(ti, tr)),
        (sr.hypot(si), deg(si, sr)),
    ]
}

/// The settings of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSettings {
    /// Road amplitudes [m].
    pub amplitudes_m: Vec<f64>,
    /// Frequencies [Hz], increasing.
    pub frequencies_hz: Vec<f64>,
}

impl SweepSettings {
    /// Checks the lists: non-empty, bounded, finite and positive; frequencies increasing,
    /// from 0.1 to 100 Hz; amplitudes distinct and at most 0.2 m.
    pub fn validate(&self) -> Result<()> {
        let n = self.frequencies_hz.len();
        if n == 0 || n > MAX_FREQUENCIES {
            refuse!("--frequencies: {n} values; allowed are 1 to {MAX_FREQUENCIES}");
        }
        let n = self.amplitudes_m.len();
        if n == 0 || n > MAX_AMPLITUDES {
            refuse!("--amplitudes: {n} values; allowed are 1 to {MAX_AMPLITUDES}");
        }
        for &f in &self.frequencies_hz {
            if !(f.is_finite() && (0.1..=100.0).contains(&f)) {
                refuse!("--frequencies: {f} Hz: allowed are frequencies from 0.1 to 100 Hz");
            }
        }
        for w in self.frequencies_hz.windows(2) {
            if w[1] <= w[0] {
                refuse!(
                    "--frequencies: {} after {}: allowed are increasing frequencies",
                    w[1],
                    w[0]
                );
            }
        }
        for (i, &a) in self.amplitudes_m.iter().enumerate() {
            if !(a.is_finite() && a > 0.0 && a <= 0.2) {
                refuse!("--amplitudes: {a} m: allowed are road amplitudes > 0 and at most 0.2 m");
            }
            // one amplitude twice ran every point twice and wrote duplicate rows
            if self.amplitudes_m[..i].contains(&a) {
                refuse!("--amplitudes: {a} m given twice: allowed are distinct amplitudes");
            }
        }
        Ok(())
    }
}

/// The result of a sweep.
pub struct Sweep {
    /// A point per damper, amplitude and frequency (in that order).
    pub points: Vec<ResponsePoint>,
    /// Each damper's energy-equivalent coefficient [N s/m] (`None` where the rig test
    /// failed).
    pub equivalent_c: Vec<Option<f64>>,
    /// The car's undamped natural frequencies (body, wheel hop) [Hz].
    pub natural_hz: (f64, f64),
}

/// Runs the sweep of `dampers` on the car of `base` (a resolved scenario from `dir`), in
/// parallel on all cores; a failed point keeps its error and the rest run.
pub fn run(
    env: &Env,
    base: &Scenario,
    dir: &std::path::Path,
    dampers: &[SweepDamper],
    settings: &SweepSettings,
) -> Result<Sweep> {
    let jobs: Vec<(usize, f64, f64)> = (0..dampers.len())
        .flat_map(|d| {
            settings
                .amplitudes_m
                .iter()
                .flat_map(move |&a| settings.frequencies_hz.iter().map(move |&f| (d, a, f)))
        })
        .collect();
    let file = &base.resolved;
    let points: Vec<ResponsePoint> = jobs
        .par_iter()
        .map(|&(d, a, f)| point(env, file, dir, &dampers[d], a, f))
        .collect();
    let equivalent_c = dampers
        .iter()
        .map(|d| {
            let mut f = file.clone();
            f.damper = d.spec.clone();
            let s = Scenario::from_file(env, f, dir).ok()?;
            equivalent_c(s.damper.as_ref()).ok()
        })
        .collect();
    Ok(Sweep {
        points,
        equivalent_c,
        natural_hz: vehicle::linear::natural_frequencies(&base.vehicle),
    })
}

/// Writes `response.csv`, `response.json` and `response.png`/`.svg` of `sweep` into `out`
/// (which exists); returns the files written.
pub fn write(
    env: &Env,
    out: &std::path::Path,
    car: &QuarterCarParams,
    dampers: &[SweepDamper],
    settings: &SweepSettings,
    sweep: &Sweep,
) -> Result<Vec<PathBuf>> {
    let files = &env.files;
    let mut written = Vec::new();
    let path = out.join("response.csv");
    write_csv(env, &path, &sweep.points)?;
    written.push(path);
    let path = out.join("response.json");
    let doc = serde_json::json!({
        "settings": settings,
        "speed_m_s": SPEED_M_S,
        "natural_frequencies_hz": {"body": sweep.natural_hz.0, "wheel_hop": sweep.natural_hz.1},
        "dampers": dampers.iter().zip(&sweep.equivalent_c).map(|(d, c)| serde_json::json!({
            "label": d.label,
            "source": d.source,
            "model": d.spec.model_name(),
            "equivalent_c_n_s_m": c,
        })).collect::<Vec<_>>(),
        "points": sweep.points,
    });
    qcar_core::formats::atomic::write_json(files, &path, &doc)?;
    written.push(path);
    let charts = charts(car, dampers, settings, sweep);
    let (fb, fw) = sweep.natural_hz;
    let marks = [
        (fb, format!("body {fb:.2} Hz")),
        (fw, format!("wheel hop {fw:.1} Hz")),
    ];
    if charts.iter().all(|c| !c.chart.series.is_empty()) {
        for ext in ["png", "svg"] {
            let path = out.join(format!("response.{ext}"));
            qcar_plot::write_bode(files, &path, &charts, 2, (560, 420), &marks)?;
            written.push(path);
        }
    }
    Ok(written)
}

/// Writes the points as CSV, units in the column names.
fn write_csv(env: &Env, path: &std::path::Path, points: &[ResponsePoint]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "damper",
        "amplitude_m",
        "frequency_hz",
        "accel_gain_1_s2",
        "accel_phase_deg",
        "tyre_load_gain_1_m",
        "tyre_load_phase_deg",
        "travel_gain",
        "travel_phase_deg",
        "lift_off",
        "stop_contact",
        "extrapolated",
        "error",
    ])?;
    let num = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let flag = |x: Option<bool>| x.map_or(String::new(), |v| v.to_string());
    for p in points {
        w.write_record([
            p.damper.clone(),
            p.amplitude_m.to_string(),
            p.frequency_hz.to_string(),
            num(p.accel_gain_1_s2),
            num(p.accel_phase_deg),
            num(p.tyre_load_gain_1_m),
            num(p.tyre_load_phase_deg),
            num(p.travel_gain),
            num(p.travel_phase_deg),
            flag(p.lift_off),
            flag(p.stop_contact),
            flag(p.extrapolated),
            p.error.clone().unwrap_or_default(),
        ])?;
    }
    Ok(qcar_core::formats::atomic::write_text(
        &env.files,
        path,
        &crate::outputs::csv_text(w)?,
    )?)
}

/// Phases [°] made continuous along the frequencies (a jump of more than 180° between
/// neighbours is a wrap of ±360°).
fn unwrap(points: &mut [(f64, f64)]) {
    for k in 1..points.len() {
        let prev = points[k - 1].1;
        while points[k].1 - prev > 180.0 {
            points[k].1 -= 360.0;
        }
        while points[k].1 - prev < -180.0 {
            points[k].1 += 360.0;
        }
    }
}

/// The panels: gains on top (body acceleration, its Wk-weighted value, tyre load, travel),
/// phases below (and the Wk weighting under its column); a curve per damper and amplitude
/// with markers at the points, and the linear car with each damper's equivalent coefficient.
fn charts(
    car: &QuarterCarParams,
    dampers: &[SweepDamper],
    settings: &SweepSettings,
    sweep: &Sweep,
) -> Vec<qcar_plot::BodeChart> {
    let n_amp = settings.amplitudes_m.len();
    let (lo, hi) = (
        settings.frequencies_hz[0],
        settings.frequencies_hz[settings.frequencies_hz.len() - 1],
    );
    let dense: Vec<f64> = (0..=160)
        .map(|k| lo * (hi / lo).powf(f64::from(k) / 160.0))
        .collect();
    let mut curves = Curves::default();
    for (di, d) in dampers.iter().enumerate() {
        for (ai, &a) in settings.amplitudes_m.iter().enumerate() {
            let mine: Vec<&ResponsePoint> = sweep
                .points
                .iter()
                .filter(|p| p.damper == d.label && p.amplitude_m == a)
                .collect();
            let label = format!("{} · {} mm", d.label, (a * 1e4).round() / 10.0);
            curves.add_measured(&mine, label, Some(di * (n_amp + 1) + ai));
        }
        if let Some(c) = sweep.equivalent_c[di] {
            let label = format!("{} · linear car, c = {:.0} N s/m", d.label, c);
            curves.add_linear(car, c, &dense, label, Some(di * (n_amp + 1) + n_amp));
        }
    }
    curves.panels(&dense)
}

/// A curve's points, (frequency [Hz], value).
type Curve = Vec<(f64, f64)>;

/// The curves of the four outputs (0 body acceleration, 1 its Wk-weighted value, 2 tyre
/// load, 3 travel): gains and phases, each with the label on the acceleration's gain only.
#[derive(Default)]
struct Curves {
    gains: [Vec<qcar_plot::Series>; 4],
    phases: [Vec<qcar_plot::Series>; 4],
}

impl Curves {
    /// One curve per output through the `points` of one damper and amplitude, with markers.
    fn add_measured(&mut self, points: &[&ResponsePoint], label: String, color: Option<usize>) {
        let wk = qcar_core::metrics::wk_filter::magnitude;
        // gain and phase of output `k` of a point
        let of = |p: &ResponsePoint, k: usize| -> Option<(f64, f64)> {
            Some(match k {
                0 => (p.accel_gain_1_s2?, p.accel_phase_deg?),
                1 => (p.accel_gain_1_s2? * wk(p.frequency_hz), p.accel_phase_deg?),
                2 => (p.tyre_load_gain_1_m?, p.tyre_load_phase_deg?),
                _ => (p.travel_gain?, p.travel_phase_deg?),
            })
        };
        for k in 0..4 {
            let gain: Curve = points
                .iter()
                .filter_map(|p| Some((p.frequency_hz, of(p, k)?.0)))
                .filter(|(_, g)| *g > 0.0)
                .collect();
            let mut phase: Curve = points
                .iter()
                .filter_map(|p| Some((p.frequency_hz, of(p, k)?.1)))
                .collect();
            unwrap(&mut phase);
            self.push(k, &label, (gain, phase), true, color);
        }
    }

    /// The linear car with damping `c` [N s/m] at the frequencies `dense` [Hz], without
    /// markers.
    fn add_linear(
        &mut self,
        car: &QuarterCarParams,
        c: f64,
        dense: &[f64],
        label: String,
        color: Option<usize>,
    ) {
        let wk = qcar_core::metrics::wk_filter::magnitude;
        let lin: Vec<[(f64, f64); 3]> = dense.iter().map(|&f| linear_point(car, c, f)).collect();
        for k in 0..4 {
            let idx = match k {
                0 | 1 => 0,
                2 => 1,
                _ => 2,
            };
            let gain: Curve = dense
                .iter()
                .zip(&lin)
                .map(|(&f, l)| (f, if k == 1 { l[idx].0 * wk(f) } else { l[idx].0 }))
                .collect();
            let mut phase: Curve = dense
                .iter()
                .zip(&lin)
                .map(|(&f, l)| (f, l[idx].1))
                .collect();
            unwrap(&mut phase);
            self.push(k, &label, (gain, phase), false, color);
        }
    }

    /// Output `k`'s gain and phase curves (`label` on the acceleration's gain only).
    fn push(
        &mut self,
        k: usize,
        label: &str,
        (gain, phase): (Curve, Curve),
        markers: bool,
        color: Option<usize>,
    ) {
        self.gains[k].push(qcar_plot::Series {
            label: if k == 0 {
                label.to_string()
            } else {
                String::new()
            },
            points: gain,
            markers,
            color,
        });
        self.phases[k].push(qcar_plot::Series {
            label: String::new(),
            points: phase,
            markers,
            color,
        });
    }

    /// The eight panels: the four gains on top; below them the acceleration's phase, the
    /// gain |W_k(f)| of the ISO 2631-1 weighting on a log axis (under the weighted
    /// acceleration, whose phase is the acceleration's), the tyre load's and the travel's
    /// phase.
    fn panels(self, dense: &[f64]) -> Vec<qcar_plot::BodeChart> {
        use qcar_plot::{BodeChart, Chart, Series, YAxis};
        let wk = qcar_core::metrics::wk_filter::magnitude;
        let x = "frequency f [Hz]".to_string();
        let gain = |title: &str, y: &str, series: Vec<Series>| BodeChart {
            chart: Chart {
                title: title.into(),
                x_label: x.clone(),
                y_label: y.into(),
                series,
            },
            y: YAxis::Log,
        };
        let phase = |title: &str, series: Vec<Series>| BodeChart {
            chart: Chart {
                title: title.into(),
                x_label: x.clone(),
                y_label: "phase against the road [°]".into(),
                series,
            },
            y: YAxis::Linear,
        };
        let [g0, g1, g2, g3] = self.gains;
        let [p0, _p1, p2, p3] = self.phases;
        let wk_curve = Series {
            label: String::new(),
            points: dense.iter().map(|&f| (f, wk(f))).collect(),
            markers: false,
            color: Some(7),
        };
        vec![
            gain("Body acceleration", "|a_s / z_r| [(m/s²)/m]", g0),
            gain(
                "Wk-weighted body acceleration",
                "|W_k · a_s / z_r| [(m/s²)/m]",
                g1,
            ),
            gain("Dynamic tyre load", "|ΔF_t / F_static / z_r| [1/m]", g2),
            gain("Suspension travel", "|(z_s − z_u) / z_r| [–]", g3),
            phase("Body acceleration", p0),
            BodeChart {
                chart: Chart {
                    title: "ISO 2631-1 weighting W_k".into(),
                    x_label: x.clone(),
                    y_label: "|W_k(f)| [–]".into(),
                    series: vec![wk_curve],
                },
                y: YAxis::Log,
            },
            phase("Dynamic tyre load", p2),
            phase("Suspension travel", p3),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fourier_ratio_of_a_shifted_sine_is_its_gain_and_phase() {
        let (w, n) = (TAU * 2.0, 400);
        let (mut y, mut r) = (Harmonic::default(), Harmonic::default());
        for k in 0..n {
            let t = k as f64 / (n as f64 * 2.0) * 4.0; // four cycles of 2 Hz
            let (s, c) = (w * t).sin_cos();
            r.add(0.003 * (w * t).sin() + 0.01, c, s);
            y.add(5.0 * (w * t + 0.5).sin() - 2.0, c, s);
        }
        let (g, ph) = ratio(y.complex(), r.complex());
        assert!((g - 5.0 / 0.003).abs() < 1e-9 * g, "{g}");
        assert!((ph - 0.5f64.to_degrees()).abs() < 1e-9, "{ph}");
    }

    /// An amplitude given twice is refused (every point ran twice, in duplicate rows);
    /// distinct ones in any order pass.
    #[test]
    fn an_amplitude_given_twice_is_refused() {
        let settings = |a: &[f64]| SweepSettings {
            amplitudes_m: a.to_vec(),
            frequencies_hz: vec![1.0, 2.0],
        };
        let e = settings(&[0.01, 0.003, 0.01]).validate().unwrap_err();
        assert!(
            e.to_string().contains("--amplitudes: 0.01 m given twice"),
            "{e}"
        );
        assert!(settings(&[0.01, 0.003]).validate().is_ok());
    }

    #[test]
    fn the_default_band_is_log_spaced_from_half_a_hertz_to_25() {
        let f = default_frequencies();
        assert_eq!(f.len(), 30);
        assert!((f[0] - 0.5).abs() < 1e-12 && (f[29] - 25.0).abs() < 1e-9);
        let r = f[1] / f[0];
        assert!(f.windows(2).all(|w| (w[1] / w[0] - r).abs() < 1e-9));
    }
}
