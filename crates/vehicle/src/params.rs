//! Quarter-car parameters, presets from the literature, and validation.

use damper::InvalidValue;
use serde::{Deserialize, Serialize};

/// A progressive elastic end stop (bump or rebound), acting on the suspension once the
/// travel from static ride height exceeds the clearance:
/// `F = k_lin δ + k_cubic δ³`, `δ` the travel beyond the clearance [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StopParams {
    /// Wheel travel from static ride height at the design load at which the stop engages
    /// [m] (> 0).
    #[schemars(range(min = limits::STOP_CLEARANCE_M.0, max = limits::STOP_CLEARANCE_M.1))]
    pub clearance_m: f64,
    /// Linear rate of the stop at the wheel [N/m] (> 0).
    #[schemars(range(min = limits::STOP_K_LIN_N_M.0, max = limits::STOP_K_LIN_N_M.1))]
    pub k_lin_n_m: f64,
    /// Cubic (progressive) coefficient at the wheel [N/m³] (≥ 0).
    #[schemars(range(min = limits::STOP_K_CUBIC_N_M3.0, max = limits::STOP_K_CUBIC_N_M3.1))]
    pub k_cubic_n_m3: f64,
}

impl StopParams {
    /// Stop force [N] (≥ 0) and its derivative [N/m] at `travel` from static ride height
    /// (in the stop's own direction, positive towards the stop).
    #[inline]
    pub fn force(&self, travel: f64) -> (f64, f64) {
        let d = travel - self.clearance_m;
        if d <= 0.0 {
            return (0.0, 0.0);
        }
        (
            self.k_lin_n_m * d + self.k_cubic_n_m3 * d * d * d,
            self.k_lin_n_m + 3.0 * self.k_cubic_n_m3 * d * d,
        )
    }

    fn validate(&self, name: &str) -> Result<(), InvalidValue> {
        positive(&format!("{name}.clearance_m"), self.clearance_m, "m")?;
        positive(&format!("{name}.k_lin_n_m"), self.k_lin_n_m, "N/m")?;
        if !(self.k_cubic_n_m3.is_finite() && self.k_cubic_n_m3 >= 0.0) {
            return Err(InvalidValue::new(
                format!("{name}.k_cubic_n_m3"),
                self.k_cubic_n_m3,
                "a finite value >= 0 [N/m³]",
            ));
        }
        use limits::*;
        let f = |k: &str| format!("{name}.{k}");
        in_range(
            &f("clearance_m"),
            self.clearance_m,
            STOP_CLEARANCE_M,
            "a clearance [m]",
        )?;
        in_range(
            &f("k_lin_n_m"),
            self.k_lin_n_m,
            STOP_K_LIN_N_M,
            "a rate [N/m]",
        )?;
        in_range(
            &f("k_cubic_n_m3"),
            self.k_cubic_n_m3,
            STOP_K_CUBIC_N_M3,
            "a coefficient [N/m³]",
        )?;
        Ok(())
    }
}

