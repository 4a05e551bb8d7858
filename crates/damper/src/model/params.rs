//! Parameters of the twin-tube damper, with the canonical names of the paper's table.
//!
//! Defaults are the Delphi damper of Ferdek & Łuczko (2012), Sec. 3. Every field is SI;
//! pressures are absolute.

use serde::{Deserialize, Serialize};

use crate::error::InvalidValue;

/// Parameters of the twin-tube damper model, eqs. (2.1)–(2.15).
///
/// The names are the canonical names of the parameter table in `docs/damper.md`; they are
/// also the keys of a damper JSON file and the names accepted by `qcar rig --set NAME=VALUE`.
/// A JSON object may omit any field: missing fields take the paper's value. Unknown fields
/// are rejected.
///
/// The permanently open areas `a_const_*` are not in the paper's table: by default they
/// follow the paper's rule `Aconst_AB = Aconst_BA = delta0 Amax_BA`,
/// `Aconst_BC = Aconst_CB = delta0 Amax_CB`; set one explicitly to override the rule for
/// that channel only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TwinTubeParams {
    /// Half the working length of the inner cylinder, l [m] (default 0.195). The piston
    /// stays inside `|x| < l`; eq. (2.10).
    #[schemars(range(min = 1e-3, max = 2.0))]
    pub l: f64,
    /// Annular piston area on the rod side (chamber A), A1 [m²] (default 5.03e-4).
    #[schemars(range(min = 1e-8, max = 1.0))]
    pub a1: f64,
    /// Full piston area (chamber B), A2 [m²] (default 6.16e-4); `a2 > a1`, the difference is
    /// the rod cross-section.
    #[schemars(range(min = 1e-8, max = 1.0))]
    pub a2: f64,
    /// Maximum variable area of the piston valve for flow A→B (rebound), Amax_AB [m²]
    /// (default 1.02e-5 = Amax_BA / 2).
    #[schemars(range(min = 1e-12, max = 1.0))]
    pub a_max_ab: f64,
    /// Maximum variable area of the piston valve for flow B→A (compression), Amax_BA [m²]
    /// (default 2.04e-5).
    #[schemars(range(min = 1e-12, max = 1.0))]
    pub a_max_ba: f64,
    /// Maximum variable area of the base valve for flow B→C (compression), Amax_BC [m²]
    /// (default 6.79e-6).
    #[schemars(range(min = 1e-12, max = 1.0))]
    pub a_max_bc: f64,
    /// Maximum variable area of the base valve for flow C→B (rebound), Amax_CB [m²]
    /// (default 6.79e-6).
    #[schemars(range(min = 1e-12, max = 1.0))]
    pub a_max_cb: f64,
    /// Permanently open area A→B (bleed and leakage), Aconst_AB [m²]; `None` (default):
    /// `delta0 * a_max_ba`, the paper's rule.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub a_const_ab: Option<f64>,
    /// Permanently open area B→A, Aconst_BA [m²]; `None` (default): `delta0 * a_max_ba`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub a_const_ba: Option<f64>,
    /// Permanently open area B→C, Aconst_BC [m²]; `None` (default): `delta0 * a_max_cb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub a_const_bc: Option<f64>,
    /// Permanently open area C→B, Aconst_CB [m²]; `None` (default): `delta0 * a_max_cb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1.0))]
    pub a_const_cb: Option<f64>,
    /// Permanently open fraction of the maximum areas, δ0 [–] (default 0.1).
    #[schemars(range(min = 0.0, max = 10.0))]
    pub delta0: f64,
    /// Fraction of the variable area that opens from Δp = 0, δ1 [–] (default 0.4).
    #[schemars(range(min = 0.0, max = 1.0))]
    pub delta1: f64,
    /// Fraction of the variable area that opens from Δp = pk, δ2 [–] (default 0.6);
    /// `delta1 + delta2 = 1`.
    #[schemars(range(min = 0.0, max = 1.0))]
    pub delta2: f64,
    /// Flow (discharge) coefficient of every orifice, β [–] (default 0.8); eqs. (2.5)–(2.6).
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = 1.0))]
    pub beta: f64,
    /// Volume of the nitrogen in the reservoir at p0, V0 [m³] (default 9.0e-5); eq. (2.12).
    #[schemars(range(min = 1e-8, max = 1e-2))]
    pub v0: f64,
    /// Volume of the oil in the reservoir at p0, V_C0 [m³] (default 1.8e-4 = 2 V0; not
    /// given by the paper).
    #[schemars(range(min = 1e-8, max = 1e-2))]
    pub vc0: f64,
    /// Oil density at atmospheric pressure, ρ0 [kg/m³] (default 980); eq. (2.7).
    #[schemars(range(min = 100.0, max = 3000.0))]
    pub rho0: f64,
    /// Gas charge pressure = pressure of every chamber at rest, p0 [Pa, absolute]
    /// (default 6.0e5).
    #[schemars(range(min = 1e4, max = 1e8))]
    pub p0: f64,
    /// Atmospheric pressure, the reference of the density law, pa [Pa, absolute]
    /// (default 101 325); eq. (2.7).
    #[schemars(range(min = 1e3, max = 1e6))]
    pub pa: f64,
    /// Bulk modulus of the oil, K [Pa] (default 1.5e9); eqs. (2.7), (2.15).
    #[schemars(range(min = 1e6, max = 1e11))]
    pub bulk_modulus: f64,
    /// Compliance of the valve discs, µ [1/Pa] (default 1e-5 = 1 bar⁻¹); eq. (2.9).
    #[schemars(range(min = 1e-12, max = 1e-2))]
    pub mu: f64,
    /// Polytropic index of the nitrogen, n [–] (default 1.4); eq. (2.12).
    #[schemars(range(min = 1.0, max = 5.0 / 3.0))]
    pub n: f64,
    /// Pressure difference at which the second set of valve channels starts to open,
    /// pk [Pa] (default 2.0e5 = 2 bar); eq. (2.9).
    #[schemars(range(min = 0.0, max = 1e8))]
    pub pk: f64,
}

