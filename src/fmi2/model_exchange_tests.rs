//! Model Exchange through the exported C functions, for both models: the call sequence and
//! argument checks, derivatives integrated by an independent RK4 against the exact
//! Co-Simulation step and against the analytic moving-load solution, Jacobians against finite
//! differences, the contact-loss event, FMU states, and no allocation in `fmi2GetDerivatives`.

use super::functions::*;
use super::test_fmu::TestFmu;
use super::types::fmi2Status::*;
use super::types::*;
use crate::fmu::base::Mode;
use crate::fmu::bridge;
use crate::fmu::vehicle::variables::*;
use crate::fmu::vehicle::GUID;

const NX: usize = N_STATES;
const TRACK_MODEL: u32 = VR_INT + IntParam::TrackModel as u32;
const ETA: [u32; 4] = [VR_ETA, VR_ETA + 1, VR_ETA + 2, VR_ETA + 3];
const RAIL: [u32; 4] = [VR_RAIL_Z, VR_RAIL_Z + 1, VR_RAIL_Z + 2, VR_RAIL_Z + 3];

/// Every Real output of RailVehicle's buffer (accelerations, contact forces, displacements,
/// velocities) and the wheel loads.
fn output_vrs() -> Vec<u32> {
    variables()
        .iter()
        .filter(|v| matches!(v.kind, VarKind::Output(_) | VarKind::WheelLoad(_)))
        .map(|v| v.vr)
        .collect()
}

fn vehicle_me(track: i32) -> TestFmu {
    let f = TestFmu::me_with_guid("me", GUID);
    assert_eq!(f.set_int(TRACK_MODEL, track), fmi2OK);
    f
}

/// One RK4 step of the instance's ODE from (t, x) over h, with the inputs a function of time
/// set before each evaluation.
fn rk4(f: &TestFmu, t: f64, x: &mut [f64], h: f64, inputs: &dyn Fn(&TestFmu, f64)) {
    let n = x.len();
    let eval = |tt: f64, xx: &[f64]| {
        assert_eq!(f.set_time(tt), fmi2OK);
        inputs(f, tt);
        assert_eq!(f.set_states(xx), fmi2OK, "{}", f.last_log());
        let (s, d) = f.derivatives(n);
        assert_eq!(s, fmi2OK, "{}", f.last_log());
        d
    };
    let k1 = eval(t, x);
    let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1[i]).collect();
    let k2 = eval(t + 0.5 * h, &x2);
    let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
    let k3 = eval(t + 0.5 * h, &x3);
    let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
    let k4 = eval(t + h, &x4);
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a: f64, b| a.max(b.abs()))
}

