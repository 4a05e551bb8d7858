//! The twin-tube hydraulic damper of Ferdek & Łuczko (2012), eqs. (2.1)–(2.15).
//!
//! States are the absolute chamber pressures `s = [p_A, p_B, p_C]` [Pa]: A above the piston
//! (rod side, annulus `A1`), B below it (full area `A2`), C the oil in the reservoir, whose
//! nitrogen (chamber D) is at `p_D = p_C`.

use crate::error::InvalidValue;
use crate::model::damper::{CAVITATION_PA, Damper, DamperJacobian};
use crate::model::orifice::OrificeLaw;
use crate::model::params::TwinTubeParams;
use crate::model::valve::{OpeningLaw, Valve};

/// Index of chamber A in the state vector.
pub const A: usize = 0;
/// Index of chamber B in the state vector.
pub const B: usize = 1;
/// Index of chamber C in the state vector.
pub const C: usize = 2;

/// The four valve channels (one per flow direction) and the chambers they connect.
/// Order: AB, BA (piston valve), BC, CB (base valve).
pub const CHANNELS: [(usize, usize); 4] = [(A, B), (B, A), (B, C), (C, B)];

/// Names of the channels in [`CHANNELS`] order.
pub const CHANNEL_NAMES: [&str; 4] = ["ab", "ba", "bc", "cb"];

/// One evaluated channel: mass flow and its partial derivatives.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct ChannelFlow {
    /// Mass flow from upstream to downstream [kg/s] (≥ 0).
    m: f64,
    /// `∂m/∂p_up` [kg/(s Pa)].
    dm_dup: f64,
    /// `∂m/∂p_down` [kg/(s Pa)].
    dm_ddown: f64,
}

/// The twin-tube damper model, validated at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinTube {
    params: TwinTubeParams,
    law: OrificeLaw,
    opening: OpeningLaw,
    valves: [Valve; 4],
    /// `p0^(1/n)` [Pa^(1/n)], a constant of eqs. (2.12)–(2.15).
    p0_pow: f64,
    /// The reservoir pressure at which its oil runs out, `p0 (V0 / (V_C0 + V0))^n` [Pa]
    /// (eqs. (2.11)–(2.12) with `V_C = 0`), plus 1e-6 relative for rounding: above it the
    /// reservoir holds oil, so [`Damper::state_warning`] skips the power law there.
    reservoir_empty_pa: f64,
}

impl TwinTube {
    /// Names of the three states with their units, the chamber pressures `p_A`, `p_B`, `p_C`
    /// [Pa, absolute] ([`Damper::state_names`]).
    pub const STATE_NAMES: [&'static str; 3] = ["p_a_pa", "p_b_pa", "p_c_pa"];

    /// Names of the eight diagnostics with their units: the mass flows through the four
    /// valves [kg/s] and their opened fractions [–] ([`Damper::diagnostic_names`]).
    pub const DIAGNOSTIC_NAMES: [&'static str; 8] = [
        "m_ab_kg_s",
        "m_ba_kg_s",
        "m_bc_kg_s",
        "m_cb_kg_s",
        "opening_ab",
        "opening_ba",
        "opening_bc",
        "opening_cb",
    ];

    /// Builds the model; an invalid parameter set or orifice law is an error naming the field.
    pub fn new(params: TwinTubeParams, law: OrificeLaw) -> Result<Self, InvalidValue> {
        params.validate()?;
        law.validate()?;
        let c = params.const_areas();
        let maxes = [
            params.a_max_ab,
            params.a_max_ba,
            params.a_max_bc,
            params.a_max_cb,
        ];
        let valves = std::array::from_fn(|k| Valve {
            a_const: c[k],
            a_max: maxes[k],
        });
        let opening = OpeningLaw {
            delta1: params.delta1,
            delta2: params.delta2,
            pk: params.pk,
            mu: params.mu,
        };
        let p0_pow = params.p0.powf(1.0 / params.n);
        let reservoir_empty_pa =
            params.p0 * (params.v0 / (params.vc0 + params.v0)).powf(params.n) * (1.0 + 1e-6);
        Ok(Self {
            params,
            law,
            opening,
            valves,
            p0_pow,
            reservoir_empty_pa,
        })
    }

    /// The paper's Delphi damper with the default orifice law.
    pub fn paper() -> Self {
        Self::new(TwinTubeParams::paper(), OrificeLaw::default())
            .expect("the paper's parameters are valid")
    }

    /// The parameters.
    pub fn params(&self) -> &TwinTubeParams {
        &self.params
    }

    /// The orifice law.
    pub fn law(&self) -> OrificeLaw {
        self.law
    }

    /// Oil density `ρ = ρ0 exp((p − pa)/K)` [kg/m³], eq. (2.7) (the exponential as a
    /// polynomial for the small exponents the law meets: within two roundings of `exp`).
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        self.params.rho0 * exp_small((p - self.params.pa) / self.params.bulk_modulus)
    }

