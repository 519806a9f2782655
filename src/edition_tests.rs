//! The FMI 3.0 functions, called as an importer calls them, against the FMI 2.0 functions of
//! the same models: the same numbers bit for bit where the same step runs (Co-Simulation with
//! inputs held over the step, Model Exchange's derivatives and outputs), the arrays and
//! enumerations mapping to the table's scalars, the call sequences, bad input and FMU states,
//! and the messages reaching an FMI 3.0 logger with FMI 3.0's function names.

use crate::fmi2::test_fmu::TestFmu;
use crate::fmi2::types::fmi2Status::{self, *};
use crate::fmi3::functions::*;
use crate::fmi3::instance::Instance3;
use crate::fmi3::types::*;
use crate::fmi3::variables::VR_TIME;
use crate::fmu::vehicle::variables as vv;
use crate::fmu::{bridge, vehicle};

/// An FMI 3.0 status as the FMI 2.0 status of the same number.
fn two(s: fmi3Status) -> fmi2Status {
    [fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal][s as usize]
}

/// The two editions number their statuses alike (OK … Fatal): an FMI 3.0 result compares
/// with the FMI 2.0 one of the same call.
impl PartialEq<fmi2Status> for fmi3Status {
    fn eq(&self, other: &fmi2Status) -> bool {
        *self as i32 == *other as i32
    }
}
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

/// Messages received by [`logger`], with the environment pointer they came with.
static LOGGED: Mutex<Vec<(usize, String, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(
    env: *mut c_void,
    _status: fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings valid during the call.
    let (cat, msg) = unsafe { (CStr::from_ptr(category), CStr::from_ptr(message)) };
    LOGGED.lock().unwrap().push((
        env as usize,
        cat.to_string_lossy().into_owned(),
        msg.to_string_lossy().into_owned(),
    ));
}

fn logged_with(env: usize, needle: &str) -> bool {
    LOGGED
        .lock()
        .unwrap()
        .iter()
        .any(|(e, _, m)| *e == env && m.contains(needle))
}

/// An FMI 3.0 instance, freed on drop.
struct T3(fmi3Instance);

impl T3 {
    fn new(token: &str, me: bool, env: usize) -> T3 {
        let name = CString::new("t3").unwrap();
        let token = CString::new(token).unwrap();
        let env = env as *mut c_void;
        // SAFETY: valid strings; the logger is a valid callback for the whole test.
        let p = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    env,
                    Some(logger),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    0,
                    0,
                    null(),
                    0,
                    env,
                    Some(logger),
                    None,
                )
            }
        };
        assert!(!p.is_null());
        T3(p)
    }

    fn vehicle(me: bool, env: usize) -> T3 {
        T3::new(
            crate::fmi3::vehicle_view().extras.instantiation_token,
            me,
            env,
        )
    }

    fn inner(&self) -> &Instance3 {
        // SAFETY: alive while self is, no call running.
        unsafe { &*(self.0 as *const Instance3) }
    }

    fn last_log(&self) -> String {
        let core = self.inner().model.slave_ref().core();
        core.log_records()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }

    fn set_f64(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        // SAFETY: arrays of the lengths given.
        two(unsafe { fmi3SetFloat64(self.0, vr.as_ptr(), vr.len(), v.as_ptr(), v.len()) })
    }

    fn get_f64(&self, vr: &[u32], n: usize) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![0.0; n];
        // SAFETY: arrays of the lengths given.
        let s = unsafe { fmi3GetFloat64(self.0, vr.as_ptr(), vr.len(), v.as_mut_ptr(), n) };
        (two(s), v)
    }

    fn set_i64(&self, vr: u32, v: i64) -> fmi2Status {
        // SAFETY: one-element arrays.
        two(unsafe { fmi3SetInt64(self.0, &vr, 1, &v, 1) })
    }

    fn get_i64(&self, vr: u32) -> (fmi2Status, i64) {
        let mut v = 0;
        // SAFETY: one-element arrays.
        let s = unsafe { fmi3GetInt64(self.0, &vr, 1, &mut v, 1) };
        (two(s), v)
    }

    fn init(&self) {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(self.0, 0, 0.0, 0.0, 0, 0.0),
                fmi2OK
            );
            assert_eq!(
                fmi3ExitInitializationMode(self.0),
                fmi2OK,
                "{}",
                self.last_log()
            );
        }
    }

    fn step(&self, t: f64, h: f64) -> (fmi2Status, [u8; 3], f64) {
        let (mut a, mut b, mut c, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        // SAFETY: a live instance and valid result pointers.
        let s = unsafe { fmi3DoStep(self.0, t, h, 1, &mut a, &mut b, &mut c, &mut last) };
        (two(s), [a, b, c], last)
    }
}

impl Drop for T3 {
    fn drop(&mut self) {
        // SAFETY: made by fmi3Instantiate…, freed once.
        unsafe { fmi3FreeInstance(self.0) };
    }
}

/// Every Float64 output of the FMI 3.0 view and the table's value references of its values.
fn float_outputs() -> (Vec<u32>, Vec<u32>) {
    let view = crate::fmi3::vehicle_view();
    let table = vv::variables();
    let mut v3 = Vec::new();
    let mut v2 = Vec::new();
    for v in &view.vars {
        if v.vr != VR_TIME
            && v.ty == crate::fmi3::variables::Ty3::Float64
            && table[v.first].causality == crate::fmu::variable::Causality::Output
        {
            v3.push(v.vr);
            v2.extend(v.vr..v.vr + v.len as u32);
        }
    }
    (v3, v2)
}

#[test]
fn views_and_checked_in_model_descriptions_are_current() {
    for (xml, path) in [
        (
            crate::fmi3::vehicle_model_description_xml(),
            "modelDescription/fmi3/RailVehicle/modelDescription.xml",
        ),
        (
            crate::fmi3::bridge_model_description_xml(),
            "modelDescription/fmi3/RailBridge/modelDescription.xml",
        ),
    ] {
        let on_disk = std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR")))
            .unwrap_or_default();
        assert!(
            on_disk == xml,
            "{path} is out of date: run `cargo run -p fmu-build --release`"
        );
    }
    let v = crate::fmi3::vehicle_view();
    let eta = v.get(vv::VR_ETA).unwrap();
    assert_eq!((eta.name.as_str(), eta.len, eta.array), ("eta", 4, true));
    assert!(v.get(vv::VR_ETA + 1).is_none());
    assert_eq!(v.element_of(vv::VR_ETA + 2), Some(("eta", 3)));
    let b = crate::fmi3::bridge_view();
    assert_eq!(b.get(bridge::variables::VR_Q).unwrap().len, 100);
    // Every item of the spectrum enumeration is a spectrum the library knows, in order.
    let spectrum = v.get(vv::VR_SPECTRUM).unwrap();
    let items = &v.enumeration(spectrum).unwrap().items;
    assert_eq!(items.len(), crate::ride::spectrum::SPECTRUM_NAMES.len());
    for it in items {
        crate::ride::spectrum::TrackSpectrum::by_name(&it.name).unwrap();
    }
}

