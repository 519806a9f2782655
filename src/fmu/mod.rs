//! # The model layer of the FMUs (`RailVehicle`, `RailBridge`, `RailTrack`), free of any FMI edition
//!
//! Each model states here, once, its variable table, parameters, exact Co-Simulation step,
//! continuous-time face, output and directional derivatives and snapshots; the FMI 2.0 and 3.0
//! rooms ([`crate::fmi2`], [`crate::fmi3`]) are thin C faces over it, each with its own state
//! table written from its own standard. Nothing here names an FMI edition: calls are named by
//! tokens that each edition's logger turns into its own function names ([`log`]).
//!
//! **Shared by every model:**
//!
//! * [`kinds`] — the words: [`kinds::Mode`], [`kinds::Status`], [`kinds::Failure`],
//!   [`kinds::Call`], [`kinds::Interface`];
//! * [`base`] — the [`base::Core`] every instance carries (interface, logger, mode, time) with
//!   the operations no model changes;
//! * [`faces`] — the traits a model implements, one per face: [`faces::Variables`],
//!   [`faces::DiscreteStep`], [`faces::ContinuousTime`], [`faces::Derivatives`],
//!   [`faces::Snapshots`], and [`faces::ModelInstance`] over them;
//! * [`continuous`] — the continuous-time calls' argument checks, the same for every model;
//! * [`registry`] — the models this library serves (GUID dispatch); [`state`] — their saved
//!   states;
//! * [`log`] — logging through the importer's logger ([`log::LogTarget`]), log categories;
//! * [`variable`] — causality, variability, types, the generic variable table and its index;
//! * [`description`] — what `modelDescription.xml` says besides the variables, as data;
//! * [`state_bytes`] — checksums and the byte reader of serialized FMU states.
//!
//! **Per model:**
//!
//! * [`vehicle`] — `RailVehicle`, the vehicle–track model ([`crate::model`],
//!   [`crate::linear`]): its variables, instance (settings, the exact Co-Simulation step),
//!   continuous (the Model-Exchange face), snapshot;
//! * [`bridge`] — `RailBridge`, the simply supported span ([`crate::bridge`]): the same parts;
//! * [`track`] — `RailTrack`, the plain line ([`crate::track`]): Co-Simulation only;
//! * [`moving_loads`] — the moving-load interface RailBridge and RailTrack share (`force[j]`,
//!   `x_load[j]` → `rail_z[j]`).
//!
//! A model's physics (its state space, output map, modal step) is built once and serves both
//! interfaces and both editions. The library keeps no global mutable state: any number of
//! instances of either model may live in one process (on any threads, one thread per instance
//! at a time).

pub mod base;
pub mod bridge;
pub mod continuous;
pub mod description;
pub mod faces;
pub mod kinds;
pub mod log;
pub mod moving_loads;
pub mod registry;
pub mod state;
pub mod state_bytes;
pub mod track;
pub mod variable;
pub mod vehicle;

/// Version of the crate the FMUs are built from.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
