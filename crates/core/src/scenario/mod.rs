//! Scenario files: one JSON file describes a drive (vehicle, damper, road or EUSAMA rig,
//! speed, duration, solver, sampling). Parsing and validation happen here, once; the models
//! receive typed, validated values. Errors name the file, the field path
//! (`road.sections[2].height_m`) and what is allowed; unknown fields are errors.

use std::path::Path;

use damper::error::{is_positive_quantity, positive_allowed, positive_value};
use damper::ode::SolverOptions;
use damper::{Damper, Linear, TwinTube};
use serde_json::Value;

use crate::Env;
use crate::error::{Error, Result};
use crate::formats::files::Files;
use crate::formats::json;
use vehicle::{EusamaPlate, Input, Preset, QuarterCarParams};

mod file;
pub mod schema;

pub use file::*;

/// An obstacle course driven on the rapier path: the course and the co-simulation settings.
#[cfg(feature = "rapier")]
#[derive(Debug, Clone)]
pub struct CourseRun {
    /// The course (ground and obstacles).
    pub course: vehicle::road::course::Course,
    /// Step, substeps, sampling and duration.
    pub settings: vehicle::obstacle::ObstacleSettings,
    /// Forward speed [m/s].
    pub speed_m_s: f64,
}

/// A validated scenario, ready to run.
pub struct Scenario {
    /// The file as resolved (every default filled in), for logs and reports.
    pub resolved: ScenarioFile,
    /// The vehicle.
    pub vehicle: QuarterCarParams,
    /// The damper model.
    pub damper: Box<dyn Damper>,
    /// Road at speed, or the plate. For an obstacle course, the course seen by the ODE
    /// path's point-follower tyre (the run itself takes the rapier path, `course`).
    pub input: Input,
    /// The obstacle course and its co-simulation, when the scenario drives one.
    #[cfg(feature = "rapier")]
    pub course: Option<CourseRun>,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Integrator options.
    pub solver: SolverOptions,
    /// Sample rate [Hz].
    pub sample_rate_hz: f64,
}

impl Scenario {
    /// Whether the run takes the rapier obstacle path (the scenario drives a `course`);
    /// always false in a build without the `rapier` feature.
    pub fn on_course(&self) -> bool {
        #[cfg(feature = "rapier")]
        return self.course.is_some();
        #[cfg(not(feature = "rapier"))]
        false
    }

    /// The physics step of the obstacle path's co-simulation [s]; 0 off a course.
    pub fn physics_step_s(&self) -> f64 {
        #[cfg(feature = "rapier")]
        return self.course.as_ref().map_or(0.0, |c| c.settings.step_s);
        #[cfg(not(feature = "rapier"))]
        0.0
    }
}

/// Integrator steps allowed per simulated second (beyond the default 10 million in all).
pub const MAX_STEPS_PER_S: f64 = 50_000.0;

/// Highest `sample_rate_hz` [Hz] (1 MHz: a thousand times the rate the comfort filter
/// needs; the integrator must stop at every sample).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

/// Most samples of one run, `duration_s × sample_rate_hz` (10⁸: 28 h at 1 kHz). Bounds the
/// time and the size of the MCAP log (some 100 bytes per sample).
pub const MAX_SAMPLES: f64 = 1e8;

/// The physical range of a road scenario's forward speed [m/s]: a walking 1 cm/s to 432
/// km/h, beyond any road car; 360 (100 km/h typed as m/s) is refused.
pub const SPEED_M_S: (f64, f64) = (0.01, 120.0);

/// Fewest samples of one run, `duration_s × sample_rate_hz` (10: 10 ms at 1 kHz). A shorter
/// run has no metric worth a number (it reported 0.0000 and "not uncomfortable").
pub const MIN_SAMPLES: f64 = 10.0;

/// Reads and validates a scenario file; the files it names are read through `env.files`,
/// and `env.cancel` stops the synthesis of a long ISO 8608 road.
pub fn load(env: &Env, path: &Path) -> Result<Scenario> {
    let text = crate::formats::input::read_json_text(&env.files, path, "scenario file")?;
    parse(env, &text, path.parent().unwrap_or(Path::new(".")))
        .map_err(|e| e.in_file("scenario file", path))
}

