//! The exported FMI 3.0 functions: all of `fmi3Functions.h` (v3.0.2), also those of
//! capabilities this FMU does not have (clocks, Scheduled Execution, Configuration Mode, the
//! types it has no variable of), which answer with a message and fmi3Error rather than being
//! missing (importers bind every symbol). Each is a thin wrapper: FMI 3.0's state table
//! ([`super::state_table`]), pointer checks, C arrays to slices, the call inside
//! `catch_unwind`, the result as a status; the work is the model layer's, through
//! [`Instance3`].

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
#![deny(unsafe_op_in_unsafe_fn)]

use super::instance::Instance3;
use super::log::Fmi3Logger;
use super::state_table::{check, Func};
use super::types::*;
use super::variables::View;
use crate::c_abi::fmu_state::{
    deserialize_fmu_state, free_fmu_state, get_fmu_state, serialize_fmu_state,
    serialized_fmu_state_size, set_fmu_state,
};
use crate::c_abi::{free_handle, slice, slice_mut, with_handle};
use crate::fmu::base::{Interface, Mode, Res, Status};
use crate::fmu::continuous;
use crate::fmu::faces::ModelInstance;
use crate::fmu::log::Category;
use crate::fmu::registry;
use std::ffi::{c_char, CStr};
use std::panic::catch_unwind;

/// Runs `body` on the instance behind `c` once FMI 3.0's state table allows `f` in its state
/// ([`check`]), catching panics.
///
/// # Safety
/// `c` must be NULL or a pointer returned by an `fmi3Instantiate…` of this library and not
/// yet freed, used by one thread at a time.
unsafe fn with_instance(
    c: fmi3Instance,
    f: Func,
    body: impl FnOnce(&mut Instance3) -> Res,
) -> fmi3Status {
    let checked = |inst: &mut Instance3| {
        check(inst.slave().core_mut(), f)?;
        body(inst)
    };
    // SAFETY: by the contract above; an fmi2Component is refused by its tag.
    unsafe { with_handle(c as *mut Instance3, f.name(), f == Func::Reset, checked) }.into()
}

fn null_argument(inst: &mut Instance3, f: &str, what: &str) -> Res {
    inst.null_argument(f, what)
}

/// Enters a mode of Model Exchange (the table has allowed it), with the call's trace.
fn enter(inst: &mut Instance3, f: Func, mode: Mode) -> Res {
    let core = inst.slave().core_mut();
    core.trace(format_args!("{}()", f.name()));
    core.set_state(mode);
    Ok(Status::Ok)
}

/// The C string behind an `fmi3String` argument, if not NULL.
///
/// # Safety
/// `p` must be NULL or a NUL-terminated string valid during the call.
unsafe fn c_str<'a>(p: fmi3String) -> Option<&'a CStr> {
    // SAFETY: by the contract above.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// `fmi3GetVersion`: "3.0".
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    fmi3Version.as_ptr()
}

/// The FMI 3.0 view and the FMI 2.0 GUID of the model whose instantiation token this is. The
/// view is built for each instance and freed with it: the library keeps no allocation of its
/// own alive between instances (so a loaded and unloaded FMU leaves nothing behind).
fn view_of_token(token: &[u8]) -> Option<(View, &'static str)> {
    use crate::fmu::{bridge, track, vehicle};
    if token == vehicle::variables::INSTANTIATION_TOKEN.as_bytes() {
        let v = View::new(
            &vehicle::variables::variables(),
            vehicle::variables::extras(),
        );
        Some((v, vehicle::GUID))
    } else if let Some(b) = bridge::Variant::ALL
        .into_iter()
        .find(|b| token == b.instantiation_token().as_bytes())
    {
        Some((View::new(&b.variables(), b.extras()), b.guid()))
    } else if token == track::variables::INSTANTIATION_TOKEN.as_bytes() {
        let v = View::new(&track::variables::variables(), track::variables::extras());
        Some((v, track::GUID))
    } else {
        None
    }
}