#[test]
fn call_sequence_and_arguments_are_checked() {
    let f = vehicle_me(1);
    // Model Exchange functions before initialisation.
    assert_eq!(f.set_time(0.1), fmi2Error);
    assert!(f
        .last_log()
        .contains("Illegal call sequence: fmi2SetTime in state Instantiated"));
    f.reset();
    assert_eq!(
        f.nominals(NX).0,
        fmi2OK,
        "nominals are available in Instantiated"
    );
    f.me_init();
    assert_eq!(f.state(), Mode::ContinuousTimeMode);
    let (s, x0) = f.states(NX);
    assert_eq!(s, fmi2OK);
    // The states of the coordinates the rigid track lacks are 0.
    let zw1 = COORDS.iter().position(|c| c.name() == "z_w1").unwrap();
    assert_eq!(x0[zw1], 0.0);
    // Co-Simulation functions are refused by a Model-Exchange instance.
    assert_eq!(f.step(0.0, 1e-3), fmi2Error);
    assert!(
        f.last_log()
            .contains("fmi2DoStep is a Co-Simulation function, and this instance was instantiated for Model Exchange"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.state(), Mode::Error);
    assert_eq!(f.reset(), fmi2OK);
    f.me_init();
    // Wrong lengths, NaN, and the wrong mode.
    assert_eq!(f.states(NX - 1).0, fmi2Error);
    assert!(
        f.last_log().contains("has 47 entries, RailVehicle has 48"),
        "{}",
        f.last_log()
    );
    f.reset();
    f.me_init();
    let mut bad = x0.clone();
    bad[3] = f64::NAN;
    // fmi2Discard: the integrator may retry; the instance stays in Continuous-Time Mode.
    assert_eq!(f.set_states(&bad), fmi2Discard);
    assert!(
        f.last_log().contains("x[3] = NaN is not a finite number"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.state(), Mode::ContinuousTimeMode);
    assert_eq!(f.states(NX).1, x0, "a refused state vector changes nothing");
    assert_eq!(f.set_states(&x0), fmi2OK, "usable after the discard");
    f.reset();
    f.me_init();
    assert_eq!(f.set_time(f64::INFINITY), fmi2Error);
    f.reset();
    f.me_init();
    assert_eq!(f.enter_event_mode(), fmi2OK);
    assert_eq!(
        f.set_states(&x0),
        fmi2Error,
        "fmi2SetContinuousStates needs ContinuousTimeMode"
    );
    f.reset();
    f.me_init();
    assert_eq!(f.completed_integrator_step(), (fmi2OK, false, false));
    assert_eq!(f.event_indicators(4).0, fmi2OK);
    assert_eq!(f.event_indicators(3).0, fmi2Error);
    f.reset();
    f.me_init();
    // Parameters are fixed after initialisation, in Model Exchange too.
    assert_eq!(f.set_int(TRACK_MODEL, 2), fmi2Error);
    f.reset();
    f.me_init();
    // SAFETY: live instance.
    assert_eq!(unsafe { fmi2Terminate(f.0) }, fmi2OK);
    assert_eq!(f.state(), Mode::Terminated);
    // A Co-Simulation instance refuses the Model-Exchange functions.
    let cs = TestFmu::with_guid("cs", GUID);
    cs.init();
    assert_eq!(cs.derivatives(NX).0, fmi2Error);
    assert!(cs
        .last_log()
        .contains("fmi2GetDerivatives is a Model Exchange function"));
}

/// The derivatives, integrated by a fine RK4 (an independent integrator), reach the state and
/// outputs of the exact Co-Simulation step under the same held inputs, on every track model
/// and with the equipment rigidly and elastically mounted.
#[test]
fn derivatives_integrate_to_the_exact_co_simulation_step() {
    // Steps of some 10 µm: the wheel loads stay compressive on the stiff Hertz contact.
    let u = [1e-5, -0.5e-5, 0.2e-5, 0.8e-5];
    let rail = [0.3e-5, 0.0, -0.2e-5, 0.1e-5];
    let outs = output_vrs();
    let equipment = VR_INT + IntParam::Equipment as u32;
    let bending = VR_INT + IntParam::BendingModes as u32;
    // (track model, equipment, bending modes): every track, and the equipment mountings.
    let variants = [
        (1, 0, 1),
        (2, 0, 1),
        (3, 0, 2),
        (4, 0, 2),
        (5, 0, 1),
        (2, 2, 2),
        (1, 1, 2),
    ];
    for (track, eq, bm) in variants {
        let external = track == 5;
        let ints = |f: &TestFmu| {
            assert_eq!(f.set_int(equipment, eq), fmi2OK);
            assert_eq!(f.set_int(bending, bm), fmi2OK);
        };
        let set_inputs = |f: &TestFmu| {
            assert_eq!(f.set_real(&ETA, &u), fmi2OK);
            if external {
                assert_eq!(f.set_real(&RAIL, &rail), fmi2OK);
            }
        };
        // Co-Simulation: equilibrium at rest, then the inputs held for 50 ms.
        let cs = TestFmu::with_guid("cs", GUID);
        assert_eq!(cs.set_int(TRACK_MODEL, track), fmi2OK);
        ints(&cs);
        cs.init();
        set_inputs(&cs);
        for k in 0..50 {
            assert_eq!(cs.step(k as f64 * 1e-3, 1e-3), fmi2OK);
        }
        let (_, want) = cs.get_real(&outs);
        // Model Exchange: the same from the same equilibrium.
        let me = vehicle_me(track);
        ints(&me);
        me.me_init();
        let (_, mut x) = me.states(NX);
        let h = 2e-6;
        let steps = 25_000;
        for k in 0..steps {
            rk4(&me, k as f64 * h, &mut x, h, &|f, _| set_inputs(f));
        }
        assert_eq!(me.set_time(0.05), fmi2OK);
        assert_eq!(me.set_states(&x), fmi2OK);
        let (s, got) = me.get_real(&outs);
        assert_eq!(s, fmi2OK);
        // Compare within each block of outputs (forces are 1e6 times displacements).
        let block = |vr: u32| if vr < 100 { vr / 10 } else { 100 + vr / 100 };
        for (k, vr) in outs.iter().enumerate() {
            let scale = (0..outs.len())
                .filter(|&i| block(outs[i]) == block(*vr))
                .map(|i| want[i].abs())
                .fold(1e-300, f64::max);
            let err = (got[k] - want[k]).abs() / scale;
            assert!(
                err < 1e-7,
                "track {track}, equipment {eq}, {bm} bending modes: {} = {} (ME, RK4) vs {} \
                 (CS exact): {err:.1e}",
                variables().iter().find(|v| v.vr == *vr).unwrap().name,
                got[k],
                want[k]
            );
        }
    }
}

/// `fmi2GetDirectionalDerivative` gives the exact A, B, C, D: each column equals the change of
/// the derivatives and outputs when one state or input changes (the model is linear, so the
/// difference quotient is exact up to rounding).
#[test]
fn directional_derivatives_are_the_exact_jacobians() {
    let table = variables();
    let unknowns: Vec<u32> = table
        .iter()
        .filter(|v| {
            matches!(
                v.kind,
                VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::DerVState(_)
            )
        })
        .map(|v| v.vr)
        .collect();
    let states = states();
    for track in [1, 2, 3, 5] {
        let f = vehicle_me(track);
        f.me_init();
        let (_, mut x) = f.states(NX);
        for (i, v) in x.iter_mut().enumerate() {
            *v = 1e-3 * ((i as f64 * 0.37).sin());
        }
        assert_eq!(f.set_states(&x), fmi2OK);
        let inputs: Vec<u32> = (0..4)
            .flat_map(|j| [VR_ETA + j, VR_RAIL_Z + j, VR_ETA_RATE + j])
            .collect();
        let mut u: Vec<f64> = (0..inputs.len()).map(|k| 1e-3 * (k as f64).cos()).collect();
        if track != 5 {
            for j in 0..4 {
                u[3 * j + 1] = 0.0; // rail_z must stay 0 off the external track
            }
        }
        assert_eq!(f.set_real(&inputs, &u), fmi2OK);
        let (_, base) = f.get_real(&unknowns);
        let knowns: Vec<u32> = states
            .iter()
            .map(|s| s.state)
            .chain(inputs.iter().copied())
            .collect();
        for (k, &known) in knowns.iter().enumerate() {
            let (s, col) = f.directional(&unknowns, &[known], &[1.0]);
            assert_eq!(s, fmi2OK, "{}", f.last_log());
            let delta = 1e-3;
            let perturbed = if k < NX {
                let mut xp = x.clone();
                xp[k] += delta;
                assert_eq!(f.set_states(&xp), fmi2OK);
                f.get_real(&unknowns).1
            } else {
                let mut up = u.clone();
                up[k - NX] += delta;
                assert_eq!(f.set_real(&inputs, &up), fmi2OK);
                let r = f.get_real(&unknowns).1;
                assert_eq!(f.set_real(&inputs, &u), fmi2OK);
                r
            };
            assert_eq!(f.set_states(&x), fmi2OK);
            for (i, vr) in unknowns.iter().enumerate() {
                let fd = (perturbed[i] - base[i]) / delta;
                let scale = col[i].abs().max(fd.abs()).max(1.0);
                assert!(
                    (fd - col[i]).abs() <= 1e-6 * scale,
                    "track {track}: d {} / d {}: {} (Jacobian) vs {fd} (difference)",
                    table.iter().find(|v| v.vr == *vr).unwrap().name,
                    table.iter().find(|v| v.vr == known).unwrap().name,
                    col[i]
                );
            }
        }
    }
}

/// A wheel load that crosses zero is an event: the indicator is the wheel load, and the event
/// iteration sets `contact_lost` and warns.
#[test]
fn loss_of_contact_is_a_state_event() {
    let f = vehicle_me(2);
    f.me_init();
    let (_, z0) = f.event_indicators(4);
    assert!(z0.iter().all(|&z| z > 5e4), "static wheel loads {z0:?}");
    assert_eq!(f.real(VR_WHEEL_LOAD), z0[0]);
    // A 50 mm dip under wheelset 1 pulls the linear contact into tension at once.
    assert_eq!(f.set_real(&[VR_ETA], &[-0.05]), fmi2OK);
    let (_, z) = f.event_indicators(4);
    assert!(z[0] < 0.0 && z[1] > 0.0, "{z:?}");
    let lost = |f: &TestFmu| {
        let mut b = [7; 4];
        let vrs = [
            VR_CONTACT_LOST,
            VR_CONTACT_LOST + 1,
            VR_CONTACT_LOST + 2,
            VR_CONTACT_LOST + 3,
        ];
        // SAFETY: arrays of 4.
        let s = unsafe { fmi2GetBoolean(f.0, vrs.as_ptr(), 4, b.as_mut_ptr()) };
        assert_eq!(s, fmi2OK);
        b.map(|v| v != fmi2False)
    };
    assert_eq!(
        lost(&f),
        [false; 4],
        "discrete outputs change at events only"
    );
    assert_eq!(f.enter_event_mode(), fmi2OK);
    let (s, info) = f.new_discrete_states();
    // OK, not Warning: a master that stops on a Warning would lose the rest of the run; the
    // onset is in the log (status Warning) and in contact_lost[1].
    assert_eq!(s, fmi2OK);
    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
    assert!(
        f.logged("contact lost: wheelset 1 at the event"),
        "{}",
        f.last_log()
    );
    assert_eq!(lost(&f), [true, false, false, false]);
}

/// FMU states of a Model-Exchange instance: time, states and inputs come back; a
/// Co-Simulation state is refused.
#[test]
fn fmu_states_restore_model_exchange_instances() {
    let f = vehicle_me(2);
    f.me_init();
    let (_, mut x) = f.states(NX);
    x[0] = 2e-3;
    assert_eq!(f.set_states(&x), fmi2OK);
    assert_eq!(f.set_time(0.25), fmi2OK);
    assert_eq!(f.set_real(&ETA, &[1e-3, 0.0, 0.0, 0.0]), fmi2OK);
    let (_, d1) = f.derivatives(NX);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut st), fmi2OK);
    let blob = f.serialize(st);
    let mut y = x.clone();
    y[0] = -1e-3;
    assert_eq!(f.set_states(&y), fmi2OK);
    assert_eq!(f.set_real(&ETA, &[0.0; 4]), fmi2OK);
    let mut back: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.deserialize(&blob, &mut back), fmi2OK, "{}", f.last_log());
    assert_eq!(f.set_state(back), fmi2OK, "{}", f.last_log());
    assert_eq!(f.state(), Mode::ContinuousTimeMode);
    assert_eq!(f.states(NX).1, x);
    assert_eq!(f.derivatives(NX).1, d1);
    assert_eq!(f.free_state(&mut st), fmi2OK);
    assert_eq!(f.free_state(&mut back), fmi2OK);
    // A state of a Co-Simulation instance belongs to the other interface.
    let cs = TestFmu::with_guid("cs", GUID);
    assert_eq!(cs.set_int(TRACK_MODEL, 2), fmi2OK);
    cs.init();
    let mut cst: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(cs.get_state(&mut cst), fmi2OK);
    let cs_blob = cs.serialize(cst);
    assert_eq!(cs.free_state(&mut cst), fmi2OK);
    let mut other: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.deserialize(&cs_blob, &mut other), fmi2OK);
    assert_eq!(f.set_state(other), fmi2Error);
    assert!(
        f.last_log()
            .contains("state StepComplete of the other interface"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.free_state(&mut other), fmi2OK);
}

