//! Model Exchange through the harness against the real FMUs (`$CARGO_TARGET_DIR/fmu`, built by
//! `cargo run --release -p fmu-build`): the ME calls and their refusals, and the monolithic ME
//! master (`fmi_harness::me`) against the FMUs' own Co-Simulation step, which integrates the
//! same linear models exactly for piecewise-linear inputs (given with
//! `fmi2SetRealInputDerivatives`); and a contact-loss state event located inside a step.

use fmi_harness::cosim::{Component, Connection};
use fmi_harness::me::{me_simulate, MeOptions};
use fmi_harness::{simulate, Fmu, InputTable, Interface, SimulationOptions, StartValue, Status};

#[path = "../../common/fmus.rs"]
mod fmus;

fn fmu(name: &str) -> Fmu {
    let p = fmus::require(name);
    if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
        // FMI 2.0 names no aarch64 folder: the aarch64 library fmu-build wrote beside the FMUs
        // (it ships in the FMI 3.0 FMUs only).
        let lib = fmus::require("binaries/aarch64-linux/librailvib.so");
        return Fmu::open_with_binary(&p, &lib).expect("the FMU opens with the aarch64 library");
    }
    Fmu::open(&p).expect("the FMU opens")
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// max |a − b| / max |b|.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let e = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    e / max_abs(b)
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn model_exchange_calls_follow_the_standard_and_are_refused_on_co_simulation() {
    let f = fmu("RailVehicle.fmu");
    assert!(f.supports_model_exchange());
    let md = f.model_description();
    assert_eq!(md.model_exchange().unwrap().model_identifier, "RailVehicle");
    assert_eq!(md.event_indicator_count(), 4);
    assert_eq!(md.state_indices().unwrap().len(), 48);

    let me = f.instantiate_me("me", false).unwrap();
    assert_eq!(me.interface(), Interface::ModelExchange);
    assert_eq!(me.state_count(), 48);
    assert_eq!(
        me.set_integer(&[f.vr("track_model").unwrap()], &[2]),
        Status::Ok
    );
    assert_eq!(me.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(me.enter_initialization_mode(), Status::Ok);
    assert_eq!(me.exit_initialization_mode(), Status::Ok);
    let info = me.new_discrete_states().unwrap();
    assert!(!info.new_discrete_states_needed && !info.terminate_simulation);
    assert_eq!(info.next_event_time, None);
    assert_eq!(me.enter_continuous_time_mode(), Status::Ok);
    let x = me.get_continuous_states().unwrap();
    assert_eq!(x.len(), 48);
    let nominals = me.get_nominals_of_continuous_states().unwrap();
    assert!(nominals.iter().all(|&n| n > 0.0));
    // At rest on a smooth track: zero derivatives, wheel loads = the static loads (> 0).
    assert_eq!(me.set_time(0.0), Status::Ok);
    assert_eq!(me.set_continuous_states(&x), Status::Ok);
    let dx = me.get_derivatives().unwrap();
    assert!(max_abs(&dx) < 1e-9, "{dx:?}");
    let z = me.get_event_indicators().unwrap();
    assert!(z.iter().all(|&w| w > 1e4), "{z:?}");
    // Wheelset 1 displaced: its indicator (wheel load) changes, the derivatives move.
    let mut x1 = x.clone();
    let wheel = md
        .state_indices()
        .unwrap()
        .iter()
        .position(|&i| md.variable_by_index(i).unwrap().name == "z_w1")
        .expect("a z_w1 state");
    x1[wheel] = 1e-4;
    assert_eq!(me.set_continuous_states(&x1), Status::Ok);
    let z1 = me.get_event_indicators().unwrap();
    assert!((z1[0] - z[0]).abs() > 1e4, "{z1:?} vs {z:?}");
    assert!(max_abs(&me.get_derivatives().unwrap()) > 1.0);
    assert_eq!(me.completed_integrator_step(true).unwrap(), (false, false));
    assert_eq!(me.terminate(), Status::Ok);
    // A Co-Simulation function on an ME instance, and a wrong length: the FMU refuses them.
    let me2 = f.instantiate_me("me2", false).unwrap();
    assert_eq!(me2.do_step(0.0, 1e-3, true), Status::Error);
    let me3 = f.instantiate_me("me3", false).unwrap();
    assert_eq!(me3.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(me3.enter_initialization_mode(), Status::Ok);
    assert_eq!(me3.exit_initialization_mode(), Status::Ok);
    assert_eq!(me3.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(me3.set_continuous_states(&x[..47]), Status::Error);

    // ME calls on a Co-Simulation instance never reach the FMU.
    let cs = f.instantiate("cs", false).unwrap();
    assert_eq!(cs.interface(), Interface::CoSimulation);
    let before = cs.log_len();
    assert_eq!(cs.set_time(0.0), Status::Error);
    let log = cs.log_since(before);
    assert!(
        log.iter()
            .any(|r| r.category == "fmi-harness" && r.message.contains("Co-Simulation")),
        "{log:?}"
    );
    assert!(cs.get_derivatives().is_err());
}

/// The bridge alone, two loads at fixed positions with piecewise-linear forces: the ME master
/// (DOP853, rtol 1e-12) against the CS step, exact for piecewise-linear input.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn me_master_matches_the_exact_co_simulation_step_of_the_bridge() {
    let f = fmu("RailBridge.fmu");
    let time: Vec<f64> = (0..=600).map(|k| k as f64 * 1e-3).collect();
    let ramp = |t: f64, t0: f64, t1: f64, p: f64| {
        if t <= t0 {
            0.0
        } else if t >= t1 {
            p
        } else {
            p * (t - t0) / (t1 - t0)
        }
    };
    let force1: Vec<f64> = time.iter().map(|&t| ramp(t, 0.01, 0.05, 1.5e5)).collect();
    let force2: Vec<f64> = time
        .iter()
        .map(|&t| ramp(t, 0.02, 0.021, 8e4) - ramp(t, 0.3, 0.31, 8e4))
        .collect();
    let table = |prefix: &str| {
        InputTable::new(
            time.clone(),
            vec![
                (format!("{prefix}force[1]"), force1.clone()),
                (format!("{prefix}force[2]"), force2.clone()),
                (format!("{prefix}x_load[1]"), vec![7.3; time.len()]),
                (format!("{prefix}x_load[2]"), vec![19.0; time.len()]),
            ],
        )
        .unwrap()
    };
    let outputs = ["z_midspan", "acc_midspan", "rail_z[1]", "rail_z[2]"];
    let cs = simulate(
        &f,
        &SimulationOptions {
            start_time: Some(0.0),
            stop_time: Some(0.6),
            step_size: Some(1e-3),
            inputs: Some(table("")),
            input_derivatives: true,
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    let me = me_simulate(
        &[Component::new("bridge", &f)],
        &[],
        &MeOptions {
            start_time: 0.0,
            stop_time: 0.6,
            output_interval: 1e-3,
            rtol: 1e-12,
            inputs: Some(table("bridge.")),
            outputs: outputs.iter().map(|s| format!("bridge.{s}")).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(me.result.time.len(), cs.time.len());
    for (k, (a, b)) in me.result.time.iter().zip(&cs.time).enumerate() {
        assert!((a - b).abs() < 1e-12, "time {k}: {a} vs {b}");
    }
    assert_eq!(me.stats.states, 200);
    assert!(me.stats.event_times.is_empty());
    for name in outputs {
        let a = me.result.column(&format!("bridge.{name}")).unwrap();
        let b = cs.column(name).unwrap();
        let e = rel_err(a, b);
        assert!(max_abs(b) > 0.0);
        // acc_midspan jumps with the force kinks: still exact at the output points.
        assert!(e < 1e-7, "{name}: ME vs exact CS rel. error {e:.3e}");
    }
}

/// The vehicle on the elastic track (track_model 2) over a dip in the rail under wheelset 1 so
/// deep that the wheel unloads (repeatedly: it bounces): the ME master follows the exact CS
/// step (here at 10 µs, exact for the piecewise-linear input), locates each loss and return
/// of contact where the CS wheel load changes sign, and `contact_lost[1]` follows.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn me_master_follows_the_vehicle_and_locates_the_contact_loss() {
    let f = fmu("RailVehicle.fmu");
    let time: Vec<f64> = (0..=300).map(|k| k as f64 * 1e-3).collect();
    // Down 1.5 mm in 3 ms from t = 0.1 s, back up over 20 ms from 0.2 s.
    let eta: Vec<f64> = time
        .iter()
        .map(|&t| {
            let down = ((t - 0.1) / 0.003).clamp(0.0, 1.0);
            let up = ((t - 0.2) / 0.02).clamp(0.0, 1.0);
            -1.5e-3 * (down - up)
        })
        .collect();
    let table = |prefix: &str| {
        InputTable::new(time.clone(), vec![(format!("{prefix}eta[1]"), eta.clone())]).unwrap()
    };
    let outputs = [
        "acc_centre",
        "acc_bogie1",
        "wheel_load[1]",
        "contact_lost[1]",
    ];
    const FINE: usize = 100;
    let cs = simulate(
        &f,
        &SimulationOptions {
            start_time: Some(0.0),
            stop_time: Some(0.3),
            step_size: Some(1e-3 / FINE as f64),
            start_values: vec![("track_model".into(), StartValue::Integer(2))],
            inputs: Some(table("")),
            input_derivatives: true,
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    let me = me_simulate(
        &[Component::new("v", &f).with("track_model", StartValue::Integer(2))],
        &[],
        &MeOptions {
            start_time: 0.0,
            stop_time: 0.3,
            output_interval: 1e-3,
            rtol: 1e-10,
            inputs: Some(table("v.")),
            outputs: outputs.iter().map(|s| format!("v.{s}")).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(me.result.time.len(), 301);
    for name in ["acc_centre", "acc_bogie1", "wheel_load[1]"] {
        let a = me.result.column(&format!("v.{name}")).unwrap();
        let b: Vec<f64> = cs
            .column(name)
            .unwrap()
            .iter()
            .step_by(FINE)
            .copied()
            .collect();
        let e = rel_err(a, &b);
        assert!(e < 1e-7, "{name}: ME vs exact CS rel. error {e:.3e}");
    }
    // Every sign change of the fine CS wheel load has a located event within its 10 µs.
    let w = cs.column("wheel_load[1]").unwrap();
    let crossings: Vec<(f64, f64)> = (1..w.len())
        .filter(|&k| (w[k - 1] > 0.0) != (w[k] > 0.0))
        .map(|k| (cs.time[k - 1], cs.time[k]))
        .collect();
    let events = &me.stats.event_times;
    assert!(crossings.len() >= 2, "{crossings:?}");
    assert_eq!(events.len(), crossings.len(), "{events:?} vs {crossings:?}");
    for (te, (a, b)) in events.iter().zip(&crossings) {
        assert!(
            *te > a - 1e-12 && *te <= b + 1e-12,
            "event at {te}, CS sign change in [{a}, {b}]"
        );
    }
    // The flag at each output point: lost exactly where the wheel load is negative.
    let wl = me.result.column("v.wheel_load[1]").unwrap();
    let lost = me.result.column("v.contact_lost[1]").unwrap();
    for k in 0..wl.len() {
        assert_eq!(lost[k] != 0.0, wl[k] < 0.0, "t = {}", me.result.time[k]);
    }
    assert!(lost.iter().any(|&l| l != 0.0));
    assert_eq!(*lost.last().unwrap(), 0.0);
    assert!(me.result.warnings.iter().any(|w| w.component == "v"));
}

/// An output that depends on the input driven by a connection from its own input's source
/// closes an algebraic loop: refused before anything is instantiated.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn an_algebraic_loop_is_reported() {
    let b = fmu("RailBridge.fmu");
    let b2 = fmu("RailBridge.fmu");
    // acc_midspan depends on force: acc_midspan(1) → force(2), acc_midspan(2) → force(1).
    let err = me_simulate(
        &[Component::new("a", &b), Component::new("b", &b2)],
        &[
            Connection::new("a.acc_midspan", "b.force[1]"),
            Connection::new("b.acc_midspan", "a.force[1]"),
        ],
        &MeOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("algebraic loop"), "{err}");
    assert_eq!(b.live_instances(), 0);
    // rail_z does not depend on force: the same ring through rail_z is fine (causal order).
    let ok = me_simulate(
        &[Component::new("a", &b), Component::new("b", &b2)],
        &[
            Connection::new("a.rail_z[1]", "b.force[1]"),
            Connection::new("b.rail_z[1]", "a.force[1]"),
        ],
        &MeOptions {
            stop_time: 0.01,
            ..MeOptions::default()
        },
    );
    assert!(ok.is_ok(), "{:?}", ok.err());
}

/// A stop time off the output grid is the last output point, reached exactly (a run without
/// dense output after the last grid point): the same value as a run whose grid contains it.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn an_off_grid_stop_time_is_the_last_output_point() {
    let f = fmu("RailBridge.fmu");
    let table = InputTable::new(
        vec![0.0, 0.004, 0.02],
        vec![
            ("b.force[1]".into(), vec![0.0, 1e5, 1e5]),
            ("b.x_load[1]".into(), vec![5.0, 5.0, 5.0]),
        ],
    )
    .unwrap();
    let run = |dt: f64| {
        me_simulate(
            &[Component::new("b", &f)],
            &[],
            &MeOptions {
                stop_time: 0.0125,
                output_interval: dt,
                rtol: 1e-12,
                inputs: Some(table.clone()),
                outputs: vec!["b.z_midspan".into()],
                ..MeOptions::default()
            },
        )
        .unwrap()
        .result
    };
    let a = run(1e-3);
    let b = run(0.5e-3);
    assert_eq!(a.time.len(), 14);
    assert_eq!(*a.time.last().unwrap(), 0.0125);
    assert!((a.time[12] - 0.012).abs() < 1e-15);
    assert_eq!(b.time.len(), 26);
    let (za, zb) = (a.columns[0].clone(), b.columns[0].clone());
    let peak = max_abs(&zb);
    assert!(peak > 1e-7, "{peak}");
    for k in 0..13 {
        assert!((za[k] - zb[2 * k]).abs() < 1e-9 * peak, "t = {}", a.time[k]);
    }
    assert!((za[13] - zb[25]).abs() < 1e-9 * peak);
}