/// Merges `over` into `base` recursively (objects merge, everything else replaces).
fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// Parses scenario text; relative paths (damper files) resolve against `dir` (see [`load`]
/// for `env`).
pub fn parse(env: &Env, text: &str, dir: &Path) -> Result<Scenario> {
    let value = json::parse(text).map_err(|e| Error::NotJson { cause: Box::new(e) })?;
    parse_value(env, value, dir)
}

/// Validates a scenario given as a JSON value (as `parse`, for scenarios built in memory).
pub fn parse_value(env: &Env, mut value: Value, dir: &Path) -> Result<Scenario> {
    let Some(obj) = value.as_object_mut() else {
        return Err(Error::message("a scenario must be a JSON object"));
    };
    // the vehicle: a preset filled with the given overrides
    if let Some(vehicle) = obj.get_mut("vehicle") {
        let Some(v) = vehicle.as_object_mut() else {
            return Err(Error::message(
                "`vehicle` must be an object: {\"preset\": \"mathworks\", ...overrides}",
            ));
        };
        let preset = match v.remove("preset") {
            None => Preset::Mathworks,
            Some(p) => serde_json::from_value::<Preset>(p.clone()).map_err(|_| {
                Error::message(format!(
                    "`vehicle.preset` = {p}: allowed are \"mathworks\", \"hrovat\", \"golden_car\""
                ))
            })?,
        };
        let mut base = serde_json::to_value(preset.params())?;
        merge(&mut base, Value::Object(std::mem::take(v)));
        *vehicle = base;
    }
    let file: ScenarioFile = serde_path_to_error::deserialize(&value).map_err(|e| {
        use crate::formats::json_path::{PathStep, format_path};
        use crate::scenario::schema::refine_error_path;
        use serde_path_to_error::Segment;
        let mut steps = Vec::new();
        for seg in e.path().iter() {
            match seg {
                Segment::Map { key } => steps.push(PathStep::Key(key.clone())),
                Segment::Seq { index } => steps.push(PathStep::Index(*index)),
                Segment::Enum { .. } => {}
                Segment::Unknown => break,
            }
        }
        let path = format_path(&refine_error_path(&value, &steps));
        Error::from(e.into_inner()).at(path)
    })?;
    Scenario::from_file(env, file, dir)
}

/// The obstacle course of a scenario as a road profile (validated), if it has one.
#[cfg(feature = "rapier")]
fn course_road(file: &ScenarioFile) -> Result<Option<Box<dyn vehicle::Road>>> {
    let Some(c) = &file.course else {
        return Ok(None);
    };
    c.validate().map_err(|e| e.within("course"))?;
    Ok(Some(Box::new(c.clone())))
}

/// Without the rapier path there are no obstacle courses.
#[cfg(not(feature = "rapier"))]
fn course_road(_file: &ScenarioFile) -> Result<Option<Box<dyn vehicle::Road>>> {
    Ok(None)
}

/// Reads a damper file: `Ok(None)` for canonical twin-tube names (read by
/// [`crate::formats::damper_file`]), `Ok(Some(spec))` for a file that names its `model`.
fn damper_file_model(files: &Files, path: &Path) -> Result<Option<DamperSpec>> {
    let text = crate::formats::input::read_json_text(files, path, "damper file")?;
    let value: Value = json::parse(&text).map_err(|e| Error::FileNotJson {
        what: "damper file".into(),
        path: path.into(),
        cause: Box::new(e),
    })?;
    if value.get("model").is_none() {
        return Ok(None);
    }
    let spec: DamperSpec = serde_path_to_error::deserialize(&value).map_err(|e| {
        let at = e.path().to_string();
        Error::DamperFile {
            path: path.into(),
            cause: Box::new(Error::from(e.into_inner()).at(at)),
        }
    })?;
    if matches!(spec, DamperSpec::File { .. }) {
        return Err(Error::NestedDamperFile { path: path.into() });
    }
    let mut spec = spec;
    let dir = path.parent().unwrap_or(Path::new("."));
    resolve_map(files, &mut spec, dir).map_err(|cause| Error::DamperFile {
        path: path.to_path_buf(),
        cause: Box::new(cause),
    })?;
    Ok(Some(spec))
}

