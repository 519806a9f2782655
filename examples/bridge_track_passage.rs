//! The wall time of a co-simulated train passage over RailBridge.fmu with its track layer, the
//! wheels coupled at the contact (`track_layer = 1`) and with the wheelsets on the track
//! (`track_layer = 2`), beside the same passage over the bare deck, all through the project's
//! master:
//!
//! ```text
//! cargo run --release -p fmu-build && cargo run --release --example bridge_track_passage [COACHES [ROWS]]
//! ```
//!
//! ROWS: which of the three passages, e.g. `0,2` (default `0,1,2`: the bare deck, the track
//! layer at the contact, with the wheelsets).
//!
//! COACHES (default 10) coaches of RailVehicle.fmu at 26.4 m pitch, 200 km/h, over the default
//! 25-m span, from wheelset 1 at x = −20 m until it is 300 m on, every FMU starting in the
//! coupled static equilibrium, Gauss–Seidel with linear extrapolation. With the track layer:
//! UIC60, the approaches long enough for the whole train plus 20 m; at the contact
//! (RailVehicle `track_model = 5`) coupled at 10 µs, with the wheelsets on the track (the
//! coaches on the rigid track, coupled at the primary suspension) at 1 ms with RailBridge's
//! internal step 10 µs; the bare deck at 0.1 ms. Prints the wall times, the steps and the
//! extreme wheel loads; asserts nothing.

use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, Extrapolation, Scheme};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::Train;
use railvib::bridge::system::{train_connections, vehicle_name, wheelset_connections};
use railvib::bridge::system::{Link, WheelsetStart};
use railvib::bridge::track_on_span::TrackOnSpan;
use railvib::bridge::BridgeParams;
use railvib::fmu::bridge::starts::{wheelset_layer_starts, WheelsetLayer};
use railvib::fmu::track::variables::TRACK_UIC60;
use railvib::fmu::vehicle::starts::{external_track_starts, rigid_track_starts, Start};
use railvib::model::{Model, TrackModel, G};
use railvib::params::Params;
use railvib::track::TrackParams;
use std::path::PathBuf;
use std::time::Instant;

const SPEED: f64 = 200.0 / 3.6;
const PITCH: f64 = 26.4;
const X_FRONT: f64 = -20.0;
const TRAVEL: f64 = 300.0;

fn fmu(name: &str) -> Fmu {
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    let path = dir.join("fmu").join(name);
    Fmu::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (cargo run --release -p fmu-build)", path.display()))
}

