//! Tests of the exported functions, called directly from Rust (no logger, or messages read
//! back from the instance's test-only log record).

use super::functions::*;
use super::test_fmu::TestFmu;
use super::types::fmi2Status::*;
use super::types::*;
use crate::fmu::base::Mode;
use crate::fmu::vehicle::instance::Instance;
use crate::fmu::vehicle::variables::*;
use crate::fmu::vehicle::GUID;
use crate::linear::frf::{Excitation, Frf};
use crate::model::{CarbodyPoint, Model, TrackModel};
use crate::params::{Params, PARAMS};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

// ---------------------------------------------------------------- allocation counter

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a const-initialised thread-local
// without destructor, so counting never allocates or recurses.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

pub(crate) fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// ---------------------------------------------------------------- a small driver

const ACC_CENTRE: u32 = VR_ACC;
const ETA: [u32; 4] = [VR_ETA, VR_ETA + 1, VR_ETA + 2, VR_ETA + 3];
const TRACK_MODEL: u32 = VR_INT + IntParam::TrackModel as u32;
const SOURCE: u32 = VR_INT + IntParam::IrregularitySource as u32;

fn param_vr(name: &str) -> u32 {
    VR_PARAMS + PARAMS.iter().position(|p| p.name == name).unwrap() as u32
}

fn coord_vr(name: &str) -> u32 {
    VR_DISP + COORDS.iter().position(|c| c.name() == name).unwrap() as u32
}

type Fmu = TestFmu;

impl TestFmu {
    /// A RailVehicle instance.
    fn new(name: &str) -> Fmu {
        TestFmu::with_guid(name, GUID)
    }

    /// The RailVehicle instance behind it.
    fn inst(&self) -> &Instance {
        match self.model() {
            crate::fmu::registry::Model::Vehicle(i) => i,
            _ => panic!("not a RailVehicle instance"),
        }
    }
}

/// The irregularity under each wheelset for a harmonic profile passed at speed v:
/// η_j(t) = A cos(ω(t + s_j/V)) and its derivative (the FRF's phase convention).
fn harmonic(t: f64, f: f64, a: f64, v: f64, s: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    let w = 2.0 * std::f64::consts::PI * f;
    let mut u = [0.0; 4];
    let mut du = [0.0; 4];
    for j in 0..4 {
        let ph = w * (t + s[j] / v);
        u[j] = a * ph.cos();
        du[j] = -a * w * ph.sin();
    }
    (u, du)
}

/// Least-squares amplitude of a sinusoid of known frequency (plus offset) in samples.
fn amplitude(ts: &[f64], ys: &[f64], f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f;
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for (&t, &y) in ts.iter().zip(ys) {
        let b = nalgebra::Vector3::new((w * t).cos(), (w * t).sin(), 1.0);
        m += b * b.transpose();
        r += b * y;
    }
    let c = m.lu().solve(&r).unwrap();
    c[0].hypot(c[1])
}

// ---------------------------------------------------------------- tests

#[test]
fn version_and_platform() {
    // SAFETY: static C strings.
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
    }
}

#[test]
fn instantiate_refuses_bad_arguments() {
    let name = c"x";
    let guid = CString::new(GUID).unwrap();
    let cb = fmi2CallbackFunctions::NONE;
    let cs = fmi2Type::fmi2CoSimulation;
    // SAFETY: valid or NULL strings; callbacks valid or NULL.
    unsafe {
        assert!(
            fmi2Instantiate(name.as_ptr(), cs, c"{wrong}".as_ptr(), null(), &cb, 0, 0).is_null()
        );
        assert!(fmi2Instantiate(name.as_ptr(), cs, null(), null(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(null(), cs, guid.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(c"".as_ptr(), cs, guid.as_ptr(), null(), &cb, 0, 0).is_null());
        let me = fmi2Type::fmi2ModelExchange;
        let c = fmi2Instantiate(name.as_ptr(), me, guid.as_ptr(), null(), &cb, 0, 0);
        assert!(!c.is_null(), "Model Exchange is provided");
        fmi2FreeInstance(c);
        assert!(
            fmi2Instantiate(name.as_ptr(), fmi2Type(7), guid.as_ptr(), null(), &cb, 0, 0).is_null()
        );
        // Any resource location, and no callbacks at all, are fine.
        for loc in [
            c"".as_ptr(),
            c"file:///tmp/x%20y/resources".as_ptr(),
            c"file:/tmp".as_ptr(),
            null(),
        ] {
            let c = fmi2Instantiate(name.as_ptr(), cs, guid.as_ptr(), loc, null(), 1, 1);
            assert!(!c.is_null());
            fmi2FreeInstance(c);
        }
        fmi2FreeInstance(null_mut());
        // Calls on NULL are refused without crashing.
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1e-3, 0), fmi2Error);
    }
}

#[test]
fn illegal_call_sequences_are_refused_and_reset_recovers() {
    let f = Fmu::new("seq");
    assert_eq!(f.step(0.0, 1e-3), fmi2Error);
    assert!(f
        .last_log()
        .contains("Illegal call sequence: fmi2DoStep in state Instantiated"));
    assert_eq!(f.state(), Mode::Error);
    assert_eq!(f.enter(), fmi2Error);
    assert!(f
        .last_log()
        .contains("fmi2EnterInitializationMode in state Error"));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.state(), Mode::Instantiated);

    assert_eq!(f.exit(), fmi2Error);
    assert!(f
        .last_log()
        .contains("Illegal call sequence: fmi2ExitInitializationMode in state Instantiated"));
    f.reset();
    assert_eq!(
        f.get_real(&[ACC_CENTRE]).0,
        fmi2Error,
        "no GetReal before initialisation mode"
    );
    f.reset();
    // Inputs may be set in Instantiated (FMUChecker does).
    assert_eq!(f.set_real(&[ETA[0]], &[0.0]), fmi2OK);
    f.init();
    assert_eq!(f.setup(0.0), fmi2Error);
    assert!(f
        .last_log()
        .contains("fmi2SetupExperiment in state StepComplete"));
    f.reset();
    f.init();
    // SAFETY: valid component.
    unsafe {
        f.reset();
        f.init();
        let (vr, order, mut v) = (ACC_CENTRE, 3, 0.0);
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.0, &vr, 1, &order, &mut v),
            fmi2Error
        );
        assert!(f.last_log().contains("maxOutputDerivativeOrder declares 1"));
        f.reset();
        f.init();
        assert_eq!(fmi2Terminate(f.0), fmi2OK);
        assert_eq!(f.step(0.0, 1e-3), fmi2Error);
        assert!(f.last_log().contains("fmi2DoStep in state Terminated"));
    }
}

#[test]
fn non_finite_inputs_and_bad_steps_are_refused() {
    let f = Fmu::new("nan");
    f.init();
    assert_eq!(f.set_real(&[ETA[0], ETA[1]], &[0.0, f64::NAN]), fmi2Error);
    assert!(
        f.last_log().contains("eta[2]") && f.last_log().contains("NaN"),
        "{}",
        f.last_log()
    );
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[ETA[3]], &[f64::INFINITY]), fmi2Error);
    assert!(f.last_log().contains("eta[4] = inf"));
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        f.reset();
        f.init();
        assert_eq!(f.step(0.0, h), fmi2Error, "h = {h}");
        assert!(
            f.last_log().contains("communicationStepSize"),
            "{}",
            f.last_log()
        );
    }
    f.reset();
    f.init();
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    assert_eq!(
        f.step(0.0011, 1e-3),
        fmi2Error,
        "must continue from t = 0.001"
    );
    assert!(f.last_log().contains("currentCommunicationPoint = 0.0011"));
    f.reset();
    f.init();
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    assert_eq!(f.step(0.001 + 1e-13, 1e-3), fmi2OK, "rounding is tolerated");
}

