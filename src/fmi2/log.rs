//! Logging through the importer's `fmi2CallbackLogger`, shared by every model: the log
//! categories, the per-instance sink with its preallocated message buffer.
//!
//! Messages with status fmi2Error or fmi2Fatal are always passed to the logger (they explain
//! why a call failed); fmi2Warning messages unless `logStatusWarning` was switched off; the
//! call trace (`logCalls`) only when debug logging is on for it (`fmi2Instantiate(loggingOn)`
//! or `fmi2SetDebugLogging`).

use super::types::*;
use std::ffi::{c_char, CStr, CString};
use std::fmt;

/// The log categories (name, description), as `fmi2SetDebugLogging` accepts them and
/// `<LogCategories>` lists them.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Messages with status fmi2Warning"),
    (
        "logStatusError",
        "Messages with status fmi2Error (always reported)",
    ),
    (
        "logStatusFatal",
        "Messages with status fmi2Fatal (always reported)",
    ),
    ("logCalls", "A trace of the fmi2 function calls"),
    ("logAll", "All of the above"),
];

/// Log categories (bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    /// `logStatusWarning`.
    Warning,
    /// `logStatusError`.
    Error,
    /// `logStatusFatal`.
    Fatal,
    /// `logCalls`.
    Calls,
}

impl Category {
    fn bit(self) -> u8 {
        match self {
            Category::Warning => 1,
            Category::Error => 2,
            Category::Fatal => 4,
            Category::Calls => 8,
        }
    }
    fn c_name(self) -> &'static CStr {
        match self {
            Category::Warning => c"logStatusWarning",
            Category::Error => c"logStatusError",
            Category::Fatal => c"logStatusFatal",
            Category::Calls => c"logCalls",
        }
    }
    /// The bits a name of `LogCategories` switches (`logAll`: all).
    pub(crate) fn bits_of(name: &[u8]) -> Option<u8> {
        match name {
            b"logStatusWarning" => Some(1),
            b"logStatusError" => Some(2),
            b"logStatusFatal" => Some(4),
            b"logCalls" => Some(8),
            b"logAll" => Some(ALL_CATEGORIES),
            _ => None,
        }
    }
}

/// Every category switched on.
pub(crate) const ALL_CATEGORIES: u8 = 15;
/// Warnings, errors and fatal errors.
pub(crate) const DEFAULT_CATEGORIES: u8 = 7;
const LOG_CAPACITY: usize = 2048;

/// One logged message (tests read them through `Core::log_records` ([`super::machine::Core`])).
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    /// Status passed to the logger.
    pub status: fmi2Status,
    /// Category name.
    pub category: &'static str,
    /// The message.
    pub message: String,
}

/// An FMI 3.0 importer's logger (`fmi3LogMessageCallback`): no format string, no varargs.
pub type Fmi3Logger = unsafe extern "C" fn(
    instance_environment: *mut std::ffi::c_void,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
);

/// Whose logger the messages go to: the FMI 2.0 callbacks, or an FMI 3.0 instance's callback
/// (then the messages name the FMI 3.0 functions, [`fmi3_names`]).
#[derive(Clone, Copy)]
enum Callback {
    Fmi2(fmi2CallbackFunctions),
    Fmi3 {
        environment: *mut std::ffi::c_void,
        logger: Option<Fmi3Logger>,
    },
}

/// The logger side of an instance: the importer's callbacks, the copied instance name, the
/// switches, and a preallocated message buffer.
pub(crate) struct LogSink {
    name: CString,
    callback: Callback,
    pub(crate) logging_on: bool,
    pub(crate) categories: u8,
    buf: Vec<u8>,
    /// The FMI 3.0 text of `buf` (preallocated as well).
    buf3: Vec<u8>,
    /// The FMI 3.0 function being served where it reads or writes through FMI 2.0's
    /// Integer/String calls (`fmi3SetInt64` sets an enumeration with `fmi2SetInteger` or
    /// `fmi2SetString`): the names of those calls in its messages become this one.
    pub(crate) fmi3_caller: Option<&'static str>,
    #[cfg(test)]
    pub(crate) records: Vec<LogRecord>,
}

/// Appends to a byte buffer without growing it (truncates at a character boundary).
struct Bounded<'a>(&'a mut Vec<u8>);

impl fmt::Write for Bounded<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = LOG_CAPACITY - 1 - self.0.len().min(LOG_CAPACITY - 1);
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.0.extend_from_slice(&s.as_bytes()[..n]);
        Ok(())
    }
}

impl LogSink {
    pub(crate) fn new(name: CString, callbacks: fmi2CallbackFunctions, logging_on: bool) -> Self {
        LogSink {
            name,
            callback: Callback::Fmi2(callbacks),
            logging_on,
            categories: if logging_on {
                ALL_CATEGORIES
            } else {
                DEFAULT_CATEGORIES
            },
            buf: Vec::with_capacity(LOG_CAPACITY),
            buf3: Vec::new(),
            fmi3_caller: None,
            #[cfg(test)]
            records: Vec::new(),
        }
    }

    /// Sends the messages to an FMI 3.0 importer's logger instead (`fmi3Instantiate…`): same
    /// categories and switches, the functions named as FMI 3.0 names them.
    pub(crate) fn use_fmi3(
        &mut self,
        environment: *mut std::ffi::c_void,
        logger: Option<Fmi3Logger>,
    ) {
        self.callback = Callback::Fmi3 {
            environment,
            logger,
        };
        self.buf3 = Vec::with_capacity(2 * LOG_CAPACITY);
    }

