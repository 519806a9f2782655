//! Holds only integration tests that load the FMUs with the independent `fmi` crate, so a
//! second importer's model-description parser and bindings check them besides the project's own
//! harness and fmpy: `tests/fmi_crate.rs` the FMI 2.0 RailVehicle (fmi 0.8), `tests/fmi3_crate.rs`
//! the FMI 3.0 editions of both FMUs against their FMI 2.0 editions and Model Exchange against
//! Co-Simulation (fmi 0.5.0, the newest release that parses them; see that file's header), and
//! `tests/fmi08_rejects_fmi3.rs` that fmi 0.8 still cannot.
