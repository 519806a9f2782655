//! One FMU, three platforms: the x86_64 Linux binary (linux64) writes, for each scenario, its
//! ride from the start and a serialized FMU state part-way; the win64 binary (this test program
//! cross-compiled for Windows and run under Wine) and the aarch64-linux binary (this test
//! program cross-compiled for aarch64 and run under qemu) must give the same ride from the
//! start and, restored from that state, continue with the same outputs, bit for bit.
//!
//! On x86_64 Linux the test writes, for each scenario, the serialized state after `BEFORE`
//! steps and the inputs and outputs of all `BEFORE + AFTER` steps to
//! `$CARGO_TARGET_DIR/fmu/cross-platform/<scenario>.txt`, and the recorded outputs of a
//! vehicle–bridge passage through the project's co-simulation master to `passage.txt`; on
//! Windows and aarch64 it reads those files, rides each scenario from the start with the
//! recorded inputs, deserializes the state into a fresh instance (default parameters: the
//! state carries the scenario's), takes the remaining steps, runs the passage, and compares
//! every Real output's bits. `scripts/test.sh` runs the Linux suite before the other two.
//!
//! Why bits: every platform runs the same code, with the same rounding of every operation.
//! The step kernel fuses its multiply–adds on x86-64 with AVX and FMA (detected at run time)
//! and on aarch64 (always there), the same sums in the same order; the model's sin/cos/exp
//! come from the `libm` crate rather than the platform's C library (`railvib::math`); and the
//! matrix exponential (nalgebra, with matrixmultiply's x86 and Arm kernels for its products)
//! gives the same Φ and Γ in these scenarios. A difference is a failure, reported with its
//! size relative to the output's peak. (Before `railvib::math`, the internal generator's ride
//! differed by 1.5e-11 of its peak on Windows: mingw's sin; before the fused aarch64 kernel,
//! aarch64's rides by about 1e-14.) An x86-64 CPU without FMA would take the unfused kernel
//! and differ in the last bits: this test then fails on Windows too, and says so.
//!
//! Also checked on each platform: the importer loads that platform's binary
//! (`binaries/<platform>/`, or on aarch64 the aarch64 library beside the FMUs: FMI 2.0 has no
//! aarch64 folder) and hands the FMU a `file:///` URI of that platform's form
//! (`file:///C:/…` on Windows).

use crate::common;

use common::{bridge_fmu, fmu, fmu_dir, train_offsets};
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions};
use fmi_harness::model_description::{Causality, VariableKind};
use fmi_harness::{Fmu, Instance, StartValue, Status};
use std::path::PathBuf;

const STEP: f64 = 1e-3;
const BEFORE: usize = 400;
const AFTER: usize = 300;

/// A ride: which FMU, its start values, and the inputs at time t.
#[derive(Clone, Copy)]
struct Scenario {
    name: &'static str,
    bridge: bool,
    integers: &'static [(&'static str, i32)],
    reals: &'static [(&'static str, f64)],
    inputs: fn(f64) -> Vec<(&'static str, f64)>,
}

fn harmonic_eta(t: f64) -> Vec<(&'static str, f64)> {
    // 2 mm at 3.7 Hz under wheelset 1, delayed at 200 km/h for the others (a = 2.5 m,
    // l = 19 m in the 001 vehicle).
    let v = 200.0 / 3.6;
    let delays = [0.0, 2.5, 19.0, 21.5].map(|d| d / v);
    let names = ["eta[1]", "eta[2]", "eta[3]", "eta[4]"];
    (0..4)
        .map(|j| {
            let s = (t - delays[j]).max(0.0);
            (
                names[j],
                2e-3 * (2.0 * std::f64::consts::PI * 3.7 * s).sin(),
            )
        })
        .collect()
}