/// The 3.0 Co-Simulation edition against the 2.0 one on the same held inputs: every output
/// equal bit for bit after 400 steps, on every track model and with the internal generator.
#[test]
fn co_simulation_equals_the_fmi2_edition_bit_for_bit() {
    let (out3, out2) = float_outputs();
    let n = out2.len();
    for (track, generator) in [
        (1, false),
        (2, false),
        (3, false),
        (4, false),
        (5, false),
        (1, true),
        (2, true),
    ] {
        let f2 = TestFmu::with_guid("f2", vehicle::GUID);
        let f3 = T3::vehicle(false, 1);
        assert_eq!(f2.set_int(vv::VR_INT, track), fmi2OK);
        assert_eq!(f3.set_i64(vv::VR_INT, i64::from(track)), fmi2OK);
        if generator {
            assert_eq!(f2.set_int(vv::VR_INT + 1, 1), fmi2OK);
            assert_eq!(f3.set_i64(vv::VR_INT + 1, 1), fmi2OK);
        }
        f2.init();
        f3.init();
        let h = 1e-3;
        for k in 0..400 {
            let t = k as f64 * h;
            let eta: Vec<f64> = (0..4)
                .map(|j| {
                    2e-4 * (2.0 * std::f64::consts::PI * 3.1 * (t - 0.05 * j as f64).max(0.0)).sin()
                })
                .collect();
            let eta_vrs: Vec<u32> = (0..4).map(|j| vv::VR_ETA + j).collect();
            assert_eq!(f2.set_real(&eta_vrs, &eta), fmi2OK);
            assert_eq!(f3.set_f64(&[vv::VR_ETA], &eta), fmi2OK);
            if track == 5 {
                let rail: Vec<f64> = eta.iter().map(|e| 0.3 * e).collect();
                let rail_vrs: Vec<u32> = (0..4).map(|j| vv::VR_RAIL_Z + j).collect();
                assert_eq!(f2.set_real(&rail_vrs, &rail), fmi2OK);
                assert_eq!(f3.set_f64(&[vv::VR_RAIL_Z], &rail), fmi2OK);
            }
            let s2 = f2.step(t, h);
            let (s, flags, last) = f3.step(t, h);
            assert_eq!(s, s2, "{}", f3.last_log());
            assert_eq!(s2, fmi2OK, "track {track}: {}", f2.last_log());
            assert_eq!(flags, [0, 0, 0]);
            assert_eq!(last, t + h);
        }
        let (s2, y2) = f2.get_real(&out2);
        let (s3, y3) = f3.get_f64(&out3, n);
        assert_eq!((s2, s3), (fmi2OK, fmi2OK));
        for k in 0..n {
            assert_eq!(
                y2[k].to_bits(),
                y3[k].to_bits(),
                "track {track}, generator {generator}: vr {} {} vs {}",
                out2[k],
                y2[k],
                y3[k]
            );
        }
        assert!(y2.iter().any(|&y| y != 0.0));
        let (s, t) = f3.get_f64(&[VR_TIME], 1);
        assert_eq!((s, t[0]), (fmi2OK, 400.0 * h));
    }
}

/// Model Exchange: at the same states, time and inputs the 3.0 derivatives, event indicators
/// and outputs are the 2.0 ones bit for bit.
#[test]
fn model_exchange_equals_the_fmi2_edition() {
    let n = 48;
    let f2 = TestFmu::me_with_guid("m2", vehicle::GUID);
    let f3 = T3::vehicle(true, 2);
    f2.me_init();
    f3.init();
    // SAFETY (all calls below): a live instance and arrays of the lengths given.
    let mut nx = 0usize;
    assert_eq!(
        unsafe { fmi3GetNumberOfContinuousStates(f3.0, &mut nx) },
        fmi2OK
    );
    let mut nz = 0usize;
    assert_eq!(
        unsafe { fmi3GetNumberOfEventIndicators(f3.0, &mut nz) },
        fmi2OK
    );
    assert_eq!((nx, nz), (n, 4));
    let (mut a, mut b, mut c, mut d, mut e, mut t) = (1u8, 1u8, 1u8, 1u8, 1u8, 0.0);
    let s =
        unsafe { fmi3UpdateDiscreteStates(f3.0, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t) };
    assert_eq!(
        (s, a, b, c, d, e),
        (fmi3Status::fmi3OK, 0, 0, 0, 0, 0),
        "{}",
        f3.last_log()
    );
    assert_eq!(unsafe { fmi3EnterContinuousTimeMode(f3.0) }, fmi2OK);
    let x: Vec<f64> = (0..n).map(|k| 1e-4 * ((k * 7 % 11) as f64 - 5.0)).collect();
    assert_eq!(f2.set_states(&x), fmi2OK);
    assert_eq!(
        unsafe { fmi3SetContinuousStates(f3.0, x.as_ptr(), n) },
        fmi2OK
    );
    assert_eq!(f2.set_time(0.25), fmi2OK);
    assert_eq!(unsafe { fmi3SetTime(f3.0, 0.25) }, fmi2OK);
    let eta = [1e-3, -2e-3, 5e-4, 0.0];
    let eta_vrs: Vec<u32> = (0..4).map(|j| vv::VR_ETA + j).collect();
    assert_eq!(f2.set_real(&eta_vrs, &eta), fmi2OK);
    assert_eq!(f3.set_f64(&[vv::VR_ETA], &eta), fmi2OK);
    let (_, dx2) = f2.derivatives(n);
    let mut dx3 = vec![0.0; n];
    assert_eq!(
        unsafe { fmi3GetContinuousStateDerivatives(f3.0, dx3.as_mut_ptr(), n) },
        fmi2OK
    );
    let (_, z2) = f2.event_indicators(4);
    let mut z3 = vec![0.0; 4];
    assert_eq!(
        unsafe { fmi3GetEventIndicators(f3.0, z3.as_mut_ptr(), 4) },
        fmi2OK
    );
    let (_, nom2) = f2.nominals(n);
    let mut nom3 = vec![0.0; n];
    assert_eq!(
        unsafe { fmi3GetNominalsOfContinuousStates(f3.0, nom3.as_mut_ptr(), n) },
        fmi2OK
    );
    let (out3, out2) = float_outputs();
    let (_, y2) = f2.get_real(&out2);
    let (_, y3) = f3.get_f64(&out3, out2.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&dx2), bits(&dx3));
    assert_eq!(bits(&z2), bits(&z3));
    assert_eq!(bits(&nom2), bits(&nom3));
    assert_eq!(bits(&y2), bits(&y3));
    // The event indicators are the wheel loads, as <EventIndicator> declares.
    let (_, wl) = f3.get_f64(&[vv::VR_WHEEL_LOAD], 4);
    assert_eq!(bits(&wl), bits(&z3));
    let (mut ev, mut stop) = (1u8, 1u8);
    let s = unsafe { fmi3CompletedIntegratorStep(f3.0, 1, &mut ev, &mut stop) };
    assert_eq!((s, ev, stop), (fmi3Status::fmi3OK, 0, 0));
}

