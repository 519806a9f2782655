//! # railvib — railway vehicle–track vertical dynamics
//!
//! A four-axle passenger coach with two suspension stages running at constant speed on a
//! track with vertical irregularities (seed papers 000–004 in `shared/seeds`):
//!
//! * [`params`] — the constants, presets per seed paper, validation;
//! * [`model`] — bodies, coordinates and spring–damper elements; one assembly routine gives
//!   M, C, K and the input matrices for every variant (rigid track 7 DOF, elastic track 15 DOF,
//!   suspended equipment, extended longitudinal 18/22 DOF); the free–free beam modes of the
//!   carbody;
//! * [`linear`] — analyses of the assembled linear system: eigenmodes with labels, frequency
//!   response with geometric filtering, state space and its exact discretisation;
//! * [`ride`] — track spectra and their time-domain synthesis, random response (PSD, RMS),
//!   ride-comfort indices (Sperling Wz, EN 12299 N_MV,z, ISO 2631 Wk), parameter studies;
//! * [`passage`] — the figures of a vehicle–bridge passage from its signals, their
//!   step-doubling error estimates, the EN 1990 A2 / EN 1991-2 checks, speed sweeps, and the
//!   summaries and plot data `railvib cosim` prints;
//! * [`track`] — the rail on discrete pads, sleepers, ballast and subgrade (finite elements,
//!   Zhai's support model), its receptance and its response to moving loads;
//! * [`math`] — elementary functions with the same bits on every platform (the FMUs' model
//!   code uses them);
//! * [`fmi2`] — the FMI 2.0 Co-Simulation C ABI over the model (the FMU `RailVehicle`).
//!
//! Sign conventions (used everywhere): x runs forwards along the carbody from its rear end;
//! bogie 1 and wheelset 1 lead. Vertical displacements are positive upwards. Pitch angles are
//! positive when the front rises: a point at longitudinal offset s from a body's centre moves
//! by z + s·θ. The carbody deflection is w(x,t) = z_c + (x − l_c/2)·θ_c + Σ X_n(x)·T_n.

pub mod bridge;
pub mod c_abi;
pub mod fmi2;
pub mod fmi3;
pub mod fmu;
pub mod linear;
pub mod math;
pub mod model;
pub mod params;
pub mod passage;
pub mod ride;
pub mod track;
pub mod xml;

#[cfg(test)]
mod edition_tests;
