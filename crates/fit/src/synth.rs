//! Synthetic dyno measurements: a twin-tube of known parameters on the rig, sampled as a dyno
//! records a sine test, with seeded Gaussian noise on the force. For the fit's tests (does it
//! recover the parameters it was given?) and the shipped example data (`scenarios/dyno/`,
//! written by `cargo run -p qcar --example synth_dyno`).

use std::f64::consts::TAU;

use crate::error::Result;
use damper::ode::SolverOptions;
use damper::rig::excitation::Excitation;
use damper::rig::{self, RigSettings};
use damper::{Damper, OrificeLaw, TwinTube, TwinTubeParams};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// A dyno sine test to synthesise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineTest {
    /// Stroke amplitude [m].
    pub amplitude: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Phase of the stroke at the record's t = 0 [rad].
    pub phase: f64,
    /// Whole cycles run before the record starts (the damper is in its steady state).
    pub lead_cycles: u32,
    /// Recorded duration, in cycles.
    pub cycles: f64,
    /// Samples per second [Hz].
    pub rate: f64,
    /// Standard deviation of the force noise [N].
    pub noise_n: f64,
    /// Standard deviation of the stroke noise [m].
    pub noise_m: f64,
}

/// Gaussian samples (Box–Muller) from a seeded ChaCha8.
pub struct Gauss(ChaCha8Rng);

impl Gauss {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }
    /// One standard normal sample.
    pub fn sample(&mut self) -> f64 {
        let u = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(&mut self.0), u(&mut self.0));
        (-2.0 * a.ln()).sqrt() * (TAU * b).cos()
    }
}

/// The record `[t, x, F]` of `test` on the twin-tube `params` (rtol 1e-10), noise drawn
/// with `seed`.
pub fn sine_run(
    params: &TwinTubeParams,
    law: OrificeLaw,
    test: &SineTest,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    let damper = TwinTube::new(params.clone(), law)?;
    sine_run_of(&damper, test, seed)
}

/// The record `[t, x, F]` of `test` on any damper (rtol 1e-10), noise drawn with `seed`.
pub fn sine_run_of(damper: &dyn Damper, test: &SineTest, seed: u64) -> Result<Vec<[f64; 3]>> {
    let lead = f64::from(test.lead_cycles) / test.frequency;
    let record = test.cycles / test.frequency;
    let n = (record * test.rate).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| lead + k as f64 / test.rate).collect();
    let duration = lead + record;
    let settings = RigSettings {
        excitation: Excitation::Harmonic {
            offset: 0.0,
            amplitude: test.amplitude,
            frequency: test.frequency,
            phase: test.phase,
        },
        duration,
        sample_dt: duration,
        window_start: 0.0,
        solver: SolverOptions {
            rtol: 1e-10,
            max_steps: rig::step_budget(duration),
            ..SolverOptions::default()
        },
    };
    let mut gauss = Gauss::new(seed);
    let mut rows = Vec::with_capacity(n);
    rig::integrate_at(damper, &settings, &times, |_, x, v, y| {
        let f = damper.force(x, v, y);
        rows.push([
            rows.len() as f64 / test.rate,
            x + test.noise_m * gauss.sample(),
            f + test.noise_n * gauss.sample(),
        ]);
    })?;
    Ok(rows)
}

/// The peak table `[v, F_rebound, F_compression]` of sine tests at `amplitude` [m] and the
/// peak velocities `velocities` [m/s] on the twin-tube `params` (4 cycles, the last
/// analysed, rtol 1e-10), with force noise of `noise_n` [N].
pub fn peak_table(
    params: &TwinTubeParams,
    law: OrificeLaw,
    amplitude: f64,
    velocities: &[f64],
    noise_n: f64,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    let damper = TwinTube::new(params.clone(), law)?;
    let mut gauss = Gauss::new(seed);
    velocities
        .iter()
        .map(|&v| {
            let mut s = RigSettings::sine(amplitude, v / (TAU * amplitude), 3);
            s.solver.rtol = 1e-10;
            let summary = rig::run(&damper, &s, |_| {})?;
            Ok([
                v,
                summary.force_max + noise_n * gauss.sample(),
                summary.force_min + noise_n * gauss.sample(),
            ])
        })
        .collect()
}

/// Peak velocities of the shipped sine runs (`scenarios/dyno/hard_vNNN.csv`) [m/s].
pub const SHIPPED_VELOCITIES: [f64; 5] = [0.05, 0.1, 0.26, 0.52, 1.0];
/// Peak velocities of the shipped peak table (`scenarios/dyno/hard_peaks.csv`) [m/s].
pub const SHIPPED_TABLE: [f64; 10] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.52, 0.7, 0.85, 1.0, 1.3];

/// The files of `scenarios/dyno/` as (file name, text): the twin-tube `hard` on a dyno with
/// a 50 mm stroke (a = 25 mm). Five sine tests at [`SHIPPED_VELOCITIES`], recorded at 1 kHz
/// for three cycles after two lead cycles, 5 N RMS noise on the force and 0.01 mm on the
/// stroke, rounded to 0.1 ms, 0.1 µm and 0.01 N; and the peak table at [`SHIPPED_TABLE`]
/// with 5 N noise, rounded to 0.1 N. Written by `cargo run --release -p qcar --example
/// synth_dyno -- scenarios/dyno`; a test regenerates and compares them.
pub fn shipped(hard: &TwinTubeParams) -> Result<Vec<(String, String)>> {
    let a = 0.025;
    let mut files = Vec::new();
    for (k, v) in SHIPPED_VELOCITIES.into_iter().enumerate() {
        let test = SineTest {
            amplitude: a,
            frequency: v / (TAU * a),
            phase: 0.4 + k as f64,
            lead_cycles: 2,
            cycles: 3.0,
            rate: 1000.0,
            noise_n: 5.0,
            noise_m: 1e-5,
        };
        let rows = sine_run(hard, OrificeLaw::default(), &test, 100 + k as u64)?;
        files.push((
            format!("hard_v{:03}.csv", (v * 100.0_f64).round() as u32),
            to_dyno_csv("t_s,x_m,f_n", &rows, [4, 7, 2]),
        ));
    }
    let table = peak_table(hard, OrificeLaw::default(), a, &SHIPPED_TABLE, 5.0, 7)?;
    files.push((
        "hard_peaks.csv".into(),
        to_dyno_csv("v_m_s,f_rebound_n,f_compression_n", &table, [3, 1, 1]),
    ));
    Ok(files)
}

/// Rows as a dyno exports them, with a header: time to 0.1 ms, stroke to 0.1 µm, force
/// to 0.01 N (`decimals` per column).
pub fn to_dyno_csv(header: &str, rows: &[[f64; 3]], decimals: [usize; 3]) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        let [a, b, c] = decimals;
        s.push_str(&format!("{:.a$},{:.b$},{:.c$}\n", r[0], r[1], r[2]));
    }
    s
}

/// Rows as CSV text with a header, every number exact (shortest round-trip form).
pub fn to_csv(header: &str, rows: &[[f64; 3]]) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        s.push_str(&format!("{},{},{}\n", r[0], r[1], r[2]));
    }
    s
}
