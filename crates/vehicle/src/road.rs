//! Road profiles (provisional: replaced by the full module).

/// A road profile: height and slope against distance along the road.
pub trait Road: Send + Sync + std::fmt::Debug {
    /// Height h [m] (positive up) and slope dh/ds [–] at distance s [m].
    fn profile(&self, s: f64) -> (f64, f64);
}

/// A flat road at height 0.
#[derive(Debug, Clone, Copy)]
pub struct Flat;

impl Road for Flat {
    fn profile(&self, _s: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// `h = a sin(2π s / λ)`.
#[derive(Debug, Clone, Copy)]
pub struct Sine {
    /// Amplitude [m].
    pub amplitude: f64,
    /// Wavelength [m].
    pub wavelength: f64,
}

impl Road for Sine {
    fn profile(&self, s: f64) -> (f64, f64) {
        let k = std::f64::consts::TAU / self.wavelength;
        let (sn, cs) = (k * s).sin_cos();
        (self.amplitude * sn, self.amplitude * k * cs)
    }
}
