//! `qcar paper`: Figs. 2a, 2b, 3, 4a and 4b of Ferdek & Łuczko (2012) as plots and CSV, and
//! a report that checks each of the paper's claims with a number from the simulation.

use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use damper::rig::{self, RigSample, RigSettings, RigSummary};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};
use serde::Serialize;

use crate::output;
use crate::plot::{self, Chart, Series};
use crate::rig_cmd::{LawArg, loop_charts};

/// Arguments of `qcar paper`.
#[derive(Debug, Clone, clap::Args)]
pub struct PaperArgs {
    /// Output folder (created if missing)
    #[arg(long, value_name = "DIR", default_value = "out/paper")]
    pub out: PathBuf,
    /// Orifice flow law
    #[arg(long, value_enum, default_value_t = LawArg::Regularized)]
    pub orifice_law: LawArg,
    /// Laminar transition pressure of the regularized law [Pa]
    #[arg(long, value_name = "PA", default_value_t = damper::orifice::DEFAULT_DP_T)]
    pub dp_t: f64,
    /// Relative tolerance of the integrator
    #[arg(long, value_name = "R", default_value_t = 1e-7)]
    pub rtol: f64,
}

/// Cycles simulated per case; the last one is the steady state.
pub const CYCLES: u32 = 4;

/// One simulated case: its steady-state cycle and summary.
#[derive(Debug, Clone)]
pub struct Case {
    /// Legend label.
    pub label: String,
    /// The varied parameter's value, in the CSV's `param` column.
    pub param: f64,
    /// Amplitude [m].
    pub amplitude: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Samples of the last cycle, the first and last at the same phase.
    pub cycle: Vec<RigSample>,
    /// Summary over the last cycle.
    pub summary: RigSummary,
}

/// Runs the paper's case `a`, `f` with `params`; keeps the last cycle.
pub fn run_case(
    label: String,
    param: f64,
    params: TwinTubeParams,
    law: OrificeLaw,
    amplitude: f64,
    frequency: f64,
    rtol: f64,
) -> Result<Case> {
    let model = TwinTube::new(params, law)?;
    let mut settings = RigSettings::sine(amplitude, frequency, CYCLES);
    settings.solver.rtol = rtol;
    let start = settings.window_start - 1e-9 * settings.sample_dt;
    let mut cycle = Vec::new();
    let summary = rig::run(&model, &settings, |s| {
        if s.t >= start {
            cycle.push(s.clone());
        }
    })
    .with_context(|| format!("case {label}"))?;
    Ok(Case {
        label,
        param,
        amplitude,
        frequency,
        cycle,
        summary,
    })
}

/// The five figures' cases.
pub struct Figures {
    /// Fig. 2a: f = 2 Hz, a = 1…5 cm, pk = 2 bar.
    pub fig2a: Vec<Case>,
    /// Fig. 2b: a = 2 cm, f = 1…5 Hz, pk = 2 bar (the same ωa values as Fig. 2a).
    pub fig2b: Vec<Case>,
    /// Fig. 3 and the base case: a = 5 cm, f = 2 Hz, pk = 2 bar.
    pub fig3: Case,
    /// Fig. 4a: a = 5 cm, f = 2 Hz, δ0 = 0.1, pk = 0, 1, 2, 4 bar.
    pub fig4a: Vec<Case>,
    /// Fig. 4b: a = 5 cm, f = 2 Hz, pk = 2 bar, δ0 = 0.05, 0.1, 0.2, 0.3.
    pub fig4b: Vec<Case>,
}

/// Amplitudes of Fig. 2a [m].
pub const FIG2A_AMPLITUDES: [f64; 5] = [0.01, 0.02, 0.03, 0.04, 0.05];
/// Frequencies of Fig. 2b [Hz].
pub const FIG2B_FREQUENCIES: [f64; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];
/// Critical pressures of Fig. 4a [Pa].
pub const FIG4A_PK: [f64; 4] = [0.0, 1e5, 2e5, 4e5];
/// Leakage fractions of Fig. 4b [–].
pub const FIG4B_DELTA0: [f64; 4] = [0.05, 0.1, 0.2, 0.3];

