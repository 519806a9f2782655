//! `fmi2DoStep` throughput through the C ABI (the `fmi2*` functions of the rlib, called
//! in-process exactly as an importer calls the .so) for every track model at 1 ms and 0.1 ms,
//! against the bare state update it must compute, timed alone in the same run:
//!
//! * `dostep/<model>/<h>` — one `fmi2DoStep` (held inputs, all four non-zero): call-sequence
//!   check, cached discretisation, state update and the 55 outputs;
//! * `cosim_cycle/<model>/<h>` — `fmi2SetReal` (4 inputs) + `fmi2DoStep` + `fmi2GetReal`
//!   (all 55 outputs): one master's communication step;
//! * `bare_gemv/<model>/<h>` — x ← Φx + Γ₀u + Γ₁u̇ as three nalgebra matrix–vector products
//!   into preallocated vectors (the same Φ, Γ₀, Γ₁ the FMU uses);
//! * `discrete_step/<model>/<h>` — the library's [`Discrete::step`] kernel alone.
//!
//! The inputs are held (u̇ = 0) in all four, as in the FMU's default stepping; the products with
//! Γ₁ are computed all the same. Real-time factor = h / (time per step). Run: `cargo bench
//! --bench dostep -- --warm-up-time 1 --measurement-time 3` (benches/run.sh does).

#[path = "../tests/common/c_abi.rs"]
mod c_abi;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::{DMatrix, DVector};
use railvib::fmi2::functions::*;
use railvib::fmi2::types::*;
use railvib::fmu::vehicle::variables::{IntParam, VR_ETA, VR_INT};
use railvib::fmu::vehicle::GUID;
use railvib::linear::statespace::{Discrete, StateSpace};
use railvib::linear::SecondOrder;
use railvib::model::{Model, TrackModel};
use railvib::params::Params;
use std::hint::black_box;
use std::time::Duration;

const ETA: [u32; 4] = [VR_ETA, VR_ETA + 1, VR_ETA + 2, VR_ETA + 3];
const U: [f64; 4] = [1e-3, -2e-3, 1.5e-3, 0.5e-3];
const DU: [f64; 4] = [0.0; 4];
const STEPS: [(f64, &str); 2] = [(1e-3, "1ms"), (1e-4, "0.1ms")];

/// An initialised instance (inputs set) of a track model, driven through the C ABI.
struct Slave(c_abi::Instance);

impl Slave {
    fn new(track: i32) -> Slave {
        let vr = VR_INT + IntParam::TrackModel as u32;
        let inst = c_abi::Instance::new("bench", GUID, &[(vr, track)]);
        // SAFETY: a live instance; arrays of four.
        let st = unsafe { fmi2SetReal(inst.0, ETA.as_ptr(), 4, U.as_ptr()) };
        assert_eq!(st, fmi2Status::fmi2OK);
        Slave(inst)
    }
}

/// The discrete system the FMU builds for a track model (default parameters, as the FMU).
fn discrete(track: TrackModel, h: f64) -> Discrete {
    let model = Model::build(&Params::default(), track).unwrap();
    Discrete::new(&StateSpace::new(&SecondOrder::assemble(&model)), h)
}

/// Every track model (the external track with its rail inputs left at 0: the same step).
fn models() -> [(i32, TrackModel); 5] {
    [
        (1, TrackModel::Rigid),
        (2, TrackModel::Elastic),
        (3, TrackModel::ExtendedRigid),
        (4, TrackModel::ExtendedElastic),
        (5, TrackModel::External),
    ]
}

fn label(track: TrackModel, d: &Discrete) -> String {
    format!("{}-{}dof", track.name(), d.phi.nrows() / 2)
}

fn bench_fmu(c: &mut Criterion, name: &str, per_step_io: bool) {
    let vrs = c_abi::output_vrs();
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(1));
    for (code, track) in models() {
        for (h, hname) in STEPS {
            let id = BenchmarkId::new(label(track, &discrete(track, h)), hname);
            let slave = Slave::new(code);
            let mut t = 0.0f64;
            let mut y = vec![0.0; vrs.len()];
            g.bench_function(id, |b| {
                b.iter(|| {
                    // SAFETY: a live instance; arrays of matching lengths.
                    unsafe {
                        if per_step_io {
                            fmi2SetReal(slave.0 .0, ETA.as_ptr(), 4, U.as_ptr());
                        }
                        let s = fmi2DoStep(slave.0 .0, black_box(t), h, 1);
                        if per_step_io {
                            fmi2GetReal(slave.0 .0, vrs.as_ptr(), vrs.len(), y.as_mut_ptr());
                        }
                        black_box(s);
                    }
                    t += h;
                })
            });
            // Every step above must have succeeded: the FMU's time is the sum of the steps.
            let mut last = 0.0;
            // SAFETY: a live instance and a valid out-pointer.
            let st = unsafe {
                fmi2GetRealStatus(
                    slave.0 .0,
                    fmi2StatusKind::fmi2LastSuccessfulTime,
                    &mut last,
                )
            };
            assert_eq!(st, fmi2Status::fmi2OK);
            assert_eq!(last, t, "a step failed");
        }
    }
    g.finish();
}

