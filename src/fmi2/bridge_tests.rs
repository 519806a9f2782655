//! Tests of RailBridge through the exported C functions (the same ones RailVehicle uses,
//! dispatched on the GUID).

use crate::bridge::BridgeParams;
use crate::fmi2::functions::*;
use crate::fmi2::test_fmu::TestFmu;
use crate::fmi2::types::fmi2Status::*;
use crate::fmi2::types::*;
use crate::fmu::base::Mode;
use crate::fmu::bridge::instance::Instance;
use crate::fmu::bridge::variables::*;
use crate::fmu::bridge::GUID;
use crate::fmu::registry::Model;
use std::ptr::{null, null_mut};

const FORCE: [u32; 4] = [VR_FORCE, VR_FORCE + 1, VR_FORCE + 2, VR_FORCE + 3];
const X_LOAD: [u32; 4] = [VR_X_LOAD, VR_X_LOAD + 1, VR_X_LOAD + 2, VR_X_LOAD + 3];
const RAIL_Z: [u32; 4] = [VR_RAIL_Z, VR_RAIL_Z + 1, VR_RAIL_Z + 2, VR_RAIL_Z + 3];
const L: u32 = VR_PARAMS + RealParam::L as u32;
const EI: u32 = VR_PARAMS + RealParam::Ei as u32;
const MU: u32 = VR_PARAMS + RealParam::Mu as u32;
const ZETA: u32 = VR_PARAMS + RealParam::Zeta as u32;

type Fmu = TestFmu;

impl TestFmu {
    /// A RailBridge instance.
    fn new_bridge() -> Fmu {
        TestFmu::with_guid("bridge", GUID)
    }

    /// The RailBridge instance behind it.
    fn bridge_inst(&self) -> &Instance {
        match self.model() {
            Model::Bridge(i) => i,
            _ => panic!("not a RailBridge instance"),
        }
    }
}

/// −P·L³/(48·EI): the static midspan deflection of the Euler–Bernoulli beam (positive up).
fn beam_midspan(p: f64, b: &BridgeParams) -> f64 {
    -p * b.l.powi(3) / (48.0 * b.ei)
}

#[test]
fn the_guid_selects_the_model() {
    assert!(matches!(Fmu::new_bridge().model(), Model::Bridge(_)));
    assert!(matches!(
        Fmu::with_guid("bridge", crate::fmi2::vehicle::GUID).model(),
        Model::Vehicle(_)
    ));
    let name = c"x";
    let cb = fmi2CallbackFunctions::NONE;
    // SAFETY: valid strings and callbacks.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2Type::fmi2CoSimulation,
            c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            null(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
}

/// A load P held at midspan on a span that started undeformed: with damping the midspan
/// settles to the modal static deflection, which is −PL³/(48EI) up to the truncation after
/// n_modes = 10 (odd modes only: the remainder is ~1e-4 relative). `rail_z[1]` under the load
/// is the same point. A span initialised with the load on starts there at once.
#[test]
fn a_static_midspan_load_settles_to_the_beam_formula() {
    let p_load = 1.0e5;
    let b = BridgeParams {
        zeta: 0.1,
        ..BridgeParams::default()
    };
    let exact = beam_midspan(p_load, &b);
    let f = Fmu::new_bridge();
    assert_eq!(f.set_real(&[ZETA], &[b.zeta]), fmi2OK);
    f.init();
    assert_eq!(f.real(VR_Z_MIDSPAN), 0.0, "unloaded at the start");
    assert_eq!(
        f.set_real(&[FORCE[0], X_LOAD[0]], &[p_load, 0.5 * b.l]),
        fmi2OK
    );
    let h = 2e-3;
    let mut peak: f64 = 0.0;
    for k in 0..5000 {
        assert_eq!(f.step(k as f64 * h, h), fmi2OK, "{}", f.last_log());
        peak = peak.min(f.real(VR_Z_MIDSPAN));
    }
    let z = f.real(VR_Z_MIDSPAN);
    let rel = (z / exact - 1.0).abs();
    println!("z_midspan {z:.6e} m vs -PL^3/(48EI) {exact:.6e} m: rel. error {rel:.2e}");
    assert!(rel < 5e-3, "{z} vs {exact}");
    assert!(
        peak < 1.2 * exact,
        "a suddenly applied load overshoots: {peak}"
    );
    assert!(
        (f.real(RAIL_Z[0]) - z).abs() < 1e-15,
        "rail_z[1] is under the load"
    );
    assert_eq!(f.real(RAIL_Z[1]), 0.0, "x_load[2] = 0 is the support");
    assert!(f.real(VR_ACC_MIDSPAN).abs() < 1e-6, "at rest");

    let g = Fmu::new_bridge();
    g.set_real(&[FORCE[0], X_LOAD[0]], &[p_load, 0.5 * b.l]);
    g.init();
    let z0 = g.real(VR_Z_MIDSPAN);
    assert!(
        (z0 / exact - 1.0).abs() < 5e-3,
        "initial static equilibrium {z0}"
    );
    assert!(
        (z0 - z).abs() < 1e-6 * exact.abs(),
        "the same modal deflection"
    );
}

/// After a midspan load is released the span rings at f_1 = (π/(2L²))·√(EI/μ) = 3.55 Hz
/// (the odd higher modes are 81× smaller in amplitude).
#[test]
fn free_vibration_has_the_first_eigenfrequency() {
    let b = BridgeParams::default();
    let f1 = b.omega(1) / (2.0 * std::f64::consts::PI);
    assert!((f1 - 3.55).abs() < 0.01);
    let f = Fmu::new_bridge();
    f.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, 0.5 * b.l]);
    f.init();
    f.set_real(&[FORCE[0]], &[0.0]);
    let h = 1e-4;
    let (mut crossings, mut last) = (Vec::new(), f.real(VR_Z_MIDSPAN));
    for k in 0..30_000 {
        f.step(k as f64 * h, h);
        let z = f.real(VR_Z_MIDSPAN);
        if last < 0.0 && z >= 0.0 {
            // Linear interpolation of the upward zero crossing.
            crossings.push((k as f64 + last / (last - z)) * h);
        }
        last = z;
    }
    let n = crossings.len();
    assert!(n > 8, "{n} crossings");
    let period = (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    let fd = f1 * (1.0 - b.zeta * b.zeta).sqrt();
    println!("measured {:.4} Hz, damped f_1 {fd:.4} Hz", 1.0 / period);
    assert!((1.0 / period / fd - 1.0).abs() < 2e-3);
}