/// Simulates every case of the five figures.
pub fn simulate(law: OrificeLaw, rtol: f64) -> Result<Figures> {
    let paper = TwinTubeParams::paper;
    let mut fig2a = Vec::new();
    for a in FIG2A_AMPLITUDES {
        let label = format!("a = {:.0} cm", a * 100.0);
        fig2a.push(run_case(label, a, paper(), law, a, 2.0, rtol)?);
    }
    let mut fig2b = Vec::new();
    for f in FIG2B_FREQUENCIES {
        fig2b.push(run_case(
            format!("f = {f} Hz"),
            f,
            paper(),
            law,
            0.02,
            f,
            rtol,
        )?);
    }
    let fig3 = run_case(
        "a = 5 cm, f = 2 Hz".into(),
        0.0,
        paper(),
        law,
        0.05,
        2.0,
        rtol,
    )?;
    let mut fig4a = Vec::new();
    for pk in FIG4A_PK {
        let p = TwinTubeParams { pk, ..paper() };
        fig4a.push(run_case(
            format!("pk = {} bar", pk / 1e5),
            pk,
            p,
            law,
            0.05,
            2.0,
            rtol,
        )?);
    }
    let mut fig4b = Vec::new();
    for delta0 in FIG4B_DELTA0 {
        let p = TwinTubeParams { delta0, ..paper() };
        fig4b.push(run_case(
            format!("δ0 = {delta0}"),
            delta0,
            p,
            law,
            0.05,
            2.0,
            rtol,
        )?);
    }
    Ok(Figures {
        fig2a,
        fig2b,
        fig3,
        fig4a,
        fig4b,
    })
}

// ----------------------------------------------------------------------------------------
// Measures on a steady-state cycle
// ----------------------------------------------------------------------------------------

/// The force–velocity characteristic of a sine cycle, split into its two branches.
///
/// With `x = a sin φ`, `v = aω cos φ`, phases `φ` and `2π − φ` have the same velocity and
/// opposite strokes; pairing samples `k` and `N − k` of the cycle gives the two branches at
/// the same velocity without interpolation.
#[derive(Debug, Clone)]
pub struct FvCurve {
    /// Velocities [m/s], from `+aω` down to `−aω`.
    pub v: Vec<f64>,
    /// Mean of the two branches [N].
    pub mean: Vec<f64>,
    /// Width `|F(x > 0) − F(x < 0)|` between the branches [N].
    pub width: Vec<f64>,
}

/// Splits a cycle of `N + 1` samples (first and last at the same phase, starting at
/// `φ = 0`) into its force–velocity branches.
pub fn fv_curve(cycle: &[RigSample]) -> FvCurve {
    let n = cycle.len() - 1;
    let mut c = FvCurve {
        v: Vec::new(),
        mean: Vec::new(),
        width: Vec::new(),
    };
    for k in 0..=n / 2 {
        let (p, q) = (&cycle[k], &cycle[n - k]);
        c.v.push(0.5 * (p.v + q.v));
        c.mean.push(0.5 * (p.force + q.force));
        c.width.push((p.force - q.force).abs());
    }
    c
}

/// Shape of one branch (rebound `v > 0` or compression `v < 0`) of the mean F–v curve:
/// the share of the velocity range where it is convex in |v| (progressive: the slope grows
/// with speed) and the number of inflection points, from second differences on a grid of
/// `points` velocities.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BranchShape {
    /// Share of the branch's speed range where `d²|F|/dv² > 0` [–].
    pub progressive_share: f64,
    /// Number of sign changes of `d²|F|/dv²` (inflection points).
    pub inflections: usize,
    /// Share where it is concave at the top quarter of the speed range [–].
    pub degressive_share_at_high_speed: f64,
    /// Progressivity index `|F(v_max)| / (2 |F(v_max / 2)|)` [–]: 1 for a linear
    /// characteristic, > 1 progressive, < 1 degressive.
    pub progressivity: f64,
}

