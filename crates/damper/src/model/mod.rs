//! The damper models: the [`Damper`] interface ([`damper`]), the twin-tube model of Ferdek &
//! Łuczko (2012) ([`twin_tube`], with its parameters in [`params`], its orifice flow laws in
//! [`orifice`] and its pressure-opened valves in [`valve`]), and the simple equivalents
//! without internal states ([`equivalent`]) and the map damper given by its force–velocity
//! table ([`map`]).

pub mod damper;
pub mod equivalent;
pub mod map;
pub mod orifice;
pub mod params;
pub mod twin_tube;
pub mod valve;

pub use damper::{CAVITATION_PA, Damper, DamperJacobian, DissipatedEnergy};
pub use equivalent::{Linear, PiecewiseLinear};
pub use map::{FvMap, Interpolation};
pub use orifice::OrificeLaw;
pub use params::{CANONICAL_NAMES, TwinTubeParams, unit_of};
pub use twin_tube::TwinTube;
