//! One of the models' saved states ([`StateData`]): what an FMU-state pointer of either
//! edition holds, and its serialized size and bytes.

use super::{bridge, track, vehicle};

/// A saved state of one of the models.
#[derive(Debug, Clone)]
pub enum StateData {
    /// A `RailVehicle` state.
    Vehicle(Box<vehicle::snapshot::Snapshot>),
    /// A `RailBridge` state.
    Bridge(Box<bridge::snapshot::Snapshot>),
    /// A `RailTrack` state.
    Track(Box<track::snapshot::Snapshot>),
}

impl StateData {
    /// The `modelIdentifier` of the model it belongs to.
    pub fn model_identifier(&self) -> &'static str {
        match self {
            StateData::Vehicle(_) => vehicle::MODEL_IDENTIFIER,
            StateData::Bridge(s) => s.variant.model_identifier(),
            StateData::Track(_) => track::MODEL_IDENTIFIER,
        }
    }

    /// Size of the serialized form, bytes.
    pub fn serialized_size(&self) -> usize {
        match self {
            StateData::Vehicle(s) => s.serialized_size(),
            StateData::Bridge(s) => s.serialized_size(),
            StateData::Track(s) => s.serialized_size(),
        }
    }

    /// Writes the serialized form into `out` (cleared first).
    pub fn serialize_into(&self, out: &mut Vec<u8>) {
        match self {
            StateData::Vehicle(s) => s.serialize_into(out),
            StateData::Bridge(s) => s.serialize_into(out),
            StateData::Track(s) => s.serialize_into(out),
        }
    }
}
