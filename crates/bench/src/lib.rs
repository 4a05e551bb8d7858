//! # qcar-bench
//!
//! qcar's report generators, as examples of this crate (not published; `make test` compiles
//! and lints them and runs none): `work_precision` (`make bench`), `system_perf` (`make
//! bench-system`), `cvode_peer` (`make bench-cvode`) and `road_speed`.
//!
//! The library is what the CVODE examples share (`cvode_peer`, `work_precision`): running the
//! peer binary and reading its sample files, the Rust runs of the same problems, and the
//! metrics computed the same way on both sides. Each example uses a part of it.
//!
//! ```
//! // the rig's metrics as they are computed from the peer's samples: a linear damper
//! // (c = 1000 N s/m) on the paper's sine (5 cm, 2 Hz, 4 cycles, the last one analysed)
//! // dissipates π c a² ω in that cycle and peaks at c a ω
//! use std::f64::consts::PI;
//! let settings = qcar_bench::rig_settings(1e-6);
//! let (a, w, c) = (0.05, 2.0 * PI * 2.0, 1000.0);
//! let samples = (0..=8000).map(|k| {
//!     let t = 2.0 * f64::from(k) / 8000.0;
//!     let v = a * w * (w * t).cos();
//!     (t, v, c * v)
//! });
//! let m = qcar_bench::RigMetrics::from_samples(&settings, samples);
//! assert!(qcar_bench::rel(m.energy, PI * c * a * a * w) < 1e-6);
//! assert!(qcar_bench::rel(m.force_max, c * a * w) < 1e-9);
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use damper::ode::Method;
use damper::rig::{RigSettings, run as rig_run};
use damper::{Damper, OrificeLaw, TwinTube, TwinTubeParams};
use qcar_core::metrics::comfort::ComfortAccumulator;
use qcar_core::metrics::road_holding::RoadHoldingAccumulator;
use vehicle::{FnSink, QuarterCar, Sample, SampleSink, SimSettings, simulate};

/// The scenario the peer's quarter car reproduces.
pub const SCENARIO: &str = "scenarios/iso_c_20ms.json";

/// The CVODE peer binary and the exported road.
pub struct Peer {
    /// The peer binary (`benches/cvode/build.sh`).
    pub bin: PathBuf,
    /// The road exported by `qcar-vehicle`'s `export_road` example.
    pub road: PathBuf,
}

/// One run of the peer: its JSON report and its samples.
pub struct PeerRun {
    /// The peer's JSON report (solver statistics, timings).
    pub json: serde_json::Value,
    /// Column names of the samples.
    pub columns: Vec<String>,
    /// The samples, one row per output time.
    pub rows: Vec<Vec<f64>>,
}

impl PeerRun {
    /// The index of column `name`.
    pub fn col(&self, name: &str) -> Result<usize, String> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or(format!("no column `{name}` in the peer's samples"))
    }

    /// A counter of the JSON report (0 when missing).
    pub fn stat(&self, key: &str) -> u64 {
        self.json[key].as_u64().unwrap_or(0)
    }
}

/// Which orifice law, as the peer's `--law` and the Rust value.
pub fn law_arg(law: OrificeLaw) -> Vec<String> {
    match law {
        OrificeLaw::Exact => vec!["--law".into(), "exact".into()],
        OrificeLaw::Regularized { dp_t } => vec![
            "--law".into(),
            "regularized".into(),
            "--dp-t".into(),
            dp_t.to_string(),
        ],
    }
}

/// The orifice law as a short name for tables.
pub fn law_name(law: OrificeLaw) -> String {
    match law {
        OrificeLaw::Exact => "exact".into(),
        OrificeLaw::Regularized { dp_t } => format!("regularized {dp_t} Pa"),
    }
}

