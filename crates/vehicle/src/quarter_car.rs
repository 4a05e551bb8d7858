//! The quarter car as one ODE system: sprung and unsprung mass, the suspension (spring, bump
//! and rebound stops, any [`Damper`] through the motion ratio), a unilateral tyre, and the
//! damper's internal states, integrated together by the stiff integrator.
//!
//! Conventions (see `docs/vehicle.md`): vertical positions `z_s`, `z_u` [m] are measured
//! from the static equilibrium on a flat road, positive up; suspension travel
//! `d = z_s − z_u` is positive in extension (rebound); the damper stroke is
//! `x = x_static + MR · d`. Equations of motion, with the suspension force on the body
//! `F_susp = m_s g − k_s d + F_bump(−d) − F_rebound(d) − MR · F_damper`:
//!
//! - `m_s z̈_s = F_susp − m_s g`
//! - `m_u z̈_u = F_tyre − F_susp − m_u g`
//! - `F_tyre = max(0, k_t (z_r − z_u + δ_t0) + c_t (ż_r − ż_u))` while `z_r − z_u + δ_t0 > 0`,
//!   else 0 (`δ_t0` the static tyre deflection): the tyre never pulls.

use std::cell::RefCell;

use damper::ode::{Ivp, OdeSystem, SolverOptions, SolverStats, solve};
use damper::{Damper, DamperJacobian, InvalidValue, SimError};

use crate::input::{Ground, Input};
use crate::params::QuarterCarParams;
use crate::sample::{RunEnd, RunInfo, Sample, SampleSink, SimPath};
use crate::suspension;

/// Index of the body position in the state vector.
const ZS: usize = 0;
/// Index of the body velocity.
const VS: usize = 1;
/// Index of the wheel position.
const ZU: usize = 2;
/// Index of the wheel velocity.
const VU: usize = 3;
/// Number of mechanical states; the damper's states follow.
pub const N_MECH: usize = 4;

/// Forces of the quarter car at one state.
#[derive(Debug, Clone, Copy)]
struct Forces {
    ground: Ground,
    travel: f64,
    stroke: f64,
    stroke_velocity: f64,
    damper: f64,
    suspension: suspension::SuspensionForces,
    tyre: f64,
    /// Tyre force minus the static wheel load [N].
    tyre_dyn: f64,
    contact: bool,
}

/// The quarter car with its damper and input, as an [`OdeSystem`].
pub struct QuarterCar<'a> {
    p: QuarterCarParams,
    damper: &'a dyn Damper,
    input: &'a Input,
    static_tyre_deflection: f64,
    /// Static wheel load [N].
    static_load: f64,
    scratch: RefCell<DamperJacobian>,
}

