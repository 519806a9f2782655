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
//! The one model is shipped as two FMUs, [`Variant`]s that differ only in their defaults:
//! `RailBridge` (the loads on the deck, Co-Simulation and Model Exchange) and
//! `RailBridgeTrack` (the track layer with the wheelsets on, `track_layer = 2`, Co-Simulation
//! only: Model Exchange cannot carry the layer, so an FMU declaring both could not have it on
//! by default).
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
use super::variable::{Extras, Type};
use settings::Settings;
use variables::{LayerReal, VarKind, LAYER_WHEELS};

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

/// `RailBridgeTrack`'s `modelIdentifier`: the same library again, under this name.
pub const TRACK_MODEL_IDENTIFIER: &str = "RailBridgeTrack";

/// `RailBridgeTrack`'s GUID (FMI 2.0).
pub const TRACK_GUID: &str = "{9524a421-89b3-48ea-aa80-1c9de46b1671}";

/// `RailBridgeTrack`'s `instantiationToken` (FMI 3.0).
pub const TRACK_INSTANTIATION_TOKEN: &str = "{f4dee8af-e7b8-4fa3-a080-9e235ea45adf}";

/// `RailBridgeTrack`'s internal step by default, s: with the wheelsets on the track, the wheel
/// loads at 10 µs are within 1 % of their dynamic peak (`h_max`'s description) and a coach's
/// passage within 0.01 % of the monolithic model at 10 µs (docs/track.md).
pub const TRACK_H_MAX: f64 = 1e-5;

/// What `modelDescription.xml` says about RailBridgeTrack besides its variables.
pub const TRACK_INFO: ModelInfo = ModelInfo {
    model_name: TRACK_MODEL_IDENTIFIER,
    model_identifier: TRACK_MODEL_IDENTIFIER,
    guid: TRACK_GUID,
    description: "RailBridge with its track layer on by default: a ballasted track (rail on \
                  pads, sleepers, ballast) on a simply supported Euler-Bernoulli span and on both \
                  approaches, carrying the wheelsets of a vehicle on the rigid track \
                  (track_layer = 2); Co-Simulation only",
    units: UNITS,
    // One second: a coach at 200 km/h travels 56 m, the default track's length is 85 m.
    default_experiment: (0.0, 1.0, 1e-3),
    capabilities: INFO.capabilities,
    model_exchange: false,
};

/// The two FMUs of the bridge model: the same variables, equations and step; their own name,
/// GUID and defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// `RailBridge`: the loads on the deck by default (`track_layer` = 0).
    Deck,
    /// `RailBridgeTrack`: the track layer with the wheelsets by default (`track_layer` = 2,
    /// `h_max` = [`TRACK_H_MAX`]); Co-Simulation only.
    Track,
}

impl Variant {
    /// Both, RailBridge first.
    pub const ALL: [Variant; 2] = [Variant::Deck, Variant::Track];

    /// The FMU's description besides its variables.
    pub fn info(self) -> &'static ModelInfo {
        match self {
            Variant::Deck => &INFO,
            Variant::Track => &TRACK_INFO,
        }
    }

    /// `modelIdentifier`.
    pub fn model_identifier(self) -> &'static str {
        self.info().model_identifier
    }

    /// The FMI 2.0 GUID.
    pub fn guid(self) -> &'static str {
        self.info().guid
    }

    /// The FMI 3.0 `instantiationToken`.
    pub fn instantiation_token(self) -> &'static str {
        match self {
            Variant::Deck => variables::INSTANTIATION_TOKEN,
            Variant::Track => TRACK_INSTANTIATION_TOKEN,
        }
    }

    /// The parameters an instance starts with (and returns to at `Reset`).
    pub fn settings(self) -> Settings {
        match self {
            Variant::Deck => Settings::default(),
            Variant::Track => {
                let mut s = Settings {
                    track_layer: LAYER_WHEELS,
                    ..Settings::default()
                };
                s.layer_reals[LayerReal::HMax as usize] = TRACK_H_MAX;
                s
            }
        }
    }

    /// The variable table, its parameters' start values those of [`Variant::settings`].
    pub fn variables(self) -> Vec<variables::Variable> {
        let mut table = variables::variables();
        let s = self.settings();
        for v in &mut table {
            match (v.kind, &mut v.ty) {
                (VarKind::TrackLayer, Type::Integer { start, .. }) => *start = s.track_layer,
                (VarKind::LayerReal(l), Type::Real { start, .. }) => {
                    *start = Some(s.layer_reals[l as usize]);
                }
                _ => {}
            }
        }
        table
    }

    /// What the FMI 3.0 edition declares beyond the table.
    pub fn extras(self) -> Extras {
        Extras {
            instantiation_token: self.instantiation_token(),
            ..variables::extras()
        }
    }
}
