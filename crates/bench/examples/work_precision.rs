//! The work–precision benchmark of the solvers (`make bench`): for the rig (paper case, both
//! orifice laws) and the quarter car of `scenarios/iso_c_20ms.json`, every method of
//! `damper::ode::Method::ALL` and the SUNDIALS CVODE peer (`benches/cvode/`, when its
//! binary is built) are run over a sweep of relative tolerances; each solve is timed several
//! times (median, min, max) and its error measured against a tight reference. Writes the
//! log–log diagrams (solve time against error), the data as CSV, and `docs/performance.md`
//! with the speed ratios at matched error and the verdict on each target.
//!
//! ```text
//! make bench                      # builds the peer and the road file, then runs this
//! cargo run --release -p qcar-bench --example work_precision -- [--bin B] [--road R]
//!     [--cvode-skipped REASON] [--repeat N] [--qcar-repeat N] [--docs DIR] [--system FILE]
//!     [--defaults FILE] [--profile FILE]
//! ```
//!
//! Error of a run: the largest relative error of the problem's metrics against the reference
//! (rig: peak rebound force, peak compression force, energy per cycle over the last cycle;
//! quarter car: peak tyre force, Wk-weighted RMS body acceleration). Reference: our BDF at
//! rtol 1e-10; its own error is estimated by the difference to rtol 5e-11 (halving).
//!
//! What is timed (wall clock, `Instant` / `CLOCK_MONOTONIC`): rig, the integration with the
//! force and velocity computed at every output into a preallocated array, on both sides; quarter
//! car, `vehicle::simulate` with a sink storing two values per sample, against the peer's
//! solve computing its output rows. The real-time factor of the quarter car times
//! `qcar_core::session::run_scenario` (simulation and every metric, no MCAP).
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use damper::OrificeLaw;
use damper::ode::Method;
use qcar_plot::{Chart, Series, write_loglog};

use qcar_bench::*;

/// Tolerances of the sweep.
const RTOLS: [f64; 9] = [3e-2, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
/// Reference tolerance and its check (halved).
const REF_RTOL: f64 = 1e-10;
const REF_CHECK_RTOL: f64 = 5e-11;
/// Errors at which the solvers are compared.
const TARGET_ERRORS: [f64; 3] = [1e-3, 1e-4, 1e-5];
/// Speed targets of the issue.
const RIG_REGULARIZED_RATIO: f64 = 5.0;
const RIG_EXACT_RATIO: f64 = 1.0;
/// The rig as users run it (`qcar rig`'s whole run against CVODE with either Jacobian, at
/// errors 1e-3 and 1e-4): the performance issue's second round.
const RIG_USER_REGULARIZED_RATIO: f64 = 5.0;
const RIG_USER_EXACT_RATIO: f64 = 2.0;
const RIG_USER_ERRORS: [f64; 2] = [1e-3, 1e-4];
const QCAR_REAL_TIME: f64 = 5000.0;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let num = |name: &str, default: usize| {
        opt(name)
            .and_then(|v| v.parse::<usize>().ok())
            .unwrap_or(default)
            .max(1)
    };
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let bin = PathBuf::from(opt("--bin").unwrap_or_else(|| format!("{target}/cvode/cvode_peer")));
    let road = PathBuf::from(opt("--road").unwrap_or_else(|| format!("{target}/cvode/road.bin")));
    // a section file: the flag's path, else the first of target/bench/NAME that exists
    let section = |flag: &str, name: &str| {
        opt(flag).map(PathBuf::from).or_else(|| {
            [
                format!("{target}/bench/{name}"),
                format!("target/bench/{name}"),
            ]
            .into_iter()
            .map(PathBuf::from)
            .find(|p| p.exists())
        })
    };
    let system = section("--system", "system.md");
    let defaults = section("--defaults", "defaults.md");
    let profile = section("--profile", "profile.md");
    let cfg = Config {
        rig_repeat: num("--repeat", 21),
        qcar_repeat: num("--qcar-repeat", 5),
        docs: PathBuf::from(opt("--docs").unwrap_or_else(|| "docs".into())),
        system,
        defaults,
        profile,
    };
    let peer = if let Some(reason) = opt("--cvode-skipped") {
        Err(reason)
    } else if !bin.exists() {
        Err(format!(
            "no peer binary at {} (build it with benches/cvode/build.sh)",
            bin.display()
        ))
    } else if !road.exists() {
        Err(format!(
            "no road file at {} (export it with the export_road example)",
            road.display()
        ))
    } else {
        Ok(Peer { bin, road })
    };
    if let Err(reason) = &peer {
        eprintln!("CVODE benchmark skipped: {reason}");
    }
    if let Err(e) = run(&cfg, peer) {
        eprintln!("work_precision: {e}");
        std::process::exit(1);
    }
}

struct Config {
    rig_repeat: usize,
    qcar_repeat: usize,
    docs: PathBuf,
    system: Option<PathBuf>,
    /// The default settings' accuracy section (`default_accuracy`, `target/bench/defaults.md`).
    defaults: Option<PathBuf>,
    /// The profiles of the user-facing runs (`benches/profile.sh`, `target/bench/profile.md`).
    profile: Option<PathBuf>,
}

// ----------------------------------------------------------------------------------------
// Problems and solvers
// ----------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy)]
enum Problem {
    Rig(OrificeLaw),
    Qcar(OrificeLaw),
}

impl Problem {
    fn title(self) -> String {
        match self {
            Problem::Rig(law) => format!(
                "Rig, paper case (a = 5 cm, f = 2 Hz, 4 cycles), {}",
                law_title(law)
            ),
            Problem::Qcar(law) => format!(
                "Quarter car, ISO 8608 class C at 20 m/s, 10 s, {}",
                law_title(law)
            ),
        }
    }

    /// Title of the figure (fits its width).
    fn short_title(self) -> String {
        let law = match self.law() {
            OrificeLaw::Exact => "exact law".to_string(),
            OrificeLaw::Regularized { dp_t } => format!("regularised law ({dp_t} Pa)"),
        };
        match self {
            Problem::Rig(_) => format!("Rig, 5 cm, 2 Hz, 4 cycles: {law}"),
            Problem::Qcar(_) => format!("Quarter car, ISO C, 20 m/s, 10 s: {law}"),
        }
    }

    fn slug(self) -> &'static str {
        match self {
            Problem::Rig(OrificeLaw::Exact) => "rig_exact",
            Problem::Rig(_) => "rig_regularized",
            Problem::Qcar(OrificeLaw::Exact) => "qcar_exact",
            Problem::Qcar(_) => "qcar_regularized",
        }
    }

    fn metric_names(self) -> &'static [&'static str] {
        match self {
            Problem::Rig(_) => &[
                "peak rebound force",
                "peak compression force",
                "energy per cycle",
            ],
            Problem::Qcar(_) => &["peak tyre force", "Wk RMS body acceleration"],
        }
    }

    /// The peer's name of the problem.
    fn problem_name(self) -> &'static str {
        match self {
            Problem::Rig(_) => "rig",
            Problem::Qcar(_) => "qcar",
        }
    }

    fn law(self) -> OrificeLaw {
        match self {
            Problem::Rig(l) | Problem::Qcar(l) => l,
        }
    }
}

