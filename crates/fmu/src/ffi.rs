//! The FMI 2.0 C functions (`fmi2Functions.h`), exported unmangled from
//! the shared library.
//!
//! Every entry point checks its pointers, converts its arguments and calls
//! the safe [`Instance`] method inside `catch_unwind`: a Rust panic never
//! crosses into the importing tool, it becomes `fmi2Error` with a logged
//! message, like every other failure. The importer's logger receives each
//! message with the format string `"%s"`, so a `%` in a model name is
//! harmless.
//!
//! The module is public so that Rust code (the crate's benchmark,
//! `benches/fmu.rs`) can call the very entry points an importer calls;
//! they are plain `unsafe extern "C"` functions with FMI 2.0's contract.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::error::FmuError;
use crate::instance::{Instance, Kind};
use crate::resources;

/// An instance, as the importer holds it.
pub type fmi2Component = *mut c_void;
/// The importer's pointer passed back to its logger.
pub type fmi2ComponentEnvironment = *mut c_void;
/// A saved FMU state (not supported).
pub type fmi2FMUstate = *mut c_void;
/// A value reference (the position in the variable table).
pub type fmi2ValueReference = u32;
/// FMI 2.0 Real.
pub type fmi2Real = f64;
/// FMI 2.0 Integer.
pub type fmi2Integer = c_int;
/// FMI 2.0 Boolean (0 false, 1 true).
pub type fmi2Boolean = c_int;
/// FMI 2.0 String (a NUL-terminated C string).
pub type fmi2String = *const c_char;
/// A byte of a serialised state.
pub type fmi2Byte = c_char;
/// fmi2OK = 0, fmi2Warning = 1, fmi2Error = 3.
pub type fmi2Status = c_int;

/// `fmi2OK`.
pub const OK: fmi2Status = 0;
/// `fmi2Warning`.
pub const WARNING: fmi2Status = 1;
/// `fmi2Error`.
pub const ERROR: fmi2Status = 3;

type Logger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Logger,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    component_environment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: fmi2Boolean,
    terminate_simulation: fmi2Boolean,
    nominals_of_continuous_states_changed: fmi2Boolean,
    values_of_continuous_states_changed: fmi2Boolean,
    next_event_time_defined: fmi2Boolean,
    next_event_time: fmi2Real,
}

/// What fmi2Component points to.
struct Component {
    name: CString,
    logger: Logger,
    env: fmi2ComponentEnvironment,
    logging: bool,
    instance: Instance,
}

impl Component {
    fn log(&self, status: fmi2Status, category: &CStr, message: &str) {
        let Some(logger) = self.logger else { return };
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's logger with its environment, a printf-style
        // format "%s" and one C string argument, all valid for the call.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
    }

    /// Logs the instance's warnings not logged before (vehicle parameters
    /// outside their plausible range, after a compile), each as
    /// `fmi2Warning` in category `logStatusWarning`.
    fn log_warnings(&mut self) {
        for w in self.instance.take_warnings() {
            self.log(WARNING, c"logStatusWarning", &w);
        }
    }
}