/// Parameters of the quarter car (one corner of the vehicle). All rates are at the wheel.
///
/// The sprung mass, the stop clearances and the damper's static stroke are stated at the
/// **design load**; `payload_kg` adds mass to it (a laden car) or takes mass from it, and
/// [`QuarterCarParams::at_load`] moves the static ride height by the spring's deflection
/// under that mass, so the stops and the damper's static stroke move with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct QuarterCarParams {
    /// Sprung mass carried by this corner at the design load, m_s [kg].
    #[schemars(range(min = limits::SPRUNG_MASS_KG.0, max = limits::SPRUNG_MASS_KG.1))]
    pub sprung_mass_kg: f64,
    /// Mass added to this corner's design load [kg] (default 0; negative: lighter than the
    /// design load). The static ride height drops by `ΔM g / k_s` of wheel travel
    /// ([`QuarterCarParams::at_load`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub payload_kg: f64,
    /// Unsprung mass (wheel, hub, brake, part of the links), m_u [kg].
    #[schemars(range(min = limits::UNSPRUNG_MASS_KG.0, max = limits::UNSPRUNG_MASS_KG.1))]
    pub unsprung_mass_kg: f64,
    /// Suspension spring rate at the wheel (wheel rate), k_s [N/m].
    #[schemars(range(min = limits::SPRING_RATE_N_M.0, max = limits::SPRING_RATE_N_M.1))]
    pub spring_rate_n_m: f64,
    /// Tyre radial stiffness, k_t [N/m].
    #[schemars(range(min = limits::TYRE_STIFFNESS_N_M.0, max = limits::TYRE_STIFFNESS_N_M.1))]
    pub tyre_stiffness_n_m: f64,
    /// Tyre radial damping, c_t [N s/m] (≥ 0).
    #[schemars(range(min = limits::TYRE_DAMPING_N_S_M.0, max = limits::TYRE_DAMPING_N_S_M.1))]
    pub tyre_damping_n_s_m: f64,
    /// Wheel (loaded tyre) radius [m]; used by the obstacle path.
    #[schemars(range(min = limits::WHEEL_RADIUS_M.0, max = limits::WHEEL_RADIUS_M.1))]
    pub wheel_radius_m: f64,
    /// Tyre width [m]; used by the obstacle path.
    #[schemars(range(min = limits::WHEEL_WIDTH_M.0, max = limits::WHEEL_WIDTH_M.1))]
    pub wheel_width_m: f64,
    /// Damper stroke per unit wheel travel [–] (default 1). The damper's force acts at the
    /// wheel multiplied by this ratio.
    #[serde(default = "one")]
    #[schemars(range(min = limits::MOTION_RATIO.0, max = limits::MOTION_RATIO.1))]
    pub motion_ratio: f64,
    /// Damper stroke position at static ride height at the design load [m], positive in
    /// extension (default 0: mid-stroke); inside the damper's stroke (|x| < l, and l is at
    /// most 2 m).
    #[serde(default)]
    #[schemars(range(min = -2.0, max = 2.0))]
    pub damper_static_stroke_m: f64,
    /// Bump (compression) stop.
    pub bump_stop: StopParams,
    /// Rebound (extension) stop.
    pub rebound_stop: StopParams,
    /// Gravitational acceleration [m/s²] (default 9.80665).
    #[serde(default = "standard_gravity")]
    #[schemars(range(min = limits::GRAVITY_M_S2.0, max = limits::GRAVITY_M_S2.1))]
    pub gravity_m_s2: f64,
}

