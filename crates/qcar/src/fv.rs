//! The CVP test of `qcar fv`: what a damper dyno does to a damper's force–velocity
//! characteristic. For each damper and each peak velocity `v_p` a sine stroke
//! `x = A sin(2πft)` of the amplitude `A` at `f = v_p / (2π A)` runs its warm-up cycles and one
//! analysed cycle on the rig ([`crate::rig`], the settings of `qcar rig --amplitude A
//! --frequency f`, so the numbers are `qcar rig`'s to the last bit); each test gives the peak
//! rebound and compression forces, the energy of the cycle and, for the twin-tube, the
//! lowest chamber pressure (cavitation flagged below [`damper::CAVITATION_PA`]).
//!
//! The outputs: `fv.csv` and `fv.json` (a row per damper and velocity), `cvp.png`/`.svg`
//! (peak force against peak velocity, every damper overlaid, markers at the test points,
//! compression at negative velocity), `loops.png`/`.svg` (F–x and F–v loops at three of the
//! velocities, overlaid), and with `export` each damper's CVP as a map-damper file.

use std::path::{Path, PathBuf};

use crate::error::{Result, refuse};
use damper::rig::{RigSample, RigSettings};
use damper::{Damper, Interpolation, OrificeLaw};
use rayon::prelude::*;
use serde::Serialize;

use qcar_core::Env;
use qcar_core::formats::atomic;
use qcar_core::formats::file_name::file_name;
use qcar_core::scenario::{DamperSpec, MapSpec};
use qcar_plot::{Chart, Series};

/// The default stroke amplitude of the test [m]: 25 mm, a usual dyno setting.
pub const DEFAULT_AMPLITUDE_M: f64 = 0.025;

/// The default peak velocities [m/s]: a dyno's CVP sequence from 0.05 to 1.5 m/s (the low
/// speeds closer, where the valves open).
pub const DEFAULT_VELOCITIES_M_S: [f64; 11] =
    [0.05, 0.1, 0.15, 0.2, 0.26, 0.39, 0.52, 0.78, 1.0, 1.3, 1.5];

/// Most velocities of one test (each is a rig run per damper).
pub const MAX_VELOCITIES: usize = 200;

/// Most dampers of one test.
pub const MAX_DAMPERS: usize = 50;

/// The smallest stroke amplitude [m]: 0.1 mm (below it the test's frequency runs away and
/// the sampled peaks are the integrator's noise).
pub const MIN_AMPLITUDE_M: f64 = 1e-4;

/// The highest test frequency `v_p / (2π A)` [Hz].
pub const MAX_FREQUENCY_HZ: f64 = 500.0;

/// A damper under test: its label (from its file name), the file, the model and its spec.
pub struct TestDamper {
    /// The label of its rows and curves (the file's stem, made unique).
    pub label: String,
    /// The damper file.
    pub file: PathBuf,
    /// The model.
    pub model: Box<dyn Damper>,
    /// What the file resolved to (a map with its table).
    pub spec: DamperSpec,
}

/// The settings of a test.
#[derive(Debug, Clone, Serialize)]
pub struct FvSettings {
    /// Stroke amplitude [m].
    pub amplitude_m: f64,
    /// Peak velocities [m/s], increasing.
    pub velocities_m_s: Vec<f64>,
    /// Cycles per test, the last one analysed (the others warm the damper up).
    pub cycles: u32,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// The twin-tube's orifice law.
    pub orifice_law: OrificeLaw,
}

impl FvSettings {
    /// The frequency [Hz] of the test at peak velocity `v` [m/s]: `v / (2π A)`.
    pub fn frequency_hz(&self, v: f64) -> f64 {
        v / (std::f64::consts::TAU * self.amplitude_m)
    }