/// With fmi2SetRealInputDerivatives the modal force is linear over the step, so a force
/// ramp F = a·t at a fixed point is integrated exactly at any step size: 100 steps of 10 ms
/// equal 1000 steps of 1 ms (to rounding), while held inputs lag by half a step. For a moving
/// load the rate term φ'(x)·ẋ·F makes the step second order: at 5 ms its error is far below
/// the held input's.
#[test]
fn input_derivatives_make_the_force_linear_over_the_step() {
    let b = BridgeParams::default();
    let a = 2e5; // N/s
    let ramp = |h: f64, n: usize, ders: bool| -> f64 {
        let f = Fmu::new_bridge();
        f.set_real(&[X_LOAD[0]], &[0.3 * b.l]);
        f.init();
        for k in 0..n {
            let t = k as f64 * h;
            f.set_real(&[FORCE[0]], &[a * t]);
            if ders {
                assert_eq!(f.set_ders(&[FORCE[0]], &[a]), fmi2OK);
            }
            assert_eq!(f.step(t, h), fmi2OK);
        }
        f.real(VR_Z_MIDSPAN)
    };
    let coarse = ramp(1e-2, 100, true);
    let fine = ramp(1e-3, 1000, true);
    let held = ramp(1e-2, 100, false);
    println!("ramp: coarse {coarse:e}, fine {fine:e}, held {held:e}");
    assert!(
        (coarse - fine).abs() < 1e-9 * fine.abs(),
        "{coarse} vs {fine}"
    );
    assert!(
        (held - fine).abs() > 1e-3 * fine.abs(),
        "held differs: {held}"
    );

    let v = 30.0;
    let moving = |h: f64, ders: bool| -> f64 {
        let f = Fmu::new_bridge();
        f.init();
        let n = (0.6 / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            f.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, v * t]);
            if ders {
                f.set_ders(&[X_LOAD[0]], &[v]);
            }
            assert_eq!(f.step(t, h), fmi2OK);
        }
        f.real(VR_Z_MIDSPAN)
    };
    let reference = moving(5e-5, true);
    let with = (moving(5e-3, true) - reference).abs();
    let without = (moving(5e-3, false) - reference).abs();
    println!("moving load at 5 ms: error {with:e} with derivatives, {without:e} held");
    assert!(with < 0.2 * without, "{with} vs {without}");
    assert!(with < 1e-2 * reference.abs(), "{with} vs {reference}");
}

/// Second input derivatives (order 2, as OMSimulator sends them) make the end values of the
/// step's chord those of the inputs' quadratic. The modal force Σ F·φ(x) is not polynomial in
/// the load's path, so the chord stays an approximation: for a braking load,
/// x = v·t − ½·a·t², under a force growing as c·t², the 5-ms run errs about a third less with
/// orders 1 and 2 than with order 1 alone (measured 5.2e-8 against 8.1e-8 m) against a 50-µs
/// reference. An order 3 is ignored with fmi2Warning.
#[test]
fn second_input_derivatives_give_the_chord_exact_end_values() {
    let (v, a, c) = (40.0, 8.0, 2e5);
    let run = |h: f64, second: bool, third: bool| -> f64 {
        let f = Fmu::new_bridge();
        f.init();
        let n = (0.5 / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            f.set_real(
                &[FORCE[0], X_LOAD[0]],
                &[5e4 + c * t * t, v * t - 0.5 * a * t * t],
            );
            assert_eq!(
                f.set_ders(&[FORCE[0], X_LOAD[0]], &[2.0 * c * t, v - a * t]),
                fmi2OK
            );
            if second {
                assert_eq!(
                    f.set_ders_of_order(&[FORCE[0], X_LOAD[0]], 2, &[2.0 * c, -a]),
                    fmi2OK
                );
            }
            if third {
                assert_eq!(f.set_ders_of_order(&[FORCE[0]], 3, &[1e9]), fmi2Warning);
                assert!(f.last_log().contains("order 3 for force[1] ignored"));
            }
            assert_eq!(f.step(t, h), fmi2OK);
        }
        f.real(VR_Z_MIDSPAN)
    };
    let reference = run(5e-5, true, false);
    let first = (run(5e-3, false, false) - reference).abs();
    let second = (run(5e-3, true, false) - reference).abs();
    println!(
        "braking, growing load at 5 ms: error {second:e} with order 2, {first:e} order 1 only"
    );
    assert!(second < 0.8 * first, "{second} vs {first}");
    assert_eq!(
        run(5e-3, true, true),
        run(5e-3, true, false),
        "order 3 changes nothing"
    );
}

