//! FMI 2.0's call sequence, function by function and state by state: every function that takes
//! an instance ([`Func`]) is called, with valid arguments, in every state an instance of each
//! interface can be in, and what happens is compared with the state table written from the
//! standard ([`super::state_table`]): an allowed call is not refused for its sequence (and
//! moves the instance to the state the standard says), a refused call answers fmi2Error with
//! "Illegal call sequence" (or "is a … function" for the other interface) and leaves the
//! instance in Error.
//!
//! This checks that every C entry point consults the table before it does anything, and that
//! the transitions are the standard's; the table itself is FMI 2.0.4's, written out in
//! `state_table.rs`.

use super::functions::*;
use super::state_table::{allows, Func};
use super::test_fmu::TestFmu;
use super::types::fmi2Status::*;
use super::types::*;
use crate::fmu::base::{Interface, Mode};
use crate::fmu::vehicle::variables::{
    N_STATES, VR_CONTACT_LOST, VR_ETA, VR_INT, VR_SPECTRUM, VR_SPEED,
};
use std::ptr::{null, null_mut};

/// A model under test and valid arguments for its calls.
struct Subject {
    guid: &'static str,
    /// Value references of a Real, an Integer, a Boolean and a String variable readable in
    /// every state (`None`: the model has none; the call is then made for no variable).
    real: u32,
    integer: u32,
    boolean: Option<u32>,
    string: Option<u32>,
    /// A Real input.
    input: u32,
    n_states: usize,
    n_events: usize,
    interfaces: &'static [Interface],
    /// Integer parameters set after instantiation (value reference, value).
    setup: &'static [(u32, i32)],
}

/// The most continuous states of a subject (RailBridge's), for the call arrays.
const MAX_STATES: usize = crate::fmu::bridge::variables::N_STATES;

/// RailVehicle and RailBridge (both interfaces), RailBridge with its track layer (without the
/// wheelsets on it), RailBridgeTrack (the layer with the wheelsets, by default) and RailTrack
/// (Co-Simulation only).
const SUBJECTS: [Subject; 5] = [
    Subject {
        guid: crate::fmu::vehicle::GUID,
        real: VR_SPEED,
        integer: VR_INT,
        boolean: Some(VR_CONTACT_LOST),
        string: Some(VR_SPECTRUM),
        input: VR_ETA,
        n_states: N_STATES,
        n_events: 4,
        interfaces: &[Interface::CoSimulation, Interface::ModelExchange],
        setup: &[],
    },
    Subject {
        guid: crate::fmu::bridge::GUID,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        integer: crate::fmu::bridge::variables::VR_N_MODES,
        boolean: None,
        string: None,
        input: crate::fmu::bridge::variables::VR_FORCE,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation, Interface::ModelExchange],
        setup: &[],
    },
    Subject {
        guid: crate::fmu::bridge::GUID,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        integer: crate::fmu::bridge::variables::VR_TRACK_LAYER,
        boolean: None,
        string: None,
        input: crate::fmu::bridge::variables::VR_FORCE,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[(crate::fmu::bridge::variables::VR_TRACK_LAYER, 1)],
    },
    Subject {
        guid: crate::fmu::bridge::TRACK_GUID,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        integer: crate::fmu::bridge::variables::VR_TRACK_LAYER,
        boolean: None,
        string: None,
        input: crate::fmu::bridge::variables::VR_FORCE,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[],
    },
    Subject {
        guid: crate::fmu::track::GUID,
        real: crate::fmu::track::variables::VR_PARAMS,
        integer: crate::fmu::track::variables::VR_TRACK,
        boolean: None,
        string: None,
        input: crate::fmu::track::variables::VR_FORCE,
        n_states: 0,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[],
    },
];