    /// Checks the amplitude, the velocities and the cycles (every run's length, `cycles / f`,
    /// within the rig's [`damper::rig::MAX_DURATION_S`]).
    pub fn validate(&self) -> Result<()> {
        let a = self.amplitude_m;
        if !(a.is_finite() && (MIN_AMPLITUDE_M..=1.0).contains(&a)) {
            refuse!(
                "--amplitude {}: allowed is a stroke amplitude from {MIN_AMPLITUDE_M} m (0.1 mm) \
                 to 1 m",
                damper::error::positive_value(a)
            );
        }
        if self.velocities_m_s.is_empty() || self.velocities_m_s.len() > MAX_VELOCITIES {
            refuse!(
                "--velocities: {} values; allowed are 1 to {MAX_VELOCITIES} peak velocities",
                self.velocities_m_s.len()
            );
        }
        for w in self.velocities_m_s.windows(2) {
            if w[1] <= w[0] {
                refuse!(
                    "--velocities: {} after {}: allowed are increasing peak velocities [m/s]",
                    w[1],
                    w[0]
                );
            }
        }
        if self.cycles < 2 || self.cycles > 100 {
            refuse!(
                "--cycles {}: allowed are 2 to 100 (warm-up cycles and the analysed last one)",
                self.cycles
            );
        }
        let max = damper::rig::MAX_DURATION_S;
        for &v in &self.velocities_m_s {
            let f = self.frequency_hz(v);
            if !(v.is_finite() && (1e-4..=20.0).contains(&v))
                || f64::from(self.cycles) / f > max
                || f > MAX_FREQUENCY_HZ
            {
                refuse!(
                    "--velocities: {} m/s: allowed are peak velocities from 1e-4 to 20 m/s whose \
                     test (--cycles {} at f = v / (2π · {a} m)) lasts at most {max:e} s and runs \
                     at most {MAX_FREQUENCY_HZ} Hz",
                    damper::error::positive_value(v),
                    self.cycles
                );
            }
        }
        Ok(())
    }

    /// The rig's settings of the test at peak velocity `v`: those of `qcar rig --amplitude A
    /// --frequency f --cycles N --rtol R` ([`crate::rig::sine_settings`]).
    pub fn rig_settings(&self, v: f64, env: &Env) -> RigSettings {
        let mut s = crate::rig::sine_settings(
            self.amplitude_m,
            self.frequency_hz(v),
            self.cycles,
            damper::rig::DEFAULT_SAMPLES_PER_CYCLE as u32,
        );
        s.solver.rtol = self.rtol;
        s.solver.cancel = env.cancel.clone();
        s
    }
}

/// One test: a damper at one peak velocity (keys carry their units).
#[derive(Debug, Clone, Serialize)]
pub struct FvRow {
    /// The damper's label.
    pub damper: String,
    /// Peak velocity of the stroke [m/s].
    pub v_peak_m_s: f64,
    /// Stroke amplitude [m].
    pub amplitude_m: f64,
    /// Frequency of the stroke [Hz].
    pub frequency_hz: f64,
    /// Peak rebound force of the analysed cycle [N] (> 0).
    pub force_rebound_n: Option<f64>,
    /// Peak compression force of the analysed cycle [N] (< 0).
    pub force_compression_n: Option<f64>,
    /// Energy dissipated over the analysed cycle [J].
    pub energy_per_cycle_j: Option<f64>,
    /// Lowest chamber pressure of the analysed cycle [Pa, absolute] (the twin-tube's).
    pub pressure_min_pa: Option<f64>,
    /// The lowest chamber pressure fell below [`damper::CAVITATION_PA`]: the oil would
    /// cavitate, which the model does not include (the twin-tube's).
    pub cavitation: Option<bool>,
    /// The test's peak velocity lies beyond the table of a damper given by data (a map):
    /// its forces are extrapolated (`None` for a model without a table).
    pub extrapolated: Option<bool>,
    /// Why the test failed (the other tests ran).
    pub error: Option<String>,
}

