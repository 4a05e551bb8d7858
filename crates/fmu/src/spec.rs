//! What an FMU holds of its damper: the resource file `resources/damper.json` that
//! `qcar fmu` writes and the binary reads at `fmi2Instantiate`, and the variables
//! (inputs, outputs, parameters) that the model description declares and the binary serves,
//! both derived from the one [`FmuSpec`] so that they cannot disagree.

use damper::{
    CANONICAL_NAMES, Damper, FvMap, Interpolation, InvalidValue, Linear, OrificeLaw,
    PiecewiseLinear, TwinTube, TwinTubeParams, unit_of,
};
use serde::{Deserialize, Serialize};

/// The name of the resource file inside the FMU's `resources/` folder.
pub const RESOURCE_FILE: &str = "damper.json";

/// Largest resource file the binary reads [bytes] (a map of 100 000 points is some 5 MB).
pub const MAX_RESOURCE_BYTES: u64 = 64 << 20;

/// The damper of an FMU, as its resource file holds it: every value resolved (a map's table
/// in place, every twin-tube parameter present), so that the binary needs no other file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum FmuDamper {
    /// The twin-tube of Ferdek & Łuczko (2012), eqs. (2.1)–(2.15).
    TwinTube {
        /// Canonical parameters (SI, pressures absolute).
        params: TwinTubeParams,
        /// The orifice flow law (default: the regularised law of `docs/damper.md`).
        #[serde(default)]
        orifice_law: OrificeLaw,
    },
    /// `F = c v`.
    Linear {
        /// Damping coefficient c [N s/m].
        c_n_s_m: f64,
    },
    /// Asymmetric piecewise-linear damper.
    PiecewiseLinear(PiecewiseLinear),
    /// A force–velocity table ([`FvMap`]).
    Map {
        /// The points `[v [m/s], F [N]]`, v strictly increasing.
        table: Vec<[f64; 2]>,
        /// Between the points (default PCHIP).
        #[serde(default)]
        interpolation: Interpolation,
        /// Factor on the rebound forces (`v > 0`) [–].
        rebound_scale: f64,
        /// Factor on the compression forces (`v < 0`) [–].
        compression_scale: f64,
    },
}

/// The resource file: the damper, the identity of the FMU and the solver's default tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSpec {
    /// The FMU's GUID (the model description's `guid`): `fmi2Instantiate` refuses another.
    pub guid: String,
    /// The model name (the damper file's name), for messages.
    pub model_name: String,
    /// The damper.
    pub damper: FmuDamper,
    /// Default relative tolerance of the twin-tube's integration [–] (the parameter `rtol`).
    pub rtol: f64,
}

/// Whether a variable is an input, an output or a parameter (FMI's `causality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the host at every communication point (variability continuous).
    Input,
    /// Computed by the FMU (continuous Reals, the discrete Boolean).
    Output,
    /// Set before initialisation only (variability fixed).
    Parameter,
}

/// The FMI type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real`.
    Real,
    /// `fmi2Boolean`.
    Boolean,
}

/// One variable of the model description.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name (the damper file's key for a parameter).
    pub name: String,
    /// Its value reference (unique within its [`Kind`]).
    pub vr: u32,
    /// Real or Boolean.
    pub kind: Kind,
    /// Input, output or parameter.
    pub causality: Causality,
    /// The SI unit as the model description names it (`Pa`, `N.s/m`), `None` for a
    /// dimensionless value.
    pub unit: Option<&'static str>,
    /// The start value (inputs and parameters).
    pub start: Option<f64>,
    /// What it is, with its unit and sign convention.
    pub description: String,
}

/// Value reference of the stroke input x [m].
pub const VR_X: u32 = 0;
/// Value reference of the stroke-velocity input v [m/s].
pub const VR_V: u32 = 1;
/// Value reference of the force output F [N].
pub const VR_F: u32 = 2;
/// Value references of the chamber pressures p_A, p_B, p_C [Pa] (twin-tube only).
pub const VR_P: [u32; 3] = [3, 4, 5];
/// Value reference of the lowest chamber pressure [Pa] (twin-tube only).
pub const VR_P_MIN: u32 = 6;
/// Value reference of the power the damper absorbs, F v [W].
pub const VR_POWER: u32 = 7;
/// Value reference of the relative tolerance parameter `rtol` [–] (twin-tube only).
pub const VR_RTOL: u32 = 10;
/// Value reference of the first damper parameter; parameter k has `VR_PARAM0 + k`.
pub const VR_PARAM0: u32 = 100;
/// Boolean value reference of the cavitation indicator (twin-tube only).
pub const VR_CAVITATION: u32 = 0;

/// The SI unit string of the model description for one of the damper crate's units
/// ([`unit_of`]), `None` for a dimensionless one.
pub fn fmi_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "m" => "m",
        "m²" => "m2",
        "m³" => "m3",
        "kg/m³" => "kg/m3",
        "Pa" | "Pa (absolute)" => "Pa",
        "1/Pa" => "1/Pa",
        "N s/m" => "N.s/m",
        "m/s" => "m/s",
        _ => return None,
    })
}

