//! RailTrack.fmu, the plain line, coupled with RailVehicle.fmu (external track) through the
//! project's co-simulation master, against the monolithic vehicle–track model
//! (`railvib::bridge::tracked::monolithic_train_on_track` with no span under the track): a
//! different computation (one Newmark system with the vehicle condensed onto its contacts,
//! against two FMUs exchanging loads and rail displacements every step).
//!
//! Needs target/fmu (scripts/test.sh builds it first). Seconds in a release build:
//! `cargo test --release --test integration track_fmu:: -- --include-ignored --nocapture`.

use crate::common::{fmu, open_fmu};
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, Extrapolation, Scheme};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::{PassageSpec, Train, TrainPassage};
use railvib::bridge::tracked::{
    monolithic_train_on_track, OnDeck, RailProfile, TrackLayer, RUN_IN,
};
use railvib::bridge::BridgeParams;
use railvib::model::{Model, TrackModel, G};
use railvib::params::Params;
use railvib::track::{MovingLoadStepper, Track, TrackParams};

/// No span under the track: the abutment far beyond it.
const NO_SPAN: f64 = 1e4;
const SPEED: f64 = 200.0 / 3.6;
/// Wheelset 1's position at t = 0 (after the reference's run-in), m from the track's left end.
const X0: f64 = 45.0;
const T_END: f64 = 0.4;
const LENGTH: f64 = 100.0;

/// The UIC60 track as RailTrack's defaults build it (track = 1, 4 elements per bay).
fn uic60() -> TrackParams {
    TrackParams {
        length: LENGTH,
        elements_per_bay: 4,
        ..TrackParams::uic60_zhai().both_rails()
    }
}

fn connections() -> Vec<Connection> {
    (1..=4)
        .flat_map(|j| {
            [
                Connection::new(
                    format!("vehicle.wheel_load[{j}]"),
                    format!("track.force[{j}]"),
                ),
                Connection::new(
                    format!("vehicle.x_wheelset[{j}]"),
                    format!("track.x_load[{j}]"),
                ),
                Connection::new(format!("track.rail_z[{j}]"), format!("vehicle.rail_z[{j}]")),
            ]
        })
        .collect()
}

/// The monolithic reference sampled every `dt` (Newmark at dt/substeps), from X0 at t = 0
/// after its run-in from the static equilibrium, until T_END.
fn reference(track: &TrackParams, dt: f64, substeps: usize) -> TrainPassage {
    reference_from(track, dt, substeps, X0, T_END)
}

/// [`reference`] with wheelset 1 at `x0` at t = 0 and the record to `t_end`.
fn reference_from(
    track: &TrackParams,
    dt: f64,
    substeps: usize,
    x0: f64,
    t_end: f64,
) -> TrainPassage {
    let layer = TrackLayer {
        track: track.clone(),
        abutment: NO_SPAN,
        profile: RailProfile::Smooth,
        on_deck: OnDeck::Ballast,
    };
    let spec = PassageSpec {
        speed: SPEED,
        x_start: x0 - NO_SPAN,
        t_end,
        dt_out: dt,
        substeps,
    };
    monolithic_train_on_track(
        &Params::default(),
        &Train::single(),
        &BridgeParams::default(),
        &layer,
        &spec,
    )
    .expect("the reference runs")
}

