//! Native Rosenbrock integrators for the project's small stiff systems (3 states on the rig,
//! 7 in the quarter car): **Rodas4P2** (the default method), Rodas4 and Rodas5P, all
//! stiffly accurate and L-stable, with embedded error estimates and dense output.
//!
//! # Why a Rosenbrock method
//!
//! A Rosenbrock method is linearly implicit: each step solves `s` linear systems with one
//! iteration matrix `W = I/(hγ) − J` and needs no Newton iteration, so there is nothing to
//! converge or fail but the error test. With an analytic Jacobian (which every system of the
//! project has) and `n ≤ 7`, evaluating `J` and factorising `W` at every step costs about as
//! much as one right-hand side, so a step costs its `s − 1` new right-hand sides plus one at
//! the new point. A one-step method also restarts at full order after each of the kinks of
//! the damper's right-hand side (valve openings at `Δp = 0` and `Δp = pk`, several per
//! cycle), where a multistep method drops its order. The measurement in `docs/damper.md`
//! (Integrator) chose the method.
//!
//! # Which tableau
//!
//! - [`RODAS4`] (Hairer–Wanner): the classic; on the rig its step count grows fastest with
//!   the tolerance (7500 steps at rtol 1e-8 against 4100 for Rodas4P2): the pressures follow
//!   the imposed stroke quasi-statically, a stiff non-autonomous problem of the
//!   Prothero–Robinson type `y' = −λ (y − g(t)) + g'(t)` on which Rodas4's order drops.
//! - [`RODAS4P2`] (Steinebach): the same six-stage structure with the Prothero–Robinson order
//!   conditions: fewest right-hand sides from rtol 1e-5 to 1e-8 on the rig. The default.
//! - [`RODAS5P`] (Steinebach): order 5, eight stages; fewer steps at tight tolerances but
//!   more right-hand sides per step, so slower on the rig at rtol ≥ 1e-7.
//!
//! Each is written in the transformed variables `U_i = h Σ_j γ_ij k_j` of Hairer & Wanner,
//! *Solving ODEs II*, Sect. IV.7, which avoid matrix–vector products:
//!
//! ```text
//! (I/(hγ) − J) U_i = f(t + α_i h, y + Σ_{j<i} a_ij U_j) + Σ_{j<i} (c_ij / h) U_j + h γ_i ∂f/∂t
//! ```
//!
//! The last stage's argument is the embedded solution and `y₁ = (that) + U_s`, so `U_s` is the
//! local error estimate. `∂f/∂t` comes from the system
//! ([`OdeSystem::jacobian_and_time_derivative`]; the rig gives it analytically) or from one
//! forward difference per step.
//!
//! # Step-size control
//!
//! As in Hairer's `rodas.f`: weighted RMS norm of `U_s` with `sk_i = atol_i + rtol ·
//! max(|y_i|, |y₁_i|)`, the step accepted when the norm is ≤ 1, the new step
//! `h · clamp(0.9 err^(-1/p), 0.2, 6)` combined with Gustafsson's predictive controller after
//! accepted steps, never larger than the step just rejected. A step whose result is not
//! finite (or whose iteration matrix is singular) is rejected and retried at a quarter of its
//! size. The step never exceeds `SolverOptions::max_step` (natively: no stop grid) nor the
//! time left; a rejection reuses the Jacobian and `∂f/∂t` of the step start. The starting
//! step is Hairer's (one extra right-hand side).
//!
//! # Dense output and its error control
//!
//! Outputs come from the step's interpolant (order 3; order 4 for Rodas5P) at every requested
//! time inside the step; the integrator does not stop at them. On a stiff quasi-static
//! solution the step error is tiny and the steps grow long, and the interpolant between the
//! step points can then be far less accurate than the step values (measured: 2e-3 against
//! 1e-6 on Prothero–Robinson with λ = 1e5 at rtol 1e-6). So, when an output lies inside a
//! step, the interpolant's residual at the middle of the step, mapped to a state error by
//! the iteration matrix (Steinebach's residual control, `Rodas5Pr` in OrdinaryDiffEq.jl),
//! joins the error test (`dense_error`; one right-hand side per step).
//!
//! # Linear algebra and memory
//!
//! A hand-written dense LU with partial pivoting on the `n × n` iteration matrix. The work
//! arrays are sized at compile time for `N` states (`N ≤` [`MAX_DIM`], chosen when `solve`
//! is called), on the stack: nothing is allocated while stepping, and the small loops
//! unroll. For `n ≤ 7` a library LU (nalgebra, faer) costs more in dispatch and allocation
//! than the factorisation itself (`n³/3 ≈ 100` flops for `n = 7`).