/// `fmi2SetTime`, `fmi2SetContinuousStates`, `fmi2GetDerivatives` and reading the outputs do
/// not allocate.
#[test]
fn model_exchange_evaluation_does_not_allocate() {
    for track in [1, 2] {
        let f = vehicle_me(track);
        f.me_init();
        let (_, mut x) = f.states(NX);
        let outs = output_vrs();
        let mut dx = vec![0.0; NX];
        let mut y = vec![0.0; outs.len()];
        let mut run = |k: usize| {
            x[0] = 1e-6 * k as f64;
            // SAFETY: live instance, arrays of the stated lengths.
            unsafe {
                assert_eq!(fmi2SetTime(f.0, 1e-3 * k as f64), fmi2OK);
                assert_eq!(fmi2SetReal(f.0, ETA.as_ptr(), 1, &x[0]), fmi2OK);
                assert_eq!(fmi2SetContinuousStates(f.0, x.as_ptr(), NX), fmi2OK);
                assert_eq!(fmi2GetDerivatives(f.0, dx.as_mut_ptr(), NX), fmi2OK);
                assert_eq!(
                    fmi2GetReal(f.0, outs.as_ptr(), outs.len(), y.as_mut_ptr()),
                    fmi2OK
                );
            }
        };
        run(0);
        let before = super::tests::allocations();
        for k in 1..200 {
            run(k);
        }
        assert_eq!(super::tests::allocations(), before, "track {track}");
    }
}

