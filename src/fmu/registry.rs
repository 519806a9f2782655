//! Which models this one library serves: [`MODELS`], every model's `modelIdentifier` and GUID;
//! [`instantiate`] creates the model whose GUID an importer gives (the same shared library is
//! shipped in each FMU under that FMU's `modelIdentifier`); [`Model`], an enum with one variant
//! per model, each holding that model's instance (their saved states are
//! [`super::state::StateData`]). What the C pointers point to is each edition's business (`crate::fmi2::component`,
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
