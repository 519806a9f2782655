//! The FMI 3.0 editions (target/fmu/fmi3/*.fmu) driven by the `fmi` crate (an importer we did
//! not write: its own schema parser, fmi-schema, and bindgen bindings, fmi-sys), checked against
//! the FMI 2.0 editions through the same crate and against RK4 of the Model Exchange
//! derivatives.
//!
//! The release used is fmi 0.5.0 (`fmi05` in Cargo.toml): 0.6.0 to 0.8.0, the newest, cannot
//! import an FMI 3.0 FMU whose `<Float64>` has a `unit` (or `displayUnit`, `nominal`,
//! `quantity`, `unbounded`, `relativeQuantity`): `fmi::import::from_path` returns
//! `Schema(XmlParse(UnknownField { name: "FmiFloat64", field: "unit" }))`, because the
//! `impl_float_type!` struct of fmi-schema 0.8.0 (src/fmi3/variable/mod.rs, line 247 on) is
//! `strict(unknown_attribute)` and has none of those attributes of the FMI 3.0 schema.
//!
//! What fmi 0.5.0 does not offer, and these tests therefore do not check: its FMI 3.0 instance
//! has no `fmi3GetOutputDerivatives` (0.6.0 to 0.8.0 have it), no `fmi3GetDirectionalDerivative`
//! or `fmi3GetAdjointDerivative` (no release from 0.5.0 to 0.8.0 has them for FMI 3.0), no
//! `fmi3GetNumberOfContinuousStates`, no FMU state; its schema drops `<Enumeration>` variables
//! and `<EnumerationType>` definitions without a word, so the enumerations are set below by
//! their value references and item values as our modelDescription.xml declares them (the 2.0
//! edition, read by the crate, confirms the references).

use fmi05::fmi2::import::Fmi2Import;
use fmi05::fmi2::instance::{CoSimulation as _, Common as _};
use fmi05::fmi3::import::Fmi3Import;
use fmi05::fmi3::instance::{InstanceCS, InstanceME};
use fmi05::fmi3::schema::{
    AbstractVariableTrait as _, ArrayableVariableTrait as _, Causality, Dimension,
};
use fmi05::fmi3::{
    CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _, ModelExchange as _,
};
use fmi05::traits::{FmiImport as _, FmiStatus as _};
use std::path::PathBuf;

#[path = "../../common/fmus.rs"]
mod fmus;

/// Where fmu-build wrote it: `$CARGO_TARGET_DIR/fmu/rel`, else the workspace's `target/fmu/rel`.
fn fmu_path(rel: &str) -> PathBuf {
    fmus::require(rel)
}

fn import3(model: &str) -> Fmi3Import {
    let import: Fmi3Import = fmi05::import::from_path(fmu_path(&format!("fmi3/{model}.fmu")))
        .expect("the fmi crate imports the FMI 3.0 FMU");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.model_name, model);
    let me = md.model_exchange.as_ref().expect("Model Exchange");
    let cs = md.co_simulation.as_ref().expect("Co-Simulation");
    assert_eq!(me.model_identifier, model);
    assert_eq!(cs.model_identifier, model);
    import
}

fn import2(model: &str) -> Fmi2Import {
    let import: Fmi2Import = fmi05::import::from_path(fmu_path(&format!("{model}.fmu")))
        .expect("the fmi crate imports the FMI 2.0 FMU");
    assert_eq!(import.model_description().fmi_version, "2.0");
    import
}

/// A variable of the 3.0 edition: name, value reference and number of elements (the product of
/// its `<Dimension start>`s, as the crate parsed them).
#[derive(Clone, Debug)]
struct Var {
    name: String,
    vr: u32,
    len: usize,
}

fn dims_len(dims: &[Dimension]) -> usize {
    dims.iter()
        .map(|d| d.start.expect("fixed dimensions only") as usize)
        .product()
}

fn var3(import: &Fmi3Import, name: &str) -> Var {
    let mv = &import.model_description().model_variables;
    let f = mv.float64.iter().find(|v| v.name() == name).map(|v| Var {
        name: v.name().to_owned(),
        vr: v.value_reference(),
        len: dims_len(v.dimensions()),
    });
    let b = || {
        mv.boolean.iter().find(|v| v.name() == name).map(|v| Var {
            name: v.name().to_owned(),
            vr: v.value_reference(),
            len: dims_len(v.dimensions()),
        })
    };
    f.or_else(b)
        .unwrap_or_else(|| panic!("no Float64 or Boolean variable {name}"))
}