/// Regression (fuzzing, fuzz/fuzz_targets/fmi_abi.rs: "a step that returns fmi2OK must leave
/// finite outputs"): a finite but enormous step size (h = 1e300 s, whose matrix exponential
/// overflows) or inputs near the largest double used to return fmi2OK with NaN or ∞ in the
/// state and every output. Now the step is refused, with a reason, and the state before it is
/// kept: restoring a saved state is not even needed to read it.
#[test]
fn overflowing_steps_are_refused_not_turned_into_nan() {
    let outputs = fast_outputs();
    for track in 1..=5 {
        for (h, u) in [
            // h = 1e37…1e49 made nalgebra's matrix exponential loop without end (a fuzzing
            // finding, fuzz/seeds/fmi_abi/vehicle-step-1e40-hang): now refused up front.
            (1e38, 1e-3),
            (1e40, 1e-3),
            (1e45, 0.0),
            (1e100, 1e-3),
            (1e300, 1e-3),
            (f64::MAX, 0.0),
            (1e-3, 1.7e308),
        ] {
            let f = Fmu::new("overflow");
            assert_eq!(f.set_int(TRACK_MODEL, track), fmi2OK);
            f.init();
            assert_eq!(f.set_real(&ETA, &[1e-3; 4]), fmi2OK);
            // A 1 mm jump of eta makes the rail mass of the elastic track rebound so far that
            // the contact is tensile at the end of the step (contact_lost, logged).
            assert_eq!(f.step(0.0, 1e-3), fmi2OK);
            let mut good: fmi2FMUstate = null_mut();
            assert_eq!(f.get_state(&mut good), fmi2OK);
            let (_, before) = f.get_real(&outputs);
            assert_eq!(f.set_real(&ETA, &[u; 4]), fmi2OK);
            assert_eq!(
                f.step(1e-3, h),
                fmi2Error,
                "track {track}, h = {h:e}, u = {u:e}"
            );
            assert!(
                (f.last_log().contains("overflows") || f.last_log().contains("too large"))
                    && f.last_log().contains("communicationStepSize"),
                "{}",
                f.last_log()
            );
            let (s, after) = f.get_real(&outputs);
            assert_eq!(s, fmi2OK);
            assert!(after.iter().all(|v| v.is_finite()));
            assert_eq!(
                before.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                after.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "the outputs before the refused step are kept"
            );
            // Recovery as after any error: restore, then go on with a sane step.
            assert_eq!(f.set_state(good), fmi2OK);
            assert!(matches!(f.step(1e-3, 1e-3), fmi2OK | fmi2Warning));
            assert!(f.get_real(&outputs).1.iter().all(|v| v.is_finite()));
            f.free_state(&mut good);
        }
    }
}

#[test]
fn invalid_parameters_fail_initialisation_with_their_name() {
    let f = Fmu::new("params");
    assert_eq!(f.set_real(&[param_vr("m_c")], &[-1.0]), fmi2OK);
    assert_eq!(f.setup(0.0), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.exit(), fmi2Error);
    assert!(
        f.last_log().contains("fmi2ExitInitializationMode") && f.last_log().contains("m_c"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.state(), Mode::Error);
    for (vr, v, name) in [
        (TRACK_MODEL, 9, "track_model"),
        (SOURCE, 5, "irregularity_source"),
        (VR_INT + IntParam::Equipment as u32, 3, "equipment"),
        (VR_INT + IntParam::BendingModes as u32, 0, "bending_modes"),
    ] {
        f.reset();
        assert_eq!(f.set_int(vr, v), fmi2OK);
        f.setup(0.0);
        f.enter();
        assert_eq!(f.exit(), fmi2Error);
        assert!(f.last_log().contains(name), "{}", f.last_log());
    }
    f.reset();
    assert_eq!(f.set_real(&[VR_SPEED], &[0.0]), fmi2OK);
    f.setup(0.0);
    f.enter();
    assert_eq!(f.exit(), fmi2Error);
    assert!(f.last_log().contains("speed"));
    // Fixed parameters cannot change after initialisation.
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[param_vr("k_zc")], &[1e6]), fmi2Error);
    assert!(f.last_log().contains("k_zc is a fixed parameter"));
    f.reset();
    f.init();
    assert_eq!(f.set_int(TRACK_MODEL, 2), fmi2Error);
    assert!(f.last_log().contains("track_model is a fixed parameter"));
    f.reset();
    f.init();
    assert_eq!(f.set_real(&[ACC_CENTRE], &[1.0]), fmi2Error);
    assert!(f.last_log().contains("acc_centre is an output"));
}

#[test]
fn parameters_read_back_and_strings() {
    let f = Fmu::new("read");
    f.setup(0.0);
    f.enter();
    let p = Params::default();
    for (i, info) in PARAMS.iter().enumerate() {
        assert_eq!(f.real(VR_PARAMS + i as u32), info.get(&p), "{}", info.name);
    }
    assert_eq!(f.real(VR_SPEED), 200.0 / 3.6);
    let vr = VR_SPECTRUM;
    let value = c"fra-3".as_ptr();
    let mut out: fmi2String = null();
    // SAFETY: one-element arrays.
    unsafe {
        assert_eq!(fmi2SetString(f.0, &vr, 1, &value), fmi2OK);
        assert_eq!(fmi2GetString(f.0, &vr, 1, &mut out), fmi2OK);
        assert_eq!(CStr::from_ptr(out).to_str().unwrap(), "fra-3");
        let (bvr, b) = (0u32, 1);
        assert_eq!(fmi2SetBoolean(f.0, &bvr, 0, &b), fmi2OK);
        assert_eq!(fmi2SetBoolean(f.0, &bvr, 1, &b), fmi2Error);
    }
}

/// Static equilibrium at initialisation: a uniform lift of the track lifts the whole vehicle
/// rigidly; a lift under wheelset 1 compresses its contact; absent coordinates read 0.
#[test]
fn initial_state_is_static_equilibrium() {
    for track in [1, 2, 3, 4] {
        let f = Fmu::new("eq");
        f.set_int(TRACK_MODEL, track);
        f.set_real(&ETA, &[1e-3; 4]);
        f.init();
        for name in ["z_c", "z_b1", "z_b2"] {
            let z = f.real(coord_vr(name));
            assert!((z - 1e-3).abs() < 1e-9, "track {track}: {name} = {z}");
        }
        assert!(f.real(ACC_CENTRE).abs() < 1e-9);
        assert!(f.real(VR_CONTACT).abs() < 1e-3, "no dynamic force at rest");
        assert_eq!(f.real(coord_vr("z_e")), 0.0);
        if track == 1 {
            assert_eq!(f.real(coord_vr("z_w1")), 0.0, "absent coordinate reads 0");
        }
        let f = Fmu::new("eq1");
        f.set_int(TRACK_MODEL, track);
        f.set_real(&[ETA[0]], &[1e-3]);
        f.init();
        assert!(
            f.real(VR_CONTACT) > 0.0,
            "track {track}: compression is positive"
        );
    }
}

#[test]
fn directional_derivatives_follow_the_declared_dependencies() {
    let f = Fmu::new("dd");
    f.set_int(TRACK_MODEL, 2);
    f.setup(0.0);
    f.enter();
    let unknowns = [coord_vr("z_c"), VR_CONTACT, coord_vr("z_w1")];
    let knowns = [ETA[0]];
    let mut dv = [0.0; 3];
    // SAFETY: arrays of the given lengths.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.0,
            unknowns.as_ptr(),
            3,
            knowns.as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    assert_eq!(s, fmi2OK, "{}", f.last_log());
    // Finite difference of the initial outputs.
    let (_, y0) = f.get_real(&unknowns);
    f.set_real(&[ETA[0]], &[1e-4]);
    let (_, y1) = f.get_real(&unknowns);
    for k in 0..3 {
        let fd = (y1[k] - y0[k]) / 1e-4;
        assert!(
            (fd - dv[k]).abs() <= 1e-6 * fd.abs().max(1e-9),
            "{k}: {fd} vs {}",
            dv[k]
        );
    }
    assert!(dv[1] > 0.0);
    // On the rigid track the primary dampers rest on the rail: the initial wheel loads move
    // with eta_rate by D_u̇ (c_p·η̇), and the partial says so.
    let r = Fmu::new("dd-rate");
    r.set_int(TRACK_MODEL, 1);
    r.setup(0.0);
    r.enter();
    let rate = [VR_ETA_RATE];
    let mut dr = [0.0];
    // SAFETY: arrays of the given lengths.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            r.0,
            [VR_CONTACT].as_ptr(),
            1,
            rate.as_ptr(),
            1,
            [1.0].as_ptr(),
            dr.as_mut_ptr(),
        )
    };
    assert_eq!(s, fmi2OK, "{}", r.last_log());
    let (_, q0) = r.get_real(&[VR_CONTACT]);
    r.set_real(&rate, &[1e-2]);
    let (_, q1) = r.get_real(&[VR_CONTACT]);
    let fd = (q1[0] - q0[0]) / 1e-2;
    assert!(
        fd != 0.0 && (fd - dr[0]).abs() <= 1e-9 * fd.abs(),
        "{fd} vs {}",
        dr[0]
    );
    assert_eq!(f.exit(), fmi2OK);
    // After initialisation, at the communication point, the outputs feed through an input set
    // now (as `<Outputs>` declares): the contact force by ∂/∂η, the states not at all.
    // SAFETY: as above.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.0,
            unknowns.as_ptr(),
            3,
            knowns.as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    assert_eq!(s, fmi2OK);
    assert_eq!((dv[0], dv[2]), (0.0, 0.0));
    assert!(dv[1] > 0.0);
    let (_, y0) = f.get_real(&unknowns);
    f.set_real(&[ETA[0]], &[2e-4]);
    let (_, y1) = f.get_real(&unknowns);
    for k in 0..3 {
        let moved = y1[k] - y0[k];
        assert!(
            (moved - 1e-4 * dv[k]).abs() <= 1e-9 * (1e-4 * dv[1]),
            "{k}: {moved} vs {}",
            1e-4 * dv[k]
        );
    }
    let bad = [param_vr("m_c")];
    // SAFETY: as above.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.0,
            unknowns.as_ptr(),
            1,
            bad.as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    assert_eq!(s, fmi2Error);
    assert!(
        f.last_log()
            .contains("neither a continuous state nor an input"),
        "{}",
        f.last_log()
    );
}

