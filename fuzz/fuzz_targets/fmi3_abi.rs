//! Drives the FMI 3.0 C ABI of the railvib rlib (the `fmi3*` extern functions, in-process)
//! with arbitrary call sequences over up to four instances of either model and either
//! interface (chosen by the instantiation token, or an unknown one) and four FMU-state slots:
//! what the FMI 3.0 layer adds to the shared model instances is the translation of value
//! references (arrays by their first element, other elements refused, `time` at 0), typed
//! getters and setters of every type (also those the FMU has no variable of), value counts
//! that do not match the arrays, enumeration values that are no item, derivative and adjoint
//! calls of any shape, `fmi3DoStep`'s result pointers (also NULL), the event iteration's flags,
//! the functions of capabilities it lacks, FMU states, and the Model-Exchange functions with
//! vectors of the right or a wrong length.
//!
//! Calls never break the contract in ways no FMU can detect (dangling pointers, arrays shorter
//! than the counts passed). Anything else must return a status without a panic (the
//! panic hook aborts, so a panic `catch_unwind` would have turned into fmi3Error is reported as
//! a crash), sanitizer finding or leak; an `fmi3GetFloat64` that returns fmi3OK must return
//! finite values.

#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use railvib::fmi3::types::fmi3Status;
use railvib::fmi3::functions::*;
use railvib::fmi3::types::*;
use railvib::fmi3::{bridge_view, vehicle_view};
use std::ffi::{c_char, c_void, CString};
use std::ptr::{null, null_mut};

const SLOTS: usize = 4;