/// Every Float64 output of the 3.0 edition, in the model description's order.
fn float64_outputs(import: &Fmi3Import) -> Vec<Var> {
    import
        .model_description()
        .model_variables
        .float64
        .iter()
        .filter(|v| v.causality() == Causality::Output)
        .map(|v| Var {
            name: v.name().to_owned(),
            vr: v.value_reference(),
            len: dims_len(v.dimensions()),
        })
        .collect()
}

/// The FMI 2.0 value references of a 3.0 variable: `name` for a scalar, `name[1]` ... `name[n]`
/// for an array (the 2.0 edition's structured names).
fn vrs2(import: &Fmi2Import, v: &Var) -> Vec<u32> {
    let md = import.model_description();
    let by_name = |n: &str| {
        md.model_variable_by_name(n)
            .unwrap_or_else(|_| panic!("2.0 edition has no {n}"))
            .value_reference
    };
    if v.len == 1 {
        vec![by_name(&v.name)]
    } else {
        (1..=v.len)
            .map(|j| by_name(&format!("{}[{j}]", v.name)))
            .collect()
    }
}

/// The enumerations of modelDescription/fmi3/RailVehicle/modelDescription.xml (value references
/// and the item values used here), which the crate's schema does not read.
const VR_TRACK_MODEL: u32 = 2000;
const VR_IRREGULARITY_SOURCE: u32 = 2001;
const VR_EQUIPMENT: u32 = 2003;
const VR_SPECTRUM: u32 = 3000;
/// TrackModel: rigid, elastic.
const RIGID: i64 = 1;
const ELASTIC: i64 = 2;
/// IrregularitySource: inputs, generator.
const GENERATOR: i64 = 1;
/// Spectrum item "seed001-poor" (in 2.0 the spectrum is a String, the item's name).
const SEED001_POOR: i64 = 4;

fn check_enum_vrs(i3: &Fmi3Import, i2: &Fmi2Import) {
    let md3 = i3.model_description();
    for (name, vr) in [
        ("track_model", VR_TRACK_MODEL),
        ("irregularity_source", VR_IRREGULARITY_SOURCE),
        ("equipment", VR_EQUIPMENT),
        ("spectrum", VR_SPECTRUM),
    ] {
        let v2 = i2
            .model_description()
            .model_variable_by_name(name)
            .expect("2.0 variable");
        assert_eq!(v2.value_reference, vr, "{name}");
        // The crate drops <Enumeration>; should it read them, it must find the same reference.
        if let Some(v3) = md3.model_variables.find_by_name(name) {
            assert_eq!(v3.value_reference(), vr, "{name}");
        }
    }
}

