//! What the sink needs to know before the first sample ([`McapSetup`], taken from the
//! scenario) and the chunk compression ([`Compression`]).

use super::*;

/// What the sink needs to know about the run, before the first sample.
#[derive(Debug, Clone)]
pub struct McapSetup {
    /// Sample rate of the simulation [Hz].
    pub sample_rate_hz: f64,
    /// Static wheel load [N], the reference of the tyre load ratios.
    pub static_wheel_load_n: f64,
    /// Wheel radius [m] (3D view).
    pub wheel_radius_m: f64,
    /// Wheel width [m] (3D view).
    pub wheel_width_m: f64,
    /// Bump-stop clearance [m]: the drawn body sits this much plus [`VISIBLE_GAP_M`] above
    /// the wheel at rest (3D view).
    pub bump_clearance_m: f64,
    /// The damper's state names with units ([`damper::Damper::state_names`]).
    pub state_names: &'static [&'static str],
    /// The damper's diagnostic names with units ([`damper::Damper::diagnostic_names`]).
    pub diagnostic_names: &'static [&'static str],
    /// Which damper states are chamber pressures ([`damper::Damper::pressure_states`]):
    /// the cavitation check of `/log` and the lowest pressure of `/metrics` read them.
    pub pressure_states: &'static [usize],
    /// The resolved scenario as JSON, stored in the metadata.
    pub scenario_json: String,
    /// The ground profile of an obstacle course, `(x [m], height [m])` points, drawn once
    /// in the 3D scene as the `course` entity of [`COURSE_TOPIC`] (empty for roads and the
    /// plate, whose road line is the trail under the wheel).
    pub course_profile: Vec<(f64, f64)>,
    /// The road and the speed it is driven at, for the road ahead of the wheel in `/scene`
    /// (`None` for the plate and an obstacle course, which draws its own ground).
    pub road_ahead: Option<(std::sync::Arc<dyn vehicle::Road>, f64)>,
    /// Chunk compression of the file (default [`Compression::Zstd`]).
    pub compression: Compression,
}

/// Chunk compression of an MCAP log (`qcar run --mcap-compression`). Both Foxglove and rerun
/// read all three; `docs/viewing.md` has the measured sizes and speeds. Parsed from and
/// written as its [`Compression::name`] (`none`, `zstd`, `lz4`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// Uncompressed chunks: the largest files (2.4 GB per simulated hour at 1 kHz), the
    /// fastest.
    None,
    /// zstd (level 3, in the writing thread): the smallest files (1.0 GB per hour).
    #[default]
    Zstd,
    /// LZ4: between the two (1.35 GB per hour).
    Lz4,
}

impl Compression {
    /// Every compression, in the order `qcar run --help` lists them.
    pub const ALL: [Compression; 3] = [Compression::None, Compression::Zstd, Compression::Lz4];

    /// A short description (`qcar run --help`).
    pub fn describe(self) -> &'static str {
        match self {
            Compression::None => {
                "Uncompressed chunks: the largest files (2.4 GB per simulated hour at 1 kHz), \
                 the fastest"
            }
            Compression::Zstd => {
                "zstd (level 3, in the writing thread): the smallest files (1.0 GB per hour)"
            }
            Compression::Lz4 => "LZ4: between the two (1.35 GB per hour)",
        }
    }

    /// The name written in the MCAP chunk records (`""` for none).
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
        }
    }

    /// The writer options: chunks of the default size, compressed in the writing thread
    /// (no compression worker threads, which a batch running one log per core would
    /// oversubscribe).
    pub(super) fn write_options(self) -> foxglove::McapWriteOptions {
        let codec = match self {
            Compression::None => None,
            Compression::Zstd => Some(foxglove::McapCompression::Zstd),
            Compression::Lz4 => Some(foxglove::McapCompression::Lz4),
        };
        foxglove::McapWriteOptions::new()
            .compression(codec)
            .compression_threads(0)
    }
}

impl std::str::FromStr for Compression {
    type Err = String;

    /// [`Compression::name`], exactly.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Compression::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                let allowed: Vec<&str> = Compression::ALL.iter().map(|c| c.name()).collect();
                format!(
                    "`{s}` is not an MCAP compression: allowed are {}",
                    allowed.join(", ")
                )
            })
    }
}

impl std::fmt::Display for Compression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl McapSetup {
    /// Height of the `body` frame (the body box's centre) above the `wheel` frame (the
    /// wheel's centre) at rest [m], for the 3D view only: wheel radius, bump-stop clearance,
    /// [`VISIBLE_GAP_M`] and half the box, so that the box's bottom clears the wheel's top by
    /// the clearance plus the visible gap.
    pub fn body_offset_m(&self) -> f64 {
        self.wheel_radius_m + self.bump_clearance_m + VISIBLE_GAP_M + 0.5 * BODY_SIZE_M[2]
    }

    /// The setup of a loaded scenario.
    pub fn from_scenario(s: &Scenario) -> crate::Result<Self> {
        Ok(Self {
            sample_rate_hz: s.sample_rate_hz,
            static_wheel_load_n: s.vehicle.static_wheel_load(),
            wheel_radius_m: s.vehicle.wheel_radius_m,
            wheel_width_m: s.vehicle.wheel_width_m,
            bump_clearance_m: s.vehicle.bump_stop.clearance_m,
            state_names: s.damper.state_names(),
            diagnostic_names: s.damper.diagnostic_names(),
            pressure_states: s.damper.pressure_states(),
            scenario_json: serde_json::to_string_pretty(&s.resolved)?,
            course_profile: course_profile(s),
            road_ahead: match &s.input {
                vehicle::Input::Road {
                    road, speed_m_s, ..
                } if course_profile(s).is_empty() => Some((road.clone(), *speed_m_s)),
                _ => None,
            },
            compression: Compression::default(),
        })
    }
}

/// Points of the course profile every 1 cm (at most 20 000), for the 3D scene.
#[cfg(feature = "rapier")]
fn course_profile(s: &Scenario) -> Vec<(f64, f64)> {
    let Some(c) = &s.course else {
        return Vec::new();
    };
    let len = c.course.length_m;
    let n = ((len / 0.01).ceil() as usize).clamp(2, 20_000);
    (0..=n)
        .map(|i| {
            let x = len * i as f64 / n as f64;
            (x, c.course.profile(x).0)
        })
        .collect()
}

#[cfg(not(feature = "rapier"))]
fn course_profile(_s: &Scenario) -> Vec<(f64, f64)> {
    Vec::new()
}
