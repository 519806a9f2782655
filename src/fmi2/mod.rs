//! # The FMI 2.0 interfaces, Co-Simulation and Model Exchange (`RailVehicle.fmu`, `RailBridge.fmu`)
//!
//! One shared library serves two FMUs; it is shipped in each under that FMU's
//! `modelIdentifier`, and `fmi2Instantiate` creates the model whose GUID it is given. As in the
//! Modelica Association's Reference-FMUs, the FMI plumbing is written once and each model
//! lives apart from it:
//!
//! **Shared, model-independent** (the C ABI and its rules):
//!
//! * [`types`] — the `repr(C)` FMI 2.0 types, written from the standard;
//! * [`functions`] — every FMI 2.0 common, Co-Simulation and Model-Exchange function, `#[no_mangle]
//!   extern "C"`, thin wrappers that check pointers, catch panics and call the instance's
//!   [`machine::Slave`] methods;
//! * [`component`] — the models this library serves (GUID dispatch), what an
//!   `fmi2Component` and an `fmi2FMUstate` point to;
//! * [`machine`] — the call-sequence state machines (Co-Simulation and Model Exchange), the
//!   [`machine::Core`] of every instance (interface, logger, state, time) with the functions no
//!   model changes, and the traits a model implements: [`machine::Slave`] (variables,
//!   initialisation, the exact step, FMU states) and [`machine::ContinuousTime`] (states,
//!   derivatives, events);
//! * [`model_exchange`] — the Model-Exchange functions no model changes (modes, event
//!   iteration, argument checks), over each model's continuous-time face in [`machine::Slave`];
//! * [`log`] — logging through the importer's callback, log categories;
//! * [`variable`] — causality, variability, types, the generic variable table and its index;
//! * [`model_description`] — writes `modelDescription.xml` from a model's
//!   [`model_description::ModelInfo`] and table;
//! * [`fmu_state`] — checksums and the byte reader of serialized FMU states.
//!
//! **Per model**:
//!
//! * [`vehicle`] — `RailVehicle`, the vehicle–track model ([`crate::model`], [`crate::linear`]):
//!   its variables, instance (settings, the exact Co-Simulation step), continuous (the
//!   Model-Exchange face), snapshot;
//! * [`bridge`] — `RailBridge`, the simply supported span ([`crate::bridge`]): the same parts.
//!
//! One place per interface (the C wrappers in [`functions`], the Model-Exchange sequence in
//! [`model_exchange`], the shared states in [`machine`]) and one per model (its folder); a
//! model's physics (its state space, output map, modal step) is built once and serves both
//! interfaces.
//!
//! The library keeps no global mutable state: any number of instances of either model may
//! live in one process (on any threads, one thread per instance at a time), and the library
//! may be loaded several times (once per FMU) and unloaded.
//!
//! For compatibility, [`variables`], [`GUID`] and [`MODEL_IDENTIFIER`] are RailVehicle's.

pub mod bridge;
pub mod component;
pub mod fmu_state;
pub mod functions;
pub mod log;
pub mod machine;
pub mod model_description;
pub mod model_exchange;
pub mod types;
pub mod variable;
pub mod vehicle;

#[cfg(test)]
mod model_exchange_tests;
#[cfg(test)]
pub(crate) mod test_fmu;
#[cfg(test)]
mod tests;

pub use vehicle::instance;
pub use vehicle::variables;
pub use vehicle::{GUID, MODEL_IDENTIFIER};

/// Version of the crate the FMUs are built from.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
