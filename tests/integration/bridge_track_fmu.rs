//! RailBridge.fmu with its track layer (`track_layer` = 1): the ballasted track on the deck and
//! on both approaches. Coupled with RailVehicle.fmu through the project's master, against the
//! monolithic vehicle–track–bridge model (`railvib::bridge::tracked::monolithic_train_on_track`:
//! one Newmark system with the vehicle condensed onto its contacts); alone, against closed
//! forms; and its refusals.
//!
//! Needs target/fmu (scripts/test.sh builds it first). Seconds in a release build:
//! `cargo test --release --test integration bridge_track_fmu:: -- --include-ignored --nocapture`.

use crate::common::{fmu, open_fmu};
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, Extrapolation, Scheme};
use fmi_harness::{Fmu, StartValue, Status};
use railvib::bridge::coupled::{PassageSpec, Train, TrainPassage};
use railvib::bridge::track_on_span::{TrackOnSpan, TrackOnSpanStepper};
use railvib::bridge::tracked::{
    monolithic_train_on_track, OnDeck, RailProfile, TrackLayer, RUN_IN,
};
use railvib::bridge::BridgeParams;
use railvib::model::{Model, TrackModel, G};
use railvib::params::Params;
use railvib::track::TrackParams;

const SPEED: f64 = 200.0 / 3.6;
/// Track beyond each abutment: the coach (20 m between its outer wheelsets) starts on the
/// approach with 20 m of track behind it.
const APPROACH: f64 = 60.0;
/// Wheelset 1's position at t = 0 (after the reference's run-in), m from the left abutment.
const X0: f64 = -12.0;
const T_END: f64 = 1.0;

/// The track as RailBridge's defaults lay it (track = 1, 4 elements per bay).
fn laid(bp: &BridgeParams) -> TrackOnSpan {
    let tp = TrackParams {
        elements_per_bay: 4,
        ..TrackParams::uic60_zhai().both_rails()
    };
    TrackOnSpan::laid(bp, &tp, APPROACH).unwrap()
}

fn connections() -> Vec<Connection> {
    (1..=4)
        .flat_map(|j| {
            [
                Connection::new(
                    format!("vehicle.wheel_load[{j}]"),
                    format!("bridge.force[{j}]"),
                ),
                Connection::new(
                    format!("vehicle.x_wheelset[{j}]"),
                    format!("bridge.x_load[{j}]"),
                ),
                Connection::new(
                    format!("bridge.rail_z[{j}]"),
                    format!("vehicle.rail_z[{j}]"),
                ),
            ]
        })
        .collect()
}

/// The monolithic reference on the same laid track, sampled every `dt` (Newmark at
/// dt/substeps) from X0 at t = 0 after its run-in.
fn reference(bp: &BridgeParams, dt: f64, substeps: usize) -> TrainPassage {
    reference_from(bp, dt, substeps, X0, T_END)
}

/// [`reference`] with wheelset 1 at `x0` at t = 0 and the record to `t_end`.
fn reference_from(
    bp: &BridgeParams,
    dt: f64,
    substeps: usize,
    x0: f64,
    t_end: f64,
) -> TrainPassage {
    let span = laid(bp);
    let layer = TrackLayer {
        track: span.track().params().clone(),
        abutment: span.abutment(),
        profile: RailProfile::Smooth,
        on_deck: OnDeck::Ballast,
    };
    let spec = PassageSpec {
        speed: SPEED,
        x_start: x0,
        t_end,
        dt_out: dt,
        substeps,
    };
    monolithic_train_on_track(&Params::default(), &Train::single(), bp, &layer, &spec)
        .expect("the reference runs")
}

/// What a co-simulated passage records: t (from the reference's t = 0), the wheel loads, the
/// carbody centre's and the deck's midspan acceleration.
struct Run {
    time: Vec<f64>,
    wheel: Vec<[f64; 4]>,
    carbody: Vec<f64>,
    deck: Vec<f64>,
}

