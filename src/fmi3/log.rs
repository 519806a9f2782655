//! FMI 3.0's logger for the model layer ([`LogTarget`]): the importer's
//! `fmi3LogMessageCallback` (no format string, no varargs), and FMI 3.0's names of calls,
//! statuses and states.

use super::state_table::state_name;
use super::types::*;
use crate::fmu::base::{Mode, Status};
use crate::fmu::log::LogTarget;
use std::ffi::CStr;

/// The importer's logger of `fmi3Instantiate…` with its instance environment, copied.
pub struct Fmi3Logger {
    /// `instanceEnvironment`, passed back to the logger.
    pub environment: fmi3InstanceEnvironment,
    /// `logMessage` (NULL: no logging).
    pub logger: Option<fmi3LogMessageCallback>,
}

/// The model layer's words whose FMI 3.0 names are not `fmi3` and the same word.
const RENAMED: &[(&str, &str)] = &[
    ("GetRealOutputDerivatives", "fmi3GetOutputDerivatives"),
    ("GetReal", "fmi3GetFloat64"),
    ("SetReal", "fmi3SetFloat64"),
    ("GetInteger", "fmi3GetInt32"),
    ("SetInteger", "fmi3SetInt32"),
    ("GetDerivatives", "fmi3GetContinuousStateDerivatives"),
    ("NewDiscreteStates", "fmi3UpdateDiscreteStates"),
    ("SetupExperiment", "fmi3EnterInitializationMode"),
    ("DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("GetFMUstate", "fmi3GetFMUState"),
    ("SetFMUstate", "fmi3SetFMUState"),
    ("FreeFMUstate", "fmi3FreeFMUState"),
    ("SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("SerializeFMUstate", "fmi3SerializeFMUState"),
];

impl LogTarget for Fmi3Logger {
    fn name_call(&self, word: &str, out: &mut Vec<u8>) {
        match RENAMED.iter().find(|(w, _)| *w == word) {
            Some((_, name)) => out.extend_from_slice(name.as_bytes()),
            None => {
                out.extend_from_slice(b"fmi3");
                out.extend_from_slice(word.as_bytes());
            }
        }
    }

    fn mode_name(&self, mode: Mode) -> &'static str {
        state_name(mode)
    }

    fn send(&self, _instance_name: &CStr, status: Status, category: &CStr, message: &CStr) {
        if let Some(logger) = self.logger {
            // SAFETY: `logger` is the importer's fmi3LogMessageCallback, copied at
            // instantiation with its instanceEnvironment; the category and the message are
            // NUL-terminated strings alive until the call returns.
            unsafe {
                logger(
                    self.environment,
                    fmi3Status::from(status),
                    category.as_ptr(),
                    message.as_ptr(),
                );
            }
        }
    }
}
