//! The obstacle-impact path: the wheel as a rapier rigid cylinder rolling over kerbs, bumps,
//! potholes, cleats and blocks (feature `rapier`).
//!
//! The ODE path's tyre is a point follower: it reads the road height under the hub, so a
//! kerb is an instantaneous step of the tyre deflection whatever the wheel size. Here the
//! wheel has its real shape — a cylinder of radius `wheel_radius_m` and width
//! `wheel_width_m` — and meets an edge along an arc, first at a point ahead of the hub whose
//! contact normal is tilted backwards, so the edge also pushes the hub backwards.
//!
//! # Coordinates and conventions
//!
//! World frame: X the driving direction, Y up, Z lateral (the wheel's mid-plane is `z = 0`).
//! The hub moves at the constant `speed_m_s` along X (prescribed; rotations and the Z
//! translation are locked), its vertical motion is free. Vertical positions in the
//! [`Sample`]s follow the ODE path ([`crate::quarter_car`]): `z_s`, `z_u` from the static
//! equilibrium on flat ground at height 0, positive up; `wheel_z_m = y_hub − (R − δ_t0)`
//! with `y_hub` the hub height, `R` the wheel radius, `δ_t0` the static tyre deflection; the
//! suspension, stops, motion ratio, damper and preloads are the same formulas, so a car at
//! rest on flat ground is in the same static equilibrium and stays at rest.
//!
//! # Tyre force (ours, not rapier's)
//!
//! Rapier's contacts are near-rigid and depend on the step (docs/ecosystem.md), so rapier
//! never resolves the wheel's contacts: the wheel collider has empty collision and solver
//! groups (rapier computes no contact pair for it, its constraint solver never sees it) and
//! the tyre force comes from parry shape queries (`parry::query::contact`) of the wheel
//! against each road collider whose bounding box it overlaps. For collider `i` the query
//! gives the deepest penetration `δ_i` (the minimum translation that separates the wheel
//! from that collider; for a compound collider the deepest of its parts) and the unit normal
//! `n_i` pointing from the road into the wheel. Its radial force is
//!
//! `f_i = max(0, k_t δ_i + c_t δ̇_i)`, `δ̇_i = −v_hub · n_i`, acting on the wheel along `n_i`,
//!
//! and the tyre force is the sum over colliders, `F = Σ f_i n_i` (X: longitudinal, Y:
//! vertical; the Z part is carried by the locked lateral translation and not reported). On
//! flat ground one collider is touched, `n = +Y`, `δ = δ_t0 − z_u` and `F_y = k_t δ`: exactly
//! the ODE path's tyre (static load at static deflection). How the road is split into
//! colliders decides which contacts add:
//!
//! - every stretch of ground between sharp edges (kerb faces, pothole edges) is **one**
//!   collider, a compound of convex prisms, and the bumps on it are parts of that compound:
//!   a bump's surface continues the ground's, and adding two contacts on one continuous
//!   surface would count the same tyre deflection twice;
//! - kerb faces, pothole edges, cleats and blocks are edges of **separate** colliders: a
//!   wheel touching the ground and an edge is loaded at two places on its circumference, and
//!   those two forces add (at a kerb, the lower ground and the kerb corner).
//!
//! **Contact query.** The query shape is the cylinder's mid-plane section: a ball of radius
//! `R` centred on the hub. Every road collider is a prism extruded along Z through the
//! wheel's mid-plane `z = 0` (the ground, kerbs and bumps across the road width, a block
//! centred on the mid-plane), so the road point nearest the hub lies in that plane, and the
//! ball's penetration and normal are the cylinder's radial ones (a test compares the two
//! queries over every obstacle kind: depths within 1e-9 m, normals within the 5e-5 rad to
//! which the cylinder's EPA converges at an edge, while the ball's normal at a kerb corner
//! is exact to 1e-12 rad). Parry computes a ball's
//! contact by projecting its centre onto the shape — closed-form for a cuboid, GJK without
//! EPA for a convex prism — where the cylinder needs GJK and then EPA, which allocates: on
//! `scenarios/kerb_strike.json` the ball takes half the instructions of the whole run
//! (`valgrind --tool=callgrind`). The cylinder stays the wheel body's collider.
//!
//! Known limit of this lumped radial-spring tyre: an edge contact and a ground contact inside
//! the same contact patch also add, so a pothole shorter than the patch
//! (`≈ 2 √(2 R δ_t0)`, ≈ 0.2 m for the presets) or a cleat lower than the tyre deflection is
//! seen slightly too stiff; a block narrower than the tyre is pressed by the full tyre
//! stiffness.
//!
//! # Time stepping (co-simulation)
//!
//! A fixed physics step `Δt ≤ 1 ms`. At `t_n`, from the state at `t_n`:
//! 1. tyre force from the shape queries at the wheel pose;
//! 2. the damper's internal states are integrated over `[t_n, t_n + Δt]` with the stroke
//!    velocity `v = MR (ż_s − ż_u)` held and the stroke moving with it, `x(τ) = x_n + v τ`,
//!    by `damper_substeps` backward-Euler substeps, each solved by Newton's method with the
//!    analytic `∂ṡ/∂s`; the damper force `F_d(x_n + v Δt, v, s_{n+1})` is then held over the
//!    step (docs/ecosystem.md: 1 ms with 4 substeps was accurate, 2 ms failed);
//! 3. the wheel is a rapier dynamic body under the vertical force `F_y − m_u g − F_susp`,
//!    taken as `(F_y − W) − F_susp,dyn` (the static loads cancel exactly, as in the ODE path);
//!    its pose and velocity advance by semi-implicit Euler, `v += a Δt; y += v Δt` (and
//!    `x += V Δt` at the prescribed speed), which is what rapier's step does for this body
//!    (no contact pair, no joint, no gravity, one solver iteration): we set them on the body
//!    directly rather than run the whole physics pipeline for one free body, which cost a
//!    quarter of the step (the results agree to round-off, ~1e-16);
//! 4. the sprung mass is integrated by us alongside, with the same semi-implicit Euler: it
//!    has no geometry and touches nothing, so a rapier body (and a prismatic joint solved
//!    iteratively) would add nothing but joint compliance.
//!
//! The scheme is first order in `Δt`; the measured accuracy is in the tests
//! (`tests/obstacle.rs`) and in `docs/vehicle.md`: on a 2 cm × 4 m cosine bump at 10 m/s the
//! 1 ms step puts the peak body acceleration 0.45 % and the peak tyre force 0.05 % from the
//! converged values (linear damper; twin-tube 0.34 % and 0.02 %).