#[test]
fn enumerations_and_arrays_map_to_the_table() {
    let f3 = T3::vehicle(false, 3);
    let view = crate::fmi3::vehicle_view();
    let spectrum = view.get(vv::VR_SPECTRUM).unwrap();
    let items = &view.enumeration(spectrum).unwrap().items;
    let fra3 = items.iter().find(|it| it.name == "fra-3").unwrap().value;
    assert_eq!(f3.set_i64(vv::VR_SPECTRUM, fra3), fmi2OK);
    // FMI 3.0 allows getters in Instantiated: the value just set (FMI 2.0 refuses them there).
    assert_eq!(f3.get_i64(vv::VR_SPECTRUM), (fmi2OK, fra3));
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    assert_eq!(f3.set_i64(vv::VR_SPECTRUM, fra3), fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(f3.0, 0, 0.0, 0.0, 0, 0.0),
            fmi2OK
        )
    };
    assert_eq!(f3.get_i64(vv::VR_SPECTRUM), (fmi2OK, fra3));
    // Read back through the table: the String parameter holds the item's name.
    let mut p: fmi3String = null();
    // SAFETY: a live instance; the returned string belongs to it.
    let s = unsafe {
        let inst = &mut *(f3.0 as *mut Instance3);
        inst.slave()
            .get_string(&[vv::VR_SPECTRUM], std::slice::from_mut(&mut p))
    };
    assert_eq!(s, Ok(crate::fmu::base::Status::Ok));
    // SAFETY: a NUL-terminated string of the instance.
    assert_eq!(unsafe { CStr::from_ptr(p) }.to_str().unwrap(), "fra-3");
    assert_eq!(f3.set_i64(vv::VR_INT, 4), fmi2OK);
    assert_eq!(f3.get_i64(vv::VR_INT), (fmi2OK, 4));
    let mut bending = 0i32;
    let vr = vv::VR_INT + 2;
    // SAFETY: one-element arrays.
    assert_eq!(
        unsafe { fmi3GetInt32(f3.0, &vr, 1, &mut bending, 1) },
        fmi2OK
    );
    assert_eq!(
        bending, 1,
        "the parameter's own value (track_model 4 uses 2 modes anyway)"
    );
    let mut lost = [7u8; 4];
    let vr = vv::VR_CONTACT_LOST;
    // SAFETY: arrays of the lengths given.
    assert_eq!(
        unsafe { fmi3GetBoolean(f3.0, &vr, 1, lost.as_mut_ptr(), 4) },
        fmi2OK
    );
    assert_eq!(lost, [0; 4]);
}

#[test]
fn bad_calls_fail_with_a_message_in_fmi3_terms() {
    let env = 4;
    let f3 = T3::vehicle(false, env);
    // An element of an array is not an FMI 3.0 variable.
    assert_eq!(f3.set_f64(&[vv::VR_ETA + 1], &[0.0]), fmi2Error);
    assert!(
        f3.last_log().contains("element 2 of the array eta"),
        "{}",
        f3.last_log()
    );
    assert!(logged_with(env, "fmi3SetFloat64: value reference 2"));
    // SAFETY: a live instance (Reset leaves Error).
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    // nValues must match the arrays' sizes.
    assert_eq!(f3.set_f64(&[vv::VR_ETA], &[0.0; 3]), fmi2Error);
    assert!(
        f3.last_log().contains("stand for 4 values"),
        "{}",
        f3.last_log()
    );
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    // The wrong getter names the right one.
    assert_eq!(f3.set_f64(&[vv::VR_INT], &[1.0]), fmi2Error);
    assert!(
        f3.last_log().contains("use fmi3GetInt64/fmi3SetInt64"),
        "{}",
        f3.last_log()
    );
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    // A value that is no item.
    assert_eq!(f3.set_i64(vv::VR_INT, 6), fmi2Error);
    assert!(f3.last_log().contains("5 = external"), "{}", f3.last_log());
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    // time cannot be set.
    assert_eq!(f3.set_f64(&[VR_TIME], &[1.0]), fmi2Error);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(f3.0) }, fmi2OK);
    // A NaN input, and the shared model's messages name FMI 3.0's functions.
    f3.init();
    assert_eq!(
        f3.set_f64(&[vv::VR_ETA], &[f64::NAN, 0.0, 0.0, 0.0]),
        fmi2Error
    );
    assert!(!f3.last_log().contains("fmi2"), "{}", f3.last_log());
    assert!(
        f3.last_log().contains("fmi3SetFloat64"),
        "{}",
        f3.last_log()
    );
    // Call sequence: a step in Error is refused, and says so in FMI 3.0 terms.
    let (s, _, _) = f3.step(0.0, 1e-3);
    assert_eq!(s, fmi2Error);
    assert!(
        f3.last_log().contains("fmi3DoStep in state Error"),
        "{}",
        f3.last_log()
    );
    // Capabilities it does not have.
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3Reset(f3.0), fmi2OK);
        assert_eq!(fmi3EnterConfigurationMode(f3.0), fmi2Error);
        assert_eq!(fmi3Reset(f3.0), fmi2OK);
        assert_eq!(fmi3EnterStepMode(f3.0), fmi2Error);
        assert_eq!(fmi3Reset(f3.0), fmi2OK);
        let vr = 1u32;
        let mut x = 0.0f32;
        assert_eq!(fmi3GetFloat32(f3.0, &vr, 1, &mut x, 1), fmi2Error);
        assert!(
            f3.last_log().contains("eta, a Float64 variable"),
            "{}",
            f3.last_log()
        );
        // A Co-Simulation instance has no Model-Exchange functions.
        assert_eq!(fmi3Reset(f3.0), fmi2OK);
        assert_eq!(fmi3SetTime(f3.0, 0.0), fmi2Error);
    }
    // Instantiation with an unknown token, and Scheduled Execution: NULL and a message.
    let bad = CString::new("{not-a-token}").unwrap();
    let name = CString::new("x").unwrap();
    // SAFETY: valid strings and logger.
    let p = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            bad.as_ptr(),
            null(),
            0,
            0,
            5 as *mut c_void,
            Some(logger),
        )
    };
    assert!(p.is_null());
    assert!(logged_with(5, "instantiationToken {not-a-token}"));
    // An FMI 2.0 component is not an FMI 3.0 instance.
    let f2 = TestFmu::with_guid("f2", vehicle::GUID);
    // SAFETY: the tag check refuses the foreign pointer before using it.
    assert_eq!(unsafe { fmi3Terminate(f2.0) }, fmi2Error);
    // SAFETY: NULL is refused.
    assert_eq!(unsafe { fmi3Terminate(null_mut()) }, fmi2Error);
}