/// Logs through an FMI 3.0 logger before an instance exists.
fn early_log(env: fmi3InstanceEnvironment, logger: Option<fmi3LogMessageCallback>, msg: &str) {
    if let Some(logger) = logger {
        let text = super::instance::c_message(msg);
        // SAFETY: the importer's fmi3LogMessageCallback with its environment; the category
        // and message are NUL-terminated and alive during the call.
        unsafe {
            logger(
                env,
                fmi3Status::fmi3Error,
                c"logStatusError".as_ptr(),
                text.as_ptr(),
            )
        };
    }
}

/// The shared part of both instantiate functions.
///
/// # Safety
/// The strings are NULL or NUL-terminated and valid during the call.
unsafe fn instantiate(
    f: &str,
    interface: Interface,
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    loggingOn: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: Option<fmi3LogMessageCallback>,
    warnings: &[String],
) -> fmi3Instance {
    // SAFETY: NULL or valid strings (contract above).
    let (name, token) = unsafe { (c_str(instanceName), c_str(instantiationToken)) };
    let Some(name) = name.filter(|n| !n.is_empty()) else {
        early_log(env, logger, &format!("{f}: missing or empty instance name"));
        return std::ptr::null_mut();
    };
    let Some((view, guid)) = token.and_then(|t| view_of_token(t.to_bytes())) else {
        let given = token.map_or("NULL".into(), |t| t.to_string_lossy().into_owned());
        use crate::fmu::{bridge, track, vehicle};
        let mut known = vec![format!(
            "RailVehicle {}",
            vehicle::variables::INSTANTIATION_TOKEN
        )];
        for b in bridge::Variant::ALL {
            known.push(format!(
                "{} {}",
                b.model_identifier(),
                b.instantiation_token()
            ));
        }
        known.push(format!(
            "RailTrack {}",
            track::variables::INSTANTIATION_TOKEN
        ));
        early_log(
            env,
            logger,
            &format!(
                "{f}: instantiationToken {given} is none of this library's models' ({})",
                known.join(", ")
            ),
        );
        return std::ptr::null_mut();
    };
    let target = Box::new(Fmi3Logger {
        environment: env,
        logger,
    });
    let mut model = match registry::instantiate(
        f,
        guid.as_bytes(),
        interface,
        name.to_owned(),
        target,
        loggingOn != fmi3False,
    ) {
        Ok(m) => m,
        Err(msg) => {
            early_log(env, logger, &msg);
            return std::ptr::null_mut();
        }
    };
    let id = model.model_identifier();
    let core = model.slave().core_mut();
    // The input derivatives are variables here (`der(…)` inputs): they keep their values.
    core.hold_input_derivatives = true;
    for w in warnings {
        core.log(Status::Warning, Category::Warning, format_args!("{f}: {w}"));
    }
    core.log(
        Status::Ok,
        Category::Calls,
        format_args!(
            "{f}(instanceName = {name:?}, loggingOn = {loggingOn}): {id}, {}",
            interface.name()
        ),
    );
    Box::into_raw(Box::new(Instance3::new(model, Box::new(view)))) as fmi3Instance
}

/// `fmi3InstantiateModelExchange`.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    catch_unwind(|| {
        // SAFETY: NULL or valid strings (FMI contract).
        unsafe {
            instantiate(
                "fmi3InstantiateModelExchange",
                Interface::ModelExchange,
                instanceName,
                instantiationToken,
                loggingOn,
                instanceEnvironment,
                logMessage,
                &[],
            )
        }
    })
    .unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateCoSimulation`. This FMU has no event mode and no intermediate update:
/// `eventModeUsed = true` is refused (NULL, after logging why), required intermediate
/// variables are answered with a warning, `earlyReturnAllowed` is never used.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    catch_unwind(|| {
        if eventModeUsed != fmi3False {
            // FMI 3.0.2 §4.2.1: an FMU without Co-Simulation's Event Mode (hasEventMode =
            // false) cannot be instantiated with eventModeUsed = true.
            early_log(
                instanceEnvironment,
                logMessage,
                "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event \
                 mode in Co-Simulation (hasEventMode = false): instantiate with \
                 eventModeUsed = false",
            );
            return std::ptr::null_mut();
        }
        let mut warnings = Vec::new();
        if nRequiredIntermediateVariables > 0 {
            warnings.push(format!(
                "{nRequiredIntermediateVariables} required intermediate variables ignored: \
                 this FMU has no intermediate update (providesIntermediateUpdate = false)"
            ));
        }
        // SAFETY: NULL or valid strings (FMI contract).
        unsafe {
            instantiate(
                "fmi3InstantiateCoSimulation",
                Interface::CoSimulation,
                instanceName,
                instantiationToken,
                loggingOn,
                instanceEnvironment,
                logMessage,
                &warnings,
            )
        }
    })
    .unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateScheduledExecution`: not provided (NULL, after logging why).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(|| {
        early_log(
            instanceEnvironment,
            logMessage,
            "fmi3InstantiateScheduledExecution: this FMU provides Model Exchange and \
             Co-Simulation only (no <ScheduledExecution>)",
        )
    });
    std::ptr::null_mut()
}

