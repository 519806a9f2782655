//! The model-independent call-sequence machinery: the FMI 2.0 state machines of Co-Simulation
//! and Model Exchange ([`MachineState`], [`Func`] with the states each function is allowed in),
//! the [`Core`] every instance carries (interface, logger, state, time) with the functions that
//! are the same for every model, and the [`Slave`] trait — what a model implements, and all
//! that [`super::functions`] calls. The Model-Exchange functions that no model changes (time,
//! modes, event iteration) are in [`super::model_exchange`].
//!
//! Safe Rust only. A model's methods fail with `fail!`, which logs the message with status
//! fmi2Error and puts the instance into the Error state.

use super::component::StateData;
#[cfg(test)]
use super::log::LogRecord;
use super::log::{Category, LogSink, ALL_CATEGORIES, DEFAULT_CATEGORIES};
use super::types::*;
use std::ffi::{CStr, CString};
use std::fmt;

/// Relative tolerance of `fmi2DoStep`'s check currentCommunicationPoint = the FMU's time.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// `maxOutputDerivativeOrder` of both models: `fmi2GetRealOutputDerivatives` gives the exact
/// first and second time derivatives of the continuous Real outputs.
pub const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

/// The interface an instance was created for (`fmuType` of `fmi2Instantiate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Co-Simulation: the FMU steps itself (`fmi2DoStep`, exactly).
    CoSimulation,
    /// Model Exchange: the importer integrates the states (`fmi2GetDerivatives`).
    ModelExchange,
}

impl Interface {
    /// The name used in log messages.
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// The states of the FMI 2.0 call sequences this FMU goes through: Co-Simulation's (no
/// asynchronous steps, so no stepInProgress/stepCanceled; it never returns fmi2Discard from
/// `fmi2DoStep`, so no stepFailed) and Model Exchange's (event mode, continuous-time mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MachineState {
    /// After `fmi2Instantiate` / `fmi2Reset`: parameters and inputs may be set.
    Instantiated,
    /// Between Enter- and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Co-Simulation: after initialisation and after each successful step
    /// ("slaveInitialized").
    StepComplete,
    /// Model Exchange: after initialisation and `fmi2EnterEventMode` (event iteration).
    EventMode,
    /// Model Exchange: between `fmi2EnterContinuousTimeMode` and the next event (the importer
    /// integrates).
    ContinuousTimeMode,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a call returned fmi2Error: only getters, `fmi2SetFMUstate`, `fmi2Reset`,
    /// `fmi2FreeInstance`.
    Error,
    /// After an internal failure during recovery: only `fmi2FreeInstance`.
    Fatal,
}

impl MachineState {
    const fn bit(self) -> u8 {
        match self {
            MachineState::Instantiated => 1,
            MachineState::InitializationMode => 2,
            MachineState::StepComplete => 4,
            MachineState::Terminated => 8,
            MachineState::Error => 16,
            MachineState::Fatal => 32,
            MachineState::EventMode => 64,
            MachineState::ContinuousTimeMode => 128,
        }
    }

    /// The name used in log messages.
    pub fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "Instantiated",
            MachineState::InitializationMode => "InitializationMode",
            MachineState::StepComplete => "StepComplete",
            MachineState::Terminated => "Terminated",
            MachineState::Error => "Error",
            MachineState::Fatal => "Fatal",
            MachineState::EventMode => "EventMode",
            MachineState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// True after initialisation, before termination (parameters are fixed, the model built):
    /// StepComplete, EventMode, ContinuousTimeMode.
    pub fn is_running(self) -> bool {
        matches!(
            self,
            MachineState::StepComplete | MachineState::EventMode | MachineState::ContinuousTimeMode
        )
    }

    /// True in the states after initialisation in which a model's state vector is kept (the
    /// running ones, Terminated and Error).
    pub fn has_model_state(self) -> bool {
        self.is_running() || matches!(self, MachineState::Terminated | MachineState::Error)
    }

    /// Code in a serialized FMU state.
    pub(crate) fn code(self) -> u32 {
        match self {
            MachineState::Instantiated => 1,
            MachineState::InitializationMode => 2,
            MachineState::StepComplete => 3,
            MachineState::Terminated => 4,
            MachineState::Error => 5,
            MachineState::Fatal => 6,
            MachineState::EventMode => 7,
            MachineState::ContinuousTimeMode => 8,
        }
    }