/// The outcome of a test: its rows, in damper then velocity order, and the loops kept.
pub struct FvResult {
    /// A row per damper and velocity.
    pub rows: Vec<FvRow>,
    /// The samples of the analysed cycles of the loop velocities: (damper, velocity,
    /// samples).
    pub loops: Vec<(String, f64, Vec<RigSample>)>,
}

/// The three velocities whose loops are drawn: the lowest, the middle and the highest of
/// `vs` (all of them when there are at most three).
pub fn loop_velocities(vs: &[f64]) -> Vec<f64> {
    if vs.len() <= 3 {
        return vs.to_vec();
    }
    vec![vs[0], vs[vs.len() / 2], vs[vs.len() - 1]]
}

/// Runs every test, in parallel on all cores; a failed test is a row with its error.
pub fn run(env: &Env, dampers: &[TestDamper], settings: &FvSettings) -> FvResult {
    let loop_vs = loop_velocities(&settings.velocities_m_s);
    let jobs: Vec<(usize, f64)> = (0..dampers.len())
        .flat_map(|d| settings.velocities_m_s.iter().map(move |&v| (d, v)))
        .collect();
    let results: Vec<(FvRow, Option<Vec<RigSample>>)> = jobs
        .par_iter()
        .map(|&(d, v)| test(env, &dampers[d], settings, v, loop_vs.contains(&v)))
        .collect();
    let mut rows = Vec::with_capacity(results.len());
    let mut loops = Vec::new();
    for (row, samples) in results {
        if let Some(s) = samples {
            loops.push((row.damper.clone(), row.v_peak_m_s, s));
        }
        rows.push(row);
    }
    FvResult { rows, loops }
}

/// One test of damper `d` at peak velocity `v`, with the analysed cycle's samples if
/// `keep`.
fn test(
    env: &Env,
    d: &TestDamper,
    settings: &FvSettings,
    v: f64,
    keep: bool,
) -> (FvRow, Option<Vec<RigSample>>) {
    let rig = settings.rig_settings(v, env);
    let mut row = FvRow {
        damper: d.label.clone(),
        v_peak_m_s: v,
        amplitude_m: settings.amplitude_m,
        frequency_hz: settings.frequency_hz(v),
        force_rebound_n: None,
        force_compression_n: None,
        energy_per_cycle_j: None,
        pressure_min_pa: None,
        cavitation: None,
        extrapolated: d.model.velocity_range().map(|(lo, hi)| v > hi || -v < lo),
        error: None,
    };
    if env.cancel.is_cancelled() {
        row.error = Some(format!("not run: {}", env.cancel.cause()));
        return (row, None);
    }
    // the analysed cycle's samples only, for the loops (not the warm-up's: bounded memory)
    let mut window = Vec::new();
    let start = rig.window_start - 1e-12;
    let run = damper::rig::run(d.model.as_ref(), &rig, |x| {
        if keep && x.t >= start {
            window.push(x.clone());
        }
    });
    match run {
        Ok(s) => {
            row.force_rebound_n = Some(s.force_max);
            row.force_compression_n = Some(s.force_min);
            row.energy_per_cycle_j = Some(s.energy);
            let p_min = d
                .model
                .pressure_states()
                .iter()
                .filter_map(|&i| s.state_min.get(i).copied())
                .reduce(f64::min);
            row.pressure_min_pa = p_min;
            row.cavitation = p_min.map(|p| p < damper::CAVITATION_PA);
            (row, keep.then_some(window))
        }
        Err(e) => {
            row.error = Some(format!("{e:#}"));
            (row, None)
        }
    }
}

/// The CVP of damper `label` from `rows` as the points of a map damper: the compression
/// tests at `−v_p` with their peak compression forces, `[0, 0]`, the rebound tests at `v_p`;
/// `None` if a test of the damper failed.
pub fn cvp_table(rows: &[FvRow], label: &str) -> Option<Vec<[f64; 2]>> {
    let mine: Vec<&FvRow> = rows.iter().filter(|r| r.damper == label).collect();
    let mut table = Vec::with_capacity(2 * mine.len() + 1);
    for r in mine.iter().rev() {
        table.push([-r.v_peak_m_s, r.force_compression_n?]);
    }
    table.push([0.0, 0.0]);
    for r in &mine {
        table.push([r.v_peak_m_s, r.force_rebound_n?]);
    }
    Some(table)
}