fn law_title(law: OrificeLaw) -> String {
    match law {
        OrificeLaw::Exact => "exact orifice law".into(),
        OrificeLaw::Regularized { dp_t } => format!("regularised orifice law (Δp_t = {dp_t} Pa)"),
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Solver {
    Ours(Method),
    /// `rig::run` as `qcar rig` runs it (`run_time_median_s`): the integration, the samples'
    /// forces and the summary; the rig problems only.
    WholeRun(Method),
    Cvode,
    /// CVODE with its own difference-quotient Jacobian (`--fd-jac`), as a user writes it
    /// first; the rig problems only.
    CvodeFd,
    /// CVODE with one absolute tolerance for the three pressures,
    /// `CVodeSStolerances(rtol, CVODE_SCALAR_ATOL_PA)` (`--atol`), analytic or its own
    /// difference-quotient Jacobian: the set-ups of "CVODE at its best" (issue 29); the rig
    /// problems only.
    CvodeScalar {
        fd_jac: bool,
    },
}

/// The scalar absolute tolerance of [`Solver::CvodeScalar`] [Pa].
const CVODE_SCALAR_ATOL_PA: f64 = 1.0;
/// The ratios issue 29 asks of the whole `qcar rig` run against CVODE at its fastest set-up,
/// at errors [`RIG_USER_ERRORS`]: regularised and exact law [–].
const RIG_BEST_REGULARIZED_RATIO: f64 = 5.0;
const RIG_BEST_EXACT_RATIO: f64 = 3.0;

impl Solver {
    /// Legend label: the method's description up to its parenthesis.
    fn label(self, sundials: &str) -> String {
        match self {
            Solver::Ours(m) => {
                let d = m.describe();
                d.split(" (").next().unwrap_or(d).to_string()
            }
            Solver::WholeRun(m) => {
                let d = m.describe();
                format!(
                    "{}, whole `qcar rig` run",
                    d.split(" (").next().unwrap_or(d)
                )
            }
            Solver::Cvode => format!("CVODE {sundials} BDF (dense, C)"),
            Solver::CvodeFd => format!("CVODE {sundials} BDF (dense, C), FD Jacobian"),
            Solver::CvodeScalar { fd_jac } => format!(
                "CVODE {sundials} BDF (dense, C), atol {CVODE_SCALAR_ATOL_PA} Pa{}",
                if fd_jac { ", FD Jacobian" } else { "" }
            ),
        }
    }
}

/// The metric values of a run, in the order of `Problem::metric_names`.
fn metric_values(
    p: Problem,
    sc: &qcar_core::scenario::Scenario,
    method: Method,
    rtol: f64,
) -> Result<(Vec<f64>, damper::ode::SolverStats), String> {
    match p {
        Problem::Rig(law) => {
            let (m, _, st) = rust_rig(law, method, rtol)?;
            Ok((vec![m.force_max, m.force_min, m.energy], st))
        }
        Problem::Qcar(law) => {
            let (m, _, st) = rust_qcar(sc, law, method, rtol)?;
            Ok((vec![m.tyre_force_max, m.accel_wk_rms], st))
        }
    }
}

fn time_once(
    p: Problem,
    sc: &qcar_core::scenario::Scenario,
    method: Method,
    rtol: f64,
) -> Result<f64, String> {
    match p {
        Problem::Rig(law) => time_rust_rig(law, method, rtol),
        Problem::Qcar(law) => time_rust_qcar(sc, law, method, rtol),
    }
}

/// Timing statistics [s].
#[derive(Debug, Clone, Copy)]
struct Timing {
    median: f64,
    min: f64,
    max: f64,
    n: usize,
}

impl Timing {
    fn of(times: &[f64]) -> Self {
        Timing {
            median: median(times.to_vec()),
            min: times.iter().copied().fold(f64::INFINITY, f64::min),
            max: times.iter().copied().fold(0.0, f64::max),
            n: times.len(),
        }
    }
}

/// One point of a work–precision line.
#[derive(Debug, Clone)]
struct Point {
    rtol: f64,
    steps: u64,
    rhs_evals: u64,
    /// Relative error of each metric.
    errors: Vec<f64>,
    /// Largest of `errors`.
    error: f64,
    time: Timing,
}

/// A solver's line on one problem.
struct Line {
    solver: Solver,
    label: String,
    points: Vec<Point>,
    /// Why the sweep stopped early or a point failed.
    notes: Vec<String>,
}

struct ProblemResult {
    problem: Problem,
    reference: Vec<f64>,
    /// Relative difference of the reference to its halved-tolerance check, per metric.
    reference_error: Vec<f64>,
    lines: Vec<Line>,
}

/// Repeats and the per-point time budget of a problem.
fn budget(p: Problem, cfg: &Config) -> (usize, f64, f64) {
    match p {
        // (repeats, seconds of timing per point, slowest single solve before the sweep stops)
        Problem::Rig(_) => (cfg.rig_repeat, 1.5, 1.0),
        Problem::Qcar(_) => (cfg.qcar_repeat, 6.0, 3.0),
    }
}

fn rel_errors(values: &[f64], reference: &[f64]) -> Vec<f64> {
    values
        .iter()
        .zip(reference)
        .map(|(a, b)| rel(*a, *b))
        .collect()
}

fn run_problem(
    p: Problem,
    sc: &qcar_core::scenario::Scenario,
    cfg: &Config,
    peer: Result<&Peer, &str>,
    sundials: &str,
) -> Result<ProblemResult, String> {
    eprintln!("== {}", p.title());
    let (reference, _) = metric_values(p, sc, Method::Bdf, REF_RTOL)?;
    let (check, _) = metric_values(p, sc, Method::Bdf, REF_CHECK_RTOL)?;
    let reference_error = rel_errors(&reference, &check);
    let (repeat, point_budget, cap) = budget(p, cfg);
    let mut solvers: Vec<Solver> = Method::ALL.iter().map(|&m| Solver::Ours(m)).collect();
    if matches!(p, Problem::Rig(_)) {
        solvers.push(Solver::WholeRun(Method::default()));
    }
    if peer.is_ok() {
        solvers.push(Solver::Cvode);
        if matches!(p, Problem::Rig(_)) {
            solvers.push(Solver::CvodeFd);
            solvers.push(Solver::CvodeScalar { fd_jac: false });
            solvers.push(Solver::CvodeScalar { fd_jac: true });
        }
    }
    // 1. one untimed run per point: metrics, counts, a first time (it also warms the caches)
    let mut lines = Vec::new();
    let mut plan = Vec::new(); // (line, point, repeats)
    for solver in solvers {
        let mut line = Line {
            solver,
            label: solver.label(sundials),
            points: Vec::new(),
            notes: Vec::new(),
        };
        for rtol in RTOLS {
            let start = Instant::now();
            let point = match solver {
                Solver::Ours(method) | Solver::WholeRun(method) => {
                    metric_values(p, sc, method, rtol).map(|(values, st)| {
                        let errors = rel_errors(&values, &reference);
                        let first = start.elapsed().as_secs_f64();
                        (st.steps, st.rhs_evals, errors, first)
                    })
                }
                Solver::Cvode | Solver::CvodeFd | Solver::CvodeScalar { .. } => {
                    cvode_point(peer.expect("a peer"), p, sc, rtol, solver, &reference)
                        .map(|(steps, rhs, errors, times)| (steps, rhs, errors, times[0]))
                }
            };
            match point {
                Ok((steps, rhs_evals, errors, first)) => {
                    let n =
                        ((point_budget / first.max(1e-9)) as usize).clamp(3.min(repeat), repeat);
                    plan.push((lines.len(), line.points.len(), n));
                    line.points.push(Point {
                        rtol,
                        steps,
                        rhs_evals,
                        error: errors.iter().copied().fold(0.0, f64::max),
                        errors,
                        time: Timing::of(&[first]),
                    });
                    if first > cap {
                        line.notes.push(format!(
                            "sweep stopped after rtol {rtol:.0e}: one solve took more than {cap} s"
                        ));
                        break;
                    }
                }
                Err(e) => {
                    eprintln!("  {} rtol {rtol:.0e}: failed: {e}", line.label);
                    line.notes.push(format!("rtol {rtol:.0e} failed: {e}"));
                    break;
                }
            }
        }
        lines.push(line);
    }
    // 2. the timed solves in rounds over every point, so that a change of the machine's load
    // during the run hits every solver alike
    let mut times: Vec<Vec<Vec<f64>>> = lines
        .iter()
        .map(|l| vec![Vec::new(); l.points.len()])
        .collect();
    let rounds = plan.iter().map(|x| x.2).max().unwrap_or(0);
    for round in 0..rounds {
        for &(li, pi, n) in &plan {
            if round >= n {
                continue;
            }
            let rtol = lines[li].points[pi].rtol;
            let t = match lines[li].solver {
                Solver::Ours(method) => time_once(p, sc, method, rtol)?,
                Solver::WholeRun(method) => time_rust_rig_run(p.law(), method, rtol)?,
                solver @ (Solver::Cvode | Solver::CvodeFd | Solver::CvodeScalar { .. }) => peer
                    .expect("a peer")
                    .time(p.problem_name(), &cvode_args(p, sc, rtol, solver))?,
            };
            times[li][pi].push(t);
        }
    }
    for (line, times) in lines.iter_mut().zip(times) {
        for (pt, t) in line.points.iter_mut().zip(times) {
            pt.time = Timing::of(&t);
            eprintln!(
                "  {:<40} rtol {:.0e}: err {:.2e}, {:.3} ms (min {:.3}, max {:.3}, n {})",
                line.label,
                pt.rtol,
                pt.error,
                pt.time.median * 1e3,
                pt.time.min * 1e3,
                pt.time.max * 1e3,
                pt.time.n
            );
        }
    }
    Ok(ProblemResult {
        problem: p,
        reference,
        reference_error,
        lines,
    })
}

/// The peer's arguments; on the quarter car the same step limit as `vehicle::simulate`
/// (`QuarterCar::max_step`: half the passing time of the road's shortest feature), imposed
/// with `CVodeSetMaxStep`, and CVODE's own interpolation for the samples.
fn cvode_args(
    p: Problem,
    sc: &qcar_core::scenario::Scenario,
    rtol: f64,
    solver: Solver,
) -> Vec<String> {
    let mut args = [law_arg(p.law()), vec!["--rtol".into(), rtol.to_string()]].concat();
    if matches!(
        solver,
        Solver::CvodeFd | Solver::CvodeScalar { fd_jac: true }
    ) {
        args.push("--fd-jac".into());
    }
    if let Solver::CvodeScalar { .. } = solver {
        args.extend(["--atol".into(), CVODE_SCALAR_ATOL_PA.to_string()]);
    }
    if let (Problem::Qcar(_), Some(h)) = (p, sc.input.step_limit(sc.solver.max_step)) {
        args.extend(["--max-step-mode".into(), "limit".into()]);
        args.extend(["--max-step".into(), format!("{h:e}")]);
    }
    args
}

/// One run of the peer with its samples: steps, rhs evaluations, errors, solve times.
fn cvode_point(
    peer: &Peer,
    p: Problem,
    sc: &qcar_core::scenario::Scenario,
    rtol: f64,
    solver: Solver,
    reference: &[f64],
) -> Result<(u64, u64, Vec<f64>, Vec<f64>), String> {
    let args = [
        cvode_args(p, sc, rtol, solver),
        vec!["--repeat".into(), "1".into()],
    ]
    .concat();
    let run = peer.run(p.problem_name(), &args)?;
    let values = match p {
        Problem::Rig(_) => {
            let m = peer_rig_metrics(&run, &rig_settings(rtol))?;
            vec![m.force_max, m.force_min, m.energy]
        }
        Problem::Qcar(_) => {
            let (m, _) = peer_qcar_metrics(&run, sc)?;
            vec![m.tyre_force_max, m.accel_wk_rms]
        }
    };
    let times = solve_times(&run.json)?;
    Ok((
        run.stat("steps"),
        run.stat("rhs_evals"),
        rel_errors(&values, reference),
        times,
    ))
}

// ----------------------------------------------------------------------------------------
// Matched error
// ----------------------------------------------------------------------------------------

/// The time a solver needs to reach `target` error, interpolated on its log–log line
/// between the last point above and the first point at or below the target (in sweep
/// order). `Bound::Upper`: already the loosest tolerance is that accurate, the time is an
/// upper bound; `None`: the target was never reached.
#[derive(Debug, Clone, Copy, PartialEq)]
enum AtError {
    Interpolated(f64),
    Upper(f64),
}

impl AtError {
    fn seconds(self) -> f64 {
        match self {
            AtError::Interpolated(t) | AtError::Upper(t) => t,
        }
    }
}

fn time_at_error(points: &[Point], target: f64) -> Option<AtError> {
    let i = points.iter().position(|p| p.error <= target)?;
    if i == 0 {
        return Some(AtError::Upper(points[0].time.median));
    }
    let (a, b) = (&points[i - 1], &points[i]);
    let (la, lb) = (a.error.max(1e-300).log10(), b.error.max(1e-300).log10());
    let (ta, tb) = (a.time.median.log10(), b.time.median.log10());
    let w = if la == lb {
        1.0
    } else {
        (la - target.log10()) / (la - lb)
    };
    Some(AtError::Interpolated(10f64.powf(ta + w * (tb - ta))))
}

/// `cvode / ours` at matched error, with the qualifier the bounds imply.
fn ratio(cvode: Option<AtError>, ours: Option<AtError>) -> Option<(f64, &'static str)> {
    let (c, o) = (cvode?, ours?);
    let r = c.seconds() / o.seconds();
    let q = match (c, o) {
        (AtError::Interpolated(_), AtError::Interpolated(_)) => "",
        (AtError::Interpolated(_), AtError::Upper(_)) => "≥ ",
        (AtError::Upper(_), AtError::Interpolated(_)) => "≤ ",
        (AtError::Upper(_), AtError::Upper(_)) => "~ ",
    };
    Some((r, q))
}

fn fmt_at(a: Option<AtError>) -> String {
    match a {
        Some(AtError::Interpolated(t)) => format!("{:.3}", t * 1e3),
        Some(AtError::Upper(t)) => format!("≤ {:.3}", t * 1e3),
        None => "not reached".into(),
    }
}

// ----------------------------------------------------------------------------------------
// The quarter car's real-time factor
// ----------------------------------------------------------------------------------------

struct RealTime {
    label: String,
    /// The tolerance of the runs.
    rtol: f64,
    /// The largest metric error at this tolerance in the work–precision sweep (if swept).
    error: Option<f64>,
    wall: Timing,
    steps: u64,
}

/// The run of `rows` with the smallest median wall time.
fn fastest_run<'a>(rows: impl Iterator<Item = &'a RealTime>) -> Option<&'a RealTime> {
    rows.min_by(|a, b| a.wall.median.total_cmp(&b.wall.median))
}

