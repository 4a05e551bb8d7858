//! The EUSAMA plate (provisional: replaced by the full module).

/// The EUSAMA test plate.
#[derive(Debug, Clone)]
pub struct EusamaPlate {
    /// Amplitude [m].
    pub amplitude: f64,
    /// Start frequency [Hz].
    pub f_start: f64,
    /// End frequency [Hz].
    pub f_end: f64,
    /// Sweep duration [s].
    pub duration: f64,
}

impl EusamaPlate {
    /// Plate height [m], velocity [m/s] and acceleration [m/s²] at `t` [s] (linear sweep).
    pub fn position(&self, t: f64) -> (f64, f64, f64) {
        let t = t.min(self.duration);
        let k = (self.f_end - self.f_start) / self.duration;
        let phase = std::f64::consts::TAU * (self.f_start * t + 0.5 * k * t * t);
        let w = std::f64::consts::TAU * (self.f_start + k * t);
        let (s, c) = phase.sin_cos();
        (
            self.amplitude * s,
            self.amplitude * w * c,
            self.amplitude * (std::f64::consts::TAU * k * c - w * w * s),
        )
    }
}