/// One configuration of the vehicle: the track model, the irregularity (harmonic inputs, or
/// the internal generator with a spectrum) and the suspended equipment, all enumerations.
#[derive(Clone, Copy, Debug)]
struct Ride {
    track_model: i64,
    /// The spectrum's item value (3.0) and name (2.0).
    generator: Option<(i64, &'static str)>,
    equipment: i64,
}

/// Harmonic track of wavelength `LAMBDA` and amplitude `AMP` under wheelset j at its position
/// x_wheelset[j] (read from the FMU at the communication point, so each wheelset sees it with
/// its own delay).
const LAMBDA: f64 = 7.0;
const AMP: f64 = 5e-4;

fn harmonic(x: &[f64]) -> Vec<f64> {
    x.iter()
        .map(|&x| AMP * (2.0 * std::f64::consts::PI * x / LAMBDA).sin())
        .collect()
}

/// Per communication point: every Float64 output (bits) and every Boolean output.
type Trace = Vec<(Vec<u64>, Vec<bool>)>;

const H: f64 = 1e-3;
const STEPS: usize = 2000;

fn step3(cs: &mut InstanceCS<'_>, t: f64, h: f64) {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
    cs.do_step(
        t,
        h,
        true,
        &mut event,
        &mut terminate,
        &mut early,
        &mut last,
    )
    .expect("fmi3DoStep");
    assert!(!event && !terminate && !early);
    assert_eq!(last, t + h, "lastSuccessfulTime");
}

fn ride_fmi3(import: &Fmi3Import, ride: Ride) -> (Trace, Vec<f64>) {
    let outs = float64_outputs(import);
    let out_vrs: Vec<u32> = outs.iter().map(|v| v.vr).collect();
    let n_out: usize = outs.iter().map(|v| v.len).sum();
    let (eta, xw, lost) = (
        var3(import, "eta"),
        var3(import, "x_wheelset"),
        var3(import, "contact_lost"),
    );
    assert_eq!((eta.vr, eta.len, xw.len, lost.len), (1, 4, 4, 4));
    let time = var3(import, "time");
    assert_eq!((time.vr, time.len), (0, 1));

    let mut cs = import
        .instantiate_cs("fmi3-cs", false, true, false, false, &[])
        .expect("instantiates CS");
    assert_eq!(cs.get_version(), "3.0");
    let src = if ride.generator.is_some() {
        GENERATOR
    } else {
        0
    };
    let enums = [VR_TRACK_MODEL, VR_IRREGULARITY_SOURCE, VR_EQUIPMENT];
    cs.set_int64(&enums, &[ride.track_model, src, ride.equipment])
        .ok()
        .expect("enumerations");
    if let Some((s, _)) = ride.generator {
        cs.set_int64(&[VR_SPECTRUM], &[s]).ok().expect("spectrum");
    }
    cs.enter_initialization_mode(None, 0.0, None).expect("init");
    let mut back = [0i64; 3];
    cs.get_int64(&enums, &mut back)
        .ok()
        .expect("enumerations read back");
    assert_eq!(back, [ride.track_model, src, ride.equipment]);
    cs.exit_initialization_mode().expect("exit init");

    let mut trace = Vec::with_capacity(STEPS);
    let mut y = vec![0.0; n_out];
    let mut b = [false; 4];
    let mut x = [0.0; 4];
    let mut t_fmu = [0.0];
    let mut etas = Vec::with_capacity(4 * STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        cs.get_float64(&[xw.vr], &mut x).ok().expect("x_wheelset");
        let u = harmonic(&x);
        etas.extend_from_slice(&u);
        cs.set_float64(&[eta.vr], &u).ok().expect("eta array");
        step3(&mut cs, t, H);
        cs.get_float64(&[time.vr], &mut t_fmu).ok().expect("time");
        assert_eq!(t_fmu[0], t + H, "time after step {k}");
        cs.get_float64(&out_vrs, &mut y).ok().expect("outputs");
        cs.get_boolean(&[lost.vr], &mut b)
            .ok()
            .expect("contact_lost");
        assert!(y.iter().all(|v| v.is_finite()));
        trace.push((y.iter().map(|v| v.to_bits()).collect(), b.to_vec()));
    }
    cs.terminate().expect("terminate");
    (trace, etas)
}

fn ride_fmi2(i2: &Fmi2Import, i3: &Fmi3Import, ride: Ride) -> (Trace, Vec<f64>) {
    let md = i2.model_description();
    let vr = |n: &str| md.model_variable_by_name(n).expect(n).value_reference;
    let out_vrs: Vec<u32> = float64_outputs(i3)
        .iter()
        .flat_map(|v| vrs2(i2, v))
        .collect();
    let eta = vrs2(i2, &var3(i3, "eta"));
    let xw = vrs2(i2, &var3(i3, "x_wheelset"));
    let lost = vrs2(i2, &var3(i3, "contact_lost"));

    let mut cs = i2
        .instantiate_cs("fmi2-cs", false, true)
        .expect("instantiates CS");
    cs.setup_experiment(None, 0.0, None).expect("setup");
    // In 2.0 the same enumerations are Integers, the spectrum a String (the item's name).
    cs.set_integer(
        &[
            vr("track_model"),
            vr("irregularity_source"),
            vr("equipment"),
        ],
        &[
            ride.track_model as i32,
            if ride.generator.is_some() {
                GENERATOR as i32
            } else {
                0
            },
            ride.equipment as i32,
        ],
    )
    .expect("integers");
    if let Some((_, name)) = ride.generator {
        cs.set_string(&[vr("spectrum")], &[std::ffi::CString::new(name).unwrap()])
            .expect("spectrum");
    }
    cs.enter_initialization_mode().expect("init");
    cs.exit_initialization_mode().expect("exit init");

    let mut trace = Vec::with_capacity(STEPS);
    let mut y = vec![0.0; out_vrs.len()];
    let mut b = [0; 4];
    let mut x = [0.0; 4];
    let mut etas = Vec::with_capacity(4 * STEPS);
    for k in 0..STEPS {
        cs.get_real(&xw, &mut x).expect("x_wheelset");
        let u = harmonic(&x);
        etas.extend_from_slice(&u);
        cs.set_real(&eta, &u).expect("eta[j]");
        cs.do_step(k as f64 * H, H, true).expect("step");
        cs.get_real(&out_vrs, &mut y).expect("outputs");
        cs.get_boolean(&lost, &mut b).expect("contact_lost");
        trace.push((
            y.iter().map(|v| v.to_bits()).collect(),
            b.iter().map(|&v| v != 0).collect(),
        ));
    }
    cs.terminate().expect("terminate");
    (trace, etas)
}

/// (a) A ride through the FMI 3.0 Co-Simulation edition equals the same ride through the FMI 2.0
/// edition, both through the same crate, bit for bit: every Float64 output (63 values, the
/// arrays element by element) and `contact_lost` after each of 2000 steps of 1 ms, on the rigid
/// and the elastic track under a harmonic track (inputs held over the step, no input
/// derivatives in 2.0), and with the internal generator (spectrum and equipment set as 3.0
/// enumerations, in 2.0 as a String and an Integer).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi3_co_simulation_equals_fmi2_bit_for_bit() {
    let i3 = import3("RailVehicle");
    let i2 = import2("RailVehicle");
    check_enum_vrs(&i3, &i2);
    let n_out: usize = float64_outputs(&i3).iter().map(|v| v.len).sum();
    assert_eq!(n_out, 63, "Float64 outputs, array elements counted");
    let i_ze = float64_outputs(&i3)
        .iter()
        .take_while(|v| v.name != "z_e")
        .map(|v| v.len)
        .sum::<usize>();
    let rides = [
        Ride {
            track_model: RIGID,
            generator: None,
            equipment: 0,
        },
        Ride {
            track_model: ELASTIC,
            generator: None,
            equipment: 2,
        },
        Ride {
            track_model: ELASTIC,
            generator: Some((SEED001_POOR, "seed001-poor")),
            equipment: 1,
        },
    ];
    let mut traces = Vec::new();
    for ride in rides {
        let (t3, eta3) = ride_fmi3(&i3, ride);
        let (t2, eta2) = ride_fmi2(&i2, &i3, ride);
        let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&eta3), bits(&eta2), "{ride:?}: the same inputs");
        for (k, (a, b)) in t3.iter().zip(&t2).enumerate() {
            assert_eq!(a, b, "{ride:?}: step {k}");
        }
        // Not a trivial ride: the carbody moves (acc_centre is the first output).
        let rms = (t3
            .iter()
            .map(|(y, _)| f64::from_bits(y[0]).powi(2))
            .sum::<f64>()
            / STEPS as f64)
            .sqrt();
        assert!(rms > 1e-3, "{ride:?}: rms acc_centre {rms}");
        // The equipment enumeration took effect: z_e moves on elastic mounts only.
        let z_e = t3
            .iter()
            .map(|(y, _)| f64::from_bits(y[i_ze]).abs())
            .fold(0.0, f64::max);
        assert_eq!(z_e > 0.0, ride.equipment == 2, "{ride:?}: max |z_e| {z_e}");
        eprintln!("{ride:?}: {STEPS} steps bit-identical, rms acc_centre {rms:.3e} m/s²");
        traces.push(t3);
    }
    // The spectrum enumeration took effect: the generator's ride differs from the same ride
    // with the default spectrum (ore-b176-low).
    let default_spectrum = ride_fmi3(
        &i3,
        Ride {
            generator: Some((1, "ore-b176-low")),
            ..rides[2]
        },
    )
    .0;
    assert_ne!(default_spectrum, traces[2]);
}

