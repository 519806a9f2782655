//! A Co-Simulation instance (`fmi2Component`) and safe wrappers of the
//! `fmi2*` functions.
//!
//! Conventions:
//! * Functions whose only result is a status return [`Status`] as the FMU
//!   reported it. If the harness rejects a call before reaching the FMU
//!   (slice length mismatch, NUL inside a string, missing capability flag),
//!   the FMU is not called, `Status::Error` is returned, and a record with
//!   category `fmi-harness` explaining why is appended to the instance log.
//! * Functions that produce values return `Result<T, HarnessError>`; `Ok`
//!   for `fmi2OK` and `fmi2Warning`, [`HarnessError::Fmi`] (with the status
//!   and a copy of the log) otherwise.

use std::ffi::{CStr, CString};
use std::fmt;
use std::os::raw::{c_char, c_int, c_void};
use std::ptr::{self, NonNull};
use std::sync::atomic::Ordering;
use std::sync::Arc;

use crate::ffi::{
    self, Fmi2Boolean, Fmi2CallbackFunctions, Fmi2Component, Fmi2Functions, Fmi2StatusRaw,
    Fmi2String, FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_MODEL_EXCHANGE, FMI2_TRUE,
};
use crate::fmu::FmuInner;
use crate::log::{LogEnv, LogRecord, HARNESS_CATEGORY};
use crate::model_description::CoSimulation;
use crate::HarnessError;

#[path = "instance_me.rs"]
mod me;
pub use me::EventInfo;

pub use crate::state::FmuState;
use crate::state::{state_methods, StateFns};

/// The interface an instance is created for (the `fmuType` argument of `fmi2Instantiate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Interface {
    /// `fmi2ModelExchange` (0).
    ModelExchange,
    /// `fmi2CoSimulation` (1).
    CoSimulation,
}

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Status {
    /// `fmi2OK` (0)
    Ok,
    /// `fmi2Warning` (1)
    Warning,
    /// `fmi2Discard` (2)
    Discard,
    /// `fmi2Error` (3)
    Error,
    /// `fmi2Fatal` (4)
    Fatal,
    /// `fmi2Pending` (5)
    Pending,
}

impl Status {
    /// Converts the C value; `None` for values outside 0..=5.
    pub fn from_raw(raw: Fmi2StatusRaw) -> Option<Status> {
        Some(match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }

    /// The C value.
    pub fn to_raw(self) -> Fmi2StatusRaw {
        self as Fmi2StatusRaw
    }

    /// The C name in the edition of `function`: `fmi3Error` for an `fmi3…` function,
    /// `fmi2Error` otherwise (the [`Display`](fmt::Display) form).
    pub fn name_for(self, function: &str) -> String {
        let name = self.to_string();
        if function.starts_with("fmi3") {
            name.replacen("fmi2", "fmi3", 1)
        } else {
            name
        }
    }

    /// `true` for `Ok` and `Warning`, the statuses after which the
    /// computation may continue normally.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        })
    }
}

/// `fmi2StatusKind`, the argument of the `fmi2Get*Status` functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusKind {
    /// `fmi2DoStepStatus` (0), for `fmi2GetStatus`.
    DoStepStatus = 0,
    /// `fmi2PendingStatus` (1), for `fmi2GetStringStatus`.
    PendingStatus = 1,
    /// `fmi2LastSuccessfulTime` (2), for `fmi2GetRealStatus`.
    LastSuccessfulTime = 2,
    /// `fmi2Terminated` (3), for `fmi2GetBooleanStatus`.
    Terminated = 3,
}

/// Raw access to an instance for negative tests: the function table and the
/// `fmi2Component`. Calling through it is `unsafe` and bypasses every check.
#[derive(Debug, Clone, Copy)]
pub struct RawInstance<'a> {
    /// All resolved `fmi2*` functions.
    pub functions: &'a Fmi2Functions,
    /// The instance pointer returned by `fmi2Instantiate`.
    pub component: Fmi2Component,
}