/// What a test exports of each damper's CVP (`qcar fv --export`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Export {
    /// `<label>_cvp_map.json`: a map-damper file that qcar reads back.
    Map,
    /// `<label>_cvp_map.csv`: the points `v [m/s], F [N]` with a header, for any tool (and
    /// a map damper's `file`).
    Csv,
    /// `<label>_chrono_shock.json`: the force part of a Chrono::Vehicle suspension's
    /// `"Shock"` object, `{"Damping Curve Data": [[v, F], ...]}` (Chrono 9's
    /// `ReadTSDAFunctorJSON`: a `NonlinearDamperForce`; `docs/curves.md`).
    Chrono,
}

impl Export {
    /// The file name of `label`'s export.
    pub fn file_name(self, label: &str) -> String {
        match self {
            Export::Map => format!("{label}_cvp_map.json"),
            Export::Csv => format!("{label}_cvp_map.csv"),
            Export::Chrono => format!("{label}_chrono_shock.json"),
        }
    }
}

/// The key of Chrono::Vehicle's JSON for a damper's velocity–force table (Chrono 9:
/// `src/chrono/input_output/ChUtilsJSON.cpp`, `ReadTSDAFunctorJSON`; `"Curve Data"` in
/// Chrono 8).
pub const CHRONO_CURVE_KEY: &str = "Damping Curve Data";

/// The CSV text of a map's points, with the header qcar's map reader skips.
pub fn map_csv_text(table: &[[f64; 2]]) -> String {
    let mut text = String::from("v_m_s,force_n\n");
    for [v, f] in table {
        text.push_str(&format!("{v:?},{f:?}\n"));
    }
    text
}

/// The files a test wrote.
pub struct Written {
    /// Every file, in the order written.
    pub files: Vec<PathBuf>,
    /// Dampers whose CVP could not be exported as a map, with the reason.
    pub not_exported: Vec<(String, String)>,
}

/// Writes the outputs of `result` into `out` (which exists): the tables, the figures, and
/// each damper's CVP in every format of `export` ([`Export::file_name`]).
pub fn write(
    env: &Env,
    out: &Path,
    dampers: &[TestDamper],
    settings: &FvSettings,
    result: &FvResult,
    export: &[Export],
) -> Result<Written> {
    let files = &env.files;
    let mut written = Vec::new();
    let path = out.join("fv.csv");
    write_csv(env, &path, &result.rows)?;
    written.push(path);
    let path = out.join("fv.json");
    let doc = serde_json::json!({
        "settings": settings,
        "dampers": dampers.iter().map(|d| serde_json::json!({
            "label": d.label,
            "file": d.file.display().to_string(),
            "model": d.spec.model_name(),
        })).collect::<Vec<_>>(),
        "rows": result.rows,
    });
    atomic::write_json(files, &path, &doc)?;
    written.push(path);
    let cvp = cvp_chart(dampers, &result.rows);
    if !cvp.series.is_empty() {
        for ext in ["png", "svg"] {
            let path = out.join(format!("cvp.{ext}"));
            qcar_plot::write_figure(files, &path, std::slice::from_ref(&cvp), (800, 600))?;
            written.push(path);
        }
    }
    if !result.loops.is_empty() {
        let charts = loop_charts(dampers, settings, &result.loops);
        for ext in ["png", "svg"] {
            let path = out.join(format!("loops.{ext}"));
            qcar_plot::write_figure(files, &path, &charts, (720, 560))?;
            written.push(path);
        }
    }
    let mut not_exported = Vec::new();
    if !export.is_empty() {
        for d in dampers {
            let Some(table) = cvp_table(&result.rows, &d.label) else {
                not_exported.push((d.label.clone(), "a test failed".into()));
                continue;
            };
            if let Err(e) = damper::FvMap::new(&table, Interpolation::Pchip) {
                not_exported.push((d.label.clone(), format!("its CVP is no map damper: {e}")));
                continue;
            }
            for &kind in export {
                let path = out.join(kind.file_name(&d.label));
                match kind {
                    Export::Map => {
                        let spec = DamperSpec::Map(MapSpec {
                            file: None,
                            table: Some(table.clone()),
                            interpolation: Interpolation::Pchip,
                            rebound_scale: 1.0,
                            compression_scale: 1.0,
                        });
                        atomic::write_json(files, &path, &spec)?;
                    }
                    Export::Csv => atomic::write_text(files, &path, &map_csv_text(&table))?,
                    Export::Chrono => {
                        let shock = serde_json::json!({ CHRONO_CURVE_KEY: table });
                        atomic::write_json(files, &path, &shock)?;
                    }
                }
                written.push(path);
            }
        }
    }
    Ok(Written {
        files: written,
        not_exported,
    })
}