/// vᵀ(J w) = (vᵀJ) w: the adjoint is the transposed Jacobian of the directional derivative,
/// for the outputs with respect to the inputs in initialisation mode and for the derivatives
/// with respect to the states in Model Exchange.
#[test]
fn adjoint_is_the_transposed_directional_derivative() {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let f3 = T3::vehicle(false, 6);
    assert_eq!(f3.set_i64(vv::VR_INT, 2), fmi2OK);
    // SAFETY: a live instance; arrays of the lengths given.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(f3.0, 0, 0.0, 0.0, 0, 0.0),
            fmi2OK
        )
    };
    let unknowns = [vv::VR_ACC, vv::VR_CONTACT];
    let knowns = [vv::VR_ETA];
    let (nu, nk) = (5, 4);
    let w = [0.3, -1.0, 0.5, 2.0];
    let v = [1.0, -0.5, 0.25, 2.0, -1.5];
    let mut jw = vec![0.0; nu];
    let mut vj = vec![0.0; nk];
    // SAFETY: arrays of the lengths given.
    unsafe {
        assert_eq!(
            fmi3GetDirectionalDerivative(
                f3.0,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                1,
                w.as_ptr(),
                nk,
                jw.as_mut_ptr(),
                nu
            ),
            fmi2OK,
            "{}",
            f3.last_log()
        );
        assert_eq!(
            fmi3GetAdjointDerivative(
                f3.0,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                1,
                v.as_ptr(),
                nu,
                vj.as_mut_ptr(),
                nk
            ),
            fmi2OK,
            "{}",
            f3.last_log()
        );
    }
    let (a, b) = (dot(&v, &jw), dot(&vj, &w));
    assert!(a.abs() > 0.0);
    assert!((a - b).abs() <= 1e-12 * a.abs(), "{a} vs {b}");
    // Model Exchange: d(der x)/dx.
    let m = T3::vehicle(true, 7);
    m.init();
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi3EnterContinuousTimeMode(m.0), fmi2OK) };
    let ders: Vec<u32> = (0..24).map(|k| vv::VR_DER_V + k).collect();
    let states: Vec<u32> = (0..24).map(|k| vv::VR_DISP + k).collect();
    let w: Vec<f64> = (0..24).map(|k| ((k * 5 % 7) as f64) - 3.0).collect();
    let v: Vec<f64> = (0..24).map(|k| ((k * 3 % 5) as f64) - 2.0).collect();
    let mut jw = vec![0.0; 24];
    let mut vj = vec![0.0; 24];
    // SAFETY: arrays of the lengths given.
    unsafe {
        assert_eq!(
            fmi3GetDirectionalDerivative(
                m.0,
                ders.as_ptr(),
                24,
                states.as_ptr(),
                24,
                w.as_ptr(),
                24,
                jw.as_mut_ptr(),
                24
            ),
            fmi2OK,
            "{}",
            m.last_log()
        );
        assert_eq!(
            fmi3GetAdjointDerivative(
                m.0,
                ders.as_ptr(),
                24,
                states.as_ptr(),
                24,
                v.as_ptr(),
                24,
                vj.as_mut_ptr(),
                24
            ),
            fmi2OK
        );
    }
    let (a, b) = (dot(&v, &jw), dot(&vj, &w));
    assert!(a.abs() > 0.0);
    assert!((a - b).abs() <= 1e-12 * a.abs().max(b.abs()), "{a} vs {b}");
}

/// FMU states through the FMI 3.0 functions: get, step on, restore, serialize and
/// deserialize, and the continuation equals the first one bit for bit.
#[test]
fn fmu_states_round_trip() {
    let f3 = T3::vehicle(false, 8);
    assert_eq!(f3.set_i64(vv::VR_INT + 1, 1), fmi2OK);
    f3.init();
    for k in 0..50 {
        assert_eq!(f3.step(k as f64 * 1e-3, 1e-3).0, fmi2OK);
    }
    let mut st: fmi3FMUState = null_mut();
    // SAFETY: a live instance, states of this library.
    unsafe { assert_eq!(fmi3GetFMUState(f3.0, &mut st), fmi2OK) };
    let run = |from: usize| {
        for k in from..from + 50 {
            assert_eq!(f3.step(k as f64 * 1e-3, 1e-3).0, fmi2OK);
        }
        f3.get_f64(&[vv::VR_ACC, vv::VR_CONTACT], 4 + 3 - 2).1
    };
    let first = run(50);
    let mut size = 0usize;
    // SAFETY: as above.
    unsafe {
        assert_eq!(fmi3SetFMUState(f3.0, st), fmi2OK);
        assert_eq!(fmi3SerializedFMUStateSize(f3.0, st, &mut size), fmi2OK);
    }
    let again = run(50);
    let mut blob = vec![0u8; size];
    let mut st2: fmi3FMUState = null_mut();
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            fmi3SerializeFMUState(f3.0, st, blob.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!(
            fmi3DeserializeFMUState(f3.0, blob.as_ptr(), size, &mut st2),
            fmi2OK
        );
        assert_eq!(fmi3SetFMUState(f3.0, st2), fmi2OK);
    }
    let third = run(50);
    assert_eq!(first, again);
    assert_eq!(first, third);
    // SAFETY: as above; each state freed once.
    unsafe {
        assert_eq!(fmi3FreeFMUState(f3.0, &mut st), fmi2OK);
        assert_eq!(fmi3FreeFMUState(f3.0, &mut st2), fmi2OK);
    }
    assert!(st.is_null() && st2.is_null());
}