/// The co-simulated passage at step h, started where the reference's run-in starts (so that
/// both have run the same distance at t = 0), both FMUs in the coupled static equilibrium:
/// the vehicle's `rail_z` start values are the static deflection under its static wheel loads,
/// which are the track's `force` start values. Returns t (from the reference's t = 0), the
/// wheel loads and the carbody centre's acceleration.
fn cosimulated(
    vehicle: &Fmu,
    track_fmu: &Fmu,
    track: &TrackParams,
    track_extra: &[(&str, StartValue)],
    h: f64,
    dt_ref: f64,
) -> (Vec<f64>, Vec<[f64; 4]>, Vec<f64>) {
    let p = Params::default();
    // The reference starts n_pre output intervals before t = 0.
    let n_pre = (RUN_IN / SPEED / dt_ref).ceil();
    let t_pre = n_pre * dt_ref;
    let x_start = X0 - SPEED * t_pre;
    let s = p.wheelset_positions();
    let x: Vec<f64> = (0..4).map(|j| x_start - (s[0] - s[j])).collect();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let t = Track::new(track).unwrap();
    let loads: Vec<(f64, f64)> = (0..4).map(|j| (x[j], q0[j])).collect();
    let st = MovingLoadStepper::new(&t, 1e-4, &loads).unwrap();
    let mut vp = vec![
        ("track_model".to_string(), StartValue::Integer(5)),
        ("speed".to_string(), StartValue::Real(SPEED)),
        ("x_start".to_string(), StartValue::Real(x_start)),
    ];
    let mut tp: Vec<(String, StartValue)> = track_extra
        .iter()
        .map(|(n, v)| (n.to_string(), v.clone()))
        .collect();
    tp.push(("length".into(), StartValue::Real(LENGTH)));
    for j in 0..4 {
        let k = j + 1;
        vp.push((
            format!("rail_z[{k}]"),
            StartValue::Real(t.rail_z(&st.q, x[j])),
        ));
        tp.push((format!("force[{k}]"), StartValue::Real(q0[j])));
        tp.push((format!("x_load[{k}]"), StartValue::Real(x[j])));
    }
    let components = [
        Component {
            name: "track".into(),
            fmu: track_fmu,
            parameters: tp,
        },
        Component {
            name: "vehicle".into(),
            fmu: vehicle,
            parameters: vp,
        },
    ];
    let mut outputs: Vec<String> = (1..=4)
        .map(|j| format!("vehicle.wheel_load[{j}]"))
        .collect();
    outputs.push("vehicle.acc_centre".into());
    let options = CosimOptions {
        stop_time: t_pre + T_END,
        step_size: h,
        scheme: Scheme::GaussSeidel,
        extrapolation: Extrapolation::Linear,
        outputs,
        ..CosimOptions::default()
    };
    let r = cosimulate(&components, &connections(), &options).expect("the co-simulation runs");
    let col = |name: &str| r.column(name).expect("recorded").to_vec();
    let q: Vec<Vec<f64>> = (1..=4)
        .map(|j| col(&format!("vehicle.wheel_load[{j}]")))
        .collect();
    let acc = col("vehicle.acc_centre");
    let time: Vec<f64> = r.time.iter().map(|t| t - t_pre).collect();
    let wheel = (0..time.len())
        .map(|k| std::array::from_fn(|j| q[j][k]))
        .collect();
    (time, wheel, acc)
}

/// The worst relative differences of the wheel loads (dynamic part, against the reference's
/// dynamic peak) and of the carbody acceleration (against its peak), over t ≥ 0, with the
/// reference sampled at the co-simulation's points.
fn differences(
    (time, wheel, acc): &(Vec<f64>, Vec<[f64; 4]>, Vec<f64>),
    r: &TrainPassage,
    q0: &[f64],
) -> (f64, f64, f64) {
    let dt = r.time[1] - r.time[0];
    let (mut dq, mut peak_q, mut da, mut peak_a) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (k, &t) in time.iter().enumerate() {
        if t < -1e-9 {
            continue;
        }
        let i = (t / dt).round() as usize;
        if i >= r.time.len() || (r.time[i] - t).abs() > 1e-9 {
            continue;
        }
        for j in 0..4 {
            dq = dq.max((wheel[k][j] - r.wheel_load[i][j]).abs());
            peak_q = peak_q.max((r.wheel_load[i][j] - q0[j]).abs());
        }
        da = da.max((acc[k] - r.carbody[i][0][0]).abs());
        peak_a = peak_a.max(r.carbody[i][0][0].abs());
    }
    (dq / peak_q, da / peak_a, peak_q)
}

/// The vehicle on the plain UIC60 line at 200 km/h: the sleepers' passage (92.6 Hz) is the
/// only excitation. Co-simulated at 20 µs and 10 µs (FMI 2.0, Gauss–Seidel with the track
/// first, linear extrapolation), the wheel loads and the carbody acceleration approach the
/// monolithic model's (Newmark at 10 µs) as the step falls; FMI 3.0 gives the 2.0 edition's
/// numbers. (At 50 µs and above this coupling is unstable: the contact spring k_H on the rail's
/// local mass, a mode above 1 kHz, exchanged one step late.)
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_cosimulated_vehicle_on_railtrack_matches_the_monolithic_vehicle_on_the_track() {
    let (vehicle, track2) = (fmu(), open_fmu("RailTrack.fmu"));
    let (vehicle3, track3) = (
        open_fmu("fmi3/RailVehicle.fmu"),
        open_fmu("fmi3/RailTrack.fmu"),
    );
    let tp = uic60();
    let dt = 1e-4;
    let r = reference(&tp, dt, 10);
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let mut rows = Vec::new();
    for h in [2e-5, 1e-5] {
        let run = cosimulated(&vehicle, &track2, &tp, &[], h, dt);
        rows.push((h, differences(&run, &r, &q0)));
    }
    let run3 = cosimulated(&vehicle3, &track3, &tp, &[], 2e-5, dt);
    let d3 = differences(&run3, &r, &q0);
    for (h, (dq, da, peak)) in &rows {
        println!(
            "FMI 2.0 h = {:.0} µs: wheel loads {dq:.3e} of the dynamic peak ({:.2} kN), carbody \
             centre {da:.3e} of its peak",
            h * 1e6,
            peak / 1e3
        );
    }
    println!(
        "FMI 3.0 h = 20 µs: wheel loads {:.3e}, carbody centre {:.3e}",
        d3.0, d3.1
    );
    let (e1, e2) = (rows[0].1, rows[1].1);
    assert!(e2.0 < 0.02 && e2.1 < 1e-3, "{e2:?}");
    assert!(
        e2.0 < e1.0,
        "the wheel loads approach the reference: {e1:?} → {e2:?}"
    );
    assert!(
        (d3.0 - e1.0).abs() < 1e-9 && (d3.1 - e1.1).abs() < 1e-9,
        "FMI 3.0 {d3:?} against 2.0 {e1:?}"
    );
}