/// The F–x and F–v loops of the analysed cycles at the loop velocities: a colour per
/// damper, its loops at the three velocities nested in it.
fn loop_charts(
    dampers: &[TestDamper],
    settings: &FvSettings,
    loops: &[(String, f64, Vec<RigSample>)],
) -> Vec<Chart> {
    let vs = loop_velocities(&settings.velocities_m_s);
    let speeds: Vec<String> = vs.iter().map(|v| round_text(*v)).collect();
    let series = |point: &dyn Fn(&RigSample) -> (f64, f64)| -> Vec<Series> {
        let mut out = Vec::new();
        for (k, d) in dampers.iter().enumerate() {
            let mut labelled = false;
            for (label, _, samples) in loops.iter().filter(|(l, _, _)| *l == d.label) {
                out.push(Series {
                    label: if labelled {
                        String::new()
                    } else {
                        label.clone()
                    },
                    points: samples.iter().map(point).collect(),
                    markers: false,
                    color: Some(k),
                });
                labelled = true;
            }
        }
        out
    };
    let at = format!("at v_p = {} m/s", speeds.join(", "));
    vec![
        Chart {
            title: format!("Force–displacement {at}"),
            x_label: "stroke x [mm] (+ extension)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: series(&|s| (s.x * 1e3, s.force)),
        },
        Chart {
            title: format!("Force–velocity {at}"),
            x_label: "stroke velocity v [m/s] (+ rebound)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: series(&|s| (s.v, s.force)),
        },
    ]
}

/// `x` as it reads in a label: at most 4 significant digits, no binary noise.
fn round_text(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Writes the rows as CSV, units in the column names.
fn write_csv(env: &Env, path: &Path, rows: &[FvRow]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "damper",
        "v_peak_m_s",
        "amplitude_m",
        "frequency_hz",
        "force_rebound_n",
        "force_compression_n",
        "energy_per_cycle_j",
        "pressure_min_pa",
        "cavitation",
        "extrapolated",
        "error",
    ])?;
    let num = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for r in rows {
        w.write_record([
            r.damper.clone(),
            r.v_peak_m_s.to_string(),
            r.amplitude_m.to_string(),
            r.frequency_hz.to_string(),
            num(r.force_rebound_n),
            num(r.force_compression_n),
            num(r.energy_per_cycle_j),
            num(r.pressure_min_pa),
            r.cavitation.map_or(String::new(), |c| c.to_string()),
            r.extrapolated.map_or(String::new(), |c| c.to_string()),
            r.error.clone().unwrap_or_default(),
        ])?;
    }
    Ok(atomic::write_text(
        &env.files,
        path,
        &crate::outputs::csv_text(w)?,
    )?)
}