use damper::ode::{DamperStepper, HeldStroke, SolverStats};
use damper::{Cancel, Damper, InvalidValue, SimError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::params::QuarterCarParams;
pub use crate::road::course::{Course, MAX_OBSTACLES, ObstacleSpec};
use crate::sample::{Mechanics, RunEnd, RunInfo, Sample, SampleSink, SimPath};
use crate::suspension;
use world::World;

// The course's road as rapier colliders (how it is split: "Tyre force" above).
mod colliders;
// The rapier world of the wheel and the road, and the tyre's contact query.
mod world;

/// Largest physics step [s] (validated): 2 ms was measured to fail (docs/ecosystem.md).
pub const MAX_STEP_S: f64 = 1.0e-3;

/// Smallest physics step [s] (validated): 10 µs, a hundredth of the default. A step of 1e-9 s
/// made a kerb strike of a few seconds a half-hour run.
pub const MIN_STEP_S: f64 = 1.0e-5;

/// The most work an obstacle run may take, in physics steps times the damper's substeps:
/// 4e8, a hundred million physics steps at the default 4 substeps (some four minutes at the
/// 2.5 µs a step of the kerb strike; an hour's drive at the default 1 ms step is 3.6e6).
/// Checked before the run, from its duration and step.
pub const MAX_WORK_SUBSTEPS: f64 = 4.0e8;

/// Default physics step [s] of an obstacle run ([`ObstacleSettings::step_s`]): the largest
/// allowed, [`MAX_STEP_S`] (1 ms), the fastest that was measured to work.
pub const DEFAULT_STEP_S: f64 = MAX_STEP_S;

/// Default number of backward-Euler substeps of the damper's states per physics step
/// ([`ObstacleSettings::damper_substeps`]) [–]: 4.
pub const DEFAULT_DAMPER_SUBSTEPS: u32 = 4;

/// Step, sampling and duration of an obstacle run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSettings {
    /// Simulated time [s] (> 0).
    pub duration_s: f64,
    /// Physics step Δt [s] (default 1e-3, [`DEFAULT_STEP_S`]; 0 < Δt ≤ 1e-3, [`MAX_STEP_S`]).
    #[serde(default = "default_step")]
    pub step_s: f64,
    /// Backward-Euler substeps of the damper's states per physics step (default 4,
    /// [`DEFAULT_DAMPER_SUBSTEPS`]; 1–1000).
    #[serde(default = "default_substeps")]
    pub damper_substeps: u32,
    /// Output sample rate [Hz] (default 1000, [`crate::DEFAULT_SAMPLE_RATE_HZ`]). Its period must be a whole number of physics
    /// steps: `1 / (sample_rate_hz · step_s)` an integer ≥ 1 (samples are taken at step
    /// boundaries, never interpolated).
    #[serde(default = "default_rate")]
    pub sample_rate_hz: f64,
    /// Hub X at t = 0 [m] (default 0).
    #[serde(default)]
    pub start_m: f64,
    /// Polled after every physics step: once raised, the run stops with
    /// [`SimError::Cancelled`] (not part of the file format; default [`Cancel::never`]).
    #[serde(skip)]
    pub cancel: Cancel,
}

