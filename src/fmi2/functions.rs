//! The exported FMI 2.0 functions: every common, Co-Simulation and Model-Exchange function
//! (also those of capabilities this FMU declares, and the status queries of asynchronous
//! stepping it does not have). Each is a thin wrapper: it checks the call sequence against FMI
//! 2.0's state table ([`super::state_table`]) and the pointers it was given, turns C arrays
//! into slices, calls the model layer inside `catch_unwind` (a panic never unwinds into the
//! importer: it is logged and answered with fmi2Error), and maps the result to a status.
//!
//! They are the same for every model: `fmi2Instantiate` picks the model by its GUID
//! ([`crate::fmu::registry`]), every other function calls the instance's
//! [`crate::fmu::faces::ModelInstance`] methods (or its [`crate::fmu::base::Core`] for what no
//! model changes).
//!
//! An `fmi2Component` is a `Box<Component>` turned into a raw pointer by `fmi2Instantiate` and
//! taken back by `fmi2FreeInstance`; the component's first field is a tag, checked on every
//! call, so a stale or foreign pointer is usually refused rather than used. An `fmi2FMUstate`
//! is likewise a `Box<FmuState>`. The FMI standard requires the importer to call one instance
//! from one thread at a time; different instances share nothing.

#![allow(non_snake_case, clippy::missing_safety_doc)]
#![deny(unsafe_op_in_unsafe_fn)]

use super::component::Component;
use super::log::{early_log, Fmi2Logger};
use super::modes;
use super::state_table::{check, Func};
use super::types::*;
use crate::c_abi::fmu_state::{
    deserialize_fmu_state, free_fmu_state, get_fmu_state, serialize_fmu_state,
    serialized_fmu_state_size, set_fmu_state,
};
use crate::c_abi::{free_handle, slice, slice_mut, with_handle};
use crate::fmu::base::{Interface, Res, Status};
use crate::fmu::continuous;
use crate::fmu::faces::ModelInstance;
use crate::fmu::log::Category;
use crate::fmu::registry::instantiate;
use std::ffi::{c_char, c_int, CStr};
use std::panic::catch_unwind;

/// Runs `body` on the component behind `c` once FMI 2.0's state table allows `f` in its state
/// ([`check`]), catching panics.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`fmi2Instantiate`] and not yet freed, used by
/// one thread at a time.
unsafe fn with_component(
    c: fmi2Component,
    f: Func,
    body: impl FnOnce(&mut Component) -> Res,
) -> fmi2Status {
    let checked = |comp: &mut Component| {
        if f != Func::CancelStep {
            check(comp.model.slave().core_mut(), f)?;
        }
        body(comp)
    };
    // SAFETY: by the contract above.
    unsafe { with_handle(c as *mut Component, f.name(), f == Func::Reset, checked) }.into()
}

/// [`with_component`] for a body that needs the model's instance only.
///
/// # Safety
/// As [`with_component`].
unsafe fn with_instance(
    c: fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn ModelInstance) -> Res,
) -> fmi2Status {
    // SAFETY: by the contract above.
    unsafe { with_component(c, f, |comp| body(comp.model.slave())) }
}

/// Fails the call because an argument pointer is NULL.
fn null_argument(inst: &mut dyn ModelInstance, f: Func, what: &str) -> Res {
    crate::c_abi::null_argument(inst, f.name(), what)
}

/// `fmi2GetTypesPlatform`: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

/// `fmi2GetVersion`: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    fmi2Version.as_ptr()
}