/// The shape of the rebound (`rebound = true`) or compression branch of a mean F–v curve.
pub fn branch_shape(c: &FvCurve, rebound: bool, points: usize) -> BranchShape {
    // |F| against speed |v| on the branch, from 0 to the peak speed
    let mut pts: Vec<(f64, f64)> =
        c.v.iter()
            .zip(&c.mean)
            .filter(|(v, _)| if rebound { **v >= 0.0 } else { **v <= 0.0 })
            .map(|(v, f)| (v.abs(), f.abs()))
            .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let vmax = pts.last().map_or(0.0, |p| p.0);
    // resample on a uniform speed grid by linear interpolation
    let grid: Vec<(f64, f64)> = (0..points)
        .map(|i| {
            let s = vmax * i as f64 / (points - 1) as f64;
            let j = pts.partition_point(|p| p.0 < s).clamp(1, pts.len() - 1);
            let (a, b) = (pts[j - 1], pts[j]);
            let w = if b.0 > a.0 {
                (s - a.0) / (b.0 - a.0)
            } else {
                0.0
            };
            (s, a.1 + w * (b.1 - a.1))
        })
        .collect();
    let h = vmax / (points - 1) as f64;
    let second: Vec<f64> = (1..points - 1)
        .map(|i| (grid[i + 1].1 - 2.0 * grid[i].1 + grid[i - 1].1) / (h * h))
        .collect();
    let scale = second.iter().map(|s| s.abs()).fold(0.0, f64::max);
    let significant: Vec<f64> = second
        .iter()
        .copied()
        .filter(|s| s.abs() > 0.02 * scale)
        .collect();
    let inflections = significant
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    let progressive_share =
        second.iter().filter(|s| **s > 0.0).count() as f64 / second.len() as f64;
    let top = &second[second.len() * 3 / 4..];
    let degressive_share_at_high_speed =
        top.iter().filter(|s| **s < 0.0).count() as f64 / top.len() as f64;
    let progressivity = grid[points - 1].1 / (2.0 * grid[(points - 1) / 2].1);
    BranchShape {
        progressive_share,
        inflections,
        degressive_share_at_high_speed,
        progressivity,
    }
}

/// Amplitude of the fundamental of a sampled periodic signal and the total harmonic
/// distortion `sqrt(Σ_{k≥2} |c_k|²) / |c_1|` (harmonics up to `kmax`).
pub fn harmonic_distortion(signal: &[f64], kmax: usize) -> (f64, f64) {
    // drop the duplicated end point of the closed cycle
    let s = &signal[..signal.len() - 1];
    let n = s.len() as f64;
    let coef = |k: usize| {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, v) in s.iter().enumerate() {
            let ph = TAU * k as f64 * i as f64 / n;
            re += v * ph.cos();
            im += v * ph.sin();
        }
        2.0 * (re * re + im * im).sqrt() / n
    };
    let c1 = coef(1);
    let h: f64 = (2..=kmax).map(|k| coef(k).powi(2)).sum();
    (c1, h.sqrt() / c1)
}

/// Times [s] in the cycle where `dp` crosses `level` (either way).
pub fn crossings(cycle: &[RigSample], dp: impl Fn(&RigSample) -> f64, level: f64) -> Vec<f64> {
    cycle
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (dp(&w[0]) - level, dp(&w[1]) - level);
            (a.signum() != b.signum() && a != 0.0).then(|| {
                let u = a / (a - b);
                w[0].t + u * (w[1].t - w[0].t)
            })
        })
        .collect()
}

// ----------------------------------------------------------------------------------------
// Claims
// ----------------------------------------------------------------------------------------

/// One claim of the paper with the number that checks it.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// Short identifier (also the name of the test that checks it).
    pub id: &'static str,
    /// The claim, in the paper's words (paraphrased).
    pub claim: &'static str,
    /// What was measured, with numbers.
    pub measured: String,
    /// The key number.
    pub value: f64,
    /// Whether the simulation shows the claim, by the stated criterion.
    pub holds: bool,
    /// The criterion applied.
    pub criterion: &'static str,
}

