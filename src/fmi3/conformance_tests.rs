//! FMI 3.0's call sequence, function by function and state by state: every function of
//! `fmi3Functions.h` that takes an instance ([`Func::ALL`]) is called, with valid arguments,
//! in every state an instance of each interface can be in, and what happens is compared with
//! FMI 3.0's own state table ([`super::state_table`], written from FMI 3.0.2): an allowed call
//! of a provided function is not refused and moves the instance to the state the standard
//! says; an allowed call of a function this FMU does not provide answers fmi3Error and leaves
//! the instance where it was; a refused call answers fmi3Error with "Illegal call sequence" (or
//! "is a … function" for the other interface) and leaves the instance in Error.

use super::functions::*;
use super::instance::Instance3;
use super::state_table::{allows, Func};
use super::types::fmi3Status::*;
use super::types::*;
use crate::fmu::base::{Interface, Mode};
use crate::fmu::vehicle::variables::{N_STATES, VR_ACC, VR_SPEED};
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// A model under test and valid arguments for its calls.
struct Subject {
    token: fn() -> &'static str,
    /// A Float64 variable readable in every state.
    real: u32,
    /// An output (for the dependency calls).
    output: u32,
    n_states: usize,
    n_events: usize,
    interfaces: &'static [Interface],
    /// Int32 parameters set after instantiation (value reference, value).
    setup: &'static [(u32, i32)],
}

/// The most continuous states of a subject (RailBridge's), for the call arrays.
const MAX_STATES: usize = crate::fmu::bridge::variables::N_STATES;

/// RailVehicle and RailBridge (both interfaces), RailBridge with its track layer (without the
/// wheelsets on it), RailBridgeTrack (the layer with the wheelsets, by default) and RailTrack
/// (Co-Simulation only).
const SUBJECTS: [Subject; 5] = [
    Subject {
        token: || crate::fmu::vehicle::variables::INSTANTIATION_TOKEN,
        real: VR_SPEED,
        output: VR_ACC,
        n_states: N_STATES,
        n_events: 4,
        interfaces: &[Interface::CoSimulation, Interface::ModelExchange],
        setup: &[],
    },
    Subject {
        token: || crate::fmu::bridge::variables::INSTANTIATION_TOKEN,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        output: crate::fmu::bridge::variables::VR_RAIL_Z,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation, Interface::ModelExchange],
        setup: &[],
    },
    Subject {
        token: || crate::fmu::bridge::variables::INSTANTIATION_TOKEN,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        output: crate::fmu::bridge::variables::VR_RAIL_Z,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[(crate::fmu::bridge::variables::VR_TRACK_LAYER, 1)],
    },
    Subject {
        token: || crate::fmu::bridge::TRACK_INSTANTIATION_TOKEN,
        real: crate::fmu::bridge::variables::VR_PARAMS,
        output: crate::fmu::bridge::variables::VR_RAIL_Z,
        n_states: crate::fmu::bridge::variables::N_STATES,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[],
    },
    Subject {
        token: || crate::fmu::track::variables::INSTANTIATION_TOKEN,
        real: crate::fmu::track::variables::VR_PARAMS,
        output: crate::fmu::track::variables::VR_RAIL_Z,
        n_states: 0,
        n_events: 0,
        interfaces: &[Interface::CoSimulation],
        setup: &[],
    },
];

/// A live FMI 3.0 instance, freed on drop.
struct Inst(fmi3Instance);

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: made by fmi3Instantiate… and not yet freed.
        unsafe { fmi3FreeInstance(self.0) }
    }
}

impl Inst {
    fn new(m: &Subject, iface: Interface) -> Inst {
        let name = CString::new("conformance").unwrap();
        let token = CString::new((m.token)()).unwrap();
        // SAFETY: valid strings; no logger.
        let p = unsafe {
            match iface {
                Interface::CoSimulation => fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    0,
                    0,
                    null(),
                    0,
                    null_mut(),
                    None,
                    None,
                ),
                Interface::ModelExchange => fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    null_mut(),
                    None,
                ),
            }
        };
        assert!(!p.is_null());
        Inst(p)
    }

    fn inner(&self) -> &Instance3 {
        // SAFETY: alive while self is; no call running.
        unsafe { &*(self.0 as *const Instance3) }
    }

    fn mode(&self) -> Mode {
        self.inner().model.slave_ref().core().state()
    }

    fn last_log(&self) -> String {
        let core = self.inner().model.slave_ref().core();
        core.log_records()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }
}

