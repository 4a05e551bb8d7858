//! `qcar run FILE`: simulate a scenario, accumulate the metrics from the sample stream, print
//! them as a table or one JSON object, and write them to the output folder.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use qcar::run_folder::{RunError, RunFolder, ScenarioRecord, run_into};
use qcar_core::Env;
use qcar_core::formats::file_name::file_name;
use qcar_core::metrics::eusama;
use qcar_core::metrics::road_holding::RoadHolding;
use qcar_core::scenario;
use qcar_core::session::Metrics;
use qcar_log::mcap::Compression;

/// Arguments of `qcar run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scenario file (JSON); `-` reads it from standard input (relative paths in it
    /// then resolve against the current folder)
    pub file: PathBuf,
    /// Run with this damper file instead of the scenario's damper (any model)
    #[arg(long, value_name = "FILE.json")]
    pub damper: Option<PathBuf>,
    /// Set a field of the scenario before it is read, by the batch's field path
    /// (`road.height_m=0.05`, `vehicle.sprung_mass_kg=400`, `solver.method="rodas5p"`); the
    /// value is JSON, or else a string; repeatable
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Output folder for metrics.json (default `out/<scenario name>`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table
    #[arg(long)]
    pub json: bool,
    /// MCAP log of the run for Foxglove and rerun (default `<out>/<scenario name>.mcap`)
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Do not write the MCAP log
    #[arg(long, conflicts_with = "mcap")]
    pub no_mcap: bool,
    /// Chunk compression of the MCAP log (docs/viewing.md: zstd 2.4× smaller than none, LZ4
    /// 1.7×; none is the fastest)
    #[arg(
        long,
        value_parser = compression_parser(),
        default_value_t = Compression::default(),
        value_name = "CODEC"
    )]
    pub mcap_compression: Compression,
    /// Write the sampled time series as CSV (the samples of the metrics and the log, a row
    /// per sample, units in the column names)
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Draw the time histories into the output folder (timeseries.png, .svg)
    #[arg(long)]
    pub plot: bool,
}

/// The scenario of `qcar run`: the file (or standard input for `-`) with `--damper` and the
/// `--set` fields applied, validated as a scenario file is.
fn load(env: &Env, args: &RunArgs) -> Result<scenario::Scenario> {
    let stdin = args.file.as_os_str() == "-";
    if !stdin && args.damper.is_none() && args.sets.is_empty() {
        return Ok(scenario::load(env, &args.file)?);
    }
    let (text, dir) = if stdin {
        let mut text = String::new();
        let max = qcar_core::formats::input::MAX_JSON_BYTES;
        std::io::Read::read_to_string(
            &mut std::io::Read::take(std::io::stdin().lock(), max + 1),
            &mut text,
        )
        .context("cannot read the scenario from standard input (UTF-8 JSON)")?;
        if text.len() as u64 > max {
            anyhow::bail!("the scenario on standard input is larger than {max} bytes");
        }
        (text, std::env::current_dir()?)
    } else {
        let text =
            qcar_core::formats::input::read_json_text(&env.files, &args.file, "scenario file")?;
        let dir = args
            .file
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf();
        (text, dir)
    };
    let what = if stdin {
        "the scenario on standard input".to_string()
    } else {
        format!("scenario file {}", args.file.display())
    };
    let mut value = qcar_core::formats::json::parse(&text).with_context(|| what.clone())?;
    if let Some(d) = &args.damper {
        // a damper file of any model, its path as the scenario names damper files
        let path = std::path::absolute(d).with_context(|| format!("--damper {}", d.display()))?;
        qcar_core::formats::json_path::set_path(
            &mut value,
            "damper",
            serde_json::json!({"model": "file", "path": path}),
        )?;
    }
    for set in &args.sets {
        let Some((path, raw)) = set.split_once('=') else {
            anyhow::bail!(
                "--set {set:?}: allowed is PATH=VALUE, a field path as in batch files \
                 (`road.height_m=0.05`)"
            );
        };
        let v: serde_json::Value = serde_json::from_str(raw)
            .unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
        qcar_core::formats::json_path::set_path(&mut value, path.trim(), v)
            .with_context(|| format!("--set {set}"))?;
    }
    // an error of a field the command line set names the option that set it
    let options: Vec<String> = args
        .damper
        .iter()
        .map(|d| format!("--damper {}", d.display()))
        .chain(args.sets.iter().map(|s| format!("--set {s}")))
        .collect();
    let what = if options.is_empty() {
        what
    } else {
        format!("{what} with {}", options.join(" "))
    };
    scenario::parse_value(env, value, &dir).with_context(|| what)
}

