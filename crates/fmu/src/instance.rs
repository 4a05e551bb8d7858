//! One FMU instance as safe Rust: the FMI 2.0 Co-Simulation state machine (instantiated,
//! initialisation, stepping, terminated, error), the parameters, the inputs and the damper's
//! states, and the integration of a communication step. `ffi/` puts the C functions over it.
//!
//! Between two communication points the host's stroke is continued as a polynomial: from
//! the inputs `x_n`, `v_n` set at `t_n` and an acceleration `a` (the host's input
//! derivative `dv/dt` when it sets one with `fmi2SetRealInputDerivatives`, otherwise the
//! difference of the velocities set at the last two communication points),
//! `v(t_n + τ) = v_n + a τ`, `x(t_n + τ) = x_n + v_n τ + a τ²/2`. The twin-tube's chamber
//! pressures are integrated over the step by the damper crate's adaptive Rosenbrock method
//! (Rodas4P2, the one `qcar rig` uses) on that stroke.

use damper::ode::{Ivp, SolverOptions, solve};
use damper::rig::{DrivenDamper, StrokeInput};
use damper::{CAVITATION_PA, Damper, InvalidValue};

use crate::spec::{
    Causality, FmuSpec, Kind, VR_CAVITATION, VR_F, VR_P, VR_P_MIN, VR_PARAM0, VR_POWER, VR_RTOL,
    VR_V, VR_X, Variable,
};

// The instance's errors, by kind.
mod error;
pub use error::{FmuError, Misuse, StepFailure};

/// Where an instance is in FMI 2.0's Co-Simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` (or `fmi2Reset`): parameters and start values may be set.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping (`fmi2DoStep`).
    StepMode,
    /// After `fmi2Terminate`: outputs may be read.
    Terminated,
    /// After an error: only reading, `fmi2SetFMUstate`, `fmi2Reset` and freeing.
    Error,
}

/// A snapshot of everything that changes while stepping (`fmi2GetFMUstate`): cheap, a few
/// numbers and the damper's three pressures.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    phase: Phase,
    /// The communication point [s].
    time: f64,
    /// The stroke input [m].
    x: f64,
    /// The stroke-velocity input [m/s].
    v: f64,
    /// The host's `dv/dt` for the next step [m/s²].
    input_acceleration: Option<f64>,
    /// `(t [s], v [m/s])` at the start of the last step.
    last: Option<(f64, f64)>,
    /// The damper's states (the twin-tube's pressures [Pa, absolute]).
    states: Vec<f64>,
}

/// Number of `f64` in a serialised [`Snapshot`] with `n` states (plus one tag byte).
fn snapshot_len(n: usize) -> usize {
    7 + n
}

impl Snapshot {
    /// The snapshot as bytes (`fmi2SerializeFMUstate`): a phase byte, then little-endian
    /// `f64`s (NaN for a value that is not set).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![match self.phase {
            Phase::Instantiated => 0u8,
            Phase::Initialization => 1,
            Phase::StepMode => 2,
            Phase::Terminated => 3,
            Phase::Error => 4,
        }];
        let (lt, lv) = self.last.unwrap_or((f64::NAN, f64::NAN));
        let fields = [
            self.time,
            self.x,
            self.v,
            self.input_acceleration.unwrap_or(f64::NAN),
            lt,
            lv,
            self.states.len() as f64,
        ];
        for x in fields.iter().chain(&self.states) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out
    }

    /// The snapshot of [`Self::to_bytes`], `None` unless `bytes` is one with `n` states.
    pub fn from_bytes(bytes: &[u8], n: usize) -> Option<Self> {
        if bytes.len() != 1 + 8 * snapshot_len(n) {
            return None;
        }
        let phase = match bytes[0] {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::StepMode,
            3 => Phase::Terminated,
            4 => Phase::Error,
            _ => return None,
        };
        let f: Vec<f64> = bytes[1..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        if f[6] != n as f64 {
            return None;
        }
        let opt = |x: f64| (!x.is_nan()).then_some(x);
        Some(Self {
            phase,
            time: f[0],
            x: f[1],
            v: f[2],
            input_acceleration: opt(f[3]),
            last: opt(f[4]).zip(opt(f[5])),
            states: f[7..].to_vec(),
        })
    }
}