impl Peer {
    /// Runs `cvode_peer PROBLEM ARGS --out tmp`, parses its JSON and reads the samples.
    pub fn run(&self, problem: &str, args: &[String]) -> Result<PeerRun, String> {
        let out =
            std::env::temp_dir().join(format!("cvode_peer_{}_{problem}.bin", std::process::id()));
        let mut cmd = Command::new(&self.bin);
        cmd.arg(problem).args(args).arg("--out").arg(&out);
        if problem == "qcar" {
            cmd.arg("--road").arg(&self.road);
        }
        let output = cmd
            .output()
            .map_err(|e| format!("cannot run {}: {e}", self.bin.display()))?;
        let stdout = String::from_utf8_lossy(&output.stdout);
        let json: serde_json::Value = serde_json::from_str(stdout.trim()).map_err(|e| {
            format!(
                "peer printed no JSON ({e}): {stdout}{}",
                String::from_utf8_lossy(&output.stderr)
            )
        })?;
        if !output.status.success() {
            return Err(format!("peer failed ({}): {json}", output.status));
        }
        let (columns, rows) = read_samples(&out)?;
        let _ = std::fs::remove_file(&out);
        Ok(PeerRun {
            json,
            columns,
            rows,
        })
    }
}

impl Peer {
    /// Runs `cvode_peer PROBLEM ARGS` once without a sample file; returns its solve time [s].
    pub fn time(&self, problem: &str, args: &[String]) -> Result<f64, String> {
        let mut cmd = Command::new(&self.bin);
        cmd.arg(problem).args(args);
        if problem == "qcar" {
            cmd.arg("--road").arg(&self.road);
        }
        let output = cmd
            .output()
            .map_err(|e| format!("cannot run {}: {e}", self.bin.display()))?;
        let stdout = String::from_utf8_lossy(&output.stdout);
        let json: serde_json::Value = serde_json::from_str(stdout.trim())
            .map_err(|e| format!("peer printed no JSON ({e}): {stdout}"))?;
        if !output.status.success() {
            return Err(format!("peer failed ({}): {json}", output.status));
        }
        Ok(solve_times(&json)?[0])
    }
}

/// The `solve_times_s` of a peer report.
pub fn solve_times(json: &serde_json::Value) -> Result<Vec<f64>, String> {
    let times: Vec<f64> = json["solve_times_s"]
        .as_array()
        .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
        .unwrap_or_default();
    if times.is_empty() {
        return Err(format!("no solve_times_s in the peer's report: {json}"));
    }
    Ok(times)
}

/// Reads a sample file of the peer (layout in `benches/cvode/README.md`).
pub fn read_samples(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let bad = || format!("{}: not a complete QCSAMP01 sample file", path.display());
    if bytes.len() < 24 || &bytes[..8] != b"QCSAMP01" {
        return Err(bad());
    }
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().expect("8 bytes"));
    let (n_rows, n_cols) = (u64_at(8) as usize, u64_at(16) as usize);
    let data_start = 24 + 24 * n_cols;
    if bytes.len() != data_start + 8 * n_rows * n_cols {
        return Err(bad());
    }
    let columns = (0..n_cols)
        .map(|c| {
            let raw = &bytes[24 + 24 * c..48 + 24 * c];
            let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
            String::from_utf8_lossy(&raw[..end]).into_owned()
        })
        .collect();
    let rows = bytes[data_start..]
        .chunks_exact(8 * n_cols)
        .map(|row| {
            row.chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect()
        })
        .collect();
    Ok((columns, rows))
}

// ----------------------------------------------------------------------------------------
// The rig
// ----------------------------------------------------------------------------------------

/// The paper's rig case: a = 5 cm, f = 2 Hz, 4 cycles, the last one analysed.
pub fn rig_settings(rtol: f64) -> RigSettings {
    let mut s = RigSettings::sine(0.05, 2.0, 4);
    s.solver.rtol = rtol;
    s.solver.max_steps = 5_000_000;
    s
}

/// Peak rebound and compression force [N] and energy [J] over the analysis window, computed
/// from `(t, v, F)` samples exactly as `damper::rig::run` does.
#[derive(Debug, Clone, Copy)]
pub struct RigMetrics {
    /// Peak rebound force [N].
    pub force_max: f64,
    /// Peak compression force [N].
    pub force_min: f64,
    /// Energy dissipated [J].
    pub energy: f64,
}

impl RigMetrics {
    /// The metrics of `(t, v, F)` samples over the analysis window of `settings`.
    pub fn from_samples(
        settings: &RigSettings,
        samples: impl Iterator<Item = (f64, f64, f64)>,
    ) -> Self {
        let window_start = settings.window_start - 1e-9 * settings.sample_dt;
        let mut m = RigMetrics {
            force_max: f64::NEG_INFINITY,
            force_min: f64::INFINITY,
            energy: 0.0,
        };
        let mut prev: Option<(f64, f64)> = None;
        for (t, v, f) in samples {
            if t >= window_start {
                m.force_max = m.force_max.max(f);
                m.force_min = m.force_min.min(f);
                let power = f * v;
                if let Some((tp, pp)) = prev {
                    m.energy += 0.5 * (power + pp) * (t - tp);
                }
                prev = Some((t, power));
            }
        }
        m
    }