fn one() -> f64 {
    1.0
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn standard_gravity() -> f64 {
    9.80665
}

fn positive(field: &str, value: f64, unit: &str) -> Result<(), InvalidValue> {
    damper::error::check_positive(field, value, format!("a finite value > 0 [{unit}]"))
}

/// The physical range of each quarter-car parameter (`docs/reliability.md`, "Input
/// limits"): generous bounds around every real vehicle, from a go-kart corner to a heavy
/// truck's, so that a value a thousand times off (a unit slip) or absurd (1e308, 1e-300)
/// is refused before it reaches the model as NaN or infinite metrics.
pub mod limits {
    /// Sprung mass of a corner [kg]: a go-kart's few kg to a truck axle's tonnes.
    pub const SPRUNG_MASS_KG: (f64, f64) = (1.0, 1e5);
    /// Unsprung mass [kg].
    pub const UNSPRUNG_MASS_KG: (f64, f64) = (0.1, 1e4);
    /// Wheel rate of the spring [N/m].
    pub const SPRING_RATE_N_M: (f64, f64) = (1.0, 1e8);
    /// Tyre radial stiffness [N/m].
    pub const TYRE_STIFFNESS_N_M: (f64, f64) = (100.0, 1e9);
    /// Tyre radial damping [N s/m] (0 allowed).
    pub const TYRE_DAMPING_N_S_M: (f64, f64) = (0.0, 1e6);
    /// Wheel radius [m].
    pub const WHEEL_RADIUS_M: (f64, f64) = (0.01, 10.0);
    /// Tyre width [m].
    pub const WHEEL_WIDTH_M: (f64, f64) = (0.001, 10.0);
    /// Damper stroke per wheel travel [–].
    pub const MOTION_RATIO: (f64, f64) = (0.01, 100.0);
    /// Gravitational acceleration [m/s²]: the Moon's 1.6 to well beyond Jupiter's 25.
    pub const GRAVITY_M_S2: (f64, f64) = (0.1, 100.0);
    /// End-stop clearance [m].
    pub const STOP_CLEARANCE_M: (f64, f64) = (1e-6, 10.0);
    /// Linear end-stop rate [N/m].
    pub const STOP_K_LIN_N_M: (f64, f64) = (1.0, 1e10);
    /// Cubic end-stop coefficient [N/m³] (0 allowed).
    pub const STOP_K_CUBIC_N_M3: (f64, f64) = (0.0, 1e15);
}

/// `value` of `field` lies in `range` (inclusive, both finite), else an error naming the
/// range and what it is.
fn in_range(field: &str, value: f64, range: (f64, f64), what: &str) -> Result<(), InvalidValue> {
    let (lo, hi) = range;
    // the lower bound 0 is inclusive and refuses subnormals like the positive quantities
    let low_ok = if lo > 0.0 {
        value >= lo
    } else {
        value == 0.0 || (value > 0.0 && value.is_normal())
    };
    if value.is_finite() && low_ok && value <= hi {
        return Ok(());
    }
    Err(InvalidValue::new(
        field,
        damper::error::positive_value(value),
        format!(
            "{what} from {lo} to {} (the model's physical range, docs/reliability.md)",
            fmt_bound(hi)
        ),
    ))
}

/// A bound as written in the docs: `1e5`, not `100000`.
fn fmt_bound(v: f64) -> String {
    if v >= 1e4 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A published quarter-car parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// MathWorks active-suspension example: m_s 300 kg, m_u 60 kg, k_s 16 kN/m,
    /// k_t 190 kN/m (damper 1000 N s/m).
    Mathworks,
    /// Hrovat-type quarter car: m_s 317.5 kg, m_u 45.4 kg, k_s 22 kN/m, k_t 192 kN/m
    /// (damper 1500 N s/m).
    Hrovat,
    /// The Golden Car (IRI, ASTM E1926) scaled to a 250 kg corner: m_s 250 kg, m_u 37.5 kg,
    /// k_s 15.8 kN/m, k_t 163 kN/m (damper 1500 N s/m).
    GoldenCar,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 3] = [Preset::Mathworks, Preset::Hrovat, Preset::GoldenCar];

    /// The preset's parameters. Masses and rates are the source's; the tyre damping (0),
    /// wheel size (0.30 m radius, 0.205 m width) and stops are not in the sources and are
    /// this project's defaults (see `docs/vehicle.md`).
    pub fn params(self) -> QuarterCarParams {
        let (ms, mu, ks, kt) = match self {
            Preset::Mathworks => (300.0, 60.0, 16_000.0, 190_000.0),
            Preset::Hrovat => (317.5, 45.4, 22_000.0, 192_000.0),
            Preset::GoldenCar => (250.0, 37.5, 15_800.0, 163_000.0),
        };
        QuarterCarParams {
            sprung_mass_kg: ms,
            unsprung_mass_kg: mu,
            spring_rate_n_m: ks,
            tyre_stiffness_n_m: kt,
            tyre_damping_n_s_m: 0.0,
            wheel_radius_m: 0.30,
            wheel_width_m: 0.205,
            payload_kg: 0.0,
            motion_ratio: 1.0,
            damper_static_stroke_m: 0.0,
            bump_stop: StopParams {
                clearance_m: 0.07,
                k_lin_n_m: 1.0e5,
                k_cubic_n_m3: 2.0e8,
            },
            rebound_stop: StopParams {
                clearance_m: 0.08,
                k_lin_n_m: 1.0e5,
                k_cubic_n_m3: 2.0e8,
            },
            gravity_m_s2: standard_gravity(),
        }
    }

    /// The source's linear damping coefficient at the wheel [N s/m].
    pub fn damping_n_s_m(self) -> f64 {
        match self {
            Preset::Mathworks => 1000.0,
            Preset::Hrovat | Preset::GoldenCar => 1500.0,
        }
    }
}

impl Default for QuarterCarParams {
    fn default() -> Self {
        Preset::Mathworks.params()
    }
}

impl QuarterCarParams {
    /// Sprung mass at the payload, `m_s + ΔM` [kg].
    pub fn laden_sprung_mass(&self) -> f64 {
        self.sprung_mass_kg + self.payload_kg
    }

    /// Static wheel load (sprung + unsprung weight, the payload included) [N].
    pub fn static_wheel_load(&self) -> f64 {
        (self.laden_sprung_mass() + self.unsprung_mass_kg) * self.gravity_m_s2
    }

    /// Static tyre deflection [m].
    pub fn static_tyre_deflection(&self) -> f64 {
        self.static_wheel_load() / self.tyre_stiffness_n_m
    }

