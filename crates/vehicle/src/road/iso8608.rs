//! Random road profiles of the ISO 8608 roughness classes.
//!
//! # Model
//!
//! The displacement power spectral density (one-sided, against spatial frequency n
//! [cycles/m]) is `G_d(n) = G_d(n0) (n / n0)^(−w)` with `n0 = 0.1 cycles/m` and waviness
//! `w` (2 in ISO 8608). The class value of `G_d(n0)` is the class's **geometric mean** (A: 16e-6
//! m³ … H: 262144e-6 m³); the class limits are half and double that, and taking the upper limit
//! as the class value would double the variance.
//!
//! The profile is synthesised as a sum of N cosines with random phases,
//! `h(s) = Σ A_i cos(2π n_i s + φ_i)`, `A_i = sqrt(2 G_d(n_i) Δn)`, at the band midpoints
//! `n_i = n_min + (i + 1/2) Δn`, where `N = ceil((n_max − n_min) · length)` and
//! `Δn = (n_max − n_min) / N` (≤ 1/length, so the profile does not repeat within the road).
//! The phases are `φ_i = ((u_i >> 11) · 2^−53) · 2π`, `u_i` the successive `next_u64` of a
//! `ChaCha8Rng` seeded with `seed_from_u64(seed)`. The variance of the sum is
//! `Σ A_i²/2 = Σ G_d(n_i) Δn`, the midpoint rule for `∫ G_d dn` over the band
//! ([`Iso8608Road::variance_theory`]).
//!
//! # Evaluation
//!
//! A sum of thousands of cosines per call is too slow inside an ODE right-hand side, so the
//! road tabulates, at construction, the height and slope of the sum on a uniform grid of spacing
//! `ds = 1/(K Δn) ≤ 1/(16 n_max)`, K the power of two at or above `16 n_max / Δn`, over
//! [0, length] (`points = min(ceil(length/ds) + 1, K + 1)` grid points `s = k ds`). With
//! `f0 = n_min + Δn/2`, so that `n_i = f0 + i Δn`, and `c_i = A_i e^{iφ_i}`, the sum at a grid
//! point is
//!
//! `h(k ds) = Re[e^{i 2π f0 k ds} X_k]`, `X_k = Σ_{i<N} c_i e^{i 2π i k / K}`,
//!
//! and the slope `h'(k ds)` the same with `c_i · i 2π n_i` in place of `c_i`. `X` is the
//! length-K inverse DFT of the coefficients, of which only the first N are non-zero (K > 16 N
//! by the grid rule above), and `X_k` repeats with period K (`k = K`, the point at s = length
//! when `points = K + 1`, uses `X_0`).
//!
//! **Polyphase construction.** Let L be the power of two at or above N, but at most K, and
//! `M = K / L` (16 at the default band). Writing `k mod K = M j + r` with `j < L`,
//! `r < M`, and using `e^{i 2π i M j / K} = e^{i 2π i j / L}`:
//!
//! `X_{Mj+r} = Σ_{i<N} (c_i e^{i 2π i r / K}) e^{i 2π i j / L}`.
//!
//! So for each of the M residues r the coefficients are multiplied by the twiddle
//! `e^{i 2π i r / K}` (its angle `2π ((i r) mod K) / K` formed from the integer product, K a
//! power of two, so no error accumulates over i or r), and one length-L inverse FFT (this module's
//! radix-2 `inverse_dft`) gives the grid points with `k mod K ≡ r (mod M)`; heights and slopes
//! are done in the same pass. Coefficients i ≥ L are folded onto `i mod L` (only when N > K,
//! which the grid rule excludes); with M = 1 this is exactly one length-K FFT. Time
//! O(M · L log L) = O(K log N) and scratch O(N): four f64 arrays of L, L/2 twiddles and the N
//! coefficients `c_i`, about 13.7 MB for 72 km (a full length-K FFT needed four f64 arrays of
//! K plus K/2 twiddles, 168 MB). The twiddles and the carrier `e^{i 2π f0 s}` come from
//! `libm`'s pure-Rust `cos`/`sin`, and everything else is IEEE-754 `+ − ×` in a fixed order, so
//! the table, like the phases, is bit-for-bit the same on every platform. Before it is stored
//! the f64 result agrees with a single length-K FFT to 2e-15 of σ (and of the RMS slope), and
//! with the direct sum ([`Iso8608Road::exact`]) to 3e-13 σ (slopes: 1.3e-12 of their RMS on
//! 300 m), the direct sum's own rounding of its arguments `2π n_i s` (checked by the tests).
//!
//! **The table is stored in f32** (heights [m] and slopes [–], 8 bytes per grid point; the
//! interpolation converts them to f64 exactly and works in f64). Rounding to f32 changes a value
//! by at most 2^−24 ≈ 6e-8 of itself: below 2.4e-7 σ for heights up to 4 σ, i.e. under 4 nm
//! for class C (σ = 15 mm), physically irrelevant, and a fifth of the cubic Hermite
//! interpolation error between the grid points (1.15e-6 σ with an f64 table, 1.14e-6 σ with
//! the f32 one; slopes 2.16e-4 and 2.17e-4 of their RMS, printed by
//! `iso_interpolation_agrees_with_the_direct_sum` in `crates/vehicle/tests/roads.rs`). It
//! halves the table: a road costs 8 B/ds of table per metre, 0.36–0.72 MB per km at the
//! default n_max = 2.83 cycles/m (ds between 1/(32 n_max) and 1/(16 n_max) as K rounds up to a
//! power of two), plus 24 B per cosine (68 kB per km) for the components kept for
//! [`Iso8608Road::exact`].
//!
//! A call of [`Road::profile`] is then a cubic Hermite interpolation on the tabulated heights
//! and slopes: O(1) and C¹, within about 1e-5 of the amplitude of the highest component of the
//! sum.
//!
//! **Measured** (class C, seed 1, 72 020 m: the road of a one-hour drive at 20 m/s, N = 203 025,
//! L = 2^18, K = 2^22, M = 16, 4 194 293 points;
//! `cargo build --release -p qcar-vehicle --example iso_road_build` then
//! `/usr/bin/time -v target/release/examples/iso_road_build 72020 5`, "Maximum resident set
//! size", which is in KiB; a shared 2-core machine): peak RSS 52 936 KiB = 54.2 MB,
//! construction 0.50–0.63 s; with one length-K FFT and an f64 table it was 236 292 KiB =
//! 242 MB and 1.06–1.38 s. Of this, the table is 33.6 MB (466 kB per km), the scratch 13.7 MB,
//! the components 4.9 MB. A one-hour drive at 1 kHz with MCAP logging (`qcar run` on
//! `scenarios/iso_c_20ms.json` with `"length_m": 72020` and `"duration_s": 3600`) peaks at
//! 57 196 KiB = 58.6 MB instead of 246 MB. At [`MAX_GRID_POINTS`] (741 km): 437.9 MB, 6.5 s.
//!
//! Outside [0, length] the profile holds the height of the nearer end with slope 0; callers are
//! expected to keep the distance within the road length.

