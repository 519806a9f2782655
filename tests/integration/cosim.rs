//! The vehicle FMU (external track) coupled with the bridge FMU through the project's
//! co-simulation master (`fmi_harness::cosim`), against the vehicle alone and against the
//! monolithic reference `railvib::bridge::coupled::monolithic_passage`.
//!
//! Needs target/fmu/RailVehicle.fmu and RailBridge.fmu (scripts/test.sh builds them first).
//! `cargo test --release --test integration cosim:: -- --nocapture` prints the error and order tables.

use crate::common;
use common::{bridge_fmu, fmu, railvib};
use fmi_harness::cosim::{
    cosimulate, Component, Connection, CosimOptions, CosimResult, Extrapolation, Scheme,
};
use fmi_harness::{simulate, Fmu, HarnessError, SimulationOptions, StartValue};
use railvib::bridge::coupled::{monolithic_passage, Passage, PassageSpec};
use railvib::bridge::BridgeParams;
use railvib::params::Params;

const SPEED: f64 = 200.0 / 3.6;
const X_START: f64 = -1.0;

fn connections() -> Vec<Connection> {
    railvib::bridge::system::connections()
        .into_iter()
        .map(|l| {
            Connection::new(
                format!("{}.{}", l.from.0, l.from.1),
                format!("{}.{}", l.to.0, l.to.1),
            )
        })
        .collect()
}

fn vehicle_parameters(extra: &[(&str, StartValue)]) -> Vec<(String, StartValue)> {
    let mut v = vec![
        ("track_model".to_string(), StartValue::Integer(5)),
        ("speed".to_string(), StartValue::Real(SPEED)),
        ("x_start".to_string(), StartValue::Real(X_START)),
    ];
    v.extend(extra.iter().map(|(n, x)| (n.to_string(), x.clone())));
    v
}

fn bridge_parameters(b: &BridgeParams) -> Vec<(String, StartValue)> {
    vec![
        ("L".into(), StartValue::Real(b.l)),
        ("EI".into(), StartValue::Real(b.ei)),
        ("mu".into(), StartValue::Real(b.mu)),
        ("zeta".into(), StartValue::Real(b.zeta)),
        ("n_modes".into(), StartValue::Integer(b.n_modes as i32)),
    ]
}

const RECORDED: [&str; 7] = [
    "bridge.z_midspan",
    "vehicle.acc_centre",
    "vehicle.acc_bogie1",
    "vehicle.acc_bogie2",
    "vehicle.wheel_load[1]",
    "vehicle.wheel_load[4]",
    "bridge.rail_z[1]",
];

/// End time of every passage here: the last wheelset leaves the span, +0.5 s, rounded up to
/// a whole number of 4 ms steps (so every step size below lands on it).
fn t_end(b: &BridgeParams) -> f64 {
    let s = Params::default().wheelset_positions();
    let t = (b.l + s[0] - s[3] - X_START) / SPEED + 0.5;
    (t / 4e-3).ceil() * 4e-3
}

#[allow(clippy::too_many_arguments)]
fn passage(
    vehicle: &Fmu,
    bridge: &Fmu,
    b: &BridgeParams,
    vehicle_extra: &[(&str, StartValue)],
    scheme: Scheme,
    extrapolation: Extrapolation,
    bridge_first: bool,
    h: f64,
    t_end: f64,
) -> Result<CosimResult, HarnessError> {
    let mut components = [
        Component {
            name: "vehicle".into(),
            fmu: vehicle,
            parameters: vehicle_parameters(vehicle_extra),
        },
        Component {
            name: "bridge".into(),
            fmu: bridge,
            parameters: bridge_parameters(b),
        },
    ];
    if bridge_first {
        // Gauss–Seidel order: the bridge steps first, the vehicle gets its fresh outputs.
        components.reverse();
    }
    let options = CosimOptions {
        stop_time: t_end,
        step_size: h,
        scheme,
        extrapolation,
        outputs: RECORDED.iter().map(|s| s.to_string()).collect(),
        ..CosimOptions::default()
    };
    cosimulate(&components, &connections(), &options)
}

