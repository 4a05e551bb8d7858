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
//! [0, length]. On that grid the sum is exactly a length-K inverse DFT of the complex amplitudes
//! `A_i e^{iφ_i}` times the carrier `e^{i 2π (n_min + Δn/2) s}`, which this module evaluates
//! with its own radix-2 FFT (O(K log K) instead of O(K N)): its twiddle factors and the carrier
//! come from `libm`'s pure-Rust `cos`/`sin`, and everything else is IEEE-754 `+ − ×`, so the
//! table, like the phases, is bit-for-bit the same on every platform. It agrees with the direct
//! sum ([`Iso8608Road::exact`]) to round-off (~1e-13 σ, checked by the tests). A call of
//! [`Road::profile`] is then a cubic Hermite interpolation on the tabulated heights and slopes:
//! O(1) and C¹, within about 1e-5 of the amplitude of the highest component of the sum.
//!
//! Outside [0, length] the profile holds the height of the nearer end with slope 0; callers are
//! expected to keep the distance within the road length.

use std::f64::consts::TAU;

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::{RoadError, check_positive};
use crate::road::{Road, hermite};

/// Reference spatial frequency n0 of ISO 8608 [cycles/m].
pub const N0_PER_M: f64 = 0.1;

/// The largest interpolation table an [`Iso8608Road`] may build: 2^24 grid points (two
/// tables of this many f64, 268 MB, plus 537 MB of scratch during construction). At the default
/// `n_max_per_m` of 2.83 cycles/m this allows roads up to about 370 km.
pub const MAX_GRID_POINTS: usize = 1 << 24;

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
    pub gd_n0_m3: Option<f64>,
    /// Waviness w [–], the PSD's exponent (default 2, as ISO 8608), finite and > 0.
    #[serde(default = "default_waviness")]
    pub waviness: f64,
    /// Lower spatial frequency of the synthesised band n_min [cycles/m] (default 0.011),
    /// finite and > 0.
    #[serde(default = "default_n_min")]
    pub n_min_per_m: f64,
    /// Upper spatial frequency of the synthesised band n_max [cycles/m] (default 2.83),
    /// finite and > n_min.
    #[serde(default = "default_n_max")]
    pub n_max_per_m: f64,
    /// Length of the road [m], finite and > 0; the profile is tabulated over [0, length].
    pub length_m: f64,
    /// Seed of the phase generator (default 0): the same seed gives a bit-identical road.
    #[serde(default)]
    pub seed: u64,
}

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
    /// A [`RoadError`] naming the first invalid field, its value and what is allowed.
    pub fn validate(&self) -> Result<(), RoadError> {
        self.plan().map(|_| ())
    }

    /// Validates and derives the sizes of the synthesis.
    fn plan(&self) -> Result<Plan, RoadError> {
        let one_of = "exactly one of `class` (\"A\" … \"H\") and `gd_n0_m3` (finite and > 0 [m³])";
        let gd_n0 = match (self.class, self.gd_n0_m3) {
            (Some(class), None) => class.gd_n0(),
            (None, Some(gd)) => {
                check_positive("gd_n0_m3", gd, "[m³]")?;
                gd
            }
            (Some(class), Some(gd)) => {
                return Err(RoadError::new(
                    "gd_n0_m3",
                    format!("{gd} together with class = \"{class:?}\""),
                    one_of,
                ));
            }
            (None, None) => {
                return Err(RoadError::new("class", "missing (and no gd_n0_m3)", one_of));
            }
        };
        check_positive("waviness", self.waviness, "[–]")?;
        check_positive("n_min_per_m", self.n_min_per_m, "[cycles/m]")?;
        let (n_min, n_max, length) = (self.n_min_per_m, self.n_max_per_m, self.length_m);
        if !(n_max.is_finite() && n_max > n_min) {
            return Err(RoadError::new(
                "n_max_per_m",
                n_max,
                format!("finite and > n_min_per_m = {n_min} [cycles/m]"),
            ));
        }
        check_positive("length_m", length, "[m]")?;
        let band = n_max - n_min;
        let components = (band * length).ceil();
        if components < 1.0 {
            return Err(RoadError::new(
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
            return Err(RoadError::new(
                "length_m",
                length,
                format!(
                    "<= about {:.0} [m] with n_max_per_m = {n_max} (the interpolation table, \
                     spacing <= 1/(16 n_max), is limited to {MAX_GRID_POINTS} points; this road \
                     needs {needed})",
                    max / (16.0 * n_max)
                ),
            ));
        }
        // `needed` is a whole number in [16, 2^24] here, so the casts are exact.
        let fft_len = (needed as usize).next_power_of_two();
        let components = components as usize;
        let ds = 1.0 / (fft_len as f64 * dn);
        // Grid points 0 ..= ceil(length/ds); length <= 1/Δn = K ds, so at most K + 1.
        let points = ((length / ds).ceil() as usize + 1).min(fft_len + 1);
        Ok(Plan {
            gd_n0,
            components,
            dn,
            fft_len,
            ds,
            points,
        })
    }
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
    /// Grid spacing ds [m].
    ds: f64,
    /// Heights [m] at s = k ds.
    height: Vec<f64>,
    /// Slopes [–] at s = k ds.
    slope: Vec<f64>,
    /// Interpolated height at s = length [m], held beyond it.
    end_height: f64,
}

impl Iso8608Road {
    /// Validates `spec`, draws the phases and tabulates the profile.
    ///
    /// # Errors
    ///
    /// A [`RoadError`] naming the first invalid field of `spec`, its value and what is allowed.
    pub fn new(spec: &Iso8608Spec) -> Result<Self, RoadError> {
        let plan = spec.plan()?;
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let components: Vec<Component> = (0..plan.components)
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
            .collect();
        let (height, slope) = tabulate(&components, spec.n_min_per_m, &plan);
        let mut road = Self {
            gd_n0: plan.gd_n0,
            waviness: spec.waviness,
            band: (spec.n_min_per_m, spec.n_max_per_m),
            length: spec.length_m,
            components,
            ds: plan.ds,
            height,
            slope,
            end_height: 0.0,
        };
        road.end_height = road.interpolate(road.length).0;
        Ok(road)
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

    /// The interpolation table: heights [m] and slopes [–] at `s = k ds`, k = 0 … points − 1
    /// (what [`Road::profile`] interpolates; exported for the CVODE benchmark peer,
    /// `crates/vehicle/examples/export_road.rs`).
    pub fn table(&self) -> (&[f64], &[f64]) {
        (&self.height, &self.slope)
    }

    /// Height [m] and slope [–] of the direct sum of cosines at distance `s` [m], for checks:
    /// O(N) per call, and not held outside [0, length] (the sum repeats after 1/Δn).
    pub fn exact(&self, s: f64) -> (f64, f64) {
        self.components.iter().fold((0.0, 0.0), |(h, d), c| {
            let k = TAU * c.n;
            let arg = k * s + c.phase;
            (
                h + c.amplitude * libm::cos(arg),
                d - c.amplitude * k * libm::sin(arg),
            )
        })
    }

    /// Hermite interpolation on the table at s in [0, length].
    fn interpolate(&self, s: f64) -> (f64, f64) {
        let last = self.height.len() - 2;
        let x = s / self.ds;
        // 0 <= x <= points − 1 here; the saturating cast also maps a stray NaN to 0.
        let i = (x.floor() as usize).min(last);
        let t = x - i as f64;
        hermite(
            self.height[i],
            self.slope[i],
            self.height[i + 1],
            self.slope[i + 1],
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
            (self.height[0], 0.0)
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

/// Heights and slopes of the sum at s = k ds, k = 0 … points − 1, by two inverse FFTs.
///
/// With n_i = f0 + i Δn, f0 = n_min + Δn/2, and ds = 1/(K Δn):
/// `h(k ds) = Re[e^{i 2π f0 k ds} Σ_i c_i e^{i 2π i k / K}]`, `c_i = A_i e^{iφ_i}`, and the
/// slope likewise with `c_i · i 2π n_i`.
fn tabulate(components: &[Component], n_min: f64, plan: &Plan) -> (Vec<f64>, Vec<f64>) {
    let k_len = plan.fft_len;
    let (mut hr, mut hi) = (vec![0.0; k_len], vec![0.0; k_len]);
    let (mut sr, mut si) = (vec![0.0; k_len], vec![0.0; k_len]);
    for (i, c) in components.iter().enumerate() {
        let (cr, ci) = (
            c.amplitude * libm::cos(c.phase),
            c.amplitude * libm::sin(c.phase),
        );
        let k = TAU * c.n;
        hr[i] = cr;
        hi[i] = ci;
        sr[i] = -k * ci;
        si[i] = k * cr;
    }
    let twiddles: Vec<(f64, f64)> = (0..k_len / 2)
        .map(|j| {
            let angle = TAU * j as f64 / k_len as f64;
            (libm::cos(angle), libm::sin(angle))
        })
        .collect();
    inverse_dft(&mut hr, &mut hi, &twiddles);
    inverse_dft(&mut sr, &mut si, &twiddles);
    let f0 = n_min + 0.5 * plan.dn;
    let mut height = Vec::with_capacity(plan.points);
    let mut slope = Vec::with_capacity(plan.points);
    for k in 0..plan.points {
        let j = k % k_len;
        let carrier = TAU * f0 * (k as f64 * plan.ds);
        let (cos, sin) = (libm::cos(carrier), libm::sin(carrier));
        height.push(cos * hr[j] - sin * hi[j]);
        slope.push(cos * sr[j] - sin * si[j]);
    }
    (height, slope)
}

/// In-place unnormalised inverse DFT, `X_k = Σ_j x_j e^{+i 2π jk/n}`, by iterative radix-2
/// decimation in time. `re.len() == im.len() == n`, a power of two; `twiddles[j]` =
/// `(cos, sin)(2π j / n)` for j < n/2.
fn inverse_dft(re: &mut [f64], im: &mut [f64], twiddles: &[(f64, f64)]) {
    let n = re.len();
    if n < 2 || !n.is_power_of_two() || im.len() != n || twiddles.len() < n / 2 {
        return;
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_matches_the_direct_dft() {
        let n = 16;
        let x: Vec<(f64, f64)> = (0..n)
            .map(|j| (f64::from(j).sin() + 0.3, f64::from(j * j % 7) - 2.0))
            .collect();
        let twiddles: Vec<(f64, f64)> = (0..n / 2)
            .map(|j| {
                let a = TAU * f64::from(j) / f64::from(n);
                (a.cos(), a.sin())
            })
            .collect();
        let (mut re, mut im): (Vec<f64>, Vec<f64>) = x.iter().copied().unzip();
        inverse_dft(&mut re, &mut im, &twiddles);
        for k in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for (j, &(xr, xi)) in x.iter().enumerate() {
                let a = TAU * f64::from(k) * j as f64 / 16.0;
                sr += xr * a.cos() - xi * a.sin();
                si += xr * a.sin() + xi * a.cos();
            }
            assert!((re[k as usize] - sr).abs() < 1e-12, "k = {k}");
            assert!((im[k as usize] - si).abs() < 1e-12, "k = {k}");
        }
    }

    #[test]
    fn table_equals_the_direct_sum_at_the_grid_points() {
        let road = Iso8608Road::new(&Iso8608Spec {
            seed: 7,
            ..Iso8608Spec::new(Iso8608Class::D, 300.0)
        })
        .expect("valid spec");
        let sigma = road.variance_theory().sqrt();
        let slope_scale = road.slope.iter().map(|d| d.abs()).fold(0.0, f64::max);
        for k in (0..road.height.len()).step_by(97) {
            let s = k as f64 * road.ds;
            let (h, d) = road.exact(s);
            assert!((road.height[k] - h).abs() < 1e-12 * sigma, "k = {k}");
            assert!((road.slope[k] - d).abs() < 1e-12 * slope_scale, "k = {k}");
        }
    }

    #[test]
    fn plan_uses_an_integer_number_of_components_and_a_fine_enough_grid() {
        let spec = Iso8608Spec::new(Iso8608Class::C, 2000.0);
        let plan = spec.plan().expect("valid spec");
        assert_eq!(plan.components, 5638); // ceil(2.819 · 2000)
        assert!((plan.dn * 5638.0 - 2.819).abs() < 1e-12);
        assert!(plan.ds <= 1.0 / (16.0 * 2.83));
        assert!(plan.fft_len.is_power_of_two());
        assert!((plan.points - 1) as f64 * plan.ds >= 2000.0);
    }
}
