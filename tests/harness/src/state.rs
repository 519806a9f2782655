//! Saved FMU states ([`FmuState`]) of either edition: `fmi2GetFMUstate` … `fmi2DeSerializeFMUstate`
//! and `fmi3GetFMUState` … `fmi3DeserializeFMUState` have the same C prototypes (but the byte
//! type of the serialized state), so one implementation serves [`crate::Instance`] and
//! [`crate::Instance3`].

use std::fmt;
use std::os::raw::{c_int, c_void};
use std::ptr;

use crate::instance::{Base, Status};
use crate::HarnessError;

type GetOrFree = unsafe extern "C" fn(*mut c_void, *mut *mut c_void) -> c_int;

/// One edition's FMU-state functions, with their C names; `B` is its byte type.
pub(crate) struct StateFns<B> {
    pub(crate) get: GetOrFree,
    pub(crate) set: unsafe extern "C" fn(*mut c_void, *mut c_void) -> c_int,
    pub(crate) free: GetOrFree,
    pub(crate) size: unsafe extern "C" fn(*mut c_void, *mut c_void, *mut usize) -> c_int,
    pub(crate) serialize: unsafe extern "C" fn(*mut c_void, *mut c_void, *mut B, usize) -> c_int,
    pub(crate) deserialize:
        unsafe extern "C" fn(*mut c_void, *const B, usize, *mut *mut c_void) -> c_int,
    /// get, set, free, size, serialize, deserialize.
    pub(crate) names: [&'static str; 6],
    /// The capability flags (canGetAndSetFMU{s,S}tate, canSerializeFMU{s,S}tate) and their
    /// names.
    pub(crate) can_get_and_set: (bool, &'static str),
    pub(crate) can_serialize: (bool, &'static str),
}

/// A saved FMU state of one instance.
///
/// It borrows its instance, so it is always freed (with `fmi2FreeFMUstate` /
/// `fmi3FreeFMUState`, on drop) before the instance is.
pub struct FmuState<'a> {
    base: &'a Base,
    component: *mut c_void,
    free: GetOrFree,
    free_name: &'static str,
    ptr: *mut c_void,
}

impl FmuState<'_> {
    /// The raw `fmi2FMUstate` / `fmi3FMUState` pointer (still owned by this value).
    pub fn as_raw(&self) -> *mut c_void {
        self.ptr
    }
}

impl fmt::Debug for FmuState<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FmuState")
            .field("instance", &self.base.name)
            .field("ptr", &self.ptr)
            .finish()
    }
}

impl Drop for FmuState<'_> {
    fn drop(&mut self) {
        if self.ptr.is_null() {
            return;
        }
        // SAFETY: `ptr` is a live state of `component`, whose instance is still alive (the
        // state borrows it); it is freed exactly once, here.
        let raw = unsafe { (self.free)(self.component, &mut self.ptr) };
        let s = self.base.status(self.free_name, raw);
        if !s.is_success() {
            self.base.note(
                s,
                format!(
                    "{} returned {}; state leaked",
                    self.free_name,
                    s.name_for(self.free_name)
                ),
            );
        }
    }
}

impl Base {
    fn owns(&self, state: &FmuState<'_>) -> bool {
        ptr::eq(state.base, self)
    }

