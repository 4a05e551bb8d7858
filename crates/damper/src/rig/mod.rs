//! A damper on a test rig: the stroke is imposed (`x = a sin(2πft)` or a replayed measured
//! stroke), the internal states are integrated, and the force, pressures, flows and valve
//! openings are sampled. A summary over an analysis window (by default the last cycle, the
//! steady state) gives peak rebound and compression force, pressure extremes and the energy
//! dissipated.
//!
//! Files: [`excitation`] (the imposed stroke), [`driven`] (the damper's states under an
//! imposed stroke as an ODE system, shared with the FMU's co-simulation step), [`settings`] (what to run), [`run`](mod@run) (the
//! integration), [`sample`] (its samples), [`summary`] (the results over the window, as an
//! accumulator).

pub mod driven;
pub mod excitation;
pub mod run;
pub mod sample;
pub mod settings;
pub mod summary;

pub use driven::{DrivenDamper, StrokeInput};
pub use excitation::{Excitation, GRID_RESYNC, GridStroke, StrokeTable};
pub use run::{integrate, integrate_at, integrate_sampled, run, run_collect, run_with_diagnostics};
pub use sample::RigSample;
pub use settings::{
    DEFAULT_SAMPLES_PER_CYCLE, MAX_DURATION_S, MAX_SAMPLES, MAX_STEPS_PER_S, MIN_WINDOW_SAMPLES,
    RigSettings, step_budget,
};
pub use summary::{RigSummary, SummaryAccumulator};