/// The co-simulated passage at step h, started where the reference's run-in starts, both FMUs
/// in the coupled static equilibrium (the vehicle's `rail_z` start values: the rail's static
/// deflection under the static wheel loads, which are the bridge's `force` start values).
fn cosimulated(vehicle: &Fmu, bridge: &Fmu, bp: &BridgeParams, h: f64, dt_ref: f64) -> Run {
    let p = Params::default();
    let t_pre = (RUN_IN / SPEED / dt_ref).ceil() * dt_ref;
    let x_start = X0 - SPEED * t_pre;
    let s = p.wheelset_positions();
    let x: Vec<f64> = (0..4).map(|j| x_start - (s[0] - s[j])).collect();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let span = laid(bp);
    let loads: Vec<(f64, f64)> = (0..4).map(|j| (x[j], q0[j])).collect();
    let st = TrackOnSpanStepper::new(&span, 1e-4, &loads).unwrap();
    let mut vp = vec![
        ("track_model".to_string(), StartValue::Integer(5)),
        ("speed".to_string(), StartValue::Real(SPEED)),
        ("x_start".to_string(), StartValue::Real(x_start)),
    ];
    let mut bpars = vec![
        ("track_layer".to_string(), StartValue::Integer(1)),
        ("approach".to_string(), StartValue::Real(APPROACH)),
        ("h_max".to_string(), StartValue::Real(h)),
    ];
    for j in 0..4 {
        let k = j + 1;
        vp.push((
            format!("rail_z[{k}]"),
            StartValue::Real(span.rail_z(&st.y, x[j])),
        ));
        bpars.push((format!("force[{k}]"), StartValue::Real(q0[j])));
        bpars.push((format!("x_load[{k}]"), StartValue::Real(x[j])));
    }
    let components = [
        Component {
            name: "bridge".into(),
            fmu: bridge,
            parameters: bpars,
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
    outputs.push("bridge.acc_midspan".into());
    let options = CosimOptions {
        stop_time: t_pre + T_END,
        step_size: h,
        scheme: Scheme::GaussSeidel,
        extrapolation: Extrapolation::Linear,
        outputs,
        ..CosimOptions::default()
    };
    let r = cosimulate(&components, &connections(), &options).expect("the co-simulation runs");
    Run::of(&r, "vehicle", t_pre)
}

impl Run {
    /// The record of a co-simulation `r` started `t_pre` before the reference's t = 0, the
    /// wheel loads read from component `wheels` (the vehicle's at the contact, the bridge's
    /// when it carries the wheelsets).
    fn of(r: &fmi_harness::cosim::CosimResult, wheels: &str, t_pre: f64) -> Run {
        let col = |name: &str| r.column(name).expect("recorded").to_vec();
        let q: Vec<Vec<f64>> = (1..=4)
            .map(|j| col(&format!("{wheels}.wheel_load[{j}]")))
            .collect();
        Run {
            time: r.time.iter().map(|t| t - t_pre).collect(),
            wheel: (0..r.time.len())
                .map(|k| std::array::from_fn(|j| q[j][k]))
                .collect(),
            carbody: col("vehicle.acc_centre"),
            deck: col("bridge.acc_midspan"),
        }
    }
}

/// The worst differences over t ≥ 0, each relative to the reference's peak: the wheel loads'
/// (of their dynamic part), the carbody centre's and the deck's midspan acceleration; and the
/// reference's dynamic wheel-load peak, N.
fn differences(run: &Run, r: &TrainPassage, q0: &[f64]) -> ([f64; 3], f64) {
    let dt = r.time[1] - r.time[0];
    let mut worst = [0.0f64; 3];
    let mut peak = [0.0f64; 3];
    for (k, &t) in run.time.iter().enumerate() {
        let i = (t / dt).round();
        if t < -1e-9 || i as usize >= r.time.len() || (r.time[i as usize] - t).abs() > 1e-9 {
            continue;
        }
        let i = i as usize;
        for (j, q0j) in q0.iter().enumerate() {
            worst[0] = worst[0].max((run.wheel[k][j] - r.wheel_load[i][j]).abs());
            peak[0] = peak[0].max((r.wheel_load[i][j] - q0j).abs());
        }
        worst[1] = worst[1].max((run.carbody[k] - r.carbody[i][0][0]).abs());
        peak[1] = peak[1].max(r.carbody[i][0][0].abs());
        worst[2] = worst[2].max((run.deck[k] - r.acc_midspan[i]).abs());
        peak[2] = peak[2].max(r.acc_midspan[i].abs());
    }
    (std::array::from_fn(|m| worst[m] / peak[m]), peak[0])
}

/// A coach at 200 km/h from the left approach over the 25-m span (default RailBridge, UIC60
/// track): co-simulated at 20 and 10 µs (FMI 2.0, Gauss–Seidel with the bridge first, linear
/// extrapolation), the wheel loads, the carbody and the deck accelerations approach the
/// monolithic model's (Newmark at 10 µs) as the step falls; FMI 3.0 gives the 2.0 numbers.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_cosimulated_vehicle_on_railbridge_with_its_track_layer_matches_the_monolithic_model() {
    let (vehicle, bridge) = (fmu(), open_fmu("RailBridge.fmu"));
    let (vehicle3, bridge3) = (
        open_fmu("fmi3/RailVehicle.fmu"),
        open_fmu("fmi3/RailBridge.fmu"),
    );
    let bp = BridgeParams::default();
    let dt = 1e-4;
    let r = reference(&bp, dt, 10);
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let mut rows = Vec::new();
    for h in [2e-5, 1e-5] {
        let run = cosimulated(&vehicle, &bridge, &bp, h, dt);
        rows.push((h, differences(&run, &r, &q0)));
    }
    let (d3, _) = differences(&cosimulated(&vehicle3, &bridge3, &bp, 2e-5, dt), &r, &q0);
    for (h, (d, peak)) in &rows {
        println!(
            "FMI 2.0 h = {:.0} µs: wheel loads {:.3e} of the dynamic peak ({:.2} kN), carbody \
             centre {:.3e}, deck midspan {:.3e} of their peaks",
            h * 1e6,
            d[0],
            peak / 1e3,
            d[1],
            d[2]
        );
    }
    println!(
        "FMI 3.0 h = 20 µs: wheel loads {:.3e}, carbody {:.3e}, deck {:.3e}",
        d3[0], d3[1], d3[2]
    );
    let (e1, e2) = (rows[0].1 .0, rows[1].1 .0);
    assert!(e2[0] < 0.02 && e2[1] < 1e-3 && e2[2] < 0.02, "{e2:?}");
    assert!(
        e2[0] < e1[0],
        "the wheel loads approach the reference: {e1:?} → {e2:?}"
    );
    assert!(
        (0..3).all(|m| (d3[m] - e1[m]).abs() < 1e-9),
        "FMI 3.0 {d3:?} against 2.0 {e1:?}"
    );
}

/// The coach on the rigid track (RailVehicle `track_model` = 1) and RailBridge carrying its
/// wheelsets on the track layer (`track_layer` = 2), exchanging at step `h` with held inputs
/// (the wheelsets' rate goes to the vehicle's `eta_rate`), from the coupled static start
/// where the reference's run-in starts; the bridge's internal step is `h_max`.
fn cosimulated_wheelsets(
    vehicle: &Fmu,
    bridge: &Fmu,
    h: f64,
    h_max: f64,
    dt_ref: f64,
    (scheme, extrapolation): (Scheme, Extrapolation),
) -> Run {
    let p = Params::default();
    let bp = BridgeParams::default();
    let t_pre = (RUN_IN / SPEED / dt_ref).ceil() * dt_ref;
    let x_start = X0 - SPEED * t_pre;
    let s = p.wheelset_positions();
    let x: Vec<f64> = (0..4).map(|j| x_start - (s[0] - s[j])).collect();
    let q0 = Model::build(&p, TrackModel::Rigid)
        .unwrap()
        .static_wheel_loads(G);
    let span = laid(&bp);
    let loads: Vec<(f64, f64)> = (0..4).map(|j| (x[j], q0[j])).collect();
    let rail = span.static_rail_z(&loads);
    let mut vp = vec![
        ("track_model".to_string(), StartValue::Integer(1)),
        ("speed".to_string(), StartValue::Real(SPEED)),
        ("x_start".to_string(), StartValue::Real(x_start)),
    ];
    let mut bpars = vec![
        ("track_layer".to_string(), StartValue::Integer(2)),
        ("approach".to_string(), StartValue::Real(APPROACH)),
        ("h_max".to_string(), StartValue::Real(h_max)),
    ];
    for j in 0..4 {
        let k = j + 1;
        vp.push((format!("eta[{k}]"), StartValue::Real(rail[j])));
        bpars.push((format!("force[{k}]"), StartValue::Real(q0[j])));
        bpars.push((format!("x_load[{k}]"), StartValue::Real(x[j])));
    }
    let components = [
        Component {
            name: "vehicle".into(),
            fmu: vehicle,
            parameters: vp,
        },
        Component {
            name: "bridge".into(),
            fmu: bridge,
            parameters: bpars,
        },
    ];
    let connections: Vec<Connection> = (1..=4)
        .flat_map(|j| {
            [
                ("vehicle.wheel_load", "bridge.force"),
                ("vehicle.x_wheelset", "bridge.x_load"),
                ("bridge.wheel_z", "vehicle.eta"),
                ("bridge.wheel_zdot", "vehicle.eta_rate"),
            ]
            .map(|(a, b)| Connection::new(format!("{a}[{j}]"), format!("{b}[{j}]")))
        })
        .collect();
    let mut outputs: Vec<String> = (1..=4).map(|j| format!("bridge.wheel_load[{j}]")).collect();
    outputs.push("vehicle.acc_centre".into());
    outputs.push("bridge.acc_midspan".into());
    let options = CosimOptions {
        stop_time: t_pre + T_END,
        step_size: h,
        scheme,
        extrapolation,
        outputs,
        ..CosimOptions::default()
    };
    let r = cosimulate(&components, &connections, &options).expect("the co-simulation runs");
    Run::of(&r, "bridge", t_pre)
}

/// The coach at 200 km/h over the default span, partitioned at the primary suspension
/// (`track_layer` = 2 with the vehicle on the rigid track), Gauss–Seidel with the vehicle
/// first and linear extrapolation: at a 1-ms and a 0.1-ms exchange the wheel loads, the
/// carbody and the deck accelerations are the monolithic model's (Newmark at 10 µs) within
/// 1 %, 0.1 % and 1 % of their peaks, and they approach it as the exchange step falls; FMI 3.0
/// gives the 2.0 numbers; a plain master (Jacobi, inputs held) stays within the same bounds at
/// 1 ms.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_vehicle_on_railbridge_carrying_its_wheelsets_matches_the_monolithic_model_at_1_ms() {
    let (vehicle, bridge) = (fmu(), open_fmu("RailBridge.fmu"));
    let (vehicle3, bridge3) = (
        open_fmu("fmi3/RailVehicle.fmu"),
        open_fmu("fmi3/RailBridge.fmu"),
    );
    let bp = BridgeParams::default();
    let dt = 1e-4;
    let r = reference(&bp, dt, 10);
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let gs = (Scheme::GaussSeidel, Extrapolation::Linear);
    let mut rows = Vec::new();
    for h in [1e-3, 1e-4] {
        let run = cosimulated_wheelsets(&vehicle, &bridge, h, 1e-5, dt, gs);
        rows.push((h, differences(&run, &r, &q0)));
    }
    let (d3, _) = differences(
        &cosimulated_wheelsets(&vehicle3, &bridge3, 1e-3, 1e-5, dt, gs),
        &r,
        &q0,
    );
    // A plain master: Jacobi, every input held (no input derivatives); RailBridge moves the
    // loads on at the rate of their last two positions, the vehicle takes eta_rate.
    let plain = (Scheme::Jacobi, Extrapolation::None);
    let (dp, _) = differences(
        &cosimulated_wheelsets(&vehicle, &bridge, 1e-3, 1e-5, dt, plain),
        &r,
        &q0,
    );
    for (h, (d, peak)) in &rows {
        println!(
            "wheelsets on the track, FMI 2.0, H = {:.1} ms: wheel loads {:.3e} of the dynamic \
             peak ({:.2} kN), carbody centre {:.3e}, deck midspan {:.3e} of their peaks",
            h * 1e3,
            d[0],
            peak / 1e3,
            d[1],
            d[2]
        );
    }
    println!(
        "FMI 3.0 H = 1 ms: wheel loads {:.3e}, carbody {:.3e}, deck {:.3e}",
        d3[0], d3[1], d3[2]
    );
    println!(
        "FMI 2.0 H = 1 ms, Jacobi, inputs held: wheel loads {:.3e}, carbody {:.3e}, deck {:.3e}",
        dp[0], dp[1], dp[2]
    );
    let (e1, e2) = (rows[0].1 .0, rows[1].1 .0);
    for e in [e1, e2, dp] {
        assert!(e[0] < 0.01 && e[1] < 1e-3 && e[2] < 0.01, "{e:?}");
    }
    assert!(
        e2[0] < e1[0] && e2[1] < e1[1],
        "the 0.1-ms exchange is closer: {e1:?} → {e2:?}"
    );
    assert!(
        (0..3).all(|m| (d3[m] - e1[m]).abs() < 1e-9),
        "FMI 3.0 {d3:?} against 2.0 {e1:?}"
    );
}