    fn new_state<B>(&self, component: *mut c_void, f: &StateFns<B>) -> FmuState<'_> {
        FmuState {
            base: self,
            component,
            free: f.free,
            free_name: f.names[2],
            ptr: ptr::null_mut(),
        }
    }

    /// The get function into a new state (requires the get-and-set capability).
    pub(crate) fn get_state<B>(
        &self,
        component: *mut c_void,
        f: &StateFns<B>,
    ) -> Result<FmuState<'_>, HarnessError> {
        let name = f.names[0];
        self.require(f.can_get_and_set.0, f.can_get_and_set.1)?;
        let mut state = self.new_state(component, f);
        // SAFETY: `state.ptr` is NULL, so the FMU allocates a new state and writes it through
        // the valid out-pointer; `component` is a live instance of this FMU.
        let raw = unsafe { (f.get)(component, &mut state.ptr) };
        let s = self.status(name, raw);
        self.check(name, s)?;
        if state.ptr.is_null() {
            return Err(HarnessError::Incompatible(format!(
                "{name} returned a NULL state"
            )));
        }
        Ok(state)
    }

    /// The get function overwriting an existing state of this instance.
    pub(crate) fn update_state<B>(
        &self,
        component: *mut c_void,
        f: &StateFns<B>,
        state: &mut FmuState<'_>,
    ) -> Status {
        if !self.owns(state) {
            return self.reject(f.names[0], "the state belongs to another instance".into());
        }
        // SAFETY: `state.ptr` is a state of this instance, updated in place by the FMU.
        let raw = unsafe { (f.get)(component, &mut state.ptr) };
        self.status(f.names[0], raw)
    }

    /// The set function (the state must come from this instance).
    pub(crate) fn set_state<B>(
        &self,
        component: *mut c_void,
        f: &StateFns<B>,
        state: &FmuState<'_>,
    ) -> Status {
        if !self.owns(state) {
            return self.reject(f.names[1], "the state belongs to another instance".into());
        }
        // SAFETY: `state.ptr` is a live state of this instance (freed only on drop).
        let raw = unsafe { (f.set)(component, state.ptr) };
        self.status(f.names[1], raw)
    }

    /// The size and serialize functions (requires the serialize capability).
    pub(crate) fn serialize_state<B>(
        &self,
        component: *mut c_void,
        f: &StateFns<B>,
        state: &FmuState<'_>,
    ) -> Result<Vec<u8>, HarnessError> {
        self.require(f.can_serialize.0, f.can_serialize.1)?;
        if !self.owns(state) {
            return Err(HarnessError::InvalidArgument(
                "the FMU state belongs to another instance".into(),
            ));
        }
        let mut size = 0usize;
        // SAFETY: a live state of this instance and a valid out-pointer.
        let raw = unsafe { (f.size)(component, state.ptr, &mut size) };
        let s = self.status(f.names[3], raw);
        self.check(f.names[3], s)?;
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has exactly `size` writable bytes (the byte type `B` of both editions
        // is one byte); a live state of this instance.
        let raw = unsafe { (f.serialize)(component, state.ptr, buf.as_mut_ptr().cast(), size) };
        let s = self.status(f.names[4], raw);
        self.check(f.names[4], s).map(|_| buf)
    }

    /// The deserialize function into a new state (requires the serialize capability).
    pub(crate) fn deserialize_state<B>(
        &self,
        component: *mut c_void,
        f: &StateFns<B>,
        bytes: &[u8],
    ) -> Result<FmuState<'_>, HarnessError> {
        let name = f.names[5];
        self.require(f.can_serialize.0, f.can_serialize.1)?;
        let mut state = self.new_state(component, f);
        // SAFETY: `bytes` has bytes.len() readable bytes; `state.ptr` is NULL so the FMU
        // allocates a new state; `component` is a live instance.
        let raw = unsafe {
            (f.deserialize)(
                component,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state.ptr,
            )
        };
        let s = self.status(name, raw);
        self.check(name, s)?;
        if state.ptr.is_null() {
            return Err(HarnessError::Incompatible(format!(
                "{name} returned a NULL state"
            )));
        }
        Ok(state)
    }
}

/// The FMU-state methods of an instance type with a `state_fns()` and a `c()` pointer,
/// written once for both editions.
macro_rules! state_methods {
    ($get:literal, $set:literal, $serialize:literal, $deserialize:literal) => {
        #[doc = concat!("`", $get, "` into a new state (requires the get-and-set capability). ")]
        /// The state borrows the instance and is freed when dropped.
        pub fn get_fmu_state(&self) -> Result<crate::FmuState<'_>, HarnessError> {
            self.base.get_state(self.c(), &self.state_fns())
        }

        #[doc = concat!("`", $get, "` overwriting an existing state of this instance.")]
        pub fn update_fmu_state(&self, state: &mut crate::FmuState<'_>) -> Status {
            self.base.update_state(self.c(), &self.state_fns(), state)
        }

        #[doc = concat!("`", $set, "` (the state must come from this instance).")]
        pub fn set_fmu_state(&self, state: &crate::FmuState<'_>) -> Status {
            self.base.set_state(self.c(), &self.state_fns(), state)
        }

        #[doc = concat!("`", $serialize, "` of a state (with its size function; requires the ")]
        /// serialize capability).
        pub fn serialize_fmu_state(
            &self,
            state: &crate::FmuState<'_>,
        ) -> Result<Vec<u8>, HarnessError> {
            self.base
                .serialize_state(self.c(), &self.state_fns(), state)
        }

        #[doc = concat!("`", $deserialize, "` into a new state of this instance.")]
        pub fn deserialize_fmu_state(
            &self,
            bytes: &[u8],
        ) -> Result<crate::FmuState<'_>, HarnessError> {
            self.base
                .deserialize_state(self.c(), &self.state_fns(), bytes)
        }
    };
}
pub(crate) use state_methods;