/// `fmi3FreeInstance` (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: NULL or made by fmi3Instantiate… and not yet freed (FMI contract).
    unsafe { free_handle(instance as *mut Instance3) }
}

/// `fmi3SetDebugLogging`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: the importer passes nCategories valid pointers (NULL array refused).
        let Some(cats) = (unsafe { slice(categories, nCategories) }) else {
            return null_argument(inst, "fmi3SetDebugLogging", "categories");
        };
        let mut names: Vec<&[u8]> = Vec::with_capacity(cats.len());
        for &p in cats {
            // SAFETY: NULL or a NUL-terminated string valid during the call.
            match unsafe { c_str(p) } {
                Some(s) => names.push(s.to_bytes()),
                None => return null_argument(inst, "fmi3SetDebugLogging", "a category"),
            }
        }
        inst.slave()
            .core_mut()
            .set_debug_logging(loggingOn != fmi3False, &names)
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::SetDebugLogging, body) }
}

/// `fmi3EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    let tol = (toleranceDefined != fmi3False).then_some(tolerance);
    let stop = (stopTimeDefined != fmi3False).then_some(stopTime);
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::EnterInitializationMode, |inst| {
            inst.enter_initialization_mode(tol, startTime, stop)
        })
    }
}

/// `fmi3ExitInitializationMode`: Co-Simulation enters Step Mode, Model Exchange Event Mode.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::ExitInitializationMode, |inst| {
            inst.slave().exit_initialization_mode()
        })
    }
}

/// `fmi3EnterEventMode` (Model Exchange; Co-Simulation has no event mode here).
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::EnterEventMode, |inst| {
            enter(inst, Func::EnterEventMode, Mode::EventMode)
        })
    }
}

/// `fmi3Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::Terminate, |inst| {
            inst.slave().core_mut().terminate()
        })
    }
}

/// `fmi3Reset`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::Reset, |inst| inst.slave().reset()) }
}

/// A getter: `(instance, vrs, nvr, values, nValues)` → `$method(vrs, values)`.
macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $t:ty, $method:ident, $func:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $t,
            nValues: usize,
        ) -> fmi3Status {
            let body = |inst: &mut Instance3| {
                // SAFETY: arrays of nValueReferences / nValues elements (NULL refused).
                let args = unsafe {
                    (
                        slice(valueReferences, nValueReferences),
                        slice_mut(values, nValues),
                    )
                };
                match args {
                    (Some(vr), Some(v)) => inst.$method(vr, v),
                    _ => null_argument(inst, stringify!($name), "valueReferences or values"),
                }
            };
            // SAFETY: NULL or an instance of this library (FMI contract).
            unsafe { with_instance(instance, $func, body) }
        }
    };
}

/// A setter: `(instance, vrs, nvr, values, nValues)` → `$method(vrs, values)`.
macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $t:ty, $method:ident, $func:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $t,
            nValues: usize,
        ) -> fmi3Status {
            let body = |inst: &mut Instance3| {
                // SAFETY: arrays of nValueReferences / nValues elements (NULL refused).
                let args = unsafe {
                    (
                        slice(valueReferences, nValueReferences),
                        slice(values, nValues),
                    )
                };
                match args {
                    (Some(vr), Some(v)) => inst.$method(vr, v),
                    _ => null_argument(inst, stringify!($name), "valueReferences or values"),
                }
            };
            // SAFETY: NULL or an instance of this library (FMI contract).
            unsafe { with_instance(instance, $func, body) }
        }
    };
}