/// A map damper's table read from its `file` (relative to `dir`, the directory of the file
/// that names it) into `table`, so that the resolved scenario holds the points; refuses a map
/// with both or neither. Other dampers are left as they are.
pub fn resolve_map(files: &Files, spec: &mut DamperSpec, dir: &Path) -> Result<()> {
    let DamperSpec::Map(MapSpec { file, table, .. }) = spec else {
        return Ok(());
    };
    match (file.take(), table.is_some()) {
        (Some(_), true) => {
            return Err(Error::message(
                "a map damper gives either `file` (a CSV of `v [m/s], F [N]`) or `table` (the \
                 points inline), not both",
            ));
        }
        (None, false) => {
            return Err(Error::message(
                "a map damper needs its points: `file` (a CSV of `v [m/s], F [N]`) or `table` \
                 (`[[v, F], ...]`)",
            ));
        }
        (Some(f), false) => {
            let points =
                crate::formats::map_csv::read(files, &dir.join(&f)).map_err(|e| e.at("file"))?;
            *table = Some(points);
        }
        (None, true) => {}
    }
    Ok(())
}

/// How much longer than the drive an ISO 8608 road may be: 100 times, or
/// [`MIN_ROAD_BOUND_M`] for short drives (a quick run on the start of a long road). The road is synthesised over its whole length before the run (a 741 km road
/// driven for 40 m cost 423 MB and 9.4 s per case and thread); a longer road is another
/// realisation of the same class, not a better one.
pub const MAX_ROAD_OVER_DRIVE: f64 = 100.0;

/// The road length any drive may have [m]: 25 km, some 14 MB and a quarter of a second of
/// synthesis.
pub const MIN_ROAD_BOUND_M: f64 = 25_000.0;

/// Refuses an ISO 8608 road far longer than the drive ([`MAX_ROAD_OVER_DRIVE`]), before it
/// is synthesised: its cost is the road's length, its use the drive's.
fn check_road_size(file: &ScenarioFile) -> Result<()> {
    let Some(span) = file.road.as_ref().and_then(|r| r.data_span()) else {
        return Ok(());
    };
    // measured profiles are data already read; the synthesised roads are `…length_m`
    if !span.field.ends_with("length_m") {
        return Ok(());
    }
    let drive = match (file.distance_m, file.speed_m_s, file.duration_s) {
        (Some(d), _, _) => d,
        (None, Some(v), Some(t)) => v * t,
        _ => return Ok(()),
    };
    let allowed = (MAX_ROAD_OVER_DRIVE * drive).max(MIN_ROAD_BOUND_M);
    if drive.is_finite() && drive > 0.0 && span.end_m > allowed {
        return Err(Error::from(damper::InvalidValue::new(
            format!("road.{}", span.field),
            positive_value(span.end_m),
            format!(
                "a road of at most {} m for this drive of {} m ({MAX_ROAD_OVER_DRIVE} times the \
                 drive, at least {MIN_ROAD_BOUND_M} m): the road is synthesised whole before \
                 the run, and a longer one is another realisation of its class, not a better one",
                positive_value(allowed),
                positive_value(drive)
            ),
        )));
    }
    Ok(())
}

/// The factor on a road run's least number of steps that its step budget must hold (checked
/// before a road run starts) when a bump, pothole, measured profile or ISO road sets the
/// step limit: a solve takes a few times the least count there.
pub const STEP_BUDGET_MARGIN: f64 = 4.0;

/// The factor on a sine's own least number of steps (the drive's duration over half its
/// period), whatever sets the step limit: the solve follows a sine in some ten to twenty
/// steps a period, not two. Measured on a 1 mm sine
/// with the hard twin-tube: at 24 m/s 1.44e6 steps for 10 s (3× the least count), at 6 m/s
/// 1e7 steps by t = 102 s (8.2×), at 2.5 m/s with a 5 mm amplitude 13×.
pub const SINE_STEP_BUDGET_MARGIN: f64 = 16.0;