    /// Chamber volumes `V_A = A1 (l − x)`, `V_B = A2 (l + x)` [m³], eq. (2.10).
    #[inline]
    pub fn working_volumes(&self, x: f64) -> (f64, f64) {
        let p = &self.params;
        (p.a1 * (p.l - x), p.a2 * (p.l + x))
    }

    /// Gas volume `V_D = V0 (p0/p_C)^(1/n)` [m³], eq. (2.12) with `p_D = p_C`.
    #[inline]
    pub fn gas_volume(&self, pc: f64) -> f64 {
        self.params.v0 * (self.params.p0 / pc).powf(1.0 / self.params.n)
    }

    /// Oil volume in the reservoir `V_C = V_C0 + V0 − V_D` [m³] (eq. (2.11): `V_C + V_D`
    /// constant).
    #[inline]
    pub fn reservoir_oil_volume(&self, pc: f64) -> f64 {
        self.params.vc0 + self.params.v0 - self.gas_volume(pc)
    }

    /// Mass flow through one channel, eqs. (2.5)–(2.6) with the selected law, and its
    /// derivatives. `m = β A(Δp) sqrt(2 ρ_up) s(Δp)`, `Δp = p_up − p_down`.
    #[inline]
    fn channel(&self, k: usize, p_up: f64, rho_up: f64, p_down: f64) -> ChannelFlow {
        let dp = p_up - p_down;
        if dp <= 0.0 {
            return ChannelFlow::default();
        }
        let (area, d_area) = self.valves[k].area(&self.opening, dp);
        let (s, ds) = self.law.shape(dp);
        let r = self.params.beta * (2.0 * rho_up).sqrt();
        let m = r * area * s;
        let dm_ddp = r * (d_area * s + area * ds);
        ChannelFlow {
            m,
            // sqrt(ρ_up) depends on p_up through eq. (2.7): d sqrt(ρ)/dp = sqrt(ρ) / (2K)
            dm_dup: dm_ddp + m / (2.0 * self.params.bulk_modulus),
            dm_ddown: -dm_ddp,
        }
    }

    /// The four channel mass flows `[m_AB, m_BA, m_BC, m_CB]` [kg/s], eqs. (2.5)–(2.6).
    pub fn mass_flows(&self, s: &[f64]) -> [f64; 4] {
        let rho = [self.density(s[A]), self.density(s[B]), self.density(s[C])];
        std::array::from_fn(|k| {
            let (i, j) = CHANNELS[k];
            self.channel(k, s[i], rho[i], s[j]).m
        })
    }

    /// Opened fraction of each channel's variable area, `δ1 ϑ(Δp,0) + δ2 ϑ(Δp,pk)` in
    /// [0, 1), `[AB, BA, BC, CB]`, eq. (2.8).
    pub fn valve_openings(&self, s: &[f64]) -> [f64; 4] {
        std::array::from_fn(|k| {
            let (i, j) = CHANNELS[k];
            self.opening.opening(s[i] - s[j]).0
        })
    }

    /// Total oil mass `ρ_A V_A + ρ_B V_B + ρ_C V_C` [kg], conserved by eqs. (2.4)–(2.15).
    pub fn total_oil_mass(&self, x: f64, s: &[f64]) -> f64 {
        let (va, vb) = self.working_volumes(x);
        self.density(s[A]) * va
            + self.density(s[B]) * vb
            + self.density(s[C]) * self.reservoir_oil_volume(s[C])
    }