/// `fmi2Instantiate`: a Co-Simulation or Model-Exchange instance (`fmuType`) of the model whose
/// GUID is given ([`crate::fmu::registry::MODELS`]), or NULL (after logging why) for a missing instance name, an
/// unknown GUID or `fmuType`. Any resource location is accepted (no model needs resources).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(|| {
        let callbacks = if functions.is_null() {
            fmi2CallbackFunctions::NONE
        } else {
            // SAFETY: non-NULL; the standard guarantees the struct is valid during this call,
            // and it is copied here.
            unsafe { *functions }
        };
        let name = if instanceName.is_null() {
            None
        } else {
            // SAFETY: a non-NULL fmi2String is a NUL-terminated string valid during the call.
            Some(unsafe { CStr::from_ptr(instanceName) })
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            early_log(
                &callbacks,
                name,
                "fmi2Instantiate: missing or empty instance name",
            );
            return std::ptr::null_mut();
        };
        let interface = if fmuType == fmi2Type::fmi2CoSimulation {
            Interface::CoSimulation
        } else if fmuType == fmi2Type::fmi2ModelExchange {
            Interface::ModelExchange
        } else {
            let t = fmuType.0;
            early_log(
                &callbacks,
                Some(name),
                &format!(
                    "fmi2Instantiate: fmuType = {t} is neither fmi2ModelExchange (0) nor \
                     fmi2CoSimulation (1)"
                ),
            );
            return std::ptr::null_mut();
        };
        let guid = if fmuGUID.is_null() {
            None
        } else {
            // SAFETY: a non-NULL fmi2String is a NUL-terminated string valid during the call.
            Some(unsafe { CStr::from_ptr(fmuGUID) })
        };
        let model = match guid {
            Some(g) => instantiate(
                "fmi2Instantiate",
                g.to_bytes(),
                interface,
                name.to_owned(),
                Box::new(Fmi2Logger(callbacks)),
                loggingOn != fmi2False,
            ),
            None => Err("fmi2Instantiate: fmuGUID is NULL".into()),
        };
        let mut model = match model {
            Ok(m) => m,
            Err(msg) => {
                early_log(&callbacks, Some(name), &msg);
                return std::ptr::null_mut();
            }
        };
        let id = model.model_identifier();
        model.slave().core_mut().log(
            Status::Ok,
            Category::Calls,
            format_args!(
                "fmi2Instantiate(instanceName = {:?}, loggingOn = {loggingOn}): {id}, {}",
                name,
                interface.name()
            ),
        );
        let comp = Box::new(Component::new(model));
        Box::into_raw(comp) as fmi2Component
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance` (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: NULL or returned by fmi2Instantiate and not yet freed (FMI contract).
    unsafe { free_handle(c as *mut Component) }
}

/// `fmi2SetDebugLogging`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes nCategories valid pointers (NULL array refused).
        let Some(cats) = (unsafe { slice(categories, nCategories) }) else {
            return null_argument(inst, Func::SetDebugLogging, "categories");
        };
        let mut names: Vec<&[u8]> = Vec::with_capacity(cats.len());
        for &p in cats {
            if p.is_null() {
                return null_argument(inst, Func::SetDebugLogging, "a category");
            }
            // SAFETY: a non-NULL fmi2String is NUL-terminated and valid during the call.
            names.push(unsafe { CStr::from_ptr(p) }.to_bytes());
        }
        inst.core_mut()
            .set_debug_logging(loggingOn != fmi2False, &names)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetDebugLogging, body) }
}

/// `fmi2SetupExperiment`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let tol = (toleranceDefined != fmi2False).then_some(tolerance);
    let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
    let body =
        |inst: &mut dyn ModelInstance| inst.core_mut().setup_experiment(tol, startTime, stop);
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetupExperiment, body) }
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(c, Func::EnterInitializationMode, |inst| {
            inst.core_mut().enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(c, Func::ExitInitializationMode, |inst| {
            inst.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::Terminate, |inst| inst.core_mut().terminate()) }
}

/// `fmi2Reset`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::Reset, |inst| inst.reset()) }
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice_mut(value, nvr)) } {
            (Some(vr), Some(value)) => inst.get_real(vr, value),
            _ => null_argument(inst, Func::GetReal, "vr or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetReal, body) }
}

/// `fmi2GetInteger`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice_mut(value, nvr)) } {
            (Some(vr), Some(value)) => inst.get_integer(vr, value),
            _ => null_argument(inst, Func::GetInteger, "vr or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetInteger, body) }
}

/// `fmi2GetBoolean`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let body = |comp: &mut Component| {
        let inst = comp.model.slave();
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        let (Some(vr), Some(value)) = (unsafe { (slice(vr, nvr), slice_mut(value, nvr)) }) else {
            return null_argument(inst, Func::GetBoolean, "vr or value");
        };
        comp.bools.clear();
        comp.bools.resize(vr.len(), false);
        let status = inst.get_boolean(vr, &mut comp.bools)?;
        for (out, &b) in value.iter_mut().zip(&comp.bools) {
            *out = if b { fmi2True } else { fmi2False };
        }
        Ok(status)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_component(c, Func::GetBoolean, body) }
}

/// `fmi2GetString`: the returned strings belong to the instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice_mut(value, nvr)) } {
            (Some(vr), Some(value)) => inst.get_string(vr, value),
            _ => null_argument(inst, Func::GetString, "vr or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetString, body) }
}

/// `fmi2SetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice(value, nvr)) } {
            (Some(vr), Some(value)) => inst.set_real(vr, value),
            _ => null_argument(inst, Func::SetReal, "vr or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetReal, body) }
}

/// `fmi2SetInteger`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice(value, nvr)) } {
            (Some(vr), Some(value)) => inst.set_integer(vr, value),
            _ => null_argument(inst, Func::SetInteger, "vr or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetInteger, body) }
}

/// `fmi2SetBoolean` (the Boolean variables are outputs: only nvr = 0 succeeds).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let body = |comp: &mut Component| {
        let inst = comp.model.slave();
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        let (Some(vr), Some(value)) = (unsafe { (slice(vr, nvr), slice(value, nvr)) }) else {
            return null_argument(inst, Func::SetBoolean, "vr or value");
        };
        comp.bools.clear();
        comp.bools.extend(value.iter().map(|&v| v != fmi2False));
        inst.set_boolean(vr, &comp.bools)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_component(c, Func::SetBoolean, body) }
}

