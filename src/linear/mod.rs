//! Analyses of the assembled linear system M q̈ + C q̇ + K q = K_u u + C_u u̇.
//!
//! * [`SecondOrder`] — the matrices, assembled from a [`Model`](crate::model::Model)'s
//!   elements by the model layer ([`crate::model::SecondOrder`], re-exported here);
//! * [`frf`] — frequency response with the wheelset time delays (geometric filtering);
//! * [`modes`] — damped and undamped eigenmodes, labelled by their dominant motion;
//! * [`statespace`] — first-order form and its exact discretisation (for the FMU);
//! * [`symmetry`] — the symmetric/antisymmetric decomposition (000 Table 2).

pub mod frf;
pub mod modes;
pub mod statespace;
pub mod symmetry;

pub use crate::model::SecondOrder;