/// An initialised RailTrack instance of TTB-2D's track with load 1 at `x` carrying `p` (set
/// in Initialization Mode: the track starts in its static deflection under it).
fn ttb2d_instance(fmu: &Fmu, name: &str, p: f64, x: f64) -> fmi_harness::Instance {
    let vr = |n: &str| fmu.vr(n).unwrap();
    let inst = fmu.instantiate(name, true).unwrap();
    assert_eq!(
        inst.set_integer(&[vr("track")], &[2]),
        fmi_harness::Status::Ok
    );
    assert_eq!(
        inst.setup_experiment(None, 0.0, None),
        fmi_harness::Status::Ok
    );
    assert_eq!(inst.enter_initialization_mode(), fmi_harness::Status::Ok);
    let others: Vec<u32> = (2..=4).map(|j| vr(&format!("x_load[{j}]"))).collect();
    assert_eq!(
        inst.set_real(
            &[
                vr("force[1]"),
                vr("x_load[1]"),
                others[0],
                others[1],
                others[2]
            ],
            &[p, x, -1.0, -1.0, -1.0]
        ),
        fmi_harness::Status::Ok
    );
    assert_eq!(inst.exit_initialization_mode(), fmi_harness::Status::Ok);
    inst
}

/// RailTrack.fmu alone, on every platform (tests/common loads the platform's binary): the
/// static deflection under 100 kN against the beam on elastic foundation P·β/(2k) with the
/// support chain smeared (k = (1/k_p + 1/k_b + 1/k_f)⁻¹/d; TTB-2D's Euler–Bernoulli rails);
/// a slow passage of the load stays between the static deflections above a sleeper and
/// mid-bay; a restored FMU state repeats the steps bit for bit; bad input is refused.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railtrack_fmu_static_deflection_passage_states_and_bad_input() {
    use fmi_harness::Status;
    use railvib::track::Foundation;
    let fmu = open_fmu("RailTrack.fmu");
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (z1, f1, x1) = (vr("rail_z[1]"), vr("force[1]"), vr("x_load[1]"));
    let p = 100e3;
    let tp = TrackParams::ttb2d_zhai();
    let Foundation::Discrete(s) = &tp.foundation else {
        unreachable!()
    };
    let k = 1.0 / (1.0 / s.k_pad + 1.0 / s.k_ballast + 1.0 / s.k_subgrade) / s.spacing;
    let beta = (k / (4.0 * tp.rail.ei)).powf(0.25);
    let closed = p * beta / (2.0 * k);
    let (x_s, x_m) = (84.0 * s.spacing, 84.5 * s.spacing);
    let w = |x: f64| {
        let inst = ttb2d_instance(&fmu, "static", p, x);
        -inst.get_real(&[z1]).unwrap()[0]
    };
    let (w_s, w_m) = (w(x_s), w(x_m));
    let mean = 0.5 * (w_s + w_m);
    println!(
        "static deflection under 100 kN: above a sleeper {:.4} mm, mid-bay {:.4} mm, closed \
         form P·β/(2k) {:.4} mm ({:+.2} %)",
        w_s * 1e3,
        w_m * 1e3,
        closed * 1e3,
        (mean / closed - 1.0) * 100.0
    );
    assert!(
        (mean / closed - 1.0).abs() < 0.01,
        "{mean} against {closed}"
    );

    // A slow passage (10 m/s, far below the track's critical speed): quasi-static.
    let (v, h) = (10.0, 1e-4);
    let inst = ttb2d_instance(&fmu, "passage", p, x_s);
    let (lo, hi) = (w_s.min(w_m), w_s.max(w_m));
    let mut t = 0.0;
    let mut saved = None;
    let mut after = Vec::new();
    for k in 0..600 {
        assert_eq!(inst.set_real(&[f1, x1], &[p, x_s + v * t]), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&[x1], &[1], &[v]),
            Status::Ok
        );
        if k == 300 {
            saved = Some(inst.get_fmu_state().unwrap());
        }
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
        let z_up = inst.get_real(&[z1]).unwrap()[0];
        if k >= 300 {
            after.push((t, z_up.to_bits()));
        }
        t += h;
        let z = -z_up;
        if k > 100 {
            assert!(
                z > 0.99 * lo && z < 1.01 * hi,
                "t = {t}: {z} outside [{lo}, {hi}]"
            );
        }
    }
    // Restored at t = 0.03 s, the same inputs give the same bits.
    let saved = saved.unwrap();
    assert_eq!(inst.set_fmu_state(&saved), Status::Ok);
    for (tk, bits) in &after {
        assert_eq!(inst.set_real(&[f1, x1], &[p, x_s + v * tk]), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&[x1], &[1], &[v]),
            Status::Ok
        );
        assert_eq!(inst.do_step(*tk, h, true), Status::Ok);
        assert_eq!(inst.get_real(&[z1]).unwrap()[0].to_bits(), *bits);
    }
    // Bad input: a NaN load is refused with a message; an invalid preset fails
    // initialisation, naming it.
    assert_eq!(inst.set_real(&[f1], &[f64::NAN]), Status::Error);
    let last = |i: &fmi_harness::Instance| {
        i.log()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    };
    assert!(
        last(&inst).contains("not a finite number"),
        "{}",
        last(&inst)
    );
    let bad = fmu.instantiate("bad", true).unwrap();
    assert_eq!(bad.set_integer(&[vr("track")], &[7]), Status::Ok);
    assert_eq!(bad.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(bad.enter_initialization_mode(), Status::Ok);
    assert_eq!(bad.exit_initialization_mode(), Status::Error);
    assert!(last(&bad).contains("track = 7"), "{}", last(&bad));
}

