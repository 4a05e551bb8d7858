//! What goes wrong, by kind, all as [`FmuError`], the message for the host's logger: at
//! instantiation (another FMU type, a missing GUID or resource location, the resource file's
//! errors), a parameter the damper refuses, the host's misuse of a call ([`Misuse`]: an
//! `fmi2Error` that changes nothing) and a failed step ([`StepFailure`]).

use std::path::PathBuf;

use damper::InvalidValue;

use crate::spec::{MAX_RESOURCE_BYTES, RESOURCE_FILE};

/// What went wrong in a call: the message for the host's logger.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// A call not allowed in the current phase, or an argument out of range (FMI's
    /// `fmi2Error` without changing the state).
    #[error(transparent)]
    Usage(#[from] Misuse),
    /// A parameter the damper refuses: its name as in the model description, the value, what
    /// is allowed.
    #[error("parameter {0}")]
    Parameter(InvalidValue),
    /// A communication step the integrator could not take (the instance goes to the error
    /// state).
    #[error(transparent)]
    Step(#[from] StepFailure),
    /// `fmi2Instantiate` asked for Model Exchange.
    #[error("this FMU is for Co-Simulation only (fmuType must be fmi2CoSimulation)")]
    NotCoSimulation,
    /// `fmi2Instantiate` without an `fmuGUID`.
    #[error("fmuGUID is missing")]
    MissingGuid,
    /// `fmi2Instantiate` without an `fmuResourceLocation`.
    #[error("fmuResourceLocation is missing: this FMU reads its damper from its resources")]
    MissingResourceLocation,
    /// An `fmuResourceLocation` that is not a local file URI.
    #[error(
        "fmuResourceLocation `{uri}` is not a local file URI (file:///...): this FMU reads its \
         damper from resources/{RESOURCE_FILE}"
    )]
    ResourceUri {
        /// The location the host gave.
        uri: String,
    },
    /// The resource file could not be read.
    #[error("{}: {cause}", path.display())]
    ReadResource {
        /// The resource file.
        path: PathBuf,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// A resource file larger than [`MAX_RESOURCE_BYTES`].
    #[error("{}: {len} bytes, allowed is at most {MAX_RESOURCE_BYTES}", path.display())]
    ResourceTooLarge {
        /// The resource file.
        path: PathBuf,
        /// Its size [bytes].
        len: u64,
    },
    /// A resource file that is not the FMU's damper JSON.
    #[error("{}: {cause}", path.display())]
    ResourceJson {
        /// The resource file.
        path: PathBuf,
        /// Where and why its JSON failed.
        cause: serde_json::Error,
    },
    /// The host's `fmuGUID` is not the one in the resources.
    #[error(
        "fmuGUID `{guid}` is not this FMU's (`{found}` in {}): the model description and the \
         binary's resources disagree",
        path.display()
    )]
    WrongGuid {
        /// The GUID the host gave.
        guid: String,
        /// The GUID of the resources.
        found: String,
        /// The resource file.
        path: PathBuf,
    },
    /// The resources' damper refuses one of its parameters.
    #[error("{}: damper parameter {cause}", path.display())]
    ResourceDamper {
        /// The resource file.
        path: PathBuf,
        /// The parameter, its value and what is allowed.
        cause: InvalidValue,
    },
}