#[test]
fn bad_inputs_parameters_and_call_sequences_are_refused_with_the_name() {
    let f = Fmu::new_bridge();
    assert_eq!(f.step(0.0, 1e-3), fmi2Error);
    assert!(f
        .last_log()
        .contains("Illegal call sequence: fmi2DoStep in state Instantiated"));
    assert_eq!(f.reset(), fmi2OK);
    f.init();
    assert_eq!(
        f.set_real(&[FORCE[0], FORCE[1]], &[1.0, f64::NAN]),
        fmi2Error
    );
    assert!(f.last_log().contains("force[2] = NaN"), "{}", f.last_log());
    assert_eq!(f.state(), Mode::Error);
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[X_LOAD[3]], &[f64::NEG_INFINITY]), fmi2Error);
    assert!(f.last_log().contains("x_load[4] = -inf"));
    f.reset();
    f.init();
    assert_eq!(f.set_ders(&[FORCE[2]], &[f64::INFINITY]), fmi2Error);
    assert!(f.last_log().contains("derivative of force[3] = inf"));
    f.reset();
    f.init();
    assert_eq!(f.set_ders(&[VR_Z_MIDSPAN], &[1.0]), fmi2Error);
    assert!(f.last_log().contains("not a Real input"));
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[RAIL_Z[0]], &[1.0]), fmi2Error);
    assert!(f.last_log().contains("rail_z[1] is an output"));
    for (vr, v, name) in [
        (L, -25.0, "L = -25"),
        (EI, 0.0, "EI = 0"),
        (MU, f64::MAX * 10.0, "mu = inf"),
        (ZETA, 1.0, "zeta = 1"),
        // Positive and finite, but ω₁² underflows (the static equilibrium would be 0/0).
        (L, 1e100, "outside the range of floating-point numbers"),
        (L, 1e-300, "outside the range of floating-point numbers"),
    ] {
        f.reset();
        let s = f.set_real(&[vr], &[v]);
        if v.is_finite() {
            assert_eq!(s, fmi2OK);
            f.setup_enter();
            assert_eq!(f.exit(), fmi2Error);
        } else {
            assert_eq!(s, fmi2Error);
        }
        assert!(f.last_log().contains(name), "{name}: {}", f.last_log());
    }
    for n in [0, -3, 101] {
        f.reset();
        assert_eq!(f.set_int(VR_N_MODES, n), fmi2OK);
        f.setup_enter();
        assert_eq!(f.exit(), fmi2Error);
        assert!(
            f.last_log().contains(&format!("n_modes = {n}")),
            "{}",
            f.last_log()
        );
    }
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[L], &[30.0]), fmi2Error);
    assert!(f.last_log().contains("L is a fixed parameter"));
    f.reset();
    f.init();
    assert_eq!(f.set_int(VR_N_MODES, 5), fmi2Error);
    assert!(f.last_log().contains("n_modes is a fixed parameter"));
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        f.reset();
        f.init();
        assert_eq!(f.step(0.0, h), fmi2Error);
        assert!(f.last_log().contains("communicationStepSize"));
    }
    f.reset();
    f.init();
    assert_eq!(f.step(0.5, 1e-3), fmi2Error);
    assert!(f.last_log().contains("currentCommunicationPoint = 0.5"));
    f.reset();
    f.init();
    let (u, k, mut dv) = ([VR_Z_MIDSPAN], [FORCE[0]], [0.0]);
    // SAFETY: one-element arrays.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.0,
            u.as_ptr(),
            1,
            k.as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    // Co-Simulation after initialisation: z_midspan depends on no load; the states are knowns
    // there as in Model Exchange (∂z_midspan/∂q[1] = sin(π/2)).
    assert_eq!(s, fmi2OK);
    assert_eq!(dv, [0.0]);
    let k = [VR_Q];
    // SAFETY: one-element arrays.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.0,
            u.as_ptr(),
            1,
            k.as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    assert_eq!(s, fmi2OK, "{}", f.last_log());
    assert!((dv[0] - 1.0).abs() < 1e-15, "{dv:?}");
    // An overflowing step (huge force) is refused and keeps the state.
    f.reset();
    f.init();
    f.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, 10.0]);
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    let before = f.get_real(&RAIL_Z).1;
    // Huge steps: h = 1e36…1e43 made the matrix exponential loop without end (a fuzzing
    // finding, fuzz/seeds/fmi_abi/bridge-step-1e36-hang); now refused up front.
    for h in [1e300, 1e36, 1e42, 1e12] {
        assert_eq!(f.step(1e-3, h), fmi2Error, "h = {h:e}");
        assert!(
            f.last_log().contains("overflows") || f.last_log().contains("too large"),
            "{}",
            f.last_log()
        );
        assert_eq!(f.get_real(&RAIL_Z).1, before);
        // fmi2Error: restore a state or reset to go on; here reset and redo the first step.
        f.reset();
        f.init();
        f.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, 10.0]);
        assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    }
    // A step whose result overflows (finite but huge forces on a very light span) is refused
    // after computing it: the state, the outputs and their derivatives (the last step's modal
    // force and rate) are those before it.
    let g = Fmu::new_bridge();
    assert_eq!(g.set_real(&[MU], &[1e-3]), fmi2OK);
    g.init();
    g.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, 10.0]);
    assert_eq!(g.set_ders(&[FORCE[0]], &[1e6]), fmi2OK);
    assert_eq!(g.step(0.0, 1e-3), fmi2OK);
    let outs_before = g.get_real(&[RAIL_Z[0], VR_Z_MIDSPAN, VR_ACC_MIDSPAN]).1;
    let ders_before = [1, 2].map(|k| g.output_ders(&[RAIL_Z[0], VR_ACC_MIDSPAN], k).1);
    g.set_real(&[FORCE[0], FORCE[1], X_LOAD[1]], &[1e308, 1e308, 10.5]);
    assert_eq!(g.step(1e-3, 1e-3), fmi2Error);
    assert!(g.last_log().contains("overflows"), "{}", g.last_log());
    assert_eq!(
        g.get_real(&[RAIL_Z[0], VR_Z_MIDSPAN, VR_ACC_MIDSPAN]).1,
        outs_before
    );
    assert_eq!(
        [1, 2].map(|k| g.output_ders(&[RAIL_Z[0], VR_ACC_MIDSPAN], k).1),
        ders_before
    );
    // A static equilibrium that overflows at initialisation (a huge force on a light span,
    // fuzz/seeds/fmi_abi/bridge-init-overflow) is refused, not handed out as ±∞/NaN.
    f.reset();
    assert_eq!(f.set_real(&[MU], &[1e-10]), fmi2OK);
    assert_eq!(f.set_real(&[X_LOAD[0], FORCE[0]], &[12.5, 1e300]), fmi2OK);
    f.setup_enter();
    assert_eq!(f.exit(), fmi2Error);
    assert!(
        f.last_log().contains("static equilibrium"),
        "{}",
        f.last_log()
    );
}

