//! What every instance has, whatever its model and whichever FMI edition drives it: the
//! [`Core`] (interface, logger, mode, time) with the operations no model changes, the
//! [`Mode`] an instance is in, the [`Status`] and [`Failure`] of a call, and the [`Call`]s a
//! message can name.
//!
//! Which call is allowed in which mode is not decided here: each FMI edition writes its own
//! state table from its own standard (`crate::fmi2::state_table`, `crate::fmi3::state_table`)
//! and checks a call before any method of the model layer runs. The model layer keeps only
//! what the modes mean for the model (parameters fixed once running, the initial state computed
//! on demand in Initialization Mode, outputs as functions of the current state in Model
//! Exchange).
//!
//! Safe Rust only. A model's methods fail with `fail!`, which logs the message with status
//! Error and puts the instance into [`Mode::Error`].

#[cfg(test)]
use super::log::LogRecord;
use super::log::{Category, LogSink, LogTarget, ALL_CATEGORIES, DEFAULT_CATEGORIES};
use super::registry::StateData;
use std::ffi::CString;
use std::fmt;

/// Relative tolerance of a step's check currentCommunicationPoint = the FMU's time.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// `maxOutputDerivativeOrder` of both models: the exact first and second time derivatives of
/// the continuous Real outputs are provided.
pub const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

/// The status of a call that returns, as both FMI editions number it (fmi2Status and
/// fmi3Status have these values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Done, with something the importer should know (logged).
    Warning = 1,
    /// Not done, the instance is unchanged and usable: retry differently.
    Discard = 2,
    /// Failed; the instance is in [`Mode::Error`].
    Error = 3,
    /// Failed beyond recovery; the instance is in [`Mode::Fatal`].
    Fatal = 4,
}

/// A failed call. The message has been logged and the mode set to Error (or left at Fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failure;

/// What an instance method returns: the status of a call that did not fail ([`Status::Ok`],
/// [`Status::Warning`] or [`Status::Discard`]), or a [`Failure`].
pub type Res = Result<Status, Failure>;

/// Fails the current call: logs the message with status Error and enters Error (Fatal stays
/// Fatal). `$core` is the instance's [`Core`]. Evaluates to a [`Failure`].
macro_rules! fail {
    ($core:expr, $($arg:tt)*) => {
        $core.fail(format_args!($($arg)*))
    };
}
pub(crate) use fail;

/// The interface an instance was created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Co-Simulation: the FMU steps itself (exactly).
    CoSimulation,
    /// Model Exchange: the importer integrates the states.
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

/// The modes an instance goes through. Both editions have each of them under a name of their
/// own (FMI 2.0's Co-Simulation calls [`Mode::StepMode`] "stepComplete"); an edition's state
/// table says which calls each allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// After instantiation or reset: parameters and inputs may be set.
    Instantiated,
    /// Between entering and exiting initialisation.
    InitializationMode,
    /// Co-Simulation: after initialisation and after each successful step.
    StepMode,
    /// Model Exchange: after initialisation and on entering an event (event iteration).
    EventMode,
    /// Model Exchange: between entering continuous-time mode and the next event (the importer
    /// integrates).
    ContinuousTimeMode,
    /// After termination.
    Terminated,
    /// After a call failed: the edition says what may still be called (getters, FMU states,
    /// reset, free).
    Error,
    /// After an internal failure during recovery: only freeing the instance.
    Fatal,
}

impl Mode {
    /// Every mode, for the editions' tables and their tests.
    pub const ALL: [Mode; 8] = [
        Mode::Instantiated,
        Mode::InitializationMode,
        Mode::StepMode,
        Mode::EventMode,
        Mode::ContinuousTimeMode,
        Mode::Terminated,
        Mode::Error,
        Mode::Fatal,
    ];

    /// One bit per mode, for the editions' masks.
    pub const fn bit(self) -> u16 {
        match self {
            Mode::Instantiated => 1,
            Mode::InitializationMode => 2,
            Mode::StepMode => 4,
            Mode::Terminated => 8,
            Mode::Error => 16,
            Mode::Fatal => 32,
            Mode::EventMode => 64,
            Mode::ContinuousTimeMode => 128,
        }
    }