/// One instance of the FMU.
pub struct Instance {
    spec: FmuSpec,
    variables: Vec<Variable>,
    /// The damper parameters in [`crate::spec::FmuDamper::parameters`] order.
    params: Vec<f64>,
    /// For the twin-tube: which constant areas are explicit (the file's or set by the host).
    explicit_const: [bool; 4],
    rtol: f64,
    /// Whether the host set `rtol` (then the experiment's tolerance does not loosen it).
    rtol_set: bool,
    /// The experiment's tolerance (`fmi2SetupExperiment`), if the host defined one.
    host_tolerance: Option<f64>,
    /// Whether the last step ended with a chamber pressure below [`CAVITATION_PA`].
    cavitating: bool,
    /// Whether the last step went below [`CAVITATION_PA`] from above it.
    cavitation_entered: bool,
    /// The damper, built from the parameters at `fmi2ExitInitializationMode`.
    model: Option<Box<dyn Damper>>,
    /// The integrator's options and absolute tolerances (`rtol` times the states' scales,
    /// in their units), fixed at `fmi2ExitInitializationMode` with `rtol`.
    solver: Option<(SolverOptions, Vec<f64>)>,
    phase: Phase,
    time: f64,
    x: f64,
    v: f64,
    /// `dv/dt` [m/s²] set by the host for the next step.
    input_acceleration: Option<f64>,
    /// `(t, v)` of the inputs at the start of the last step, for the acceleration estimate.
    last: Option<(f64, f64)>,
    states: Vec<f64>,
    /// Steps the integrator took in the last communication step (for the logger).
    pub last_steps: usize,
}

/// The stroke on one communication step, `x(t)`, `v(t)` and `a`, from its start `t0`.
struct Stroke {
    /// The step's start, the communication point [s].
    t0: f64,
    /// The stroke there [m].
    x0: f64,
    /// The stroke velocity there [m/s].
    v0: f64,
    /// The stroke acceleration over the step [m/s²].
    a: f64,
}

impl StrokeInput for Stroke {
    fn at(&self, t: f64) -> (f64, f64) {
        let tau = t - self.t0;
        (
            self.x0 + self.v0 * tau + 0.5 * self.a * tau * tau,
            self.v0 + self.a * tau,
        )
    }

    fn acceleration(&self, _t: f64) -> f64 {
        self.a
    }
}

impl Instance {
    /// A new instance of `spec` (phase [`Phase::Instantiated`], parameters at their start
    /// values).
    pub fn new(spec: FmuSpec) -> Self {
        let variables = spec.variables();
        let params = spec.damper.parameters().iter().map(|p| p.1).collect();
        let explicit_const = spec.damper.explicit_const_areas();
        let rtol = spec.rtol;
        Self {
            spec,
            variables,
            params,
            explicit_const,
            rtol,
            rtol_set: false,
            host_tolerance: None,
            cavitating: false,
            cavitation_entered: false,
            model: None,
            solver: None,
            phase: Phase::Instantiated,
            time: 0.0,
            x: 0.0,
            v: 0.0,
            input_acceleration: None,
            last: None,
            states: Vec::new(),
            last_steps: 0,
        }
    }

