//! An FMU instance of this library created and initialised in process through its C ABI (the
//! exported fmi2 functions of the rlib, called as an importer calls the binary): the handle of
//! the step-cost guard (tests/step_cost.rs), the benchmarks (benches/dostep.rs) and the profile
//! example (examples/step_profile.rs), which include this file with `#[path]`.
#![allow(dead_code)]

use railvib::fmi2::functions::*;
use railvib::fmi2::types::*;
use railvib::fmu::vehicle::variables::{N_OUT, VR_ACC, VR_CONTACT, VR_DISP, VR_VEL};
use std::ffi::CString;
use std::ptr::null;

/// An initialised Co-Simulation instance; freed on drop.
pub struct Instance(pub fmi2Component);

impl Instance {
    /// Instantiates the model whose GUID is `guid` as `name` for Co-Simulation, sets the
    /// Integer parameters `ints` (value reference, value) and initialises it at t = 0. Panics
    /// on any failure.
    pub fn new(name: &str, guid: &str, ints: &[(u32, i32)]) -> Instance {
        Self::initialised(name, guid, ints, fmi2Type::fmi2CoSimulation)
    }

    /// Like [`Instance::new`], for Model Exchange: initialised, through the first event
    /// iteration and in continuous-time mode at t = 0.
    pub fn new_me(name: &str, guid: &str, ints: &[(u32, i32)]) -> Instance {
        let inst = Self::initialised(name, guid, ints, fmi2Type::fmi2ModelExchange);
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        // SAFETY: a live instance in event mode; `info` is writable.
        unsafe {
            assert_eq!(fmi2NewDiscreteStates(inst.0, &mut info), fmi2Status::fmi2OK);
            assert_eq!(fmi2EnterContinuousTimeMode(inst.0), fmi2Status::fmi2OK);
        }
        inst
    }

    fn initialised(name: &str, guid: &str, ints: &[(u32, i32)], ty: fmi2Type) -> Instance {
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let cb = fmi2CallbackFunctions::NONE;
        // SAFETY: NUL-terminated strings and callbacks valid for the calls; arrays of length 1.
        unsafe {
            let c = fmi2Instantiate(name.as_ptr(), ty, guid.as_ptr(), null(), &cb, 0, 0);
            assert!(!c.is_null(), "fmi2Instantiate failed");
            for (vr, v) in ints {
                assert_eq!(fmi2SetInteger(c, vr, 1, v), fmi2Status::fmi2OK);
            }
            assert_eq!(
                fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
            Instance(c)
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate and is freed once.
        unsafe { fmi2FreeInstance(self.0) }
    }
}

/// The value references of RailVehicle's Real outputs, in output order: the carbody
/// accelerations, the contact forces, every displacement, every velocity (what a master reads
/// after each step).
pub fn output_vrs() -> Vec<u32> {
    (0..N_OUT as u32)
        .map(|i| match i {
            0..=2 => VR_ACC + i,
            3..=6 => VR_CONTACT + i - 3,
            7..=30 => VR_DISP + i - 7,
            _ => VR_VEL + i - 31,
        })
        .collect()
}
