//! Which models this one library serves: [`MODELS`], every model's `modelIdentifier` and GUID;
//! [`instantiate`] creates the model whose GUID an importer gives (the same shared library is
//! shipped in each FMU under that FMU's `modelIdentifier`); [`Model`], an enum with one variant
//! per model, each holding that model's instance (their saved states are
//! [`super::state::StateData`]). What the C pointers point to is each edition's business (`crate::fmi2::component`,
//! `crate::fmi3::instance`).

use super::base::Interface;
use super::faces::ModelInstance;
use super::log::LogTarget;
use super::{bridge, track, vehicle};
use std::ffi::CString;

/// (modelIdentifier, GUID) of every FMU the library serves (RailBridgeTrack is RailBridge's
/// model with other defaults, [`bridge::Variant`]).
pub const MODELS: [(&str, &str); 4] = [
    (vehicle::MODEL_IDENTIFIER, vehicle::GUID),
    (bridge::MODEL_IDENTIFIER, bridge::GUID),
    (bridge::TRACK_MODEL_IDENTIFIER, bridge::TRACK_GUID),
    (track::MODEL_IDENTIFIER, track::GUID),
];

/// The instance of one of the models.
pub enum Model {
    /// `RailVehicle`.
    Vehicle(Box<vehicle::instance::Instance>),
    /// `RailBridge` or `RailBridgeTrack`.
    Bridge(Box<bridge::instance::Instance>),
    /// `RailTrack`.
    Track(Box<track::instance::Instance>),
}

impl Model {
    /// The instance as the editions see it.
    pub fn slave(&mut self) -> &mut dyn ModelInstance {
        match self {
            Model::Vehicle(i) => i.as_mut(),
            Model::Bridge(i) => i.as_mut(),
            Model::Track(i) => i.as_mut(),
        }
    }

    /// The instance, shared.
    pub fn slave_ref(&self) -> &dyn ModelInstance {
        match self {
            Model::Vehicle(i) => i.as_ref(),
            Model::Bridge(i) => i.as_ref(),
            Model::Track(i) => i.as_ref(),
        }
    }

    /// The model's `modelIdentifier`.
    pub fn model_identifier(&self) -> &'static str {
        match self {
            Model::Vehicle(_) => vehicle::MODEL_IDENTIFIER,
            Model::Bridge(i) => i.model_identifier(),
            Model::Track(_) => track::MODEL_IDENTIFIER,
        }
    }
}

/// A new instance of the model with this GUID for the interface; for an unknown GUID, or a
/// model without that interface, the message (`f` names the call).
pub fn instantiate(
    f: &str,
    guid: &[u8],
    interface: Interface,
    name: CString,
    target: Box<dyn LogTarget>,
    logging_on: bool,
) -> Result<Model, String> {
    if guid == vehicle::GUID.as_bytes() {
        Ok(Model::Vehicle(Box::new(
            vehicle::instance::Instance::with_interface(interface, name, target, logging_on),
        )))
    } else if let Some(variant) = bridge::Variant::ALL
        .into_iter()
        .find(|v| guid == v.guid().as_bytes())
    {
        if variant == bridge::Variant::Track && interface != Interface::CoSimulation {
            return Err(format!(
                "{f}: RailBridgeTrack is a Co-Simulation FMU only (its track layer, on by \
                 default, has thousands of stiff coordinates, which no Model Exchange solver \
                 steps over; modelDescription.xml declares no ModelExchange): instantiate it for \
                 Co-Simulation, or RailBridge for Model Exchange"
            ));
        }
        Ok(Model::Bridge(Box::new(
            bridge::instance::Instance::with_interface(
                variant, interface, name, target, logging_on,
            ),
        )))
    } else if guid == track::GUID.as_bytes() {
        if interface != Interface::CoSimulation {
            return Err(format!(
                "{f}: RailTrack is a Co-Simulation FMU only (modelDescription.xml declares no \
                 ModelExchange): instantiate it for Co-Simulation"
            ));
        }
        Ok(Model::Track(Box::new(track::instance::Instance::new(
            name, target, logging_on,
        ))))
    } else {
        let given = String::from_utf8_lossy(guid);
        let known: Vec<String> = MODELS.iter().map(|(id, g)| format!("{id} {g}")).collect();
        Err(format!(
            "{f}: GUID {given} does not match the GUID of any model of this library ({})",
            known.join(", ")
        ))
    }
}
