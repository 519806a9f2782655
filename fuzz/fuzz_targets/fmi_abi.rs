//! Drives the FMI 2.0 C ABI of the railvib rlib (the `fmi2*` extern functions the .so exports,
//! called in-process) with arbitrary call sequences: up to four live instances of either model
//! the library serves (RailVehicle and RailBridge, chosen by the GUID given to
//! fmi2Instantiate, mixed in one sequence), arbitrary value references (valid ones of either
//! model's table and any u32), values (NaN, ±∞, huge, tiny, subnormal, any bit pattern, and
//! plausible parameter values around either model's defaults), step sizes and communication
//! points, outputs of a vehicle fed to a bridge and back (the coupling), FMU states (taken,
//! restored into other instances, also of the other model, freed, serialized into short or
//! long buffers, deserialized from arbitrary or CRC-repaired mutated blobs, also with the
//! parameter fingerprint repaired or the other model's magic, into either model), NULL arrays
//! and foreign pointers (a component passed as a state and vice versa, a zeroed buffer).
//!
//! Calls that break the FMI contract in ways no FMU can detect (dangling pointers, arrays
//! shorter than their count, a state blob passed with a wrong size) are never made. Everything
//! else must return a status without any panic (libfuzzer-sys's panic hook aborts on every
//! panic, also on one the ABI's `catch_unwind` would have turned into fmi2Error, so each is
//! reported as a crash), sanitizer finding or leak; a step or an exit from initialisation
//! that returns fmi2OK or fmi2Warning must leave finite outputs (every Real output of the
//! instance's model), and an fmi2GetReal that returns fmi2OK must return finite values.

#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use railvib::bridge::{BridgeParams, MAX_MODES, N_LOADS};
use railvib::fmu::bridge::variables::{
    variables as bridge_variables, RealParam, VarKind as BridgeKind, VR_FORCE, VR_N_MODES,
    VR_PARAMS, VR_RAIL_Z, VR_X_LOAD,
};
use railvib::fmu::bridge::GUID as BRIDGE_GUID;
use railvib::fmu::state_bytes::{crc32, fnv1a};
use railvib::fmi2::functions::*;
use railvib::fmi2::types::*;
use railvib::fmu::vehicle::variables::{defaults, variables, VarKind};
use railvib::fmu::vehicle::GUID;
use railvib::params::{Params, PARAMS};
use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

extern "C" {
    fn fuzz_logger(
        env: fmi2ComponentEnvironment,
        name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

const SLOTS: usize = 4;

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Val {
    Zero,
    Small(i8),
    Default {
        param: u8,
        factor: u8,
    },
    /// A plausible RailBridge parameter: L, EI, mu or zeta, the default scaled by 0.25 … 4.
    BridgeDefault {
        param: u8,
        factor: u8,
    },
    Raw(f64),
    Nan,
    Inf,
    NegInf,
    Huge,
    NegHuge,
    Tiny,
    Subnormal,
}

impl Val {
    fn get(self) -> f64 {
        match self {
            Val::Zero => 0.0,
            Val::Small(v) => f64::from(v) * 1e-3,
            Val::Default { param, factor } => {
                // A plausible parameter: the default scaled by 0.25 … 4.
                let p = &PARAMS[param as usize % PARAMS.len()];
                p.get(&Params::default()) * 2f64.powf(f64::from(factor) / 64.0 - 2.0)
            }
            Val::BridgeDefault { param, factor } => {
                let p = RealParam::ALL[param as usize % RealParam::ALL.len()];
                p.get(&BridgeParams::default()) * 2f64.powf(f64::from(factor) / 64.0 - 2.0)
            }
            Val::Raw(v) => v,
            Val::Nan => f64::NAN,
            Val::Inf => f64::INFINITY,
            Val::NegInf => f64::NEG_INFINITY,
            Val::Huge => 1e300,
            Val::NegHuge => -1e300,
            Val::Tiny => 1e-300,
            Val::Subnormal => 5e-324,
        }
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Vr {
    /// A valid RailVehicle value reference (index into its variable table).
    Known(u8),
    Raw(u32),
    /// A valid RailBridge value reference (index into its variable table).
    Bridge(u8),
}

fn table() -> &'static [u32] {
    static T: OnceLock<Vec<u32>> = OnceLock::new();
    T.get_or_init(|| variables().iter().map(|v| v.vr).collect())
}

fn bridge_table() -> &'static [u32] {
    static T: OnceLock<Vec<u32>> = OnceLock::new();
    T.get_or_init(|| bridge_variables().iter().map(|v| v.vr).collect())
}

/// The value references of all RailVehicle outputs.
fn outputs() -> &'static [u32] {
    static T: OnceLock<Vec<u32>> = OnceLock::new();
    T.get_or_init(|| {
        variables()
            .iter()
            .filter(|v| matches!(v.kind, VarKind::Output(_)))
            .map(|v| v.vr)
            .collect()
    })
}

/// The value references of all RailBridge outputs.
fn bridge_outputs() -> &'static [u32] {
    static T: OnceLock<Vec<u32>> = OnceLock::new();
    T.get_or_init(|| {
        bridge_variables()
            .iter()
            .filter(|v| matches!(v.kind, BridgeKind::Output(_)))
            .map(|v| v.vr)
            .collect()
    })
}