    /// True after initialisation, before termination (parameters are fixed, the model built):
    /// StepMode, EventMode, ContinuousTimeMode.
    pub fn is_running(self) -> bool {
        matches!(
            self,
            Mode::StepMode | Mode::EventMode | Mode::ContinuousTimeMode
        )
    }

    /// True in the modes after initialisation in which a model's state vector is kept (the
    /// running ones, Terminated and Error).
    pub fn has_model_state(self) -> bool {
        self.is_running() || matches!(self, Mode::Terminated | Mode::Error)
    }

    /// Code in a serialized FMU state.
    pub(crate) fn code(self) -> u32 {
        match self {
            Mode::Instantiated => 1,
            Mode::InitializationMode => 2,
            Mode::StepMode => 3,
            Mode::Terminated => 4,
            Mode::Error => 5,
            Mode::Fatal => 6,
            Mode::EventMode => 7,
            Mode::ContinuousTimeMode => 8,
        }
    }

    /// Inverse of [`Mode::code`] for the modes a snapshot can hold (every mode but Fatal: a
    /// state taken in Error restores into Error, for debugging).
    pub(crate) fn from_snapshot_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Mode::Instantiated),
            2 => Some(Mode::InitializationMode),
            3 => Some(Mode::StepMode),
            4 => Some(Mode::Terminated),
            5 => Some(Mode::Error),
            7 => Some(Mode::EventMode),
            8 => Some(Mode::ContinuousTimeMode),
            _ => None,
        }
    }
}

/// The operations of the model layer that a message can name. [`Call::name`] is a token
/// (`@GetReal`) that the logger turns into the importer's edition's name of the function
/// (`fmi2GetReal`, `fmi3GetFloat64`: [`LogTarget::name_call`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Call {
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

impl Call {
    /// The token a message names the call by (`@` and the FMI 2.0 name without its prefix).
    pub fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "@SetDebugLogging",
            Call::SetupExperiment => "@SetupExperiment",
            Call::EnterInitializationMode => "@EnterInitializationMode",
            Call::ExitInitializationMode => "@ExitInitializationMode",
            Call::Terminate => "@Terminate",
            Call::Reset => "@Reset",
            Call::GetReal => "@GetReal",
            Call::GetInteger => "@GetInteger",
            Call::GetBoolean => "@GetBoolean",
            Call::GetString => "@GetString",
            Call::SetReal => "@SetReal",
            Call::SetInteger => "@SetInteger",
            Call::SetBoolean => "@SetBoolean",
            Call::SetString => "@SetString",
            Call::GetFMUstate => "@GetFMUstate",
            Call::SetFMUstate => "@SetFMUstate",
            Call::FreeFMUstate => "@FreeFMUstate",
            Call::SerializedFMUstateSize => "@SerializedFMUstateSize",
            Call::SerializeFMUstate => "@SerializeFMUstate",
            Call::DeSerializeFMUstate => "@DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "@GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "@SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "@GetRealOutputDerivatives",
            Call::DoStep => "@DoStep",
            Call::SetTime => "@SetTime",
            Call::SetContinuousStates => "@SetContinuousStates",
            Call::GetContinuousStates => "@GetContinuousStates",
            Call::GetDerivatives => "@GetDerivatives",
            Call::GetNominalsOfContinuousStates => "@GetNominalsOfContinuousStates",
            Call::GetEventIndicators => "@GetEventIndicators",
            Call::EnterEventMode => "@EnterEventMode",
            Call::NewDiscreteStates => "@NewDiscreteStates",
            Call::EnterContinuousTimeMode => "@EnterContinuousTimeMode",
            Call::CompletedIntegratorStep => "@CompletedIntegratorStep",
        }
    }
}

/// What every instance has, whatever its model: the logger, the mode and the time; and the
/// operations that do not depend on the model.
pub struct Core {
    /// The interface the instance was created for.
    pub(crate) interface: Interface,
    /// The logger.
    pub(crate) log: LogSink,
    /// The mode.
    pub(crate) state: Mode,
    /// `startTime` of the experiment, s.
    pub(crate) start_time: f64,
    /// `stopTime` of the experiment, if the importer defined one, s.
    pub(crate) stop_time: Option<f64>,
    /// The current communication point, s.
    pub(crate) time: f64,
}