/// `fmi2SetString`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        let (Some(vr), Some(value)) = (unsafe { (slice(vr, nvr), slice(value, nvr)) }) else {
            return null_argument(inst, Func::SetString, "vr or value");
        };
        let mut strings: Vec<Option<&CStr>> = Vec::with_capacity(value.len());
        for &p in value {
            // SAFETY: a non-NULL fmi2String is NUL-terminated and valid during the call.
            strings.push((!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }));
        }
        inst.set_string(vr, &strings)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetString, body) }
}

/// The snapshot behind an `fmi2FMUstate`, if the pointer is one of ours.
///
/// # Safety
/// `fmi2GetFMUstate`: a new state, or the one `*FMUstate` points to, overwritten.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe { with_instance(c, Func::GetFMUstate, |inst| get_fmu_state(inst, FMUstate)) }
}

/// The body of `fmi2GetFMUstate`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2SetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe { with_instance(c, Func::SetFMUstate, |inst| set_fmu_state(inst, FMUstate)) }
}

/// The body of `fmi2SetFMUstate`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to NULL (NULL is accepted).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe { with_instance(c, Func::FreeFMUstate, |inst| free_fmu_state(inst, FMUstate)) }
}

/// The body of `fmi2FreeFMUstate`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2SerializedFMUstateSize`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe {
        with_instance(c, Func::SerializedFMUstateSize, |inst| {
            serialized_fmu_state_size(inst, FMUstate, size)
        })
    }
}

/// The body of `fmi2SerializedFMUstateSize`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2SerializeFMUstate`: `size` must be at least `fmi2SerializedFMUstateSize`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe {
        with_instance(c, Func::SerializeFMUstate, |inst| {
            serialize_fmu_state(inst, FMUstate, serializedState.cast::<u8>(), size)
        })
    }
}

/// The body of `fmi2SerializeFMUstate`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2DeSerializeFMUstate`: a new state (or `*FMUstate` overwritten) from bytes that
/// `fmi2SerializeFMUstate` wrote; anything else is refused with a message.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract); the pointers are the
    // importer's, passed on as received.
    unsafe {
        with_instance(c, Func::DeSerializeFMUstate, |inst| {
            deserialize_fmu_state(inst, serializedState.cast::<u8>(), size, FMUstate)
        })
    }
}

