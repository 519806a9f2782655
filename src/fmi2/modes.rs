//! The FMI 2.0 functions that change the mode or report on it, the same for every model:
//! Model Exchange's event and continuous-time modes and Co-Simulation's status queries. The
//! state table ([`super::state_table`]) has allowed each call before it gets here; the
//! argument checks of the continuous-time calls are the model layer's
//! ([`crate::fmu::continuous`]).

use super::types::*;
use crate::fmu::base::{Core, Failure, Mode, Res, Status};
use crate::fmu::continuous;
use crate::fmu::faces::ModelInstance;
use crate::fmu::log::Category;

/// `fmi2EnterEventMode`.
pub fn enter_event_mode(inst: &mut dyn ModelInstance) -> Res {
    let core = inst.core_mut();
    core.trace(format_args!("fmi2EnterEventMode()"));
    core.set_state(Mode::EventMode);
    Ok(Status::Ok)
}

/// `fmi2NewDiscreteStates`: one iteration always suffices, no time event is pending, the
/// continuous states and their nominals do not change at an event.
pub fn new_discrete_states(inst: &mut dyn ModelInstance, info: &mut fmi2EventInfo) -> Res {
    let status = continuous::new_discrete_states(inst)?;
    *info = fmi2EventInfo::QUIET;
    Ok(status)
}

/// `fmi2EnterContinuousTimeMode`.
pub fn enter_continuous_time_mode(inst: &mut dyn ModelInstance) -> Res {
    let core = inst.core_mut();
    core.trace(format_args!("fmi2EnterContinuousTimeMode()"));
    core.set_state(Mode::ContinuousTimeMode);
    Ok(Status::Ok)
}

/// `fmi2CompletedIntegratorStep`: nothing to do at a completed step (no step events, and
/// `completedIntegratorStepNotNeeded="true"`), so never an event or a stop.
pub fn completed_integrator_step(
    enter_event_mode: &mut fmi2Boolean,
    terminate: &mut fmi2Boolean,
) -> Res {
    *enter_event_mode = fmi2False;
    *terminate = fmi2False;
    Ok(Status::Ok)
}

/// `fmi2CancelStep`: there is never a step to cancel (fmi2DoStep is synchronous), so there is
/// nothing to undo either: fmi2Discard with a warning, the instance stays in its state and
/// usable (a master that cancels after every step, or by mistake, can go on).
pub fn cancel_step(core: &mut Core) -> Res {
    if core.state() == Mode::Fatal {
        return Err(Failure);
    }
    let st = super::state_table::state_name(core.state());
    core.log(
        Status::Warning,
        Category::Warning,
        format_args!(
            "fmi2CancelStep in state {st}: no step is in progress (fmi2DoStep computes \
             synchronously, canRunAsynchronuously = false); nothing was cancelled, the \
             instance is unchanged"
        ),
    );
    Ok(Status::Discard)
}

fn status_not_available(core: &mut Core, f: &str, what: &str) -> Res {
    core.log(
        Status::Warning,
        Category::Warning,
        format_args!("{f}: {what} is not available (no asynchronous steps)"),
    );
    Ok(Status::Discard)
}

/// `fmi2GetStatus`.
pub fn get_status(core: &mut Core, kind: fmi2StatusKind) -> Res {
    status_not_available(core, "fmi2GetStatus", status_kind_name(kind))
}

/// `fmi2GetRealStatus`: fmi2LastSuccessfulTime is the time reached.
pub fn get_real_status(core: &mut Core, kind: fmi2StatusKind, value: &mut f64) -> Res {
    if kind == fmi2StatusKind::fmi2LastSuccessfulTime {
        *value = core.time();
        Ok(Status::Ok)
    } else {
        status_not_available(core, "fmi2GetRealStatus", status_kind_name(kind))
    }
}

/// `fmi2GetIntegerStatus`: no Integer status is defined.
pub fn get_integer_status(core: &mut Core, kind: fmi2StatusKind) -> Res {
    status_not_available(core, "fmi2GetIntegerStatus", status_kind_name(kind))
}

/// `fmi2GetBooleanStatus`: fmi2Terminated is false (the FMU never asks to stop).
pub fn get_boolean_status(core: &mut Core, kind: fmi2StatusKind, value: &mut fmi2Boolean) -> Res {
    if kind == fmi2StatusKind::fmi2Terminated {
        *value = fmi2False;
        Ok(Status::Ok)
    } else {
        status_not_available(core, "fmi2GetBooleanStatus", status_kind_name(kind))
    }
}

/// `fmi2GetStringStatus`: there is no pending step to describe.
pub fn get_string_status(core: &mut Core, kind: fmi2StatusKind) -> Res {
    status_not_available(core, "fmi2GetStringStatus", status_kind_name(kind))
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
