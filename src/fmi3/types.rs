//! The C types of the FMI 3.0 API (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`) that the
//! exported functions use, written from the standard (v3.0.2).

#![allow(non_camel_case_types, non_upper_case_globals)]

use std::ffi::{c_char, c_void};

/// `fmi3Instance`: what `fmi3Instantiate…` returns (here a `Box<Instance3>`).
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, passed back to the logger.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: a saved state (here a `Box<FmuState>`, as in FMI 2.0).
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`.
pub type fmi3ValueReference = u32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Boolean` is C's `bool`: one byte, read as a byte (any non-zero is true) so that no
/// value a C caller passes is undefined behaviour on the Rust side.
pub type fmi3Boolean = u8;
/// `fmi3String`.
pub type fmi3String = *const c_char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`.
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock` (a `bool`).
pub type fmi3Clock = u8;

/// `fmi3True` as returned.
pub const fmi3True: fmi3Boolean = 1;
/// `fmi3False` as returned.
pub const fmi3False: fmi3Boolean = 0;

/// Return status of every FMI 3.0 function (`fmi3Status`). The FMU only produces it, so a
/// `#[repr(C)]` enum is safe.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum fmi3Status {
    /// All well.
    fmi3OK = 0,
    /// Done, with something to know (logged).
    fmi3Warning = 1,
    /// Not done; the instance is unchanged and usable.
    fmi3Discard = 2,
    /// Failed.
    fmi3Error = 3,
    /// Failed beyond recovery.
    fmi3Fatal = 4,
}

impl From<crate::fmu::base::Status> for fmi3Status {
    fn from(s: crate::fmu::base::Status) -> Self {
        use crate::fmu::base::Status;
        match s {
            Status::Ok => fmi3Status::fmi3OK,
            Status::Warning => fmi3Status::fmi3Warning,
            Status::Discard => fmi3Status::fmi3Discard,
            Status::Error => fmi3Status::fmi3Error,
            Status::Fatal => fmi3Status::fmi3Fatal,
        }
    }
}

/// `fmi3IntervalQualifier` (only in the signatures of the clock functions this FMU refuses).
pub type fmi3IntervalQualifier = i32;
/// `fmi3DependencyKind` (only in `fmi3GetVariableDependencies`' signature).
pub type fmi3DependencyKind = i32;

/// `fmi3LogMessageCallback`: no format string, no varargs.
pub type fmi3LogMessageCallback = unsafe extern "C" fn(
    instance_environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: *const std::ffi::c_char,
    message: *const std::ffi::c_char,
);

/// `fmi3IntermediateUpdateCallback` (accepted and never called: no intermediate update).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;

/// `fmi3ClockUpdateCallback` (Scheduled Execution, not provided).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution, not provided).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution, not provided).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// `fmi3Version`.
pub const fmi3Version: &std::ffi::CStr = c"3.0";
