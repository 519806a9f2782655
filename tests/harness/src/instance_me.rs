//! The Model-Exchange calls of an [`Instance`] (`fmi2SetTime`, `fmi2SetContinuousStates`,
//! `fmi2GetDerivatives`, …), same conventions as the other wrappers (module docs of
//! [`crate::instance`]): a call the harness refuses (an instance not created for Model
//! Exchange, a binary without the model-exchange functions) does not reach the FMU, returns
//! `Status::Error` and leaves a record with category `fmi-harness` in the log.

use super::{Instance, Interface, Status};
use crate::ffi::{Fmi2Boolean, Fmi2EventInfo, Fmi2MeFunctions, FMI2_FALSE, FMI2_TRUE};
use crate::HarnessError;

/// What `fmi2NewDiscreteStates` reported (`fmi2EventInfo` with Rust booleans).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    /// Call `fmi2NewDiscreteStates` again (event iteration).
    pub new_discrete_states_needed: bool,
    /// The FMU asks to end the simulation.
    pub terminate_simulation: bool,
    /// The nominals of the continuous states changed.
    pub nominals_of_continuous_states_changed: bool,
    /// The continuous states were re-initialised (read them again).
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if the FMU has one.
    pub next_event_time: Option<f64>,
}

impl From<Fmi2EventInfo> for EventInfo {
    fn from(e: Fmi2EventInfo) -> Self {
        let b = |v: Fmi2Boolean| v != FMI2_FALSE;
        EventInfo {
            new_discrete_states_needed: b(e.new_discrete_states_needed),
            terminate_simulation: b(e.terminate_simulation),
            nominals_of_continuous_states_changed: b(e.nominals_of_continuous_states_changed),
            values_of_continuous_states_changed: b(e.values_of_continuous_states_changed),
            next_event_time: b(e.next_event_time_defined).then_some(e.next_event_time),
        }
    }
}

impl Instance {
    /// The model-exchange function table, or the reason the call is refused.
    fn me_functions(&self, function: &str) -> Result<&Fmi2MeFunctions, Status> {
        if self.base.interface != Interface::ModelExchange {
            return Err(self.base.reject(
                function,
                "the instance was instantiated for Co-Simulation".into(),
            ));
        }
        self.f().model_exchange.as_ref().ok_or_else(|| {
            self.base.reject(
                function,
                "the binary does not export the model-exchange functions".into(),
            )
        })
    }

    /// `fmi2SetTime`.
    pub fn set_time(&self, time: f64) -> Status {
        const F: &str = "fmi2SetTime";
        let f = match self.me_functions(F) {
            Ok(f) => f.set_time,
            Err(s) => return s,
        };
        // SAFETY: scalar argument only; `c()` is a live instance of this FMU, and `f` comes
        // from its function table.
        let raw = unsafe { f(self.c(), time) };
        self.base.status(F, raw)
    }

    /// `fmi2SetContinuousStates` (`x.len()` is passed as `nx`).
    pub fn set_continuous_states(&self, x: &[f64]) -> Status {
        const F: &str = "fmi2SetContinuousStates";
        let f = match self.me_functions(F) {
            Ok(f) => f.set_continuous_states,
            Err(s) => return s,
        };
        // SAFETY: `x` has `x.len()` readable elements, the count passed; `c()` is a live
        // instance of this FMU.
        let raw = unsafe { f(self.c(), x.as_ptr(), x.len()) };
        self.base.status(F, raw)
    }

    /// One of the `(fmi2Component, fmi2Real[], size_t)` getters into `out`.
    fn get_vector(
        &self,
        function: &'static str,
        pick: fn(&Fmi2MeFunctions) -> crate::ffi::Fmi2GetRealVector,
        out: &mut [f64],
    ) -> Status {
        let f = match self.me_functions(function) {
            Ok(f) => pick(f),
            Err(s) => return s,
        };
        // SAFETY: `out` has `out.len()` writable elements, the count passed; `c()` is a live
        // instance of this FMU and `f` one of its model-exchange getters.
        let raw = unsafe { f(self.c(), out.as_mut_ptr(), out.len()) };
        self.base.status(function, raw)
    }

    /// `fmi2GetContinuousStates` into a caller-provided buffer.
    pub fn get_continuous_states_into(&self, x: &mut [f64]) -> Status {
        self.get_vector("fmi2GetContinuousStates", |f| f.get_continuous_states, x)
    }

