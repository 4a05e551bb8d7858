//! The coefficients of the native Rosenbrock methods: [`RODAS4`], [`RODAS4P2`] and
//! [`RODAS5P`], in the transformed variables `U_i = h Σ_j γ_ij k_j` of Hairer & Wanner,
//! *Solving ODEs II*, Sect. IV.7 (see [`Tableau`]).

// The coefficients keep every digit as published, even where the last is below f64's
// resolution.
#![allow(clippy::excessive_precision)]

/// Largest number of stages of the tableaus below.
pub const MAX_STAGES: usize = 8;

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

/// The tableaus of this module.
pub const TABLEAUS: [&Tableau; 3] = [&RODAS4, &RODAS4P2, &RODAS5P];