    /// Reservoir factor `G(p_C) = K n p_C^(1+1/n) / (V_C n p_C^(1+1/n) + K V0 p0^(1/n))`
    /// [Pa/m³] of eq. (2.15), `ṗ_C = G ṁ_C / ρ_C`, and `dG/dp_C`.
    #[inline]
    fn reservoir_factor(&self, pc: f64) -> (f64, f64) {
        let p = &self.params;
        let k = p.bulk_modulus;
        let inv_n = 1.0 / p.n;
        let pc_inv_n = pc.powf(inv_n);
        let q = pc * pc_inv_n; // p_C^(1+1/n)
        let dq = (1.0 + inv_n) * pc_inv_n;
        let vd = p.v0 * self.p0_pow / pc_inv_n;
        let vc = p.vc0 + p.v0 - vd;
        let dvc = vd * inv_n / pc; // dV_C/dp_C = −dV_D/dp_C, eq. (2.13)
        let den = vc * p.n * q + k * p.v0 * self.p0_pow;
        let dden = p.n * (dvc * q + vc * dq);
        let g = k * p.n * q / den;
        let dg = k * p.n * (dq * den - q * dden) / (den * den);
        (g, dg)
    }

    /// All flows with derivatives, and densities.
    #[inline]
    fn flows_with_derivatives(&self, s: &[f64]) -> ([f64; 3], [ChannelFlow; 4]) {
        let rho = [self.density(s[A]), self.density(s[B]), self.density(s[C])];
        let flows = std::array::from_fn(|k| {
            let (i, j) = CHANNELS[k];
            self.channel(k, s[i], rho[i], s[j])
        });
        (rho, flows)
    }
}

/// `exp(x)` for the small exponents of the density law (eq. (2.7): `|p − pa| / K` is below
/// 0.01 up to 150 bar in a 1.5 GPa oil): its Taylor polynomial of degree 7 for `|x| ≤ 1/64`,
/// whose remainder `x⁸/8!` is below 1e-19 there, evaluated in Estrin's scheme (a few
/// independent products deep instead of a call; the right-hand side takes three, and the
/// profiles of the runs put `exp` at 5 % of them); `f64::exp` beyond. Within two roundings
/// of `f64::exp` (a test checks it).
#[inline]
pub(crate) fn exp_small(x: f64) -> f64 {
    if x.abs() > 1.0 / 64.0 || x.is_nan() {
        return x.exp();
    }
    const C2: f64 = 1.0 / 2.0;
    const C3: f64 = 1.0 / 6.0;
    const C4: f64 = 1.0 / 24.0;
    const C5: f64 = 1.0 / 120.0;
    const C6: f64 = 1.0 / 720.0;
    const C7: f64 = 1.0 / 5040.0;
    let x2 = x * x;
    let x4 = x2 * x2;
    let lo = (C2 + C3 * x) * x2 + x;
    let hi = (C4 + C5 * x) + (C6 + C7 * x) * x2;
    1.0 + (lo + hi * x4)
}

/// Net mass inflow of each chamber from the channel flows, eq. (2.4):
/// `m_A = m_BA − m_AB`, `m_B = m_AB − m_BA + m_CB − m_BC`, `m_C = m_BC − m_CB`.
#[inline]
fn net_inflows(m: [f64; 4]) -> [f64; 3] {
    let [ab, ba, bc, cb] = m;
    [ba - ab, ab - ba + cb - bc, bc - cb]
}