/// What [`FmuError::Usage`] refuses: a call the instance cannot take now, or an argument
/// out of range. The instance stays as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Misuse {
    /// No variable of this type has the value reference.
    #[error("no {kind} variable has the value reference {vr}")]
    UnknownReference {
        /// The variable type asked for: `Real` or `Boolean`.
        kind: &'static str,
        /// The value reference the host gave.
        vr: u32,
    },
    /// A call not allowed in the current phase: which call, and when it is.
    #[error("{0}")]
    WrongPhase(&'static str),
    /// An argument that is not a finite number in its range.
    #[error("{what} = {value}: allowed is {allowed}")]
    Argument {
        /// The argument or variable, as the host knows it.
        what: String,
        /// The value given.
        value: f64,
        /// What is allowed, with its unit.
        allowed: &'static str,
    },
    /// The host's tolerance of `fmi2SetupExperiment` is not one the integrator takes.
    #[error("tolerance: {0}")]
    Tolerance(InvalidValue),
    /// A variable that cannot be set now: an output, a fixed parameter after
    /// initialisation, an input after terminating.
    #[error("`{name}` {why}")]
    NotSettable {
        /// The variable's name in the model description.
        name: String,
        /// Why, and when it can be set.
        why: &'static str,
    },
    /// An input derivative of an order below 1.
    #[error("input derivative of order {order} of `{name}`: allowed is an order >= 1")]
    DerivativeOrder {
        /// The variable's name.
        name: String,
        /// The order given.
        order: i32,
    },
    /// An input derivative of a variable that is not an input.
    #[error("`{name}` is not an input: it has no input derivative")]
    NoInputDerivative {
        /// The variable's name.
        name: String,
    },
    /// An output read before initialisation.
    #[error("output `{name}` is known only from fmi2EnterInitializationMode on")]
    OutputNotYetKnown {
        /// The output's name.
        name: String,
    },
    /// A communication point that is not where the last step ended.
    #[error(
        "currentCommunicationPoint = {t} s, but the FMU is at {at} s (the end of the last \
         step): steps must follow each other (or restore a state with fmi2SetFMUstate)"
    )]
    NotContinuous {
        /// The communication point given [s].
        t: f64,
        /// Where the instance is [s].
        at: f64,
    },
    /// A snapshot with another number of damper states.
    #[error("the state is of another damper")]
    ForeignState,
    /// A snapshot with non-finite values or a stroke beyond the limit.
    #[error(
        "the state is not one this FMU can be in (non-finite values, or a stroke of {x} m \
         beyond the limit {limit} m)"
    )]
    ImpossibleState {
        /// The snapshot's stroke [m].
        x: f64,
        /// The damper's stroke limit [m].
        limit: f64,
    },
    /// A stroke input outside the cylinder.
    #[error(
        "stroke x = {x} m is beyond the damper's stroke limit |x| < {limit} m (the piston \
         would leave the inner cylinder, eq. 2.10)"
    )]
    StrokeBeyondLimit {
        /// The stroke given [m].
        x: f64,
        /// The damper's stroke limit [m].
        limit: f64,
    },
}

/// Why a communication step failed ([`FmuError::Step`]).
#[derive(Debug, thiserror::Error)]
pub enum StepFailure {
    /// The stroke continued over the step leaves the cylinder (at its end or at its turning
    /// point inside the step).
    #[error(
        "the stroke continued over the step from t = {t} s (x = {x} m, v = {v} m/s, dv/dt = \
         {a} m/s² over {h} s) reaches {reach} m, beyond the damper's stroke limit |x| < \
         {limit} m (the piston would leave the inner cylinder, eq. 2.10): a shorter \
         communication step follows the host's stroke more closely"
    )]
    StrokeLeaves {
        /// The communication point [s].
        t: f64,
        /// The stroke there [m].
        x: f64,
        /// The stroke velocity there [m/s].
        v: f64,
        /// The stroke's acceleration over the step [m/s²].
        a: f64,
        /// The step [s].
        h: f64,
        /// The stroke farthest from the middle over the step [m].
        reach: f64,
        /// The damper's stroke limit [m].
        limit: f64,
    },
    /// The integrator failed over the step.
    #[error(
        "the step from t = {t} s over {h} s failed (stroke {x:.6} m to {x_end:.6} m, velocity \
         {v:.6} to {v_end:.6} m/s): {cause}"
    )]
    Integration {
        /// The communication point [s].
        t: f64,
        /// The step [s].
        h: f64,
        /// The stroke at the start [m].
        x: f64,
        /// The stroke at the end [m].
        x_end: f64,
        /// The stroke velocity at the start [m/s].
        v: f64,
        /// The stroke velocity at the end [m/s].
        v_end: f64,
        /// The integrator's error (boxed: it is large, and rare).
        cause: Box<damper::SimError>,
    },
}
