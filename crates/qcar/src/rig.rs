//! `qcar rig`: the twin-tube damper on a test rig.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use damper::integrator::Method;
use damper::rig::{self, DEFAULT_SAMPLES_PER_CYCLE, RigSample, RigSettings, RigSummary};
use damper::{Damper, OrificeLaw, TwinTube, excitation::Excitation};
use serde::Serialize;

use crate::plot::{Chart, Series};
use crate::{damper_input, output, plot, stroke_csv};

/// Orifice law names on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LawArg {
    /// The paper's square-root law, eqs. (2.5)–(2.6).
    Exact,
    /// Square root with a laminar transition below `--dp-t` (default).
    Regularized,
}

impl LawArg {
    /// The law with its transition pressure.
    pub fn law(self, dp_t: f64) -> OrificeLaw {
        match self {
            Self::Exact => OrificeLaw::Exact,
            Self::Regularized => OrificeLaw::Regularized { dp_t },
        }
    }
}

/// Integration methods on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Rodas4P2, native Rosenbrock 4(3) (default)
    Rodas4p2,
    /// Rodas4, native Rosenbrock 4(3)
    Rodas4,
    /// Rodas5P, native Rosenbrock 5(4)
    Rodas5p,
    /// Variable-order BDF (diffsol)
    Bdf,
    /// ESDIRK 3(4)
    Esdirk34,
    /// TR-BDF2
    TrBdf2,
    /// Tsitouras 4(5), explicit
    Tsit45,
}

impl MethodArg {
    /// The integrator's method.
    pub fn method(self) -> Method {
        match self {
            Self::Rodas4p2 => Method::Rodas4P2,
            Self::Rodas4 => Method::Rodas4,
            Self::Rodas5p => Method::Rodas5P,
            Self::Bdf => Method::Bdf,
            Self::Esdirk34 => Method::Esdirk34,
            Self::TrBdf2 => Method::TrBdf2,
            Self::Tsit45 => Method::Tsit45,
        }
    }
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
    #[arg(long, value_enum, default_value_t = LawArg::Regularized)]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa]
    #[arg(long, value_name = "PA", default_value_t = damper::orifice::DEFAULT_DP_T)]
    pub dp_t: f64,
    /// Relative tolerance of the integrator (absolute: rtol × p0 for every pressure)
    #[arg(long, value_name = "R", default_value_t = 1e-6)]
    pub rtol: f64,
    /// Integration method
    #[arg(long, value_enum, default_value_t = MethodArg::Rodas4p2)]
    pub method: MethodArg,
    /// Output samples per cycle (sine), or per second with --stroke (default 10 000)
    #[arg(long, value_name = "N")]
    pub samples: Option<u32>,
    /// Write the time series as CSV
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Write force–displacement and force–velocity loops (.svg or .png)
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Time N solves: median, min and max of the integration alone and of the whole run
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub repeat: u32,
    /// Print exactly one JSON object on stdout instead of the summary
    #[arg(long)]
    pub json: bool,
}