// Index loops mirror the formulas (`Σ_j a_ij U_j` over state `i`); the coefficients keep
// every digit as published, even where the last is below f64's resolution.
#![allow(clippy::needless_range_loop, clippy::excessive_precision)]

use crate::error::SimError;
use crate::integrator::{OdeSystem, Sink, SolverOptions, SolverStats};

/// Largest number of stages of the tableaus below.
const MAX_STAGES: usize = 8;

/// A stiffly accurate Rosenbrock method in the transformed variables of HW II Sect. IV.7:
/// stage `i` solves `(I/(hγ) − J) U_i = f(t + α_i h, y + Σ_{j<i} a_ij U_j)
/// + Σ_{j<i} (c_ij / h) U_j + h γ_i ∂f/∂t`; the last stage's argument is the embedded
/// solution, `y₁ = (that) + U_s`, so `U_s` is the error estimate. Dense output:
/// `y(θ) = (1 − θ) y₀ + θ (y₁ + (1 − θ)(K₁ + θ (K₂ + θ K₃)))`, `K_k = Σ_j dense[k][j] U_j`.
#[derive(Debug)]
pub struct Tableau {
    /// Name, as in the literature.
    pub name: &'static str,
    /// Number of stages `s`.
    pub stages: usize,
    /// Classical order of `y₁`.
    pub order: u32,
    /// `γ`, the diagonal.
    pub gamma: f64,
    /// Stage times `α_i`.
    pub alpha: [f64; MAX_STAGES],
    /// `γ_i = Σ_j γ_ij`, the weights of `h ∂f/∂t`.
    pub gamma_i: [f64; MAX_STAGES],
    /// `a_ij`, row `i` uses `j < i`.
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// `c_ij`, row `i` uses `j < i`, entering as `c_ij / h`.
    pub c: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Dense-output weights of `K₁, K₂, K₃` (zero rows for an order-3 dense output).
    pub dense: [[f64; MAX_STAGES]; 3],
}

/// Pads a row to [`MAX_STAGES`] entries.
const fn row<const K: usize>(v: [f64; K]) -> [f64; MAX_STAGES] {
    let mut r = [0.0; MAX_STAGES];
    let mut i = 0;
    while i < K {
        r[i] = v[i];
        i += 1;
    }
    r
}

/// Rodas4: RODAS of Hairer & Wanner, *Solving ODEs II* (2nd ed. 1996), Sect. VI.4, with the
/// coefficients of their Fortran code `rodas.f` (subroutine `RODCOE`, `METH = 1`) and its
/// order-3 dense output (`D21..D35`, function `CONTRO`). Order 4(3), six stages, L-stable.
pub const RODAS4: Tableau = {
    const A5: [f64; 4] = [
        1.221_224_509_226_641,
        6.019_134_481_288_629,
        12.537_083_329_320_87,
        -0.687_886_036_105_895,
    ];
    Tableau {
        name: "Rodas4",
        stages: 6,
        order: 4,
        gamma: 0.25,
        alpha: row([0.0, 0.386, 0.21, 0.63, 1.0, 1.0]),
        gamma_i: row([0.25, -0.1043, 0.1035, -0.362_000_000_000_002_3e-1]),
        a: [
            row([]),
            row([1.544]),
            row([0.946_678_528_081_582_6, 0.255_701_169_898_328_4]),
            row([
                3.314_825_187_068_521,
                2.896_124_015_972_201,
                0.998_641_913_997_781_7,
            ]),
            row(A5),
            row([A5[0], A5[1], A5[2], A5[3], 1.0]),
            row([]),
            row([]),
        ],
        c: [
            row([]),
            row([-5.6688]),
            row([-2.430_093_356_833_875, -0.206_359_915_709_191_5]),
            row([
                -0.107_352_905_815_137_5,
                -9.594_562_251_023_355,
                -20.470_286_148_096_16,
            ]),
            row([
                7.496_443_313_967_647,
                -10.246_804_314_643_52,
                -33.999_903_528_199_05,
                11.708_908_932_061_6,
            ]),
            row([
                8.083_246_795_921_522,
                -7.981_132_988_064_893,
                -31.521_594_328_743_71,
                16.319_305_431_231_36,
                -6.058_818_238_834_054,
            ]),
            row([]),
            row([]),
        ],
        dense: [
            row([
                10.126_235_083_445_86,
                -7.487_995_877_610_167,
                -34.800_918_615_557_47,
                -7.992_771_707_568_823,
                1.025_137_723_295_662,
            ]),
            row([
                -0.676_280_339_280_125_3,
                6.087_714_651_680_015,
                16.430_843_208_924_78,
                24.767_225_114_183_86,
                -6.594_389_125_716_872,
            ]),
            row([]),
        ],
    }
};