/// The continuous states of the 3.0 edition in Model Exchange's order: the `derivative`
/// attribute of each `<ContinuousStateDerivative>` of the crate's model structure.
fn state_vars(import: &Fmi3Import) -> Vec<Var> {
    let md = import.model_description();
    let floats = &md.model_variables.float64;
    md.model_structure
        .continuous_state_derivative
        .iter()
        .map(|u| {
            let der = floats
                .iter()
                .find(|f| f.value_reference() == u.value_reference)
                .expect("derivative variable");
            let state = der.derivative().expect("derivative of a state");
            let s = floats
                .iter()
                .find(|f| f.value_reference() == state)
                .expect("state variable");
            Var {
                name: s.name().to_owned(),
                vr: state,
                len: dims_len(s.dimensions()),
            }
        })
        .collect()
}

/// An ME instance of the vehicle on the rigid track in continuous-time mode at t = 0.
fn me_instance<'a>(import: &'a Fmi3Import, name: &str) -> InstanceME<'a> {
    let mut me = import.instantiate_me(name, false, true).expect("ME");
    me.set_int64(&[VR_TRACK_MODEL], &[RIGID])
        .ok()
        .expect("track_model");
    me.enter_initialization_mode(None, 0.0, None).expect("init");
    me.exit_initialization_mode().expect("exit init");
    let (mut update, mut terminate, mut nominals, mut values, mut next) =
        (true, true, true, true, Some(0.0));
    me.update_discrete_states(
        &mut update,
        &mut terminate,
        &mut nominals,
        &mut values,
        &mut next,
    )
    .expect("event iteration");
    assert!(!update && !terminate && next.is_none());
    me.enter_continuous_time_mode()
        .expect("continuous-time mode");
    me
}