/// A getter or setter of a type this FMU has no variables of.
macro_rules! no_type {
    ($(#[$doc:meta])* $name:ident, $t:ty, $func:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: $t,
            _nValues: usize,
        ) -> fmi3Status {
            let body = |inst: &mut Instance3| {
                // SAFETY: an array of nValueReferences elements (NULL refused).
                match unsafe { slice(valueReferences, nValueReferences) } {
                    Some(vr) => inst.no_such_type(stringify!($name), vr),
                    None => null_argument(inst, stringify!($name), "valueReferences"),
                }
            };
            // SAFETY: NULL or an instance of this library (FMI contract).
            unsafe { with_instance(instance, $func, body) }
        }
    };
}

getter!(
    /// `fmi3GetFloat64`: an array gives all its values, `time` (value reference 0) the time.
    fmi3GetFloat64, f64, get_float64, Func::GetFloat64
);
setter!(
    /// `fmi3SetFloat64`.
    fmi3SetFloat64, f64, set_float64, Func::SetFloat64
);
getter!(
    /// `fmi3GetInt32`.
    fmi3GetInt32, i32, get_int32, Func::GetInt32
);
setter!(
    /// `fmi3SetInt32`.
    fmi3SetInt32, i32, set_int32, Func::SetInt32
);
getter!(
    /// `fmi3GetInt64`: the enumerations.
    fmi3GetInt64, i64, get_int64, Func::GetInt64
);
setter!(
    /// `fmi3SetInt64`: the enumerations.
    fmi3SetInt64, i64, set_int64, Func::SetInt64
);
getter!(
    /// `fmi3GetBoolean`.
    fmi3GetBoolean, fmi3Boolean, get_boolean, Func::GetBoolean
);
setter!(
    /// `fmi3SetBoolean` (the Boolean variables are outputs).
    fmi3SetBoolean, fmi3Boolean, set_boolean, Func::SetBoolean
);
getter!(
    /// `fmi3GetString`: the strings belong to the instance.
    fmi3GetString, fmi3String, get_string, Func::GetString
);

/// `fmi3SetString`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3String,
    nValues: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: arrays of nValueReferences / nValues elements (NULL refused).
        let args = unsafe {
            (
                slice(valueReferences, nValueReferences),
                slice(values, nValues),
            )
        };
        let (Some(vr), Some(v)) = args else {
            return null_argument(inst, "fmi3SetString", "valueReferences or values");
        };
        // SAFETY: each string is NULL or NUL-terminated and valid during the call.
        let strings: Vec<Option<&CStr>> = v.iter().map(|&p| unsafe { c_str(p) }).collect();
        inst.set_string(vr, &strings)
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::SetString, body) }
}

no_type!(
    /// `fmi3GetFloat32`: no Float32 variables.
    fmi3GetFloat32, *mut f32, Func::GetFloat32
);
no_type!(
    /// `fmi3SetFloat32`: no Float32 variables.
    fmi3SetFloat32, *const f32, Func::SetFloat32
);
no_type!(
    /// `fmi3GetInt8`: no Int8 variables.
    fmi3GetInt8, *mut i8, Func::GetInt8
);
no_type!(
    /// `fmi3SetInt8`: no Int8 variables.
    fmi3SetInt8, *const i8, Func::SetInt8
);
no_type!(
    /// `fmi3GetUInt8`: no UInt8 variables.
    fmi3GetUInt8, *mut u8, Func::GetUInt8
);
no_type!(
    /// `fmi3SetUInt8`: no UInt8 variables.
    fmi3SetUInt8, *const u8, Func::SetUInt8
);
no_type!(
    /// `fmi3GetInt16`: no Int16 variables.
    fmi3GetInt16, *mut i16, Func::GetInt16
);
no_type!(
    /// `fmi3SetInt16`: no Int16 variables.
    fmi3SetInt16, *const i16, Func::SetInt16
);
no_type!(
    /// `fmi3GetUInt16`: no UInt16 variables.
    fmi3GetUInt16, *mut u16, Func::GetUInt16
);
no_type!(
    /// `fmi3SetUInt16`: no UInt16 variables.
    fmi3SetUInt16, *const u16, Func::SetUInt16
);
no_type!(
    /// `fmi3GetUInt32`: no UInt32 variables.
    fmi3GetUInt32, *mut u32, Func::GetUInt32
);
no_type!(
    /// `fmi3SetUInt32`: no UInt32 variables.
    fmi3SetUInt32, *const u32, Func::SetUInt32
);
no_type!(
    /// `fmi3GetUInt64`: no UInt64 variables.
    fmi3GetUInt64, *mut u64, Func::GetUInt64
);
no_type!(
    /// `fmi3SetUInt64`: no UInt64 variables.
    fmi3SetUInt64, *const u64, Func::SetUInt64
);