/// RailBridge in Model Exchange: one constant force crossing the span, integrated by RK4 from
/// the FMU's derivatives, agrees with the analytic modal solution (Frýba's moving force), the
/// exit from the span included (no event needed: the modal force is continuous there).
#[test]
fn bridge_moving_force_matches_the_analytic_solution() {
    use crate::bridge::{analytic, BridgeParams, MAX_MODES};
    use bridge::variables::{VR_FORCE, VR_X_LOAD, VR_Z_MIDSPAN};
    let f = TestFmu::me_with_guid("bridge", bridge::GUID);
    let (force, v) = (1e5, 50.0);
    let off = -100.0;
    let set = |f: &TestFmu, t: f64| {
        let x = [v * t, off, off, off];
        assert_eq!(
            f.set_real(
                &[VR_X_LOAD, VR_X_LOAD + 1, VR_X_LOAD + 2, VR_X_LOAD + 3],
                &x
            ),
            fmi2OK
        );
    };
    assert_eq!(f.set_real(&[VR_FORCE], &[force]), fmi2OK);
    set(&f, 0.0);
    f.me_init();
    let n = 2 * MAX_MODES;
    let (_, mut x) = f.states(n);
    assert_eq!(max_abs(&x), 0.0, "the load enters an undeformed span");
    let bp = BridgeParams::default();
    let h = 1e-5;
    // 0.5 s on the span (L/v), 0.2 s of free vibration after it.
    let steps = 70_000;
    let mut worst = 0.0f64;
    for k in 0..steps {
        rk4(&f, k as f64 * h, &mut x, h, &set);
        let t = (k + 1) as f64 * h;
        if (k + 1) % 5000 == 0 {
            for m in 0..bp.n_modes {
                let (q, qd) = analytic::moving_force_mode(&bp, m + 1, force, v, t);
                let scale = analytic::moving_force_mode(&bp, 1, force, v, 0.25).0.abs();
                worst = worst
                    .max((x[m] - q).abs() / scale)
                    .max((x[MAX_MODES + m] - qd).abs() / (scale * bp.omega(1)));
            }
        }
    }
    assert!(
        worst < 1e-8,
        "largest modal error {worst:.2e} of the first mode's amplitude"
    );
    // And the midspan output is the modal sum of those states.
    assert_eq!(f.set_states(&x), fmi2OK);
    let z = f.real(VR_Z_MIDSPAN);
    let t_end = steps as f64 * h;
    let want = analytic::moving_force_midspan_z(&bp, force, v, t_end, bp.n_modes);
    assert!(
        (z - want).abs() < 1e-8 * want.abs().max(1e-6),
        "{z} vs {want}"
    );
}