/// One classical RK4 step of x' = f(t, x) under held inputs, f evaluated through the crate:
/// fmi3SetTime, fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives.
fn rk4_step(me: &mut InstanceME<'_>, t: f64, h: f64, x: &mut [f64]) {
    let n = x.len();
    let mut f = |t: f64, x: &[f64]| {
        let mut d = vec![0.0; n];
        me.set_time(t).expect("time");
        me.set_continuous_states(x).expect("states");
        me.get_continuous_state_derivatives(&mut d)
            .expect("derivatives");
        d
    };
    let axpy =
        |a: f64, k: &[f64]| -> Vec<f64> { x.iter().zip(k).map(|(x, k)| x + a * k).collect() };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &axpy(0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &axpy(0.5 * h, &k2));
    let k4 = f(t + h, &axpy(h, &k3));
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The spectral radius of the state matrix A, by power iteration through the crate: the model
/// is linear, so A·v = f(x + v) − f(x) at the same time and inputs (v scaled to 1e-3, the
/// states' magnitude). The mean log growth over 400 products converges to log ρ(A), also for
/// a complex pair of eigenvalues.
fn spectral_radius(me: &mut InstanceME<'_>, n: usize) -> f64 {
    let mut f0 = vec![0.0; n];
    me.set_time(0.0).expect("time");
    me.set_continuous_states(&vec![0.0; n]).expect("states");
    me.get_continuous_state_derivatives(&mut f0)
        .expect("derivatives");
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.37).sin()).collect();
    let (mut log_growth, iters) = (0.0, 400);
    for _ in 0..iters {
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        v.iter_mut().for_each(|a| *a *= 1e-3 / norm);
        let mut fv = vec![0.0; n];
        me.set_continuous_states(&v).expect("states");
        me.get_continuous_state_derivatives(&mut fv)
            .expect("derivatives");
        let av: Vec<f64> = fv.iter().zip(&f0).map(|(a, b)| a - b).collect();
        log_growth += (av.iter().map(|a| a * a).sum::<f64>().sqrt() / 1e-3).ln();
        v = av;
    }
    (log_growth / iters as f64).exp()
}