fn rail_dip(t: f64) -> Vec<(&'static str, f64)> {
    // A rail sagging 1.5 mm under all wheels, smoothly, as a bridge would.
    let z = -1.5e-3 * (1.0 - (-(t / 0.2).powi(2)).exp());
    ["rail_z[1]", "rail_z[2]", "rail_z[3]", "rail_z[4]"]
        .into_iter()
        .map(|n| (n, z))
        .collect()
}

fn moving_loads(t: f64) -> Vec<(&'static str, f64)> {
    let v = 200.0 / 3.6;
    let x = [0.0, -2.5, -19.0, -21.5].map(|d| d + v * t);
    vec![
        ("force[1]", 80e3),
        ("force[2]", 80e3),
        ("force[3]", 80e3),
        ("force[4]", 80e3),
        ("x_load[1]", x[0]),
        ("x_load[2]", x[1]),
        ("x_load[3]", x[2]),
        ("x_load[4]", x[3]),
    ]
}

/// Ten seed001 coaches' 40 axle loads of 100 kN entering the span at 200 km/h (coaches 26.4 m
/// apart, `common::train_offsets`), for the bridge with `n_loads = 40`: the first two coaches
/// cross the 25-m span within the recorded 0.7 s, up to four axles on it at once; the others
/// stand off it and must change nothing.
fn forty_loads(t: f64) -> Vec<(&'static str, f64)> {
    static TRAIN: std::sync::OnceLock<(Vec<String>, Vec<f64>)> = std::sync::OnceLock::new();
    let (names, offsets) = TRAIN.get_or_init(|| {
        let names = (1..=40)
            .map(|j| format!("force[{j}]"))
            .chain((1..=40).map(|j| format!("x_load[{j}]")))
            .collect();
        (names, train_offsets(10, 26.4))
    });
    let v = 200.0 / 3.6;
    let x = offsets.iter().map(|o| v * t - o);
    let values: Vec<f64> = std::iter::repeat(100e3).take(40).chain(x).collect();
    names.iter().map(String::as_str).zip(values).collect()
}

fn no_inputs(_: f64) -> Vec<(&'static str, f64)> {
    Vec::new()
}

const SCENARIOS: &[Scenario] = &[
    Scenario {
        name: "vehicle-rigid-harmonic",
        bridge: false,
        integers: &[("track_model", 1)],
        reals: &[("k_zc", 1.1e6)],
        inputs: harmonic_eta,
    },
    Scenario {
        name: "vehicle-elastic-generator",
        bridge: false,
        integers: &[("track_model", 2), ("irregularity_source", 1), ("seed", 7)],
        reals: &[],
        inputs: no_inputs,
    },
    Scenario {
        name: "vehicle-extended-rigid-harmonic",
        bridge: false,
        integers: &[("track_model", 3)],
        reals: &[],
        inputs: harmonic_eta,
    },
    Scenario {
        name: "vehicle-extended-elastic-generator",
        bridge: false,
        integers: &[
            ("track_model", 4),
            ("irregularity_source", 1),
            ("seed", 3),
            ("equipment", 2),
        ],
        reals: &[],
        inputs: no_inputs,
    },
    Scenario {
        name: "vehicle-external-rail",
        bridge: false,
        integers: &[("track_model", 5)],
        reals: &[],
        inputs: rail_dip,
    },
    Scenario {
        name: "bridge-moving-loads",
        bridge: true,
        integers: &[("n_modes", 6)],
        reals: &[("L", 30.0)],
        inputs: moving_loads,
    },
    Scenario {
        name: "bridge-forty-loads",
        bridge: true,
        integers: &[("n_loads", 40)],
        reals: &[],
        inputs: forty_loads,
    },
];

fn open(s: &Scenario) -> Fmu {
    if s.bridge {
        bridge_fmu()
    } else {
        fmu()
    }
}