use std::f64::consts::TAU;

use damper::{Cancel, InvalidValue};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::{Road, hermite};
use crate::error::check_positive;

/// Reference spatial frequency n0 of ISO 8608 [cycles/m].
pub const N0_PER_M: f64 = 0.1;

/// The largest FFT length K, and so (up to the one point at s = length) the largest
/// interpolation table, an [`Iso8608Road`] may build: 2^25 grid points. The table takes 8 bytes
/// per point (f32 height and slope: 268 MB at the limit); the polyphase construction needs O(N)
/// scratch besides (40 bytes per point of its length-L FFT, L < 2N, and 16 per cosine: 56–96
/// bytes per cosine, 117 MB at the limit), and the road keeps its N components (24 bytes each,
/// 50 MB). At the default `n_max_per_m` of 2.83 cycles/m this allows
/// roads up to about 741 km (K ≈ 16 n_max · length), ten hours at 20 m/s.
pub const MAX_GRID_POINTS: usize = 1 << 25;

/// An ISO 8608 road class, written `"A"` … `"H"` in scenario files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
pub enum Iso8608Class {
    /// Class A (very good), G_d(n0) = 16e-6 m³.
    A,
    /// Class B (good), G_d(n0) = 64e-6 m³.
    B,
    /// Class C (average), G_d(n0) = 256e-6 m³.
    C,
    /// Class D (poor), G_d(n0) = 1024e-6 m³.
    D,
    /// Class E (very poor), G_d(n0) = 4096e-6 m³.
    E,
    /// Class F, G_d(n0) = 16384e-6 m³.
    F,
    /// Class G, G_d(n0) = 65536e-6 m³.
    G,
    /// Class H, G_d(n0) = 262144e-6 m³.
    H,
}

