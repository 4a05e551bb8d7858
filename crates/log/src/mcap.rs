//! MCAP logs of a run for Foxglove and rerun (`qcar run --mcap FILE`).
//!
//! Every channel is protobuf, because rerun shows JSON channels as raw bytes: the well-known
//! Foxglove types (`foxglove.FrameTransform`, `foxglove.SceneUpdate`, `foxglove.Log`) come
//! from the `foxglove` crate, the simulator's own messages are structs with
//! `#[derive(foxglove::Encode)]` whose field names carry their units.
//!
//! | Topic                | Schema                        | Rate            |
//! |----------------------|-------------------------------|-----------------|
//! | `/quarter_car/state` | [`QuarterCarState`]           | every sample    |
//! | `/damper/state`      | [`DamperState`]               | every sample    |
//! | `/road`              | [`RoadState`]                 | every sample    |
//! | `/metrics`           | [`RunningMetrics`]            | [`METRICS_RATE_HZ`] |
//! | `/tf`                | `foxglove.FrameTransform`     | 2 per sample (road → wheel, wheel → body) |
//! | `/scene`             | `foxglove.SceneUpdate`        | [`METRICS_RATE_HZ`] |
//! | `/scene/course`      | `foxglove.SceneUpdate`        | once, at the start (obstacle courses only) |
//! | `/log`               | `foxglove.Log`                | at the start, then on events |
//!
//! **3D scene and seeking**: after a seek, Foxglove's 3D panel drops every entity it drew and
//! redraws from the *latest message on each topic* at or before the new time (its player's
//! backfill). So the moving part (body box, wheel, road trail) is in every `/scene` update, and
//! the obstacle course, which never changes, is the only entity of its own topic
//! [`COURSE_TOPIC`], written once: its one message is the latest on that topic at any time of
//! the run, so the course survives every seek without being repeated (the 20 m course of
//! `scenarios/kerb_strike.json` is 2001 points, a 37 kB message).
//!
//! **Time**: log and publish times are the *simulation* time in nanoseconds from 0, so the
//! viewers show the run as starting at 1970-01-01 00:00:00 UTC; elapsed time in the plots is
//! the simulation time [s]. Each message also carries `t_s` [s].
//!
//! **Damper channel**: the damper's internal states and diagnostics have dynamic names
//! ([`Damper::state_names`](damper::Damper::state_names),
//! [`Damper::diagnostic_names`](damper::Damper::diagnostic_names)). [`DamperState`] has one
//! optional field per name the twin-tube model uses (`p_a_pa` … `opening_cb`): a field the
//! damper does not have is absent (not zero) in every message, so both viewers plot exactly
//! the series that exist. Names the struct does not know are not written to `/damper/state`;
//! all names are listed in the channel metadata (`state_names`, `diagnostic_names`).
//!
//! **Reference lines**: the channel metadata also holds the two constants a plot draws as
//! lines, so that a converter (`tools/mcap_to_rrd.py`, the rerun recording) reads them from
//! the file instead of repeating them: `/damper/state` has `cavitation_pa` (the cavitation
//! limit, [`CAVITATION_PA`], absolute [Pa]) and `/metrics` has `static_wheel_load_n` (the
//! static wheel load [N], the reference of the tyre load ratios). Each is the shortest
//! decimal that reads back to the same `f64` (Rust's `f64` `Display`).
//!
//! **Metadata**: one MCAP metadata record `qcar` with `tool_version`, `scenario` (the
//! resolved scenario, JSON), `metrics` (the final metrics, JSON) and `status` (`complete`, or
//! `interrupted` when Ctrl-C stopped the run: the log is a valid, indexed MCAP file that ends
//! at the time reached, and its metrics cover that part).
//!
//! **Crash-safe**: the file is written as `NAME.mcap.partial` next to the target and renamed
//! over the target by [`McapSink::close`]; a sink dropped without `close` (a failed run)
//! removes its partial file and leaves no `.mcap` behind. A process killed hard leaves the
//! partial file, whose complete chunks `qcar recover` rewrites as a valid MCAP file
//! ([`super::partial`]): a chunk is closed and handed to the operating system at least every
//! [`CHUNK_SIM_S`] of simulated and every [`CHUNK_WALL_S`] of wall time (and at the writer's
//! default 1 MiB), so a kill loses at most that much of the log.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use anyhow::{Context as _, Result};
use damper::{CAVITATION_PA, TwinTube};
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, LinePrimitive, Log, Point3, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
};
use foxglove::{Channel, Context, McapWriterHandle};
use vehicle::{RunInfo, Sample, SampleSink};

use crate::partial::PartialFile;
use qcar_core::formats::files::Files;
use qcar_core::metrics::comfort::ComfortAccumulator;
use qcar_core::metrics::road_holding::RoadHoldingAccumulator;
use qcar_core::scenario::Scenario;

/// Rate of the `/metrics` and `/scene` channels [Hz] (lower when the sample rate is lower).
pub const METRICS_RATE_HZ: f64 = 10.0;

/// Longest stretch of simulated time in one chunk of the log [s]: what a run killed hard
/// loses at most when the simulation is faster than real time. At 1 kHz a chunk then holds
/// 500 samples (measured on `scenarios/iso_c_20ms.json`: 20 chunks of 286 kB, 120 kB with
/// zstd; the file is 3.21 MB, as with the writer's default 1 MiB chunks).
pub const CHUNK_SIM_S: f64 = 0.5;

/// Longest wall time between two closed chunks [s]: what a run killed hard loses at most
/// when the simulation is slower than real time (tiny steps, the obstacle path).
pub const CHUNK_WALL_S: f64 = 0.5;

/// Size of the body box drawn in `/scene` (x along the road, y across, z up) [m]; the `body`
/// frame is its centre.
pub const BODY_SIZE_M: [f64; 3] = [1.0, 0.8, 0.3];

/// Drawn gap between the wheel's top and the body box's bottom when the bump stop engages
/// [m]: at rest the gap is the bump-stop clearance plus this, so the picture never overlaps
/// until the stop is compressed by more than this.
pub const VISIBLE_GAP_M: f64 = 0.05;

/// The topic of the obstacle course in the 3D scene, written once at the start.
pub const COURSE_TOPIC: &str = "/scene/course";

/// Length of road drawn behind the wheel in `/scene`, as time travelled [s].
pub const ROAD_TRAIL_S: f64 = 2.0;

/// `/quarter_car/state`: every mechanical field of a [`vehicle::Sample`], SI.
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct QuarterCarState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground height under the tyre [m].
    pub road_height_m: f64,
    /// Body position [m].
    pub body_z_m: f64,
    /// Body velocity [m/s].
    pub body_v_m_s: f64,
    /// Body acceleration, gravity excluded [m/s²].
    pub body_a_m_s2: f64,
    /// Wheel position [m].
    pub wheel_z_m: f64,
    /// Wheel velocity [m/s].
    pub wheel_v_m_s: f64,
    /// Wheel acceleration [m/s²].
    pub wheel_a_m_s2: f64,
    /// Suspension travel `z_s − z_u` [m], positive in extension.
    pub suspension_travel_m: f64,
    /// Damper stroke [m], positive in extension.
    pub damper_stroke_m: f64,
    /// Damper stroke velocity [m/s].
    pub damper_velocity_m_s: f64,
    /// Damper force [N], positive in rebound.
    pub damper_force_n: f64,
    /// Spring force at the wheel, preload included [N].
    pub spring_force_n: f64,
    /// Stop force at the wheel [N]: positive bump stop, negative rebound stop.
    pub stop_force_n: f64,
    /// Tyre radial force [N] (≥ 0).
    pub tyre_force_n: f64,
    /// Whether the tyre touches the ground.
    pub contact: bool,
}