/// An initialised RailBridge instance with the track layer (UIC60, `approach` 30 m), load 1
/// at `x` carrying `p` from Initialization Mode (static start), the other loads off the track.
fn layered(fmu: &Fmu, name: &str, p: f64, x: f64) -> fmi_harness::Instance {
    let vr = |n: &str| fmu.vr(n).unwrap();
    let inst = fmu.instantiate(name, true).unwrap();
    assert_eq!(inst.set_integer(&[vr("track_layer")], &[1]), Status::Ok);
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    let mut vrs = vec![vr("force[1]"), vr("x_load[1]")];
    vrs.extend((2..=4).map(|j| vr(&format!("x_load[{j}]"))));
    assert_eq!(inst.set_real(&vrs, &[p, x, -1e3, -1e3, -1e3]), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

/// RailBridge with its track layer alone, on every platform (tests/common loads the
/// platform's binary):
/// * 100 kN at midspan bends the deck as the bare span's closed form P·L³/(48·EI) (the track
///   spreads the load over a few sleepers: −0.5 % or less), and the rail sinks into the track
///   by about the beam-on-elastic-foundation deflection P·β/(2k) of the pad and ballast on a
///   rigid base (k = (1/k_p + 1/k_b)⁻¹/d);
/// * a communication step above 20 µs is taken, and logged once as too long for a vehicle;
/// * a restored FMU state repeats the steps bit for bit, a serialized one too;
/// * ∂rail_z/∂x_load at a communication point is the rail's slope (difference of rail_z fed
///   through at x ± 1 mm);
/// * Model Exchange refuses `track_layer` = 1, and `track_layer` = 3 is refused, naming it.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railbridge_track_layer_static_states_partials_and_refusals() {
    use railvib::bridge::analytic::static_midspan_z;
    use railvib::track::Foundation;
    let fmu = open_fmu("RailBridge.fmu");
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (z1, f1, x1, zm) = (
        vr("rail_z[1]"),
        vr("force[1]"),
        vr("x_load[1]"),
        vr("z_midspan"),
    );
    let bp = BridgeParams::default();
    let p = 100e3;
    let inst = layered(&fmu, "static", p, bp.l / 2.0);
    let out = inst.get_real(&[z1, zm]).unwrap();
    let deck = static_midspan_z(p, bp.l, bp.ei);
    let tp = TrackParams::uic60_zhai().both_rails();
    let Foundation::Discrete(s) = &tp.foundation else {
        unreachable!()
    };
    let k = 1.0 / (1.0 / s.k_pad + 1.0 / s.k_ballast) / s.spacing;
    let beta = (k / (4.0 * tp.rail.ei)).powf(0.25);
    let sink = p * beta / (2.0 * k);
    println!(
        "100 kN at midspan: deck {:.4} mm (closed form {:.4} mm, {:+.2} %), rail into the track \
         {:.4} mm (beam on elastic foundation {:.4} mm, {:+.1} %)",
        -out[1] * 1e3,
        -deck * 1e3,
        (out[1] / deck - 1.0) * 100.0,
        (out[1] - out[0]) * 1e3,
        sink * 1e3,
        ((out[1] - out[0]) / sink - 1.0) * 100.0
    );
    assert!(
        (-0.005..0.0).contains(&(out[1] / deck - 1.0)),
        "{out:?} {deck}"
    );
    assert!(
        ((out[1] - out[0]) / sink - 1.0).abs() < 0.1,
        "{out:?} {sink}"
    );

    // A passage at 30 m/s with states saved, restored and serialized.
    let (v, h) = (30.0, 1e-4);
    let inst = layered(&fmu, "passage", p, -10.0);
    let mut t = 0.0;
    let mut saved = None;
    let mut after = Vec::new();
    for n in 0..400 {
        assert_eq!(inst.set_real(&[f1, x1], &[p, -10.0 + v * t]), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&[x1], &[1], &[v]),
            Status::Ok
        );
        if n == 200 {
            saved = Some(inst.get_fmu_state().unwrap());
        }
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
        if n >= 200 {
            after.push((t, inst.get_real(&[z1, zm]).unwrap()));
        }
        t += h;
    }
    // The 0.1-ms steps are above what a vehicle's contact couples at: said once, in the log.
    let warned = inst
        .log()
        .iter()
        .filter(|r| {
            r.message
                .contains("coupled with a vehicle's wheel-rail contact")
        })
        .count();
    assert_eq!(warned, 1, "{:?}", inst.log().last());
    let saved = saved.unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    let other = fmu.instantiate("restored", true).unwrap();
    let blob = other.deserialize_fmu_state(&bytes).unwrap();
    for (target, state) in [(&inst, &saved), (&other, &blob)] {
        assert_eq!(target.set_fmu_state(state), Status::Ok);
        for (tk, expect) in &after {
            assert_eq!(target.set_real(&[f1, x1], &[p, -10.0 + v * tk]), Status::Ok);
            assert_eq!(
                target.set_real_input_derivatives(&[x1], &[1], &[v]),
                Status::Ok
            );
            assert_eq!(target.do_step(*tk, h, true), Status::Ok);
            let got = target.get_real(&[z1, zm]).unwrap();
            assert!(
                got.iter()
                    .zip(expect)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "t = {tk}: {got:?} against {expect:?}"
            );
        }
    }

    // ∂rail_z/∂x_load at the point against rail_z fed through at x ± 1 mm.
    let x_now = -10.0 + v * t;
    assert_eq!(inst.set_real(&[f1, x1], &[p, x_now]), Status::Ok);
    let dz = inst
        .get_directional_derivative(&[z1], &[x1], &[1.0])
        .unwrap()[0];
    let fed = |x: f64| {
        assert_eq!(inst.set_real(&[x1], &[x]), Status::Ok);
        inst.get_real(&[z1]).unwrap()[0]
    };
    let e = 1e-3;
    let quotient = (fed(x_now + e) - fed(x_now - e)) / (2.0 * e);
    println!("d rail_z/d x_load: {dz:.6e} against the difference quotient {quotient:.6e}");
    assert!(
        (dz - quotient).abs() < 1e-3 * quotient.abs() + 1e-9,
        "{dz} {quotient}"
    );

    // Refusals, with a message naming the cause.
    let last = |i: &fmi_harness::Instance| {
        i.log()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    };
    let bad = fmu.instantiate("bad", true).unwrap();
    assert_eq!(bad.set_integer(&[vr("track_layer")], &[3]), Status::Error);
    assert!(last(&bad).contains("track_layer = 3"), "{}", last(&bad));
    let me = fmu.instantiate_me("me", true).unwrap();
    assert_eq!(me.set_integer(&[vr("track_layer")], &[1]), Status::Error);
    assert!(last(&me).contains("Co-Simulation only"), "{}", last(&me));
}