impl Iso8608Class {
    /// All classes, A to H.
    pub const ALL: [Self; 8] = [
        Self::A,
        Self::B,
        Self::C,
        Self::D,
        Self::E,
        Self::F,
        Self::G,
        Self::H,
    ];

    /// The class's geometric-mean displacement PSD at n0 = 0.1 cycles/m, G_d(n0) [m³]
    /// (A = 16e-6, each further class ×4, H = 262144e-6). The class limits are half and
    /// double this value.
    pub fn gd_n0(self) -> f64 {
        match self {
            Self::A => 16e-6,
            Self::B => 64e-6,
            Self::C => 256e-6,
            Self::D => 1024e-6,
            Self::E => 4096e-6,
            Self::F => 16384e-6,
            Self::G => 65536e-6,
            Self::H => 262144e-6,
        }
    }
}

/// Description of an ISO 8608 random road, as read from a scenario file (`"type": "iso8608"`
/// in a [`RoadSpec`](crate::road::RoadSpec)).
///
/// Give exactly one of `class` and `gd_n0_m3`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Iso8608Spec {
    /// Roughness class `"A"` … `"H"`, which sets G_d(n0) to the class's geometric mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub class: Option<Iso8608Class>,
    /// Explicit displacement PSD at n0 = 0.1 cycles/m, G_d(n0) [m³], finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1e-9, max = 1.0))]
    pub gd_n0_m3: Option<f64>,
    /// Waviness w [–], the PSD's exponent (default 2, as ISO 8608), finite and > 0.
    #[serde(default = "default_waviness")]
    #[schemars(range(min = 0.5, max = 5.0))]
    pub waviness: f64,
    /// Lower spatial frequency of the synthesised band n_min [cycles/m] (default 0.011),
    /// finite and > 0.
    #[serde(default = "default_n_min")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_N_PER_M))]
    pub n_min_per_m: f64,
    /// Upper spatial frequency of the synthesised band n_max [cycles/m] (default 2.83),
    /// finite and > n_min.
    #[serde(default = "default_n_max")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_N_PER_M))]
    pub n_max_per_m: f64,
    /// Length of the road [m], finite and > 0; the profile is tabulated over [0, length].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::road::MAX_DISTANCE_M))]
    pub length_m: f64,
    /// Seed of the phase generator (default 0): the same seed gives a bit-identical road.
    #[serde(default)]
    pub seed: u64,
}

/// Highest spatial frequency of the band [cycles/m]: 1000, a shortest wavelength of 1 mm
/// ([`crate::road::MIN_FEATURE_LENGTH_M`]).
pub const MAX_N_PER_M: f64 = 1.0 / crate::road::MIN_FEATURE_LENGTH_M;

fn default_waviness() -> f64 {
    2.0
}

fn default_n_min() -> f64 {
    0.011
}

fn default_n_max() -> f64 {
    2.83
}

