//! Which models this one library serves, and what the C pointers point to.
//!
//! * [`MODELS`]: every model's `modelIdentifier` and GUID. `fmi2Instantiate` creates the model
//!   whose GUID it is given ([`instantiate`]); the same shared library is shipped in each
//!   FMU under that FMU's `modelIdentifier`.
//! * An `fmi2Component` is a `Box<Component>`: a tag (checked on every call, so a stale or
//!   foreign pointer is usually refused rather than used) and the [`Model`], an enum with one
//!   variant per model, each holding that model's instance; [`Model::slave`] gives the
//!   [`Slave`] the C functions call.
//! * An `fmi2FMUstate` is a `Box<FmuState>`: a tag and the model's snapshot ([`StateData`]).

use super::machine::{Interface, Slave};
use super::types::fmi2CallbackFunctions;
use super::{bridge, vehicle};
use std::ffi::CString;

/// (modelIdentifier, GUID) of every model the library serves.
pub const MODELS: [(&str, &str); 2] = [
    (vehicle::MODEL_IDENTIFIER, vehicle::GUID),
    (bridge::MODEL_IDENTIFIER, bridge::GUID),
];

/// Tag of a live [`Component`] (its first field).
pub(crate) const COMPONENT_TAG: u64 = 0x5241_494c_5645_4831;
/// Tag of a live [`FmuState`] (its first field).
pub(crate) const STATE_TAG: u64 = 0x5256_534e_4150_0001;

/// The instance of one of the models.
pub enum Model {
    /// `RailVehicle`.
    Vehicle(Box<vehicle::instance::Instance>),
    /// `RailBridge`.
    Bridge(Box<bridge::instance::Instance>),
}

impl Model {
    /// The instance as the C functions see it.
    pub fn slave(&mut self) -> &mut dyn Slave {
        match self {
            Model::Vehicle(i) => i.as_mut(),
            Model::Bridge(i) => i.as_mut(),
        }
    }

    /// The instance, shared.
    pub fn slave_ref(&self) -> &dyn Slave {
        match self {
            Model::Vehicle(i) => i.as_ref(),
            Model::Bridge(i) => i.as_ref(),
        }
    }

    /// The model's `modelIdentifier`.
    pub fn model_identifier(&self) -> &'static str {
        match self {
            Model::Vehicle(_) => vehicle::MODEL_IDENTIFIER,
            Model::Bridge(_) => bridge::MODEL_IDENTIFIER,
        }
    }
}

/// A new instance of the model with this GUID for the interface, or None for an unknown GUID.
pub fn instantiate(
    guid: &[u8],
    interface: Interface,
    name: CString,
    callbacks: fmi2CallbackFunctions,
    logging_on: bool,
) -> Option<Model> {
    if guid == vehicle::GUID.as_bytes() {
        Some(Model::Vehicle(Box::new(
            vehicle::instance::Instance::with_interface(interface, name, callbacks, logging_on),
        )))
    } else if guid == bridge::GUID.as_bytes() {
        Some(Model::Bridge(Box::new(
            bridge::instance::Instance::with_interface(interface, name, callbacks, logging_on),
        )))
    } else {
        None
    }
}

/// What an `fmi2Component` points to.
#[repr(C)]
pub struct Component {
    /// [`COMPONENT_TAG`] while alive, 0 once freed.
    pub(crate) tag: u64,
    /// The instance.
    pub model: Model,
}

impl Component {
    /// A live component.
    pub fn new(model: Model) -> Self {
        Component {
            tag: COMPONENT_TAG,
            model,
        }
    }
}

/// A saved state of one of the models.
#[derive(Debug, Clone)]
pub enum StateData {
    /// A `RailVehicle` state.
    Vehicle(Box<vehicle::snapshot::Snapshot>),
    /// A `RailBridge` state.
    Bridge(Box<bridge::snapshot::Snapshot>),
}

impl StateData {
    /// The `modelIdentifier` of the model it belongs to.
    pub fn model_identifier(&self) -> &'static str {
        match self {
            StateData::Vehicle(_) => vehicle::MODEL_IDENTIFIER,
            StateData::Bridge(_) => bridge::MODEL_IDENTIFIER,
        }
    }

    /// Size of the serialized form, bytes.
    pub fn serialized_size(&self) -> usize {
        match self {
            StateData::Vehicle(s) => s.serialized_size(),
            StateData::Bridge(s) => s.serialized_size(),
        }
    }

    /// Writes the serialized form into `out` (cleared first).
    pub fn serialize_into(&self, out: &mut Vec<u8>) {
        match self {
            StateData::Vehicle(s) => s.serialize_into(out),
            StateData::Bridge(s) => s.serialize_into(out),
        }
    }
}

/// What an `fmi2FMUstate` points to.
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
