//! The RailVehicle FMU loaded, initialised and stepped by the `fmi` crate (an importer we did
//! not write), and compared with the project's own harness on the same call sequence.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;

fn fmu_path() -> PathBuf {
    // Where fmu-build wrote it: $CARGO_TARGET_DIR/fmu, else the workspace's target/fmu.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let p = target.join("fmu/RailVehicle.fmu");
    assert!(
        p.exists(),
        "{} is missing: build it with `cargo run --release -p fmu-build` (scripts/test.sh does)",
        p.display()
    );
    p
}

const STEPS: usize = 2000;
const H: f64 = 1e-3;

#[test]
fn fmi_crate_loads_steps_and_agrees_with_our_harness() {
    let path = fmu_path();
    let import: Fmi2Import = fmi::import::from_path(&path).expect("the fmi crate imports the FMU");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "RailVehicle");
    let cs = md.co_simulation.as_ref().expect("a Co-Simulation FMU");
    assert_eq!(cs.model_identifier, "RailVehicle");
    let vr = |name: &str| {
        md.model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name}"))
            .value_reference
    };
    let (vr_src, vr_acc, vr_zc) = (vr("irregularity_source"), vr("acc_centre"), vr("z_c"));

    let mut inst = import
        .instantiate_cs("second-importer", false, true)
        .expect("instantiates");
    assert_eq!(inst.get_version(), "2.0");
    assert_eq!(inst.get_types_platform(), "default");
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.set_integer(&[vr_src], &[1])
        .expect("internal irregularity generator on");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    let mut theirs = Vec::with_capacity(STEPS);
    let mut out = [0.0; 2];
    for k in 0..STEPS {
        inst.do_step(k as f64 * H, H, true).expect("step");
        inst.get_real(&[vr_acc, vr_zc], &mut out).expect("get");
        assert!(out.iter().all(|v| v.is_finite()));
        theirs.push(out);
    }
    inst.terminate().expect("terminate");
    let rms = (theirs
        .iter()
        .skip(STEPS / 2)
        .map(|o| o[0] * o[0])
        .sum::<f64>()
        / (STEPS / 2) as f64)
        .sqrt();
    assert!(rms > 1e-3, "the generator rides a rough track: rms {rms}");

    // The same sequence through our own importer gives bit-identical numbers.
    let fmu = fmi_harness::Fmu::open(&path).expect("harness opens the FMU");
    let ours = fmu.instantiate("harness", false).expect("instantiate");
    assert_eq!(
        ours.setup_experiment(None, 0.0, None),
        fmi_harness::Status::Ok
    );
    assert_eq!(ours.set_integer(&[vr_src], &[1]), fmi_harness::Status::Ok);
    assert_eq!(ours.enter_initialization_mode(), fmi_harness::Status::Ok);
    assert_eq!(ours.exit_initialization_mode(), fmi_harness::Status::Ok);
    for (k, o) in theirs.iter().enumerate() {
        assert_eq!(ours.do_step(k as f64 * H, H, true), fmi_harness::Status::Ok);
        let v = ours.get_real(&[vr_acc, vr_zc]).unwrap();
        assert_eq!(v[0].to_bits(), o[0].to_bits(), "step {k}");
        assert_eq!(v[1].to_bits(), o[1].to_bits(), "step {k}");
    }
}