impl Default for TwinTubeParams {
    fn default() -> Self {
        Self::paper()
    }
}

/// The canonical parameter names, in table order (the keys accepted in files and `--set`).
pub const CANONICAL_NAMES: &[&str] = &[
    "l",
    "a1",
    "a2",
    "a_max_ab",
    "a_max_ba",
    "a_max_bc",
    "a_max_cb",
    "a_const_ab",
    "a_const_ba",
    "a_const_bc",
    "a_const_cb",
    "delta0",
    "delta1",
    "delta2",
    "beta",
    "v0",
    "vc0",
    "rho0",
    "p0",
    "pa",
    "bulk_modulus",
    "mu",
    "n",
    "pk",
];

/// The SI unit of the canonical parameter `name` (as in `docs/damper.md`), `None` for an
/// unknown name.
pub fn unit_of(name: &str) -> Option<&'static str> {
    Some(match name {
        "l" => "m",
        "a1" | "a2" | "a_max_ab" | "a_max_ba" | "a_max_bc" | "a_max_cb" | "a_const_ab"
        | "a_const_ba" | "a_const_bc" | "a_const_cb" => "m²",
        "delta0" | "delta1" | "delta2" | "beta" | "n" => "–",
        "v0" | "vc0" => "m³",
        "rho0" => "kg/m³",
        "p0" | "pa" => "Pa (absolute)",
        "bulk_modulus" | "pk" => "Pa",
        "mu" => "1/Pa",
        _ => return None,
    })
}

/// Tolerance on `delta1 + delta2 = 1`.
const DELTA_SUM_TOL: f64 = 1e-9;

impl TwinTubeParams {
    /// The Delphi damper of the paper (Sec. 3), with `V_C0 = 2 V0`.
    pub fn paper() -> Self {
        Self {
            l: 0.195,
            a1: 5.03e-4,
            a2: 6.16e-4,
            a_max_ab: 1.02e-5,
            a_max_ba: 2.04e-5,
            a_max_bc: 6.79e-6,
            a_max_cb: 6.79e-6,
            a_const_ab: None,
            a_const_ba: None,
            a_const_bc: None,
            a_const_cb: None,
            delta0: 0.1,
            delta1: 0.4,
            delta2: 0.6,
            beta: 0.8,
            v0: 9.0e-5,
            vc0: 1.8e-4,
            rho0: 980.0,
            p0: 6.0e5,
            pa: 101_325.0,
            bulk_modulus: 1.5e9,
            mu: 1e-5,
            n: 1.4,
            pk: 2.0e5,
        }
    }