/// Peak force against peak velocity, a curve per damper through its test points
/// (compression at −v_p), in N (kN above 10 kN).
fn cvp_chart(dampers: &[TestDamper], rows: &[FvRow]) -> Chart {
    let peak = rows
        .iter()
        .flat_map(|r| [r.force_rebound_n, r.force_compression_n])
        .flatten()
        .fold(0.0_f64, |m, f| m.max(f.abs()));
    let (scale, unit) = if peak >= 1e4 {
        (1e-3, "kN")
    } else {
        (1.0, "N")
    };
    let series = dampers
        .iter()
        .filter_map(|d| {
            let table = cvp_table(rows, &d.label).or_else(|| {
                // the tests that ran, when some failed
                let mine: Vec<&FvRow> = rows.iter().filter(|r| r.damper == d.label).collect();
                let mut t: Vec<[f64; 2]> = mine
                    .iter()
                    .rev()
                    .filter_map(|r| Some([-r.v_peak_m_s, r.force_compression_n?]))
                    .collect();
                t.extend(
                    mine.iter()
                        .filter_map(|r| Some([r.v_peak_m_s, r.force_rebound_n?])),
                );
                (!t.is_empty()).then_some(t)
            })?;
            Some(Series {
                label: d.label.clone(),
                points: table
                    .iter()
                    .filter(|p| p[0] != 0.0)
                    .map(|p| (p[0], p[1] * scale))
                    .collect(),
                markers: true,
                color: None,
            })
        })
        .collect();
    Chart {
        title: "CVP: peak force against peak velocity".into(),
        x_label: "peak velocity v_p [m/s] (+ rebound, − compression)".into(),
        y_label: format!("peak force F [{unit}] (+ rebound)"),
        series,
    }
}

/// The labels of `files`: each file's stem made a file name ([`file_name`]), with `_2`,
/// `_3`, … after a repeated one.
pub fn labels(files: &[PathBuf]) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(files.len());
    for f in files {
        let stem = f.file_stem().map_or_else(
            || "damper".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let base = file_name(&stem);
        let mut label = base.clone();
        let mut k = 2;
        while out.contains(&label) {
            label = format!("{base}_{k}");
            k += 1;
        }
        out.push(label);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_unique_file_names() {
        let files: Vec<PathBuf> = ["a/hard.json", "b/hard.json", "c/my damper.json"]
            .iter()
            .map(PathBuf::from)
            .collect();
        let l = labels(&files);
        assert_eq!(l[..2], ["hard", "hard_2"]);
        // a stem that loses characters keeps a hash of itself (docs/reliability.md)
        assert_eq!(l[2], file_name("my damper"));
        assert!(l[2].starts_with("my_damper~"), "{}", l[2]);
    }

    #[test]
    fn the_loop_velocities_are_the_ends_and_the_middle() {
        assert_eq!(loop_velocities(&DEFAULT_VELOCITIES_M_S), [0.05, 0.39, 1.5]);
        assert_eq!(loop_velocities(&[0.1, 0.2]), [0.1, 0.2]);
    }

    #[test]
    fn a_cvp_table_runs_from_compression_through_zero_to_rebound() {
        let row = |v: f64, fr: f64, fc: f64| FvRow {
            damper: "d".into(),
            v_peak_m_s: v,
            amplitude_m: 0.025,
            frequency_hz: 1.0,
            force_rebound_n: Some(fr),
            force_compression_n: Some(fc),
            energy_per_cycle_j: Some(1.0),
            pressure_min_pa: None,
            cavitation: None,
            extrapolated: None,
            error: None,
        };
        let rows = [row(0.1, 300.0, -100.0), row(0.5, 900.0, -400.0)];
        assert_eq!(
            cvp_table(&rows, "d").unwrap(),
            vec![
                [-0.5, -400.0],
                [-0.1, -100.0],
                [0.0, 0.0],
                [0.1, 300.0],
                [0.5, 900.0]
            ]
        );
        let mut failed = rows.clone();
        failed[1].force_rebound_n = None;
        assert!(cvp_table(&failed, "d").is_none());
    }
}
