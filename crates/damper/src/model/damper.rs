//! The seam between a damper model and whatever drives it (the rig, the quarter car).
//!
//! A damper has internal states `s` (none for the simple equivalents, the three chamber
//! pressures for the twin-tube), their derivatives given the stroke `x` and stroke velocity
//! `v`, and a force. Sign conventions, shared by every implementation:
//! - `x` [m] is the piston displacement from mid-stroke, positive in extension (rebound);
//!   `v = dx/dt` [m/s];
//! - the force `F` [N] is positive in rebound (tension): the damper resists extension with
//!   `F > 0` and compression with `F < 0`, so the power it absorbs is `F v`.
//!
//! States that are pressures are absolute [Pa] and named by [`Damper::pressure_states`];
//! below [`CAVITATION_PA`] the oil would cavitate, which no model of this crate includes.

/// Absolute pressure below which the oil would cavitate [Pa, absolute] (1.0e4 Pa = 0.1 bar):
/// the twin-tube model has no cavitation, so a chamber pressure below this value is outside
/// its validity ([`Damper::state_warning`]); the single definition for every user (the
/// warnings of `qcar run` and of the MCAP log).
pub const CAVITATION_PA: f64 = 1.0e4;

/// Dense Jacobian of a damper's state derivatives `ṡ = f(x, v, s)` and force `F(x, v, s)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DamperJacobian {
    /// Number of internal states.
    pub n: usize,
    /// `∂ṡ_i/∂s_j`, row-major `n × n` [1/s].
    pub ds_ds: Vec<f64>,
    /// `∂ṡ_i/∂x` [state unit / (s m)].
    pub ds_dx: Vec<f64>,
    /// `∂ṡ_i/∂v` [state unit / m].
    pub ds_dv: Vec<f64>,
    /// `∂F/∂s_j` [N / state unit].
    pub df_ds: Vec<f64>,
    /// `∂F/∂x` [N/m].
    pub df_dx: f64,
    /// `∂F/∂v` [N s/m].
    pub df_dv: f64,
}

impl DamperJacobian {
    /// A zeroed Jacobian for `n` states.
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            ds_ds: vec![0.0; n * n],
            ds_dx: vec![0.0; n],
            ds_dv: vec![0.0; n],
            df_ds: vec![0.0; n],
            df_dx: 0.0,
            df_dv: 0.0,
        }
    }
}

/// A damper model, embeddable in any mechanical system.
///
/// The provided methods describe a model without internal states and without a stroke
/// limit (the simple equivalents); a model with states overrides them.
pub trait Damper: Send + Sync {
    /// Short human-readable name ("twin-tube", "linear", …).
    fn name(&self) -> &'static str;

    /// Number of internal states (default 0).
    fn n_states(&self) -> usize {
        0
    }