/// `fmi3GetBinary`: no Binary variables.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *mut usize,
    _values: *mut fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: an array of nValueReferences elements (NULL refused).
        match unsafe { slice(valueReferences, nValueReferences) } {
            Some(vr) => inst.no_such_type("fmi3GetBinary", vr),
            None => null_argument(inst, "fmi3GetBinary", "valueReferences"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::GetBinary, body) }
}

/// `fmi3SetBinary`: no Binary variables.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *const usize,
    _values: *const fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: an array of nValueReferences elements (NULL refused).
        match unsafe { slice(valueReferences, nValueReferences) } {
            Some(vr) => inst.no_such_type("fmi3SetBinary", vr),
            None => null_argument(inst, "fmi3SetBinary", "valueReferences"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::SetBinary, body) }
}

/// A function of a capability this FMU does not have: fmi3Error with a message.
macro_rules! not_provided {
    ($(#[$doc:meta])* $name:ident / $func:ident ( $($arg:ident : $t:ty),* ), $why:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance $(, $arg: $t)*) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: NULL or an instance of this library (FMI contract).
            unsafe {
                with_instance(instance, Func::$func, |inst| {
                    inst.not_provided(stringify!($name), $why)
                })
            }
        }
    };
}

const NO_CLOCKS: &str = "this FMU has no clocks";
const NO_CONFIGURATION: &str = "this FMU has no tunable structural parameters (every parameter \
                                is fixed: set it before fmi3EnterInitializationMode)";