    /// The static ride-height change under the payload: the wheel travel [m] from the
    /// design load's static position to the laden one, `−ΔM g / k_s` (negative: the body
    /// sits lower). The spring rate is the wheel rate, so the damper's stroke moves by the
    /// motion ratio times it.
    pub fn static_travel_change(&self) -> f64 {
        -self.payload_kg * self.gravity_m_s2 / self.spring_rate_n_m
    }

    /// The quarter car at its payload, with every quantity measured from the laden static
    /// ride height: sprung mass `m_s + ΔM`, travel change `Δd = −ΔM g / k_s`
    /// ([`QuarterCarParams::static_travel_change`]), bump-stop clearance `c_b + Δd`,
    /// rebound-stop clearance `c_r − Δd`, damper static stroke `x_0 + MR Δd`; `payload_kg`
    /// 0. At zero payload it is `self`, bit for bit. Refused (naming `payload_kg`): a
    /// sprung mass outside its range, or a static position on a stop (the linear spring
    /// alone would not carry that load there: the car rests on its bump or rebound stop).
    /// Checks `self` first ([`QuarterCarParams::validate`]).
    pub fn at_load(&self, stroke_limit: f64) -> Result<QuarterCarParams, InvalidValue> {
        self.validate(stroke_limit)?;
        if self.payload_kg == 0.0 {
            let mut p = self.clone();
            p.payload_kg = 0.0; // -0.0 too
            return Ok(p);
        }
        let m = self.sprung_mass_kg + self.payload_kg;
        let (lo, hi) = limits::SPRUNG_MASS_KG;
        if !(m >= lo && m <= hi) {
            return Err(InvalidValue::new(
                "payload_kg",
                damper::error::positive_value(self.payload_kg),
                format!(
                    "a payload that leaves a sprung mass from {lo} to {} kg (sprung_mass_kg is {} kg at the design load)",
                    fmt_bound(hi),
                    self.sprung_mass_kg
                ),
            ));
        }
        let dd = self.static_travel_change();
        let bump = self.bump_stop.clearance_m + dd;
        let rebound = self.rebound_stop.clearance_m - dd;
        let g = self.gravity_m_s2;
        let k = self.spring_rate_n_m;
        // the laden clearances must be clearances the stops accept (≥ their least), else the
        // refusal would name a field the user did not set
        let least = limits::STOP_CLEARANCE_M.0;
        if bump < least {
            // the largest payload allowed, rounded down to 0.01 kg (on the safe side)
            let limit = ((self.bump_stop.clearance_m - least) * k / g * 100.0).floor() / 100.0;
            return Err(InvalidValue::new(
                "payload_kg",
                damper::error::positive_value(self.payload_kg),
                format!(
                    "a payload the spring carries clear of the bump stop: {} kg lowers the body \
                     by ΔM g / k_s = {:.2} mm, and the bump stop engages {:.2} mm below the \
                     design ride height; allowed is at most {limit:.2} kg",
                    damper::error::positive_value(self.payload_kg),
                    -dd * 1e3,
                    self.bump_stop.clearance_m * 1e3,
                ),
            ));
        }
        if rebound < least {
            // the lightest payload allowed, rounded up to 0.01 kg
            let limit = (-(self.rebound_stop.clearance_m - least) * k / g * 100.0).ceil() / 100.0;
            return Err(InvalidValue::new(
                "payload_kg",
                damper::error::positive_value(self.payload_kg),
                format!(
                    "a payload the spring carries clear of the rebound stop: {} kg raises the \
                     body by {:.2} mm, and the rebound stop engages {:.2} mm above the design \
                     ride height; allowed is at least {limit:.2} kg",
                    damper::error::positive_value(self.payload_kg),
                    dd * 1e3,
                    self.rebound_stop.clearance_m * 1e3,
                ),
            ));
        }
        let mut p = self.clone();
        p.sprung_mass_kg = m;
        p.payload_kg = 0.0;
        p.bump_stop.clearance_m = bump;
        p.rebound_stop.clearance_m = rebound;
        p.damper_static_stroke_m = self.damper_static_stroke_m + self.motion_ratio * dd;
        p.validate(stroke_limit)?;
        Ok(p)
    }

