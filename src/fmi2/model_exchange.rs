//! The Model-Exchange functions that are the same for every model: the call sequence, the
//! modes (event mode, continuous-time mode), the argument checks (vector lengths, finite
//! numbers) and the event iteration; each then calls the model's continuous-time face, the
//! Model-Exchange methods of [`Slave`] (its states, derivatives, nominals, event indicators and
//! what changes at an event). [`super::functions`] is the C face of these.
//!
//! The models here are linear ODEs with smooth inputs: the FMU itself has no time events and
//! never asks for another event iteration; RailVehicle's event indicators are its wheel loads
//! (a zero crossing is a loss of contact, `contact_lost` changes at that event).

use super::machine::{fail, Func, MachineState, Res, Slave};
use super::types::*;

/// Checks that an importer's vector has the model's length (`what` names it).
fn check_len(inst: &mut dyn Slave, f: Func, what: &str, got: usize, want: usize) -> Res {
    if got == want {
        return Ok(fmi2Status::fmi2OK);
    }
    let id = inst.model_identifier();
    Err(fail!(
        inst.core_mut(),
        "{}: {what} has {got} entries, {id} has {want} (modelDescription.xml)",
        f.name()
    ))
}

/// `fmi2SetTime`: the time of the next evaluation (the model recomputes what depends on it).
pub fn set_time(inst: &mut dyn Slave, t: f64) -> Res {
    let core = inst.core_mut();
    core.check(Func::SetTime)?;
    core.trace(format_args!("fmi2SetTime(time = {t})"));
    if !t.is_finite() {
        return Err(fail!(
            core,
            "fmi2SetTime: time = {t} is not a finite number"
        ));
    }
    core.time = t;
    inst.time_changed();
    Ok(fmi2Status::fmi2OK)
}

/// `fmi2SetContinuousStates`: every entry must be a finite number.
pub fn set_continuous_states(inst: &mut dyn Slave, x: &[f64]) -> Res {
    let f = Func::SetContinuousStates;
    inst.core_mut().check(f)?;
    let n = inst.n_states();
    check_len(inst, f, "x", x.len(), n)?;
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(fail!(
            inst.core_mut(),
            "fmi2SetContinuousStates: x[{i}] = {v} is not a finite number (the integrator \
             diverged?); the states are unchanged"
        ));
    }
    inst.set_states(x)
}

/// `fmi2GetContinuousStates`.
pub fn get_continuous_states(inst: &mut dyn Slave, x: &mut [f64]) -> Res {
    let f = Func::GetContinuousStates;
    inst.core_mut().check(f)?;
    let n = inst.n_states();
    check_len(inst, f, "x", x.len(), n)?;
    inst.states(x)
}

/// `fmi2GetDerivatives`: ẋ at the current time, states and inputs; a non-finite result (states
/// or inputs near the largest double) fails instead of handing NaN to the integrator.
pub fn get_derivatives(inst: &mut dyn Slave, dx: &mut [f64]) -> Res {
    let f = Func::GetDerivatives;
    inst.core_mut().check(f)?;
    let n = inst.n_states();
    check_len(inst, f, "derivatives", dx.len(), n)?;
    let status = inst.derivatives(dx)?;
    // Without the early exit of `all`, the test of the 48 entries is a few vector compares
    // (the scalar loop was a sixth of the call for the 7-DOF model).
    if !dx.iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Err(fail!(
            inst.core_mut(),
            "fmi2GetDerivatives: the derivatives overflow (the states or inputs are too large)"
        ));
    }
    Ok(status)
}

/// `fmi2GetNominalsOfContinuousStates`.
pub fn get_nominals(inst: &mut dyn Slave, x: &mut [f64]) -> Res {
    let f = Func::GetNominalsOfContinuousStates;
    inst.core_mut().check(f)?;
    let n = inst.n_states();
    check_len(inst, f, "x_nominal", x.len(), n)?;
    inst.nominals(x);
    Ok(fmi2Status::fmi2OK)
}

/// `fmi2GetEventIndicators`.
pub fn get_event_indicators(inst: &mut dyn Slave, z: &mut [f64]) -> Res {
    let f = Func::GetEventIndicators;
    inst.core_mut().check(f)?;
    let n = inst.n_event_indicators();
    check_len(inst, f, "eventIndicators", z.len(), n)?;
    inst.event_indicators(z)
}

/// `fmi2EnterEventMode`.
pub fn enter_event_mode(inst: &mut dyn Slave) -> Res {
    let core = inst.core_mut();
    core.check(Func::EnterEventMode)?;
    core.trace(format_args!("fmi2EnterEventMode()"));
    core.state = MachineState::EventMode;
    Ok(fmi2Status::fmi2OK)
}

/// `fmi2NewDiscreteStates`: the model updates its discrete variables (fmi2Warning if it logged
/// a warning); one iteration always suffices, no time event is pending, the continuous states
/// and their nominals do not change at an event.
pub fn new_discrete_states(inst: &mut dyn Slave, info: &mut fmi2EventInfo) -> Res {
    let core = inst.core_mut();
    core.check(Func::NewDiscreteStates)?;
    core.trace(format_args!("fmi2NewDiscreteStates()"));
    let status = inst.update_discrete_states()?;
    *info = fmi2EventInfo::QUIET;
    Ok(status)
}

/// `fmi2EnterContinuousTimeMode`.
pub fn enter_continuous_time_mode(inst: &mut dyn Slave) -> Res {
    let core = inst.core_mut();
    core.check(Func::EnterContinuousTimeMode)?;
    core.trace(format_args!("fmi2EnterContinuousTimeMode()"));
    core.state = MachineState::ContinuousTimeMode;
    Ok(fmi2Status::fmi2OK)
}

/// `fmi2CompletedIntegratorStep`: nothing to do at a completed step (no step events, and
/// `completedIntegratorStepNotNeeded="true"`), so never an event or a stop.
pub fn completed_integrator_step(
    inst: &mut dyn Slave,
    _no_set_prior: bool,
    enter_event_mode: &mut fmi2Boolean,
    terminate: &mut fmi2Boolean,
) -> Res {
    inst.core_mut().check(Func::CompletedIntegratorStep)?;
    *enter_event_mode = fmi2False;
    *terminate = fmi2False;
    Ok(fmi2Status::fmi2OK)
}
