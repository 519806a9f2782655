//! Many instances of the packaged FMU (target/fmu/RailVehicle.fmu, or
//! `$CARGO_TARGET_DIR/fmu/…`; built by `cargo run --release -p fmu-build`) stepped concurrently
//! from several threads through the project's importer give exactly — bit for bit — the results
//! of stepping them one after the other: the library shares no mutable state between instances.
//!
//! The instances differ (all four track models, inputs or the internal irregularity generator,
//! held or linearly interpolated inputs, two step sizes), each thread owns several and steps
//! them in turn, so calls of different instances interleave within and across threads; an FMU
//! state is taken, serialized, restored and freed half-way. Model-Exchange instances
//! (integrated by RK4 through fmi2SetTime / fmi2SetContinuousStates / fmi2GetDerivatives) are
//! held to the same, and so is the FMI 3.0 edition (`fmi3/RailVehicle.fmu`).

use crate::common;
use common::fmu;
use fmi_harness::{FmiInstance, Fmu, Instance, Interface, Status, VariableKind};

const INSTANCES: usize = 24;
const THREADS: usize = 4;
const STEPS: usize = 600;

/// What distinguishes instance `k`.
#[derive(Debug, Clone, Copy)]
struct Case {
    track: i32,
    generator: bool,
    ramps: bool,
    h: f64,
    phase: f64,
}

fn case(k: usize) -> Case {
    Case {
        track: 1 + (k % 4) as i32,
        generator: k % 6 == 5,
        ramps: k % 3 == 1,
        h: if k % 2 == 0 { 1e-3 } else { 2.5e-4 },
        phase: 0.37 * k as f64,
    }
}

/// One running instance and the outputs it produced, step by step.
struct Run {
    inst: Instance,
    case: Case,
    t: f64,
    eta: [u32; 4],
    outputs: Vec<u32>,
    record: Vec<u64>,
}

impl Run {
    fn new(fmu: &Fmu, k: usize) -> Run {
        let c = case(k);
        let inst = fmu.instantiate(&format!("thread-test-{k}"), false).unwrap();
        let track = fmu.vr("track_model").unwrap();
        assert_eq!(inst.set_integer(&[track], &[c.track]), Status::Ok);
        if c.generator {
            let source = fmu.vr("irregularity_source").unwrap();
            let seed = fmu.vr("seed").unwrap();
            assert_eq!(
                inst.set_integer(&[source, seed], &[1, k as i32]),
                Status::Ok
            );
        }
        assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        assert_eq!(inst.exit_initialization_mode(), Status::Ok);
        let md = fmu.model_description();
        let outputs = md
            .outputs()
            .filter(|v| matches!(v.kind, VariableKind::Real(_)))
            .map(|v| v.value_reference)
            .collect::<Vec<_>>();
        assert!(outputs.len() >= 50, "{} outputs", outputs.len());
        let eta = std::array::from_fn(|j| fmu.vr(&format!("eta[{}]", j + 1)).unwrap());
        Run {
            inst,
            case: c,
            t: 0.0,
            eta,
            outputs,
            record: Vec::with_capacity(STEPS * 60),
        }
    }

    fn input(&self, t: f64, j: usize) -> (f64, f64) {
        let w = 2.0 * std::f64::consts::PI * (1.3 + 0.7 * j as f64);
        let a = 1e-3 * (1.0 + 0.1 * j as f64);
        let arg = w * t + self.case.phase + j as f64;
        (a * arg.sin(), a * w * arg.cos())
    }

