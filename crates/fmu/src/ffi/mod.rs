//! The FMI 2.0 Co-Simulation C functions (`fmi2Functions.h` of the standard), each a thin
//! shell over [`Instance`]: it checks the host's pointers, catches any panic (a panic never
//! unwinds into the host: it becomes `fmi2Fatal` with a message), reports every error through
//! the host's logger with the instance's name, and returns the status.
//!
//! Model Exchange is not provided (`fmi2Instantiate` refuses it); nor are directional
//! derivatives or output derivatives (the model description says so).
#![allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use crate::instance::{FmuError, Instance};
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

// The functions of the standard's other sections, each in its file (their C symbols are
// `fmi2…` whichever module holds them).
pub mod fmu_state;
pub mod step;
pub mod variables;

#[cfg(test)]
mod tests;
