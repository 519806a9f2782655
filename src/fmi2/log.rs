//! FMI 2.0's logger for the model layer ([`LogTarget`]): the importer's `fmi2CallbackLogger`
//! (a printf-like variadic function, called with the format `"%s"` and the message), and FMI
//! 2.0's names of calls, statuses and states.

use super::state_table::state_name;
use super::types::*;
use crate::fmu::base::{Mode, Status};
use crate::fmu::log::{Category, LogSink, LogTarget};
use std::ffi::{c_char, CStr};

/// The importer's callbacks of `fmi2Instantiate`, copied.
pub struct Fmi2Logger(pub fmi2CallbackFunctions);

impl LogTarget for Fmi2Logger {
    fn name_call(&self, word: &str, out: &mut Vec<u8>) {
        out.extend_from_slice(b"fmi2");
        out.extend_from_slice(word.as_bytes());
    }

    fn mode_name(&self, mode: Mode) -> &'static str {
        state_name(mode)
    }

    fn send(&self, instance_name: &CStr, status: Status, category: &CStr, message: &CStr) {
        if let Some(logger) = self.0.logger {
            // SAFETY: `logger` is the importer's fmi2CallbackLogger, copied at instantiation;
            // every pointer passed is a NUL-terminated string that lives until the call returns
            // (the instance name, a static category name, the static "%s", and the message).
            // The format consumes exactly one `char*` vararg.
            unsafe {
                logger(
                    self.0.componentEnvironment,
                    instance_name.as_ptr(),
                    fmi2Status::from(status),
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr() as *const c_char,
                );
            }
        }
    }
}

/// Logs an error through the importer's logger before an instance exists.
pub(crate) fn early_log(callbacks: &fmi2CallbackFunctions, name: Option<&CStr>, msg: &str) {
    let name = name.map(|n| n.to_owned()).unwrap_or_default();
    let mut sink = LogSink::new(name, Box::new(Fmi2Logger(*callbacks)), false);
    sink.log(Status::Error, Category::Error, format_args!("{msg}"));
}