#[test]
fn fmu_states_are_bit_identical_and_serialize() {
    let run = |f: &Fmu, t0: f64, n: usize| -> Vec<u64> {
        let mut out = Vec::new();
        for k in 0..n {
            let t = t0 + k as f64 * 1e-3;
            for j in 0..4 {
                f.set_real(&[FORCE[j], X_LOAD[j]], &[1e5, 30.0 * t - 2.5 * j as f64]);
                f.set_ders(&[X_LOAD[j]], &[30.0]);
            }
            assert_eq!(f.step(t, 1e-3), fmi2OK);
            out.extend(
                f.get_real(&[RAIL_Z[0], RAIL_Z[3], VR_Z_MIDSPAN, VR_ACC_MIDSPAN])
                    .1
                    .iter()
                    .map(|v| v.to_bits()),
            );
        }
        out
    };
    let f = Fmu::new_bridge();
    f.set_int(VR_N_MODES, 6);
    f.init();
    run(&f, 0.0, 200);
    let mut st: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st), fmi2OK);
    let first = run(&f, 0.2, 300);
    assert_eq!(f.set_state(st), fmi2OK);
    assert_eq!(run(&f, 0.2, 300), first);
    let blob = f.serialize(st);
    let g = Fmu::new_bridge();
    g.set_int(VR_N_MODES, 6);
    let mut back: fmi2FMUstate = null_mut();
    assert_eq!(g.deserialize(&blob, &mut back), fmi2OK, "{}", g.last_log());
    assert_eq!(g.set_state(back), fmi2OK, "{}", g.last_log());
    assert_eq!(run(&g, 0.2, 300), first);
    // Into a fresh default instance (n_modes = 10) and an initialised one with other
    // parameters: the state's parameters are adopted, the span rebuilt, and the run continues
    // bit for bit.
    let fresh = Fmu::new_bridge();
    let mut other: fmi2FMUstate = null_mut();
    assert_eq!(fresh.deserialize(&blob, &mut other), fmi2OK);
    assert_eq!(fresh.set_state(other), fmi2OK, "{}", fresh.last_log());
    assert_eq!(fresh.state(), Mode::StepMode);
    let mut n = 0;
    // SAFETY: one-element arrays.
    assert_eq!(
        unsafe { fmi2GetInteger(fresh.0, &VR_N_MODES, 1, &mut n) },
        fmi2OK
    );
    assert_eq!(n, 6);
    assert_eq!(run(&fresh, 0.2, 300), first);
    let h = Fmu::new_bridge();
    h.set_real(&[EI], &[1e10]);
    h.init();
    run(&h, 0.0, 3);
    assert_eq!(h.set_state(other), fmi2OK, "{}", h.last_log());
    assert_eq!(h.real(EI), BridgeParams::default().ei);
    assert_eq!(run(&h, 0.2, 300), first);
    // A RailVehicle state or blob is not a RailBridge one.
    let v = Fmu::with_guid("bridge", crate::fmi2::vehicle::GUID);
    let mut vs: fmi2FMUstate = null_mut();
    assert_eq!(v.get_state(&mut vs), fmi2OK);
    h.reset();
    assert_eq!(h.set_state(vs), fmi2Error);
    assert!(
        h.last_log().contains("belongs to RailVehicle"),
        "{}",
        h.last_log()
    );
    let vblob = v.serialize(vs);
    h.reset();
    let mut x: fmi2FMUstate = null_mut();
    assert_eq!(h.deserialize(&vblob, &mut x), fmi2Error);
    assert!(h.last_log().contains("magic"));
    v.free_state(&mut vs);
    h.free_state(&mut other);
    g.free_state(&mut back);
    f.free_state(&mut st);
    assert!(st.is_null());
}