/// Rodas4P2: G. Steinebach, *Improvement of Rosenbrock-Wanner method RODASP*, in: Progress in
/// Differential-Algebraic Equations II, Springer 2020: Rodas4's structure (order 4(3), six
/// stages, order-3 dense output) with the order conditions of the Prothero–Robinson problem
/// `y' = −λ (y − g(t)) + g'(t)` satisfied, so that the order does not drop on stiff
/// non-autonomous problems. Coefficients as tabulated in that paper (also in
/// OrdinaryDiffEq.jl's `Rodas4P2Tableau`).
pub const RODAS4P2: Tableau = {
    const A5: [f64; 4] = [
        7.089_566_927_282_776,
        4.573_591_406_461_604,
        -8.423_496_976_860_259,
        -0.959_280_113_459_775,
    ];
    Tableau {
        name: "Rodas4P2",
        stages: 6,
        order: 4,
        gamma: 0.25,
        alpha: row([
            0.0,
            0.75,
            0.321_448_134_013_046,
            0.519_745_732_277_726,
            1.0,
            1.0,
        ]),
        gamma_i: row([0.25, -0.5, -0.189_532_918_363_016, 0.085_612_108_792_769]),
        a: [
            row([]),
            row([3.0]),
            row([0.906_377_755_268_814, -0.189_707_390_391_685]),
            row([
                3.758_617_027_739_064,
                1.161_741_776_019_525,
                -0.849_258_085_312_803,
            ]),
            row(A5),
            row([A5[0], A5[1], A5[2], A5[3], 1.0]),
            row([]),
            row([]),
        ],
        c: [
            row([]),
            row([-12.0]),
            row([-6.354_581_592_719_008, 0.338_972_550_544_623]),
            row([
                -8.575_016_317_114_033,
                -7.606_483_992_117_508,
                12.224_997_650_124_82,
            ]),
            row([
                -5.888_975_457_523_102,
                -8.157_396_617_841_821,
                24.805_546_872_612_922,
                12.790_401_512_796_979,
            ]),
            row([
                -4.408_651_676_063_871,
                -6.692_003_137_674_639,
                24.625_568_527_593_117,
                16.627_521_966_636_085,
                -5.714_285_714_285_718,
            ]),
            row([]),
            row([]),
        ],
        dense: [
            row([
                -5.323_528_268_423_303,
                -10.042_123_754_867_493,
                17.175_254_928_256_965,
                -5.079_931_171_878_093,
                -0.016_185_991_706_112,
            ]),
            row([
                6.984_505_741_529_879,
                6.914_061_169_603_662,
                -0.849_178_943_070_653,
                18.104_410_789_349_338,
                -3.516_963_011_559_032,
            ]),
            row([]),
        ],
    }
};

