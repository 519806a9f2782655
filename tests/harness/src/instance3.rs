//! An FMI 3.0 instance (`fmi3Instance`, Co-Simulation or Model Exchange) and safe wrappers of
//! the `fmi3*` functions, with the conventions of the FMI 2.0 [`crate::Instance`]:
//!
//! * functions whose only result is a status return [`Status`] as the FMU reported it; a call
//!   the harness refuses (an ME function on a CS instance, a NUL inside a string) does not
//!   reach the FMU, returns `Status::Error` and leaves a record with category `fmi-harness`;
//! * functions that produce values return `Result`: `Ok` for `fmi3OK`/`fmi3Warning`,
//!   [`HarnessError::Fmi`] with the status and a copy of the log otherwise.
//!
//! Value references are FMI 3.0's: an array is got and set as a whole, `values.len()` is
//! passed as `nValues` (the FMU checks it against the value references); the `…_vec`
//! getters size their result from the model description. The callbacks: the log-message
//! callback (records in the instance log), no intermediate update, `instanceEnvironment`
//! pointing to the log sink; `visible` is false, Co-Simulation is instantiated without event
//! mode and without early return.

use std::ffi::{CStr, CString};
use std::fmt;
use std::os::raw::c_void;
use std::ptr::{self, NonNull};
use std::sync::Arc;

use crate::ffi3::{
    Fmi3Boolean, Fmi3CsFunctions, Fmi3Functions, Fmi3Get, Fmi3GetVector, Fmi3Instance,
    Fmi3InstanceFn, Fmi3MeFunctions, Fmi3Set, Fmi3String, FMI3_FALSE, FMI3_TRUE,
};
use crate::fmu::FmuInner;
use crate::instance::{base_accessors, Base, EventInfo, Interface, Status};
use crate::log::{fmi3_log_message, LogRecord};
use crate::model_description::fmi3::ModelDescription3;
use crate::state::{state_methods, StateFns};
use crate::HarnessError;

/// Raw access to an FMI 3.0 instance for negative tests: the function table and the
/// `fmi3Instance`. Calling through it is `unsafe` and bypasses every check.
#[derive(Debug, Clone, Copy)]
pub struct RawInstance3<'a> {
    /// All resolved `fmi3*` functions.
    pub functions: &'a Fmi3Functions,
    /// The instance pointer returned by `fmi3Instantiate…`.
    pub instance: Fmi3Instance,
}

/// What `fmi3DoStep` returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The call's status.
    pub status: Status,
    /// `eventHandlingNeeded`.
    pub event_handling_needed: bool,
    /// `terminateSimulation`.
    pub terminate_simulation: bool,
    /// `earlyReturn`.
    pub early_return: bool,
    /// `lastSuccessfulTime`.
    pub last_successful_time: f64,
}

/// One FMI 3.0 instance created by `fmi3InstantiateCoSimulation` or
/// `fmi3InstantiateModelExchange` (see [`Instance3::interface`]). Dropping it calls
/// `fmi3FreeInstance`; the log sink and the strings passed at instantiation live until after
/// that call.
pub struct Instance3 {
    instance: NonNull<c_void>,
    base: Base,
    _c_strings: [CString; 3],
}

// SAFETY: as for `Instance`: `Instance3` is `!Sync`, so one thread at a time calls into a
// given instance, which is what FMI 3.0 requires; the log sink is synchronised, the strings
// immutable, `FmuInner` only read.
unsafe impl Send for Instance3 {}

impl fmt::Debug for Instance3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Instance3")
            .field("name", &self.base.name)
            .field("instance", &self.instance)
            .finish()
    }
}

fn cstring(what: &str, s: &str) -> Result<CString, HarnessError> {
    CString::new(s)
        .map_err(|_| HarnessError::InvalidArgument(format!("{what} {s:?} contains a NUL byte")))
}

fn b3(b: bool) -> Fmi3Boolean {
    if b {
        FMI3_TRUE
    } else {
        FMI3_FALSE
    }
}

