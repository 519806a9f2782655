//! The RailVehicle FMU loaded, initialised and stepped by the `fmi` crate (an importer we did
//! not write), and compared with the project's own harness on the same call sequence.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;

#[path = "../../common/fmus.rs"]
mod fmus;

/// Where fmu-build wrote it: `$CARGO_TARGET_DIR/fmu`, else the workspace's `target/fmu`.
fn fmu_path() -> PathBuf {
    fmus::require("RailVehicle.fmu")
}

const STEPS: usize = 2000;
const H: f64 = 1e-3;

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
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

/// Model Exchange through the `fmi` crate: the FMU instantiated as ME, its derivatives
/// integrated by RK4 (h = 2 µs) under a held input, reach the state and outputs of the exact
/// Co-Simulation step (instantiated by the same crate) to 1e-7.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi_crate_drives_model_exchange_to_the_co_simulation_result() {
    use fmi::fmi2::instance::ModelExchange;
    use fmi::EventFlags;

    let path = fmu_path();
    let import: Fmi2Import = fmi::import::from_path(&path).expect("the fmi crate imports the FMU");
    let md = import.model_description();
    let me_md = md.model_exchange.as_ref().expect("a Model-Exchange FMU");
    assert_eq!(me_md.model_identifier, "RailVehicle");
    let vr = |name: &str| {
        md.model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name}"))
            .value_reference
    };
    let eta: Vec<u32> = (1..=4).map(|j| vr(&format!("eta[{j}]"))).collect();
    let outs = [
        vr("acc_centre"),
        vr("acc_bogie1"),
        vr("z_c"),
        vr("vel.z_b1"),
    ];
    let u = [1e-5, -0.5e-5, 0.2e-5, 0.8e-5];
    let (h_cs, n_cs) = (1e-3, 20);

    let mut cs = import.instantiate_cs("cs", false, true).expect("CS");
    cs.setup_experiment(None, 0.0, None).expect("setup");
    cs.enter_initialization_mode().expect("enter");
    cs.exit_initialization_mode().expect("exit");
    cs.set_real(&eta, &u).expect("inputs");
    for k in 0..n_cs {
        cs.do_step(k as f64 * h_cs, h_cs, true).expect("step");
    }
    let mut want = [0.0; 4];
    cs.get_real(&outs, &mut want).expect("get");

    let mut me = import.instantiate_me("me", false, true).expect("ME");
    me.setup_experiment(None, 0.0, None).expect("setup");
    me.enter_initialization_mode().expect("enter");
    me.exit_initialization_mode().expect("exit");
    let mut flags = EventFlags::default();
    me.new_discrete_states(&mut flags).expect("event iteration");
    assert!(!flags.discrete_states_need_update && flags.next_event_time.is_none());
    me.enter_continuous_time_mode()
        .expect("continuous-time mode");
    me.set_real(&eta, &u).expect("inputs");
    let nx = 48;
    let mut x = vec![0.0; nx];
    me.get_continuous_states(&mut x).expect("states");
    let mut nominal = vec![0.0; nx];
    me.get_nominals_of_continuous_states(&mut nominal)
        .expect("nominals");
    assert!(nominal.iter().all(|&v| v > 0.0));
    let mut eval = |t: f64, x: &[f64]| {
        let mut d = vec![0.0; nx];
        me.set_time(t).expect("time");
        me.set_continuous_states(x).expect("set states");
        me.get_derivatives(&mut d).expect("derivatives");
        d
    };
    let h = 2e-6;
    let steps = (n_cs as f64 * h_cs / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = eval(t, &x);
        let x2: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = eval(t + 0.5 * h, &x2);
        let x3: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = eval(t + 0.5 * h, &x3);
        let x4: Vec<f64> = (0..nx).map(|i| x[i] + h * k3[i]).collect();
        let k4 = eval(t + h, &x4);
        for i in 0..nx {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    me.set_time(n_cs as f64 * h_cs).expect("time");
    me.set_continuous_states(&x).expect("set states");
    let mut got = [0.0; 4];
    me.get_real(&outs, &mut got).expect("get");
    for i in 0..4 {
        let err = (got[i] - want[i]).abs() / want[i].abs();
        assert!(
            err < 1e-7,
            "output {i}: {} (ME) vs {} (CS): {err:.1e}",
            got[i],
            want[i]
        );
    }
}