/// Rodas5P: G. Steinebach, *Construction of Rosenbrock–Wanner method Rodas5P and numerical
/// benchmarks within the Julia Differential Equations package*, BIT Numer. Math. 63 (2023):
/// order 5(4), eight stages, Prothero–Robinson conditions satisfied, order-4 dense output.
/// Coefficients as in OrdinaryDiffEq.jl's `Rodas5PTableau` (the paper's implementation).
pub const RODAS5P: Tableau = {
    const A6: [f64; 5] = [
        -7.502_846_399_306_121,
        2.561_846_144_803_919,
        -11.627_539_656_261_098,
        -0.182_687_676_599_422_56,
        0.030_198_172_008_377_946,
    ];
    Tableau {
        name: "Rodas5P",
        stages: 8,
        order: 5,
        gamma: 0.211_937_563_194_290_14,
        alpha: [
            0.0,
            0.635_812_689_582_870_4,
            0.409_579_839_339_753_5,
            0.976_930_672_506_071_6,
            0.428_840_360_955_866_4,
            1.0,
            1.0,
            1.0,
        ],
        gamma_i: row([
            0.211_937_563_194_290_14,
            -0.423_875_126_388_580_27,
            -0.338_462_712_623_592_4,
            1.804_645_287_288_273_4,
            2.325_825_639_765_069,
        ]),
        a: [
            row([]),
            row([3.0]),
            row([2.849_394_379_747_939, 0.458_422_422_044_639_23]),
            row([
                -6.954_028_509_809_101,
                2.489_845_061_869_568,
                -10.358_996_098_473_584,
            ]),
            row([
                2.802_998_627_562_896_4,
                0.507_246_473_622_820_6,
                -0.398_831_254_177_052_4,
                -0.047_211_872_304_046_41,
            ]),
            row(A6),
            row([A6[0], A6[1], A6[2], A6[3], A6[4], 1.0]),
            row([A6[0], A6[1], A6[2], A6[3], A6[4], 1.0, 1.0]),
        ],
        c: [
            row([]),
            row([-14.155_112_264_123_755]),
            row([-17.972_960_358_859_52, -2.859_693_295_451_294]),
            row([
                147.121_502_757_117_16,
                -1.412_214_027_182_13,
                71.689_402_513_023_58,
            ]),
            row([
                165.435_170_248_716_76,
                -0.459_282_345_649_112_6,
                42.909_383_369_586_03,
                -5.961_986_721_573_306,
            ]),
            row([
                24.854_864_614_690_072,
                -3.000_922_700_283_218_6,
                47.493_111_002_076_8,
                5.581_419_782_155_812_5,
                -0.661_069_182_524_947_1,
            ]),
            row([
                30.912_732_140_285_99,
                -3.120_824_334_993_797_4,
                77.799_546_460_708_92,
                34.286_460_282_947_83,
                -19.097_331_116_725_623,
                -28.087_943_162_872_662,
            ]),
            row([
                37.802_771_233_905_63,
                -3.257_196_902_907_227_6,
                112.269_188_494_963_27,
                66.934_723_124_404_7,
                -40.066_189_370_910_02,
                -54.667_802_628_779_68,
                -9.488_616_523_096_27,
            ]),
        ],
        dense: [
            [
                25.948_786_856_663_858,
                -2.557_972_484_584_623_5,
                10.433_815_404_888_879,
                -2.367_925_102_268_520_4,
                0.524_948_541_321_073,
                1.124_108_831_045_040_4,
                0.427_287_619_443_187_4,
                -0.172_022_210_701_554_93,
            ],
            [
                -9.915_688_506_951_71,
                -0.968_994_459_411_515_4,
                3.043_803_724_297_845_3,
                -24.495_224_566_215_796,
                20.176_138_334_709_044,
                15.980_663_614_246_51,
                -6.789_040_303_419_874,
                -6.710_236_069_923_372,
            ],
            [
                11.419_903_575_922_262,
                2.887_964_514_613_699_4,
                72.921_379_959_960_29,
                80.125_118_346_226_43,
                -52.072_871_366_152_654,
                -59.789_936_252_667_29,
                -0.155_826_842_827_519_13,
                4.883_087_185_713_722,
            ],
        ],
    }
};

/// Step-size ratio limits and safety factor of `rodas.f` (`FAC1 = 5`, `FAC2 = 1/6`,
/// `SAFE = 0.9`): `0.2 ≤ h_new/h ≤ 6`.
const SHRINK_MIN: f64 = 0.2;
/// The tableaus of this module.
pub const TABLEAUS: [&Tableau; 3] = [&RODAS4, &RODAS4P2, &RODAS5P];
const GROW_MAX: f64 = 6.0;
const SAFETY: f64 = 0.9;

/// Factor applied to the step after a non-finite result or a singular iteration matrix.
const NON_FINITE_SHRINK: f64 = 0.25;

/// Largest system the native methods take: the work arrays are sized at compile time (`N`
/// states), which lets the compiler unroll the small loops of the LU and the stages.
pub const MAX_DIM: usize = 12;