#[test]
fn status_queries() {
    let f = Fmu::new("status");
    f.init();
    f.step(0.0, 0.25);
    let mut t = 0.0;
    let mut b = 1;
    let mut st = fmi2OK;
    // SAFETY: valid out-pointers.
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(f.0, fmi2StatusKind::fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert_eq!(t, 0.25);
        assert_eq!(
            fmi2GetBooleanStatus(f.0, fmi2StatusKind::fmi2Terminated, &mut b),
            fmi2OK
        );
        assert_eq!(b, fmi2False);
        assert_eq!(
            fmi2GetStatus(f.0, fmi2StatusKind::fmi2DoStepStatus, &mut st),
            fmi2Discard
        );
        let mut s: fmi2String = null();
        assert_eq!(
            fmi2GetStringStatus(f.0, fmi2StatusKind::fmi2PendingStatus, &mut s),
            fmi2Discard
        );
    }
    assert_eq!(
        f.state(),
        Mode::StepMode,
        "Discard does not end the instance"
    );
}

#[test]
fn debug_logging_switches() {
    let f = Fmu::new("log");
    let cats = [c"logCalls".as_ptr()];
    // SAFETY: one valid category string.
    unsafe {
        assert_eq!(fmi2SetDebugLogging(f.0, 1, 1, cats.as_ptr()), fmi2OK);
    }
    f.init();
    f.step(0.0, 1e-3);
    assert!(f.logged("fmi2DoStep(currentCommunicationPoint = 0"));
    let bad = [c"logNoSuchThing".as_ptr()];
    // SAFETY: one valid category string.
    unsafe {
        assert_eq!(fmi2SetDebugLogging(f.0, 1, 1, bad.as_ptr()), fmi2Warning);
        assert!(f.logged("logNoSuchThing"));
        assert_eq!(fmi2SetDebugLogging(f.0, 0, 0, null()), fmi2OK);
    }
    let n = f.inst().core.log_records().len();
    f.step(1e-3, 1e-3);
    assert_eq!(f.inst().core.log_records().len(), n, "trace off again");
}

fn run(f: &Fmu, t0: f64, n: usize, h: f64, out: &mut Vec<f64>) {
    let s = Params::default().wheelset_positions();
    for k in 0..n {
        let t = t0 + k as f64 * h;
        let (u, du) = harmonic(t, 5.0, 1e-3, 50.0, &s);
        assert_eq!(f.set_real(&ETA, &u), fmi2OK);
        assert_eq!(f.set_ders(&ETA, &du), fmi2OK);
        // 1 mm at 5 Hz under each wheelset, with the phases of the wheelbase, lifts wheels of
        // the linear elastic-track models now and then (reported as fmi2Warning).
        assert!(matches!(f.step(t, h), fmi2OK | fmi2Warning));
        let (_, y) = f.get_real(&[ACC_CENTRE, VR_ACC + 1, VR_CONTACT, coord_vr("theta_b1")]);
        out.extend(y);
    }
}

#[test]
fn fmu_state_get_set_is_bit_identical() {
    let f = Fmu::new("state");
    f.set_int(TRACK_MODEL, 2);
    f.init();
    let h = 1e-3;
    let mut ignore = Vec::new();
    run(&f, 0.0, 100, h, &mut ignore);
    let mut state: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut state), fmi2OK);
    assert!(!state.is_null());
    let mut first = Vec::new();
    run(&f, 0.1, 200, h, &mut first);
    assert_eq!(f.set_state(state), fmi2OK);
    let mut again = Vec::new();
    run(&f, 0.1, 200, h, &mut again);
    assert_eq!(
        first.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        again.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    // Reusing *FMUstate overwrites it in place.
    let before = state;
    assert_eq!(f.get_state(&mut state), fmi2OK);
    assert_eq!(state, before);
    assert_eq!(f.free_state(&mut state), fmi2OK);
    assert!(state.is_null());
    assert_eq!(f.free_state(&mut state), fmi2OK, "freeing NULL is fine");
    // SAFETY: NULL pointer-to-state is accepted.
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, null_mut()) }, fmi2OK);
    assert_eq!(f.set_state(null_mut()), fmi2Error);
}

#[test]
fn error_state_is_left_by_restoring_a_state() {
    let f = Fmu::new("recover");
    f.init();
    let mut state: fmi2FMUstate = null_mut();
    f.get_state(&mut state);
    assert_eq!(f.step(0.0, -1.0), fmi2Error);
    assert_eq!(f.state(), Mode::Error);
    assert_eq!(f.set_state(state), fmi2OK);
    assert_eq!(f.state(), Mode::StepMode);
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    f.free_state(&mut state);
}

#[test]
fn serialized_state_round_trip_and_refusals() {
    let f = Fmu::new("ser");
    f.set_int(TRACK_MODEL, 3);
    f.init();
    let mut ignore = Vec::new();
    run(&f, 0.0, 50, 1e-3, &mut ignore);
    let mut state: fmi2FMUstate = null_mut();
    f.get_state(&mut state);
    let blob = f.serialize(state);
    let mut expected = Vec::new();
    run(&f, 0.05, 100, 1e-3, &mut expected);

    // Into a fresh instance with the same parameters (still in Instantiated).
    let g = Fmu::new("ser2");
    g.set_int(TRACK_MODEL, 3);
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(
        g.deserialize(&blob, &mut restored),
        fmi2OK,
        "{}",
        g.last_log()
    );
    assert_eq!(g.set_state(restored), fmi2OK, "{}", g.last_log());
    assert_eq!(g.state(), Mode::StepMode);
    let mut got = Vec::new();
    run(&g, 0.05, 100, 1e-3, &mut got);
    assert_eq!(expected, got);
    // Deserializing over an existing state reuses it.
    let keep = restored;
    assert_eq!(g.deserialize(&blob, &mut restored), fmi2OK);
    assert_eq!(keep, restored);
    g.free_state(&mut restored);

    let h = Fmu::new("ser3");

    // Truncated, corrupted and foreign blobs.
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (blob[..blob.len() - 1].to_vec(), "truncated"),
        (blob[..20].to_vec(), "truncated"),
        (
            {
                let mut b = blob.clone();
                b[200] ^= 1;
                b
            },
            "corrupted",
        ),
        (
            {
                let mut b = blob.clone();
                b[0] = b'X';
                b
            },
            "magic",
        ),
        (
            {
                let mut b = blob.clone();
                b[8] = 9;
                b
            },
            "version",
        ),
        (vec![0u8; 100], "magic"),
        (Vec::new(), "truncated"),
    ];
    for (bytes, why) in cases {
        h.reset();
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(h.deserialize(&bytes, &mut s), fmi2Error, "{why}");
        assert!(s.is_null());
        assert!(h.last_log().contains(why), "{why}: {}", h.last_log());
    }
    f.free_state(&mut state);
}

/// fmi2CancelStep: there is no asynchronous step, so nothing to cancel; fmi2Discard with a
/// warning, and the instance goes on from where it was (in any state).
#[test]
fn cancel_step_is_discarded_and_leaves_the_instance_usable() {
    let f = Fmu::new("cancel");
    // SAFETY: valid component.
    assert_eq!(unsafe { fmi2CancelStep(f.0) }, fmi2Discard);
    assert_eq!(f.state(), Mode::Instantiated);
    f.init();
    let mut a = Vec::new();
    run(&f, 0.0, 10, 1e-3, &mut a);
    // SAFETY: valid component.
    assert_eq!(unsafe { fmi2CancelStep(f.0) }, fmi2Discard);
    assert!(f.last_log().contains("fmi2CancelStep"), "{}", f.last_log());
    assert!(f.last_log().contains("nothing was cancelled"));
    assert_eq!(f.state(), Mode::StepMode);
    run(&f, 0.01, 10, 1e-3, &mut a);
    // The same 20 steps without the cancel: identical.
    let g = Fmu::new("nocancel");
    g.init();
    let mut b = Vec::new();
    run(&g, 0.0, 20, 1e-3, &mut b);
    assert_eq!(bits(&a), bits(&b));
}