fn default_step() -> f64 {
    DEFAULT_STEP_S
}
fn default_substeps() -> u32 {
    DEFAULT_DAMPER_SUBSTEPS
}
fn default_rate() -> f64 {
    crate::DEFAULT_SAMPLE_RATE_HZ
}

impl ObstacleSettings {
    /// Defaults for everything but the duration [s].
    pub fn new(duration_s: f64) -> Self {
        Self {
            duration_s,
            step_s: default_step(),
            damper_substeps: default_substeps(),
            sample_rate_hz: default_rate(),
            start_m: 0.0,
            cancel: Cancel::never(),
        }
    }

    /// Physics steps per output sample.
    fn steps_per_sample(&self) -> Result<u64, InvalidValue> {
        let k = 1.0 / (self.sample_rate_hz * self.step_s);
        let kr = k.round();
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0)
            || kr < 1.0
            || (k - kr).abs() > 1e-6 * kr
        {
            return Err(InvalidValue::new(
                "sample_rate_hz",
                self.sample_rate_hz,
                format!(
                    "a rate whose period is a whole number k >= 1 of physics steps, \
                     1 / (k · step_s): {} Hz, {} Hz, {} Hz, … at step_s = {} s",
                    1.0 / self.step_s,
                    0.5 / self.step_s,
                    0.1 / self.step_s,
                    self.step_s
                ),
            ));
        }
        Ok(kr as u64)
    }

    /// Checks every setting; returns the number of physics steps per output sample.
    pub fn validate(&self) -> Result<u64, InvalidValue> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(InvalidValue::new(
                "duration_s",
                self.duration_s,
                "a finite time > 0 [s]",
            ));
        }
        Self::validate_step(self.step_s, self.damper_substeps)?;
        let work = self.duration_s / self.step_s * f64::from(self.damper_substeps);
        if work > MAX_WORK_SUBSTEPS {
            return Err(InvalidValue::new(
                "duration_s",
                self.duration_s,
                format!(
                    "a run of at most {MAX_WORK_SUBSTEPS:e} physics steps × damper substeps \
                     (here {:.3e} steps of {} s × {} substeps = {work:.3e}): a shorter \
                     drive, a longer step_s or fewer damper_substeps",
                    self.duration_s / self.step_s,
                    self.step_s,
                    self.damper_substeps
                ),
            ));
        }
        if !self.start_m.is_finite() {
            return Err(InvalidValue::new("start_m", self.start_m, "a finite X [m]"));
        }
        self.steps_per_sample()
    }

    /// Checks the co-simulation's own settings, the physics step `step_s` and the damper's
    /// `damper_substeps` (part of [`validate`](Self::validate); a caller that reads them from a
    /// section of its own checks them here first, to name that section).
    pub fn validate_step(step_s: f64, damper_substeps: u32) -> Result<(), InvalidValue> {
        if !(step_s.is_finite() && (MIN_STEP_S..=MAX_STEP_S).contains(&step_s)) {
            return Err(InvalidValue::new(
                "step_s",
                step_s,
                format!(
                    "a physics step {MIN_STEP_S:e} <= step_s <= {MAX_STEP_S} s (1 ms: a 2 ms \
                     co-simulation step was measured to fail; 10 µs, a hundredth of it, is \
                     as fine as a kerb strike needs)"
                ),
            ));
        }
        if !(1..=1000).contains(&damper_substeps) {
            return Err(InvalidValue::new(
                "damper_substeps",
                damper_substeps,
                "an integer from 1 to 1000",
            ));
        }
        Ok(())
    }
}

