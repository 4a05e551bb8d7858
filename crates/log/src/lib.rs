//! # qcar-log
//!
//! The logs of a run, written while it streams: [`mcap::McapSink`], a
//! [`vehicle::SampleSink`] that writes the run's samples, the damper's state, the scene and
//! the metrics to an MCAP file for Foxglove and rerun (`docs/viewing.md`), crash-safe as a
//! `NAME.mcap.partial` file until it is finished ([`partial`]), and [`partial::recover`],
//! which makes a killed run's partial file a readable MCAP file (`qcar recover`); both end
//! the log's `/log` with a line of [`summary`] (the run's result and status). Their
//! errors are one type, [`Error`] (the core's as [`Error::Core`]).
//!
//! # Example
//!
//! A cosine bump logged to `bump.mcap`:
//!
//! ```
//! use qcar_core::{Env, scenario, session};
//! use qcar_log::mcap::{McapSetup, McapSink};
//!
//! let dir = tempfile::tempdir()?;
//! let env = Env::default();
//! let s = scenario::parse(&env, r#"{"name": "bump", "vehicle": {"preset": "hrovat"},
//!     "damper": {"model": "twin_tube"},
//!     "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2},
//!     "speed_m_s": 10, "duration_s": 1}"#, dir.path())?;
//! let path = dir.path().join("bump.mcap");
//! let mut sink = McapSink::create(&env.files, &path, McapSetup::from_scenario(&s)?)?;
//! let m = session::run_scenario(&s, &mut sink)?;
//! sink.close(&m.report(), true)?;
//! // the log is complete: an MCAP file with the magic bytes at both ends
//! let bytes = std::fs::read(&path)?;
//! assert!(bytes.starts_with(b"\x89MCAP0\r\n") && bytes.ends_with(b"\x89MCAP0\r\n"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
pub mod mcap;
pub mod partial;
pub mod summary;

pub use error::{Error, Result};