/// Every FMI 2.0 function that takes an instance.
const ALL: [Func; 40] = [
    Func::SetDebugLogging,
    Func::SetupExperiment,
    Func::EnterInitializationMode,
    Func::ExitInitializationMode,
    Func::Terminate,
    Func::Reset,
    Func::GetReal,
    Func::GetInteger,
    Func::GetBoolean,
    Func::GetString,
    Func::SetReal,
    Func::SetInteger,
    Func::SetBoolean,
    Func::SetString,
    Func::GetFMUstate,
    Func::SetFMUstate,
    Func::FreeFMUstate,
    Func::SerializedFMUstateSize,
    Func::SerializeFMUstate,
    Func::DeSerializeFMUstate,
    Func::GetDirectionalDerivative,
    Func::SetRealInputDerivatives,
    Func::GetRealOutputDerivatives,
    Func::DoStep,
    Func::CancelStep,
    Func::GetStatus,
    Func::GetRealStatus,
    Func::GetIntegerStatus,
    Func::GetBooleanStatus,
    Func::GetStringStatus,
    Func::SetTime,
    Func::SetContinuousStates,
    Func::GetContinuousStates,
    Func::GetDerivatives,
    Func::GetNominalsOfContinuousStates,
    Func::GetEventIndicators,
    Func::EnterEventMode,
    Func::NewDiscreteStates,
    Func::EnterContinuousTimeMode,
    Func::CompletedIntegratorStep,
];

/// A fresh instance of `m` for `iface`, driven into `mode` by legal calls (Error: by an
/// illegal call after initialisation, so that the instance has a model).
fn instance_in(m: &Subject, iface: Interface, mode: Mode) -> TestFmu {
    let f = match iface {
        Interface::CoSimulation => TestFmu::with_guid("conformance", m.guid),
        Interface::ModelExchange => TestFmu::me_with_guid("conformance", m.guid),
    };
    for &(vr, v) in m.setup {
        // SAFETY: a live instance, one value reference and one value.
        assert_eq!(unsafe { fmi2SetInteger(f.0, &vr, 1, &v) }, fmi2OK);
    }
    let running = |f: &TestFmu| {
        f.setup_enter();
        assert_eq!(f.exit(), fmi2OK, "{}", f.last_log());
    };
    match mode {
        Mode::Instantiated => {}
        Mode::InitializationMode => f.setup_enter(),
        Mode::StepMode | Mode::EventMode => running(&f),
        Mode::ContinuousTimeMode => f.me_init(),
        Mode::Terminated => {
            running(&f);
            // SAFETY: a live instance.
            assert_eq!(unsafe { fmi2Terminate(f.0) }, fmi2OK);
        }
        Mode::Error => {
            running(&f);
            assert_eq!(f.enter(), fmi2Error);
        }
        Mode::Fatal => unreachable!("no legal call sequence leads to Fatal"),
    }
    assert_eq!(f.state(), mode, "{iface:?}: {}", f.last_log());
    f
}