/// Summary of an obstacle run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObstacleStats {
    /// Physics steps taken.
    pub steps: u64,
    /// Samples handed to the sink.
    pub samples: u64,
    /// Newton iterations of the damper's substeps, in total.
    pub newton_iterations: u64,
    /// Most road colliders in contact with the wheel at once.
    pub max_contacts: usize,
    /// Largest vertical tyre force [N].
    pub peak_tyre_force_n: f64,
    /// Most negative longitudinal hub force [N] (≤ 0: the largest force opposing motion).
    pub min_hub_fx_n: f64,
}

impl ObstacleStats {
    /// The counts as the ODE path reports them: the physics steps, and the Newton
    /// iterations in place of right-hand-side evaluations.
    fn solver_stats(&self) -> SolverStats {
        SolverStats {
            steps: self.steps,
            rhs_evals: self.newton_iterations,
            ..SolverStats::default()
        }
    }
}

/// Failures of the obstacle path.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObstacleError {
    /// A parameter, course or setting is invalid (names the field and what is allowed).
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
    /// The simulation failed (stroke exceeded, damper Newton failure, sink error, …).
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Most internal damper states the obstacle path's Newton iteration takes: its arrays are
/// sized at compile time, like the native Rosenbrock methods' (the twin-tube has 3). The
/// damper's states over one physics step are `m` backward-Euler substeps, each by Newton's
/// method, of `damper::ode::DamperStepper` (with its `MAX_NEWTON` and `NEWTON_TOL`).
pub use damper::ode::backward_euler::MAX_DAMPER_STATES;

/// The tyre must fit on the course: a wheel wider than the road (a 10 m tyre on a 2 m road)
/// is refused naming `wheel_width_m`, with the course's `width_m`; `check` runs this too.
pub fn check_wheel_on_course(p: &QuarterCarParams, course: &Course) -> Result<(), InvalidValue> {
    if p.wheel_width_m > course.width_m {
        return Err(InvalidValue::new(
            "wheel_width_m",
            damper::error::positive_value(p.wheel_width_m),
            format!(
                "a tyre no wider than the road: at most the course's `width_m` = {} m",
                damper::error::positive_value(course.width_m)
            ),
        ));
    }
    Ok(())
}

/// Every sharp step up the wheel meets — a kerb up, a cleat, a block, a pothole's far edge
/// (for a pothole shorter than the wheel's diameter, the wheel's sag into it) — must be lower
/// than the laden car's static hub height `R − δ_t0`: the hub moves at the
/// prescribed speed, and an edge at or above it cannot lift the wheel (its contact normal
/// points level or down), so the wheel ran into the face (a 1.5 m kerb reported a tyre load
/// of −70 × static). Refused naming the obstacle's field; `check` runs this too.
pub fn check_steps_below_hub(p: &QuarterCarParams, course: &Course) -> Result<(), InvalidValue> {
    let deflection = p.static_tyre_deflection();
    let hub = p.wheel_radius_m - deflection;
    for (i, o) in course.obstacles.iter().enumerate() {
        // the field, its value, and the step up the wheel meets [m]
        let (field, value, step) = match *o {
            ObstacleSpec::KerbUp { height_m, .. }
            | ObstacleSpec::Cleat { height_m, .. }
            | ObstacleSpec::Block { height_m, .. } => ("height_m", height_m, height_m),
            // a pothole shorter than the wheel is bridged: the wheel sinks only its sag
            // R − √(R² − (L/2)²) into it, and that is the step it climbs out of
            ObstacleSpec::Pothole {
                depth_m, length_m, ..
            } => {
                let r = p.wheel_radius_m;
                let half = 0.5 * length_m;
                let sag = if half < r {
                    r - (r * r - half * half).sqrt()
                } else {
                    f64::INFINITY
                };
                ("depth_m", depth_m, depth_m.min(sag))
            }
            _ => continue,
        };
        if step >= hub {
            return Err(InvalidValue::new(
                format!("obstacles[{i}].{field}"),
                value,
                format!(
                    "a step below the wheel's static hub height, {hub:.4} m (`wheel_radius_m` \
                     {} m less the static tyre deflection {deflection:.4} m): the hub moves at \
                     the prescribed speed, and an edge at or above it cannot lift the wheel",
                    p.wheel_radius_m
                ),
            ));
        }
    }
    Ok(())
}

