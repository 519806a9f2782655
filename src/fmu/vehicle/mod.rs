//! # RailVehicle: the vehicle–track model of the model layer
//!
//! * [`variables`] — the one table of variables (value reference, name, causality, …) from
//!   which both the instance and `modelDescription.xml` come;
//! * [`instance`] — one instance: parameters, the exact discrete-time simulation (the physics
//!   is [`crate::model`] and [`crate::linear`]), FMU states; implements
//!   [`crate::fmu::faces::ModelInstance`];
//! * [`continuous`] — the continuous-time face for Model Exchange: states, derivatives, event
//!   indicators, Jacobians and the `<ModelStructure>` dependencies;
//! * [`settings`] — the parameters and inputs an instance holds;
//! * `simulation` — the built model: state space, cached discretisations, the step's work
//!   space; `outputs` — its output map as the step kernel uses it;
//! * `access` — get and set by value reference;
//! * [`rates`] — the exact time derivatives of the outputs (`GetRealOutputDerivatives`);
//! * [`starts`] — the FMU parameter start values of a vehicle (`Params` → names and values);
//! * [`snapshot`] — the snapshot of an instance and its versioned byte layout;
//! * `generator` — the internal irregularity source (`irregularity_source = 1`).

mod access;
pub mod continuous;
mod generator;
pub mod instance;
pub mod outputs;
pub mod rates;
pub mod settings;
mod simulation;
pub mod snapshot;
pub mod starts;
pub mod variables;

use super::description::{unit, Capabilities, ModelInfo, UnitDef};

/// `modelIdentifier`: the name of the shared library in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "RailVehicle";

/// The GUID in `modelDescription.xml`, checked by `Instantiate`. Change it whenever the
/// variable table changes incompatibly (a value reference moves or changes meaning, or
/// variables are added: issue 6 added the external track's variables, issue 12 Model
/// Exchange's states and `eta_rate`).
pub const GUID: &str = "{2d66e6bb-af7a-4720-853e-499e6b4c4609}";

/// `<DefaultExperiment>`: start, stop, step (s).
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 10.0, 1e-3);

/// Every unit a variable uses.
pub const UNITS: &[UnitDef] = &[
    unit("1", 0, 0, 0, 0),
    unit("m", 0, 1, 0, 0),
    UnitDef {
        name: "m/s",
        kg: 0,
        m: 1,
        s: -1,
        rad: 0,
        display: &[("km/h", 3.6, 0.0)],
    },
    unit("m/s2", 0, 1, -2, 0),
    unit("rad", 0, 0, 0, 1),
    unit("rad/s", 0, 0, -1, 1),
    unit("rad/s2", 0, 0, -2, 1),
    unit("s", 0, 0, 1, 0),
    unit("Hz", 0, 0, -1, 0),
    unit("kg", 1, 0, 0, 0),
    unit("kg.m2", 1, 2, 0, 0),
    unit("N", 1, 1, -2, 0),
    unit("N/m", 1, 0, -2, 0),
    unit("N.s/m", 1, 0, -1, 0),
    unit("N.m2", 1, 3, -2, 0),
    unit("N.m/rad", 1, 2, -2, -1),
    unit("N.m.s/rad", 1, 2, -1, -1),
];

/// What `modelDescription.xml` says about RailVehicle besides its variables.
pub const INFO: ModelInfo = ModelInfo {
    model_name: MODEL_IDENTIFIER,
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    description: "Railway vehicle-track vertical dynamics: four-axle coach with flexible carbody \
                  and two suspension stages on rigid, elastic or external track (linear model, \
                  exact discretisation)",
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::description::check_units;

    #[test]
    fn every_unit_is_defined() {
        check_units(UNITS, &variables::variables()).unwrap();
    }
}