/// Factorises `a` in place into `L U` with partial pivoting (`piv[k]`: the row swapped into
/// row `k`); the diagonal of `U` is stored inverted, so that the solves multiply instead of
/// divide (the back substitution is a serial chain: a division's latency per row). Returns
/// `false` if a pivot is zero or not finite.
pub fn lu_factor<const N: usize>(a: &mut [[f64; N]; N], piv: &mut [usize; N]) -> bool {
    for k in 0..N {
        let mut p = k;
        let mut best = a[k][k].abs();
        for (i, row) in a.iter().enumerate().skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        piv[k] = p;
        a.swap(k, p);
        let pivot = a[k];
        let inv = 1.0 / pivot[k];
        a[k][k] = inv;
        for row in a.iter_mut().skip(k + 1) {
            let l = row[k] * inv;
            row[k] = l;
            for j in k + 1..N {
                row[j] -= l * pivot[j];
            }
        }
    }
    true
}

/// Solves `L U x = P b` in place with the factors of [`lu_factor`].
pub fn lu_solve<const N: usize>(lu: &[[f64; N]; N], piv: &[usize; N], b: &mut [f64; N]) {
    for k in 0..N {
        b.swap(k, piv[k]);
    }
    for i in 1..N {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i][j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for j in i + 1..N {
            s -= lu[i][j] * b[j];
        }
        b[i] = s * lu[i][i];
    }
}

/// Weighted RMS norm `sqrt(mean((v_i / sk_i)²))`, `sk_i = atol_i + rtol · max(|a_i|, |b_i|)`.
#[inline]
fn error_norm<const N: usize>(
    v: &[f64; N],
    a: &[f64; N],
    b: &[f64; N],
    atol: &[f64; N],
    rtol: f64,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..N {
        let e = v[i] / (atol[i] + rtol * a[i].abs().max(b[i].abs()));
        sum += e * e;
    }
    (sum / N as f64).sqrt()
}

/// Work arrays of one integration, on the stack: nothing is allocated while stepping.
struct Work<const N: usize> {
    /// State at the step start, and the new state.
    y: [f64; N],
    y_new: [f64; N],
    /// `f(t, y)` and `∂f/∂t` at the step start.
    f0: [f64; N],
    f_t: [f64; N],
    /// Argument of the last stage evaluated.
    arg: [f64; N],
    /// Stage solutions `U_i`.
    u: [[f64; N]; MAX_STAGES],
    /// Jacobian at the step start (row-major), and the LU factors of `W`.
    jac: [[f64; N]; N],
    lu: [[f64; N]; N],
    piv: [usize; N],
    /// Dense-output coefficients `K₁, K₂, K₃` of the last accepted step.
    dense: [[f64; N]; 3],
}

impl<const N: usize> Work<N> {
    fn new() -> Self {
        Self {
            y: [0.0; N],
            y_new: [0.0; N],
            f0: [0.0; N],
            f_t: [0.0; N],
            arg: [0.0; N],
            u: [[0.0; N]; MAX_STAGES],
            jac: [[0.0; N]; N],
            lu: [[0.0; N]; N],
            piv: [0; N],
            dense: [[0.0; N]; 3],
        }
    }
}

/// Integrates `system` with the Rosenbrock method `tab` from `t0` (state `y0`) to `t_end`,
/// emitting every output time of `outputs` (increasing) from the dense output of the step
/// that contains it; arguments as [`crate::integrator::solve`], which validates them and
/// calls this for the native methods. At most [`MAX_DIM`] states.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve<S: OdeSystem + ?Sized, I: Iterator<Item = f64>>(
    tab: &'static Tableau,
    system: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    outputs: &mut std::iter::Peekable<I>,
    atol: &[f64],
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    macro_rules! sized {
        ($($n:literal)*) => {
            match y0.len() {
                $($n => solve_n::<$n, S, I>(
                    tab, system, t0, y0, t_end, outputs, atol, options, sink,
                ),)*
                n => Err(SimError::Setting {
                    field: "method",
                    value: n as f64,
                    allowed: format!(
                        "a system of at most {MAX_DIM} states for {} (use Bdf)",
                        tab.name
                    ),
                }),
            }
        };
    }
    sized!(1 2 3 4 5 6 7 8 9 10 11 12)
}

