//! The wall time of a co-simulated train passage over RailBridge.fmu with its track layer,
//! beside the same passage over the bare deck, both through the project's master:
//!
//! ```text
//! cargo run --release -p fmu-build && cargo run --release --example bridge_track_passage [COACHES]
//! ```
//!
//! COACHES (default 10) coaches of RailVehicle.fmu at 26.4 m pitch, 200 km/h, over the default
//! 25-m span, from wheelset 1 at x = −20 m until it is 300 m on, every FMU starting in the
//! coupled static equilibrium. With the track layer: UIC60, the approaches long enough for the
//! whole train plus 20 m, coupled at 10 µs (Gauss–Seidel, linear extrapolation); the bare deck
//! at 0.1 ms. Prints the wall times, the steps and the extreme wheel loads; asserts nothing.

use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, Extrapolation, Scheme};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::system::{train_connections, vehicle_name};
use railvib::bridge::track_on_span::TrackOnSpan;
use railvib::bridge::BridgeParams;
use railvib::fmu::vehicle::starts::{external_track_starts, Start};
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
fn passage(vehicle: &Fmu, bridge: &Fmu, coaches: usize, layer: bool) -> (f64, usize, f64, f64) {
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
    let h = if layer { 1e-5 } else { 1e-4 };
    let mut bpars = vec![(
        "n_loads".to_string(),
        StartValue::Integer(4 * coaches as i32),
    )];
    let rail_z = if layer {
        bpars.push(("track_layer".into(), StartValue::Integer(1)));
        bpars.push(("approach".into(), StartValue::Real(approach)));
        bpars.push(("h_max".into(), StartValue::Real(h)));
        let tp = TrackParams {
            elements_per_bay: 4,
            ..TrackParams::uic60_zhai().both_rails()
        };
        TrackOnSpan::laid(&bp, &tp, approach)
            .unwrap()
            .static_rail_z(&loads)
    } else {
        vec![0.0; loads.len()]
    };
    for (l, (x, f)) in loads.iter().enumerate() {
        bpars.push((format!("force[{}]", l + 1), StartValue::Real(*f)));
        bpars.push((format!("x_load[{}]", l + 1), StartValue::Real(*x)));
    }
    let mut components = vec![Component {
        name: "bridge".into(),
        fmu: bridge,
        parameters: bpars,
    }];
    for c in 0..coaches {
        let x0 = X_FRONT - c as f64 * PITCH;
        let mut vp: Vec<(String, StartValue)> = external_track_starts(&p, SPEED, x0)
            .into_iter()
            .map(|(n, v)| {
                let v = match v {
                    Start::Real(x) => StartValue::Real(x),
                    Start::Integer(i) => StartValue::Integer(i),
                };
                (n.to_string(), v)
            })
            .collect();
        for j in 0..4 {
            vp.push((
                format!("rail_z[{}]", j + 1),
                StartValue::Real(rail_z[4 * c + j]),
            ));
        }
        components.push(Component {
            name: vehicle_name(c + 1, coaches),
            fmu: vehicle,
            parameters: vp,
        });
    }
    let connections: Vec<Connection> = train_connections(coaches)
        .iter()
        .map(|l| {
            Connection::new(
                format!("{}.{}", l.from.0, l.from.1),
                format!("{}.{}", l.to.0, l.to.1),
            )
        })
        .collect();
    let outputs: Vec<String> = (1..=coaches)
        .flat_map(|c| (1..=4).map(move |j| format!("{}.wheel_load[{j}]", vehicle_name(c, coaches))))
        .collect();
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
    let (vehicle, bridge) = (fmu("RailVehicle.fmu"), fmu("RailBridge.fmu"));
    println!(
        "{coaches} coaches at 200 km/h, {TRAVEL} m from x = {X_FRONT} m, co-simulated (Gauss-Seidel, linear)"
    );
    println!("deck                       step    steps     wall [s]  wheel load min / max [kN]");
    for (layer, name) in [(false, "bare deck"), (true, "track layer (UIC60)")] {
        let (wall, steps, lo, hi) = passage(&vehicle, &bridge, coaches, layer);
        let h = if layer { "10 µs" } else { "0.1 ms" };
        println!("{name:<26} {h:>6} {steps:>8} {wall:>12.1}  {lo:.1} / {hi:.1}");
    }
}