/// The bridge's 3.0 edition steps as its 2.0 one, bit for bit, with arrays of loads.
#[test]
fn bridge_co_simulation_equals_the_fmi2_edition() {
    use bridge::variables as bv;
    let f2 = TestFmu::with_guid("b2", bridge::GUID);
    let f3 = T3::new(
        crate::fmi3::bridge_view().extras.instantiation_token,
        false,
        9,
    );
    f2.init();
    f3.init();
    let n = crate::fmi3::bridge_view().get(bv::VR_FORCE).unwrap().len;
    let h = 1e-3;
    for k in 0..300 {
        let t = k as f64 * h;
        let x: Vec<f64> = (0..n).map(|j| 55.0 * t - 2.5 * j as f64).collect();
        let force = vec![80e3; n];
        let xv: Vec<u32> = (0..n as u32).map(|j| bv::VR_X_LOAD + j).collect();
        let fv: Vec<u32> = (0..n as u32).map(|j| bv::VR_FORCE + j).collect();
        assert_eq!(f2.set_real(&xv, &x), fmi2OK);
        assert_eq!(f2.set_real(&fv, &force), fmi2OK);
        assert_eq!(
            f3.set_f64(&[bv::VR_X_LOAD, bv::VR_FORCE], &[x, force].concat()),
            fmi2OK
        );
        assert_eq!(f2.step(t, h), fmi2OK);
        assert_eq!(f3.step(t, h).0, fmi2OK);
    }
    let vrs2: Vec<u32> = [bv::VR_Z_MIDSPAN, bv::VR_ACC_MIDSPAN]
        .into_iter()
        .chain((0..n as u32).map(|j| bv::VR_RAIL_Z + j))
        .collect();
    let (_, y2) = f2.get_real(&vrs2);
    let (s, y3) = f3.get_f64(
        &[bv::VR_Z_MIDSPAN, bv::VR_ACC_MIDSPAN, bv::VR_RAIL_Z],
        2 + n,
    );
    assert_eq!(s, fmi2OK);
    assert!(y2[0] != 0.0);
    assert_eq!(
        y2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        y3.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

/// An enumeration refused by the shared model code (a fixed parameter after initialisation) is
/// reported under the FMI 3.0 function the importer called, `fmi3SetInt64`, not under the FMI
/// 3.0 name of the FMI 2.0 call that served it (`fmi3SetInt32` for an Integer code,
/// `fmi3SetString` for the spectrum's item); other messages keep their own names.
#[test]
fn enumeration_refusals_name_fmi3_set_int64() {
    for vr in [vv::VR_INT, vv::VR_SPECTRUM] {
        // A refused call leaves the instance in Error: a new one for each.
        let f3 = T3::vehicle(false, 4);
        f3.init();
        let value = if vr == vv::VR_INT { 2 } else { 1 };
        assert_eq!(f3.set_i64(vr, value), fmi2Error, "vr {vr}");
        let msg = f3.last_log();
        assert!(
            msg.starts_with("fmi3SetInt64: ")
                && !msg.contains("fmi3SetInt32")
                && !msg.contains("fmi3SetString")
                && msg.contains("fixed parameter"),
            "vr {vr}: {msg}"
        );
    }
    // Outside fmi3SetInt64 the renaming is back to FMI 3.0's names of the FMI 2.0 calls.
    let f3 = T3::vehicle(false, 4);
    f3.init();
    let v = 2i32;
    // `seed`, a plain Integer: refused by the same fmi2SetInteger, under fmi3SetInt32.
    let vr = vv::VR_INT + crate::fmu::vehicle::variables::IntParam::Seed as u32;
    // SAFETY: one-element arrays.
    let s = unsafe { fmi3SetInt32(f3.0, &vr, 1, &v, 1) };
    assert_eq!(s, fmi2Error);
    let msg = f3.last_log();
    assert!(
        msg.starts_with("fmi3SetInt32: ") && msg.contains("fixed parameter"),
        "{msg}"
    );
}

/// Where FMI 3.0's state table differs from FMI 2.0's, each edition follows its own standard:
/// an FMI 3.0 Co-Simulation instance asking for Event Mode is not created; getters work in
/// Instantiated (start values); the continuous-time getters work in Initialization Mode (the
/// derivatives of the static initial state are zero); an optional function this FMU does not
/// provide answers fmi3Error and leaves the instance usable. FMI 2.0 refuses the derivatives
/// in Initialization Mode, as its table says.
#[test]
fn each_edition_follows_its_own_state_table() {
    let env = 41;
    let name = CString::new("t3").unwrap();
    let token = CString::new(crate::fmi3::vehicle_view().extras.instantiation_token).unwrap();
    // SAFETY: valid strings; the logger is valid for the whole test.
    let p = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            1,
            0,
            null(),
            0,
            env as *mut c_void,
            Some(logger),
            None,
        )
    };
    assert!(
        p.is_null(),
        "eventModeUsed = true must not create an instance"
    );
    assert!(logged_with(env, "eventModeUsed = true"));

    let f3 = T3::vehicle(true, env);
    // Instantiated: the speed's start value.
    let (s, v) = f3.get_f64(&[vv::VR_SPEED], 1);
    assert_eq!(s, fmi2OK, "{}", f3.last_log());
    assert_eq!(
        v[0],
        crate::fmu::vehicle::settings::Settings::default().speed
    );
    // An optional function not provided: fmi3Error, the instance stays usable.
    let mut n = 0usize;
    // SAFETY: a live instance; `n` is writable.
    let s = unsafe { fmi3GetNumberOfVariableDependencies(f3.0, vv::VR_ACC, &mut n) };
    assert_eq!(s, fmi2Error);
    assert!(f3
        .last_log()
        .contains("fmi3GetNumberOfVariableDependencies"));
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(f3.0, 0, 0.0, 0.0, 0, 0.0),
            fmi2OK
        )
    };
    let nx = vv::N_STATES;
    let (mut dx, mut nominal) = (vec![f64::NAN; nx], vec![f64::NAN; nx]);
    // SAFETY: a live instance; arrays of nx values.
    unsafe {
        assert_eq!(
            fmi3GetContinuousStateDerivatives(f3.0, dx.as_mut_ptr(), nx),
            fmi2OK,
            "{}",
            f3.last_log()
        );
        assert_eq!(
            fmi3GetNominalsOfContinuousStates(f3.0, nominal.as_mut_ptr(), nx),
            fmi2OK
        );
    }
    // The static equilibrium K q = K_u u, q' = 0: every derivative 0 to rounding (the
    // accelerations are M^-1 (K_u u - K q), differences of terms of ~1e5 N).
    assert!(dx.iter().all(|d| d.abs() < 1e-9), "{dx:?}");
    assert!(nominal.iter().all(|v| *v > 0.0));
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi3ExitInitializationMode(f3.0), fmi2OK) };

    // FMI 2.0's table has no derivatives in Initialization Mode.
    let f2 = TestFmu::me_with_guid("t2", vehicle::GUID);
    f2.setup_enter();
    let mut dx2 = vec![0.0; nx];
    // SAFETY: a live instance; an array of nx values.
    let s = unsafe { crate::fmi2::functions::fmi2GetDerivatives(f2.0, dx2.as_mut_ptr(), nx) };
    assert_eq!(s, fmi2Error);
    assert!(f2
        .last_log()
        .contains("Illegal call sequence: fmi2GetDerivatives in state InitializationMode"));
}