/// [`solve`] for a system of `N` states.
#[allow(clippy::too_many_arguments)]
fn solve_n<const N: usize, S: OdeSystem + ?Sized, I: Iterator<Item = f64>>(
    tab: &'static Tableau,
    system: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    outputs: &mut std::iter::Peekable<I>,
    atol: &[f64],
    options: &SolverOptions,
    sink: &mut Sink<'_>,
) -> Result<SolverStats, SimError> {
    let rtol = options.rtol;
    let atol: [f64; N] = std::array::from_fn(|i| atol[i]);
    let h_max = options.max_step.unwrap_or(f64::INFINITY).min(t_end - t0);
    let mut st = SolverStats::default();
    let mut w = Work::<N>::new();
    let mut out = [0.0; N];

    let mut t = t0;
    w.y.copy_from_slice(y0);
    system.rhs(t, &w.y, &mut w.f0);
    st.rhs_evals += 1;
    let mut h = initial_step(system, t, &mut w, &atol, rtol, h_max, tab.order, &mut st);

    // outputs at the start
    while let Some(&to) = outputs.peek() {
        if to > t0 {
            break;
        }
        sink(to, y0)?;
        outputs.next();
    }

    // the controller's exponent: the error estimate is of order p − 1, its size ∝ h^p
    let expo = 1.0 / f64::from(tab.order);
    // Gustafsson's predictive controller: step and error of the last accepted step
    let mut h_acc = h;
    let mut err_acc = 1.0;
    let mut rejected_last = false;
    while t < t_end {
        if st.steps >= options.max_steps as u64 {
            return Err(SimError::Integrator {
                time: t,
                reason: format!("more than max_steps = {} steps needed", options.max_steps),
            });
        }
        // Jacobian and ∂f/∂t at the step start, kept through rejections
        st.jac_evals += 1;
        if !system.jacobian_and_time_derivative(t, &w.y, w.jac.as_flattened_mut(), &mut w.f_t) {
            // forward difference, as in rodas.f
            let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
            let mut f1 = [0.0; N];
            system.rhs(t + dt, &w.y, &mut f1);
            st.rhs_evals += 1;
            for i in 0..N {
                w.f_t[i] = (f1[i] - w.f0[i]) / dt;
            }
        }

        loop {
            // the step: never over max_step, stretched to the end if that is close
            let left = t_end - t;
            h = h.min(h_max);
            let last = left <= h_max && h * 1.0001 >= left;
            if last {
                h = left;
            }
            if h <= 10.0 * f64::EPSILON * t.abs().max(h_max.min(1.0)) {
                return Err(SimError::Integrator {
                    time: t,
                    reason: format!("step size underflow (h = {h:e} s)"),
                });
            }

            let ok = attempt(tab, system, t, h, &mut w, &mut st);
            let err = if ok {
                error_norm(&w.u[tab.stages - 1], &w.y, &w.y_new, &atol, rtol)
            } else {
                f64::NAN
            };
            if !(err.is_finite() && w.y_new.iter().all(|v| v.is_finite())) {
                // a singular iteration matrix or a non-finite result: retry smaller
                st.rejected_steps += 1;
                rejected_last = true;
                h *= NON_FINITE_SHRINK;
                continue;
            }
            // h_new = h / fac, fac = clamp(err^(1/p) / SAFETY, 1/6, 5)
            let mut fac = (err.powf(expo) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
            if err > 1.0 {
                st.rejected_steps += 1;
                rejected_last = true;
                h /= fac;
                continue;
            }
            // dense output of the step
            dense_coefficients(tab, &mut w);
            let output_inside = outputs.peek().is_some_and(|&to| to < t + h);
            if output_inside {
                let e = dense_error(system, t, h, &mut w, &atol, rtol, &mut st);
                if e > 1.0 {
                    st.rejected_steps += 1;
                    rejected_last = true;
                    h /= (e.powf(expo) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
                    continue;
                }
                let q = (e.powf(expo) / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN);
                fac = fac.max(q);
            }
            if st.steps > 0 {
                let gus = (h_acc / h) * (err * err / err_acc).powf(expo) / SAFETY;
                fac = fac.max(gus.clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MIN));
            }
            h_acc = h;
            err_acc = err.max(1e-2);
            st.steps += 1;

            let t_old = t;
            t = if last { t_end } else { t + h };
            let y_old = w.y;
            w.y = w.y_new;
            system.check_step(t, &w.y)?;
            while let Some(&to) = outputs.peek() {
                if to > t {
                    break;
                }
                let th = ((to - t_old) / (t - t_old)).clamp(0.0, 1.0);
                for i in 0..N {
                    let k = w.dense[0][i] + th * (w.dense[1][i] + th * w.dense[2][i]);
                    // = (1 − θ) y₀ + θ (y₁ + (1 − θ) K), written so that a state at rest
                    // (y₁ = y₀, K = 0) is reproduced exactly
                    out[i] = y_old[i] + th * ((w.y[i] - y_old[i]) + (1.0 - th) * k);
                }
                sink(to, &out)?;
                outputs.next();
            }
            let mut h_new = h / fac;
            if rejected_last {
                h_new = h_new.min(h);
            }
            rejected_last = false;
            h = h_new;
            if t < t_end {
                system.rhs(t, &w.y, &mut w.f0);
                st.rhs_evals += 1;
            }
            break;
        }
    }
    Ok(st)
}

/// The dense-output coefficients `K₁, K₂, K₃` of the step just computed.
fn dense_coefficients<const N: usize>(tab: &Tableau, w: &mut Work<N>) {
    for (k, weights) in tab.dense.iter().enumerate() {
        let mut d = [0.0; N];
        for (j, &c) in weights[..tab.stages].iter().enumerate() {
            if c != 0.0 {
                for i in 0..N {
                    d[i] += c * w.u[j][i];
                }
            }
        }
        w.dense[k] = d;
    }
}

/// Error estimate of the dense output at the middle of the step, in the norm of the step
/// error: the residual `r = f(t + h/2, y(½)) − ẏ(½)` of the interpolant, mapped to a state
/// error by the iteration matrix, `W⁻¹ r` (≈ `r/λ` for a stiff component, `hγ r` for a
/// slow one), as in Steinebach's residual control of Rodas5P (`Rodas5Pr`). One right-hand
/// side and one solve per step.
fn dense_error<const N: usize, S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    h: f64,
    w: &mut Work<N>,
    atol: &[f64; N],
    rtol: f64,
    st: &mut SolverStats,
) -> f64 {
    // y(θ) = y₀ + θ (Δ + (1 − θ) K(θ)), K(θ) = K₁ + θ K₂ + θ² K₃, Δ = y₁ − y₀; at θ = ½:
    // y = y₀ + Δ/2 + (K₁ + K₂/2 + K₃/4)/4, dy/dθ = Δ + (K₂ + K₃)/4
    let [k1, k2, k3] = w.dense;
    let mut y_mid = [0.0; N];
    let mut r = [0.0; N];
    for i in 0..N {
        let d = w.y_new[i] - w.y[i];
        y_mid[i] = w.y[i] + 0.5 * d + 0.25 * (k1[i] + 0.5 * k2[i] + 0.25 * k3[i]);
        r[i] = (d + 0.25 * (k2[i] + k3[i])) / h;
    }
    let mut f = [0.0; N];
    system.rhs(t + 0.5 * h, &y_mid, &mut f);
    st.rhs_evals += 1;
    for i in 0..N {
        r[i] = f[i] - r[i];
    }
    lu_solve(&w.lu, &w.piv, &mut r);
    error_norm(&r, &w.y, &y_mid, atol, rtol)
}