impl<'a> QuarterCar<'a> {
    /// Validates the parameters against the damper (stops inside its stroke), takes the
    /// payload into the static ride height ([`QuarterCarParams::at_load`]: every travel is
    /// measured from the laden static position) and builds the system.
    pub fn new(
        params: QuarterCarParams,
        damper: &'a dyn Damper,
        input: &'a Input,
    ) -> Result<Self, InvalidValue> {
        let params = params.at_load(damper.stroke_limit())?;
        input.validate()?;
        let static_tyre_deflection = params.static_tyre_deflection();
        let static_load = params.static_wheel_load();
        Ok(Self {
            p: params,
            damper,
            input,
            static_tyre_deflection,
            static_load,
            scratch: RefCell::new(DamperJacobian::zeros(damper.n_states())),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &QuarterCarParams {
        &self.p
    }

    /// The step limit [s] [`simulate`] integrates with: the smaller of `user` (the solver
    /// option `max_step`) and [`Input::max_step_s`], half the passing time of the shortest
    /// feature of the excitation (the ISO 8608 class C road of `scenarios/iso_c_20ms.json`,
    /// shortest wavelength 0.35 m at 20 m/s: 8.8 ms). Not the output interval: samples come
    /// from the integrator's error-controlled dense output, so the step count does not grow
    /// with the sample rate. Exposed so that a benchmark peer can use the same limit.
    pub fn max_step(&self, user: Option<f64>) -> Option<f64> {
        self.input.step_limit(user)
    }

    /// The state at rest on the ground at t = 0: both masses at the ground height (static
    /// equilibrium shifted by it), at rest, the damper at its rest state.
    pub fn initial_state(&self) -> Vec<f64> {
        let g = self.input.at(0.0);
        let mut y = vec![0.0; N_MECH + self.damper.n_states()];
        y[ZS] = g.height;
        y[ZU] = g.height;
        self.damper.rest_state(&mut y[N_MECH..]);
        y
    }

    /// Typical magnitude of each state (absolute tolerance = rtol × this).
    pub fn state_scales(&self) -> Vec<f64> {
        let mut s = vec![1e-2, 1e-1, 1e-2, 1e-1];
        s.extend(self.damper.state_scales());
        s
    }

    /// Every force at `(t, y)`. The dynamic parts (deviations from the static loads) are
    /// computed directly, not as differences of large numbers, so that rest is exactly rest.
    #[inline]
    fn forces(&self, t: f64, y: &[f64]) -> Forces {
        let p = &self.p;
        let ground = self.input.at(t);
        let travel = y[ZS] - y[ZU];
        let stroke = suspension::stroke(p, travel);
        let stroke_velocity = suspension::stroke_velocity(p, y[VS] - y[VU]);
        let damper = self.damper.force(stroke, stroke_velocity, &y[N_MECH..]);
        let suspension = suspension::forces(p, travel, damper);
        // tyre: deflection from static, force = static load + dynamic part, never pulling
        let tyre_dd = ground.height - y[ZU];
        let tyre_dyn_contact =
            p.tyre_stiffness_n_m * tyre_dd + p.tyre_damping_n_s_m * (ground.velocity - y[VU]);
        let contact = self.static_tyre_deflection + tyre_dd > 0.0
            && self.static_load + tyre_dyn_contact > 0.0;
        let tyre_dyn = if contact {
            tyre_dyn_contact
        } else {
            -self.static_load
        };
        Forces {
            ground,
            travel,
            stroke,
            stroke_velocity,
            damper,
            suspension,
            tyre: self.static_load + tyre_dyn,
            tyre_dyn,
            contact,
        }
    }

    /// The Jacobian `∂f/∂y` (row-major) at the forces `f` of state `y`.
    fn fill_jacobian(&self, f: &Forces, y: &[f64], jac: &mut [f64]) {
        let mut dj = self.scratch.borrow_mut();
        self.damper
            .jacobian(f.stroke, f.stroke_velocity, &y[N_MECH..], &mut dj);
        self.jacobian_from(f, &dj, jac);
    }

    /// `∂f/∂t` (row-major into `dfdt`) at the forces `f` at time `t`: only from the ground
    /// under the tyre, see [`OdeSystem::jacobian_and_time_derivative`].
    fn time_derivative(&self, f: &Forces, t: f64, dfdt: &mut [f64]) {
        dfdt.fill(0.0);
        if f.contact {
            let p = &self.p;
            dfdt[VU] = (p.tyre_stiffness_n_m * f.ground.velocity
                + p.tyre_damping_n_s_m * self.input.acceleration(t))
                / p.unsprung_mass_kg;
        }
    }

    /// The mechanical derivatives `ż_s, v̇_s, ż_u, v̇_u` at the forces `f` of state `y`.
    fn mechanics(&self, f: &Forces, y: &[f64], dy: &mut [f64]) {
        dy[ZS] = y[VS];
        let (a_s, a_u) = suspension::accelerations(&self.p, f.suspension.dynamic, f.tyre_dyn);
        dy[VS] = a_s;
        dy[ZU] = y[VU];
        dy[VU] = a_u;
    }

    /// The Jacobian at the forces `f` from the damper's Jacobian `dj` there.
    fn jacobian_from(&self, f: &Forces, dj: &DamperJacobian, jac: &mut [f64]) {
        let n = self.dim();
        let nd = n - N_MECH;
        let p = &self.p;
        let mr = p.motion_ratio;
        jac.fill(0.0);
        let at = |r: usize, c: usize| r * n + c;

        // suspension force: ∂/∂travel and ∂/∂(relative velocity)
        let dsusp_dtravel = suspension::stiffness(p, f.travel) - mr * mr * dj.df_dx;
        let dsusp_drelv = -mr * mr * dj.df_dv;
        // tyre force: active only in contact
        let (dtyre_dzu, dtyre_dvu) = if f.contact {
            (-p.tyre_stiffness_n_m, -p.tyre_damping_n_s_m)
        } else {
            (0.0, 0.0)
        };
        let (ms, mu) = (p.sprung_mass_kg, p.unsprung_mass_kg);
        jac[at(ZS, VS)] = 1.0;
        jac[at(ZU, VU)] = 1.0;
        jac[at(VS, ZS)] = dsusp_dtravel / ms;
        jac[at(VS, ZU)] = -dsusp_dtravel / ms;
        jac[at(VS, VS)] = dsusp_drelv / ms;
        jac[at(VS, VU)] = -dsusp_drelv / ms;
        jac[at(VU, ZS)] = -dsusp_dtravel / mu;
        jac[at(VU, ZU)] = (dtyre_dzu + dsusp_dtravel) / mu;
        jac[at(VU, VS)] = -dsusp_drelv / mu;
        jac[at(VU, VU)] = (dtyre_dvu + dsusp_drelv) / mu;
        for j in 0..nd {
            let dsusp_ds = -mr * dj.df_ds[j];
            jac[at(VS, N_MECH + j)] = dsusp_ds / ms;
            jac[at(VU, N_MECH + j)] = -dsusp_ds / mu;
        }
        for i in 0..nd {
            let r = N_MECH + i;
            jac[at(r, ZS)] = mr * dj.ds_dx[i];
            jac[at(r, ZU)] = -mr * dj.ds_dx[i];
            jac[at(r, VS)] = mr * dj.ds_dv[i];
            jac[at(r, VU)] = -mr * dj.ds_dv[i];
            for j in 0..nd {
                jac[at(r, N_MECH + j)] = dj.ds_ds[i * nd + j];
            }
        }
    }

    /// Fills `sample` at `(t, y)`, the damper's diagnostics included.
    pub fn sample(&self, t: f64, y: &[f64], sample: &mut Sample) {
        self.fill_sample(t, y, sample, true);
    }

    /// Fills `sample` at `(t, y)`; `damper_diagnostics` only if `diagnostics` (else it is
    /// left empty).
    fn fill_sample(&self, t: f64, y: &[f64], sample: &mut Sample, diagnostics: bool) {
        let f = self.forces(t, y);
        let (a_s, a_u) = suspension::accelerations(&self.p, f.suspension.dynamic, f.tyre_dyn);
        sample.fill(
            &crate::sample::Mechanics {
                t,
                distance_m: f.ground.distance,
                road_height_m: f.ground.height,
                body: [y[ZS], y[VS], a_s],
                wheel: [y[ZU], y[VU], a_u],
                travel_m: f.travel,
                stroke_m: f.stroke,
                stroke_velocity_m_s: f.stroke_velocity,
                damper_force_n: f.damper,
                suspension: f.suspension,
                tyre_force_n: f.tyre,
                tyre_force_x_n: 0.0,
                contact: f.contact,
            },
            self.damper,
            &y[N_MECH..],
            diagnostics,
        );
    }
}

impl OdeSystem for QuarterCar<'_> {
    fn dim(&self) -> usize {
        N_MECH + self.damper.n_states()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let f = self.forces(t, y);
        self.mechanics(&f, y, dy);
        self.damper
            .derivatives(f.stroke, f.stroke_velocity, &y[N_MECH..], &mut dy[N_MECH..]);
    }

    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        let f = self.forces(t, y);
        self.fill_jacobian(&f, y, jac);
    }

    /// The Jacobian and the explicit time derivative `∂f/∂t`, which comes only from the
    /// ground under the tyre: in contact `∂(dv_u/dt)/∂t = (k_t ż_r + c_t z̈_r) / m_u`
    /// (the tyre force of `QuarterCar::forces` differentiated at fixed state), zero in
    /// the air. One road evaluation instead of the integrator's forward-difference
    /// right-hand side.
    fn jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        let f = self.forces(t, y);
        self.fill_jacobian(&f, y, jac);
        self.time_derivative(&f, t, dfdt);
        true
    }