/// fmi2GetFMUstate works in Error (FMI 2.0: "usable for debugging"): the state holds what the
/// instance had when the call failed, serializes, and restores into Error, where the outputs
/// read back as they were; restoring a good state leaves Error.
#[test]
fn a_state_taken_in_error_restores_into_error() {
    let f = Fmu::new("err");
    f.set_int(TRACK_MODEL, 2);
    f.init();
    let mut ignore = Vec::new();
    run(&f, 0.0, 20, 1e-3, &mut ignore);
    let mut good: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut good), fmi2OK);
    let outs = all_real_outputs();
    let (_, before) = f.get_real(&outs);
    assert_eq!(f.step(0.02, -1.0), fmi2Error);
    assert_eq!(f.state(), Mode::Error);
    let mut bad: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut bad), fmi2OK, "{}", f.last_log());
    let blob = f.serialize(bad);

    let g = Fmu::new("err2");
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(
        g.deserialize(&blob, &mut restored),
        fmi2OK,
        "{}",
        g.last_log()
    );
    assert_eq!(g.set_state(restored), fmi2OK, "{}", g.last_log());
    assert_eq!(g.state(), Mode::Error);
    let (s, after) = g.get_real(&outs);
    assert_eq!(s, fmi2OK);
    assert_eq!(bits(&before), bits(&after));
    assert!(before.iter().any(|&y| y != 0.0));
    assert_eq!(g.step(0.02, 1e-3), fmi2Error, "no steps in Error");
    // Back to a good state: g continues exactly like f does from it.
    assert_eq!(g.set_state(good), fmi2OK);
    assert_eq!(f.set_state(good), fmi2OK);
    assert_eq!(g.state(), Mode::StepMode);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    run(&f, 0.02, 20, 1e-3, &mut a);
    run(&g, 0.02, 20, 1e-3, &mut b);
    assert_eq!(bits(&a), bits(&b));
    f.free_state(&mut good);
    f.free_state(&mut bad);
    g.free_state(&mut restored);
}

/// A serialized state carries its parameters: a fresh instance with the defaults (and an
/// initialised one with other parameters and another model size) adopts them, rebuilds the
/// model and continues bit for bit like the instance the state came from.
#[test]
fn a_restored_state_adopts_its_parameters_and_continues_bit_identically() {
    let f = Fmu::new("adopt");
    f.set_int(TRACK_MODEL, 4);
    f.set_real(&[param_vr("m_c")], &[41_000.0]);
    f.set_real(&[param_vr("k_zb")], &[1.7e6]);
    f.set_real(&[VR_SPEED], &[45.0]);
    f.init();
    let mut ignore = Vec::new();
    run(&f, 0.0, 50, 1e-3, &mut ignore);
    let mut state: fmi2FMUstate = null_mut();
    f.get_state(&mut state);
    let blob = f.serialize(state);
    let mut expected = Vec::new();
    run(&f, 0.05, 100, 1e-3, &mut expected);
    let outs = all_real_outputs();
    let (_, expected_all) = f.get_real(&outs);

    let g = Fmu::new("fresh");
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(g.deserialize(&blob, &mut restored), fmi2OK);
    assert_eq!(g.set_state(restored), fmi2OK, "{}", g.last_log());
    assert_eq!(g.state(), Mode::StepMode);
    assert_eq!(g.real(param_vr("m_c")), 41_000.0);
    assert_eq!(g.real(VR_SPEED), 45.0);
    let mut track = 0;
    // SAFETY: one-element arrays.
    assert_eq!(
        unsafe { fmi2GetInteger(g.0, &TRACK_MODEL, 1, &mut track) },
        fmi2OK
    );
    assert_eq!(track, 4);
    let mut got = Vec::new();
    run(&g, 0.05, 100, 1e-3, &mut got);
    assert_eq!(bits(&expected), bits(&got));
    assert_eq!(bits(&expected_all), bits(&g.get_real(&outs).1));

    // An initialised instance of another model (rigid track, other mass) adopts it too, from
    // the pointer of fmi2GetFMUstate as from the blob.
    let h = Fmu::new("other");
    h.set_real(&[param_vr("m_c")], &[30_000.0]);
    h.init();
    run(&h, 0.0, 5, 1e-3, &mut ignore);
    assert_eq!(h.set_state(state), fmi2OK, "{}", h.last_log());
    let mut again = Vec::new();
    run(&h, 0.05, 100, 1e-3, &mut again);
    assert_eq!(bits(&expected), bits(&again));
    f.free_state(&mut state);
    g.free_state(&mut restored);
}

/// fmi2GetRealOutputDerivatives against central differences of the outputs, on every kind of
/// track and input: the rigid track (whose state has M⁻¹C_u·u removed, and whose contact
/// forces and velocities depend directly on u and u̇) with linear and with held inputs, the
/// elastic and extended-elastic tracks, the external track driven through rail_z, and the
/// internal generator. Every Real output (accelerations, contact forces, wheel loads,
/// positions, displacements, velocities) is compared.
#[test]
fn output_derivatives_match_central_differences_of_the_outputs() {
    let s = Params::default().wheelset_positions();
    let outs = all_real_outputs();
    let linear = move |f: &Fmu, t: f64| {
        let (u, du) = harmonic(t, 8.0, 2e-4, 50.0, &s);
        assert_eq!(f.set_real(&ETA, &u), fmi2OK);
        assert_eq!(f.set_ders(&ETA, &du), fmi2OK);
    };
    let held = move |f: &Fmu, t: f64| {
        let (u, _) = harmonic(t, 8.0, 2e-4, 50.0, &s);
        assert_eq!(f.set_real(&ETA, &u), fmi2OK);
    };
    let rail = move |f: &Fmu, t: f64| {
        let (u, du) = harmonic(t, 8.0, 2e-4, 50.0, &s);
        let (r, dr) = harmonic(t, 3.0, 1e-3, 50.0, &s);
        let rz = [VR_RAIL_Z, VR_RAIL_Z + 1, VR_RAIL_Z + 2, VR_RAIL_Z + 3];
        assert_eq!(f.set_real(&ETA, &u), fmi2OK);
        assert_eq!(f.set_ders(&ETA, &du), fmi2OK);
        assert_eq!(f.set_real(&rz, &r), fmi2OK);
        assert_eq!(f.set_ders(&rz, &dr), fmi2OK);
    };
    let none = |_: &Fmu, _: f64| {};
    type Drive<'a> = &'a dyn Fn(&Fmu, f64);
    // δ of the differences per case: small enough for the fastest modes of the elastic
    // tracks (truncation), large enough for the rounding noise of the rigid track's
    // accelerations (the differences' two error sources, measured in both directions).
    let cases: [(&str, i32, i32, Drive, f64); 6] = [
        ("rigid, linear inputs", 1, 0, &linear, 1e-4),
        ("rigid, held inputs", 1, 0, &held, 1e-4),
        ("elastic", 2, 0, &linear, 5e-6),
        ("extended-elastic", 4, 0, &linear, 5e-6),
        ("external track, rail_z", 5, 0, &rail, 1e-5),
        ("rigid, internal generator", 1, 1, &none, 1e-4),
    ];
    let h = 1e-3;
    for (name, track, source, drive, delta) in cases {
        let f = Fmu::new(name);
        f.set_int(TRACK_MODEL, track);
        f.set_int(SOURCE, source);
        f.set_int(VR_INT + IntParam::Equipment as u32, 2);
        drive(&f, 0.0);
        f.init();
        for k in 0..40 {
            let t = k as f64 * h;
            drive(&f, t);
            assert!(matches!(f.step(t, h), fmi2OK | fmi2Warning));
        }
        // The generator's input is fitted to each step's ends: substeps follow its signal.
        let substep = (source == 1).then_some(1e-5);
        let errs = f.derivative_errors(0.04, h, delta, drive, &outs, substep);
        eprintln!(
            "{name}: FD vs exact, order 1 {:.1e} ({} outputs), order 2 {:.1e} ({} outputs)",
            errs[0].0, errs[0].1, errs[1].0, errs[1].1
        );
        assert!(
            errs[0].1 >= 20 && errs[1].1 >= 15,
            "{name}: too few outputs compared: {errs:?}"
        );
        assert!(
            errs[0].0 < 1e-5,
            "{name}: first derivatives {:e}",
            errs[0].0
        );
        assert!(
            errs[1].0 < 1e-4,
            "{name}: second derivatives {:e}",
            errs[1].0
        );
    }
}