    /// Permanently open areas `[AB, BA, BC, CB]` [m²]: the explicit value where set, the
    /// paper's δ0 rule otherwise (Sec. 3: both piston-valve constants use `Amax_BA`, both
    /// base-valve constants `Amax_CB`).
    pub fn const_areas(&self) -> [f64; 4] {
        let piston = self.delta0 * self.a_max_ba;
        let base = self.delta0 * self.a_max_cb;
        [
            self.a_const_ab.unwrap_or(piston),
            self.a_const_ba.unwrap_or(piston),
            self.a_const_bc.unwrap_or(base),
            self.a_const_cb.unwrap_or(base),
        ]
    }

    /// The value of the canonical parameter `name` (the effective value of an `a_const_*`
    /// that follows the δ0 rule); `None` for a name not in [`CANONICAL_NAMES`].
    pub fn get(&self, name: &str) -> Option<f64> {
        let [ab, ba, bc, cb] = self.const_areas();
        Some(match name {
            "l" => self.l,
            "a1" => self.a1,
            "a2" => self.a2,
            "a_max_ab" => self.a_max_ab,
            "a_max_ba" => self.a_max_ba,
            "a_max_bc" => self.a_max_bc,
            "a_max_cb" => self.a_max_cb,
            "a_const_ab" => ab,
            "a_const_ba" => ba,
            "a_const_bc" => bc,
            "a_const_cb" => cb,
            "delta0" => self.delta0,
            "delta1" => self.delta1,
            "delta2" => self.delta2,
            "beta" => self.beta,
            "v0" => self.v0,
            "vc0" => self.vc0,
            "rho0" => self.rho0,
            "p0" => self.p0,
            "pa" => self.pa,
            "bulk_modulus" => self.bulk_modulus,
            "mu" => self.mu,
            "n" => self.n,
            "pk" => self.pk,
            _ => return None,
        })
    }

