//! The paper's claims, each checked with a number measured on the simulated figures.

use std::f64::consts::TAU;
use std::fmt::Write as _;

use serde::Serialize;

use super::*;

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
    peaks_near_mid_stroke(f, &mut out);
    peaks_depend_on_omega_a(f, &mut out);
    rebound_against_compression(f, &mut out);
    chamber_c_pressure(f, &mut out);
    pressure_kinks(f, &mut out);
    narrow_loop(f, &mut out);
    asymmetry(f, &mut out);
    shape_against_pk(f, &mut out);
    shape_against_delta0(f, &mut out);
    out
}

/// The paper's claim: peaks near mid-stroke.
fn peaks_near_mid_stroke(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: peaks depend on ωa.
fn peaks_depend_on_omega_a(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: rebound about twice compression (pk = 2 bar), and at pk = 0.
fn rebound_against_compression(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: p_C close to harmonic, small swings.
fn chamber_c_pressure(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: kinks in p_A, p_B where the pressure difference crosses pk.
fn pressure_kinks(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: narrow F-v loop.
fn narrow_loop(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: the characteristic is asymmetric.
fn asymmetry(f: &Figures, out: &mut Vec<Claim>) {
    // the rebound-to-compression ratio of Fig. 3, as in the claim of rebound against compression
    let r2 = f.fig3.summary.force_max / f.fig3.summary.force_min.abs();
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
}

/// The paper's claim: pk = 0 progressive; pk > 0 inflection points.
fn shape_against_pk(f: &Figures, out: &mut Vec<Claim>) {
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
}

/// The paper's claim: larger δ0: less asymmetry, degressive.
fn shape_against_delta0(f: &Figures, out: &mut Vec<Claim>) {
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