/// RailVehicle's value references of `name[1]` … `name[4]`.
fn vehicle_vrs(name: &str) -> [u32; N_LOADS] {
    let t = variables();
    std::array::from_fn(|j| {
        let n = format!("{name}[{}]", j + 1);
        t.iter()
            .find(|v| v.name == n)
            .unwrap_or_else(|| panic!("RailVehicle has no variable {n}"))
            .vr
    })
}

/// The coupling's value references: the vehicle's wheel_load, x_wheelset (outputs) and
/// rail_z (inputs).
fn coupling() -> &'static [[u32; N_LOADS]; 3] {
    static T: OnceLock<[[u32; N_LOADS]; 3]> = OnceLock::new();
    T.get_or_init(|| {
        [
            vehicle_vrs("wheel_load"),
            vehicle_vrs("x_wheelset"),
            vehicle_vrs("rail_z"),
        ]
    })
}

impl Vr {
    fn get(self) -> u32 {
        match self {
            Vr::Known(i) => table()[i as usize % table().len()],
            Vr::Raw(v) => v,
            Vr::Bridge(i) => bridge_table()[i as usize % bridge_table().len()],
        }
    }
}

/// Which model an instance slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Vehicle,
    Bridge,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Step {
    Ms,
    TenthMs,
    Quarter,
    Val(Val),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Time {
    /// The instance's time (fmi2GetRealStatus), as a correct master passes.
    Current,
    /// The current time plus a small offset (inside or outside the tolerance).
    Off(i8),
    Val(Val),
}

/// Which component a call gets: mostly a slot (byte % 4), rarely NULL, a state pointer passed
/// as a component, or a zeroed buffer.
#[derive(Arbitrary, Debug, Clone, Copy)]
struct Target(u8);

/// Which state a call gets: mostly a slot, rarely NULL, a component pointer passed as a state,
/// or a zeroed buffer.
#[derive(Arbitrary, Debug, Clone, Copy)]
struct StateRef(u8);

#[derive(Arbitrary, Debug, Clone)]
enum Blob {
    /// Arbitrary bytes.
    Bytes(Vec<u8>),
    /// The serialized form of a state slot, with byte edits, then its CRC repaired (so the
    /// parser gets past the checksum), optionally truncated.
    Edited {
        state: u8,
        edits: Vec<(u16, u8)>,
        truncate: Option<u16>,
        fix_crc: bool,
        /// Also repair the parameter fingerprint (after the edits, before the CRC), so that
        /// edited parameters get past it.
        fix_fingerprint: bool,
        /// Give it the other model's magic (RVFMUST ↔ RBFMUST).
        swap_magic: bool,
    },
}

#[derive(Arbitrary, Debug, Clone)]
enum Op {
    Instantiate {
        slot: u8,
        logging: bool,
        logger: bool,
        name: u8,
        guid_ok: bool,
        model_exchange: bool,
        bridge: bool,
    },
    Free(Target),
    Init {
        slot: u8,
        track: u8,
        generator: bool,
        logging: bool,
        start: i8,
    },
    /// The usual start of a RailBridge instance: parameters (n_modes, optionally L, EI, mu,
    /// zeta scaled by 0.25 … 4), optionally four loads on or near the span, setup,
    /// initialisation.
    InitBridge {
        slot: u8,
        n_modes: u8,
        scale: Option<[u8; 4]>,
        loads: Option<(i8, u8)>,
        logging: bool,
        start: i8,
    },
    /// One exchange of the coupling: the vehicle's wheel_load and x_wheelset into the
    /// bridge's force and x_load, the bridge's rail_z into the vehicle's rail_z (each
    /// direction only if its fmi2GetReal succeeded).
    Exchange {
        vehicle: Target,
        bridge: Target,
        derivatives: bool,
    },
    DebugLogging {
        c: Target,
        on: bool,
        categories: Vec<u8>,
        null_array: bool,
    },
    Setup {
        c: Target,
        tolerance: Option<Val>,
        start: Val,
        stop: Option<Val>,
    },
    Enter(Target),
    Exit(Target),
    Terminate(Target),
    Reset(Target),
    SetReal {
        c: Target,
        vals: Vec<(Vr, Val)>,
        null_array: bool,
    },
    GetReal {
        c: Target,
        vrs: Vec<Vr>,
        null_array: bool,
    },
    SetInteger {
        c: Target,
        vals: Vec<(Vr, i32)>,
    },
    /// Plausible integer parameters: track model, source, bending modes, equipment, seed, lines.
    SetIntParam {
        c: Target,
        which: u8,
        value: i8,
    },
    GetInteger {
        c: Target,
        vrs: Vec<Vr>,
    },
    SetBoolean {
        c: Target,
        vals: Vec<(Vr, bool)>,
    },
    GetBoolean {
        c: Target,
        vrs: Vec<Vr>,
    },
    SetString {
        c: Target,
        vals: Vec<(Vr, Option<Vec<u8>>)>,
        spectrum: Option<u8>,
    },
    GetString {
        c: Target,
        vrs: Vec<Vr>,
    },
    InputDerivatives {
        c: Target,
        vals: Vec<(Vr, i8, Val)>,
    },
    OutputDerivatives {
        c: Target,
        vrs: Vec<Vr>,
    },
    DoStep {
        c: Target,
        t: Time,
        h: Step,
        repeat: u8,
    },
    CancelStep(Target),
    Status {
        c: Target,
        kind: i8,
        which: u8,
    },
    GetState {
        c: Target,
        state: u8,
        reuse: bool,
    },
    SetState {
        c: Target,
        state: StateRef,
    },
    FreeState {
        c: Target,
        state: u8,
    },
    Serialize {
        c: Target,
        state: StateRef,
        shrink: u8,
        grow: u8,
    },
    Deserialize {
        c: Target,
        blob: Blob,
        into: u8,
        reuse: bool,
    },
    Directional {
        c: Target,
        unknowns: Vec<Vr>,
        knowns: Vec<(Vr, Val)>,
    },
    /// Model Exchange: `fmi2SetTime`.
    SetTime {
        c: Target,
        t: Val,
    },
    /// Model Exchange: `fmi2SetContinuousStates` with `len` values (the model's count, or
    /// another), `vals` repeated.
    SetStates {
        c: Target,
        len: u8,
        vals: Vec<Val>,
        null_array: bool,
    },
    /// Model Exchange: one of the getters of length `len` (0 states, 1 derivatives, 2
    /// nominals, 3 event indicators).
    MeGet {
        c: Target,
        which: u8,
        len: u8,
        null_array: bool,
    },
    /// Model Exchange: a mode change (0 enter event mode, 1 new discrete states, 2 enter
    /// continuous-time mode, 3 completed integrator step).
    MeMode {
        c: Target,
        which: u8,
    },
}

struct Harness {
    comps: [fmi2Component; SLOTS],
    kinds: [Kind; SLOTS],
    states: [fmi2FMUstate; SLOTS],
    zeroed: Box<[u64; 512]>,
    names: Vec<CString>,
}

const SPECTRA: [&str; 4] = ["ore-b176-low", "ore-b176-high", "nonexistent", ""];

impl Harness {
    fn comp(&mut self, t: Target) -> fmi2Component {
        match t.0 {
            0..=247 => self.comps[t.0 as usize % SLOTS],
            248 | 249 => null_mut(),
            250..=253 => self.states[t.0 as usize % SLOTS],
            _ => self.zeroed.as_mut_ptr() as fmi2Component,
        }
    }

    fn state(&mut self, s: StateRef) -> fmi2FMUstate {
        match s.0 {
            0..=247 => self.states[s.0 as usize % SLOTS],
            248 | 249 => null_mut(),
            250..=253 => self.comps[s.0 as usize % SLOTS],
            _ => self.zeroed.as_mut_ptr() as fmi2FMUstate,
        }
    }

    /// Any live instance (for state operations that need one), or a new one.
    fn any_comp(&mut self) -> fmi2Component {
        if let Some(c) = self.comps.iter().find(|c| !c.is_null()) {
            return *c;
        }
        self.instantiate(0, false, false, true, false, 0, false);
        self.comps[0]
    }

    fn instantiate(
        &mut self,
        slot: usize,
        logging: bool,
        logger: bool,
        guid_ok: bool,
        model_exchange: bool,
        name: u8,
        bridge: bool,
    ) {
        let slot = slot % SLOTS;
        if !self.comps[slot].is_null() {
            // SAFETY: a live component of this harness, freed once.
            unsafe { fmi2FreeInstance(self.comps[slot]) };
            self.comps[slot] = null_mut();
        }
        let cb = fmi2CallbackFunctions {
            logger: if logger { Some(fuzz_logger) } else { None },
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let name_ptr = match name % 3 {
            0 => self.names[0].as_ptr(),
            1 => self.names[1].as_ptr(), // empty name: refused
            _ => null(),
        };
        let guid = if guid_ok {
            CString::new(if bridge { BRIDGE_GUID } else { GUID }).unwrap()
        } else {
            CString::new("{00000000-0000-0000-0000-000000000000}").unwrap()
        };
        let ty = if model_exchange {
            fmi2Type::fmi2ModelExchange
        } else {
            fmi2Type::fmi2CoSimulation
        };
        // SAFETY: valid strings (or NULL) and callbacks for the duration of the call.
        let c = unsafe {
            fmi2Instantiate(
                name_ptr,
                ty,
                guid.as_ptr(),
                null(),
                &cb,
                0,
                c_int::from(logging),
            )
        };
        self.comps[slot] = c;
        self.kinds[slot] = if bridge { Kind::Bridge } else { Kind::Vehicle };
    }

    /// The model of a live component of this harness (None for anything else).
    fn kind_of(&self, c: fmi2Component) -> Option<Kind> {
        if c.is_null() {
            return None;
        }
        self.comps
            .iter()
            .position(|&x| x == c)
            .map(|i| self.kinds[i])
    }

    /// After `what` returned `s` on `c`: if it succeeded, every Real output of the instance's
    /// model is finite.
    fn check_outputs(&self, c: fmi2Component, s: fmi2Status, what: &str) {
        if !matches!(s, fmi2Status::fmi2OK | fmi2Status::fmi2Warning) {
            return;
        }
        let (model, vr) = match self.kind_of(c) {
            Some(Kind::Bridge) => ("RailBridge", bridge_outputs()),
            Some(Kind::Vehicle) => ("RailVehicle", outputs()),
            None => panic!("{what} returned {s:?} for a foreign pointer"),
        };
        let mut y = vec![0.0; vr.len()];
        // SAFETY: a live component of this harness; `y` has `vr.len()` elements.
        let g = unsafe { fmi2GetReal(c, vr.as_ptr(), vr.len(), y.as_mut_ptr()) };
        assert!(
            matches!(g, fmi2Status::fmi2OK | fmi2Status::fmi2Warning),
            "{model}: fmi2GetReal of the outputs after {what} returned {s:?}: {g:?}"
        );
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            panic!(
                "{model}: {what} returned {s:?} with output vr {} = {}",
                vr[i], y[i]
            );
        }
    }

    /// The length of an ME vector for `len`: mostly the model's own count (states or event
    /// indicators), sometimes another.
    fn me_len(&self, c: fmi2Component, len: u8) -> usize {
        let own = match self.kind_of(c) {
            Some(Kind::Bridge) => railvib::fmu::bridge::variables::N_STATES,
            _ => railvib::fmu::vehicle::variables::N_STATES,
        };
        match len {
            0..=199 => own,
            200..=219 => 4,
            220..=229 => 0,
            _ => usize::from(len - 200),
        }
    }

    fn time_of(&mut self, c: fmi2Component) -> f64 {
        let mut t = 0.0;
        // SAFETY: c is NULL, a live component, or a pointer whose tag is refused.
        unsafe { fmi2GetRealStatus(c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut t) };
        t
    }

    fn serialized(&mut self, state: fmi2FMUstate) -> Option<Vec<u8>> {
        if state.is_null() {
            return None;
        }
        let c = self.any_comp();
        let mut size = 0usize;
        // SAFETY: a live component and a live state of this harness; `size` is valid.
        if unsafe { fmi2SerializedFMUstateSize(c, state, &mut size) } != fmi2Status::fmi2OK {
            return None;
        }
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has `size` writable bytes.
        let s = unsafe { fmi2SerializeFMUstate(c, state, buf.as_mut_ptr() as *mut c_char, size) };
        (s == fmi2Status::fmi2OK).then_some(buf)
    }

    fn run(&mut self, op: Op) {
        // SAFETY (every call below): arrays have exactly the count passed (or are NULL when
        // the count is > 0, which the FMU must refuse); components and states are NULL, live
        // ones of this harness, or pointers to readable memory whose tag the FMU refuses.
        unsafe {
            match op {
                Op::Instantiate {
                    slot,
                    logging,
                    logger,
                    name,
                    guid_ok,
                    model_exchange,
                    bridge,
                } => self.instantiate(
                    slot as usize,
                    logging,
                    logger,
                    guid_ok,
                    model_exchange,
                    name,
                    bridge,
                ),
                Op::Free(t) => {
                    if t.0 < 248 {
                        let i = t.0 as usize % SLOTS;
                        fmi2FreeInstance(self.comps[i]);
                        self.comps[i] = null_mut();
                    } else {
                        let c = self.comp(t);
                        fmi2FreeInstance(c);
                    }
                }
                Op::Init {
                    slot,
                    track,
                    generator,
                    logging,
                    start,
                } => {
                    // The usual start of a simulation in one operation, so that the fuzzer
                    // reaches initialised instances easily.
                    let i = slot as usize % SLOTS;
                    self.instantiate(i, logging, logging, true, false, 0, false);
                    let c = self.comps[i];
                    let vr = [2000u32, 2001];
                    // Track models 1–5 (5: the external rail of the bridge coupling).
                    let v = [1 + i32::from(track % 5), i32::from(generator)];
                    fmi2SetInteger(c, vr.as_ptr(), 2, v.as_ptr());
                    fmi2SetupExperiment(c, 0, 0.0, f64::from(start) * 0.1, 0, 0.0);
                    fmi2EnterInitializationMode(c);
                    let s = fmi2ExitInitializationMode(c);
                    self.check_outputs(c, s, "fmi2ExitInitializationMode");
                }
                Op::InitBridge {
                    slot,
                    n_modes,
                    scale,
                    loads,
                    logging,
                    start,
                } => {
                    let i = slot as usize % SLOTS;
                    self.instantiate(i, logging, logging, true, false, 0, true);
                    let c = self.comps[i];
                    let n = 1 + i32::from(n_modes) % MAX_MODES as i32;
                    fmi2SetInteger(c, &VR_N_MODES, 1, &n);
                    if let Some(f) = scale {
                        let d = BridgeParams::default();
                        let vr: Vec<u32> = (0..4).map(|k| VR_PARAMS + k).collect();
                        let v: Vec<f64> = RealParam::ALL
                            .iter()
                            .zip(f)
                            .map(|(r, f)| r.get(&d) * 2f64.powf(f64::from(f) / 64.0 - 2.0))
                            .collect();
                        fmi2SetReal(c, vr.as_ptr(), 4, v.as_ptr());
                    }
                    if let Some((x0, f)) = loads {
                        // Four axles 2.5 m apart, the first at x0/2 m; 10 kN … 1.6 MN each.
                        let mut vr = Vec::new();
                        let mut v = Vec::new();
                        for j in 0..N_LOADS as u32 {
                            vr.push(VR_X_LOAD + j);
                            v.push(f64::from(x0) * 0.5 + 2.5 * f64::from(j));
                            vr.push(VR_FORCE + j);
                            v.push(1e5 * 2f64.powf(f64::from(f) / 32.0 - 4.0));
                        }
                        fmi2SetReal(c, vr.as_ptr(), vr.len(), v.as_ptr());
                    }
                    fmi2SetupExperiment(c, 0, 0.0, f64::from(start) * 0.1, 0, 0.0);
                    fmi2EnterInitializationMode(c);
                    let s = fmi2ExitInitializationMode(c);
                    self.check_outputs(c, s, "fmi2ExitInitializationMode");
                }
                Op::Exchange {
                    vehicle,
                    bridge,
                    derivatives,
                } => {
                    let v = self.comp(vehicle);
                    let b = self.comp(bridge);
                    let [load, xw, rail] = *coupling();
                    let mut out = [0.0; 2 * N_LOADS];
                    let vr: Vec<u32> = load.iter().chain(&xw).copied().collect();
                    if fmi2GetReal(v, vr.as_ptr(), vr.len(), out.as_mut_ptr()) == fmi2Status::fmi2OK
                    {
                        let to: Vec<u32> = (0..N_LOADS as u32)
                            .map(|j| VR_FORCE + j)
                            .chain((0..N_LOADS as u32).map(|j| VR_X_LOAD + j))
                            .collect();
                        fmi2SetReal(b, to.as_ptr(), to.len(), out.as_ptr());
                        if derivatives {
                            // Wheel positions move at the default speed, loads are held.
                            let order = [1; 2 * N_LOADS];
                            let mut d = [0.0; 2 * N_LOADS];
                            d[N_LOADS..].fill(defaults::SPEED);
                            fmi2SetRealInputDerivatives(
                                b,
                                to.as_ptr(),
                                to.len(),
                                order.as_ptr(),
                                d.as_ptr(),
                            );
                        }
                    }
                    let from: Vec<u32> = (0..N_LOADS as u32).map(|j| VR_RAIL_Z + j).collect();
                    let mut z = [0.0; N_LOADS];
                    if fmi2GetReal(b, from.as_ptr(), from.len(), z.as_mut_ptr())
                        == fmi2Status::fmi2OK
                    {
                        fmi2SetReal(v, rail.as_ptr(), rail.len(), z.as_ptr());
                    }
                }
                Op::DebugLogging {
                    c,
                    on,
                    categories,
                    null_array,
                } => {
                    let names = [
                        c"logStatusWarning",
                        c"logStatusError",
                        c"logStatusFatal",
                        c"logCalls",
                        c"logAll",
                        c"bogus",
                        c"",
                    ];
                    let ptrs: Vec<fmi2String> = categories
                        .iter()
                        .map(|&i| match names.get(i as usize) {
                            Some(n) => n.as_ptr(),
                            None if i % 2 == 0 => null(),
                            None => names[i as usize % names.len()].as_ptr(),
                        })
                        .collect();
                    let c = self.comp(c);
                    let p = if null_array { null() } else { ptrs.as_ptr() };
                    fmi2SetDebugLogging(c, c_int::from(on), ptrs.len(), p);
                }
                Op::Setup {
                    c,
                    tolerance,
                    start,
                    stop,
                } => {
                    let c = self.comp(c);
                    fmi2SetupExperiment(
                        c,
                        c_int::from(tolerance.is_some()),
                        tolerance.map_or(0.0, Val::get),
                        start.get(),
                        c_int::from(stop.is_some()),
                        stop.map_or(0.0, Val::get),
                    );
                }
                Op::Enter(c) => {
                    fmi2EnterInitializationMode(self.comp(c));
                }
                Op::Exit(c) => {
                    let c = self.comp(c);
                    let s = fmi2ExitInitializationMode(c);
                    self.check_outputs(c, s, "fmi2ExitInitializationMode");
                }
                Op::Terminate(c) => {
                    fmi2Terminate(self.comp(c));
                }
                Op::Reset(c) => {
                    fmi2Reset(self.comp(c));
                }
                Op::SetReal {
                    c,
                    vals,
                    null_array,
                } => {
                    let vr: Vec<u32> = vals.iter().map(|v| v.0.get()).collect();
                    let v: Vec<f64> = vals.iter().map(|v| v.1.get()).collect();
                    let c = self.comp(c);
                    let vp = if null_array { null() } else { v.as_ptr() };
                    fmi2SetReal(c, vr.as_ptr(), vr.len(), vp);
                }
                Op::GetReal { c, vrs, null_array } => {
                    let vr: Vec<u32> = vrs.iter().map(|v| v.get()).collect();
                    let mut v = vec![0.0; vr.len()];
                    let c = self.comp(c);
                    let vp = if null_array {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = fmi2GetReal(c, vr.as_ptr(), vr.len(), vp);
                    if s == fmi2Status::fmi2OK && !null_array {
                        // Inputs and parameters are refused unless finite, so every value an
                        // accepted fmi2GetReal returns is finite.
                        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                            panic!(
                                "{:?}: fmi2GetReal returned fmi2OK with vr {} = {}",
                                self.kind_of(c),
                                vr[i],
                                v[i]
                            );
                        }
                    }
                }
                Op::SetInteger { c, vals } => {
                    let vr: Vec<u32> = vals.iter().map(|v| v.0.get()).collect();
                    let v: Vec<i32> = vals.iter().map(|v| v.1).collect();
                    fmi2SetInteger(self.comp(c), vr.as_ptr(), vr.len(), v.as_ptr());
                }
                Op::SetIntParam { c, which, value } => {
                    let vr = 2000 + u32::from(which % 6);
                    let v = i32::from(value);
                    fmi2SetInteger(self.comp(c), &vr, 1, &v);
                }
                Op::GetInteger { c, vrs } => {
                    let vr: Vec<u32> = vrs.iter().map(|v| v.get()).collect();
                    let mut v = vec![0; vr.len()];
                    fmi2GetInteger(self.comp(c), vr.as_ptr(), vr.len(), v.as_mut_ptr());
                }
                Op::SetBoolean { c, vals } => {
                    let vr: Vec<u32> = vals.iter().map(|v| v.0.get()).collect();
                    let v: Vec<fmi2Boolean> = vals.iter().map(|v| c_int::from(v.1)).collect();
                    fmi2SetBoolean(self.comp(c), vr.as_ptr(), vr.len(), v.as_ptr());
                }
                Op::GetBoolean { c, vrs } => {
                    let vr: Vec<u32> = vrs.iter().map(|v| v.get()).collect();
                    let mut v = vec![0; vr.len()];
                    fmi2GetBoolean(self.comp(c), vr.as_ptr(), vr.len(), v.as_mut_ptr());
                }
                Op::SetString { c, vals, spectrum } => {
                    let mut vr: Vec<u32> = vals.iter().map(|v| v.0.get()).collect();
                    let mut owned: Vec<Option<CString>> = vals
                        .iter()
                        .map(|v| {
                            v.1.as_ref().map(|b| {
                                let b: Vec<u8> = b.iter().copied().filter(|&x| x != 0).collect();
                                CString::new(b).unwrap()
                            })
                        })
                        .collect();
                    if let Some(s) = spectrum {
                        vr.push(3000);
                        owned.push(Some(
                            CString::new(SPECTRA[s as usize % SPECTRA.len()]).unwrap(),
                        ));
                    }
                    let ptrs: Vec<fmi2String> = owned
                        .iter()
                        .map(|o| o.as_ref().map_or(null(), |s| s.as_ptr()))
                        .collect();
                    fmi2SetString(self.comp(c), vr.as_ptr(), vr.len(), ptrs.as_ptr());
                }
                Op::GetString { c, vrs } => {
                    let vr: Vec<u32> = vrs.iter().map(|v| v.get()).collect();
                    let mut v: Vec<fmi2String> = vec![null(); vr.len()];
                    let s = fmi2GetString(self.comp(c), vr.as_ptr(), vr.len(), v.as_mut_ptr());
                    if s == fmi2Status::fmi2OK {
                        for p in v {
                            // The returned strings must be valid C strings.
                            assert!(!p.is_null());
                            let _ = CStr::from_ptr(p).to_bytes().len();
                        }
                    }
                }
                Op::InputDerivatives { c, vals } => {
                    let vr: Vec<u32> = vals.iter().map(|v| v.0.get()).collect();
                    let order: Vec<i32> = vals.iter().map(|v| i32::from(v.1)).collect();
                    let v: Vec<f64> = vals.iter().map(|v| v.2.get()).collect();
                    fmi2SetRealInputDerivatives(
                        self.comp(c),
                        vr.as_ptr(),
                        vr.len(),
                        order.as_ptr(),
                        v.as_ptr(),
                    );
                }
                Op::OutputDerivatives { c, vrs } => {
                    let vr: Vec<u32> = vrs.iter().map(|v| v.get()).collect();
                    let order = vec![1; vr.len()];
                    let mut v = vec![0.0; vr.len()];
                    fmi2GetRealOutputDerivatives(
                        self.comp(c),
                        vr.as_ptr(),
                        vr.len(),
                        order.as_ptr(),
                        v.as_mut_ptr(),
                    );
                }
                Op::DoStep { c, t, h, repeat } => {
                    let c = self.comp(c);
                    let h = match h {
                        Step::Ms => 1e-3,
                        Step::TenthMs => 1e-4,
                        Step::Quarter => 2.5e-4,
                        Step::Val(v) => v.get(),
                    };
                    for _ in 0..=(repeat % 8) {
                        let now = self.time_of(c);
                        let t = match t {
                            Time::Current => now,
                            Time::Off(d) => now + f64::from(d) * 1e-12,
                            Time::Val(v) => v.get(),
                        };
                        let s = fmi2DoStep(c, t, h, 1);
                        // A step that succeeded leaves finite outputs.
                        self.check_outputs(c, s, &format!("fmi2DoStep(t = {t:e}, h = {h:e})"));
                    }
                }
                Op::CancelStep(c) => {
                    fmi2CancelStep(self.comp(c));
                }
                Op::Status { c, kind, which } => {
                    let c = self.comp(c);
                    let kind = fmi2StatusKind(c_int::from(kind));
                    match which % 5 {
                        0 => {
                            let mut v = fmi2Status::fmi2OK;
                            fmi2GetStatus(c, kind, &mut v);
                        }
                        1 => {
                            let mut v = 0.0;
                            fmi2GetRealStatus(c, kind, &mut v);
                        }
                        2 => {
                            let mut v = 0;
                            fmi2GetIntegerStatus(c, kind, &mut v);
                        }
                        3 => {
                            let mut v = 0;
                            fmi2GetBooleanStatus(c, kind, &mut v);
                        }
                        _ => {
                            let mut v: fmi2String = null();
                            if fmi2GetStringStatus(c, kind, &mut v) == fmi2Status::fmi2OK {
                                assert!(!v.is_null());
                            }
                        }
                    }
                }
                Op::GetState { c, state, reuse } => {
                    let c = self.comp(c);
                    let i = state as usize % SLOTS;
                    if reuse || self.states[i].is_null() {
                        fmi2GetFMUstate(c, &mut self.states[i]);
                    } else {
                        let mut fresh: fmi2FMUstate = null_mut();
                        if fmi2GetFMUstate(c, &mut fresh) == fmi2Status::fmi2OK {
                            let mut old = std::mem::replace(&mut self.states[i], fresh);
                            let any = self.any_comp();
                            fmi2FreeFMUstate(any, &mut old);
                            if !old.is_null() {
                                // Not freed (the instance refused in its state): free with a
                                // fresh instance later.
                                self.leftover(old);
                            }
                        }
                    }
                }
                Op::SetState { c, state } => {
                    let c = self.comp(c);
                    let s = self.state(state);
                    fmi2SetFMUstate(c, s);
                }
                Op::FreeState { c, state } => {
                    let c = self.comp(c);
                    let i = state as usize % SLOTS;
                    fmi2FreeFMUstate(c, &mut self.states[i]);
                }
                Op::Serialize {
                    c,
                    state,
                    shrink,
                    grow,
                } => {
                    let c = self.comp(c);
                    let s = self.state(state);
                    let mut size = 0usize;
                    fmi2SerializedFMUstateSize(c, s, &mut size);
                    let size = (size + usize::from(grow)).saturating_sub(usize::from(shrink));
                    let mut buf = vec![0u8; size];
                    fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut c_char, size);
                }
                Op::Deserialize {
                    c,
                    blob,
                    into,
                    reuse,
                } => {
                    let bytes = match blob {
                        Blob::Bytes(b) => b,
                        Blob::Edited {
                            state,
                            edits,
                            truncate,
                            fix_crc,
                            fix_fingerprint,
                            swap_magic,
                        } => {
                            let st = self.states[state as usize % SLOTS];
                            let Some(mut b) = self.serialized(st) else {
                                return;
                            };
                            let n = b.len();
                            for (at, v) in edits {
                                if n > 4 {
                                    b[usize::from(at) % (n - 4)] = v;
                                }
                            }
                            if swap_magic && n >= 8 {
                                match &b[..8] {
                                    b"RVFMUST\0" => b[..8].copy_from_slice(b"RBFMUST\0"),
                                    b"RBFMUST\0" => b[..8].copy_from_slice(b"RVFMUST\0"),
                                    _ => {}
                                }
                            }
                            if fix_fingerprint {
                                repair_fingerprint(&mut b);
                            }
                            if fix_crc && n >= 4 {
                                let crc = crc32(&b[..n - 4]);
                                b[n - 4..].copy_from_slice(&crc.to_le_bytes());
                            }
                            if let Some(t) = truncate {
                                b.truncate(usize::from(t));
                            }
                            b
                        }
                    };
                    let c = self.comp(c);
                    let i = into as usize % SLOTS;
                    if reuse || self.states[i].is_null() {
                        fmi2DeSerializeFMUstate(
                            c,
                            bytes.as_ptr() as *const c_char,
                            bytes.len(),
                            &mut self.states[i],
                        );
                    } else {
                        let mut fresh: fmi2FMUstate = null_mut();
                        fmi2DeSerializeFMUstate(
                            c,
                            bytes.as_ptr() as *const c_char,
                            bytes.len(),
                            &mut fresh,
                        );
                        if !fresh.is_null() {
                            let old = std::mem::replace(&mut self.states[i], fresh);
                            self.leftover(old);
                        }
                    }
                }
                Op::SetTime { c, t } => {
                    fmi2SetTime(self.comp(c), t.get());
                }
                Op::SetStates {
                    c,
                    len,
                    vals,
                    null_array,
                } => {
                    let c = self.comp(c);
                    let n = self.me_len(c, len);
                    let x: Vec<f64> = (0..n)
                        .map(|i| vals.get(i % vals.len().max(1)).map_or(0.0, |v| v.get()))
                        .collect();
                    let p = if null_array { null() } else { x.as_ptr() };
                    fmi2SetContinuousStates(c, p, n);
                }
                Op::MeGet {
                    c,
                    which,
                    len,
                    null_array,
                } => {
                    let c = self.comp(c);
                    let n = self.me_len(c, len);
                    let mut v = vec![0.0; n];
                    let p = if null_array {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = match which % 4 {
                        0 => fmi2GetContinuousStates(c, p, n),
                        1 => fmi2GetDerivatives(c, p, n),
                        2 => fmi2GetNominalsOfContinuousStates(c, p, n),
                        _ => fmi2GetEventIndicators(c, p, n),
                    };
                    if s == fmi2Status::fmi2OK && !null_array {
                        // States are refused unless finite and overflowing derivatives fail,
                        // so what an accepted getter returns is finite.
                        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                            panic!("ME getter {} returned fmi2OK with [{i}] = {}", which % 4, v[i]);
                        }
                    }
                }
                Op::MeMode { c, which } => {
                    let c = self.comp(c);
                    match which % 4 {
                        0 => {
                            fmi2EnterEventMode(c);
                        }
                        1 => {
                            let mut info = fmi2EventInfo {
                                newDiscreteStatesNeeded: 0,
                                terminateSimulation: 0,
                                nominalsOfContinuousStatesChanged: 0,
                                valuesOfContinuousStatesChanged: 0,
                                nextEventTimeDefined: 0,
                                nextEventTime: 0.0,
                            };
                            fmi2NewDiscreteStates(c, &mut info);
                        }
                        2 => {
                            fmi2EnterContinuousTimeMode(c);
                        }
                        _ => {
                            let (mut e, mut t) = (0, 0);
                            fmi2CompletedIntegratorStep(c, 1, &mut e, &mut t);
                        }
                    }
                }
                Op::Directional {
                    c,
                    unknowns,
                    knowns,
                } => {
                    let u: Vec<u32> = unknowns.iter().map(|v| v.get()).collect();
                    let k: Vec<u32> = knowns.iter().map(|v| v.0.get()).collect();
                    let dk: Vec<f64> = knowns.iter().map(|v| v.1.get()).collect();
                    let mut du = vec![0.0; u.len()];
                    fmi2GetDirectionalDerivative(
                        self.comp(c),
                        u.as_ptr(),
                        u.len(),
                        k.as_ptr(),
                        k.len(),
                        dk.as_ptr(),
                        du.as_mut_ptr(),
                    );
                }
            }
        }
    }

    /// Frees a state that left its slot, with a fresh instance (allowed in every state but
    /// Fatal).
    fn leftover(&mut self, mut s: fmi2FMUstate) {
        if s.is_null() {
            return;
        }
        let guid = CString::new(GUID).unwrap();
        let cb = fmi2CallbackFunctions::NONE;
        // SAFETY: valid strings and callbacks; `s` is a live state of this harness.
        unsafe {
            let c = fmi2Instantiate(
                self.names[0].as_ptr(),
                fmi2Type::fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &cb,
                0,
                0,
            );
            assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2Status::fmi2OK);
            assert!(s.is_null());
            fmi2FreeInstance(c);
        }
    }

    fn finish(mut self) {
        for i in 0..SLOTS {
            let s = std::mem::replace(&mut self.states[i], null_mut());
            self.leftover(s);
        }
        for c in self.comps.iter_mut() {
            // SAFETY: live components of this harness (or NULL), freed once.
            unsafe { fmi2FreeInstance(*c) };
            *c = null_mut();
        }
    }
}

