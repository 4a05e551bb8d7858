//! The FMI 2.0 functions of the FMU state (`fmi2GetFMUstate` … `fmi2DeSerializeFMUstate`,
//! standard 2.1.8): a saved state is a boxed [`Snapshot`].

use std::ffi::{c_char, c_void};

use super::{FMI2_ERROR, FMI2_OK, Fmi2Status, component, slice, slice_mut, with};
use crate::instance::Snapshot;

#[unsafe(no_mangle)]
/// `fmi2GetFMUstate`: a copy of the stepping state (time, inputs, the three pressures).
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `state` a valid pointer (to null or to a state of ours).
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2GetFMUstate: a null pointer",
            );
            return FMI2_ERROR;
        }
        let snap = comp.instance.snapshot();
        // SAFETY: `state` is valid (checked non-null); it holds null or our box.
        let slot = unsafe { &mut *(state as *mut *mut Snapshot) };
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(snap));
        } else {
            // SAFETY: a state of ours, reused as FMI allows.
            unsafe { **slot = snap };
        }
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetFMUstate`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `state` from [`fmi2GetFMUstate`] of this FMU.
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2SetFMUstate", |comp| {
        if state.is_null() {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2SetFMUstate: a null state",
            );
            return FMI2_ERROR;
        }
        // SAFETY: a state of ours.
        let snap = unsafe { &*(state as *const Snapshot) };
        let r = comp.instance.restore(snap);
        comp.report("fmi2SetFMUstate", r)
    })
}

#[unsafe(no_mangle)]
/// `fmi2FreeFMUstate`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `state` a valid pointer to null or to a state of ours.
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2FreeFMUstate", |_| {
        if !state.is_null() {
            // SAFETY: as above.
            let slot = unsafe { &mut *(state as *mut *mut Snapshot) };
            if !slot.is_null() {
                // SAFETY: our box, freed once.
                drop(unsafe { Box::from_raw(*slot) });
                *slot = std::ptr::null_mut();
            }
        }
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `state` ours; `size` valid.
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(
        unsafe { component(c) },
        "fmi2SerializedFMUstateSize",
        |comp| {
            if state.is_null() || size.is_null() {
                comp.log(
                    FMI2_ERROR,
                    "logStatusError",
                    "fmi2SerializedFMUstateSize: a null pointer",
                );
                return FMI2_ERROR;
            }
            // SAFETY: `state` (checked non-null) is one of ours; `size` is valid.
            unsafe { *size = (*(state as *const Snapshot)).to_bytes().len() };
            FMI2_OK
        },
    )
}

#[unsafe(no_mangle)]
/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `state` ours; `out` an array of `size` bytes.
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    out: *mut c_char,
    size: usize,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2SerializeFMUstate", |comp| {
        if state.is_null() {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2SerializeFMUstate: a null state",
            );
            return FMI2_ERROR;
        }
        // SAFETY: `state` (checked non-null) is one of ours.
        let bytes = unsafe { (*(state as *const Snapshot)).to_bytes() };
        // SAFETY: the caller's contract: `size` bytes behind `out`.
        let dst = unsafe { slice_mut(out as *mut u8, size) };
        let Some(dst) = dst.filter(|d| d.len() == bytes.len()) else {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                &format!(
                    "fmi2SerializeFMUstate: size {size}, the state needs {}",
                    bytes.len()
                ),
            );
            return FMI2_ERROR;
        };
        dst.copy_from_slice(&bytes);
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2DeSerializeFMUstate`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`](super::fmi2Instantiate); `bytes` an array of `size` bytes; `state` valid.
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2DeSerializeFMUstate", |comp| {
        let n = comp.instance.n_states();
        // SAFETY: the caller's contract: `size` bytes behind `bytes`.
        let bytes = unsafe { slice(bytes as *const u8, size) };
        let snap = bytes.and_then(|b| Snapshot::from_bytes(b, n));
        let (Some(snap), false) = (snap, state.is_null()) else {
            comp.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2DeSerializeFMUstate: not a serialised state of this FMU",
            );
            return FMI2_ERROR;
        };
        // SAFETY: `state` (checked non-null) is valid and holds null or one of ours.
        let slot = unsafe { &mut *(state as *mut *mut Snapshot) };
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(snap));
        } else {
            // SAFETY: one of ours, reused as FMI allows.
            unsafe { **slot = snap };
        }
        FMI2_OK
    })
}