    /// Largest relative difference of the three metrics.
    pub fn rel_diff(&self, other: &Self) -> [f64; 3] {
        [
            rel(self.force_max, other.force_max),
            rel(self.force_min, other.force_min),
            rel(self.energy, other.energy),
        ]
    }
}

/// Relative difference `|a − b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// A Rust run: its metrics, the sampled series and the solver statistics.
pub type RustRun<M, S> = Result<(M, Vec<S>, damper::ode::SolverStats), String>;

/// Runs the Rust rig (`damper::rig::run`) with `method`; returns the metrics from its summary, the samples' times and the
/// solver statistics.
pub fn rust_rig(
    law: OrificeLaw,
    method: Method,
    rtol: f64,
) -> RustRun<RigMetrics, (f64, f64, f64)> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).map_err(|e| e.to_string())?;
    let mut settings = rig_settings(rtol);
    settings.solver.method = method;
    let mut samples = Vec::with_capacity(settings.n_samples());
    let summary = rig_run(&model, &settings, |s| samples.push((s.t, s.v, s.force)))
        .map_err(|e| e.to_string())?;
    let m = RigMetrics {
        force_max: summary.force_max,
        force_min: summary.force_min,
        energy: summary.energy,
    };
    Ok((m, samples, summary.stats))
}

/// Solve time [s] of the rig through `damper::rig::integrate_sampled` (the rig's own system,
/// analytic `∂f/∂t` included), the force and velocity stored in a preallocated array as the
/// peer does.
pub fn time_rust_rig(law: OrificeLaw, method: Method, rtol: f64) -> Result<f64, String> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).map_err(|e| e.to_string())?;
    let mut settings = rig_settings(rtol);
    settings.solver.method = method;
    let n = settings.n_samples();
    let mut out = vec![(0.0, 0.0); n];
    let mut k = 0;
    let start = Instant::now();
    damper::rig::integrate_sampled(&model, &settings, |t, y| {
        let (x, v) = settings.excitation.at(t);
        out[k] = (v, model.force(x, v, y));
        k += 1;
    })
    .map_err(|e| e.to_string())?;
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(&out);
    Ok(elapsed)
}

/// Time [s] of the whole rig run as `qcar rig` times it (`run_time_median_s`):
/// `damper::rig::run` with an empty sink, i.e. the integration, each sample's stroke,
/// velocity, force and states, and the summary (peaks, extremes, energy, oil mass drift,
/// validity warning).
pub fn time_rust_rig_run(law: OrificeLaw, method: Method, rtol: f64) -> Result<f64, String> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).map_err(|e| e.to_string())?;
    let mut settings = rig_settings(rtol);
    settings.solver.method = method;
    let start = Instant::now();
    let summary = rig_run(&model, &settings, |_| {}).map_err(|e| e.to_string())?;
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(&summary);
    Ok(elapsed)
}

/// The rig metrics of a peer run, computed as on the Rust side.
pub fn peer_rig_metrics(run: &PeerRun, settings: &RigSettings) -> Result<RigMetrics, String> {
    let (t, v, f) = (run.col("t_s")?, run.col("v_m_s")?, run.col("force_n")?);
    Ok(RigMetrics::from_samples(
        settings,
        run.rows.iter().map(|r| (r[t], r[v], r[f])),
    ))
}

// ----------------------------------------------------------------------------------------
// The quarter car
// ----------------------------------------------------------------------------------------

/// Metrics of a quarter-car run, from the project's accumulators.
#[derive(Debug, Clone, Copy)]
pub struct QcarMetrics {
    /// Peak tyre force [N].
    pub tyre_force_max: f64,
    /// RMS of the Wk-weighted body acceleration [m/s²].
    pub accel_wk_rms: f64,
    /// RMS of the body acceleration [m/s²].
    pub accel_rms: f64,
    /// RMS of the dynamic tyre load over the static load [–].
    pub tyre_load_rms_ratio: f64,
    /// Energy dissipated in the damper [J].
    pub damper_energy: f64,
}

