//! # qcar-damper
//!
//! The twin-tube hydraulic shock absorber of Ferdek & Łuczko (2012) — three chamber
//! pressures, compressible oil, piston and base valves whose areas open with pressure, and a
//! polytropic nitrogen reservoir — with simple equivalent dampers behind the same
//! [`Damper`] interface, a test [`rig`], and the stiff integrator adapter [`ode`] shared
//! with the quarter car.
//!
//! Conventions: SI units throughout, absolute pressures, stroke `x` positive in extension
//! (rebound), force positive in rebound (tension). See `docs/damper.md`.
//!
//! # Layout
//!
//! - [`model`]: the [`Damper`] trait, the [`TwinTube`] with its [`TwinTubeParams`], orifice
//!   laws and valves, the equivalents [`Linear`] and [`PiecewiseLinear`], and the map damper
//!   [`FvMap`] (a force–velocity table).
//! - [`ode`]: [`ode::OdeSystem`], options and statistics, one driver loop over a stepper
//!   trait, the native Rosenbrock methods, the diffsol adapter, the backward-Euler damper
//!   stepper and [`ode::DenseLu`].
//! - [`rig`]: the excitation, the run and its summary.
//! - [`reference`]: problems with known solutions, for the tests and benchmarks.
//!
//! # Example
//!
//! The paper's damper on the rig, `x = a sin(2πft)` with a = 5 cm at 2 Hz, four cycles, the
//! last one analysed:
//!
//! ```
//! use damper::rig::{RigSettings, run};
//! use damper::TwinTube;
//!
//! let model = TwinTube::paper();
//! let summary = run(&model, &RigSettings::sine(0.05, 2.0, 4), |_sample| {})?;
//! // the damper resists extension with a tension and compression with a compression ...
//! assert!(summary.force_max > 0.0 && summary.force_min < 0.0);
//! // ... harder in rebound than in compression, as a car's damper is tuned,
//! assert!(summary.force_max > -summary.force_min);
//! // it only dissipates energy, and the oil mass is conserved
//! assert!(summary.energy > 0.0);
//! assert!(summary.oil_mass_drift.unwrap() < 1e-5);
//! # Ok::<(), damper::SimError>(())
//! ```
//!
//! # References
//!
//! - U. Ferdek, J. Łuczko, *Modeling and analysis of a twin-tube hydraulic shock absorber*,
//!   Journal of Theoretical and Applied Mechanics 50(2), 2012. Equation numbers in the doc
//!   comments are this paper's.

pub mod cancel;
pub mod error;
pub mod model;
pub mod ode;
pub mod pchip;
pub mod reference;
pub mod rig;

pub use cancel::Cancel;
pub use error::{InvalidValue, SimError, SinkError};
pub use model::{
    CANONICAL_NAMES, CAVITATION_PA, Damper, DamperJacobian, DissipatedEnergy, FvMap, Interpolation,
    Linear, OrificeLaw, PiecewiseLinear, TwinTube, TwinTubeParams, unit_of,
};
pub use ode::Method;