/// The JSON report of `qcar rig --json` (keys carry their units).
#[derive(Debug, Clone, Serialize)]
pub struct RigReport {
    /// `sine` or `stroke-file`.
    pub excitation: String,
    /// Amplitude [m] (sine only).
    pub amplitude_m: Option<f64>,
    /// Frequency [Hz] (sine, or the analysis period with a stroke file).
    pub frequency_hz: Option<f64>,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Analysis window [s].
    pub window_start_s: f64,
    /// Analysis window end [s].
    pub window_end_s: f64,
    /// Peak rebound force [N] over the window.
    pub force_max_n: f64,
    /// Peak compression force [N] over the window (negative).
    pub force_min_n: f64,
    /// Stroke at the peak rebound force [m].
    pub x_at_force_max_m: f64,
    /// Velocity at the peak rebound force [m/s].
    pub v_at_force_max_m_s: f64,
    /// Stroke at the peak compression force [m].
    pub x_at_force_min_m: f64,
    /// Velocity at the peak compression force [m/s].
    pub v_at_force_min_m_s: f64,
    /// Chamber pressure extremes over the window [Pa, absolute].
    pub p_a_max_pa: f64,
    /// See `p_a_max_pa`.
    pub p_a_min_pa: f64,
    /// See `p_a_max_pa`.
    pub p_b_max_pa: f64,
    /// See `p_a_max_pa`.
    pub p_b_min_pa: f64,
    /// See `p_a_max_pa`.
    pub p_c_max_pa: f64,
    /// See `p_a_max_pa`.
    pub p_c_min_pa: f64,
    /// Energy dissipated over the window [J] (one cycle for a sine).
    pub energy_per_cycle_j: f64,
    /// Largest relative change of total oil mass over the run.
    pub oil_mass_drift: Option<f64>,
    /// The model's first validity warning (cavitation), if any.
    pub warning: Option<String>,
    /// Orifice law used.
    pub orifice_law: OrificeLaw,
    /// Relative tolerance.
    pub rtol: f64,
    /// Integration method.
    pub method: &'static str,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// LU factorisations.
    pub lu_factorizations: u64,
    /// Number of timed runs.
    pub repeat: u32,
    /// Median wall time of the integration alone [s] (`damper::rig::integrate`: no output
    /// sampling, no summary), over `repeat` solves.
    pub solve_time_median_s: f64,
    /// Shortest of the `repeat` integrations [s].
    pub solve_time_min_s: f64,
    /// Longest of the `repeat` integrations [s].
    pub solve_time_max_s: f64,
    /// Median wall time of the whole run [s]: the integration with output sampling, forces,
    /// diagnostics and summary (`damper::rig::run`), no file output.
    pub run_time_median_s: f64,
    /// Shortest of the `repeat` whole runs [s].
    pub run_time_min_s: f64,
    /// Longest of the `repeat` whole runs [s].
    pub run_time_max_s: f64,
    /// Mean wall time of the whole run [s] (kept for scripts that read it).
    pub solve_seconds_per_run: f64,
    /// Same as `run_time_median_s` (kept for scripts that read it).
    pub solve_seconds_median: f64,
    /// The resolved damper parameters.
    pub damper: damper::TwinTubeParams,
}

/// Runs `qcar rig`.
pub fn run(args: &RigArgs) -> Result<()> {
    if args.repeat == 0 {
        bail!("--repeat 0: at least one run is needed");
    }
    let params = damper_input::resolve(args.damper.as_deref(), &args.sets)?;
    let law = args.orifice_law.law(args.dp_t);
    let model = TwinTube::new(params, law).context("invalid damper")?;
    let mut settings = settings(args)?;
    settings.solver.rtol = args.rtol;
    settings.solver.method = args.method.method();

    let want_samples = args.csv.is_some() || args.plot.is_some();
    let (samples, summary) = if want_samples {
        rig::run_collect(&model, &settings)?
    } else {
        (Vec::new(), rig::run(&model, &settings, |_| {})?)
    };
    // alternate the two kinds of run so that a change of machine load hits both alike
    let mut solve_times = Vec::with_capacity(args.repeat as usize);
    let mut run_times = Vec::with_capacity(args.repeat as usize);
    for _ in 0..args.repeat {
        let start = Instant::now();
        let stats = rig::integrate(&model, &settings)?;
        solve_times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(stats);
        let start = Instant::now();
        let s = rig::run(&model, &settings, |_| {})?;
        run_times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(s);
    }
    let timing = Timing {
        solve: Spread::of(&solve_times),
        run: Spread::of(&run_times),
        mean_run: run_times.iter().sum::<f64>() / run_times.len() as f64,
    };

    if let Some(path) = &args.csv {
        write_series_csv(path, &model, &samples)?;
    }
    if let Some(path) = &args.plot {
        let window: Vec<&RigSample> = samples
            .iter()
            .filter(|s| s.t >= summary.window.0 - 1e-12)
            .collect();
        let label = match &settings.excitation {
            Excitation::Sine {
                amplitude,
                frequency,
            } => format!("a = {} mm, f = {frequency} Hz", amplitude * 1e3),
            Excitation::Table(_) => "measured stroke".to_string(),
        };
        plot::write_figure(path, &loop_charts(&[(label, window)]), (640, 480))?;
    }
    let report = report(args, &settings, &model, &summary, &timing);
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_summary(&report, args);
    }
    Ok(())
}

/// Median, min and max of timings [s].
#[derive(Debug, Clone, Copy)]
struct Spread {
    median: f64,
    min: f64,
    max: f64,
}