/// The work–precision line of `method` on the quarter car.
fn sweep_line(qcar: Option<&ProblemResult>, method: Method) -> Option<&Line> {
    qcar?
        .lines
        .iter()
        .find(|l| matches!(l.solver, Solver::Ours(m) if m == method))
}

/// The loosest swept tolerance at which `method` reaches `error` on the quarter car, with
/// the error reached there.
fn matched_rtol(qcar: Option<&ProblemResult>, method: Method, error: f64) -> Option<(f64, f64)> {
    sweep_line(qcar, method)?
        .points
        .iter()
        .filter(|pt| pt.error <= error)
        .max_by(|a, b| a.rtol.total_cmp(&b.rtol))
        .map(|pt| (pt.rtol, pt.error))
}

/// The error of `method` at `rtol` in the quarter car's sweep, if that point was run.
fn swept_error(qcar: Option<&ProblemResult>, method: Method, rtol: f64) -> Option<f64> {
    sweep_line(qcar, method)?
        .points
        .iter()
        .find(|pt| (pt.rtol / rtol - 1.0).abs() < 1e-9)
        .map(|pt| pt.error)
}

/// Wall time of `run_scenario` (simulation and every metric, no MCAP) with `method` at
/// `rtol`: one untimed run, then at least 3 timed ones (more up to `repeat` within 10 s).
fn time_run_scenario(method: Method, rtol: f64, repeat: usize) -> Result<(Timing, u64), String> {
    let mut s = qcar_core::scenario::load(&qcar_core::Env::default(), Path::new(SCENARIO))
        .map_err(|e| format!("{e:#}"))?;
    s.solver.method = method;
    s.solver.rtol = rtol;
    let first = qcar_core::session::run_scenario(&s, &mut ()).map_err(|e| format!("{e:#}"))?;
    let mut times = Vec::new();
    for _ in 0..repeat.max(3) {
        let start = Instant::now();
        let m = qcar_core::session::run_scenario(&s, &mut ()).map_err(|e| format!("{e:#}"))?;
        times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(m);
        if times.len() >= 3 && times.iter().sum::<f64>() > 10.0 {
            break;
        }
    }
    Ok((Timing::of(&times), first.outcome.steps))
}