/// Accumulates [`QcarMetrics`] from samples, with the project's accumulators.
pub struct QcarAccumulator {
    /// ISO 2631-1 comfort.
    pub comfort: ComfortAccumulator,
    /// Road holding and damper.
    pub holding: RoadHoldingAccumulator,
    /// Peak tyre force so far [N].
    pub tyre_force_max: f64,
}

impl QcarAccumulator {
    /// For samples at `rate` [Hz] (≥ 1 kHz) and the static wheel load [N].
    pub fn new(rate: f64, static_load: f64) -> Self {
        Self {
            comfort: ComfortAccumulator::new(rate).expect("rate >= 1 kHz"),
            // the twin-tube's chamber pressures (the only damper these benchmarks run)
            holding: RoadHoldingAccumulator::new(rate, static_load)
                .with_pressure_states(damper::Damper::pressure_states(&TwinTube::paper())),
            tyre_force_max: f64::NEG_INFINITY,
        }
    }

    /// Adds one sample.
    pub fn push(&mut self, s: &Sample) {
        self.comfort.add(s.body_a_m_s2);
        SampleSink::push(&mut self.holding, s).expect("the accumulator never fails");
        self.tyre_force_max = self.tyre_force_max.max(s.tyre_force_n);
    }

    /// The metrics so far.
    pub fn finish(&self) -> QcarMetrics {
        let c = self.comfort.finish();
        let h = self.holding.finish();
        QcarMetrics {
            tyre_force_max: self.tyre_force_max,
            accel_wk_rms: c.accel_wk_rms_m_s2,
            accel_rms: c.accel_rms_m_s2,
            tyre_load_rms_ratio: h.tyre_load_rms_ratio,
            damper_energy: h.damper_energy_j,
        }
    }
}

/// The scenario, loaded by the runner's own loader.
pub fn scenario() -> Result<qcar_core::scenario::Scenario, String> {
    qcar_core::scenario::load(&qcar_core::Env::default(), Path::new(SCENARIO))
        .map_err(|e| format!("{e:#}"))
}

/// The scenario's simulation settings with `method` at `rtol`.
fn qcar_settings(sc: &qcar_core::scenario::Scenario, method: Method, rtol: f64) -> SimSettings {
    let mut settings = SimSettings {
        duration_s: sc.duration_s,
        sample_rate_hz: sc.sample_rate_hz,
        solver: sc.solver.clone(),
    };
    settings.solver.rtol = rtol;
    settings.solver.method = method;
    settings
}

/// Runs the Rust quarter car of the scenario with `law` and `method` at `rtol`: metrics, the
/// `(body_a, tyre_force)` series and the statistics.
pub fn rust_qcar(
    sc: &qcar_core::scenario::Scenario,
    law: OrificeLaw,
    method: Method,
    rtol: f64,
) -> RustRun<QcarMetrics, (f64, f64)> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).map_err(|e| e.to_string())?;
    let car = QuarterCar::new(sc.vehicle.clone(), &model, &sc.input).map_err(|e| e.to_string())?;
    let settings = qcar_settings(sc, method, rtol);
    let mut acc = QcarAccumulator::new(sc.sample_rate_hz, sc.vehicle.static_wheel_load());
    let mut series = Vec::with_capacity(settings.n_samples() as usize);
    let stats = simulate(
        &car,
        &settings,
        &mut FnSink::with_diagnostics(|s| {
            acc.push(s);
            series.push((s.body_a_m_s2, s.tyre_force_n));
            Ok(())
        }),
    )
    .map_err(|e| e.to_string())?;
    Ok((acc.finish(), series, stats))
}

/// Solve time [s] of the Rust quarter car with a sink that only stores body acceleration and
/// tyre force in a preallocated array (the peer stores its rows likewise).
pub fn time_rust_qcar(
    sc: &qcar_core::scenario::Scenario,
    law: OrificeLaw,
    method: Method,
    rtol: f64,
) -> Result<f64, String> {
    let model = TwinTube::new(TwinTubeParams::paper(), law).map_err(|e| e.to_string())?;
    let car = QuarterCar::new(sc.vehicle.clone(), &model, &sc.input).map_err(|e| e.to_string())?;
    let settings = qcar_settings(sc, method, rtol);
    let mut out = vec![(0.0, 0.0); settings.n_samples() as usize];
    let mut k = 0;
    let start = Instant::now();
    simulate(
        &car,
        &settings,
        &mut FnSink::with_diagnostics(|s| {
            out[k] = (s.body_a_m_s2, s.tyre_force_n);
            k += 1;
            Ok(())
        }),
    )
    .map_err(|e| e.to_string())?;
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(&out);
    Ok(elapsed)
}

