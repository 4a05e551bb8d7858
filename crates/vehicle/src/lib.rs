//! # qcar-vehicle
//!
//! The quarter car: a sprung and an unsprung mass carrying any damper of `qcar-damper`
//! through a motion ratio, a spring, progressive bump and rebound stops, and a unilateral
//! tyre, driven over a road profile at constant speed or shaken by the EUSAMA test plate.
//! Mechanical and damper states form one ODE system for the stiff integrator; samples are
//! streamed to a sink, so a long drive needs constant memory. See `docs/vehicle.md`.
//!
//! ```
//! use damper::Linear;
//! use damper::ode::SolverOptions;
//! use vehicle::{FnSink, Input, Preset, QuarterCar, RoadSpec, SimSettings, simulate};
//!
//! // the hrovat car with a linear damper (1500 N·s/m) over a 5 cm × 2 m cosine bump at 10 m/s
//! let road = RoadSpec::CosineBump { height_m: 0.05, length_m: 2.0, position_m: 2.0 }.build()?;
//! let input = Input::Road { road: road.into(), speed_m_s: 10.0, start_m: 0.0 };
//! let damper = Linear::new(1500.0)?;
//! let params = Preset::Hrovat.params();
//! let static_n = params.static_wheel_load();
//! let car = QuarterCar::new(params, &damper, &input)?;
//! let settings = SimSettings {
//!     duration_s: 1.0,
//!     sample_rate_hz: 1000.0,
//!     solver: SolverOptions::default(),
//! };
//! let (mut peak, mut min) = (0.0_f64, f64::INFINITY);
//! let mut sink = FnSink::new(|s: &vehicle::Sample| {
//!     peak = peak.max(s.tyre_force_n);
//!     min = min.min(s.tyre_force_n);
//!     Ok(())
//! });
//! simulate(&car, &settings, &mut sink)?;
//! // the bump loads the tyre beyond its static load [N] and unloads it after the crest
//! assert!(peak > 1.2 * static_n && min < 0.9 * static_n);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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