/// Sizes derived from a valid spec.
#[derive(Debug, Clone, Copy)]
struct Plan {
    /// G_d(n0) [m³].
    gd_n0: f64,
    /// Number of cosines N.
    components: usize,
    /// Frequency spacing Δn [cycles/m].
    dn: f64,
    /// FFT length K (a power of two); the grid period is K ds = 1/Δn.
    fft_len: usize,
    /// Grid spacing ds = 1/(K Δn) [m].
    ds: f64,
    /// Number of tabulated grid points, covering [0, length].
    points: usize,
}

impl Iso8608Spec {
    /// A road of `class` and length `length_m` [m] with the ISO defaults (w = 2, band
    /// 0.011–2.83 cycles/m) and seed 0.
    pub fn new(class: Iso8608Class, length_m: f64) -> Self {
        Self {
            class: Some(class),
            gd_n0_m3: None,
            waviness: default_waviness(),
            n_min_per_m: default_n_min(),
            n_max_per_m: default_n_max(),
            length_m,
            seed: 0,
        }
    }

    /// Checks the description (cheap; nothing is synthesised).
    ///
    /// # Errors
    ///
    /// A [`InvalidValue`] naming the first invalid field, its value and what is allowed.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        self.plan().map(|_| ())
    }

    /// Validates and derives the sizes of the synthesis.
    fn plan(&self) -> Result<Plan, InvalidValue> {
        let one_of = "exactly one of `class` (\"A\" … \"H\") and `gd_n0_m3` (finite and > 0 [m³])";
        let gd_n0 = match (self.class, self.gd_n0_m3) {
            (Some(class), None) => class.gd_n0(),
            (None, Some(gd)) => {
                check_positive("gd_n0_m3", gd, "[m³]")?;
                // class A's 16e-6 to beyond class H's 16384e-6 m³ by some 100 times each way
                if !(1e-9..=1.0).contains(&gd) {
                    return Err(InvalidValue::new(
                        "gd_n0_m3",
                        damper::error::positive_value(gd),
                        "a displacement PSD at n0 from 1e-9 to 1 m³ (ISO 8608 class A is 16e-6, \
                         class H 16384e-6)",
                    ));
                }
                gd
            }
            (Some(class), Some(gd)) => {
                return Err(InvalidValue::new(
                    "gd_n0_m3",
                    format!("{gd} together with class = \"{class:?}\""),
                    one_of,
                ));
            }
            (None, None) => {
                return Err(InvalidValue::new(
                    "class",
                    "missing (and no gd_n0_m3)",
                    one_of,
                ));
            }
        };
        check_positive("waviness", self.waviness, "[–]")?;
        if !(0.5..=5.0).contains(&self.waviness) {
            return Err(InvalidValue::new(
                "waviness",
                damper::error::positive_value(self.waviness),
                "a waviness from 0.5 to 5 (ISO 8608's is 2; measured roads 1.5 to 3.5)",
            ));
        }
        check_positive("n_min_per_m", self.n_min_per_m, "[cycles/m]")?;
        let (n_min, n_max, length) = (self.n_min_per_m, self.n_max_per_m, self.length_m);
        if !(n_max.is_finite() && n_max > n_min) {
            return Err(InvalidValue::new(
                "n_max_per_m",
                n_max,
                format!("finite and > n_min_per_m = {n_min} [cycles/m]"),
            ));
        }
        if n_max > MAX_N_PER_M {
            return Err(InvalidValue::new(
                "n_max_per_m",
                damper::error::positive_value(n_max),
                format!(
                    "a spatial frequency of at most {MAX_N_PER_M} cycles/m (a shortest \
                     wavelength of 1 mm, the shortest road feature)"
                ),
            ));
        }
        check_positive("length_m", length, "[m]")?;
        let band = n_max - n_min;
        let components = (band * length).ceil();
        if components < 1.0 {
            return Err(InvalidValue::new(
                "length_m",
                length,
                format!(
                    "long enough for at least one component: (n_max_per_m − n_min_per_m) · \
                     length_m = {} must be > 0",
                    band * length
                ),
            ));
        }
        let dn = band / components;
        let needed = (16.0 * n_max / dn).ceil();
        let max = MAX_GRID_POINTS as f64;
        if needed.is_nan() || needed > max {
            return Err(InvalidValue::new(
                "length_m",
                length,
                format!(
                    "<= about {:.0} [m] with n_max_per_m = {n_max} (the interpolation table, \
                     spacing <= 1/(16 n_max), is limited to {MAX_GRID_POINTS} points, 8 bytes \
                     each; this road needs {needed})",
                    max / (16.0 * n_max)
                ),
            ));
        }
        // `needed` is a whole number in [16, 2^25] here, so the casts are exact.
        let fft_len = (needed as usize).next_power_of_two();
        let (ds, points) = grid(dn, fft_len, length);
        Ok(Plan {
            gd_n0,
            components: components as usize,
            dn,
            fft_len,
            ds,
            points,
        })
    }
}