/// Refuses, before it starts, a run that cannot end within its step budget: the road's
/// shortest feature limits the step to half its passing time ([`Input::max_step_s`]), so the
/// run needs at least `duration / limit` steps; more than `max_steps` (the budget the run
/// gets) would end in the step limit after minutes, naming no field.
fn check_step_budget(
    file: &ScenarioFile,
    input: &Input,
    duration_s: f64,
    max_steps: usize,
) -> Result<()> {
    let (Input::Road { speed_m_s, .. }, Some(limit)) = (input, input.max_step_s()) else {
        return Ok(());
    };
    let least = duration_s / limit;
    let (field, length) = file
        .road
        .as_ref()
        .and_then(|r| r.shortest_feature())
        .unwrap_or_else(|| (String::new(), 2.0 * limit * speed_m_s));
    let mut need = (
        STEP_BUDGET_MARGIN * least,
        STEP_BUDGET_MARGIN,
        field,
        length,
        least,
    );
    // a sine is followed in some ten steps a period whatever sets the step limit (a bump a
    // little shorter than it does not make it cheaper)
    if let Some((sine, wavelength)) = file.road.as_ref().and_then(|r| r.shortest_sine()) {
        let sine_least = duration_s / (0.5 * wavelength / speed_m_s);
        let sine_need = SINE_STEP_BUDGET_MARGIN * sine_least;
        if sine_need > need.0 {
            need = (
                sine_need,
                SINE_STEP_BUDGET_MARGIN,
                sine,
                wavelength,
                sine_least,
            );
        }
    }
    let (needed, margin, field, length, least) = need;
    if needed <= max_steps as f64 {
        return Ok(());
    }
    let limit = 0.5 * length / speed_m_s;
    let field = if field.is_empty() {
        "road".to_string()
    } else {
        format!("road.{field}")
    };
    Err(Error::message(format!(
        "`{field}`: a feature of the road, {length:.3e} m long, passes in {:.3e} s at \
         `speed_m_s` = {speed_m_s} m/s and needs steps of half that at most: the drive of {} s \
         takes at least {least:.3e} steps, and a solve several times that \
         ({needed:.3e} with a margin of {margin}), more than the run's budget of \
         {max_steps} ({MAX_STEPS_PER_S} per simulated second, at least 1e7); allowed is a \
         longer feature, a lower speed or a shorter drive",
        2.0 * limit,
        positive_value(duration_s),
    )))
}

/// Refuses a feature the drive never reaches ([`vehicle::RoadSpec::feature_starts`]), a drive
/// that leaves the road's data ([`vehicle::RoadSpec::data_span`]: an ISO 8608 road or a
/// measured profile) and a EUSAMA run cut short of its sweep: each would report numbers of
/// another test (a flat road, a flat continuation, a partial sweep) as this one's.
fn check_drive(file: &ScenarioFile, input: &Input, duration_s: f64) -> Result<()> {
    match (input, &file.road, &file.eusama) {
        (Input::Road { speed_m_s, .. }, Some(road), _) => {
            let drive = speed_m_s * duration_s;
            let drive_text = || match file.distance_m {
                Some(d) => format!("`distance_m` = {} m", positive_value(d)),
                None => format!(
                    "`speed_m_s` = {speed_m_s} m/s × `duration_s` = {} s = {} m",
                    positive_value(duration_s),
                    positive_value(drive)
                ),
            };
            // a feature the drive never reaches reports a flat road as the feature's
            if let Some(f) = road
                .feature_starts()
                .into_iter()
                .find(|f| f.start_m >= drive)
            {
                return Err(Error::message(format!(
                    "`road.{}` = {} m lies beyond the drive: {} ends before it (every metric \
                     would be a flat road's); allowed is a position before {} m, or a longer \
                     drive",
                    f.field,
                    positive_value(f.start_m),
                    drive_text(),
                    positive_value(drive)
                )));
            }
            let Some(span) = road.data_span() else {
                return Ok(());
            };
            let field = format!("road.{}", span.field);
            if span.start_m > 0.0 {
                return Err(Error::message(format!(
                    "`{field}` starts at {} m: the drive starts at 0 m, before the road's data \
                     (allowed is a profile from 0 m or before)",
                    span.start_m
                )));
            }
            let drive = speed_m_s * duration_s;
            if drive > span.end_m * (1.0 + 1e-12) {
                let time = match file.distance_m {
                    Some(d) => format!("`distance_m` = {d} m"),
                    None => format!(
                        "`speed_m_s` = {speed_m_s} m/s × `duration_s` = {duration_s} s = {drive} m"
                    ),
                };
                return Err(Error::message(format!(
                    "the drive is longer than the road: {time}, but the road's data end at \
                     `{field}` = {} m (beyond it the road would continue flat); allowed is a \
                     drive of at most {} m ({} s at this speed), or a longer road",
                    span.end_m,
                    span.end_m,
                    span.end_m / speed_m_s
                )));
            }
        }
        (Input::Plate(plate), _, Some(_)) => {
            let sweep = plate.duration();
            if duration_s < sweep * (1.0 - 1e-12) {
                return Err(Error::message(format!(
                    "`duration_s` = {duration_s}: the EUSAMA test needs its whole sweep, \
                     `eusama.duration_s` = {sweep} s (a run cut short rates a partial sweep); \
                     allowed is at least {sweep} s, or leave `duration_s` out"
                )));
            }
        }
        _ => {}
    }
    Ok(())
}