/// Calls `func` on `f` (an instance of `m`) with valid arguments (what a careful importer
/// passes).
fn call(m: &Subject, f: &TestFmu, func: Func) -> fmi2Status {
    let c = f.0;
    let ns = m.n_states;
    let (nb, vb) = (usize::from(m.boolean.is_some()), m.boolean.unwrap_or(0));
    let (nstr, vs) = (usize::from(m.string.is_some()), m.string.unwrap_or(0));
    let mut r = [0.0f64; MAX_STATES];
    let mut i = [0i32; 1];
    let mut b = [0i32; 1];
    let mut s: [fmi2String; 1] = [null()];
    let zero = [0.0f64; MAX_STATES];
    let none: [u32; 0] = [];
    // SAFETY: a live instance; every array has the length passed with it, every output
    // pointer is writable; FMU states are ones this library returned.
    unsafe {
        match func {
            Func::SetDebugLogging => fmi2SetDebugLogging(c, 0, 0, null()),
            Func::SetupExperiment => fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            Func::EnterInitializationMode => fmi2EnterInitializationMode(c),
            Func::ExitInitializationMode => fmi2ExitInitializationMode(c),
            Func::Terminate => fmi2Terminate(c),
            Func::Reset => fmi2Reset(c),
            Func::GetReal => fmi2GetReal(c, &m.real, 1, r.as_mut_ptr()),
            Func::GetInteger => fmi2GetInteger(c, &m.integer, 1, i.as_mut_ptr()),
            Func::GetBoolean => fmi2GetBoolean(c, &vb, nb, b.as_mut_ptr()),
            Func::GetString => fmi2GetString(c, &vs, nstr, s.as_mut_ptr()),
            // An input (settable in every state that allows setters).
            Func::SetReal => fmi2SetReal(c, &m.input, 1, zero.as_ptr()),
            Func::SetInteger => fmi2SetInteger(c, none.as_ptr(), 0, i.as_ptr()),
            Func::SetBoolean => fmi2SetBoolean(c, none.as_ptr(), 0, b.as_ptr()),
            Func::SetString => fmi2SetString(c, none.as_ptr(), 0, s.as_ptr()),
            Func::GetFMUstate => {
                let mut st: fmi2FMUstate = null_mut();
                let r = fmi2GetFMUstate(c, &mut st);
                if !st.is_null() {
                    f.free_state(&mut st);
                }
                r
            }
            Func::SetFMUstate | Func::SerializedFMUstateSize | Func::SerializeFMUstate => {
                // A state of another instance in the same mode (taking one here could itself
                // be refused).
                let other = TestFmu::with_guid("donor", m.guid);
                let mut st: fmi2FMUstate = null_mut();
                assert_eq!(other.get_state(&mut st), fmi2OK);
                let mut size = 0usize;
                let mut bytes = vec![0 as fmi2Byte; 1 << 16];
                let r = match func {
                    Func::SetFMUstate => fmi2SetFMUstate(c, st),
                    Func::SerializedFMUstateSize => fmi2SerializedFMUstateSize(c, st, &mut size),
                    _ => fmi2SerializeFMUstate(c, st, bytes.as_mut_ptr(), bytes.len()),
                };
                other.free_state(&mut st);
                r
            }
            Func::FreeFMUstate => {
                let mut st: fmi2FMUstate = null_mut();
                fmi2FreeFMUstate(c, &mut st)
            }
            Func::DeSerializeFMUstate => {
                let other = TestFmu::with_guid("donor", m.guid);
                let mut st: fmi2FMUstate = null_mut();
                assert_eq!(other.get_state(&mut st), fmi2OK);
                let blob = other.serialize(st);
                other.free_state(&mut st);
                let mut mine: fmi2FMUstate = null_mut();
                let r = fmi2DeSerializeFMUstate(
                    c,
                    blob.as_ptr() as *const fmi2Byte,
                    blob.len(),
                    &mut mine,
                );
                if !mine.is_null() {
                    f.free_state(&mut mine);
                }
                r
            }
            Func::GetDirectionalDerivative => fmi2GetDirectionalDerivative(
                c,
                none.as_ptr(),
                0,
                none.as_ptr(),
                0,
                zero.as_ptr(),
                r.as_mut_ptr(),
            ),
            Func::SetRealInputDerivatives => {
                fmi2SetRealInputDerivatives(c, none.as_ptr(), 0, i.as_ptr(), zero.as_ptr())
            }
            Func::GetRealOutputDerivatives => {
                fmi2GetRealOutputDerivatives(c, none.as_ptr(), 0, i.as_ptr(), r.as_mut_ptr())
            }
            Func::DoStep => fmi2DoStep(c, 0.0, 1e-3, 0),
            Func::CancelStep => fmi2CancelStep(c),
            Func::GetStatus => {
                let mut st = fmi2Status::fmi2OK;
                fmi2GetStatus(c, fmi2StatusKind::fmi2DoStepStatus, &mut st)
            }
            Func::GetRealStatus => {
                fmi2GetRealStatus(c, fmi2StatusKind::fmi2LastSuccessfulTime, r.as_mut_ptr())
            }
            Func::GetIntegerStatus => {
                fmi2GetIntegerStatus(c, fmi2StatusKind::fmi2DoStepStatus, i.as_mut_ptr())
            }
            Func::GetBooleanStatus => {
                fmi2GetBooleanStatus(c, fmi2StatusKind::fmi2Terminated, b.as_mut_ptr())
            }
            Func::GetStringStatus => {
                fmi2GetStringStatus(c, fmi2StatusKind::fmi2PendingStatus, s.as_mut_ptr())
            }
            Func::SetTime => fmi2SetTime(c, 0.0),
            Func::SetContinuousStates => fmi2SetContinuousStates(c, zero.as_ptr(), ns),
            Func::GetContinuousStates => fmi2GetContinuousStates(c, r.as_mut_ptr(), ns),
            Func::GetDerivatives => fmi2GetDerivatives(c, r.as_mut_ptr(), ns),
            Func::GetNominalsOfContinuousStates => {
                fmi2GetNominalsOfContinuousStates(c, r.as_mut_ptr(), ns)
            }
            Func::GetEventIndicators => fmi2GetEventIndicators(c, r.as_mut_ptr(), m.n_events),
            Func::EnterEventMode => fmi2EnterEventMode(c),
            Func::NewDiscreteStates => {
                let mut info = fmi2EventInfo::QUIET;
                fmi2NewDiscreteStates(c, &mut info)
            }
            Func::EnterContinuousTimeMode => fmi2EnterContinuousTimeMode(c),
            Func::CompletedIntegratorStep => {
                let (mut e, mut t) = (0, 0);
                fmi2CompletedIntegratorStep(c, 1, &mut e, &mut t)
            }
        }
    }
}