not_provided!(
    /// `fmi3GetClock`: no clocks.
    fmi3GetClock / GetClock(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                 values: *mut fmi3Clock),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3SetClock`: no clocks.
    fmi3SetClock / SetClock(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                 values: *const fmi3Clock),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3GetIntervalDecimal`: no clocks.
    fmi3GetIntervalDecimal / GetIntervalDecimal(valueReferences: *const fmi3ValueReference,
                           nValueReferences: usize, intervals: *mut f64,
                           qualifiers: *mut fmi3IntervalQualifier),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3GetIntervalFraction`: no clocks.
    fmi3GetIntervalFraction / GetIntervalFraction(valueReferences: *const fmi3ValueReference,
                            nValueReferences: usize, counters: *mut u64,
                            resolutions: *mut u64, qualifiers: *mut fmi3IntervalQualifier),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3GetShiftDecimal`: no clocks.
    fmi3GetShiftDecimal / GetShiftDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                        shifts: *mut f64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3GetShiftFraction`: no clocks.
    fmi3GetShiftFraction / GetShiftFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                         counters: *mut u64, resolutions: *mut u64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3SetIntervalDecimal`: no clocks.
    fmi3SetIntervalDecimal / SetIntervalDecimal(valueReferences: *const fmi3ValueReference,
                           nValueReferences: usize, intervals: *const f64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3SetIntervalFraction`: no clocks.
    fmi3SetIntervalFraction / SetIntervalFraction(valueReferences: *const fmi3ValueReference,
                            nValueReferences: usize, counters: *const u64,
                            resolutions: *const u64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3SetShiftDecimal`: no clocks.
    fmi3SetShiftDecimal / SetShiftDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                        shifts: *const f64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3SetShiftFraction`: no clocks.
    fmi3SetShiftFraction / SetShiftFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                         counters: *const u64, resolutions: *const u64),
    NO_CLOCKS
);
not_provided!(
    /// `fmi3ActivateModelPartition`: no Scheduled Execution.
    fmi3ActivateModelPartition / ActivateModelPartition(clockReference: fmi3ValueReference, activationTime: f64),
    "this FMU has no Scheduled Execution"
);
not_provided!(
    /// `fmi3EnterConfigurationMode`: no tunable structural parameters.
    fmi3EnterConfigurationMode / EnterConfigurationMode(),
    NO_CONFIGURATION
);
not_provided!(
    /// `fmi3ExitConfigurationMode`: no tunable structural parameters.
    fmi3ExitConfigurationMode / ExitConfigurationMode(),
    NO_CONFIGURATION
);
not_provided!(
    /// `fmi3EvaluateDiscreteStates`: no clocked or event-mode partitions
    /// (`providesEvaluateDiscreteStates = false`).
    fmi3EvaluateDiscreteStates / EvaluateDiscreteStates(),
    "providesEvaluateDiscreteStates = false: this FMU has no discrete states to evaluate \
     outside Model Exchange's event mode"
);
not_provided!(
    /// `fmi3EnterStepMode`: Co-Simulation has no event mode here, so Step Mode is entered by
    /// `fmi3ExitInitializationMode`.
    fmi3EnterStepMode / EnterStepMode(),
    "this FMU has no event mode in Co-Simulation (hasEventMode = false): \
     fmi3ExitInitializationMode enters Step Mode"
);
not_provided!(
    /// `fmi3GetNumberOfVariableDependencies`: the dependencies are in `<ModelStructure>`.
    fmi3GetNumberOfVariableDependencies / GetNumberOfVariableDependencies(valueReference: fmi3ValueReference,
                                        nDependencies: *mut usize),
    "the dependencies are declared in modelDescription.xml (<ModelStructure>), not at run time"
);
not_provided!(
    /// `fmi3GetVariableDependencies`: the dependencies are in `<ModelStructure>`.
    fmi3GetVariableDependencies / GetVariableDependencies(dependent: fmi3ValueReference,
                                elementIndicesOfDependent: *mut usize,
                                independents: *mut fmi3ValueReference,
                                elementIndicesOfIndependents: *mut usize,
                                dependencyKinds: *mut fmi3DependencyKind,
                                nDependencies: usize),
    "the dependencies are declared in modelDescription.xml (<ModelStructure>), not at run time"
);

/// `fmi3GetFMUState`: as FMI 2.0's.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the pointer is the importer's (FMI contract).
    unsafe {
        with_instance(instance, Func::GetFMUState, |inst| {
            get_fmu_state(inst.slave(), FMUState)
        })
    }
}

/// `fmi3SetFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the state is NULL or ours (FMI contract).
    unsafe {
        with_instance(instance, Func::SetFMUState, |inst| {
            set_fmu_state(inst.slave(), FMUState)
        })
    }
}

/// `fmi3FreeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the pointer is the importer's (FMI contract).
    unsafe {
        with_instance(instance, Func::FreeFMUState, |inst| {
            free_fmu_state(inst.slave(), FMUState)
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the pointers are the importer's.
    unsafe {
        with_instance(instance, Func::SerializedFMUStateSize, |inst| {
            serialized_fmu_state_size(inst.slave(), FMUState, size)
        })
    }
}

/// `fmi3SerializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the pointers are the importer's.
    unsafe {
        with_instance(instance, Func::SerializeFMUState, |inst| {
            serialize_fmu_state(inst.slave(), FMUState, serializedState as *mut _, size)
        })
    }
}

/// `fmi3DeserializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: NULL or an instance of this library; the pointers are the importer's.
    unsafe {
        with_instance(instance, Func::DeserializeFMUState, |inst| {
            deserialize_fmu_state(inst.slave(), serializedState as *const _, size, FMUState)
        })
    }
}

/// The four arrays of a derivative call.
type DerivativeBody = fn(&mut Instance3, &[u32], &[u32], &[f64], &mut [f64]) -> Res;

/// The shared body of the two derivative functions.
///
/// # Safety
/// The arrays have the lengths given (FMI contract).
unsafe fn derivative(
    instance: fmi3Instance,
    func: Func,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
    run: DerivativeBody,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: arrays of the lengths given (NULL refused).
        let arrays = unsafe {
            (
                slice(unknowns, nUnknowns),
                slice(knowns, nKnowns),
                slice(seed, nSeed),
                slice_mut(sensitivity, nSensitivity),
            )
        };
        match arrays {
            (Some(u), Some(k), Some(s), Some(out)) => run(inst, u, k, s, out),
            _ => null_argument(inst, func.name(), "an array argument"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, func, body) }
}

/// `fmi3GetDirectionalDerivative`: exact (the model's matrices).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    // SAFETY: the importer's arrays with their lengths (FMI contract).
    unsafe {
        derivative(
            instance,
            Func::GetDirectionalDerivative,
            unknowns,
            nUnknowns,
            knowns,
            nKnowns,
            seed,
            nSeed,
            sensitivity,
            nSensitivity,
            |i, u, k, s, o| i.directional_derivative(u, k, s, o),
        )
    }
}

