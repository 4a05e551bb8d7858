//! # qcar-core
//!
//! qcar's light core, between the model crates (`qcar-damper`, `qcar-vehicle`) and everything
//! that draws, logs or talks to people: scenario files parsed and validated into typed values
//! once, one run of a scenario, and the metrics computed from its sample stream with constant
//! memory. It depends on the models, serde, thiserror and two small readers and writers, and
//! on nothing heavy (no plots, no MCAP, no CLI parser): the physics and metric tests build in
//! seconds.
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | scenario files: format, JSON Schema, field paths, parsing and validation |
//! | [`session`] | one run of a scenario: the simulation on its path, its metrics |
//! | [`metrics`] | ISO 2631-1 comfort, road holding, EUSAMA, hub force: sinks with no I/O, and the record of a run's metrics |
//! | [`formats`] | input files read with bounded memory, atomic writes, the strict JSON reader, damper files, CSV tables, file names |
//! | [`Env`] | what a command hands down: its cancellation flag and its record of input files |
//! | [`Error`] | the one error type: which file, line or field, which value, why (a stopped computation is [`Error::Interrupted`]) |
//!
//! Conventions: SI units throughout, pressures absolute, stroke and force positive in rebound.
//!
//! # Example
//!
//! A cosine bump of 5 cm at 10 m/s under the golden car with the paper's damper, its comfort
//! and road holding:
//!
//! ```
//! use qcar_core::{Env, scenario, session};
//!
//! let text = r#"{"name": "bump", "vehicle": {"preset": "golden_car"},
//!     "damper": {"model": "twin_tube"},
//!     "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2},
//!     "speed_m_s": 10, "duration_s": 2}"#;
//! let s = scenario::parse(&Env::default(), text, std::path::Path::new("."))?;
//! let m = session::run_scenario(&s, &mut ())?;
//! let c = &m.outcome.comfort;
//! let r = &m.outcome.road_holding;
//! // the bump shakes the body (ISO 2631-1 weighted RMS) and unloads the tyre
//! assert!(c.accel_wk_rms_m_s2 > 0.1 && c.accel_wk_peak_m_s2 > c.accel_wk_rms_m_s2);
//! assert!(r.tyre_load_min_ratio < 1.0 && r.tyre_load_rms_ratio > 0.0);
//! // the damper only dissipates, and its chamber pressures stay positive absolute
//! assert!(r.damper_energy_j > 0.0 && r.pressure_min_pa.unwrap() > 0.0);
//! # Ok::<(), qcar_core::Error>(())
//! ```

mod env;
pub mod error;
pub mod formats;
pub mod metrics;
pub mod scenario;
pub mod session;

pub use env::Env;
pub use error::{Error, Result};
