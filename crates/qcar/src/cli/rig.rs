//! `qcar rig`: the twin-tube damper on a test rig — the arguments, and the summary it prints.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::builder::PossibleValue;
use damper::OrificeLaw;
use damper::ode::Method;
use damper::rig::{DEFAULT_SAMPLES_PER_CYCLE, MIN_WINDOW_SAMPLES, RigSettings};

use qcar::rig::{self, RigDamper, RigReport};

use super::common::LawArg;
use qcar_core::formats::stroke_csv;
use qcar_core::scenario::DamperSpec;

/// `--method`: the names of [`Method::ALL`] as the command line spells them
/// ([`Method::cli_name`], the default first, each with its [`Method::describe`]), parsed by
/// [`Method`]'s `FromStr`, which also takes the scenario spelling (`tr_bdf2`).
fn method_parser() -> impl clap::builder::TypedValueParser<Value = Method> {
    let default = Method::default();
    let methods =
        std::iter::once(default).chain(Method::ALL.into_iter().filter(move |m| *m != default));
    super::common::enum_parser(methods.map(|m| {
        let value = PossibleValue::new(m.cli_name()).help(m.describe());
        if m.name() == m.cli_name() {
            value
        } else {
            value.alias(m.name())
        }
    }))
}

/// Arguments of `qcar rig`.
#[derive(Debug, Clone, clap::Args)]
pub struct RigArgs {
    /// Stroke amplitude a [m] of x = a sin(2πft)
    #[arg(long, value_name = "M", required_unless_present = "stroke")]
    pub amplitude: Option<f64>,
    /// Excitation frequency f [Hz]; with --stroke, the period of the analysed last cycle
    #[arg(long, value_name = "HZ", required_unless_present = "stroke")]
    pub frequency: Option<f64>,
    /// Number of cycles; the last one is the steady state that is analysed
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub cycles: u32,
    /// Replay a measured stroke: CSV rows `t [s], x [m]` (t from 0, increasing)
    #[arg(long, value_name = "FILE.csv", conflicts_with = "amplitude")]
    pub stroke: Option<PathBuf>,
    /// Override a canonical damper parameter (SI units); repeatable
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// JSON object of canonical parameter names; missing fields take the paper's values
    #[arg(long, value_name = "FILE.json")]
    pub damper: Option<PathBuf>,
    /// Orifice flow law
    #[arg(long, value_enum, default_value_t = LawArg::default())]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa] (default 100; not with
    /// `--orifice-law exact`)
    #[arg(long, value_name = "PA")]
    pub dp_t: Option<f64>,
    /// Relative tolerance of the integrator (absolute: rtol × p0 for every pressure)
    #[arg(long, value_name = "R", default_value_t = damper::ode::DEFAULT_RTOL)]
    pub rtol: f64,
    /// Integration method
    #[arg(long, value_parser = method_parser(), default_value_t = Method::default())]
    pub method: Method,
    /// Output samples per cycle (sine), or per second with --stroke (default 10 000)
    #[arg(long, value_name = "N")]
    pub samples: Option<u32>,
    /// Write the time series as CSV
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Write force–displacement and force–velocity loops (.svg or .png)
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Time N solves (1 to 100000): median, min and max of the integration alone and of the
    /// whole run
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub repeat: u32,
    /// Print exactly one JSON object on stdout instead of the summary
    #[arg(long)]
    pub json: bool,
}