impl Instance3 {
    pub(crate) fn new(
        fmu: Arc<FmuInner>,
        instance_name: &str,
        logging_on: bool,
        echo: bool,
        interface: Interface,
    ) -> Result<Instance3, HarnessError> {
        let f = *fmu.fmi3().ok_or(HarnessError::Incompatible(
            "an FMI 2.0 FMU is instantiated with Fmu::instantiate (or Fmu::instantiate_any)".into(),
        ))?;
        let md = &fmu.model_description;
        let once = match interface {
            Interface::CoSimulation => {
                if f.co_simulation.is_none() {
                    return Err(HarnessError::NotCoSimulation);
                }
                md.co_simulation()?
                    .can_be_instantiated_only_once_per_process
            }
            Interface::ModelExchange => {
                if f.model_exchange.is_none() {
                    return Err(HarnessError::Unsupported(
                        "Model Exchange (no <ModelExchange> naming this binary, or it does not \
                         export the fmi3 model-exchange functions)",
                    ));
                }
                md.model_exchange()?
                    .can_be_instantiated_only_once_per_process
            }
        };
        let c_name = cstring("instance name", instance_name)?;
        let c_token = cstring("instantiation token", &md.guid)?;
        let c_resource = cstring("resource path", &fmu.resource_uri)?;
        let resources = fmu.unpack_dir.join("resources").is_dir();
        let base = Base::new(fmu, interface, instance_name, once, echo)?;
        let resource = if resources {
            c_resource.as_ptr()
        } else {
            ptr::null()
        };
        // SAFETY: the strings are NUL-terminated and kept until after fmi3FreeInstance; the
        // environment is the instance's LogEnv (an Arc it keeps as long), the logger matches
        // fmi3LogMessageCallback; no required intermediate variables (NULL, 0), no
        // intermediate-update callback. The prototypes are fmi3FunctionTypes.h's.
        let instance = unsafe {
            match (interface, f.co_simulation, f.model_exchange) {
                (Interface::CoSimulation, Some(cs), _) => (cs.instantiate)(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    resource,
                    FMI3_FALSE,
                    b3(logging_on),
                    FMI3_FALSE,
                    FMI3_FALSE,
                    ptr::null(),
                    0,
                    base.environment(),
                    Some(fmi3_log_message),
                    None,
                ),
                (Interface::ModelExchange, _, Some(me)) => (me.instantiate)(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    resource,
                    FMI3_FALSE,
                    b3(logging_on),
                    base.environment(),
                    Some(fmi3_log_message),
                ),
                _ => ptr::null_mut(),
            }
        };
        let Some(instance) = NonNull::new(instance) else {
            return Err(HarnessError::InstantiateFailed {
                log: base.log.take(),
            });
        };
        Ok(Instance3 {
            instance,
            base,
            _c_strings: [c_name, c_token, c_resource],
        })
    }

    fn c(&self) -> Fmi3Instance {
        self.instance.as_ptr()
    }

    fn f(&self) -> &Fmi3Functions {
        self.base
            .fmu
            .fmi3()
            .expect("an FMI 3.0 instance's FMU has the FMI 3.0 functions")
    }

    base_accessors!();

    /// The FMI 3.0 model description (the FMU's `modelDescription.xml` as written).
    pub fn model_description3(&self) -> &ModelDescription3 {
        self.base
            .fmu
            .model_description
            .fmi3()
            .expect("an FMI 3.0 FMU has an FMI 3.0 description")
    }

