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
        /// The profile.
        road: Box<dyn Road>,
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
    pub fn validate(&self) -> Result<(), crate::VehicleError> {
        if let Input::Road {
            speed_m_s, start_m, ..
        } = self
        {
            if !(speed_m_s.is_finite() && *speed_m_s > 0.0) {
                return Err(crate::VehicleError::new(
                    "speed_m_s",
                    speed_m_s,
                    "a finite forward speed > 0 [m/s] (use the EUSAMA plate for a standing car)",
                ));
            }
            if !start_m.is_finite() {
                return Err(crate::VehicleError::new(
                    "start_m",
                    start_m,
                    "a finite distance [m]",
                ));
            }
        }
        Ok(())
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