/// One FMU instance created by `fmi2Instantiate(…, fmi2CoSimulation, …)` or, with
/// [`crate::Fmu::instantiate_me`], `fmi2Instantiate(…, fmi2ModelExchange, …)` (see
/// [`Instance::interface`]).
///
/// Callbacks passed to the FMU: a logger (C shim → per-instance log),
/// `calloc`/`free` as memory functions, no `stepFinished` (asynchronous
/// `fmi2DoStep` is not used), and a `componentEnvironment` pointing to the
/// instance's log sink. `visible` is `fmi2False`.
///
/// Dropping the instance calls `fmi2FreeInstance`; the callback struct, the
/// log sink and the strings passed to `fmi2Instantiate` are kept alive until
/// after that call returns.
pub struct Instance {
    component: NonNull<c_void>,
    base: Base,
    _callbacks: CallbackBox,
    _c_strings: [CString; 3],
}

/// What an instance of either FMI edition has besides its C pointer: its FMU, interface,
/// name and log sink, and its place in the FMU's count of live instances (taken in
/// [`Base::new`], given back on drop), with the conventions of the module docs for
/// statuses and refusals.
pub(crate) struct Base {
    pub(crate) fmu: Arc<FmuInner>,
    pub(crate) interface: Interface,
    pub(crate) name: String,
    // Not a Box: the FMU holds a raw pointer to it for the whole life of the instance, so it
    // must not be asserted unique while it runs.
    pub(crate) log: Arc<LogEnv>,
}

impl Base {
    /// Counts a new live instance of `fmu` (refused if the FMU can be instantiated only once
    /// per process and one is alive) and makes its log sink.
    pub(crate) fn new(
        fmu: Arc<FmuInner>,
        interface: Interface,
        name: &str,
        once: bool,
        echo: bool,
    ) -> Result<Base, HarnessError> {
        if once {
            if fmu
                .live_instances
                .compare_exchange(0, 1, Ordering::SeqCst, Ordering::SeqCst)
                .is_err()
            {
                return Err(HarnessError::InvalidArgument(
                    "canBeInstantiatedOnlyOncePerProcess=true and an instance is already alive"
                        .into(),
                ));
            }
        } else {
            fmu.live_instances.fetch_add(1, Ordering::SeqCst);
        }
        Ok(Base {
            fmu,
            interface,
            name: name.to_string(),
            log: Arc::new(LogEnv::new(echo, name)),
        })
    }

    /// The pointer handed to the FMU as its component / instance environment.
    pub(crate) fn environment(&self) -> *mut c_void {
        Arc::as_ptr(&self.log) as *mut c_void
    }

    /// Appends a record with the harness's own category to the log.
    pub(crate) fn note(&self, status: Status, message: String) {
        self.log.push(
            &self.name,
            LogRecord {
                status,
                category: HARNESS_CATEGORY.to_string(),
                message,
            },
        );
    }

    /// Records a harness-side rejection in the log and returns `Status::Error`.
    pub(crate) fn reject(&self, function: &str, why: String) -> Status {
        self.note(Status::Error, format!("{function} not called: {why}"));
        Status::Error
    }

    /// Converts a raw status, logging values outside the range of the function's edition
    /// (reported as `Fatal`; FMI 3.0 has no Pending).
    pub(crate) fn status(&self, function: &str, raw: Fmi2StatusRaw) -> Status {
        let edition = if function.starts_with("fmi3") {
            "fmi3Status"
        } else {
            "fmi2Status"
        };
        Status::from_raw(raw)
            .filter(|s| !(*s == Status::Pending && edition == "fmi3Status"))
            .unwrap_or_else(|| {
                self.note(
                    Status::Fatal,
                    format!("{function} returned invalid {edition} value {raw}"),
                );
                Status::Fatal
            })
    }

    pub(crate) fn check(&self, function: &'static str, status: Status) -> Result<(), HarnessError> {
        if status.is_success() {
            Ok(())
        } else {
            Err(self.fmi_error(function, status))
        }
    }

