//! The cost of a Co-Simulation step of RailTrack.fmu and of RailBridge.fmu with its track layer
//! beside the bare RailBridge.fmu's, all loaded
//! through the project's importer and stepped under the same four moving loads (one coach's
//! wheelsets, 100 kN each, 200 km/h), in one process, the best of five repeats:
//!
//! ```text
//! cargo run --release -p fmu-build && cargo run --release --example track_step_cost
//! ```
//!
//! Printed per communication step, for h = 10 µs (RailTrack's coupling step with a vehicle),
//! 0.1 ms and 1 ms (RailTrack takes ⌈h/h_max⌉ internal steps, h_max = 50 µs), and for both
//! presets (UIC60 and TTB-2D), for RailBridge with its track layer (UIC60, 30 m of track
//! beyond each abutment: 85 m) and with the track layer carrying the wheelsets
//! (`track_layer = 2`, `h_max` = 10 µs, its coupling setting), against the bare modal span (10
//! modes). Measures; asserts nothing.

use fmi_harness::{Fmu, Instance, Status};
use std::path::PathBuf;
use std::time::Instant;

fn fmu(name: &str) -> Fmu {
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    let path = dir.join("fmu").join(name);
    Fmu::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (cargo run --release -p fmu-build)", path.display()))
}

/// An initialised instance with `ints` set (and `h_max` = 10 µs with `track_layer` = 2), the
/// loads at `x0` − the wheelset offsets.
fn instance(f: &Fmu, ints: &[(&str, i32)], x0: f64) -> Instance {
    let inst = f.instantiate("cost", false).unwrap();
    for (n, v) in ints {
        assert_eq!(inst.set_integer(&[f.vr(n).unwrap()], &[*v]), Status::Ok);
        if (*n, *v) == ("track_layer", 2) {
            assert_eq!(
                inst.set_real(&[f.vr("h_max").unwrap()], &[1e-5]),
                Status::Ok
            );
        }
    }
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    set_loads(f, &inst, x0);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

const OFFSETS: [f64; 4] = [0.0, 2.5, 17.5, 20.0];
const SPEED: f64 = 200.0 / 3.6;

fn set_loads(f: &Fmu, inst: &Instance, x0: f64) {
    for (j, o) in OFFSETS.iter().enumerate() {
        let k = j + 1;
        let vrs = [
            f.vr(&format!("force[{k}]")).unwrap(),
            f.vr(&format!("x_load[{k}]")).unwrap(),
        ];
        assert_eq!(inst.set_real(&vrs, &[100e3, x0 - o]), Status::Ok);
    }
}

/// Seconds per step over `n` steps of h (best of five runs, each on a fresh instance).
fn per_step(f: &Fmu, ints: &[(&str, i32)], x0: f64, h: f64, n: usize) -> f64 {
    let xs: Vec<u32> = (1..=4)
        .map(|k| f.vr(&format!("x_load[{k}]")).unwrap())
        .collect();
    let out: Vec<u32> = (1..=4)
        .map(|k| f.vr(&format!("rail_z[{k}]")).unwrap())
        .collect();
    let mut best = f64::INFINITY;
    let mut z = [0.0; 4];
    for _ in 0..5 {
        let inst = instance(f, ints, x0);
        let start = Instant::now();
        for k in 0..n {
            let t = k as f64 * h;
            set_loads(f, &inst, x0 + SPEED * t);
            assert_eq!(
                inst.set_real_input_derivatives(&xs, &[1; 4], &[SPEED; 4]),
                Status::Ok
            );
            assert_eq!(inst.do_step(t, h, true), Status::Ok);
            assert_eq!(inst.get_real_into(&out, &mut z), Status::Ok);
        }
        best = best.min(start.elapsed().as_secs_f64() / n as f64);
    }
    std::hint::black_box(z);
    best
}

fn main() {
    let (track, bridge) = (fmu("RailTrack.fmu"), fmu("RailBridge.fmu"));
    println!("per Co-Simulation step, 4 moving loads, best of 5 (µs)");
    println!(
        "h        RailTrack UIC60  RailTrack TTB-2D  RailBridge track layer  with wheelsets  RailBridge (bare, 10 modes)"
    );
    for (h, n) in [(1e-5, 20_000), (1e-4, 4_000), (1e-3, 400)] {
        let uic = per_step(&track, &[("track", 1)], 40.0, h, n);
        let ttb = per_step(&track, &[("track", 2)], 40.0, h, n);
        let layer = per_step(&bridge, &[("track_layer", 1)], 5.0, h, n);
        let wheels = per_step(&bridge, &[("track_layer", 2)], 5.0, h, n);
        let bare = per_step(&bridge, &[], 5.0, h, n);
        println!(
            "{:<8} {:>15.1}  {:>16.1}  {:>22.1}  {:>14.1}  {:>27.2}",
            format!("{} µs", h * 1e6),
            uic * 1e6,
            ttb * 1e6,
            layer * 1e6,
            wheels * 1e6,
            bare * 1e6
        );
    }
}