    /// The forces once, and the damper's flows once for its derivatives and Jacobian
    /// ([`Damper::derivatives_and_jacobian`]): bit for bit the two calls.
    fn rhs_jacobian_and_time_derivative(
        &self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut [f64],
        dfdt: &mut [f64],
    ) -> bool {
        let f = self.forces(t, y);
        self.mechanics(&f, y, dy);
        let mut dj = self.scratch.borrow_mut();
        self.damper.derivatives_and_jacobian(
            f.stroke,
            f.stroke_velocity,
            &y[N_MECH..],
            &mut dy[N_MECH..],
            &mut dj,
        );
        self.jacobian_from(&f, &dj, jac);
        self.time_derivative(&f, t, dfdt);
        true
    }
    /// The damper's, then four of the car: the tyre's two contact conditions and the two
    /// stops.
    fn n_switching(&self) -> usize {
        self.damper.n_switching() + 4
    }

    /// The damper's switching functions (at the stroke and stroke velocity), then the tyre
    /// deflection `δ_t0 + z_r − z_u` [m] and load `W + F_tyre,dyn` [N] (contact while both
    /// are > 0), and the stops' engagements `−d − clearance_bump`, `d − clearance_rebound`
    /// [m].
    fn switching(&self, t: f64, y: &[f64], g: &mut [f64]) {
        let p = &self.p;
        let ground = self.input.at(t);
        let travel = y[ZS] - y[ZU];
        let nd = self.damper.n_switching();
        self.damper.switching(
            suspension::stroke(p, travel),
            suspension::stroke_velocity(p, y[VS] - y[VU]),
            &y[N_MECH..],
            &mut g[..nd],
        );
        let tyre_dd = ground.height - y[ZU];
        g[nd] = self.static_tyre_deflection + tyre_dd;
        // the same sum as `forces`' contact test
        g[nd + 1] = self.static_load
            + (p.tyre_stiffness_n_m * tyre_dd + p.tyre_damping_n_s_m * (ground.velocity - y[VU]));
        g[nd + 2] = -travel - p.bump_stop.clearance_m;
        g[nd + 3] = travel - p.rebound_stop.clearance_m;
    }