/// Logs through an importer's logger when no component exists yet.
fn log_without_component(functions: *const CallbackFunctions, name: &CStr, message: &str) {
    if functions.is_null() {
        return;
    }
    // SAFETY: checked non-null; the importer passes a valid struct.
    let f = unsafe { &*functions };
    if let Some(logger) = f.logger {
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: as in `Component::log`.
        unsafe {
            logger(
                f.component_environment,
                name.as_ptr(),
                ERROR,
                c"logStatusError".as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f` on the component behind `c`, turning errors and panics into
/// `fmi2Error` with a logged message.
fn with(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance) -> Result<(), FmuError>,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi2Component is a pointer this library returned
    // from fmi2Instantiate and the importer has not freed; FMI 2.0 forbids
    // concurrent calls on one instance.
    let comp = unsafe { &mut *(c as *mut Component) };
    let result = catch_unwind(AssertUnwindSafe(|| f(&mut comp.instance)));
    // A call that compiled (fmi2ExitInitializationMode after parameters
    // were set, ...) may have new warnings.
    if result.is_ok() {
        comp.log_warnings();
    }
    match result {
        Ok(Ok(())) => OK,
        Ok(Err(e)) => {
            comp.log(ERROR, c"logStatusError", &e.to_string());
            ERROR
        }
        Err(p) => {
            comp.instance.fail();
            comp.log(
                ERROR,
                c"logStatusError",
                &format!(
                    "{function}: internal error (a bug in bondsim, please report it): {}",
                    panic_message(&*p)
                ),
            );
            ERROR
        }
    }
}

/// A slice from a C array, empty for `n == 0` (the pointer may then be
/// null).
///
/// # Safety
/// `p` must point to `n` valid values when `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller guarantees n valid values.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` must point to `n` writable values when `n > 0`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller guarantees n writable values.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn null(function: &'static str, what: &str) -> FmuError {
    FmuError::bad(function, format!("{what} is a null pointer"))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    _n: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: see `with`.
    let comp = unsafe { &mut *(c as *mut Component) };
    comp.logging = logging_on != 0;
    OK
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let name: CString = if instance_name.is_null() {
        c"bondsim".to_owned()
    } else {
        // SAFETY: a C string from the importer.
        unsafe { CStr::from_ptr(instance_name) }.to_owned()
    };
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, FmuError> {
        let kind = match fmu_type {
            0 => Kind::ModelExchange,
            1 => Kind::CoSimulation,
            k => {
                return Err(FmuError::bad(
                    "fmi2Instantiate",
                    format!("unknown fmuType {k}"),
                ));
            }
        };
        if resource_location.is_null() {
            return Err(null("fmi2Instantiate", "fmuResourceLocation"));
        }
        // SAFETY: C strings from the importer.
        let location = unsafe { CStr::from_ptr(resource_location) }.to_string_lossy();
        let guid = if guid.is_null() {
            None
        } else {
            // SAFETY: as above.
            Some(
                unsafe { CStr::from_ptr(guid) }
                    .to_string_lossy()
                    .into_owned(),
            )
        };
        let (source, expected) = resources::load(&location)?;
        if let Some(g) = guid
            && g != expected
        {
            return Err(FmuError::Resources {
                location: location.into_owned(),
                message: format!("GUID {g} does not match this FMU's {expected}"),
            });
        }
        Instance::new(source, kind)
    }));
    let message = match result {
        Ok(Ok(instance)) => {
            // SAFETY: `functions`, if non-null, is a valid struct for the
            // lifetime of the instance (FMI 2.0).
            let (logger, env) = match unsafe { functions.as_ref() } {
                Some(f) => (f.logger, f.component_environment),
                None => (None, std::ptr::null_mut()),
            };
            let mut comp = Box::new(Component {
                name,
                logger,
                env,
                logging: logging_on != 0,
                instance,
            });
            // The resources' own values outside their plausible range.
            comp.log_warnings();
            return Box::into_raw(comp) as fmi2Component;
        }
        Ok(Err(e)) => e.to_string(),
        Err(p) => format!("fmi2Instantiate: internal error: {}", panic_message(&*p)),
    };
    log_without_component(functions, &name, &message);
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: a pointer from fmi2Instantiate, freed once (FMI 2.0).
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(c as *mut Component) })
        }));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    _stop_defined: fmi2Boolean,
    _stop: fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetupExperiment", |i| i.setup_experiment(start))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization()
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2ExitInitializationMode", |i| i.exit_initialization())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Terminate", |i| i.terminate())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Reset", |i| i.reset())
}

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $t,
        ) -> fmi2Status {
            const F: &str = stringify!($name);
            with(c, F, |i| {
                // SAFETY: the importer passes arrays of n values.
                let (Some(vr), Some(value)) =
                    (unsafe { slice(vr, n) }, unsafe { slice_mut(value, n) })
                else {
                    i.fail();
                    return Err(null(F, "vr or value"));
                };
                i.$method(vr, value)
            })
        }
    };
}

macro_rules! setter {
    ($name:ident, $t:ty, $method:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $t,
        ) -> fmi2Status {
            const F: &str = stringify!($name);
            with(c, F, |i| {
                // SAFETY: the importer passes arrays of n values.
                let (Some(vr), Some(value)) = (unsafe { slice(vr, n) }, unsafe { slice(value, n) })
                else {
                    i.fail();
                    return Err(null(F, "vr or value"));
                };
                i.$method(vr, value)
            })
        }
    };
}

getter!(fmi2GetReal, fmi2Real, get_real);
getter!(fmi2GetInteger, fmi2Integer, get_integer);
setter!(fmi2SetReal, fmi2Real, set_real);
setter!(fmi2SetInteger, fmi2Integer, set_integer);

macro_rules! no_variables {
    ($name:ident, $t:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            _value: $t,
        ) -> fmi2Status {
            const F: &str = stringify!($name);
            with(c, F, |i| {
                // SAFETY: the importer passes an array of n references.
                let Some(vr) = (unsafe { slice(vr, n) }) else {
                    return Err(null(F, "vr"));
                };
                i.no_variables(F, vr)
            })
        }
    };
}

no_variables!(fmi2GetBoolean, *mut fmi2Boolean);
no_variables!(fmi2SetBoolean, *const fmi2Boolean);
no_variables!(fmi2GetString, *mut fmi2String);
no_variables!(fmi2SetString, *const fmi2String);

fn unsupported(c: fmi2Component, function: &'static str, what: &str) -> fmi2Status {
    let message = format!("{what} (see the capability flags in modelDescription.xml)");
    with(c, function, |_| Err(FmuError::bad(function, message)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2GetFMUstate", "FMU state saving is not supported")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, _s: fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2SetFMUstate", "FMU state saving is not supported")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2FreeFMUstate", "FMU state saving is not supported")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _n: *mut usize,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2SerializedFMUstateSize",
        "FMU state serialisation is not supported",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _b: *mut fmi2Byte,
    _n: usize,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2SerializeFMUstate",
        "FMU state serialisation is not supported",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    _b: *const fmi2Byte,
    _n: usize,
    _s: *mut fmi2FMUstate,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2DeSerializeFMUstate",
        "FMU state serialisation is not supported",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _u: *const fmi2ValueReference,
    _nu: usize,
    _k: *const fmi2ValueReference,
    _nk: usize,
    _dk: *const fmi2Real,
    _du: *mut fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "directional derivatives are not provided",
    )
}

// ---- Model Exchange ----

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2EnterEventMode";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        i.enter_event_mode()
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    info: *mut EventInfo,
) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        // SAFETY: a struct the importer owns, checked non-null.
        let Some(info) = (unsafe { info.as_mut() }) else {
            i.fail();
            return Err(null(F, "fmi2EventInfo"));
        };
        i.new_discrete_states()?;
        *info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2EnterContinuousTimeMode";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        i.enter_continuous_time_mode()
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        if enter_event_mode.is_null() || terminate.is_null() {
            i.fail();
            return Err(null(F, "enterEventMode or terminateSimulation"));
        }
        i.completed_integrator_step()?;
        // SAFETY: checked non-null, owned by the importer.
        unsafe {
            *enter_event_mode = 0;
            *terminate = 0;
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status {
    const F: &str = "fmi2SetTime";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        i.set_time(t)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    n: usize,
) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        // SAFETY: the importer passes n values.
        let Some(x) = (unsafe { slice(x, n) }) else {
            i.fail();
            return Err(null(F, "x"));
        };
        i.set_states(x)
    })
}

macro_rules! me_vector {
    ($name:ident, $method:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            out: *mut fmi2Real,
            n: usize,
        ) -> fmi2Status {
            const F: &str = stringify!($name);
            with(c, F, |i| {
                i.check_kind(F, Kind::ModelExchange)?;
                // SAFETY: the importer passes room for n values.
                let Some(out) = (unsafe { slice_mut(out, n) }) else {
                    i.fail();
                    return Err(null(F, "the output array"));
                };
                i.$method(out)
            })
        }
    };
}

me_vector!(fmi2GetDerivatives, get_derivatives);
me_vector!(fmi2GetContinuousStates, get_states);
me_vector!(fmi2GetNominalsOfContinuousStates, get_nominals);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    _z: *mut fmi2Real,
    n: usize,
) -> fmi2Status {
    const F: &str = "fmi2GetEventIndicators";
    with(c, F, |i| {
        i.check_kind(F, Kind::ModelExchange)?;
        i.get_event_indicators(n)
    })
}

// ---- Co-Simulation ----

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    if n == 0 {
        return with(c, "fmi2SetRealInputDerivatives", |_| Ok(()));
    }
    unsupported(
        c,
        "fmi2SetRealInputDerivatives",
        "input derivatives are not used (canInterpolateInputs = false)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    if n == 0 {
        return with(c, "fmi2GetRealOutputDerivatives", |_| Ok(()));
    }
    unsupported(
        c,
        "fmi2GetRealOutputDerivatives",
        "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2DoStep";
    with(c, F, |i| {
        i.check_kind(F, Kind::CoSimulation)?;
        i.do_step(t, h)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsupported(
        c,
        "fmi2CancelStep",
        "fmi2DoStep never returns fmi2Pending, so there is nothing to cancel",
    )
}

macro_rules! status {
    ($name:ident, $t:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            _kind: c_int,
            _value: *mut $t,
        ) -> fmi2Status {
            unsupported(
                c,
                stringify!($name),
                "asynchronous status queries are not supported (fmi2DoStep is synchronous)",
            )
        }
    };
}

status!(fmi2GetStatus, fmi2Status);
status!(fmi2GetRealStatus, fmi2Real);
status!(fmi2GetIntegerStatus, fmi2Integer);
status!(fmi2GetBooleanStatus, fmi2Boolean);
status!(fmi2GetStringStatus, fmi2String);
