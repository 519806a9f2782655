//! A fixed number of co-simulation cycles (or bare kernel steps) of one track model, for
//! instruction counts of the step path under callgrind or `perf stat`:
//!
//! ```text
//! valgrind --tool=callgrind target/release/examples/step_profile dostep 2 20000
//! ```
//!
//! Modes: `dostep` (fmi2DoStep alone), `cycle` (4 × fmi2SetReal + fmi2DoStep + fmi2GetReal of
//! all outputs), `kernel` (`Discrete::step` alone), `derivatives` (Model Exchange's
//! fmi2GetDerivatives), `bare_ax_bu` (A·x + B·u with nalgebra); then the track model (1…5) and
//! the number of steps.

#[path = "../tests/common/c_abi.rs"]
mod c_abi;

use nalgebra::DVector;
use railvib::fmi2::functions::*;
use railvib::fmi2::types::*;
use railvib::fmu::vehicle::variables::{IntParam, VR_ETA, VR_INT};
use railvib::fmu::vehicle::GUID;
use railvib::linear::statespace::{Discrete, StateSpace};
use railvib::linear::SecondOrder;
use railvib::model::{Model, TrackModel};
use railvib::params::Params;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("dostep", |s| s.as_str());
    let track: i32 = args
        .get(2)
        .map_or(2, |s| s.parse().expect("track model 1…5"));
    let steps: usize = args.get(3).map_or(20_000, |s| s.parse().expect("steps"));
    let h = 1e-3;
    let u = [1e-3, -2e-3, 1.5e-3, 0.5e-3];
    let eta = [VR_ETA, VR_ETA + 1, VR_ETA + 2, VR_ETA + 3];
    if mode == "kernel" {
        let tm = TrackModel::from_code(track).expect("track model 1…5");
        let model = Model::build(&Params::default(), tm).expect("model");
        let d = Discrete::new(&StateSpace::new(&SecondOrder::assemble(&model)), h);
        let n2 = d.phi.nrows();
        let mut x = DVector::from_element(n2, 1e-4);
        let mut s = DVector::zeros(n2);
        for _ in 0..steps {
            d.step(&mut x, black_box(&u), black_box(&[0.0; 4]), &mut s);
        }
        black_box(&x);
        return;
    }
    if mode == "bare_ax_bu" || mode == "derivatives" {
        derivatives(mode, track, steps);
        return;
    }
    let vrs = c_abi::output_vrs();
    let mut y = vec![0.0; vrs.len()];
    let vr = VR_INT + IntParam::TrackModel as u32;
    let inst = c_abi::Instance::new("profile", GUID, &[(vr, track)]);
    let c = inst.0;
    // SAFETY: a live instance and arrays of matching lengths for every call.
    unsafe {
        assert_eq!(
            fmi2SetReal(c, eta.as_ptr(), 4, u.as_ptr()),
            fmi2Status::fmi2OK
        );
        let mut t = 0.0;
        for _ in 0..steps {
            if mode == "cycle" {
                fmi2SetReal(c, eta.as_ptr(), 4, u.as_ptr());
            }
            black_box(fmi2DoStep(c, t, h, 1));
            if mode == "cycle" {
                fmi2GetReal(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr());
            }
            t += h;
        }
        black_box(&y);
    }
}

/// Model Exchange: `fmi2GetDerivatives` of an instance in continuous-time mode
/// (`derivatives`), or the bare ẋ = A·x + B·u of the same state space with nalgebra
/// (`bare_ax_bu`), `steps` times.
fn derivatives(mode: &str, track: i32, steps: usize) {
    let u = [1e-3, -2e-3, 1.5e-3, 0.5e-3];
    if mode == "bare_ax_bu" {
        let tm = TrackModel::from_code(track).expect("track model 1…5");
        let model = Model::build(&Params::default(), tm).expect("model");
        let ss = StateSpace::new(&SecondOrder::assemble(&model));
        let x = DVector::from_element(ss.a.nrows(), 1e-4);
        let u = DVector::from_row_slice(&u);
        let mut d = DVector::zeros(ss.a.nrows());
        for _ in 0..steps {
            ss.a.mul_to(black_box(&x), &mut d);
            d.gemv(1.0, &ss.b, black_box(&u), 1.0);
            black_box(&d);
        }
        return;
    }
    let nx = railvib::fmu::vehicle::variables::N_STATES;
    let eta = [VR_ETA, VR_ETA + 1, VR_ETA + 2, VR_ETA + 3];
    let vr = VR_INT + IntParam::TrackModel as u32;
    let inst = c_abi::Instance::new_me("profile", GUID, &[(vr, track)]);
    let mut dx = vec![0.0; nx];
    // SAFETY: a live instance in continuous-time mode; arrays of matching lengths.
    unsafe {
        assert_eq!(
            fmi2SetReal(inst.0, eta.as_ptr(), 4, u.as_ptr()),
            fmi2Status::fmi2OK
        );
        for _ in 0..steps {
            black_box(fmi2GetDerivatives(inst.0, dx.as_mut_ptr(), nx));
        }
    }
    black_box(&dx);
}