/// Finite but huge states whose outputs or derivatives overflow are refused with a message,
/// never handed out as ±∞ with fmi2OK.
#[test]
fn overflowing_states_are_refused() {
    let f = vehicle_me(2);
    f.me_init();
    let x = vec![1e308; NX];
    assert_eq!(f.set_states(&x), fmi2OK);
    let (s, _) = f.get_real(&[VR_CONTACT]);
    assert_eq!(s, fmi2Error);
    assert!(f.last_log().contains("overflow"), "{}", f.last_log());
    f.reset();
    f.me_init();
    assert_eq!(f.set_states(&x), fmi2OK);
    assert_eq!(f.derivatives(NX).0, fmi2Discard);
    assert!(f
        .last_log()
        .contains("fmi2GetDerivatives: the derivatives overflow"));
    assert_eq!(
        f.state(),
        Mode::ContinuousTimeMode,
        "usable after the discard"
    );
    assert_eq!(f.set_states(&vec![0.0; NX]), fmi2OK);
    assert_eq!(f.derivatives(NX).0, fmi2OK);
    let b = TestFmu::me_with_guid("bridge", bridge::GUID);
    b.me_init();
    assert_eq!(b.set_states(&vec![1e308; 200]), fmi2OK);
    assert_eq!(
        b.get_real(&[bridge::variables::VR_ACC_MIDSPAN]).0,
        fmi2Error
    );
}