/// Runs `qcar rig`.
pub fn run(env: &qcar_core::Env, args: &RigArgs) -> Result<()> {
    if !(1..=rig::MAX_REPEAT).contains(&args.repeat) {
        bail!(
            "--repeat {}: allowed is 1 to {} timed runs",
            args.repeat,
            rig::MAX_REPEAT
        );
    }
    if let (Some(csv), Some(plot)) = (&args.csv, &args.plot)
        && qcar::run_folder::same_file(csv, plot)
    {
        bail!(
            "--csv {} and --plot {} are the same file: the plot would replace the time series; \
             give each its own path",
            csv.display(),
            plot.display()
        );
    }
    let law = args.orifice_law.law(args.dp_t)?;
    let (model, spec) =
        qcar_core::scenario::damper_from_file(&env.files, args.damper.as_deref(), &args.sets, law)?;
    let model = model.as_ref();
    let mut settings = settings(env, args)?;
    settings.solver.rtol = args.rtol;
    settings.solver.method = args.method;
    settings.solver.cancel = env.cancel.clone();

    // the leftovers of a killed write beside the outputs, named before they are written
    let folders: Vec<std::path::PathBuf> = [&args.csv, &args.plot]
        .into_iter()
        .flatten()
        .map(|p| qcar_core::formats::atomic::AtomicFile::folder(p).to_path_buf())
        .collect();
    super::common::warn_stale(&folders);
    // the CSV is written as the run goes (memory does not grow with the run), and only the
    // analysed window is kept for the plot
    let mut csv = match &args.csv {
        Some(path) => Some(rig::SeriesCsv::create(&env.files, path, model)?),
        None => None,
    };
    let mut window: Vec<damper::rig::RigSample> = Vec::new();
    let summary = if csv.is_some() || args.plot.is_some() {
        let start = settings.window_start - 1e-12;
        damper::rig::run_with_diagnostics(model, &settings, |s| {
            if let Some(c) = csv.as_mut() {
                c.push(s);
            }
            if args.plot.is_some() && s.t >= start {
                window.push(s.clone());
            }
        })?
    } else {
        rig::simulate(model, &settings, false)?.1
    };
    if let Some(c) = csv {
        c.finish()?;
    }
    let timing = rig::Timing::measure(model, &settings, args.repeat)?;
    if let Some(path) = &args.plot {
        rig::write_loops(&env.files, path, &settings, &window, &summary)?;
    }
    let report = rig::report(
        &settings,
        (model, &spec),
        law,
        &summary,
        &timing,
        args.frequency,
    );
    if args.json {
        outln!("{}", serde_json::to_string(&report)?);
    } else {
        print_summary(&report, args);
    }
    Ok(())
}