/// Rebuilds `vehicle::Sample`s from the peer's rows and feeds the same accumulators.
pub fn peer_qcar_metrics(
    run: &PeerRun,
    sc: &qcar_core::scenario::Scenario,
) -> Result<(QcarMetrics, Vec<(f64, f64)>), String> {
    let names = [
        "t_s",
        "distance_m",
        "road_height_m",
        "body_z_m",
        "body_v_m_s",
        "body_a_m_s2",
        "wheel_z_m",
        "wheel_v_m_s",
        "wheel_a_m_s2",
        "suspension_travel_m",
        "damper_stroke_m",
        "damper_velocity_m_s",
        "damper_force_n",
        "spring_force_n",
        "stop_force_n",
        "tyre_force_n",
        "contact",
        "p_a_pa",
        "p_b_pa",
        "p_c_pa",
    ];
    let idx: Vec<usize> = names.iter().map(|n| run.col(n)).collect::<Result<_, _>>()?;
    let mut acc = QcarAccumulator::new(sc.sample_rate_hz, sc.vehicle.static_wheel_load());
    let mut series = Vec::with_capacity(run.rows.len());
    for r in &run.rows {
        let c = |k: usize| r[idx[k]];
        let s = Sample {
            t: c(0),
            distance_m: c(1),
            road_height_m: c(2),
            body_z_m: c(3),
            body_v_m_s: c(4),
            body_a_m_s2: c(5),
            wheel_z_m: c(6),
            wheel_v_m_s: c(7),
            wheel_a_m_s2: c(8),
            suspension_travel_m: c(9),
            damper_stroke_m: c(10),
            damper_velocity_m_s: c(11),
            damper_force_n: c(12),
            spring_force_n: c(13),
            stop_force_n: c(14),
            tyre_force_n: c(15),
            tyre_force_x_n: 0.0,
            contact: c(16) != 0.0,
            damper_states: vec![c(17), c(18), c(19)],
            damper_diagnostics: Vec::new(),
        };
        acc.push(&s);
        series.push((s.body_a_m_s2, s.tyre_force_n));
    }
    Ok((acc.finish(), series))
}

/// Median of a non-empty sample.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A sample sink that keeps only the integrator's counts of a run, summed over its
/// integrations (the EUSAMA sweep has several), from each [`vehicle::RunEnd`].
#[derive(Debug, Default, Clone, Copy)]
pub struct StepCounts {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected attempts.
    pub rejected: u64,
    /// Rejected attempts with a sign change of a switching function inside.
    pub at_kinks: u64,
    /// Retries to a located kink.
    pub retries: u64,
    /// Retries rejected in their turn.
    pub retries_rejected: u64,
    /// Kinks located in the first 1 % of a rejected step, left to the error controller.
    pub kinks_at_start: u64,
}

impl StepCounts {
    /// The counts of one integration's statistics.
    pub fn of(stats: &damper::ode::SolverStats) -> Self {
        Self {
            steps: stats.steps,
            rejected: stats.rejected_steps,
            at_kinks: stats.rejected_at_kinks,
            retries: stats.kink_retries,
            retries_rejected: stats.kink_retries_rejected,
            kinks_at_start: stats.kinks_at_start,
        }
    }
}

impl SampleSink for StepCounts {
    fn push(&mut self, _sample: &Sample) -> Result<(), vehicle::SinkError> {
        Ok(())
    }

    fn finish(&mut self, end: &vehicle::RunEnd) -> Result<(), vehicle::SinkError> {
        let c = Self::of(&end.stats);
        self.steps += c.steps;
        self.rejected += c.rejected;
        self.at_kinks += c.at_kinks;
        self.retries += c.retries;
        self.retries_rejected += c.retries_rejected;
        self.kinks_at_start += c.kinks_at_start;
        Ok(())
    }
}
