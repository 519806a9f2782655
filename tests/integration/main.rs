//! The integration tests of `railvib`, one module per subject, compiled as one test program.
//!
//! One program rather than one per file: each test program links the whole library and its
//! dependencies and instantiates their generics anew, so seventeen programs cost several
//! minutes of optimised compiling and linking per platform (Linux, Windows, aarch64) where one
//! costs a fraction of it. Tests are named `<module>::<test>`; run one subject with
//! `cargo test --release --test integration cosim::`. The step-cost guard stays a program of
//! its own (`tests/step_cost.rs`): it times the step and must run alone.

#[path = "../common/mod.rs"]
mod common;

mod bridge;
mod bridge_fmu;
mod bridge_track_fmu;
mod cli;
mod cosim;
mod cross_platform_state;
mod fmu_end_to_end;
mod fmu_threads;
mod frf_properties;
mod me_passage;
mod params_validation;
mod reference_frequencies;
mod ride_cli;
mod ride_findings;
mod ride_integration;
mod ride_time_domain;
mod ssp_tools;
mod symmetry;
mod track_fmu;
mod track_layer;
mod validation002;