impl Scenario {
    /// Builds and validates the scenario of a typed file (a resolved file from
    /// [`crate::session::check_value`] or [`Scenario::resolved`] builds the same scenario again); relative
    /// paths (damper files) resolve against `dir`, read through `env.files`.
    pub fn from_file(env: &Env, file: ScenarioFile, dir: &Path) -> Result<Scenario> {
        build(env, file, dir)
    }
}

fn build(env: &Env, file: ScenarioFile, dir: &Path) -> Result<Scenario> {
    let mut file = file;
    crate::formats::file_name::check_printable("name", &file.name)?;
    if let DamperSpec::File { path } = &file.damper {
        let full = dir.join(path);
        // the resolved scenario records the damper itself, not where it came from: it runs
        // again, to the last bit, from wherever it is written (next to another `dampers/`)
        file.damper = match damper_file_model(&env.files, &full).map_err(|e| e.at("damper.path"))? {
            Some(spec) => spec,
            None => DamperSpec::TwinTube {
                params: crate::formats::damper_file::resolve(&env.files, Some(&full), &[])
                    .map_err(|e| e.at("damper.path"))?,
            },
        };
    }
    resolve_map(&env.files, &mut file.damper, dir).map_err(|e| e.at("damper"))?;
    let damper = build_damper(env, &file, dir)?;
    check_road_size(&file)?;
    let input = build_input(env, &file)?;
    let duration_s = drive_duration(&file, &input)?;
    let rate = file.sample_rate_hz;
    check_sampling(&file, duration_s, rate)?;
    check_drive(&file, &input, duration_s)?;
    // The step limit is a safety net against a stalled integration, not a length limit: it
    // grows with the simulated time (an ISO 8608 road at 20 m/s takes about 5 000 steps per
    // simulated second, so the fixed default stopped a one-hour drive after ~2 000 s).
    let max_steps = SolverOptions::default()
        .max_steps
        .max((duration_s * MAX_STEPS_PER_S).ceil() as usize);
    let solver = SolverOptions {
        rtol: file.solver.rtol,
        method: file.solver.method,
        max_steps,
        ..SolverOptions::default()
    };
    solver.validate().map_err(|e| e.within("solver"))?;
    check_step_budget(&file, &input, duration_s, max_steps)?;
    // the payload moves the static ride height: the run's vehicle is the laden one, every
    // travel measured from its static position (the resolved file keeps the payload)
    let vehicle = file
        .vehicle
        .at_load(damper.stroke_limit())
        .map_err(|e| e.within("vehicle"))?;
    #[cfg(feature = "rapier")]
    let course = course_run(&file, &input, duration_s, rate)?;
    // the tyre on the course, checked here as the run checks it (`check` and `run` agree)
    #[cfg(feature = "rapier")]
    if let Some(c) = &course {
        ::vehicle::obstacle::check_wheel_on_course(&vehicle, &c.course)
            .map_err(|e| e.within("vehicle"))?;
        ::vehicle::obstacle::check_steps_below_hub(&vehicle, &c.course)
            .map_err(|e| e.within("course"))?;
    }
    Ok(Scenario {
        resolved: file,
        vehicle,
        damper,
        input,
        #[cfg(feature = "rapier")]
        course,
        duration_s,
        solver,
        sample_rate_hz: rate,
    })
}