    fn step(&mut self, n: usize) {
        let c = self.case;
        if !c.generator {
            let (u, du): (Vec<f64>, Vec<f64>) = (0..4).map(|j| self.input(self.t, j)).unzip();
            assert_eq!(self.inst.set_real(&self.eta, &u), Status::Ok);
            if c.ramps {
                assert_eq!(
                    self.inst
                        .set_real_input_derivatives(&self.eta, &[1; 4], &du),
                    Status::Ok
                );
            }
        }
        if n == STEPS / 2 {
            // A state round trip half-way: taken, serialized, deserialized, restored.
            let s = self.inst.get_fmu_state().unwrap();
            let bytes = self.inst.serialize_fmu_state(&s).unwrap();
            let back = self.inst.deserialize_fmu_state(&bytes).unwrap();
            assert_eq!(self.inst.set_fmu_state(&back), Status::Ok);
            self.record.push(bytes.len() as u64);
        }
        // A (linear-model) loss of contact after the input jumps is logged, the step is OK.
        assert!(self.inst.do_step(self.t, c.h, true).is_success());
        self.t += c.h;
        let y = self.inst.get_real(&self.outputs).unwrap();
        self.record.extend(y.iter().map(|v| v.to_bits()));
    }
}

fn serial(fmu: &Fmu) -> Vec<Vec<u64>> {
    (0..INSTANCES)
        .map(|k| {
            let mut r = Run::new(fmu, k);
            for n in 0..STEPS {
                r.step(n);
            }
            r.record
        })
        .collect()
}

fn concurrent(fmu: &Fmu) -> Vec<Vec<u64>> {
    let mut results: Vec<Option<Vec<u64>>> = (0..INSTANCES).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|th| {
                scope.spawn(move || {
                    // Thread `th` owns instances th, th + THREADS, …, created on this thread, and
                    // steps them in turn.
                    let mut runs: Vec<(usize, Run)> = (th..INSTANCES)
                        .step_by(THREADS)
                        .map(|k| (k, Run::new(fmu, k)))
                        .collect();
                    for n in 0..STEPS {
                        for (_, r) in runs.iter_mut() {
                            r.step(n);
                        }
                    }
                    runs.into_iter()
                        .map(|(k, r)| (k, r.record))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, rec) in h.join().expect("a stepping thread panicked") {
                results[k] = Some(rec);
            }
        }
    });
    results.into_iter().map(|r| r.unwrap()).collect()
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn concurrent_instances_give_the_serial_results_bit_for_bit() {
    let fmu = fmu();
    let reference = serial(&fmu);
    for round in 0..2 {
        let got = concurrent(&fmu);
        for (k, (a, b)) in reference.iter().zip(&got).enumerate() {
            assert_eq!(a.len(), b.len(), "instance {k}");
            if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
                panic!(
                    "round {round}, instance {k} ({:?}): record entry {i} differs: {:e} serial vs \
                     {:e} concurrent",
                    case(k),
                    f64::from_bits(a[i]),
                    f64::from_bits(b[i])
                );
            }
        }
    }
    // The cases really differ (otherwise the comparison would prove little).
    assert_ne!(reference[0], reference[4]);
    assert_ne!(reference[0], reference[1]);
    assert_eq!(fmu.live_instances(), 0);
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn instances_may_move_between_threads() {
    // FMI 2.0 ties an instance to no thread: create here, step on another, free on a third.
    let fmu = fmu();
    let mut r = Run::new(&fmu, 2);
    for n in 0..10 {
        r.step(n);
    }
    let r = std::thread::spawn(move || {
        let mut r = r;
        for n in 10..20 {
            r.step(n);
        }
        r
    })
    .join()
    .unwrap();
    let record = std::thread::spawn(move || r.record).join().unwrap();
    let mut s = Run::new(&fmu, 2);
    for n in 0..20 {
        s.step(n);
    }
    assert_eq!(record, s.record);
}

/// One Model-Exchange instance integrated by explicit RK4 through the importer: its
/// derivatives and outputs, as bits.
struct MeRun {
    inst: Instance,
    x: Vec<f64>,
    outputs: Vec<u32>,
    record: Vec<u64>,
}

const ME_INSTANCES: usize = 12;
const ME_STEPS: usize = 150;
const ME_H: f64 = 1e-5;

