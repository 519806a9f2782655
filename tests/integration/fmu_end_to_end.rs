//! The packaged FMU (target/fmu/RailVehicle.fmu, built by `cargo run --release -p fmu-build`)
//! loaded with dlopen through the project's importer: bad input, state, and the time-domain
//! response against the library's frequency response as the communication step shrinks.

use crate::common;
use common::fmu;
use fmi_harness::{Fmu, Status};
use railvib::linear::frf::{Excitation, Frf};
use railvib::model::{CarbodyPoint, Model, TrackModel};
use railvib::params::preset;
use std::f64::consts::PI;

fn messages(log: &[fmi_harness::LogRecord]) -> String {
    log.iter()
        .map(|r| r.message.clone())
        .collect::<Vec<_>>()
        .join(" | ")
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn wrong_guid_is_refused_with_a_reason() {
    let fmu = fmu();
    let err = fmu
        .instantiate_with_guid("bad", "{00000000-0000-0000-0000-000000000000}", true)
        .unwrap_err();
    let log = messages(err.log().unwrap_or(&[]));
    assert!(log.to_lowercase().contains("guid"), "{log}");
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn nan_and_infinite_inputs_are_refused_and_nothing_is_lost() {
    let fmu = fmu();
    let eta1 = fmu.vr("eta[1]").unwrap();
    let zc = fmu.vr("z_c").unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let inst = fmu.instantiate("nan", true).unwrap();
        assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        assert_eq!(inst.exit_initialization_mode(), Status::Ok);
        assert_eq!(inst.set_real(&[eta1], &[0.01]), Status::Ok);
        assert_eq!(inst.do_step(0.0, 1e-3, true), Status::Ok);
        let good = inst.get_fmu_state().unwrap();
        let before = inst.get_real(&[zc]).unwrap()[0];
        let n = inst.log_len();
        assert_eq!(inst.set_real(&[eta1], &[bad]), Status::Error);
        let log = messages(&inst.log_since(n));
        assert!(log.contains("eta[1]"), "{log}");
        // fmi2Error: the instance refuses to go on (FMI 2.0 §2.1.3) ...
        assert_eq!(inst.do_step(1e-3, 1e-3, true), Status::Error);
        // ... until a state saved before the error is restored: nothing is lost.
        assert_eq!(inst.set_fmu_state(&good), Status::Ok);
        assert_eq!(inst.get_real(&[zc]).unwrap()[0], before);
        assert_eq!(inst.do_step(1e-3, 1e-3, true), Status::Ok);
    }
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn zero_negative_and_nan_steps_are_errors() {
    let fmu = fmu();
    for h in [0.0, -1e-3, f64::NAN] {
        let inst = fmu.instantiate("step", true).unwrap();
        inst.setup_experiment(None, 0.0, None);
        inst.enter_initialization_mode();
        inst.exit_initialization_mode();
        assert_eq!(inst.do_step(0.0, h, true), Status::Error, "h = {h}");
        assert!(!inst.log().is_empty(), "a reason is logged for h = {h}");
    }
    // A communication point that does not continue from the last one.
    let inst = fmu.instantiate("gap", true).unwrap();
    inst.setup_experiment(None, 0.0, None);
    inst.enter_initialization_mode();
    inst.exit_initialization_mode();
    assert_eq!(inst.do_step(0.0, 1e-3, true), Status::Ok);
    assert_eq!(inst.do_step(0.5, 1e-3, true), Status::Error);
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn calls_out_of_sequence_are_errors() {
    let fmu = fmu();
    let inst = fmu.instantiate("seq", true).unwrap();
    // DoStep before initialisation.
    assert_eq!(inst.do_step(0.0, 1e-3, true), Status::Error);
    let log = messages(&inst.log());
    assert!(log.contains("Illegal call sequence"), "{log}");
    // ExitInitializationMode without Enter.
    let inst = fmu.instantiate("seq2", true).unwrap();
    assert_eq!(inst.exit_initialization_mode(), Status::Error);
    // A fixed parameter changed after initialisation.
    let inst = fmu.instantiate("seq3", true).unwrap();
    inst.setup_experiment(None, 0.0, None);
    inst.enter_initialization_mode();
    inst.exit_initialization_mode();
    let n = inst.log_len();
    assert_eq!(
        inst.set_real(&[fmu.vr("m_c").unwrap()], &[30_000.0]),
        Status::Error
    );
    assert!(messages(&inst.log_since(n)).contains("m_c"));
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn invalid_parameter_before_initialisation_fails_with_its_name() {
    let fmu = fmu();
    for (name, value) in [
        ("m_c", -1.0),
        ("a_c", 20.0),
        ("c_zb", -5.0),
        ("k_zc", f64::NAN),
    ] {
        let inst = fmu.instantiate("param", true).unwrap();
        inst.setup_experiment(None, 0.0, None);
        let set = inst.set_real(&[fmu.vr(name).unwrap()], &[value]);
        let entered = inst.enter_initialization_mode();
        let exited = if entered == Status::Ok {
            inst.exit_initialization_mode()
        } else {
            entered
        };
        assert!(
            set == Status::Error || exited == Status::Error,
            "{name} = {value}: set {set:?}, init {exited:?}"
        );
        let log = messages(&inst.log());
        assert!(log.contains(name), "{name}: {log}");
    }
    // An unknown track model code.
    let inst = fmu.instantiate("track", true).unwrap();
    inst.setup_experiment(None, 0.0, None);
    let set = inst.set_integer(&[fmu.vr("track_model").unwrap()], &[9]);
    let init = if set == Status::Ok {
        inst.enter_initialization_mode();
        inst.exit_initialization_mode()
    } else {
        set
    };
    assert_eq!(init, Status::Error);
    assert!(messages(&inst.log()).contains("track_model"));
}

/// Runs `steps` steps of the internal-generator ride, returning acc_centre after each.
fn ride(inst: &fmi_harness::Instance, vr: u32, t0: f64, steps: usize) -> Vec<u64> {
    (0..steps)
        .map(|k| {
            assert_eq!(inst.do_step(t0 + k as f64 * 1e-3, 1e-3, true), Status::Ok);
            inst.get_real(&[vr]).unwrap()[0].to_bits()
        })
        .collect()
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn state_get_set_and_serialize_give_bit_identical_futures() {
    let fmu = fmu();
    let acc = fmu.vr("acc_bogie1").unwrap();
    let inst = fmu.instantiate("state", false).unwrap();
    inst.setup_experiment(None, 0.0, None);
    inst.set_integer(
        &[
            fmu.vr("irregularity_source").unwrap(),
            fmu.vr("track_model").unwrap(),
        ],
        &[1, 2],
    );
    inst.enter_initialization_mode();
    inst.exit_initialization_mode();
    ride(&inst, acc, 0.0, 500);
    let state = inst.get_fmu_state().unwrap();
    let first = ride(&inst, acc, 0.5, 300);
    assert_eq!(inst.set_fmu_state(&state), Status::Ok);
    assert_eq!(ride(&inst, acc, 0.5, 300), first, "get/set");
    let blob = inst.serialize_fmu_state(&state).unwrap();
    drop(state);
    // Into a fresh instance with the same parameters.
    let other = fmu.instantiate("copy", false).unwrap();
    other.setup_experiment(None, 0.0, None);
    other.set_integer(
        &[
            fmu.vr("irregularity_source").unwrap(),
            fmu.vr("track_model").unwrap(),
        ],
        &[1, 2],
    );
    other.enter_initialization_mode();
    other.exit_initialization_mode();
    let restored = other.deserialize_fmu_state(&blob).unwrap();
    assert_eq!(other.set_fmu_state(&restored), Status::Ok);
    assert_eq!(ride(&other, acc, 0.5, 300), first, "serialize/deserialize");
    // Corrupted and truncated blobs are refused, not trusted.
    let mut bad = blob.clone();
    bad[blob.len() / 2] ^= 0x40;
    assert!(other.deserialize_fmu_state(&bad).is_err());
    assert!(other
        .deserialize_fmu_state(&blob[..blob.len() - 9])
        .is_err());
    assert!(other.deserialize_fmu_state(b"not a state").is_err());
    let log = messages(&other.log());
    assert!(
        log.to_lowercase().contains("checksum") || log.to_lowercase().contains("corrupt"),
        "{log}"
    );
    // The instance is still usable after the refusals (the good state restores).
    let again = other.deserialize_fmu_state(&blob).unwrap();
    assert_eq!(other.set_fmu_state(&again), Status::Ok);
}

/// Steady-state amplitude error of acc_centre under a harmonic track at f, for step h.
fn harmonic_error(fmu: &Fmu, track: TrackModel, f: f64, speed: f64, h: f64, slopes: bool) -> f64 {
    let p = preset("seed001").unwrap();
    let want = Frf::new(&Model::build(&p, track).unwrap())
        .carbody_acceleration(CarbodyPoint::Centre, f, Excitation::Track { speed })
        .norm();
    let s = p.wheelset_positions();
    let w = 2.0 * PI * f;
    let eta: Vec<u32> = (1..=4)
        .map(|j| fmu.vr(&format!("eta[{j}]")).unwrap())
        .collect();
    let acc = fmu.vr("acc_centre").unwrap();
    let inst = fmu.instantiate("harmonic", false).unwrap();
    inst.setup_experiment(None, 0.0, None);
    inst.set_integer(&[fmu.vr("track_model").unwrap()], &[track.code()]);
    inst.enter_initialization_mode();
    let u = |t: f64| -> Vec<f64> { s.iter().map(|sj| (w * (t + sj / speed)).cos()).collect() };
    inst.set_real(&eta, &u(0.0));
    inst.exit_initialization_mode();
    // The carbody bounce (ξ ≈ 0.09 at 1.2 Hz) decays as e^{−ξωt}: 30 s leaves < 1e-8 of the
    // start-up transient.
    let settle = 30.0;
    let periods = 6.0;
    let n = ((settle + periods / f) / h).round() as usize;
    let (mut cc, mut cs, mut ss, mut yc, mut ys) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        let t = k as f64 * h;
        inst.set_real(&eta, &u(t));
        if slopes {
            // The chord slope over the step, as masters with tabulated input give it.
            let (a, b) = (u(t), u(t + h));
            let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (y - x) / h).collect();
            inst.set_real_input_derivatives(&eta, &[1; 4], &d);
        }
        // Unit-amplitude irregularities make the linear contact tensile (contact_lost, logged
        // as a warning); the linear response is still what is compared here.
        assert!(inst.do_step(t, h, true).is_success());
        let t1 = t + h;
        if t1 > settle {
            let y = inst.get_real(&[acc]).unwrap()[0];
            let (c, sn) = ((w * t1).cos(), (w * t1).sin());
            cc += c * c;
            cs += c * sn;
            ss += sn * sn;
            yc += y * c;
            ys += y * sn;
        }
    }
    // Least-squares fit y ≈ A cos + B sin over whole periods.
    let det = cc * ss - cs * cs;
    let a = (yc * ss - ys * cs) / det;
    let b = (ys * cc - yc * cs) / det;
    a.hypot(b) / want - 1.0
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn time_domain_matches_frequency_domain_and_converges_with_the_step() {
    let fmu = fmu();
    let speed = 200.0 / 3.6;
    println!(
        "track    f[Hz]  input   h=4ms        h=2ms        h=1ms        order  fit e = α·h + β·h²"
    );
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        for f in [1.2, 8.0] {
            for slopes in [false, true] {
                let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
                    .iter()
                    .map(|&h| harmonic_error(&fmu, track, f, speed, h, slopes))
                    .collect();
                let order = (e[1].abs() / e[2].abs()).log2();
                // Fit e(h) = α·h + β·h² on h = 2 and 1 ms; it must predict h = 4 ms.
                let (h1, h2) = (1e-3, 2e-3);
                let beta = (e[1] / h2 - e[2] / h1) / (h2 - h1);
                let alpha = e[2] / h1 - beta * h1;
                let predicted = alpha * 4e-3 + beta * 16e-6;
                println!(
                    "{:<8} {f:>5}  {:<6}  {:+.3e}   {:+.3e}   {:+.3e}   {order:>5.2}  α={alpha:+.2e}/s β={beta:+.2e}/s²",
                    track.name(),
                    if slopes { "linear" } else { "held" },
                    e[0],
                    e[1],
                    e[2]
                );
                let tol = if slopes { 1e-3 } else { 5e-3 };
                assert!(
                    e[2].abs() < tol,
                    "{track:?} {f} Hz slopes={slopes}: {}",
                    e[2]
                );
                // Only the input's representation between communication points errs, and
                // that error is a power series in h: α·h + β·h² predicts the coarsest step.
                assert!(
                    (predicted - e[0]).abs() < 0.1 * e[0].abs() + 2e-6,
                    "{track:?} {f} Hz slopes={slopes}: e(4 ms) = {} but α h + β h² gives {predicted}",
                    e[0]
                );
                // α vanishes except for held inputs on the rigid track, where the primary
                // dampers see the staircase's jumps and the outputs (left limits) sample the
                // resulting velocity ripple always at the same phase: O(h). Elsewhere O(h²).
                if slopes || track == TrackModel::Elastic {
                    // And β is the analytic one: the fundamental of a piecewise-linear
                    // interpolant of a sine has amplitude sinc²(ωh/2) ≈ 1 − (ωh)²/12, of a
                    // staircase sinc(ωh/2) ≈ 1 − (ωh)²/24.
                    let w2 = (2.0 * PI * f).powi(2);
                    let beta_theory = if slopes { -w2 / 12.0 } else { -w2 / 24.0 };
                    // (At 1.2 Hz the whole error is ~1e-6, too close to the fit's own noise.)
                    assert!(
                        f < 5.0 || (beta / beta_theory - 1.0).abs() < 0.1,
                        "{track:?} {f} Hz slopes={slopes}: β = {beta}, theory {beta_theory}"
                    );
                    assert!(
                        (alpha * 1e-3).abs() < 0.3 * (beta * 1e-6).abs() + 2e-7,
                        "{track:?} {f} Hz slopes={slopes}: α = {alpha}, β = {beta}"
                    );
                }
            }
        }
    }
}