/// The damper model of `file` (its orifice law validated first), eqs. (2.1)–(2.15) for the
/// twin-tube; a canonical damper file is read through `env.files`.
fn build_damper(env: &Env, file: &ScenarioFile, dir: &Path) -> Result<Box<dyn Damper>> {
    let law = file.solver.orifice_law;
    // the law is the solver's field, checked before the damper that uses it
    law.validate().map_err(|e| e.within("solver.orifice_law"))?;
    damper_of(&env.files, &file.damper, law, dir, "damper")
}

/// The damper model of `spec` with the twin-tube's orifice law `law`; a canonical damper
/// file (relative to `dir`) is read through `files`; errors name the field under `at`
/// (`damper`). A map's table must be in place ([`resolve_map`]).
pub fn damper_of(
    files: &Files,
    spec: &DamperSpec,
    law: damper::OrificeLaw,
    dir: &Path,
    at: &str,
) -> Result<Box<dyn Damper>> {
    Ok(match spec {
        DamperSpec::TwinTube { params } => Box::new(
            TwinTube::new(params.clone(), law).map_err(|e| e.within(&format!("{at}.params")))?,
        ),
        DamperSpec::File { path } => {
            let full = dir.join(path);
            let params = crate::formats::damper_file::resolve(files, Some(&full), &[])
                .map_err(|e| e.at(format!("{at}.path")))?;
            Box::new(TwinTube::new(params, law)?)
        }
        // the model's one coefficient `c` is the file's `c_n_s_m`
        DamperSpec::Linear { c_n_s_m } => {
            Box::new(Linear::new(*c_n_s_m).map_err(|e| damper::InvalidValue {
                field: format!("{at}.c_n_s_m"),
                ..e
            })?)
        }
        DamperSpec::PiecewiseLinear(p) => {
            p.validate().map_err(|e| e.within(at))?;
            Box::new(*p)
        }
        // the table is in the spec by now (`resolve_map`)
        DamperSpec::Map(m) => Box::new(m.build().map_err(|e| e.within(at))?),
    })
}

/// A damper file of any model, as `qcar rig` and `qcar fv` take it: canonical twin-tube
/// names (`path` `None`: the paper's damper) with the `sets` (`NAME=VALUE`) over them, or a
/// file that names its `model` (a map's CSV read relative to the file). Returns the model
/// (the twin-tube with the orifice law `law`) and its spec (what the file resolved to).
pub fn damper_from_file(
    files: &Files,
    path: Option<&Path>,
    sets: &[String],
    law: damper::OrificeLaw,
) -> Result<(Box<dyn Damper>, DamperSpec)> {
    law.validate()?;
    let spec = match path {
        Some(p) => damper_file_model(files, p)?,
        None => None,
    };
    let Some(spec) = spec else {
        let params = crate::formats::damper_file::resolve(files, path, sets)?;
        let model = TwinTube::new(params, law)
            .map_err(|e| Error::message(format!("invalid damper: {e}")))?;
        let params = model.params().clone();
        return Ok((Box::new(model), DamperSpec::TwinTube { params }));
    };
    if let Some(set) = sets.first() {
        return Err(Error::message(format!(
            "--set {set}: `--set` overrides the twin-tube's canonical parameters, but damper \
             file {} is a `{}` damper (edit the file instead)",
            path.map_or(String::new(), |p| p.display().to_string()),
            spec.model_name()
        )));
    }
    let dir = path.and_then(Path::parent).unwrap_or(Path::new("."));
    let model = damper_of(files, &spec, law, dir, "damper").map_err(|e| match path {
        Some(p) => e.in_file("damper file", p),
        None => e,
    })?;
    Ok((model, spec))
}