    /// Raw function table and instance pointer, for negative tests.
    pub fn raw(&self) -> RawInstance3<'_> {
        RawInstance3 {
            functions: self.f(),
            instance: self.c(),
        }
    }

    pub(crate) fn fmi_error(&self, function: &'static str, status: Status) -> HarnessError {
        self.base.fmi_error(function, status)
    }

    /// The Model Exchange functions, or the reason the call is refused.
    fn me(&self, function: &str) -> Result<&Fmi3MeFunctions, Status> {
        if self.base.interface != Interface::ModelExchange {
            return Err(self.base.reject(
                function,
                "the instance was instantiated for Co-Simulation".into(),
            ));
        }
        self.f().model_exchange.as_ref().ok_or_else(|| {
            self.base
                .reject(function, "no Model Exchange functions".into())
        })
    }

    /// The Co-Simulation functions, or the reason the call is refused.
    fn cs(&self, function: &str) -> Result<&Fmi3CsFunctions, Status> {
        if self.base.interface != Interface::CoSimulation {
            return Err(self.base.reject(
                function,
                "the instance was instantiated for Model Exchange".into(),
            ));
        }
        self.f().co_simulation.as_ref().ok_or_else(|| {
            self.base
                .reject(function, "no Co-Simulation functions".into())
        })
    }

    fn call0(&self, function: &'static str, f: Fmi3InstanceFn) -> Status {
        // SAFETY: `f` is one of the fmi3*(fmi3Instance) functions of this instance's FMU;
        // `c()` is a live instance.
        let raw = unsafe { f(self.c()) };
        self.base.status(function, raw)
    }

    // ---- common functions ----------------------------------------------------

    /// `fmi3SetDebugLogging`. An empty `categories` means "all categories".
    pub fn set_debug_logging(&self, logging_on: bool, categories: &[&str]) -> Status {
        const F: &str = "fmi3SetDebugLogging";
        let Some(owned) = c_strings(categories) else {
            return self.base.reject(F, "a category contains a NUL byte".into());
        };
        let ptrs: Vec<Fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
        let arr = if ptrs.is_empty() {
            ptr::null()
        } else {
            ptrs.as_ptr()
        };
        // SAFETY: `arr` points to `ptrs.len()` valid C strings (or is NULL with count 0);
        // `c()` is a live instance.
        let raw =
            unsafe { (self.f().set_debug_logging)(self.c(), b3(logging_on), ptrs.len(), arr) };
        self.base.status(F, raw)
    }

    /// `fmi3EnterInitializationMode(tolerance, startTime, stopTime)`; `None` is passed as
    /// "not defined".
    pub fn enter_initialization_mode(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        // SAFETY: scalar arguments only; `c()` is a live instance.
        let raw = unsafe {
            (self.f().enter_initialization_mode)(
                self.c(),
                b3(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                b3(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.base.status("fmi3EnterInitializationMode", raw)
    }

    /// `fmi3ExitInitializationMode` (Co-Simulation then is in Step Mode, Model Exchange in
    /// Event Mode).
    pub fn exit_initialization_mode(&self) -> Status {
        self.call0(
            "fmi3ExitInitializationMode",
            self.f().exit_initialization_mode,
        )
    }

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&self) -> Status {
        self.call0("fmi3EnterEventMode", self.f().enter_event_mode)
    }

    /// `fmi3Terminate`.
    pub fn terminate(&self) -> Status {
        self.call0("fmi3Terminate", self.f().terminate)
    }

    /// `fmi3Reset`.
    pub fn reset(&self) -> Status {
        self.call0("fmi3Reset", self.f().reset)
    }

    /// `fmi3EnterConfigurationMode`.
    pub fn enter_configuration_mode(&self) -> Status {
        self.call0(
            "fmi3EnterConfigurationMode",
            self.f().enter_configuration_mode,
        )
    }

    /// `fmi3ExitConfigurationMode`.
    pub fn exit_configuration_mode(&self) -> Status {
        self.call0(
            "fmi3ExitConfigurationMode",
            self.f().exit_configuration_mode,
        )
    }

    // ---- getters and setters ----------------------------------------------------

    fn get<T>(&self, function: &'static str, f: Fmi3Get<T>, vrs: &[u32], out: &mut [T]) -> Status {
        // SAFETY: `vrs` has vrs.len() elements, `out` out.len() writable ones, the counts
        // passed; `c()` is a live instance and `f` its getter of the type `T`.
        let raw = unsafe {
            f(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        self.base.status(function, raw)
    }

    fn set<T>(&self, function: &'static str, f: Fmi3Set<T>, vrs: &[u32], values: &[T]) -> Status {
        // SAFETY: `vrs` and `values` have the lengths passed; `c()` is a live instance and
        // `f` its setter of the type `T`.
        let raw = unsafe {
            f(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.base.status(function, raw)
    }

    /// Number of values of `vrs` by the model description.
    fn values_of(&self, vrs: &[u32]) -> Result<usize, HarnessError> {
        self.model_description3().values_of(vrs).ok_or_else(|| {
            HarnessError::InvalidArgument(format!(
                "value references {vrs:?}: not all are variables of the model description"
            ))
        })
    }

    fn get_vec<T: Clone + Default>(
        &self,
        function: &'static str,
        f: Fmi3Get<T>,
        vrs: &[u32],
    ) -> Result<Vec<T>, HarnessError> {
        let mut v = vec![T::default(); self.values_of(vrs)?];
        let s = self.get(function, f, vrs, &mut v);
        self.base.check(function, s).map(|_| v)
    }

    /// `fmi3GetFloat64` (`values.len()` is `nValues`).
    pub fn get_float64(&self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.get("fmi3GetFloat64", self.f().get_float64, vrs, values)
    }

    /// `fmi3GetFloat64` of whole variables, sized from the model description.
    pub fn get_float64_vec(&self, vrs: &[u32]) -> Result<Vec<f64>, HarnessError> {
        self.get_vec("fmi3GetFloat64", self.f().get_float64, vrs)
    }

    /// `fmi3GetInt32`.
    pub fn get_int32(&self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get("fmi3GetInt32", self.f().get_int32, vrs, values)
    }

    /// `fmi3GetInt32` of whole variables.
    pub fn get_int32_vec(&self, vrs: &[u32]) -> Result<Vec<i32>, HarnessError> {
        self.get_vec("fmi3GetInt32", self.f().get_int32, vrs)
    }

    /// `fmi3GetInt64` (also the enumerations).
    pub fn get_int64(&self, vrs: &[u32], values: &mut [i64]) -> Status {
        self.get("fmi3GetInt64", self.f().get_int64, vrs, values)
    }

    /// `fmi3GetInt64` of whole variables.
    pub fn get_int64_vec(&self, vrs: &[u32]) -> Result<Vec<i64>, HarnessError> {
        self.get_vec("fmi3GetInt64", self.f().get_int64, vrs)
    }

    /// `fmi3GetBoolean` (any non-zero byte is true).
    pub fn get_boolean(&self, vrs: &[u32], values: &mut [bool]) -> Status {
        let mut raw = vec![FMI3_FALSE; values.len()];
        let s = self.get("fmi3GetBoolean", self.f().get_boolean, vrs, &mut raw);
        for (v, r) in values.iter_mut().zip(raw) {
            *v = r != FMI3_FALSE;
        }
        s
    }

    /// `fmi3GetBoolean` of whole variables.
    pub fn get_boolean_vec(&self, vrs: &[u32]) -> Result<Vec<bool>, HarnessError> {
        let mut v = vec![false; self.values_of(vrs)?];
        let s = self.get_boolean(vrs, &mut v);
        self.base.check("fmi3GetBoolean", s).map(|_| v)
    }

    /// `fmi3GetString` of whole variables; the strings are copied at once (the FMU's are
    /// valid until its next call).
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, HarnessError> {
        const F: &str = "fmi3GetString";
        let mut v: Vec<Fmi3String> = vec![ptr::null(); self.values_of(vrs)?];
        let s = self.get(F, self.f().get_string, vrs, &mut v);
        self.base.check(F, s)?;
        v.iter()
            .map(|&p| {
                if p.is_null() {
                    Err(HarnessError::Incompatible(format!(
                        "{F} returned a NULL string for {vrs:?}"
                    )))
                } else {
                    // SAFETY: non-NULL and NUL-terminated, valid until the FMU's next call;
                    // copied right away.
                    Ok(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
                }
            })
            .collect()
    }

    /// `fmi3SetFloat64` (`values.len()` is `nValues`).
    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> Status {
        self.set("fmi3SetFloat64", self.f().set_float64, vrs, values)
    }

    /// `fmi3SetInt32`.
    pub fn set_int32(&self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi3SetInt32", self.f().set_int32, vrs, values)
    }

    /// `fmi3SetInt64` (also the enumerations).
    pub fn set_int64(&self, vrs: &[u32], values: &[i64]) -> Status {
        self.set("fmi3SetInt64", self.f().set_int64, vrs, values)
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Status {
        let raw: Vec<Fmi3Boolean> = values.iter().map(|&b| b3(b)).collect();
        self.set("fmi3SetBoolean", self.f().set_boolean, vrs, &raw)
    }

    /// `fmi3SetString`; strings with a NUL byte are refused.
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Status {
        const F: &str = "fmi3SetString";
        let Some(owned) = c_strings(values) else {
            return self.base.reject(F, "a value contains a NUL byte".into());
        };
        let ptrs: Vec<Fmi3String> = owned.iter().map(|s| s.as_ptr()).collect();
        self.set(F, self.f().set_string, vrs, &ptrs)
    }

    /// `fmi3GetDirectionalDerivative`: `J · seed` with `J = ∂unknowns/∂knowns` (the sizes
    /// of the arrays from the model description; requires `providesDirectionalDerivatives`).
    pub fn get_directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<Vec<f64>, HarnessError> {
        self.base.require(
            self.base.capability(
                |c| c.provides_directional_derivative,
                |m| m.provides_directional_derivative,
            ),
            "providesDirectionalDerivatives",
        )?;
        let n = self.values_of(unknowns)?;
        self.derivative(
            "fmi3GetDirectionalDerivative",
            self.f().get_directional_derivative,
            unknowns,
            knowns,
            seed,
            n,
        )
    }

    /// `fmi3GetAdjointDerivative`: `seedᵀ · J` (one value per known; requires
    /// `providesAdjointDerivatives`).
    pub fn get_adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<Vec<f64>, HarnessError> {
        let d3 = self.model_description3();
        let adjoint = match self.base.interface {
            Interface::CoSimulation => d3
                .co_simulation
                .as_ref()
                .is_some_and(|c| c.provides_adjoint_derivatives),
            Interface::ModelExchange => d3
                .model_exchange
                .as_ref()
                .is_some_and(|m| m.provides_adjoint_derivatives),
        };
        self.base.require(adjoint, "providesAdjointDerivatives")?;
        let n = self.values_of(knowns)?;
        self.derivative(
            "fmi3GetAdjointDerivative",
            self.f().get_adjoint_derivative,
            unknowns,
            knowns,
            seed,
            n,
        )
    }

    fn derivative(
        &self,
        function: &'static str,
        f: crate::ffi3::Fmi3GetDerivative,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        n_out: usize,
    ) -> Result<Vec<f64>, HarnessError> {
        let mut out = vec![0.0; n_out];
        // SAFETY: every array has the length passed with it; `out` is writable; `c()` is a
        // live instance.
        let raw = unsafe {
            f(
                self.c(),
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        let s = self.base.status(function, raw);
        self.base.check(function, s).map(|_| out)
    }

    // ---- FMU state ---------------------------------------------------------------

    fn state_fns(&self) -> StateFns<u8> {
        let f = self.f();
        let d3 = self.model_description3();
        let (get_set, serialize) = match self.base.interface {
            Interface::CoSimulation => d3
                .co_simulation
                .as_ref()
                .map(|c| (c.can_get_and_set_fmu_state, c.can_serialize_fmu_state)),
            Interface::ModelExchange => d3
                .model_exchange
                .as_ref()
                .map(|m| (m.can_get_and_set_fmu_state, m.can_serialize_fmu_state)),
        }
        .unwrap_or_default();
        StateFns {
            get: f.get_fmu_state,
            set: f.set_fmu_state,
            free: f.free_fmu_state,
            size: f.serialized_fmu_state_size,
            serialize: f.serialize_fmu_state,
            deserialize: f.deserialize_fmu_state,
            names: [
                "fmi3GetFMUState",
                "fmi3SetFMUState",
                "fmi3FreeFMUState",
                "fmi3SerializedFMUStateSize",
                "fmi3SerializeFMUState",
                "fmi3DeserializeFMUState",
            ],
            can_get_and_set: (get_set, "canGetAndSetFMUState"),
            can_serialize: (serialize, "canSerializeFMUState"),
        }
    }

    state_methods!(
        "fmi3GetFMUState",
        "fmi3SetFMUState",
        "fmi3SerializeFMUState",
        "fmi3DeserializeFMUState"
    );

    // ---- Co-Simulation ------------------------------------------------------------

    /// `fmi3EnterStepMode`.
    pub fn enter_step_mode(&self) -> Status {
        const F: &str = "fmi3EnterStepMode";
        match self.cs(F) {
            Ok(f) => self.call0(F, f.enter_step_mode),
            Err(s) => s,
        }
    }

    /// `fmi3DoStep(currentCommunicationPoint, communicationStepSize,
    /// noSetFMUStatePriorToCurrentPoint)` with what it returned.
    pub fn do_step(&self, t: f64, h: f64, no_set_fmu_state_prior: bool) -> StepOutcome {
        const F: &str = "fmi3DoStep";
        let mut out = StepOutcome {
            status: Status::Error,
            event_handling_needed: false,
            terminate_simulation: false,
            early_return: false,
            last_successful_time: f64::NAN,
        };
        let f = match self.cs(F) {
            Ok(f) => f.do_step,
            Err(s) => {
                out.status = s;
                return out;
            }
        };
        let (mut event, mut terminate, mut early) = (FMI3_FALSE, FMI3_FALSE, FMI3_FALSE);
        // SAFETY: the out-pointers are valid and writable; `c()` is a live instance.
        let raw = unsafe {
            f(
                self.c(),
                t,
                h,
                b3(no_set_fmu_state_prior),
                &mut event,
                &mut terminate,
                &mut early,
                &mut out.last_successful_time,
            )
        };
        out.status = self.base.status(F, raw);
        out.event_handling_needed = event != FMI3_FALSE;
        out.terminate_simulation = terminate != FMI3_FALSE;
        out.early_return = early != FMI3_FALSE;
        out
    }

    /// `fmi3GetOutputDerivatives`: `orders` has one order per value reference (an array's
    /// order applies to each element); the result has one value per element.
    pub fn get_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
    ) -> Result<Vec<f64>, HarnessError> {
        const F: &str = "fmi3GetOutputDerivatives";
        if orders.len() != vrs.len() {
            return Err(HarnessError::InvalidArgument(format!(
                "{F}: {} orders for {} value references",
                orders.len(),
                vrs.len()
            )));
        }
        let f = self
            .cs(F)
            .map_err(|s| self.fmi_error(F, s))?
            .get_output_derivatives;
        let mut v = vec![0.0; self.values_of(vrs)?];
        // SAFETY: `vrs` and `orders` have vrs.len() elements, `v` v.len() writable ones;
        // `c()` is a live instance.
        let raw = unsafe {
            f(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                v.as_mut_ptr(),
                v.len(),
            )
        };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| v)
    }

    // ---- Model Exchange ----------------------------------------------------------

    /// `fmi3SetTime`.
    pub fn set_time(&self, time: f64) -> Status {
        const F: &str = "fmi3SetTime";
        match self.me(F) {
            // SAFETY: scalar argument; `c()` is a live instance of this FMU.
            Ok(f) => self.base.status(F, unsafe { (f.set_time)(self.c(), time) }),
            Err(s) => s,
        }
    }

    /// `fmi3SetContinuousStates` (`x.len()` is passed as `nContinuousStates`).
    pub fn set_continuous_states(&self, x: &[f64]) -> Status {
        const F: &str = "fmi3SetContinuousStates";
        match self.me(F) {
            // SAFETY: `x` has x.len() readable values, the count passed.
            Ok(f) => self.base.status(F, unsafe {
                (f.set_continuous_states)(self.c(), x.as_ptr(), x.len())
            }),
            Err(s) => s,
        }
    }

    fn vector(
        &self,
        function: &'static str,
        pick: fn(&Fmi3MeFunctions) -> Fmi3GetVector,
        out: &mut [f64],
    ) -> Status {
        match self.me(function) {
            // SAFETY: `out` has out.len() writable values, the count passed; `c()` is a
            // live instance and the function one of its model-exchange getters.
            Ok(f) => self.base.status(function, unsafe {
                pick(f)(self.c(), out.as_mut_ptr(), out.len())
            }),
            Err(s) => s,
        }
    }

    fn vector_vec(
        &self,
        function: &'static str,
        pick: fn(&Fmi3MeFunctions) -> Fmi3GetVector,
        n: usize,
    ) -> Result<Vec<f64>, HarnessError> {
        let mut v = vec![0.0; n];
        let s = self.vector(function, pick, &mut v);
        self.base.check(function, s).map(|_| v)
    }

    /// `fmi3GetContinuousStateDerivatives` into a caller-provided buffer.
    pub fn get_continuous_state_derivatives_into(&self, dx: &mut [f64]) -> Status {
        self.vector(
            "fmi3GetContinuousStateDerivatives",
            |f| f.get_continuous_state_derivatives,
            dx,
        )
    }

    /// `fmi3GetContinuousStateDerivatives` ([`Instance3::state_count`] values).
    pub fn get_continuous_state_derivatives(&self) -> Result<Vec<f64>, HarnessError> {
        self.vector_vec(
            "fmi3GetContinuousStateDerivatives",
            |f| f.get_continuous_state_derivatives,
            self.state_count(),
        )
    }

    /// `fmi3GetEventIndicators` into a caller-provided buffer.
    pub fn get_event_indicators_into(&self, z: &mut [f64]) -> Status {
        self.vector("fmi3GetEventIndicators", |f| f.get_event_indicators, z)
    }

    /// `fmi3GetEventIndicators` ([`Instance3::event_indicator_count`] values).
    pub fn get_event_indicators(&self) -> Result<Vec<f64>, HarnessError> {
        self.vector_vec(
            "fmi3GetEventIndicators",
            |f| f.get_event_indicators,
            self.event_indicator_count(),
        )
    }

    /// `fmi3GetContinuousStates` into a caller-provided buffer.
    pub fn get_continuous_states_into(&self, x: &mut [f64]) -> Status {
        self.vector("fmi3GetContinuousStates", |f| f.get_continuous_states, x)
    }

    /// `fmi3GetContinuousStates` ([`Instance3::state_count`] values).
    pub fn get_continuous_states(&self) -> Result<Vec<f64>, HarnessError> {
        self.vector_vec(
            "fmi3GetContinuousStates",
            |f| f.get_continuous_states,
            self.state_count(),
        )
    }

    /// `fmi3GetNominalsOfContinuousStates` into a caller-provided buffer.
    pub fn get_nominals_of_continuous_states_into(&self, x: &mut [f64]) -> Status {
        self.vector(
            "fmi3GetNominalsOfContinuousStates",
            |f| f.get_nominals_of_continuous_states,
            x,
        )
    }

    /// `fmi3GetNominalsOfContinuousStates` ([`Instance3::state_count`] values).
    pub fn get_nominals_of_continuous_states(&self) -> Result<Vec<f64>, HarnessError> {
        self.vector_vec(
            "fmi3GetNominalsOfContinuousStates",
            |f| f.get_nominals_of_continuous_states,
            self.state_count(),
        )
    }

    fn count(
        &self,
        function: &'static str,
        pick: fn(&Fmi3MeFunctions) -> crate::ffi3::Fmi3GetCount,
    ) -> Result<usize, HarnessError> {
        let f = self.me(function).map_err(|s| self.fmi_error(function, s))?;
        let mut n = 0usize;
        // SAFETY: `n` is a valid out-pointer; `c()` is a live instance.
        let raw = unsafe { pick(f)(self.c(), &mut n) };
        let s = self.base.status(function, raw);
        self.base.check(function, s).map(|_| n)
    }

    /// `fmi3GetNumberOfContinuousStates`.
    pub fn get_number_of_continuous_states(&self) -> Result<usize, HarnessError> {
        self.count("fmi3GetNumberOfContinuousStates", |f| {
            f.get_number_of_continuous_states
        })
    }

    /// `fmi3GetNumberOfEventIndicators`.
    pub fn get_number_of_event_indicators(&self) -> Result<usize, HarnessError> {
        self.count("fmi3GetNumberOfEventIndicators", |f| {
            f.get_number_of_event_indicators
        })
    }

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&self) -> Status {
        const F: &str = "fmi3EnterContinuousTimeMode";
        match self.me(F) {
            Ok(f) => self.call0(F, f.enter_continuous_time_mode),
            Err(s) => s,
        }
    }

    /// `fmi3UpdateDiscreteStates`: one step of the event iteration
    /// ([`EventInfo::new_discrete_states_needed`] is `discreteStatesNeedUpdate`).
    pub fn update_discrete_states(&self) -> Result<EventInfo, HarnessError> {
        const F: &str = "fmi3UpdateDiscreteStates";
        let mut flags = [FMI3_FALSE; 5];
        let mut next = 0.0;
        let [a, b, c, d, e] = &mut flags;
        // SAFETY: all out-pointers are valid and writable; `c()` is a live instance.
        let raw = unsafe { (self.f().update_discrete_states)(self.c(), a, b, c, d, e, &mut next) };
        let s = self.base.status(F, raw);
        self.base.check(F, s)?;
        let on = |x: Fmi3Boolean| x != FMI3_FALSE;
        Ok(EventInfo {
            new_discrete_states_needed: on(flags[0]),
            terminate_simulation: on(flags[1]),
            nominals_of_continuous_states_changed: on(flags[2]),
            values_of_continuous_states_changed: on(flags[3]),
            next_event_time: on(flags[4]).then_some(next),
        })
    }

    /// `fmi3CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint)`: returns
    /// `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(
        &self,
        no_set_fmu_state_prior: bool,
    ) -> Result<(bool, bool), HarnessError> {
        const F: &str = "fmi3CompletedIntegratorStep";
        let f = self.me(F).map_err(|s| self.fmi_error(F, s))?;
        let (mut enter, mut terminate) = (FMI3_FALSE, FMI3_FALSE);
        // SAFETY: both out-pointers are valid; `c()` is a live instance.
        let raw = unsafe {
            (f.completed_integrator_step)(
                self.c(),
                b3(no_set_fmu_state_prior),
                &mut enter,
                &mut terminate,
            )
        };
        let s = self.base.status(F, raw);
        self.base
            .check(F, s)
            .map(|_| (enter != FMI3_FALSE, terminate != FMI3_FALSE))
    }
}

/// NUL-terminated copies of `items` (None if one contains a NUL byte).
pub(crate) fn c_strings(items: &[&str]) -> Option<Vec<CString>> {
    items.iter().map(|s| CString::new(*s).ok()).collect()
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        // SAFETY: `instance` came from fmi3Instantiate… of this FMU and is freed exactly once,
        // here; the log sink and strings are dropped only after this call, and the library
        // stays loaded because `self.base.fmu` is still alive.
        unsafe { (self.f().free_instance)(self.c()) };
    }
}