/// The checks of an obstacle run before it starts, in this order: the course, the settings,
/// the speed, the wheel on the course and the hub on it for the whole run (`p` the laden
/// quarter car). Returns the physics steps per sample.
fn check_run(
    p: &QuarterCarParams,
    course: &Course,
    speed_m_s: f64,
    settings: &ObstacleSettings,
) -> Result<u64, InvalidValue> {
    course.validate()?;
    let steps_per_sample = settings.validate()?;
    if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
        return Err(InvalidValue::new(
            "speed_m_s",
            speed_m_s,
            "a finite forward speed > 0 [m/s]",
        ));
    }
    check_wheel_on_course(p, course)?;
    check_steps_below_hub(p, course).map_err(|e| e.within("course"))?;
    // the ground extends 2 m beyond both ends of the course, more than any wheel radius
    let x_end = settings.start_m + speed_m_s * settings.duration_s;
    if settings.start_m < 0.0 || x_end > course.length_m {
        return Err(InvalidValue::new(
            "duration_s",
            settings.duration_s,
            format!(
                "a run that keeps the hub on the course, 0 <= start_m and start_m + \
                 speed_m_s · duration_s <= length_m = {} m (start_m = {} m, speed_m_s = \
                 {speed_m_s} m/s)",
                course.length_m, settings.start_m
            ),
        ));
    }
    Ok(steps_per_sample)
}