/// `fmi3GetAdjointDerivative`: exact (the transposed Jacobian).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    // SAFETY: the importer's arrays with their lengths (FMI contract).
    unsafe {
        derivative(
            instance,
            Func::GetAdjointDerivative,
            unknowns,
            nUnknowns,
            knowns,
            nKnowns,
            seed,
            nSeed,
            sensitivity,
            nSensitivity,
            |i, u, k, s, o| i.adjoint_derivative(u, k, s, o),
        )
    }
}

/// `fmi3GetOutputDerivatives`: exact first and second derivatives (maxOutputDerivativeOrder
/// = 2), as FMI 2.0's `fmi2GetRealOutputDerivatives`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    orders: *const i32,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: arrays of nValueReferences / nValues elements (NULL refused).
        let args = unsafe {
            (
                slice(valueReferences, nValueReferences),
                slice(orders, nValueReferences),
                slice_mut(values, nValues),
            )
        };
        match args {
            (Some(vr), Some(o), Some(v)) => inst.output_derivatives(vr, o, v),
            _ => null_argument(
                inst,
                "fmi3GetOutputDerivatives",
                "valueReferences, orders or values",
            ),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::GetOutputDerivatives, body) }
}

/// Writes a Boolean result if the pointer is not NULL.
///
/// # Safety
/// `p` is NULL or points to the importer's writable `fmi3Boolean`.
unsafe fn put<T>(p: *mut T, v: T) {
    // SAFETY: by the contract above.
    if let Some(p) = unsafe { p.as_mut() } {
        *p = v;
    }
}

/// `fmi3DoStep`: one exact step; never an event, a request to stop or an early return;
/// `lastSuccessfulTime` is the time reached (the step's start if it failed).
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        let (r, reached) = inst.do_step(currentCommunicationPoint, communicationStepSize);
        // SAFETY: each pointer is NULL or the importer's writable variable.
        unsafe {
            put(eventHandlingNeeded, fmi3False);
            put(terminateSimulation, fmi3False);
            put(earlyReturn, fmi3False);
            put(lastSuccessfulTime, reached);
        }
        r
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::DoStep, body) }
}

/// `fmi3UpdateDiscreteStates` (Model Exchange's event iteration: one iteration suffices).
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        let r = continuous::new_discrete_states(inst.slave());
        // One iteration always suffices, no time event is pending, the continuous states and
        // their nominals do not change at an event.
        // SAFETY: each pointer is NULL or the importer's writable variable.
        unsafe {
            put(discreteStatesNeedUpdate, fmi3False);
            put(terminateSimulation, fmi3False);
            put(nominalsOfContinuousStatesChanged, fmi3False);
            put(valuesOfContinuousStatesChanged, fmi3False);
            put(nextEventTimeDefined, fmi3False);
            put(nextEventTime, 0.0);
        }
        r
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::UpdateDiscreteStates, body) }
}

/// `fmi3EnterContinuousTimeMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::EnterContinuousTimeMode, |inst| {
            enter(
                inst,
                Func::EnterContinuousTimeMode,
                Mode::ContinuousTimeMode,
            )
        })
    }
}

/// `fmi3CompletedIntegratorStep`: never an event or a stop (`needsCompletedIntegratorStep =
/// false`).
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    let body = |_: &mut Instance3| {
        let _ = noSetFMUStatePriorToCurrentPoint;
        // No step events (needsCompletedIntegratorStep = false): never an event or a stop.
        // SAFETY: each pointer is NULL or the importer's writable variable.
        unsafe {
            put(enterEventMode, fmi3False);
            put(terminateSimulation, fmi3False);
        }
        Ok(Status::Ok)
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::CompletedIntegratorStep, body) }
}

