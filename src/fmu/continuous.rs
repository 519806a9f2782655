//! The continuous-time calls as every model has them: the argument checks (vector lengths,
//! finite numbers) around each model's [`super::faces::ContinuousTime`] face. The editions call these after
//! their state tables have allowed the call, and do the mode changes themselves.
//!
//! The models here are linear ODEs with smooth inputs: the FMU itself has no time events and
//! never asks for another event iteration; RailVehicle's event indicators are its wheel loads
//! (a zero crossing is a loss of contact, `contact_lost` changes at that event).

use super::base::{fail, Call, Res, Status};
use super::faces::ModelInstance;
use super::log::Category;

/// Checks that an importer's vector has the model's length (`what` names it).
fn check_len(inst: &mut dyn ModelInstance, c: Call, what: &str, got: usize, want: usize) -> Res {
    if got == want {
        return Ok(Status::Ok);
    }
    let id = inst.model_identifier();
    Err(fail!(
        inst.core_mut(),
        "{}: {what} has {got} entries, {id} has {want} (modelDescription.xml)",
        c.name()
    ))
}

/// Sets the time of the next evaluation (the model recomputes what depends on it).
pub fn set_time(inst: &mut dyn ModelInstance, t: f64) -> Res {
    let core = inst.core_mut();
    core.trace(format_args!("@SetTime(time = {t})"));
    if !t.is_finite() {
        return Err(fail!(core, "@SetTime: time = {t} is not a finite number"));
    }
    core.set_time(t);
    inst.time_changed();
    Ok(Status::Ok)
}

/// Sets the continuous states. A non-finite entry is answered with Discard (logged), the
/// states unchanged and the instance usable, so that the integrator can retry with a smaller
/// step (FMI 3.0 §3.2.1 asks for fmi3Discard there; FMI 2.0 allows fmi2Discard for this
/// function too).
pub fn set_continuous_states(inst: &mut dyn ModelInstance, x: &[f64]) -> Res {
    let n = inst.n_states();
    check_len(inst, Call::SetContinuousStates, "x", x.len(), n)?;
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        inst.core_mut().log(
            Status::Discard,
            Category::Warning,
            format_args!(
                "@SetContinuousStates: x[{i}] = {v} is not a finite number (the integrator \
                 diverged?); the states are unchanged (@Discard: retry with a smaller step)"
            ),
        );
        return Ok(Status::Discard);
    }
    inst.set_states(x)
}

/// Sets one entry (`index`, in the state vector's order) of the continuous states, as
/// `SetReal`/`SetFloat64` of a state variable in Continuous-Time Mode does (FMI 3.0.2 allows
/// it; so does this FMU in 2.0): the other entries are kept. `name` is the variable's, for
/// the message.
pub fn set_state_entry(inst: &mut dyn ModelInstance, index: usize, value: f64, name: &str) -> Res {
    if !value.is_finite() {
        return Err(fail!(
            inst.core_mut(),
            "@SetReal: {name} = {value} is not a finite number"
        ));
    }
    let mut x = vec![0.0; inst.n_states()];
    inst.states(&mut x)?;
    x[index] = value;
    inst.set_states(&x)
}

/// The continuous states.
pub fn get_continuous_states(inst: &mut dyn ModelInstance, x: &mut [f64]) -> Res {
    let n = inst.n_states();
    check_len(inst, Call::GetContinuousStates, "x", x.len(), n)?;
    inst.states(x)
}

/// ẋ at the current time, states and inputs; a non-finite result (states or inputs near the
/// largest double) is answered with Discard (logged) instead of handing NaN or ±∞ to the
/// integrator, which can retry with a smaller step; the instance stays usable.
pub fn get_derivatives(inst: &mut dyn ModelInstance, dx: &mut [f64]) -> Res {
    let n = inst.n_states();
    check_len(inst, Call::GetDerivatives, "derivatives", dx.len(), n)?;
    let status = inst.derivatives(dx)?;
    // Without the early exit of `all`, the test of the 48 entries is a few vector compares
    // (the scalar loop was a sixth of the call for the 7-DOF model).
    if !dx.iter().fold(true, |ok, v| ok & v.is_finite()) {
        inst.core_mut().log(
            Status::Discard,
            Category::Warning,
            format_args!(
                "@GetDerivatives: the derivatives overflow (the states or inputs are too \
                 large); @Discard: retry with a smaller step"
            ),
        );
        return Ok(Status::Discard);
    }
    Ok(status)
}

/// The nominal values of the continuous states.
pub fn get_nominals(inst: &mut dyn ModelInstance, x: &mut [f64]) -> Res {
    let n = inst.n_states();
    check_len(
        inst,
        Call::GetNominalsOfContinuousStates,
        "x_nominal",
        x.len(),
        n,
    )?;
    inst.nominals(x);
    Ok(Status::Ok)
}

/// The event indicators.
pub fn get_event_indicators(inst: &mut dyn ModelInstance, z: &mut [f64]) -> Res {
    let n = inst.n_event_indicators();
    check_len(
        inst,
        Call::GetEventIndicators,
        "eventIndicators",
        z.len(),
        n,
    )?;
    inst.event_indicators(z)
}

/// One event iteration: the model updates its discrete variables (Warning if it logged a
/// warning); one iteration always suffices, no time event is pending, the continuous states
/// and their nominals do not change at an event.
pub fn new_discrete_states(inst: &mut dyn ModelInstance) -> Res {
    inst.core_mut().trace(format_args!("@NewDiscreteStates()"));
    inst.update_discrete_states()
}
