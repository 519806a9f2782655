//! Life cycles of the packaged FMUs through the project's importer (dlopen of the real .so of
//! each), for `scripts/valgrind.sh`:
//!
//! ```text
//! cargo run --release --example fmu_cycles -- PATH/TO/RailVehicle.fmu [CYCLES [PATH/TO/RailBridge.fmu]]
//! ```
//!
//! (RailBridge.fmu defaults to the one next to RailVehicle.fmu.) Each cycle, with one instance
//! of each model alive at the same time:
//!
//! * RailVehicle: instantiate (track models 1–4 in turn, every fourth with debug logging on
//!   and every sixth with the internal irregularity generator), set a parameter, setup,
//!   enter/exit initialisation, set inputs and their derivatives, step, read all outputs;
//! * RailBridge: instantiate (every fourth with debug logging on), set n_modes (1–10 in turn)
//!   and, every fifth cycle, the span L, setup, enter/exit initialisation, set four loads
//!   moving over the span and their derivatives, step, read all outputs;
//! * for each: take an FMU state, serialize it, deserialize it, restore it; refuse a NaN input
//!   and recover by restoring; step; the other model's serialized state is refused by
//!   fmi2DeSerializeFMUstate, and the instance recovers by restoring; free the states;
//!   terminate, reset (every third cycle), free;
//! * Model Exchange, both models: instantiate as ME, initialise, the first event iteration,
//!   continuous-time mode, a few Euler steps of fmi2SetTime / fmi2SetContinuousStates /
//!   fmi2GetDerivatives with the outputs and event indicators read, an event iteration, an FMU
//!   state taken, serialized, deserialized and restored, a NaN state refused and recovered by
//!   restoring, terminate, free.
//!
//! * FMI 3.0, when `fmi3/RailVehicle.fmu` and `fmi3/RailBridge.fmu` lie beside the 2.0
//!   FMUs: a CS or ME life cycle of each through the fmi3 functions (enumeration and Int32
//!   parameters, steps or derivative evaluations, every output read, terminate, free).
//!
//! A RailVehicle step that returned fmi2Warning is counted and printed (a wheel losing contact
//! is logged, with the step fmi2OK, so none are expected).
//! The outputs read are the Real ones (RailVehicle's `contact_lost[j]` are Boolean). Prints a
//! checksum of the outputs of each model and exits non-zero on any unexpected status.

