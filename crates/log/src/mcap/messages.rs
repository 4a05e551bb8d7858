//! The simulator's own protobuf messages of the log (`/quarter_car/state`, `/damper/state`,
//! `/road`, `/metrics`): one struct per channel, field names with their units.

use super::*;

/// `/quarter_car/state`: every mechanical field of a [`vehicle::Sample`], SI.
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct QuarterCarState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground height under the tyre [m].
    pub road_height_m: f64,
    /// Body position [m].
    pub body_z_m: f64,
    /// Body velocity [m/s].
    pub body_v_m_s: f64,
    /// Body acceleration, gravity excluded [m/s²].
    pub body_a_m_s2: f64,
    /// Wheel position [m].
    pub wheel_z_m: f64,
    /// Wheel velocity [m/s].
    pub wheel_v_m_s: f64,
    /// Wheel acceleration [m/s²].
    pub wheel_a_m_s2: f64,
    /// Suspension travel `z_s − z_u` [m], positive in extension.
    pub suspension_travel_m: f64,
    /// Damper stroke [m], positive in extension.
    pub damper_stroke_m: f64,
    /// Damper stroke velocity [m/s].
    pub damper_velocity_m_s: f64,
    /// Damper force [N], positive in rebound.
    pub damper_force_n: f64,
    /// Spring force at the wheel, preload included [N].
    pub spring_force_n: f64,
    /// Stop force at the wheel [N]: positive bump stop, negative rebound stop.
    pub stop_force_n: f64,
    /// Tyre radial force [N] (≥ 0).
    pub tyre_force_n: f64,
    /// Whether the tyre touches the ground.
    pub contact: bool,
    /// The tyre force in kN (`tyre_force_n` / 1000, single precision): a plot's unit, for
    /// Foxglove, whose Plot panel cannot scale a field (its user scripts could, but in 1.48
    /// they leave the 3D panel without the `road` frame's transform at open).
    pub tyre_force_kn: f32,
}

impl From<&Sample> for QuarterCarState {
    fn from(s: &Sample) -> Self {
        Self {
            t_s: s.t,
            distance_m: s.distance_m,
            road_height_m: s.road_height_m,
            body_z_m: s.body_z_m,
            body_v_m_s: s.body_v_m_s,
            body_a_m_s2: s.body_a_m_s2,
            wheel_z_m: s.wheel_z_m,
            wheel_v_m_s: s.wheel_v_m_s,
            wheel_a_m_s2: s.wheel_a_m_s2,
            suspension_travel_m: s.suspension_travel_m,
            damper_stroke_m: s.damper_stroke_m,
            damper_velocity_m_s: s.damper_velocity_m_s,
            damper_force_n: s.damper_force_n,
            spring_force_n: s.spring_force_n,
            stop_force_n: s.stop_force_n,
            tyre_force_n: s.tyre_force_n,
            contact: s.contact,
            tyre_force_kn: (s.tyre_force_n / 1e3) as f32,
        }
    }
}

/// `/damper/state`: stroke, velocity, force, and the damper's states and diagnostics by name
/// (absent when the damper has no such name).
#[derive(Debug, Clone, Default, PartialEq, foxglove::Encode)]
pub struct DamperState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Stroke [m], positive in extension.
    pub stroke_m: f64,
    /// Stroke velocity [m/s].
    pub velocity_m_s: f64,
    /// Force [N], positive in rebound.
    pub force_n: f64,
    /// Rebound chamber pressure, absolute [Pa].
    pub p_a_pa: Option<f64>,
    /// Compression chamber pressure, absolute [Pa].
    pub p_b_pa: Option<f64>,
    /// Reservoir pressure, absolute [Pa].
    pub p_c_pa: Option<f64>,
    /// Mass flow A → B through the piston rebound valve [kg/s].
    pub m_ab_kg_s: Option<f64>,
    /// Mass flow B → A through the piston compression valve [kg/s].
    pub m_ba_kg_s: Option<f64>,
    /// Mass flow B → C through the base compression valve [kg/s].
    pub m_bc_kg_s: Option<f64>,
    /// Mass flow C → B through the base intake valve [kg/s].
    pub m_cb_kg_s: Option<f64>,
    /// Opened fraction of the A → B valve area [–].
    pub opening_ab: Option<f64>,
    /// Opened fraction of the B → A valve area [–].
    pub opening_ba: Option<f64>,
    /// Opened fraction of the B → C valve area [–].
    pub opening_bc: Option<f64>,
    /// Opened fraction of the C → B valve area [–].
    pub opening_cb: Option<f64>,
    /// The force in kN (`force_n` / 1000, single precision): a plot's unit (see
    /// [`QuarterCarState::tyre_force_kn`]).
    pub force_kn: f32,
    /// `p_a_pa` in bar (/ 1e5, single precision), a plot's unit.
    pub p_a_bar: Option<f32>,
    /// `p_b_pa` in bar (/ 1e5, single precision), a plot's unit.
    pub p_b_bar: Option<f32>,
    /// `p_c_pa` in bar (/ 1e5, single precision), a plot's unit.
    pub p_c_bar: Option<f32>,
}