/// The grid of an FFT length `fft_len` = K for frequency spacing `dn` = Δn [cycles/m] over a road
/// of `length` [m]: spacing `ds = 1/(K Δn)` [m] and the number of grid points 0 ..=
/// ceil(length/ds), at most K + 1 (length <= 1/Δn = K ds).
fn grid(dn: f64, fft_len: usize, length: f64) -> (f64, usize) {
    let ds = 1.0 / (fft_len as f64 * dn);
    let points = ((length / ds).ceil() as usize + 1).min(fft_len + 1);
    (ds, points)
}

/// One cosine of the sum.
#[derive(Debug, Clone, Copy)]
struct Component {
    /// Spatial frequency n_i [cycles/m].
    n: f64,
    /// Amplitude A_i [m].
    amplitude: f64,
    /// Phase φ_i [rad], in [0, 2π).
    phase: f64,
}

/// Cosines summed between two polls of the cancellation flag in [`synthesise`] (about a
/// millisecond of work).
const CANCEL_POLL: usize = 1 << 16;

/// A synthesised ISO 8608 road (see the module docs for the method).
#[derive(Debug, Clone)]
pub struct Iso8608Road {
    /// G_d(n0) [m³].
    gd_n0: f64,
    /// Waviness w [–].
    waviness: f64,
    /// Band [n_min, n_max] [cycles/m].
    band: (f64, f64),
    /// Road length [m].
    length: f64,
    /// The cosines of the sum.
    components: Vec<Component>,
    /// Grid spacing ds [m], and 1/ds [1/m] (the grid index of a distance is a product).
    ds: f64,
    inv_ds: f64,
    /// Heights [m] at s = k ds, in f32 (see the module docs: 6e-8 relative, nanometres).
    height: Vec<f32>,
    /// Slopes [–] at s = k ds, in f32.
    slope: Vec<f32>,
    /// Interpolated height at s = length [m], held beyond it.
    end_height: f64,
}

impl Iso8608Road {
    /// Validates `spec`, draws the phases and tabulates the profile.
    ///
    /// # Errors
    ///
    /// A [`InvalidValue`] naming the first invalid field of `spec`, its value and what is allowed.
    pub fn new(spec: &Iso8608Spec) -> Result<Self, InvalidValue> {
        Self::new_cancellable(spec, &Cancel::never())?
            .ok_or_else(|| InvalidValue::new("road", "cancelled", "a road built to the end"))
    }