/// `--mcap-compression`: the names of [`Compression::ALL`] with their descriptions, parsed
/// by [`Compression`]'s `FromStr`.
fn compression_parser() -> impl clap::builder::TypedValueParser<Value = Compression> {
    super::common::enum_parser(
        Compression::ALL.map(|c| clap::builder::PossibleValue::new(c.name()).help(c.describe())),
    )
}

/// Runs `qcar run`.
pub fn run(env: &Env, args: &RunArgs) -> Result<()> {
    let s = load(env, args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(file_name(&s.resolved.name)));
    let mcap_path = (!args.no_mcap).then(|| {
        (args.mcap.clone())
            .unwrap_or_else(|| out.join(format!("{}.mcap", file_name(&s.resolved.name))))
    });
    let folder = RunFolder {
        dir: out.clone(),
        mcap: mcap_path.clone(),
        compression: args.mcap_compression,
        record: ScenarioRecord::Resolved,
        eusama_curve: true,
        csv: args.csv.clone(),
        plot: args.plot,
    };
    let m = match run_into(env, &s, &folder) {
        Ok(m) => m,
        Err(RunError::Run(e)) => {
            return Err(anyhow::Error::from(e).context(format!("scenario {}", args.file.display())));
        }
        Err(RunError::Files { error, .. }) => return Err(error.into()),
    };
    let mut folders = vec![out.clone()];
    if let Some(dir) = mcap_path.as_deref().and_then(std::path::Path::parent) {
        folders.push(dir.to_path_buf());
    }
    super::common::warn_stale(&folders);
    stopped(env, &m, &s, &out, mcap_path.as_deref())?;
    if args.json {
        outln!("{}", serde_json::to_string(&m)?);
        return Ok(());
    }
    print_table(&m, &s, &out, mcap_path.as_deref(), args);
    Ok(())
}

/// The error of a run that finished its files but not its job: its log could not be written
/// (the metrics were), or a signal stopped it (its outputs cover the part simulated).
fn stopped(
    env: &Env,
    m: &Metrics,
    s: &scenario::Scenario,
    out: &Path,
    mcap_path: Option<&Path>,
) -> Result<()> {
    if let Some(e) = &m.log_error {
        anyhow::bail!(
            "{e}; the simulation finished and {} holds its metrics (with a warning that the log \
             is incomplete)",
            out.join("metrics.json").display()
        );
    }
    if m.interrupted {
        let what = if m.has_samples() {
            format!(
                "at t = {:.3} s of {} s; metrics.json{} cover the part simulated and are marked \
                 interrupted",
                m.outcome.duration_s,
                s.duration_s,
                match mcap_path {
                    Some(p) => format!(" and {}", p.display()),
                    None => String::new(),
                }
            )
        } else {
            format!(
                "before the first sample: metrics.json holds no metrics, only status \
                 `interrupted` and the reason{}",
                match mcap_path {
                    Some(p) => format!("; {} ends at t = 0", p.display()),
                    None => String::new(),
                }
            )
        };
        anyhow::bail!("interrupted by {} {what}", env.cancel.cause());
    }
    Ok(())
}

/// The run's table on stdout: comfort, road holding, packaging, the damper, the EUSAMA test
/// or the obstacle path, the solver's counts and where the files are.
fn print_table(
    m: &Metrics,
    s: &scenario::Scenario,
    out: &Path,
    mcap_path: Option<&Path>,
    args: &RunArgs,
) {
    let r = &m.outcome.road_holding;
    outln!(
        "scenario {} ({} s simulated)",
        m.scenario,
        damper::error::positive_value(m.outcome.duration_s)
    );
    print_comfort(m);
    print_road_holding(r);
    print_packaging(s, r);
    print_damper(m);
    print_tests(m, out);
    if let Some(w) = &m.outcome.warning {
        outln!("  WARNING: {w}");
    }
    match &m.outcome.obstacle {
        Some(_) => outln!(
            "  co-simulation: {} physics steps, {} damper Newton iterations, {:.3} s wall",
            m.outcome.steps,
            m.outcome.rhs_evals,
            m.wall_s
        ),
        None => outln!(
            "  solver: {} steps, {} rhs evaluations, {:.3} s wall",
            m.outcome.steps,
            m.outcome.rhs_evals,
            m.wall_s
        ),
    }
    outln!("metrics: {}", out.join("metrics.json").display());
    if let Some(p) = mcap_path {
        outln!("mcap:    {}", p.display());
    }
    if let Some(p) = &args.csv {
        outln!("csv:     {}", p.display());
    }
    if args.plot && m.has_samples() {
        outln!("plot:    {}", out.join("timeseries.png").display());
    }
}

