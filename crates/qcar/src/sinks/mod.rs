//! Sample sinks that write a run's samples to a log as they are simulated.

pub mod mcap;
pub mod partial;
