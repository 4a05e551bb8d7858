//! The scenario file format: the types a scenario file deserialises into (after the
//! vehicle's preset was filled in), from which the JSON Schema is derived.

use std::path::PathBuf;

use damper::ode::Method;
use damper::{Interpolation, OrificeLaw, PiecewiseLinear, TwinTubeParams};
use schemars::{Schema, SchemaGenerator, json_schema};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use vehicle::{EusamaSpec, QuarterCarParams, RoadSpec};

/// The damper of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum DamperSpec {
    /// The twin-tube model; `params` overrides any canonical parameter (missing: the
    /// paper's values).
    TwinTube {
        /// Canonical parameters (SI).
        #[serde(default)]
        params: TwinTubeParams,
    },
    /// A damper JSON file, relative to the scenario file: an object of canonical twin-tube
    /// names (`{"pk": 3e5, ...}`), or a damper of any other model written as here
    /// (`{"model": "linear", "c_n_s_m": 1500}`).
    File {
        /// Path of the file.
        path: PathBuf,
    },
    /// Linear viscous damper `F = c v`.
    Linear {
        /// Damping coefficient [N s/m].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = damper::model::equivalent::MAX_LINEAR_C_N_S_M))]
        c_n_s_m: f64,
    },
    /// Asymmetric piecewise-linear damper.
    PiecewiseLinear(PiecewiseLinear),
    /// A damper given by its force–velocity table ([`damper::FvMap`]).
    Map(MapSpec),
}

impl DamperSpec {
    /// The `model` key of the spec (`twin_tube`, `file`, `linear`, `piecewise_linear`,
    /// `map`).
    pub fn model_name(&self) -> &'static str {
        match self {
            Self::TwinTube { .. } => "twin_tube",
            Self::File { .. } => "file",
            Self::Linear { .. } => "linear",
            Self::PiecewiseLinear(_) => "piecewise_linear",
            Self::Map(_) => "map",
        }
    }
}

/// A map damper as a file gives it: its points from a CSV file `v [m/s], F [N]` (`file`) or
/// inline (`table`), one of the two, rebound positive, the point `[0, 0]` among them; the
/// resolved scenario holds the table ([`super::resolve_map`]). The scales make the halves of
/// the curve a tune study's variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// CSV file of the points, relative to the file that names it (exclusive with `table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// The points `[v [m/s], F [N]]`, `v` strictly increasing (exclusive with `file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<Vec<[f64; 2]>>,
    /// The force between the points (default `pchip`: monotone cubic, no overshoot;
    /// `linear`: straight lines). Beyond the table: the end segments' lines.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Factor on the table's rebound forces (`v > 0`) [–] (default 1; finite and > 0).
    #[serde(default = "one")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = damper::model::map::MAX_SCALE))]
    pub rebound_scale: f64,
    /// Factor on the table's compression forces (`v < 0`) [–] (default 1; finite and > 0).
    #[serde(default = "one")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = damper::model::map::MAX_SCALE))]
    pub compression_scale: f64,
}

/// The default of a scale: 1.
fn one() -> f64 {
    1.0
}

impl MapSpec {
    /// The map damper of these points (the table in place, [`super::resolve_map`]), its
    /// halves scaled: errors name the field (`table[3]`, `rebound_scale`).
    pub fn build(&self) -> Result<damper::FvMap, damper::InvalidValue> {
        let Some(table) = &self.table else {
            return Err(damper::InvalidValue::new(
                "table",
                "no points",
                "the points `[[v, F], ...]` or a `file` of them",
            ));
        };
        damper::FvMap::scaled(
            table,
            self.interpolation,
            self.rebound_scale,
            self.compression_scale,
        )
    }
}

/// Integrator settings of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Relative tolerance [–] (default 1e-6).
    #[serde(default = "default_rtol")]
    #[schemars(extend("minimum" = damper::ode::options::MIN_RTOL, "exclusiveMaximum" = 0.1))]
    pub rtol: f64,
    /// Orifice law of the twin-tube damper (default regularized, dp_t = 100 Pa).
    #[serde(default)]
    pub orifice_law: OrificeLaw,
    /// Integration method (default rodas4p2).
    #[serde(default)]
    pub method: Method,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            rtol: default_rtol(),
            orifice_law: OrificeLaw::default(),
            method: Method::default(),
        }
    }
}

/// [`damper::ode::DEFAULT_RTOL`], the integrator's own default.
fn default_rtol() -> f64 {
    damper::ode::DEFAULT_RTOL
}

/// Settings of the obstacle path's co-simulation (rapier wheel, damper substeps).
#[cfg(feature = "rapier")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoSimulationSpec {
    /// Physics step [s] (default 1e-3; at most 1e-3: a 2 ms step was measured to fail).
    #[serde(default = "default_step_s")]
    #[schemars(range(min = vehicle::obstacle::MIN_STEP_S, max = vehicle::obstacle::MAX_STEP_S))]
    pub step_s: f64,
    /// Backward-Euler substeps of the damper states per physics step (default 4, 1–1000).
    #[serde(default = "default_substeps")]
    #[schemars(range(min = 1, max = 1000))]
    pub damper_substeps: u32,
}