    /// Inverse of [`MachineState::code`] for the states a snapshot can hold (every state but
    /// Fatal: a state taken in Error restores into Error, for debugging).
    pub(crate) fn from_snapshot_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(MachineState::Instantiated),
            2 => Some(MachineState::InitializationMode),
            3 => Some(MachineState::StepComplete),
            4 => Some(MachineState::Terminated),
            5 => Some(MachineState::Error),
            7 => Some(MachineState::EventMode),
            8 => Some(MachineState::ContinuousTimeMode),
            _ => None,
        }
    }
}

const INST: u8 = MachineState::Instantiated.bit();
const INIT: u8 = MachineState::InitializationMode.bit();
const STEP: u8 = MachineState::StepComplete.bit();
const TERM: u8 = MachineState::Terminated.bit();
const ERR: u8 = MachineState::Error.bit();
const EVENT: u8 = MachineState::EventMode.bit();
const CONT: u8 = MachineState::ContinuousTimeMode.bit();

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
    /// states of the other interface never occur in an instance, and `Core::check` refuses
    /// a function of the other interface first). Everything else is an illegal call sequence.
    /// `fmi2FreeInstance` is allowed in every state.
    #[inline]
    pub fn allowed(self) -> u8 {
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
            // answered with fmi2Discard in every state but Fatal ([`Core::cancel_step`]).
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

/// A failed call. The message has been logged and the state set to Error (or left at Fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failure;

/// What an instance method returns: the status of a call that did not fail (fmi2OK,
/// fmi2Warning or fmi2Discard), or a [`Failure`].
pub type Res = Result<fmi2Status, Failure>;

/// Fails the current call: logs the message with status fmi2Error and enters the Error state
/// (Fatal stays Fatal). `$core` is the instance's [`Core`]. Evaluates to a [`Failure`].
macro_rules! fail {
    ($core:expr, $($arg:tt)*) => {
        $core.fail(format_args!($($arg)*))
    };
}
pub(crate) use fail;

/// What every instance has, whatever its model: the logger, the call-sequence state and the
/// time; and the FMI functions that do not depend on the model.
pub struct Core {
    /// The interface the instance was created for.
    pub(crate) interface: Interface,
    /// The logger.
    pub(crate) log: LogSink,
    /// The call-sequence state.
    pub(crate) state: MachineState,
    /// `startTime` of `fmi2SetupExperiment`, s.
    pub(crate) start_time: f64,
    /// The current communication point, s.
    pub(crate) time: f64,
}

impl Core {
    /// A core in state Instantiated at t = 0.
    pub fn new(
        interface: Interface,
        name: CString,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Self {
        Core {
            interface,
            log: LogSink::new(name, callbacks, logging_on),
            state: MachineState::Instantiated,
            start_time: 0.0,
            time: 0.0,
        }
    }

    /// Logs `args` with status fmi2Error, enters Error (Fatal stays Fatal).
    pub fn fail(&mut self, args: fmt::Arguments<'_>) -> Failure {
        self.log.log(fmi2Status::fmi2Error, Category::Error, args);
        if self.state != MachineState::Fatal {
            self.state = MachineState::Error;
        }
        Failure
    }

    /// The current state of the call sequence.
    pub fn state(&self) -> MachineState {
        self.state
    }

    /// The instance's time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The interface the instance was created for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The state `fmi2ExitInitializationMode` enters: StepComplete (Co-Simulation) or
    /// EventMode (Model Exchange).
    pub fn initialized_state(&self) -> MachineState {
        match self.interface {
            Interface::CoSimulation => MachineState::StepComplete,
            Interface::ModelExchange => MachineState::EventMode,
        }
    }

    /// True if a call of this model in the current state reads or computes the outputs as
    /// functions of the current time, state and inputs (Model Exchange after initialisation),
    /// rather than the left limits of the last step (Co-Simulation).
    pub fn continuous_outputs(&self) -> bool {
        self.interface == Interface::ModelExchange && self.state.has_model_state()
    }

    /// Checks that a snapshot's call-sequence state belongs to this instance's interface (a
    /// Co-Simulation state cannot be restored into a Model-Exchange instance, and vice versa).
    pub fn check_snapshot_machine(&mut self, m: MachineState) -> Result<(), Failure> {
        let other = matches!(
            (self.interface, m),
            (Interface::ModelExchange, MachineState::StepComplete)
                | (
                    Interface::CoSimulation,
                    MachineState::EventMode | MachineState::ContinuousTimeMode
                )
        );
        if other {
            let iface = self.interface.name();
            return Err(fail!(
                self,
                "fmi2SetFMUstate: the FMU state was taken in state {} of the other interface;                  this instance is {iface}",
                m.name()
            ));
        }
        Ok(())
    }

    /// The status to return for a failed call.
    pub fn failure_status(&self) -> fmi2Status {
        if self.state == MachineState::Fatal {
            fmi2Status::fmi2Fatal
        } else {
            fmi2Status::fmi2Error
        }
    }

    /// Messages logged so far (tests).
    #[cfg(test)]
    pub fn log_records(&self) -> &[LogRecord] {
        &self.log.records
    }

    /// Checks one derivative given to `fmi2SetRealInputDerivatives` for the input `name`:
    /// an order below 1 or a non-finite value fails; orders 1 and 2 are returned for the model
    /// to use; a higher order is logged as a warning, ignored (`None`) and turns `status` into
    /// fmi2Warning (OMSimulator sends the source FMU's maxOutputDerivativeOrder, whatever it is).
    pub(crate) fn input_derivative_order(
        &mut self,
        name: &str,
        order: i32,
        value: f64,
        status: &mut fmi2Status,
    ) -> Result<Option<usize>, Failure> {
        if order < 1 {
            return Err(fail!(
                self,
                "fmi2SetRealInputDerivatives: order {order} for {name}: the order of a \
                 derivative is at least 1"
            ));
        }
        if !value.is_finite() {
            return Err(fail!(
                self,
                "fmi2SetRealInputDerivatives: derivative of {name} = {value} is not a finite number"
            ));
        }
        if order > 2 {
            *status = fmi2Status::fmi2Warning;
            self.log(
                fmi2Status::fmi2Warning,
                Category::Warning,
                format_args!(
                    "fmi2SetRealInputDerivatives: order {order} for {name} ignored: derivatives \
                     up to order 2 are used (the input is taken as a quadratic over the step)"
                ),
            );
            return Ok(None);
        }
        Ok(Some(order as usize))
    }

    /// Logs a message (status, category) through the importer's logger.
    pub fn log(&mut self, status: fmi2Status, cat: Category, args: fmt::Arguments<'_>) {
        self.log.log(status, cat, args);
    }

    /// After a panic inside a call: log, and enter Error (Fatal if it happened in `fmi2Reset`,
    /// the way out of Error).
    pub fn on_panic(&mut self, func: &str, message: &str) -> fmi2Status {
        let fatal = func == Func::Reset.name();
        let status = if fatal {
            fmi2Status::fmi2Fatal
        } else {
            fmi2Status::fmi2Error
        };
        self.state = if fatal {
            MachineState::Fatal
        } else {
            MachineState::Error
        };
        let cat = if fatal {
            Category::Fatal
        } else {
            Category::Error
        };
        self.log.log(
            status,
            cat,
            format_args!("{func}: internal error (panic): {message}"),
        );
        status
    }

    #[inline(always)]
    pub(crate) fn trace(&mut self, args: fmt::Arguments<'_>) {
        self.log.log(fmi2Status::fmi2OK, Category::Calls, args);
    }

    /// Checks the call sequence: an illegal call is logged and fails.
    #[inline(always)]
    pub(crate) fn check(&mut self, f: Func) -> Result<(), Failure> {
        // One test on the path of every legal call (fmi2DoStep, fmi2GetReal, … run through
        // here), the messages only when it fails.
        let other = f.interface().filter(|&i| i != self.interface);
        if other.is_none() && f.allowed() & self.state.bit() != 0 {
            return Ok(());
        }
        self.refuse_call(f, other)
    }

    /// The failure of [`Core::check`]: the message for a call in the wrong state or of the
    /// other interface.
    #[cold]
    #[inline(never)]
    fn refuse_call(&mut self, f: Func, other: Option<Interface>) -> Result<(), Failure> {
        if let Some(iface) = other {
            let own = self.interface.name();
            return Err(fail!(
                self,
                "{} is a {} function, and this instance was instantiated for {own}",
                f.name(),
                iface.name()
            ));
        }
        let st = self.state.name();
        Err(fail!(
            self,
            "Illegal call sequence: {} in state {st}",
            f.name()
        ))
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&[u8]]) -> Res {
        self.check(Func::SetDebugLogging)?;
        let mut status = fmi2Status::fmi2OK;
        if categories.is_empty() {
            self.log.logging_on = on;
            self.log.categories = if on {
                ALL_CATEGORIES
            } else {
                DEFAULT_CATEGORIES
            };
        }
        for name in categories {
            match Category::bits_of(name) {
                Some(bits) if on => {
                    self.log.logging_on = true;
                    self.log.categories |= bits;
                }
                Some(bits) => self.log.categories &= !bits,
                None => {
                    status = fmi2Status::fmi2Warning;
                    self.log.log(
                        fmi2Status::fmi2Warning,
                        Category::Warning,
                        format_args!(
                            "fmi2SetDebugLogging: unknown log category '{}' ignored (known: \
                             logStatusWarning, logStatusError, logStatusFatal, logCalls, logAll)",
                            String::from_utf8_lossy(name)
                        ),
                    );
                }
            }
        }
        self.trace(format_args!(
            "fmi2SetDebugLogging(loggingOn = {on}, nCategories = {})",
            categories.len()
        ));
        Ok(status)
    }

    /// `fmi2SetupExperiment`. The tolerance is not used (the discretisation is exact); the stop
    /// time is the master's to respect.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Res {
        self.check(Func::SetupExperiment)?;
        self.trace(format_args!(
            "fmi2SetupExperiment(tolerance = {}, startTime = {start}, stopTime = {})",
            Opt(tolerance),
            Opt(stop)
        ));
        if !start.is_finite() {
            return Err(fail!(
                self,
                "fmi2SetupExperiment: startTime = {start} is not finite"
            ));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(fail!(
                    self,
                    "fmi2SetupExperiment: stopTime = {stop} is before startTime = {start}"
                ));
            }
        }
        self.start_time = start;
        self.time = start;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Res {
        self.check(Func::EnterInitializationMode)?;
        self.trace(format_args!("fmi2EnterInitializationMode()"));
        self.state = MachineState::InitializationMode;
        self.time = self.start_time;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Res {
        self.check(Func::Terminate)?;
        self.trace(format_args!("fmi2Terminate()"));
        self.state = MachineState::Terminated;
        Ok(fmi2Status::fmi2OK)
    }

    /// Checks an order of `fmi2GetRealOutputDerivatives` (1 …
    /// [`MAX_OUTPUT_DERIVATIVE_ORDER`]); `name` is the variable's, for the message.
    pub fn check_output_derivative_order(&mut self, order: i32, name: &str) -> Result<(), Failure> {
        if (1..=MAX_OUTPUT_DERIVATIVE_ORDER as i32).contains(&order) {
            return Ok(());
        }
        Err(fail!(
            self,
            "fmi2GetRealOutputDerivatives: order {order} for {name}: the orders 1 to \
             {MAX_OUTPUT_DERIVATIVE_ORDER} are provided (maxOutputDerivativeOrder = \
             {MAX_OUTPUT_DERIVATIVE_ORDER})"
        ))
    }

    /// `fmi2CancelStep`: there is never a step to cancel (fmi2DoStep is synchronous), so
    /// there is nothing to undo either: fmi2Discard with a warning, the instance stays in its
    /// state and usable (a master that cancels after every step, or by mistake, can go on).
    pub fn cancel_step(&mut self) -> Res {
        if self.state == MachineState::Fatal {
            return Err(Failure);
        }
        let st = self.state.name();
        self.log.log(
            fmi2Status::fmi2Warning,
            Category::Warning,
            format_args!(
                "fmi2CancelStep in state {st}: no step is in progress (fmi2DoStep computes \
                 synchronously, canRunAsynchronuously = false); nothing was cancelled, the \
                 instance is unchanged"
            ),
        );
        Ok(fmi2Status::fmi2Discard)
    }

    fn status_not_available(&mut self, f: Func, what: &str) -> Res {
        self.log.log(
            fmi2Status::fmi2Warning,
            Category::Warning,
            format_args!(
                "{}: {what} is not available (no asynchronous steps)",
                f.name()
            ),
        );
        Ok(fmi2Status::fmi2Discard)
    }

    /// `fmi2GetStatus`.
    pub fn get_status(&mut self, kind: fmi2StatusKind) -> Res {
        self.check(Func::GetStatus)?;
        self.status_not_available(Func::GetStatus, status_kind_name(kind))
    }

    /// `fmi2GetRealStatus`: fmi2LastSuccessfulTime is the time reached.
    pub fn get_real_status(&mut self, kind: fmi2StatusKind, value: &mut f64) -> Res {
        self.check(Func::GetRealStatus)?;
        if kind == fmi2StatusKind::fmi2LastSuccessfulTime {
            *value = self.time;
            Ok(fmi2Status::fmi2OK)
        } else {
            self.status_not_available(Func::GetRealStatus, status_kind_name(kind))
        }
    }

    /// `fmi2GetIntegerStatus`: no Integer status is defined.
    pub fn get_integer_status(&mut self, kind: fmi2StatusKind) -> Res {
        self.check(Func::GetIntegerStatus)?;
        self.status_not_available(Func::GetIntegerStatus, status_kind_name(kind))
    }

    /// `fmi2GetBooleanStatus`: fmi2Terminated is false (the FMU never asks to stop).
    pub fn get_boolean_status(&mut self, kind: fmi2StatusKind, value: &mut fmi2Boolean) -> Res {
        self.check(Func::GetBooleanStatus)?;
        if kind == fmi2StatusKind::fmi2Terminated {
            *value = fmi2False;
            Ok(fmi2Status::fmi2OK)
        } else {
            self.status_not_available(Func::GetBooleanStatus, status_kind_name(kind))
        }
    }

    /// `fmi2GetStringStatus`: there is no pending step to describe.
    pub fn get_string_status(&mut self, kind: fmi2StatusKind) -> Res {
        self.check(Func::GetStringStatus)?;
        self.status_not_available(Func::GetStringStatus, status_kind_name(kind))
    }

    /// Checks the state for the FMU-state functions (and traces the call).
    pub fn check_state_call(&mut self, f: Func) -> Result<(), Failure> {
        self.check(f)?;
        self.trace(format_args!("{}()", f.name()));
        Ok(())
    }

    /// Reports a refused FMU-state blob or pointer (logs, enters Error).
    pub fn refuse(&mut self, f: Func, why: &str) -> Failure {
        fail!(self, "{}: {why}", f.name())
    }

    /// `fmi2SetFMUstate` with a state of another model (`own`: this instance's model).
    pub fn foreign_state(&mut self, other: &StateData, own: &str) -> Res {
        self.check(Func::SetFMUstate)?;
        Err(self.refuse(
            Func::SetFMUstate,
            &format!(
                "the FMU state belongs to {}, not to {own}",
                other.model_identifier()
            ),
        ))
    }

    /// A call that needs the built model, in an instance that has none (its initialisation
    /// failed, or it is not initialised yet).
    pub fn no_model(&mut self, f: Func) -> Failure {
        let st = self.state.name();
        fail!(
            self,
            "{}: the instance has no model in state {st} (its initialisation failed or has not \
             happened)",
            f.name()
        )
    }
}

/// Formats an optional number as the number or "undefined".
struct Opt(Option<f64>);

impl fmt::Display for Opt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(v) => write!(f, "{v}"),
            None => f.write_str("undefined"),
        }
    }
}