    #[inline(always)]
    fn enabled(&self, status: fmi2Status, cat: Category) -> bool {
        match status {
            fmi2Status::fmi2Error | fmi2Status::fmi2Fatal => true,
            fmi2Status::fmi2Warning => self.categories & cat.bit() != 0,
            _ => self.logging_on && self.categories & cat.bit() != 0,
        }
    }

    /// Formats the message into the preallocated buffer and calls the importer's logger with
    /// the format `"%s"` and the message as its one argument.
    ///
    /// The switch is tested inline (a trace on the step path costs one branch when logging
    /// is off, issue 16); the formatting is out of line.
    #[inline(always)]
    pub(crate) fn log(&mut self, status: fmi2Status, cat: Category, args: fmt::Arguments<'_>) {
        if self.enabled(status, cat) {
            self.emit(status, cat, args);
        }
    }

    #[cold]
    #[inline(never)]
    fn emit(&mut self, status: fmi2Status, cat: Category, args: fmt::Arguments<'_>) {
        self.buf.clear();
        let _ = fmt::write(&mut Bounded(&mut self.buf), args);
        for b in self.buf.iter_mut() {
            if *b == 0 {
                *b = b'?';
            }
        }
        if let Callback::Fmi3 { .. } = self.callback {
            fmi3_names(&self.buf, &mut self.buf3, self.fmi3_caller);
            std::mem::swap(&mut self.buf, &mut self.buf3);
        }
        self.buf.push(0);
        #[cfg(test)]
        self.records.push(LogRecord {
            status,
            category: cat.c_name().to_str().unwrap_or(""),
            message: String::from_utf8_lossy(&self.buf[..self.buf.len() - 1]).into_owned(),
        });
        match self.callback {
            Callback::Fmi2(callbacks) => {
                if let Some(logger) = callbacks.logger {
                    // SAFETY: `logger` is the importer's fmi2CallbackLogger, copied at
                    // instantiation; every pointer passed is a NUL-terminated string that lives
                    // until the call returns (the instance name, a static category name, the
                    // static "%s", and the buffer that was just terminated). The format consumes
                    // exactly one `char*` vararg.
                    unsafe {
                        logger(
                            callbacks.componentEnvironment,
                            self.name.as_ptr(),
                            status,
                            cat.c_name().as_ptr(),
                            c"%s".as_ptr(),
                            self.buf.as_ptr() as *const c_char,
                        );
                    }
                }
            }
            Callback::Fmi3 {
                environment,
                logger: Some(logger),
            } => {
                // SAFETY: `logger` is the importer's fmi3LogMessageCallback, copied at
                // instantiation with its instanceEnvironment; the category is a static
                // NUL-terminated string and the message the buffer just terminated, both alive
                // until the call returns. fmi3Status has fmi2Status's values (OK … Fatal).
                unsafe {
                    logger(
                        environment,
                        status,
                        cat.c_name().as_ptr(),
                        self.buf.as_ptr() as *const c_char,
                    );
                }
            }
            Callback::Fmi3 { logger: None, .. } => {}
        }
    }
}

/// The FMI 2.0 names whose FMI 3.0 counterparts are not the same name with `fmi3` (longest
/// first where one is a prefix of another).
const FMI3_RENAMED: &[(&str, &str)] = &[
    ("fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"),
    ("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2GetFMUstate", "fmi3GetFMUState"),
    ("fmi2SetFMUstate", "fmi3SetFMUState"),
    ("fmi2FreeFMUstate", "fmi3FreeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
    ("fmi2Instantiate", "fmi3Instantiate"),
];

/// The FMI 2.0 calls an FMI 3.0 function may serve its enumerations with
/// ([`LogSink::fmi3_caller`]).
const FMI3_THROUGH: &[&str] = &[
    "fmi2GetInteger",
    "fmi2SetInteger",
    "fmi2GetString",
    "fmi2SetString",
];

/// A message of the shared model code, as an FMI 3.0 instance's importer reads it: the FMI 2.0
/// function names (and status names) are replaced by FMI 3.0's, into `out` (cleared first;
/// no allocation when `out` has twice the message's capacity); those of [`FMI3_THROUGH`] by
/// `caller` when one is given.
pub(crate) fn fmi3_names(msg: &[u8], out: &mut Vec<u8>, caller: Option<&str>) {
    out.clear();
    let mut i = 0;
    while i < msg.len() {
        if msg[i..].starts_with(b"fmi2") {
            let rest = &msg[i..];
            let through = caller.and_then(|c| {
                FMI3_THROUGH
                    .iter()
                    .find(|from| rest.starts_with(from.as_bytes()))
                    .map(|from| (from.len(), c))
            });
            if let Some((n, to)) = through {
                out.extend_from_slice(to.as_bytes());
                i += n;
            } else if let Some((from, to)) = FMI3_RENAMED
                .iter()
                .find(|(from, _)| rest.starts_with(from.as_bytes()))
            {
                out.extend_from_slice(to.as_bytes());
                i += from.len();
            } else {
                out.extend_from_slice(b"fmi3");
                i += 4;
            }
        } else {
            out.push(msg[i]);
            i += 1;
        }
    }
}
