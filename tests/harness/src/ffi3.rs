//! Raw FMI 3.0 C types and the table of resolved function pointers, written from
//! `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` (v3.0.2).
//!
//! `fmi3Status` (a C enum) is passed as `int`. `fmi3Boolean` is C's `bool`, one byte: the
//! importer passes and reads it as a `u8` (0 false, anything else true), so that no value an
//! FMU writes is undefined behaviour on the Rust side. The logger of FMI 3.0 is not variadic,
//! so it is a plain Rust function here.

use std::os::raw::{c_char, c_int, c_void};

use libloading::Library;

use crate::ffi::resolve;

/// `fmi3Instance`: opaque pointer to an FMU instance.
pub type Fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer handed back to the callbacks.
pub type Fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: opaque pointer to a saved FMU state.
pub type Fmi3FmuState = *mut c_void;
/// `fmi3ValueReference` (`uint32_t`).
pub type Fmi3ValueReference = u32;
/// `fmi3Boolean` (C `bool`), as a byte.
pub type Fmi3Boolean = u8;
/// `fmi3String`.
pub type Fmi3String = *const c_char;
/// `fmi3Status` as passed over the ABI (the values of [`crate::Status`], without Pending).
pub type Fmi3StatusRaw = c_int;

/// `fmi3True` as passed.
pub const FMI3_TRUE: Fmi3Boolean = 1;
/// `fmi3False` as passed.
pub const FMI3_FALSE: Fmi3Boolean = 0;

/// `fmi3LogMessageCallback`.
pub type Fmi3LogMessageCallback =
    unsafe extern "C" fn(Fmi3InstanceEnvironment, Fmi3StatusRaw, Fmi3String, Fmi3String);
/// `fmi3IntermediateUpdateCallback` (the harness passes NULL: no intermediate update).
pub type Fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    Fmi3InstanceEnvironment,
    f64,
    Fmi3Boolean,
    Fmi3Boolean,
    Fmi3Boolean,
    Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut f64,
);

/// `fmi3GetVersion`.
pub type Fmi3GetVersion = unsafe extern "C" fn() -> *const c_char;
/// `fmi3SetDebugLogging`.
pub type Fmi3SetDebugLogging =
    unsafe extern "C" fn(Fmi3Instance, Fmi3Boolean, usize, *const Fmi3String) -> Fmi3StatusRaw;
/// `fmi3InstantiateModelExchange`.
pub type Fmi3InstantiateModelExchange = unsafe extern "C" fn(
    Fmi3String,
    Fmi3String,
    Fmi3String,
    Fmi3Boolean,
    Fmi3Boolean,
    Fmi3InstanceEnvironment,
    Option<Fmi3LogMessageCallback>,
) -> Fmi3Instance;
/// `fmi3InstantiateCoSimulation`.
pub type Fmi3InstantiateCoSimulation = unsafe extern "C" fn(
    Fmi3String,
    Fmi3String,
    Fmi3String,
    Fmi3Boolean,
    Fmi3Boolean,
    Fmi3Boolean,
    Fmi3Boolean,
    *const Fmi3ValueReference,
    usize,
    Fmi3InstanceEnvironment,
    Option<Fmi3LogMessageCallback>,
    Option<Fmi3IntermediateUpdateCallback>,
) -> Fmi3Instance;
/// `fmi3FreeInstance`.
pub type Fmi3FreeInstance = unsafe extern "C" fn(Fmi3Instance);
/// `fmi3EnterInitializationMode`.
pub type Fmi3EnterInitializationMode =
    unsafe extern "C" fn(Fmi3Instance, Fmi3Boolean, f64, f64, Fmi3Boolean, f64) -> Fmi3StatusRaw;
