//! The FMI 2.0 Co-Simulation C functions (`fmi2Functions.h` of the standard), each a thin
//! shell over [`Instance`]: it checks the host's pointers, catches any panic (a panic never
//! unwinds into the host: it becomes `fmi2Fatal` with a message), reports every error through
//! the host's logger with the instance's name, and returns the status.
//!
//! Model Exchange is not provided (`fmi2Instantiate` refuses it); nor are directional
//! derivatives or output derivatives (the model description says so).
#![allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use crate::instance::{FmuError, Instance, Snapshot};
use crate::spec::{FmuSpec, MAX_RESOURCE_BYTES, RESOURCE_FILE};

/// `fmi2Status`.
pub type Fmi2Status = c_int;
/// `fmi2OK`.
pub const FMI2_OK: Fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: Fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: Fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: Fmi2Status = 4;
/// `fmi2Type` of a Co-Simulation instance (`fmi2CoSimulation`).
pub const FMI2_COSIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: `(componentEnvironment, instanceName, status, category, message, ...)`.
pub type Fmi2Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    /// The logger.
    pub logger: Fmi2Logger,
    /// `allocateMemory` (not used: `canNotUseMemoryManagementFunctions`).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (not used).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (not used: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    /// The host's pointer handed back to the logger.
    pub component_environment: *mut c_void,
}

/// An instance as the host holds it (`fmi2Component`).
struct Component {
    name: CString,
    logger: Fmi2Logger,
    environment: *mut c_void,
    logging_on: bool,
    instance: Instance,
}

impl Component {
    /// Sends `message` to the host's logger (a `%` doubled: the logger takes a format).
    fn log(&self, status: Fmi2Status, category: &str, message: &str) {
        log_to(
            self.logger,
            self.environment,
            &self.name,
            status,
            category,
            message,
        );
    }

    /// The status of `result`, its error logged; a failed step or an invalid parameter puts
    /// the instance in the error state.
    fn report(&mut self, function: &str, result: Result<(), FmuError>) -> Fmi2Status {
        match result {
            Ok(()) => FMI2_OK,
            Err(e) => {
                if !matches!(e, FmuError::Usage(_)) {
                    self.instance.fail();
                }
                self.log(FMI2_ERROR, "logStatusError", &format!("{function}: {e}"));
                FMI2_ERROR
            }
        }
    }
}

fn log_to(
    logger: Fmi2Logger,
    environment: *mut c_void,
    name: &CStr,
    status: Fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let text = CString::new(message.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
    let category = CString::new(category).unwrap_or_default();
    // SAFETY: the host's logger, called with valid NUL-terminated strings that outlive the
    // call and no variadic arguments (the message has no format directives left).
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status,
            category.as_ptr(),
            text.as_ptr(),
        )
    };
}

/// The component behind `c`, `None` for a null pointer.
///
/// # Safety
/// `c` must be null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn component<'a>(c: *mut c_void) -> Option<&'a mut Component> {
    // SAFETY: the caller's contract: `c` is null or a live `Box<Component>` of ours.
    unsafe { (c as *mut Component).as_mut() }
}

/// Runs `body` on `comp` (an error for a null component), catching a panic (`fmi2Fatal`,
/// logged).
fn with<F>(comp: Option<&mut Component>, function: &str, body: F) -> Fmi2Status
where
    F: FnOnce(&mut Component) -> Fmi2Status,
{
    let Some(comp) = comp else {
        return FMI2_ERROR;
    };
    let logger = comp.logger;
    let env = comp.environment;
    let name = comp.name.clone();
    match catch_unwind(AssertUnwindSafe(|| body(comp))) {
        Ok(status) => status,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            log_to(
                logger,
                env,
                &name,
                FMI2_FATAL,
                "logStatusFatal",
                &format!("{function}: internal error (a bug of qcar-fmu, please report): {what}"),
            );
            FMI2_FATAL
        }
    }
}

/// A slice from the host's array, empty when `n` is 0 (the pointer may then be null).
///
/// # Safety
/// Unless `n` is 0, `p` must point to `n` valid values.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: the caller's contract.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A mutable slice of the host's array (as [`slice`]).
///
/// # Safety
/// Unless `n` is 0, `p` must point to `n` writable values.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: the caller's contract.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A host string, `None` for a null pointer or one that is not UTF-8.
///
/// # Safety
/// `p` must be null or a NUL-terminated string.
unsafe fn string<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

