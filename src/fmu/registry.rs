//! Which models this one library serves: [`MODELS`], every model's `modelIdentifier` and GUID;
//! [`instantiate`] creates the model whose GUID an importer gives (the same shared library is
//! shipped in each FMU under that FMU's `modelIdentifier`); [`Model`], an enum with one variant
//! per model, each holding that model's instance, and [`StateData`], one of the models' saved
//! states. What the C pointers point to is each edition's business (`crate::fmi2::component`,
//! `crate::fmi3::instance`).

use super::base::Interface;
use super::faces::ModelInstance;
use super::log::LogTarget;
use super::{bridge, vehicle};
use std::ffi::CString;

/// (modelIdentifier, GUID) of every model the library serves.
pub const MODELS: [(&str, &str); 2] = [
    (vehicle::MODEL_IDENTIFIER, vehicle::GUID),
    (bridge::MODEL_IDENTIFIER, bridge::GUID),
];

/// The instance of one of the models.
pub enum Model {
    /// `RailVehicle`.
    Vehicle(Box<vehicle::instance::Instance>),
    /// `RailBridge`.
    Bridge(Box<bridge::instance::Instance>),
}

impl Model {
    /// The instance as the editions see it.
    pub fn slave(&mut self) -> &mut dyn ModelInstance {
        match self {
            Model::Vehicle(i) => i.as_mut(),
            Model::Bridge(i) => i.as_mut(),
        }
    }

    /// The instance, shared.
    pub fn slave_ref(&self) -> &dyn ModelInstance {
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
    target: Box<dyn LogTarget>,
    logging_on: bool,
) -> Option<Model> {
    if guid == vehicle::GUID.as_bytes() {
        Some(Model::Vehicle(Box::new(
            vehicle::instance::Instance::with_interface(interface, name, target, logging_on),
        )))
    } else if guid == bridge::GUID.as_bytes() {
        Some(Model::Bridge(Box::new(
            bridge::instance::Instance::with_interface(interface, name, target, logging_on),
        )))
    } else {
        None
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