fn peak(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// max_k |a(t_k) − r(t_k)| / max |r|, where `r` is sampled `stride` times as finely.
fn rel_error(a: &[f64], r: &[f64], stride: usize) -> f64 {
    let err = a
        .iter()
        .enumerate()
        .fold(0.0f64, |m, (k, x)| m.max((x - r[k * stride]).abs()));
    err / peak(r)
}

/// The monolithic reference sampled every `dt` (RK4 at 20 µs).
fn reference(b: &BridgeParams, dt: f64, t_end: f64) -> Passage {
    let spec = PassageSpec {
        speed: SPEED,
        x_start: X_START,
        t_end,
        dt_out: dt,
        substeps: (dt / 2e-5).round() as usize,
    };
    monolithic_passage(&Params::default(), b, &spec).expect("the reference runs")
}

/// Scheme, extrapolation, and for Gauss–Seidel whether the bridge steps first.
const SCHEMES: [(Scheme, Extrapolation, bool); 6] = [
    (Scheme::Jacobi, Extrapolation::None, false),
    (Scheme::Jacobi, Extrapolation::Linear, false),
    (Scheme::GaussSeidel, Extrapolation::None, false),
    (Scheme::GaussSeidel, Extrapolation::Linear, false),
    (Scheme::GaussSeidel, Extrapolation::None, true),
    (Scheme::GaussSeidel, Extrapolation::Linear, true),
];

/// (a) A very stiff bridge: the vehicle rides as on a rigid rail. Its accelerations and wheel
/// loads equal the vehicle FMU alone in track_model 5 (rail_z = 0), both over the same
/// internally generated irregularity; the bridge's influence falls as its compliance, 1/EI.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_very_stiff_bridge_gives_the_vehicle_on_a_rigid_rail() {
    let (vehicle, bridge) = (fmu(), bridge_fmu());
    let b0 = BridgeParams::default();
    let t = t_end(&b0);
    let h = 1e-3;
    let irregular = [
        ("irregularity_source", StartValue::Integer(1)),
        ("seed", StartValue::Integer(11)),
    ];
    let names = [
        "acc_centre",
        "acc_bogie1",
        "acc_bogie2",
        "wheel_load[1]",
        "wheel_load[4]",
    ];
    let alone_opts = SimulationOptions {
        start_time: Some(0.0),
        stop_time: Some(t),
        step_size: Some(h),
        start_values: vehicle_parameters(&irregular),
        outputs: names.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    let alone = simulate(&vehicle, &alone_opts).unwrap();
    let run = |factor: f64| {
        let b = BridgeParams {
            ei: b0.ei * factor,
            ..b0.clone()
        };
        passage(
            &vehicle,
            &bridge,
            &b,
            &irregular,
            Scheme::GaussSeidel,
            Extrapolation::Linear,
            true,
            h,
            t,
        )
        .unwrap()
    };
    let normal = run(1.0);
    println!("(a) max |co-simulated − vehicle alone on rail_z = 0| (same irregularity), h = 1 ms:");
    println!(
        "{:<14} {:>11} {:>11} {:>11} {:>11}",
        "output", "scale", "EI × 1", "EI × 1e6", "EI × 1e9"
    );
    let diff = |r: &CosimResult, name: &str| {
        let a = alone.column(name).unwrap();
        let c = r.column(&format!("vehicle.{name}")).unwrap();
        assert_eq!(a.len(), c.len());
        c.iter()
            .zip(a)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    };
    let stiff: Vec<(f64, CosimResult)> = [1e6, 1e9].iter().map(|&f| (f, run(f))).collect();
    for name in names {
        let a = alone.column(name).unwrap();
        // accelerations: their peak; wheel loads: the static load
        let scale = if name.starts_with("wheel_load") {
            a[0]
        } else {
            peak(a)
        };
        let dn = diff(&normal, name);
        let d: Vec<f64> = stiff.iter().map(|(_, r)| diff(r, name)).collect();
        println!(
            "{name:<14} {scale:>11.4e} {:>11.3e} {:>11.3e} {:>11.3e}",
            dn / scale,
            d[0] / scale,
            d[1] / scale
        );
        // the normal bridge matters (as much as the irregularity) ...
        assert!(dn > 1e-1 * scale, "{name}");
        // ... a stiff one does not, and its influence falls as 1/EI
        let ratio = d[1] / d[0];
        assert!((0.5e-3..2e-3).contains(&ratio), "{name}: {ratio:e}");
        let bound = if name.starts_with("wheel_load") {
            1e-6
        } else {
            1e-8
        };
        assert!(d[1] < bound * scale, "{name}: {:e}", d[1] / scale);
    }
    let z = |r: &CosimResult| peak(r.column("bridge.z_midspan").unwrap());
    println!(
        "peak midspan deflection: {:.4e} m (EI × 1), {:.4e} m (× 1e6), {:.4e} m (× 1e9)",
        z(&normal),
        z(&stiff[0].1),
        z(&stiff[1].1)
    );
    assert!(
        z(&normal) > 1e-3,
        "the normal bridge deflects by millimetres"
    );
    for (f, r) in &stiff {
        // quasi-static: the static deflection scaled by 1/EI (the normal bridge has dynamic
        // amplification on top)
        assert!(z(r) < 1.5 / f * z(&normal) && z(r) > 0.5 / f * z(&normal));
    }
}

/// One co-simulated passage against the reference.
struct Row {
    scheme: Scheme,
    ex: Extrapolation,
    bridge_first: bool,
    h: f64,
    ez: f64,
    ea: f64,
    eq: f64,
    warnings: usize,
}

/// (b) + (c) Co-simulated passages against the monolithic reference: the error at 1 ms for
/// the four scheme × extrapolation combinations, and its order as the step halves.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn b_c_passage_matches_the_monolithic_reference_with_the_schemes_order() {
    let (vehicle, bridge) = (fmu(), bridge_fmu());
    let b = BridgeParams::default();
    let t = t_end(&b);
    // every step a power-of-two multiple of the finest, so one reference serves all
    let steps = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5];
    let finest = *steps.last().unwrap();
    let r = reference(&b, finest, t);
    let mut rows = Vec::new();
    for (scheme, ex, bridge_first) in SCHEMES {
        for &h in &steps {
            let stride = (h / finest).round() as usize;
            let res = passage(&vehicle, &bridge, &b, &[], scheme, ex, bridge_first, h, t).unwrap();
            for (k, &tk) in res.time.iter().enumerate() {
                assert!((tk - r.time[k * stride]).abs() < 1e-9);
            }
            let ez = rel_error(
                res.column("bridge.z_midspan").unwrap(),
                &r.z_midspan,
                stride,
            );
            let ea = rel_error(
                res.column("vehicle.acc_centre").unwrap(),
                &r.acc_centre,
                stride,
            );
            let q1 = res.column("vehicle.wheel_load[1]").unwrap();
            let eq = q1.iter().enumerate().fold(0.0f64, |m, (k, q)| {
                m.max((q - r.wheel_load[k * stride][0]).abs())
            }) / r.wheel_load[0][0];
            rows.push(Row {
                scheme,
                ex,
                bridge_first,
                h,
                ez,
                ea,
                eq,
                warnings: res.warnings.len(),
            });
        }
    }
    println!(
        "(b, c) e = max |co-simulation − monolithic| / monolithic peak (peaks: z_midspan \
         {:.4e} m, acc_centre {:.4e} m/s²); e(Q1): wheel load 1, relative to its static load;\n\
         p = ln(e(h_prev)/e(h)) / ln(h_prev/h), the observed order",
        peak(&r.z_midspan),
        peak(&r.acc_centre)
    );
    println!(
        "{:<13} {:<7} {:>7} {:>11} {:>6} {:>11} {:>6} {:>10} {:>5}",
        "scheme", "extrap", "h [ms]", "e(z_mid)", "p", "e(acc_c)", "p", "e(Q1)", "warn"
    );
    for (i, row) in rows.iter().enumerate() {
        let prev = (i > 0
            && rows[i - 1].scheme == row.scheme
            && rows[i - 1].ex == row.ex
            && rows[i - 1].bridge_first == row.bridge_first)
            .then(|| &rows[i - 1]);
        let (pz, pa) = prev
            .map(|p| {
                let l = (p.h / row.h).ln();
                ((p.ez / row.ez).ln() / l, (p.ea / row.ea).ln() / l)
            })
            .unwrap_or((f64::NAN, f64::NAN));
        println!(
            "{:<13} {:<7} {:>7.4} {:>11.3e} {pz:>6.2} {:>11.3e} {pa:>6.2} {:>10.2e} {:>5}",
            match (row.scheme, row.bridge_first) {
                (Scheme::GaussSeidel, true) => "gs-bridge",
                (Scheme::GaussSeidel, false) => "gs-vehicle",
                _ => row.scheme.name(),
            },
            row.ex.name(),
            row.h * 1e3,
            row.ez,
            row.ea,
            row.eq,
            row.warnings
        );
    }
    let get_ordered = |scheme: Scheme, ex: Extrapolation, bridge_first: bool, h: f64| {
        rows.iter()
            .find(|r| {
                r.scheme == scheme && r.ex == ex && r.bridge_first == bridge_first && r.h == h
            })
            .unwrap()
    };
    let get = |scheme: Scheme, ex: Extrapolation, h: f64| get_ordered(scheme, ex, false, h);
    let order = |scheme, ex, h: f64| {
        let (c, f) = (get(scheme, ex, 2.0 * h), get(scheme, ex, h));
        ((c.ez / f.ez).log2(), (c.ea / f.ea).log2())
    };
    use Extrapolation::{Linear, None as Held};
    use Scheme::{GaussSeidel as Gs, Jacobi};
    // (b) h = 1 ms. Gauss–Seidel with linear extrapolation, the recommended coupling: within
    // 2.5 % of the monolithic peak (z_midspan) and 4 % (acc_centre).
    let r = get(Gs, Linear, 1e-3);
    assert!(
        r.ez < 2.5e-2 && r.ea < 4e-2,
        "GS/linear 1 ms: {:e} {:e}",
        r.ez,
        r.ea
    );
    // Gauss–Seidel with the bridge first (the vehicle, whose stiff contact turns any error of
    // the rail position into a force, gets the bridge's fresh outputs and interpolates them;
    // the massive bridge gets the extrapolated forces): 0.5 % / 0.8 % at 1 ms, several times
    // better than with the vehicle first, and second order from 1 ms on — the wheel loads
    // too (with the vehicle first they converge at first order only).
    let bf = get_ordered(Gs, Linear, true, 1e-3);
    assert!(
        bf.ez < 5e-3 && bf.ea < 8e-3 && bf.warnings == 0,
        "GS bridge-first/linear 1 ms: {:e} {:e}",
        bf.ez,
        bf.ea
    );
    assert!(bf.ez < r.ez / 3.0 && bf.ea < r.ea / 3.0);
    for h in [5e-4, 2.5e-4, 1e-4 / 2.0] {
        let (c, f) = (
            get_ordered(Gs, Linear, true, 2.0 * h),
            get_ordered(Gs, Linear, true, h),
        );
        let (pz, pa, pq) = (
            (c.ez / f.ez).log2(),
            (c.ea / f.ea).log2(),
            (c.eq / f.eq).log2(),
        );
        assert!(
            (1.6..2.4).contains(&pz) && (1.6..2.4).contains(&pa) && (1.6..2.6).contains(&pq),
            "GS bridge-first/linear to {h}: p = {pz:.2}, {pa:.2}, {pq:.2}"
        );
    }
    assert!(get_ordered(Gs, Linear, true, 5e-4).eq < 2e-2);
    // At 0.5 ms both linear schemes are within 0.6 % / 1 %.
    for scheme in [Jacobi, Gs] {
        let r = get(scheme, Linear, 5e-4);
        assert!(
            r.ez < 6e-3 && r.ea < 1e-2,
            "{scheme:?}/linear 0.5 ms: {:e} {:e}",
            r.ez,
            r.ea
        );
        assert_eq!(r.warnings, 0);
    }
    // Stability limits at 1 ms, asserted so that docs/coupling.md's statements stay true:
    // Jacobi with linear extrapolation is unstable (the 215 Hz wheelset-on-contact mode),
    let r = get(Jacobi, Linear, 1e-3);
    assert!(r.ez > 1.0, "Jacobi/linear 1 ms: {:e}", r.ez);
    // and held inputs make the bridge's modes negatively damped (effective damping ≈ −k_H·h
    // per wheel): errors of the order of the response itself.
    for scheme in [Jacobi, Gs] {
        assert!(get(scheme, Held, 1e-3).ez > 0.5, "{scheme:?}/held 1 ms");
    }
    // (c) Orders. Linear extrapolation: 2 (from 1 ms for Gauss–Seidel, from 0.5 ms for Jacobi).
    for (scheme, hs) in [(Gs, &[5e-4, 2.5e-4][..]), (Jacobi, &[2.5e-4][..])] {
        for &h in hs {
            let (pz, pa) = order(scheme, Linear, h);
            assert!(
                (1.6..2.4).contains(&pz) && (1.6..2.4).contains(&pa),
                "{scheme:?}/linear to {h}: p = {pz:.2}, {pa:.2}"
            );
        }
    }
    // Held inputs: 1 once the step is small against 1/(k_H·compliance), h ≤ 0.1 ms.
    for scheme in [Jacobi, Gs] {
        for h in [5e-5, 2.5e-5, 1.25e-5] {
            let (pz, pa) = order(scheme, Held, h);
            assert!(
                (0.8..1.4).contains(&pz) && (0.8..1.4).contains(&pa),
                "{scheme:?}/held to {h}: p = {pz:.2}, {pa:.2}"
            );
        }
        let r = get(scheme, Held, 1.25e-5);
        assert!(
            r.ez < 1.5e-2 && r.ea < 3e-2,
            "{scheme:?}/held 12.5 µs: {:e} {:e}",
            r.ez,
            r.ea
        );
    }
}

