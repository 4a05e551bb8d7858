//! Profiles given by a formula: flat, sine, cosine bump, pothole, step, ramp, and sequences
//! of them ([`RoadSpec`](super::RoadSpec) describes each and its continuity).

use std::f64::consts::{PI, TAU};

use super::Road;

/// A level road.
#[derive(Debug, Clone, Copy)]
pub(super) struct FlatRoad;

impl Road for FlatRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        if s.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        (0.0, 0.0)
    }
}

/// h = amplitude · sin(wavenumber · s).
#[derive(Debug, Clone, Copy)]
pub(super) struct SineRoad {
    /// Amplitude [m].
    pub(super) amplitude: f64,
    /// Wavenumber 2π / wavelength [rad/m].
    pub(super) wavenumber: f64,
}

impl Road for SineRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let phase = self.wavenumber * s;
        (
            self.amplitude * libm::sin(phase),
            self.amplitude * self.wavenumber * libm::cos(phase),
        )
    }

    /// The wavelength.
    fn shortest_feature_m(&self) -> Option<f64> {
        Some(TAU / self.wavenumber)
    }
}

/// A cosine bump, see [`RoadSpec::CosineBump`].
#[derive(Debug, Clone, Copy)]
pub(super) struct CosineBumpRoad {
    /// Peak height [m].
    pub(super) height: f64,
    /// Length [m].
    pub(super) length: f64,
    /// Start distance [m].
    pub(super) position: f64,
}

impl Road for CosineBumpRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let x = s - self.position;
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if !(0.0..=self.length).contains(&x) {
            return (0.0, 0.0);
        }
        let phase = TAU * x / self.length;
        (
            0.5 * self.height * (1.0 - libm::cos(phase)),
            PI * self.height / self.length * libm::sin(phase),
        )
    }

    /// The bump's length.
    fn shortest_feature_m(&self) -> Option<f64> {
        Some(self.length)
    }
}

/// A pothole, see [`RoadSpec::Pothole`].
#[derive(Debug, Clone, Copy)]
pub(super) struct PotholeRoad {
    /// Depth [m] (> 0).
    pub(super) depth: f64,
    /// Length, edges included [m].
    pub(super) length: f64,
    /// Start distance [m].
    pub(super) position: f64,
    /// Edge transition length [m]; 0 = sharp.
    pub(super) edge: f64,
}

impl Road for PotholeRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let x = s - self.position;
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if self.edge == 0.0 {
            // Sharp edges: height jumps at both ends, slope reported 0 (module docs).
            return if (0.0..self.length).contains(&x) {
                (-self.depth, 0.0)
            } else {
                (0.0, 0.0)
            };
        }
        if !(0.0..=self.length).contains(&x) {
            return (0.0, 0.0);
        }
        // Distance into the nearer edge, and the sign of the slope there (down on entry).
        let (y, sign) = if x < self.edge {
            (x, -1.0)
        } else if x > self.length - self.edge {
            (self.length - x, 1.0)
        } else {
            return (-self.depth, 0.0);
        };
        let phase = PI * y / self.edge;
        (
            -0.5 * self.depth * (1.0 - libm::cos(phase)),
            sign * 0.5 * self.depth * PI / self.edge * libm::sin(phase),
        )
    }

    /// The pothole's length, edges included.
    fn shortest_feature_m(&self) -> Option<f64> {
        Some(self.length)
    }
}

/// A kerb, see [`RoadSpec::Step`].
#[derive(Debug, Clone, Copy)]
pub(super) struct StepRoad {
    /// Height change [m].
    pub(super) height: f64,
    /// Start distance [m].
    pub(super) position: f64,
    /// Transition length [m]; 0 = sharp.
    pub(super) edge: f64,
}

impl Road for StepRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let x = s - self.position;
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if x < 0.0 {
            (0.0, 0.0)
        } else if x >= self.edge {
            // Also the whole sharp step (edge 0): height jump, slope reported 0.
            (self.height, 0.0)
        } else {
            let phase = PI * x / self.edge;
            (
                0.5 * self.height * (1.0 - libm::cos(phase)),
                0.5 * self.height * PI / self.edge * libm::sin(phase),
            )
        }
    }
}

/// A linear ramp, see [`RoadSpec::Ramp`].
#[derive(Debug, Clone, Copy)]
pub(super) struct RampRoad {
    /// Foot of the ramp [m].
    pub(super) position: f64,
    /// Ramp length [m].
    pub(super) length: f64,
    /// Height gained [m].
    pub(super) height: f64,
}

impl Road for RampRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        let x = s - self.position;
        if x.is_nan() {
            (f64::NAN, f64::NAN)
        } else if x < 0.0 {
            (0.0, 0.0)
        } else if x < self.length {
            (self.height * x / self.length, self.height / self.length)
        } else {
            (self.height, 0.0)
        }
    }
}

/// Sections laid on top of each other.
#[derive(Debug)]
pub(super) struct SequenceRoad {
    /// The built sections; heights and slopes add.
    pub(super) sections: Vec<Box<dyn Road>>,
}

impl Road for SequenceRoad {
    fn profile(&self, s: f64) -> (f64, f64) {
        self.sections.iter().fold((0.0, 0.0), |(h, d), road| {
            let (hi, di) = road.profile(s);
            (h + hi, d + di)
        })
    }

    /// The shortest feature of any section.
    fn shortest_feature_m(&self) -> Option<f64> {
        self.sections
            .iter()
            .filter_map(|r| r.shortest_feature_m())
            .reduce(f64::min)
    }
}