    /// Names of the internal states with their units, e.g. `p_a_pa`.
    fn state_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// Indices (into the state vector) of the states that are absolute pressures [Pa]
    /// (default none). A caller that checks pressures, e.g. against [`CAVITATION_PA`], asks
    /// this instead of guessing from [`Damper::state_names`].
    fn pressure_states(&self) -> &'static [usize] {
        &[]
    }

    /// Typical magnitude of each state, in its unit; the integrator's absolute tolerance is
    /// `rtol` times this.
    fn state_scales(&self) -> Vec<f64> {
        Vec::new()
    }

    /// The internal states at rest (no motion for a long time), for any stroke position.
    fn rest_state(&self, _s: &mut [f64]) {}

    /// State derivatives `ṡ` given stroke `x` [m], stroke velocity `v` [m/s] and states `s`.
    fn derivatives(&self, _x: f64, _v: f64, _s: &[f64], _ds: &mut [f64]) {}

    /// Damper force [N], positive in rebound (tension).
    fn force(&self, x: f64, v: f64, s: &[f64]) -> f64;

    /// Analytic Jacobian of [`Damper::derivatives`] and [`Damper::force`].
    fn jacobian(&self, x: f64, v: f64, s: &[f64], jac: &mut DamperJacobian);

    /// [`Damper::derivatives`] into `ds` and [`Damper::jacobian`] into `jac` at one point,
    /// in one call, with the same results as the two calls: a model overrides it to share the
    /// work of both (the twin-tube's valve flows). The default makes the two calls.
    fn derivatives_and_jacobian(
        &self,
        x: f64,
        v: f64,
        s: &[f64],
        ds: &mut [f64],
        jac: &mut DamperJacobian,
    ) {
        self.derivatives(x, v, s, ds);
        self.jacobian(x, v, s, jac);
    }

    /// Number of switching functions of [`Damper::switching`] (default 0: derivatives and
    /// force smooth in the states).
    fn n_switching(&self) -> usize {
        0
    }

    /// The switching functions `g_k(x, v, s)` into `g` ([`Damper::n_switching`] of them):
    /// the derivatives or the force have a kink (a jump of their slope) where one changes
    /// sign, e.g. a valve that begins to open. An integrator can locate them as events
    /// (`crate::ode::SolverOptions::kink_events`). Each has the unit of the quantity it
    /// compares (the twin-tube's: pressure differences [Pa]).
    fn switching(&self, _x: f64, _v: f64, _s: &[f64], _g: &mut [f64]) {}

    /// The stroke-velocity range `(v_min, v_max)` [m/s] over which the model is given by data
    /// (a map damper's table: beyond it the force is extrapolated), `None` (the default) for a
    /// model that holds at every velocity. A caller reports a run that left the range.
    fn velocity_range(&self) -> Option<(f64, f64)> {
        None
    }

    /// Largest allowed `|x|` [m] (default `f64::INFINITY`: no stroke limit).
    fn stroke_limit(&self) -> f64 {
        f64::INFINITY
    }

    /// Names (with units) of extra outputs worth logging, e.g. flows and valve openings.
    fn diagnostic_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// Values of [`Damper::diagnostic_names`], written into `out`.
    fn diagnostics(&self, _x: f64, _v: f64, _s: &[f64], _out: &mut [f64]) {}

    /// Total mass of the working fluid [kg] where the model has one (an invariant the tests
    /// check), `None` otherwise.
    fn oil_mass(&self, _x: f64, _s: &[f64]) -> Option<f64> {
        None
    }

    /// A reason why the state is outside the model's validity (e.g. a pressure that fell to
    /// zero absolute), `None` when it is fine. Used for warnings, not errors.
    fn state_warning(&self, _x: f64, _s: &[f64]) -> Option<String> {
        None
    }
}

/// The energy a damper dissipates, `E = ∫ F v dt` [J], by the trapezoidal rule over power
/// samples `P = F v` [W] in time order: the one definition used by the rig's summary and the
/// quarter car's road-holding metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DissipatedEnergy {
    /// `(t [s], P [W])` of the previous sample.
    prev: Option<(f64, f64)>,
    joules: f64,
}

impl DissipatedEnergy {
    /// Adds the power `power_w` [W] at time `t` [s] (later than the previous sample): the
    /// trapezoid `½ (P_prev + P) (t − t_prev)` of the interval since the previous sample.
    pub fn add(&mut self, t: f64, power_w: f64) {
        if let Some((tp, pp)) = self.prev {
            self.joules += 0.5 * (power_w + pp) * (t - tp);
        }
        self.prev = Some((t, power_w));
    }

    /// Adds the power `power_w` [W] one fixed interval `dt` [s] after the previous sample.
    pub fn add_after(&mut self, dt: f64, power_w: f64) {
        if let Some((tp, pp)) = self.prev {
            self.joules += 0.5 * (pp + power_w) * dt;
            self.prev = Some((tp + dt, power_w));
        } else {
            self.prev = Some((0.0, power_w));
        }
    }

    /// The energy so far [J].
    pub fn joules(&self) -> f64 {
        self.joules
    }
}

#[cfg(test)]
mod energy_tests {
    use super::DissipatedEnergy;

    #[test]
    fn trapezoid_of_a_linear_power_is_exact() {
        // P = 2 t on [0, 1]: E = 1 J, exact for the trapezoid rule
        let (mut a, mut b) = (DissipatedEnergy::default(), DissipatedEnergy::default());
        for k in 0..=10 {
            let t = f64::from(k) / 10.0;
            a.add(t, 2.0 * t);
            b.add_after(0.1, 2.0 * t);
        }
        assert!((a.joules() - 1.0).abs() < 1e-15);
        assert!((b.joules() - 1.0).abs() < 1e-15);
    }
}