/// fmi2GetRealOutputDerivatives against central differences of the outputs, redoing the
/// last step over h ± δ, h ± 2δ from the state before it. That continues the same trajectory
/// when the step's modal force does not depend on the step size: forces varying linearly at
/// fixed positions (ṗ exact), a span in free vibration under points moving at 30 m/s (the
/// loads' motion in `rail_z`: ∂z/∂x, ∂²z/∂x²), and held loads. (A force moving *with* its
/// load has a chord that changes with the step size, so differences over h ± δ would not
/// measure its time derivative.) Points accelerating (second input derivatives) add ẍ·∂z/∂x.
/// A load before the span has rail_z = 0 and derivatives 0.
#[test]
fn output_derivatives_match_central_differences_of_the_outputs() {
    let outs = [
        RAIL_Z[0],
        RAIL_Z[1],
        RAIL_Z[2],
        RAIL_Z[3],
        VR_Z_MIDSPAN,
        VR_ACC_MIDSPAN,
        VR_ACC_MIDSPAN_EN,
        VR_THETA_LEFT,
        VR_THETA_RIGHT,
    ];
    let w = 2.0 * std::f64::consts::PI * 3.0;
    let varying = move |f: &Fmu, t: f64| {
        for j in 0..4 {
            let force = 1e5 * (1.0 + 0.3 * (w * t + j as f64).sin());
            let dforce = 1e5 * 0.3 * w * (w * t + j as f64).cos();
            f.set_real(&[FORCE[j], X_LOAD[j]], &[force, 3.0 + 5.0 * j as f64]);
            f.set_ders(&[FORCE[j]], &[dforce]);
        }
    };
    let free = move |f: &Fmu, t: f64| {
        let force = if t < 0.1 { 1e5 } else { 0.0 };
        for j in 0..4 {
            f.set_real(
                &[FORCE[j], X_LOAD[j]],
                &[force, 30.0 * t + 4.0 - 2.5 * j as f64],
            );
            f.set_ders(&[X_LOAD[j]], &[30.0]);
        }
    };
    let held = move |f: &Fmu, t: f64| {
        for j in 0..4 {
            f.set_real(
                &[FORCE[j], X_LOAD[j]],
                &[1e5, 30.0 * t + 4.0 - 2.5 * j as f64],
            );
        }
    };
    // Points accelerating at 40 m/s², given as second input derivatives: ẍ∂z/∂x in rail_z's
    // second derivative.
    let accelerating = move |f: &Fmu, t: f64| {
        let force = if t < 0.1 { 1e5 } else { 0.0 };
        for j in 0..4 {
            f.set_real(
                &[FORCE[j], X_LOAD[j]],
                &[force, 4.0 + 30.0 * t + 20.0 * t * t - 2.5 * j as f64],
            );
            f.set_ders(&[X_LOAD[j]], &[30.0 + 40.0 * t]);
            f.set_ders_of_order(&[X_LOAD[j]], 2, &[40.0]);
        }
    };
    type Drive<'a> = &'a dyn Fn(&Fmu, f64);
    let cases: [(&str, Drive); 4] = [
        ("varying forces", &varying),
        ("free vibration, moving points", &free),
        ("free vibration, accelerating points", &accelerating),
        ("held loads", &held),
    ];
    for (name, drive) in cases {
        let f = Fmu::new_bridge();
        f.set_real(&[ZETA], &[0.05]);
        drive(&f, 0.0);
        f.init();
        let h = 1e-3;
        for k in 0..150 {
            let t = k as f64 * h;
            drive(&f, t);
            assert_eq!(f.step(t, h), fmi2OK);
        }
        let errs = f.derivative_errors(0.15, h, 1e-5, drive, &outs, None);
        eprintln!(
            "RailBridge, {name}: FD vs exact, order 1 {:.1e} ({} outputs), order 2 {:.1e} ({} outputs)",
            errs[0].0, errs[0].1, errs[1].0, errs[1].1
        );
        assert!(errs[0].1 == 9 && errs[1].1 == 9, "{name}: {errs:?}");
        assert!(
            errs[0].0 < 1e-6,
            "{name}: first derivatives {:e}",
            errs[0].0
        );
        assert!(
            errs[1].0 < 1e-5,
            "{name}: second derivatives {:e}",
            errs[1].0
        );
    }
    // A load before the span: 0, and so are its derivatives.
    let f = Fmu::new_bridge();
    f.set_real(&FORCE, &[1e5; 4]);
    f.set_real(&X_LOAD, &[10.0, -1.0, -2.0, -3.0]);
    f.init();
    f.set_ders(&X_LOAD, &[30.0; 4]);
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    for order in [1, 2] {
        let (st, d) = f.output_ders(&RAIL_Z, order);
        assert_eq!(st, fmi2OK);
        assert!(d[0] != 0.0 && d[1..] == [0.0; 3], "{d:?}");
    }
    assert_eq!(f.output_ders(&[FORCE[0]], 1).0, fmi2Error);
    assert!(f.last_log().contains("is not a Real output"));
}