/// The shipped `VehicleTrackBridge.ssp` (the vehicle on the rigid track, RailBridgeTrack
/// carrying its wheelsets, a 1-ms step) read by the harness's SSP reader and run by its master in
/// OMSimulator's manner (Jacobi, input derivatives of the declared order, t ← t + h): the
/// wheel loads (RailBridge's `wheel_load`), the carbody and the deck accelerations against the
/// monolithic vehicle–track–bridge model started from the same place, within 1 %, 0.1 % and
/// 1 % of their peaks.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_shipped_vehicle_track_bridge_ssp_runs_in_a_master_that_behaves_as_omsimulator() {
    use fmi_harness::ssp::Ssp;
    let ssp = Ssp::open(&crate::common::built("VehicleTrackBridge.ssp")).unwrap();
    let fmus = ssp.fmus().unwrap();
    let h = ssp.step_size.expect("OMSimulator's FixedStepMaster step");
    let stop = ssp.stop_time.expect("a DefaultExperiment stop time");
    let mut outputs: Vec<String> = (1..=4).map(|j| format!("bridge.wheel_load[{j}]")).collect();
    outputs.push("vehicle.acc_centre".into());
    outputs.push("bridge.acc_midspan".into());
    let options = CosimOptions {
        outputs,
        ..CosimOptions::as_omsimulator(ssp.start_time, stop, h)
    };
    let r = ssp.run(&fmus, &options).expect("the SSP runs");
    let param = |comp: &str, name: &str| {
        ssp.components
            .iter()
            .find(|c| c.name == comp)
            .and_then(|c| c.parameters.iter().find(|(n, _)| n == name))
            .map(|(_, v)| match v {
                StartValue::Real(x) => *x,
                other => panic!("{name}: {other:?}"),
            })
            .unwrap()
    };
    assert_eq!(
        param("bridge", "approach"),
        APPROACH,
        "the test's laid track"
    );
    let x_start = param("vehicle", "x_start");
    let dt = 1e-4;
    let t_pre = (RUN_IN / SPEED / dt).ceil() * dt;
    let bp = BridgeParams::default();
    let reference = reference_from(&bp, dt, 10, x_start + SPEED * t_pre, stop - t_pre);
    let run = Run::of(&r, "bridge", t_pre);
    let q0 = Model::build(&Params::default(), TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let (d, peak) = differences(&run, &reference, &q0);
    println!(
        "VehicleTrackBridge.ssp at h = {:.0} µs (the vehicle on the rigid track, the wheelsets on the bridge's track), master as OMSimulator: wheel loads {:.3e} of \
         the dynamic peak ({:.2} kN), carbody centre {:.3e}, deck midspan {:.3e}",
        h * 1e6,
        d[0],
        peak / 1e3,
        d[1],
        d[2]
    );
    assert!(d[0] < 0.01 && d[1] < 1e-3 && d[2] < 0.01, "{d:?}");
}