/// `fmi3SetTime`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(instance, Func::SetTime, |inst| {
            continuous::set_time(inst.slave(), time)
        })
    }
}

/// `fmi3SetContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: an array of nContinuousStates values (NULL refused).
        match unsafe { slice(continuousStates, nContinuousStates) } {
            Some(x) => continuous::set_continuous_states(inst.slave(), x),
            None => null_argument(inst, "fmi3SetContinuousStates", "continuousStates"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, Func::SetContinuousStates, body) }
}

/// An ME function filling an array of `n` values.
///
/// # Safety
/// `p` points to `n` writable values (NULL refused).
unsafe fn me_array(
    instance: fmi3Instance,
    f: Func,
    name: &'static str,
    p: *mut f64,
    n: usize,
    run: fn(&mut dyn ModelInstance, &mut [f64]) -> Res,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        // SAFETY: an array of n values (NULL refused).
        match unsafe { slice_mut(p, n) } {
            Some(x) => run(inst.slave(), x),
            None => null_argument(inst, name, "the array"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, f, body) }
}

/// `fmi3GetContinuousStateDerivatives`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    // SAFETY: the importer's array of nContinuousStates values.
    unsafe {
        me_array(
            instance,
            Func::GetContinuousStateDerivatives,
            "fmi3GetContinuousStateDerivatives",
            derivatives,
            nContinuousStates,
            continuous::get_derivatives,
        )
    }
}

/// `fmi3GetEventIndicators`: the wheel loads (RailVehicle; RailBridge has none).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: usize,
) -> fmi3Status {
    // SAFETY: the importer's array of nEventIndicators values.
    unsafe {
        me_array(
            instance,
            Func::GetEventIndicators,
            "fmi3GetEventIndicators",
            eventIndicators,
            nEventIndicators,
            continuous::get_event_indicators,
        )
    }
}

/// `fmi3GetContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    // SAFETY: the importer's array of nContinuousStates values.
    unsafe {
        me_array(
            instance,
            Func::GetContinuousStates,
            "fmi3GetContinuousStates",
            continuousStates,
            nContinuousStates,
            continuous::get_continuous_states,
        )
    }
}

/// `fmi3GetNominalsOfContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    // SAFETY: the importer's array of nContinuousStates values.
    unsafe {
        me_array(
            instance,
            Func::GetNominalsOfContinuousStates,
            "fmi3GetNominalsOfContinuousStates",
            nominals,
            nContinuousStates,
            continuous::get_nominals,
        )
    }
}

/// A count of the model (states, event indicators), written to `*out`.
///
/// # Safety
/// `out` is NULL (refused) or the importer's writable `size_t`.
unsafe fn count(
    instance: fmi3Instance,
    f: Func,
    name: &'static str,
    out: *mut usize,
    n: fn(&dyn ModelInstance) -> usize,
) -> fmi3Status {
    let body = |inst: &mut Instance3| {
        let value = n(inst.slave());
        // SAFETY: NULL (refused) or the importer's writable size_t.
        match unsafe { out.as_mut() } {
            Some(o) => {
                *o = value;
                Ok(Status::Ok)
            }
            None => null_argument(inst, name, "the result pointer"),
        }
    };
    // SAFETY: NULL or an instance of this library (FMI contract).
    unsafe { with_instance(instance, f, body) }
}

/// `fmi3GetNumberOfContinuousStates` (fixed: 48 for RailVehicle, 200 for RailBridge).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    nContinuousStates: *mut usize,
) -> fmi3Status {
    // SAFETY: the importer's pointer.
    unsafe {
        count(
            instance,
            Func::GetNumberOfContinuousStates,
            "fmi3GetNumberOfContinuousStates",
            nContinuousStates,
            |s| s.n_states(),
        )
    }
}

/// `fmi3GetNumberOfEventIndicators` (4 for RailVehicle, 0 for RailBridge).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut usize,
) -> fmi3Status {
    // SAFETY: the importer's pointer.
    unsafe {
        count(
            instance,
            Func::GetNumberOfEventIndicators,
            "fmi3GetNumberOfEventIndicators",
            nEventIndicators,
            |s| s.n_event_indicators(),
        )
    }
}