/// Over a hanging sleeper (the FMU's `hanging_sleeper_x`, the library's
/// `SupportVariation::HangingSleeper`) and a soft spot, the co-simulated wheel loads at 10 µs
/// follow the monolithic model's as on the plain line; the dynamic wheel load rises over the
/// voided sleeper.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn over_a_hanging_sleeper_and_a_soft_spot_railtrack_matches_the_monolithic_model() {
    use railvib::track::SupportVariation;
    let (vehicle, track_fmu) = (fmu(), open_fmu("RailTrack.fmu"));
    let (hanging, soft) = (X0 + 6.0, X0 + 12.0);
    let plain = uic60();
    let tp = TrackParams {
        variations: vec![
            SupportVariation::HangingSleeper { x: hanging },
            SupportVariation::SoftSpot {
                x: soft,
                length: 3.0,
                factor: 0.3,
            },
        ],
        ..plain.clone()
    };
    let dt = 1e-4;
    let (r, r_plain) = (reference(&tp, dt, 10), reference(&plain, dt, 10));
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let extra = [
        ("hanging_sleeper_x", StartValue::Real(hanging)),
        ("soft_spot_x", StartValue::Real(soft)),
        ("soft_spot_length", StartValue::Real(3.0)),
        ("soft_spot_factor", StartValue::Real(0.3)),
    ];
    let run = cosimulated(&vehicle, &track_fmu, &tp, &extra, 1e-5, dt);
    let (dq, da, peak) = differences(&run, &r, &q0);
    let peak_plain = r_plain
        .wheel_load
        .iter()
        .flat_map(|w| w.iter().zip(&q0).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    println!(
        "hanging sleeper and soft spot, h = 10 µs: wheel loads {dq:.3e} of the dynamic peak \
         ({:.2} kN; plain line {:.2} kN), carbody centre {da:.3e}",
        peak / 1e3,
        peak_plain / 1e3
    );
    assert!(
        peak > 1.5 * peak_plain,
        "{peak} against the plain line's {peak_plain}"
    );
    assert!(dq < 0.02 && da < 1e-3, "{dq} {da}");
}