/// fmi2GetFMUstate in Error, and fmi2CancelStep (fmi2Discard, instance usable), on RailBridge.
#[test]
fn states_in_error_and_cancel_step() {
    let f = Fmu::new_bridge();
    f.set_real(&FORCE, &[1e5; 4]);
    f.set_real(&X_LOAD, &[5.0, 7.5, 12.5, 15.0]);
    f.init();
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    // SAFETY: valid component.
    assert_eq!(unsafe { fmi2CancelStep(f.0) }, fmi2Discard);
    assert!(f.last_log().contains("nothing was cancelled"));
    assert_eq!(f.step(1e-3, 1e-3), fmi2OK, "{}", f.last_log());
    let outs = [
        RAIL_Z[0],
        RAIL_Z[3],
        VR_Z_MIDSPAN,
        VR_ACC_MIDSPAN,
        VR_ACC_MIDSPAN_EN,
        VR_THETA_LEFT,
        VR_THETA_RIGHT,
    ];
    let (_, before) = f.get_real(&outs);
    assert_eq!(f.step(0.0, 1e-3), fmi2Error, "wrong communication point");
    assert_eq!(f.state(), Mode::Error);
    let mut st: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st), fmi2OK, "{}", f.last_log());
    let blob = f.serialize(st);
    let g = Fmu::new_bridge();
    let mut back: fmi2FMUstate = null_mut();
    assert_eq!(g.deserialize(&blob, &mut back), fmi2OK, "{}", g.last_log());
    assert_eq!(g.set_state(back), fmi2OK);
    assert_eq!(g.state(), Mode::Error);
    let after = g.get_real(&outs).1;
    assert_eq!(
        before.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        after.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert!(before.iter().all(|&v| v != 0.0));
    f.free_state(&mut st);
    g.free_state(&mut back);
}

#[test]
fn stepping_does_not_allocate() {
    let f = Fmu::new_bridge();
    f.init();
    let vrs: Vec<u32> = RAIL_Z
        .iter()
        .copied()
        .chain([VR_Z_MIDSPAN, VR_ACC_MIDSPAN])
        .collect();
    let mut y = vec![0.0; vrs.len()];
    let order = [1; 4];
    f.step(0.0, 1e-3);
    let before = crate::fmi2::tests::allocations();
    for k in 1..300 {
        let t = k as f64 * 1e-3;
        let x = [30.0 * t, 30.0 * t - 2.5, 30.0 * t - 17.5, 30.0 * t - 20.0];
        let v = [30.0; 4];
        // SAFETY: arrays of matching lengths.
        unsafe {
            assert_eq!(fmi2SetReal(f.0, X_LOAD.as_ptr(), 4, x.as_ptr()), fmi2OK);
            assert_eq!(
                fmi2SetReal(f.0, FORCE.as_ptr(), 4, [1.1e5; 4].as_ptr()),
                fmi2OK
            );
            assert_eq!(
                fmi2SetRealInputDerivatives(f.0, X_LOAD.as_ptr(), 4, order.as_ptr(), v.as_ptr()),
                fmi2OK
            );
            assert_eq!(fmi2DoStep(f.0, t, 1e-3, 0), fmi2OK);
            assert_eq!(
                fmi2GetReal(f.0, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()),
                fmi2OK
            );
        }
    }
    assert_eq!(crate::fmi2::tests::allocations() - before, 0);
    assert_eq!(f.bridge_inst().cache_misses(), 1);
}