    fn check_step(&self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite { time: t, index });
        }
        let x = self.p.damper_static_stroke_m + self.p.motion_ratio * (y[ZS] - y[ZU]);
        let limit = self.damper.stroke_limit();
        if x.abs() >= limit {
            return Err(SimError::StrokeExceeded { time: t, x, limit });
        }
        Ok(())
    }
}

/// Default output sample rate of a run [Hz]: 1 kHz, on either path (a scenario's
/// `sample_rate_hz`, [`crate::obstacle::ObstacleSettings::sample_rate_hz`]). The ISO 2631 Wk
/// weighting of qcar's comfort metrics needs at least this rate.
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 1000.0;

/// Most samples of one run, duration × sample rate [–].
const MAX_SAMPLES: f64 = 1e10;

/// How long and how finely to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Simulated time [s].
    pub duration_s: f64,
    /// Output sample rate [Hz].
    pub sample_rate_hz: f64,
    /// Integrator tolerances and method.
    pub solver: SolverOptions,
}

impl SimSettings {
    /// Checks the settings as [`simulate`] does before it starts (for a caller that
    /// validates without simulating, `qcar check`).
    ///
    /// # Errors
    ///
    /// A [`InvalidValue`] naming the first invalid setting.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(InvalidValue::new(
                "duration_s",
                self.duration_s,
                "a finite time > 0 [s]",
            ));
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(InvalidValue::new(
                "sample_rate_hz",
                self.sample_rate_hz,
                "a finite rate > 0 [Hz]",
            ));
        }
        // the rate was checked above: a product beyond the limit is the duration's to fix
        if self.duration_s * self.sample_rate_hz > MAX_SAMPLES {
            return Err(InvalidValue::new(
                "duration_s",
                self.duration_s,
                format!(
                    "a time [s] of at most {MAX_SAMPLES:e} samples in all: at most {:e} s at \
                     `sample_rate_hz` = {} Hz",
                    MAX_SAMPLES / self.sample_rate_hz,
                    self.sample_rate_hz
                ),
            ));
        }
        self.solver.validate()
    }

    /// Number of samples, t = 0 and t = duration included.
    pub fn n_samples(&self) -> u64 {
        (self.duration_s * self.sample_rate_hz - 1e-9).ceil() as u64 + 1
    }
}

/// Simulates the quarter car from rest and hands every sample to `sink`
/// ([`SampleSink`]: `begin`, one `push` per sample — one `Sample` reused, so memory does not
/// grow with the duration — and `finish`, also when the run stops on an error). The damper's
/// diagnostics are computed only if the sink wants them. A sink error stops the run. The
/// sink is taken behind `dyn`, so this loop is compiled once, here, and not again for every
/// caller's sink type (as `damper::ode::solve` takes the system).
pub fn simulate(
    car: &QuarterCar<'_>,
    settings: &SimSettings,
    sink: &mut dyn SampleSink,
) -> Result<SolverStats, SimError> {
    settings.validate()?;
    let y0 = car.initial_state();
    let atol = settings.solver.atol_for(&car.state_scales());
    let mut solver = settings.solver.clone();
    solver.max_step = car.max_step(solver.max_step);
    let n = settings.n_samples();
    let dt = 1.0 / settings.sample_rate_hz;
    let duration = settings.duration_s;
    let times = (0..n).map(move |k| (k as f64 * dt).min(duration));
    sink.begin(&RunInfo {
        path: SimPath::Ode,
        params: &car.p,
        damper: car.damper,
        sample_rate_hz: settings.sample_rate_hz,
        duration_s: duration,
    })
    .map_err(SimError::Sink)?;
    let diagnostics = sink.wants_diagnostics();
    let mut sample = Sample::default();
    let mut end = RunEnd {
        samples: 0,
        t_reached_s: 0.0,
        completed: false,
        stats: SolverStats::default(),
    };
    let result = solve(
        &Ivp {
            system: car,
            t0: 0.0,
            y0: &y0,
            t_end: duration,
            atol: &atol,
        },
        times,
        &solver,
        &mut |t, y| {
            car.fill_sample(t, y, &mut sample, diagnostics);
            sink.push(&sample).map_err(SimError::Sink)?;
            end.samples += 1;
            end.t_reached_s = t;
            Ok(())
        },
    );
    if let Ok(stats) = &result {
        end.completed = true;
        end.stats = *stats;
    }
    let finished = sink.finish(&end).map_err(SimError::Sink);
    let stats = result?;
    finished?;
    Ok(stats)
}
