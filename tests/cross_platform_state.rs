//! One FMU, two platforms: a serialized FMU state written by the linux64 binary restores in the
//! win64 binary (this test program cross-compiled for Windows and run under Wine) and the
//! simulation continues there with the same outputs, bit for bit.
//!
//! On Linux the test writes, for each scenario, the serialized state after a ride and the
//! outputs of the next steps to `$CARGO_TARGET_DIR/fmu/cross-platform/<scenario>.txt`; on
//! Windows it reads that file, deserializes the state into a fresh instance of the win64 binary,
//! takes the same steps with the same inputs and compares every Real output's bits. The
//! Windows instance starts with the default parameters: the state carries the scenario's.
//! `scripts/test.sh` runs the Linux suite before the Wine suite. Both binaries run the same
//! code and pick the same step kernel on the same CPU (AVX+FMA when present), and the model's
//! sin/cos/exp come from the `libm` crate rather than the platform's C library
//! (`railvib::math`), so the results are identical to the last bit; a difference is a failure.
//! (Before that, the internal generator's ride differed by 1.5e-11 of its peak: mingw's sin.)
//!
//! Also checked on each platform: the importer loads `binaries/<platform>/` of that platform
//! and hands the FMU a `file:///` URI of that platform's form (`file:///C:/…` on Windows).

mod common;

use common::{bridge_fmu, fmu, fmu_dir};
use fmi_harness::model_description::{Causality, VariableKind};
use fmi_harness::{Fmu, Instance, Status};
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

fn record_path(s: &Scenario) -> PathBuf {
    fmu_dir()
        .join("cross-platform")
        .join(format!("{}.txt", s.name))
}

#[cfg(not(windows))]
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(windows)]
fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

#[test]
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
        assert!(lib.ends_with("binaries/linux64/RailVehicle.so"), "{lib}");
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

#[cfg(not(windows))]
#[test]
fn linux_writes_states_that_windows_must_continue_bit_identically() {
    std::fs::create_dir_all(fmu_dir().join("cross-platform")).unwrap();
    for s in SCENARIOS {
        let fmu = open(s);
        let inst = instance(&fmu, s, "linux");
        ride(&fmu, &inst, s, 0, &inputs(s, 0, BEFORE));
        let state = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&state).unwrap();
        let u = inputs(s, BEFORE, AFTER);
        let after = ride(&fmu, &inst, s, BEFORE, &u);
        // The record is only worth comparing against if Linux itself continues identically
        // from the serialized state in a fresh instance.
        let other = instance(&fmu, s, "linux-copy");
        let restored = other.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(other.set_fmu_state(&restored), Status::Ok);
        assert_eq!(ride(&fmu, &other, s, BEFORE, &u), after, "{}", s.name);
        // The inputs are recorded too: they are computed with sin/exp, whose last bit differs
        // between glibc's and Windows' C runtimes, and the FMU is to get the same numbers.
        let mut text = format!("state {}\n", hex(&blob));
        for (row, inp) in after.iter().zip(&u) {
            let mut r: Vec<String> = inp
                .iter()
                .map(|(_, v)| format!("{:016x}", v.to_bits()))
                .collect();
            r.push("|".into());
            r.extend(row.iter().map(|b| format!("{b:016x}")));
            text.push_str(&r.join(" "));
            text.push('\n');
        }
        std::fs::write(record_path(s), text).unwrap();
    }
}

#[cfg(windows)]
#[test]
fn windows_continues_linux_states_bit_identically() {
    for s in SCENARIOS {
        let path = record_path(s);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; run the Linux suite first (`cargo test --release --test \
                 cross_platform_state`; scripts/test.sh runs it before the Wine suite)",
                path.display()
            )
        });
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
            assert_eq!(values.len(), names.len(), "{}", path.display());
            u.push(
                names
                    .iter()
                    .zip(values)
                    .map(|((n, _), v)| (*n, f64::from_bits(v)))
                    .collect::<Vec<_>>(),
            );
            linux.push(out.split_whitespace().map(bits).collect::<Vec<u64>>());
        }
        assert_eq!(linux.len(), AFTER);
        let fmu = open(s);
        // A fresh instance with the default parameters: the state brings its own (track
        // model, generator, stiffnesses, span) and the FMU rebuilds the model from them.
        let defaults = Scenario {
            integers: &[],
            reals: &[],
            ..*s
        };
        let inst = instance(&fmu, &defaults, "windows");
        let restored = inst.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(inst.set_fmu_state(&restored), Status::Ok, "{}", s.name);
        let windows = ride(&fmu, &inst, s, BEFORE, &u);
        // Largest difference of each output relative to that output's peak over the record.
        let n_out = linux[0].len();
        let mut worst = (0.0f64, 0usize);
        for i in 0..n_out {
            let col = |r: &Vec<Vec<u64>>| -> Vec<f64> {
                r.iter().map(|row| f64::from_bits(row[i])).collect()
            };
            let (w, l) = (col(&windows), col(&linux));
            let peak = l.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = w
                .iter()
                .zip(&l)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let rel = if peak > 0.0 { diff / peak } else { diff };
            if rel > worst.0 {
                worst = (rel, i);
            }
        }
        assert!(
            windows == linux,
            "{}: Windows differs from Linux (bits); largest difference {:e} of the peak, \
             output #{}",
            s.name,
            worst.0,
            worst.1
        );
        println!(
            "{}: {AFTER} steps × {} outputs identical to Linux",
            s.name,
            linux[0].len()
        );
    }
}