impl MeRun {
    fn new(fmu: &Fmu, k: usize) -> MeRun {
        let inst = fmu
            .instantiate_me(&format!("me-thread-{k}"), false)
            .unwrap();
        let track = fmu.vr("track_model").unwrap();
        assert_eq!(
            inst.set_integer(&[track], &[1 + (k % 5) as i32]),
            Status::Ok
        );
        if k % 4 == 3 {
            let source = fmu.vr("irregularity_source").unwrap();
            assert_eq!(inst.set_integer(&[source], &[1]), Status::Ok);
        }
        assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        let eta: Vec<u32> = (1..=4)
            .map(|j| fmu.vr(&format!("eta[{j}]")).unwrap())
            .collect();
        let u: Vec<f64> = (0..4)
            .map(|j| 1e-4 * (0.3 * (k + j) as f64).sin())
            .collect();
        assert_eq!(inst.set_real(&eta, &u), Status::Ok);
        assert_eq!(inst.exit_initialization_mode(), Status::Ok);
        inst.new_discrete_states().unwrap();
        assert_eq!(inst.enter_continuous_time_mode(), Status::Ok);
        // A displaced carbody, so that every instance moves.
        let mut x = inst.get_continuous_states().unwrap();
        x[0] += 1e-3 * (1 + k) as f64;
        let outputs = fmu
            .model_description()
            .outputs()
            .filter(|v| v.real().is_some())
            .map(|v| v.value_reference)
            .collect();
        MeRun {
            inst,
            x,
            outputs,
            record: Vec::new(),
        }
    }

    fn eval(&self, t: f64, x: &[f64]) -> Vec<f64> {
        assert_eq!(self.inst.set_time(t), Status::Ok);
        assert_eq!(self.inst.set_continuous_states(x), Status::Ok);
        self.inst.get_derivatives().unwrap()
    }