fn settings(env: &qcar_core::Env, args: &RigArgs) -> Result<RigSettings> {
    if let Some(path) = &args.stroke {
        let table = stroke_csv::read(&env.files, path)?;
        let duration = table.end_time();
        let rate = f64::from(args.samples.unwrap_or(10_000));
        let window_start = match args.frequency {
            Some(f) if f > 0.0 && 1.0 / f < duration => duration - 1.0 / f,
            Some(f) => bail!(
                "--frequency {f}: the analysed period 1/f must be shorter than the stroke record ({duration} s)"
            ),
            None => 0.0,
        };
        // the samples a record makes at this rate, checked as the run checks them, but named
        // by the option (`sample_dt` is no option)
        let max_samples = damper::rig::MAX_SAMPLES as f64;
        if duration * rate > max_samples {
            bail!(
                "--samples {rate}: a stroke record of {duration} s at {rate} samples per second \
                 is {:.3e} output samples; allowed are at most {max_samples:e}, so give \
                 --samples {} or less",
                duration * rate,
                (max_samples / duration).floor()
            );
        }
        let settings = RigSettings::stroke(table, 1.0 / rate, window_start);
        let window = duration - window_start;
        if settings.window_samples() < MIN_WINDOW_SAMPLES {
            bail!(
                "--samples {rate}: the analysed window of {window} s holds {} output sample(s); \
                 at least {MIN_WINDOW_SAMPLES} are needed, so give --samples {} or more (samples \
                 per second with --stroke)",
                settings.window_samples(),
                (MIN_WINDOW_SAMPLES as f64 / window).ceil()
            );
        }
        Ok(settings)
    } else {
        let (Some(a), Some(f)) = (args.amplitude, args.frequency) else {
            bail!("give --amplitude and --frequency, or --stroke FILE.csv");
        };
        if args.cycles == 0 {
            bail!("--cycles 0: at least one cycle is needed");
        }
        // the amplitude `qcar fv` allows: 0.1 mm (a stroke a dyno can impose) to 1 m
        let min = qcar::fv::MIN_AMPLITUDE_M;
        if !(a.is_finite() && (min..=1.0).contains(&a)) {
            return Err(damper::InvalidValue::new(
                "--amplitude",
                damper::error::positive_value(a),
                format!("a stroke amplitude from {min} m (0.1 mm) to 1 m"),
            )
            .into());
        }
        // the run's duration is cycles / f: a frequency that makes it infinite is the
        // frequency's error, not the duration's
        let max = damper::rig::MAX_DURATION_S;
        let max_f = qcar::fv::MAX_FREQUENCY_HZ;
        // the most cycles a run of at most `max` s holds at the highest frequency
        if f64::from(args.cycles) > max * max_f {
            bail!(
                "--cycles {}: allowed is at most {:e} cycles (a run lasts --cycles / f, at most \
                 {max:e} s, and f is at most {max_f} Hz)",
                args.cycles,
                max * max_f
            );
        }
        if !(f.is_finite() && f > 0.0 && f64::from(args.cycles) / f <= max && f <= max_f) {
            return Err(damper::InvalidValue::new(
                "--frequency",
                damper::error::positive_value(f),
                format!(
                    "a frequency from --cycles / {max:e} s = {:e} Hz (the run lasts \
                     --cycles / f, at most {max:e} s) to {max_f} Hz (as `qcar fv`; 1e300 Hz \
                     stalled the integrator at t = 0)",
                    f64::from(args.cycles) / max
                ),
            )
            .into());
        }
        let per_cycle = args.samples.unwrap_or(DEFAULT_SAMPLES_PER_CYCLE as u32);
        if per_cycle < 8 {
            bail!("--samples {per_cycle}: at least 8 samples per cycle are needed");
        }
        // the samples of the run, checked as the run checks them but named by the options
        // (`sample_dt` is no option)
        let max_samples = damper::rig::MAX_SAMPLES as f64;
        let samples = f64::from(args.cycles) * f64::from(per_cycle);
        if samples > max_samples {
            bail!(
                "--cycles {} × --samples {per_cycle} per cycle = {} output samples: \
                 allowed are at most {max_samples:e}, so give --cycles {} or less (or fewer \
                 --samples per cycle)",
                args.cycles,
                u64::from(args.cycles) * u64::from(per_cycle),
                (max_samples / f64::from(per_cycle)).floor()
            );
        }
        Ok(rig::sine_settings(a, f, args.cycles, per_cycle))
    }
}