/// (b) Model Exchange through the crate: RK4 of fmi3GetContinuousStateDerivatives, with the
/// inputs (a harmonic track, eta from x_wheelset) held over each 1 ms communication step as
/// Co-Simulation holds them, reproduces the Co-Simulation edition's exact steps on the rigid
/// track: all 48 states (read from CS as its position outputs and v_state locals) after each of
/// 100 steps.
///
/// Tolerance: RK4's global error at step h over T, relative to a state's amplitude, is about
/// T·ρ·(hρ)⁴/120 (local error h⁵x⁽⁵⁾/5! with |x⁽⁵⁾| ≤ ρ⁵|x| for the fastest mode, summed over T/h
/// steps), ρ = ρ(A) measured through the crate; asserted with a factor 4 for the mixed units of
/// the state vector. That the difference is RK4's truncation error and nothing else (an input,
/// time or ordering mismatch would not shrink with h) is checked by halving h: the error must
/// fall by 2⁴ = 16 (asserted 13–19).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi3_model_exchange_rk4_reaches_the_co_simulation_step() {
    let import = import3("RailVehicle");
    let states = state_vars(&import);
    let nx: usize = states.iter().map(|v| v.len).sum();
    assert_eq!(nx, 48);
    let state_vrs: Vec<u32> = states.iter().map(|v| v.vr).collect();
    let (eta, xw) = (var3(&import, "eta"), var3(&import, "x_wheelset"));

    let mut cs = import
        .instantiate_cs("cs", false, true, false, false, &[])
        .expect("CS");
    cs.set_int64(&[VR_TRACK_MODEL], &[RIGID])
        .ok()
        .expect("track_model");
    cs.enter_initialization_mode(None, 0.0, None).expect("init");
    cs.exit_initialization_mode().expect("exit init");

    // Substeps per communication step of the two ME runs: h = H/M and h/2.
    const M: usize = 2;
    let m = [M, 2 * M];
    let mut me = [me_instance(&import, "me-h"), me_instance(&import, "me-h/2")];
    let mut nominal = vec![0.0; nx];
    me[0]
        .get_nominals_of_continuous_states(&mut nominal)
        .expect("nominals");
    assert!(nominal.iter().all(|&v| v > 0.0));
    let mut x: Vec<Vec<f64>> = me
        .iter_mut()
        .map(|me| {
            let mut x = vec![0.0; nx];
            me.get_continuous_states(&mut x).expect("states");
            x
        })
        .collect();
    let rho = spectral_radius(&mut me_instance(&import, "me-rho"), nx);

    const N: usize = 100;
    let mut want = vec![0.0; nx];
    let mut w = [0.0; 4];
    let mut trace_cs = Vec::with_capacity(N);
    let mut trace_me = [Vec::with_capacity(N), Vec::with_capacity(N)];
    for k in 0..N {
        let t = k as f64 * H;
        cs.get_float64(&[xw.vr], &mut w).ok().expect("x_wheelset");
        let u = harmonic(&w);
        cs.set_float64(&[eta.vr], &u).ok().expect("eta");
        step3(&mut cs, t, H);
        cs.get_float64(&state_vrs, &mut want)
            .ok()
            .expect("CS states");
        trace_cs.push(want.clone());
        for r in 0..2 {
            me[r].set_float64(&[eta.vr], &u).ok().expect("eta (ME)");
            let h = H / m[r] as f64;
            for s in 0..m[r] {
                rk4_step(&mut me[r], t + s as f64 * h, h, &mut x[r]);
            }
            trace_me[r].push(x[r].clone());
        }
    }
    // Each state's amplitude over the run; the states of DOF the rigid track does not have
    // (wheelsets, rail, longitudinal, equipment, T_3) stay exactly 0 in both.
    let amp: Vec<f64> = (0..nx)
        .map(|i| trace_cs.iter().map(|x| x[i].abs()).fold(0.0, f64::max))
        .collect();
    let live = amp.iter().filter(|&&a| a > 0.0).count();
    assert_eq!(live, 14, "7 DOF on the rigid track, position and velocity");
    let err = |r: usize| {
        let mut e: f64 = 0.0;
        for (xs, xm) in trace_cs.iter().zip(&trace_me[r]) {
            for i in 0..nx {
                if amp[i] == 0.0 {
                    assert_eq!(xm[i], 0.0, "state {} of an absent DOF", states[i].name);
                } else {
                    e = e.max((xm[i] - xs[i]).abs() / amp[i]);
                }
            }
        }
        e
    };
    let (e_h, e_h2) = (err(0), err(1));
    let h = H / M as f64;
    let t_end = N as f64 * H;
    let bound = t_end * rho * (h * rho).powi(4) / 120.0;
    let ratio = e_h / e_h2;
    eprintln!(
        "ME RK4 vs CS, rigid track: rho(A) = {rho:.1}/s; h = {h:.1e} s: error {e_h:.2e} \
         (a priori {bound:.2e}); h/2: {e_h2:.2e}; ratio {ratio:.2}"
    );
    assert!(e_h <= 4.0 * bound, "{e_h:.2e} > 4 × {bound:.2e}");
    assert!((13.0..19.0).contains(&ratio), "RK4's order: ratio {ratio}");
    // The outputs at the state reached (h/2): ME's equal CS's within the bound at h.
    let outs = [var3(&import, "acc_centre"), var3(&import, "z_c")];
    let ovrs: Vec<u32> = outs.iter().map(|v| v.vr).collect();
    let (mut y_cs, mut y_me) = ([0.0; 2], [0.0; 2]);
    cs.get_float64(&ovrs, &mut y_cs).ok().expect("CS outputs");
    me[1].set_time(t_end).expect("time");
    me[1].set_continuous_states(&x[1]).expect("states");
    me[1]
        .get_float64(&ovrs, &mut y_me)
        .ok()
        .expect("ME outputs");
    for i in 0..2 {
        let rel = (y_me[i] - y_cs[i]).abs() / y_cs[i].abs();
        eprintln!(
            "{}: ME {:.6e}, CS {:.6e}, rel {rel:.1e}",
            outs[i].name, y_me[i], y_cs[i]
        );
        assert!(rel < bound, "{}: {rel:.2e} > {bound:.2e}", outs[i].name);
    }
}

