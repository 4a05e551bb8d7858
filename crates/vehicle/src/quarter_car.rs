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

use damper::integrator::{OdeSystem, SolverOptions, SolverStats, solve};
use damper::{Damper, DamperJacobian, SimError};

use crate::error::VehicleError;
use crate::input::{Ground, Input};
use crate::params::QuarterCarParams;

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

/// One output sample of the quarter car. Positions are from static equilibrium, positive up.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground (road or plate) height under the tyre [m].
    pub road_height_m: f64,
    /// Body (sprung mass) position [m].
    pub body_z_m: f64,
    /// Body velocity [m/s].
    pub body_v_m_s: f64,
    /// Body acceleration [m/s²] (gravity excluded: zero at rest).
    pub body_a_m_s2: f64,
    /// Wheel (unsprung mass) position [m].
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
    /// Spring force at the wheel, preload included, pushing body and wheel apart [N].
    pub spring_force_n: f64,
    /// Stop force at the wheel [N]: positive from the bump stop (pushing apart), negative
    /// from the rebound stop.
    pub stop_force_n: f64,
    /// Tyre radial force on the wheel [N] (≥ 0).
    pub tyre_force_n: f64,
    /// Whether the tyre touches the ground.
    pub contact: bool,
    /// The damper's internal states ([`Damper::state_names`]).
    pub damper_states: Vec<f64>,
    /// The damper's diagnostics ([`Damper::diagnostic_names`]).
    pub damper_diagnostics: Vec<f64>,
}

/// Forces of the quarter car at one state.
#[derive(Debug, Clone, Copy)]
struct Forces {
    ground: Ground,
    travel: f64,
    stroke: f64,
    stroke_velocity: f64,
    damper: f64,
    spring: f64,
    stop: f64,
    tyre: f64,
    /// Tyre force minus the static wheel load [N].
    tyre_dyn: f64,
    contact: bool,
    /// Suspension force on the body minus the body's weight [N].
    suspension_dyn: f64,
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
    /// Validates the parameters against the damper (stops inside its stroke) and builds the
    /// system.
    pub fn new(
        params: QuarterCarParams,
        damper: &'a dyn Damper,
        input: &'a Input,
    ) -> Result<Self, VehicleError> {
        params.validate(damper.stroke_limit())?;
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
        let rel_v = y[VS] - y[VU];
        let stroke = p.damper_static_stroke_m + p.motion_ratio * travel;
        let stroke_velocity = p.motion_ratio * rel_v;
        let damper = self.damper.force(stroke, stroke_velocity, &y[N_MECH..]);
        let spring_dyn = -p.spring_rate_n_m * travel;
        let stop = p.bump_stop.force(-travel).0 - p.rebound_stop.force(travel).0;
        let suspension_dyn = spring_dyn + stop - p.motion_ratio * damper;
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
            spring: p.sprung_mass_kg * p.gravity_m_s2 + spring_dyn,
            stop,
            tyre: self.static_load + tyre_dyn,
            tyre_dyn,
            contact,
            suspension_dyn,
        }
    }

    /// The Jacobian `∂f/∂y` (row-major) at the forces `f` of state `y`.
    fn fill_jacobian(&self, f: &Forces, y: &[f64], jac: &mut [f64]) {
        let n = self.dim();
        let nd = n - N_MECH;
        let p = &self.p;
        let mr = p.motion_ratio;
        let mut dj = self.scratch.borrow_mut();
        self.damper
            .jacobian(f.stroke, f.stroke_velocity, &y[N_MECH..], &mut dj);
        jac.fill(0.0);
        let at = |r: usize, c: usize| r * n + c;

        // suspension force: ∂/∂travel and ∂/∂(relative velocity)
        let d_stop = p.bump_stop.force(-f.travel).1 + p.rebound_stop.force(f.travel).1;
        let dsusp_dtravel = -p.spring_rate_n_m - d_stop - mr * mr * dj.df_dx;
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
        let p = &self.p;
        sample.t = t;
        sample.distance_m = f.ground.distance;
        sample.road_height_m = f.ground.height;
        sample.body_z_m = y[ZS];
        sample.body_v_m_s = y[VS];
        sample.body_a_m_s2 = f.suspension_dyn / p.sprung_mass_kg;
        sample.wheel_z_m = y[ZU];
        sample.wheel_v_m_s = y[VU];
        sample.wheel_a_m_s2 = (f.tyre_dyn - f.suspension_dyn) / p.unsprung_mass_kg;
        sample.suspension_travel_m = f.travel;
        sample.damper_stroke_m = f.stroke;
        sample.damper_velocity_m_s = f.stroke_velocity;
        sample.damper_force_n = f.damper;
        sample.spring_force_n = f.spring;
        sample.stop_force_n = f.stop;
        sample.tyre_force_n = f.tyre;
        sample.contact = f.contact;
        let n = self.damper.n_states();
        sample.damper_states.resize(n, 0.0);
        sample.damper_states.copy_from_slice(&y[N_MECH..]);
        if !diagnostics {
            sample.damper_diagnostics.clear();
            return;
        }
        sample
            .damper_diagnostics
            .resize(self.damper.diagnostic_names().len(), 0.0);
        self.damper.diagnostics(
            f.stroke,
            f.stroke_velocity,
            &y[N_MECH..],
            &mut sample.damper_diagnostics,
        );
    }
}