/// The real-time factor of every method at the scenario's tolerance and, for each, at the
/// loosest swept tolerance that reaches the first target error (0.1 %) on the quarter car.
fn real_time(
    sc: &qcar_core::scenario::Scenario,
    qcar: Option<&ProblemResult>,
    repeat: usize,
) -> Result<Vec<RealTime>, String> {
    let mut out = Vec::new();
    for method in Method::ALL {
        let mut runs = vec![(sc.solver.rtol, swept_error(qcar, method, sc.solver.rtol))];
        if let Some((rtol, error)) = matched_rtol(qcar, method, TARGET_ERRORS[0])
            && (rtol / sc.solver.rtol - 1.0).abs() > 1e-9
        {
            runs.push((rtol, Some(error)));
        }
        for (rtol, error) in runs {
            let (wall, steps) = time_run_scenario(method, rtol, repeat)?;
            let label = Solver::Ours(method).label("");
            eprintln!(
                "  real time, {label}, rtol {rtol:.0e}: {:.2} ms median, {:.0}× real time",
                wall.median * 1e3,
                sc.duration_s / wall.median
            );
            out.push(RealTime {
                label,
                rtol,
                error,
                wall,
                steps,
            });
        }
    }
    Ok(out)
}

/// What bounds the quarter car's real-time factor: the step limit's floor on the step
/// count, the same car with a linear damper (what the car, the road, the samples and the
/// metrics cost without the twin-tube), and the twin-tube's cost per attempted step.
struct Limit {
    /// The step limit [s] (`QuarterCar::max_step`).
    max_step: f64,
    /// The fewest steps that limit allows over the run, `⌈duration / max_step⌉`.
    floor_steps: f64,
    /// The default method at the scenario's rtol: accepted and rejected steps, wall [s].
    twin: (u64, u64, Timing),
    /// The same with a linear damper (1500 N s/m) at rtol 1e-2.
    linear: (u64, u64, Timing),
}

/// `run_scenario` on `s`: accepted and rejected steps and the wall time of at least 3 runs.
fn counted_runs(
    s: &qcar_core::scenario::Scenario,
    repeat: usize,
) -> Result<(u64, u64, Timing), String> {
    // one untimed run first, as in `time_run_scenario`
    qcar_core::session::run_scenario(s, &mut ()).map_err(|e| format!("{e:#}"))?;
    let mut times = Vec::new();
    let mut counts = StepCounts::default();
    for _ in 0..repeat.max(3) {
        counts = StepCounts::default();
        let start = Instant::now();
        let m = qcar_core::session::run_scenario(s, &mut counts).map_err(|e| format!("{e:#}"))?;
        times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(m);
    }
    Ok((counts.steps, counts.rejected, Timing::of(&times)))
}

fn real_time_limit(sc: &qcar_core::scenario::Scenario, repeat: usize) -> Result<Limit, String> {
    let load = || {
        qcar_core::scenario::load(&qcar_core::Env::default(), Path::new(SCENARIO))
            .map_err(|e| format!("{e:#}"))
    };
    // the limit the run itself applies (`QuarterCar::max_step`)
    let max_step = sc
        .input
        .step_limit(sc.solver.max_step)
        .ok_or("the scenario's run has no step limit")?;
    let twin = counted_runs(&load()?, repeat)?;
    let mut lin = load()?;
    lin.damper = Box::new(damper::Linear::new(1500.0).map_err(|e| e.to_string())?);
    lin.solver.rtol = 1e-2;
    let linear = counted_runs(&lin, repeat)?;
    Ok(Limit {
        max_step,
        floor_steps: (sc.duration_s / max_step).ceil(),
        twin,
        linear,
    })
}

// ----------------------------------------------------------------------------------------
// The run and the report
// ----------------------------------------------------------------------------------------