/// What drives the tyre: the road (or the course's profile) at the forward speed, or the
/// EUSAMA plate; `env.cancel` stops the synthesis of a long ISO 8608 road.
fn build_input(env: &Env, file: &ScenarioFile) -> Result<Input> {
    let road_like = match (&file.road, course_road(file)?) {
        (Some(_), Some(_)) => {
            return Err(Error::message("give either `road` or `course`, not both"));
        }
        (Some(road), None) => Some(
            road.build_cancellable(&env.cancel)
                .map_err(|e| e.within("road"))?
                .ok_or_else(|| Error::interrupted(&env.cancel, "while building the road"))?,
        ),
        (None, course) => course,
    };
    Ok(match (road_like, &file.eusama) {
        (Some(_), Some(_)) => {
            return Err(Error::message(
                "give either `road` or `eusama` (or an obstacle `course`), not both",
            ));
        }
        (None, None) => {
            return Err(Error::message(
                "give a `road` (with `speed_m_s`), an obstacle `course`, or the `eusama` rig",
            ));
        }
        (Some(built), None) => {
            let Some(speed) = file.speed_m_s else {
                return Err(Error::message(
                    "`speed_m_s` is missing: a road needs a forward speed > 0 [m/s]",
                ));
            };
            if !is_positive_quantity(speed) {
                return Err(refused_quantity(
                    "speed_m_s",
                    speed,
                    "a finite forward speed > 0 [m/s]",
                ));
            }
            let (lo, hi) = SPEED_M_S;
            if !(lo..=hi).contains(&speed) {
                return Err(Error::from(damper::InvalidValue::new(
                    "speed_m_s",
                    positive_value(speed),
                    format!(
                        "a forward speed from {lo} to {hi} m/s (0.036 to 432 km/h: a km/h value \
                         typed as m/s is refused near the top; docs/reliability.md)"
                    ),
                )));
            }
            Input::Road {
                road: built.into(),
                speed_m_s: speed,
                start_m: 0.0,
            }
        }
        (None, Some(e)) => {
            if file.speed_m_s.is_some() || file.distance_m.is_some() {
                return Err(Error::message(
                    "the EUSAMA rig stands still: remove `speed_m_s` and `distance_m`",
                ));
            }
            Input::Plate(EusamaPlate::new(e).map_err(|e| e.within("eusama"))?)
        }
    })
}

/// The error of a top-level quantity `field` that is not a positive quantity
/// ([`is_positive_quantity`]): its value as messages show it, what is `allowed` (with the
/// normal-float bound for a subnormal). Built field by field: [`damper::InvalidValue::new`]
/// would rewrite a long value.
fn refused_quantity(field: &str, value: f64, allowed: &str) -> Error {
    damper::InvalidValue {
        field: field.into(),
        value: positive_value(value),
        allowed: positive_allowed(value, allowed.into()),
    }
    .into()
}

/// The simulated time [s]: `duration_s`, or `distance_m` at the road's speed, or the EUSAMA
/// sweep's duration.
fn drive_duration(file: &ScenarioFile, input: &Input) -> Result<f64> {
    let duration_s = match (file.duration_s, file.distance_m, input) {
        (Some(_), Some(_), _) => {
            return Err(Error::message(
                "give either `duration_s` or `distance_m`, not both",
            ));
        }
        (Some(d), None, _) => d,
        (None, Some(s), Input::Road { speed_m_s, .. }) => {
            if !is_positive_quantity(s) {
                return Err(refused_quantity(
                    "distance_m",
                    s,
                    "a finite distance > 0 [m]",
                ));
            }
            s / speed_m_s
        }
        (None, None, Input::Plate(p)) => p.duration(),
        (None, _, _) => return Err(Error::message("`duration_s` or `distance_m` is missing")),
    };
    if !is_positive_quantity(duration_s) {
        return Err(refused_quantity(
            "duration_s",
            duration_s,
            "a finite time > 0 [s]",
        ));
    }
    Ok(duration_s)
}