/// The shipped `VehicleTrack.ssp` read by the harness's SSP reader (components, parameter sets
/// with the coupled inputs' start values, connections, OMSimulator's step, the
/// DefaultExperiment) and run by its master in OMSimulator's manner (Jacobi, input derivatives
/// of the declared order, t ← t + h): the wheel loads and the carbody acceleration against the
/// monolithic vehicle-on-track model started from the same place.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_shipped_vehicle_track_ssp_runs_in_a_master_that_behaves_as_omsimulator() {
    use fmi_harness::ssp::Ssp;
    let path = crate::common::built("VehicleTrack.ssp");
    let ssp = Ssp::open(&path).unwrap();
    let fmus = ssp.fmus().unwrap();
    let h = ssp.step_size.expect("OMSimulator's FixedStepMaster step");
    let stop = ssp.stop_time.expect("a DefaultExperiment stop time");
    let mut outputs: Vec<String> = (1..=4)
        .map(|j| format!("vehicle.wheel_load[{j}]"))
        .collect();
    outputs.push("vehicle.acc_centre".into());
    let options = CosimOptions {
        outputs,
        ..CosimOptions::as_omsimulator(ssp.start_time, stop, h)
    };
    let r = ssp.run(&fmus, &options).expect("the SSP runs");
    // The reference starts its run-in where the SSP starts (x_start of the vehicle's set).
    let x_start = ssp
        .components
        .iter()
        .find(|c| c.name == "vehicle")
        .and_then(|c| c.parameters.iter().find(|(n, _)| n == "x_start"))
        .map(|(_, v)| match v {
            StartValue::Real(x) => *x,
            other => panic!("x_start: {other:?}"),
        })
        .unwrap();
    let dt = 1e-4;
    let t_pre = (RUN_IN / SPEED / dt).ceil() * dt;
    let reference = reference_from(&uic60(), dt, 10, x_start + SPEED * t_pre, stop - t_pre);
    let col = |name: &str| r.column(name).expect("recorded").to_vec();
    let q: Vec<Vec<f64>> = (1..=4)
        .map(|j| col(&format!("vehicle.wheel_load[{j}]")))
        .collect();
    let run = (
        r.time.iter().map(|t| t - t_pre).collect::<Vec<f64>>(),
        (0..r.time.len())
            .map(|k| std::array::from_fn(|j| q[j][k]))
            .collect::<Vec<[f64; 4]>>(),
        col("vehicle.acc_centre"),
    );
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let (dq, da, peak) = differences(&run, &reference, &q0);
    println!(
        "VehicleTrack.ssp at h = {:.0} µs, master as OMSimulator: wheel loads {dq:.3e} of the \
         dynamic peak ({:.2} kN), carbody centre {da:.3e}",
        h * 1e6,
        peak / 1e3
    );
    assert!(dq < 0.02 && da < 1e-3, "{dq} {da}");
}

/// `rail_z`'s time derivative at the start, with `der(x_load)` given in Initialization Mode after
/// `rail_z` was read there (the static state already built): v·∂w/∂x of the static deflection,
/// against the difference quotient of `rail_z` fed through at x ± 1 mm (the load moved at the
/// communication point, the state unchanged).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railtrack_fmu_output_derivative_at_the_start_follows_the_input_derivative() {
    use fmi_harness::Status;
    let fmu = open_fmu("RailTrack.fmu");
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (z1, x1) = (vr("rail_z[1]"), vr("x_load[1]"));
    let inst = fmu.instantiate("rate", true).unwrap();
    assert_eq!(inst.set_integer(&[vr("track")], &[2]), Status::Ok);
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    // A quarter bay past a sleeper, where the deflection has a slope.
    let (x, v) = (84.25 * 0.6, 50.0);
    let others: Vec<u32> = (2..=4).map(|j| vr(&format!("x_load[{j}]"))).collect();
    assert_eq!(
        inst.set_real(
            &[vr("force[1]"), x1, others[0], others[1], others[2]],
            &[100e3, x, -1.0, -1.0, -1.0]
        ),
        Status::Ok
    );
    let _ = inst.get_real(&[z1]).unwrap();
    assert_eq!(
        inst.set_real_input_derivatives(&[x1], &[1], &[v]),
        Status::Ok
    );
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let rate = inst.get_real_output_derivatives(&[z1], &[1]).unwrap()[0];
    let d = 1e-3;
    let at = |xx: f64| {
        assert_eq!(inst.set_real(&[x1], &[xx]), Status::Ok);
        inst.get_real(&[z1]).unwrap()[0]
    };
    let quotient = v * (at(x + d) - at(x - d)) / (2.0 * d);
    println!("d rail_z/dt at the start: {rate:.6e} m/s, difference quotient {quotient:.6e}");
    assert!(quotient.abs() > 1e-5, "{quotient}");
    assert!(
        (rate - quotient).abs() < 1e-3 * quotient.abs(),
        "{rate} against {quotient}"
    );
}