impl Spread {
    /// Of a non-empty sample.
    fn of(times: &[f64]) -> Self {
        let mut t = times.to_vec();
        t.sort_by(f64::total_cmp);
        let n = t.len();
        let median = if n % 2 == 1 {
            t[n / 2]
        } else {
            0.5 * (t[n / 2 - 1] + t[n / 2])
        };
        Spread {
            median,
            min: t[0],
            max: t[n - 1],
        }
    }
}

/// The timings of `--repeat`.
struct Timing {
    solve: Spread,
    run: Spread,
    mean_run: f64,
}

fn settings(args: &RigArgs) -> Result<RigSettings> {
    if let Some(path) = &args.stroke {
        let table = stroke_csv::read(path)?;
        let duration = table.end_time();
        let rate = f64::from(args.samples.unwrap_or(10_000));
        let window_start = match args.frequency {
            Some(f) if f > 0.0 && 1.0 / f < duration => duration - 1.0 / f,
            Some(f) => bail!(
                "--frequency {f}: the analysed period 1/f must be shorter than the stroke record ({duration} s)"
            ),
            None => 0.0,
        };
        Ok(RigSettings {
            excitation: Excitation::Table(table),
            duration,
            sample_dt: 1.0 / rate,
            window_start,
            solver: Default::default(),
        })
    } else {
        let (Some(a), Some(f)) = (args.amplitude, args.frequency) else {
            bail!("give --amplitude and --frequency, or --stroke FILE.csv");
        };
        if args.cycles == 0 {
            bail!("--cycles 0: at least one cycle is needed");
        }
        let mut s = RigSettings::sine(a, f, args.cycles);
        let per_cycle = args.samples.unwrap_or(DEFAULT_SAMPLES_PER_CYCLE as u32);
        if per_cycle < 8 {
            bail!("--samples {per_cycle}: at least 8 samples per cycle are needed");
        }
        s.sample_dt = 1.0 / (f * f64::from(per_cycle));
        Ok(s)
    }
}

fn report(
    args: &RigArgs,
    settings: &RigSettings,
    model: &TwinTube,
    s: &RigSummary,
    timing: &Timing,
) -> RigReport {
    let (excitation, amplitude, frequency) = match &settings.excitation {
        Excitation::Sine {
            amplitude,
            frequency,
        } => ("sine", Some(*amplitude), Some(*frequency)),
        Excitation::Table(_) => ("stroke-file", None, args.frequency),
    };
    RigReport {
        excitation: excitation.into(),
        amplitude_m: amplitude,
        frequency_hz: frequency,
        duration_s: settings.duration,
        window_start_s: s.window.0,
        window_end_s: s.window.1,
        force_max_n: s.force_max,
        force_min_n: s.force_min,
        x_at_force_max_m: s.at_force_max.0,
        v_at_force_max_m_s: s.at_force_max.1,
        x_at_force_min_m: s.at_force_min.0,
        v_at_force_min_m_s: s.at_force_min.1,
        p_a_max_pa: s.state_max[0],
        p_a_min_pa: s.state_min[0],
        p_b_max_pa: s.state_max[1],
        p_b_min_pa: s.state_min[1],
        p_c_max_pa: s.state_max[2],
        p_c_min_pa: s.state_min[2],
        energy_per_cycle_j: s.energy,
        oil_mass_drift: s.oil_mass_drift,
        warning: s.warning.clone(),
        orifice_law: model.law(),
        rtol: settings.solver.rtol,
        method: settings.solver.method.describe(),
        steps: s.stats.steps,
        rejected_steps: s.stats.rejected_steps,
        rhs_evals: s.stats.rhs_evals,
        jac_evals: s.stats.jac_evals,
        lu_factorizations: s.stats.lu_factorizations,
        repeat: args.repeat,
        solve_time_median_s: timing.solve.median,
        solve_time_min_s: timing.solve.min,
        solve_time_max_s: timing.solve.max,
        run_time_median_s: timing.run.median,
        run_time_min_s: timing.run.min,
        run_time_max_s: timing.run.max,
        solve_seconds_per_run: timing.mean_run,
        solve_seconds_median: timing.run.median,
        damper: model.params().clone(),
    }
}