/// A fresh instance of `iface` driven into `mode` by legal calls (Error: by an illegal call
/// after initialisation, so that the instance has a model).
fn instance_in(m: &Subject, iface: Interface, mode: Mode) -> Inst {
    let f = Inst::new(m, iface);
    let c = f.0;
    for &(vr, v) in m.setup {
        // SAFETY: a live instance, one value reference and one value.
        assert_eq!(unsafe { fmi3SetInt32(c, &vr, 1, &v, 1) }, fmi3OK);
    }
    // SAFETY: a live instance; the flags' pointers are writable.
    unsafe {
        let init = || assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        let run = || {
            init();
            assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        };
        match mode {
            Mode::Instantiated => {}
            Mode::InitializationMode => init(),
            Mode::StepMode | Mode::EventMode => run(),
            Mode::ContinuousTimeMode => {
                run();
                assert_eq!(fmi3EnterContinuousTimeMode(c), fmi3OK);
            }
            Mode::Terminated => {
                run();
                assert_eq!(fmi3Terminate(c), fmi3OK);
            }
            Mode::Error => {
                run();
                assert_eq!(
                    fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
                    fmi3Error
                );
            }
            Mode::Fatal => unreachable!("no legal call sequence leads to Fatal"),
        }
    }
    assert_eq!(f.mode(), mode, "{iface:?}: {}", f.last_log());
    f
}

/// A state of another instance, taken in Instantiated.
fn donor_state(m: &Subject) -> (Inst, fmi3FMUState) {
    let d = Inst::new(m, Interface::CoSimulation);
    let mut st: fmi3FMUState = null_mut();
    // SAFETY: a live instance; `st` is writable.
    assert_eq!(unsafe { fmi3GetFMUState(d.0, &mut st) }, fmi3OK);
    (d, st)
}