    /// [`Iso8608Road::new`] that polls `cancel` during the synthesis (once per polyphase
    /// residue, a few milliseconds of work apart) and returns `Ok(None)` once it is raised.
    ///
    /// # Errors
    ///
    /// As [`Iso8608Road::new`].
    pub fn new_cancellable(
        spec: &Iso8608Spec,
        cancel: &Cancel,
    ) -> Result<Option<Self>, InvalidValue> {
        let plan = spec.plan()?;
        let components = draw_components(spec, &plan);
        let Some((height, slope)) = tabulate(&components, spec.n_min_per_m, &plan, cancel) else {
            return Ok(None);
        };
        let mut road = Self {
            gd_n0: plan.gd_n0,
            waviness: spec.waviness,
            band: (spec.n_min_per_m, spec.n_max_per_m),
            length: spec.length_m,
            components,
            ds: plan.ds,
            inv_ds: 1.0 / plan.ds,
            height,
            slope,
            end_height: 0.0,
        };
        road.end_height = road.interpolate(road.length).0;
        Ok(Some(road))
    }

    /// The variance of the road's PSD over its band, `∫ G_d(n) dn` from n_min to n_max [m²],
    /// exact for any waviness (for w = 2: `G_d(n0) n0² (1/n_min − 1/n_max)`). The synthesised
    /// sum has the midpoint-rule value of this integral.
    pub fn variance_theory(&self) -> f64 {
        let (n1, n2) = self.band;
        let w = self.waviness;
        // ∫ n^(−w) dn = n1^(1−w) ln r · expm1(x)/x, r = n2/n1, x = (1−w) ln r; ln r at w = 1.
        let ln_r = libm::log(n2 / n1);
        let x = (1.0 - w) * ln_r;
        let factor = if x == 0.0 { 1.0 } else { libm::expm1(x) / x };
        self.gd_n0 * N0_PER_M * libm::pow(N0_PER_M / n1, w - 1.0) * ln_r * factor
    }

    /// The variance of the synthesised sum, `Σ A_i² / 2` [m²].
    pub fn variance_components(&self) -> f64 {
        self.components
            .iter()
            .map(|c| 0.5 * c.amplitude * c.amplitude)
            .sum()
    }

    /// The number N of cosines in the sum.
    pub fn components(&self) -> usize {
        self.components.len()
    }

    /// The road's displacement PSD `G_d(n) = G_d(n0) (n/n0)^(−w)` [m³] at spatial frequency
    /// `n` [cycles/m] (the model, also outside the synthesised band).
    pub fn gd(&self, n: f64) -> f64 {
        self.gd_n0 * libm::pow(n / N0_PER_M, -self.waviness)
    }

    /// The synthesised band (n_min, n_max) [cycles/m].
    pub fn band(&self) -> (f64, f64) {
        self.band
    }

    /// Length of the road [m].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Spacing of the interpolation grid ds [m] (≤ 1/(16 n_max)).
    pub fn grid_spacing(&self) -> f64 {
        self.ds
    }

    /// The interpolation table: heights [m] and slopes [–] at `s = k ds`, k = 0 … points − 1,
    /// stored in f32 (what [`Road::profile`] interpolates after the exact conversion
    /// `f64::from`; exported for the CVODE benchmark peer, which reads f64, by
    /// `crates/vehicle/examples/export_road.rs`).
    pub fn table(&self) -> (&[f32], &[f32]) {
        (&self.height, &self.slope)
    }

    /// Height [m] and slope [–] of the direct sum of cosines at distance `s` [m], for checks:
    /// O(N) per call, and not held outside [0, length] (the sum repeats after 1/Δn).
    pub fn exact(&self, s: f64) -> (f64, f64) {
        direct_sum(&self.components, s)
    }

    /// Hermite interpolation on the table at s in [0, length], in f64 (the f32 table values
    /// converted exactly).
    fn interpolate(&self, s: f64) -> (f64, f64) {
        let last = self.height.len() - 2;
        let x = s * self.inv_ds;
        // 0 <= x <= points − 1 here; the saturating cast also maps a stray NaN to 0.
        let i = (x.floor() as usize).min(last);
        let t = x - i as f64;
        hermite(
            f64::from(self.height[i]),
            f64::from(self.slope[i]),
            f64::from(self.height[i + 1]),
            f64::from(self.slope[i + 1]),
            self.ds,
            t,
        )
    }
}