use fmi_harness::{Fmu, Status};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: fmu_cycles PATH/TO/RailVehicle.fmu [CYCLES [PATH/TO/RailBridge.fmu]]");
        return ExitCode::from(2);
    };
    let cycles: usize = match args.next().map(|s| s.parse()) {
        None => 10_000,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("CYCLES: {e}");
            return ExitCode::from(2);
        }
    };
    let bridge = args.next().map(PathBuf::from).unwrap_or_else(|| {
        Path::new(&path)
            .parent()
            .unwrap_or(Path::new("."))
            .join("RailBridge.fmu")
    });
    match run(Path::new(&path), &bridge, cycles) {
        Ok((sum, bridge_sum)) => {
            println!(
                "{cycles} cycles, output checksum {sum:.12e} (RailVehicle), {bridge_sum:.12e} \
                 (RailBridge)"
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu_cycles: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A vehicle step: fmi2OK, or fmi2Warning (counted).
fn check_step(what: &str, s: Status, warnings: &mut usize) -> Result<(), String> {
    if s == Status::Warning {
        *warnings += 1;
        Ok(())
    } else {
        check(what, s, Status::Ok)
    }
}

fn check(what: &str, s: Status, want: Status) -> Result<(), String> {
    if s == want {
        Ok(())
    } else {
        Err(format!("{what}: {s:?}, expected {want:?}"))
    }
}

/// The value references RailBridge's cycle uses.
struct BridgeVrs {
    n_modes: u32,
    span: u32,
    force: Vec<u32>,
    x_load: Vec<u32>,
    outputs: Vec<u32>,
}

impl BridgeVrs {
    fn of(fmu: &Fmu) -> Result<BridgeVrs, Box<dyn std::error::Error>> {
        let four = |name: &str| -> Result<Vec<u32>, fmi_harness::HarnessError> {
            (1..=4).map(|j| fmu.vr(&format!("{name}[{j}]"))).collect()
        };
        Ok(BridgeVrs {
            n_modes: fmu.vr("n_modes")?,
            span: fmu.vr("L")?,
            force: four("force")?,
            x_load: four("x_load")?,
            outputs: fmu
                .model_description()
                .outputs()
                .filter(|v| v.real().is_some())
                .map(|v| v.value_reference)
                .collect(),
        })
    }
}

/// One life cycle of an FMI 3.0 edition through the fmi3 functions, Co-Simulation (even `k`)
/// or Model Exchange (odd `k`): instantiate, set the Integer parameters (an enumeration by
/// Int64, an Int32), initialise, a few steps (CS) or RK-free evaluations (ME: set time and
/// states, derivatives, event indicators) with every Real output read, terminate, free.
fn fmi3_cycle(
    fmu: &Fmu,
    k: usize,
    ints: &[(&str, i32)],
) -> Result<f64, Box<dyn std::error::Error>> {
    use fmi_harness::Interface;
    let me = k % 2 == 1;
    let interface = if me {
        Interface::ModelExchange
    } else {
        Interface::CoSimulation
    };
    let md = fmu.model_description();
    let sref = |name: &str| md.variable(name).map(|v| v.scalar_ref());
    let inst = fmu.instantiate_any(&format!("fmi3-{k}"), interface, k % 4 == 1, false)?;
    for &(name, value) in ints {
        let r = sref(name).ok_or_else(|| format!("no {name}"))?;
        inst.write_integer(&[r], &[value])?;
    }
    inst.enter_initialization(Some(1e-6), 0.0, Some(1.0))?;
    inst.exit_initialization()?;
    let outputs: Vec<u32> = md
        .outputs()
        .filter(|v| v.real().is_some())
        .map(|v| v.scalar_ref())
        .collect();
    let mut y = vec![0.0; outputs.len()];
    let mut sum = 0.0;
    if me {
        inst.discrete_states()?;
        inst.continuous_time_mode()?;
        let n = md.state_indices()?.len();
        let mut x = vec![0.0; n];
        let mut dx = vec![0.0; n];
        inst.read_states(&mut x)?;
        for i in 0..3 {
            inst.set_time_to(1e-3 * i as f64)?;
            inst.write_states(&x)?;
            inst.read_derivatives(&mut dx)?;
            for (x, d) in x.iter_mut().zip(&dx) {
                *x += 1e-4 * d;
            }
            inst.read_real(&outputs, &mut y)?;
            sum += y.iter().sum::<f64>() + dx.iter().sum::<f64>();
        }
    } else {
        for i in 0..5 {
            inst.step(1e-3 * i as f64, 1e-3)?;
            inst.read_real(&outputs, &mut y)?;
            sum += y.iter().sum::<f64>();
        }
    }
    inst.finish()?;
    Ok(sum)
}

/// One Model-Exchange life cycle of an FMU (either model), with the Real inputs (value
/// reference, value) set before initialisation; returns the sum of its outputs and
/// derivatives.
fn me_cycle(fmu: &Fmu, k: usize, inputs: &[(u32, f64)]) -> Result<f64, Box<dyn std::error::Error>> {
    let inst = fmu.instantiate_me(&format!("me-{k}"), k % 4 == 1)?;
    let outputs: Vec<u32> = fmu
        .model_description()
        .outputs()
        .filter(|v| v.real().is_some())
        .map(|v| v.value_reference)
        .collect();
    check(
        "ME setup",
        inst.setup_experiment(None, 0.0, None),
        Status::Ok,
    )?;
    check("ME enter", inst.enter_initialization_mode(), Status::Ok)?;
    let (vrs, u): (Vec<u32>, Vec<f64>) = inputs.iter().copied().unzip();
    check("ME inputs", inst.set_real(&vrs, &u), Status::Ok)?;
    check("ME exit", inst.exit_initialization_mode(), Status::Ok)?;
    inst.new_discrete_states()?;
    check(
        "ME continuous",
        inst.enter_continuous_time_mode(),
        Status::Ok,
    )?;
    let mut x = inst.get_continuous_states()?;
    let mut dx = vec![0.0; x.len()];
    let mut z = vec![0.0; inst.event_indicator_count()];
    let h = 1e-5;
    for n in 0..20 {
        check("ME time", inst.set_time(n as f64 * h), Status::Ok)?;
        check("ME states", inst.set_continuous_states(&x), Status::Ok)?;
        check(
            "ME derivatives",
            inst.get_derivatives_into(&mut dx),
            Status::Ok,
        )?;
        check(
            "ME indicators",
            inst.get_event_indicators_into(&mut z),
            Status::Ok,
        )?;
        for (x, d) in x.iter_mut().zip(&dx) {
            *x += h * d;
        }
    }
    let mut sum = inst.get_real(&outputs)?.iter().sum::<f64>();
    check("ME event mode", inst.enter_event_mode(), Status::Ok)?;
    inst.new_discrete_states()?;
    check(
        "ME continuous",
        inst.enter_continuous_time_mode(),
        Status::Ok,
    )?;
    let state = inst.get_fmu_state()?;
    let bytes = inst.serialize_fmu_state(&state)?;
    let back = inst.deserialize_fmu_state(&bytes)?;
    check("ME restore", inst.set_fmu_state(&back), Status::Ok)?;
    let mut bad = x.clone();
    bad[0] = f64::NAN;
    check(
        "ME NaN state",
        inst.set_continuous_states(&bad),
        Status::Error,
    )?;
    check("ME recover", inst.set_fmu_state(&state), Status::Ok)?;
    sum += inst.get_derivatives()?.iter().sum::<f64>();
    drop(back);
    drop(state);
    check("ME terminate", inst.terminate(), Status::Ok)?;
    Ok(sum)
}

fn run(
    path: &Path,
    bridge_path: &Path,
    cycles: usize,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let fmu = Fmu::open(path)?;
    let bridge_fmu = Fmu::open(bridge_path)?;
    // The FMI 3.0 editions beside them (`fmi3/`), when they are there.
    let dir3 = path.parent().unwrap_or(Path::new(".")).join("fmi3");
    let fmi3 = match (
        Fmu::open(&dir3.join("RailVehicle.fmu")),
        Fmu::open(&dir3.join("RailBridge.fmu")),
    ) {
        (Ok(v), Ok(b)) => Some((v, b)),
        _ => None,
    };
    let b = BridgeVrs::of(&bridge_fmu)?;
    let mut bridge_sum = 0.0;
    let mut warnings = 0;
    let track = fmu.vr("track_model")?;
    let source = fmu.vr("irregularity_source")?;
    let speed = fmu.vr("speed")?;
    let eta: Vec<u32> = (1..=4)
        .map(|j| fmu.vr(&format!("eta[{j}]")))
        .collect::<Result<_, _>>()?;
    let outputs: Vec<u32> = fmu
        .model_description()
        .outputs()
        .filter(|v| v.real().is_some())
        .map(|v| v.value_reference)
        .collect();
    let mut sum = 0.0;
    for k in 0..cycles {
        let inst = fmu.instantiate(&format!("cycle-{k}"), k % 4 == 0)?;
        let bridge = bridge_fmu.instantiate(&format!("bridge-{k}"), k % 4 == 0)?;
        check(
            "set n_modes",
            bridge.set_integer(&[b.n_modes], &[1 + (k % 10) as i32]),
            Status::Ok,
        )?;
        if k % 5 == 4 {
            check("set L", bridge.set_real(&[b.span], &[30.0]), Status::Ok)?;
        }
        check(
            "bridge setup",
            bridge.setup_experiment(Some(1e-6), 0.0, Some(1.0)),
            Status::Ok,
        )?;
        check(
            "bridge enter",
            bridge.enter_initialization_mode(),
            Status::Ok,
        )?;
        check("bridge exit", bridge.exit_initialization_mode(), Status::Ok)?;
        check(
            "set track_model",
            inst.set_integer(&[track], &[1 + (k % 4) as i32]),
            Status::Ok,
        )?;
        if k % 6 == 5 {
            check(
                "set irregularity_source",
                inst.set_integer(&[source], &[1]),
                Status::Ok,
            )?;
        }
        check(
            "set speed",
            inst.set_real(&[speed], &[40.0 + (k % 7) as f64]),
            Status::Ok,
        )?;
        check(
            "setup",
            inst.setup_experiment(Some(1e-6), 0.0, Some(1.0)),
            Status::Ok,
        )?;
        check("enter", inst.enter_initialization_mode(), Status::Ok)?;
        check("exit", inst.exit_initialization_mode(), Status::Ok)?;
        let mut t = 0.0;
        let h = if k % 2 == 0 { 1e-3 } else { 1e-4 };
        for n in 0..5 {
            let u = [1e-3 * n as f64, -1e-3, 2e-3, 0.5e-3];
            check("set eta", inst.set_real(&eta, &u), Status::Ok)?;
            check(
                "set derivatives",
                inst.set_real_input_derivatives(&eta, &[1; 4], &[0.1, 0.0, -0.1, 0.2]),
                Status::Ok,
            )?;
            check_step("step", inst.do_step(t, h, true), &mut warnings)?;
            // Four axles 2.5 m apart at 200 km/h, the first 5 m onto the span at t = 0.
            let v = 200.0 / 3.6;
            let x: Vec<f64> = (0..4).map(|j| 5.0 + v * t - 2.5 * j as f64).collect();
            let f: Vec<f64> = (0..4).map(|j| 1e5 * (1.0 + 0.1 * j as f64)).collect();
            check("set x_load", bridge.set_real(&b.x_load, &x), Status::Ok)?;
            check("set force", bridge.set_real(&b.force, &f), Status::Ok)?;
            check(
                "set bridge derivatives",
                bridge.set_real_input_derivatives(&b.x_load, &[1; 4], &[v; 4]),
                Status::Ok,
            )?;
            check("bridge step", bridge.do_step(t, h, true), Status::Ok)?;
            t += h;
            sum += inst.get_real(&outputs)?.iter().sum::<f64>();
            bridge_sum += bridge.get_real(&b.outputs)?.iter().sum::<f64>();
        }
        {
            let state = inst.get_fmu_state()?;
            let bytes = inst.serialize_fmu_state(&state)?;
            let back = inst.deserialize_fmu_state(&bytes)?;
            check("set state", inst.set_fmu_state(&back), Status::Ok)?;
            check(
                "NaN input refused",
                inst.set_real(&eta[..1], &[f64::NAN]),
                Status::Error,
            )?;
            check("recover", inst.set_fmu_state(&state), Status::Ok)?;
            check_step(
                "step after recovery",
                inst.do_step(t, h, true),
                &mut warnings,
            )?;
            sum += inst.get_real(&outputs[..3])?.iter().sum::<f64>();

            let bstate = bridge.get_fmu_state()?;
            let bbytes = bridge.serialize_fmu_state(&bstate)?;
            let bback = bridge.deserialize_fmu_state(&bbytes)?;
            check("bridge set state", bridge.set_fmu_state(&bback), Status::Ok)?;
            check(
                "bridge NaN input refused",
                bridge.set_real(&b.force[..1], &[f64::NAN]),
                Status::Error,
            )?;
            check("bridge recover", bridge.set_fmu_state(&bstate), Status::Ok)?;
            check(
                "bridge step after recovery",
                bridge.do_step(t, h, true),
                Status::Ok,
            )?;
            bridge_sum += bridge.get_real(&b.outputs)?.iter().sum::<f64>();
            // Each model refuses the other's serialized state (an error, no state made).
            if bridge.deserialize_fmu_state(&bytes).is_ok() {
                return Err("RailBridge accepted a RailVehicle FMU state".into());
            }
            if inst.deserialize_fmu_state(&bbytes).is_ok() {
                return Err("RailVehicle accepted a RailBridge FMU state".into());
            }
            // The refusals leave both in state Error: restore the states taken above.
            check(
                "recover after the foreign state",
                inst.set_fmu_state(&state),
                Status::Ok,
            )?;
            check(
                "bridge recover after the foreign state",
                bridge.set_fmu_state(&bstate),
                Status::Ok,
            )?;
        }
        check("terminate", inst.terminate(), Status::Ok)?;
        check("bridge terminate", bridge.terminate(), Status::Ok)?;
        if k % 3 == 0 {
            check("reset", inst.reset(), Status::Ok)?;
            check("bridge reset", bridge.reset(), Status::Ok)?;
        }
        drop(inst);
        drop(bridge);
        let eta_u: Vec<(u32, f64)> = eta
            .iter()
            .enumerate()
            .map(|(j, &vr)| (vr, 1e-4 * (1 + j + k % 3) as f64))
            .collect();
        sum += me_cycle(&fmu, k, &eta_u)?;
        let loads: Vec<(u32, f64)> = (0..4)
            .flat_map(|j| [(b.force[j], 1e5), (b.x_load[j], 3.0 + 2.5 * j as f64)])
            .collect();
        bridge_sum += me_cycle(&bridge_fmu, k, &loads)?;
        if let Some((v3, b3)) = &fmi3 {
            sum += fmi3_cycle(v3, k, &[("track_model", 1 + (k % 4) as i32)])?;
            bridge_sum += fmi3_cycle(b3, k, &[("n_modes", 1 + (k % 10) as i32)])?;
        }
    }
    if fmu.live_instances() != 0 || bridge_fmu.live_instances() != 0 {
        return Err("instances left alive".into());
    }
    if fmi3.is_some_and(|(v3, b3)| v3.live_instances() + b3.live_instances() != 0) {
        return Err("FMI 3.0 instances left alive".into());
    }
    println!("RailVehicle steps with fmi2Warning: {warnings}");
    Ok((sum, bridge_sum))
}