impl FmuDamper {
    /// The damper parameters in value-reference order: name, value, unit as the damper crate
    /// writes it (`m²`), description.
    pub fn parameters(&self) -> Vec<(&'static str, f64, &'static str, String)> {
        match self {
            FmuDamper::TwinTube { params, .. } => CANONICAL_NAMES
                .iter()
                .map(|&name| {
                    let unit = unit_of(name).unwrap_or("–");
                    let value = params.get(name).unwrap_or(f64::NAN);
                    (name, value, unit, twin_tube_description(name, unit))
                })
                .collect(),
            FmuDamper::Linear { c_n_s_m } => vec![(
                "c_n_s_m",
                *c_n_s_m,
                "N s/m",
                "damping coefficient c of F = c v [N s/m]".into(),
            )],
            FmuDamper::PiecewiseLinear(p) => vec![
                (
                    "rebound_low",
                    p.rebound_low,
                    "N s/m",
                    "rebound slope below the knee [N s/m]".into(),
                ),
                (
                    "rebound_high",
                    p.rebound_high,
                    "N s/m",
                    "rebound slope above the knee [N s/m]".into(),
                ),
                (
                    "compression_low",
                    p.compression_low,
                    "N s/m",
                    "compression slope below the knee [N s/m]".into(),
                ),
                (
                    "compression_high",
                    p.compression_high,
                    "N s/m",
                    "compression slope above the knee [N s/m]".into(),
                ),
                (
                    "knee",
                    p.knee,
                    "m/s",
                    "knee velocity, rebound and compression [m/s]".into(),
                ),
            ],
            FmuDamper::Map {
                rebound_scale,
                compression_scale,
                ..
            } => vec![
                (
                    "rebound_scale",
                    *rebound_scale,
                    "–",
                    "factor on the table's rebound forces (v > 0), > 0 and ≤ 1000 [–]".into(),
                ),
                (
                    "compression_scale",
                    *compression_scale,
                    "–",
                    "factor on the table's compression forces (v < 0), > 0 and ≤ 1000 [–]".into(),
                ),
            ],
        }
    }

    /// Whether the model has the twin-tube's chamber pressures (and its integration).
    pub fn is_twin_tube(&self) -> bool {
        matches!(self, FmuDamper::TwinTube { .. })
    }

    /// The model's name as the model description gives it.
    pub fn model_label(&self) -> &'static str {
        match self {
            FmuDamper::TwinTube { .. } => "twin-tube (Ferdek & Łuczko 2012)",
            FmuDamper::Linear { .. } => "linear",
            FmuDamper::PiecewiseLinear(_) => "piecewise linear",
            FmuDamper::Map { .. } => "force–velocity map",
        }
    }

    /// The damper with parameter k set to `values[k]` ([`Self::parameters`] order) and, for
    /// the twin-tube, the constant areas `a_const_*` explicit only where `explicit` says so
    /// (the others follow the δ0 rule of the parameters given). Errors name the parameter as
    /// the model description does.
    pub fn build(
        &self,
        values: &[f64],
        explicit_const: &[bool; 4],
    ) -> Result<Box<dyn Damper>, InvalidValue> {
        let names: Vec<&str> = self.parameters().iter().map(|p| p.0).collect();
        debug_assert_eq!(names.len(), values.len());
        Ok(match self {
            FmuDamper::TwinTube {
                params,
                orifice_law,
            } => {
                let mut p = params.clone();
                for (name, &value) in names.iter().zip(values) {
                    p.set(name, value);
                }
                // the constant areas the host did not set and the file did not give follow δ0
                for (k, slot) in [
                    &mut p.a_const_ab,
                    &mut p.a_const_ba,
                    &mut p.a_const_bc,
                    &mut p.a_const_cb,
                ]
                .into_iter()
                .enumerate()
                {
                    if !explicit_const[k] {
                        *slot = None;
                    }
                }
                Box::new(TwinTube::new(p, *orifice_law)?)
            }
            FmuDamper::Linear { .. } => {
                Box::new(Linear::new(values[0]).map_err(|e| InvalidValue {
                    field: "c_n_s_m".into(),
                    ..e
                })?)
            }
            FmuDamper::PiecewiseLinear(_) => {
                let p = PiecewiseLinear {
                    rebound_low: values[0],
                    rebound_high: values[1],
                    compression_low: values[2],
                    compression_high: values[3],
                    knee: values[4],
                };
                p.validate()?;
                Box::new(p)
            }
            FmuDamper::Map {
                table,
                interpolation,
                ..
            } => Box::new(FvMap::scaled(table, *interpolation, values[0], values[1])?),
        })
    }

    /// Which of the twin-tube's constant areas `[AB, BA, BC, CB]` the file gives explicitly
    /// (the others follow the δ0 rule); all `false` for another model.
    pub fn explicit_const_areas(&self) -> [bool; 4] {
        match self {
            FmuDamper::TwinTube { params, .. } => [
                params.a_const_ab.is_some(),
                params.a_const_ba.is_some(),
                params.a_const_bc.is_some(),
                params.a_const_cb.is_some(),
            ],
            _ => [false; 4],
        }
    }
}