    /// `fmi2GetContinuousStates` ([`Instance::state_count`] values).
    pub fn get_continuous_states(&self) -> Result<Vec<f64>, HarnessError> {
        let mut x = vec![0.0; self.state_count()];
        let s = self.get_continuous_states_into(&mut x);
        self.base.check("fmi2GetContinuousStates", s).map(|_| x)
    }

    /// `fmi2GetDerivatives` into a caller-provided buffer (no allocation).
    pub fn get_derivatives_into(&self, dx: &mut [f64]) -> Status {
        self.get_vector("fmi2GetDerivatives", |f| f.get_derivatives, dx)
    }

    /// `fmi2GetDerivatives` ([`Instance::state_count`] values).
    pub fn get_derivatives(&self) -> Result<Vec<f64>, HarnessError> {
        let mut dx = vec![0.0; self.state_count()];
        let s = self.get_derivatives_into(&mut dx);
        self.base.check("fmi2GetDerivatives", s).map(|_| dx)
    }

    /// `fmi2GetNominalsOfContinuousStates` ([`Instance::state_count`] values).
    pub fn get_nominals_of_continuous_states(&self) -> Result<Vec<f64>, HarnessError> {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        let mut x = vec![0.0; self.state_count()];
        let s = self.get_vector(F, |f| f.get_nominals_of_continuous_states, &mut x);
        self.base.check(F, s).map(|_| x)
    }

    /// `fmi2GetEventIndicators` into a caller-provided buffer (no allocation).
    pub fn get_event_indicators_into(&self, z: &mut [f64]) -> Status {
        self.get_vector("fmi2GetEventIndicators", |f| f.get_event_indicators, z)
    }

    /// `fmi2GetEventIndicators` ([`Instance::event_indicator_count`] values).
    pub fn get_event_indicators(&self) -> Result<Vec<f64>, HarnessError> {
        let mut z = vec![0.0; self.event_indicator_count()];
        let s = self.get_event_indicators_into(&mut z);
        self.base.check("fmi2GetEventIndicators", s).map(|_| z)
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&self) -> Status {
        const F: &str = "fmi2EnterEventMode";
        match self.me_functions(F) {
            Ok(f) => self.call0(F, f.enter_event_mode),
            Err(s) => s,
        }
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&self) -> Status {
        const F: &str = "fmi2EnterContinuousTimeMode";
        match self.me_functions(F) {
            Ok(f) => self.call0(F, f.enter_continuous_time_mode),
            Err(s) => s,
        }
    }

    /// `fmi2NewDiscreteStates`: one step of the event iteration.
    pub fn new_discrete_states(&self) -> Result<EventInfo, HarnessError> {
        const F: &str = "fmi2NewDiscreteStates";
        let f = match self.me_functions(F) {
            Ok(f) => f.new_discrete_states,
            Err(s) => return Err(self.fmi_error(F, s)),
        };
        let mut info = Fmi2EventInfo::default();
        // SAFETY: `info` is a valid, writable fmi2EventInfo (repr(C), the layout of
        // fmi2FunctionTypes.h); `c()` is a live instance of this FMU.
        let raw = unsafe { f(self.c(), &mut info) };
        let s = self.base.status(F, raw);
        self.base.check(F, s).map(|_| info.into())
    }

    /// `fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint)`: returns
    /// `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(
        &self,
        no_set_fmu_state_prior: bool,
    ) -> Result<(bool, bool), HarnessError> {
        const F: &str = "fmi2CompletedIntegratorStep";
        let f = match self.me_functions(F) {
            Ok(f) => f.completed_integrator_step,
            Err(s) => return Err(self.fmi_error(F, s)),
        };
        let (mut enter, mut terminate) = (FMI2_FALSE, FMI2_FALSE);
        let flag = if no_set_fmu_state_prior {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        // SAFETY: both out-pointers are valid, writable fmi2Booleans; `c()` is a live
        // instance of this FMU.
        let raw = unsafe { f(self.c(), flag, &mut enter, &mut terminate) };
        let s = self.base.status(F, raw);
        self.base
            .check(F, s)
            .map(|_| (enter != FMI2_FALSE, terminate != FMI2_FALSE))
    }
}