impl OdeSystem for QuarterCar<'_> {
    fn dim(&self) -> usize {
        N_MECH + self.damper.n_states()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let f = self.forces(t, y);
        let p = &self.p;
        dy[ZS] = y[VS];
        dy[VS] = f.suspension_dyn / p.sprung_mass_kg;
        dy[ZU] = y[VU];
        dy[VU] = (f.tyre_dyn - f.suspension_dyn) / p.unsprung_mass_kg;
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
        dfdt.fill(0.0);
        if f.contact {
            let p = &self.p;
            dfdt[VU] = (p.tyre_stiffness_n_m * f.ground.velocity
                + p.tyre_damping_n_s_m * self.input.acceleration(t))
                / p.unsprung_mass_kg;
        }
        true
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
    fn validate(&self) -> Result<(), SimError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(SimError::Setting {
                field: "duration_s",
                value: self.duration_s,
                allowed: "a finite time > 0 [s]".into(),
            });
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(SimError::Setting {
                field: "sample_rate_hz",
                value: self.sample_rate_hz,
                allowed: "a finite rate > 0 [Hz]".into(),
            });
        }
        if self.duration_s * self.sample_rate_hz > 1e10 {
            return Err(SimError::Setting {
                field: "sample_rate_hz",
                value: self.sample_rate_hz,
                allowed: "at most 1e10 samples over the duration".into(),
            });
        }
        self.solver.validate()
    }

    /// Number of samples, t = 0 and t = duration included.
    pub fn n_samples(&self) -> u64 {
        (self.duration_s * self.sample_rate_hz - 1e-9).ceil() as u64 + 1
    }
}

/// Simulates the quarter car from rest and hands every sample to `sink` (one `Sample`
/// reused, so memory does not grow with the duration). The sink may stop the run with an
/// error message.
pub fn simulate(
    car: &QuarterCar<'_>,
    settings: &SimSettings,
    sink: impl FnMut(&Sample) -> Result<(), String>,
) -> Result<SolverStats, SimError> {
    simulate_samples(car, settings, true, sink)
}

/// [`simulate`] with samples whose `damper_diagnostics` (flows, valve openings, …) stay
/// empty, for sinks that read only the states and forces, as the metrics do: computing the
/// diagnostics at every sample is about an eighth of a run at loose tolerances (1 kHz
/// samples, a step every 5 ms; `perf` on `scenarios/iso_c_20ms.json` at rtol 1e-2).
pub fn simulate_without_diagnostics(
    car: &QuarterCar<'_>,
    settings: &SimSettings,
    sink: impl FnMut(&Sample) -> Result<(), String>,
) -> Result<SolverStats, SimError> {
    simulate_samples(car, settings, false, sink)
}

fn simulate_samples(
    car: &QuarterCar<'_>,
    settings: &SimSettings,
    diagnostics: bool,
    mut sink: impl FnMut(&Sample) -> Result<(), String>,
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
    let mut sample = Sample::default();
    solve(
        car,
        0.0,
        &y0,
        duration,
        times,
        &atol,
        &solver,
        &mut |t, y| {
            car.fill_sample(t, y, &mut sample, diagnostics);
            sink(&sample).map_err(SimError::Sink)
        },
    )
}
