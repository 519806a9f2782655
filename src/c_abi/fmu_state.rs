//! FMU states at the C boundary, the same in both editions: an `fmi2FMUstate` / `fmi3FMUState`
//! is a `Box<FmuState>` (a tag and the model's snapshot), and the bodies of the six FMU-state
//! functions work on it. The editions' entry points check the call sequence, then call these.
//!
//! The serialized bytes are the model layer's ([`crate::fmu::state_bytes`]); FMI 2.0's `fmi2Byte`
//! (char) and FMI 3.0's `fmi3Byte` (uint8_t) are the same bytes, passed here as `u8`.

#![allow(non_snake_case)]

use super::{null_argument, slice, slice_mut};
use crate::fmu::base::{Call, Res, Status};
use crate::fmu::faces::ModelInstance;
use crate::fmu::state::StateData;
use std::ffi::c_void;

/// Tag of a live [`FmuState`] (its first field).
pub(crate) const STATE_TAG: u64 = 0x5256_534e_4150_0001;

/// What an FMU-state pointer points to.
#[repr(C)]
#[derive(Debug)]
pub struct FmuState {
    /// [`STATE_TAG`] while alive, 0 once freed.
    pub(crate) tag: u64,
    /// The model's snapshot.
    pub data: StateData,
}

impl FmuState {
    /// A live state box.
    pub fn new(data: StateData) -> Self {
        FmuState {
            tag: STATE_TAG,
            data,
        }
    }

    /// True if the tag says this is a live state.
    pub fn is_valid(&self) -> bool {
        self.tag == STATE_TAG
    }
}

/// `state` must be NULL or a pointer made by this library and not yet freed.
unsafe fn snapshot<'a>(state: *mut c_void) -> Option<&'a mut FmuState> {
    let p = state as *mut FmuState;
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and (by the contract) a live Box<FmuState>; the tag is checked before
    // anything else is trusted.
    let s = unsafe { &mut *p };
    s.is_valid().then_some(s)
}

/// The pointers are as `fmi2GetFMUstate` receives them from the importer (FMI contract).
pub(crate) unsafe fn get_fmu_state(
    inst: &mut dyn ModelInstance,
    FMUstate: *mut *mut c_void,
) -> Res {
    if FMUstate.is_null() {
        return null_argument(inst, Call::GetFMUstate.name(), "FMUstate");
    }
    // SAFETY: FMUstate is non-NULL and points to the importer's *mut c_void variable.
    let existing = unsafe { *FMUstate };
    if existing.is_null() {
        let mut s = Box::new(FmuState::new(inst.empty_state()));
        let status = inst.fill_state(&mut s.data)?;
        // SAFETY: as above; the new state is handed over to the importer.
        unsafe { *FMUstate = Box::into_raw(s) as *mut c_void };
        return Ok(status);
    }
    // SAFETY: a non-NULL *FMUstate is a state this library returned (FMI contract).
    match unsafe { snapshot(existing) } {
        Some(s) => inst.fill_state(&mut s.data),
        None => Err(inst.core_mut().refuse(
            Call::GetFMUstate,
            "*FMUstate is not an FMU state of this FMU",
        )),
    }
}

/// The pointers are as `fmi2SetFMUstate` receives them from the importer (FMI contract).
pub(crate) unsafe fn set_fmu_state(inst: &mut dyn ModelInstance, FMUstate: *mut c_void) -> Res {
    // SAFETY: FMUstate is NULL or a state this library returned (FMI contract).
    match unsafe { snapshot(FMUstate) } {
        Some(s) => inst.restore(&s.data),
        None => Err(inst.core_mut().refuse(
            Call::SetFMUstate,
            "FMUstate is NULL or not an FMU state of this FMU",
        )),
    }
}

/// The pointers are as `fmi2FreeFMUstate` receives them from the importer (FMI contract).
pub(crate) unsafe fn free_fmu_state(
    inst: &mut dyn ModelInstance,
    FMUstate: *mut *mut c_void,
) -> Res {
    inst.core_mut().trace_call(Call::FreeFMUstate);
    if FMUstate.is_null() {
        return Ok(Status::Ok);
    }
    // SAFETY: FMUstate is non-NULL and points to the importer's *mut c_void variable.
    let existing = unsafe { *FMUstate };
    if existing.is_null() {
        return Ok(Status::Ok);
    }
    // SAFETY: a non-NULL *FMUstate is a state this library returned and not yet freed.
    let Some(s) = (unsafe { snapshot(existing) }) else {
        return Err(inst.core_mut().refuse(
            Call::FreeFMUstate,
            "*FMUstate is not an FMU state of this FMU",
        ));
    };
    s.tag = 0;
    // SAFETY: the state was made by Box::into_raw (fmi2GetFMUstate / DeSerializeFMUstate);
    // the importer's pointer is set to NULL right after.
    unsafe {
        drop(Box::from_raw(s as *mut FmuState));
        *FMUstate = std::ptr::null_mut();
    }
    Ok(Status::Ok)
}