impl From<&Sample> for QuarterCarState {
    fn from(s: &Sample) -> Self {
        Self {
            t_s: s.t,
            distance_m: s.distance_m,
            road_height_m: s.road_height_m,
            body_z_m: s.body_z_m,
            body_v_m_s: s.body_v_m_s,
            body_a_m_s2: s.body_a_m_s2,
            wheel_z_m: s.wheel_z_m,
            wheel_v_m_s: s.wheel_v_m_s,
            wheel_a_m_s2: s.wheel_a_m_s2,
            suspension_travel_m: s.suspension_travel_m,
            damper_stroke_m: s.damper_stroke_m,
            damper_velocity_m_s: s.damper_velocity_m_s,
            damper_force_n: s.damper_force_n,
            spring_force_n: s.spring_force_n,
            stop_force_n: s.stop_force_n,
            tyre_force_n: s.tyre_force_n,
            contact: s.contact,
        }
    }
}

/// `/damper/state`: stroke, velocity, force, and the damper's states and diagnostics by name
/// (absent when the damper has no such name).
#[derive(Debug, Clone, Default, PartialEq, foxglove::Encode)]
pub struct DamperState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Stroke [m], positive in extension.
    pub stroke_m: f64,
    /// Stroke velocity [m/s].
    pub velocity_m_s: f64,
    /// Force [N], positive in rebound.
    pub force_n: f64,
    /// Rebound chamber pressure, absolute [Pa].
    pub p_a_pa: Option<f64>,
    /// Compression chamber pressure, absolute [Pa].
    pub p_b_pa: Option<f64>,
    /// Reservoir pressure, absolute [Pa].
    pub p_c_pa: Option<f64>,
    /// Mass flow A → B through the piston rebound valve [kg/s].
    pub m_ab_kg_s: Option<f64>,
    /// Mass flow B → A through the piston compression valve [kg/s].
    pub m_ba_kg_s: Option<f64>,
    /// Mass flow B → C through the base compression valve [kg/s].
    pub m_bc_kg_s: Option<f64>,
    /// Mass flow C → B through the base intake valve [kg/s].
    pub m_cb_kg_s: Option<f64>,
    /// Opened fraction of the A → B valve area [–].
    pub opening_ab: Option<f64>,
    /// Opened fraction of the B → A valve area [–].
    pub opening_ba: Option<f64>,
    /// Opened fraction of the B → C valve area [–].
    pub opening_bc: Option<f64>,
    /// Opened fraction of the C → B valve area [–].
    pub opening_cb: Option<f64>,
}

/// The index of `name` among the fields of [`DamperState`] after `force_n`: the twin-tube's
/// state names ([`TwinTube::STATE_NAMES`]), then its diagnostic names
/// ([`TwinTube::DIAGNOSTIC_NAMES`]), the damper crate's one definition of them.
pub fn damper_field(name: &str) -> Option<usize> {
    TwinTube::STATE_NAMES
        .iter()
        .chain(&TwinTube::DIAGNOSTIC_NAMES)
        .position(|f| *f == name)
}

impl DamperState {
    fn slot(&mut self, i: usize) -> &mut Option<f64> {
        match i {
            0 => &mut self.p_a_pa,
            1 => &mut self.p_b_pa,
            2 => &mut self.p_c_pa,
            3 => &mut self.m_ab_kg_s,
            4 => &mut self.m_ba_kg_s,
            5 => &mut self.m_bc_kg_s,
            6 => &mut self.m_cb_kg_s,
            7 => &mut self.opening_ab,
            8 => &mut self.opening_ba,
            9 => &mut self.opening_bc,
            _ => &mut self.opening_cb,
        }
    }
}

/// `/road`: the road under the wheel.
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct RoadState {
    /// Simulation time [s].
    pub t_s: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground height under the tyre [m].
    pub height_m: f64,
}

/// `/metrics`: running values, at [`METRICS_RATE_HZ`].
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct RunningMetrics {
    /// Simulation time [s].
    pub t_s: f64,
    /// RMS of the Wk-weighted body acceleration over the last 1 s [m/s²] (ISO 2631-1).
    pub accel_wk_rms_1s_m_s2: f64,
    /// Current tyre load over the static wheel load [–].
    pub tyre_load_ratio: f64,
    /// Minimum tyre load so far over the static wheel load [–].
    pub tyre_load_min_ratio: f64,
    /// Time off the ground so far [s].
    pub lift_off_s: f64,
    /// Largest suspension travel so far [m] (extension).
    pub travel_max_m: f64,
    /// Smallest suspension travel so far [m] (compression, negative).
    pub travel_min_m: f64,
    /// Lowest damper chamber pressure so far, absolute [Pa] (dampers with pressures only).
    pub pressure_min_pa: Option<f64>,
}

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
    fn write_options(self) -> foxglove::McapWriteOptions {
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
    pub fn from_scenario(s: &Scenario) -> Result<Self> {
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

/// A buffered file that remembers its first I/O error: the `foxglove` channels log without
/// returning errors, so [`McapSink`] checks this latch after every sample and at the end.
struct LatchedFile {
    inner: BufWriter<File>,
    error: Arc<OnceLock<String>>,
}

impl LatchedFile {
    fn latch<T>(&self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r {
            let _ = self.error.set(e.to_string());
        }
        r
    }
}

impl Write for LatchedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.latch(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.latch(r)
    }
}

impl Seek for LatchedFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let r = self.inner.seek(pos);
        self.latch(r)
    }
}

/// Which event `/log` last reported, to log transitions only.
#[derive(Debug, Default)]
struct Events {
    airborne: bool,
    on_stop: bool,
    cavitating: bool,
}

/// Writes the MCAP log of one run: a [`SampleSink`] (give it to
/// [`qcar_core::session::run_scenario`]), then [`McapSink::close`] with the run's metrics. The
/// running values of `/metrics` come from the metric sinks' own code
/// ([`ComfortAccumulator`], [`RoadHoldingAccumulator`]), not from a copy of it.
pub struct McapSink {
    // Field order matters: the writer handle drops (and flushes) before the temporary file
    // is removed.
    handle: Option<McapWriterHandle<LatchedFile>>,
    tmp: Option<PartialFile>,
    path: PathBuf,
    /// Where a partial file an earlier, killed run of this target left was moved.
    moved_stale: Option<PathBuf>,
    /// Simulated [s] and wall time of the last closed chunk.
    chunk_t: f64,
    chunk_wall: std::time::Instant,
    error: Arc<OnceLock<String>>,
    /// The first write error (`cannot write PATH: …`): from then on the log is not written
    /// (its partial file is removed, freeing the disk for the metrics) and the run goes on.
    failed: Option<String>,
    _context: Arc<Context>,
    state: Channel<QuarterCarState>,
    damper: Channel<DamperState>,
    road: Channel<RoadState>,
    metrics: Channel<RunningMetrics>,
    tf: Channel<FrameTransform>,
    scene: Channel<SceneUpdate>,
    /// [`COURSE_TOPIC`], for an obstacle course only.
    course: Option<Channel<SceneUpdate>>,
    log: Channel<Log>,
    setup: McapSetup,
    /// For each state, then each diagnostic: its slot in [`DamperState`].
    slots: Vec<Option<usize>>,
    comfort: ComfortAccumulator,
    holding: RoadHoldingAccumulator,
    decimation: u64,
    n: u64,
    events: Events,
    /// Road points behind the wheel for `/scene` (distance, height) [m].
    trail: std::collections::VecDeque<(f64, f64)>,
}