fn status_kind_name(kind: fmi2StatusKind) -> &'static str {
    match kind {
        fmi2StatusKind::fmi2DoStepStatus => "fmi2DoStepStatus",
        fmi2StatusKind::fmi2PendingStatus => "fmi2PendingStatus",
        fmi2StatusKind::fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        fmi2StatusKind::fmi2Terminated => "fmi2Terminated",
        _ => "this status kind",
    }
}

/// What a model implements: every FMI function whose meaning depends on the model. The
/// C functions ([`super::functions`]) call these, or [`Core`]'s methods for the rest, on the
/// instance behind the component ([`super::component::Model::slave`]).
///
/// Each method checks the call sequence first (`self.core_mut().check(Func::…)`), then does
/// its work, failing with `fail!` ([`Core::fail`]) and a message naming what was wrong. The
/// Model-Exchange face is the supertrait [`ContinuousTime`].
pub trait Slave: ContinuousTime {
    /// The shared part of the instance.
    fn core(&self) -> &Core;
    /// The shared part of the instance, mutably.
    fn core_mut(&mut self) -> &mut Core;
    /// `fmi2ExitInitializationMode`: validate the parameters, build the model, set the
    /// initial state and outputs, enter StepComplete.
    fn exit_initialization_mode(&mut self) -> Res;
    /// `fmi2Reset`: back to Instantiated with the default parameters (logging switches kept).
    fn reset(&mut self) -> Res;
    /// `fmi2GetReal`.
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res;
    /// `fmi2SetReal`.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res;
    /// `fmi2GetInteger`.
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res;
    /// `fmi2SetInteger`.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res;
    /// `fmi2GetBoolean`.
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [fmi2Boolean]) -> Res;
    /// `fmi2SetBoolean`.
    fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> Res;
    /// `fmi2GetString`: pointers to strings the instance owns.
    fn get_string(&mut self, vrs: &[u32], values: &mut [fmi2String]) -> Res;
    /// `fmi2SetString` (`None` = a NULL pointer was passed).
    fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Res;
    /// `fmi2SetRealInputDerivatives`.
    fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res;
    /// `fmi2GetRealOutputDerivatives`: the `orders[i]`-th time derivative of output `vrs[i]`
    /// at the current communication point.
    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res;
    /// `fmi2DoStep` from `t` over `h`.
    fn do_step(&mut self, t: f64, h: f64) -> Res;
    /// `fmi2GetDirectionalDerivative`.
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res;
    /// A fresh, empty FMU state of this model (to be filled by [`Slave::fill_state`]).
    fn empty_state(&self) -> StateData;
    /// `fmi2GetFMUstate`: writes everything that determines the future into `s` (reusing its
    /// memory when it holds a state of this model).
    fn fill_state(&mut self, s: &mut StateData) -> Res;
    /// `fmi2SetFMUstate`.
    fn restore(&mut self, s: &StateData) -> Res;
    /// `fmi2DeSerializeFMUstate`: parses bytes of `fmi2SerializeFMUstate` (the message says why
    /// a blob is refused).
    fn deserialize_state(&self, bytes: &[u8]) -> Result<StateData, String>;
}

