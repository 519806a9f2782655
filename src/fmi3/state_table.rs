//! FMI 3.0's state table: every function of `fmi3Functions.h` that takes an instance
//! ([`Func`]), and the states in which each may be called, written from FMI 3.0.2's state
//! machines (§3.2 Model Exchange, §4.2 Co-Simulation, and the common super states of §2.3) for
//! the states this FMU has. Every C function of [`super::functions`] passes through [`check`]
//! before the model layer is called.
//!
//! FMI 3.0's states are the model layer's [`Mode`]s: Instantiated, Initialization Mode, Event
//! Mode and Continuous-Time Mode (Model Exchange), Step Mode (Co-Simulation), Terminated. The
//! states this FMU never enters are left out: Configuration and Reconfiguration Mode (no
//! structural parameters), Clock Activation Mode (no clocks), Intermediate Update Mode (no
//! intermediate update), Step Discarded (a step never returns fmi3Discard), and Co-Simulation's
//! Event Mode (`hasEventMode = false`; an instance asking for it is not created). After
//! fmi3Error (the model layer's [`Mode::Error`]) the getters (for debugging), the FMU-state
//! functions, fmi3Reset and fmi3FreeInstance remain; after fmi3Fatal only fmi3FreeInstance.
//!
//! Where FMI 3.0 differs from 2.0 (`crate::fmi2::state_table` has 2.0's rules): the getters
//! are allowed in Instantiated (they give start values), the continuous-time getters in
//! Initialization Mode, and an optional function this FMU does not provide (clocks,
//! Configuration Mode, run-time dependencies) is allowed everywhere and answers fmi3Error
//! without changing the state.

use crate::c_abi::{refuse_call, table_allows};
use crate::fmu::base::{Core, Failure, Interface, Mode};

const INST: u16 = Mode::Instantiated.bit();
const INIT: u16 = Mode::InitializationMode.bit();
const STEP: u16 = Mode::StepMode.bit();
const EVENT: u16 = Mode::EventMode.bit();
const CONT: u16 = Mode::ContinuousTimeMode.bit();
const TERM: u16 = Mode::Terminated.bit();
const ERR: u16 = Mode::Error.bit();
/// Every state but Fatal.
const ALIVE: u16 = INST | INIT | STEP | EVENT | CONT | TERM | ERR;

macro_rules! functions {
    ($($f:ident),* $(,)?) => {
        /// The FMI 3.0 functions that take an instance.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[allow(missing_docs)]
        pub enum Func {
            $($f),*
        }

        impl Func {
            /// Every function, for the conformance test.
            pub const ALL: &'static [Func] = &[$(Func::$f),*];

            /// The C name.
            pub fn name(self) -> &'static str {
                match self {
                    $(Func::$f => concat!("fmi3", stringify!($f))),*
                }
            }
        }
    };
}

functions!(
    SetDebugLogging,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat32,
    GetFloat64,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetInt32,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBoolean,
    GetString,
    GetBinary,
    GetClock,
    SetFloat32,
    SetFloat64,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetInt32,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBoolean,
    SetString,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
);

impl Func {
    /// The interface the function belongs to, if it belongs to one only.
    pub fn interface(self) -> Option<Interface> {
        use Func::*;
        match self {
            // Model Exchange's; Co-Simulation's Event Mode is not used here (eventModeUsed is
            // refused at instantiation), so EnterEventMode and UpdateDiscreteStates are too.
            EnterEventMode
            | UpdateDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates => Some(Interface::ModelExchange),
            EnterStepMode | GetOutputDerivatives | DoStep => Some(Interface::CoSimulation),
            _ => None,
        }
    }

    /// True for a function of a capability this FMU does not have: allowed wherever the
    /// instance lives, answered with fmi3Error and a message, the state unchanged.
    pub fn not_provided(self) -> bool {
        use Func::*;
        matches!(
            self,
            GetClock
                | SetClock
                | GetIntervalDecimal
                | GetIntervalFraction
                | GetShiftDecimal
                | GetShiftFraction
                | SetIntervalDecimal
                | SetIntervalFraction
                | SetShiftDecimal
                | SetShiftFraction
                | ActivateModelPartition
                | EnterConfigurationMode
                | ExitConfigurationMode
                | EvaluateDiscreteStates
                | GetNumberOfVariableDependencies
                | GetVariableDependencies
                | EnterStepMode
        )
    }

    /// The states in which the function may be called (of an instance of its interface).
    pub fn allowed(self) -> u16 {
        use Func::*;
        if self.not_provided() {
            return ALIVE;
        }
        match self {
            SetDebugLogging | Reset => ALIVE,
            EnterInitializationMode => INST,
            ExitInitializationMode => INIT,
            EnterEventMode => CONT,
            Terminate => STEP | EVENT | CONT,
            // Values in every state of an instance (start values in Instantiated); in Error
            // for debugging.
            GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32
            | GetUInt32 | GetInt64 | GetUInt64 | GetBoolean | GetString | GetBinary => {
                INST | INIT | STEP | EVENT | CONT | TERM | ERR
            }
            // Parameters before initialisation ends, inputs also after (each variable's
            // variability is checked with its own message); continuous states only in
            // Continuous-Time Mode, the model's check.
            SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32
            | SetUInt32 | SetInt64 | SetUInt64 | SetBoolean | SetString | SetBinary => {
                INST | INIT | STEP | EVENT | CONT
            }
            GetFMUState
            | SetFMUState
            | FreeFMUState
            | SerializedFMUStateSize
            | SerializeFMUState
            | DeserializeFMUState => ALIVE,
            GetDirectionalDerivative | GetAdjointDerivative => INIT | STEP | EVENT | CONT | TERM,
            UpdateDiscreteStates | EnterContinuousTimeMode => EVENT,
            CompletedIntegratorStep | SetContinuousStates => CONT,
            SetTime => EVENT | CONT,
            GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => INIT | EVENT | CONT | TERM,
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => ALIVE,
            GetOutputDerivatives => STEP | TERM,
            DoStep => STEP,
            _ => 0,
        }
    }
}

/// FMI 3.0's name of a state (in messages).
pub fn state_name(m: Mode) -> &'static str {
    match m {
        Mode::Instantiated => "Instantiated",
        Mode::InitializationMode => "Initialization Mode",
        Mode::StepMode => "Step Mode",
        Mode::EventMode => "Event Mode",
        Mode::ContinuousTimeMode => "Continuous-Time Mode",
        Mode::Terminated => "Terminated",
        Mode::Error => "Error (after fmi3Error)",
        Mode::Fatal => "Fatal (after fmi3Fatal)",
    }
}

/// True if the table allows `f` in mode `m` for an instance of `interface`.
#[inline]
pub fn allows(f: Func, interface: Interface, m: Mode) -> bool {
    table_allows(f.interface(), f.allowed(), interface, m)
}

/// Checks the call sequence: an illegal call is logged and fails (the instance enters Error).
#[inline(always)]
pub fn check(core: &mut Core, f: Func) -> Result<(), Failure> {
    // One test on the path of every legal call, the messages only when it fails.
    if allows(f, core.interface(), core.state()) {
        return Ok(());
    }
    Err(refuse_call(
        core,
        f.name(),
        f.interface(),
        state_name(core.state()),
    ))
}