    /// The spec the instance was made from.
    pub fn spec(&self) -> &FmuSpec {
        &self.spec
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The time of the last communication point [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Back to [`Phase::Instantiated`] with the start values (`fmi2Reset`).
    pub fn reset(&mut self) {
        *self = Self::new(self.spec.clone());
    }

    /// Marks the instance failed (after an error the host was told of).
    pub fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    fn variable(&self, kind: Kind, vr: u32) -> Result<&Variable, FmuError> {
        self.variables
            .iter()
            .find(|v| v.kind == kind && v.vr == vr)
            .ok_or_else(|| {
                Misuse::UnknownReference {
                    kind: match kind {
                        Kind::Real => "Real",
                        Kind::Boolean => "Boolean",
                    },
                    vr,
                }
                .into()
            })
    }

    /// `fmi2SetupExperiment`: the start time, and the host's tolerance when it defines one:
    /// the integration then uses the tighter of it and the parameter `rtol` (a host's default
    /// tolerance, Simulink's 1e-3, never loosens the FMU's 1e-6).
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64) -> Result<(), FmuError> {
        if self.phase != Phase::Instantiated {
            return Err(Misuse::WrongPhase(
                "fmi2SetupExperiment is allowed only after fmi2Instantiate or fmi2Reset",
            )
            .into());
        }
        if !start.is_finite() {
            return Err(Misuse::Argument {
                what: "startTime".into(),
                value: start,
                allowed: "a finite time [s]",
            }
            .into());
        }
        if let Some(tol) = tolerance {
            check_rtol(tol).map_err(Misuse::Tolerance)?;
            self.host_tolerance = Some(tol);
        }
        self.time = start;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::Instantiated {
            return Err(Misuse::WrongPhase(
                "fmi2EnterInitializationMode is allowed only after fmi2Instantiate, \
                 fmi2SetupExperiment or fmi2Reset",
            )
            .into());
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: builds the damper from the parameters (refusing one it
    /// does not accept, by name) and puts its states at rest.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::Initialization {
            return Err(Misuse::WrongPhase(
                "fmi2ExitInitializationMode is allowed only in initialization mode",
            )
            .into());
        }
        let (model, states) = self.provisional()?;
        if let Some(tol) = self.host_tolerance
            && tol < self.rtol
        {
            self.rtol = tol;
        }
        let atol: Vec<f64> = model.state_scales().iter().map(|s| s * self.rtol).collect();
        self.solver = Some((SolverOptions::with_rtol(self.rtol), atol));
        self.states = states;
        self.model = Some(model);
        self.phase = Phase::StepMode;
        Ok(())
    }

    /// The damper of the current parameters with its states at rest, checked (the parameters
    /// and `rtol` by name, the stroke against the damper's length): what initialisation
    /// builds, and what the outputs are computed from during initialisation mode.
    fn provisional(&self) -> Result<(Box<dyn Damper>, Vec<f64>), FmuError> {
        check_rtol(self.rtol).map_err(FmuError::Parameter)?;
        let model = self
            .spec
            .damper
            .build(&self.params, &self.explicit_const)
            .map_err(FmuError::Parameter)?;
        check_stroke(model.as_ref(), self.x)?;
        let mut s = vec![0.0; model.n_states()];
        model.rest_state(&mut s);
        Ok((model, s))
    }

    /// The value of parameter `k` as the damper uses it: for a twin-tube constant area that
    /// follows the δ0 rule, the rule's value of the current parameters.
    fn parameter_value(&self, k: usize) -> f64 {
        if let crate::spec::FmuDamper::TwinTube { params, .. } = &self.spec.damper {
            let names = damper::CANONICAL_NAMES;
            if let Some(c) = CONST_AREAS.iter().position(|n| *n == names[k])
                && !self.explicit_const[c]
            {
                let mut p = params.clone();
                for (name, &value) in names.iter().zip(&self.params) {
                    p.set(name, value);
                }
                p.a_const_ab = None;
                p.a_const_ba = None;
                p.a_const_bc = None;
                p.a_const_cb = None;
                return p.const_areas()[c];
            }
        }
        self.params[k]
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::StepMode {
            return Err(Misuse::WrongPhase("fmi2Terminate is allowed only while stepping").into());
        }
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2SetReal`: an input (any time but after terminating) or a parameter (before
    /// initialisation ends; the damper checks them then).
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let var = self.variable(Kind::Real, vr)?;
        let name = var.name.clone();
        match var.causality {
            Causality::Output => Err(Misuse::NotSettable {
                name,
                why: "is an output: it cannot be set",
            }
            .into()),
            Causality::Parameter => {
                if !matches!(self.phase, Phase::Instantiated | Phase::Initialization) {
                    return Err(Misuse::NotSettable {
                        name,
                        why: "is a fixed parameter: it can be set only before \
                              fmi2ExitInitializationMode",
                    }
                    .into());
                }
                if vr == VR_RTOL {
                    self.rtol = value;
                    self.rtol_set = true;
                } else {
                    let k = (vr - VR_PARAM0) as usize;
                    // a constant area set to the value it has (a host writing back every
                    // start value) keeps following δ0; another value is the host's own
                    let follows = self.parameter_value(k);
                    self.params[k] = value;
                    if let Some(c) = CONST_AREAS.iter().position(|n| *n == name)
                        && (value != follows || self.explicit_const[c])
                    {
                        self.explicit_const[c] = true;
                    }
                }
                Ok(())
            }
            Causality::Input => {
                if matches!(self.phase, Phase::Terminated | Phase::Error) {
                    return Err(Misuse::NotSettable {
                        name,
                        why: "cannot be set after fmi2Terminate or an error",
                    }
                    .into());
                }
                if !value.is_finite() {
                    return Err(Misuse::Argument {
                        what: format!("input `{name}`"),
                        value,
                        allowed: "a finite number",
                    }
                    .into());
                }
                if vr == VR_X {
                    if let Some(model) = &self.model {
                        check_stroke(model.as_ref(), value)?;
                    }
                    self.x = value;
                } else {
                    debug_assert_eq!(vr, VR_V);
                    self.v = value;
                }
                Ok(())
            }
        }
    }

    /// `fmi2SetRealInputDerivatives`: the first derivative of `v` (its acceleration
    /// [m/s²]) for the next step; that of `x` is `v` and is accepted only as such.
    pub fn set_input_derivative(
        &mut self,
        vr: u32,
        order: i32,
        value: f64,
    ) -> Result<(), FmuError> {
        let name = self.variable(Kind::Real, vr)?.name.clone();
        if order < 1 {
            return Err(Misuse::DerivativeOrder { name, order }.into());
        }
        if order > 1 {
            // the stroke polynomial uses the first derivative only
            return Ok(());
        }
        if !value.is_finite() {
            return Err(Misuse::Argument {
                what: format!("derivative of `{name}`"),
                value,
                allowed: "a finite number",
            }
            .into());
        }
        match vr {
            VR_V => self.input_acceleration = Some(value),
            // dx/dt is the input v: the stroke polynomial uses v
            VR_X => {}
            _ => {
                return Err(Misuse::NoInputDerivative { name }.into());
            }
        }
        Ok(())
    }

    /// The damper and its states for the outputs: while stepping the instance's; in
    /// initialisation mode the damper of the current parameters at rest (FMI 2.0 lets a host
    /// read the initial unknowns there); before it, an error.
    fn with_outputs<T>(
        &self,
        name: &str,
        f: impl FnOnce(&dyn Damper, &[f64]) -> T,
    ) -> Result<T, FmuError> {
        if let Some(model) = &self.model {
            return Ok(f(model.as_ref(), &self.states));
        }
        if self.phase == Phase::Initialization {
            let (model, states) = self.provisional()?;
            return Ok(f(model.as_ref(), &states));
        }
        Err(Misuse::OutputNotYetKnown { name: name.into() }.into())
    }

    /// `fmi2GetReal` of one value reference.
    pub fn get_real(&self, vr: u32) -> Result<f64, FmuError> {
        let var = self.variable(Kind::Real, vr)?;
        let (x, v) = (self.x, self.v);
        match vr {
            VR_X => Ok(x),
            VR_V => Ok(v),
            VR_RTOL => Ok(self.rtol),
            VR_F => self.with_outputs(&var.name, |m, s| m.force(x, v, s)),
            VR_POWER => self.with_outputs(&var.name, |m, s| m.force(x, v, s) * v),
            VR_P_MIN => self.with_outputs(&var.name, |_, s| {
                s.iter().copied().fold(f64::INFINITY, f64::min)
            }),
            _ if VR_P.contains(&vr) => {
                let k = VR_P.iter().position(|&r| r == vr).expect("a pressure");
                self.with_outputs(&var.name, |_, s| s[k])
            }
            _ => Ok(self.parameter_value((vr - VR_PARAM0) as usize)),
        }
    }

    /// `fmi2GetBoolean` of one value reference (the cavitation indicator).
    pub fn get_boolean(&self, vr: u32) -> Result<bool, FmuError> {
        let var = self.variable(Kind::Boolean, vr)?;
        debug_assert_eq!(vr, VR_CAVITATION);
        self.with_outputs(&var.name, |_, s| s.iter().any(|&p| p < CAVITATION_PA))
    }

    /// Whether the last step entered the range where the oil would cavitate (a chamber
    /// pressure below [`CAVITATION_PA`]) from outside it: the host is told once, with a
    /// warning, not at every step.
    pub fn entered_cavitation(&self) -> Option<f64> {
        let p_min = self.states.iter().copied().fold(f64::INFINITY, f64::min);
        self.cavitation_entered.then_some(p_min)
    }

    /// `fmi2DoStep` from the communication point `t` [s] over `h` [s]: the damper's states
    /// integrated on the stroke polynomial (module docs); the inputs at the end are the
    /// polynomial's, until the host sets new ones.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        match self.phase {
            Phase::StepMode => {}
            Phase::Error => {
                return Err(Misuse::WrongPhase(
                    "the instance is in the error state after a failed call: restore a state \
                     (fmi2SetFMUstate) or start again (fmi2Reset)",
                )
                .into());
            }
            Phase::Terminated => {
                return Err(Misuse::WrongPhase(
                    "the instance is terminated: fmi2Reset starts it again",
                )
                .into());
            }
            _ => {
                return Err(Misuse::WrongPhase(
                    "fmi2DoStep is allowed only after fmi2ExitInitializationMode",
                )
                .into());
            }
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Misuse::Argument {
                what: "communicationStepSize".into(),
                value: h,
                allowed: "a finite step > 0 [s]",
            }
            .into());
        }
        let tol = 1e-9 * self.time.abs().max(h).max(1.0);
        let off = (t - self.time).abs();
        if off.is_nan() || off > tol {
            return Err(Misuse::NotContinuous { t, at: self.time }.into());
        }
        let model = self.model.as_deref().expect("stepping has a model");
        let a = match (self.input_acceleration, self.last) {
            (Some(a), _) => a,
            (None, Some((t_last, v_last))) if t > t_last => (self.v - v_last) / (t - t_last),
            _ => 0.0,
        };
        let stroke = Stroke {
            t0: t,
            x0: self.x,
            v0: self.v,
            a,
        };
        let (x_end, v_end) = stroke.at(t + h);
        // the stroke continued over the step must stay in the cylinder: at its end and at
        // its turning point inside the step
        let mut reach = x_end;
        if a != 0.0 {
            let turn = -self.v / a;
            if turn > 0.0 && turn < h && stroke.at(t + turn).0.abs() > reach.abs() {
                reach = stroke.at(t + turn).0;
            }
        }
        if reach.abs() >= model.stroke_limit() {
            return Err(StepFailure::StrokeLeaves {
                t,
                x: self.x,
                v: self.v,
                a,
                h,
                reach,
                limit: model.stroke_limit(),
            }
            .into());
        }
        let mut steps = 0;
        if model.n_states() > 0 {
            let system = DrivenDamper::new(model, &stroke);
            let (options, atol) = self.solver.as_ref().expect("set with the model");
            let mut end = self.states.clone();
            let stats = solve(
                &Ivp {
                    system: &system,
                    t0: t,
                    y0: &self.states,
                    t_end: t + h,
                    atol,
                },
                std::iter::once(t + h),
                options,
                &mut |_, y| {
                    end.copy_from_slice(y);
                    Ok(())
                },
            )
            .map_err(|cause| StepFailure::Integration {
                t,
                h,
                x: self.x,
                x_end,
                v: self.v,
                v_end,
                cause: Box::new(cause),
            })?;
            steps = stats.steps as usize;
            self.states = end;
        }
        let below = self.states.iter().any(|&p| p < CAVITATION_PA);
        self.cavitation_entered = below && !self.cavitating;
        self.cavitating = below;
        self.last_steps = steps;
        self.last = Some((t, self.v));
        self.input_acceleration = None;
        self.time = t + h;
        self.x = x_end;
        self.v = v_end;
        Ok(())
    }

    /// The state for `fmi2GetFMUstate`.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            phase: self.phase,
            time: self.time,
            x: self.x,
            v: self.v,
            input_acceleration: self.input_acceleration,
            last: self.last,
            states: self.states.clone(),
        }
    }

    /// `fmi2SetFMUstate`: back to a snapshot of this instance taken while stepping (or
    /// after terminating).
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), FmuError> {
        if self.model.is_none() || !matches!(s.phase, Phase::StepMode | Phase::Terminated) {
            return Err(Misuse::WrongPhase(
                "this FMU restores only states taken after fmi2ExitInitializationMode, into \
                 an instance past it",
            )
            .into());
        }
        if s.states.len() != self.states.len() {
            return Err(Misuse::ForeignState.into());
        }
        let limit = self
            .model
            .as_ref()
            .map_or(f64::INFINITY, |m| m.stroke_limit());
        let finite = s.time.is_finite()
            && s.x.is_finite()
            && s.v.is_finite()
            && s.input_acceleration.is_none_or(f64::is_finite)
            && s.last.is_none_or(|(t, v)| t.is_finite() && v.is_finite())
            && s.states.iter().all(|p| p.is_finite());
        if !finite || s.x.abs() >= limit {
            return Err(Misuse::ImpossibleState { x: s.x, limit }.into());
        }
        self.phase = s.phase;
        self.time = s.time;
        self.x = s.x;
        self.v = s.v;
        self.input_acceleration = s.input_acceleration;
        self.last = s.last;
        self.states.clone_from(&s.states);
        Ok(())
    }

    /// Number of the damper's states (for deserialising a snapshot).
    pub fn n_states(&self) -> usize {
        self.states.len()
    }
}

/// `rtol` must be what the integrator accepts ([`SolverOptions::validate`]: from 1e-14 to below 0.1).
pub fn check_rtol(rtol: f64) -> Result<(), InvalidValue> {
    SolverOptions::with_rtol(rtol).validate()
}

/// The names of the twin-tube's constant areas, in [`TwinTubeParams::const_areas`] order.
///
/// [`TwinTubeParams::const_areas`]: damper::TwinTubeParams::const_areas
const CONST_AREAS: [&str; 4] = ["a_const_ab", "a_const_ba", "a_const_bc", "a_const_cb"];

/// The stroke `x` must stay inside the damper (`|x| < l` for the twin-tube).
fn check_stroke(model: &dyn Damper, x: f64) -> Result<(), FmuError> {
    let limit = model.stroke_limit();
    if x.abs() < limit {
        Ok(())
    } else {
        Err(Misuse::StrokeBeyondLimit { x, limit }.into())
    }
}

#[cfg(test)]
mod tests;