unsafe extern "C" fn logger(_env: *mut c_void, _s: fmi2Status, cat: *const c_char, msg: *const c_char) {
    // SAFETY: the FMU passes NUL-terminated strings valid during the call; read them all.
    unsafe {
        let _ = std::ffi::CStr::from_ptr(cat).to_bytes().len();
        let _ = std::ffi::CStr::from_ptr(msg).to_bytes().len();
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Val {
    Zero,
    Small(i8),
    Raw(f64),
    Nan,
    Inf,
    Huge,
    Subnormal,
}

impl Val {
    fn get(self) -> f64 {
        match self {
            Val::Zero => 0.0,
            Val::Small(v) => f64::from(v) * 1e-3,
            Val::Raw(v) => v,
            Val::Nan => f64::NAN,
            Val::Inf => f64::INFINITY,
            Val::Huge => 1e300,
            Val::Subnormal => 5e-324,
        }
    }
}

/// A value reference: of either model's FMI 3.0 view, one past an array's first element, or
/// any u32.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Vr {
    Vehicle(u8),
    Bridge(u8),
    Element(u8, u8),
    Raw(u32),
}

impl Vr {
    fn get(self) -> u32 {
        let pick = |view: &railvib::fmi3::variables::View, i: u8| view.vars[i as usize % view.vars.len()].vr;
        match self {
            Vr::Vehicle(i) => pick(vehicle_view(), i),
            Vr::Bridge(i) => pick(bridge_view(), i),
            Vr::Element(i, k) => pick(vehicle_view(), i) + u32::from(k % 5),
            Vr::Raw(v) => v,
        }
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Token {
    Vehicle,
    Bridge,
    Unknown,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Count {
    /// The number of values the value references stand for.
    Right,
    Off(i8),
}

#[derive(Arbitrary, Debug)]
enum Op {
    Instantiate { slot: u8, token: Token, me: bool, logging: bool, event_mode: bool },
    ScheduledExecution,
    Free(u8),
    Enter { slot: u8, start: Val, stop: Option<Val> },
    Exit(u8),
    Terminate(u8),
    Reset(u8),
    SetF64 { slot: u8, vrs: Vec<Vr>, vals: Vec<Val>, count: Count },
    GetF64 { slot: u8, vrs: Vec<Vr>, count: Count },
    SetI64 { slot: u8, vr: Vr, value: i64 },
    GetI64 { slot: u8, vrs: Vec<Vr> },
    SetI32 { slot: u8, vr: Vr, value: i32 },
    GetI32 { slot: u8, vrs: Vec<Vr> },
    GetBool { slot: u8, vrs: Vec<Vr>, count: Count },
    SetBool { slot: u8, vr: Vr, value: u8 },
    GetString { slot: u8, vrs: Vec<Vr> },
    SetString { slot: u8, vr: Vr, text: String },
    OtherType { slot: u8, which: u8, vrs: Vec<Vr> },
    Step { slot: u8, t_off: Val, h: Val, null_results: bool },
    OutputDerivatives { slot: u8, vrs: Vec<Vr>, order: i8 },
    Derivative { slot: u8, unknowns: Vec<Vr>, knowns: Vec<Vr>, seed: Vec<Val>, count: Count, adjoint: bool },
    Missing { slot: u8, which: u8 },
    GetState { slot: u8, state: u8 },
    SetState { slot: u8, state: u8 },
    FreeState { slot: u8, state: u8 },
    Serialize { slot: u8, state: u8, edit: Option<(u16, u8)> },
    SetTime { slot: u8, t: Val },
    SetStates { slot: u8, vals: Vec<Val>, right_len: bool },
    MeGet { slot: u8, which: u8, right_len: bool },
    MeMode { slot: u8, which: u8 },
}

struct World {
    inst: [fmi3Instance; SLOTS],
    states: [fmi3FMUState; SLOTS],
}

impl World {
    fn slot(&self, s: u8) -> (usize, fmi3Instance) {
        let k = s as usize % SLOTS;
        (k, self.inst[k])
    }
}

/// The number of values `vrs` stand for in the FMU's view (1 for an unknown reference).
fn values_of(vrs: &[u32]) -> usize {
    vrs.iter()
        .map(|&vr| {
            vehicle_view()
                .get(vr)
                .or_else(|| bridge_view().get(vr))
                .map_or(1, |v| v.len)
        })
        .sum()
}

fn count(n: usize, c: Count) -> usize {
    match c {
        Count::Right => n,
        Count::Off(d) => (n as i64 + i64::from(d)).clamp(0, 512) as usize,
    }
}

fuzz_target!(|ops: Vec<Op>| {
    let mut w = World { inst: [null_mut(); SLOTS], states: [null_mut(); SLOTS] };
    let name = CString::new("fuzz").unwrap();
    for op in ops.into_iter().take(64) {
        // SAFETY (every call below): pointers are live instances of this library or NULL,
        // arrays have the lengths passed; the contract's undetectable breaches are not made.
        unsafe {
            match op {
                Op::Instantiate { slot, token, me, logging, event_mode } => {
                    let (k, old) = w.slot(slot);
                    fmi3FreeInstance(old);
                    w.inst[k] = null_mut();
                    let t = match token {
                        Token::Vehicle => vehicle_view().extras.instantiation_token,
                        Token::Bridge => bridge_view().extras.instantiation_token,
                        Token::Unknown => "{00000000-0000-0000-0000-000000000000}",
                    };
                    let t = CString::new(t).unwrap();
                    let cb = if logging { Some(logger as fmi3LogMessageCallback) } else { None };
                    w.inst[k] = if me {
                        fmi3InstantiateModelExchange(name.as_ptr(), t.as_ptr(), null(), 0, u8::from(logging), null_mut(), cb)
                    } else {
                        fmi3InstantiateCoSimulation(
                            name.as_ptr(), t.as_ptr(), null(), 0, u8::from(logging), u8::from(event_mode), 0,
                            null(), 0, null_mut(), cb, None,
                        )
                    };
                }
                Op::ScheduledExecution => {
                    let t = CString::new(vehicle_view().extras.instantiation_token).unwrap();
                    let p = fmi3InstantiateScheduledExecution(
                        name.as_ptr(), t.as_ptr(), null(), 0, 0, null_mut(), Some(logger), None, None, None,
                    );
                    assert!(p.is_null());
                }
                Op::Free(s) => {
                    let (k, p) = w.slot(s);
                    fmi3FreeInstance(p);
                    w.inst[k] = null_mut();
                    // States belong to no instance: keep them (freed at the end).
                }
                Op::Enter { slot, start, stop } => {
                    let (_, p) = w.slot(slot);
                    fmi3EnterInitializationMode(p, 0, 0.0, start.get(), u8::from(stop.is_some()), stop.map_or(0.0, Val::get));
                }
                Op::Exit(s) => {
                    fmi3ExitInitializationMode(w.slot(s).1);
                }
                Op::Terminate(s) => {
                    fmi3Terminate(w.slot(s).1);
                }
                Op::Reset(s) => {
                    fmi3Reset(w.slot(s).1);
                }
                Op::SetF64 { slot, vrs, vals, count: c } => {
                    let vrs: Vec<u32> = vrs.iter().take(8).map(|v| v.get()).collect();
                    let n = count(values_of(&vrs), c);
                    let v: Vec<f64> = (0..n).map(|i| vals.get(i).map_or(0.0, |x| x.get())).collect();
                    fmi3SetFloat64(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_ptr(), n);
                }
                Op::GetF64 { slot, vrs, count: c } => {
                    let vrs: Vec<u32> = vrs.iter().take(8).map(|v| v.get()).collect();
                    let n = count(values_of(&vrs), c);
                    let mut v = vec![0.0; n];
                    let s = fmi3GetFloat64(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n);
                    if s == fmi2Status::fmi2OK {
                        assert!(v.iter().all(|x| x.is_finite()), "non-finite value from fmi3GetFloat64: {v:?}");
                    }
                }
                Op::SetI64 { slot, vr, value } => {
                    let vr = vr.get();
                    fmi3SetInt64(w.slot(slot).1, &vr, 1, &value, 1);
                }
                Op::GetI64 { slot, vrs } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let n = values_of(&vrs);
                    let mut v = vec![0i64; n];
                    fmi3GetInt64(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n);
                }
                Op::SetI32 { slot, vr, value } => {
                    let vr = vr.get();
                    fmi3SetInt32(w.slot(slot).1, &vr, 1, &value, 1);
                }
                Op::GetI32 { slot, vrs } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let n = values_of(&vrs);
                    let mut v = vec![0i32; n];
                    fmi3GetInt32(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n);
                }
                Op::GetBool { slot, vrs, count: c } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let n = count(values_of(&vrs), c);
                    let mut v = vec![0u8; n];
                    fmi3GetBoolean(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n);
                }
                Op::SetBool { slot, vr, value } => {
                    let vr = vr.get();
                    fmi3SetBoolean(w.slot(slot).1, &vr, 1, &value, 1);
                }
                Op::GetString { slot, vrs } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let n = values_of(&vrs);
                    let mut v: Vec<fmi3String> = vec![null(); n];
                    fmi3GetString(w.slot(slot).1, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n);
                }
                Op::SetString { slot, vr, text } => {
                    let vr = vr.get();
                    let t = CString::new(text.replace('\0', "")).unwrap();
                    let p = t.as_ptr();
                    fmi3SetString(w.slot(slot).1, &vr, 1, &p, 1);
                }
                Op::OtherType { slot, which, vrs } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let p = w.slot(slot).1;
                    let mut buf = [0u64; 8];
                    let b = buf.as_mut_ptr();
                    let n = vrs.len().min(8);
                    let v = vrs.as_ptr();
                    match which % 8 {
                        0 => { fmi3GetFloat32(p, v, n, b as *mut f32, n); }
                        1 => { fmi3SetInt8(p, v, n, b as *const i8, n); }
                        2 => { fmi3GetUInt16(p, v, n, b as *mut u16, n); }
                        3 => { fmi3SetUInt64(p, v, n, b as *const u64, n); }
                        4 => { fmi3GetBinary(p, v, n, b as *mut usize, null_mut(), 0); }
                        5 => { fmi3GetClock(p, v, n, b as *mut u8); }
                        6 => { fmi3GetUInt32(p, v, n, b as *mut u32, n); }
                        _ => { fmi3SetInt16(p, v, n, b as *const i16, n); }
                    }
                }
                Op::Step { slot, t_off, h, null_results } => {
                    let (_, p) = w.slot(slot);
                    let mut t = 0.0;
                    fmi3GetFloat64(p, &0, 1, &mut t, 1);
                    let t = if matches!(t_off, Val::Zero) { t } else { t + t_off.get() };
                    let (mut a, mut b, mut c, mut last) = (0u8, 0u8, 0u8, 0.0);
                    if null_results {
                        fmi3DoStep(p, t, h.get().abs().min(0.01), 1, null_mut(), null_mut(), null_mut(), null_mut());
                    } else {
                        fmi3DoStep(p, t, h.get(), 0, &mut a, &mut b, &mut c, &mut last);
                    }
                }
                Op::OutputDerivatives { slot, vrs, order } => {
                    let vrs: Vec<u32> = vrs.iter().take(4).map(|v| v.get()).collect();
                    let n = values_of(&vrs);
                    let orders = vec![i32::from(order); vrs.len()];
                    let mut v = vec![0.0; n];
                    fmi3GetOutputDerivatives(w.slot(slot).1, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_mut_ptr(), n);
                }
                Op::Derivative { slot, unknowns, knowns, seed, count: c, adjoint } => {
                    let u: Vec<u32> = unknowns.iter().take(4).map(|v| v.get()).collect();
                    let k: Vec<u32> = knowns.iter().take(4).map(|v| v.get()).collect();
                    let (nu, nk) = (values_of(&u), values_of(&k));
                    let (ns, nout) = if adjoint { (count(nu, c), nk) } else { (count(nk, c), nu) };
                    let s: Vec<f64> = (0..ns).map(|i| seed.get(i).map_or(1.0, |x| x.get())).collect();
                    let mut out = vec![0.0; nout];
                    let p = w.slot(slot).1;
                    if adjoint {
                        fmi3GetAdjointDerivative(p, u.as_ptr(), u.len(), k.as_ptr(), k.len(), s.as_ptr(), ns, out.as_mut_ptr(), nout);
                    } else {
                        fmi3GetDirectionalDerivative(p, u.as_ptr(), u.len(), k.as_ptr(), k.len(), s.as_ptr(), ns, out.as_mut_ptr(), nout);
                    }
                }
                Op::Missing { slot, which } => {
                    let p = w.slot(slot).1;
                    let mut n = 0usize;
                    match which % 6 {
                        0 => { fmi3EnterConfigurationMode(p); }
                        1 => { fmi3ExitConfigurationMode(p); }
                        2 => { fmi3EnterStepMode(p); }
                        3 => { fmi3EvaluateDiscreteStates(p); }
                        4 => { fmi3GetNumberOfVariableDependencies(p, 1, &mut n); }
                        _ => { fmi3ActivateModelPartition(p, 0, 0.0); }
                    }
                }
                Op::GetState { slot, state } => {
                    let (_, p) = w.slot(slot);
                    let j = state as usize % SLOTS;
                    fmi3GetFMUState(p, &mut w.states[j]);
                }
                Op::SetState { slot, state } => {
                    let j = state as usize % SLOTS;
                    fmi3SetFMUState(w.slot(slot).1, w.states[j]);
                }
                Op::FreeState { slot, state } => {
                    let j = state as usize % SLOTS;
                    fmi3FreeFMUState(w.slot(slot).1, &mut w.states[j]);
                }
                Op::Serialize { slot, state, edit } => {
                    let p = w.slot(slot).1;
                    let j = state as usize % SLOTS;
                    let mut size = 0usize;
                    if fmi3SerializedFMUStateSize(p, w.states[j], &mut size) == fmi2Status::fmi2OK {
                        let mut blob = vec![0u8; size];
                        fmi3SerializeFMUState(p, w.states[j], blob.as_mut_ptr(), size);
                        if let Some((at, x)) = edit {
                            if !blob.is_empty() {
                                let i = at as usize % blob.len();
                                blob[i] ^= x;
                            }
                        }
                        let mut fresh: fmi3FMUState = null_mut();
                        fmi3DeserializeFMUState(p, blob.as_ptr(), blob.len(), &mut fresh);
                        if !fresh.is_null() {
                            fmi3SetFMUState(p, fresh);
                            fmi3FreeFMUState(p, &mut fresh);
                        }
                    }
                }
                Op::SetTime { slot, t } => {
                    fmi3SetTime(w.slot(slot).1, t.get());
                }
                Op::SetStates { slot, vals, right_len } => {
                    let p = w.slot(slot).1;
                    let mut n = 0usize;
                    fmi3GetNumberOfContinuousStates(p, &mut n);
                    let n = if right_len { n } else { vals.len().min(300) };
                    let x: Vec<f64> = (0..n).map(|i| vals.get(i).map_or(0.0, |v| v.get())).collect();
                    fmi3SetContinuousStates(p, x.as_ptr(), n);
                }
                Op::MeGet { slot, which, right_len } => {
                    let p = w.slot(slot).1;
                    let (mut nx, mut nz) = (0usize, 0usize);
                    fmi3GetNumberOfContinuousStates(p, &mut nx);
                    fmi3GetNumberOfEventIndicators(p, &mut nz);
                    let extra = usize::from(!right_len) * 3;
                    let mut buf = vec![0.0; 300];
                    match which % 4 {
                        0 => { fmi3GetContinuousStateDerivatives(p, buf.as_mut_ptr(), nx + extra); }
                        1 => { fmi3GetContinuousStates(p, buf.as_mut_ptr(), nx + extra); }
                        2 => { fmi3GetNominalsOfContinuousStates(p, buf.as_mut_ptr(), nx + extra); }
                        _ => { fmi3GetEventIndicators(p, buf.as_mut_ptr(), nz + extra); }
                    }
                }
                Op::MeMode { slot, which } => {
                    let p = w.slot(slot).1;
                    let (mut a, mut b, mut c, mut d, mut e, mut t) = (0u8, 0u8, 0u8, 0u8, 0u8, 0.0);
                    match which % 4 {
                        0 => { fmi3EnterEventMode(p); }
                        1 => { fmi3UpdateDiscreteStates(p, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t); }
                        2 => { fmi3EnterContinuousTimeMode(p); }
                        _ => { fmi3CompletedIntegratorStep(p, 1, &mut a, &mut b); }
                    }
                }
            }
        }
    }
    // SAFETY: each instance is freed once; the states left are freed through a fresh
    // instance (whatever state the others ended in), then it too.
    unsafe {
        for p in w.inst {
            fmi3FreeInstance(p);
        }
        if w.states.iter().any(|s| !s.is_null()) {
            let t = CString::new(vehicle_view().extras.instantiation_token).unwrap();
            let p = fmi3InstantiateCoSimulation(
                name.as_ptr(), t.as_ptr(), null(), 0, 0, 0, 0, null(), 0, null_mut(), None, None,
            );
            for s in w.states.iter_mut() {
                fmi3FreeFMUState(p, s);
            }
            fmi3FreeInstance(p);
        }
    }
});
