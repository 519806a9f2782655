//! fmi 0.8.0, the newest release (tests/fmi_crate.rs uses it for FMI 2.0), still rejects both
//! FMI 3.0 editions for the `unit` of their Float64 variables, which the FMI 3.0 schema allows
//! (fmpy's validate_fmu finds nothing wrong with them); tests/fmi3_crate.rs therefore drives
//! them with fmi 0.5.0. A binary of its own: fmi-sys 0.5 and 0.6 both define the C symbol
//! `callback_log`, so fmi 0.5.0 and 0.8.0 with `fmi3` cannot link into one test binary.

use std::path::PathBuf;

#[path = "../../common/fmus.rs"]
mod fmus;

/// Where fmu-build wrote it: `$CARGO_TARGET_DIR/fmu/rel`, else the workspace's `target/fmu/rel`.
fn fmu_path(rel: &str) -> PathBuf {
    fmus::require(rel)
}

/// Once a release parses the FMI 3.0 editions, this fails: move tests/fmi3_crate.rs to it, and
/// test fmi3GetOutputDerivatives, which 0.5.0 lacks.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi_0_8_still_rejects_the_fmi3_editions() {
    for model in ["RailVehicle", "RailBridge"] {
        let r: Result<fmi::fmi3::import::Fmi3Import, _> =
            fmi::import::from_path(fmu_path(&format!("fmi3/{model}.fmu")));
        let e = r.expect_err("fmi 0.8 now imports the FMI 3.0 edition: move these tests to it");
        let msg = format!("{e:?}");
        assert!(
            msg.contains(r#"UnknownField { name: "FmiFloat64", field: "unit" }"#),
            "{model}: {msg}"
        );
    }
}
