//! FMI 2.0's state table: every function that takes an instance ([`Func`]), and the states in
//! which each may be called, written from the standard's state machines (FMI 2.0.4 §4.2.4 for
//! Co-Simulation, §3.2.3 for Model Exchange). Every C function of [`super::functions`] passes
//! through [`check`] before the model layer is called.
//!
//! FMI 2.0's states are the model layer's [`Mode`]s under FMI 2.0's names ([`state_name`]):
//! Co-Simulation's stepComplete ("slaveInitialized") is [`Mode::StepMode`]. This FMU steps
//! synchronously, so stepInProgress and stepCanceled never occur; `fmi2DoStep` never returns
//! fmi2Discard, so there is no stepFailed.

use crate::c_abi::{refuse_call, table_allows};
use crate::fmu::base::{Core, Failure, Interface, Mode};

const INST: u16 = Mode::Instantiated.bit();
const INIT: u16 = Mode::InitializationMode.bit();
const STEP: u16 = Mode::StepMode.bit();
const TERM: u16 = Mode::Terminated.bit();
const ERR: u16 = Mode::Error.bit();
const EVENT: u16 = Mode::EventMode.bit();
const CONT: u16 = Mode::ContinuousTimeMode.bit();

/// The FMI functions that take an instance, with the states in which each may be called.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Func {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    SetTime,
    SetContinuousStates,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
    GetEventIndicators,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
}

impl Func {
    /// The C name.
    pub fn name(self) -> &'static str {
        match self {
            Func::SetDebugLogging => "fmi2SetDebugLogging",
            Func::SetupExperiment => "fmi2SetupExperiment",
            Func::EnterInitializationMode => "fmi2EnterInitializationMode",
            Func::ExitInitializationMode => "fmi2ExitInitializationMode",
            Func::Terminate => "fmi2Terminate",
            Func::Reset => "fmi2Reset",
            Func::GetReal => "fmi2GetReal",
            Func::GetInteger => "fmi2GetInteger",
            Func::GetBoolean => "fmi2GetBoolean",
            Func::GetString => "fmi2GetString",
            Func::SetReal => "fmi2SetReal",
            Func::SetInteger => "fmi2SetInteger",
            Func::SetBoolean => "fmi2SetBoolean",
            Func::SetString => "fmi2SetString",
            Func::GetFMUstate => "fmi2GetFMUstate",
            Func::SetFMUstate => "fmi2SetFMUstate",
            Func::FreeFMUstate => "fmi2FreeFMUstate",
            Func::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Func::SerializeFMUstate => "fmi2SerializeFMUstate",
            Func::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Func::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Func::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Func::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Func::DoStep => "fmi2DoStep",
            Func::CancelStep => "fmi2CancelStep",
            Func::GetStatus => "fmi2GetStatus",
            Func::GetRealStatus => "fmi2GetRealStatus",
            Func::GetIntegerStatus => "fmi2GetIntegerStatus",
            Func::GetBooleanStatus => "fmi2GetBooleanStatus",
            Func::GetStringStatus => "fmi2GetStringStatus",
            Func::SetTime => "fmi2SetTime",
            Func::SetContinuousStates => "fmi2SetContinuousStates",
            Func::GetContinuousStates => "fmi2GetContinuousStates",
            Func::GetDerivatives => "fmi2GetDerivatives",
            Func::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            Func::GetEventIndicators => "fmi2GetEventIndicators",
            Func::EnterEventMode => "fmi2EnterEventMode",
            Func::NewDiscreteStates => "fmi2NewDiscreteStates",
            Func::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Func::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
        }
    }

    /// The interface the function belongs to, if it belongs to one only (the common functions
    /// serve both).
    #[inline]
    pub fn interface(self) -> Option<Interface> {
        match self {
            Func::SetRealInputDerivatives
            | Func::GetRealOutputDerivatives
            | Func::DoStep
            | Func::CancelStep
            | Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => Some(Interface::CoSimulation),
            Func::SetTime
            | Func::SetContinuousStates
            | Func::GetContinuousStates
            | Func::GetDerivatives
            | Func::GetNominalsOfContinuousStates
            | Func::GetEventIndicators
            | Func::EnterEventMode
            | Func::NewDiscreteStates
            | Func::EnterContinuousTimeMode
            | Func::CompletedIntegratorStep => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    /// The states in which the function may be called (FMI 2.0 §4.2.4, the Co-Simulation state
    /// machine, and §3.2.3, Model Exchange's, restricted to the states this FMU has; the
    /// states of the other interface never occur in an instance, and [`check`] refuses
    /// a function of the other interface first). Everything else is an illegal call sequence.
    /// `fmi2FreeInstance` is allowed in every state.
    #[inline]
    pub fn allowed(self) -> u16 {
        match self {
            Func::SetDebugLogging | Func::Reset => INST | INIT | STEP | EVENT | CONT | TERM | ERR,
            Func::SetupExperiment | Func::EnterInitializationMode => INST,
            Func::ExitInitializationMode => INIT,
            Func::Terminate => STEP | EVENT | CONT,
            Func::DoStep => STEP,
            Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => {
                INIT | STEP | EVENT | CONT | TERM | ERR
            }
            // Inputs and parameters in Instantiated and InitializationMode; inputs only in
            // StepComplete, EventMode and ContinuousTimeMode (parameters are fixed: checked per
            // variable, with its own message).
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => {
                INST | INIT | STEP | EVENT | CONT
            }
            Func::SetRealInputDerivatives => INST | INIT | STEP,
            // Every FMU-state function in every state but Fatal (FMI 2.0 §4.2.4's table: in
            // Error fmi2GetFMUstate is allowed, "usable for debugging only"; the FMU SDK and
            // the Reference-FMUs allow all of them wherever fmi2FreeInstance is). A state
            // taken in Error restores into Error.
            Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => INST | INIT | STEP | EVENT | CONT | TERM | ERR,
            Func::GetDirectionalDerivative => INIT | STEP | EVENT | CONT | TERM | ERR,
            Func::GetRealOutputDerivatives => STEP | TERM | ERR,
            // There is never a step in progress (synchronous fmi2DoStep): the call is
            // answered with fmi2Discard in every state but Fatal ([`super::modes::cancel_step`]).
            Func::CancelStep => 0,
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => STEP | TERM | ERR,
            Func::SetTime | Func::EnterEventMode => EVENT | CONT,
            Func::SetContinuousStates | Func::CompletedIntegratorStep => CONT,
            Func::NewDiscreteStates | Func::EnterContinuousTimeMode => EVENT,
            Func::GetContinuousStates | Func::GetEventIndicators => {
                INIT | EVENT | CONT | TERM | ERR
            }
            Func::GetDerivatives => EVENT | CONT | TERM | ERR,
            Func::GetNominalsOfContinuousStates => INST | EVENT | CONT | TERM | ERR,
        }
    }
}

/// FMI 2.0's name of a state (in messages).
pub fn state_name(m: Mode) -> &'static str {
    match m {
        Mode::Instantiated => "Instantiated",
        Mode::InitializationMode => "InitializationMode",
        Mode::StepMode => "StepComplete",
        Mode::EventMode => "EventMode",
        Mode::ContinuousTimeMode => "ContinuousTimeMode",
        Mode::Terminated => "Terminated",
        Mode::Error => "Error",
        Mode::Fatal => "Fatal",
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