fn print_summary(r: &RigReport, args: &RigArgs) {
    let defaults = damper::TwinTubeParams::paper();
    let changed = serde_json::to_value(&r.damper)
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
    let params = if changed.is_empty() {
        "the paper's Delphi parameters".to_string()
    } else {
        format!("the paper's parameters with {}", changed.join(", "))
    };
    match (r.amplitude_m, r.frequency_hz, &args.stroke) {
        (Some(a), Some(f), _) => println!(
            "twin-tube damper ({params}) on the rig: x = {} mm · sin(2π · {f} Hz · t), {} cycles",
            a * 1e3,
            args.cycles
        ),
        (_, _, Some(p)) => println!(
            "twin-tube damper ({params}) on the rig: measured stroke {}",
            p.display()
        ),
        _ => {}
    }
    let law = match r.orifice_law {
        OrificeLaw::Exact => "exact (square root, eqs. 2.5-2.6)".to_string(),
        OrificeLaw::Regularized { dp_t } => format!("regularized (dp_t = {dp_t} Pa)"),
    };
    println!("orifice law: {law}; rtol {:e}", r.rtol);
    println!(
        "analysis window t = {:.4} … {:.4} s:",
        r.window_start_s, r.window_end_s
    );
    println!(
        "  peak rebound force      {:+9.2} N   at x = {:+7.2} mm, v = {:+.3} m/s",
        r.force_max_n,
        r.x_at_force_max_m * 1e3,
        r.v_at_force_max_m_s
    );
    println!(
        "  peak compression force  {:+9.2} N   at x = {:+7.2} mm, v = {:+.3} m/s",
        r.force_min_n,
        r.x_at_force_min_m * 1e3,
        r.v_at_force_min_m_s
    );
    println!("  energy dissipated       {:9.3} J", r.energy_per_cycle_j);
    println!(
        "  pressures (absolute)    p_A {:.3} … {:.3} bar, p_B {:.3} … {:.3} bar, p_C {:.3} … {:.3} bar",
        r.p_a_min_pa / 1e5,
        r.p_a_max_pa / 1e5,
        r.p_b_min_pa / 1e5,
        r.p_b_max_pa / 1e5,
        r.p_c_min_pa / 1e5,
        r.p_c_max_pa / 1e5
    );
    if let Some(d) = r.oil_mass_drift {
        println!("  oil mass conserved to  {d:.1e} (relative)");
    }
    if let Some(w) = &r.warning {
        println!("  WARNING: {w}");
    }
    println!(
        "solver: {}: {} steps ({} rejected), {} rhs evaluations, {} Jacobians, {} LU",
        r.method, r.steps, r.rejected_steps, r.rhs_evals, r.jac_evals, r.lu_factorizations,
    );
    println!(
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
        println!("time series: {}", p.display());
    }
    if let Some(p) = &args.plot {
        println!("loops: {}", p.display());
    }
}

/// Column names of the rig's time series CSV.
pub fn series_header(model: &dyn Damper) -> Vec<String> {
    let mut h: Vec<String> = ["t_s", "x_m", "v_m_s", "force_n"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(model.state_names().iter().map(|s| s.to_string()));
    h.extend(model.diagnostic_names().iter().map(|s| s.to_string()));
    h
}

/// Writes the rig's time series (all samples) as CSV.
pub fn write_series_csv(
    path: &std::path::Path,
    model: &dyn Damper,
    samples: &[RigSample],
) -> Result<()> {
    let header = series_header(model);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let rows: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| {
            let mut r = vec![s.t, s.x, s.v, s.force];
            r.extend(&s.states);
            r.extend(&s.diagnostics);
            r
        })
        .collect();
    output::write_csv(path, &header, rows.iter().map(Vec::as_slice))
}

/// Force–displacement and force–velocity charts of labelled sample windows.
pub fn loop_charts(windows: &[(String, Vec<&RigSample>)]) -> Vec<Chart> {
    let fx = windows
        .iter()
        .map(|(label, w)| Series {
            label: label.clone(),
            points: w.iter().map(|s| (s.x * 1e3, s.force)).collect(),
        })
        .collect();
    let fv = windows
        .iter()
        .map(|(label, w)| Series {
            label: label.clone(),
            points: w.iter().map(|s| (s.v, s.force)).collect(),
        })
        .collect();
    vec![
        Chart {
            title: "Force–displacement".into(),
            x_label: "stroke x [mm] (+ extension)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: fx,
        },
        Chart {
            title: "Force–velocity".into(),
            x_label: "stroke velocity v [m/s] (+ rebound)".into(),
            y_label: "damper force F [N] (+ rebound)".into(),
            series: fv,
        },
    ]
}