/// With the track layer (1, and 2 carrying the wheelsets) a communication step of the size of
/// the last one allocates nothing either (its internal steps reuse the factorisation and the
/// work space; the wheelsets' columns of S₀⁻¹ fill slots allocated at initialisation).
#[test]
fn stepping_with_the_track_layer_does_not_allocate() {
    use crate::fmu::bridge::variables::VR_TRACK_LAYER;
    for layer in [1, 2] {
        let f = Fmu::new_bridge();
        // SAFETY: one value reference and one value.
        unsafe {
            assert_eq!(
                fmi2SetInteger(f.0, [VR_TRACK_LAYER].as_ptr(), 1, [layer].as_ptr()),
                fmi2OK
            );
        }
        assert_eq!(f.set_real(&[FORCE[0], X_LOAD[0]], &[1e5, -5.0]), fmi2OK);
        f.init();
        let vrs: Vec<u32> = RAIL_Z
            .iter()
            .copied()
            .chain([VR_Z_MIDSPAN, VR_ACC_MIDSPAN])
            .collect();
        let mut y = vec![0.0; vrs.len()];
        let h = 1e-4;
        assert_eq!(f.step(0.0, h), fmi2OK, "{}", f.last_log());
        let before = crate::fmi2::tests::allocations();
        for k in 1..50 {
            let t = k as f64 * h;
            // SAFETY: arrays of matching lengths.
            unsafe {
                assert_eq!(
                    fmi2SetReal(f.0, X_LOAD.as_ptr(), 1, [-5.0 + 30.0 * t].as_ptr()),
                    fmi2OK
                );
                assert_eq!(fmi2DoStep(f.0, t, h, 0), fmi2OK);
                assert_eq!(
                    fmi2GetReal(f.0, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()),
                    fmi2OK
                );
            }
        }
        assert_eq!(crate::fmi2::tests::allocations() - before, 0);
        assert!(y[0] < 0.0, "the rail under the load sinks: {}", y[0]);
    }
}

#[test]
fn every_unit_is_defined() {
    crate::fmu::description::check_units(crate::fmu::bridge::UNITS, &variables()).unwrap();
}

