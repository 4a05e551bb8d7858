//! The suspension between body and wheel, written once for both simulation paths (the ODE
//! quarter car and the rapier obstacle path): kinematics through the motion ratio, spring,
//! progressive stops and the damper force, and the accelerations of the two masses.
//!
//! Conventions (`docs/vehicle.md`): suspension travel `d = z_s − z_u` [m], positive in
//! extension; damper stroke `x = x_static + MR · d`, stroke velocity `ẋ = MR (ż_s − ż_u)`.
//! The suspension force on the body is
//!
//! `F_susp = m_s g − k_s d + F_bump(−d) − F_rebound(d) − MR · F_damper`,
//!
//! and only its dynamic part (minus the body's weight) is computed, not a difference of large
//! numbers, so that rest is exactly rest:
//!
//! - `m_s z̈_s = F_susp − m_s g`
//! - `m_u z̈_u = (F_tyre − W) − (F_susp − m_s g)`, `W` the static wheel load.

use crate::params::QuarterCarParams;

/// Damper stroke `x = x_static + MR · d` [m] at suspension travel `travel` = `d` [m].
#[inline]
pub fn stroke(p: &QuarterCarParams, travel: f64) -> f64 {
    p.damper_static_stroke_m + p.motion_ratio * travel
}

/// Damper stroke velocity `MR (ż_s − ż_u)` [m/s] at the relative velocity `relative_v`
/// [m/s] of body and wheel.
#[inline]
pub fn stroke_velocity(p: &QuarterCarParams, relative_v: f64) -> f64 {
    p.motion_ratio * relative_v
}

/// The suspension's forces at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionForces {
    /// Spring force at the wheel, preload included, pushing body and wheel apart [N].
    pub spring: f64,
    /// Stop force at the wheel [N]: positive from the bump stop, negative from the rebound
    /// stop.
    pub stop: f64,
    /// Suspension force on the body minus the body's weight, `F_susp − m_s g` [N].
    pub dynamic: f64,
}

/// The forces at travel `travel` [m] with the damper pushing `damper_force` [N] (positive
/// in rebound).
#[inline]
pub fn forces(p: &QuarterCarParams, travel: f64, damper_force: f64) -> SuspensionForces {
    let spring_dyn = -p.spring_rate_n_m * travel;
    let stop = p.bump_stop.force(-travel).0 - p.rebound_stop.force(travel).0;
    SuspensionForces {
        spring: p.sprung_mass_kg * p.gravity_m_s2 + spring_dyn,
        stop,
        dynamic: spring_dyn + stop - p.motion_ratio * damper_force,
    }
}

/// `∂(F_susp)/∂d` without the damper's part [N/m]: spring and stops.
#[inline]
pub fn stiffness(p: &QuarterCarParams, travel: f64) -> f64 {
    let d_stop = p.bump_stop.force(-travel).1 + p.rebound_stop.force(travel).1;
    -p.spring_rate_n_m - d_stop
}

/// Accelerations (body, wheel) [m/s²] from the suspension's dynamic force
/// `suspension_dyn` [N] and the tyre's dynamic force `tyre_dyn` = `F_tyre − W` [N]; gravity
/// excluded (zero at rest).
#[inline]
pub fn accelerations(p: &QuarterCarParams, suspension_dyn: f64, tyre_dyn: f64) -> (f64, f64) {
    (
        suspension_dyn / p.sprung_mass_kg,
        (tyre_dyn - suspension_dyn) / p.unsprung_mass_kg,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Preset;

    #[test]
    fn rest_is_exactly_rest() {
        let p = Preset::GoldenCar.params();
        let f = forces(&p, 0.0, 0.0);
        assert_eq!(f.dynamic, 0.0);
        assert_eq!(f.stop, 0.0);
        assert_eq!(accelerations(&p, f.dynamic, 0.0), (0.0, 0.0));
        assert_eq!(f.spring, p.sprung_mass_kg * p.gravity_m_s2);
    }

    #[test]
    fn damper_force_acts_through_the_motion_ratio() {
        let mut p = Preset::Mathworks.params();
        p.motion_ratio = 0.6;
        let f = forces(&p, 0.0, 1000.0);
        assert!((f.dynamic + 600.0).abs() < 1e-12);
        assert_eq!(stroke(&p, 0.1), p.damper_static_stroke_m + 0.06);
        assert!((stroke_velocity(&p, 1.0) - 0.6).abs() < 1e-15);
    }
}
