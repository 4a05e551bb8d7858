//! The FMI 2.0 Co-Simulation functions (standard 4.2): the input derivative of the next step
//! (`fmi2SetRealInputDerivatives`), the output derivatives it does not provide, `fmi2DoStep`,
//! `fmi2CancelStep` and the status queries.

use std::ffi::{c_char, c_int, c_uint, c_void};

use super::{
    FMI2_DISCARD, FMI2_ERROR, FMI2_OK, FMI2_WARNING, Fmi2Status, component, none_of, slice, with,
};

#[unsafe(no_mangle)]
/// `fmi2SetRealInputDerivatives`: the acceleration `dv/dt` for the next step
/// (`canInterpolateInputs`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); the arrays of `nvr` elements.
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(
        unsafe { component(c) },
        "fmi2SetRealInputDerivatives",
        |comp| {
            // SAFETY: the caller's contract: `nvr` values behind each pointer.
            let arrays = unsafe { (slice(vr, nvr), slice(order, nvr), slice(value, nvr)) };
            let (Some(vr), Some(order), Some(value)) = arrays else {
                comp.log(
                    FMI2_ERROR,
                    "logStatusError",
                    "fmi2SetRealInputDerivatives: a null array",
                );
                return FMI2_ERROR;
            };
            for k in 0..nvr {
                let r = comp
                    .instance
                    .set_input_derivative(vr[k], order[k], value[k]);
                if r.is_err() {
                    return comp.report("fmi2SetRealInputDerivatives", r);
                }
            }
            FMI2_OK
        },
    )
}

#[unsafe(no_mangle)]
/// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    none_of(
        unsafe { component(c) },
        "fmi2GetRealOutputDerivatives",
        "output derivative",
        nvr,
    )
}

#[unsafe(no_mangle)]
/// `fmi2DoStep`: one communication step (`Instance::do_step`); a step the integrator
/// cannot take is an `fmi2Error` with the reason logged.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2DoStep", |comp| {
        let r = comp
            .instance
            .do_step(current_communication_point, communication_step_size);
        let mut status = comp.report("fmi2DoStep", r);
        if status == FMI2_OK
            && let Some(p_min) = comp.instance.entered_cavitation()
        {
            let message = format!(
                "fmi2DoStep: at t = {} s a chamber pressure fell to {p_min:.0} Pa absolute, \
                 below {} Pa where the oil would cavitate: the model, which has no cavitation, \
                 is outside its validity (the output `cavitation` is true while it lasts)",
                comp.instance.time(),
                damper::CAVITATION_PA
            );
            comp.log(FMI2_WARNING, "logStatusWarning", &message);
            status = FMI2_WARNING;
        }
        if status == FMI2_OK && comp.logging_on {
            let message = format!(
                "fmi2DoStep: t = {} s, {} integrator steps",
                comp.instance.time(),
                comp.instance.last_steps
            );
            comp.log(FMI2_OK, "logAll", &message);
        }
        status
    })
}

#[unsafe(no_mangle)]
/// `fmi2CancelStep`: steps are synchronous, there is none to cancel.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2CancelStep", |comp| {
        comp.log(
            FMI2_ERROR,
            "logStatusError",
            "fmi2CancelStep: steps are synchronous (canRunAsynchronuously=\"false\")",
        );
        FMI2_ERROR
    })
}

/// `fmi2StatusKind` `fmi2LastSuccessfulTime`.
const LAST_SUCCESSFUL_TIME: c_int = 2;
/// `fmi2StatusKind` `fmi2Terminated`.
const TERMINATED: c_int = 3;

#[unsafe(no_mangle)]
/// `fmi2GetStatus`: no asynchronous step, so no status to ask for (`fmi2Discard`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetStatus", |_| FMI2_DISCARD)
}

#[unsafe(no_mangle)]
/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`, the time of the last communication point.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `value` valid.
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetRealStatus", |comp| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return FMI2_DISCARD;
        }
        // SAFETY: `value` checked non-null, valid by the caller's contract.
        unsafe { *value = comp.instance.time() };
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetIntegerStatus`: none (`fmi2Discard`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetIntegerStatus", |_| {
        FMI2_DISCARD
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the FMU never ends a
/// simulation by itself).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `value` valid.
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetBooleanStatus", |_| {
        if kind != TERMINATED || value.is_null() {
            return FMI2_DISCARD;
        }
        // SAFETY: `value` checked non-null, valid by the caller's contract.
        unsafe { *value = 0 };
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetStringStatus`: none (`fmi2Discard`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetStringStatus", |_| {
        FMI2_DISCARD
    })
}
