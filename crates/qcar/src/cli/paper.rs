//! `qcar paper`: the arguments, and the report and file list it prints.

use std::path::PathBuf;

use anyhow::Result;

use super::common::LawArg;
use qcar::paper;

/// Arguments of `qcar paper`.
#[derive(Debug, Clone, clap::Args)]
pub struct PaperArgs {
    /// Output folder (created if missing)
    #[arg(long, value_name = "DIR", default_value = "out/paper")]
    pub out: PathBuf,
    /// Orifice flow law
    #[arg(long, value_enum, default_value_t = LawArg::default())]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa] (default 100; not with
    /// `--orifice-law exact`)
    #[arg(long, value_name = "PA")]
    pub dp_t: Option<f64>,
    /// Relative tolerance of the integrator
    #[arg(long, value_name = "R", default_value_t = 1e-7)]
    pub rtol: f64,
}

/// Runs `qcar paper`.
pub fn run(env: &qcar_core::Env, args: &PaperArgs) -> Result<()> {
    let law = args.orifice_law.law(args.dp_t)?;
    let out = paper::generate(env, &args.out, law, args.rtol)?;
    out!("{}", out.report);
    outln!("\nwritten to {}:", args.out.display());
    for f in &out.files {
        outln!("  {}", f.display());
    }
    Ok(())
}