impl std::fmt::Debug for McapSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapSink")
            .field("path", &self.path)
            .field("samples", &self.n)
            .finish_non_exhaustive()
    }
}

/// Simulation time [s] as nanoseconds from 0 (negative times clamp to 0).
fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn stamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn v3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn identity() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

impl McapSink {
    /// Starts writing `path` (as `path.partial` in its folder, which must exist; a partial
    /// file of an earlier, killed run is moved aside first, [`McapSink::moved_stale`]); a
    /// `path` that is an input recorded in `files` is refused.
    pub fn create(files: &Files, path: &Path, setup: McapSetup) -> Result<Self> {
        let (tmp, moved_stale) = PartialFile::create(files, path).with_context(|| {
            format!(
                "cannot create {}",
                crate::partial::partial_path(path).display()
            )
        })?;
        let file = tmp
            .file()
            .try_clone()
            .with_context(|| format!("cannot write {}", path.display()))?;
        let error = Arc::new(OnceLock::new());
        let writer = LatchedFile {
            inner: BufWriter::new(file),
            error: error.clone(),
        };
        // A context of its own: channels of other sinks (tests in parallel) never mix in.
        let context = Context::new();
        let handle = context
            .mcap_writer_with_options(setup.compression.write_options())
            .create(writer)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let names = |n: &[&str]| n.join(",");
        let damper = context
            .channel_builder("/damper/state")
            .add_metadata("state_names", &names(setup.state_names))
            .add_metadata("diagnostic_names", &names(setup.diagnostic_names))
            .add_metadata("cavitation_pa", &CAVITATION_PA.to_string())
            .build();
        let slots = setup
            .state_names
            .iter()
            .chain(setup.diagnostic_names)
            .map(|n| damper_field(n))
            .collect();
        let comfort = ComfortAccumulator::new(setup.sample_rate_hz).map_err(anyhow::Error::msg)?;
        let holding = RoadHoldingAccumulator::new(setup.sample_rate_hz, setup.static_wheel_load_n)
            .with_pressure_states(setup.pressure_states);
        let decimation = (setup.sample_rate_hz / METRICS_RATE_HZ).round().max(1.0) as u64;
        Ok(Self {
            handle: Some(handle),
            tmp: Some(tmp),
            path: path.to_path_buf(),
            moved_stale,
            chunk_t: 0.0,
            chunk_wall: std::time::Instant::now(),
            error,
            failed: None,
            state: context.channel_builder("/quarter_car/state").build(),
            damper,
            road: context.channel_builder("/road").build(),
            metrics: context
                .channel_builder("/metrics")
                .add_metadata(
                    "static_wheel_load_n",
                    &setup.static_wheel_load_n.to_string(),
                )
                .build(),
            tf: context.channel_builder("/tf").build(),
            scene: context.channel_builder("/scene").build(),
            course: (!setup.course_profile.is_empty())
                .then(|| context.channel_builder(COURSE_TOPIC).build()),
            log: context.channel_builder("/log").build(),
            _context: context,
            setup,
            slots,
            comfort,
            holding,
            decimation,
            n: 0,
            events: Events::default(),
            trail: std::collections::VecDeque::new(),
        })
    }

    /// The file this sink writes on [`McapSink::close`].
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the partial file of an earlier run of the same target, killed before it
    /// finished, was moved when this sink started (`NAME.crashed-N.mcap.partial`), if there
    /// was one: `qcar recover` rewrites it.
    pub fn moved_stale(&self) -> Option<&Path> {
        self.moved_stale.as_deref()
    }

    /// Closes the current chunk and hands it to the operating system once it spans
    /// [`CHUNK_SIM_S`] of simulated or [`CHUNK_WALL_S`] of wall time.
    fn bound_chunk(&mut self, t: f64) {
        if t - self.chunk_t >= CHUNK_SIM_S
            || self.chunk_wall.elapsed().as_secs_f64() >= CHUNK_WALL_S
        {
            if let Some(h) = &self.handle
                && let Err(e) = h.flush()
            {
                let _ = self.error.set(e.to_string());
            }
            self.chunk_t = t;
            self.chunk_wall = std::time::Instant::now();
        }
    }

    /// Logs one sample on every channel. Errors: a write error of the file.
    fn write_sample(&mut self, s: &Sample) -> Result<()> {
        if self.failed.is_some() {
            return Ok(());
        }
        let ns = nanos(s.t);
        let dt = 1.0 / self.setup.sample_rate_hz;
        self.state.log_with_time(&QuarterCarState::from(s), ns);

        let mut d = DamperState {
            t_s: s.t,
            stroke_m: s.damper_stroke_m,
            velocity_m_s: s.damper_velocity_m_s,
            force_n: s.damper_force_n,
            ..DamperState::default()
        };
        for (slot, v) in self
            .slots
            .iter()
            .zip(s.damper_states.iter().chain(&s.damper_diagnostics))
        {
            if let Some(i) = slot {
                *d.slot(*i) = Some(*v);
            }
        }
        self.damper.log_with_time(&d, ns);

        self.road.log_with_time(
            &RoadState {
                t_s: s.t,
                distance_m: s.distance_m,
                height_m: s.road_height_m,
            },
            ns,
        );

        self.tf.log_with_time(
            &FrameTransform {
                timestamp: Some(stamp(s.t)),
                parent_frame_id: "road".into(),
                child_frame_id: "wheel".into(),
                translation: Some(v3(
                    s.distance_m,
                    0.0,
                    self.setup.wheel_radius_m + s.wheel_z_m,
                )),
                rotation: Some(identity()),
            },
            ns,
        );
        self.tf.log_with_time(
            &FrameTransform {
                timestamp: Some(stamp(s.t)),
                parent_frame_id: "wheel".into(),
                child_frame_id: "body".into(),
                translation: Some(v3(
                    0.0,
                    0.0,
                    self.setup.body_offset_m() + s.body_z_m - s.wheel_z_m,
                )),
                rotation: Some(identity()),
            },
            ns,
        );

        // Running values, by the metric sinks.
        self.comfort.add(s.body_a_m_s2);
        SampleSink::push(&mut self.holding, s).map_err(anyhow::Error::msg)?;
        let pressure_states = self.setup.pressure_states;
        let p_min = (!pressure_states.is_empty()).then(|| {
            pressure_states
                .iter()
                .filter_map(|&i| s.damper_states.get(i).copied())
                .fold(f64::INFINITY, f64::min)
        });
        if self.n == 0 {
            self.log_course(s.t, ns);
            self.log_text(
                s.t,
                foxglove::messages::log::Level::Info,
                format!(
                    "qcar {} run starts; damper states [{}], diagnostics [{}]",
                    env!("CARGO_PKG_VERSION"),
                    self.setup.state_names.join(", "),
                    self.setup.diagnostic_names.join(", ")
                ),
            );
        }
        self.log_events(s, p_min);

        let trail_len = (ROAD_TRAIL_S / dt / self.decimation as f64).ceil() as usize + 1;
        if self.n.is_multiple_of(self.decimation) {
            self.trail.push_back((s.distance_m, s.road_height_m));
            while self.trail.len() > trail_len {
                self.trail.pop_front();
            }
            let load = self.setup.static_wheel_load_n;
            let r = self.holding.running();
            self.metrics.log_with_time(
                &RunningMetrics {
                    t_s: s.t,
                    accel_wk_rms_1s_m_s2: self.comfort.running_rms(),
                    tyre_load_ratio: s.tyre_force_n / load,
                    tyre_load_min_ratio: r.tyre_load_min_n / load,
                    lift_off_s: r.lift_off_s,
                    travel_max_m: r.travel_max_m,
                    travel_min_m: r.travel_min_m,
                    pressure_min_pa: r.pressure_min_pa,
                },
                ns,
            );
            self.log_scene(s.t, ns);
        }
        self.n += 1;
        self.bound_chunk(s.t);
        if let Err(e) = self.check() {
            // stop the log, not the run: its metrics are still wanted
            self.failed = Some(format!("{e:#}"));
            drop(self.handle.take());
            drop(self.tmp.take());
        }
        Ok(())
    }