/// Output derivatives: x_wheelset has the speed; refusals name what is wrong.
#[test]
fn output_derivative_calls_and_refusals() {
    let f = Fmu::new("ders");
    f.setup_enter();
    assert_eq!(
        f.output_ders(&[ACC_CENTRE], 1).0,
        fmi2Error,
        "not in initialisation"
    );
    f.reset();
    f.set_real(&[VR_SPEED], &[40.0]);
    f.init();
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    let (st, v) = f.output_ders(&[VR_X_WHEELSET, VR_X_WHEELSET + 3], 1);
    assert_eq!(st, fmi2OK);
    assert_eq!(v, vec![40.0, 40.0]);
    assert_eq!(f.output_ders(&[VR_X_WHEELSET], 2).1, vec![0.0]);
    // At rest with no input, every derivative is 0.
    let (st, v) = f.output_ders(&all_real_outputs(), 2);
    assert_eq!(st, fmi2OK);
    assert!(v.iter().all(|&d| d == 0.0), "{v:?}");
    for (vr, order, why) in [
        (ACC_CENTRE, 3, "maxOutputDerivativeOrder declares 1"),
        (ACC_CENTRE, 0, "order 0"),
        (ETA[0], 1, "is not a Real output"),
        (param_vr("m_c"), 1, "is not a Real output"),
    ] {
        f.reset();
        f.init();
        assert_eq!(f.output_ders(&[vr], order).0, fmi2Error, "{why}");
        assert!(f.last_log().contains(why), "{why}: {}", f.last_log());
    }
}

#[test]
fn a_state_taken_before_initialisation_carries_its_parameters() {
    let f = Fmu::new("pre");
    f.set_int(TRACK_MODEL, 4);
    f.set_real(&[param_vr("m_c")], &[40_000.0]);
    let mut state: fmi2FMUstate = null_mut();
    f.get_state(&mut state);
    f.reset();
    assert_eq!(f.set_state(state), fmi2OK);
    f.setup(0.0);
    f.enter();
    assert_eq!(f.real(param_vr("m_c")), 40_000.0);
    f.exit();
    assert_eq!(f.real(coord_vr("z_r1")), 0.0);
    f.free_state(&mut state);
}

#[test]
fn step_get_set_real_do_not_allocate() {
    let f = Fmu::new("alloc");
    f.set_int(TRACK_MODEL, 4);
    f.init();
    let vrs = fast_outputs();
    let mut y = vec![0.0; vrs.len()];
    // Small enough that no wheel lifts off (the onset message's test-only log record would
    // allocate; the message itself goes through the preallocated buffer).
    let u = [1e-6, 2e-6, 3e-6, 4e-6];
    let du = [1e-4, 2e-4, 3e-4, 4e-4];
    let order = [1; 4];
    f.step(0.0, 1e-3); // first use of this step size computes its discretisation
    let before = allocations();
    for k in 1..200 {
        // SAFETY: arrays of matching lengths.
        unsafe {
            assert_eq!(fmi2SetReal(f.0, ETA.as_ptr(), 4, u.as_ptr()), fmi2OK);
            assert_eq!(
                fmi2SetRealInputDerivatives(f.0, ETA.as_ptr(), 4, order.as_ptr(), du.as_ptr()),
                fmi2OK
            );
            assert_eq!(fmi2DoStep(f.0, k as f64 * 1e-3, 1e-3, 0), fmi2OK);
            assert_eq!(
                fmi2GetReal(f.0, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()),
                fmi2OK
            );
        }
    }
    assert_eq!(allocations() - before, 0, "allocations in the step loop");
    // An error path (non-finite input) logs into the preallocated buffer only; the test-only
    // log record stores a copy of the message (one String, at most two allocations with the
    // record vector's growth).
    let before = allocations();
    let nan = [f64::NAN];
    // SAFETY: one-element arrays.
    unsafe { assert_eq!(fmi2SetReal(f.0, ETA.as_ptr(), 1, nan.as_ptr()), fmi2Error) };
    assert!(
        allocations() - before <= 2,
        "{} allocations",
        allocations() - before
    );
    assert_eq!(f.inst().cache_misses(), 1);
}

#[test]
fn many_instances_in_parallel_threads() {
    let reference = |track: i32| -> Vec<f64> {
        let f = Fmu::new("ref");
        f.set_int(TRACK_MODEL, track);
        f.init();
        let mut out = Vec::new();
        run(&f, 0.0, 300, 1e-3, &mut out);
        out
    };
    let expected: Vec<Vec<f64>> = (1..=4).map(reference).collect();
    let handles: Vec<_> = (0..8)
        .map(|i| std::thread::spawn(move || (i, reference(1 + i % 4))))
        .collect();
    for h in handles {
        let (i, got) = h.join().unwrap();
        assert_eq!(got, expected[(i % 4) as usize], "thread {i}");
    }
}

#[test]
fn internal_generator_drives_the_vehicle() {
    let f = Fmu::new("gen");
    assert_eq!(f.set_int(SOURCE, 1), fmi2OK);
    f.set_real(&ETA, &[1.0; 4]); // ignored
    f.init();
    let mut peak: f64 = 0.0;
    for k in 0..2000 {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), fmi2OK);
        peak = peak.max(f.real(ACC_CENTRE).abs());
    }
    assert!(peak > 1e-3 && peak < 5.0, "peak acceleration {peak}");
    // Same seed, same ride; another seed, another one.
    let g = Fmu::new("gen2");
    g.set_int(SOURCE, 1);
    g.init();
    for k in 0..2000 {
        g.step(k as f64 * 1e-3, 1e-3);
    }
    assert_eq!(g.real(ACC_CENTRE), f.real(ACC_CENTRE));
    let e = Fmu::new("gen3");
    e.set_int(SOURCE, 1);
    e.set_int(VR_INT + IntParam::Seed as u32, 2);
    e.init();
    for k in 0..2000 {
        e.step(k as f64 * 1e-3, 1e-3);
    }
    assert_ne!(e.real(ACC_CENTRE), f.real(ACC_CENTRE));
    // An unknown spectrum fails initialisation with the ride module's message.
    let b = Fmu::new("gen4");
    b.set_int(SOURCE, 1);
    let (vr, v) = (VR_SPECTRUM, c"no-such-track".as_ptr());
    // SAFETY: one-element arrays.
    unsafe { fmi2SetString(b.0, &vr, 1, &v) };
    b.setup(0.0);
    b.enter();
    assert_eq!(b.exit(), fmi2Error);
    assert!(b.last_log().contains("no-such-track"), "{}", b.last_log());
}

/// Steady-state amplitude of acc_centre under a harmonic track profile, against the FRF.
fn frf_check(track: TrackModel, f_hz: f64, derivatives: bool) -> f64 {
    let v = 200.0 / 3.6;
    let a = 1e-3;
    let h = 1e-3;
    let p = Params::default();
    let s = p.wheelset_positions();
    let fmu = Fmu::new("frf");
    fmu.set_int(TRACK_MODEL, track.code());
    let (u0, du0) = harmonic(0.0, f_hz, a, v, &s);
    fmu.set_real(&ETA, &u0);
    fmu.setup(0.0);
    fmu.enter();
    if derivatives {
        fmu.set_ders(&ETA, &du0);
    }
    assert_eq!(fmu.exit(), fmi2OK);
    let n = 25_000;
    let keep = 5_000;
    let (mut ts, mut ys) = (Vec::with_capacity(keep), Vec::with_capacity(keep));
    for k in 0..n {
        let t = k as f64 * h;
        let (u, du) = harmonic(t, f_hz, a, v, &s);
        fmu.set_real(&ETA, &u);
        if derivatives {
            fmu.set_ders(&ETA, &du);
        }
        assert_eq!(fmu.step(t, h), fmi2OK);
        if k >= n - keep {
            ts.push(t + h);
            ys.push(fmu.real(ACC_CENTRE));
        }
    }
    let measured = amplitude(&ts, &ys, f_hz);
    let model = Model::build(&p, track).unwrap();
    let expected = Frf::new(&model)
        .carbody_acceleration(CarbodyPoint::Centre, f_hz, Excitation::Track { speed: v })
        .norm()
        * a;
    (measured / expected - 1.0).abs()
}

#[test]
fn harmonic_response_matches_the_frf() {
    let mut report = String::new();
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        for f in [1.2, 8.0] {
            let lin = frf_check(track, f, true);
            let held = frf_check(track, f, false);
            report += &format!("{track:?} {f} Hz: linear {:.2e}, held {:.2e}\n", lin, held);
            assert!(
                lin < 1e-3,
                "{track:?} {f} Hz linear inputs: rel. error {lin}"
            );
            assert!(
                held < 5e-3,
                "{track:?} {f} Hz held inputs: rel. error {held}"
            );
        }
    }
    println!("{report}");
}