fn instance(fmu: &Fmu, s: &Scenario, name: &str) -> Instance {
    let inst = fmu.instantiate(name, false).unwrap();
    let vr = |n: &str| fmu.vr(n).unwrap_or_else(|_| panic!("no variable {n}"));
    for (n, v) in s.integers {
        assert_eq!(inst.set_integer(&[vr(n)], &[*v]), Status::Ok, "{n}");
    }
    for (n, v) in s.reals {
        assert_eq!(inst.set_real(&[vr(n)], &[*v]), Status::Ok, "{n}");
    }
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

fn outputs(fmu: &Fmu) -> Vec<u32> {
    fmu.model_description()
        .model_variables
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.kind, VariableKind::Real(_)))
        .map(|v| v.value_reference)
        .collect()
}

/// The inputs of steps k0 .. k0 + n, as (name, value) per step.
fn inputs(s: &Scenario, k0: usize, n: usize) -> Vec<Vec<(&'static str, f64)>> {
    (k0..k0 + n).map(|k| (s.inputs)(k as f64 * STEP)).collect()
}

/// Steps from step index k0 on with the given inputs, returning the bits of every Real output
/// after each step.
fn ride(
    fmu: &Fmu,
    inst: &Instance,
    s: &Scenario,
    k0: usize,
    inputs: &[Vec<(&str, f64)>],
) -> Vec<Vec<u64>> {
    let outs = outputs(fmu);
    inputs
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let k = k0 + i;
            for (name, value) in u {
                assert_eq!(
                    inst.set_real(&[fmu.vr(name).unwrap()], &[*value]),
                    Status::Ok
                );
            }
            let st = inst.do_step(k as f64 * STEP, STEP, true);
            assert!(st.is_success(), "{}: step {k}: {st:?}", s.name);
            inst.get_real(&outs)
                .unwrap()
                .into_iter()
                .map(f64::to_bits)
                .collect()
        })
        .collect()
}

fn record_path(name: &str) -> PathBuf {
    fmu_dir().join("cross-platform").join(format!("{name}.txt"))
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(any(windows, all(target_os = "linux", target_arch = "aarch64")))]
fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// The recorded platform's file, or a panic that says how to make it.
#[cfg(any(windows, all(target_os = "linux", target_arch = "aarch64")))]
fn read_record(name: &str) -> String {
    let path = record_path(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; run the x86_64 Linux suite first (`cargo test --release --test \
             integration cross_platform_state::`; scripts/test.sh runs it before the Wine and qemu suites)",
            path.display()
        )
    })
}

