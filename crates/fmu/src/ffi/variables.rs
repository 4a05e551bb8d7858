//! The FMI 2.0 functions that get and set the variables' values (`fmi2GetReal` … `fmi2SetString`,
//! standard 2.1.7) and the partial derivatives it does not provide
//! (`fmi2GetDirectionalDerivative`, 2.1.9).

use std::ffi::{c_char, c_int, c_uint, c_void};

use super::{FMI2_ERROR, FMI2_OK, Fmi2Status, component, none_of, slice, slice_mut, with};

#[unsafe(no_mangle)]
/// `fmi2GetReal`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `vr` and `value` arrays of `nvr` elements.
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetReal", |comp| {
        // SAFETY: the caller's contract: `nvr` values behind each pointer.
        let (Some(vr), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            comp.log(FMI2_ERROR, "logStatusError", "fmi2GetReal: a null array");
            return FMI2_ERROR;
        };
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            match comp.instance.get_real(*r) {
                Ok(v) => *o = v,
                Err(e) => return comp.report("fmi2GetReal", Err(e)),
            }
        }
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetReal`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `vr` and `value` arrays of `nvr` elements.
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2SetReal", |comp| {
        // SAFETY: the caller's contract: `nvr` values behind each pointer.
        let (Some(vr), Some(values)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            comp.log(FMI2_ERROR, "logStatusError", "fmi2SetReal: a null array");
            return FMI2_ERROR;
        };
        for (r, v) in vr.iter().zip(values) {
            if let Err(e) = comp.instance.set_real(*r, *v) {
                return comp.report("fmi2SetReal", Err(e));
            }
        }
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetBoolean`: the cavitation indicator.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `vr` and `value` arrays of `nvr` elements.
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetBoolean", |comp| {
        // SAFETY: the caller's contract: `nvr` values behind each pointer.
        let (Some(vr), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            comp.log(FMI2_ERROR, "logStatusError", "fmi2GetBoolean: a null array");
            return FMI2_ERROR;
        };
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            match comp.instance.get_boolean(*r) {
                Ok(b) => *o = c_int::from(b),
                Err(e) => return comp.report("fmi2GetBoolean", Err(e)),
            }
        }
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetBoolean`: there is no Boolean input or parameter.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const c_int,
) -> Fmi2Status {
    none_of(
        unsafe { component(c) },
        "fmi2SetBoolean",
        "settable Boolean",
        nvr,
    )
}

#[unsafe(no_mangle)]
/// `fmi2GetInteger`: there are no Integer variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *mut c_int,
) -> Fmi2Status {
    none_of(unsafe { component(c) }, "fmi2GetInteger", "Integer", nvr)
}

#[unsafe(no_mangle)]
/// `fmi2SetInteger`: there are no Integer variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const c_int,
) -> Fmi2Status {
    none_of(unsafe { component(c) }, "fmi2SetInteger", "Integer", nvr)
}

#[unsafe(no_mangle)]
/// `fmi2GetString`: there are no String variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    none_of(unsafe { component(c) }, "fmi2GetString", "String", nvr)
}

#[unsafe(no_mangle)]
/// `fmi2SetString`: there are no String variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    none_of(unsafe { component(c) }, "fmi2SetString", "String", nvr)
}

#[unsafe(no_mangle)]
/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate).
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknown: *const c_uint,
    _n_unknown: usize,
    _known: *const c_uint,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(
        unsafe { component(c) },
        "fmi2GetDirectionalDerivative",
        |comp| {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2GetDirectionalDerivative: not provided by this FMU",
            );
            FMI2_ERROR
        },
    )
}