/// The ride comfort section of the table: ISO 2631-1 of the body's acceleration.
fn print_comfort(m: &Metrics) {
    let c = &m.outcome.comfort;
    outln!("  comfort (ISO 2631-1, body)");
    outln!("    accel RMS               {:10.4} m/s²", c.accel_rms_m_s2);
    outln!(
        "    accel RMS, Wk-weighted  {:10.4} m/s²  ({})",
        c.accel_wk_rms_m_s2,
        m.outcome.comfort_reaction
    );
    outln!(
        "    peak / crest factor     {:10.4} m/s² / {:.2}",
        c.accel_wk_peak_m_s2,
        c.crest_factor
    );
    outln!("    MTVV (1 s)              {:10.4} m/s²", c.mtvv_m_s2);
    outln!(
        "    VDV                     {:10.4} m/s^1.75",
        c.vdv_m_s1_75
    );
}

/// The road-holding section: the dynamic tyre load and the time off the ground.
fn print_road_holding(r: &RoadHolding) {
    outln!("  road holding");
    outln!(
        "    dynamic tyre load RMS   {:10.4} × static",
        r.tyre_load_rms_ratio
    );
    outln!(
        "    minimum tyre load       {:10.4} × static",
        r.tyre_load_min_ratio
    );
    outln!("    time off the ground     {:10.4} s", r.lift_off_s);
}

/// The packaging section: the laden ride height, the travels and the time on the stops.
fn print_packaging(s: &scenario::Scenario, r: &RoadHolding) {
    outln!("  packaging");
    let design = &s.resolved.vehicle;
    if design.payload_kg != 0.0 {
        // the laden static position the travels are measured from (`docs/vehicle.md`)
        outln!(
            "    payload {:+.1} kg: static ride height {:+.1} mm; bump / rebound stop {:.1} / \
             {:.1} mm away",
            design.payload_kg,
            design.static_travel_change() * 1e3,
            s.vehicle.bump_stop.clearance_m * 1e3,
            s.vehicle.rebound_stop.clearance_m * 1e3
        );
    }
    outln!(
        "    travel RMS / max / min  {:10.2} / {:.2} / {:.2} mm",
        r.travel_rms_m * 1e3,
        r.travel_max_m * 1e3,
        r.travel_min_m * 1e3
    );
    outln!(
        "    on bump / rebound stop  {:10.4} / {:.4} s",
        r.bump_stop_s,
        r.rebound_stop_s
    );
    outln!(
        "    body control (0.5–2 Hz) {:10.2} mm RMS, body relative to the road",
        r.body_control_rms_m * 1e3
    );
}

/// The damper section: forces, energy, pressures and, for a map damper, the velocity range
/// against the map's table.
fn print_damper(m: &Metrics) {
    let r = &m.outcome.road_holding;
    outln!("  damper");
    outln!(
        "    peak rebound / compr.   {:10.1} / {:.1} N",
        r.damper_force_max_n,
        r.damper_force_min_n
    );
    outln!("    energy dissipated       {:10.2} J", r.damper_energy_j);
    if let (Some(lo), Some(hi)) = (r.pressure_min_pa, r.pressure_max_pa) {
        outln!(
            "    pressures               {:10.3} … {:.3} bar (absolute)",
            lo / 1e5,
            hi / 1e5
        );
    }
    if let Some(v) = &m.outcome.map_range {
        outln!(
            "    velocity                {:10.3} … {:.3} m/s (the map's table {} … {} m/s{})",
            v.damper_velocity_min_m_s,
            v.damper_velocity_max_m_s,
            v.map_velocity_min_m_s,
            v.map_velocity_max_m_s,
            if v.extrapolated() {
                ": EXTRAPOLATED"
            } else {
                ""
            }
        );
    }
}

/// The sections of the test benches: the EUSAMA plate (its curve's files in `out`) and the
/// obstacle path.
fn print_tests(m: &Metrics, out: &Path) {
    if let Some(e) = &m.outcome.eusama {
        outln!("  EUSAMA test");
        outln!(
            "    EUSAMA                  {:10.1} %  ({}), minimum tyre force {:.0} N at {:.2} Hz",
            e.eusama_percent,
            e.eusama_rating,
            e.tyre_force_min_n,
            e.frequency_at_min_hz
        );
        outln!("    {}", eusama::phase_line(e));
        outln!(
            "    curve (csv, svg, png) {}",
            out.join("eusama_curve.*").display()
        );
    }
    if let Some(o) = &m.outcome.obstacle {
        outln!(
            "  obstacle path (rapier wheel, {} ms physics step)",
            o.physics_step_s * 1e3
        );
        outln!(
            "    hub force x, min        {:10.1} N (at most {} contacts at once)",
            o.hub_force_x_min_n,
            o.contacts_max
        );
    }
}