/// FMI 3.0's input derivatives are the `der(…)` inputs: set with `fmi3SetFloat64`, the 3.0
/// Co-Simulation step integrates the same polynomial as 2.0's step after
/// `fmi2SetRealInputDerivatives` of orders 1 and 2 (bit for bit, vehicle on the external track
/// and bridge); they read back, keep their values over a step (2.0's act over one step), and
/// are refused as knowns of a directional derivative.
#[test]
fn derivative_inputs_are_fmi2_input_derivatives() {
    let eta_vrs: Vec<u32> = (0..4).map(|j| vv::VR_ETA + j).collect();
    let rail_vrs: Vec<u32> = (0..4).map(|j| vv::VR_RAIL_Z + j).collect();
    let (out3, out2) = float_outputs();
    let n = out2.len();
    let f2 = TestFmu::with_guid("f2", vehicle::GUID);
    let f3 = T3::vehicle(false, 7);
    assert_eq!(f2.set_int(vv::VR_INT, 5), fmi2OK);
    assert_eq!(f3.set_i64(vv::VR_INT, 5), fmi2OK);
    f2.init();
    f3.init();
    let h = 1e-3;
    for k in 0..300 {
        let t = k as f64 * h;
        let w = 2.0 * std::f64::consts::PI * 4.3;
        let eta: Vec<f64> = (0..4).map(|j| 2e-4 * (w * t - j as f64).sin()).collect();
        let deta: Vec<f64> = (0..4)
            .map(|j| 2e-4 * w * (w * t - j as f64).cos())
            .collect();
        let ddeta: Vec<f64> = eta.iter().map(|e| -w * w * e).collect();
        let rail: Vec<f64> = eta.iter().map(|e| -0.4 * e).collect();
        let drail: Vec<f64> = deta.iter().map(|e| -0.4 * e).collect();
        let ddrail: Vec<f64> = ddeta.iter().map(|e| -0.4 * e).collect();
        assert_eq!(f2.set_real(&eta_vrs, &eta), fmi2OK);
        assert_eq!(f2.set_real(&rail_vrs, &rail), fmi2OK);
        assert_eq!(f2.set_ders_of_order(&eta_vrs, 1, &deta), fmi2OK);
        assert_eq!(f2.set_ders_of_order(&rail_vrs, 1, &drail), fmi2OK);
        assert_eq!(f2.set_ders_of_order(&eta_vrs, 2, &ddeta), fmi2OK);
        assert_eq!(f2.set_ders_of_order(&rail_vrs, 2, &ddrail), fmi2OK);
        // One call with values and derivatives mixed, in any order.
        let vrs = [
            vv::VR_DER_RAIL_Z,
            vv::VR_ETA,
            vv::VR_DER2_ETA,
            vv::VR_RAIL_Z,
            vv::VR_DER_ETA,
            vv::VR_DER2_RAIL_Z,
        ];
        let values: Vec<f64> = [&drail, &eta, &ddeta, &rail, &deta, &ddrail]
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        assert_eq!(f3.set_f64(&vrs, &values), fmi2OK, "{}", f3.last_log());
        if k == 0 {
            let (s, back) = f3.get_f64(&vrs, 24);
            assert_eq!((s, back), (fmi2OK, values.clone()), "{}", f3.last_log());
        }
        let s2 = f2.step(t, h);
        let (s3, _, _) = f3.step(t, h);
        assert_eq!((s2, s3), (fmi2OK, fmi2OK), "{}", f3.last_log());
        if k == 0 {
            // Held over the step in 3.0: an input keeps its value until set again.
            let (s, back) = f3.get_f64(&[vv::VR_DER_ETA], 4);
            assert_eq!((s, back), (fmi2OK, deta.clone()));
        }
    }
    let (s2, y2) = f2.get_real(&out2);
    let (s3, y3) = f3.get_f64(&out3, n);
    assert_eq!((s2, s3), (fmi2OK, fmi2OK));
    for k in 0..n {
        assert_eq!(y2[k].to_bits(), y3[k].to_bits(), "vr {}", out2[k]);
    }
    // Not a known of a derivative, and not an element.
    let (unknown, known) = (vv::VR_WHEEL_LOAD, vv::VR_DER_RAIL_Z);
    let mut out = [0.0; 4];
    // SAFETY: arrays of the lengths given.
    let s = unsafe {
        fmi3GetDirectionalDerivative(
            f3.0,
            &unknown,
            1,
            &known,
            1,
            [1.0; 4].as_ptr(),
            4,
            out.as_mut_ptr(),
            4,
        )
    };
    assert_eq!(two(s), fmi2Error);
    assert!(f3.last_log().contains("der(rail_z)"), "{}", f3.last_log());

    // The bridge: der(force), der(x_load) and their second derivatives.
    let bv = bridge::variables::VR_FORCE;
    let bx = bridge::variables::VR_X_LOAD;
    let b2 = TestFmu::with_guid("b2", bridge::GUID);
    let b3 = T3::new(
        crate::fmi3::bridge_view().extras.instantiation_token,
        false,
        8,
    );
    b2.init();
    b3.init();
    let bview = crate::fmi3::bridge_view();
    let rail = bview.get(bridge::variables::VR_RAIL_Z).unwrap();
    let nl = rail.len;
    let rail2: Vec<u32> = (0..nl as u32).map(|j| rail.vr + j).collect();
    let v = 50.0;
    for k in 0..200 {
        let t = k as f64 * h;
        let x: Vec<f64> = (0..nl).map(|j| -2.0 + v * t - 2.5 * j as f64).collect();
        let f: Vec<f64> = (0..nl)
            .map(|j| {
                if j < 4 {
                    1e5 + 1e3 * (9.0 * t).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let df: Vec<f64> = (0..nl)
            .map(|j| if j < 4 { 9e3 * (9.0 * t).cos() } else { 0.0 })
            .collect();
        let ddf: Vec<f64> = (0..nl)
            .map(|j| if j < 4 { -8.1e4 * (9.0 * t).sin() } else { 0.0 })
            .collect();
        let dx = vec![v; nl];
        let ddx = vec![0.25; nl];
        let fv: Vec<u32> = (0..nl as u32).map(|j| bv + j).collect();
        let xv: Vec<u32> = (0..nl as u32).map(|j| bx + j).collect();
        assert_eq!(b2.set_real(&fv, &f), fmi2OK);
        assert_eq!(b2.set_real(&xv, &x), fmi2OK);
        assert_eq!(b2.set_ders_of_order(&fv, 1, &df), fmi2OK);
        assert_eq!(b2.set_ders_of_order(&xv, 1, &dx), fmi2OK);
        assert_eq!(b2.set_ders_of_order(&fv, 2, &ddf), fmi2OK);
        assert_eq!(b2.set_ders_of_order(&xv, 2, &ddx), fmi2OK);
        let all: Vec<f64> = [&f, &x, &df, &dx, &ddf, &ddx]
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        let vrs = [
            bv,
            bx,
            bridge::variables::VR_DER_FORCE,
            bridge::variables::VR_DER_X_LOAD,
            bridge::variables::VR_DER2_FORCE,
            bridge::variables::VR_DER2_X_LOAD,
        ];
        assert_eq!(b3.set_f64(&vrs, &all), fmi2OK, "{}", b3.last_log());
        assert_eq!(b2.step(t, h), fmi2OK);
        assert_eq!(b3.step(t, h).0, fmi2OK, "{}", b3.last_log());
        let (_, y2) = b2.get_real(&rail2);
        let (_, y3) = b3.get_f64(&[rail.vr], nl);
        for j in 0..nl {
            assert_eq!(
                y2[j].to_bits(),
                y3[j].to_bits(),
                "step {k}, rail_z[{}]",
                j + 1
            );
        }
    }
}

/// `fmi2GetDirectionalDerivative` of one unknown with respect to one known (seed 1).
fn partial2(f: &TestFmu, unknown: u32, known: u32) -> (fmi2Status, f64) {
    let mut d = f64::NAN;
    // SAFETY: one-element arrays.
    let s = unsafe {
        crate::fmi2::functions::fmi2GetDirectionalDerivative(
            f.0, &unknown, 1, &known, 1, &1.0, &mut d,
        )
    };
    (s, d)
}

/// Co-Simulation at a communication point has direct feedthrough, as `<Outputs>` declares and
/// Model Exchange has: after a step, an input set there moves the outputs that depend on it by
/// the Model-Exchange partial times its change, `GetDirectionalDerivative` gives that partial
/// (and the partials with respect to the states, as Model Exchange), and setting the input back
/// gives the step's outputs again bit for bit; both editions, rigid and external track.
#[test]
fn co_simulation_outputs_feed_through_the_inputs_set_at_a_communication_point() {
    let wl: Vec<u32> = (0..4).map(|j| vv::VR_WHEEL_LOAD + j).collect();
    let eta_vrs: Vec<u32> = (0..4).map(|j| vv::VR_ETA + j).collect();
    let rail_vrs: Vec<u32> = (0..4).map(|j| vv::VR_RAIL_Z + j).collect();
    let (_, out2) = float_outputs();
    for track in [1, 2, 5] {
        // The Model-Exchange partials.
        let me = TestFmu::me_with_guid("me", vehicle::GUID);
        assert_eq!(me.set_int(vv::VR_INT, track), fmi2OK);
        me.init();
        let f2 = TestFmu::with_guid("f2", vehicle::GUID);
        let f3 = T3::vehicle(false, 9);
        assert_eq!(f2.set_int(vv::VR_INT, track), fmi2OK);
        assert_eq!(f3.set_i64(vv::VR_INT, i64::from(track)), fmi2OK);
        f2.init();
        f3.init();
        let h = 1e-3;
        let mut eta = vec![0.0; 4];
        for k in 0..50 {
            let t = k as f64 * h;
            eta = (0..4).map(|j| 3e-4 * (17.0 * t - j as f64).sin()).collect();
            assert_eq!(f2.set_real(&eta_vrs, &eta), fmi2OK);
            assert_eq!(f3.set_f64(&[vv::VR_ETA], &eta), fmi2OK);
            if track == 5 {
                let rail: Vec<f64> = eta.iter().map(|e| -0.5 * e).collect();
                assert_eq!(f2.set_real(&rail_vrs, &rail), fmi2OK);
                assert_eq!(f3.set_f64(&[vv::VR_RAIL_Z], &rail), fmi2OK);
            }
            assert_eq!(f2.step(t, h), fmi2OK);
            assert_eq!(f3.step(t, h).0, fmi2OK);
        }
        let (_, y0) = f2.get_real(&out2);
        let (_, q0) = f2.get_real(&wl);
        let (_, q0_3) = f3.get_f64(&[vv::VR_WHEEL_LOAD], 4);
        assert_eq!(q0, q0_3);
        // eta[1] (and on the external track rail_z[2]) moved at the communication point.
        let knowns: &[(u32, f64)] = if track == 5 {
            &[(vv::VR_ETA, 1e-4), (vv::VR_RAIL_Z + 1, -2e-5)]
        } else {
            &[(vv::VR_ETA, 1e-4)]
        };
        for &(known, delta) in knowns {
            let base = if known == vv::VR_ETA {
                eta[0]
            } else {
                -0.5 * eta[1]
            };
            assert_eq!(f2.set_real(&[known], &[base + delta]), fmi2OK);
            let (_, q1) = f2.get_real(&wl);
            let array = if known == vv::VR_ETA {
                vv::VR_ETA
            } else {
                vv::VR_RAIL_Z
            };
            let (_, mut now) = f3.get_f64(&[array], 4);
            now[(known - array) as usize] = base + delta;
            assert_eq!(f3.set_f64(&[array], &now), fmi2OK);
            let (_, q1_3) = f3.get_f64(&[vv::VR_WHEEL_LOAD], 4);
            // The largest change this input makes, the scale of "1e-9 relative".
            let largest = (0..4).fold(0.0f64, |m, j| {
                m.max((partial2(&me, wl[j], known).1 * delta).abs())
            });
            for j in 0..4 {
                let (s, d_me) = partial2(&me, wl[j], known);
                let (s2, d_cs) = partial2(&f2, wl[j], known);
                assert_eq!((s, s2), (fmi2OK, fmi2OK));
                assert_eq!(
                    d_cs.to_bits(),
                    d_me.to_bits(),
                    "track {track}, wheel_load[{}]",
                    j + 1
                );
                let expected = d_me * delta;
                let moved = q1[j] - q0[j];
                // 1e-9 of the change (which also covers the rounding: the step's outputs come
                // from its map, the moved ones from C_x·x + D_u·u + D_u̇·u̇).
                let tol = 1e-9 * largest;
                assert!(
                    (moved - expected).abs() <= tol,
                    "track {track}, known {known}, wheel_load[{}]: moved {moved}, ∂/∂u·Δ = {expected}",
                    j + 1
                );
                assert_eq!(q1[j].to_bits(), q1_3[j].to_bits(), "3.0 as 2.0");
            }
            if known == vv::VR_ETA && track == 1 {
                assert!((partial2(&me, wl[0], known).1 - 1.44e6).abs() < 0.01e6);
            }
            // Back to the value the step had: the step's outputs, bit for bit.
            assert_eq!(f2.set_real(&[known], &[base]), fmi2OK);
            now[(known - array) as usize] = base;
            assert_eq!(f3.set_f64(&[array], &now), fmi2OK);
            let (_, y) = f2.get_real(&out2);
            for k in 0..out2.len() {
                assert_eq!(y[k].to_bits(), y0[k].to_bits(), "vr {}", out2[k]);
            }
            let (_, q) = f3.get_f64(&[vv::VR_WHEEL_LOAD], 4);
            assert_eq!(q, q0);
        }
        // The FMI 3.0 directional derivative of the array wheel_load along eta equals ME's.
        let mut d3 = [0.0; 4];
        let seed = [1.0, 0.0, 0.0, 0.0];
        // SAFETY: arrays of the lengths given.
        let s3 = unsafe {
            fmi3GetDirectionalDerivative(
                f3.0,
                &vv::VR_WHEEL_LOAD,
                1,
                &vv::VR_ETA,
                1,
                seed.as_ptr(),
                4,
                d3.as_mut_ptr(),
                4,
            )
        };
        assert_eq!(two(s3), fmi2OK, "{}", f3.last_log());
        for j in 0..4 {
            assert_eq!(
                d3[j].to_bits(),
                partial2(&me, wl[j], vv::VR_ETA).1.to_bits()
            );
        }
        // The partials with respect to the states, as in Model Exchange; eta_rate: 0 (it is
        // Model Exchange's input: Co-Simulation takes η̇ from the step).
        for known in [vv::VR_DISP + 10, vv::VR_V_STATE, vv::VR_V_STATE + 10] {
            for &unknown in &[wl[0], vv::VR_ACC, vv::VR_DER_V + 10] {
                let (s, d_me) = partial2(&me, unknown, known);
                let (s2, d_cs) = partial2(&f2, unknown, known);
                assert_eq!((s, s2), (fmi2OK, fmi2OK), "{}", f2.last_log());
                assert_eq!(d_cs.to_bits(), d_me.to_bits(), "{unknown} / {known}");
            }
        }
        let (s, d) = partial2(&f2, wl[0], vv::VR_ETA_RATE);
        assert_eq!((s, d), (fmi2OK, 0.0));
        if track == 1 {
            assert!(partial2(&me, wl[0], vv::VR_ETA_RATE).1 != 0.0);
        }
    }
}

/// RailBridge's Co-Simulation outputs at a communication point feed through the loads set
/// there, as its `<Outputs>` declare: `rail_z[1]` moves with `x_load[1]` by the slope of the
/// deck there, the deck acceleration with `force[1]`, each by the partial that
/// `GetDirectionalDerivative` gives; back to the step's loads, the step's outputs bit for bit.
/// Both editions.
#[test]
fn bridge_co_simulation_outputs_feed_through_the_loads() {
    use bridge::variables::{VR_ACC_MIDSPAN, VR_FORCE, VR_RAIL_Z, VR_X_LOAD, VR_Z_MIDSPAN};
    let b2 = TestFmu::with_guid("b2", bridge::GUID);
    let b3 = T3::new(
        crate::fmi3::bridge_view().extras.instantiation_token,
        false,
        10,
    );
    b2.init();
    b3.init();
    let h = 1e-3;
    let fv: Vec<u32> = (0..4).map(|j| VR_FORCE + j).collect();
    let xv: Vec<u32> = (0..4).map(|j| VR_X_LOAD + j).collect();
    let (mut f, mut x) = (vec![0.0; 4], vec![0.0; 4]);
    for k in 0..150 {
        let t = k as f64 * h;
        f = (0..4)
            .map(|j| 1.2e5 + 1e3 * (30.0 * t + j as f64).sin())
            .collect();
        x = (0..4).map(|j| 50.0 * t - 2.5 * j as f64).collect();
        assert_eq!(b2.set_real(&fv, &f), fmi2OK);
        assert_eq!(b2.set_real(&xv, &x), fmi2OK);
        let mut f64s = vec![0.0; 64];
        let mut x64 = vec![0.0; 64];
        f64s[..4].copy_from_slice(&f);
        x64[..4].copy_from_slice(&x);
        assert_eq!(
            b3.set_f64(&[VR_FORCE, VR_X_LOAD], &[f64s, x64].concat()),
            fmi2OK
        );
        assert_eq!(b2.step(t, h), fmi2OK);
        assert_eq!(b3.step(t, h).0, fmi2OK);
    }
    let outs = [VR_RAIL_Z, VR_Z_MIDSPAN, VR_ACC_MIDSPAN];
    let (_, y0) = b2.get_real(&outs);
    let d = |unknown: u32, known: u32| partial2(&b2, unknown, known);
    // rail_z[1] along x_load[1]: the central difference of the fed-through outputs.
    let (s, slope) = d(VR_RAIL_Z, VR_X_LOAD);
    assert_eq!(s, fmi2OK, "{}", b2.last_log());
    assert!(slope != 0.0);
    let dx = 1e-4;
    assert_eq!(b2.set_real(&[VR_X_LOAD], &[x[0] + dx]), fmi2OK);
    let (_, yp) = b2.get_real(&outs);
    assert_eq!(b2.set_real(&[VR_X_LOAD], &[x[0] - dx]), fmi2OK);
    let (_, ym) = b2.get_real(&outs);
    let central = (yp[0] - ym[0]) / (2.0 * dx);
    assert!(
        (central - slope).abs() <= 1e-7 * slope.abs(),
        "{central} vs {slope}"
    );
    assert_eq!(
        (yp[1], ym[1]),
        (y0[1], y0[1]),
        "z_midspan does not depend on the loads"
    );
    // The deck acceleration along force[1]: linear, so exactly the partial times the change.
    assert_eq!(b2.set_real(&[VR_X_LOAD], &[x[0]]), fmi2OK);
    let (s, da) = d(VR_ACC_MIDSPAN, VR_FORCE);
    assert_eq!(s, fmi2OK);
    let df = 2e3;
    assert_eq!(b2.set_real(&[VR_FORCE], &[f[0] + df]), fmi2OK);
    let (_, y1) = b2.get_real(&outs);
    assert!(
        (y1[2] - y0[2] - da * df).abs() <= 1e-9 * (da * df).abs(),
        "{} vs {}",
        y1[2] - y0[2],
        da * df
    );
    // The FMI 3.0 edition moves the same way, bit for bit.
    let mut f64s = vec![0.0; 64];
    f64s[..4].copy_from_slice(&f);
    f64s[0] += df;
    assert_eq!(b3.set_f64(&[VR_FORCE], &f64s), fmi2OK);
    let (_, a3) = b3.get_f64(&[VR_ACC_MIDSPAN], 1);
    assert_eq!(a3[0].to_bits(), y1[2].to_bits());
    // Back to the step's loads: its outputs, bit for bit.
    assert_eq!(b2.set_real(&[VR_FORCE], &[f[0]]), fmi2OK);
    let (_, y) = b2.get_real(&outs);
    for k in 0..3 {
        assert_eq!(y[k].to_bits(), y0[k].to_bits());
    }
}
