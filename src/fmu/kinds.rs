//! The words of the model layer: the [`Mode`] an instance is in, the [`Status`] and
//! [`Failure`] of a call, the [`Interface`] it was made for, and the [`Call`]s a message can
//! name. Every other file of the model layer (and each edition) speaks them; this one imports
//! nothing.

/// Relative tolerance of a step's check currentCommunicationPoint = the FMU's time.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// The orders of output derivatives both models provide: the exact first and second time
/// derivatives of the continuous Real outputs (`GetRealOutputDerivatives` answers orders 1
/// and 2).
pub const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

/// `maxOutputDerivativeOrder` as both models declare it: 1, although they answer order 2 too.
/// Masters that send only the highest declared order (OMSimulator does) would pass ü without
/// u̇, no better than held inputs: the vehicle on the bridge at 0.1 ms gives a 19 % error in
/// its worst figure with order 2 declared, 0.64 % with order 1; a master that sends every
/// order gains less from the second (0.37 % against 0.64 %; `tests/integration/ssp_tools.rs`).
/// Input derivatives of order 2 are still used when a master sends them.
pub const DECLARED_OUTPUT_DERIVATIVE_ORDER: u32 = 1;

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
/// (`fmi2GetReal`, `fmi3GetFloat64`: `LogTarget::name_call` of [`super::log`]).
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