/// The pointers are as `fmi2SerializedFMUstateSize` receives them from the importer (FMI contract).
pub(crate) unsafe fn serialized_fmu_state_size(
    inst: &mut dyn ModelInstance,
    FMUstate: *mut c_void,
    size: *mut usize,
) -> Res {
    inst.core_mut().trace_call(Call::SerializedFMUstateSize);
    // SAFETY: FMUstate is NULL or a state this library returned (FMI contract).
    let Some(s) = (unsafe { snapshot(FMUstate) }) else {
        return Err(inst.core_mut().refuse(
            Call::SerializedFMUstateSize,
            "FMUstate is NULL or not an FMU state of this FMU",
        ));
    };
    // SAFETY: size is NULL (refused) or points to the importer's size_t.
    match unsafe { size.as_mut() } {
        Some(out) => {
            *out = s.data.serialized_size();
            Ok(Status::Ok)
        }
        None => null_argument(inst, Call::SerializedFMUstateSize.name(), "size"),
    }
}

/// The pointers are as `fmi2SerializeFMUstate` receives them from the importer (FMI contract).
pub(crate) unsafe fn serialize_fmu_state(
    inst: &mut dyn ModelInstance,
    FMUstate: *mut c_void,
    serializedState: *mut u8,
    size: usize,
) -> Res {
    inst.core_mut().trace_call(Call::SerializeFMUstate);
    // SAFETY: FMUstate is NULL or a state this library returned (FMI contract).
    let Some(s) = (unsafe { snapshot(FMUstate) }) else {
        return Err(inst.core_mut().refuse(
            Call::SerializeFMUstate,
            "FMUstate is NULL or not an FMU state of this FMU",
        ));
    };
    let need = s.data.serialized_size();
    if size < need {
        return Err(inst.core_mut().refuse(
            Call::SerializeFMUstate,
            &format!("size = {size} is too small: the FMU state needs {need} bytes"),
        ));
    }
    // SAFETY: the importer passes `size` writable bytes (NULL refused).
    let Some(out) = (unsafe { slice_mut(serializedState.cast::<u8>(), size) }) else {
        return null_argument(inst, Call::SerializeFMUstate.name(), "serializedState");
    };
    let mut blob = Vec::new();
    s.data.serialize_into(&mut blob);
    out[..need].copy_from_slice(&blob);
    Ok(Status::Ok)
}

/// The pointers are as `fmi2DeSerializeFMUstate` receives them from the importer (FMI contract).
pub(crate) unsafe fn deserialize_fmu_state(
    inst: &mut dyn ModelInstance,
    serializedState: *const u8,
    size: usize,
    FMUstate: *mut *mut c_void,
) -> Res {
    inst.core_mut().trace_call(Call::DeSerializeFMUstate);
    if FMUstate.is_null() {
        return null_argument(inst, Call::DeSerializeFMUstate.name(), "FMUstate");
    }
    // SAFETY: the importer passes `size` readable bytes (NULL refused).
    let Some(bytes) = (unsafe { slice(serializedState.cast::<u8>(), size) }) else {
        return null_argument(inst, Call::DeSerializeFMUstate.name(), "serializedState");
    };
    let parsed = match inst.deserialize_state(bytes) {
        Ok(s) => s,
        Err(why) => return Err(inst.core_mut().refuse(Call::DeSerializeFMUstate, &why)),
    };
    // SAFETY: FMUstate is non-NULL and points to the importer's *mut c_void variable.
    let existing = unsafe { *FMUstate };
    if existing.is_null() {
        // SAFETY: as above; the new state is handed over to the importer.
        unsafe { *FMUstate = Box::into_raw(Box::new(FmuState::new(parsed))) as *mut c_void };
        return Ok(Status::Ok);
    }
    // SAFETY: a non-NULL *FMUstate is a state this library returned (FMI contract).
    match unsafe { snapshot(existing) } {
        Some(s) => {
            s.data = parsed;
            Ok(Status::Ok)
        }
        None => Err(inst.core_mut().refuse(
            Call::DeSerializeFMUstate,
            "*FMUstate is not an FMU state of this FMU",
        )),
    }
}