    /// Sets the canonical parameter `name` to `value` (an `a_const_*` becomes explicit);
    /// returns `false`, changing nothing, for a name not in [`CANONICAL_NAMES`]. Not
    /// validated: call [`Self::validate`].
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match name {
            "l" => &mut self.l,
            "a1" => &mut self.a1,
            "a2" => &mut self.a2,
            "a_max_ab" => &mut self.a_max_ab,
            "a_max_ba" => &mut self.a_max_ba,
            "a_max_bc" => &mut self.a_max_bc,
            "a_max_cb" => &mut self.a_max_cb,
            "a_const_ab" => self.a_const_ab.insert(0.0),
            "a_const_ba" => self.a_const_ba.insert(0.0),
            "a_const_bc" => self.a_const_bc.insert(0.0),
            "a_const_cb" => self.a_const_cb.insert(0.0),
            "delta0" => &mut self.delta0,
            "delta1" => &mut self.delta1,
            "delta2" => &mut self.delta2,
            "beta" => &mut self.beta,
            "v0" => &mut self.v0,
            "vc0" => &mut self.vc0,
            "rho0" => &mut self.rho0,
            "p0" => &mut self.p0,
            "pa" => &mut self.pa,
            "bulk_modulus" => &mut self.bulk_modulus,
            "mu" => &mut self.mu,
            "n" => &mut self.n,
            "pk" => &mut self.pk,
            _ => return false,
        };
        *slot = value;
        true
    }

    /// Checks every field; the first violation is returned naming the field, its value and
    /// what is allowed. The checks run in this order: every quantity positive, each within
    /// its physical range (the constant areas a file gives among them: from 0 to 1 m²), the
    /// relations between them (a2 > a1, β ≤ 1, 1 ≤ n ≤ 5/3), the valve fractions and pk.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        self.validate_positive()?;
        self.validate_ranges()?;
        self.validate_relations()?;
        self.validate_valve_split()
    }

    /// Every quantity finite and > 0.
    fn validate_positive(&self) -> Result<(), InvalidValue> {
        let positive: [(&'static str, f64, &'static str); 16] = [
            ("l", self.l, "m"),
            ("a1", self.a1, "m²"),
            ("a2", self.a2, "m²"),
            ("a_max_ab", self.a_max_ab, "m²"),
            ("a_max_ba", self.a_max_ba, "m²"),
            ("a_max_bc", self.a_max_bc, "m²"),
            ("a_max_cb", self.a_max_cb, "m²"),
            ("beta", self.beta, "–"),
            ("v0", self.v0, "m³"),
            ("vc0", self.vc0, "m³"),
            ("rho0", self.rho0, "kg/m³"),
            ("p0", self.p0, "Pa (absolute)"),
            ("pa", self.pa, "Pa (absolute)"),
            ("bulk_modulus", self.bulk_modulus, "Pa"),
            ("mu", self.mu, "1/Pa"),
            ("n", self.n, "–"),
        ];
        for (field, value, unit) in positive {
            if !crate::error::is_positive_quantity(value) {
                let allowed =
                    crate::error::positive_allowed(value, format!("a finite value > 0 [{unit}]"));
                let value = crate::error::positive_value(value);
                return Err(InvalidValue::new(field, value, allowed));
            }
        }
        Ok(())
    }

    /// Physical ranges that catch a unit slip and an absurd value.
    fn validate_ranges(&self) -> Result<(), InvalidValue> {
        // physical ranges that catch a unit slip and an absurd value (1e300 failed at t = 0
        // with "step size underflow", naming no field; docs/reliability.md)
        // the constant areas the file gives (the δ0 rule's are checked through δ0 below)
        let [ca_ab, ca_ba, ca_bc, ca_cb] = [
            self.a_const_ab,
            self.a_const_ba,
            self.a_const_bc,
            self.a_const_cb,
        ]
        .map(|a| a.unwrap_or(0.0));
        let ranges: [(&'static str, f64, (f64, f64), &'static str); 18] = [
            ("l", self.l, (1e-3, 2.0), "a half-stroke [m] (1 mm to 2 m)"),
            ("a1", self.a1, (1e-8, 1.0), "an annulus area [m²]"),
            ("a2", self.a2, (1e-8, 1.0), "a piston area [m²]"),
            ("a_max_ab", self.a_max_ab, (1e-12, 1.0), "a valve area [m²]"),
            ("a_max_ba", self.a_max_ba, (1e-12, 1.0), "a valve area [m²]"),
            ("a_max_bc", self.a_max_bc, (1e-12, 1.0), "a valve area [m²]"),
            ("a_max_cb", self.a_max_cb, (1e-12, 1.0), "a valve area [m²]"),
            (
                "a_const_ab",
                ca_ab,
                (0.0, 1.0),
                "a constant (bleed) area [m²]",
            ),
            (
                "a_const_ba",
                ca_ba,
                (0.0, 1.0),
                "a constant (bleed) area [m²]",
            ),
            (
                "a_const_bc",
                ca_bc,
                (0.0, 1.0),
                "a constant (bleed) area [m²]",
            ),
            (
                "a_const_cb",
                ca_cb,
                (0.0, 1.0),
                "a constant (bleed) area [m²]",
            ),
            (
                "mu",
                self.mu,
                (1e-12, 1e-2),
                "a valve compliance [1/Pa] (the paper's is 1e-5, 1/bar)",
            ),
            (
                "p0",
                self.p0,
                (1e4, 1e8),
                "a gas charge pressure [Pa, absolute] (0.1 to 1000 bar)",
            ),
            (
                "pa",
                self.pa,
                (1e3, 1e6),
                "an atmospheric pressure [Pa, absolute]",
            ),
            (
                "v0",
                self.v0,
                (1e-8, 1e-2),
                "a gas volume [m³] (0.01 cm³ to 10 l)",
            ),
            (
                "vc0",
                self.vc0,
                (1e-8, 1e-2),
                "an oil volume [m³] (0.01 cm³ to 10 l)",
            ),
            ("rho0", self.rho0, (100.0, 3000.0), "an oil density [kg/m³]"),
            (
                "bulk_modulus",
                self.bulk_modulus,
                (1e6, 1e11),
                "an oil bulk modulus [Pa] (oils are 1e9 to 2e9)",
            ),
        ];
        for (field, value, (lo, hi), what) in ranges {
            if !(lo..=hi).contains(&value) {
                return Err(InvalidValue::new(
                    field,
                    crate::error::positive_value(value),
                    format!("{what} from {} to {}", bound(lo), bound(hi)),
                ));
            }
        }
        Ok(())
    }

    /// The relations between quantities: a2 > a1, β ≤ 1, 1 ≤ n ≤ 5/3.
    fn validate_relations(&self) -> Result<(), InvalidValue> {
        if self.a2 <= self.a1 {
            return Err(InvalidValue::new(
                "a2",
                self.a2,
                format!(
                    "a2 > a1 = {} m² (the full piston area exceeds the annulus by the rod area)",
                    self.a1
                ),
            ));
        }
        if self.beta > 1.0 {
            return Err(InvalidValue::new(
                "beta",
                self.beta,
                "a discharge coefficient in (0, 1]",
            ));
        }
        if !(self.n >= 1.0 && self.n <= 5.0 / 3.0) {
            return Err(InvalidValue::new(
                "n",
                self.n,
                "a polytropic index in [1, 5/3] (1 isothermal, 1.4 adiabatic nitrogen)",
            ));
        }
        Ok(())
    }

    /// The valve fractions δ0, δ1, δ2 (δ1 + δ2 = 1) and the opening pressure difference pk.
    fn validate_valve_split(&self) -> Result<(), InvalidValue> {
        let fractions = [
            ("delta0", self.delta0, 10.0),
            ("delta1", self.delta1, 1.0),
            ("delta2", self.delta2, 1.0),
        ];
        for (field, value, max) in fractions {
            if !(value.is_finite() && value >= 0.0 && value <= max) {
                let allowed = if max == 1.0 {
                    "a fraction in [0, 1]".to_string()
                } else {
                    format!(
                        "a finite value >= 0, at most {max} (the constant areas' share of \
                             the maximum)"
                    )
                };
                return Err(InvalidValue::new(field, value, allowed));
            }
        }
        if (self.delta1 + self.delta2 - 1.0).abs() > DELTA_SUM_TOL {
            return Err(InvalidValue::new(
                "delta2",
                self.delta2,
                format!(
                    "delta1 + delta2 = 1 (delta1 = {}, so delta2 = {})",
                    self.delta1,
                    1.0 - self.delta1
                ),
            ));
        }
        if !(self.pk.is_finite() && (0.0..=1e8).contains(&self.pk)) {
            return Err(InvalidValue::new(
                "pk",
                crate::error::positive_value(self.pk),
                "a valve opening pressure difference from 0 to 1e8 Pa (1000 bar; the paper's \
                 is 2 bar)",
            ));
        }
        Ok(())
    }
}