/// `n_loads` out of range (0, 65, −1) or set after initialisation is refused with an error
/// status and a logged message naming it; 1 and 64 are accepted.
#[test]
fn bad_n_loads_is_refused_with_the_name() {
    let f = Fmu::new_bridge();
    for n in [0, 65, -1, i32::MAX] {
        f.reset();
        assert_eq!(f.set_int(VR_N_LOADS, n), fmi2Error, "n_loads = {n}");
        assert!(
            f.last_log().contains(&format!("n_loads = {n}")),
            "{}",
            f.last_log()
        );
    }
    for n in [1, 64] {
        f.reset();
        assert_eq!(f.set_int(VR_N_LOADS, n), fmi2OK);
        f.init();
        assert_eq!(f.step(0.0, 1e-3), fmi2OK, "{}", f.last_log());
    }
    f.reset();
    f.init();
    assert_eq!(f.set_int(VR_N_LOADS, 8), fmi2Error);
    assert!(
        f.last_log().contains("n_loads is a fixed parameter"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.state(), Mode::Error);
}

/// Loads above `n_loads` act on nothing and read `rail_z` = 0; the same loads as loads 1 … 4
/// of a four-load instance or as loads 61 … 64 of a 64-load one give the same span (the modal
/// force sums the same products, in another order: equal to rounding).
#[test]
fn loads_above_n_loads_act_on_nothing() {
    let run = |n_loads: i32, first: u32| -> (f64, Vec<f64>) {
        let f = Fmu::new_bridge();
        assert_eq!(f.set_int(VR_N_LOADS, n_loads), fmi2OK);
        f.init();
        let h = 1e-3;
        for k in 0..400 {
            let t = k as f64 * h;
            for j in 0..4u32 {
                let (x, p) = (40.0 * t - 2.5 * j as f64, 1e5);
                assert_eq!(
                    f.set_real(&[VR_FORCE + first + j, VR_X_LOAD + first + j], &[p, x]),
                    fmi2OK
                );
                // An inactive load right at midspan: it must not act.
                if n_loads == 4 {
                    assert_eq!(
                        f.set_real(&[VR_FORCE + 10 + j, VR_X_LOAD + 10 + j], &[1e6, 12.5]),
                        fmi2OK
                    );
                }
            }
            assert_eq!(f.step(t, h), fmi2OK);
        }
        let rz: Vec<u32> = (0..64).map(|j| VR_RAIL_Z + j).collect();
        (f.real(VR_Z_MIDSPAN), f.get_real(&rz).1)
    };
    let (z4, r4) = run(4, 0);
    let (z64, r64) = run(64, 60);
    assert!(z4 < -1e-4, "the span deflects: {z4}");
    assert!((z4 - z64).abs() <= 1e-12 * z4.abs(), "{z4} vs {z64}");
    for j in 0..4 {
        assert!((r4[j] - r64[60 + j]).abs() <= 1e-12 * z4.abs());
    }
    assert!(r4[4..].iter().all(|v| *v == 0.0), "inactive rail_z read 0");
    assert!(r64[..60].iter().all(|v| *v == 0.0), "loads before the span");
}

/// RailBridgeTrack is RailBridge with its track layer on by default: its instance starts, and
/// after `fmi2Reset` starts again, with `track_layer` = 2 and `h_max` = 1e-5, the starts its
/// modelDescription.xml declares; RailBridge with those two set steps a passage bit for bit
/// as it does; the wheelset starts on the rail under its preload (its contact force is the
/// load); and Model Exchange is refused.
#[test]
fn railbridgetrack_is_railbridge_with_the_wheelsets_on_the_track() {
    use crate::fmu::bridge::{Variant, TRACK_GUID, TRACK_H_MAX};
    let h_max = VR_LAYER_PARAMS + LayerReal::HMax as u32;
    let int = |f: &Fmu, vr: u32| {
        let mut v = 0;
        // SAFETY: one value reference and one value.
        assert_eq!(
            unsafe { fmi2GetInteger(f.0, [vr].as_ptr(), 1, &mut v) },
            fmi2OK
        );
        v
    };
    // read in Initialization Mode (FMI 2.0 has no get in Instantiated)
    let probe = TestFmu::with_guid("probe", TRACK_GUID);
    assert_eq!(
        probe.model().slave_ref().model_identifier(),
        "RailBridgeTrack"
    );
    probe.setup_enter();
    assert_eq!(
        (int(&probe, VR_TRACK_LAYER), probe.real(h_max)),
        (LAYER_WHEELS, TRACK_H_MAX)
    );
    assert_eq!(probe.set_int(VR_TRACK_LAYER, LAYER_OFF), fmi2OK);
    assert_eq!(int(&probe, VR_TRACK_LAYER), LAYER_OFF);
    assert_eq!(probe.reset(), fmi2OK);
    probe.setup_enter();
    assert_eq!(int(&probe, VR_TRACK_LAYER), LAYER_WHEELS);
    let tracked = TestFmu::with_guid("bt", TRACK_GUID);
    let xml = crate::fmi2::bridge_track_model_description_xml();
    assert!(!xml.contains("<ModelExchange"));
    for (name, start) in [("track_layer", "2"), ("h_max", "1e-5")] {
        let at = xml.find(&format!("name=\"{name}\"")).unwrap();
        let start_attr = format!("start=\"{start}\"");
        let declared = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(declared.contains(&start_attr), "{name}: {declared}");
    }
    assert_eq!(Variant::Track.variables().len(), variables().len());

    let plain = Fmu::new_bridge();
    assert_eq!(plain.set_int(VR_TRACK_LAYER, LAYER_WHEELS), fmi2OK);
    assert_eq!(plain.set_real(&[h_max], &[TRACK_H_MAX]), fmi2OK);
    let wheel_load = VR_WHEEL_LOAD;
    let outs = [wheel_load, RAIL_Z[0], VR_Z_MIDSPAN, VR_ACC_MIDSPAN];
    let mut runs = Vec::new();
    for f in [&tracked, &plain] {
        let (p, x0, v) = (1.1e5, -5.0, 55.0);
        assert_eq!(f.set_real(&[FORCE[0], X_LOAD[0]], &[p, x0]), fmi2OK);
        f.init();
        let f0 = f.real(wheel_load);
        assert!(
            (f0 - p).abs() < 1e-6 * p,
            "the static contact force {f0} is the load {p}"
        );
        let h = 1e-3;
        let mut y = Vec::new();
        for k in 0..60 {
            let t = k as f64 * h;
            assert_eq!(f.set_real(&[X_LOAD[0]], &[x0 + v * t]), fmi2OK);
            assert_eq!(f.step(t, h), fmi2OK, "{}", f.last_log());
            y.extend(f.get_real(&outs).1);
        }
        runs.push(y);
    }
    assert_eq!(runs[0], runs[1]);
    assert!(
        runs[0].iter().any(|&w| w != runs[0][0]),
        "the passage moves the outputs"
    );

    // Each FMU's state is its own: RailBridge refuses RailBridgeTrack's, serialized or not.
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(tracked.get_state(&mut state), fmi2OK);
    let blob = tracked.serialize(state);
    let mut foreign: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(plain.deserialize(&blob, &mut foreign), fmi2Error);
    assert!(foreign.is_null());
    assert!(
        plain.last_log().contains("another FMU, not RailBridge "),
        "{}",
        plain.last_log()
    );
    assert_eq!(plain.reset(), fmi2OK);
    assert_eq!(plain.set_state(state), fmi2Error);
    assert!(
        plain
            .last_log()
            .contains("belongs to RailBridgeTrack, not to RailBridge"),
        "{}",
        plain.last_log()
    );
    let mut own: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(tracked.deserialize(&blob, &mut own), fmi2OK);
    assert_eq!(tracked.set_state(own), fmi2OK, "{}", tracked.last_log());
    tracked.free_state(&mut own);
    tracked.free_state(&mut state);
}
