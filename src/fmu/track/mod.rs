//! # RailTrack: the plain line — a rail on pads, sleepers, ballast and subgrade under moving loads
//!
//! The physics is [`crate::track`] (the rail as a finite element beam on Zhai's discrete
//! support chain, Newmark's average-acceleration rule); this module is its FMU face, with
//! RailBridge's moving-load interface ([`crate::fmu::moving_loads`]):
//!
//! * [`variables`] — the one table of variables (inputs `force[j]`, `x_load[j]`; outputs
//!   `rail_z[j]`; parameters: the track preset, its length and mesh, the internal step, the
//!   support variations);
//! * [`settings`] — the parameters as an instance holds them, and the track they build;
//! * [`instance`] — one instance: the track, its state and the Co-Simulation step, FMU
//!   states; implements [`crate::fmu::faces::ModelInstance`];
//! * [`snapshot`] — the snapshot of an instance and its versioned byte layout.
//!
//! RailTrack is a Co-Simulation FMU only: its rail elements' modes reach tens of kHz, which
//! an importer's explicit integrator could not follow, and no Model-Exchange importer has
//! run it (`fmi2Instantiate` with fmi2ModelExchange and `fmi3InstantiateModelExchange`
//! refuse it, and modelDescription.xml declares no `<ModelExchange>`).
//!
//! Coupling with RailVehicle (`track_model = 5`): `wheel_load[j]` → `force[j]`,
//! `x_wheelset[j]` → `x_load[j]`, `rail_z[j]` → the vehicle's `rail_z[j]`, as with RailBridge.

pub mod instance;
pub mod settings;
pub mod snapshot;
pub mod variables;

use super::description::{unit, Capabilities, ModelInfo, UnitDef};

/// `modelIdentifier`: the name of the shared library in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "RailTrack";

/// The GUID in `modelDescription.xml`, checked by `Instantiate`. Change it whenever the
/// variable table changes incompatibly.
pub const GUID: &str = "{5e1f0d5c-7a61-4c2e-b6a4-3f0c9d2e8b17}";

/// `<DefaultExperiment>`: start, stop, step (s).
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 1.0, 1e-5);

/// Every unit a variable uses.
pub const UNITS: &[UnitDef] = &[
    unit("1", 0, 0, 0, 0),
    unit("s", 0, 0, 1, 0),
    unit("m", 0, 1, 0, 0),
    unit("N", 1, 1, -2, 0),
];

/// What `modelDescription.xml` says about RailTrack besides its variables.
pub const INFO: ModelInfo = ModelInfo {
    model_name: MODEL_IDENTIFIER,
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    description: "Ballasted track under moving axle loads: the rail as a finite element beam \
                  (Timoshenko or Euler-Bernoulli) on discrete rail pads, sleepers, ballast \
                  masses and subgrade (Zhai's model), pinned at both ends; Newmark's \
                  average-acceleration rule; stiffness transition, soft spot and hanging \
                  sleeper as parameters",
    units: UNITS,
    default_experiment: DEFAULT_EXPERIMENT,
    capabilities: Capabilities {
        can_interpolate_inputs: true,
        max_output_derivative_order: super::kinds::DECLARED_OUTPUT_DERIVATIVE_ORDER,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    },
    model_exchange: false,
};