/// A ride with the internal generator reproduces the frequency-domain RMS of the same
/// spectrum over the generator's band (the ride module's PSD convention end to end).
#[test]
fn generator_ride_matches_the_frequency_domain_rms() {
    use crate::ride::response::{ride, FrequencyBand, IntegrationOptions};
    use crate::ride::TrackSpectrum;
    let f = Fmu::new("rms");
    f.set_int(SOURCE, 1);
    f.init();
    let (h, settle, end) = (5e-3, 5.0, 305.0);
    let mut ms = [0.0f64; 3];
    let mut count = 0.0;
    for k in 0..(end / h) as usize {
        assert_eq!(f.step(k as f64 * h, h), fmi2OK);
        if k as f64 * h >= settle {
            let (_, y) = f.get_real(&[VR_ACC, VR_ACC + 1, VR_ACC + 2]);
            for i in 0..3 {
                ms[i] += y[i] * y[i];
            }
            count += 1.0;
        }
    }
    let model = Model::build(&Params::default(), TrackModel::Rigid).unwrap();
    let band = FrequencyBand::new(defaults::F_MIN, defaults::F_MAX).unwrap();
    let spectrum = TrackSpectrum::by_name(defaults::SPECTRUM).unwrap();
    let report = ride(
        &model,
        &spectrum,
        defaults::SPEED,
        &IntegrationOptions::with_band(band),
    )
    .unwrap();
    for (i, name) in ["centre", "bogie1", "bogie2"].iter().enumerate() {
        let time = (ms[i] / count).sqrt();
        let freq = report.get(name).unwrap().rms;
        println!("{name}: time domain {time:.5} m/s2, frequency domain {freq:.5} m/s2");
        assert!((time / freq - 1.0).abs() < 0.02, "{name}: {time} vs {freq}");
    }
}

// ---------------------------------------------------------------- issue 6: external track

const RAIL_Z: [u32; 4] = [VR_RAIL_Z, VR_RAIL_Z + 1, VR_RAIL_Z + 2, VR_RAIL_Z + 3];
const WHEEL_LOAD: [u32; 4] = [
    VR_WHEEL_LOAD,
    VR_WHEEL_LOAD + 1,
    VR_WHEEL_LOAD + 2,
    VR_WHEEL_LOAD + 3,
];
const X_WHEELSET: [u32; 4] = [
    VR_X_WHEELSET,
    VR_X_WHEELSET + 1,
    VR_X_WHEELSET + 2,
    VR_X_WHEELSET + 3,
];
const CONTACT_LOST: [u32; 4] = [
    VR_CONTACT_LOST,
    VR_CONTACT_LOST + 1,
    VR_CONTACT_LOST + 2,
    VR_CONTACT_LOST + 3,
];

/// Every Real output of the vehicle, in value-reference order.
fn all_real_outputs() -> Vec<u32> {
    variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.ty, Type::Real { .. }))
        .map(|v| v.vr)
        .collect()
}