impl Road for Iso8608Road {
    /// Interpolated height [m] and slope [–]; before 0 and beyond `length` the end height is
    /// held with slope 0.
    fn profile(&self, s: f64) -> (f64, f64) {
        if s.is_nan() {
            (f64::NAN, f64::NAN)
        } else if s < 0.0 {
            (f64::from(self.height[0]), 0.0)
        } else if s > self.length {
            (self.end_height, 0.0)
        } else {
            self.interpolate(s)
        }
    }

    /// The shortest wavelength of the sum, 1 / n_max.
    fn shortest_feature_m(&self) -> Option<f64> {
        Some(1.0 / self.band.1)
    }
}

/// The N cosines of `spec` for `plan`: `n_i = n_min + (i + 1/2) Δn`,
/// `A_i = sqrt(2 G_d(n_i) Δn)`, `φ_i = ((u_i >> 11) · 2^−53) · 2π` (module docs).
fn draw_components(spec: &Iso8608Spec, plan: &Plan) -> Vec<Component> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    (0..plan.components)
        .map(|i| {
            let n = spec.n_min_per_m + (i as f64 + 0.5) * plan.dn;
            let gd = plan.gd_n0 * libm::pow(n / N0_PER_M, -spec.waviness);
            let phase = ((rng.next_u64() >> 11) as f64) * (1.0 / 9_007_199_254_740_992.0) * TAU;
            Component {
                n,
                amplitude: (2.0 * gd * plan.dn).sqrt(),
                phase,
            }
        })
        .collect()
}

/// Height [m] and slope [–] of the direct sum `Σ A_i cos(2π n_i s + φ_i)` at `s` [m]: O(N).
fn direct_sum(components: &[Component], s: f64) -> (f64, f64) {
    components.iter().fold((0.0, 0.0), |(h, d), c| {
        let k = TAU * c.n;
        let arg = k * s + c.phase;
        (
            h + c.amplitude * libm::cos(arg),
            d - c.amplitude * k * libm::sin(arg),
        )
    })
}

/// The interpolation table: heights [m] and slopes [–] of the sum at s = k ds,
/// k = 0 … points − 1, computed in f64 by [`synthesise`] and stored rounded to the nearest f32;
/// `None` when `cancel` was raised during the synthesis.
fn tabulate(
    components: &[Component],
    n_min: f64,
    plan: &Plan,
    cancel: &Cancel,
) -> Option<(Vec<f32>, Vec<f32>)> {
    let mut height = vec![0.0_f32; plan.points];
    let mut slope = vec![0.0_f32; plan.points];
    let done = synthesise(components, n_min, plan, cancel, |k, h, d| {
        height[k] = h as f32;
        slope[k] = d as f32;
    });
    done.then_some((height, slope))
}