fn bench_dostep(c: &mut Criterion) {
    bench_fmu(c, "dostep", false);
}

fn bench_cosim_cycle(c: &mut Criterion) {
    bench_fmu(c, "cosim_cycle", true);
}

fn bench_bare(c: &mut Criterion) {
    let mut g = c.benchmark_group("bare_gemv");
    g.throughput(Throughput::Elements(1));
    for (_, track) in models() {
        for (h, hname) in STEPS {
            let d = discrete(track, h);
            let id = BenchmarkId::new(label(track, &d), hname);
            let n2 = d.phi.nrows();
            let mut x = DVector::from_element(n2, 1e-4);
            let mut y = DVector::zeros(n2);
            let u = DVector::from_row_slice(&U);
            let du = DVector::from_row_slice(&DU);
            g.bench_function(id, |b| {
                b.iter(|| {
                    bare_update(&d.phi, &d.gamma0, &d.gamma1, &mut x, &u, &du, &mut y);
                    black_box(&x);
                })
            });
        }
    }
    g.finish();
}

fn bench_kernel(c: &mut Criterion) {
    let mut g = c.benchmark_group("discrete_step");
    g.throughput(Throughput::Elements(1));
    for (_, track) in models() {
        for (h, hname) in STEPS {
            let d = discrete(track, h);
            let id = BenchmarkId::new(label(track, &d), hname);
            let n2 = d.phi.nrows();
            let mut x = DVector::from_element(n2, 1e-4);
            let mut scratch = DVector::zeros(n2);
            g.bench_function(id, |b| {
                b.iter(|| {
                    d.step(&mut x, black_box(&U), black_box(&DU), &mut scratch);
                    black_box(&x);
                })
            });
        }
    }
    g.finish();
}

/// Model Exchange: `fmi2GetDerivatives` alone, an integrator's evaluation
/// (`fmi2SetTime` + `fmi2SetContinuousStates` + `fmi2GetDerivatives`), and the bare
/// ẋ = A x + B u (nalgebra, preallocated) of the same state space, per track model.
fn bench_derivatives(c: &mut Criterion) {
    let nx = railvib::fmu::vehicle::variables::N_STATES;
    let mut g = c.benchmark_group("me_derivatives");
    g.throughput(Throughput::Elements(1));
    for (code, track) in models() {
        let model = Model::build(&Params::default(), track).unwrap();
        let ss = StateSpace::new(&SecondOrder::assemble(&model));
        let dof = ss.a.nrows() / 2;
        let name = format!("{}-{dof}dof", track.name());
        let vr = VR_INT + IntParam::TrackModel as u32;
        let inst = c_abi::Instance::new_me("bench", GUID, &[(vr, code)]);
        // SAFETY: a live instance; arrays of four.
        let st = unsafe { fmi2SetReal(inst.0, ETA.as_ptr(), 4, U.as_ptr()) };
        assert_eq!(st, fmi2Status::fmi2OK);
        let mut x = vec![1e-4; nx];
        let mut dx = vec![0.0; nx];
        g.bench_function(BenchmarkId::new("fmi2GetDerivatives", &name), |b| {
            b.iter(|| {
                // SAFETY: a live instance in continuous-time mode; `dx` has nx entries.
                let s = unsafe { fmi2GetDerivatives(inst.0, dx.as_mut_ptr(), nx) };
                black_box(s);
            })
        });
        let mut t = 0.0;
        g.bench_function(BenchmarkId::new("evaluation", &name), |b| {
            b.iter(|| {
                t += 1e-6;
                x[0] = t;
                // SAFETY: as above; `x` has nx entries.
                unsafe {
                    fmi2SetTime(inst.0, t);
                    fmi2SetContinuousStates(inst.0, x.as_ptr(), nx);
                    black_box(fmi2GetDerivatives(inst.0, dx.as_mut_ptr(), nx));
                }
            })
        });
        assert!(dx.iter().all(|v| v.is_finite()));
        let xs = DVector::from_element(2 * dof, 1e-4);
        let u = DVector::from_row_slice(&U);
        let mut d = DVector::zeros(2 * dof);
        g.bench_function(BenchmarkId::new("bare_ax_bu", &name), |b| {
            b.iter(|| {
                ss.a.mul_to(black_box(&xs), &mut d);
                d.gemv(1.0, &ss.b, black_box(&u), 1.0);
                black_box(&d);
            })
        });
    }
    g.finish();
}

/// x ← Φx + Γ₀u + Γ₁u̇ with nalgebra's gemv, nothing allocated.
#[inline(never)]
fn bare_update(
    phi: &DMatrix<f64>,
    g0: &DMatrix<f64>,
    g1: &DMatrix<f64>,
    x: &mut DVector<f64>,
    u: &DVector<f64>,
    du: &DVector<f64>,
    y: &mut DVector<f64>,
) {
    y.gemv(1.0, phi, x, 0.0);
    y.gemv(1.0, g0, u, 1.0);
    y.gemv(1.0, g1, du, 1.0);
    std::mem::swap(x, y);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench_dostep, bench_cosim_cycle, bench_bare, bench_kernel, bench_derivatives
}
criterion_main!(benches);