impl Fmu {
    fn booleans(&self, vr: &[u32]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut v = vec![7; vr.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { fmi2GetBoolean(self.0, vr.as_ptr(), vr.len(), v.as_mut_ptr()) };
        (s, v)
    }
}

/// The 55 outputs of `fmi2GetReal`'s fast path, in the order of the instance's output buffer:
/// accelerations, contact forces, displacements, velocities (wheel_load and x_wheelset are
/// computed when read).
fn fast_outputs() -> Vec<u32> {
    (0..N_OUT as u32)
        .map(|i| match i {
            0..=2 => VR_ACC + i,
            3..=6 => VR_CONTACT + i - 3,
            7..=30 => VR_DISP + i - 7,
            _ => VR_VEL + i - 31,
        })
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// In track_model 5 the contact's far end is eta[j] + rail_z[j]: driving rail_z (values and
/// derivatives) instead of eta gives bit-identical outputs, from the initial equilibrium on.
#[test]
fn rail_z_on_the_external_track_acts_exactly_like_eta() {
    let s = Params::default().wheelset_positions();
    let outs = all_real_outputs();
    let drive = |via: &[u32; 4]| -> Vec<u64> {
        let f = Fmu::new("ext");
        assert_eq!(f.set_int(TRACK_MODEL, 5), fmi2OK);
        let (u0, du0) = harmonic(0.0, 3.0, 1e-3, 50.0, &s);
        assert_eq!(f.set_real(via, &u0), fmi2OK);
        f.setup(0.0);
        f.enter();
        assert_eq!(f.set_ders(via, &du0), fmi2OK);
        assert_eq!(f.exit(), fmi2OK, "{}", f.last_log());
        let mut got = bits(&f.get_real(&outs).1);
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let (u, du) = harmonic(t, 3.0, 1e-3, 50.0, &s);
            assert_eq!(f.set_real(via, &u), fmi2OK);
            assert_eq!(f.set_ders(via, &du), fmi2OK);
            assert_eq!(f.step(t, 1e-3), fmi2OK, "{}", f.last_log());
            got.extend(bits(&f.get_real(&outs).1));
        }
        got
    };
    let by_eta = drive(&ETA);
    let by_rail = drive(&RAIL_Z);
    assert_eq!(by_eta, by_rail);
    // And the input actually moves the wheelsets (the test is not vacuous).
    let f = Fmu::new("ext-moves");
    f.set_int(TRACK_MODEL, 5);
    f.init();
    f.set_real(&RAIL_Z, &[1e-3; 4]);
    for k in 0..500 {
        // The 1 mm jump lifts the wheels off at first (fmi2Warning).
        assert!(matches!(
            f.step(k as f64 * 1e-3, 1e-3),
            fmi2OK | fmi2Warning
        ));
    }
    assert!((f.real(coord_vr("z_w1")) - 1e-3).abs() < 2e-4);
}

/// In track_model 1–4 rail_z must stay 0: a non-zero value (or derivative) makes the next
/// fmi2DoStep fail with a message; the step is not made, the state and outputs are kept.
#[test]
fn rail_z_outside_the_external_track_fails_the_step_and_keeps_the_state() {
    let outs = all_real_outputs();
    for track in 1..=4 {
        let f = Fmu::new("rail-in-1");
        f.set_int(TRACK_MODEL, track);
        f.init();
        f.set_real(&ETA, &[1e-6; 4]);
        assert_eq!(f.step(0.0, 1e-3), fmi2OK, "{}", f.last_log());
        let mut good: fmi2FMUstate = null_mut();
        assert_eq!(f.get_state(&mut good), fmi2OK);
        let (_, before) = f.get_real(&outs);
        assert_eq!(
            f.set_real(&[RAIL_Z[1]], &[2e-3]),
            fmi2OK,
            "setting it is fine"
        );
        assert_eq!(f.step(1e-3, 1e-3), fmi2Error);
        let msg = f.last_log();
        assert!(
            msg.contains("rail_z[2] = 0.002")
                && msg.contains(&format!("track_model = {track}"))
                && msg.contains("track_model = 5")
                && msg.contains("state before it is kept"),
            "{msg}"
        );
        assert_eq!(f.inst().core.time(), 1e-3, "no time advance");
        assert_eq!(bits(&f.get_real(&outs).1), bits(&before), "outputs kept");
        // Restoring the state taken before recovers; rail_z there is 0 again.
        assert_eq!(f.set_state(good), fmi2OK);
        assert_eq!(f.real(RAIL_Z[1]), 0.0);
        assert_eq!(f.step(1e-3, 1e-3), fmi2OK);
        // A derivative alone is refused too.
        assert_eq!(f.set_ders(&[RAIL_Z[3]], &[0.5]), fmi2OK);
        assert_eq!(f.step(2e-3, 1e-3), fmi2Error);
        assert!(
            f.last_log().contains("derivative of rail_z[4] = 0.5"),
            "{}",
            f.last_log()
        );
        f.free_state(&mut good);
    }
}

/// x_wheelset[j] = x_start + V·t − (s_1 − s_j), from the initial state on.
#[test]
fn x_wheelset_is_x_start_plus_speed_times_time_minus_the_offsets() {
    let s = Params::default().wheelset_positions();
    let (x0, v) = (-37.5, 25.0);
    let f = Fmu::new("x");
    f.set_int(TRACK_MODEL, 5);
    f.set_real(&[VR_X_START, VR_SPEED], &[x0, v]);
    f.init();
    let check = |t: f64| {
        let (st, x) = f.get_real(&X_WHEELSET);
        assert_eq!(st, fmi2OK);
        for j in 0..4 {
            let expected = x0 + v * t - (s[0] - s[j]);
            assert!(
                (x[j] - expected).abs() < 1e-12 * expected.abs().max(1.0),
                "t = {t}, wheelset {}: {} vs {expected}",
                j + 1,
                x[j]
            );
        }
        assert!(
            x[0] > x[1] && x[1] > x[2] && x[2] > x[3],
            "wheelset 1 leads"
        );
    };
    check(0.0);
    for k in 0..250 {
        f.step(k as f64 * 4e-3, 4e-3);
    }
    check(1.0);
    assert_eq!(f.real(VR_X_START), x0);
    // x_start is a fixed parameter, and must be finite.
    assert_eq!(f.set_real(&[VR_X_START], &[1.0]), fmi2Error);
    assert!(f.last_log().contains("x_start is a fixed parameter"));
    f.reset();
    assert_eq!(f.set_real(&[VR_X_START], &[f64::NAN]), fmi2Error);
    assert!(f.last_log().contains("x_start = NaN"));
}

/// At rest Σ wheel_load = g · total vehicle mass in every track model, each wheel load is the
/// model's static load Q_j0, and with an input it is Q_j0 plus the dynamic contact force.
#[test]
fn wheel_loads_at_rest_carry_the_vehicle_weight() {
    let p = Params::default();
    let weight = crate::model::G * (p.m_c + 2.0 * p.m_b + 4.0 * p.m_w);
    for track in 1..=5 {
        let f = Fmu::new("q");
        f.set_int(TRACK_MODEL, track);
        f.init();
        for k in 0..100 {
            assert_eq!(f.step(k as f64 * 1e-3, 1e-3), fmi2OK);
        }
        let (_, q) = f.get_real(&WHEEL_LOAD);
        let total: f64 = q.iter().sum();
        assert!(
            (total - weight).abs() < 1e-6 * weight,
            "track {track}: {total} N vs {weight} N"
        );
        let model = Model::build(&p, TrackModel::from_code(track).unwrap()).unwrap();
        let q0 = model.static_wheel_loads(crate::model::G);
        for j in 0..4 {
            assert!(q[j] > 0.2 * weight, "track {track}: {q:?}");
            assert_eq!(q[j], q0[j], "track {track}: at rest the dynamic force is 0");
        }
        assert_eq!(f.booleans(&CONTACT_LOST), (fmi2OK, vec![fmi2False; 4]));
        // A lift under wheelset 1 adds exactly its dynamic contact force.
        let g = Fmu::new("q1");
        g.set_int(TRACK_MODEL, track);
        g.set_real(&[ETA[0]], &[1e-4]);
        g.init();
        let (_, y) = g.get_real(&[VR_WHEEL_LOAD, VR_CONTACT]);
        assert!(y[1] > 0.0, "track {track}: a lift compresses the contact");
        assert_eq!(y[0], q0[0] + y[1], "track {track}");
    }
}

/// A large downward jump of the rail under wheelset 1 (the wheel cannot follow within a step)
/// makes wheel_load[1] tensile: contact_lost[1] becomes true, the onset is logged with status
/// Warning under logStatusWarning while the step returns fmi2OK (a master that stops on
/// fmi2Warning, as OMSimulator does, runs on); the next step (still lost) logs no new
/// message; the flag is part of the FMU state.
#[test]
fn a_large_rail_drop_loses_contact_with_a_logged_warning() {
    let f = Fmu::new("lift-off");
    f.set_int(TRACK_MODEL, 5);
    f.init();
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    assert_eq!(f.set_real(&[RAIL_Z[0]], &[-5e-3]), fmi2OK);
    // Short steps: the wheelset on the Hertz contact oscillates at about 130 Hz.
    assert_eq!(f.step(1e-3, 2e-4), fmi2OK);
    let rec = f.inst().core.log_records().last().cloned().unwrap();
    assert_eq!(rec.status, crate::fmu::base::Status::Warning);
    assert_eq!(rec.category, "logStatusWarning");
    assert!(
        rec.message.contains("contact lost: wheelset 1") && rec.message.contains("wheel_load"),
        "{}",
        rec.message
    );
    assert!(f.real(WHEEL_LOAD[0]) < 0.0);
    let (st, lost) = f.booleans(&CONTACT_LOST);
    assert_eq!(st, fmi2OK);
    assert_eq!(lost, vec![fmi2True, fmi2False, fmi2False, fmi2False]);
    let n = f.inst().core.log_records().len();
    assert_eq!(f.step(1.2e-3, 2e-4), fmi2OK, "no new onset");
    assert_eq!(f.inst().core.log_records().len(), n);
    assert_eq!(f.booleans(&[CONTACT_LOST[0]]).1, vec![fmi2True]);
    // The flag survives serialization into a fresh instance.
    let mut st: fmi2FMUstate = null_mut();
    f.get_state(&mut st);
    let blob = f.serialize(st);
    let g = Fmu::new("lift-off-2");
    g.set_int(TRACK_MODEL, 5);
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(
        g.deserialize(&blob, &mut restored),
        fmi2OK,
        "{}",
        g.last_log()
    );
    assert_eq!(g.set_state(restored), fmi2OK, "{}", g.last_log());
    assert_eq!(g.booleans(&[CONTACT_LOST[0]]).1, vec![fmi2True]);
    assert_eq!(g.real(RAIL_Z[0]), -5e-3);
    // Booleans are outputs: setting one is refused, naming it.
    let (vr, b) = (CONTACT_LOST[0], fmi2False);
    // SAFETY: one-element arrays.
    assert_eq!(unsafe { fmi2SetBoolean(g.0, &vr, 1, &b) }, fmi2Error);
    assert!(g.last_log().contains("contact_lost[1] is an output"));
    g.free_state(&mut restored);
    f.free_state(&mut st);
}

/// `fmi2SetRealInputDerivatives` with order 2: the step integrates u + τu̇ + τ²ü/2 exactly.
/// Reference: RK4 (10 000 substeps) of M q̈ + C q̇ + K q = K_u u(t) + C_u u̇(t) in physical
/// coordinates from the FMU's initial equilibrium. Order 3 is ignored with fmi2Warning.
#[test]
fn second_input_derivatives_are_integrated_exactly() {
    use crate::linear::SecondOrder;
    use nalgebra::DVector;
    let u0 = [1e-3, -2e-3, 1.5e-3, 0.5e-3];
    let du = [0.05, 0.02, -0.04, 0.01];
    let ddu = [40.0, -30.0, 25.0, -10.0];
    let h = 0.01;
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        let model = Model::build(&Params::default(), track).unwrap();
        let sys = SecondOrder::assemble(&model);
        let n = model.dof();
        let minv = sys.m.clone().try_inverse().unwrap();
        let input = |t: f64| {
            let u = DVector::from_fn(4, |j, _| u0[j] + du[j] * t + 0.5 * ddu[j] * t * t);
            let ud = DVector::from_fn(4, |j, _| du[j] + ddu[j] * t);
            (u, ud)
        };
        // y = [q; q̇]: ẏ = [q̇; M⁻¹(K_u u + C_u u̇ − C q̇ − K q)].
        let f = |t: f64, y: &DVector<f64>| {
            let (q, v) = (y.rows(0, n), y.rows(n, n));
            let (u, ud) = input(t);
            let a = &minv * (&sys.ku * &u + &sys.cu * &ud - &sys.c * v - &sys.k * q);
            let mut d = DVector::zeros(2 * n);
            d.rows_mut(0, n).copy_from(&v);
            d.rows_mut(n, n).copy_from(&a);
            d
        };
        let q0 = sys
            .k
            .clone()
            .lu()
            .solve(&(&sys.ku * DVector::from_row_slice(&u0)));
        let mut y = DVector::zeros(2 * n);
        y.rows_mut(0, n).copy_from(&q0.unwrap());
        let steps = 10_000;
        let dt = h / steps as f64;
        for k in 0..steps {
            let t = k as f64 * dt;
            let k1 = f(t, &y);
            let k2 = f(t + dt / 2.0, &(&y + &k1 * (dt / 2.0)));
            let k3 = f(t + dt / 2.0, &(&y + &k2 * (dt / 2.0)));
            let k4 = f(t + dt, &(&y + &k3 * dt));
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        // The FMU's displacement outputs of the coordinates the model has.
        let step = |orders: Option<i32>| {
            let fmu = Fmu::new("quadratic");
            fmu.set_int(TRACK_MODEL, track.code());
            assert_eq!(fmu.set_real(&ETA, &u0), fmi2OK);
            fmu.init();
            assert_eq!(fmu.set_ders(&ETA, &du), fmi2OK);
            let mut status = fmi2OK;
            if let Some(order) = orders {
                let o = [order; 4];
                // SAFETY: arrays of four.
                status = unsafe {
                    fmi2SetRealInputDerivatives(fmu.0, ETA.as_ptr(), 4, o.as_ptr(), ddu.as_ptr())
                };
            }
            assert!(matches!(fmu.step(0.0, h), fmi2OK | fmi2Warning));
            assert_eq!(fmu.state(), Mode::StepMode);
            let q: Vec<(usize, f64)> = COORDS
                .iter()
                .enumerate()
                .filter_map(|(k, c)| model.index(*c).map(|i| (i, fmu.real(VR_DISP + k as u32))))
                .collect();
            (status, q)
        };
        let (status, quadratic) = step(Some(2));
        assert_eq!(status, fmi2OK);
        let (_, linear) = step(None);
        let (status, ignored) = step(Some(3));
        assert_eq!(status, fmi2Warning, "order 3 is ignored with a warning");
        assert_eq!(ignored, linear, "order 3 changes nothing");
        let scale = (0..n)
            .map(|i| (y[i] - q0_i(&sys, &u0, i)).abs())
            .fold(0.0, f64::max);
        let err = |got: &[(usize, f64)]| {
            got.iter()
                .map(|&(i, v)| (v - y[i]).abs())
                .fold(0.0, f64::max)
                / scale
        };
        let (e2, e1) = (err(&quadratic), err(&linear));
        assert!(e2 < 1e-8, "{track:?}: order 2 vs RK4: {e2:e} of the motion");
        // Without ü the step is visibly off: the reference can tell the two apart.
        assert!(e1 > 1e-3, "{track:?}: the quadratic term matters: {e1:e}");
    }
}

/// Entry i of the static equilibrium K q = K_u u.
fn q0_i(sys: &crate::linear::SecondOrder, u: &[f64; 4], i: usize) -> f64 {
    let rhs = &sys.ku * nalgebra::DVector::from_row_slice(u);
    sys.k.clone().lu().solve(&rhs).unwrap()[i]
}

/// A serialized state taken between `fmi2SetRealInputDerivatives` (orders 1 and 2) and the
/// step carries those derivatives: deserialized into a fresh instance, the step gives the same
/// outputs, bit for bit, as the instance it was taken from (and differs from a step without
/// the second derivatives, so the comparison can fail).
#[test]
fn serialized_states_carry_the_pending_second_input_derivatives() {
    let outs: Vec<u32> = (0..3).map(|i| VR_ACC + i).collect();
    let f = Fmu::new("from");
    f.init();
    assert_eq!(f.set_real(&ETA, &[1e-3, 2e-3, -1e-3, 0.5e-3]), fmi2OK);
    assert_eq!(f.step(0.0, 1e-3), fmi2OK);
    assert_eq!(f.set_ders(&ETA, &[0.01, -0.02, 0.03, 0.0]), fmi2OK);
    assert_eq!(f.set_ders_of_order(&ETA, 2, &[5.0, -3.0, 2.0, 7.0]), fmi2OK);
    let mut st = null_mut();
    assert_eq!(f.get_state(&mut st), fmi2OK);
    let blob = f.serialize(st);
    assert_eq!(f.step(1e-3, 1e-2), fmi2OK);
    let expected = f.get_real(&outs).1;

    let g = Fmu::new("to");
    g.init();
    let mut restored = null_mut();
    assert_eq!(g.deserialize(&blob, &mut restored), fmi2OK);
    assert_eq!(g.set_state(restored), fmi2OK);
    assert_eq!(g.step(1e-3, 1e-2), fmi2OK);
    let got = g.get_real(&outs).1;
    assert_eq!(
        got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );

    // Without the second derivatives the step differs.
    assert_eq!(f.set_state(st), fmi2OK);
    assert_eq!(f.set_ders_of_order(&ETA, 2, &[0.0; 4]), fmi2OK);
    assert_eq!(f.step(1e-3, 1e-2), fmi2OK);
    assert_ne!(f.get_real(&outs).1, expected);
    f.free_state(&mut st);
    g.free_state(&mut restored);
}

/// `fmi2GetReal` answers a repeated request of outputs from the step's map buffer through
/// places resolved once (issue 16); whatever the request — the same one again, each output
/// alone, the reverse order, a mix with other variables, after a refused step or a restored
/// state — every output has the same bits as when read alone.
#[test]
fn repeated_output_requests_read_what_single_reads_read() {
    let all = fast_outputs();
    let every_output = all_real_outputs();
    assert!(all.iter().all(|vr| every_output.contains(vr)));
    let mut reversed = all.clone();
    reversed.reverse();
    let mixed: Vec<u32> = all
        .iter()
        .copied()
        .chain([VR_ETA, VR_WHEEL_LOAD + 2, VR_SPEED])
        .collect();
    let wheel_load: Vec<u32> = (0..4).map(|j| VR_WHEEL_LOAD + j).collect();
    let singles = |f: &Fmu| -> Vec<u64> {
        all.iter()
            .map(|&vr| {
                let (s, v) = f.get_real(&[vr]);
                assert_eq!(s, fmi2OK);
                v[0].to_bits()
            })
            .collect()
    };
    for track in 1..=5 {
        let f = Fmu::new("repeat");
        assert_eq!(f.set_int(TRACK_MODEL, track), fmi2OK);
        f.init();
        let mut state: fmi2FMUstate = null_mut();
        let mut rest = [None; 4];
        for k in 0..40 {
            let u = [1e-4 * (k as f64).sin(), 2e-4, -1e-4, 0.5e-4 * k as f64];
            assert_eq!(f.set_real(&ETA, &u), fmi2OK);
            assert!(matches!(
                f.step(k as f64 * 1e-3, 1e-3),
                fmi2OK | fmi2Warning
            ));
            let first = bits(&f.get_real(&all).1);
            let again = bits(&f.get_real(&all).1);
            assert_eq!(
                first, again,
                "track {track}, step {k}: the repeated request"
            );
            assert_eq!(first, singles(&f), "track {track}, step {k}: one by one");
            let mut back = bits(&f.get_real(&reversed).1);
            back.reverse();
            assert_eq!(first, back, "track {track}, step {k}: reversed");
            let (s, m) = f.get_real(&mixed);
            assert_eq!(s, fmi2OK);
            assert_eq!(
                first,
                bits(&m[..all.len()]),
                "track {track}, step {k}: mixed"
            );
            assert_eq!(m[all.len()], u[0]);
            // wheel_load = Q_j0 + contact_force, from the same buffer.
            let q = f.get_real(&wheel_load).1;
            for j in 0..4 {
                let static_load = q[j] - m[3 + j];
                let at_rest = *rest[j].get_or_insert(static_load);
                assert!(static_load > 1e4 && (static_load - at_rest).abs() < 1e-6);
            }
            if k == 20 {
                assert_eq!(f.get_state(&mut state), fmi2OK);
            }
        }
        // Back to step 20: the outputs saved with the state, read through the same request.
        let at_40 = bits(&f.get_real(&all).1);
        assert_eq!(f.set_state(state), fmi2OK);
        let restored = bits(&f.get_real(&all).1);
        assert_ne!(
            restored, at_40,
            "track {track}: the restored outputs are step 20's"
        );
        assert_eq!(restored, singles(&f));
        // A refused step keeps them.
        assert_eq!(f.step(21e-3, 1e300), fmi2Error);
        assert_eq!(
            bits(&f.get_real(&all).1),
            restored,
            "track {track}: after a refused step"
        );
        f.free_state(&mut state);
    }
}

/// A step past a defined stopTime is an error in both editions (FMI 2.0.4 §4.2.1,
/// FMI 3.0.2 §4.2.1): the steps up to it succeed (the last within the time tolerance of its
/// end, as a master that adds up t += h reaches it), the one past it fails with a message, and
/// without a stopTime any step is allowed.
#[test]
fn a_step_past_the_stop_time_is_an_error() {
    let f = TestFmu::with_guid("stop", GUID);
    // SAFETY: a live component.
    assert_eq!(
        unsafe { fmi2SetupExperiment(f.0, 0, 0.0, 0.0, 1, 0.01) },
        fmi2OK
    );
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.exit(), fmi2OK);
    let h = 1e-3;
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, h), fmi2OK, "{}", f.last_log());
        t += h;
    }
    assert_ne!(
        t, 0.01,
        "t += h misses 0.01 in the last bits; the tolerance covers it"
    );
    assert_eq!(f.step(t, h), fmi2Error);
    assert!(
        f.last_log()
            .contains("ends after the experiment's stopTime = 0.01 s"),
        "{}",
        f.last_log()
    );
    assert_eq!(f.state(), Mode::Error);
    let g = TestFmu::with_guid("no stop", GUID);
    g.init();
    assert_eq!(g.step(0.0, 100.0), fmi2OK, "{}", g.last_log());
}