/// RailBridge's `fmi2GetDirectionalDerivative` is exact: in Model Exchange each column equals
/// the central difference of the derivatives and outputs (the model is nonlinear in
/// `x_load`), and in initialisation mode ∂y₀/∂u₀ of the static equilibrium equals the
/// difference of the initial outputs. Each row is compared relative to its largest entry.
#[test]
fn bridge_directional_derivatives_are_exact() {
    use bridge::variables::{
        variables as bvars, VarKind as BK, VR_FORCE, VR_Q, VR_QDOT, VR_RAIL_Z, VR_X_LOAD,
    };
    let table = bvars();
    let name = |vr: u32| table.iter().find(|v| v.vr == vr).unwrap().name.clone();
    let me_unknowns: Vec<u32> = table
        .iter()
        .filter(|v| match v.kind {
            // rail_z[1..4] of the four active loads and rail_z[5] of an inactive one (0).
            BK::Output(_) => v.vr < VR_RAIL_Z + 5,
            BK::ModalQdot(m) | BK::ModalAcc(m) => m < 12,
            _ => false,
        })
        .map(|v| v.vr)
        .collect();
    let is_state = |vr: u32| (VR_Q..VR_FORCE).contains(&vr);
    let outputs: Vec<u32> = me_unknowns
        .iter()
        .copied()
        .filter(|&v| !is_state(v))
        .collect();
    let inputs: Vec<u32> = (0..4).flat_map(|j| [VR_FORCE + j, VR_X_LOAD + j]).collect();
    let u = [1e5, 5.0, 8e4, 7.56, 0.0, -3.0, 6e4, 24.0];
    // Steps of the central differences: 10 N for forces, 0.1 mm for positions, 1e-7 for states.
    let step = |vr: u32| match vr {
        v if is_state(v) => 1e-7,
        v if v < VR_X_LOAD => 10.0,
        _ => 1e-4,
    };
    // Jacobian (rows: unknowns) and differences; `perturb(k, d)` moves known k by d and
    // returns the unknowns.
    let check = |f: &TestFmu,
                 unknowns: &[u32],
                 knowns: &[u32],
                 perturb: &dyn Fn(usize, f64) -> Vec<f64>,
                 what: &str| {
        let mut jac = vec![vec![0.0; knowns.len()]; unknowns.len()];
        let mut fd = jac.clone();
        for (k, &known) in knowns.iter().enumerate() {
            let (s, col) = f.directional(unknowns, &[known], &[1.0]);
            assert_eq!(s, fmi2OK, "{}", f.last_log());
            let d = step(known);
            let (a, b) = (perturb(k, d), perturb(k, -d));
            perturb(k, 0.0);
            for i in 0..unknowns.len() {
                jac[i][k] = col[i];
                fd[i][k] = (a[i] - b[i]) / (2.0 * d);
            }
        }
        for (i, &vr) in unknowns.iter().enumerate() {
            let scale = jac[i]
                .iter()
                .chain(&fd[i])
                .fold(0.0f64, |m, v| m.max(v.abs()));
            // A row that is 0 identically (the equilibrium's acceleration): the differences
            // are rounding noise.
            let floor = if jac[i].iter().all(|v| *v == 0.0) {
                1e-9
            } else {
                0.0
            };
            for (k, &known) in knowns.iter().enumerate() {
                assert!(
                    (jac[i][k] - fd[i][k]).abs() <= 1e-6 * scale + floor,
                    "{what}: d {} / d {}: {} (Jacobian) vs {} (difference), row scale {scale:e}",
                    name(vr),
                    name(known),
                    jac[i][k],
                    fd[i][k]
                );
            }
        }
    };
    // Model Exchange, a deformed span, four loads (one off it).
    let f = TestFmu::me_with_guid("bridge", bridge::GUID);
    assert_eq!(f.set_real(&inputs, &u), fmi2OK);
    f.me_init();
    let (_, mut x) = f.states(200);
    for i in 0..10 {
        x[i] += 1e-4 * (1.0 + i as f64).sin();
        x[100 + i] = 1e-3 * (i as f64).cos();
    }
    assert_eq!(f.set_states(&x), fmi2OK);
    let states: Vec<u32> = (0..12).flat_map(|m| [VR_Q + m, VR_QDOT + m]).collect();
    let knowns: Vec<u32> = states
        .iter()
        .copied()
        .chain(inputs.iter().copied())
        .collect();
    let perturb = |k: usize, d: f64| {
        let known = knowns[k];
        if is_state(known) {
            let slot = (known % 100) as usize + if known >= VR_QDOT { 100 } else { 0 };
            let mut xp = x.clone();
            xp[slot] += d;
            assert_eq!(f.set_states(&xp), fmi2OK);
        } else {
            let mut up = u;
            up[k - states.len()] += d;
            assert_eq!(f.set_real(&inputs, &up), fmi2OK);
        }
        f.get_real(&me_unknowns).1
    };
    check(&f, &me_unknowns, &knowns, &perturb, "Model Exchange");
    // Initialisation mode (Co-Simulation instance): the static equilibrium's outputs.
    let cs = TestFmu::with_guid("bridge-cs", bridge::GUID);
    cs.setup_enter();
    assert_eq!(cs.set_real(&inputs, &u), fmi2OK);
    let perturb = |k: usize, d: f64| {
        let mut up = u;
        up[k] += d;
        assert_eq!(cs.set_real(&inputs, &up), fmi2OK);
        cs.get_real(&outputs).1
    };
    check(&cs, &outputs, &inputs, &perturb, "initialisation");
}

/// Whether an initial unknown moved: more than 10⁻⁶ of its size and more than 10⁻⁶ in
/// absolute terms (SI units). Below that is the residual of a quantity that is zero at the
/// equilibrium (1.5·10⁻⁸ m/s² seen: the extended models' minimum-norm solve of a singular
/// K); the responses to the probes are 10⁻⁴ m, 10⁻² m/s and 9 N and above.
fn moved(base: f64, pert: f64) -> bool {
    let d = (pert - base).abs();
    d > 1e-6 * base.abs().max(pert.abs()) && d > 1e-6
}