    /// The first write error of the log (`cannot write PATH: OS error`), after which it was
    /// no longer written and its partial file was removed; [`McapSink::close`] returns it.
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_deref()
    }

    fn log_text(&self, t: f64, level: foxglove::messages::log::Level, message: String) {
        self.log.log_with_time(
            &Log {
                timestamp: Some(stamp(t)),
                level: level as i32,
                message,
                name: "qcar".into(),
                file: String::new(),
                line: 0,
            },
            nanos(t),
        );
    }

    fn log_events(&mut self, s: &Sample, p_min: Option<f64>) {
        use foxglove::messages::log::Level;
        let t = s.t;
        let airborne = !s.contact;
        if airborne != self.events.airborne {
            self.events.airborne = airborne;
            let m = if s.contact {
                format!("lift-off ends at t = {t:.4} s: the tyre touches the road again")
            } else {
                format!("lift-off begins at t = {t:.4} s: the tyre leaves the road")
            };
            self.log_text(t, Level::Info, m);
        }
        let on_stop = s.stop_force_n != 0.0;
        if on_stop != self.events.on_stop {
            self.events.on_stop = on_stop;
            let m = match (on_stop, s.stop_force_n > 0.0) {
                (true, true) => format!("bump stop contact begins at t = {t:.4} s"),
                (true, false) => format!("rebound stop contact begins at t = {t:.4} s"),
                (false, _) => format!("stop contact ends at t = {t:.4} s"),
            };
            self.log_text(t, Level::Info, m);
        }
        let cavitating = p_min.is_some_and(|p| p < CAVITATION_PA);
        if cavitating != self.events.cavitating {
            self.events.cavitating = cavitating;
            let (level, m) = if cavitating {
                let p = p_min.unwrap_or_default();
                (
                    Level::Warning,
                    format!(
                        "cavitation warning at t = {t:.4} s: a damper chamber pressure fell to \
                         {p:.0} Pa absolute (below {CAVITATION_PA:.0} Pa); the model does not \
                         include cavitation"
                    ),
                )
            } else {
                (
                    Level::Info,
                    format!("chamber pressures above {CAVITATION_PA:.0} Pa again at t = {t:.4} s"),
                )
            };
            self.log_text(t, level, m);
        }
    }

    fn log_scene(&self, t: f64, ns: u64) {
        let r = self.setup.wheel_radius_m;
        let grey = Color {
            r: 0.5,
            g: 0.5,
            b: 0.5,
            a: 1.0,
        };
        let entity = |id: &str, frame: &str| SceneEntity {
            timestamp: Some(stamp(t)),
            frame_id: frame.into(),
            id: id.into(),
            frame_locked: true,
            ..SceneEntity::default()
        };
        let body = SceneEntity {
            cubes: vec![CubePrimitive {
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                size: Some(v3(BODY_SIZE_M[0], BODY_SIZE_M[1], BODY_SIZE_M[2])),
                color: Some(Color {
                    r: 0.2,
                    g: 0.4,
                    b: 0.8,
                    a: 0.9,
                }),
            }],
            ..entity("body", "body")
        };
        // A cylinder's axis is its z axis: turned 90° about x, it is the wheel's axle (y).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let wheel = SceneEntity {
            cylinders: vec![CylinderPrimitive {
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(Quaternion {
                        x: h,
                        y: 0.0,
                        z: 0.0,
                        w: h,
                    }),
                }),
                size: Some(v3(2.0 * r, 2.0 * r, self.setup.wheel_width_m)),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(Color {
                    r: 0.1,
                    g: 0.1,
                    b: 0.1,
                    a: 1.0,
                }),
            }],
            ..entity("wheel", "wheel")
        };
        let road = SceneEntity {
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                thickness: 0.02,
                scale_invariant: false,
                points: self
                    .trail
                    .iter()
                    .map(|&(x, z)| Point3 { x, y: 0.0, z })
                    .collect(),
                color: Some(grey),
                ..LinePrimitive::default()
            }],
            ..entity("road", "road")
        };
        self.scene.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![body, wheel, road],
            },
            ns,
        );
    }

    /// The obstacle course on [`COURSE_TOPIC`], once at the first sample: no lifetime, so it
    /// stays until deleted, and its message is the latest on the topic at any later time, the
    /// one Foxglove replays after a seek.
    fn log_course(&self, t: f64, ns: u64) {
        let Some(channel) = &self.course else {
            return;
        };
        let course = SceneEntity {
            timestamp: Some(stamp(t)),
            frame_id: "road".into(),
            id: "course".into(),
            frame_locked: false,
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                thickness: 0.03,
                scale_invariant: false,
                points: (self.setup.course_profile.iter())
                    .map(|&(x, z)| Point3 { x, y: 0.0, z })
                    .collect(),
                color: Some(Color {
                    r: 0.9,
                    g: 0.6,
                    b: 0.1,
                    a: 1.0,
                }),
                ..LinePrimitive::default()
            }],
            ..SceneEntity::default()
        };
        channel.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![course],
            },
            ns,
        );
    }

    fn check(&self) -> Result<()> {
        match self.error.get() {
            Some(e) => anyhow::bail!("cannot write {}: {e}", self.path.display()),
            None => Ok(()),
        }
    }

    /// Number of samples pushed.
    pub fn samples(&self) -> u64 {
        self.n
    }

    /// Writes the metadata (tool version, scenario, `metrics` as JSON, and `status`:
    /// `complete`, or `interrupted` for a run stopped by Ctrl-C whose log ends early), closes
    /// the MCAP file and renames it over the target. Errors: any write error of the run.
    pub fn close(mut self, metrics: &impl serde::Serialize, complete: bool) -> Result<()> {
        if let Some(f) = &self.failed {
            anyhow::bail!(
                "{f}: the log was stopped there and its partial file {} removed",
                crate::partial::partial_path(&self.path).display()
            );
        }
        let what = || format!("cannot write {}", self.path.display());
        let handle = self.handle.take().expect("finish runs once");
        let meta = BTreeMap::from([
            (
                "tool_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
            ("scenario".to_string(), self.setup.scenario_json.clone()),
            (
                "status".to_string(),
                if complete { "complete" } else { "interrupted" }.to_string(),
            ),
            (
                "metrics".to_string(),
                serde_json::to_string_pretty(metrics)?,
            ),
        ]);
        handle.write_metadata("qcar", meta).with_context(what)?;
        let mut w = handle.close().with_context(what)?;
        w.flush().with_context(what)?;
        self.check()?;
        let tmp = self.tmp.take().expect("finish runs once");
        tmp.commit().with_context(what)?;
        Ok(())
    }
}