/// The body of `fmi2DeSerializeFMUstate`, shared with FMI 3.0's function of the same job.
///
/// # Safety
/// `fmi2GetDirectionalDerivative` (outputs with respect to inputs; see the instance docs).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nUnknown / nKnown elements (NULL refused).
        let arrays = unsafe {
            (
                slice(vUnknown_ref, nUnknown),
                slice(vKnown_ref, nKnown),
                slice(dvKnown, nKnown),
                slice_mut(dvUnknown, nUnknown),
            )
        };
        match arrays {
            (Some(u), Some(k), Some(dk), Some(du)) => inst.directional_derivative(u, k, dk, du),
            _ => null_argument(inst, Func::GetDirectionalDerivative, "an array argument"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetDirectionalDerivative, body) }
}

/// `fmi2SetRealInputDerivatives` (order 1 only).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice(order, nvr), slice(value, nvr)) } {
            (Some(vr), Some(order), Some(value)) => {
                inst.set_real_input_derivatives(vr, order, value)
            }
            _ => null_argument(inst, Func::SetRealInputDerivatives, "vr, order or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::SetRealInputDerivatives, body) }
}

/// `fmi2GetRealOutputDerivatives`: exact first and second derivatives of the Real outputs
/// (orders 1 and 2; maxOutputDerivativeOrder declares 1; see each model's instance docs).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: the importer passes arrays of nvr elements (NULL refused).
        match unsafe { (slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr)) } {
            (Some(vr), Some(order), Some(value)) => inst.output_derivatives(vr, order, value),
            _ => null_argument(inst, Func::GetRealOutputDerivatives, "vr, order or value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetRealOutputDerivatives, body) }
}

/// `fmi2DoStep` (synchronous; `noSetFMUStatePriorToCurrentPoint` is a hint and not needed).
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::DoStep, body) }
}

/// `fmi2CancelStep`: fmi2Discard with a warning, instance unchanged (there is never an
/// asynchronous step to cancel).
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe {
        with_instance(c, Func::CancelStep, |inst| {
            modes::cancel_step(inst.core_mut())
        })
    }
}

/// `fmi2GetStatus`: fmi2Discard (the statuses of asynchronous steps are not available).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        if value.is_null() {
            return null_argument(inst, Func::GetStatus, "value");
        }
        modes::get_status(inst.core_mut(), s)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetStatus, body) }
}

/// `fmi2GetRealStatus`: fmi2LastSuccessfulTime = the time reached.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: value is NULL (refused) or points to the importer's double.
        match unsafe { value.as_mut() } {
            Some(v) => modes::get_real_status(inst.core_mut(), s, v),
            None => null_argument(inst, Func::GetRealStatus, "value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetRealStatus, body) }
}

/// `fmi2GetIntegerStatus`: fmi2Discard (no Integer status is defined).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut c_int,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        if value.is_null() {
            return null_argument(inst, Func::GetIntegerStatus, "value");
        }
        modes::get_integer_status(inst.core_mut(), s)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetIntegerStatus, body) }
}

/// `fmi2GetBooleanStatus`: fmi2Terminated = false.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        // SAFETY: value is NULL (refused) or points to the importer's int.
        match unsafe { value.as_mut() } {
            Some(v) => modes::get_boolean_status(inst.core_mut(), s, v),
            None => null_argument(inst, Func::GetBooleanStatus, "value"),
        }
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetBooleanStatus, body) }
}

/// `fmi2GetStringStatus`: fmi2Discard (no pending step to describe).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |inst: &mut dyn ModelInstance| {
        if value.is_null() {
            return null_argument(inst, Func::GetStringStatus, "value");
        }
        modes::get_string_status(inst.core_mut(), s)
    };
    // SAFETY: c is NULL or an instance of this library (FMI contract).
    unsafe { with_instance(c, Func::GetStringStatus, body) }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange
// ---------------------------------------------------------------------------------------------

/// A Model-Exchange getter filling the importer's vector of `n` values.
///
/// # Safety
/// `c` as in [`with_instance`]; `p` is NULL or points to `n` writable values.
unsafe fn me_vector(
    c: fmi2Component,
    f: Func,
    p: *mut fmi2Real,
    n: usize,
    what: &'static str,
    body: fn(&mut dyn ModelInstance, &mut [f64]) -> Res,
) -> fmi2Status {
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_instance(c, f, |i| match slice_mut(p, n) {
            Some(v) => body(i, v),
            None => null_argument(i, f, what),
        })
    }
}

/// `fmi2SetTime`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` is forwarded under fmi2SetTime's contract (NULL or a live instance).
    unsafe { with_instance(c, Func::SetTime, |i| continuous::set_time(i, time)) }
}

/// `fmi2SetContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = Func::SetContinuousStates;
    // SAFETY: `c` as in fmi2SetTime; `x` points to `nx` values (the importer's contract).
    unsafe {
        with_instance(c, f, |i| match slice(x, nx) {
            Some(x) => continuous::set_continuous_states(i, x),
            None => null_argument(i, f, "x"),
        })
    }
}

/// `fmi2GetContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: forwarded: `c` is NULL or a live instance, `x` points to `nx` writable
    // values.
    unsafe {
        me_vector(
            c,
            Func::GetContinuousStates,
            x,
            nx,
            "x",
            continuous::get_continuous_states,
        )
    }
}

/// `fmi2GetDerivatives`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: forwarded: `c` is NULL or a live instance, `derivatives` points to `nx` writable
    // values.
    unsafe {
        me_vector(
            c,
            Func::GetDerivatives,
            derivatives,
            nx,
            "derivatives",
            continuous::get_derivatives,
        )
    }
}

/// `fmi2GetNominalsOfContinuousStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: forwarded: `c` is NULL or a live instance, `x_nominal` points to `nx` writable
    // values.
    unsafe {
        me_vector(
            c,
            Func::GetNominalsOfContinuousStates,
            x_nominal,
            nx,
            "x_nominal",
            continuous::get_nominals,
        )
    }
}

/// `fmi2GetEventIndicators`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    // SAFETY: forwarded: `c` is NULL or a live instance, `eventIndicators` points to `ni` writable
    // values.
    unsafe {
        me_vector(
            c,
            Func::GetEventIndicators,
            eventIndicators,
            ni,
            "eventIndicators",
            continuous::get_event_indicators,
        )
    }
}

/// `fmi2EnterEventMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as in fmi2SetTime.
    unsafe { with_instance(c, Func::EnterEventMode, modes::enter_event_mode) }
}

/// `fmi2NewDiscreteStates`.
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = Func::NewDiscreteStates;
    // SAFETY: `c` as in fmi2SetTime; `eventInfo` is NULL or points to a writable struct.
    unsafe {
        with_instance(c, f, |i| match eventInfo.as_mut() {
            Some(info) => modes::new_discrete_states(i, info),
            None => null_argument(i, f, "eventInfo"),
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as in fmi2SetTime.
    unsafe {
        with_instance(
            c,
            Func::EnterContinuousTimeMode,
            modes::enter_continuous_time_mode,
        )
    }
}

/// `fmi2CompletedIntegratorStep`.
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Func::CompletedIntegratorStep;
    // SAFETY: `c` as in fmi2SetTime; the two flags are NULL or point to writable values.
    unsafe {
        with_instance(c, f, |i| {
            match (enterEventMode.as_mut(), terminateSimulation.as_mut()) {
                (Some(e), Some(t)) => {
                    let _ = noSetFMUStatePriorToCurrentPoint;
                    modes::completed_integrator_step(e, t)
                }
                (None, _) => null_argument(i, f, "enterEventMode"),
                (_, None) => null_argument(i, f, "terminateSimulation"),
            }
        })
    }
}