fn shell(cmd: &str, args: &[&str]) -> Option<String> {
    let out = std::process::Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn cpu_model() -> (String, usize) {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let cores = info.lines().filter(|l| l.starts_with("processor")).count();
    (model, cores)
}

/// The version of a locked dependency, from `Cargo.lock`.
fn locked_version(name: &str) -> String {
    let lock = std::fs::read_to_string("Cargo.lock").unwrap_or_default();
    let needle = format!("name = \"{name}\"\n");
    lock.find(&needle)
        .and_then(|i| lock[i + needle.len()..].lines().next())
        .and_then(|l| l.strip_prefix("version = \""))
        .map(|v| v.trim_end_matches('"').to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn run(cfg: &Config, peer: Result<Peer, String>) -> Result<(), String> {
    let load_start = load_average();
    let date = shell("date", &["-u", "+%Y-%m-%d %H:%M UTC"]).unwrap_or_else(|| "unknown".into());
    let started = Instant::now();
    let sc = scenario()?;
    // the peer's version, from one cheap run
    let sundials = match &peer {
        Ok(p) => p.run("rig", &["--rtol".into(), "1e-3".into()])?.json["sundials_version"]
            .as_str()
            .unwrap_or("unknown")
            .to_string(),
        Err(_) => String::new(),
    };
    let peer_ref = peer.as_ref().map_err(String::as_str);
    let problems = [
        Problem::Rig(OrificeLaw::default()),
        Problem::Rig(OrificeLaw::Exact),
        Problem::Qcar(OrificeLaw::default()),
    ];
    let mut results = Vec::new();
    for p in problems {
        results.push(run_problem(p, &sc, cfg, peer_ref, &sundials)?);
    }
    eprintln!("== quarter car real-time factor (run_scenario, metrics, no MCAP)");
    let qcar = results
        .iter()
        .find(|r| matches!(r.problem, Problem::Qcar(_)));
    let rt = real_time(&sc, qcar, cfg.qcar_repeat)?;
    let limit = real_time_limit(&sc, cfg.qcar_repeat)?;
    let load_end = load_average();
    let elapsed = started.elapsed().as_secs_f64();

    let fig_dir = cfg.docs.join("perf");
    std::fs::create_dir_all(&fig_dir).map_err(|e| format!("{}: {e}", fig_dir.display()))?;
    for r in &results {
        write_figure(r, &fig_dir.join(format!("{}.svg", r.problem.slug())))?;
    }
    write_csv(&results, &fig_dir.join("work_precision.csv"))?;

    let (model, cores) = cpu_model();
    let rustc = shell("rustc", &["--version"]).unwrap_or_else(|| "unknown".into());
    let commit =
        shell("git", &["describe", "--always", "--dirty"]).unwrap_or_else(|| "unknown".into());
    let env = Env {
        date,
        model,
        cores,
        load_start,
        load_end,
        rustc,
        diffsol: locked_version("diffsol"),
        sundials: match &peer {
            Ok(_) => Ok(sundials),
            Err(reason) => Err(reason.clone()),
        },
        commit,
        elapsed,
    };
    let md = report(cfg, &env, &sc, &results, &rt, &limit)?;
    let path = cfg.docs.join("performance.md");
    std::fs::write(&path, md).map_err(|e| format!("{}: {e}", path.display()))?;
    eprintln!(
        "wrote {} and {}/*.svg in {elapsed:.0} s",
        path.display(),
        fig_dir.display()
    );
    Ok(())
}

struct Env {
    date: String,
    model: String,
    cores: usize,
    load_start: String,
    load_end: String,
    rustc: String,
    diffsol: String,
    sundials: Result<String, String>,
    commit: String,
    elapsed: f64,
}

fn write_figure(r: &ProblemResult, path: &Path) -> Result<(), String> {
    let series = r
        .lines
        .iter()
        .filter(|l| !l.points.is_empty())
        .map(|l| Series {
            label: l.label.clone(),
            // an error of exactly 0 cannot be drawn on a log axis: floor it at 1e-14
            points: l
                .points
                .iter()
                .map(|p| (p.error.max(1e-14), p.time.median * 1e3))
                .collect(),
            markers: false,
            color: None,
        })
        .collect();
    let chart = Chart {
        title: r.problem.short_title(),
        x_label: "error reached: largest relative error of the metrics [–]".into(),
        y_label: "solve time, median [ms]".into(),
        series,
    };
    write_loglog(
        &qcar_core::formats::files::Files::new(),
        path,
        &[chart],
        (900, 620),
        &TARGET_ERRORS,
    )
    .map_err(|e| e.to_string())
}

fn write_csv(results: &[ProblemResult], path: &Path) -> Result<(), String> {
    let mut s = String::from(
        "problem,solver,rtol,steps,rhs_evals,error,error_1,error_2,error_3,time_median_s,time_min_s,time_max_s,repeats\n",
    );
    for r in results {
        for l in &r.lines {
            for p in &l.points {
                let e = |k: usize| {
                    p.errors
                        .get(k)
                        .map(|v| format!("{v:e}"))
                        .unwrap_or_default()
                };
                let _ = writeln!(
                    s,
                    "{},{},{:e},{},{},{:e},{},{},{},{:e},{:e},{:e},{}",
                    r.problem.slug(),
                    l.label,
                    p.rtol,
                    p.steps,
                    p.rhs_evals,
                    p.error,
                    e(0),
                    e(1),
                    e(2),
                    p.time.median,
                    p.time.min,
                    p.time.max,
                    p.time.n
                );
            }
        }
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

/// The fastest of our methods at `target` error on `r`: (label, time).
fn best_ours(r: &ProblemResult, target: f64) -> Option<(String, AtError)> {
    r.lines
        .iter()
        .filter(|l| matches!(l.solver, Solver::Ours(_)))
        .filter_map(|l| time_at_error(&l.points, target).map(|a| (l.label.clone(), a)))
        .min_by(|a, b| a.1.seconds().total_cmp(&b.1.seconds()))
}

fn line_of(r: &ProblemResult, solver: Solver) -> Option<&Line> {
    r.lines.iter().find(|l| l.solver == solver)
}

/// Verdict of a "ours ≥ ratio × CVODE at matched error" target on `r`.
fn ratio_verdict(r: &ProblemResult, need: f64, what: &str) -> String {
    let target = TARGET_ERRORS[0];
    let Some(cv) = line_of(r, Solver::Cvode) else {
        return format!("- **{what}: not measured** (CVODE skipped).");
    };
    let cvt = time_at_error(&cv.points, target);
    let Some((label, ours)) = best_ours(r, target) else {
        return format!("- **{what}: not met**: none of our methods reached error {target:.0e}.");
    };
    let Some((x, q)) = ratio(cvt, Some(ours)) else {
        return format!("- **{what}: not measured**: CVODE did not reach error {target:.0e}.");
    };
    let default = line_of(r, Solver::Ours(Method::default()))
        .and_then(|l| ratio(cvt, time_at_error(&l.points, target)))
        .map(|(x, q)| {
            format!(
                "; the default {}: {q}{x:.2}×",
                Solver::Ours(Method::default()).label("")
            )
        })
        .unwrap_or_default();
    let second = TARGET_ERRORS[1];
    let at2 = best_ours(r, second)
        .and_then(|(l2, o2)| {
            ratio(time_at_error(&cv.points, second), Some(o2))
                .map(|(x2, q2)| format!("; at error {second:.0e}: {l2} {q2}{x2:.2}×"))
        })
        .unwrap_or_default();
    let met = match q {
        "" | "≥ " if x >= need => "met",
        "≤ " | "~ " if x >= need => {
            "not shown (both solvers are that accurate at their loosest rtol)"
        }
        _ => "not met",
    };
    format!(
        "- **{what} (≥ {need}× CVODE at matched error): {met}.** At error {target:.0e} the fastest of ours, {label}, takes {} ms against CVODE's {} ms: {q}{x:.2}×{default}{at2}.",
        fmt_at(Some(ours)),
        fmt_at(cvt),
    )
}

/// Verdict of the "the whole `qcar rig` run ≥ ratio × CVODE, with its analytic and its
/// finite-difference Jacobian, at errors 1e-3 and 1e-4" target on `r`.
fn user_rig_verdict(r: &ProblemResult, need: f64, what: &str) -> String {
    let Some(ours) = line_of(r, Solver::WholeRun(Method::default())) else {
        return format!("- **{what}: not measured** (no whole-run line).");
    };
    let mut parts = Vec::new();
    let mut met = true;
    for peer in [Solver::Cvode, Solver::CvodeFd] {
        let Some(cv) = line_of(r, peer) else {
            return format!("- **{what}: not measured** (CVODE skipped).");
        };
        for e in RIG_USER_ERRORS {
            let at = time_at_error(&ours.points, e);
            match ratio(time_at_error(&cv.points, e), at) {
                Some((x, q)) => {
                    met &= matches!(q, "" | "≥ ") && x >= need;
                    parts.push(format!(
                        "{} at {e:.0e}: {} ms against {} ms, {q}{x:.2}×",
                        if peer == Solver::Cvode {
                            "analytic Jacobian"
                        } else {
                            "FD Jacobian"
                        },
                        fmt_at(at),
                        fmt_at(time_at_error(&cv.points, e)),
                    ));
                }
                None => {
                    met = false;
                    parts.push(format!("{e:.0e}: not reached by both"));
                }
            }
        }
    }
    format!(
        "- **{what} ({}, ≥ {need}× CVODE with either Jacobian at errors 1e-3 and 1e-4): {}.** {}.",
        Solver::WholeRun(Method::default()).label(""),
        if met { "met" } else { "not met" },
        parts.join("; ")
    )
}

/// Verdict of issue 29's "the whole `qcar rig` run ≥ ratio × CVODE at its fastest set-up, at
/// errors 1e-3 and 1e-4" on `r`: at each error the fastest of the four CVODE set-ups (per-state
/// or scalar absolute tolerances, analytic or difference-quotient Jacobian), and how much
/// faster it is than the peer's own set-up.
fn best_cvode_verdict(r: &ProblemResult, need: f64, what: &str) -> String {
    let Some(ours) = line_of(r, Solver::WholeRun(Method::default())) else {
        return format!("- **{what}: not measured** (no whole-run line).");
    };
    let setups = [
        Solver::Cvode,
        Solver::CvodeFd,
        Solver::CvodeScalar { fd_jac: false },
        Solver::CvodeScalar { fd_jac: true },
    ];
    if setups.iter().any(|&s| line_of(r, s).is_none()) {
        return format!("- **{what}: not measured** (CVODE skipped).");
    }
    let mut parts = Vec::new();
    let mut bounds = Vec::new();
    let mut met = true;
    let integration = line_of(r, Solver::Ours(Method::default()));
    for e in RIG_USER_ERRORS {
        let at = time_at_error(&ours.points, e);
        // the fastest set-up that reaches e (an upper bound counts: it is at least as fast)
        let best = setups
            .iter()
            .filter_map(|&s| {
                let l = line_of(r, s)?;
                time_at_error(&l.points, e).map(|t| (l, t))
            })
            .min_by(|a, b| a.1.seconds().total_cmp(&b.1.seconds()));
        let own = line_of(r, Solver::Cvode).and_then(|l| time_at_error(&l.points, e));
        match (best, ratio(best.map(|b| b.1), at)) {
            (Some((l, t)), Some((x, q))) => {
                met &= matches!(q, "" | "≥ ") && x >= need;
                let gain = own
                    .map(|o| format!(", {:.2}× the peer's own set-up", o.seconds() / t.seconds()))
                    .unwrap_or_default();
                parts.push(format!(
                    "at {e:.0e} the fastest CVODE is {} ({} ms{gain}): ours {} ms, {q}{x:.2}×",
                    l.label,
                    fmt_at(Some(t)),
                    fmt_at(at),
                ));
                // what bounds a missed ratio: the integration alone (with each output's
                // force, as the peer computes it) against the budget the ratio allows
                if x < need
                    && let (Some(whole), Some(alone)) =
                        (at, integration.and_then(|i| time_at_error(&i.points, e)))
                {
                    // CVODE's time is exact or an upper bound: the budget is too ("≤")
                    let budget = t.seconds() / need;
                    let rest = whole.seconds() - alone.seconds();
                    bounds.push(format!(
                        "at {e:.0e} {need}× allows {}{:.3} ms; the integration alone with each \
                         output's force takes {} ms of the run's {} ms ({:.2}× the budget), \
                         {}",
                        if matches!(t, AtError::Upper(_)) {
                            "≤ "
                        } else {
                            ""
                        },
                        budget * 1e3,
                        fmt_at(Some(alone)),
                        fmt_at(Some(whole)),
                        alone.seconds() / budget,
                        if rest > 0.0 {
                            format!(
                                "each output's states and the summary (peaks, extremes, energy, \
                                 oil mass drift, validity check) the other {:.3} ms",
                                rest * 1e3
                            )
                        } else {
                            "the whole run no slower than the integration alone within the \
                             timings' noise"
                                .to_string()
                        },
                    ));
                }
            }
            _ => {
                met = false;
                parts.push(format!("{e:.0e}: not reached by both"));
            }
        }
    }
    let bound = if bounds.is_empty() {
        String::new()
    } else {
        format!(" What bounds it: {}.", bounds.join("; "))
    };
    format!(
        "- **{what} ({}, ≥ {need}× CVODE at its fastest set-up at errors 1e-3 and 1e-4; issue \
         29): {}.** {}.{bound}",
        Solver::WholeRun(Method::default()).label(""),
        if met { "met" } else { "not met" },
        parts.join("; ")
    )
}

fn report(
    cfg: &Config,
    env: &Env,
    sc: &qcar_core::scenario::Scenario,
    results: &[ProblemResult],
    rt: &[RealTime],
    limit: &Limit,
) -> Result<String, String> {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "# Performance: work–precision of the solvers\n");
    let _ = writeln!(
        w,
        "<!-- Generated by `make bench` (crates/bench/examples/work_precision.rs); do not edit: \
         rerun `make bench` to regenerate. -->\n"
    );
    let _ = writeln!(
        w,
        "**Generated** by `make bench` from a fresh run ({:.0} s); regenerate with `make bench` \
         (or `cargo run --release -p qcar-bench --example work_precision` after `benches/cvode/build.sh` \
         and the road export). Do not edit by hand.\n",
        env.elapsed
    );
    let _ = writeln!(w, "| | |\n|---|---|");
    let _ = writeln!(w, "| date | {} |", env.date);
    let _ = writeln!(
        w,
        "| machine | {}, {} logical cores (shared with other jobs) |",
        env.model, env.cores
    );
    let _ = writeln!(
        w,
        "| load average (1, 5, 15 min) | at start {}; at end {} |",
        env.load_start, env.load_end
    );
    let _ = writeln!(w, "| rustc | {} |", env.rustc);
    let _ = writeln!(w, "| diffsol | {} |", env.diffsol);
    match &env.sundials {
        Ok(v) => {
            let _ = writeln!(w, "| SUNDIALS | {v} (CVODE, `benches/cvode/`, gcc -O2) |");
        }
        Err(reason) => {
            let _ = writeln!(w, "| SUNDIALS | **CVODE skipped**: {reason} |");
        }
    }
    let _ = writeln!(w, "| commit | `{}` |", env.commit);
    let _ = writeln!(
        w,
        "| repeats per point | rig {}, quarter car {} (fewer, at least 3, for slow points), in \
         interleaved rounds over all points of a problem |\n",
        cfg.rig_repeat, cfg.qcar_repeat
    );
    let _ = writeln!(
        w,
        "Times are medians of the repeats with the spread (min–max) beside them; the machine \
         is shared and noisy, so read ratios, not single timings, and compare the load \
         averages above.\n"
    );

    // targets
    let _ = writeln!(w, "## Targets\n");
    let by = |slug: &str| results.iter().find(|r| r.problem.slug() == slug);
    if let Some(r) = by("rig_regularized") {
        let _ = writeln!(
            w,
            "{}",
            ratio_verdict(r, RIG_REGULARIZED_RATIO, "Rig, regularised law")
        );
    }
    if let Some(r) = by("rig_exact") {
        let _ = writeln!(w, "{}", ratio_verdict(r, RIG_EXACT_RATIO, "Rig, exact law"));
    }
    if let Some(r) = by("rig_regularized") {
        let _ = writeln!(
            w,
            "{}",
            user_rig_verdict(
                r,
                RIG_USER_REGULARIZED_RATIO,
                "Rig as users run it, regularised law"
            )
        );
    }
    if let Some(r) = by("rig_exact") {
        let _ = writeln!(
            w,
            "{}",
            user_rig_verdict(r, RIG_USER_EXACT_RATIO, "Rig as users run it, exact law")
        );
    }
    for (slug, need, law) in [
        ("rig_regularized", RIG_BEST_REGULARIZED_RATIO, "regularised"),
        ("rig_exact", RIG_BEST_EXACT_RATIO, "exact"),
    ] {
        if let Some(r) = by(slug) {
            let what = format!("Rig against CVODE at its best, {law} law");
            let _ = writeln!(w, "{}", best_cvode_verdict(r, need, &what));
        }
    }
    {
        let f = |r: &RealTime| sc.duration_s / r.wall.median;
        let default_label = Solver::Ours(Method::default()).label("");
        let at_default = |r: &&RealTime| (r.rtol / sc.solver.rtol - 1.0).abs() < 1e-9;
        let matched = |r: &&RealTime| r.error.is_some_and(|e| e <= TARGET_ERRORS[0]);
        let best_matched = fastest_run(rt.iter().filter(matched));
        let def = rt
            .iter()
            .find(|r| r.label == default_label && at_default(r));
        let best_default = fastest_run(rt.iter().filter(at_default));
        let met = if best_matched.is_some_and(|r| f(r) >= QCAR_REAL_TIME) {
            "met"
        } else {
            "not met"
        };
        let mut text = format!(
            "- **Quarter car real time (≥ {QCAR_REAL_TIME}× on one core with metrics, no MCAP): \
             {met}.**"
        );
        if let Some(r) = best_matched {
            let _ = write!(
                text,
                " At matched error {:.0e} (the loosest swept tolerance whose metrics are \
                 within {:.0e} of the reference): the fastest, {} at rtol {:.0e} (error \
                 {:.1e}), runs {:.0}× real time ({:.2} ms per {} s run).",
                TARGET_ERRORS[0],
                TARGET_ERRORS[0],
                r.label,
                r.rtol,
                r.error.unwrap_or(f64::NAN),
                f(r),
                r.wall.median * 1e3,
                sc.duration_s
            );
        }
        if let (Some(d), Some(b)) = (def, best_default) {
            let _ = write!(
                text,
                " At the scenario's rtol {:.0e}: the default {} runs {:.0}× ({:.2} ms); the \
                 fastest, {}, {:.0}× ({:.2} ms).",
                sc.solver.rtol,
                d.label,
                f(d),
                d.wall.median * 1e3,
                b.label,
                f(b),
                b.wall.median * 1e3
            );
        }
        let _ = writeln!(
            w,
            "{text} {QCAR_REAL_TIME}× would be {:.2} ms per run.",
            sc.duration_s / QCAR_REAL_TIME * 1e3
        );
    }
    if let Some(r) = by("qcar_regularized") {
        let _ = writeln!(w, "{}", ratio_verdict(r, 1.0, "Quarter car ahead of CVODE"));
    }
    let _ = writeln!(
        w,
        "\nThe targets of performance round 3 (issue 29) are measured where their runs are, each \
         with its verdict: **the design loop** (`qcar tune` of the shipped study ≥ 4× a \
         baseline binary) in System benchmarks, Tune (`make bench-system BASELINE=COMMIT`); \
         **the shipped road runs** (`iso_c_20ms` and `eusama` ≥ 1000× real time at their \
         defaults, every metric within 1e-4) in Default solver settings; **the rapier kerb** \
         (≥ 800×) in System benchmarks, Obstacle path; **how far from the floor** (the cost of \
         an attempted step against its counted arithmetic, the steps against the road's step \
         floor) in Where the time goes. **The rig against CVODE at its best** is above: the peer \
         of `benches/cvode/` in four set-ups (its per-state absolute tolerances rtol × the \
         state scales, or `CVodeSStolerances(rtol, 1 Pa)`; the analytic Jacobian or CVODE's \
         own difference quotients), the same 8 001 outputs, and at each error the fastest of \
         the four."
    );
    let _ = writeln!(w);

    // method
    let _ = writeln!(w, "## How it is measured\n");
    let _ = writeln!(
        w,
        "- **Problems.** The rig: the paper's Delphi damper (`TwinTubeParams::paper()`) under \
         x = a sin(2πft), a = 5 cm, f = 2 Hz, 4 cycles, 2000 samples per cycle, both orifice \
         laws. The quarter car: `{SCENARIO}` (MathWorks quarter car, the paper's damper, \
         regularised law, ISO 8608 class C, seed 1, 20 m/s, 10 s, samples at 1 kHz from the \
         solvers' interpolation, the step limited on both sides to `QuarterCar::max_step`, half \
         the passing time of the road's shortest wavelength (1/n_max = 0.35 m at 20 m/s: \
         8.8 ms; the peer: `--max-step-mode limit --max-step`), the model exactly as the CVODE \
         peer hard-codes it (`benches/cvode/README.md`)."
    );
    let _ = writeln!(
        w,
        "- **Solvers.** Every `damper::ode::Method` (`Method::ALL`) and CVODE (variable-order \
         BDF, Newton, dense LU, the same analytic Jacobian). The explicit Runge–Kutta peer \
         (\"Dopri5 / RKF45, what a user writing their own simulator picks first\") is diffsol's \
         Tsit45, `Method::Tsit45`: a 5(4) embedded pair of the Dormand–Prince family with the \
         same cost per step, already a dependency, so no second explicit-solver crate is pulled \
         in for the comparison."
    );
    let _ = writeln!(
        w,
        "- **Tolerances.** rtol {:.0e} … {:.0e}; atol = rtol × the state scales (pressures 6e5 Pa; \
         quarter car 1 cm, 0.1 m/s) on both sides.",
        RTOLS[0],
        RTOLS[RTOLS.len() - 1]
    );
    let _ = writeln!(
        w,
        "- **Error.** The largest relative error of the problem's metrics against the reference \
         (rig: peak rebound force, peak compression force, energy per cycle, over the last cycle; \
         quarter car: peak tyre force, Wk-weighted RMS body acceleration), computed by the \
         project's own code from the sample streams of either solver. Reference: our BDF at \
         rtol {REF_RTOL:.0e}, checked against rtol {REF_CHECK_RTOL:.0e} (the reference's own \
         error estimate is in the table below; errors near it are not resolved)."
    );
    let _ = writeln!(
        w,
        "- **Timing (work–precision).** Rig: `damper::rig::integrate_sampled` (the rig's \
         3-state system as `rig::run` integrates it, analytic ∂f/∂t included), computing \
         stroke velocity and force at each of the 8001 outputs into a preallocated \
         array, against the peer's `CVodeReInit` + `CVode` to each output time + the same rows \
         (its `solve_times_s`). Quarter car: `vehicle::simulate` with a sink that stores body \
         acceleration and tyre force per sample, against the peer's solve computing its 20 \
         output columns. Not timed on either side: setup, reading the road, writing files. The \
         timed solves run in rounds, each round timing every point of the problem once (CVODE \
         as one process per solve, its own timer), so that a change of the machine's load hits \
         every solver alike."
    );
    let _ = writeln!(
        w,
        "- **The rig as users run it.** Two more lines on the rig: ours, \"whole `qcar rig` \
         run\" (`damper::rig::run` with an empty sink, what `qcar rig --repeat` reports as \
         `run_time_median_s`: the integration, each output's stroke, velocity, force and \
         states, the summary's peaks, extremes, energy, oil mass drift and validity check; no \
         diagnostics, which only the CSV reads), and CVODE with its own difference-quotient \
         Jacobian (`--fd-jac`, what a user writes first; same tolerances and outputs)."
    );
    let _ = writeln!(
        w,
        "- **Real-time factor.** `qcar_core::session::run_scenario` on `{SCENARIO}`: the \
         simulation and every metric (comfort with the Wk filter, road holding, damper), no \
         MCAP, one thread; factor = 10 s / median wall time."
    );
    let _ = writeln!(
        w,
        "- **Matched error.** A solver's time at error E is interpolated on its log–log line \
         between the last sweep point above E and the first at or below it; \"≤\" marks a \
         solver whose loosest tolerance is already that accurate (the time is an upper bound), \
         and ratios inherit the bound (≥, ≤). The ratio is CVODE's time over ours: above 1 we \
         are faster.\n"
    );
    let _ = writeln!(
        w,
        "`qcar rig --amplitude 0.05 --frequency 2 --json --repeat N` reports the rig's solve time \
         (`solve_time_median_s`, `_min_s`, `_max_s`: the integration alone; `run_time_*`: the \
         whole run with output sampling and summary) for anyone to check on their machine.\n"
    );

    // reference
    let _ = writeln!(w, "## Reference solutions\n");
    let _ = writeln!(
        w,
        "| problem | metric | reference (rtol {REF_RTOL:.0e}) | estimated error (vs rtol {REF_CHECK_RTOL:.0e}) |"
    );
    let _ = writeln!(w, "|---|---|---|---|");
    for r in results {
        for (k, name) in r.problem.metric_names().iter().enumerate() {
            let _ = writeln!(
                w,
                "| {} | {name} | {:.9e} | {:.1e} |",
                r.problem.slug(),
                r.reference[k],
                r.reference_error[k]
            );
        }
    }
    let _ = writeln!(w);

    // matched error
    let _ = writeln!(w, "## Speed at matched error\n");
    for r in results {
        let _ = writeln!(w, "### {}\n", r.problem.title());
        let _ = write!(w, "| solver |");
        for e in TARGET_ERRORS {
            let _ = write!(w, " time at error {e:.0e} [ms] | CVODE / this |");
        }
        let _ = writeln!(w, "\n|---|{}", "---|---|".repeat(TARGET_ERRORS.len()));
        let cv = line_of(r, Solver::Cvode);
        for l in &r.lines {
            let _ = write!(w, "| {} |", l.label);
            for e in TARGET_ERRORS {
                let at = time_at_error(&l.points, e);
                let rat = cv
                    .and_then(|c| ratio(time_at_error(&c.points, e), at))
                    .map(|(x, q)| format!("{q}{x:.2}"))
                    .unwrap_or_else(|| "–".into());
                let _ = write!(w, " {} | {rat} |", fmt_at(at));
            }
            let _ = writeln!(w);
        }
        let _ = writeln!(w);
    }

    // real time
    let _ = writeln!(
        w,
        "## Quarter car: real-time factor (with metrics, no MCAP)\n"
    );
    let _ = writeln!(
        w,
        "`run_scenario` on `{SCENARIO}`, {} simulated seconds, each method at the scenario's \
         rtol {:.0e} and at the loosest swept rtol whose largest metric error is at most \
         {:.0e} (error: that of the work–precision sweep at the same rtol).\n",
        sc.duration_s, sc.solver.rtol, TARGET_ERRORS[0]
    );
    let _ = writeln!(
        w,
        "| method | rtol | error | steps | wall median [ms] | min – max [ms] | runs | real-time factor (median) | range |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|");
    for r in rt {
        let _ = writeln!(
            w,
            "| {} | {:.0e} | {} | {} | {:.2} | {:.2} – {:.2} | {} | {:.0}× | {:.0}× – {:.0}× |",
            r.label,
            r.rtol,
            r.error.map_or("–".to_string(), |e| format!("{e:.1e}")),
            r.steps,
            r.wall.median * 1e3,
            r.wall.min * 1e3,
            r.wall.max * 1e3,
            r.wall.n,
            sc.duration_s / r.wall.median,
            sc.duration_s / r.wall.max,
            sc.duration_s / r.wall.min
        );
    }
    let _ = writeln!(w);
    {
        let (steps, rejected, wall) = (limit.twin.0, limit.twin.1, &limit.twin.2);
        let attempts = (steps + rejected) as f64;
        let per_attempt = wall.median / attempts;
        let floor_time = limit.floor_steps * per_attempt;
        let (l_steps, l_rejected, l_wall) = (limit.linear.0, limit.linear.1, &limit.linear.2);
        let target_time = sc.duration_s / QCAR_REAL_TIME;
        let needed = target_time / limit.floor_steps;
        let profile = if cfg.profile.is_some() {
            " (`## Where the time goes` below has the profile)"
        } else {
            ""
        };
        let _ = write!(
            w,
            "**What bounds it.** The step is capped at {:.2} ms (`QuarterCar::max_step`: half \
             the passing time of the road's shortest wavelength), so a run takes at least {:.0} \
             steps. The same car, road, samples and metrics with a linear damper (1500 N s/m) \
             instead of the twin-tube, default method at rtol 1e-2: {l_steps} steps, \
             {l_rejected} rejected, {:.2} ms ({:.0}× real time): the car, the road and the \
             metrics alone{}. The twin-tube car at the scenario's settings: {steps} steps and \
             {rejected} rejected attempts in {:.2} ms, {:.2} µs per attempted step (the whole \
             run's time over its attempts, the per-sample work included). At that cost per \
             attempt, even the floor of {:.0} steps with no rejection takes {:.2} ms ({:.0}× \
             real time)",
            limit.max_step * 1e3,
            limit.floor_steps,
            l_wall.median * 1e3,
            sc.duration_s / l_wall.median,
            if sc.duration_s / l_wall.median < QCAR_REAL_TIME {
                format!(", already below {QCAR_REAL_TIME:.0}× without the twin-tube")
            } else {
                String::new()
            },
            wall.median * 1e3,
            per_attempt * 1e6,
            limit.floor_steps,
            floor_time * 1e3,
            sc.duration_s / floor_time,
        );
        let _ = if floor_time > target_time {
            writeln!(
                w,
                "; {QCAR_REAL_TIME:.0}× ({:.2} ms per run) would need {:.2} µs per step at that \
                 floor, {:.1}× less than now{profile}.\n",
                target_time * 1e3,
                needed * 1e6,
                per_attempt / needed,
            )
        } else {
            writeln!(
                w,
                ": {QCAR_REAL_TIME:.0}× is within reach at this cost per step if the steps came \
                 down to the floor{profile}.\n"
            )
        };
    }

    // data
    let _ = writeln!(w, "## Work–precision data\n");
    let _ = writeln!(
        w,
        "All points are also in [`perf/work_precision.csv`](perf/work_precision.csv).\n"
    );
    for r in results {
        let slug = r.problem.slug();
        let _ = writeln!(w, "### {}\n", r.problem.title());
        let _ = writeln!(w, "![work–precision, {slug}](perf/{slug}.svg)\n");
        let names = r.problem.metric_names();
        let _ = write!(w, "| solver | rtol | steps | rhs evals |");
        for n in names {
            let _ = write!(w, " error: {n} |");
        }
        let _ = writeln!(w, " time median [ms] | min – max [ms] | n |");
        let _ = writeln!(
            w,
            "|---|---|---|---|{}---|---|---|",
            "---|".repeat(names.len())
        );
        for l in &r.lines {
            for p in &l.points {
                let _ = write!(
                    w,
                    "| {} | {:.0e} | {} | {} |",
                    l.label, p.rtol, p.steps, p.rhs_evals
                );
                for e in &p.errors {
                    let _ = write!(w, " {e:.1e} |");
                }
                let _ = writeln!(
                    w,
                    " {:.3} | {:.3} – {:.3} | {} |",
                    p.time.median * 1e3,
                    p.time.min * 1e3,
                    p.time.max * 1e3,
                    p.time.n
                );
            }
        }
        let notes: Vec<String> = r
            .lines
            .iter()
            .flat_map(|l| l.notes.iter().map(move |n| format!("- {}: {n}", l.label)))
            .collect();
        if !notes.is_empty() {
            let _ = writeln!(w, "\n{}", notes.join("\n"));
        }
        let _ = writeln!(w);
    }

    if let Some(path) = &cfg.defaults {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let _ = writeln!(w, "## Default solver settings\n");
        let _ = writeln!(w, "{}\n", text.trim_end());
    }
    if let Some(path) = &cfg.profile {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let _ = writeln!(w, "## Where the time goes\n");
        let _ = writeln!(w, "{}\n", text.trim_end());
    }
    if let Some(path) = &cfg.system {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let _ = writeln!(w, "## System benchmarks\n");
        let _ = writeln!(w, "{}", text.trim_end());
    }
    Ok(s)
}
