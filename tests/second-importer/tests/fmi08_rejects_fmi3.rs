//! fmi 0.8.0, the newest release (tests/fmi_crate.rs uses it for FMI 2.0), still rejects both
//! FMI 3.0 editions for the `unit` of their Float64 variables, which the FMI 3.0 schema allows
//! (fmpy's validate_fmu finds nothing wrong with them); tests/fmi3_crate.rs therefore drives
//! them with fmi 0.5.0. A binary of its own: fmi-sys 0.5 and 0.6 both define the C symbol
//! `callback_log`, so fmi 0.5.0 and 0.8.0 with `fmi3` cannot link into one test binary.

use std::path::PathBuf;

fn fmu_path(rel: &str) -> PathBuf {
    // Where fmu-build wrote it: $CARGO_TARGET_DIR/fmu, else the workspace's target/fmu.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let p = target.join("fmu").join(rel);
    assert!(
        p.exists(),
        "{} is missing: build it with `cargo run --release -p fmu-build` (scripts/test.sh does)",
        p.display()
    );
    p
}

/// Once a release parses the FMI 3.0 editions, this fails: move tests/fmi3_crate.rs to it, and
/// test fmi3GetOutputDerivatives, which 0.5.0 lacks.
#[test]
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