/// Calls `func` with valid arguments (what a careful importer passes).
fn call(m: &Subject, f: &Inst, func: Func) -> fmi3Status {
    let c = f.0;
    let ns = m.n_states;
    let none: [u32; 0] = [];
    let vr = none.as_ptr();
    let mut r = [0.0f64; MAX_STATES];
    let zero = [0.0f64; MAX_STATES];
    let mut n = 0usize;
    let (mut b1, mut b2, mut b3, mut b4, mut b5) = (0u8, 0u8, 0u8, 0u8, 0u8);
    let mut t = 0.0f64;
    let (mut u1, mut u2) = (0u64, 0u64);
    let mut q = 0i32;
    // SAFETY: a live instance; every array has the length passed with it (0: none is read or
    // written), every output pointer is writable; FMU states are ones this library returned.
    unsafe {
        match func {
            Func::SetDebugLogging => fmi3SetDebugLogging(c, 0, 0, null()),
            Func::EnterInitializationMode => fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            Func::ExitInitializationMode => fmi3ExitInitializationMode(c),
            Func::EnterEventMode => fmi3EnterEventMode(c),
            Func::Terminate => fmi3Terminate(c),
            Func::Reset => fmi3Reset(c),
            // A parameter that has a value in every state.
            Func::GetFloat64 => fmi3GetFloat64(c, &m.real, 1, r.as_mut_ptr(), 1),
            Func::GetFloat32 => fmi3GetFloat32(c, vr, 0, null_mut(), 0),
            Func::GetInt8 => fmi3GetInt8(c, vr, 0, null_mut(), 0),
            Func::GetUInt8 => fmi3GetUInt8(c, vr, 0, null_mut(), 0),
            Func::GetInt16 => fmi3GetInt16(c, vr, 0, null_mut(), 0),
            Func::GetUInt16 => fmi3GetUInt16(c, vr, 0, null_mut(), 0),
            Func::GetInt32 => fmi3GetInt32(c, vr, 0, null_mut(), 0),
            Func::GetUInt32 => fmi3GetUInt32(c, vr, 0, null_mut(), 0),
            Func::GetInt64 => fmi3GetInt64(c, vr, 0, null_mut(), 0),
            Func::GetUInt64 => fmi3GetUInt64(c, vr, 0, null_mut(), 0),
            Func::GetBoolean => fmi3GetBoolean(c, vr, 0, null_mut(), 0),
            Func::GetString => fmi3GetString(c, vr, 0, null_mut(), 0),
            Func::GetBinary => fmi3GetBinary(c, vr, 0, null_mut(), null_mut(), 0),
            Func::GetClock => fmi3GetClock(c, vr, 0, null_mut()),
            Func::SetFloat32 => fmi3SetFloat32(c, vr, 0, null(), 0),
            Func::SetFloat64 => fmi3SetFloat64(c, vr, 0, null(), 0),
            Func::SetInt8 => fmi3SetInt8(c, vr, 0, null(), 0),
            Func::SetUInt8 => fmi3SetUInt8(c, vr, 0, null(), 0),
            Func::SetInt16 => fmi3SetInt16(c, vr, 0, null(), 0),
            Func::SetUInt16 => fmi3SetUInt16(c, vr, 0, null(), 0),
            Func::SetInt32 => fmi3SetInt32(c, vr, 0, null(), 0),
            Func::SetUInt32 => fmi3SetUInt32(c, vr, 0, null(), 0),
            Func::SetInt64 => fmi3SetInt64(c, vr, 0, null(), 0),
            Func::SetUInt64 => fmi3SetUInt64(c, vr, 0, null(), 0),
            Func::SetBoolean => fmi3SetBoolean(c, vr, 0, null(), 0),
            Func::SetString => fmi3SetString(c, vr, 0, null(), 0),
            Func::SetBinary => fmi3SetBinary(c, vr, 0, null(), null(), 0),
            Func::SetClock => fmi3SetClock(c, vr, 0, null()),
            Func::GetNumberOfVariableDependencies => {
                fmi3GetNumberOfVariableDependencies(c, m.output, &mut n)
            }
            Func::GetVariableDependencies => fmi3GetVariableDependencies(
                c,
                m.output,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            ),
            Func::GetFMUState => {
                let mut st: fmi3FMUState = null_mut();
                let s = fmi3GetFMUState(c, &mut st);
                let _ = fmi3FreeFMUState(c, &mut st);
                s
            }
            Func::SetFMUState => {
                let (d, mut st) = donor_state(m);
                let s = fmi3SetFMUState(c, st);
                fmi3FreeFMUState(d.0, &mut st);
                s
            }
            Func::FreeFMUState => {
                let mut st: fmi3FMUState = null_mut();
                fmi3FreeFMUState(c, &mut st)
            }
            Func::SerializedFMUStateSize => {
                let (d, mut st) = donor_state(m);
                let s = fmi3SerializedFMUStateSize(c, st, &mut n);
                fmi3FreeFMUState(d.0, &mut st);
                s
            }
            Func::SerializeFMUState => {
                let (d, mut st) = donor_state(m);
                let mut bytes = vec![0u8; 1 << 16];
                let s = fmi3SerializeFMUState(c, st, bytes.as_mut_ptr(), bytes.len());
                fmi3FreeFMUState(d.0, &mut st);
                s
            }
            Func::DeserializeFMUState => {
                let (d, mut st) = donor_state(m);
                let mut size = 0usize;
                assert_eq!(fmi3SerializedFMUStateSize(d.0, st, &mut size), fmi3OK);
                let mut bytes = vec![0u8; size];
                assert_eq!(
                    fmi3SerializeFMUState(d.0, st, bytes.as_mut_ptr(), size),
                    fmi3OK
                );
                fmi3FreeFMUState(d.0, &mut st);
                let mut mine: fmi3FMUState = null_mut();
                let s = fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut mine);
                if !mine.is_null() {
                    let _ = fmi3FreeFMUState(d.0, &mut mine);
                }
                s
            }
            Func::GetDirectionalDerivative => {
                fmi3GetDirectionalDerivative(c, vr, 0, vr, 0, null(), 0, null_mut(), 0)
            }
            Func::GetAdjointDerivative => {
                fmi3GetAdjointDerivative(c, vr, 0, vr, 0, null(), 0, null_mut(), 0)
            }
            Func::EnterConfigurationMode => fmi3EnterConfigurationMode(c),
            Func::ExitConfigurationMode => fmi3ExitConfigurationMode(c),
            Func::GetIntervalDecimal => fmi3GetIntervalDecimal(c, vr, 0, &mut t, &mut q),
            Func::GetIntervalFraction => {
                fmi3GetIntervalFraction(c, vr, 0, &mut u1, &mut u2, &mut q)
            }
            Func::GetShiftDecimal => fmi3GetShiftDecimal(c, vr, 0, &mut t),
            Func::GetShiftFraction => fmi3GetShiftFraction(c, vr, 0, &mut u1, &mut u2),
            Func::SetIntervalDecimal => fmi3SetIntervalDecimal(c, vr, 0, &t),
            Func::SetIntervalFraction => fmi3SetIntervalFraction(c, vr, 0, &u1, &u2),
            Func::SetShiftDecimal => fmi3SetShiftDecimal(c, vr, 0, &t),
            Func::SetShiftFraction => fmi3SetShiftFraction(c, vr, 0, &u1, &u2),
            Func::EvaluateDiscreteStates => fmi3EvaluateDiscreteStates(c),
            Func::UpdateDiscreteStates => {
                fmi3UpdateDiscreteStates(c, &mut b1, &mut b2, &mut b3, &mut b4, &mut b5, &mut t)
            }
            Func::EnterContinuousTimeMode => fmi3EnterContinuousTimeMode(c),
            Func::CompletedIntegratorStep => fmi3CompletedIntegratorStep(c, 1, &mut b1, &mut b2),
            Func::SetTime => fmi3SetTime(c, 0.0),
            Func::SetContinuousStates => fmi3SetContinuousStates(c, zero.as_ptr(), ns),
            Func::GetContinuousStateDerivatives => {
                fmi3GetContinuousStateDerivatives(c, r.as_mut_ptr(), ns)
            }
            Func::GetEventIndicators => fmi3GetEventIndicators(c, r.as_mut_ptr(), m.n_events),
            Func::GetContinuousStates => fmi3GetContinuousStates(c, r.as_mut_ptr(), ns),
            Func::GetNominalsOfContinuousStates => {
                fmi3GetNominalsOfContinuousStates(c, r.as_mut_ptr(), ns)
            }
            Func::GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicators(c, &mut n),
            Func::GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStates(c, &mut n),
            Func::EnterStepMode => fmi3EnterStepMode(c),
            Func::GetOutputDerivatives => fmi3GetOutputDerivatives(c, vr, 0, null(), null_mut(), 0),
            Func::DoStep => fmi3DoStep(c, 0.0, 1e-3, 0, &mut b1, &mut b2, &mut b3, &mut t),
            Func::ActivateModelPartition => fmi3ActivateModelPartition(c, 0, 0.0),
        }
    }
}