/// The index of `name` among the fields of [`DamperState`] after `force_n`: the twin-tube's
/// state names ([`TwinTube::STATE_NAMES`]), then its diagnostic names
/// ([`TwinTube::DIAGNOSTIC_NAMES`]), the damper crate's one definition of them.
pub fn damper_field(name: &str) -> Option<usize> {
    TwinTube::STATE_NAMES
        .iter()
        .chain(&TwinTube::DIAGNOSTIC_NAMES)
        .position(|f| *f == name)
}

impl DamperState {
    /// Fills the plot-unit fields from the SI ones.
    pub(super) fn with_plot_units(mut self) -> Self {
        let bar = |p: Option<f64>| p.map(|p| (p / 1e5) as f32);
        self.force_kn = (self.force_n / 1e3) as f32;
        self.p_a_bar = bar(self.p_a_pa);
        self.p_b_bar = bar(self.p_b_pa);
        self.p_c_bar = bar(self.p_c_pa);
        self
    }

    pub(super) fn slot(&mut self, i: usize) -> &mut Option<f64> {
        match i {
            0 => &mut self.p_a_pa,
            1 => &mut self.p_b_pa,
            2 => &mut self.p_c_pa,
            3 => &mut self.m_ab_kg_s,
            4 => &mut self.m_ba_kg_s,
            5 => &mut self.m_bc_kg_s,
            6 => &mut self.m_cb_kg_s,
            7 => &mut self.opening_ab,
            8 => &mut self.opening_ba,
            9 => &mut self.opening_bc,
            _ => &mut self.opening_cb,
        }
    }
}

/// `/road`: the road under the wheel.
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct RoadState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground height under the tyre [m].
    pub height_m: f64,
}

/// `/metrics`: running values, at [`METRICS_RATE_HZ`].
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct RunningMetrics {
    /// Simulation time [s].
    pub t_s: f64,
    /// RMS of the Wk-weighted body acceleration over the last 1 s [m/s²] (ISO 2631-1).
    pub accel_wk_rms_1s_m_s2: f64,
    /// Current tyre load over the static wheel load [–].
    pub tyre_load_ratio: f64,
    /// Minimum tyre load so far over the static wheel load [–].
    pub tyre_load_min_ratio: f64,
    /// Time off the ground so far [s].
    pub lift_off_s: f64,
    /// Largest suspension travel so far [m] (extension).
    pub travel_max_m: f64,
    /// Smallest suspension travel so far [m] (compression, negative).
    pub travel_min_m: f64,
    /// Lowest damper chamber pressure so far, absolute [Pa] (dampers with pressures only).
    pub pressure_min_pa: Option<f64>,
    /// The static wheel load [N], a constant: the reference line of the tyre force plot
    /// (Foxglove's Plot panel draws no reference lines of its own).
    pub static_wheel_load_n: f64,
    /// The cavitation limit, absolute [Pa] ([`damper::CAVITATION_PA`]), a constant: the
    /// reference line of the pressure plot (dampers with pressures only).
    pub cavitation_limit_pa: Option<f64>,
    /// `static_wheel_load_n` in kN (single precision), a plot's unit.
    pub static_wheel_load_kn: f32,
    /// `cavitation_limit_pa` in bar (single precision), a plot's unit.
    pub cavitation_limit_bar: Option<f32>,
}
