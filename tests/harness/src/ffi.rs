//! Raw FMI 2.0 C types and the table of resolved function pointers.
//!
//! The type aliases follow the "default" platform of `fmi2TypesPlatform.h`
//! (`fmi2Real` = `double`, `fmi2Integer` = `int`, `fmi2Boolean` = `int`,
//! `fmi2Char` = `char`, `fmi2String` = `const char*`, `fmi2Byte` = `char`,
//! `fmi2ValueReference` = `unsigned int`), and the function pointer types
//! follow the prototypes of `fmi2FunctionTypes.h`. C enums (`fmi2Status`,
//! `fmi2Type`, `fmi2StatusKind`) are passed as `int`, which is their ABI on
//! every platform FMI 2.0 defines binaries for.

use std::os::raw::{c_char, c_int, c_uint, c_void};

use libloading::Library;

/// `fmi2Component`: opaque pointer to an FMU instance.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: opaque pointer handed back to the callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: opaque pointer to a saved FMU state.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (a C `int`; `fmi2True` = 1, `fmi2False` = 0).
pub type Fmi2Boolean = c_int;
/// `fmi2Char`.
pub type Fmi2Char = c_char;
/// `fmi2String` (`const fmi2Char*`).
pub type Fmi2String = *const Fmi2Char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;
/// `fmi2Status` as passed over the ABI (see [`crate::Status`]).
pub type Fmi2StatusRaw = c_int;
/// `fmi2Type` as passed over the ABI.
pub type Fmi2TypeRaw = c_int;
/// `fmi2StatusKind` as passed over the ABI (see [`crate::StatusKind`]).
pub type Fmi2StatusKindRaw = c_int;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;
/// `fmi2ModelExchange` value of `fmi2Type`.
pub const FMI2_MODEL_EXCHANGE: Fmi2TypeRaw = 0;
/// `fmi2CoSimulation` value of `fmi2Type`.
pub const FMI2_CO_SIMULATION: Fmi2TypeRaw = 1;

/// `fmi2CallbackLogger` (C-variadic; implemented in `csrc/logger.c`).
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    Fmi2ComponentEnvironment,
    Fmi2String,
    Fmi2StatusRaw,
    Fmi2String,
    Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory` (`calloc` semantics).
pub type Fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory` (`free` semantics).
pub type Fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`.
pub type Fmi2StepFinished = unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2StatusRaw);

/// `fmi2CallbackFunctions`, laid out exactly as in `fmi2FunctionTypes.h`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Fmi2CallbackFunctions {
    /// Logger callback.
    pub logger: Option<Fmi2CallbackLogger>,
    /// Zero-initialising allocator.
    pub allocate_memory: Option<Fmi2CallbackAllocateMemory>,
    /// Deallocator matching `allocate_memory`.
    pub free_memory: Option<Fmi2CallbackFreeMemory>,
    /// Asynchronous `fmi2DoStep` completion callback (NULL: not supported).
    pub step_finished: Option<Fmi2StepFinished>,
    /// Pointer passed back as first argument of `logger` / `step_finished`.
    pub component_environment: Fmi2ComponentEnvironment,
}

extern "C" {
    /// The variadic logger defined in `csrc/logger.c`.
    pub(crate) fn fmi_harness_logger(
        env: Fmi2ComponentEnvironment,
        instance_name: Fmi2String,
        status: Fmi2StatusRaw,
        category: Fmi2String,
        message: Fmi2String,
        ...
    );
    /// C library `calloc`, the allocator handed to the FMU.
    pub(crate) fn calloc(nobj: usize, size: usize) -> *mut c_void;
    /// C library `free`, the deallocator handed to the FMU.
    pub(crate) fn free(ptr: *mut c_void);
}

// ---- fmi2FunctionTypes.h: common functions --------------------------------

/// `fmi2GetTypesPlatform`.
pub type Fmi2GetTypesPlatform = unsafe extern "C" fn() -> *const c_char;
/// `fmi2GetVersion`.
pub type Fmi2GetVersion = unsafe extern "C" fn() -> *const c_char;
/// `fmi2SetDebugLogging`.
pub type Fmi2SetDebugLogging =
    unsafe extern "C" fn(Fmi2Component, Fmi2Boolean, usize, *const Fmi2String) -> Fmi2StatusRaw;
/// `fmi2Instantiate`.
pub type Fmi2Instantiate = unsafe extern "C" fn(
    Fmi2String,
    Fmi2TypeRaw,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;
/// `fmi2FreeInstance`.
pub type Fmi2FreeInstance = unsafe extern "C" fn(Fmi2Component);
/// `fmi2SetupExperiment`.
pub type Fmi2SetupExperiment = unsafe extern "C" fn(
    Fmi2Component,
    Fmi2Boolean,
    Fmi2Real,
    Fmi2Real,
    Fmi2Boolean,
    Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`,