    /// Checks every field; `stroke_limit` is the damper's `|x|` limit [m], which both stops
    /// must engage inside of.
    pub fn validate(&self, stroke_limit: f64) -> Result<(), InvalidValue> {
        positive("sprung_mass_kg", self.sprung_mass_kg, "kg")?;
        positive("unsprung_mass_kg", self.unsprung_mass_kg, "kg")?;
        positive("spring_rate_n_m", self.spring_rate_n_m, "N/m")?;
        positive("tyre_stiffness_n_m", self.tyre_stiffness_n_m, "N/m")?;
        if !(self.tyre_damping_n_s_m.is_finite() && self.tyre_damping_n_s_m >= 0.0) {
            return Err(InvalidValue::new(
                "tyre_damping_n_s_m",
                self.tyre_damping_n_s_m,
                "a finite value >= 0 [N s/m]",
            ));
        }
        positive("wheel_radius_m", self.wheel_radius_m, "m")?;
        positive("wheel_width_m", self.wheel_width_m, "m")?;
        positive(
            "motion_ratio",
            self.motion_ratio,
            "– (damper stroke per wheel travel)",
        )?;
        positive("gravity_m_s2", self.gravity_m_s2, "m/s²")?;
        if !self.payload_kg.is_finite() {
            return Err(InvalidValue::new(
                "payload_kg",
                self.payload_kg,
                "a finite mass [kg] (negative: lighter than the design load)",
            ));
        }
        if !self.damper_static_stroke_m.is_finite() {
            return Err(InvalidValue::new(
                "damper_static_stroke_m",
                self.damper_static_stroke_m,
                "a finite stroke [m]",
            ));
        }
        use limits::*;
        let ranges = [
            (
                "sprung_mass_kg",
                self.sprung_mass_kg,
                SPRUNG_MASS_KG,
                "a mass [kg]",
            ),
            (
                "unsprung_mass_kg",
                self.unsprung_mass_kg,
                UNSPRUNG_MASS_KG,
                "a mass [kg]",
            ),
            (
                "spring_rate_n_m",
                self.spring_rate_n_m,
                SPRING_RATE_N_M,
                "a wheel rate [N/m]",
            ),
            (
                "tyre_stiffness_n_m",
                self.tyre_stiffness_n_m,
                TYRE_STIFFNESS_N_M,
                "a stiffness [N/m]",
            ),
            (
                "tyre_damping_n_s_m",
                self.tyre_damping_n_s_m,
                TYRE_DAMPING_N_S_M,
                "a damping [N s/m]",
            ),
            (
                "wheel_radius_m",
                self.wheel_radius_m,
                WHEEL_RADIUS_M,
                "a radius [m]",
            ),
            (
                "wheel_width_m",
                self.wheel_width_m,
                WHEEL_WIDTH_M,
                "a width [m]",
            ),
            (
                "motion_ratio",
                self.motion_ratio,
                MOTION_RATIO,
                "a ratio [–]",
            ),
            (
                "gravity_m_s2",
                self.gravity_m_s2,
                GRAVITY_M_S2,
                "an acceleration [m/s²]",
            ),
        ];
        for (field, value, range, what) in ranges {
            in_range(field, value, range, what)?;
        }
        self.bump_stop.validate("bump_stop")?;
        self.rebound_stop.validate("rebound_stop")?;
        let x0 = self.damper_static_stroke_m;
        if x0.abs() >= stroke_limit {
            return Err(InvalidValue::new(
                "damper_static_stroke_m",
                x0,
                format!("|x| < {stroke_limit} m, the damper's stroke limit"),
            ));
        }
        // the stops must engage while the damper is still inside its stroke
        let at_bump = x0 - self.motion_ratio * self.bump_stop.clearance_m;
        if at_bump <= -stroke_limit {
            return Err(InvalidValue::new(
                "bump_stop.clearance_m",
                self.bump_stop.clearance_m,
                format!(
                    "a clearance that engages before the damper bottoms out: motion_ratio · \
                     clearance < {} m (damper stroke limit {stroke_limit} m, static stroke {x0} m)",
                    stroke_limit + x0
                ),
            ));
        }
        let at_rebound = x0 + self.motion_ratio * self.rebound_stop.clearance_m;
        if at_rebound >= stroke_limit {
            return Err(InvalidValue::new(
                "rebound_stop.clearance_m",
                self.rebound_stop.clearance_m,
                format!(
                    "a clearance that engages before the damper tops out: motion_ratio · \
                     clearance < {} m (damper stroke limit {stroke_limit} m, static stroke {x0} m)",
                    stroke_limit - x0
                ),
            ));
        }
        Ok(())
    }
}