/// How the summary names the damper: the twin-tube with its parameters that differ from
/// the paper's, or another model with its own.
fn damper_words(r: &RigReport) -> String {
    let params = match &r.damper {
        RigDamper::TwinTube(p) => p,
        RigDamper::Other(DamperSpec::Linear { c_n_s_m }) => {
            return format!("linear damper (c = {c_n_s_m} N s/m)");
        }
        RigDamper::Other(DamperSpec::PiecewiseLinear(p)) => {
            return format!(
                "piecewise-linear damper (rebound {} / {} N s/m, compression {} / {} N s/m, \
                 knee {} m/s)",
                p.rebound_low, p.rebound_high, p.compression_low, p.compression_high, p.knee
            );
        }
        RigDamper::Other(DamperSpec::Map(m)) => {
            let n = m.table.as_ref().map_or(0, Vec::len);
            let (lo, hi) = m
                .table
                .as_ref()
                .and_then(|t| Some((t.first()?[0], t.last()?[0])))
                .unwrap_or((0.0, 0.0));
            return format!(
                "map damper ({n} points from {lo} to {hi} m/s, {:?} interpolation)",
                m.interpolation
            )
            .to_lowercase();
        }
        RigDamper::Other(other) => return format!("{} damper", other.model_name()),
    };
    let defaults = damper::TwinTubeParams::paper();
    let changed = serde_json::to_value(params)
        .ok()
        .zip(serde_json::to_value(&defaults).ok())
        .map(|(a, b)| {
            let (a, b) = (a.as_object().cloned(), b.as_object().cloned());
            let (a, b) = (a.unwrap_or_default(), b.unwrap_or_default());
            a.iter()
                .filter(|(k, v)| b.get(*k) != Some(v))
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    if changed.is_empty() {
        "twin-tube damper (the paper's Delphi parameters)".to_string()
    } else {
        format!(
            "twin-tube damper (the paper's parameters with {})",
            changed.join(", ")
        )
    }
}

fn print_summary(r: &RigReport, args: &RigArgs) {
    let damper = damper_words(r);
    match (r.amplitude_m, r.frequency_hz, &args.stroke) {
        (Some(a), Some(f), _) => outln!(
            "{damper} on the rig: x = {} mm · sin(2π · {f} Hz · t), {} cycles",
            a * 1e3,
            args.cycles
        ),
        (_, _, Some(p)) => outln!("{damper} on the rig: measured stroke {}", p.display()),
        _ => {}
    }
    let law = match r.orifice_law {
        Some(OrificeLaw::Exact) => "orifice law: exact (square root, eqs. 2.5-2.6); ".to_string(),
        Some(OrificeLaw::Regularized { dp_t }) => {
            format!("orifice law: regularized (dp_t = {dp_t} Pa); ")
        }
        None => String::new(),
    };
    outln!("{law}rtol {:e}", r.rtol);
    outln!(
        "analysis window t = {:.4} … {:.4} s:",
        r.window_start_s,
        r.window_end_s
    );
    outln!(
        "  peak rebound force      {:+9.2} N   at x = {:+7.2} mm, v = {:+.3} m/s",
        r.force_max_n,
        r.x_at_force_max_m * 1e3,
        r.v_at_force_max_m_s
    );
    outln!(
        "  peak compression force  {:+9.2} N   at x = {:+7.2} mm, v = {:+.3} m/s",
        r.force_min_n,
        r.x_at_force_min_m * 1e3,
        r.v_at_force_min_m_s
    );
    outln!("  energy dissipated       {:9.3} J", r.energy_per_cycle_j);
    if let (Some(a0), Some(a1), Some(b0), Some(b1), Some(c0), Some(c1)) = (
        r.p_a_min_pa,
        r.p_a_max_pa,
        r.p_b_min_pa,
        r.p_b_max_pa,
        r.p_c_min_pa,
        r.p_c_max_pa,
    ) {
        outln!(
            "  pressures (absolute)    p_A {:.3} … {:.3} bar, p_B {:.3} … {:.3} bar, p_C {:.3} … {:.3} bar",
            a0 / 1e5,
            a1 / 1e5,
            b0 / 1e5,
            b1 / 1e5,
            c0 / 1e5,
            c1 / 1e5
        );
    }
    if let Some(d) = r.oil_mass_drift {
        outln!("  oil mass conserved to  {d:.1e} (relative)");
    }
    if let Some(w) = &r.warning {
        outln!("  WARNING: {w}");
    }
    if matches!(r.damper, RigDamper::Other(_)) {
        outln!("solver: none needed (the damper has no internal states: F = F(v))");
    } else {
        outln!(
            "solver: {}: {} steps ({} rejected), {} rhs evaluations, {} Jacobians, {} LU",
            r.method,
            r.steps,
            r.rejected_steps,
            r.rhs_evals,
            r.jac_evals,
            r.lu_factorizations,
        );
    }
    outln!(
        "time of {} runs (median, min - max): integration {:.3} ms ({:.3} - {:.3}), whole run \
         with sampling {:.3} ms ({:.3} - {:.3})",
        r.repeat,
        r.solve_time_median_s * 1e3,
        r.solve_time_min_s * 1e3,
        r.solve_time_max_s * 1e3,
        r.run_time_median_s * 1e3,
        r.run_time_min_s * 1e3,
        r.run_time_max_s * 1e3,
    );
    if let Some(p) = &args.csv {
        outln!("time series: {}", p.display());
    }
    if let Some(p) = &args.plot {
        outln!("loops: {}", p.display());
    }
}