/// `fmi2Terminate`, `fmi2Reset`, `fmi2CancelStep`.
pub type Fmi2ComponentFn = unsafe extern "C" fn(Fmi2Component) -> Fmi2StatusRaw;
/// `fmi2GetReal`.
pub type Fmi2GetReal = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2GetInteger`.
pub type Fmi2GetInteger = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Integer,
) -> Fmi2StatusRaw;
/// `fmi2GetBoolean`.
pub type Fmi2GetBoolean = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2GetString`.
pub type Fmi2GetString = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2String,
) -> Fmi2StatusRaw;
/// `fmi2SetReal`.
pub type Fmi2SetReal = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2SetInteger`.
pub type Fmi2SetInteger = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Integer,
) -> Fmi2StatusRaw;
/// `fmi2SetBoolean`.
pub type Fmi2SetBoolean = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2SetString`.
pub type Fmi2SetString = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2String,
) -> Fmi2StatusRaw;
/// `fmi2GetFMUstate`.
pub type Fmi2GetFmuState = unsafe extern "C" fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2SetFMUstate`.
pub type Fmi2SetFmuState = unsafe extern "C" fn(Fmi2Component, Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2FreeFMUstate`.
pub type Fmi2FreeFmuState = unsafe extern "C" fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2SerializedFMUstateSize`.
pub type Fmi2SerializedFmuStateSize =
    unsafe extern "C" fn(Fmi2Component, Fmi2FmuState, *mut usize) -> Fmi2StatusRaw;
/// `fmi2SerializeFMUstate`.
pub type Fmi2SerializeFmuState =
    unsafe extern "C" fn(Fmi2Component, Fmi2FmuState, *mut Fmi2Byte, usize) -> Fmi2StatusRaw;
/// `fmi2DeSerializeFMUstate`.
pub type Fmi2DeSerializeFmuState =
    unsafe extern "C" fn(Fmi2Component, *const Fmi2Byte, usize, *mut Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2GetDirectionalDerivative`.
pub type Fmi2GetDirectionalDerivative = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Real,
    *mut Fmi2Real,
) -> Fmi2StatusRaw;

// ---- fmi2FunctionTypes.h: co-simulation functions -------------------------

/// `fmi2SetRealInputDerivatives`.
pub type Fmi2SetRealInputDerivatives = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Integer,
    *const Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2GetRealOutputDerivatives`.
pub type Fmi2GetRealOutputDerivatives = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2Integer,
    *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2DoStep`.
pub type Fmi2DoStep =
    unsafe extern "C" fn(Fmi2Component, Fmi2Real, Fmi2Real, Fmi2Boolean) -> Fmi2StatusRaw;
/// `fmi2GetStatus`.
pub type Fmi2GetStatus =
    unsafe extern "C" fn(Fmi2Component, Fmi2StatusKindRaw, *mut Fmi2StatusRaw) -> Fmi2StatusRaw;
/// `fmi2GetRealStatus`.
pub type Fmi2GetRealStatus =
    unsafe extern "C" fn(Fmi2Component, Fmi2StatusKindRaw, *mut Fmi2Real) -> Fmi2StatusRaw;
/// `fmi2GetIntegerStatus`.
pub type Fmi2GetIntegerStatus =
    unsafe extern "C" fn(Fmi2Component, Fmi2StatusKindRaw, *mut Fmi2Integer) -> Fmi2StatusRaw;
/// `fmi2GetBooleanStatus`.
pub type Fmi2GetBooleanStatus =
    unsafe extern "C" fn(Fmi2Component, Fmi2StatusKindRaw, *mut Fmi2Boolean) -> Fmi2StatusRaw;
/// `fmi2GetStringStatus`.
pub type Fmi2GetStringStatus =
    unsafe extern "C" fn(Fmi2Component, Fmi2StatusKindRaw, *mut Fmi2String) -> Fmi2StatusRaw;

// ---- fmi2FunctionTypes.h: model-exchange functions ------------------------

