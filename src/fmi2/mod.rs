//! # The FMI 2.0 interfaces, Co-Simulation and Model Exchange (`RailVehicle.fmu`, `RailBridge.fmu`)
//!
//! One shared library serves both models; it is shipped in each FMU under that FMU's
//! `modelIdentifier`, and `fmi2Instantiate` creates the model whose GUID it is given. This
//! room holds only what is FMI 2.0's, over the model layer ([`crate::fmu`]), as the
//! Modelica Association's Reference-FMUs keep one `fmi2Functions.c` over their models:
//!
//! * [`types`] — the `repr(C)` FMI 2.0 types, written from the standard;
//! * [`functions`] — every FMI 2.0 common, Co-Simulation and Model-Exchange function, `#[no_mangle]
//!   extern "C"`, thin wrappers that check pointers and the call sequence, catch panics and
//!   call the model layer;
//! * [`state_table`] — FMI 2.0's own state table: in which state each function may be called;
//! * [`modes`] — the mode changes and status queries that no model changes;
//! * [`component`] — what an `fmi2Component` points to;
//! * [`log`] — the importer's `fmi2CallbackLogger` as the model layer's log target, FMI 2.0's
//!   names;
//! * [`model_description`] — writes FMI 2.0's `modelDescription.xml` from a model's
//!   description and variable table.
//!
//! Nothing here imports [`crate::fmi3`]: what both editions need is in the model layer or in
//! [`crate::c_abi`].

pub mod component;
pub mod functions;
pub mod log;
pub mod model_description;
pub mod modes;
pub mod state_table;
pub mod types;

#[cfg(test)]
mod bridge_tests;
#[cfg(test)]
mod conformance_tests;
#[cfg(test)]
mod model_exchange_tests;
#[cfg(test)]
pub(crate) mod test_fmu;
#[cfg(test)]
mod tests;

use crate::fmu::{bridge, track, vehicle};

/// RailVehicle's FMI 2.0 `modelDescription.xml` (checked in as
/// `modelDescription/modelDescription.xml`).
pub fn vehicle_model_description_xml() -> String {
    model_description::model_description_xml(
        &vehicle::INFO,
        &vehicle::variables::variables(),
        &vehicle::continuous::structure(),
    )
}

/// RailBridge's FMI 2.0 `modelDescription.xml` (checked in as
/// `modelDescription/RailBridge/modelDescription.xml`).
pub fn bridge_model_description_xml() -> String {
    bridge_variant_model_description_xml(bridge::Variant::Deck)
}

/// RailBridgeTrack's FMI 2.0 `modelDescription.xml` (checked in as
/// `modelDescription/RailBridgeTrack/modelDescription.xml`).
pub fn bridge_track_model_description_xml() -> String {
    bridge_variant_model_description_xml(bridge::Variant::Track)
}

/// The FMI 2.0 `modelDescription.xml` of one of the bridge model's FMUs.
fn bridge_variant_model_description_xml(b: bridge::Variant) -> String {
    model_description::model_description_xml(
        b.info(),
        &b.variables(),
        &bridge::continuous::structure(),
    )
}

/// RailTrack's FMI 2.0 `modelDescription.xml` (checked in as
/// `modelDescription/RailTrack/modelDescription.xml`).
pub fn track_model_description_xml() -> String {
    model_description::model_description_xml(
        &track::INFO,
        &track::variables::variables(),
        &track::variables::structure(),
    )
}

#[cfg(test)]
mod checked_in {
    /// The checked-in files are what the code generates (`cargo run -p fmu-build --release`
    /// rewrites them).
    #[test]
    fn checked_in_model_descriptions_are_current() {
        for (file, xml) in [
            (
                "modelDescription.xml",
                super::vehicle_model_description_xml(),
            ),
            (
                "RailBridge/modelDescription.xml",
                super::bridge_model_description_xml(),
            ),
            (
                "RailBridgeTrack/modelDescription.xml",
                super::bridge_track_model_description_xml(),
            ),
            (
                "RailTrack/modelDescription.xml",
                super::track_model_description_xml(),
            ),
        ] {
            let path = format!("{}/modelDescription/{file}", env!("CARGO_MANIFEST_DIR"));
            let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                on_disk == xml,
                "modelDescription/{file} is out of date: run `cargo run -p fmu-build --release`"
            );
        }
    }
}