/// Configuration and FMU errors come back as errors naming what is wrong.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn bad_names_and_bad_parameters_are_reported() {
    let (vehicle, bridge) = (fmu(), bridge_fmu());
    let opts = CosimOptions {
        stop_time: 0.01,
        ..CosimOptions::default()
    };
    let comps = |bp: Vec<(String, StartValue)>| {
        [
            Component {
                name: "vehicle".into(),
                fmu: &vehicle,
                parameters: vehicle_parameters(&[]),
            },
            Component {
                name: "bridge".into(),
                fmu: &bridge,
                parameters: bp,
            },
        ]
    };
    let b = bridge_parameters(&BridgeParams::default());
    let e = cosimulate(
        &comps(b.clone()),
        &[Connection::new("vehicle.wheel_load[1]", "bridge.forces[1]")],
        &opts,
    )
    .unwrap_err();
    assert!(
        matches!(&e, HarnessError::UnknownVariable(n) if n == "bridge.forces[1]"),
        "{e}"
    );
    let e = cosimulate(
        &comps(b.clone()),
        &[Connection::new("bridge.force[1]", "vehicle.rail_z[1]")],
        &opts,
    )
    .unwrap_err();
    assert!(e.to_string().contains("not an output"), "{e}");
    // n_modes = 0 is refused by the bridge at initialisation: the error names the component.
    let mut bad = b;
    bad.retain(|(n, _)| n != "n_modes");
    bad.push(("n_modes".into(), StartValue::Integer(0)));
    let e = cosimulate(&comps(bad), &connections(), &opts).unwrap_err();
    let text = e.to_string();
    assert!(e.status().is_some(), "{text}");
    assert!(text.contains("component \"bridge\""), "{text}");
}

