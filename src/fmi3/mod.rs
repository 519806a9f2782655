//! # The FMI 3.0 interfaces, Co-Simulation and Model Exchange (`fmi3/RailVehicle.fmu`, `fmi3/RailBridge.fmu`)
//!
//! The same shared library as FMI 2.0 ([`crate::fmi2`], a sibling: neither imports the other)
//! also exports every `fmi3*` function, so one binary per platform serves both editions of
//! both FMUs. Nothing of a model is written here: an FMI 3.0 instance is one of the model
//! layer's instances ([`crate::fmu::faces::ModelInstance`]: exact step, states, derivatives,
//! snapshots) seen through its [`variables::View`], which adds FMI 3.0's arrays, enumerations
//! and `time` to the model's one variable table.
//!
//! * [`types`] — the C types of `fmi3PlatformTypes.h` / `fmi3FunctionTypes.h` used here;
//! * [`functions`] — every function of `fmi3Functions.h`, thin wrappers;
//! * [`state_table`] — FMI 3.0's own state table: in which state each function may be called;
//! * [`log`] — the importer's `fmi3LogMessageCallback` as the model layer's log target, FMI
//!   3.0's names;
//! * [`instance`] — [`instance::Instance3`], the translation of FMI 3.0's calls;
//! * [`variables`] — the FMI 3.0 view of a variable table;
//! * [`model_description`] — the FMI 3.0 `modelDescription.xml` from the same table.
//!
//! Co-Simulation in 3.0 has no `fmi2SetRealInputDerivatives` (the standard replaced it by
//! intermediate update, which this FMU does not need). Its input derivatives are inputs of
//! their own instead, declared as derivatives of the inputs (`der(rail_z)` with
//! `derivative="30"`, `der(rail_z,2)` with `derivative` = `der(rail_z)`'s value reference;
//! [`crate::fmu::variable::InputDerivative`]): the step integrates the same polynomial as the
//! 2.0 step after `fmi2SetRealInputDerivatives`, bit for bit; left at 0, the inputs are held.
//! Unlike 2.0's, they keep their values from step to step, as every input does.

pub mod functions;
pub mod instance;
pub mod log;
pub mod model_description;
pub mod state_table;
pub mod types;
pub mod variables;

#[cfg(test)]
mod conformance_tests;

use crate::fmu::{bridge, track, vehicle};
use std::sync::OnceLock;
use variables::View;

/// RailVehicle's FMI 3.0 variables (built once per process).
pub fn vehicle_view() -> &'static View {
    static VIEW: OnceLock<View> = OnceLock::new();
    VIEW.get_or_init(|| {
        View::new(
            &vehicle::variables::variables(),
            vehicle::variables::extras(),
        )
    })
}

/// RailBridge's FMI 3.0 variables (built once per process).
pub fn bridge_view() -> &'static View {
    static VIEW: OnceLock<View> = OnceLock::new();
    VIEW.get_or_init(|| View::new(&bridge::variables::variables(), bridge::variables::extras()))
}

/// RailBridgeTrack's FMI 3.0 variables (built once per process).
pub fn bridge_track_view() -> &'static View {
    static VIEW: OnceLock<View> = OnceLock::new();
    let b = bridge::Variant::Track;
    VIEW.get_or_init(|| View::new(&b.variables(), b.extras()))
}

/// RailTrack's FMI 3.0 variables (built once per process).
pub fn track_view() -> &'static View {
    static VIEW: OnceLock<View> = OnceLock::new();
    VIEW.get_or_init(|| View::new(&track::variables::variables(), track::variables::extras()))
}

/// RailVehicle's FMI 3.0 `modelDescription.xml` (checked in as
/// `modelDescription/fmi3/RailVehicle/modelDescription.xml`).
pub fn vehicle_model_description_xml() -> String {
    model_description::model_description_xml(
        &vehicle::INFO,
        &vehicle::variables::variables(),
        &vehicle::continuous::structure(),
        vehicle_view(),
        Some("wheel_load"),
    )
}

/// RailBridge's FMI 3.0 `modelDescription.xml` (checked in as
/// `modelDescription/fmi3/RailBridge/modelDescription.xml`).
pub fn bridge_model_description_xml() -> String {
    bridge_variant_model_description_xml(bridge::Variant::Deck, bridge_view())
}

/// RailBridgeTrack's FMI 3.0 `modelDescription.xml` (checked in as
/// `modelDescription/fmi3/RailBridgeTrack/modelDescription.xml`).
pub fn bridge_track_model_description_xml() -> String {
    bridge_variant_model_description_xml(bridge::Variant::Track, bridge_track_view())
}

/// The FMI 3.0 `modelDescription.xml` of one of the bridge model's FMUs, `view` its variables.
fn bridge_variant_model_description_xml(b: bridge::Variant, view: &View) -> String {
    model_description::model_description_xml(
        b.info(),
        &b.variables(),
        &bridge::continuous::structure(),
        view,
        None,
    )
}

/// RailTrack's FMI 3.0 `modelDescription.xml` (checked in as
/// `modelDescription/fmi3/RailTrack/modelDescription.xml`).
pub fn track_model_description_xml() -> String {
    model_description::model_description_xml(
        &track::INFO,
        &track::variables::variables(),
        &track::variables::structure(),
        track_view(),
        None,
    )
}
