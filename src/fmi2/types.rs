//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), written from
//! the standard for the "default" types platform.
//!
//! Enumerations that arrive *from* the importer (`fmi2Type`, `fmi2StatusKind`) are kept as
//! plain `c_int` newtypes: a C caller may pass any integer, and a Rust `enum` holding an
//! undeclared discriminant would be undefined behaviour. [`fmi2Status`], which the FMU only
//! produces (and reads back from nowhere), is a `#[repr(C)]` enum.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// Pointer to an FMU instance (`void*`).
pub type fmi2Component = *mut c_void;
/// Pointer to the importer's environment, passed back to the callbacks (`void*`).
pub type fmi2ComponentEnvironment = *mut c_void;
/// Pointer to a saved FMU state (`void*`).
pub type fmi2FMUstate = *mut c_void;
/// Value reference (`unsigned int`).
pub type fmi2ValueReference = c_uint;
/// Real (`double`).
pub type fmi2Real = f64;
/// Integer (`int`).
pub type fmi2Integer = c_int;
/// Boolean (`int`): [`fmi2True`] or [`fmi2False`].
pub type fmi2Boolean = c_int;
/// Character (`char`).
pub type fmi2Char = c_char;
/// NUL-terminated string (`const char*`).
pub type fmi2String = *const fmi2Char;
/// Byte of a serialized FMU state (`char`).
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

/// Return status of every FMI function (`fmi2Status`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum fmi2Status {
    /// All well.
    fmi2OK = 0,
    /// Things are not quite right, but the computation can continue.
    fmi2Warning = 1,
    /// The call was not carried out (or only partly); the instance is usable.
    fmi2Discard = 2,
    /// The instance is unusable until it is reset or a saved state is restored.
    fmi2Error = 3,
    /// The model computations are irreparably corrupted.
    fmi2Fatal = 4,
    /// An asynchronous step is running (never returned by this FMU).
    fmi2Pending = 5,
}

impl From<crate::fmu::base::Status> for fmi2Status {
    fn from(s: crate::fmu::base::Status) -> Self {
        use crate::fmu::base::Status;
        match s {
            Status::Ok => fmi2Status::fmi2OK,
            Status::Warning => fmi2Status::fmi2Warning,
            Status::Discard => fmi2Status::fmi2Discard,
            Status::Error => fmi2Status::fmi2Error,
            Status::Fatal => fmi2Status::fmi2Fatal,
        }
    }
}

impl fmi2Status {
    /// The name used in log messages.
    pub fn name(self) -> &'static str {
        match self {
            fmi2Status::fmi2OK => "fmi2OK",
            fmi2Status::fmi2Warning => "fmi2Warning",
            fmi2Status::fmi2Discard => "fmi2Discard",
            fmi2Status::fmi2Error => "fmi2Error",
            fmi2Status::fmi2Fatal => "fmi2Fatal",
            fmi2Status::fmi2Pending => "fmi2Pending",
        }
    }
}

/// The interface type asked for in `fmi2Instantiate` (`fmi2Type`), as received.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct fmi2Type(pub c_int);

impl fmi2Type {
    /// `fmi2ModelExchange`.
    pub const fmi2ModelExchange: fmi2Type = fmi2Type(0);
    /// `fmi2CoSimulation`.
    pub const fmi2CoSimulation: fmi2Type = fmi2Type(1);
}

/// Which status `fmi2Get*Status` is asked for (`fmi2StatusKind`), as received.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct fmi2StatusKind(pub c_int);

impl fmi2StatusKind {
    /// `fmi2DoStepStatus`.
    pub const fmi2DoStepStatus: fmi2StatusKind = fmi2StatusKind(0);
    /// `fmi2PendingStatus`.
    pub const fmi2PendingStatus: fmi2StatusKind = fmi2StatusKind(1);
    /// `fmi2LastSuccessfulTime`.
    pub const fmi2LastSuccessfulTime: fmi2StatusKind = fmi2StatusKind(2);
    /// `fmi2Terminated`.
    pub const fmi2Terminated: fmi2StatusKind = fmi2StatusKind(3);
}

/// `fmi2CallbackLogger`: `void (*)(fmi2ComponentEnvironment, fmi2String instanceName,
/// fmi2Status, fmi2String category, fmi2String message, ...)`. C-variadic: the FMU calls it
/// with the message as a `printf` format; this FMU always passes the literal `"%s"` and the
/// message as the one variadic argument.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;

/// `fmi2CallbackAllocateMemory`: `void* (*)(size_t nobj, size_t size)` (calloc-like).
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;

/// `fmi2CallbackFreeMemory`: `void (*)(void* obj)`.
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;

/// `fmi2StepFinished`: `void (*)(fmi2ComponentEnvironment, fmi2Status)` (asynchronous
/// `fmi2DoStep` only; may be NULL).
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

/// `fmi2CallbackFunctions`, the struct passed (by pointer) to `fmi2Instantiate`. The pointer
/// is only valid during that call, so the FMU copies the struct.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// Message logger (may be NULL: then nothing is logged).
    pub logger: fmi2CallbackLogger,
    /// Memory allocation (unused: this FMU declares `canNotUseMemoryManagementFunctions`).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Memory release (unused).
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Asynchronous step completion (unused: `fmi2DoStep` is synchronous).
    pub stepFinished: fmi2StepFinished,
    /// Passed back as the first argument of the callbacks.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

impl fmi2CallbackFunctions {
    /// Callbacks that do nothing (no logger).
    pub const NONE: fmi2CallbackFunctions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
}

/// `fmi2EventInfo`: what `fmi2NewDiscreteStates` tells the importer.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(non_snake_case)]
pub struct fmi2EventInfo {
    /// Another event iteration is needed.
    pub newDiscreteStatesNeeded: fmi2Boolean,
    /// The FMU asks to stop.
    pub terminateSimulation: fmi2Boolean,
    /// `fmi2GetNominalsOfContinuousStates` would now give other values.
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    /// The continuous states were changed by the event (re-read them).
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    /// `nextEventTime` is defined.
    pub nextEventTimeDefined: fmi2Boolean,
    /// The next time event, s.
    pub nextEventTime: fmi2Real,
}

impl fmi2EventInfo {
    /// Nothing to report: no further iteration, no stop, no change of the continuous states or
    /// their nominals, no time event.
    pub const QUIET: fmi2EventInfo = fmi2EventInfo {
        newDiscreteStatesNeeded: fmi2False,
        terminateSimulation: fmi2False,
        nominalsOfContinuousStatesChanged: fmi2False,
        valuesOfContinuousStatesChanged: fmi2False,
        nextEventTimeDefined: fmi2False,
        nextEventTime: 0.0,
    };
}

/// `fmi2TypesPlatform` ("default").
pub const fmi2TypesPlatform: &std::ffi::CStr = c"default";
/// `fmi2Version` ("2.0").
pub const fmi2Version: &std::ffi::CStr = c"2.0";
