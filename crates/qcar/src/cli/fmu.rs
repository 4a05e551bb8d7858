//! `qcar fmu`: the arguments, and what it prints.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::common::LawArg;
use qcar::fmu;

/// Arguments of `qcar fmu`.
#[derive(Debug, Clone, clap::Args)]
pub struct FmuArgs {
    /// Damper file of any model: canonical twin-tube names (a fit's result), or a `{"model":
    /// ...}` file (linear, piecewise_linear, map; a tune study's `pareto/*.json`)
    #[arg(value_name = "DAMPER.json")]
    pub damper: PathBuf,
    /// The FMU file to write (default: out/fmu/<damper file's stem>.fmu)
    #[arg(long, value_name = "FILE.fmu")]
    pub out: Option<PathBuf>,
    /// Orifice flow law of the twin-tube
    #[arg(long, value_enum, default_value_t = LawArg::default())]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa] (default 100; not with
    /// `--orifice-law exact`)
    #[arg(long, value_name = "PA")]
    pub dp_t: Option<f64>,
    /// Start value of the FMU's parameter `rtol`, the relative tolerance of the twin-tube's
    /// integration between communication points
    #[arg(long, value_name = "R", default_value_t = damper::ode::DEFAULT_RTOL)]
    pub rtol: f64,
    /// The FMU binary to pack (default: $QCAR_FMU_LIBRARY, else libqcar_fmu.so beside the
    /// qcar executable, which `cargo build --release -p qcar-fmu` writes)
    #[arg(long, value_name = "FILE.so")]
    pub library: Option<PathBuf>,
}

/// Runs `qcar fmu`.
pub fn run(env: &qcar_core::Env, args: &FmuArgs) -> Result<()> {
    let law = args.orifice_law.law(args.dp_t)?;
    damper::ode::SolverOptions {
        rtol: args.rtol,
        ..Default::default()
    }
    .validate()
    .map_err(|e| damper::InvalidValue {
        field: "--rtol".into(),
        ..e
    })?;
    let (_, spec) =
        qcar_core::scenario::damper_from_file(&env.files, Some(&args.damper), &[], law)?;
    let damper = fmu::fmu_damper(&spec, law)?;
    let model_name = args
        .damper
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "damper".into());
    let id = fmu::model_identifier(&args.damper);
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out/fmu").join(format!("{}.fmu", id.trim_start_matches("qcar_")))
    });
    if out.is_dir() || out.as_os_str().to_string_lossy().ends_with('/') {
        bail!(
            "--out {}: it is a folder; allowed is the FMU file to write (FILE.fmu)",
            out.display()
        );
    }
    // the process's environment and executable are read here, not in the library; the
    // executable only when neither --library nor the variable names the binary
    let from_env = std::env::var_os(fmu::LIBRARY_ENV).map(std::path::PathBuf::from);
    let exe_dir = if args.library.is_none() && from_env.is_none() {
        let exe = anyhow::Context::context(
            std::env::current_exe(),
            "cannot find the running qcar executable (name the FMU binary with --library)",
        )?;
        exe.parent()
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf()
    } else {
        std::path::PathBuf::new()
    };
    let library = fmu::find_library(args.library.as_deref(), from_env.as_deref(), &exe_dir)?;
    fmu::check_library(&library)?;
    fmu::check_out(&out, &[&args.damper, &library])?;
    // the leftover of a killed packing beside the FMU is named
    super::common::warn_stale(
        &[qcar_core::formats::atomic::AtomicFile::folder(&out).to_path_buf()],
    );
    let spec = qcar_fmu::FmuSpec {
        guid: fmu::guid_of(&damper, &model_name, args.rtol),
        model_name,
        damper,
        rtol: args.rtol,
    };
    let written = fmu::write_fmu(&spec, &id, &library, &out)?;
    outln!(
        "FMU (FMI 2.0 Co-Simulation) of the {} damper {}: {} variables, model identifier {}, \
         GUID {}",
        spec.damper.model_label(),
        args.damper.display(),
        written.variables,
        written.model_identifier,
        written.guid
    );
    outln!("  binary: {}", library.display());
    outln!("written: {}", written.path.display());
    Ok(())
}