impl Core {
    /// A core in mode Instantiated at t = 0, logging to `target`.
    pub fn new(
        interface: Interface,
        name: CString,
        target: Box<dyn LogTarget>,
        logging_on: bool,
    ) -> Self {
        Core {
            interface,
            log: LogSink::new(name, target, logging_on),
            state: Mode::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
        }
    }

    /// Logs `args` with status Error, enters Error (Fatal stays Fatal).
    pub fn fail(&mut self, args: fmt::Arguments<'_>) -> Failure {
        self.log.log(Status::Error, Category::Error, args);
        if self.state != Mode::Fatal {
            self.state = Mode::Error;
        }
        Failure
    }

    /// The current mode.
    pub fn state(&self) -> Mode {
        self.state
    }

    /// Sets the mode (the editions' transitions that no model changes).
    pub fn set_state(&mut self, mode: Mode) {
        self.state = mode;
    }

    /// `stopTime` of the experiment, if one was defined, s.
    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }

    /// The instance's time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the instance's time (Model Exchange's SetTime, after the edition's checks).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// The interface the instance was created for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The mode that exiting initialisation enters: StepMode (Co-Simulation) or EventMode
    /// (Model Exchange).
    pub fn initialized_state(&self) -> Mode {
        match self.interface {
            Interface::CoSimulation => Mode::StepMode,
            Interface::ModelExchange => Mode::EventMode,
        }
    }

    /// True if a call of this model in the current mode reads or computes the outputs as
    /// functions of the current time, state and inputs (Model Exchange after initialisation),
    /// rather than the left limits of the last step (Co-Simulation).
    pub fn continuous_outputs(&self) -> bool {
        self.interface == Interface::ModelExchange && self.state.has_model_state()
    }

    /// Checks that a snapshot's mode belongs to this instance's interface (a Co-Simulation
    /// state cannot be restored into a Model-Exchange instance, and vice versa).
    pub fn check_snapshot_machine(&mut self, m: Mode) -> Result<(), Failure> {
        let other = matches!(
            (self.interface, m),
            (Interface::ModelExchange, Mode::StepMode)
                | (
                    Interface::CoSimulation,
                    Mode::EventMode | Mode::ContinuousTimeMode
                )
        );
        if other {
            let iface = self.interface.name();
            return Err(fail!(
                self,
                "@SetFMUstate: the FMU state was taken in state {} of the other interface; this instance is {iface}",
                self.mode_name(m)
            ));
        }
        Ok(())
    }

    /// The importer's edition's name of a mode (for messages).
    pub fn mode_name(&self, m: Mode) -> &'static str {
        self.log.mode_name(m)
    }

    /// The status to return for a failed call.
    pub fn failure_status(&self) -> Status {
        if self.state == Mode::Fatal {
            Status::Fatal
        } else {
            Status::Error
        }
    }

    /// Messages logged so far (tests).
    #[cfg(test)]
    pub fn log_records(&self) -> &[LogRecord] {
        &self.log.records
    }

    /// Checks one input derivative for the input `name`: an order below 1 or a non-finite
    /// value fails; orders 1 and 2 are returned for the model to use; a higher order is logged
    /// as a warning, ignored (`None`) and turns `status` into Warning (OMSimulator sends the
    /// source FMU's maxOutputDerivativeOrder, whatever it is).
    pub(crate) fn input_derivative_order(
        &mut self,
        name: &str,
        order: i32,
        value: f64,
        status: &mut Status,
    ) -> Result<Option<usize>, Failure> {
        if order < 1 {
            return Err(fail!(
                self,
                "@SetRealInputDerivatives: order {order} for {name}: the order of a \
                 derivative is at least 1"
            ));
        }
        if !value.is_finite() {
            return Err(fail!(
                self,
                "@SetRealInputDerivatives: derivative of {name} = {value} is not a finite number"
            ));
        }
        if order > 2 {
            *status = Status::Warning;
            self.log(
                Status::Warning,
                Category::Warning,
                format_args!(
                    "@SetRealInputDerivatives: order {order} for {name} ignored: derivatives \
                     up to order 2 are used (the input is taken as a quadratic over the step)"
                ),
            );
            return Ok(None);
        }
        Ok(Some(order as usize))
    }

    /// Logs a message (status, category) through the importer's logger.
    pub fn log(&mut self, status: Status, cat: Category, args: fmt::Arguments<'_>) {
        self.log.log(status, cat, args);
    }

    /// After a panic inside a call: log, and enter Error (Fatal if it happened in a reset,
    /// `fatal`, the way out of Error). `func` is the edition's name of the call.
    pub fn on_panic(&mut self, func: &str, fatal: bool, message: &str) -> Status {
        let status = if fatal { Status::Fatal } else { Status::Error };
        self.state = if fatal { Mode::Fatal } else { Mode::Error };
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

    /// Logs a call trace (`logCalls`); one branch when the trace is off.
    #[inline(always)]
    pub(crate) fn trace(&mut self, args: fmt::Arguments<'_>) {
        self.log.log(Status::Ok, Category::Calls, args);
    }

    /// Switches logging (the edition has checked the call and read the category names).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&[u8]]) -> Res {
        let mut status = Status::Ok;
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
                    status = Status::Warning;
                    self.log.log(
                        Status::Warning,
                        Category::Warning,
                        format_args!(
                            "@SetDebugLogging: unknown log category '{}' ignored (known: \
                             logStatusWarning, logStatusError, logStatusFatal, logCalls, logAll)",
                            String::from_utf8_lossy(name)
                        ),
                    );
                }
            }
        }
        self.trace(format_args!(
            "@SetDebugLogging(loggingOn = {on}, nCategories = {})",
            categories.len()
        ));
        Ok(status)
    }

    /// The experiment's start and stop time. The tolerance is not used (the discretisation is
    /// exact).
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Res {
        self.trace(format_args!(
            "@SetupExperiment(tolerance = {}, startTime = {start}, stopTime = {})",
            Opt(tolerance),
            Opt(stop)
        ));
        if !start.is_finite() {
            return Err(fail!(
                self,
                "@SetupExperiment: startTime = {start} is not finite"
            ));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(fail!(
                    self,
                    "@SetupExperiment: stopTime = {stop} is before startTime = {start}"
                ));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Ok(Status::Ok)
    }

    /// Enters Initialization Mode at the start time.
    pub fn enter_initialization_mode(&mut self) -> Res {
        self.trace(format_args!("@EnterInitializationMode()"));
        self.state = Mode::InitializationMode;
        self.time = self.start_time;
        Ok(Status::Ok)
    }

    /// Terminates.
    pub fn terminate(&mut self) -> Res {
        self.trace(format_args!("@Terminate()"));
        self.state = Mode::Terminated;
        Ok(Status::Ok)
    }

    /// Checks an order of output derivatives (1 … [`MAX_OUTPUT_DERIVATIVE_ORDER`]); `name` is
    /// the variable's, for the message.
    pub fn check_output_derivative_order(&mut self, order: i32, name: &str) -> Result<(), Failure> {
        if (1..=MAX_OUTPUT_DERIVATIVE_ORDER as i32).contains(&order) {
            return Ok(());
        }
        Err(fail!(
            self,
            "@GetRealOutputDerivatives: order {order} for {name}: the orders 1 to \
             {MAX_OUTPUT_DERIVATIVE_ORDER} are provided (maxOutputDerivativeOrder = \
             {MAX_OUTPUT_DERIVATIVE_ORDER})"
        ))
    }

    /// Traces a call without arguments (the FMU-state calls).
    pub fn trace_call(&mut self, c: Call) {
        self.trace(format_args!("{}()", c.name()));
    }

    /// Reports a refused FMU-state blob or pointer (logs, enters Error).
    pub fn refuse(&mut self, c: Call, why: &str) -> Failure {
        fail!(self, "{}: {why}", c.name())
    }

    /// Restoring a state of another model (`own`: this instance's model).
    pub fn foreign_state(&mut self, other: &StateData, own: &str) -> Res {
        Err(self.refuse(
            Call::SetFMUstate,
            &format!(
                "the FMU state belongs to {}, not to {own}",
                other.model_identifier()
            ),
        ))
    }

    /// A call that needs the built model, in an instance that has none (its initialisation
    /// failed, or it is not initialised yet).
    pub fn no_model(&mut self, c: Call) -> Failure {
        let st = self.mode_name(self.state);
        fail!(
            self,
            "{}: the instance has no model in state {st} (its initialisation failed or has not \
             happened)",
            c.name()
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
