//! What every instance has, whatever its model and whichever FMI edition drives it: the
//! [`Core`] (interface, logger, mode, time) with the operations no model changes. The words it
//! speaks in — [`Mode`], [`Status`], [`Failure`], [`Call`] — are defined in [`super::kinds`] and
//! re-exported here.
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

pub(crate) use super::kinds::fail;
pub use super::kinds::{
    Call, Failure, Interface, Mode, Res, Status, MAX_OUTPUT_DERIVATIVE_ORDER, TIME_TOLERANCE,
};
#[cfg(test)]
use super::log::LogRecord;
use super::log::{Category, LogSink, LogTarget, ALL_CATEGORIES, DEFAULT_CATEGORIES};
use std::ffi::CString;
use std::fmt;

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
    /// Whether the input derivatives keep their values from step to step (FMI 3.0, where
    /// they are input variables, `der(…)`, which keep what the importer set) instead of
    /// acting over the next step only (FMI 2.0's `SetRealInputDerivatives`).
    pub(crate) hold_input_derivatives: bool,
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
            hold_input_derivatives: false,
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
    /// rather than from the last step's outputs at its end (Co-Simulation, where only an
    /// input set at the communication point moves them: each model's `feed_through`).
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

    /// The first part of restoring a snapshot taken in mode `m`, the same for every model:
    /// traces the call, checks that the mode belongs to this instance's interface, and says
    /// whether the snapshot carries a model state (it does after initialisation, and in Error
    /// when `has_state`: a state taken in Error restores into Error); Fatal is refused.
    pub fn snapshot_has_model(&mut self, m: Mode, has_state: bool) -> Result<bool, Failure> {
        self.trace(format_args!("@SetFMUstate()"));
        self.check_snapshot_machine(m)?;
        match m {
            Mode::Instantiated | Mode::InitializationMode => Ok(false),
            Mode::StepMode | Mode::EventMode | Mode::ContinuousTimeMode | Mode::Terminated => {
                Ok(true)
            }
            Mode::Error => Ok(has_state),
            Mode::Fatal => Err(fail!(self, "@SetFMUstate: the FMU state is not restorable")),
        }
    }

    /// Traces that a restored snapshot brings other parameters (`diff`: the first one that
    /// differs).
    pub fn trace_adopted_parameters(&mut self, diff: &str) {
        self.trace(format_args!(
            "@SetFMUstate: adopting the FMU state's parameters (first difference: {diff} \
             in the state vs this instance)"
        ));
    }

    /// The last part of restoring a snapshot: its mode and times become the instance's.
    pub fn adopt(&mut self, m: Mode, start_time: f64, time: f64) {
        self.state = m;
        self.start_time = start_time;
        self.time = time;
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

    /// Checks a step's arguments, the same for every model (and traces the call): a positive,
    /// finite step size, from the instance's time (within [`TIME_TOLERANCE`]), ending no later
    /// than the experiment's stopTime if one was defined (both editions say a step past it is
    /// an error). One test on the hot path; the messages only when it fails.
    #[inline(always)]
    pub fn check_step(&mut self, t: f64, h: f64) -> Result<(), Failure> {
        self.trace(format_args!(
            "@DoStep(currentCommunicationPoint = {t}, communicationStepSize = {h})"
        ));
        let off = (t - self.time).abs();
        let within_stop = match self.stop_time {
            None => true,
            Some(stop) => t + h <= stop + TIME_TOLERANCE * stop.abs().max(1.0),
        };
        if h.is_finite()
            && h > 0.0
            && t.is_finite()
            && off <= TIME_TOLERANCE * t.abs().max(1.0)
            && within_stop
        {
            return Ok(());
        }
        Err(self.refuse_step(t, h))
    }

    /// The failure of [`Core::check_step`], with the message of the first argument that is
    /// wrong.
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, t: f64, h: f64) -> Failure {
        if !(h.is_finite() && h > 0.0) {
            return fail!(
                self,
                "@DoStep: communicationStepSize = {h} must be positive and finite"
            );
        }
        let now = self.time;
        // A NaN on either side fails the check too.
        let off = (t - now).abs();
        if !t.is_finite() || off.is_nan() || off > TIME_TOLERANCE * t.abs().max(1.0) {
            return fail!(
                self,
                "@DoStep: currentCommunicationPoint = {t} is not the FMU's time {now} \
                 (steps must continue from the last communication point)"
            );
        }
        let stop = self.stop_time.unwrap_or(f64::NAN);
        fail!(
            self,
            "@DoStep: the step from {t} s over {h} s ends after the experiment's stopTime = \
             {stop} s (@SetupExperiment); nothing was computed"
        )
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
             {MAX_OUTPUT_DERIVATIVE_ORDER} are provided (maxOutputDerivativeOrder declares 1)"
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

    /// A value reference that names no variable of the type `ty` (logs, enters Error).
    pub fn no_variable(&mut self, c: Call, ty: &str, vr: u32) -> Failure {
        fail!(
            self,
            "{}: no {ty} variable has value reference {vr}",
            c.name()
        )
    }

    /// A get or set of a type the model has no variable of: nothing to do for no value
    /// reference, refused for the first one otherwise.
    pub fn no_variables_of_type(&mut self, c: Call, ty: &str, vrs: &[u32]) -> Res {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => Err(self.no_variable(c, ty, vr)),
        }
    }

    /// Restoring a state of another model (`other`, `own`: the two models' identifiers).
    pub fn foreign_state(&mut self, other: &str, own: &str) -> Res {
        Err(self.refuse(
            Call::SetFMUstate,
            &format!("the FMU state belongs to {other}, not to {own}"),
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
