//! `qcar fv`: the CVP test of one or more dampers — the arguments, and the table it prints.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::common::LawArg;
use qcar::fv::{self, FvSettings, TestDamper};

/// What `--export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportArg {
    /// Each damper's CVP as a map-damper file (`<label>_cvp_map.json`) that qcar reads back.
    Map,
    /// The same points as CSV `v_m_s,force_n` (`<label>_cvp_map.csv`), for any tool.
    Csv,
    /// The force part of a Chrono::Vehicle suspension's `"Shock"` object,
    /// `{"Damping Curve Data": [[v, F], ...]}` (`<label>_chrono_shock.json`).
    Chrono,
}

impl ExportArg {
    fn export(self) -> fv::Export {
        match self {
            ExportArg::Map => fv::Export::Map,
            ExportArg::Csv => fv::Export::Csv,
            ExportArg::Chrono => fv::Export::Chrono,
        }
    }
}

/// Arguments of `qcar fv`.
#[derive(Debug, Clone, clap::Args)]
pub struct FvArgs {
    /// Damper files of any model: canonical twin-tube names (a fit's result), `{"model":
    /// ...}` files (linear, piecewise_linear, map; a tune study's `pareto/*.json`)
    #[arg(required = true, value_name = "DAMPER.json")]
    pub dampers: Vec<PathBuf>,
    /// Stroke amplitude A [m] of every test
    #[arg(long, value_name = "M", default_value_t = fv::DEFAULT_AMPLITUDE_M)]
    pub amplitude: f64,
    /// Peak velocities [m/s], comma-separated, increasing (default: 0.05 to 1.5 m/s, 11
    /// points)
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub velocities: Option<Vec<f64>>,
    /// Cycles per test: warm-up cycles and the analysed last one
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub cycles: u32,
    /// Orifice flow law of the twin-tube
    #[arg(long, value_enum, default_value_t = LawArg::default())]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa] (default 100; not with
    /// `--orifice-law exact`)
    #[arg(long, value_name = "PA")]
    pub dp_t: Option<f64>,
    /// Relative tolerance of the integrator
    #[arg(long, value_name = "R", default_value_t = damper::ode::DEFAULT_RTOL)]
    pub rtol: f64,
    /// Output folder (created if missing)
    #[arg(long, value_name = "DIR", default_value = "out/fv")]
    pub out: PathBuf,
    /// Also write each damper's CVP in these formats, comma-separated (map, csv, chrono)
    #[arg(long, value_enum, value_delimiter = ',')]
    pub export: Vec<ExportArg>,
}

/// Runs `qcar fv`.
pub fn run(env: &qcar_core::Env, args: &FvArgs) -> Result<()> {
    if args.dampers.len() > fv::MAX_DAMPERS {
        bail!(
            "{} damper files: at most {} in one test",
            args.dampers.len(),
            fv::MAX_DAMPERS
        );
    }
    let law = args.orifice_law.law(args.dp_t)?;
    let settings = FvSettings {
        amplitude_m: args.amplitude,
        velocities_m_s: args
            .velocities
            .clone()
            .unwrap_or_else(|| fv::DEFAULT_VELOCITIES_M_S.to_vec()),
        cycles: args.cycles,
        rtol: args.rtol,
        orifice_law: law,
    };
    settings.validate()?;
    damper::ode::SolverOptions {
        rtol: args.rtol,
        ..Default::default()
    }
    .validate()
    .map_err(|e| damper::InvalidValue {
        field: "--rtol".into(),
        ..e
    })?;
    let labels = fv::labels(&args.dampers);
    let mut dampers = Vec::with_capacity(args.dampers.len());
    for (file, label) in args.dampers.iter().zip(labels) {
        let (model, spec) =
            qcar_core::scenario::damper_from_file(&env.files, Some(file), &[], law)?;
        dampers.push(TestDamper {
            label,
            file: file.clone(),
            model,
            spec,
        });
    }
    let mut export: Vec<fv::Export> = Vec::new();
    for e in &args.export {
        if !export.contains(&e.export()) {
            export.push(e.export());
        }
    }
    super::common::create_out(&args.out)?;
    let result = fv::run(env, &dampers, &settings);
    let written = fv::write(env, &args.out, &dampers, &settings, &result, &export)?;
    print_table(&dampers, &settings, &result.rows);
    outln!("\nwritten to {}:", args.out.display());
    for f in &written.files {
        outln!("  {}", f.display());
    }
    for (d, why) in &written.not_exported {
        outln!("  not exported: {d}: {why}");
    }
    if !written.not_exported.is_empty() {
        bail!(
            "--export: {} of {} dampers not exported (named above)",
            written.not_exported.len(),
            dampers.len()
        );
    }
    super::common::sweep_result(
        result.rows.iter().map(|r| r.error.as_deref()),
        result.rows.len(),
        "tests",
    )
}

fn print_table(dampers: &[TestDamper], s: &FvSettings, rows: &[fv::FvRow]) {
    outln!(
        "CVP test: sine strokes of {} mm amplitude, {} cycles each (the last one analysed)",
        s.amplitude_m * 1e3,
        s.cycles
    );
    for d in dampers {
        outln!(
            "\n{} ({}, {})",
            d.label,
            d.spec.model_name(),
            d.file.display()
        );
        outln!(
            "   v_p [m/s]   f [Hz]   F rebound [N]   F compression [N]   energy [J]   p_min [bar]"
        );
        for r in rows.iter().filter(|r| r.damper == d.label) {
            if let Some(e) = &r.error {
                outln!(
                    "  {:9.3}  {:8.3}   FAILED: {e}",
                    r.v_peak_m_s,
                    r.frequency_hz
                );
                continue;
            }
            let p = match (r.pressure_min_pa, r.cavitation) {
                (Some(p), Some(true)) => format!("{:.3} CAVITATION", p / 1e5),
                (Some(p), _) => format!("{:.3}", p / 1e5),
                _ => "–".into(),
            };
            outln!(
                "  {:9.3}  {:8.3}   {:13.1}   {:17.1}   {:10.3}   {}{}",
                r.v_peak_m_s,
                r.frequency_hz,
                r.force_rebound_n.unwrap_or(f64::NAN),
                r.force_compression_n.unwrap_or(f64::NAN),
                r.energy_per_cycle_j.unwrap_or(f64::NAN),
                p,
                if r.extrapolated == Some(true) {
                    "   EXTRAPOLATED (beyond the map's table)"
                } else {
                    ""
                }
            );
        }
    }
}