/// The sample rate [Hz] (the Wk filter's least to [`MAX_SAMPLE_RATE_HZ`]) and the number of
/// samples ([`MIN_SAMPLES`] to [`MAX_SAMPLES`]).
fn check_sampling(file: &ScenarioFile, duration_s: f64, rate: f64) -> Result<()> {
    if !(crate::metrics::wk_filter::MIN_RATE_HZ..=MAX_SAMPLE_RATE_HZ).contains(&rate) {
        return Err(damper::InvalidValue {
            field: "sample_rate_hz".into(),
            value: rate.to_string(),
            allowed: format!(
                ">= {} Hz (the ISO 2631 Wk filter needs it) and <= {MAX_SAMPLE_RATE_HZ} Hz",
                crate::metrics::wk_filter::MIN_RATE_HZ
            ),
        }
        .into());
    }
    if duration_s * rate < MIN_SAMPLES {
        let drive = match file.distance_m {
            Some(d) => format!(
                "`distance_m` = {} m at `speed_m_s` = {} m/s lasts {} s",
                positive_value(d),
                positive_value(file.speed_m_s.unwrap_or(f64::NAN)),
                positive_value(duration_s)
            ),
            None => format!("`duration_s` = {}", positive_value(duration_s)),
        };
        return Err(Error::message(format!(
            "{drive}, which gives {} samples at `sample_rate_hz` = {rate}: allowed is a run of at \
             least {MIN_SAMPLES} samples ({} s at this rate)",
            positive_value(duration_s * rate),
            MIN_SAMPLES / rate
        )));
    }
    if duration_s * rate > MAX_SAMPLES {
        return Err(Error::message(format!(
            "`duration_s` = {} at `sample_rate_hz` = {rate} gives {:e} samples: allowed are at \
             most {MAX_SAMPLES:e} samples (duration_s × sample_rate_hz), a duration of at most \
             {:e} s at this rate",
            positive_value(duration_s),
            duration_s * rate,
            MAX_SAMPLES / rate
        )));
    }
    Ok(())
}

/// The obstacle course and its co-simulation settings, when the scenario drives one.
#[cfg(feature = "rapier")]
fn course_run(
    file: &ScenarioFile,
    input: &Input,
    duration_s: f64,
    rate: f64,
) -> Result<Option<CourseRun>> {
    Ok(match (&file.course, &file.co_simulation, input) {
        (None, Some(_), _) => {
            return Err(Error::message(
                "`co_simulation` is for an obstacle `course` only",
            ));
        }
        (None, None, _) => None,
        (Some(c), co, Input::Road { speed_m_s, .. }) => {
            let co = co.clone().unwrap_or_default();
            // step and substeps come from `co_simulation`; the other settings are top-level
            // fields of the file, named as the settings name them
            vehicle::obstacle::ObstacleSettings::validate_step(co.step_s, co.damper_substeps)
                .map_err(|e| e.within("co_simulation"))?;
            let settings = vehicle::obstacle::ObstacleSettings {
                duration_s,
                step_s: co.step_s,
                damper_substeps: co.damper_substeps,
                sample_rate_hz: rate,
                start_m: 0.0,
                cancel: damper::Cancel::never(),
            };
            settings.validate()?;
            let end = speed_m_s * duration_s;
            if end > c.length_m {
                return Err(Error::message(format!(
                    "`duration_s` = {duration_s}: the hub would leave the course (at \
                     {speed_m_s} m/s it ends at x = {end} m, the course is `course.length_m` = \
                     {} m long); allowed is at most {} s",
                    c.length_m,
                    c.length_m / speed_m_s
                )));
            }
            // an obstacle the hub never reaches would give all-zero metrics rated "not
            // uncomfortable", as a road feature beyond the drive did
            if let Some((i, o)) = c
                .obstacles
                .iter()
                .enumerate()
                .find(|(_, o)| o.position_m() > end)
            {
                return Err(Error::message(format!(
                    "`course.obstacles[{i}].position_m` = {} m lies beyond the drive: at \
                     `speed_m_s` = {speed_m_s} m/s for {} s the hub ends at x = {end} m; \
                     allowed is an obstacle the drive reaches (lengthen the drive or move it)",
                    positive_value(o.position_m()),
                    positive_value(duration_s)
                )));
            }
            Some(CourseRun {
                course: c.clone(),
                settings,
                speed_m_s: *speed_m_s,
            })
        }
        (Some(_), _, Input::Plate(_)) => {
            return Err(Error::message("give either `course` or `eusama`, not both"));
        }
    })
}