/// The initial values of `unknowns` after Initialization Mode with `input` (if any) set to
/// `value` there.
fn initial_values(f: &TestFmu, unknowns: &[u32], input: Option<(u32, f64)>) -> Vec<f64> {
    assert_eq!(f.setup(0.0), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    if let Some((vr, v)) = input {
        assert_eq!(f.set_real(&[vr], &[v]), fmi2OK);
    }
    assert_eq!(f.exit(), fmi2OK);
    let (s, y) = f.get_real(unknowns);
    assert_eq!(s, fmi2OK);
    y
}

/// `<InitialUnknowns>` declares, for each output, state and derivative computed in
/// Initialization Mode, the inputs it depends on there (FMI 2.0 reads a missing list as
/// "depends on everything", and OMSimulator then sees algebraic loops through every
/// connection). The declaration is sound: every input whose change before
/// `fmi2ExitInitializationMode` moves an initial value is declared for it, on every track
/// model; and it is not "everything": the wheelset positions depend on no input, the
/// bridge's modal velocities neither.
#[test]
fn initial_unknowns_declare_the_inputs_they_depend_on() {
    let st = crate::fmu::vehicle::continuous::structure();
    let unknowns: Vec<u32> = st.init_inputs.keys().copied().collect();
    for track in 1..=5 {
        let mut inputs: Vec<(u32, f64)> = (0..4)
            .flat_map(|j| [(VR_ETA + j, 1e-3), (VR_ETA_RATE + j, 1e-3)])
            .collect();
        if track == 5 {
            inputs.extend((0..4).map(|j| (VR_RAIL_Z + j, 1e-3)));
        }
        let base = initial_values(&vehicle_me(track), &unknowns, None);
        for &(input, value) in &inputs {
            let pert = initial_values(&vehicle_me(track), &unknowns, Some((input, value)));
            for (k, &u) in unknowns.iter().enumerate() {
                if moved(base[k], pert[k]) {
                    assert!(
                        st.init_inputs[&u].contains(&input),
                        "track {track}: initial value of vr {u} moves with input vr {input} \
                         ({} → {}) but does not declare it",
                        base[k],
                        pert[k]
                    );
                }
            }
        }
    }
    for j in 0..4 {
        assert!(st.init_inputs[&(VR_X_WHEELSET + j)].is_empty());
    }
    assert!(
        st.init_inputs[&VR_WHEEL_LOAD].contains(&VR_ETA),
        "the wheel loads at the static equilibrium depend on the rail (+51 N per mm of eta[1])"
    );

    let st = crate::fmu::bridge::continuous::structure();
    let unknowns: Vec<u32> = st.init_inputs.keys().copied().collect();
    let bridge_fmu = || {
        let f = TestFmu::me_with_guid("me-bridge", bridge::GUID);
        assert_eq!(
            f.set_real(
                &[bridge::variables::VR_FORCE, bridge::variables::VR_X_LOAD],
                &[1e5, 10.0]
            ),
            fmi2OK
        );
        f
    };
    let base = initial_values(&bridge_fmu(), &unknowns, None);
    for input in [bridge::variables::VR_FORCE, bridge::variables::VR_X_LOAD] {
        let value = if input == bridge::variables::VR_FORCE {
            2e5
        } else {
            12.0
        };
        let pert = initial_values(&bridge_fmu(), &unknowns, Some((input, value)));
        for (k, &u) in unknowns.iter().enumerate() {
            if moved(base[k], pert[k]) {
                assert!(
                    st.init_inputs[&u].contains(&input),
                    "bridge: initial value of vr {u} moves with input vr {input} but does not \
                     declare it"
                );
            }
        }
    }
    assert!(st.init_inputs[&bridge::variables::VR_QDOT].is_empty());
}

/// In Continuous-Time Mode a continuous state can be set by its variable (FMI 3.0.2 allows
/// `fmi3SetFloat64` there, as the clarification of fmi-standard issue 1952 says; the 2.0
/// edition does the same): that entry of the state vector changes, the others stay, the
/// derivatives follow; outside Continuous-Time Mode it is refused.
#[test]
fn a_state_can_be_set_by_its_variable_in_continuous_time_mode() {
    let f = vehicle_me(2);
    f.me_init();
    let n = N_STATES;
    let (_, before) = f.states(n);
    let k = 0; // the carbody bounce, in every variant
    let (_, d0) = f.derivatives(n);
    assert_eq!(
        f.set_real(&[VR_V_STATE + k as u32], &[0.25]),
        fmi2OK,
        "{}",
        f.last_log()
    );
    assert_eq!(
        f.set_real(&[VR_DISP + k as u32], &[1e-3]),
        fmi2OK,
        "{}",
        f.last_log()
    );
    let (_, after) = f.states(n);
    let nc = n / 2;
    for i in 0..n {
        let want = match i {
            i if i == k => 1e-3,
            i if i == nc + k => 0.25,
            _ => before[i],
        };
        assert_eq!(after[i], want, "state {i}");
    }
    assert_eq!(f.real(VR_V_STATE + k as u32), 0.25);
    let (_, d1) = f.derivatives(n);
    assert_ne!(d0, d1, "the derivatives follow the new state");
    assert_eq!(f.set_real(&[VR_V_STATE], &[f64::NAN]), fmi2Error);

    // Outside Continuous-Time Mode: refused.
    let g = vehicle_me(2);
    g.me_init();
    assert_eq!(g.enter_event_mode(), fmi2OK);
    assert_eq!(g.set_real(&[VR_V_STATE], &[0.1]), fmi2Error);
    assert!(
        g.last_log().contains("one by one in Continuous-Time Mode"),
        "{}",
        g.last_log()
    );

    // The bridge: q[1] and qdot[1].
    let b = TestFmu::me_with_guid("me-bridge", bridge::GUID);
    b.me_init();
    let nb = 2 * crate::bridge::MAX_MODES;
    assert_eq!(
        b.set_real(
            &[bridge::variables::VR_Q, bridge::variables::VR_QDOT],
            &[2e-3, -0.5]
        ),
        fmi2OK,
        "{}",
        b.last_log()
    );
    let (_, x) = b.states(nb);
    assert_eq!((x[0], x[crate::bridge::MAX_MODES]), (2e-3, -0.5));
    assert!(x
        .iter()
        .enumerate()
        .all(|(i, &v)| v == 0.0 || i == 0 || i == crate::bridge::MAX_MODES));
}

/// The error of every Co-Simulation output with the internal generator, at the recommended
/// 1 ms and at 0.1 ms, against Model Exchange integrated by RK4 at 10 µs over the same
/// realisation (the generator's exact η, η̇ at every evaluation): the largest difference over
/// 0.3 s as a fraction of the output's peak. Returns (name, error) of every output with a
/// peak above 10⁻¹², per step.
fn generator_cs_errors(track: i32, steps: &[f64]) -> Vec<Vec<(String, f64)>> {
    let outs = output_vrs();
    let source = VR_INT + IntParam::IrregularitySource as u32;
    let lines = VR_INT + IntParam::GeneratorLines as u32;
    let setup = |f: &TestFmu| {
        assert_eq!(f.set_int(source, 1), fmi2OK);
        assert_eq!(f.set_int(lines, 200), fmi2OK);
    };
    let t_end: f64 = 0.3;
    let h_me: f64 = 1e-5;
    let n_me = (t_end / h_me).round() as usize;
    // ME reference on a 0.1 ms grid.
    let me = vehicle_me(track);
    setup(&me);
    me.me_init();
    let (_, mut x) = me.states(NX);
    let every = 10;
    let mut reference = Vec::new();
    for k in 0..n_me {
        rk4(&me, k as f64 * h_me, &mut x, h_me, &|_, _| {});
        if (k + 1) % every == 0 {
            assert_eq!(me.set_time((k + 1) as f64 * h_me), fmi2OK);
            assert_eq!(me.set_states(&x), fmi2OK);
            reference.push(me.get_real(&outs).1);
        }
    }
    let name = |vr: u32| {
        variables()
            .iter()
            .find(|v| v.vr == vr)
            .unwrap()
            .name
            .clone()
    };
    steps
        .iter()
        .map(|&h| {
            let cs = TestFmu::with_guid("cs", GUID);
            assert_eq!(cs.set_int(TRACK_MODEL, track), fmi2OK);
            setup(&cs);
            cs.init();
            let n = (t_end / h).round() as usize;
            let stride = (h / (h_me * every as f64)).round() as usize;
            let mut err = vec![0.0f64; outs.len()];
            let mut peak = vec![0.0f64; outs.len()];
            for k in 0..n {
                assert_eq!(cs.step(k as f64 * h, h), fmi2OK);
                let (_, y) = cs.get_real(&outs);
                let r = &reference[(k + 1) * stride - 1];
                for i in 0..outs.len() {
                    err[i] = err[i].max((y[i] - r[i]).abs());
                    peak[i] = peak[i].max(r[i].abs());
                }
            }
            outs.iter()
                .enumerate()
                .filter(|&(i, _)| peak[i] > 1e-12)
                .map(|(i, &vr)| (name(vr), err[i] / peak[i]))
                .collect()
        })
        .collect()
}

/// Co-Simulation with the internal generator integrates the quadratic through η(t), η̇(t),
/// η̇(t + h) and gives the outputs at the step's end the exact η(t + h), η̇(t + h): every
/// output's error against Model Exchange is third order in h. Measured (fraction of the
/// output's peak; before, with the tangent's end value, 12 % and 47 % in `contact_force` at
/// 1 ms): rigid track at 1 ms worst 4.0e-4 (`vel.theta_b2`), `contact_force` 2.3e-4,
/// accelerations 1.1e-4; elastic track at 1 ms `contact_force` 2.1e-2 (the stiff Hertz
/// contact; the rail's and wheelsets' velocities 1.7e-2), `wheel_load` 3.4e-3, carbody
/// accelerations 8.7e-5; at 0.1 ms all 1000 times smaller.
#[test]
fn every_output_with_the_internal_generator_is_accurate_at_the_recommended_step() {
    for track in [1, 2] {
        let errs = generator_cs_errors(track, &[1e-3, 1e-4]);
        for (h, e) in [1e-3, 1e-4].iter().zip(&errs) {
            let worst = e.iter().fold(
                ("", 0.0f64),
                |m, (n, v)| if *v > m.1 { (n.as_str(), *v) } else { m },
            );
            println!("track {track}, h = {h}: worst {} {:.2e}", worst.0, worst.1);
        }
        for ((n, e1), (_, e2)) in errs[0].iter().zip(&errs[1]) {
            let bound = match (track, n.as_str()) {
                (1, _) => 1e-3,
                (_, n) if n.starts_with("acc") => 1e-3,
                _ => 3e-2,
            };
            assert!(
                *e1 < bound,
                "track {track}, 1 ms: {n} off by {e1:.2e} of its peak"
            );
            assert!(
                *e2 < bound / 300.0,
                "track {track}, 0.1 ms: {n} off by {e2:.2e} (third order: 1 ms gave {e1:.2e})"
            );
        }
    }
}