/// Checks every claim listed in `docs/damper.md` on the simulated figures.
pub fn claims(f: &Figures) -> Vec<Claim> {
    let mut out = Vec::new();

    // 1. peaks near mid-stroke
    let offsets = f
        .fig2a
        .iter()
        .chain(&f.fig2b)
        .flat_map(|c| {
            [
                c.summary.at_force_max.0.abs() / c.amplitude,
                c.summary.at_force_min.0.abs() / c.amplitude,
            ]
        })
        .fold(0.0, f64::max);
    out.push(Claim {
        id: "peaks_near_mid_stroke",
        claim: "the extreme forces occur for the extreme velocities, close to mid-stroke",
        measured: format!(
            "largest |x at peak force| / a over the 10 cases of Figs. 2a-2b: {offsets:.3}"
        ),
        value: offsets,
        holds: offsets < 0.1,
        criterion: "|x| / a < 0.1 at both peaks",
    });

    // 2. peaks depend on ωa
    let mut worst: f64 = 0.0;
    let mut pairs = String::new();
    for c2a in &f.fig2a {
        let wa = TAU * c2a.frequency * c2a.amplitude;
        if let Some(c2b) = f
            .fig2b
            .iter()
            .find(|c| ((TAU * c.frequency * c.amplitude) / wa - 1.0).abs() < 1e-9)
        {
            let dmax = (c2a.summary.force_max / c2b.summary.force_max - 1.0).abs();
            let dmin = (c2a.summary.force_min / c2b.summary.force_min - 1.0).abs();
            worst = worst.max(dmax).max(dmin);
            let _ = write!(
                pairs,
                "ωa = {wa:.3} m/s: {:.1}/{:.1} N vs {:.1}/{:.1} N; ",
                c2a.summary.force_max,
                c2a.summary.force_min,
                c2b.summary.force_max,
                c2b.summary.force_min
            );
        }
    }
    let lo = &f.fig2a[0];
    let hi = &f.fig2a[f.fig2a.len() - 1];
    let nonlin = (hi.summary.force_max / lo.summary.force_max) / (hi.amplitude / lo.amplitude);
    out.push(Claim {
        id: "peak_force_depends_on_omega_a",
        claim: "peak forces depend, nonlinearly, on the product ωa to a good approximation",
        measured: format!(
            "{pairs}largest relative difference at equal ωa (Fig. 2a vs 2b): {:.2} %; \
             rebound peak grows {nonlin:.2}× as fast as ωa from 1 to 5 cm (1 = linear)",
            worst * 100.0
        ),
        value: worst,
        holds: worst < 0.05 && (nonlin - 1.0).abs() > 0.05,
        criterion: "< 5 % apart at equal ωa, and not proportional to ωa",
    });

    // 3. rebound about twice compression (pk = 2 bar), and at pk = 0
    let ratio = |c: &Case| c.summary.force_max / c.summary.force_min.abs();
    let r2 = ratio(&f.fig3);
    let r0 = ratio(&f.fig4a[0]);
    out.push(Claim {
        id: "rebound_about_twice_compression",
        claim: "the rebound peak is roughly twice the compression peak, following the \
                piston-valve area ratio Amax_BA / Amax_AB = 2",
        measured: format!(
            "F_max / |F_min| = {r2:.2} at pk = 2 bar ({:.1} N / {:.1} N), {r0:.2} at pk = 0 \
             (a = 5 cm, f = 2 Hz)",
            f.fig3.summary.force_max, f.fig3.summary.force_min
        ),
        value: r2,
        holds: (1.5..=2.5).contains(&r2),
        criterion: "1.5 <= F_max / |F_min| <= 2.5 at pk = 2 bar",
    });

    // 4. p_C close to harmonic, small swings
    let pc: Vec<f64> = f.fig3.cycle.iter().map(|s| s.states[2]).collect();
    let pa: Vec<f64> = f.fig3.cycle.iter().map(|s| s.states[0]).collect();
    let swing = |p: &[f64]| {
        p.iter().copied().fold(f64::MIN, f64::max) - p.iter().copied().fold(f64::MAX, f64::min)
    };
    let (_, thd_c) = harmonic_distortion(&pc, 20);
    let (_, thd_a) = harmonic_distortion(&pa, 20);
    let swing_ratio = swing(&pc) / swing(&pa);
    out.push(Claim {
        id: "pc_nearly_harmonic_small_swing",
        claim: "p_C is close to a harmonic function and changes relatively little",
        measured: format!(
            "p_C swing {:.3} bar = {:.0} % of the p_A swing ({:.3} bar); harmonic distortion \
             of p_C {:.1} % (p_A: {:.1} %)",
            swing(&pc) / 1e5,
            swing_ratio * 100.0,
            swing(&pa) / 1e5,
            thd_c * 100.0,
            thd_a * 100.0
        ),
        value: thd_c,
        holds: thd_c < 0.1 && swing_ratio < 0.5 && thd_c < thd_a,
        criterion: "THD(p_C) < 10 % and below THD(p_A), swing below half that of p_A",
    });

    // 5. kinks in p_A, p_B where the pressure difference crosses pk
    let pk = TwinTubeParams::paper().pk;
    let rebound = crossings(&f.fig3.cycle, |s| s.states[0] - s.states[1], pk);
    let compression = crossings(&f.fig3.cycle, |s| s.states[1] - s.states[0], pk);
    let n_cross = rebound.len() + compression.len();
    let kink = kink_ratio(&f.fig3.cycle, &rebound);
    out.push(Claim {
        id: "pa_pb_kinks_at_pk",
        claim: "p_A and p_B show kinks where a pressure difference crosses pk and valve \
                channels open or close",
        measured: format!(
            "piston-valve Δp crosses pk = {} bar {} times per cycle (rebound at t = {}; \
             compression at t = {}); at the rebound crossings the curvature of p_A jumps \
             by {kink:.1}× its median",
            pk / 1e5,
            n_cross,
            fmt_times(&rebound),
            fmt_times(&compression)
        ),
        value: n_cross as f64,
        holds: n_cross >= 2 && kink > 3.0,
        criterion: "at least 2 crossings per cycle, with a curvature jump > 3× the median there",
    });

    // 6. narrow F-v loop
    let c = fv_curve(&f.fig3.cycle);
    let width = c.width.iter().copied().fold(0.0, f64::max);
    let range = f.fig3.summary.force_max - f.fig3.summary.force_min;
    out.push(Claim {
        id: "fv_loop_narrow",
        claim: "the force-velocity loop is narrow: little hysteresis (minor effect of oil \
                compressibility)",
        measured: format!(
            "largest force difference between the two branches at equal velocity: {width:.1} N \
             = {:.1} % of the force range {range:.1} N",
            100.0 * width / range
        ),
        value: width / range,
        holds: width / range < 0.1,
        criterion: "< 10 % of the force range",
    });

    // 7. asymmetric
    out.push(Claim {
        id: "fv_asymmetric_more_rebound",
        claim: "the characteristic is asymmetric, with more force in rebound",
        measured: format!(
            "F_max = {:.1} N vs |F_min| = {:.1} N",
            f.fig3.summary.force_max,
            f.fig3.summary.force_min.abs()
        ),
        value: r2,
        holds: r2 > 1.2,
        criterion: "F_max / |F_min| > 1.2",
    });

    // 8. pk = 0 progressive; pk > 0 inflection points
    let s0 = branch_shape(&fv_curve(&f.fig4a[0].cycle), true, 41);
    let c0 = branch_shape(&fv_curve(&f.fig4a[0].cycle), false, 41);
    let s2 = branch_shape(&fv_curve(&f.fig4a[2].cycle), true, 41);
    out.push(Claim {
        id: "pk0_progressive",
        claim: "with pk = 0 the characteristic is progressive over the whole velocity range",
        measured: format!(
            "rebound branch at pk = 0: convex over {:.0} % of the speed range, {} inflection \
             point(s), progressivity |F(v_max)| / (2 |F(v_max/2)|) = {:.2}; compression \
             branch: convex over {:.0} %, progressivity {:.2}",
            s0.progressive_share * 100.0,
            s0.inflections,
            s0.progressivity,
            c0.progressive_share * 100.0,
            c0.progressivity
        ),
        value: s0.progressive_share,
        holds: s0.progressive_share > 0.8 && s0.progressivity > 1.0,
        criterion: "rebound branch convex (slope growing with speed) over > 80 % of its range \
                    and progressivity > 1",
    });
    out.push(Claim {
        id: "pk_positive_inflections",
        claim: "with pk > 0 the characteristic shows inflection points",
        measured: format!(
            "rebound branch at pk = 2 bar: {} inflection point(s), convex over {:.0} % (pk = 0: \
             {} inflection point(s))",
            s2.inflections,
            s2.progressive_share * 100.0,
            s0.inflections
        ),
        value: s2.inflections as f64,
        holds: s2.inflections >= 1 && s2.inflections > s0.inflections,
        criterion: "at least one inflection point, more than at pk = 0",
    });

    // 9. larger δ0: less asymmetry, degressive
    let diffs: Vec<f64> = f
        .fig4b
        .iter()
        .map(|c| c.summary.force_max - c.summary.force_min.abs())
        .collect();
    let falling = diffs.windows(2).all(|w| w[1] < w[0]);
    out.push(Claim {
        id: "delta0_reduces_asymmetry",
        claim: "larger δ0 (more leakage) lowers the difference between rebound and \
                compression peaks",
        measured: format!(
            "F_max − |F_min| for δ0 = {:?}: {} N",
            FIG4B_DELTA0,
            diffs
                .iter()
                .map(|d| format!("{d:.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        value: diffs[diffs.len() - 1] / diffs[0],
        holds: falling,
        criterion: "strictly decreasing with δ0",
    });
    let peaks: Vec<f64> = f.fig4b.iter().map(|c| c.summary.force_max).collect();
    out.push(Claim {
        id: "delta0_lowers_rebound_peak",
        claim: "more leakage lowers the rebound peak",
        measured: format!(
            "F_max for δ0 = {:?}: {} N",
            FIG4B_DELTA0,
            peaks
                .iter()
                .map(|d| format!("{d:.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        value: peaks[peaks.len() - 1] / peaks[0],
        holds: peaks.windows(2).all(|w| w[1] < w[0]),
        criterion: "strictly decreasing with δ0",
    });
    let shapes: Vec<(BranchShape, BranchShape)> = f
        .fig4b
        .iter()
        .map(|c| {
            let curve = fv_curve(&c.cycle);
            (
                branch_shape(&curve, true, 41),
                branch_shape(&curve, false, 41),
            )
        })
        .collect();
    let fmt = |sel: fn(&(BranchShape, BranchShape)) -> f64| {
        shapes
            .iter()
            .map(|s| format!("{:.2}", sel(s)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let reb: Vec<f64> = shapes.iter().map(|s| s.0.progressivity).collect();
    let last = shapes.len() - 1;
    out.push(Claim {
        id: "delta0_degressive",
        claim: "larger δ0 turns the characteristic degressive",
        measured: format!(
            "progressivity |F(v_max)| / (2 |F(v_max/2)|) (1 = linear, < 1 degressive) for δ0 = {:?}: rebound {}, compression {}",
            FIG4B_DELTA0,
            fmt(|s| s.0.progressivity),
            fmt(|s| s.1.progressivity)
        ),
        value: reb[last],
        holds: reb.windows(2).all(|w| w[1] < w[0]) && reb[last] < 1.0,
        criterion: "the rebound index falls as δ0 grows and is degressive (< 1) at the \
                    largest δ0 (the compression branch is reported, not judged)",
    });
    out
}

/// Largest jump of the curvature of p_A near the given times, relative to its median over
/// the cycle.
fn kink_ratio(cycle: &[RigSample], times: &[f64]) -> f64 {
    let curv: Vec<f64> = cycle
        .windows(3)
        .map(|w| {
            let h = w[1].t - w[0].t;
            (w[2].states[0] - 2.0 * w[1].states[0] + w[0].states[0]) / (h * h)
        })
        .collect();
    let jumps: Vec<f64> = curv.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mut sorted = jumps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2].max(f64::MIN_POSITIVE);
    let dt = cycle[1].t - cycle[0].t;
    times
        .iter()
        .map(|&tc| {
            jumps
                .iter()
                .enumerate()
                .filter(|(i, _)| (cycle[i + 1].t - tc).abs() < 4.0 * dt)
                .map(|(_, j)| *j)
                .fold(0.0, f64::max)
                / median
        })
        .fold(0.0, f64::max)
}

fn fmt_times(t: &[f64]) -> String {
    if t.is_empty() {
        return "none".into();
    }
    t.iter()
        .map(|t| format!("{t:.4} s"))
        .collect::<Vec<_>>()
        .join(", ")
}

// ----------------------------------------------------------------------------------------
// Output
// ----------------------------------------------------------------------------------------

/// Runs `qcar paper`.
pub fn run(args: &PaperArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    let law = args.orifice_law.law(args.dp_t);
    law.validate()?;
    let start = std::time::Instant::now();
    let figs = simulate(law, args.rtol)?;
    let elapsed = start.elapsed().as_secs_f64();
    let files = write_all(&args.out, &figs)?;
    let claims = claims(&figs);
    let report = report_markdown(&figs, &claims, law, args.rtol, elapsed);
    let md = args.out.join("report.md");
    output::write_text(&md, &report)?;
    output::write_json(&args.out.join("report.json"), &claims)?;
    print!("{report}");
    println!("\nwritten to {}:", args.out.display());
    for f in files.iter().chain([&md]) {
        println!("  {}", f.display());
    }
    Ok(())
}

fn window(c: &Case) -> (String, Vec<&RigSample>) {
    (c.label.clone(), c.cycle.iter().collect())
}

fn write_all(dir: &Path, f: &Figures) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut figure = |name: &str, charts: Vec<Chart>, cases: &[&Case], param: &str| -> Result<()> {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("{name}.{ext}"));
            plot::write_figure(&p, &charts, (720, 540))?;
            files.push(p);
        }
        let p = dir.join(format!("{name}.csv"));
        write_cases_csv(&p, cases, param)?;
        files.push(p);
        Ok(())
    };

    let titled = |mut charts: Vec<Chart>, title: &str| {
        for c in &mut charts {
            c.title = format!("{title}: {}", c.title.to_lowercase());
        }
        charts
    };
    let fx_only = |charts: Vec<Chart>| charts.into_iter().take(1).collect::<Vec<_>>();
    let fv_only = |charts: Vec<Chart>| charts.into_iter().skip(1).collect::<Vec<_>>();

    let w2a: Vec<_> = f.fig2a.iter().map(window).collect();
    figure(
        "fig2a",
        titled(fx_only(loop_charts(&w2a)), "Fig. 2a, f = 2 Hz, pk = 2 bar"),
        &f.fig2a.iter().collect::<Vec<_>>(),
        "amplitude_m",
    )?;
    let w2b: Vec<_> = f.fig2b.iter().map(window).collect();
    figure(
        "fig2b",
        titled(fx_only(loop_charts(&w2b)), "Fig. 2b, a = 2 cm, pk = 2 bar"),
        &f.fig2b.iter().collect::<Vec<_>>(),
        "frequency_hz",
    )?;
    figure("fig3", fig3_charts(&f.fig3), &[&f.fig3], "none")?;
    let w4a: Vec<_> = f.fig4a.iter().map(window).collect();
    figure(
        "fig4a",
        titled(
            fv_only(loop_charts(&w4a)),
            "Fig. 4a, a = 5 cm, f = 2 Hz, δ0 = 0.1",
        ),
        &f.fig4a.iter().collect::<Vec<_>>(),
        "pk_pa",
    )?;
    let w4b: Vec<_> = f.fig4b.iter().map(window).collect();
    figure(
        "fig4b",
        titled(
            fv_only(loop_charts(&w4b)),
            "Fig. 4b, a = 5 cm, f = 2 Hz, pk = 2 bar",
        ),
        &f.fig4b.iter().collect::<Vec<_>>(),
        "delta0",
    )?;
    Ok(files)
}

fn fig3_charts(c: &Case) -> Vec<Chart> {
    let t0 = c.cycle[0].t;
    let series = |label: &str, i: usize| Series {
        label: label.into(),
        points: c
            .cycle
            .iter()
            .map(|s| (s.t - t0, s.states[i] / 1e5))
            .collect(),
    };
    vec![
        Chart {
            title: "Fig. 3: chamber pressures, a = 5 cm, f = 2 Hz, pk = 2 bar".into(),
            x_label: format!("time in the steady-state cycle t − {t0} s [s]"),
            y_label: "absolute pressure [bar]".into(),
            series: vec![series("p_A", 0), series("p_B", 1), series("p_C", 2)],
        },
        Chart {
            title: "Fig. 3: piston velocity".into(),
            x_label: format!("time in the steady-state cycle t − {t0} s [s]"),
            y_label: "stroke velocity v [m/s] (+ rebound)".into(),
            series: vec![Series {
                label: "v".into(),
                points: c.cycle.iter().map(|s| (s.t - t0, s.v)).collect(),
            }],
        },
    ]
}

fn write_cases_csv(path: &Path, cases: &[&Case], param: &str) -> Result<()> {
    let header = [
        param, "t_s", "x_m", "v_m_s", "force_n", "p_a_pa", "p_b_pa", "p_c_pa",
    ];
    let rows: Vec<Vec<f64>> = cases
        .iter()
        .flat_map(|c| {
            c.cycle.iter().map(|s| {
                vec![
                    c.param,
                    s.t,
                    s.x,
                    s.v,
                    s.force,
                    s.states[0],
                    s.states[1],
                    s.states[2],
                ]
            })
        })
        .collect();
    output::write_csv(path, &header, rows.iter().map(Vec::as_slice))
}

fn report_markdown(
    f: &Figures,
    claims: &[Claim],
    law: OrificeLaw,
    rtol: f64,
    seconds: f64,
) -> String {
    let mut s = String::new();
    let law = match law {
        OrificeLaw::Exact => "exact square-root law".to_string(),
        OrificeLaw::Regularized { dp_t } => format!("regularized law, dp_t = {dp_t} Pa"),
    };
    let _ = writeln!(
        s,
        "# Ferdek & Łuczko (2012): the paper's claims against the model\n"
    );
    let _ = writeln!(
        s,
        "Generated by `qcar paper` ({law}, rtol {rtol:e}, {CYCLES} cycles per case, the last \
         one analysed; {seconds:.2} s for all cases).\n"
    );
    let _ = writeln!(s, "| claim | measured | criterion | holds |");
    let _ = writeln!(s, "|---|---|---|---|");
    let cell = |t: &str| t.replace('|', "\\|");
    for c in claims {
        let _ = writeln!(
            s,
            "| `{}`: {} | {} | {} | {} |",
            c.id,
            cell(c.claim),
            cell(&c.measured),
            cell(c.criterion),
            if c.holds { "yes" } else { "**no**" }
        );
    }
    let _ = writeln!(s, "\n## Peak forces of every case\n");
    let _ = writeln!(
        s,
        "| figure | case | ωa [m/s] | F_max [N] | F_min [N] | energy per cycle [J] | steps |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let all = [
        ("2a", &f.fig2a),
        ("2b", &f.fig2b),
        ("4a", &f.fig4a),
        ("4b", &f.fig4b),
    ];
    for (name, cases) in all {
        for c in cases.iter() {
            let _ = writeln!(
                s,
                "| {name} | {} | {:.3} | {:.2} | {:.2} | {:.3} | {} |",
                c.label,
                TAU * c.frequency * c.amplitude,
                c.summary.force_max,
                c.summary.force_min,
                c.summary.energy,
                c.summary.stats.steps
            );
        }
    }
    s
}