    pub(crate) fn fmi_error(&self, function: &'static str, status: Status) -> HarnessError {
        HarnessError::Fmi {
            function,
            status,
            log: self.log.snapshot(),
        }
    }

    pub(crate) fn lengths(
        &self,
        function: &str,
        what: &str,
        expected: usize,
        got: usize,
    ) -> Option<Status> {
        (expected != got).then(|| {
            self.reject(
                function,
                format!("{what} has length {got}, expected {expected}"),
            )
        })
    }

    /// A capability flag of the interface this instance was created for.
    pub(crate) fn capability(
        &self,
        cs: fn(&CoSimulation) -> bool,
        me: fn(&crate::model_description::ModelExchange) -> bool,
    ) -> bool {
        let md = &self.fmu.model_description;
        match self.interface {
            Interface::CoSimulation => md.co_simulation.as_ref().is_some_and(cs),
            Interface::ModelExchange => md.model_exchange.as_ref().is_some_and(me),
        }
    }

    /// `require` of the instance methods: `Unsupported(name)` unless `flag`.
    pub(crate) fn require(&self, flag: bool, name: &'static str) -> Result<(), HarnessError> {
        if flag {
            Ok(())
        } else {
            Err(HarnessError::Unsupported(name))
        }
    }
}

impl Drop for Base {
    fn drop(&mut self) {
        self.fmu.live_instances.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The accessors every instance type has (name, model description, log), written once.
macro_rules! base_accessors {
    () => {
        /// The instance name passed to the instantiate function.
        pub fn name(&self) -> &str {
            &self.base.name
        }

        /// The FMU's model description (for FMI 3.0 its scalar view; see
        /// [`crate::model_description::fmi3`]).
        pub fn model_description(&self) -> &crate::ModelDescription {
            &self.base.fmu.model_description
        }

        /// The interface this instance was instantiated for.
        pub fn interface(&self) -> Interface {
            self.base.interface
        }

        /// A copy of all log records received so far.
        pub fn log(&self) -> Vec<LogRecord> {
            self.base.log.snapshot()
        }

        /// Removes and returns all log records received so far.
        pub fn take_log(&self) -> Vec<LogRecord> {
            self.base.log.take()
        }

        /// Number of log records currently held.
        pub fn log_len(&self) -> usize {
            self.base.log.len()
        }

        /// Records from position `start` on (e.g. a previous `log_len()`).
        pub fn log_since(&self, start: usize) -> Vec<LogRecord> {
            self.base.log.records_since(start)
        }

        /// Turns echoing of log records to stderr on or off.
        pub fn set_echo(&self, on: bool) {
            self.base.log.set_echo(on);
        }

        /// Number of continuous states (`<Derivatives>` / `<ContinuousStateDerivative>`
        /// entries of the model description).
        pub fn state_count(&self) -> usize {
            self.base
                .fmu
                .model_description
                .model_structure
                .derivatives
                .len()
        }

        /// Number of event indicators of the model description.
        pub fn event_indicator_count(&self) -> usize {
            self.base.fmu.model_description.event_indicator_count()
        }
    };
}
pub(crate) use base_accessors;

// SAFETY: `Instance` is `!Sync`, so at most one thread at a time can call
// into a given `fmi2Component`, which is exactly what FMI 2.0 requires of an
// importer (the functions of one instance need not be reentrant, but nothing
// in FMI 2.0 ties an instance to the thread that created it). The log sink
// the FMU calls back into is synchronised (Mutex/atomics), the callback
// struct and strings are immutable, and `FmuInner` (library + function table)
// is only read. Instances of the *same* FMU on different threads rely on the
// FMU not sharing mutable global state between instances, which FMI 2.0
// assumes unless `canBeInstantiatedOnlyOncePerProcess` is set — and then the
// harness refuses a second live instance.
unsafe impl Send for Instance {}

impl fmt::Debug for Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.base.name)
            .field("component", &self.component)
            .finish()
    }
}