/// Simulates the quarter car driving over `course` at `speed_m_s` [m/s] with the wheel as a
/// rapier cylinder (module doc), from static equilibrium at `settings.start_m`, and hands
/// every sample to `sink` with the longitudinal hub force `hub_fx_n` [N]: the road's
/// longitudinal force on the wheel, carried by the hub, positive forward (negative, opposing
/// motion, while climbing a kerb face). One `Sample` is reused: memory does not grow with
/// the duration.
///
/// Sample fields as in the ODE path, with: `t` a step boundary `t_n`; `distance_m` the hub
/// X; `road_height_m` the undisturbed profile under the hub ([`Course::profile`] at the hub
/// X, mid-plane); positions and velocities at `t_n`; forces and accelerations those applied
/// over `[t_n, t_n + Δt]` (the damper force from the states at `t_n + Δt`, see the module
/// doc), the damper states at `t_n`; `tyre_force_n` the vertical component of the tyre
/// force; `contact` whether any collider pushes the wheel.
///
/// Errors: invalid parameters, course or settings ([`ObstacleError::Invalid`], naming the
/// field); the damper's stroke limit exceeded ([`SimError::StrokeExceeded`] with time and
/// stroke), a Newton failure of the damper substeps, or a sink error
/// ([`ObstacleError::Sim`]).
///
/// The sink is taken behind `dyn`, so the co-simulation loop is compiled once, here, and not
/// again for every caller's sink type. The vehicle must fit the course
/// ([`check_wheel_on_course`]).
pub fn simulate_obstacles(
    params: &QuarterCarParams,
    damper: &dyn Damper,
    course: &Course,
    speed_m_s: f64,
    settings: &ObstacleSettings,
    sink: &mut dyn SampleSink,
) -> Result<ObstacleStats, ObstacleError> {
    // the payload moves the static ride height (travel from the laden static position)
    let laden = params.at_load(damper.stroke_limit())?;
    let p = &laden;
    let steps_per_sample = check_run(p, course, speed_m_s, settings)?;
    let radius = p.wheel_radius_m;

    let dt = settings.step_s;
    let n_steps = (settings.duration_s / dt - 1e-9).ceil() as u64;
    let static_load = p.static_wheel_load();
    let static_deflection = p.static_tyre_deflection();
    let (kt, ct) = (p.tyre_stiffness_n_m, p.tyre_damping_n_s_m);

    let x0 = settings.start_m;
    let ground0 = course.profile(x0).0;
    // static equilibrium: the hub R − δ_t0 above the ground, both masses at z = ground
    let hub_offset = radius - static_deflection;
    let mut world = World::new(course, p, x0, ground0 + hub_offset, speed_m_s, dt);

    // --- our states: the sprung mass and the damper
    let mut zs = ground0;
    let mut vs = 0.0;
    let mut s = vec![0.0; damper.n_states()];
    damper.rest_state(&mut s);
    let mut s_next = s.clone();
    let mut stepper = DamperStepper::new(damper, crate::quarter_car::N_MECH)?;
    let limit = damper.stroke_limit();
    let mut sample = Sample::default();
    let mut stats = ObstacleStats::default();

    sink.begin(&RunInfo {
        path: SimPath::Obstacle,
        params: p,
        damper,
        sample_rate_hz: settings.sample_rate_hz,
        duration_s: settings.duration_s,
    })
    .map_err(SimError::Sink)?;
    // the flows and valve openings at each sample only for a sink that reads them (asked
    // after `begin`, as on the ODE path)
    let wants_diagnostics = sink.wants_diagnostics();
    let mut t_reached = 0.0;
    let mut run = || -> Result<(), ObstacleError> {
        for n in 0..=n_steps {
            let t = n as f64 * dt;
            let body = &world.bodies[world.wheel];
            let hub = body.translation();
            let zu = hub.y - hub_offset;
            let vu = body.linvel().y;
            // suspension (crate::suspension): travel d = z_s − z_u, stroke x = x_0 + MR d
            let travel = zs - zu;
            let stroke = suspension::stroke(p, travel);
            let stroke_velocity = suspension::stroke_velocity(p, vs - vu);
            if stroke.is_nan() || stroke.abs() >= limit {
                if !stroke.is_finite() {
                    return Err(SimError::NonFinite { time: t, index: 0 }.into());
                }
                return Err(SimError::StrokeExceeded {
                    time: t,
                    x: stroke,
                    limit,
                }
                .into());
            }
            let tyre = world.tyre_force(kt, ct);
            s_next.copy_from_slice(&s);
            let held = HeldStroke {
                t,
                x: stroke,
                v: stroke_velocity,
                dt,
                substeps: settings.damper_substeps,
            };
            stats.newton_iterations += stepper.step(damper, &held, &mut s_next)?;
            let f_damper = damper.force(stroke + stroke_velocity * dt, stroke_velocity, &s_next);
            let forces = suspension::forces(p, travel, f_damper);
            let (a_s, a_u) = suspension::accelerations(p, forces.dynamic, tyre.fy - static_load);
            stats.max_contacts = stats.max_contacts.max(tyre.contacts);
            stats.peak_tyre_force_n = stats.peak_tyre_force_n.max(tyre.fy);
            stats.min_hub_fx_n = stats.min_hub_fx_n.min(tyre.fx);

            if n % steps_per_sample == 0 {
                let mechanics = Mechanics {
                    t,
                    distance_m: hub.x,
                    road_height_m: course.profile(hub.x).0,
                    body: [zs, vs, a_s],
                    wheel: [zu, vu, a_u],
                    travel_m: travel,
                    stroke_m: stroke,
                    stroke_velocity_m_s: stroke_velocity,
                    damper_force_n: f_damper,
                    suspension: forces,
                    tyre_force_n: tyre.fy,
                    tyre_force_x_n: tyre.fx,
                    contact: tyre.contacts > 0,
                };
                sample.fill(&mechanics, damper, &s, wants_diagnostics);
                sink.push(&sample).map_err(SimError::Sink)?;
                stats.samples += 1;
                t_reached = t;
            }
            if n == n_steps {
                break;
            }

            // --- advance: the body by us, the wheel by rapier, both semi-implicit Euler
            vs += a_s * dt;
            zs += vs * dt;
            s.copy_from_slice(&s_next);
            world.advance_wheel(a_u, speed_m_s, dt);
            stats.steps += 1;
            if settings.cancel.is_cancelled() {
                return Err(SimError::Cancelled {
                    time: t + dt,
                    stats: stats.solver_stats(),
                }
                .into());
            }
        }
        Ok(())
    };
    let result = run();
    let end = RunEnd {
        samples: stats.samples,
        t_reached_s: t_reached,
        completed: result.is_ok(),
        stats: stats.solver_stats(),
    };
    let finished = sink.finish(&end).map_err(SimError::Sink);
    result?;
    finished?;
    Ok(stats)
}