/// Every sample on every channel; the damper's diagnostics (flows, valve openings) too.
impl SampleSink for McapSink {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), String> {
        SampleSink::begin(&mut self.holding, info)
    }

    fn push(&mut self, sample: &Sample) -> Result<(), String> {
        self.write_sample(sample).map_err(|e| format!("{e:#}"))
    }

    fn wants_diagnostics(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use qcar_core::session::run_scenario;

    /// 1 s over a 5 cm cosine bump at 10 m/s, 1 kHz, the twin-tube damper.
    const BUMP: &str = r#"{"name": "bump", "vehicle": {"preset": "hrovat"},
        "damper": {"model": "twin_tube"},
        "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2},
        "speed_m_s": 10, "duration_s": 1, "sample_rate_hz": 1000}"#;

    /// 1 s up an 8 cm kerb at 5 m/s on the rapier obstacle path (an obstacle course).
    const KERB: &str = r#"{"name": "kerb", "vehicle": {"preset": "hrovat"},
        "damper": {"model": "twin_tube"},
        "course": {"length_m": 10, "obstacles": [
            {"type": "kerb_up", "position_m": 2.0, "height_m": 0.08}]},
        "speed_m_s": 5, "duration_s": 1}"#;

    /// `/quarter_car/state` as prost reads it: field numbers in declaration order.
    #[derive(Clone, PartialEq, prost::Message)]
    struct StateProto {
        #[prost(double, tag = "1")]
        t_s: f64,
        #[prost(double, tag = "2")]
        distance_m: f64,
        #[prost(double, tag = "3")]
        road_height_m: f64,
        #[prost(double, tag = "4")]
        body_z_m: f64,
        #[prost(double, tag = "5")]
        body_v_m_s: f64,
        #[prost(double, tag = "6")]
        body_a_m_s2: f64,
        #[prost(double, tag = "7")]
        wheel_z_m: f64,
        #[prost(double, tag = "8")]
        wheel_v_m_s: f64,
        #[prost(double, tag = "9")]
        wheel_a_m_s2: f64,
        #[prost(double, tag = "10")]
        suspension_travel_m: f64,
        #[prost(double, tag = "11")]
        damper_stroke_m: f64,
        #[prost(double, tag = "12")]
        damper_velocity_m_s: f64,
        #[prost(double, tag = "13")]
        damper_force_n: f64,
        #[prost(double, tag = "14")]
        spring_force_n: f64,
        #[prost(double, tag = "15")]
        stop_force_n: f64,
        #[prost(double, tag = "16")]
        tyre_force_n: f64,
        #[prost(bool, tag = "17")]
        contact: bool,
    }

    /// The first fields of `/damper/state`.
    #[derive(Clone, PartialEq, prost::Message)]
    struct DamperProto {
        #[prost(double, tag = "1")]
        t_s: f64,
        #[prost(double, tag = "2")]
        stroke_m: f64,
        #[prost(double, tag = "3")]
        velocity_m_s: f64,
        #[prost(double, tag = "4")]
        force_n: f64,
        #[prost(double, optional, tag = "5")]
        p_a_pa: Option<f64>,
        #[prost(double, optional, tag = "7")]
        p_c_pa: Option<f64>,
        #[prost(double, optional, tag = "15")]
        opening_cb: Option<f64>,
    }

    /// Runs `text` with an MCAP sink into `dir`, returns the file and the samples.
    fn run(text: &str, dir: &Path) -> (PathBuf, Vec<Sample>) {
        let s = qcar_core::scenario::parse(&qcar_core::Env::default(), text, dir).unwrap();
        let path = dir.join("run.mcap");
        let mut sink =
            McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
        let m = run_scenario(&s, &mut sink).unwrap();
        // The same samples again, to compare with (the simulation is deterministic).
        let car = vehicle::QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input).unwrap();
        let settings = vehicle::SimSettings {
            duration_s: s.duration_s,
            sample_rate_hz: s.sample_rate_hz,
            solver: s.solver.clone(),
        };
        let mut samples = vehicle::Collect::default();
        vehicle::simulate(&car, &settings, &mut samples).unwrap();
        let samples = samples.0;
        assert_eq!(sink.samples(), samples.len() as u64);
        sink.close(&m, true).unwrap();
        (path, samples)
    }

    /// Runs `text` with an MCAP sink into `dir` and returns the file and the samples the sink
    /// was given (on the obstacle path too, which [`run`]'s second simulation does not take).
    fn run_logged(text: &str, dir: &Path) -> (PathBuf, Vec<Sample>) {
        let s = qcar_core::scenario::parse(&qcar_core::Env::default(), text, dir).unwrap();
        let path = dir.join("run.mcap");
        let mut sink =
            McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
        let mut samples = vehicle::Collect::default();
        let m = run_scenario(&s, &mut (&mut sink, &mut samples)).unwrap();
        assert_eq!(sink.samples(), samples.0.len() as u64);
        sink.close(&m, true).unwrap();
        (path, samples.0)
    }

    /// Decodes a Foxglove well-known message.
    fn wkt<T: foxglove::Decode>(data: &[u8]) -> T {
        T::decode(data).unwrap()
    }

    /// Decodes one of our derived messages with prost.
    fn custom<T: prost::Message + Default>(data: &[u8]) -> T {
        T::decode(data).unwrap()
    }

    fn messages(bytes: &[u8], topic: &str) -> Vec<(u64, Vec<u8>)> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.topic == topic)
            .map(|m| (m.log_time, m.data.into_owned()))
            .collect()
    }

    /// Every message of the file as (topic, log time, data), in log-time order.
    #[cfg(feature = "rapier")]
    fn all_messages(bytes: &[u8]) -> Vec<(String, u64, Vec<u8>)> {
        let mut all: Vec<_> = mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .map(|m| (m.channel.topic.clone(), m.log_time, m.data.into_owned()))
            .collect();
        all.sort_by_key(|m| m.1);
        all
    }

    /// The SceneUpdate topics of a file.
    #[cfg(feature = "rapier")]
    fn scene_topics(bytes: &[u8]) -> Vec<String> {
        let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
        let mut topics: Vec<String> = (summary.channels.values())
            .filter(|c| c.schema.as_ref().unwrap().name == "foxglove.SceneUpdate")
            .map(|c| c.topic.clone())
            .collect();
        topics.sort();
        topics
    }

    /// What Foxglove's 3D panel draws after a seek to every sample time: it drops all
    /// entities and replays, of each topic, the latest message at or before the new time
    /// (`McapIndexedIterableSource.getBackfillMessages` in foxglove/studio, then
    /// `Renderer.handleSeek` → `clear`). The course must be there at every time, from its
    /// one message, not repeated in the 10 Hz `/scene` updates.
    #[cfg(feature = "rapier")]
    #[test]
    fn the_course_survives_a_seek_to_any_time() {
        let dir = tempfile::tempdir().unwrap();
        let (path, samples) = run_logged(KERB, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(scene_topics(&bytes), ["/scene", COURSE_TOPIC]);
        let mut latest: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut seeks = 0;
        // a seek to time t replays the messages logged at t too: the samples go last
        let mut all = all_messages(&bytes);
        all.sort_by_key(|(topic, t, _)| (*t, topic == "/quarter_car/state"));
        for (topic, _, data) in all {
            if topic == "/scene" || topic == COURSE_TOPIC {
                let u = wkt::<SceneUpdate>(&data[..]);
                assert!(u.deletions.is_empty());
                let ids = u.entities.iter().map(|e| e.id.clone()).collect();
                latest.insert(topic, ids);
            } else if topic == "/quarter_car/state" {
                // a seek to this sample's time: the latest message of each scene topic
                let mut drawn: Vec<&str> = latest.values().flatten().map(|s| s.as_str()).collect();
                drawn.sort();
                assert_eq!(drawn, ["body", "course", "road", "wheel"], "seek {seeks}");
                seeks += 1;
            }
        }
        assert_eq!(seeks, samples.len());
        // once, with the whole profile (every 1 cm of the 10 m course)
        let course = messages(&bytes, COURSE_TOPIC);
        assert_eq!(course.len(), 1);
        assert_eq!(course[0].0, nanos(samples[0].t));
        let u = wkt::<SceneUpdate>(&course[0].1[..]);
        assert_eq!(u.entities[0].frame_id, "road");
        let line = &u.entities[0].lines[0];
        assert_eq!(line.points.len(), 1001);
        let top = line.points.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!((top - 0.08).abs() < 1e-9, "the kerb is drawn: {top}");
    }

    /// The drawn geometry is to scale and never overlaps: the wheel cylinder's radius is the
    /// wheel radius (its centre, the `wheel` frame, is a radius above the wheel's road
    /// contact at rest), and the body box's bottom stays above the wheel's top at every
    /// sample, by the bump-stop clearance plus [`VISIBLE_GAP_M`] at rest.
    #[test]
    fn the_drawn_wheel_stays_below_the_drawn_body() {
        for (text, clearance) in [(BUMP, 0.07), (KERB, 0.07)] {
            if text == KERB && !cfg!(feature = "rapier") {
                continue;
            }
            let dir = tempfile::tempdir().unwrap();
            let (path, samples) = run_logged(text, dir.path());
            let bytes = std::fs::read(&path).unwrap();
            let scene = wkt::<SceneUpdate>(&messages(&bytes, "/scene")[0].1[..]);
            let entity = |id: &str| scene.entities.iter().find(|e| e.id == id).unwrap();
            let wheel = entity("wheel");
            let size = wheel.cylinders[0].size.unwrap();
            let radius = 0.5 * size.x;
            assert_eq!(
                (wheel.frame_id.as_str(), radius, size.y),
                ("wheel", 0.30, 0.60)
            );
            let body = entity("body");
            assert_eq!(body.frame_id, "body");
            let half_height = 0.5 * body.cubes[0].size.unwrap().z;
            let tf = messages(&bytes, "/tf");
            assert_eq!(tf.len(), 2 * samples.len());
            let mut min_gap = f64::INFINITY;
            for (pair, s) in tf.chunks(2).zip(&samples) {
                let wheel = wkt::<FrameTransform>(&pair[0].1[..]);
                let body = wkt::<FrameTransform>(&pair[1].1[..]);
                assert_eq!(body.child_frame_id, "body");
                // the wheel frame is the wheel's centre: a radius above its position
                let z = wheel.translation.unwrap().z;
                assert!((z - radius - s.wheel_z_m).abs() < 1e-9);
                let gap = body.translation.unwrap().z - half_height - radius;
                assert!(gap > 0.0, "the body box overlaps the wheel by {} m", -gap);
                if s.t == 0.0 {
                    let at_rest = clearance + VISIBLE_GAP_M + s.suspension_travel_m;
                    assert!((gap - at_rest).abs() < 1e-9, "gap at rest {gap}");
                }
                min_gap = min_gap.min(gap);
            }
            assert!(
                min_gap < clearance + VISIBLE_GAP_M,
                "the body moves: {min_gap}"
            );
        }
    }

    /// `docs/foxglove-layout.json`, parsed.
    fn layout() -> serde_json::Value {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/foxglove-layout.json"
        );
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// The layout's 3D panel shows every scene topic a log can have, follows a frame the
    /// log's `/tf` publishes, and ships a camera that frames the drawn car from the side. Key
    /// names and units as Foxglove's 3D panel reads them (`ThreeDeeRender.tsx`,
    /// `CameraStateSettings.ts` in foxglove/studio): angles in degrees, `phi` from +z,
    /// `thetaOffset` 0 puts the camera on the −y side looking along +y (x to the right).
    #[test]
    fn the_layout_3d_panel_follows_a_logged_frame_and_frames_the_car() {
        let layout = layout();
        let panels: Vec<_> = (layout["configById"].as_object().unwrap().iter())
            .filter(|(k, _)| k.starts_with("3D!"))
            .map(|(_, v)| v)
            .collect();
        assert_eq!(panels.len(), 1);
        let p = panels[0];
        let dir = tempfile::tempdir().unwrap();
        let (path, _) = run_logged(BUMP, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let children: std::collections::BTreeSet<String> = (messages(&bytes, "/tf").iter())
            .map(|(_, d)| wkt::<FrameTransform>(&d[..]).child_frame_id)
            .collect();
        let follow = p["followTf"].as_str().unwrap();
        assert!(children.contains(follow), "{follow} is not in {children:?}");
        let mode = p["followMode"].as_str().unwrap();
        assert!(["follow-pose", "follow-position"].contains(&mode), "{mode}");
        for topic in ["/scene", COURSE_TOPIC] {
            assert_eq!(p["topics"][topic]["visible"], true, "{topic}");
        }

        // The car as drawn, in the followed frame [m]: the wheel's bottom to the body's top.
        let setup = McapSetup::from_scenario(
            &qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap(),
        )
        .unwrap();
        let body_top = setup.body_offset_m() + 0.5 * BODY_SIZE_M[2];
        let (low, high) = match follow {
            "wheel" => (-setup.wheel_radius_m, body_top),
            _ => (
                -setup.body_offset_m() - setup.wheel_radius_m,
                0.5 * BODY_SIZE_M[2],
            ),
        };
        let c = &p["cameraState"];
        let num = |k: &str| c[k].as_f64().unwrap_or_else(|| panic!("cameraState.{k}"));
        let target: Vec<f64> = (c["targetOffset"].as_array().unwrap().iter())
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(target.len(), 3);
        assert!(
            low < target[2] && target[2] < high,
            "the target {target:?} is on the car"
        );
        assert!(target[0].abs() < 0.5 * BODY_SIZE_M[0] && target[1].abs() < 0.5);
        // a side view: the camera above the road, on the y axis (thetaOffset near 0 or 180°)
        let (phi, theta) = (num("phi"), num("thetaOffset").to_radians());
        assert!((45.0..=90.0).contains(&phi), "phi {phi}");
        assert!(theta.cos().abs() > 0.95, "thetaOffset {theta} rad");
        // the car fills a quarter to 3/4 of the height the camera sees at the target
        let distance = num("distance");
        let seen = if c["perspective"].as_bool().unwrap() {
            2.0 * distance * (0.5 * num("fovy").to_radians()).tan()
        } else {
            distance
        };
        let share = (high - low) / seen;
        assert!(
            (0.25..=0.75).contains(&share),
            "the car is {share} of the view height"
        );
        assert!(num("near") < 0.5 * distance && num("far") > 10.0 * distance);
    }

    /// `docs/viewing.md` gives the message count of the shipped `scenarios/iso_c_20ms.json`
    /// log and its messages per sample: they are what a run of it writes.
    #[test]
    fn the_message_count_in_viewing_md_is_a_real_run_s() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        let doc = std::fs::read_to_string(format!("{root}/docs/viewing.md")).unwrap();
        let doc = doc.split_whitespace().collect::<Vec<_>>().join(" ");
        let text = std::fs::read_to_string(format!("{root}/scenarios/iso_c_20ms.json")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (path, samples) = run_logged(&text, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let total = summary.stats.as_ref().unwrap().message_count;
        let n = samples.len() as u64;
        let group = |v: u64| {
            let s = v.to_string();
            match s.len() {
                0..=3 => s,
                l => format!("{} {}", &s[..l - 3], &s[l - 3..]),
            }
        };
        let claim = format!(
            "(`scenarios/iso_c_20ms.json`: {} messages for {} samples, {:.2} per sample",
            group(total),
            group(n),
            total as f64 / n as f64
        );
        assert!(doc.contains(&claim), "docs/viewing.md should say {claim}");
    }

    /// The optional fields of [`DamperState`], in order, are the twin-tube's state and
    /// diagnostic names: a rename in the damper crate fails here instead of dropping a field.
    /// The reference lines a converter draws (the rerun recording) are in the channel
    /// metadata, as numbers that read back to the same `f64`.
    #[test]
    fn the_reference_lines_are_in_the_channel_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let (path, _) = run(BUMP, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let meta = |topic: &str, key: &str| -> f64 {
            let c = summary
                .channels
                .values()
                .find(|c| c.topic == topic)
                .unwrap();
            c.metadata[key].parse().unwrap()
        };
        let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
        let load = meta("/metrics", "static_wheel_load_n");
        assert_eq!(load, s.vehicle.static_wheel_load());
        assert!(load > 1000.0, "{load}");
        assert_eq!(meta("/damper/state", "cavitation_pa"), CAVITATION_PA);
        assert_eq!(CAVITATION_PA, 10e3);
    }

    #[test]
    fn damper_state_fields_are_the_twin_tube_names_in_order() {
        let names: Vec<&str> = TwinTube::STATE_NAMES
            .iter()
            .chain(&TwinTube::DIAGNOSTIC_NAMES)
            .copied()
            .collect();
        assert_eq!(names.len(), 11);
        let mut m = DamperState::default();
        for (i, name) in names.iter().enumerate() {
            assert_eq!(damper_field(name), Some(i), "{name}");
            *m.slot(i) = Some(i as f64);
        }
        let fields = [
            ("p_a_pa", m.p_a_pa),
            ("p_b_pa", m.p_b_pa),
            ("p_c_pa", m.p_c_pa),
            ("m_ab_kg_s", m.m_ab_kg_s),
            ("m_ba_kg_s", m.m_ba_kg_s),
            ("m_bc_kg_s", m.m_bc_kg_s),
            ("m_cb_kg_s", m.m_cb_kg_s),
            ("opening_ab", m.opening_ab),
            ("opening_ba", m.opening_ba),
            ("opening_bc", m.opening_bc),
            ("opening_cb", m.opening_cb),
        ];
        for (i, (field, value)) in fields.iter().enumerate() {
            assert_eq!(*field, names[i], "field {i} of DamperState");
            assert_eq!(*value, Some(i as f64), "{field} is slot {i}");
        }
        // The protobuf schema names the fields the same, in the same order (after force_n).
        let schema = <DamperState as foxglove::Encode>::get_schema().expect("a schema");
        let text = String::from_utf8_lossy(&schema.data);
        let mut at = 0;
        for name in &names {
            let found = text[at..]
                .find(name)
                .unwrap_or_else(|| panic!("{name} in the schema"));
            at += found + name.len();
        }
        assert_eq!(damper_field("p_d_pa"), None);
    }

    #[test]
    fn a_bump_run_reads_back_with_every_sample_on_protobuf_channels() {
        let dir = tempfile::tempdir().unwrap();
        let (path, samples) = run(BUMP, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let mut topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
        topics.sort();
        assert_eq!(
            topics,
            [
                "/damper/state",
                "/log",
                "/metrics",
                "/quarter_car/state",
                "/road",
                "/scene",
                "/tf"
            ]
        );
        let stats = summary.stats.as_ref().unwrap();
        let count = |topic: &str| {
            let c = summary
                .channels
                .values()
                .find(|c| c.topic == topic)
                .unwrap();
            assert_eq!(c.message_encoding, "protobuf", "{topic}");
            let schema = c.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "protobuf", "{topic}");
            stats.channel_message_counts[&c.id]
        };
        let n = samples.len() as u64;
        assert_eq!(n, 1001);
        assert_eq!(count("/quarter_car/state"), n);
        assert_eq!(count("/damper/state"), n);
        assert_eq!(count("/road"), n);
        assert_eq!(count("/tf"), 2 * n);
        assert_eq!(count("/metrics"), 11);
        assert_eq!(count("/scene"), 11);
        assert!(count("/log") >= 1);
        let schema_name = |topic: &str| {
            let c = summary
                .channels
                .values()
                .find(|c| c.topic == topic)
                .unwrap();
            c.schema.as_ref().unwrap().name.clone()
        };
        assert_eq!(schema_name("/tf"), "foxglove.FrameTransform");
        assert_eq!(schema_name("/scene"), "foxglove.SceneUpdate");
        assert_eq!(schema_name("/log"), "foxglove.Log");

        // The custom schema names its fields with units.
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == "/quarter_car/state")
            .unwrap();
        let fds = custom::<foxglove::prost_types::FileDescriptorSet>(
            &c.schema.as_ref().unwrap().data[..],
        );
        let fields: Vec<_> = fds
            .file
            .iter()
            .flat_map(|f| &f.message_type)
            .flat_map(|m| &m.field)
            .filter_map(|f| f.name.clone())
            .collect();
        for name in [
            "body_a_m_s2",
            "tyre_force_n",
            "contact",
            "damper_velocity_m_s",
        ] {
            assert!(fields.iter().any(|f| f == name), "{name} in {fields:?}");
        }

        // Decoded messages equal the simulated values, at the simulation time.
        let states = messages(&bytes, "/quarter_car/state");
        assert_eq!(states.len(), samples.len());
        for ((t, data), s) in states.iter().zip(&samples) {
            let m = custom::<StateProto>(&data[..]);
            assert_eq!(*t, nanos(s.t));
            assert_eq!(m.t_s, s.t);
            assert_eq!(m.body_a_m_s2, s.body_a_m_s2);
            assert_eq!(m.tyre_force_n, s.tyre_force_n);
            assert_eq!(m.damper_force_n, s.damper_force_n);
            assert_eq!(m.road_height_m, s.road_height_m);
            assert_eq!(m.wheel_z_m, s.wheel_z_m);
            assert_eq!(m.stop_force_n, s.stop_force_n);
            assert_eq!(m.contact, s.contact);
        }
        assert!(samples.iter().any(|s| s.road_height_m > 0.04));

        let damper = messages(&bytes, "/damper/state");
        for ((_, data), s) in damper.iter().zip(&samples) {
            let m = custom::<DamperProto>(&data[..]);
            assert_eq!(m.velocity_m_s, s.damper_velocity_m_s);
            assert_eq!(m.force_n, s.damper_force_n);
            assert_eq!(m.p_a_pa, Some(s.damper_states[0]));
            assert_eq!(m.p_c_pa, Some(s.damper_states[2]));
            assert_eq!(m.opening_cb, Some(s.damper_diagnostics[7]));
        }

        let tf = messages(&bytes, "/tf");
        let wheel = wkt::<FrameTransform>(&tf[0].1[..]);
        assert_eq!(
            (
                wheel.parent_frame_id.as_str(),
                wheel.child_frame_id.as_str()
            ),
            ("road", "wheel")
        );
        let body = wkt::<FrameTransform>(&tf[1].1[..]);
        assert_eq!(
            (body.parent_frame_id.as_str(), body.child_frame_id.as_str()),
            ("wheel", "body")
        );
        let last = wkt::<FrameTransform>(&tf[tf.len() - 2].1[..]);
        let s = samples.last().unwrap();
        assert_eq!(last.translation.unwrap().x, s.distance_m);
        let scene = wkt::<SceneUpdate>(&messages(&bytes, "/scene")[0].1[..]);
        assert_eq!(scene.entities.len(), 3);
        for (_, data) in messages(&bytes, "/log") {
            assert!(!wkt::<Log>(&data[..]).message.is_empty());
        }

        // Metadata: the scenario, the tool version and the final metrics.
        let index = &summary.metadata_indexes;
        assert_eq!(index.len(), 1);
        let meta = mcap::read::metadata(&bytes, &index[0]).unwrap();
        assert_eq!(meta.name, "qcar");
        let meta: BTreeMap<_, _> = meta.metadata;
        assert_eq!(meta["tool_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(meta["status"], "complete");
        let scenario: serde_json::Value = serde_json::from_str(&meta["scenario"]).unwrap();
        assert_eq!(scenario["name"], "bump");
        let metrics: serde_json::Value = serde_json::from_str(&meta["metrics"]).unwrap();
        assert!(metrics["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
        assert_eq!(metrics["scenario"], "bump");
        // Only the target is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_linear_damper_has_no_pressure_fields() {
        let dir = tempfile::tempdir().unwrap();
        let text = BUMP.replace(
            r#"{"model": "twin_tube"}"#,
            r#"{"model": "linear", "c_n_s_m": 1500}"#,
        );
        let (path, samples) = run(&text, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let damper = messages(&bytes, "/damper/state");
        assert_eq!(damper.len(), samples.len());
        for ((_, data), s) in damper.iter().zip(&samples) {
            let m = custom::<DamperProto>(&data[..]);
            assert_eq!(m.force_n, s.damper_force_n);
            assert_eq!((m.p_a_pa, m.p_c_pa, m.opening_cb), (None, None, None));
        }
    }

    #[test]
    fn a_run_that_fails_leaves_no_mcap_behind() {
        let dir = tempfile::tempdir().unwrap();
        let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
        let path = dir.path().join("run.mcap");
        let mut sink =
            McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
        let car = vehicle::QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input).unwrap();
        let settings = vehicle::SimSettings {
            duration_s: s.duration_s,
            sample_rate_hz: s.sample_rate_hz,
            solver: s.solver.clone(),
        };
        // The run stops with an error half way (after the first chunk was written).
        let mut failing = vehicle::FnSink::new(|x: &vehicle::Sample| {
            if x.t > 0.5 {
                return Err("simulated failure".into());
            }
            Ok(())
        });
        let r = vehicle::simulate(&car, &settings, &mut (&mut sink, &mut failing));
        assert!(r.is_err());
        drop(sink);
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    /// A run killed while its log is written loses at most one chunk: after every 100th
    /// sample, the partial file on disk holds every sample up to at most [`CHUNK_SIM_S`]
    /// before the last one pushed (the messages of its complete chunks, read as
    /// `qcar recover` reads them).
    #[test]
    fn a_killed_log_loses_at_most_one_chunk() {
        let dir = tempfile::tempdir().unwrap();
        let s = qcar_core::scenario::parse(
            &qcar_core::Env::default(),
            &BUMP.replace(r#""duration_s": 1"#, r#""duration_s": 3"#),
            dir.path(),
        )
        .unwrap();
        let path = dir.path().join("run.mcap");
        let partial = crate::partial::partial_path(&path);
        let mut sink =
            McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
        let mut worst = 0.0_f64;
        let mut checked = 0;
        let mut n = 0u64;
        let mut probe = vehicle::FnSink::new(|x: &Sample| {
            n += 1;
            if !n.is_multiple_of(100) {
                return Ok(());
            }
            let bytes = std::fs::read(&partial).unwrap();
            let options = mcap::read::Options::IgnoreEndMagic.into();
            let last = mcap::MessageStream::new_with_options(&bytes, options)
                .unwrap()
                .map_while(|m| m.ok())
                .filter(|m| m.channel.topic == "/quarter_car/state")
                .map(|m| m.log_time as f64 * 1e-9)
                .last()
                .unwrap_or(0.0);
            worst = worst.max(x.t - last);
            checked += 1;
            Ok(())
        });
        run_scenario(&s, &mut (&mut sink, &mut probe)).unwrap();
        assert_eq!(checked, 30);
        assert!(worst <= CHUNK_SIM_S + 1e-3, "lost {worst} s");
        assert!(worst > 0.0, "the chunks are not closed after every sample");
        drop(sink);
        assert!(!partial.exists(), "dropped without close: removed");
    }
}