/// The local path of a resource location URI (`file:///tmp/x/resources`, `file:/tmp/x`,
/// `file://localhost/tmp/x`, percent-encoded), `None` for another scheme or host.
pub fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(out).ok()?;
    // a Windows drive as `/C:/...`
    let text = match text.as_bytes() {
        [b'/', d, b':', ..] if d.is_ascii_alphabetic() => text[1..].to_string(),
        _ => text,
    };
    Some(PathBuf::from(text))
}

/// Reads and checks the resource file of the FMU at `resource_uri` for `guid`.
pub fn load_spec(resource_uri: &str, guid: &str) -> Result<FmuSpec, FmuError> {
    let dir = uri_to_path(resource_uri).ok_or_else(|| FmuError::ResourceUri {
        uri: resource_uri.to_string(),
    })?;
    // some hosts pass the FMU's folder rather than its resources folder
    let mut path = dir.join(RESOURCE_FILE);
    if !path.is_file() && dir.join("resources").join(RESOURCE_FILE).is_file() {
        path = dir.join("resources").join(RESOURCE_FILE);
    }
    let read = |cause| FmuError::ReadResource {
        path: path.clone(),
        cause,
    };
    let len = std::fs::metadata(&path).map_err(read)?.len();
    if len > MAX_RESOURCE_BYTES {
        return Err(FmuError::ResourceTooLarge { path, len });
    }
    let text = std::fs::read_to_string(&path).map_err(read)?;
    let spec: FmuSpec = serde_json::from_str(&text).map_err(|cause| FmuError::ResourceJson {
        path: path.clone(),
        cause,
    })?;
    if spec.guid != guid {
        return Err(FmuError::WrongGuid {
            guid: guid.to_string(),
            found: spec.guid.clone(),
            path,
        });
    }
    // the damper of the file, checked now: a bad file fails at instantiation
    let values: Vec<f64> = spec.damper.parameters().iter().map(|p| p.1).collect();
    spec.damper
        .build(&values, &spec.damper.explicit_const_areas())
        .map_err(|cause| FmuError::ResourceDamper { path, cause })?;
    Ok(spec)
}

#[unsafe(no_mangle)]
/// `fmi2GetTypesPlatform`: `"default"`.
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
/// `fmi2GetVersion`: `"2.0"`.
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
/// `fmi2Instantiate`: a Co-Simulation instance of the damper in `resources/damper.json`,
/// null (with a message to the logger) for Model Exchange, another GUID or a bad file.
///
/// # Safety
/// The arguments as FMI 2.0 defines them: NUL-terminated strings (or null), `functions`
/// null or valid.
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Fmi2CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    // SAFETY: the host's pointers, as FMI 2.0 defines them.
    let (logger, environment) = match unsafe { functions.as_ref() } {
        Some(f) => (f.logger, f.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    // SAFETY: as above.
    let name = unsafe { string(instance_name) }.unwrap_or("qcar_damper");
    let cname = CString::new(name).unwrap_or_default();
    let fail = |message: String| {
        log_to(
            logger,
            environment,
            &cname,
            FMI2_ERROR,
            "logStatusError",
            &format!("fmi2Instantiate: {message}"),
        );
        std::ptr::null_mut()
    };
    let made = catch_unwind(|| {
        if fmu_type != FMI2_COSIMULATION {
            return Err(FmuError::NotCoSimulation);
        }
        // SAFETY: as above.
        let guid = unsafe { string(fmu_guid) }.ok_or(FmuError::MissingGuid)?;
        // SAFETY: as above.
        let uri = unsafe { string(resource_location) }.ok_or(FmuError::MissingResourceLocation)?;
        load_spec(uri, guid)
    });
    match made {
        Ok(Ok(spec)) => {
            let comp = Box::new(Component {
                name: cname.clone(),
                logger,
                environment,
                logging_on: logging_on != 0,
                instance: Instance::new(spec),
            });
            if comp.logging_on {
                comp.log(
                    FMI2_OK,
                    "logAll",
                    &format!(
                        "fmi2Instantiate: {} damper `{}`",
                        comp.instance.spec().damper.model_label(),
                        comp.instance.spec().model_name
                    ),
                );
            }
            Box::into_raw(comp) as *mut c_void
        }
        Ok(Err(e)) => fail(e.to_string()),
        Err(_) => fail("internal error while reading the resources".into()),
    }
}

#[unsafe(no_mangle)]
/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` null or from [`fmi2Instantiate`], not used again.
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: the caller's contract: our box, freed once.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

#[unsafe(no_mangle)]
/// `fmi2SetDebugLogging`: informational messages on or off (errors are always logged).
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2SetDebugLogging", |comp| {
        comp.logging_on = logging_on != 0;
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    tolerance_defined: c_int,
    tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2SetupExperiment", |comp| {
        let tol = (tolerance_defined != 0).then_some(tolerance);
        let r = comp.instance.setup_experiment(tol, start_time);
        comp.report("fmi2SetupExperiment", r)
    })
}

#[unsafe(no_mangle)]
/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(
        unsafe { component(c) },
        "fmi2EnterInitializationMode",
        |comp| {
            let r = comp.instance.enter_initialization();
            comp.report("fmi2EnterInitializationMode", r)
        },
    )
}

#[unsafe(no_mangle)]
/// `fmi2ExitInitializationMode`: the parameters are checked here (an invalid one is an
/// `fmi2Error` naming it).
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(
        unsafe { component(c) },
        "fmi2ExitInitializationMode",
        |comp| {
            let r = comp.instance.exit_initialization();
            comp.report("fmi2ExitInitializationMode", r)
        },
    )
}

#[unsafe(no_mangle)]
/// `fmi2Terminate`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2Terminate", |comp| {
        let r = comp.instance.terminate();
        comp.report("fmi2Terminate", r)
    })
}

#[unsafe(no_mangle)]
/// `fmi2Reset`: back to the state after instantiation, the start values restored.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the caller's contract (`c` from fmi2Instantiate).
    with(unsafe { component(c) }, "fmi2Reset", |comp| {
        comp.instance.reset();
        FMI2_OK
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetReal`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` and `value` arrays of `nvr` elements.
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
/// `c` from [`fmi2Instantiate`]; `vr` and `value` arrays of `nvr` elements.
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
/// `c` from [`fmi2Instantiate`]; `vr` and `value` arrays of `nvr` elements.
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

/// A get or set of a type this FMU has no variables of: an error for any value reference.
fn none_of(
    comp: Option<&mut Component>,
    function: &'static str,
    kind: &str,
    nvr: usize,
) -> Fmi2Status {
    with(comp, function, |comp| {
        if nvr == 0 {
            return FMI2_OK;
        }
        comp.log(
            FMI2_ERROR,
            "logStatusError",
            &format!("{function}: this FMU has no {kind} variables"),
        );
        FMI2_ERROR
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetBoolean`: there is no Boolean input or parameter.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    none_of(unsafe { component(c) }, "fmi2SetString", "String", nvr)
}

