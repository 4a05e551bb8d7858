//! Reference problems with known solutions, in one place for the tests and the benchmarks
//! (as diffsol's `test_models`).
//!
//! - ODE systems for the integrators ([`crate::ode::OdeSystem`]): [`Exponential`]
//!   (`y' = λ y`, `y = y₀ e^(λt)`), [`Forced`] (a forced oscillator) and
//!   [`ProtheroRobinson`] (stiff, non-autonomous), each with its exact solution.
//! - Rig problems ([`crate::rig`]): [`LinearOnSine`] (a linear damper on a sine stroke: force
//!   `c v`, energy `π c ω a²` per cycle), [`at_rest`] (a stroke held still: every damper stays
//!   at rest, exactly) and [`paper_case`] (the paper's sine, over which the twin-tube's oil
//!   mass is conserved: its drift is integration error only).

use crate::SimError;
use crate::model::Linear;
use crate::ode::OdeSystem;
use crate::rig::{Excitation, RigSettings, StrokeTable};

/// `y' = λ y`, the test equation: `y(t) = y₀ e^(λ t)`; stiff for `λ ≪ 0` (`λ` [1/s]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exponential {
    /// The rate λ [1/s].
    pub lambda: f64,
}

impl Exponential {
    /// The exact solution at `t` [s] from `y(0) = y0`.
    pub fn exact(&self, y0: f64, t: f64) -> f64 {
        y0 * (self.lambda * t).exp()
    }
}

impl OdeSystem for Exponential {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = self.lambda * y[0];
    }
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut [f64]) {
        jac[0] = self.lambda;
    }
    /// Autonomous: `∂f/∂t = 0`.
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        self.jacobian(t, y, jac);
        dfdt[0] = 0.0;
        true
    }
}

/// `x'' + x = cos 2t` from rest, as the system `y = (x, x')`: `x = (cos t − cos 2t)/3`.
/// Non-autonomous and not stiff; `∂f/∂t` is left to the integrator's forward difference (the
/// trait's default), so this problem also covers that path.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Forced;

impl Forced {
    /// The exact state `(x, x')` at `t` [s] from `y(0) = (0, 0)`.
    pub fn exact(t: f64) -> [f64; 2] {
        [
            (t.cos() - (2.0 * t).cos()) / 3.0,
            (-t.sin() + 2.0 * (2.0 * t).sin()) / 3.0,
        ]
    }
}

impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0] + (2.0 * t).cos();
    }
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -1.0, 0.0]);
    }
}

/// Prothero–Robinson `y' = −λ (y − g) + g'`, `g = sin 10t`: from `y(0) = 1` the solution is
/// `g + e^(−λt)`. Stiff for large λ [1/s], and of the type of the twin-tube's pressures
/// following the imposed stroke quasi-statically; `∂f/∂t = λ g' + g''` given analytically.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtheroRobinson(
    /// The stiffness λ [1/s].
    pub f64,
);

impl ProtheroRobinson {
    /// The exact solution at `t` [s] from `y(0) = 1`.
    pub fn exact(&self, t: f64) -> f64 {
        (10.0 * t).sin() + (-self.0 * t).exp()
    }
}

impl OdeSystem for ProtheroRobinson {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -self.0 * (y[0] - (10.0 * t).sin()) + 10.0 * (10.0 * t).cos();
    }
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut [f64]) {
        jac[0] = -self.0;
    }
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        self.jacobian(t, y, jac);
        dfdt[0] = self.0 * 10.0 * (10.0 * t).cos() - 100.0 * (10.0 * t).sin();
        true
    }
}

/// A linear damper `F = c v` on the rig with the stroke `x = a sin(ωt)`, `ω = 2πf`: the force
/// is `c ω a cos(ωt)`, its peak `c ω a`, and the energy dissipated per cycle is the loop area
/// `∮ F dx = π c ω a²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearOnSine {
    /// Damping coefficient c [N s/m].
    pub c: f64,
    /// Stroke amplitude a [m].
    pub amplitude: f64,
    /// Frequency f [Hz].
    pub frequency: f64,
}

impl LinearOnSine {
    /// The damper.
    pub fn damper(&self) -> Result<Linear, crate::InvalidValue> {
        Linear::new(self.c)
    }

    /// The rig: `cycles` periods, the last one analysed (as [`RigSettings::sine`]).
    pub fn settings(&self, cycles: u32) -> RigSettings {
        RigSettings::sine(self.amplitude, self.frequency, cycles)
    }

    /// Angular frequency ω = 2πf [rad/s].
    pub fn omega(&self) -> f64 {
        std::f64::consts::TAU * self.frequency
    }

    /// The exact force at `t` [s]: `c ω a cos(ωt)` [N].
    pub fn force(&self, t: f64) -> f64 {
        self.c * self.omega() * self.amplitude * (self.omega() * t).cos()
    }

    /// Peak force `c ω a` [N], in rebound and (negative) in compression.
    pub fn peak_force(&self) -> f64 {
        self.c * self.omega() * self.amplitude
    }

    /// Energy dissipated per cycle, `π c ω a²` [J].
    pub fn energy_per_cycle(&self) -> f64 {
        std::f64::consts::PI * self.c * self.omega() * self.amplitude * self.amplitude
    }
}

/// The rig with the stroke held at `x` [m] for `duration` [s] (1 ms samples, the whole run
/// analysed): a damper at rest stays at rest, exactly — its states stay at
/// [`crate::Damper::rest_state`], its force and the energy are zero.
/// An error if `x` or `duration` is not finite or `duration` not > 0.
pub fn at_rest(x: f64, duration: f64) -> Result<RigSettings, SimError> {
    let table = StrokeTable::new(&[(0.0, x), (duration, x)])?;
    Ok(RigSettings {
        excitation: Excitation::Table(table),
        duration,
        sample_dt: 1e-3,
        window_start: 0.0,
        solver: Default::default(),
    })
}

/// The paper's experiment at `rtol`: `x = a sin(2πft)`, a = 5 cm, f = 2 Hz, `cycles`
/// periods, the last analysed. The twin-tube's equations conserve the oil mass (eqs.
/// (2.4)–(2.15)), so [`crate::rig::RigSummary::oil_mass_drift`] is integration error only
/// and falls with `rtol`.
pub fn paper_case(cycles: u32, rtol: f64) -> RigSettings {
    let mut s = RigSettings::sine(0.05, 2.0, cycles);
    s.solver.rtol = rtol;
    s
}