/// `railvib cosim`: the CSV columns, the summary and the reference errors it prints.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_writes_csv_and_compares_with_the_reference() {
    let dir = std::env::temp_dir().join(format!("railvib-cosim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("passage.csv");
    let svg = dir.join("passage.svg");
    let vf = common::built("RailVehicle.fmu");
    let bf = common::built("RailBridge.fmu");
    let (ok, out, err) = railvib(&[
        "cosim",
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--reference",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ez = v["reference"]["z_midspan_rel_error"].as_f64().unwrap();
    let ea = v["reference"]["acc_centre_rel_error"].as_f64().unwrap();
    // The defaults: Gauss–Seidel with the bridge first, linear extrapolation, 0.1 ms (the
    // table of the test above: 2.4e-5 and 4.0e-5).
    assert!(ez < 1e-4 && ea < 1e-4, "{out}");
    assert!(ez > 1e-7, "{out}");
    // Every figure of the summary within 1 % of the monolithic reference's (issue 15; the
    // worst measured 0.35 %, the all-mode peak deck acceleration), and the step-doubling
    // estimate of the same order as the true error (within a factor 3 where the error is
    // resolved, and below 1 % too).
    let figures = v["figures"].as_object().unwrap();
    assert_eq!(figures.len(), 12, "{out}");
    for (k, f) in figures {
        let e = f["rel_error"].as_f64().unwrap().abs();
        let est = f["estimated_rel_error"].as_f64().unwrap();
        assert!(e < 1e-2, "{k}: {e}");
        assert!(est < 1e-2, "{k}: estimate {est}");
        if e > 1e-3 {
            assert!(est > e / 3.0 && est < 3.0 * e, "{k}: {est} vs {e}");
        }
    }
    let en = &v["en1990"];
    assert_eq!(en["en1991_modes"].as_u64(), Some(3));
    let deck_en = figures["peak_deck_acceleration_en"]["value"]
        .as_f64()
        .unwrap();
    let deck = figures["peak_deck_acceleration"]["value"].as_f64().unwrap();
    assert!(deck_en < 0.8 * deck, "{deck_en} vs {deck}");
    assert_eq!(v["contact_lost"], false);
    let f1 = v["bridge_f1_hz"].as_f64().unwrap();
    assert!((f1 - 3.55).abs() < 0.01, "{f1}");
    let zmax = v["peak_midspan_deflection_m"].as_f64().unwrap();
    assert!(zmax > 1e-3 && zmax < 1e-2, "{zmax}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    let mut want = vec![
        "time",
        "z_midspan",
        "acc_midspan",
        "acc_midspan_en",
        "theta_left",
        "theta_right",
        "acc_centre",
        "acc_bogie1",
        "acc_bogie2",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for c in ["rail_z", "wheel_load", "contact_lost"] {
        want.extend((1..=4).map(|j| format!("{c}_{j}")));
    }
    assert_eq!(header, want.join(","));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // the table form, and a clear refusal of an unknown bridge parameter
    let (ok, out, err) = railvib(&[
        "cosim",
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
        "--t-end",
        "0.2",
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("peak midspan deflection"), "{out}");
    // The old default step, 1 ms: the deck acceleration is far off, and the summary says so
    // from its step-doubling estimate alone (no reference run).
    let (ok, out, err) = railvib(&[
        "cosim",
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
        "--step",
        "1e-3",
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("above 1 %: reduce --step"), "{out}");
    let (ok, _, err) = railvib(&["cosim", "--bridge-param", "E=1"]);
    assert!(!ok && err.contains("unknown bridge parameter 'E'"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `railvib cosim --sweep`: one row per speed, and the first mode's cancellation speed of
/// a load crossing the span, V = 2f₁L/5 (i = 2: 127.96 km/h for the default span, written
/// out here), is where the peak midspan deflection has its local minimum (the free
/// vibration a bogie leaves behind vanishes there, so the trailing bogie adds least). Also
/// the quasi-static limit of the dynamic amplification and a clear refusal of a bad range.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_sweep_finds_the_cancellation_speed() {
    let vf = common::built("RailVehicle.fmu");
    let bf = common::built("RailBridge.fmu");
    let fmus = [
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
    ];
    let mut args = vec!["cosim", "--sweep", "118:138:2", "--json"];
    args.extend(fmus);
    let (ok, out, err) = railvib(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 11);
    let f1 = std::f64::consts::PI / (2.0 * 25.0f64.powi(2)) * (3.0e10f64 / 15000.0).sqrt();
    let v_can = 2.0 * f1 * 25.0 / 5.0 * 3.6;
    assert!((v_can - 127.96).abs() < 0.01, "{v_can}");
    let cancellation: Vec<f64> = v["cancellation_speeds_kmh"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        cancellation.iter().any(|c| (c - v_can).abs() < 1e-9),
        "{cancellation:?}"
    );
    let (mut best, mut at) = (f64::INFINITY, 0.0);
    for r in rows {
        let z = r["peak_midspan_deflection_m"].as_f64().unwrap();
        if z < best {
            (best, at) = (z, r["speed_kmh"].as_f64().unwrap());
        }
        assert!(r["estimated_rel_error"].as_f64().unwrap() <= 5e-3, "{r}");
    }
    assert!(
        (at - v_can).abs() <= 2.0,
        "minimum at {at} km/h, predicted {v_can}"
    );
    // Quasi-static: at 10 km/h (α = 0.016) the peak deflection is the static envelope of
    // the four static wheel loads (PL³/48EI-type influence lines) to within 0.5 %.
    let mut args = vec!["cosim", "--speed-kmh", "10", "--json"];
    args.extend(fmus);
    let (ok, out, err) = railvib(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let daf = v["en1990"]["dynamic_amplification"].as_f64().unwrap();
    assert!((daf - 1.0).abs() < 5e-3, "{daf}");
    for bad in ["350:100:5", "100:350", "100:x:5", "100:350:0"] {
        let (ok, _, err) = railvib(&["cosim", "--sweep", bad]);
        assert!(
            !ok && err.contains("--sweep") && err.contains("FROM:TO:STEP"),
            "{bad}: {err}"
        );
    }
}

/// `railvib cosim --coaches N`: a train by the monolithic model, with clear refusals.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_coaches_runs_the_train_and_refuses_bad_input() {
    let vf = common::built("RailVehicle.fmu");
    let bf = common::built("RailBridge.fmu");
    let fmus = [
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
    ];
    let mut args = vec![
        "cosim",
        "--coaches",
        "2",
        "--monolithic",
        "--speed-kmh",
        "250",
        "--json",
    ];
    args.extend(fmus);
    let (ok, out, err) = railvib(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["coaches"].as_u64(), Some(2));
    assert_eq!(v["model"], "monolithic");
    // The static envelope of two coaches 26.4 m apart: the worst group is the rear bogie of
    // coach 1 and the front bogie of coach 2 (axles at 19, 21.56, 26.4, 28.96 m behind the
    // front one), centred on midspan — each load at e from midspan adds
    // Q·b(3L² − 4b²)/(48EI), b = L/2 − |e| (written out here).
    let p = railvib::params::Params::default();
    let q0 = railvib::model::Model::build(&p, railvib::model::TrackModel::External)
        .unwrap()
        .static_wheel_loads(railvib::model::G);
    let (l, ei) = (25.0f64, 3.0e10f64);
    let infl = |q: f64, e: f64| {
        let b = l / 2.0 - f64::abs(e);
        q * b * (3.0 * l * l - 4.0 * b * b) / (48.0 * ei)
    };
    let group = [(q0[2], 19.0), (q0[3], 21.56), (q0[0], 26.4), (q0[1], 28.96)];
    let centre = (19.0 + 28.96) / 2.0;
    let expect: f64 = group.iter().map(|&(q, x)| infl(q, x - centre)).sum();
    let ds = v["static_midspan_deflection_m"].as_f64().unwrap();
    assert!((ds / expect - 1.0).abs() < 1e-3, "{ds} vs {expect}");
    let r = v["resonance_speeds_kmh"][0].as_f64().unwrap();
    let f1 = std::f64::consts::PI / (2.0 * 25.0f64.powi(2)) * (3.0e10f64 / 15000.0).sqrt();
    assert!((r - f1 * 26.4 * 3.6).abs() < 1e-9, "{r}");
    for (bad, msg) in [
        (vec!["--coaches", "0"], "between 1 and 64"),
        (vec!["--coaches", "65"], "between 1 and 64"),
        (
            vec!["--coaches", "3", "--coach-length", "10"],
            "wheelset spread",
        ),
        (
            vec!["--coaches", "3", "--monolithic", "--reference"],
            "monolithic model only",
        ),
        (vec!["--coaches", "17"], "at most 64 loads"),
    ] {
        let mut args = vec!["cosim"];
        args.extend(bad.iter().copied());
        args.extend(fmus);
        let (ok, _, err) = railvib(&args);
        assert!(!ok && err.contains(msg), "{bad:?}: {err}");
    }
}

/// `railvib cosim --coaches 4 --reference`: four vehicle FMU instances on one bridge instance
/// (n_loads = 16) against the four-coach monolithic model (`monolithic_train`, RK4 at 20 µs),
/// 200 km/h, the default step 0.1 ms. Measured: the all-mode deck acceleration 0.37 %, the
/// minimum wheel load 0.12 %, the deflection and carbody figures ≤ 0.001 %; z_midspan's and
/// acc_centre's time series 2.0e-5 and 3.6e-5 of their peaks.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_cosimulated_train_of_four_coaches_matches_the_monolithic_train() {
    let vf = common::built("RailVehicle.fmu");
    let bf = common::built("RailBridge.fmu");
    let args = [
        "cosim",
        "--coaches",
        "4",
        "--reference",
        "--no-error-estimate",
        "--json",
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
    ];
    let (ok, out, err) = railvib(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["coaches"].as_u64(), Some(4));
    let figures = v["figures"].as_object().unwrap();
    assert_eq!(figures.len(), 12);
    for (k, f) in figures {
        let e = f["rel_error"].as_f64().unwrap().abs();
        println!("{k:<28} {:.4} %", 100.0 * e);
        let bound = match k.as_str() {
            "peak_deck_acceleration" | "peak_deck_acceleration_en" => 1e-2,
            "min_wheel_load" | "max_wheel_load" => 3e-3,
            _ => 1e-4,
        };
        assert!(e < bound, "{k}: {e:e}");
    }
    let r = &v["reference"];
    assert!(r["z_midspan_rel_error"].as_f64().unwrap() < 1e-4);
    assert!(r["acc_centre_rel_error"].as_f64().unwrap() < 1e-4);
    assert!(r["wheel_load_rel_error"].as_f64().unwrap() < 1e-2);
    // A train deflects the span more than one coach (4.36 mm static envelope vs 2.46).
    assert!(
        figures["peak_midspan_deflection"]["value"]
            .as_f64()
            .unwrap()
            > 4.5e-3
    );
    let worst = v["worst_coach"]["min_wheel_load"].as_u64().unwrap();
    assert!((1..=4).contains(&worst));
}

/// A co-simulated train of three coaches on a span 10⁶ times stiffer, with the vehicle FMU's
/// internal irregularity (seed 11), against the vehicle FMU alone on its external track with
/// rail_z = 0 (a rigid rail): every coach's carbody accelerations are the lone vehicle's. (The
/// internal generator is attached to the vehicle — wheelset j sees track position V·t + s_j —
/// so each coach meets the same profile at the same time, whatever its x_start; what differs
/// between the coaches is only when each crosses the span, which a rigid span does not see.)
/// On the default span the coaches differ from the lone vehicle by more than 10 % of its peak.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_train_on_a_very_stiff_bridge_is_coaches_on_a_rigid_rail() {
    let (vehicle, bridge) = (fmu(), bridge_fmu());
    let n = 3;
    let d = 26.4;
    let b0 = BridgeParams::default();
    let h = 1e-3;
    let s = Params::default().wheelset_positions();
    let t = ((b0.l + (n - 1) as f64 * d + s[0] - s[3] - X_START) / SPEED / 4e-3).ceil() * 4e-3;
    let irregular = [
        ("irregularity_source", StartValue::Integer(1)),
        ("seed", StartValue::Integer(11)),
    ];
    let names = ["acc_centre", "acc_bogie1", "acc_bogie2"];
    let alone = simulate(
        &vehicle,
        &SimulationOptions {
            start_time: Some(0.0),
            stop_time: Some(t),
            step_size: Some(h),
            start_values: vehicle_parameters(&irregular),
            outputs: names.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    let run = |factor: f64| {
        let b = BridgeParams {
            ei: b0.ei * factor,
            ..b0.clone()
        };
        let mut bp = bridge_parameters(&b);
        bp.push(("n_loads".into(), StartValue::Integer(4 * n as i32)));
        let mut comps = vec![Component {
            name: "bridge".into(),
            fmu: &bridge,
            parameters: bp,
        }];
        for c in 1..=n {
            let mut p = vehicle_parameters(&irregular);
            p.retain(|(k, _)| k != "x_start");
            p.push((
                "x_start".into(),
                StartValue::Real(X_START - (c - 1) as f64 * d),
            ));
            comps.push(Component {
                name: format!("vehicle{c}"),
                fmu: &vehicle,
                parameters: p,
            });
        }
        let conns: Vec<Connection> = railvib::bridge::system::train_connections(n)
            .into_iter()
            .map(|l| {
                Connection::new(
                    format!("{}.{}", l.from.0, l.from.1),
                    format!("{}.{}", l.to.0, l.to.1),
                )
            })
            .collect();
        let opts = CosimOptions {
            start_time: 0.0,
            stop_time: t,
            step_size: h,
            scheme: Scheme::GaussSeidel,
            extrapolation: Extrapolation::Linear,
            outputs: (1..=n)
                .flat_map(|c| names.iter().map(move |a| format!("vehicle{c}.{a}")))
                .collect(),
            ..Default::default()
        };
        cosimulate(&comps, &conns, &opts).unwrap()
    };
    let diff = |r: &CosimResult, c: usize, name: &str| {
        let a = alone.column(name).unwrap();
        let y = r.column(&format!("vehicle{c}.{name}")).unwrap();
        assert_eq!(a.len(), y.len());
        y.iter()
            .zip(a)
            .fold(0.0f64, |m, (x, z)| m.max((x - z).abs()))
            / peak(a)
    };
    let (normal, stiff) = (run(1.0), run(1e6));
    for c in 1..=n {
        for name in names {
            let (dn, ds) = (diff(&normal, c, name), diff(&stiff, c, name));
            println!("coach {c} {name:<11} EI × 1: {dn:.3e}  EI × 1e6: {ds:.3e}");
            assert!(dn > 1e-1, "coach {c} {name}: {dn:e}");
            assert!(ds < 1e-5, "coach {c} {name}: {ds:e}");
        }
    }
}

/// `railvib cosim --monolithic --csv F --plot G`: the monolithic passage's time series with
/// the columns of a co-simulated one, and its chart, both written.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_monolithic_writes_csv_and_plot() {
    let dir = std::env::temp_dir().join(format!("railvib-cosim-mono-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("mono.csv"), dir.join("mono.svg"));
    let (vf, bf) = (
        common::built("RailVehicle.fmu"),
        common::built("RailBridge.fmu"),
    );
    let (ok, out, err) = railvib(&[
        "cosim",
        "--monolithic",
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
        "--step",
        "1e-3",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("monolithic model"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let mut expect = vec!["time", "z_midspan", "acc_midspan", "acc_midspan_en"];
    expect.extend([
        "theta_left",
        "theta_right",
        "acc_centre",
        "acc_bogie1",
        "acc_bogie2",
    ]);
    let per_wheelset: Vec<String> = ["rail_z", "wheel_load", "contact_lost"]
        .iter()
        .flat_map(|n| (1..=4).map(move |j| format!("{n}_{j}")))
        .collect();
    expect.extend(per_wheelset.iter().map(String::as_str));
    assert_eq!(lines.next().unwrap(), expect.join(","));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 100, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.split(',').count() == expect.len()));
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg") && plot.contains("monolithic model"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Options that do not go together are refused before anything runs, naming them.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn railvib_cosim_refuses_bad_combinations() {
    let (vf, bf) = (
        common::built("RailVehicle.fmu"),
        common::built("RailBridge.fmu"),
    );
    let fmus = [
        "--vehicle-fmu",
        vf.to_str().unwrap(),
        "--bridge-fmu",
        bf.to_str().unwrap(),
    ];
    for (args, message) in [
        (
            &["--monolithic", "--interface", "me"][..],
            "--monolithic (and --sweep with --coaches N > 1) runs the monolithic model only",
        ),
        (
            &["--interface", "me", "--output-derivatives"][..],
            "--fmpy-compatible and --output-derivatives are co-simulation options",
        ),
        (
            &["--fmpy-compatible"][..],
            "use it with --scheme jacobi --extrapolation none",
        ),
        (
            &["--sweep", "100:200:50", "--t-end", "1"][..],
            "--sweep runs co-simulated passages of the default length",
        ),
        (
            &["--track", "uic60", "--interface", "me"][..],
            "Model Exchange cannot carry the track layer",
        ),
        (
            &["--track", "ballast"][..],
            "unknown track 'ballast' (expected one of: none, uic60, ttb2d)",
        ),
    ] {
        let mut a = vec!["cosim"];
        a.extend(args);
        a.extend(fmus);
        let (ok, out, err) = railvib(&a);
        assert!(!ok && out.is_empty(), "{args:?}: {out}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
}

/// FMI 3.0 Co-Simulation gets its input derivatives through the `der(…)` inputs
/// (`der(rail_z)`, `der(force)`, `der(x_load)`, set with `fmi3SetFloat64`): the passage with
/// Gauss–Seidel, bridge first, linear extrapolation at 1 ms and 0.1 ms against the monolithic
/// reference, the FMI 3.0 editions within 2× the FMI 2.0 editions' error (they take the same
/// derivatives, so they agree to rounding); held inputs (what FMI 3.0 Co-Simulation had before)
/// for comparison.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn fmi3_cosimulation_with_derivative_inputs_matches_fmi2() {
    let (v2, b2) = (fmu(), bridge_fmu());
    let (v3, b3) = (
        common::open_fmu("fmi3/RailVehicle.fmu"),
        common::open_fmu("fmi3/RailBridge.fmu"),
    );
    let b = BridgeParams::default();
    let t = t_end(&b);
    let finest = 1e-4;
    let r = reference(&b, finest, t);
    println!(
        "FMI 3.0 vs 2.0 Co-Simulation, Gauss–Seidel bridge first: e = max |co-sim − monolithic| \
         / monolithic peak; e(Q1) relative to the static load"
    );
    println!(
        "{:<8} {:<7} {:>7} {:>11} {:>11} {:>11} {:>5}",
        "edition", "extrap", "h [ms]", "e(z_mid)", "e(acc_c)", "e(Q1)", "warn"
    );
    for h in [1e-3, 1e-4] {
        let stride = (h / finest).round() as usize;
        let mut errors = Vec::new();
        let mut runs = Vec::new();
        for (edition, vehicle, bridge, ex) in [
            ("2.0", &v2, &b2, Extrapolation::Linear),
            ("3.0", &v3, &b3, Extrapolation::Linear),
            ("3.0", &v3, &b3, Extrapolation::None),
        ] {
            let res = passage(
                vehicle,
                bridge,
                &b,
                &[],
                Scheme::GaussSeidel,
                ex,
                true,
                h,
                t,
            )
            .unwrap();
            let ez = rel_error(
                res.column("bridge.z_midspan").unwrap(),
                &r.z_midspan,
                stride,
            );
            let ea = rel_error(
                res.column("vehicle.acc_centre").unwrap(),
                &r.acc_centre,
                stride,
            );
            let q1 = res.column("vehicle.wheel_load[1]").unwrap();
            let eq = q1.iter().enumerate().fold(0.0f64, |m, (k, q)| {
                m.max((q - r.wheel_load[k * stride][0]).abs())
            }) / r.wheel_load[0][0];
            println!(
                "{edition:<8} {:<7} {:>7} {ez:>11.3e} {ea:>11.3e} {eq:>11.3e} {:>5}",
                format!("{ex:?}").to_lowercase(),
                h * 1e3,
                res.warnings.len()
            );
            errors.push([ez, ea, eq]);
            runs.push(res);
        }
        // The same derivatives through `der(…)` inputs: the same passage, bit for bit.
        for name in RECORDED {
            assert_eq!(
                runs[0].column(name).unwrap(),
                runs[1].column(name).unwrap(),
                "h = {h}: {name}, FMI 3.0 against 2.0"
            );
        }
        let (e2, e3, held) = (errors[0], errors[1], errors[2]);
        for k in 0..3 {
            assert!(
                e3[k] <= 2.0 * e2[k],
                "h = {h}: FMI 3.0 error {:.3e} > 2 × FMI 2.0's {:.3e} (figure {k})",
                e3[k],
                e2[k]
            );
        }
        // The derivative inputs are what makes the difference: held inputs err far more.
        assert!(held[0] > 10.0 * e3[0], "h = {h}: held {held:?}, der {e3:?}");
    }
}