/// The description of the twin-tube parameter `name` with its unit.
fn twin_tube_description(name: &str, unit: &str) -> String {
    let what = match name {
        "l" => "half the working length of the inner cylinder, the stroke limit (eq. 2.10)",
        "a1" => "annular piston area on the rod side, chamber A",
        "a2" => "full piston area, chamber B (a2 > a1)",
        "a_max_ab" => "maximum variable area of the piston valve, rebound flow A to B",
        "a_max_ba" => "maximum variable area of the piston valve, compression flow B to A",
        "a_max_bc" => "maximum variable area of the base valve, compression flow B to C",
        "a_max_cb" => "maximum variable area of the base valve, rebound flow C to B",
        "a_const_ab" => "permanently open area A to B (default delta0 a_max_ba)",
        "a_const_ba" => "permanently open area B to A (default delta0 a_max_ba)",
        "a_const_bc" => "permanently open area B to C (default delta0 a_max_cb)",
        "a_const_cb" => "permanently open area C to B (default delta0 a_max_cb)",
        "delta0" => "permanently open fraction of the maximum areas",
        "delta1" => "fraction of the variable area that opens from dp = 0",
        "delta2" => "fraction of the variable area that opens from dp = pk (delta1 + delta2 = 1)",
        "beta" => "discharge coefficient of every orifice, (0, 1] (eqs. 2.5-2.6)",
        "v0" => "nitrogen volume in the reservoir at p0 (eq. 2.12)",
        "vc0" => "oil volume in the reservoir at p0",
        "rho0" => "oil density at atmospheric pressure (eq. 2.7)",
        "p0" => "gas charge pressure, absolute: every chamber's pressure at rest",
        "pa" => "atmospheric pressure, absolute (eq. 2.7)",
        "bulk_modulus" => "bulk modulus of the oil (eqs. 2.7, 2.15)",
        "mu" => "compliance of the valve discs (eq. 2.9)",
        "n" => "polytropic index of the nitrogen, [1, 5/3] (eq. 2.12)",
        "pk" => "pressure difference at which the second valve channels open (eq. 2.9)",
        _ => "twin-tube parameter",
    };
    format!("{what} [{unit}]")
}

impl FmuSpec {
    /// Every variable of the model description, in its order (inputs, outputs, the
    /// tolerance, the damper parameters).
    pub fn variables(&self) -> Vec<Variable> {
        let real = |name: &str, vr, causality, unit, start, description: &str| Variable {
            name: name.into(),
            vr,
            kind: Kind::Real,
            causality,
            unit,
            start,
            description: description.into(),
        };
        let mut vars = vec![
            real(
                "x",
                VR_X,
                Causality::Input,
                Some("m"),
                Some(0.0),
                "stroke from mid-stroke, positive in extension (rebound) [m]",
            ),
            real(
                "v",
                VR_V,
                Causality::Input,
                Some("m/s"),
                Some(0.0),
                "stroke velocity dx/dt, positive in extension (rebound) [m/s]",
            ),
            real(
                "F",
                VR_F,
                Causality::Output,
                Some("N"),
                None,
                "damper force, positive in rebound (tension), so that F v is the power it absorbs [N]",
            ),
            real(
                "power",
                VR_POWER,
                Causality::Output,
                Some("W"),
                None,
                "power the damper absorbs, F v [W]",
            ),
        ];
        if self.damper.is_twin_tube() {
            for (k, chamber) in ["A", "B", "C"].iter().enumerate() {
                let what = match k {
                    0 => "rebound chamber A (rod side), absolute [Pa]",
                    1 => "compression chamber B (below the piston), absolute [Pa]",
                    _ => "reservoir C (gas-charged), absolute [Pa]",
                };
                vars.push(real(
                    &format!("p_{chamber}"),
                    VR_P[k],
                    Causality::Output,
                    Some("Pa"),
                    None,
                    &format!("pressure of the {what}"),
                ));
            }
            vars.push(real(
                "p_min",
                VR_P_MIN,
                Causality::Output,
                Some("Pa"),
                None,
                "lowest of the three chamber pressures, absolute [Pa]",
            ));
            vars.push(Variable {
                name: "cavitation".into(),
                vr: VR_CAVITATION,
                kind: Kind::Boolean,
                causality: Causality::Output,
                unit: None,
                start: None,
                description: format!(
                    "true while the lowest chamber pressure is below {} Pa (0.1 bar absolute), \
                     where the oil would cavitate: the model, which has no cavitation, is \
                     outside its validity",
                    damper::CAVITATION_PA
                ),
            });
            vars.push(real(
                "rtol",
                VR_RTOL,
                Causality::Parameter,
                None,
                Some(self.rtol),
                "relative tolerance of the chamber pressures' integration (Rosenbrock \
                 Rodas4P2, absolute tolerance rtol p0) between communication points [-]",
            ));
        }
        for (k, (name, value, unit, description)) in
            self.damper.parameters().into_iter().enumerate()
        {
            vars.push(real(
                name,
                VR_PARAM0 + k as u32,
                Causality::Parameter,
                fmi_unit(unit),
                Some(value),
                &description,
            ));
        }
        vars
    }
}