/// A range's bound as a message shows it: `0`, `0.5`, `1000`, `1e-12`, `1e8`.
fn bound(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn get_and_set_reach_the_field_that_the_file_key_names() {
        // every canonical name: `set` writes the field that the JSON key of that name
        // deserialises into, and `get` reads it back
        for (k, name) in CANONICAL_NAMES.iter().enumerate() {
            let value = 0.001 * (k as f64 + 1.0);
            let mut by_set = TwinTubeParams::paper();
            assert!(by_set.set(name, value), "{name}");
            let by_file: TwinTubeParams =
                serde_json::from_value(serde_json::json!({ *name: value })).unwrap();
            assert_eq!(by_set, by_file, "{name}");
            assert_eq!(by_set.get(name), Some(value), "{name}");
        }
        assert!(CANONICAL_NAMES.iter().all(|n| unit_of(n).is_some()));
        assert_eq!(unit_of("deltaO"), None);
        let mut p = TwinTubeParams::paper();
        assert!(!p.set("deltaO", 1.0));
        assert_eq!(p, TwinTubeParams::paper());
        assert_eq!(p.get("deltaO"), None);
        // an a_const that follows the rule reads as its effective value
        assert_eq!(p.get("a_const_ab"), Some(0.1 * 2.04e-5));
    }
}