/// A model's continuous-time face, for Model Exchange: its states, derivatives, nominals and
/// event indicators, and what changes at an event ([`super::model_exchange`] checks the call
/// sequence and the vectors' lengths and values before calling these). Each model implements
/// it in its `continuous` module, beside the Co-Simulation step of its `instance` module.
pub trait ContinuousTime {
    /// The model's `modelIdentifier` (for messages).
    fn model_identifier(&self) -> &'static str;
    /// Number of continuous states: the `<Derivatives>` of modelDescription.xml, the same for
    /// every parameter value (states a variant lacks stay 0).
    fn n_states(&self) -> usize;
    /// Number of event indicators (`numberOfEventIndicators`).
    fn n_event_indicators(&self) -> usize;
    /// The time was set (`fmi2SetTime`): what depends on it is to be recomputed.
    fn time_changed(&mut self);
    /// `fmi2GetContinuousStates` (`x` has [`ContinuousTime::n_states`] entries).
    fn states(&mut self, x: &mut [f64]) -> Res;
    /// `fmi2SetContinuousStates` (finite values, [`ContinuousTime::n_states`] of them).
    fn set_states(&mut self, x: &[f64]) -> Res;
    /// `fmi2GetDerivatives`: ẋ at the current time, states and inputs.
    fn derivatives(&mut self, dx: &mut [f64]) -> Res;
    /// `fmi2GetNominalsOfContinuousStates`: the states' typical magnitudes in their units.
    fn nominals(&self, x: &mut [f64]);
    /// `fmi2GetEventIndicators` ([`ContinuousTime::n_event_indicators`] entries).
    fn event_indicators(&mut self, z: &mut [f64]) -> Res;
    /// `fmi2NewDiscreteStates` (and the first event iteration after initialisation): updates
    /// the discrete variables from the current time, states and inputs.
    fn update_discrete_states(&mut self) -> Res;
}
