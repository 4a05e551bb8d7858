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

use damper::{CAVITATION_PA, TwinTube};
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, LinePrimitive, Log, Point3, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
};
use foxglove::{Channel, Context, McapWriterHandle};
use vehicle::{RunInfo, Sample, SampleSink};

use crate::Error;
use crate::partial::PartialFile;
use latched::LatchedFile;
pub use messages::{DamperState, QuarterCarState, RoadState, RunningMetrics, damper_field};
pub use setup::{Compression, McapSetup};

mod latched;
mod messages;
mod scene;
mod setup;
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

/// Size of the EUSAMA plate drawn under the wheel in `/scene` (x, y, z) [m]; its top is the
/// plate's height.
pub const PLATE_SIZE_M: [f64; 3] = [0.6, 0.5, 0.05];

/// Road drawn from the road itself behind the wheel in `/scene` [m] (further back: the trail
/// of samples).
pub const ROAD_NEAR_M: f64 = 3.0;

/// Spacing of the road's points near and ahead of the wheel in `/scene` [m]: 5 cm (the ISO
/// road's shortest wavelength, 0.35 m, in 7 points; a 0.3 m wheel's contact patch in 2).
pub const ROAD_STEP_M: f64 = 0.05;

/// Road drawn ahead of the wheel in `/scene` beyond what it drives until two updates later
/// [m]: 3 m, more than the 3D view's half-width (about 1.25 m).
pub const ROAD_VIEW_M: f64 = 3.0;

/// Which event `/log` last reported, to log transitions only.
#[derive(Debug, Default)]
struct Events {
    airborne: bool,
    on_stop: bool,
    cavitating: bool,
    /// The lowest chamber pressure of the cavitation episode under way [Pa] and its time [s].
    episode_min: (f64, f64),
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
    /// Time of the last sample [s].
    t_last: f64,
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
    pub fn create(files: &Files, path: &Path, setup: McapSetup) -> crate::Result<Self> {
        let (tmp, moved_stale) =
            PartialFile::create(files, path).map_err(|cause| Error::CreatePartial {
                path: crate::partial::partial_path(path),
                cause,
            })?;
        let file = tmp.file().try_clone().map_err(|cause| Error::Write {
            path: path.into(),
            cause,
        })?;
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
            .map_err(|cause| Error::WriteLog {
                path: path.into(),
                cause,
            })?;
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
        let comfort = ComfortAccumulator::new(setup.sample_rate_hz)?;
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
            t_last: 0.0,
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
    fn write_sample(&mut self, s: &Sample) -> crate::Result<()> {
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
        self.damper.log_with_time(&d.with_plot_units(), ns);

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
        SampleSink::push(&mut self.holding, s)?;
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
        self.t_last = s.t;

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
                    static_wheel_load_n: load,
                    cavitation_limit_pa: (!self.setup.pressure_states.is_empty())
                        .then_some(CAVITATION_PA),
                    static_wheel_load_kn: (load / 1e3) as f32,
                    cavitation_limit_bar: (!self.setup.pressure_states.is_empty())
                        .then_some((CAVITATION_PA / 1e5) as f32),
                },
                ns,
            );
            self.log_scene(s.t, (s.distance_m, s.road_height_m), ns);
        }
        self.n += 1;
        self.bound_chunk(s.t);
        if let Err(e) = self.check() {
            // stop the log, not the run: its metrics are still wanted
            self.failed = Some(qcar_core::error::chain(&e).to_string());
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
        if cavitating {
            let p = p_min.unwrap_or_default();
            if !self.events.cavitating || p < self.events.episode_min.0 {
                self.events.episode_min = (p, t);
            }
        }
        if cavitating != self.events.cavitating {
            self.events.cavitating = cavitating;
            let (level, m) = if cavitating {
                let p = p_min.unwrap_or_default();
                (
                    Level::Warning,
                    format!(
                        "cavitation warning at t = {t:.4} s: a damper chamber pressure fell \
                         below {CAVITATION_PA:.0} Pa absolute (to {p:.0} Pa here; the episode's \
                         lowest is logged when it ends); the model does not include cavitation"
                    ),
                )
            } else {
                (Level::Info, self.episode_end_text(Some(t)))
            };
            self.log_text(t, level, m);
        }
    }

    /// The end of a cavitation episode, at `t` [s] (`None`: the run ended during it), with the
    /// episode's lowest pressure.
    fn episode_end_text(&self, t: Option<f64>) -> String {
        let (p, at) = self.events.episode_min;
        let lowest = format!(
            "the episode's lowest chamber pressure was {p:.0} Pa ({:.3} bar) absolute at t = \
             {at:.4} s",
            p * 1e-5
        );
        match t {
            Some(t) => format!(
                "chamber pressures above {CAVITATION_PA:.0} Pa again at t = {t:.4} s; {lowest}"
            ),
            None => format!("the run ends during a cavitation episode; {lowest}"),
        }
    }

    fn check(&self) -> crate::Result<()> {
        match self.error.get() {
            Some(e) => Err(Error::WriteLatched {
                path: self.path.clone(),
                message: e.clone(),
            }),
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
    pub fn close(mut self, metrics: &impl serde::Serialize, complete: bool) -> crate::Result<()> {
        if let Some(f) = &self.failed {
            return Err(Error::Stopped {
                failure: f.clone(),
                partial: crate::partial::partial_path(&self.path),
            });
        }
        let path = &self.path;
        let log_error = |cause| Error::WriteLog {
            path: path.clone(),
            cause,
        };
        let write_error = |cause| Error::Write {
            path: path.clone(),
            cause,
        };
        // the run's result and status, last in `/log` (both viewers show it)
        let metrics_value = serde_json::to_value(metrics)?;
        if self.events.cavitating {
            let m = self.episode_end_text(None);
            self.log_text(self.t_last, foxglove::messages::log::Level::Warning, m);
        }
        let level = if complete {
            foxglove::messages::log::Level::Info
        } else {
            foxglove::messages::log::Level::Warning
        };
        self.log_text(
            self.t_last,
            level,
            crate::summary::line(&metrics_value, self.t_last, complete),
        );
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
        handle.write_metadata("qcar", meta).map_err(log_error)?;
        let mut w = handle.close().map_err(log_error)?;
        w.flush().map_err(write_error)?;
        self.check()?;
        let tmp = self.tmp.take().expect("finish runs once");
        tmp.commit().map_err(write_error)?;
        Ok(())
    }
}

/// Every sample on every channel; the damper's diagnostics (flows, valve openings) too.
impl SampleSink for McapSink {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), vehicle::SinkError> {
        SampleSink::begin(&mut self.holding, info)
    }

    fn push(&mut self, sample: &Sample) -> Result<(), vehicle::SinkError> {
        self.write_sample(sample).map_err(|e| match e {
            // a metric sink's own error, passed on as it is (as `begin` does)
            Error::Sink(inner) => inner,
            e => vehicle::SinkError::new(e),
        })
    }

    fn wants_diagnostics(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests;