/// RailBridge carrying its wheelsets (`track_layer` = 2) alone, on every platform:
/// * at the static start wheelset 1 rests on the rail at `eta[1]` above it, its contact
///   carrying `force[1]`, and the rail and deck are those of `track_layer` = 1 under the same
///   load (to rounding);
/// * in Initialization Mode ∂wheel_z/∂eta = 1, ∂wheel_load/∂force = 1 and ∂wheel_z/∂force =
///   ∂rail_z/∂force;
/// * held at rest the start stays the equilibrium (1-ms steps); moving, the output derivative
///   of `wheel_z` is `wheel_zdot`, no step-size warning is logged at 1 ms, and a restored FMU
///   state (in memory, serialized into another instance) repeats the steps bit for bit;
/// * Model Exchange refuses `track_layer` = 2.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railbridge_track_layer_with_wheelsets_static_states_partials_and_refusals() {
    let fmu = open_fmu("RailBridge.fmu");
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (f1, x1, e1) = (vr("force[1]"), vr("x_load[1]"), vr("eta[1]"));
    let (z1, w1, wd1, q1, zm) = (
        vr("rail_z[1]"),
        vr("wheel_z[1]"),
        vr("wheel_zdot[1]"),
        vr("wheel_load[1]"),
        vr("z_midspan"),
    );
    let bp = BridgeParams::default();
    let (p, eta) = (100e3, 2e-4);
    let start = |name: &str, layer: i32, x: f64| {
        let inst = fmu.instantiate(name, true).unwrap();
        assert_eq!(inst.set_integer(&[vr("track_layer")], &[layer]), Status::Ok);
        assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        let mut vrs = vec![f1, x1, e1];
        vrs.extend((2..=4).map(|j| vr(&format!("x_load[{j}]"))));
        assert_eq!(
            inst.set_real(&vrs, &[p, x, eta, -1e3, -1e3, -1e3]),
            Status::Ok
        );
        inst
    };
    let wheels = start("wheels", 2, bp.l / 2.0);
    let d = |unknown: u32, known: u32| {
        wheels
            .get_directional_derivative(&[unknown], &[known], &[1.0])
            .unwrap()[0]
    };
    let (dw_eta, dq_f, dw_f, dz_f) = (d(w1, e1), d(q1, f1), d(w1, f1), d(z1, f1));
    println!(
        "initialisation: dwheel_z/deta = {dw_eta}, dwheel_load/dforce = {dq_f}, dwheel_z/dforce \
         = {dw_f:.6e} (drail_z/dforce = {dz_f:.6e}) m/N"
    );
    assert!((dw_eta - 1.0).abs() < 1e-12 && (dq_f - 1.0).abs() < 1e-12);
    assert!(dz_f < 0.0 && (dw_f - dz_f).abs() < 1e-12 * dz_f.abs());
    assert_eq!(wheels.exit_initialization_mode(), Status::Ok);
    let plain = start("plain", 1, bp.l / 2.0);
    assert_eq!(plain.exit_initialization_mode(), Status::Ok);
    let a = wheels.get_real(&[z1, zm, w1, wd1, q1]).unwrap();
    let b = plain.get_real(&[z1, zm]).unwrap();
    println!(
        "static start: rail {:.6e} m, deck {:.6e} m (track_layer 1: {:.6e}, {:.6e}); wheel_z - \
         rail = {:.3e} m, wheel_load = {:.1} N",
        a[0],
        a[1],
        b[0],
        b[1],
        a[2] - a[0],
        a[4]
    );
    for (x, y) in a[..2].iter().zip(&b) {
        assert!((x - y).abs() < 1e-12 * y.abs(), "{a:?} {b:?}");
    }
    assert!(
        (a[2] - a[0] - eta).abs() < 1e-15 && a[3] == 0.0 && a[4] == p,
        "{a:?}"
    );
    // Held at rest: the start is the equilibrium of the stepped system.
    let h = 1e-3;
    for n in 0..100 {
        assert_eq!(wheels.do_step(n as f64 * h, h, true), Status::Ok);
    }
    let c = wheels.get_real(&[w1, wd1, q1]).unwrap();
    assert!(
        (c[0] - a[2]).abs() < 1e-12 && c[1].abs() < 1e-9 && (c[2] - p).abs() < 1e-6,
        "{c:?} from {a:?}"
    );

    // A passage at 30 m/s (the position with its derivative), 1-ms steps, states kept.
    let v = 30.0;
    let inst = start("passage", 2, -10.0);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let mut t = 0.0;
    let mut saved = None;
    let mut after = Vec::new();
    for n in 0..300 {
        assert_eq!(inst.set_real(&[f1, x1], &[p, -10.0 + v * t]), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&[x1], &[1], &[v]),
            Status::Ok
        );
        if n == 150 {
            saved = Some(inst.get_fmu_state().unwrap());
        }
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
        if n >= 150 {
            after.push((t, inst.get_real(&[w1, q1, zm]).unwrap()));
        }
        t += h;
    }
    let rate = inst.get_real_output_derivatives(&[w1], &[1]).unwrap()[0];
    let zdot = inst.get_real(&[wd1]).unwrap()[0];
    assert_eq!(rate.to_bits(), zdot.to_bits(), "{rate} {zdot}");
    assert!(
        inst.log()
            .iter()
            .all(|r| !r.message.contains("coupled with a vehicle")),
        "no step-size warning with the wheelsets"
    );
    let saved = saved.unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    let other = fmu.instantiate("restored", true).unwrap();
    let blob = other.deserialize_fmu_state(&bytes).unwrap();
    for (target, state) in [(&inst, &saved), (&other, &blob)] {
        assert_eq!(target.set_fmu_state(state), Status::Ok);
        for (tk, expect) in &after {
            assert_eq!(target.set_real(&[f1, x1], &[p, -10.0 + v * tk]), Status::Ok);
            assert_eq!(
                target.set_real_input_derivatives(&[x1], &[1], &[v]),
                Status::Ok
            );
            assert_eq!(target.do_step(*tk, h, true), Status::Ok);
            let got = target.get_real(&[w1, q1, zm]).unwrap();
            assert!(
                got.iter()
                    .zip(expect)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "t = {tk}: {got:?} against {expect:?}"
            );
        }
    }
    let me = fmu.instantiate_me("me", true).unwrap();
    assert_eq!(me.set_integer(&[vr("track_layer")], &[2]), Status::Error);
    let msg = me
        .log()
        .last()
        .map(|r| r.message.clone())
        .unwrap_or_default();
    assert!(msg.contains("Co-Simulation only"), "{msg}");
}

