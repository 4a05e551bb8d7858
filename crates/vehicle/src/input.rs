//! What moves the ground under the tyre: a road driven at constant speed, or the EUSAMA
//! test plate at standstill.

use crate::eusama::EusamaPlate;
use crate::road::Road;

/// The ground under the tyre at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Distance travelled along the road [m] (0 on the rig).
    pub distance: f64,
    /// Ground height under the tyre [m], positive up.
    pub height: f64,
    /// Its time derivative [m/s].
    pub velocity: f64,
}

/// The vehicle's excitation.
#[derive(Debug)]
pub enum Input {
    /// A road driven at constant speed, starting at `start_m`.
    Road {
        /// The profile (shared: a log's 3D scene draws the road ahead of the wheel from it).
        road: std::sync::Arc<dyn Road>,
        /// Forward speed [m/s] (> 0).
        speed_m_s: f64,
        /// Distance along the road at t = 0 [m].
        start_m: f64,
    },
    /// The EUSAMA rig: the wheel stands on a plate whose height is a frequency sweep.
    Plate(EusamaPlate),
}

impl Input {
    /// Checks the input's own settings (a road needs a positive speed).
    pub fn validate(&self) -> Result<(), damper::InvalidValue> {
        if let Input::Road {
            speed_m_s, start_m, ..
        } = self
        {
            if !(speed_m_s.is_finite() && *speed_m_s > 0.0) {
                return Err(damper::InvalidValue::new(
                    "speed_m_s",
                    speed_m_s,
                    "a finite forward speed > 0 [m/s] (use the EUSAMA plate for a standing car)",
                ));
            }
            if !start_m.is_finite() {
                return Err(damper::InvalidValue::new(
                    "start_m",
                    start_m,
                    "a finite distance [m]",
                ));
            }
            // the step limit derives from the speed: a speed so small that it is infinite is
            // the speed's error, not the step limit's
            if let Some(step) = self.max_step_s()
                && !step.is_finite()
            {
                return Err(damper::InvalidValue::new(
                    "speed_m_s",
                    speed_m_s,
                    "a forward speed > 0 [m/s] at which the road's shortest feature passes in a \
                     finite time (this one gives the step limit 0.5 × length / speed = inf)",
                ));
            }
        }
        Ok(())
    }

    /// The longest integration step [s] that cannot jump over a feature of the excitation:
    /// half the time the shortest feature of the road ([`Road::shortest_feature_m`]) takes
    /// to pass at the driving speed, or half a period of the plate's highest frequency.
    /// `None` when nothing in the excitation is short (a flat road, steps and ramps).
    pub fn max_step_s(&self) -> Option<f64> {
        match self {
            Input::Road {
                road, speed_m_s, ..
            } => road
                .shortest_feature_m()
                .map(|length| 0.5 * length / speed_m_s),
            Input::Plate(plate) => Some(0.5 / plate.max_frequency_hz()),
        }
    }

    /// The step limit [s] of a run on this input: the smaller of `user` (the solver option
    /// `max_step` [s]) and [`Input::max_step_s`]; `None` when neither limits it.
    pub fn step_limit(&self, user: Option<f64>) -> Option<f64> {
        match (user, self.max_step_s()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Vertical acceleration of the ground under the tyre z̈_r [m/s²] at time `t` [s]: the
    /// plate's exact one; on a road a forward difference of the ground velocity over
    /// `dt = sqrt(ε max(|t|, 1e-5))` (as `rodas.f` differentiates in time), since the
    /// profiles are only C¹ and their slopes are what they tabulate.
    pub fn acceleration(&self, t: f64) -> f64 {
        match self {
            Input::Road { .. } => {
                let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
                (self.at(t + dt).velocity - self.at(t).velocity) / dt
            }
            Input::Plate(plate) => plate.position(t).2,
        }
    }

    /// The ground under the tyre at time `t` [s].
    #[inline]
    pub fn at(&self, t: f64) -> Ground {
        match self {
            Input::Road {
                road,
                speed_m_s,
                start_m,
            } => {
                let s = start_m + speed_m_s * t;
                let (h, slope) = road.profile(s);
                Ground {
                    distance: s,
                    height: h,
                    velocity: slope * speed_m_s,
                }
            }
            Input::Plate(plate) => {
                let (z, zd, _) = plate.position(t);
                Ground {
                    distance: 0.0,
                    height: z,
                    velocity: zd,
                }
            }
        }
    }
}