/// One step of size `h` from `(t, w.y)` with `w.f0`, `w.jac`, `w.f_t` of that point: fills
/// the stages `w.u` and `w.y_new`. Returns `false` if the iteration matrix is singular.
fn attempt<const N: usize, S: OdeSystem + ?Sized>(
    tab: &Tableau,
    system: &S,
    t: f64,
    h: f64,
    w: &mut Work<N>,
    st: &mut SolverStats,
) -> bool {
    // W = I/(hγ) − J
    let fac = 1.0 / (h * tab.gamma);
    for i in 0..N {
        for j in 0..N {
            w.lu[i][j] = -w.jac[i][j];
        }
        w.lu[i][i] += fac;
    }
    st.lu_factorizations += 1;
    if !lu_factor(&mut w.lu, &mut w.piv) {
        return false;
    }
    let inv_h = 1.0 / h;
    for s in 0..tab.stages {
        let mut us = [0.0; N];
        if s == 0 {
            us = w.f0;
        } else {
            let mut arg = w.y;
            for j in 0..s {
                let a = tab.a[s][j];
                if a != 0.0 {
                    for i in 0..N {
                        arg[i] += a * w.u[j][i];
                    }
                }
            }
            system.rhs(t + tab.alpha[s] * h, &arg, &mut us);
            st.rhs_evals += 1;
            for j in 0..s {
                let c = tab.c[s][j] * inv_h;
                for i in 0..N {
                    us[i] += c * w.u[j][i];
                }
            }
            w.arg = arg;
        }
        if tab.gamma_i[s] != 0.0 {
            let hd = h * tab.gamma_i[s];
            for i in 0..N {
                us[i] += hd * w.f_t[i];
            }
        }
        lu_solve(&w.lu, &w.piv, &mut us);
        w.u[s] = us;
    }
    // y₁ = (argument of the last stage) + U_s
    let last = &w.u[tab.stages - 1];
    for i in 0..N {
        w.y_new[i] = w.arg[i] + last[i];
    }
    true
}