impl TwinTube {
    /// [`Damper::jacobian`] from the densities, the flows and the reservoir factor with
    /// its derivative at the states.
    #[allow(clippy::needless_range_loop)] // index notation mirrors ∂f_c/∂p_j
    fn jacobian_from(
        &self,
        x: f64,
        v: f64,
        rho: &[f64; 3],
        flows: &[ChannelFlow; 4],
        (g, dg): (f64, f64),
        jac: &mut DamperJacobian,
    ) {
        let p = &self.params;
        let k = p.bulk_modulus;
        let net = net_inflows(flows.map(|f| f.m));
        // ∂(net inflow of chamber c)/∂p_j
        let mut dnet = [[0.0; 3]; 3];
        // sign with which channel k enters the net inflow of each chamber, eq. (2.4)
        const SIGN: [[f64; 3]; 4] = [
            [-1.0, 1.0, 0.0], // AB
            [1.0, -1.0, 0.0], // BA
            [0.0, -1.0, 1.0], // BC
            [0.0, 1.0, -1.0], // CB
        ];
        for (kk, f) in flows.iter().enumerate() {
            let (up, down) = CHANNELS[kk];
            for c in 0..3 {
                dnet[c][up] += SIGN[kk][c] * f.dm_dup;
                dnet[c][down] += SIGN[kk][c] * f.dm_ddown;
            }
        }
        // ∂(net_c/ρ_c)/∂p_j = dnet[c][j]/ρ_c − δ_cj net_c /(ρ_c K)   (dρ/dp = ρ/K)
        let mut dq = [[0.0; 3]; 3];
        for c in 0..3 {
            for j in 0..3 {
                dq[c][j] = dnet[c][j] / rho[c];
            }
            dq[c][c] -= net[c] / (rho[c] * k);
        }
        let (va, vb) = self.working_volumes(x);
        for j in 0..3 {
            jac.ds_ds[3 * A + j] = k / va * dq[A][j];
            jac.ds_ds[3 * B + j] = k / vb * dq[B][j];
            jac.ds_ds[3 * C + j] = g * dq[C][j];
        }
        jac.ds_ds[3 * C + C] += net[C] / rho[C] * dg;
        let fa = k / va * (net[A] / rho[A] + p.a1 * v);
        let fb = k / vb * (net[B] / rho[B] - p.a2 * v);
        // dV_A/dx = −A1, dV_B/dx = A2
        jac.ds_dx[A] = fa * p.a1 / va;
        jac.ds_dx[B] = -fb * p.a2 / vb;
        jac.ds_dx[C] = 0.0;
        jac.ds_dv[A] = k * p.a1 / va;
        jac.ds_dv[B] = -k * p.a2 / vb;
        jac.ds_dv[C] = 0.0;
        jac.df_ds[A] = p.a1;
        jac.df_ds[B] = -p.a2;
        jac.df_ds[C] = 0.0;
        jac.df_dx = 0.0;
        jac.df_dv = 0.0;
    }
}

