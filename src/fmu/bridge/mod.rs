//! # RailBridge: a simply supported span under four moving loads, behind the shared plumbing
//!
//! The physics is [`crate::bridge`] (modal Euler–Bernoulli span, exact per-step
//! discretisation); this module is its FMU face:
//!
//! * [`variables`] — the one table of variables (inputs `force[j]`, `x_load[j]`; outputs
//!   `rail_z[j]`, `z_midspan`, `acc_midspan`, `acc_midspan_en`, `theta_left`, `theta_right`; parameters `L`, `EI`, `mu`, `zeta`, `n_modes`);
//! * [`instance`] — one instance: parameters, the modal state and its exact step, FMU states;
//!   implements [`crate::fmu::faces::ModelInstance`];
//! * [`layer`] — the track layer (`track_layer` = 1, 2): the ballasted track on the deck and
//!   on both approaches ([`crate::bridge::track_on_span`]), with 2 carrying the wheelsets
//!   ([`crate::track::wheelsets`]); Co-Simulation only;
//! * [`continuous`] — the continuous-time face for Model Exchange: modal states, derivatives,
//!   the `<ModelStructure>` dependencies;
//! * [`starts`] — the FMU parameter start values of a span (`BridgeParams` → names and values);
//! * [`snapshot`] — the snapshot of an instance and its versioned byte layout; [`states`] — how
//!   an instance fills and restores it.
//!
//! Coupling with RailVehicle (`track_model = 5`): `wheel_load[j]` → `force[j]`,
//! `x_wheelset[j]` → `x_load[j]`, `rail_z[j]` → the vehicle's `rail_z[j]`. With
//! `track_layer = 2` the wheelsets ride on the track here and the vehicle is on the rigid
//! track (`track_model = 1`): its `wheel_load[j]` → `force[j]`, `x_wheelset[j]` →
//! `x_load[j]`, and `wheel_z[j]`, `wheel_zdot[j]` → its `eta[j]`, `eta_rate[j]`.

pub mod continuous;
pub mod instance;
pub mod layer;
pub mod settings;
pub mod snapshot;
pub mod starts;
pub mod states;
pub mod variables;

use super::description::{unit, Capabilities, ModelInfo, UnitDef};

/// `modelIdentifier`: the name of the shared library in `binaries/<platform>/` (the same
/// library as RailVehicle's, under this name).
pub const MODEL_IDENTIFIER: &str = "RailBridge";

/// The GUID in `modelDescription.xml`, checked by `Instantiate` (which creates a
/// RailBridge instance for it). Change it whenever the variable table changes incompatibly.
pub const GUID: &str = "{8fd8decf-b959-4d9e-b2e5-9a084fcf6ebd}";

/// `<DefaultExperiment>`: start, stop, step (s).
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 5.0, 1e-3);

/// Every unit a variable uses.
pub const UNITS: &[UnitDef] = &[
    unit("1", 0, 0, 0, 0),
    unit("m", 0, 1, 0, 0),
    unit("m/s", 0, 1, -1, 0),
    unit("m/s2", 0, 1, -2, 0),
    unit("rad", 0, 0, 0, 1),
    unit("s", 0, 0, 1, 0),
    unit("kg", 1, 0, 0, 0),
    unit("kg/m", 1, -1, 0, 0),
    unit("N", 1, 1, -2, 0),
    unit("N/m", 1, 0, -2, 0),
    unit("N.m2", 1, 3, -2, 0),
];

/// What `modelDescription.xml` says about RailBridge besides its variables.
pub const INFO: ModelInfo = ModelInfo {
    model_name: MODEL_IDENTIFIER,
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    description: "Simply supported Euler-Bernoulli bridge span under four moving axle loads \
                  (modal, sin(n*pi*x/L) modes with modal damping; exact discretisation of each \
                  mode with the modal force linear over a step)",
    units: UNITS,
    default_experiment: DEFAULT_EXPERIMENT,
    capabilities: Capabilities {
        can_interpolate_inputs: true,
        max_output_derivative_order: super::kinds::DECLARED_OUTPUT_DERIVATIVE_ORDER,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    },
    model_exchange: true,
};