/// Starting step after Hairer, Nørsett & Wanner, *Solving ODEs I*, Sect. II.4: the step for
/// which an explicit Euler step would make a local error of 1 % of the tolerance, with one
/// extra right-hand side, capped by `h_max`.
#[allow(clippy::too_many_arguments)]
fn initial_step<const N: usize, S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    w: &mut Work<N>,
    atol: &[f64; N],
    rtol: f64,
    h_max: f64,
    order: u32,
    st: &mut SolverStats,
) -> f64 {
    let y = w.y;
    let norm = |v: &[f64; N]| {
        let mut s = 0.0;
        for i in 0..N {
            let e = v[i] / (atol[i] + rtol * y[i].abs());
            s += e * e;
        }
        (s / N as f64).sqrt()
    };
    let d0 = norm(&w.y);
    let d1 = norm(&w.f0);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(h_max);
    let mut arg = [0.0; N];
    for i in 0..N {
        arg[i] = w.y[i] + h0 * w.f0[i];
    }
    let mut f1 = [0.0; N];
    system.rhs(t + h0, &arg, &mut f1);
    st.rhs_evals += 1;
    for i in 0..N {
        f1[i] -= w.f0[i];
    }
    let d2 = norm(&f1) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / f64::from(order + 1))
    };
    let h = (100.0 * h0).min(h1).min(h_max);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6f64.min(h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        // a zero in the top-left corner forces a row swap
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 3.0];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum());
        let mut b = b;
        let mut lu = a;
        let mut piv = [0; 3];
        assert!(lu_factor(&mut lu, &mut piv));
        lu_solve(&lu, &piv, &mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
    }

    #[test]
    fn lu_reports_a_singular_matrix() {
        let mut a = [[1.0, 2.0], [2.0, 4.0]];
        assert!(!lu_factor(&mut a, &mut [0; 2]));
    }

    /// `y' = λ y`, the test equation of the stability function.
    struct Linear(f64);
    impl OdeSystem for Linear {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = self.0 * y[0];
        }
        fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut [f64]) {
            jac[0] = self.0;
        }
    }

    /// One step of size 1 on `y' = z y` from `y = 1`: the stability function `R(z)`.
    fn stability(tab: &'static Tableau, z: f64) -> f64 {
        let sys = Linear(z);
        let mut w = Work::<1>::new();
        w.y[0] = 1.0;
        w.f0[0] = z;
        w.jac[0][0] = z;
        assert!(attempt(
            tab,
            &sys,
            0.0,
            1.0,
            &mut w,
            &mut SolverStats::default()
        ));
        w.y_new[0]
    }

    #[test]
    fn the_stability_functions_have_the_order_and_vanish_at_infinity() {
        for tab in TABLEAUS {
            // R(z) − e^z = O(z^(p+1)): halving z divides the error by at least 2^(p+1)
            // (Rodas5P's R matches e^z one order further than required)
            let (z1, z2) = (-0.2, -0.1);
            let e1 = (stability(tab, z1) - z1.exp()).abs();
            let e2 = (stability(tab, z2) - z2.exp()).abs();
            let order = (e1 / e2).log2() - 1.0;
            assert!(
                order > f64::from(tab.order) - 0.3 && order < f64::from(tab.order) + 1.3,
                "{}: order {order}",
                tab.name
            );
            // L-stable (stiffly accurate): R(−∞) = 0, and |R| < 1 on the negative axis
            assert!(stability(tab, -1e12).abs() < 1e-9, "{}", tab.name);
            for z in [-0.5, -2.0, -10.0, -100.0] {
                assert!(stability(tab, z).abs() < 1.0, "{} at {z}", tab.name);
            }
        }
    }
}
