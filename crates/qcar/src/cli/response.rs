//! `qcar response`: the frequency response of a scenario's quarter car — the arguments, and
//! the table it prints.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use qcar::response::{self, SweepDamper, SweepSettings};

/// Arguments of `qcar response`.
#[derive(Debug, Clone, clap::Args)]
pub struct ResponseArgs {
    /// Scenario file: its car and damper (its road, plate or course is replaced by the sine
    /// road)
    #[arg(value_name = "SCENARIO.json")]
    pub scenario: PathBuf,
    /// Road amplitudes [m], comma-separated (default 0.001,0.003,0.01)
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub amplitudes: Option<Vec<f64>>,
    /// Frequencies [Hz], comma-separated, increasing (default 30 log-spaced from 0.5 to 25
    /// Hz)
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub frequencies: Option<Vec<f64>>,
    /// Damper files to compare instead of the scenario's damper (any model); repeatable
    #[arg(long = "damper", value_name = "FILE.json")]
    pub dampers: Vec<PathBuf>,
    /// Output folder (created if missing)
    #[arg(long, value_name = "DIR", default_value = "out/response")]
    pub out: PathBuf,
}

/// Runs `qcar response`.
pub fn run(env: &qcar_core::Env, args: &ResponseArgs) -> Result<()> {
    let settings = SweepSettings {
        amplitudes_m: args
            .amplitudes
            .clone()
            .unwrap_or_else(|| response::DEFAULT_AMPLITUDES_M.to_vec()),
        frequencies_hz: args
            .frequencies
            .clone()
            .unwrap_or_else(response::default_frequencies),
    };
    settings.validate()?;
    if args.dampers.len() > response::MAX_DAMPERS {
        bail!(
            "{} --damper files: at most {} in one sweep",
            args.dampers.len(),
            response::MAX_DAMPERS
        );
    }
    let base = qcar_core::scenario::load(env, &args.scenario)?;
    let dir = args
        .scenario
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let law = base.resolved.solver.orifice_law;
    let dampers: Vec<SweepDamper> = if args.dampers.is_empty() {
        vec![SweepDamper {
            label: qcar::fv::labels(std::slice::from_ref(&args.scenario))[0].clone(),
            source: format!("the damper of {}", args.scenario.display()),
            spec: base.resolved.damper.clone(),
        }]
    } else {
        let labels = qcar::fv::labels(&args.dampers);
        args.dampers
            .iter()
            .zip(labels)
            .map(|(f, label)| {
                let (_, spec) =
                    qcar_core::scenario::damper_from_file(&env.files, Some(f), &[], law)?;
                Ok(SweepDamper {
                    label,
                    source: f.display().to_string(),
                    spec,
                })
            })
            .collect::<Result<_>>()?
    };
    super::common::create_out(&args.out)?;
    let start = std::time::Instant::now();
    let sweep = response::run(env, &base, &dir, &dampers, &settings)?;
    let wall = start.elapsed().as_secs_f64();
    let written = response::write(env, &args.out, &base.vehicle, &dampers, &settings, &sweep)?;
    print_summary(&dampers, &settings, &sweep, wall);
    outln!("\nwritten to {}:", args.out.display());
    for f in &written {
        outln!("  {}", f.display());
    }
    super::common::sweep_result(
        sweep.points.iter().map(|r| r.error.as_deref()),
        sweep.points.len(),
        "points",
    )
}

fn print_summary(dampers: &[SweepDamper], s: &SweepSettings, sweep: &response::Sweep, wall: f64) {
    let (fb, fw) = sweep.natural_hz;
    outln!(
        "frequency response: {} frequencies from {} to {} Hz × {} road amplitudes × {} damper(s) \
         in {wall:.1} s; undamped natural frequencies: body {fb:.2} Hz, wheel hop {fw:.2} Hz",
        s.frequencies_hz.len(),
        s.frequencies_hz[0],
        s.frequencies_hz[s.frequencies_hz.len() - 1],
        s.amplitudes_m.len(),
        dampers.len()
    );
    for (d, c) in dampers.iter().zip(&sweep.equivalent_c) {
        let c = c.map_or("–".into(), |c| format!("{c:.0} N s/m"));
        outln!("\n{} ({}; energy-equivalent c {c})", d.label, d.source);
        outln!(
            "  amplitude   peak |a_s/z_r|            peak |ΔF_t/F_st/z_r|      points lifting off"
        );
        for &a in &s.amplitudes_m {
            let mine: Vec<&response::ResponsePoint> = sweep
                .points
                .iter()
                .filter(|p| p.damper == d.label && p.amplitude_m == a)
                .collect();
            let peak = |g: &dyn Fn(&response::ResponsePoint) -> Option<f64>| {
                mine.iter()
                    .filter_map(|p| Some((g(p)?, p.frequency_hz)))
                    .max_by(|x, y| x.0.total_cmp(&y.0))
            };
            let text = |x: Option<(f64, f64)>, unit: &str| {
                x.map_or("–".to_string(), |(g, f)| {
                    format!("{g:8.1} {unit} at {f:5.2} Hz")
                })
            };
            let lift = mine.iter().filter(|p| p.lift_off == Some(true)).count();
            let beyond = mine.iter().filter(|p| p.extrapolated == Some(true)).count();
            let beyond = if beyond > 0 {
                format!("   ({beyond} beyond the map's table: EXTRAPOLATED)")
            } else {
                String::new()
            };
            outln!(
                "  {:6.1} mm  {}   {}   {lift}{beyond}",
                a * 1e3,
                text(peak(&|p| p.accel_gain_1_s2), "1/s²"),
                text(peak(&|p| p.tyre_load_gain_1_m), "1/m ")
            );
        }
    }
}
