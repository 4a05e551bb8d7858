//! A damper whose stroke is imposed, as an ODE system of its internal states: the rig
//! ([`crate::rig::run`]) and a co-simulation step (the FMU of `qcar-fmu`) share it.

use std::cell::{Cell, RefCell};

use crate::error::SimError;
use crate::model::{Damper, DamperJacobian};
use crate::ode::OdeSystem;
use crate::rig::excitation::Excitation;

/// An imposed stroke: its position and velocity, and its acceleration for the Jacobian's
/// time derivative. Behind `dyn`, so that the system is compiled once.
pub trait StrokeInput {
    /// Stroke `x` [m] and stroke velocity `v` [m/s] at time `t` [s].
    fn at(&self, t: f64) -> (f64, f64);
    /// Stroke acceleration `dv/dt` [m/s²] at time `t` [s].
    fn acceleration(&self, t: f64) -> f64;
}

impl StrokeInput for Excitation {
    fn at(&self, t: f64) -> (f64, f64) {
        Excitation::at(self, t)
    }

    fn acceleration(&self, t: f64) -> f64 {
        Excitation::acceleration(self, t)
    }
}

/// A damper's states as an ODE system, driven by an imposed stroke: the rig's, and the FMU's
/// between two communication points.
pub struct DrivenDamper<'a> {
    damper: &'a dyn Damper,
    excitation: &'a dyn StrokeInput,
    scratch: RefCell<DamperJacobian>,
    /// For [`run`]'s summary: the oil mass at the start [kg] and its largest relative change
    /// [–] at the accepted steps so far, updated by `check_step`; `None` when not tracked (or
    /// the model has no oil).
    oil: Option<(f64, Cell<f64>)>,
}

impl<'a> DrivenDamper<'a> {
    /// `damper` driven by `stroke`, the oil mass not tracked.
    pub fn new(damper: &'a dyn Damper, stroke: &'a dyn StrokeInput) -> Self {
        Self {
            damper,
            excitation: stroke,
            scratch: RefCell::new(DamperJacobian::zeros(damper.n_states())),
            oil: None,
        }
    }

    /// Tracks the oil mass from the states `y0` at the stroke `x0` [m] on: its largest
    /// relative change over the accepted steps is [`Self::oil_drift`] (nothing for a model
    /// without oil).
    pub fn track_oil(&mut self, x0: f64, y0: &[f64]) {
        self.oil = self.damper.oil_mass(x0, y0).map(|m0| (m0, Cell::new(0.0)));
    }

    /// The largest relative change of the oil mass [–] so far, when tracked.
    pub fn oil_drift(&self) -> Option<f64> {
        self.oil.as_ref().map(|(_, d)| d.get())
    }

    /// `∂ṡ/∂s` into `jac` and `∂ṡ/∂t = ∂ṡ/∂x · v + ∂ṡ/∂v · a` into `dfdt` from the damper's
    /// Jacobian `dj` at time `t` [s], stroke velocity `v` [m/s] (`a` the imposed stroke's
    /// acceleration there).
    fn jacobian_out(&self, dj: &DamperJacobian, t: f64, v: f64, jac: &mut [f64], dfdt: &mut [f64]) {
        let a = self.excitation.acceleration(t);
        jac.copy_from_slice(&dj.ds_ds);
        for (i, d) in dfdt.iter_mut().enumerate() {
            *d = dj.ds_dx[i] * v + dj.ds_dv[i] * a;
        }
    }
}

impl OdeSystem for DrivenDamper<'_> {
    fn dim(&self) -> usize {
        self.damper.n_states()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        self.damper.derivatives(x, v, y, dy);
    }

    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        let mut scratch = self.scratch.borrow_mut();
        self.damper.jacobian(x, v, y, &mut scratch);
        jac.copy_from_slice(&scratch.ds_ds);
    }

    /// One damper Jacobian gives both: `∂ṡ/∂t = ∂ṡ/∂x · v + ∂ṡ/∂v · a` for the imposed
    /// stroke `x(t)` (saves the Rosenbrock methods a right-hand side per step).
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        let (x, v) = self.excitation.at(t);
        let mut scratch = self.scratch.borrow_mut();
        self.damper.jacobian(x, v, y, &mut scratch);
        self.jacobian_out(&scratch, t, v, jac, dfdt);
        true
    }

    fn n_switching(&self) -> usize {
        self.damper.n_switching()
    }

    /// The damper's switching functions at the imposed stroke.
    fn switching(&self, t: f64, y: &[f64], g: &mut [f64]) {
        let (x, v) = self.excitation.at(t);
        self.damper.switching(x, v, y, g);
    }

    /// The damper's flows once for both ([`Damper::derivatives_and_jacobian`], bit for bit
    /// the two calls).
    fn rhs_jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        let (x, v) = self.excitation.at(t);
        let mut scratch = self.scratch.borrow_mut();
        self.damper
            .derivatives_and_jacobian(x, v, y, dy, &mut scratch);
        self.jacobian_out(&scratch, t, v, jac, dfdt);
        true
    }

    fn check_step(&self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite { time: t, index });
        }
        if let Some((m0, drift)) = &self.oil
            && let Some(m) = self.damper.oil_mass(self.excitation.at(t).0, y)
        {
            drift.set(drift.get().max(((m - m0) / m0).abs()));
        }
        Ok(())
    }
}