/// The state after an allowed call of `func` in `mode`, as the standard's state machine says.
fn after(func: Func, iface: Interface, mode: Mode) -> Mode {
    match func {
        Func::EnterInitializationMode => Mode::InitializationMode,
        Func::ExitInitializationMode => match iface {
            Interface::CoSimulation => Mode::StepMode,
            Interface::ModelExchange => Mode::EventMode,
        },
        Func::Terminate => Mode::Terminated,
        Func::Reset => Mode::Instantiated,
        Func::EnterEventMode => Mode::EventMode,
        Func::EnterContinuousTimeMode => Mode::ContinuousTimeMode,
        // The donor's state was taken in Instantiated; restoring it restores that mode.
        Func::SetFMUstate => Mode::Instantiated,
        _ => mode,
    }
}

#[test]
fn every_function_in_every_state_follows_the_fmi2_table() {
    let mut checked = 0;
    let mut failures = Vec::new();
    for (m, iface) in SUBJECTS
        .iter()
        .flat_map(|m| m.interfaces.iter().map(move |&i| (m, i)))
    {
        let modes: &[Mode] = match iface {
            Interface::CoSimulation => &[
                Mode::Instantiated,
                Mode::InitializationMode,
                Mode::StepMode,
                Mode::Terminated,
                Mode::Error,
            ],
            Interface::ModelExchange => &[
                Mode::Instantiated,
                Mode::InitializationMode,
                Mode::EventMode,
                Mode::ContinuousTimeMode,
                Mode::Terminated,
                Mode::Error,
            ],
        };
        for &mode in modes {
            for func in ALL {
                let f = instance_in(m, iface, mode);
                let status = call(m, &f, func);
                let log = f.last_log();
                let refused_for_sequence = status == fmi2Error
                    && (log.contains("Illegal call sequence") || log.contains(" function, and"));
                checked += 1;
                let what = format!(
                    "{} {iface:?} {mode:?} {}",
                    f.model().model_identifier(),
                    func.name()
                );
                if func == Func::CancelStep {
                    // Never a step in progress: fmi2Discard everywhere, unchanged.
                    if status != fmi2Discard || f.state() != mode {
                        failures.push(format!("{what}: {status:?} → {:?}", f.state()));
                    }
                } else if allows(func, iface, mode) {
                    let want = after(func, iface, mode);
                    if refused_for_sequence || status == fmi2Error || f.state() != want {
                        failures.push(format!(
                            "{what}: allowed by the table, got {status:?} in {:?} (want {want:?}): {log}",
                            f.state()
                        ));
                    }
                } else if !refused_for_sequence || f.state() != Mode::Error {
                    failures.push(format!(
                        "{what}: refused by the table, got {status:?} in {:?}: {log}",
                        f.state()
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {checked}:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // RailVehicle and RailBridge: 5 Co-Simulation and 6 Model-Exchange states; RailBridge with
    // its track layer, RailBridgeTrack and RailTrack: 5.
    assert_eq!(checked, 40 * (11 + 11 + 5 + 5 + 5));
}

/// RailTrack and RailBridgeTrack are Co-Simulation only: `fmi2Instantiate` for Model
/// Exchange returns NULL.
#[test]
fn railtrack_refuses_model_exchange() {
    for id in [crate::fmu::track::GUID, crate::fmu::bridge::TRACK_GUID] {
        co_simulation_only(id);
    }
}

fn co_simulation_only(id: &str) {
    let name = std::ffi::CString::new("me").unwrap();
    let guid = std::ffi::CString::new(id).unwrap();
    let cb = fmi2CallbackFunctions::NONE;
    // SAFETY: valid strings and callbacks for the duration of the call.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2Type::fmi2ModelExchange,
            guid.as_ptr(),
            null(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let e = crate::fmu::registry::instantiate(
        "fmi2Instantiate",
        id.as_bytes(),
        Interface::ModelExchange,
        name,
        Box::new(super::log::Fmi2Logger(cb)),
        false,
    )
    .err()
    .unwrap();
    assert!(e.contains("Co-Simulation FMU only"), "{e}");
}