/// `railvib cosim --track uic60`: the coach over RailBridge carrying its wheelsets on the
/// track layer, co-simulated by the CLI (the coach on the rigid track, coupled at the primary
/// suspension, from the static start 10 m early), with `--reference` the monolithic
/// vehicle–track–bridge model on the same laid track (Newmark at 10 µs). Every printed figure
/// within 0.1 % of the reference's (measured 0.008 %), the wheel-load time series within
/// 5e-4 of its peak (2.7e-5); the wheel loads are
/// the track's, not the bare deck's (the bare deck's dynamic range is over twice as wide);
/// `--csv` and `--plot` are written.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_on_the_track_matches_the_monolithic_passage_on_it() {
    use crate::common::{built, railvib};
    let dir = std::env::temp_dir().join(format!("railvib-cosim-track-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("track.csv"), dir.join("track.svg"));
    let (vf, bf) = (built("RailVehicle.fmu"), built("RailBridge.fmu"));
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let args = [
        "cosim".to_string(),
        "--track".into(),
        "uic60".into(),
        "--t-end".into(),
        "1".into(),
        "--reference".into(),
        "--json".into(),
        "--vehicle-fmu".into(),
        path(&vf),
        "--bridge-fmu".into(),
        path(&bf),
        "--csv".into(),
        path(&csv),
        "--plot".into(),
        path(&svg),
    ];
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, out, err) = railvib(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["track"], "uic60", "{out}");
    let figures = v["figures"].as_object().unwrap();
    for (k, f) in figures {
        let e = f["rel_error"].as_f64().unwrap().abs();
        println!("{k}: {} ({e:.2e} off the reference)", f["value"]);
        assert!(e < 1e-3, "{k}: {e}");
    }
    let ew = v["reference"]["wheel_load_rel_error"].as_f64().unwrap();
    println!("wheel-load time series: {ew:.3e} of the reference's peak");
    assert!(ew < 5e-4, "{out}");
    // On the bare deck the same coach's wheel loads span 85.6–146.3 kN (issue 28); on the
    // track their range is less than half that.
    let (lo, hi) = (
        figures["min_wheel_load"]["value"].as_f64().unwrap(),
        figures["max_wheel_load"]["value"].as_f64().unwrap(),
    );
    assert!(
        lo > 95e3 && hi < 135e3 && hi - lo < 0.5 * (146.3e3 - 85.6e3),
        "{lo} {hi}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.contains("wheel_load_4") && header.contains("rail_z_1"),
        "{header}"
    );
    assert!(text.lines().count() > 1000);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// RailBridgeTrack.fmu, FMI 2.0 and 3.0, this platform's binary: RailBridge with its track
/// layer on by default. It declares no Model Exchange; in Initialization Mode, nothing set,
/// `track_layer` reads 2 and `h_max` 1e-5; a wheelset preloaded with 110 kN starts on the rail
/// carrying it (`wheel_load[1]`); rolling over the approach towards the span for 20 ms (1-ms
/// steps, 2000 internal steps of the layer: kept short for qemu), its outputs are bit for bit
/// RailBridge.fmu's with those two parameters set.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railbridgetrack_fmu_is_railbridge_with_the_wheelsets_on_the_track() {
    use fmi_harness::Interface;
    for (tracked, plain) in [
        ("RailBridgeTrack.fmu", "RailBridge.fmu"),
        ("fmi3/RailBridgeTrack.fmu", "fmi3/RailBridge.fmu"),
    ] {
        let (t, b) = (open_fmu(tracked), open_fmu(plain));
        assert!(
            !t.supports_model_exchange() && b.supports_model_exchange(),
            "{tracked}"
        );
        let mut runs = Vec::new();
        for (fmu, set) in [(&t, false), (&b, true)] {
            // the scalar references of FmiInstance (FMI 3.0: positions in the scalar view)
            let md = fmu.model_description();
            let vr = |n: &str| md.variable(n).unwrap().scalar_ref();
            let inst = fmu
                .instantiate_any("b", Interface::CoSimulation, true, false)
                .unwrap();
            if set {
                inst.write_integer(&[vr("track_layer")], &[2]).unwrap();
                inst.write_real(&[vr("h_max")], &[1e-5]).unwrap();
            }
            inst.enter_initialization(None, 0.0, None).unwrap();
            let (mut layer, mut h_max) = ([0], [0.0]);
            inst.read_integer(&[vr("track_layer")], &mut layer).unwrap();
            inst.read_real(&[vr("h_max")], &mut h_max).unwrap();
            assert_eq!((layer[0], h_max[0]), (2, 1e-5), "{tracked} set: {set}");
            let (p, x0, v) = (110e3, -5.0, 200.0 / 3.6);
            let mut vrs = vec![vr("force[1]"), vr("x_load[1]")];
            vrs.extend((2..=4).map(|j| vr(&format!("x_load[{j}]"))));
            inst.write_real(&vrs, &[p, x0, -1e3, -1e3, -1e3]).unwrap();
            inst.exit_initialization().unwrap();
            let outs = [
                vr("wheel_load[1]"),
                vr("wheel_z[1]"),
                vr("rail_z[1]"),
                vr("z_midspan"),
                vr("acc_midspan"),
            ];
            let mut y = vec![0.0; outs.len()];
            inst.read_real(&outs, &mut y).unwrap();
            assert!(
                (y[0] - p).abs() < 1e-6 * p,
                "{tracked}: static wheel load {}",
                y[0]
            );
            let h = 1e-3;
            let mut record = Vec::new();
            for k in 0..20 {
                let t = k as f64 * h;
                inst.write_real(&[vr("x_load[1]")], &[x0 + v * t]).unwrap();
                inst.step(t, h).unwrap();
                inst.read_real(&outs, &mut y).unwrap();
                record.extend_from_slice(&y);
            }
            runs.push(record);
        }
        assert_eq!(runs[0], runs[1], "{tracked} against {plain}");
        assert!(
            runs[0].chunks(5).any(|y| y[0] != 110e3),
            "the passage moves the wheel load"
        );
    }
}