/// Every communication point's bits equal the recorded platform's, or a failure naming the
/// largest difference relative to that output's peak over the record.
#[cfg(any(windows, all(target_os = "linux", target_arch = "aarch64")))]
fn assert_same_bits(what: &str, here: &[Vec<u64>], recorded: &[Vec<u64>]) {
    assert_eq!(here.len(), recorded.len(), "{what}");
    let n_out = recorded[0].len();
    // (difference relative to the output's peak, output, point) of the worst differing bits.
    let mut worst: Option<(f64, usize, usize)> = None;
    for i in 0..n_out {
        let col =
            |r: &[Vec<u64>]| -> Vec<f64> { r.iter().map(|row| f64::from_bits(row[i])).collect() };
        let (h, r) = (col(here), col(recorded));
        let peak = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in h.iter().zip(&r).enumerate() {
            if a.to_bits() != b.to_bits() {
                let d = (a - b).abs();
                let rel = if peak > 0.0 { d / peak } else { d };
                let larger = match worst {
                    None => true,
                    Some((w, _, _)) => rel > w,
                };
                if larger {
                    worst = Some((rel, i, k));
                }
            }
        }
    }
    let differing = here.iter().zip(recorded).filter(|(a, b)| a != b).count();
    if let Some((rel, i, k)) = worst {
        panic!(
            "{what}: differs from x86_64 Linux (bits) at {differing} of {} points; largest \
             difference {rel:e} of the output's peak, output #{i} at point {k}",
            recorded.len()
        );
    }
    println!(
        "{what}: {} points × {n_out} outputs identical to x86_64 Linux",
        recorded.len()
    );
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_importer_loads_this_platforms_binary_with_this_platforms_uri() {
    let fmu = fmu();
    let lib = fmu.library_path().to_string_lossy().replace('\\', "/");
    let uri = fmu.resource_uri();
    if cfg!(windows) {
        assert!(lib.ends_with("binaries/win64/RailVehicle.dll"), "{lib}");
        let b = uri.as_bytes();
        assert!(
            uri.starts_with("file:///") && b[8].is_ascii_alphabetic() && &uri[9..11] == ":/",
            "{uri}"
        );
    } else {
        if cfg!(target_arch = "aarch64") {
            // FMI 2.0 has no aarch64 folder: the library fmu-build wrote beside the FMUs.
            assert!(
                lib.ends_with("binaries/aarch64-linux/librailvib.so"),
                "{lib}"
            );
        } else {
            assert!(lib.ends_with("binaries/linux64/RailVehicle.so"), "{lib}");
        }
        assert!(
            uri.starts_with("file:///") && !uri[8..].contains(':'),
            "{uri}"
        );
    }
    assert!(uri.ends_with("/resources"), "{uri}");
    // The binary is this platform's: instantiation and a step work through it.
    let s = &SCENARIOS[0];
    let inst = instance(&fmu, s, "platform");
    assert_eq!(ride(&fmu, &inst, s, 0, &inputs(s, 0, 3)).len(), 3);
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn x86_64_linux_records_rides_and_states_the_other_platforms_must_repeat() {
    std::fs::create_dir_all(fmu_dir().join("cross-platform")).unwrap();
    for s in SCENARIOS {
        let fmu = open(s);
        let inst = instance(&fmu, s, "linux");
        let u = inputs(s, 0, BEFORE + AFTER);
        let mut rows = ride(&fmu, &inst, s, 0, &u[..BEFORE]);
        let state = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&state).unwrap();
        let after = ride(&fmu, &inst, s, BEFORE, &u[BEFORE..]);
        // The record is only worth comparing against if Linux itself continues identically
        // from the serialized state in a fresh instance.
        let other = instance(&fmu, s, "linux-copy");
        let restored = other.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(other.set_fmu_state(&restored), Status::Ok);
        assert_eq!(
            ride(&fmu, &other, s, BEFORE, &u[BEFORE..]),
            after,
            "{}",
            s.name
        );
        rows.extend(after);
        // The inputs are recorded too: they are computed with sin/exp, whose last bit differs
        // between the C runtimes, and the FMU is to get the same numbers.
        let mut text = format!("state {}\n", hex(&blob));
        for (row, inp) in rows.iter().zip(&u) {
            let mut r: Vec<String> = inp
                .iter()
                .map(|(_, v)| format!("{:016x}", v.to_bits()))
                .collect();
            r.push("|".into());
            r.extend(row.iter().map(|b| format!("{b:016x}")));
            text.push_str(&r.join(" "));
            text.push('\n');
        }
        std::fs::write(record_path(s.name), text).unwrap();
    }
}

#[cfg(any(windows, all(target_os = "linux", target_arch = "aarch64")))]
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn this_platform_repeats_the_x86_64_linux_rides_and_states_bit_identically() {
    for s in SCENARIOS {
        let text = read_record(s.name);
        let mut lines = text.lines();
        let blob = unhex(lines.next().unwrap().strip_prefix("state ").unwrap());
        let bits = |w: &str| u64::from_str_radix(w, 16).unwrap();
        let names = inputs(s, 0, 1).remove(0);
        let (mut u, mut linux) = (Vec::new(), Vec::new());
        for l in lines {
            let (inp, out) = l
                .split_once(" | ")
                .unwrap_or(("", l.trim_start_matches("| ")));
            let values: Vec<u64> = inp.split_whitespace().map(bits).collect();
            assert_eq!(values.len(), names.len(), "{}", s.name);
            u.push(
                names
                    .iter()
                    .zip(values)
                    .map(|((n, _), v)| (*n, f64::from_bits(v)))
                    .collect::<Vec<_>>(),
            );
            linux.push(out.split_whitespace().map(bits).collect::<Vec<u64>>());
        }
        assert_eq!(linux.len(), BEFORE + AFTER, "{}", s.name);
        let fmu = open(s);
        // The whole ride, from initialisation on, with the scenario's parameters.
        let inst = instance(&fmu, s, "ride");
        let here = ride(&fmu, &inst, s, 0, &u);
        assert_same_bits(&format!("{}: ride from t = 0", s.name), &here, &linux);
        // A fresh instance with the default parameters: the state brings its own (track
        // model, generator, stiffnesses, span) and the FMU rebuilds the model from them.
        let defaults = Scenario {
            integers: &[],
            reals: &[],
            ..*s
        };
        let inst = instance(&fmu, &defaults, "restored");
        let restored = inst.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(inst.set_fmu_state(&restored), Status::Ok, "{}", s.name);
        let here = ride(&fmu, &inst, s, BEFORE, &u[BEFORE..]);
        assert_same_bits(
            &format!("{}: continued from the x86_64 state", s.name),
            &here,
            &linux[BEFORE..],
        );
    }
}

/// The vehicle (external track) on the 25-m bridge at 200 km/h through the project's master
/// (Gauss–Seidel, linear extrapolation, h = 1 ms, until the last wheelset has left the span):
/// every Real output of both FMUs at every communication point, as bits.
fn passage() -> Vec<Vec<u64>> {
    let (vehicle, bridge) = (fmu(), bridge_fmu());
    let mut recorded = Vec::new();
    for (component, f) in [("vehicle", &vehicle), ("bridge", &bridge)] {
        for v in &f.model_description().model_variables.variables {
            if v.causality == Causality::Output && matches!(v.kind, VariableKind::Real(_)) {
                recorded.push(format!("{component}.{}", v.name));
            }
        }
    }
    let components = [
        Component::new("bridge", &bridge),
        Component::new("vehicle", &vehicle)
            .with("track_model", StartValue::Integer(5))
            .with("speed", StartValue::Real(200.0 / 3.6))
            .with("x_start", StartValue::Real(-1.0)),
    ];
    let connections: Vec<Connection> = railvib::bridge::system::connections()
        .into_iter()
        .map(|l| {
            Connection::new(
                format!("{}.{}", l.from.0, l.from.1),
                format!("{}.{}", l.to.0, l.to.1),
            )
        })
        .collect();
    let options = CosimOptions {
        stop_time: 1.9,
        outputs: recorded,
        ..CosimOptions::default()
    };
    let r = cosimulate(&components, &connections, &options).expect("the passage runs");
    (0..r.time.len())
        .map(|k| {
            std::iter::once(r.time[k])
                .chain(r.columns.iter().map(|c| c[k]))
                .map(f64::to_bits)
                .collect()
        })
        .collect()
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn x86_64_linux_records_a_vehicle_bridge_passage_the_other_platforms_must_repeat() {
    std::fs::create_dir_all(fmu_dir().join("cross-platform")).unwrap();
    let rows = passage();
    assert_eq!(rows.len(), 1901);
    let text: String = rows
        .iter()
        .map(|r| {
            let mut l = r
                .iter()
                .map(|b| format!("{b:016x}"))
                .collect::<Vec<_>>()
                .join(" ");
            l.push('\n');
            l
        })
        .collect();
    std::fs::write(record_path("passage"), text).unwrap();
}

#[cfg(any(windows, all(target_os = "linux", target_arch = "aarch64")))]
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn this_platform_repeats_the_x86_64_linux_passage_bit_identically() {
    let linux: Vec<Vec<u64>> = read_record("passage")
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|w| u64::from_str_radix(w, 16).unwrap())
                .collect()
        })
        .collect();
    assert_same_bits("vehicle-bridge passage", &passage(), &linux);
}
