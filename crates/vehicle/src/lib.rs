//! # qcar-vehicle
//!
//! The quarter car: a sprung and an unsprung mass carrying any damper of `qcar-damper`
//! through a motion ratio, a spring, progressive bump and rebound stops, and a unilateral
//! tyre, driven over a road profile at constant speed or shaken by the EUSAMA test plate.
//! Mechanical and damper states form one ODE system for the stiff integrator; samples are
//! streamed to a sink, so a long drive needs constant memory. See `docs/vehicle.md`.

pub mod error;
pub mod eusama;
pub mod input;
pub mod linear;
#[cfg(feature = "rapier")]
pub mod obstacle;
pub mod params;
pub mod quarter_car;
pub mod road;
pub mod sample;
pub mod suspension;

pub use eusama::{EusamaPlate, EusamaSpec, Sweep};
pub use input::{Ground, Input};
pub use params::{Preset, QuarterCarParams, StopParams};
pub use quarter_car::{DEFAULT_SAMPLE_RATE_HZ, QuarterCar, SimSettings, simulate};
pub use road::iso8608::{Iso8608Class, Iso8608Road, Iso8608Spec};
pub use road::{DataSpan, Road, RoadSpec};
pub use sample::{Collect, FnSink, RunEnd, RunInfo, Sample, SampleSink, SimPath, SinkError};