/// Heights [m] and slopes [–] of the sum at s = k ds for every k = 0 … points − 1, in f64,
/// passed to `store(k, height, slope)` (each k once, in the order of the residues r = k mod M),
/// by the polyphase construction of the module docs.
///
/// With n_i = f0 + i Δn, f0 = n_min + Δn/2, ds = 1/(K Δn), `c_i = A_i e^{iφ_i}`:
/// `h(k ds) = Re[e^{i 2π f0 k ds} X_k]`, `X_k = Σ_i c_i e^{i 2π i k / K}`, and the slope
/// likewise with `c_i · i 2π n_i`. For `k mod K = M j + r` (L = min(N.next_power_of_two(), K),
/// M = K / L), `X_{Mj+r}` is entry j of the length-L inverse DFT of `c_i e^{i 2π i r / K}`
/// (folded onto i mod L). Scratch: four f64 arrays of L, L/2 twiddles and the N `c_i`.
/// `cancel` is polled before each residue; returns `false` (the table unfinished) once it
/// is raised, `true` when every k was stored.
fn synthesise(
    components: &[Component],
    n_min: f64,
    plan: &Plan,
    cancel: &Cancel,
    mut store: impl FnMut(usize, f64, f64),
) -> bool {
    let k_len = plan.fft_len;
    let sub_len = components.len().next_power_of_two().min(k_len);
    let phases = k_len / sub_len;
    // c_i = A_i e^{iφ_i}, as (re, im).
    let coefficients: Vec<(f64, f64)> = components
        .iter()
        .map(|c| {
            (
                c.amplitude * libm::cos(c.phase),
                c.amplitude * libm::sin(c.phase),
            )
        })
        .collect();
    let twiddles: Vec<(f64, f64)> = (0..sub_len / 2)
        .map(|j| {
            let angle = TAU * j as f64 / sub_len as f64;
            (libm::cos(angle), libm::sin(angle))
        })
        .collect();
    let (mut hr, mut hi) = (vec![0.0; sub_len], vec![0.0; sub_len]);
    let (mut sr, mut si) = (vec![0.0; sub_len], vec![0.0; sub_len]);
    let f0 = n_min + 0.5 * plan.dn;
    for r in 0..phases {
        if cancel.is_cancelled() {
            return false;
        }
        for buffer in [&mut hr, &mut hi, &mut sr, &mut si] {
            buffer.fill(0.0);
        }
        for (i, (c, &(cr, ci))) in components.iter().zip(&coefficients).enumerate() {
            // a residue of a long road sums millions of cosines: poll within it too
            if i.is_multiple_of(CANCEL_POLL) && cancel.is_cancelled() {
                return false;
            }
            // e^{i 2π i r / K}; i r < L M = K unless folded (then r = 0), so no overflow.
            let angle = TAU * ((i * r) % k_len) as f64 / k_len as f64;
            let (wr, wi) = (libm::cos(angle), libm::sin(angle));
            let k = TAU * c.n;
            // slope coefficient c_i · i 2π n_i
            let (dr, di) = (-k * ci, k * cr);
            let slot = i % sub_len;
            hr[slot] += cr * wr - ci * wi;
            hi[slot] += cr * wi + ci * wr;
            sr[slot] += dr * wr - di * wi;
            si[slot] += dr * wi + di * wr;
        }
        if !(inverse_dft(&mut hr, &mut hi, &twiddles, cancel)
            && inverse_dft(&mut sr, &mut si, &twiddles, cancel))
        {
            return false;
        }
        // k = r, r + M, …; X_k has period K, so k = K (s = length) reads X_0 again.
        for k in (r..plan.points).step_by(phases) {
            let j = (k % k_len) / phases;
            let carrier = TAU * f0 * (k as f64 * plan.ds);
            let (cos, sin) = (libm::cos(carrier), libm::sin(carrier));
            store(k, cos * hr[j] - sin * hi[j], cos * sr[j] - sin * si[j]);
        }
    }
    true
}

/// In-place unnormalised inverse DFT, `X_k = Σ_j x_j e^{+i 2π jk/n}`, by iterative radix-2
/// decimation in time. `re.len() == im.len() == n`, a power of two; `twiddles[j]` =
/// `(cos, sin)(2π j / n)` for j < n/2. `cancel` is polled before each butterfly stage;
/// returns `false` (the transform unfinished) once it is raised.
fn inverse_dft(re: &mut [f64], im: &mut [f64], twiddles: &[(f64, f64)], cancel: &Cancel) -> bool {
    let n = re.len();
    if n < 2 || !n.is_power_of_two() || im.len() != n || twiddles.len() < n / 2 {
        return true;
    }
    let shift = usize::BITS - n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> shift;
        if j > i {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        if cancel.is_cancelled() {
            return false;
        }
        let half = len / 2;
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for j in 0..half {
                let (wr, wi) = twiddles[j * stride];
                let (a, b) = (start + j, start + j + half);
                let xr = re[b] * wr - im[b] * wi;
                let xi = re[b] * wi + im[b] * wr;
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
            }
        }
        len *= 2;
    }
    true
}

#[cfg(test)]
mod tests;