/// Recomputes the parameter fingerprint (bytes 32..40: FNV-1a 64 of the parameter block from
/// byte 44) of a serialized state of either model, if its parameter block is in the buffer.
/// RailBridge (`RBFMUST`): the block is 36 bytes. RailVehicle (`RVFMUST`): n_real (u32),
/// n_real × f64, n_int (u32), n_int × i32, spectrum length (u32), its bytes.
fn repair_fingerprint(b: &mut [u8]) {
    let u32_at = |b: &[u8], at: usize| -> Option<usize> {
        let w = b.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes(w.try_into().ok()?) as usize)
    };
    let end = match b.get(..8) {
        Some(b"RBFMUST\0") => Some(44 + 36),
        Some(b"RVFMUST\0") => (|| {
            let mut at = 44usize;
            let n_real = u32_at(b, at)?;
            at = at.checked_add(4)?.checked_add(n_real.checked_mul(8)?)?;
            let n_int = u32_at(b, at)?;
            at = at.checked_add(4)?.checked_add(n_int.checked_mul(4)?)?;
            let n_spec = u32_at(b, at)?;
            at.checked_add(4)?.checked_add(n_spec)
        })(),
        _ => None,
    };
    if let Some(end) = end.filter(|&e| e <= b.len()) {
        let f = fnv1a(&b[44..end]);
        b[32..40].copy_from_slice(&f.to_le_bytes());
    }
}

fuzz_target!(|ops: Vec<Op>| {
    let mut h = Harness {
        comps: [null_mut(); SLOTS],
        kinds: [Kind::Vehicle; SLOTS],
        states: [null_mut(); SLOTS],
        zeroed: Box::new([0u64; 512]),
        names: vec![CString::new("fuzz").unwrap(), CString::new("").unwrap()],
    };
    for op in ops.into_iter().take(64) {
        h.run(op);
    }
    h.finish();
});