/// The bridge's FMI 3.0 Co-Simulation edition equals its FMI 2.0 edition bit for bit through
/// the crate: four axle loads crossing the span (the arrays force and x_load of 64 loads in,
/// the default n_loads = 4 of them active; rail_z out),
/// every Float64 output and the 100 modal coordinates q after each of 800 steps of 1 ms.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi3_bridge_co_simulation_equals_fmi2_bit_for_bit() {
    let i3 = import3("RailBridge");
    let i2 = import2("RailBridge");
    let mut outs = float64_outputs(&i3);
    let q = var3(&i3, "q");
    assert_eq!(q.len, 100);
    outs.push(q);
    let v3: Vec<u32> = outs.iter().map(|v| v.vr).collect();
    let v2: Vec<u32> = outs.iter().flat_map(|v| vrs2(&i2, v)).collect();
    // Where z_midspan sits in the flattened values.
    let mid = outs
        .iter()
        .take_while(|v| v.name != "z_midspan")
        .map(|v| v.len)
        .sum::<usize>();
    let (force, x_load) = (var3(&i3, "force"), var3(&i3, "x_load"));
    // Arrays of 64 loads, of which the default n_loads = 4 act.
    assert_eq!((force.len, x_load.len), (64, 64));
    let (f2, x2) = (vrs2(&i2, &force), vrs2(&i2, &x_load));

    let mut cs3 = i3
        .instantiate_cs("fmi3-bridge", false, true, false, false, &[])
        .expect("CS 3.0");
    cs3.enter_initialization_mode(None, 0.0, None)
        .expect("init");
    cs3.exit_initialization_mode().expect("exit");
    let mut cs2 = i2
        .instantiate_cs("fmi2-bridge", false, true)
        .expect("CS 2.0");
    cs2.setup_experiment(None, 0.0, None).expect("setup");
    cs2.enter_initialization_mode().expect("init");
    cs2.exit_initialization_mode().expect("exit");

    let (speed, axles) = (40.0, [0.0, 2.56, 19.0, 21.56]);
    let (mut y3, mut y2) = (vec![0.0; v2.len()], vec![0.0; v2.len()]);
    let mut peak: f64 = 0.0;
    for k in 0..800 {
        let t = k as f64 * H;
        // The 60 inactive loads: a weight far off the span (they must act on nothing).
        let x: Vec<f64> = (0..force.len)
            .map(|j| axles.get(j).map_or(-50.0, |s| speed * t - 1.0 - s))
            .collect();
        let f: Vec<f64> = (0..force.len)
            .map(|j| {
                if j < axles.len() {
                    1.1e5 + 5e3 * (30.0 * t + j as f64).sin()
                } else {
                    1e5
                }
            })
            .collect();
        cs3.set_float64(&[force.vr, x_load.vr], &[f.clone(), x.clone()].concat())
            .ok()
            .expect("arrays in");
        cs2.set_real(&[f2.clone(), x2.clone()].concat(), &[f, x].concat())
            .expect("scalars in");
        step3(&mut cs3, t, H);
        cs2.do_step(t, H, true).expect("step 2.0");
        cs3.get_float64(&v3, &mut y3).ok().expect("out 3.0");
        cs2.get_real(&v2, &mut y2).expect("out 2.0");
        for (i, (a, b)) in y3.iter().zip(&y2).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "step {k}, value {i}");
        }
        peak = peak.max(y3[mid].abs());
    }
    eprintln!("bridge: 800 steps bit-identical, peak |z_midspan| {peak:.3e} m");
    assert!(peak > 1e-4, "the deck deflects: {peak}");
}