/// One passage: wall time (s), steps, the lowest and highest wheel load (kN).
/// `layer`: 0 the bare deck, 1 the track layer coupled at the contact, 2 with the wheelsets.
fn passage(vehicle: &Fmu, bridge: &Fmu, coaches: usize, layer: i32) -> (f64, usize, f64, f64) {
    let p = Params::default();
    let bp = BridgeParams::default();
    let s = p.wheelset_positions();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    // Load 4(c−1)+j: coach c's wheelset j.
    let loads: Vec<(f64, f64)> = (0..coaches)
        .flat_map(|c| (0..4).map(move |j| (c, j)))
        .map(|(c, j)| (X_FRONT - c as f64 * PITCH - (s[0] - s[j]), q0[j]))
        .collect();
    let rear = loads.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
    let approach = (20.0 - rear).max(X_FRONT + TRAVEL + 20.0 - bp.l);
    let h = [1e-4, 1e-5, 1e-3][layer as usize];
    let value = |v| match v {
        Start::Real(x) => StartValue::Real(x),
        Start::Integer(i) => StartValue::Integer(i),
    };
    let mut bpars = vec![(
        "n_loads".to_string(),
        StartValue::Integer(4 * coaches as i32),
    )];
    let tp = TrackParams {
        elements_per_bay: 4,
        ..TrackParams::uic60_zhai().both_rails()
    };
    let span = || TrackOnSpan::laid(&bp, &tp, approach).unwrap();
    let rail_z = match layer {
        0 => vec![0.0; loads.len()],
        1 => {
            bpars.push(("track_layer".into(), StartValue::Integer(1)));
            bpars.push(("approach".into(), StartValue::Real(approach)));
            bpars.push(("h_max".into(), StartValue::Real(h)));
            span().static_rail_z(&loads)
        }
        _ => {
            let train = Train {
                coaches,
                coach_length: PITCH,
            };
            let start = WheelsetStart::new(&p, &train, &span(), X_FRONT).unwrap();
            let wl = WheelsetLayer {
                track: TRACK_UIC60,
                elements_per_bay: 4,
                approach,
                h_max: 1e-5,
            };
            let more = wheelset_layer_starts(&wl, &p, &start);
            bpars.extend(more.into_iter().map(|(n, v)| (n, value(v))));
            start.eta
        }
    };
    if layer < 2 {
        for (l, (x, f)) in loads.iter().enumerate() {
            bpars.push((format!("force[{}]", l + 1), StartValue::Real(*f)));
            bpars.push((format!("x_load[{}]", l + 1), StartValue::Real(*x)));
        }
    }
    let mut components = vec![Component {
        name: "bridge".into(),
        fmu: bridge,
        parameters: bpars,
    }];
    for c in 0..coaches {
        let x0 = X_FRONT - c as f64 * PITCH;
        let (starts, rail) = if layer == 2 {
            (rigid_track_starts(&p, SPEED, x0), "eta")
        } else {
            (external_track_starts(&p, SPEED, x0), "rail_z")
        };
        let mut vp: Vec<(String, StartValue)> = starts
            .into_iter()
            .map(|(n, v)| (n.to_string(), value(v)))
            .collect();
        for j in 0..4 {
            vp.push((
                format!("{rail}[{}]", j + 1),
                StartValue::Real(rail_z[4 * c + j]),
            ));
        }
        components.push(Component {
            name: vehicle_name(c + 1, coaches),
            fmu: vehicle,
            parameters: vp,
        });
    }
    let links: Vec<Link> = if layer == 2 {
        wheelset_connections(coaches)
    } else {
        train_connections(coaches)
    };
    let connections: Vec<Connection> = links
        .iter()
        .map(|l| {
            Connection::new(
                format!("{}.{}", l.from.0, l.from.1),
                format!("{}.{}", l.to.0, l.to.1),
            )
        })
        .collect();
    // The wheel–rail forces: the vehicles' at the contact, the bridge's with the wheelsets.
    let outputs: Vec<String> = if layer == 2 {
        (1..=4 * coaches)
            .map(|l| format!("bridge.wheel_load[{l}]"))
            .collect()
    } else {
        (1..=coaches)
            .flat_map(|c| {
                (1..=4).map(move |j| format!("{}.wheel_load[{j}]", vehicle_name(c, coaches)))
            })
            .collect()
    };
    let options = CosimOptions {
        stop_time: TRAVEL / SPEED,
        step_size: h,
        scheme: Scheme::GaussSeidel,
        extrapolation: Extrapolation::Linear,
        outputs: outputs.clone(),
        ..CosimOptions::default()
    };
    let start = Instant::now();
    let r = cosimulate(&components, &connections, &options).expect("the passage runs");
    let wall = start.elapsed().as_secs_f64();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for name in &outputs {
        for &q in r.column(name).unwrap() {
            (lo, hi) = (lo.min(q), hi.max(q));
        }
    }
    (wall, r.time.len() - 1, lo / 1e3, hi / 1e3)
}

fn main() {
    let coaches: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("COACHES: a number of coaches"))
        .unwrap_or(10);
    let rows: Vec<i32> = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "0,1,2".into())
        .split(',')
        .map(|r| r.parse().expect("ROWS: 0, 1 or 2, separated by commas"))
        .collect();
    let (vehicle, bridge) = (fmu("RailVehicle.fmu"), fmu("RailBridge.fmu"));
    println!(
        "{coaches} coaches at 200 km/h, {TRAVEL} m from x = {X_FRONT} m, co-simulated (Gauss-Seidel, linear)"
    );
    println!(
        "deck                           step    steps     wall [s]  wheel load min / max [kN]"
    );
    for (layer, name, h) in [
        (0, "bare deck", "0.1 ms"),
        (1, "track layer, at the contact", "10 µs"),
        (2, "track layer with the wheelsets", "1 ms"),
    ] {
        if !rows.contains(&layer) {
            continue;
        }
        let (wall, steps, lo, hi) = passage(&vehicle, &bridge, coaches, layer);
        println!("{name:<30} {h:>6} {steps:>8} {wall:>12.1}  {lo:.1} / {hi:.1}");
    }
}