#[cfg(feature = "rapier")]
impl Default for CoSimulationSpec {
    fn default() -> Self {
        Self {
            step_s: default_step_s(),
            damper_substeps: default_substeps(),
        }
    }
}

/// [`vehicle::obstacle::DEFAULT_STEP_S`], the obstacle path's own default.
#[cfg(feature = "rapier")]
fn default_step_s() -> f64 {
    vehicle::obstacle::DEFAULT_STEP_S
}

/// [`vehicle::obstacle::DEFAULT_DAMPER_SUBSTEPS`], the obstacle path's own default.
#[cfg(feature = "rapier")]
fn default_substeps() -> u32 {
    vehicle::obstacle::DEFAULT_DAMPER_SUBSTEPS
}

/// A scenario as written in a file (after the vehicle's preset was filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name (used for output file names).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The quarter car: a preset name and any overridden parameters.
    #[schemars(schema_with = "vehicle_schema")]
    pub vehicle: QuarterCarParams,
    /// The damper.
    pub damper: DamperSpec,
    /// The road (exclusive with `eusama`).
    #[serde(default)]
    pub road: Option<RoadSpec>,
    /// The EUSAMA rig instead of a road.
    #[serde(default)]
    pub eusama: Option<EusamaSpec>,
    /// An obstacle course (kerbs, bumps, potholes, cleats, blocks) driven on the rapier path,
    /// the wheel a rigid cylinder of the vehicle's wheel radius and width, instead of a road.
    #[cfg(feature = "rapier")]
    #[serde(default)]
    pub course: Option<vehicle::road::course::Course>,
    /// Co-simulation settings of the obstacle path (with `course` only).
    #[cfg(feature = "rapier")]
    #[serde(default)]
    pub co_simulation: Option<CoSimulationSpec>,
    /// Forward speed on the road [m/s], 0.01 to 120 (`SPEED_M_S`).
    #[serde(default)]
    #[schemars(range(min = super::SPEED_M_S.0, max = super::SPEED_M_S.1))]
    pub speed_m_s: Option<f64>,
    /// Simulated time [s] (or give `distance_m` on a road).
    #[serde(default)]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = super::MAX_SAMPLES / crate::metrics::wk_filter::MIN_RATE_HZ))]
    pub duration_s: Option<f64>,
    /// Distance to drive [m] (alternative to `duration_s`).
    #[serde(default)]
    pub distance_m: Option<f64>,
    /// Integrator settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Sample rate of outputs and metrics [Hz] (default 1000; ≥ 1000 for the Wk filter).
    #[serde(default = "default_rate")]
    #[schemars(range(min = crate::metrics::wk_filter::MIN_RATE_HZ, max = super::MAX_SAMPLE_RATE_HZ))]
    pub sample_rate_hz: f64,
}

impl ScenarioFile {
    /// The scenario at `factor` times its speed over the same distance: a drive given by its
    /// duration takes `1 / factor` of it (a study's release check at other speeds).
    pub fn at_speed(&mut self, factor: f64) {
        if let Some(v) = self.speed_m_s.as_mut() {
            *v *= factor;
        }
        if self.distance_m.is_none()
            && let Some(d) = self.duration_s.as_mut()
        {
            *d /= factor;
        }
    }
}

/// [`vehicle::DEFAULT_SAMPLE_RATE_HZ`], the vehicle's own default.
fn default_rate() -> f64 {
    vehicle::DEFAULT_SAMPLE_RATE_HZ
}

/// Removes `required` from a definition: the vehicle's fields fill from its preset.
fn all_optional(generator: &mut SchemaGenerator, name: &str) -> Value {
    let defs = generator.definitions_mut();
    let mut def = defs.get(name).cloned().unwrap_or(Value::Null);
    if let Some(obj) = def.as_object_mut() {
        obj.remove("required");
    }
    if let Some(slot) = defs.get_mut(name) {
        *slot = def.clone();
    }
    def
}

/// Schema of `vehicle`: a preset name and any of the quarter car's fields, each optional
/// (missing fields come from the preset; nested objects such as `bump_stop` merge).
fn vehicle_schema(generator: &mut SchemaGenerator) -> Schema {
    let preset = generator.subschema_for::<vehicle::Preset>();
    generator.subschema_for::<vehicle::QuarterCarParams>();
    all_optional(generator, "StopParams");
    let mut params = all_optional(generator, "QuarterCarParams");
    if let Some(props) = params.get_mut("properties").and_then(Value::as_object_mut) {
        props.insert("preset".into(), preset.to_value());
    }
    let mut schema = json_schema!({
        "description": "The quarter car: `preset` (default mathworks) and any field to override."
    });
    if let (Some(obj), Value::Object(p)) = (schema.as_object_mut(), params) {
        for (k, v) in p {
            obj.entry(k).or_insert(v);
        }
    }
    schema
}