    fn step(&mut self, n: usize) {
        let (t, h, nx) = (n as f64 * ME_H, ME_H, self.x.len());
        let x = self.x.clone();
        let k1 = self.eval(t, &x);
        let x2: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = self.eval(t + 0.5 * h, &x2);
        let x3: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = self.eval(t + 0.5 * h, &x3);
        let x4: Vec<f64> = (0..nx).map(|i| x[i] + h * k3[i]).collect();
        let k4 = self.eval(t + h, &x4);
        for i in 0..nx {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        assert_eq!(self.inst.set_time(t + h), Status::Ok);
        assert_eq!(self.inst.set_continuous_states(&self.x), Status::Ok);
        let y = self.inst.get_real(&self.outputs).unwrap();
        self.record.extend(k4.iter().chain(&y).map(|v| v.to_bits()));
    }
}

/// Model-Exchange instances (all five track models, inputs or the generator) integrated
/// concurrently on several threads give the serial results bit for bit.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn model_exchange_instances_on_threads_give_the_serial_results() {
    let fmu = fmu();
    let serial: Vec<Vec<u64>> = (0..ME_INSTANCES)
        .map(|k| {
            let mut r = MeRun::new(&fmu, k);
            (0..ME_STEPS).for_each(|n| r.step(n));
            r.record
        })
        .collect();
    let mut got: Vec<Option<Vec<u64>>> = (0..ME_INSTANCES).map(|_| None).collect();
    std::thread::scope(|scope| {
        let fmu = &fmu;
        let handles: Vec<_> = (0..THREADS)
            .map(|th| {
                scope.spawn(move || {
                    let mut runs: Vec<(usize, MeRun)> = (th..ME_INSTANCES)
                        .step_by(THREADS)
                        .map(|k| (k, MeRun::new(fmu, k)))
                        .collect();
                    for n in 0..ME_STEPS {
                        for (_, r) in runs.iter_mut() {
                            r.step(n);
                        }
                    }
                    runs.into_iter()
                        .map(|(k, r)| (k, r.record))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, rec) in h.join().expect("an integrating thread panicked") {
                got[k] = Some(rec);
            }
        }
    });
    for (k, (a, b)) in serial.iter().zip(got).enumerate() {
        assert!(
            b.as_ref() == Some(a),
            "ME instance {k} differs between serial and concurrent"
        );
    }
    assert_ne!(serial[0], serial[1]);
    assert_eq!(fmu.live_instances(), 0);
}

/// One FMI 3.0 instance's whole run (`case(k)`, held inputs: 3.0 has no input derivatives),
/// through the importer's edition-independent face; the outputs' bits, step by step.
fn run3(inst: &dyn FmiInstance, fmu: &Fmu, k: usize, steps: usize) -> Vec<u64> {
    let c = case(k);
    let md = fmu.model_description();
    // The importer names scalars of either edition by their scalar reference.
    let sref = |name: &str| md.variable(name).expect("a variable").scalar_ref();
    let track = sref("track_model");
    inst.write_integer(&[track], &[c.track]).unwrap();
    if c.generator {
        let (source, seed) = (sref("irregularity_source"), sref("seed"));
        inst.write_integer(&[source, seed], &[1, k as i32]).unwrap();
    }
    inst.enter_initialization(None, 0.0, None).unwrap();
    inst.exit_initialization().unwrap();
    let outputs: Vec<u32> = md
        .outputs()
        .filter(|v| matches!(v.kind, VariableKind::Real(_)))
        .map(|v| v.scalar_ref())
        .collect();
    assert!(outputs.len() >= 50, "{} outputs", outputs.len());
    let eta: Vec<u32> = (1..=4).map(|j| sref(&format!("eta[{j}]"))).collect();
    let mut y = vec![0.0; outputs.len()];
    let mut record = Vec::with_capacity(steps * outputs.len());
    for n in 0..steps {
        let t = n as f64 * c.h;
        if !c.generator {
            let u: Vec<f64> = (0..4)
                .map(|j| {
                    1e-3 * (2.0 * std::f64::consts::PI * (1.3 + 0.7 * j as f64) * t + c.phase).sin()
                })
                .collect();
            inst.write_real(&eta, &u).unwrap();
        }
        // A (linear-model) loss of contact after an input jump is logged, the step is OK.
        inst.step(t, c.h).unwrap();
        inst.read_real(&outputs, &mut y).unwrap();
        record.extend(y.iter().map(|v| v.to_bits()));
    }
    record
}

/// The FMI 3.0 edition (`fmi3/RailVehicle.fmu`: the same library through its fmi3 functions)
/// is held to the same: 16 instances stepped in turn on 4 threads give the serial results bit
/// for bit.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi3_concurrent_instances_give_the_serial_results_bit_for_bit() {
    const N: usize = 16;
    const STEPS3: usize = 300;
    let fmu = Fmu::open(&common::built("fmi3/RailVehicle.fmu")).expect("the FMI 3.0 FMU opens");
    assert_eq!(fmu.fmi_major(), 3);
    let make = |k: usize| {
        fmu.instantiate_any(
            &format!("fmi3-thread-{k}"),
            Interface::CoSimulation,
            false,
            false,
        )
        .unwrap()
    };
    let reference: Vec<Vec<u64>> = (0..N)
        .map(|k| run3(make(k).as_ref(), &fmu, k, STEPS3))
        .collect();
    let mut got: Vec<Option<Vec<u64>>> = (0..N).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|th| {
                let (fmu, make) = (&fmu, &make);
                scope.spawn(move || {
                    // Each thread runs its instances one after another, while the others run
                    // theirs: calls of different instances interleave across threads.
                    (th..N)
                        .step_by(THREADS)
                        .map(|k| (k, run3(make(k).as_ref(), fmu, k, STEPS3)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, rec) in h.join().expect("a stepping thread panicked") {
                got[k] = Some(rec);
            }
        }
    });
    for (k, (a, b)) in reference.iter().zip(got).enumerate() {
        assert!(
            *a == b.unwrap(),
            "FMI 3.0 instance {k} ({:?}) differs",
            case(k)
        );
    }
    assert_ne!(reference[0], reference[1]);
    assert_eq!(fmu.live_instances(), 0);
}
