//! Helpers shared by the integration tests (each test file uses some of them).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// Runs the `railvib` binary; returns (success, stdout, stderr).
pub fn railvib(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_railvib"))
        .args(args)
        .output()
        .expect("railvib runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[path = "fmus.rs"]
mod fmus;

pub use fmus::fmu_dir;

/// `fmu_dir()/name`, which `cargo run --release -p fmu-build` must have built (scripts/test.sh
/// does): without it the test program stops at once with one line saying so ([`fmus::require`]).
pub fn built(name: &str) -> PathBuf {
    fmus::require(name)
}

/// The library loaded instead of the archive's `binaries/<platform>/` on a platform the FMI
/// 2.0 archives have no folder for: on aarch64 Linux, the aarch64 build that fmu-build wrote to
/// `fmu_dir()/binaries/aarch64-linux/librailvib.so` (it ships in the FMI 3.0 FMUs only).
pub fn foreign_binary() -> Option<PathBuf> {
    cfg!(all(target_os = "linux", target_arch = "aarch64"))
        .then(|| built("binaries/aarch64-linux/librailvib.so"))
}

/// Opens `fmu_dir()/name` through the project's importer, with [`foreign_binary`] if any.
pub fn open_fmu(name: &str) -> fmi_harness::Fmu {
    let path = built(name);
    match foreign_binary() {
        Some(lib) => fmi_harness::Fmu::open_with_binary(&path, &lib),
        None => fmi_harness::Fmu::open(&path),
    }
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The packaged FMU, `$CARGO_TARGET_DIR/fmu/RailVehicle.fmu` (default `target/`), built by
/// `cargo run --release -p fmu-build` (scripts/test.sh builds it before the tests).
pub fn fmu() -> fmi_harness::Fmu {
    open_fmu("RailVehicle.fmu")
}

/// The bridge FMU, `$CARGO_TARGET_DIR/fmu/RailBridge.fmu`, built with the vehicle FMU.
pub fn bridge_fmu() -> fmi_harness::Fmu {
    open_fmu("RailBridge.fmu")
}

/// The vehicle–bridge SSP package, `$CARGO_TARGET_DIR/fmu/VehicleBridge.ssp`.
pub fn ssp() -> PathBuf {
    built("VehicleBridge.ssp")
}

/// The axle offsets (m behind the train's first axle) of `coaches` seed001 coaches of
/// length `d`: per coach 0, 2a_b, 2a_c, 2a_c + 2a_b (the vehicle's wheelset positions).
pub fn train_offsets(coaches: usize, d: f64) -> Vec<f64> {
    let s = railvib::params::Params::default().wheelset_positions();
    (0..coaches)
        .flat_map(|c| (0..4).map(move |j| c as f64 * d + s[0] - s[j]))
        .collect()
}