#[unsafe(no_mangle)]
/// `fmi2GetFMUstate`: a copy of the stepping state (time, inputs, the three pressures).
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `state` a valid pointer (to null or to a state of ours).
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
/// `c` from [`fmi2Instantiate`]; `state` from [`fmi2GetFMUstate`] of this FMU.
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
/// `c` from [`fmi2Instantiate`]; `state` a valid pointer to null or to a state of ours.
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
/// `c` from [`fmi2Instantiate`]; `state` ours; `size` valid.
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
/// `c` from [`fmi2Instantiate`]; `state` ours; `out` an array of `size` bytes.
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
/// `c` from [`fmi2Instantiate`]; `bytes` an array of `size` bytes; `state` valid.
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

#[unsafe(no_mangle)]
/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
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

#[unsafe(no_mangle)]
/// `fmi2SetRealInputDerivatives`: the acceleration `dv/dt` for the next step
/// (`canInterpolateInputs`).
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; the arrays of `nvr` elements.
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`]; `value` valid.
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
/// `c` from [`fmi2Instantiate`].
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
/// `c` from [`fmi2Instantiate`]; `value` valid.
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
/// `c` from [`fmi2Instantiate`].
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_of_the_hosts_become_paths() {
        let p = |u: &str| uri_to_path(u).map(|p| p.display().to_string());
        assert_eq!(
            p("file:///tmp/a/resources").as_deref(),
            Some("/tmp/a/resources")
        );
        assert_eq!(p("file:/tmp/a").as_deref(), Some("/tmp/a"));
        assert_eq!(p("file://localhost/tmp/a").as_deref(), Some("/tmp/a"));
        assert_eq!(
            p("file:///tmp/with%20space/r").as_deref(),
            Some("/tmp/with space/r")
        );
        assert_eq!(
            p("file:///C:/fmu/resources").as_deref(),
            Some("C:/fmu/resources")
        );
        assert_eq!(p("http://example.org/r"), None);
        assert_eq!(p("file://server/share"), None);
        assert_eq!(p("file:///bad%2"), None);
        assert_eq!(p("file:///bad%zz"), None);
    }

    #[test]
    fn instantiation_refuses_another_guid_model_exchange_and_a_missing_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let spec = FmuSpec {
            guid: "{g}".into(),
            model_name: "lin".into(),
            damper: crate::spec::FmuDamper::Linear { c_n_s_m: 1000.0 },
            rtol: 1e-6,
        };
        std::fs::write(
            dir.join(RESOURCE_FILE),
            serde_json::to_string(&spec).unwrap(),
        )
        .unwrap();
        let uri = CString::new(format!("file://{}", dir.display())).unwrap();
        let instantiate = |kind: c_int, guid: &CStr, uri: &CStr| {
            // SAFETY: valid strings, no callbacks.
            unsafe {
                fmi2Instantiate(
                    c"t".as_ptr(),
                    kind,
                    guid.as_ptr(),
                    uri.as_ptr(),
                    std::ptr::null(),
                    0,
                    0,
                )
            }
        };
        assert!(instantiate(FMI2_COSIMULATION, c"{other}", &uri).is_null());
        assert!(instantiate(0, c"{g}", &uri).is_null());
        assert!(instantiate(FMI2_COSIMULATION, c"{g}", c"file:///nonexistent").is_null());
        let c = instantiate(FMI2_COSIMULATION, c"{g}", &uri);
        assert!(!c.is_null());
        // SAFETY: a live instance and valid arrays.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
            let (vr, v) = ([crate::spec::VR_V], [0.5]);
            assert_eq!(fmi2SetReal(c, vr.as_ptr(), 1, v.as_ptr()), FMI2_OK);
            let mut f = [0.0];
            let vf = [crate::spec::VR_F];
            assert_eq!(fmi2GetReal(c, vf.as_ptr(), 1, f.as_mut_ptr()), FMI2_OK);
            assert_eq!(f[0], 500.0);
            // a null array is an error, not a crash
            assert_eq!(
                fmi2GetReal(c, std::ptr::null(), 1, f.as_mut_ptr()),
                FMI2_ERROR
            );
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), FMI2_OK);
            assert_eq!(fmi2DoStep(c, 5.0, 1e-3, 1), FMI2_ERROR);
            let mut t = 0.0;
            assert_eq!(fmi2GetRealStatus(c, 2, &mut t), FMI2_OK);
            assert_eq!(t, 1e-3);
            assert_eq!(fmi2Terminate(c), FMI2_OK);
            fmi2FreeInstance(c);
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1), FMI2_ERROR);
        }
    }

    #[test]
    fn a_bad_resource_is_refused_with_its_kind_and_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let uri = format!("file://{}", dir.display());
        let file = dir.join(RESOURCE_FILE);
        assert!(matches!(
            load_spec("http://host/r", "{g}"),
            Err(FmuError::ResourceUri { uri }) if uri == "http://host/r"
        ));
        let e = load_spec(&uri, "{g}").unwrap_err();
        assert!(
            matches!(&e, FmuError::ReadResource { path, cause }
                if *path == file && cause.kind() == std::io::ErrorKind::NotFound),
            "{e:?}"
        );
        assert!(
            e.to_string().starts_with(&file.display().to_string()),
            "{e}"
        );
        std::fs::write(&file, "{").unwrap();
        assert!(matches!(
            load_spec(&uri, "{g}"),
            Err(FmuError::ResourceJson { .. })
        ));
        let spec = |c_n_s_m: f64| FmuSpec {
            guid: "{g}".into(),
            model_name: "lin".into(),
            damper: crate::spec::FmuDamper::Linear { c_n_s_m },
            rtol: 1e-6,
        };
        std::fs::write(&file, serde_json::to_string(&spec(1000.0)).unwrap()).unwrap();
        let e = load_spec(&uri, "{other}").unwrap_err();
        assert!(
            matches!(&e, FmuError::WrongGuid { guid, found, .. } if guid == "{other}" && found == "{g}"),
            "{e:?}"
        );
        std::fs::write(&file, serde_json::to_string(&spec(-5.0)).unwrap()).unwrap();
        let e = load_spec(&uri, "{g}").unwrap_err();
        assert!(
            matches!(&e, FmuError::ResourceDamper { cause, .. } if cause.value == "-5"),
            "{e:?}"
        );
        assert!(e.to_string().contains(": damper parameter `"), "{e}");
        std::fs::write(&file, serde_json::to_string(&spec(1000.0)).unwrap()).unwrap();
        assert_eq!(load_spec(&uri, "{g}").unwrap(), spec(1000.0));
    }
}