/// `fmi2EventInfo`, laid out exactly as in `fmi2FunctionTypes.h`: five `fmi2Boolean` (C `int`)
/// then an `fmi2Real`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Fmi2EventInfo {
    /// `newDiscreteStatesNeeded`: call `fmi2NewDiscreteStates` again.
    pub new_discrete_states_needed: Fmi2Boolean,
    /// `terminateSimulation`: the FMU asks to end the simulation.
    pub terminate_simulation: Fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`: the states were re-initialised at the event.
    pub values_of_continuous_states_changed: Fmi2Boolean,
    /// `nextEventTimeDefined`: `next_event_time` is a time event.
    pub next_event_time_defined: Fmi2Boolean,
    /// `nextEventTime`.
    pub next_event_time: Fmi2Real,
}

/// `fmi2SetTime`.
pub type Fmi2SetTime = unsafe extern "C" fn(Fmi2Component, Fmi2Real) -> Fmi2StatusRaw;
/// `fmi2SetContinuousStates`.
pub type Fmi2SetContinuousStates =
    unsafe extern "C" fn(Fmi2Component, *const Fmi2Real, usize) -> Fmi2StatusRaw;
/// `fmi2GetContinuousStates`, `fmi2GetDerivatives`, `fmi2GetNominalsOfContinuousStates` and
/// `fmi2GetEventIndicators` (all `(fmi2Component, fmi2Real[], size_t)`).
pub type Fmi2GetRealVector =
    unsafe extern "C" fn(Fmi2Component, *mut Fmi2Real, usize) -> Fmi2StatusRaw;
/// `fmi2NewDiscreteStates`.
pub type Fmi2NewDiscreteStates =
    unsafe extern "C" fn(Fmi2Component, *mut Fmi2EventInfo) -> Fmi2StatusRaw;
/// `fmi2CompletedIntegratorStep`.
pub type Fmi2CompletedIntegratorStep = unsafe extern "C" fn(
    Fmi2Component,
    Fmi2Boolean,
    *mut Fmi2Boolean,
    *mut Fmi2Boolean,
) -> Fmi2StatusRaw;

/// The ten FMI 2.0 model-exchange functions, resolved from the FMU's shared library (present
/// only if the binary exports all of them; see [`Fmi2Functions::model_exchange`]).
#[derive(Debug, Clone, Copy)]
pub struct Fmi2MeFunctions {
    /// `fmi2EnterEventMode`
    pub enter_event_mode: Fmi2ComponentFn,
    /// `fmi2NewDiscreteStates`
    pub new_discrete_states: Fmi2NewDiscreteStates,
    /// `fmi2EnterContinuousTimeMode`
    pub enter_continuous_time_mode: Fmi2ComponentFn,
    /// `fmi2CompletedIntegratorStep`
    pub completed_integrator_step: Fmi2CompletedIntegratorStep,
    /// `fmi2SetTime`
    pub set_time: Fmi2SetTime,
    /// `fmi2SetContinuousStates`
    pub set_continuous_states: Fmi2SetContinuousStates,
    /// `fmi2GetDerivatives`
    pub get_derivatives: Fmi2GetRealVector,
    /// `fmi2GetEventIndicators`
    pub get_event_indicators: Fmi2GetRealVector,
    /// `fmi2GetContinuousStates`
    pub get_continuous_states: Fmi2GetRealVector,
    /// `fmi2GetNominalsOfContinuousStates`
    pub get_nominals_of_continuous_states: Fmi2GetRealVector,
}

impl Fmi2MeFunctions {
    /// Resolves the model-exchange functions from `lib`; the first missing symbol's name on
    /// failure.
    ///
    /// # Safety
    /// As [`Fmi2Functions::load`].
    pub(crate) unsafe fn load(lib: &Library) -> Result<Self, (&'static str, libloading::Error)> {
        // SAFETY (all calls below): forwarded from this function's contract; each type alias
        // matches the fmi2FunctionTypes.h prototype of the symbol it is resolved for.
        unsafe {
            Ok(Fmi2MeFunctions {
                enter_event_mode: resolve(lib, "fmi2EnterEventMode")?,
                new_discrete_states: resolve(lib, "fmi2NewDiscreteStates")?,
                enter_continuous_time_mode: resolve(lib, "fmi2EnterContinuousTimeMode")?,
                completed_integrator_step: resolve(lib, "fmi2CompletedIntegratorStep")?,
                set_time: resolve(lib, "fmi2SetTime")?,
                set_continuous_states: resolve(lib, "fmi2SetContinuousStates")?,
                get_derivatives: resolve(lib, "fmi2GetDerivatives")?,
                get_event_indicators: resolve(lib, "fmi2GetEventIndicators")?,
                get_continuous_states: resolve(lib, "fmi2GetContinuousStates")?,
                get_nominals_of_continuous_states: resolve(
                    lib,
                    "fmi2GetNominalsOfContinuousStates",
                )?,
            })
        }
    }
}

/// All FMI 2.0 common and co-simulation functions (and the model-exchange ones where
/// exported), resolved from the FMU's
/// shared library.
///
/// The pointers are only valid while the [`Library`] they were resolved from
/// is loaded; the harness keeps the library in the same reference-counted
/// allocation as this table (see `FmuInner`), so a table reachable through an
/// [`crate::Fmu`] or [`crate::Instance`] is always backed by a loaded library.
#[derive(Debug, Clone, Copy)]
pub struct Fmi2Functions {
    /// `fmi2GetTypesPlatform`
    pub get_types_platform: Fmi2GetTypesPlatform,
    /// `fmi2GetVersion`
    pub get_version: Fmi2GetVersion,
    /// `fmi2SetDebugLogging`
    pub set_debug_logging: Fmi2SetDebugLogging,
    /// `fmi2Instantiate`
    pub instantiate: Fmi2Instantiate,
    /// `fmi2FreeInstance`
    pub free_instance: Fmi2FreeInstance,
    /// `fmi2SetupExperiment`
    pub setup_experiment: Fmi2SetupExperiment,
    /// `fmi2EnterInitializationMode`
    pub enter_initialization_mode: Fmi2ComponentFn,
    /// `fmi2ExitInitializationMode`
    pub exit_initialization_mode: Fmi2ComponentFn,
    /// `fmi2Terminate`
    pub terminate: Fmi2ComponentFn,
    /// `fmi2Reset`
    pub reset: Fmi2ComponentFn,
    /// `fmi2GetReal`
    pub get_real: Fmi2GetReal,
    /// `fmi2GetInteger`
    pub get_integer: Fmi2GetInteger,
    /// `fmi2GetBoolean`
    pub get_boolean: Fmi2GetBoolean,
    /// `fmi2GetString`
    pub get_string: Fmi2GetString,
    /// `fmi2SetReal`
    pub set_real: Fmi2SetReal,
    /// `fmi2SetInteger`
    pub set_integer: Fmi2SetInteger,
    /// `fmi2SetBoolean`
    pub set_boolean: Fmi2SetBoolean,
    /// `fmi2SetString`
    pub set_string: Fmi2SetString,
    /// `fmi2GetFMUstate`
    pub get_fmu_state: Fmi2GetFmuState,
    /// `fmi2SetFMUstate`
    pub set_fmu_state: Fmi2SetFmuState,
    /// `fmi2FreeFMUstate`
    pub free_fmu_state: Fmi2FreeFmuState,
    /// `fmi2SerializedFMUstateSize`
    pub serialized_fmu_state_size: Fmi2SerializedFmuStateSize,
    /// `fmi2SerializeFMUstate`
    pub serialize_fmu_state: Fmi2SerializeFmuState,
    /// `fmi2DeSerializeFMUstate`
    pub deserialize_fmu_state: Fmi2DeSerializeFmuState,
    /// `fmi2GetDirectionalDerivative`
    pub get_directional_derivative: Fmi2GetDirectionalDerivative,
    /// `fmi2SetRealInputDerivatives`
    pub set_real_input_derivatives: Fmi2SetRealInputDerivatives,
    /// `fmi2GetRealOutputDerivatives`
    pub get_real_output_derivatives: Fmi2GetRealOutputDerivatives,
    /// `fmi2DoStep`
    pub do_step: Fmi2DoStep,
    /// `fmi2CancelStep`
    pub cancel_step: Fmi2ComponentFn,
    /// `fmi2GetStatus`
    pub get_status: Fmi2GetStatus,
    /// `fmi2GetRealStatus`
    pub get_real_status: Fmi2GetRealStatus,
    /// `fmi2GetIntegerStatus`
    pub get_integer_status: Fmi2GetIntegerStatus,
    /// `fmi2GetBooleanStatus`
    pub get_boolean_status: Fmi2GetBooleanStatus,
    /// `fmi2GetStringStatus`
    pub get_string_status: Fmi2GetStringStatus,
    /// The model-exchange functions, `None` if the binary does not export all ten (an FMU
    /// without them still loads for Co-Simulation).
    pub model_exchange: Option<Fmi2MeFunctions>,
}

/// Resolves one symbol and copies the function pointer out of it.
///
/// # Safety
/// `T` must be the correct function pointer type for the symbol `name`, and
/// the returned pointer must not be called after `lib` is unloaded.
pub(crate) unsafe fn resolve<T: Copy>(
    lib: &Library,
    name: &'static str,
) -> Result<T, (&'static str, libloading::Error)> {
    let mut cname = Vec::with_capacity(name.len() + 1);
    cname.extend_from_slice(name.as_bytes());
    cname.push(0);
    // SAFETY: the caller guarantees that `T` matches the C prototype of
    // `name`; the symbol handle is only used to copy the pointer out.
    unsafe { lib.get::<T>(&cname).map(|sym| *sym).map_err(|e| (name, e)) }
}

impl Fmi2Functions {
    /// Resolves every FMI 2.0 common and co-simulation function from `lib`.
    ///
    /// Returns the name of the first missing symbol on failure.
    ///
    /// # Safety
    /// `lib` must be an FMI 2.0 binary built for the "default" types platform
    /// (so the symbols have the prototypes declared in this module), and the
    /// table must not be used after `lib` is dropped.
    pub(crate) unsafe fn load(lib: &Library) -> Result<Self, (&'static str, libloading::Error)> {
        // SAFETY (all calls below): forwarded from this function's contract;
        // each type alias matches the fmi2FunctionTypes.h prototype of the
        // symbol it is resolved for.
        unsafe {
            Ok(Fmi2Functions {
                get_types_platform: resolve(lib, "fmi2GetTypesPlatform")?,
                get_version: resolve(lib, "fmi2GetVersion")?,
                set_debug_logging: resolve(lib, "fmi2SetDebugLogging")?,
                instantiate: resolve(lib, "fmi2Instantiate")?,
                free_instance: resolve(lib, "fmi2FreeInstance")?,
                setup_experiment: resolve(lib, "fmi2SetupExperiment")?,
                enter_initialization_mode: resolve(lib, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: resolve(lib, "fmi2ExitInitializationMode")?,
                terminate: resolve(lib, "fmi2Terminate")?,
                reset: resolve(lib, "fmi2Reset")?,
                get_real: resolve(lib, "fmi2GetReal")?,
                get_integer: resolve(lib, "fmi2GetInteger")?,
                get_boolean: resolve(lib, "fmi2GetBoolean")?,
                get_string: resolve(lib, "fmi2GetString")?,
                set_real: resolve(lib, "fmi2SetReal")?,
                set_integer: resolve(lib, "fmi2SetInteger")?,
                set_boolean: resolve(lib, "fmi2SetBoolean")?,
                set_string: resolve(lib, "fmi2SetString")?,
                get_fmu_state: resolve(lib, "fmi2GetFMUstate")?,
                set_fmu_state: resolve(lib, "fmi2SetFMUstate")?,
                free_fmu_state: resolve(lib, "fmi2FreeFMUstate")?,
                serialized_fmu_state_size: resolve(lib, "fmi2SerializedFMUstateSize")?,
                serialize_fmu_state: resolve(lib, "fmi2SerializeFMUstate")?,
                deserialize_fmu_state: resolve(lib, "fmi2DeSerializeFMUstate")?,
                get_directional_derivative: resolve(lib, "fmi2GetDirectionalDerivative")?,
                set_real_input_derivatives: resolve(lib, "fmi2SetRealInputDerivatives")?,
                get_real_output_derivatives: resolve(lib, "fmi2GetRealOutputDerivatives")?,
                do_step: resolve(lib, "fmi2DoStep")?,
                cancel_step: resolve(lib, "fmi2CancelStep")?,
                get_status: resolve(lib, "fmi2GetStatus")?,
                get_real_status: resolve(lib, "fmi2GetRealStatus")?,
                get_integer_status: resolve(lib, "fmi2GetIntegerStatus")?,
                get_boolean_status: resolve(lib, "fmi2GetBooleanStatus")?,
                get_string_status: resolve(lib, "fmi2GetStringStatus")?,
                model_exchange: Fmi2MeFunctions::load(lib).ok(),
            })
        }
    }
}