fn cstring(what: &str, s: &str) -> Result<CString, HarnessError> {
    CString::new(s)
        .map_err(|_| HarnessError::InvalidArgument(format!("{what} {s:?} contains a NUL byte")))
}

impl Instance {
    pub(crate) fn new(
        fmu: Arc<FmuInner>,
        instance_name: &str,
        guid: &str,
        logging_on: bool,
        echo: bool,
        interface: Interface,
    ) -> Result<Instance, HarnessError> {
        let md = &fmu.model_description;
        let once = match interface {
            Interface::CoSimulation => {
                md.co_simulation()?
                    .can_be_instantiated_only_once_per_process
            }
            Interface::ModelExchange => {
                if fmu.fmi2().is_some_and(|f| f.model_exchange.is_none()) {
                    return Err(HarnessError::Unsupported(
                        "Model Exchange (the binary does not export the fmi2 model-exchange functions)",
                    ));
                }
                md.model_exchange()?
                    .can_be_instantiated_only_once_per_process
            }
        };
        let c_name = cstring("instance name", instance_name)?;
        let c_guid = cstring("GUID", guid)?;
        let c_uri = cstring("resource URI", &fmu.resource_uri)?;
        let base = Base::new(fmu, interface, instance_name, once, echo)?;
        let callbacks = CallbackBox::new(Fmi2CallbackFunctions {
            logger: Some(ffi::fmi_harness_logger),
            allocate_memory: Some(ffi::calloc),
            free_memory: Some(ffi::free),
            step_finished: None,
            component_environment: base.environment(),
        });
        let f = base.fmu.fmi2().ok_or(HarnessError::Incompatible(
            "an FMI 3.0 FMU is instantiated with Fmu::instantiate3 (or Fmu::instantiate_any)"
                .into(),
        ))?;
        // SAFETY: all string arguments are NUL-terminated CStrings, and the
        // callback struct and the LogEnv its componentEnvironment points to
        // are heap allocations the Instance keeps until after fmi2FreeInstance;
        // the prototype matches fmi2InstantiateTYPE.
        let component = unsafe {
            (f.instantiate)(
                c_name.as_ptr(),
                match interface {
                    Interface::CoSimulation => FMI2_CO_SIMULATION,
                    Interface::ModelExchange => FMI2_MODEL_EXCHANGE,
                },
                c_guid.as_ptr(),
                c_uri.as_ptr(),
                callbacks.as_ptr(),
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        let Some(component) = NonNull::new(component) else {
            return Err(HarnessError::InstantiateFailed {
                log: base.log.take(),
            });
        };
        Ok(Instance {
            component,
            base,
            _callbacks: callbacks,
            _c_strings: [c_name, c_guid, c_uri],
        })
    }

    fn c(&self) -> Fmi2Component {
        self.component.as_ptr()
    }

    fn f(&self) -> &Fmi2Functions {
        self.base
            .fmu
            .fmi2()
            .expect("an FMI 2.0 instance's FMU has the FMI 2.0 functions")
    }

    fn cs(&self) -> &CoSimulation {
        // `Instance::new` succeeded, so <CoSimulation> exists; fall back to a
        // all-false capability set rather than panicking.
        static NONE: CoSimulation = CoSimulation {
            model_identifier: String::new(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: false,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
        };
        self.base
            .fmu
            .model_description
            .co_simulation
            .as_ref()
            .unwrap_or(&NONE)
    }

    pub(crate) fn fmi_error(&self, function: &'static str, status: Status) -> HarnessError {
        self.base.fmi_error(function, status)
    }

    // ---- accessors ---------------------------------------------------------

    base_accessors!();

    /// Raw function table and component pointer, for negative tests that
    /// need to call `fmi2*` functions out of sequence or with bad arguments.
    pub fn raw(&self) -> RawInstance<'_> {
        RawInstance {
            functions: self.f(),
            component: self.c(),
        }
    }

    // ---- common functions --------------------------------------------------

    /// `fmi2SetDebugLogging`. An empty `categories` means "all categories".
    pub fn set_debug_logging(&self, logging_on: bool, categories: &[&str]) -> Status {
        const F: &str = "fmi2SetDebugLogging";
        let Some(owned) = crate::instance3::c_strings(categories) else {
            return self.base.reject(F, "a category contains a NUL byte".into());
        };
        let ptrs: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let arr = if ptrs.is_empty() {
            ptr::null()
        } else {
            ptrs.as_ptr()
        };
        // SAFETY: `arr` points to `ptrs.len()` valid C strings (or is NULL
        // with count 0), all alive for the call; `c()` is a live instance.
        let raw = unsafe {
            (self.f().set_debug_logging)(
                self.c(),
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
                ptrs.len(),
                arr,
            )
        };
        self.base.status(F, raw)
    }

    /// `fmi2SetupExperiment`. `None` tolerance / stop time are passed as
    /// "not defined" (`toleranceDefined` / `stopTimeDefined` = fmi2False).
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        // SAFETY: scalar arguments only; `c()` is a live instance.
        let raw = unsafe {
            (self.f().setup_experiment)(
                self.c(),
                tolerance.is_some() as Fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some() as Fmi2Boolean,
                stop_time.unwrap_or(0.0),
            )
        };
        self.base.status("fmi2SetupExperiment", raw)
    }

    fn call0(&self, function: &'static str, f: ffi::Fmi2ComponentFn) -> Status {
        // SAFETY: `f` is one of the fmi2*(fmi2Component) functions from the
        // table of this instance's FMU; `c()` is a live instance.
        let raw = unsafe { f(self.c()) };
        self.base.status(function, raw)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&self) -> Status {
        self.call0(
            "fmi2EnterInitializationMode",
            self.f().enter_initialization_mode,
        )
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Status {
        self.call0(
            "fmi2ExitInitializationMode",
            self.f().exit_initialization_mode,
        )
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> Status {
        self.call0("fmi2Terminate", self.f().terminate)
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> Status {
        self.call0("fmi2Reset", self.f().reset)
    }

    // ---- getters -----------------------------------------------------------

    /// `fmi2GetReal` into a caller-provided buffer (no allocation).
    /// `values.len()` must equal `vrs.len()`.
    pub fn get_real_into(&self, vrs: &[u32], values: &mut [f64]) -> Status {
        const F: &str = "fmi2GetReal";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        // SAFETY: both arrays have vrs.len() elements; the output buffer is
        // writable; `c()` is a live instance.
        let raw =
            unsafe { (self.f().get_real)(self.c(), vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.base.status(F, raw)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, HarnessError> {
        let mut v = vec![0.0; vrs.len()];
        let s = self.get_real_into(vrs, &mut v);
        self.base.check("fmi2GetReal", s).map(|_| v)
    }

    /// `fmi2GetInteger` into a caller-provided buffer (no allocation).
    pub fn get_integer_into(&self, vrs: &[u32], values: &mut [i32]) -> Status {
        const F: &str = "fmi2GetInteger";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        // SAFETY: both arrays have vrs.len() elements; the output buffer is
        // writable; `c()` is a live instance.
        let raw = unsafe {
            (self.f().get_integer)(self.c(), vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.base.status(F, raw)
    }

    /// `fmi2GetInteger` (also used for Enumeration variables).
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, HarnessError> {
        let mut v = vec![0; vrs.len()];
        let s = self.get_integer_into(vrs, &mut v);
        self.base.check("fmi2GetInteger", s).map(|_| v)
    }

    /// `fmi2GetBoolean` (any non-zero `fmi2Boolean` is `true`).
    pub fn get_boolean(&self, vrs: &[u32]) -> Result<Vec<bool>, HarnessError> {
        const F: &str = "fmi2GetBoolean";
        let mut v: Vec<Fmi2Boolean> = vec![FMI2_FALSE; vrs.len()];
        // SAFETY: both arrays have vrs.len() elements; the output buffer is
        // writable; `c()` is a live instance.
        let raw =
            unsafe { (self.f().get_boolean)(self.c(), vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        let s = self.base.status(F, raw);
        self.base
            .check(F, s)
            .map(|_| v.into_iter().map(|b| b != FMI2_FALSE).collect())
    }

    /// `fmi2GetString`. The strings are copied immediately (the FMU's
    /// pointers are only valid until its next call).
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, HarnessError> {
        const F: &str = "fmi2GetString";
        let mut v: Vec<Fmi2String> = vec![ptr::null(); vrs.len()];
        // SAFETY: both arrays have vrs.len() elements; the output buffer is
        // writable; `c()` is a live instance.
        let raw =
            unsafe { (self.f().get_string)(self.c(), vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        let s = self.base.status(F, raw);
        self.base.check(F, s)?;
        v.iter()
            .zip(vrs)
            .map(|(&p, vr)| {
                if p.is_null() {
                    Err(HarnessError::Incompatible(format!(
                        "fmi2GetString returned a NULL string for value reference {vr}"
                    )))
                } else {
                    // SAFETY: non-NULL, and the FMU guarantees a NUL-terminated
                    // string valid until its next call; we copy it right away.
                    Ok(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
                }
            })
            .collect()
    }

    // ---- setters -----------------------------------------------------------

    /// `fmi2SetReal`. `values.len()` must equal `vrs.len()`.
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Status {
        const F: &str = "fmi2SetReal";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        // SAFETY: both arrays have vrs.len() readable elements; `c()` is a
        // live instance.
        let raw =
            unsafe { (self.f().set_real)(self.c(), vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.base.status(F, raw)
    }

    /// `fmi2SetInteger` (also for Enumeration variables).
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Status {
        const F: &str = "fmi2SetInteger";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        // SAFETY: both arrays have vrs.len() readable elements; `c()` is a
        // live instance.
        let raw =
            unsafe { (self.f().set_integer)(self.c(), vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.base.status(F, raw)
    }

    /// `fmi2SetBoolean` (`true` → fmi2True, `false` → fmi2False).
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Status {
        const F: &str = "fmi2SetBoolean";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        let v: Vec<Fmi2Boolean> = values
            .iter()
            .map(|&b| if b { FMI2_TRUE } else { FMI2_FALSE })
            .collect();
        // SAFETY: both arrays have vrs.len() readable elements; `c()` is a
        // live instance.
        let raw = unsafe { (self.f().set_boolean)(self.c(), vrs.as_ptr(), vrs.len(), v.as_ptr()) };
        self.base.status(F, raw)
    }

    /// `fmi2SetString`. Strings containing NUL bytes are rejected.
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Status {
        const F: &str = "fmi2SetString";
        if let Some(s) = self.base.lengths(F, "values", vrs.len(), values.len()) {
            return s;
        }
        let Some(owned) = crate::instance3::c_strings(values) else {
            return self.base.reject(F, "a value contains a NUL byte".into());
        };
        let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: `ptrs` holds vrs.len() NUL-terminated strings that outlive
        // the call (FMI 2.0: the FMU copies them); `c()` is a live instance.
        let raw =
            unsafe { (self.f().set_string)(self.c(), vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.base.status(F, raw)
    }

    // ---- co-simulation -----------------------------------------------------

    /// `fmi2DoStep(currentCommunicationPoint, communicationStepSize,
    /// noSetFMUStatePriorToCurrentPoint)`.
    pub fn do_step(
        &self,
        current_communication_point: f64,
        step_size: f64,
        no_set_fmu_state_prior: bool,
    ) -> Status {
        // SAFETY: scalar arguments only; `c()` is a live instance.
        let raw = unsafe {
            (self.f().do_step)(
                self.c(),
                current_communication_point,
                step_size,
                if no_set_fmu_state_prior {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
            )
        };
        self.base.status("fmi2DoStep", raw)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&self) -> Status {
        self.call0("fmi2CancelStep", self.f().cancel_step)
    }

    /// `fmi2SetRealInputDerivatives`. Requires `canInterpolateInputs`; all
    /// three slices must have the same length and orders must be ≥ 1.
    pub fn set_real_input_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        if !self.cs().can_interpolate_inputs {
            return self.base.reject(F, "canInterpolateInputs is false".into());
        }
        if let Some(s) = self
            .base
            .lengths(F, "orders", vrs.len(), orders.len())
            .or_else(|| self.base.lengths(F, "values", vrs.len(), values.len()))
        {
            return s;
        }
        if let Some(o) = orders.iter().find(|&&o| o < 1) {
            return self.base.reject(F, format!("derivative order {o} < 1"));
        }
        // SAFETY: all three arrays have vrs.len() readable elements; `c()` is
        // a live instance.
        let raw = unsafe {
            (self.f().set_real_input_derivatives)(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        };
        self.base.status(F, raw)
    }

    /// `fmi2GetRealOutputDerivatives`. Orders must be in
    /// `1..=maxOutputDerivativeOrder`.
    pub fn get_real_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
    ) -> Result<Vec<f64>, HarnessError> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        let max = self.cs().max_output_derivative_order;
        if orders.len() != vrs.len() {
            return Err(HarnessError::InvalidArgument(format!(
                "{F}: {} orders for {} value references",
                orders.len(),
                vrs.len()
            )));
        }
        if let Some(o) = orders.iter().find(|&&o| o < 1 || o as u32 > max) {
            return Err(HarnessError::InvalidArgument(format!(
                "{F}: order {o} outside 1..={max} (maxOutputDerivativeOrder)"
            )));
        }
        let mut v = vec![0.0; vrs.len()];
        // SAFETY: all arrays have vrs.len() elements, `v` is writable; `c()`
        // is a live instance.
        let raw = unsafe {
            (self.f().get_real_output_derivatives)(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                v.as_mut_ptr(),
            )
        };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| v)
    }

    /// `fmi2GetStatus(kind)`: the status value the FMU reports (the call's
    /// own status must be OK/Warning, `Discard` means "not available").
    pub fn get_status(&self, kind: StatusKind) -> Result<Status, HarnessError> {
        const F: &str = "fmi2GetStatus";
        let mut value: Fmi2StatusRaw = 0;
        // SAFETY: `value` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { (self.f().get_status)(self.c(), kind as c_int, &mut value) };
        let s = self.base.status(F, raw);
        self.base.check(F, s)?;
        Ok(self.base.status(F, value))
    }

    /// `fmi2GetRealStatus(kind)` (e.g. `LastSuccessfulTime`).
    pub fn get_real_status(&self, kind: StatusKind) -> Result<f64, HarnessError> {
        const F: &str = "fmi2GetRealStatus";
        let mut value = 0.0;
        // SAFETY: `value` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { (self.f().get_real_status)(self.c(), kind as c_int, &mut value) };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| value)
    }

    /// `fmi2GetIntegerStatus(kind)`.
    pub fn get_integer_status(&self, kind: StatusKind) -> Result<i32, HarnessError> {
        const F: &str = "fmi2GetIntegerStatus";
        let mut value = 0;
        // SAFETY: `value` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { (self.f().get_integer_status)(self.c(), kind as c_int, &mut value) };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| value)
    }

    /// `fmi2GetBooleanStatus(kind)` (e.g. `Terminated`).
    pub fn get_boolean_status(&self, kind: StatusKind) -> Result<bool, HarnessError> {
        const F: &str = "fmi2GetBooleanStatus";
        let mut value: Fmi2Boolean = FMI2_FALSE;
        // SAFETY: `value` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { (self.f().get_boolean_status)(self.c(), kind as c_int, &mut value) };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| value != FMI2_FALSE)
    }

    /// `fmi2GetStringStatus(kind)` (e.g. `PendingStatus`).
    pub fn get_string_status(&self, kind: StatusKind) -> Result<String, HarnessError> {
        const F: &str = "fmi2GetStringStatus";
        let mut value: Fmi2String = ptr::null();
        // SAFETY: `value` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { (self.f().get_string_status)(self.c(), kind as c_int, &mut value) };
        let s = self.base.status(F, raw);
        self.base.check(F, s)?;
        if value.is_null() {
            return Ok(String::new());
        }
        // SAFETY: non-NULL NUL-terminated string owned by the FMU, valid
        // until its next call; copied immediately.
        Ok(unsafe { CStr::from_ptr(value) }
            .to_string_lossy()
            .into_owned())
    }

    // ---- FMU state ---------------------------------------------------------

    fn state_fns(&self) -> StateFns<c_char> {
        let f = self.f();
        StateFns {
            get: f.get_fmu_state,
            set: f.set_fmu_state,
            free: f.free_fmu_state,
            size: f.serialized_fmu_state_size,
            serialize: f.serialize_fmu_state,
            deserialize: f.deserialize_fmu_state,
            names: [
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2FreeFMUstate",
                "fmi2SerializedFMUstateSize",
                "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate",
            ],
            can_get_and_set: (
                self.base.capability(
                    |c| c.can_get_and_set_fmu_state,
                    |m| m.can_get_and_set_fmu_state,
                ),
                "canGetAndSetFMUstate",
            ),
            can_serialize: (
                self.base
                    .capability(|c| c.can_serialize_fmu_state, |m| m.can_serialize_fmu_state),
                "canSerializeFMUstate",
            ),
        }
    }

    state_methods!(
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate"
    );

    /// `fmi2GetDirectionalDerivative`: returns `dv_unknown = J · dv_known`
    /// with `J = ∂unknowns/∂knowns` (requires `providesDirectionalDerivative`).
    pub fn get_directional_derivative(
        &self,
        unknown_vrs: &[u32],
        known_vrs: &[u32],
        dv_known: &[f64],
    ) -> Result<Vec<f64>, HarnessError> {
        const F: &str = "fmi2GetDirectionalDerivative";
        self.base.require(
            self.base.capability(
                |c| c.provides_directional_derivative,
                |m| m.provides_directional_derivative,
            ),
            "providesDirectionalDerivative",
        )?;
        if dv_known.len() != known_vrs.len() {
            return Err(HarnessError::InvalidArgument(format!(
                "{F}: {} seed values for {} known value references",
                dv_known.len(),
                known_vrs.len()
            )));
        }
        let mut out = vec![0.0; unknown_vrs.len()];
        // SAFETY: array lengths match the counts passed; `out` is writable;
        // `c()` is a live instance.
        let raw = unsafe {
            (self.f().get_directional_derivative)(
                self.c(),
                unknown_vrs.as_ptr(),
                unknown_vrs.len(),
                known_vrs.as_ptr(),
                known_vrs.len(),
                dv_known.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| out)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `component` came from fmi2Instantiate of this FMU and is
        // freed exactly once, here. No `FmuState` can outlive `self` (they
        // borrow it), so all states were already freed. The callbacks, log
        // sink and strings are dropped only after this call returns, and the
        // library stays loaded because `self.fmu` is still alive.
        unsafe { (self.f().free_instance)(self.c()) };
    }
}

/// Owns the `fmi2CallbackFunctions` handed to the FMU. Held as a raw
/// pointer (not a `Box`) because the FMU keeps and reads its own pointer to
/// the struct until `fmi2FreeInstance`.
struct CallbackBox(NonNull<Fmi2CallbackFunctions>);

impl CallbackBox {
    fn new(callbacks: Fmi2CallbackFunctions) -> Self {
        CallbackBox(NonNull::from(Box::leak(Box::new(callbacks))))
    }

    fn as_ptr(&self) -> *const Fmi2CallbackFunctions {
        self.0.as_ptr()
    }
}

impl Drop for CallbackBox {
    fn drop(&mut self) {
        // SAFETY: the pointer came from `Box::leak` in `CallbackBox::new` and
        // is reclaimed exactly once, here. It is dropped after
        // fmi2FreeInstance (it is a field of `Instance`, whose Drop body runs
        // first) or after a failed fmi2Instantiate, so the FMU no longer uses it.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}