/// `fmi3ExitInitializationMode`, `fmi3EnterEventMode`, `fmi3Terminate`, `fmi3Reset`,
/// `fmi3EnterConfigurationMode`, `fmi3ExitConfigurationMode`, `fmi3EvaluateDiscreteStates`,
/// `fmi3EnterContinuousTimeMode`, `fmi3EnterStepMode`.
pub type Fmi3InstanceFn = unsafe extern "C" fn(Fmi3Instance) -> Fmi3StatusRaw;
/// `fmi3Get{Type}` for a value type `T`: `(instance, vrs, nvr, values, nValues)`.
pub type Fmi3Get<T> = unsafe extern "C" fn(
    Fmi3Instance,
    *const Fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3Set{Type}` for a value type `T`: `(instance, vrs, nvr, values, nValues)`.
pub type Fmi3Set<T> = unsafe extern "C" fn(
    Fmi3Instance,
    *const Fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3GetNumberOfVariableDependencies`.
pub type Fmi3GetNumberOfVariableDependencies =
    unsafe extern "C" fn(Fmi3Instance, Fmi3ValueReference, *mut usize) -> Fmi3StatusRaw;
/// `fmi3GetVariableDependencies` (`fmi3DependencyKind` passed as `int`).
pub type Fmi3GetVariableDependencies = unsafe extern "C" fn(
    Fmi3Instance,
    Fmi3ValueReference,
    *mut usize,
    *mut Fmi3ValueReference,
    *mut usize,
    *mut c_int,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3GetFMUState`.
pub type Fmi3GetFmuState = unsafe extern "C" fn(Fmi3Instance, *mut Fmi3FmuState) -> Fmi3StatusRaw;
/// `fmi3SetFMUState`.
pub type Fmi3SetFmuState = unsafe extern "C" fn(Fmi3Instance, Fmi3FmuState) -> Fmi3StatusRaw;
/// `fmi3FreeFMUState`.
pub type Fmi3FreeFmuState = unsafe extern "C" fn(Fmi3Instance, *mut Fmi3FmuState) -> Fmi3StatusRaw;
/// `fmi3SerializedFMUStateSize`.
pub type Fmi3SerializedFmuStateSize =
    unsafe extern "C" fn(Fmi3Instance, Fmi3FmuState, *mut usize) -> Fmi3StatusRaw;
/// `fmi3SerializeFMUState`.
pub type Fmi3SerializeFmuState =
    unsafe extern "C" fn(Fmi3Instance, Fmi3FmuState, *mut u8, usize) -> Fmi3StatusRaw;
/// `fmi3DeserializeFMUState`.
pub type Fmi3DeserializeFmuState =
    unsafe extern "C" fn(Fmi3Instance, *const u8, usize, *mut Fmi3FmuState) -> Fmi3StatusRaw;
/// `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative` (same prototype).
pub type Fmi3GetDerivative = unsafe extern "C" fn(
    Fmi3Instance,
    *const Fmi3ValueReference,
    usize,
    *const Fmi3ValueReference,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3UpdateDiscreteStates`.
pub type Fmi3UpdateDiscreteStates = unsafe extern "C" fn(
    Fmi3Instance,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut f64,
) -> Fmi3StatusRaw;

/// `fmi3CompletedIntegratorStep`.
pub type Fmi3CompletedIntegratorStep = unsafe extern "C" fn(
    Fmi3Instance,
    Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
) -> Fmi3StatusRaw;
/// `fmi3SetTime`.
pub type Fmi3SetTime = unsafe extern "C" fn(Fmi3Instance, f64) -> Fmi3StatusRaw;
/// `fmi3SetContinuousStates`.
pub type Fmi3SetContinuousStates =
    unsafe extern "C" fn(Fmi3Instance, *const f64, usize) -> Fmi3StatusRaw;
/// `fmi3GetContinuousStateDerivatives`, `fmi3GetEventIndicators`, `fmi3GetContinuousStates`,
/// `fmi3GetNominalsOfContinuousStates` (all `(instance, fmi3Float64[], size_t)`).
pub type Fmi3GetVector = unsafe extern "C" fn(Fmi3Instance, *mut f64, usize) -> Fmi3StatusRaw;
/// `fmi3GetNumberOfEventIndicators`, `fmi3GetNumberOfContinuousStates`.
pub type Fmi3GetCount = unsafe extern "C" fn(Fmi3Instance, *mut usize) -> Fmi3StatusRaw;
/// `fmi3GetOutputDerivatives`.
pub type Fmi3GetOutputDerivatives = unsafe extern "C" fn(
    Fmi3Instance,
    *const Fmi3ValueReference,
    usize,
    *const i32,
    *mut f64,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3DoStep`.
pub type Fmi3DoStep = unsafe extern "C" fn(
    Fmi3Instance,
    f64,
    f64,
    Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut f64,
) -> Fmi3StatusRaw;

/// The FMI 3.0 functions this importer uses that every FMI 3.0 binary exports, whatever
/// interfaces it has (the "common functions" of `fmi3FunctionTypes.h`, for the types
/// Float64, Int32, Int64, Boolean and String).
#[derive(Debug, Clone, Copy)]
pub struct Fmi3Functions {
    /// `fmi3GetVersion`
    pub get_version: Fmi3GetVersion,
    /// `fmi3SetDebugLogging`
    pub set_debug_logging: Fmi3SetDebugLogging,
    /// `fmi3FreeInstance`
    pub free_instance: Fmi3FreeInstance,
    /// `fmi3EnterInitializationMode`
    pub enter_initialization_mode: Fmi3EnterInitializationMode,
    /// `fmi3ExitInitializationMode`
    pub exit_initialization_mode: Fmi3InstanceFn,
    /// `fmi3EnterEventMode`
    pub enter_event_mode: Fmi3InstanceFn,
    /// `fmi3Terminate`
    pub terminate: Fmi3InstanceFn,
    /// `fmi3Reset`
    pub reset: Fmi3InstanceFn,
    /// `fmi3GetFloat64`
    pub get_float64: Fmi3Get<f64>,
    /// `fmi3GetInt32`
    pub get_int32: Fmi3Get<i32>,
    /// `fmi3GetInt64`
    pub get_int64: Fmi3Get<i64>,
    /// `fmi3GetBoolean`
    pub get_boolean: Fmi3Get<Fmi3Boolean>,
    /// `fmi3GetString`
    pub get_string: Fmi3Get<Fmi3String>,
    /// `fmi3SetFloat64`
    pub set_float64: Fmi3Set<f64>,
    /// `fmi3SetInt32`
    pub set_int32: Fmi3Set<i32>,
    /// `fmi3SetInt64`
    pub set_int64: Fmi3Set<i64>,
    /// `fmi3SetBoolean`
    pub set_boolean: Fmi3Set<Fmi3Boolean>,
    /// `fmi3SetString`
    pub set_string: Fmi3Set<Fmi3String>,
    /// `fmi3GetNumberOfVariableDependencies`
    pub get_number_of_variable_dependencies: Fmi3GetNumberOfVariableDependencies,
    /// `fmi3GetVariableDependencies`
    pub get_variable_dependencies: Fmi3GetVariableDependencies,
    /// `fmi3GetFMUState`
    pub get_fmu_state: Fmi3GetFmuState,
    /// `fmi3SetFMUState`
    pub set_fmu_state: Fmi3SetFmuState,
    /// `fmi3FreeFMUState`
    pub free_fmu_state: Fmi3FreeFmuState,
    /// `fmi3SerializedFMUStateSize`
    pub serialized_fmu_state_size: Fmi3SerializedFmuStateSize,
    /// `fmi3SerializeFMUState`
    pub serialize_fmu_state: Fmi3SerializeFmuState,
    /// `fmi3DeserializeFMUState`
    pub deserialize_fmu_state: Fmi3DeserializeFmuState,
    /// `fmi3GetDirectionalDerivative`
    pub get_directional_derivative: Fmi3GetDerivative,
    /// `fmi3GetAdjointDerivative`
    pub get_adjoint_derivative: Fmi3GetDerivative,
    /// `fmi3EnterConfigurationMode`
    pub enter_configuration_mode: Fmi3InstanceFn,
    /// `fmi3ExitConfigurationMode`
    pub exit_configuration_mode: Fmi3InstanceFn,
    /// `fmi3EvaluateDiscreteStates`
    pub evaluate_discrete_states: Fmi3InstanceFn,
    /// `fmi3UpdateDiscreteStates`
    pub update_discrete_states: Fmi3UpdateDiscreteStates,
    /// The Model Exchange functions, if the binary exports them all.
    pub model_exchange: Option<Fmi3MeFunctions>,
    /// The Co-Simulation functions, if the binary exports them all.
    pub co_simulation: Option<Fmi3CsFunctions>,
}

/// The FMI 3.0 Model Exchange functions.
#[derive(Debug, Clone, Copy)]
pub struct Fmi3MeFunctions {
    /// `fmi3InstantiateModelExchange`
    pub instantiate: Fmi3InstantiateModelExchange,
    /// `fmi3EnterContinuousTimeMode`
    pub enter_continuous_time_mode: Fmi3InstanceFn,
    /// `fmi3CompletedIntegratorStep`
    pub completed_integrator_step: Fmi3CompletedIntegratorStep,
    /// `fmi3SetTime`
    pub set_time: Fmi3SetTime,
    /// `fmi3SetContinuousStates`
    pub set_continuous_states: Fmi3SetContinuousStates,
    /// `fmi3GetContinuousStateDerivatives`
    pub get_continuous_state_derivatives: Fmi3GetVector,
    /// `fmi3GetEventIndicators`
    pub get_event_indicators: Fmi3GetVector,
    /// `fmi3GetContinuousStates`
    pub get_continuous_states: Fmi3GetVector,
    /// `fmi3GetNominalsOfContinuousStates`
    pub get_nominals_of_continuous_states: Fmi3GetVector,
    /// `fmi3GetNumberOfEventIndicators`
    pub get_number_of_event_indicators: Fmi3GetCount,
    /// `fmi3GetNumberOfContinuousStates`
    pub get_number_of_continuous_states: Fmi3GetCount,
}

/// The FMI 3.0 Co-Simulation functions.
#[derive(Debug, Clone, Copy)]
pub struct Fmi3CsFunctions {
    /// `fmi3InstantiateCoSimulation`
    pub instantiate: Fmi3InstantiateCoSimulation,
    /// `fmi3EnterStepMode`
    pub enter_step_mode: Fmi3InstanceFn,
    /// `fmi3GetOutputDerivatives`
    pub get_output_derivatives: Fmi3GetOutputDerivatives,
    /// `fmi3DoStep`
    pub do_step: Fmi3DoStep,
}

type Missing = (&'static str, libloading::Error);

impl Fmi3MeFunctions {
    /// # Safety
    /// As [`Fmi3Functions::load`].
    unsafe fn load(lib: &Library) -> Result<Self, Missing> {
        // SAFETY (all calls): forwarded from the contract; each alias is the prototype of
        // fmi3FunctionTypes.h for the symbol.
        unsafe {
            Ok(Fmi3MeFunctions {
                instantiate: resolve(lib, "fmi3InstantiateModelExchange")?,
                enter_continuous_time_mode: resolve(lib, "fmi3EnterContinuousTimeMode")?,
                completed_integrator_step: resolve(lib, "fmi3CompletedIntegratorStep")?,
                set_time: resolve(lib, "fmi3SetTime")?,
                set_continuous_states: resolve(lib, "fmi3SetContinuousStates")?,
                get_continuous_state_derivatives: resolve(
                    lib,
                    "fmi3GetContinuousStateDerivatives",
                )?,
                get_event_indicators: resolve(lib, "fmi3GetEventIndicators")?,
                get_continuous_states: resolve(lib, "fmi3GetContinuousStates")?,
                get_nominals_of_continuous_states: resolve(
                    lib,
                    "fmi3GetNominalsOfContinuousStates",
                )?,
                get_number_of_event_indicators: resolve(lib, "fmi3GetNumberOfEventIndicators")?,
                get_number_of_continuous_states: resolve(lib, "fmi3GetNumberOfContinuousStates")?,
            })
        }
    }
}

impl Fmi3CsFunctions {
    /// # Safety
    /// As [`Fmi3Functions::load`].
    unsafe fn load(lib: &Library) -> Result<Self, Missing> {
        // SAFETY (all calls): forwarded from the contract; each alias is the prototype of
        // fmi3FunctionTypes.h for the symbol.
        unsafe {
            Ok(Fmi3CsFunctions {
                instantiate: resolve(lib, "fmi3InstantiateCoSimulation")?,
                enter_step_mode: resolve(lib, "fmi3EnterStepMode")?,
                get_output_derivatives: resolve(lib, "fmi3GetOutputDerivatives")?,
                do_step: resolve(lib, "fmi3DoStep")?,
            })
        }
    }
}

impl Fmi3Functions {
    /// Resolves the common functions, and the Model Exchange / Co-Simulation ones where
    /// `me` / `cs` (the interfaces the model description declares; a missing function of a
    /// declared interface is an error). Returns the first missing symbol's name on failure.
    ///
    /// # Safety
    /// `lib` must be an FMI 3.0 binary (so that the symbols have the prototypes declared in
    /// this module), and the table must not be used after `lib` is dropped.
    pub(crate) unsafe fn load(lib: &Library, me: bool, cs: bool) -> Result<Self, Missing> {
        // SAFETY (all calls): forwarded from the contract; each alias is the prototype of
        // fmi3FunctionTypes.h for the symbol.
        unsafe {
            Ok(Fmi3Functions {
                get_version: resolve(lib, "fmi3GetVersion")?,
                set_debug_logging: resolve(lib, "fmi3SetDebugLogging")?,
                free_instance: resolve(lib, "fmi3FreeInstance")?,
                enter_initialization_mode: resolve(lib, "fmi3EnterInitializationMode")?,
                exit_initialization_mode: resolve(lib, "fmi3ExitInitializationMode")?,
                enter_event_mode: resolve(lib, "fmi3EnterEventMode")?,
                terminate: resolve(lib, "fmi3Terminate")?,
                reset: resolve(lib, "fmi3Reset")?,
                get_float64: resolve(lib, "fmi3GetFloat64")?,
                get_int32: resolve(lib, "fmi3GetInt32")?,
                get_int64: resolve(lib, "fmi3GetInt64")?,
                get_boolean: resolve(lib, "fmi3GetBoolean")?,
                get_string: resolve(lib, "fmi3GetString")?,
                set_float64: resolve(lib, "fmi3SetFloat64")?,
                set_int32: resolve(lib, "fmi3SetInt32")?,
                set_int64: resolve(lib, "fmi3SetInt64")?,
                set_boolean: resolve(lib, "fmi3SetBoolean")?,
                set_string: resolve(lib, "fmi3SetString")?,
                get_number_of_variable_dependencies: resolve(
                    lib,
                    "fmi3GetNumberOfVariableDependencies",
                )?,
                get_variable_dependencies: resolve(lib, "fmi3GetVariableDependencies")?,
                get_fmu_state: resolve(lib, "fmi3GetFMUState")?,
                set_fmu_state: resolve(lib, "fmi3SetFMUState")?,
                free_fmu_state: resolve(lib, "fmi3FreeFMUState")?,
                serialized_fmu_state_size: resolve(lib, "fmi3SerializedFMUStateSize")?,
                serialize_fmu_state: resolve(lib, "fmi3SerializeFMUState")?,
                deserialize_fmu_state: resolve(lib, "fmi3DeserializeFMUState")?,
                get_directional_derivative: resolve(lib, "fmi3GetDirectionalDerivative")?,
                get_adjoint_derivative: resolve(lib, "fmi3GetAdjointDerivative")?,
                enter_configuration_mode: resolve(lib, "fmi3EnterConfigurationMode")?,
                exit_configuration_mode: resolve(lib, "fmi3ExitConfigurationMode")?,
                evaluate_discrete_states: resolve(lib, "fmi3EvaluateDiscreteStates")?,
                update_discrete_states: resolve(lib, "fmi3UpdateDiscreteStates")?,
                model_exchange: if me {
                    Some(Fmi3MeFunctions::load(lib)?)
                } else {
                    None
                },
                co_simulation: if cs {
                    Some(Fmi3CsFunctions::load(lib)?)
                } else {
                    None
                },
            })
        }
    }
}
