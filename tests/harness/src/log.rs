//! Per-instance log sink behind the FMI logger callback.

use std::ffi::CStr;
use std::io::Write;
use std::os::raw::c_char;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};

use crate::ffi::{Fmi2ComponentEnvironment, Fmi2StatusRaw, Fmi2String};
use crate::instance::Status;

/// One message the FMU passed to the logger callback.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogRecord {
    /// Status the FMU attached to the message.
    pub status: Status,
    /// Log category (e.g. `logStatusError`), empty if NULL.
    pub category: String,
    /// The message, already formatted (`printf` arguments substituted).
    pub message: String,
}

/// Category used for records the harness itself adds (argument errors it
/// detected before calling the FMU, invalid status codes, …).
pub(crate) const HARNESS_CATEGORY: &str = "fmi-harness";

/// Signature of the non-variadic function `csrc/logger.c` forwards to.
type ForwardFn = unsafe extern "C" fn(
    Fmi2ComponentEnvironment,
    Fmi2String,
    Fmi2StatusRaw,
    Fmi2String,
    Fmi2String,
);

/// The object `componentEnvironment` points to.
///
/// `#[repr(C)]` with `forward` first: the C shim reads the first pointer-sized
/// field to find the forwarding function (see `csrc/logger.c`).
#[repr(C)]
pub(crate) struct LogEnv {
    forward: ForwardFn,
    records: Mutex<Vec<LogRecord>>,
    echo: AtomicBool,
    /// The instance name (FMI 3.0's logger does not pass it).
    name: String,
}

impl LogEnv {
    pub(crate) fn new(echo: bool, name: &str) -> LogEnv {
        LogEnv {
            forward: forward_log_message,
            records: Mutex::new(Vec::new()),
            echo: AtomicBool::new(echo),
            name: name.to_string(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Vec<LogRecord>> {
        // A poisoned lock only means a panic happened while pushing; the
        // vector itself is still valid.
        self.records.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn push(&self, instance_name: &str, record: LogRecord) {
        if self.echo.load(Ordering::Relaxed) {
            // Ignore write errors: logging must never fail or panic.
            let _ = writeln!(std::io::stderr(), "[{instance_name}] {record}");
        }
        self.lock().push(record);
    }

    pub(crate) fn snapshot(&self) -> Vec<LogRecord> {
        self.lock().clone()
    }

    pub(crate) fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.lock())
    }

    pub(crate) fn len(&self) -> usize {
        self.lock().len()
    }

    pub(crate) fn records_since(&self, start: usize) -> Vec<LogRecord> {
        self.lock()
            .get(start..)
            .map(<[_]>::to_vec)
            .unwrap_or_default()
    }

    pub(crate) fn set_echo(&self, on: bool) {
        self.echo.store(on, Ordering::Relaxed);
    }
}

/// Converts a possibly-NULL C string to an owned `String` (lossy UTF-8).
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string that stays valid for
/// the duration of the call.
unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated per this function's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Called by `fmi_harness_logger` (C) with the formatted message.
///
/// Never unwinds: every operation here is infallible or has its error ignored.
unsafe extern "C" fn forward_log_message(
    env: Fmi2ComponentEnvironment,
    instance_name: Fmi2String,
    status: Fmi2StatusRaw,
    category: Fmi2String,
    message: Fmi2String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the componentEnvironment we passed to fmi2Instantiate,
    // i.e. a pointer to a live `LogEnv` owned by the `Instance` (it is only
    // dropped after fmi2FreeInstance returns). Only shared access is taken;
    // mutation goes through the Mutex, so concurrent calls are fine.
    let env = unsafe { &*(env as *const LogEnv) };
    // SAFETY: the FMU passes NUL-terminated strings (or NULL) that are valid
    // during the callback; the message comes from the C shim's buffer.
    let (instance_name, category, message) =
        unsafe { (lossy(instance_name), lossy(category), lossy(message)) };
    let status = Status::from_raw(status).unwrap_or(Status::Fatal);
    env.push(
        &instance_name,
        LogRecord {
            status,
            category,
            message,
        },
    );
}

/// The `fmi3LogMessageCallback` handed to FMI 3.0 FMUs (not variadic: the message is final).
///
/// Never unwinds, as [`forward_log_message`].
pub(crate) unsafe extern "C" fn fmi3_log_message(
    env: *mut std::os::raw::c_void,
    status: std::os::raw::c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the instanceEnvironment passed to fmi3Instantiate…, a live `LogEnv`
    // owned by the instance until after fmi3FreeInstance returns; only shared access.
    let env = unsafe { &*(env as *const LogEnv) };
    // SAFETY: NUL-terminated strings (or NULL) valid during the callback.
    let (category, message) = unsafe { (lossy(category), lossy(message)) };
    let status = Status::from_raw(status)
        .filter(|s| *s != Status::Pending)
        .unwrap_or(Status::Fatal);
    env.push(
        &env.name,
        LogRecord {
            status,
            category,
            message,
        },
    );
}