impl Damper for TwinTube {
    fn name(&self) -> &'static str {
        "twin-tube"
    }

    fn n_states(&self) -> usize {
        3
    }

    fn state_names(&self) -> &'static [&'static str] {
        &Self::STATE_NAMES
    }

    /// All three: `p_A`, `p_B`, `p_C` [Pa, absolute].
    fn pressure_states(&self) -> &'static [usize] {
        &[A, B, C]
    }

    fn state_scales(&self) -> Vec<f64> {
        vec![self.params.p0; 3]
    }

    fn rest_state(&self, s: &mut [f64]) {
        s[..3].fill(self.params.p0);
    }

    /// Eq. (2.15) with (2.4)–(2.14).
    fn derivatives(&self, x: f64, v: f64, s: &[f64], ds: &mut [f64]) {
        let p = &self.params;
        let rho = [self.density(s[A]), self.density(s[B]), self.density(s[C])];
        let m: [f64; 4] = std::array::from_fn(|k| {
            let (i, j) = CHANNELS[k];
            self.channel(k, s[i], rho[i], s[j]).m
        });
        let net = net_inflows(m);
        let (va, vb) = self.working_volumes(x);
        let k = p.bulk_modulus;
        ds[A] = k / va * (net[A] / rho[A] + p.a1 * v);
        ds[B] = k / vb * (net[B] / rho[B] - p.a2 * v);
        ds[C] = net[C] / rho[C] * self.reservoir_factor(s[C]).0;
    }

    /// Eq. (2.1): `F = (p_A − p0) A1 − (p_B − p0) A2`.
    fn force(&self, _x: f64, _v: f64, s: &[f64]) -> f64 {
        let p = &self.params;
        (s[A] - p.p0) * p.a1 - (s[B] - p.p0) * p.a2
    }

    /// Analytic derivatives of eqs. (2.15) and (2.1).
    fn jacobian(&self, x: f64, v: f64, s: &[f64], jac: &mut DamperJacobian) {
        let (rho, flows) = self.flows_with_derivatives(s);
        let g = self.reservoir_factor(s[C]);
        self.jacobian_from(x, v, &rho, &flows, g, jac);
    }

    /// The flows once for both: the same arithmetic as [`Damper::derivatives`] and
    /// [`Damper::jacobian`], so bit-for-bit the same results.
    fn derivatives_and_jacobian(
        &self,
        x: f64,
        v: f64,
        s: &[f64],
        ds: &mut [f64],
        jac: &mut DamperJacobian,
    ) {
        let p = &self.params;
        let (rho, flows) = self.flows_with_derivatives(s);
        let net = net_inflows(flows.map(|f| f.m));
        let (va, vb) = self.working_volumes(x);
        let k = p.bulk_modulus;
        ds[A] = k / va * (net[A] / rho[A] + p.a1 * v);
        ds[B] = k / vb * (net[B] / rho[B] - p.a2 * v);
        let g = self.reservoir_factor(s[C]);
        ds[C] = net[C] / rho[C] * g.0;
        self.jacobian_from(x, v, &rho, &flows, g, jac);
    }

    /// Eq. (2.8)–(2.9) open each valve's variable area from `Δp = 0` (`δ1`) and its second
    /// stage from `|Δp| = pk` (`δ2`), and eqs. (2.5)–(2.6) switch channel at `Δp = 0` (flow
    /// reversal): six kinks, three per valve.
    fn n_switching(&self) -> usize {
        6
    }

    /// `[Δp_AB, Δp_AB − pk, Δp_AB + pk, Δp_BC, Δp_BC − pk, Δp_BC + pk]` [Pa], with
    /// `Δp_AB = p_A − p_B` (piston valve) and `Δp_BC = p_B − p_C` (base valve).
    fn switching(&self, _x: f64, _v: f64, s: &[f64], g: &mut [f64]) {
        let pk = self.opening.pk;
        let (piston, base) = (s[A] - s[B], s[B] - s[C]);
        g[..6].copy_from_slice(&[piston, piston - pk, piston + pk, base, base - pk, base + pk]);
    }

    fn stroke_limit(&self) -> f64 {
        self.params.l
    }

    fn oil_mass(&self, x: f64, s: &[f64]) -> Option<f64> {
        Some(self.total_oil_mass(x, s))
    }

    fn diagnostic_names(&self) -> &'static [&'static str] {
        &Self::DIAGNOSTIC_NAMES
    }

    /// The four mass flows [kg/s] (eqs. (2.5)–(2.6)) and the four opened fractions of the
    /// variable valve areas [–] (eq. (2.8)).
    fn diagnostics(&self, _x: f64, _v: f64, s: &[f64], out: &mut [f64]) {
        out[..4].copy_from_slice(&self.mass_flows(s));
        out[4..8].copy_from_slice(&self.valve_openings(s));
    }

    fn state_warning(&self, _x: f64, s: &[f64]) -> Option<String> {
        // the common case first, in four comparisons (it runs at every sample); a NaN fails
        // them and gets the full checks below, which do not warn about it either
        if let [pa, pb, pc, ..] = *s
            && pa >= CAVITATION_PA
            && pb >= CAVITATION_PA
            && pc >= CAVITATION_PA
            && pc > self.reservoir_empty_pa
        {
            return None;
        }
        for (c, name) in [(A, "p_A"), (B, "p_B"), (C, "p_C")] {
            if s[c] < CAVITATION_PA {
                return Some(format!(
                    "{name} = {:.0} Pa absolute is below {CAVITATION_PA} Pa: the oil would \
                     cavitate, which the model does not include",
                    s[c]
                ));
            }
        }
        // the exact test only near the threshold (the same answer, without a `powf` per sample)
        if s[C] <= self.reservoir_empty_pa && self.reservoir_oil_volume(s[C]) <= 0.0 {
            return Some(format!(
                "the reservoir ran out of oil (p_C = {:.0} Pa): the gas would enter the \
                 working chamber",
                s[C]
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_exponential_is_exp_to_within_two_roundings() {
        let mut worst: f64 = 0.0;
        for k in -20_000..=20_000 {
            // the polynomial's range and a little beyond (there: f64::exp itself)
            let x = f64::from(k) * (1.2 / 64.0) / 20_000.0;
            let e = x.exp();
            worst = worst.max((exp_small(x) - e).abs() / e);
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
        assert_eq!(exp_small(0.0), 1.0);
        assert!(exp_small(f64::NAN).is_nan());
        assert_eq!(exp_small(0.5), 0.5_f64.exp());
    }
}