/// The state after an allowed call of a provided function, as the standard's machine says.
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
        Func::SetFMUState => Mode::Instantiated,
        _ => mode,
    }
}

#[test]
fn every_function_in_every_state_follows_the_fmi3_table() {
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
            for &func in Func::ALL {
                let f = instance_in(m, iface, mode);
                let status = call(m, &f, func);
                let log = f.last_log();
                let refused_for_sequence = status == fmi3Error
                    && (log.contains("Illegal call sequence") || log.contains(" function, and"));
                checked += 1;
                let id = f.inner().model.model_identifier();
                let what = format!("{id} {iface:?} {mode:?} {}", func.name());
                let got = format!("{status:?} in {:?}: {log}", f.mode());
                if !allows(func, iface, mode) {
                    if !refused_for_sequence || f.mode() != Mode::Error {
                        failures.push(format!("{what}: refused by the table, got {got}"));
                    }
                } else if func.not_provided() {
                    if status != fmi3Error || refused_for_sequence || f.mode() != mode {
                        failures.push(format!("{what}: not provided, got {got}"));
                    }
                } else {
                    let want = after(func, iface, mode);
                    if status == fmi3Error || f.mode() != want {
                        failures.push(format!("{what}: allowed (want {want:?}), got {got}"));
                    }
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
    assert_eq!(checked, Func::ALL.len() * (11 + 11 + 5 + 5 + 5));
}

/// RailTrack and RailBridgeTrack are Co-Simulation only: `fmi3InstantiateModelExchange`
/// returns NULL; RailBridgeTrack instantiates for Co-Simulation.
#[test]
fn railtrack_refuses_model_exchange() {
    for id in [
        crate::fmu::track::variables::INSTANTIATION_TOKEN,
        crate::fmu::bridge::TRACK_INSTANTIATION_TOKEN,
    ] {
        co_simulation_only(id);
    }
}

fn co_simulation_only(id: &str) {
    let name = CString::new("me").unwrap();
    let token = CString::new(id).unwrap();
    // SAFETY: valid strings; no logger.
    let p = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            null_mut(),
            None,
        )
    };
    assert!(p.is_null());
}
