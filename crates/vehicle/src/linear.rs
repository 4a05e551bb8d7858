//! The linearised quarter car, written once: its undamped natural frequencies and its
//! frequency response to a road with a linear damper. The reference that the tests, the
//! examples and the EUSAMA phase fit compare the nonlinear simulation with.
//!
//! Linearisation (`docs/vehicle.md`): the tyre always in contact, the stops not touched, the
//! damper a linear coefficient `c` [N s/m] **at the damper**, acting at the wheel as
//! `MR² c`; the spring rate [`QuarterCarParams::spring_rate_n_m`] is already at the wheel.
//! Equations of motion for a road `z_r = Z_r e^{iωt}`:
//!
//! `(k − m_s ω² + iωc_w) Z_s − (k + iωc_w) Z_u = 0`,
//! `−(k + iωc_w) Z_s + (k + k_t − m_u ω² + iω(c_w + c_t)) Z_u = (k_t + iωc_t) Z_r`,
//!
//! with `k` the spring rate, `c_w = MR² c`, `k_t`, `c_t` the tyre's stiffness and damping.

use crate::params::QuarterCarParams;

/// A complex number, just enough for the 2×2 response (no dependency for four operations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// The modulus `|z|`.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// The argument (phase) [rad], in (−π, π].
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }

    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }

    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }

    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }

    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

/// Undamped natural frequencies (body, wheel hop) [Hz] of the linearised quarter car: the
/// roots of `m_s m_u ω⁴ − (m_s (k + k_t) + m_u k) ω² + k k_t = 0`.
pub fn natural_frequencies(p: &QuarterCarParams) -> (f64, f64) {
    let (ms, mu, ks, kt) = (
        p.laden_sprung_mass(),
        p.unsprung_mass_kg,
        p.spring_rate_n_m,
        p.tyre_stiffness_n_m,
    );
    let a = ms * mu;
    let b = ms * (ks + kt) + mu * ks;
    let c = ks * kt;
    let root = (b * b - 4.0 * a * c).max(0.0).sqrt();
    // the small root as c/(a·big root) avoids cancellation
    let w2_hi = (b + root) / (2.0 * a);
    let w2_lo = c / (a * w2_hi);
    let hz = |w2: f64| w2.sqrt() / std::f64::consts::TAU;
    (hz(w2_lo), hz(w2_hi))
}

/// The response of the linearised quarter car at one angular frequency, per unit road
/// displacement amplitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Body displacement per road displacement, `Z_s / Z_r` [–].
    pub body: Complex,
    /// Wheel displacement per road displacement, `Z_u / Z_r` [–].
    pub wheel: Complex,
    /// Dynamic tyre force per road displacement, `(k_t + iωc_t)(1 − Z_u/Z_r)` [N/m].
    pub tyre_force: Complex,
    /// The angular frequency ω [rad/s].
    pub omega: f64,
}

impl Response {
    /// |body acceleration| per road displacement, `ω² |Z_s / Z_r|` [1/s²].
    pub fn body_acceleration(&self) -> f64 {
        self.omega * self.omega * self.body.abs()
    }
}

/// The frequency response at `omega` [rad/s] with a linear damper of coefficient
/// `c_damper` [N s/m] at the damper (acting at the wheel through the motion ratio).
pub fn response(p: &QuarterCarParams, c_damper: f64, omega: f64) -> Response {
    let w = omega;
    let c_wheel = p.motion_ratio * p.motion_ratio * c_damper;
    let susp = Complex::new(p.spring_rate_n_m, c_wheel * w);
    let tyre = Complex::new(p.tyre_stiffness_n_m, p.tyre_damping_n_s_m * w);
    let a11 = Complex::new(-p.laden_sprung_mass() * w * w, 0.0).add(susp);
    let a22 = Complex::new(-p.unsprung_mass_kg * w * w, 0.0)
        .add(susp)
        .add(tyre);
    // [a11, −susp; −susp, a22] [Z_s; Z_u] = [0; tyre]
    let det = a11.mul(a22).sub(susp.mul(susp));
    let body = susp.mul(tyre).div(det);
    let wheel = a11.mul(tyre).div(det);
    let tyre_force = tyre.mul(Complex::new(1.0 - wheel.re, -wheel.im));
    Response {
        body,
        wheel,
        tyre_force,
        omega,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Preset;

    #[test]
    fn static_response_is_one() {
        let p = Preset::Mathworks.params();
        let r = response(&p, 1500.0, 1e-9);
        assert!((r.body.abs() - 1.0).abs() < 1e-12);
        assert!((r.wheel.abs() - 1.0).abs() < 1e-12);
        assert!(r.tyre_force.abs() < 1e-6);
    }

    #[test]
    fn undamped_response_peaks_at_the_natural_frequencies() {
        let mut p = Preset::GoldenCar.params();
        p.tyre_damping_n_s_m = 0.0;
        let (fb, fw) = natural_frequencies(&p);
        assert!(fb < fw);
        for f in [fb, fw] {
            let w = std::f64::consts::TAU * f;
            // the determinant vanishes: the response grows without bound near the root
            assert!(response(&p, 0.0, w * (1.0 + 1e-9)).body.abs() > 1e6, "{f}");
        }
    }

    #[test]
    fn motion_ratio_scales_the_damper() {
        let mut p = Preset::Mathworks.params();
        p.motion_ratio = 0.5;
        let a = response(&p, 4000.0, 8.0);
        p.motion_ratio = 1.0;
        let b = response(&p, 1000.0, 8.0);
        assert_eq!(a, b);
    }
}
