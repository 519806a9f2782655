//! The discretised bridge against Frýba's closed-form moving-load solution, and the monolithic
//! vehicle–bridge reference.
//!
//! Run with `--nocapture` to see the measured errors.

use railvib::bridge::analytic;
use railvib::bridge::{Bridge, BridgeParams, N_LOADS};

/// A position far off the span: the unused load slots.
const OFF: f64 = -1.0e3;

/// Drives the discretised bridge exactly as the bridge FMU does: at each step start t_k the
/// load is at x = v·t_k with velocity v and constant force P (Ḟ = 0); the modal force and its
/// rate at t_k go into one exact step. Returns (t_k, z(L/2), ∂²z/∂t²(L/2)) at every step
/// boundary, the acceleration with the modal force at that instant.
fn drive(bp: &BridgeParams, p: f64, v: f64, h: f64, t_end: f64) -> Vec<(f64, f64, f64)> {
    let b = Bridge::new(bp).unwrap();
    let d = b.discretise(h).unwrap();
    let n = b.n_modes();
    let mut state = vec![0.0; b.state_len()];
    let (mut pk, mut pdk) = (vec![0.0; n], vec![0.0; n]);
    let steps = (t_end / h).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    let loads = |t: f64| -> ([f64; N_LOADS], [f64; N_LOADS], [f64; N_LOADS]) {
        ([v * t, OFF, OFF, OFF], [v; N_LOADS], [p, 0.0, 0.0, 0.0])
    };
    for k in 0..=steps {
        let t = k as f64 * h;
        let (x, xd, f) = loads(t);
        b.modal_force_and_rate(&x, &xd, &f, &[0.0; N_LOADS], &mut pk, &mut pdk);
        let mid = bp.l / 2.0;
        out.push((
            t,
            b.displacement(&state, mid),
            b.acceleration(&state, &pk, mid),
        ));
        d.step(&mut state, &pk, &pdk);
    }
    out
}

/// Max |z_discrete − z_Frýba| over the passage and the free vibration, relative to the peak
/// |z_Frýba|, with `terms` modes in the closed form.
fn error_vs_fryba(bp: &BridgeParams, v: f64, h: f64, terms: usize) -> (f64, f64) {
    let p = 1.0e5;
    // The passage, then 1 s (3.5 periods of mode 1) of free vibration.
    let t_end = bp.l / v + 1.0;
    let run = drive(bp, p, v, h, t_end);
    let mut peak = 0.0f64;
    let mut err = 0.0f64;
    for &(t, z, _) in &run {
        let za = analytic::moving_force_midspan_z(bp, p, v, t, terms);
        peak = peak.max(za.abs());
        err = err.max((z - za).abs());
    }
    (err / peak, peak)
}

#[test]
fn eigenfrequencies_are_euler_bernoulli() {
    let bp = BridgeParams {
        n_modes: 100,
        ..Default::default()
    };
    let f = Bridge::new(&bp).unwrap().frequencies_hz();
    for (i, fi) in f.iter().enumerate() {
        let n = (i + 1) as f64;
        // (nπ/L)²·√(EI/m) / 2π, written out.
        let expected = (n * std::f64::consts::PI / 25.0).powi(2) * (3.0e10f64 / 15000.0).sqrt()
            / (2.0 * std::f64::consts::PI);
        assert!((fi - expected).abs() <= 1e-12 * expected, "mode {}", i + 1);
    }
    println!(
        "f1 = {:.4} Hz, f2 = {:.4} Hz, f10 = {:.3} Hz",
        f[0], f[1], f[9]
    );
}

/// The check: the bridge (default 10 modes), driven step by step as the FMU is, under
/// one moving constant force P = 100 kN matches Frýba's closed form (200 modes) at midspan to
/// 1 % of the peak over the whole passage and 1 s of free vibration, at h = 1 ms, for
/// α = v/v_cr = 0.1 (v = 17.8 m/s, near static) and α = 0.5 (v = 88.9 m/s, near the largest
/// dynamic amplification). v_cr = (π/L)·√(EI/μ) = 177.7 m/s.
#[test]
fn moving_force_matches_fryba_at_midspan() {
    let bp = BridgeParams::default();
    let static_peak = analytic::static_midspan_z(1e5, bp.l, bp.ei).abs();
    for alpha in [0.1, 0.5] {
        let (rel, peak) = error_vs_fryba(&bp, alpha * bp.critical_speed(), 1e-3, 200);
        println!(
            "alpha = {alpha}: v = {:.2} m/s, peak |z| = {:.4} mm (DAF {:.3}), \
             max error / peak = {rel:.3e}",
            alpha * bp.critical_speed(),
            peak * 1e3,
            peak / static_peak
        );
        assert!(rel < 0.01, "alpha {alpha}: {rel:e}");
    }
}

/// The discretisation error alone (closed form with the same 10 modes). The modal force is
/// linearised over each step (the matrix exponential itself is exact), so the error is second
/// order in h; but the step in which the load leaves the span extrapolates the force past
/// x = L for the part of the step after the exit, an error that depends on where the exit
/// falls in the step. So: (a) with the passage time L/v a multiple of every h (L/v = 1.4 s,
/// α = 0.1005, and 0.28 s, α = 0.5024) the error falls by ≈ 4 per halving; (b) at the
/// α = 0.1 and 0.5 speeds of the 1 % test it falls by at least 10 from 4 ms to 0.5 ms.
#[test]
fn error_shrinks_with_the_step() {
    let bp = BridgeParams::default();
    let hs = [4e-3, 2e-3, 1e-3, 5e-4];
    for t_pass in [1.4, 0.28] {
        let v = bp.l / t_pass;
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| error_vs_fryba(&bp, v, h, bp.n_modes).0)
            .collect();
        for (h, e) in hs.iter().zip(&errs) {
            println!(
                "exit on the grid, alpha = {:.4}, h = {:.1} ms: error / peak = {e:.3e}",
                v / bp.critical_speed(),
                h * 1e3
            );
        }
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            println!("  ratio {ratio:.2}");
            assert!(ratio > 3.5, "L/v = {t_pass}: errors {errs:?}");
        }
    }
    for alpha in [0.1, 0.5] {
        let v = alpha * bp.critical_speed();
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| error_vs_fryba(&bp, v, h, bp.n_modes).0)
            .collect();
        for (h, e) in hs.iter().zip(&errs) {
            println!(
                "alpha = {alpha}, h = {:.1} ms: error / peak = {e:.3e}",
                h * 1e3
            );
        }
        assert!(errs[3] < errs[0] / 10.0, "alpha {alpha}: {errs:?}");
    }
}

/// Max |acc_discrete − acc_closed form| / peak at midspan for α = 0.5, with the same 10 modes.
fn acceleration_error(bp: &BridgeParams, h: f64) -> (f64, f64) {
    let (p, v) = (1.0e5, 0.5 * bp.critical_speed());
    let t_end = bp.l / v + 0.5;
    let run = drive(bp, p, v, h, t_end);
    let (mut peak, mut err) = (0.0f64, 0.0f64);
    for &(t, _, a) in &run {
        let mut aa = 0.0;
        for n in 1..=bp.n_modes {
            let w = bp.omega(n);
            let (q, qd) = analytic::moving_force_mode(bp, n, p, v, t);
            let f = if t <= bp.l / v {
                -2.0 * p / (bp.mu * bp.l) * (n as f64 * std::f64::consts::PI * v / bp.l * t).sin()
            } else {
                0.0
            };
            let phi = (n as f64 * std::f64::consts::FRAC_PI_2).sin();
            aa += phi * (f - 2.0 * bp.zeta * w * qd - w * w * q);
        }
        peak = peak.max(aa.abs());
        err = err.max((a - aa).abs());
    }
    (err / peak, peak)
}

/// Acceleration at midspan from the modal state and the modal force at the same instant,
/// against the closed form's q̈ₙ = fₙ − 2ζωₙq̇ₙ − ωₙ²qₙ with the same 10 modes, α = 0.5. The
/// worst error is just after the exit (the force extrapolated past x = L excites the high
/// modes, whose accelerations are large): measured 3.7 % of the peak at 1 ms, 0.2 % at
/// 0.5 ms and 0.25 ms.
#[test]
fn midspan_acceleration_matches_the_closed_form() {
    let bp = BridgeParams::default();
    for (h, tol) in [(1e-3, 0.05), (5e-4, 0.005), (2.5e-4, 0.005)] {
        let (rel, peak) = acceleration_error(&bp, h);
        println!(
            "acc_midspan, alpha 0.5, h = {:.2} ms: peak {peak:.4} m/s², error / peak = {rel:.3e}",
            h * 1e3
        );
        assert!(rel < tol, "h {h}: {rel:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// The monolithic vehicle–bridge reference.

use railvib::bridge::coupled::{
    entry_time, exit_time, monolithic_passage, stable_substeps, Passage, PassageSpec,
};
use railvib::model::{Model, TrackModel, G};
use railvib::params::Params;

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// The vehicle starts with wheelset 1 one metre before the span.
const X_START: f64 = -1.0;

fn passage(vehicle: &Params, bp: &BridgeParams, speed: f64) -> Passage {
    let spec = PassageSpec::new(vehicle, bp, speed, X_START);
    monolithic_passage(vehicle, bp, &spec).unwrap()
}

/// (a) The static loads carry the vehicle's weight, and they are what the bridge sees before
/// any dynamics: at t = 0 (vehicle off the span) wheel_load = Q_j0 and Σ Q_j0 = g·mass.
#[test]
fn coupled_static_loads_carry_the_weight() {
    let p = Params::default();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let weight = G * (p.m_c + 2.0 * p.m_b + 4.0 * p.m_w);
    let run = passage(&p, &BridgeParams::default(), 40.0);
    assert_eq!(run.wheel_load[0], q0);
    let total: f64 = q0.iter().sum();
    assert!(
        (total - weight).abs() < 1e-9 * weight,
        "{total} vs {weight}"
    );
    println!(
        "Q_j0 = {q0:?} N, sum {total:.1} N = g * {:.1} kg",
        total / G
    );
}

/// (b) A very stiff bridge (EI × 1e4, f₁ = 355 Hz; 3 modes, with the substeps RK4 needs) is a
/// rigid track: with smooth rails the carbody stays still and the rail does not move, compared
/// with the default bridge.
#[test]
fn stiff_bridge_is_a_rigid_track() {
    let p = Params::default();
    let soft = BridgeParams::default();
    let stiff = BridgeParams {
        ei: soft.ei * 1e4,
        n_modes: 3,
        ..soft.clone()
    };
    let speed = 40.0;
    let flexible = passage(&p, &soft, speed);
    let mut spec = PassageSpec::new(&p, &stiff, speed, X_START);
    spec.substeps = stable_substeps(&p, &stiff, spec.dt_out).unwrap().max(50);
    let rigid = monolithic_passage(&p, &stiff, &spec).unwrap();
    let ratio = |f: fn(&Passage) -> &Vec<f64>| {
        max_abs(f(&rigid).iter().copied()) / max_abs(f(&flexible).iter().copied())
    };
    let acc = ratio(|r| &r.acc_centre);
    let acc1 = ratio(|r| &r.acc_bogie1);
    let z = max_abs(rigid.rail_z.iter().flatten().copied())
        / max_abs(flexible.rail_z.iter().flatten().copied());
    let dyn_load = |r: &Passage| {
        max_abs(
            r.wheel_load
                .iter()
                .flat_map(|w| w.iter().zip(&r.wheel_load[0]).map(|(a, b)| a - b)),
        )
    };
    println!(
        "stiff / default bridge: peak acc_centre {acc:.2e}, acc_bogie1 {acc1:.2e}, rail_z {z:.2e}, \
         dynamic wheel load {:.2e} (default: acc_centre {:.3e} m/s², rail_z {:.3} mm, \
         dynamic load {:.0} N; substeps {})",
        dyn_load(&rigid) / dyn_load(&flexible),
        max_abs(flexible.acc_centre.iter().copied()),
        max_abs(flexible.rail_z.iter().flatten().copied()) * 1e3,
        dyn_load(&flexible),
        spec.substeps
    );
    assert!(acc < 1e-3 && acc1 < 1e-3, "{acc:e} {acc1:e}");
    assert!(z < 2e-4, "{z:e}");
}

/// (c) Independent check of the coupling: the midspan deflection of the monolithic run against
/// Frýba's closed form for four constant forces Q_j0 entering at the wheelsets' entry times
/// (same 10 modes, so the difference is the vehicle–bridge interaction plus RK4's error). The
/// interaction of a 47 t coach on a 375 t span is small but not zero: measured 1.4 % of the
/// peak at 10 m/s, 1.7 % at 30 m/s and 4.7 % at α = 0.5 (88.9 m/s), where the coupled peak is
/// 3 % below the moving-force peak. At low speed the difference is a phase drift of the span's
/// first-mode oscillation about the quasi-static line (the wheelsets riding on the span lower
/// its frequency); at 2 m/s it falls to 7e-4 of the peak (quasi-static: the vehicle is
/// statically determinate on its bogies, so its loads hardly redistribute).
#[test]
fn coupled_deflection_is_the_moving_static_loads_plus_a_small_interaction() {
    let p = Params::default();
    let bp = BridgeParams::default();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    for (speed, tol) in [
        (10.0, 0.03),
        (30.0, 0.03),
        (0.5 * bp.critical_speed(), 0.06),
    ] {
        let run = passage(&p, &bp, speed);
        let loads: Vec<(f64, f64)> = (0..4)
            .map(|j| (q0[j], entry_time(&p, j, speed, X_START)))
            .collect();
        let closed: Vec<f64> = run
            .time
            .iter()
            .map(|&t| analytic::moving_forces_midspan_z(&bp, &loads, speed, t, bp.n_modes))
            .collect();
        let peak = max_abs(closed.iter().copied());
        let peak_mono = max_abs(run.z_midspan.iter().copied());
        let diff = max_diff(&run.z_midspan, &closed) / peak;
        let dyn_load = max_abs(
            run.wheel_load
                .iter()
                .flat_map(|w| w.iter().zip(&q0).map(|(a, b)| a - b)),
        );
        println!(
            "v = {speed:.1} m/s: peak z_mid {:.4} mm (moving forces {:.4} mm), \
             max |difference| / peak = {diff:.3e}, peak acc_centre {:.4e} m/s², \
             peak acc_midspan {:.4} m/s², max dynamic wheel load {:.0} N ({:.2} % of Q_10)",
            peak_mono * 1e3,
            peak * 1e3,
            max_abs(run.acc_centre.iter().copied()),
            max_abs(run.acc_midspan.iter().copied()),
            dyn_load,
            100.0 * dyn_load / q0[0]
        );
        assert!(diff < tol, "v {speed}: {diff:e}");
        assert!(diff > 1e-5, "the interaction should be visible: {diff:e}");
        // The run covers the passage and the free vibration.
        assert!(*run.time.last().unwrap() >= exit_time(&p, &bp, speed, X_START));
    }
}

/// (d) The RK4 reference has converged: halving h_ref (2e-5 s → 1e-5 s) changes every output
/// by < 1e-6 of its peak.
#[test]
fn rk4_reference_has_converged() {
    let p = Params::default();
    let bp = BridgeParams::default();
    let speed = 0.5 * bp.critical_speed();
    let spec = PassageSpec::new(&p, &bp, speed, X_START);
    let a = monolithic_passage(&p, &bp, &spec).unwrap();
    let b = monolithic_passage(
        &p,
        &bp,
        &PassageSpec {
            substeps: 2 * spec.substeps,
            ..spec.clone()
        },
    )
    .unwrap();
    let rel = |x: &[f64], y: &[f64]| max_diff(x, y) / max_abs(y.iter().copied());
    let flat = |v: &[[f64; 4]]| v.iter().flatten().copied().collect::<Vec<f64>>();
    let dynamic = |r: &Passage| {
        r.wheel_load
            .iter()
            .flat_map(|w| w.iter().zip(&r.wheel_load[0]).map(|(a, b)| a - b))
            .collect::<Vec<f64>>()
    };
    let errs = [
        ("z_midspan", rel(&a.z_midspan, &b.z_midspan)),
        ("acc_midspan", rel(&a.acc_midspan, &b.acc_midspan)),
        ("acc_centre", rel(&a.acc_centre, &b.acc_centre)),
        ("acc_bogie1", rel(&a.acc_bogie1, &b.acc_bogie1)),
        ("acc_bogie2", rel(&a.acc_bogie2, &b.acc_bogie2)),
        ("rail_z", rel(&flat(&a.rail_z), &flat(&b.rail_z))),
        ("dynamic wheel_load", rel(&dynamic(&a), &dynamic(&b))),
    ];
    println!(
        "fewest stable substeps per 1 ms: {} (default 50)",
        stable_substeps(&p, &bp, 1e-3).unwrap()
    );
    for (name, e) in errs {
        println!("h_ref 2e-5 vs 1e-5 s: {name}: {e:.2e}");
        assert!(e < 1e-6, "{name}: {e:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Trains of N coaches on one span (the monolithic reference extended).

use railvib::bridge::coupled::{monolithic_train, Train};

fn train_spec(p: &Params, train: &Train, bp: &BridgeParams, speed: f64) -> PassageSpec {
    let mut spec = PassageSpec::new(p, bp, speed, X_START);
    spec.t_end += (train.coaches - 1) as f64 * train.coach_length / speed;
    spec
}

/// A train of N coaches: (a) the 4N static loads carry N coaches' weight (g × the masses,
/// written out); (b) its midspan deflection is Frýba's series of 4N moving constant forces
/// Q_j0 entering at their own times, plus the interaction: peaks within 0.5 % (measured
/// 0.03 %), the time series within 8 % of the peak (measured 6.3 %: the interaction of four
/// coaches accumulates where the one-coach test has 3 %); (c) on a span 10⁴ times stiffer every coach's carbody acceleration is
/// below 1e-3 of its value on the normal span (independent coaches on a rigid rail, which
/// do not move on smooth rails).
#[test]
fn a_train_of_coaches_carries_its_weight_and_is_frybas_moving_loads() {
    let p = Params::default();
    let bp = BridgeParams::default();
    let q0 = Model::build(&p, TrackModel::External)
        .unwrap()
        .static_wheel_loads(G);
    let train = Train {
        coaches: 4,
        coach_length: 26.4,
    };
    let speed = 30.0;
    let spec = train_spec(&p, &train, &bp, speed);
    let run = monolithic_train(&p, &train, &bp, &spec).unwrap();
    let weight = G * (p.m_c + 2.0 * p.m_b + 4.0 * p.m_w) * train.coaches as f64;
    let total: f64 = run.wheel_load[0].iter().sum();
    assert!(
        (total - weight).abs() < 1e-9 * weight,
        "{total} vs {weight}"
    );
    assert_eq!(run.wheel_load[0].len(), 16);
    let s = p.wheelset_positions();
    let loads: Vec<(f64, f64)> = (0..train.coaches)
        .flat_map(|c| {
            (0..4).map(move |j| {
                let lag = c as f64 * train.coach_length + s[0] - s[j];
                (q0[j], (lag - X_START) / speed)
            })
        })
        .collect();
    let closed: Vec<f64> = run
        .time
        .iter()
        .map(|&t| analytic::moving_forces_midspan_z(&bp, &loads, speed, t, bp.n_modes))
        .collect();
    let peak = max_abs(closed.iter().copied());
    let diff = max_diff(&run.z_midspan, &closed) / peak;
    println!(
        "4 coaches at {speed} m/s: peak z_mid {:.4} mm, Frýba's 16 forces {:.4} mm, max \
         |difference| / peak = {diff:.3e}",
        max_abs(run.z_midspan.iter().copied()) * 1e3,
        peak * 1e3
    );
    let peak_mono = max_abs(run.z_midspan.iter().copied());
    assert!(
        (peak_mono / peak - 1.0).abs() < 5e-3,
        "{peak_mono} vs {peak}"
    );
    assert!(diff < 0.08, "{diff}");
    assert!(diff > 1e-3, "the interaction is there: {diff}");
    let stiff = BridgeParams {
        ei: bp.ei * 1e4,
        ..bp.clone()
    };
    let mut stiff_spec = spec.clone();
    stiff_spec.substeps =
        railvib::bridge::coupled::stable_train_substeps(&p, &train, &stiff, spec.dt_out)
            .unwrap()
            .max(50);
    let rigid = monolithic_train(&p, &train, &stiff, &stiff_spec).unwrap();
    for c in 0..train.coaches {
        for point in 0..3 {
            let normal = max_abs(run.carbody.iter().map(|a| a[c][point]));
            let on_rigid = max_abs(rigid.carbody.iter().map(|a| a[c][point]));
            assert!(normal > 1e-3, "coach {c} point {point}: {normal}");
            assert!(
                on_rigid < 1e-3 * normal,
                "coach {c} point {point}: {on_rigid} vs {normal}"
            );
        }
    }
}

/// Resonance of a train at V = f₁·d (EN 1991-2's repeated axle groups, closed form): eight
/// coaches of d = 26.4 m at V = 3.554 Hz × 26.4 m = 93.8 m/s (338 km/h) build the first
/// mode up coach after coach, so the peak EN deck acceleration is several times the one
/// coach's; at V = f₁·d/1.5, halfway between resonances, it is not.
#[test]
fn a_train_resonates_at_f1_times_the_coach_length() {
    let p = Params::default();
    let bp = BridgeParams::default();
    let d = 26.4;
    let f1 = bp.omega(1) / (2.0 * std::f64::consts::PI);
    let peak_en = |coaches: usize, speed: f64| {
        let train = Train {
            coaches,
            coach_length: d,
        };
        let run = monolithic_train(&p, &train, &bp, &train_spec(&p, &train, &bp, speed)).unwrap();
        max_abs(run.acc_midspan_en.iter().copied())
    };
    let v_res = f1 * d;
    let (one, eight) = (peak_en(1, v_res), peak_en(8, v_res));
    let v_off = v_res / 1.5;
    let (one_off, eight_off) = (peak_en(1, v_off), peak_en(8, v_off));
    println!(
        "V = f1·d = {v_res:.2} m/s: peak EN deck acc 1 coach {one:.3}, 8 coaches {eight:.3} m/s²; \
         V = f1·d/1.5: {one_off:.3}, {eight_off:.3}"
    );
    assert!(eight > 3.0 * one, "{eight} vs {one}");
    assert!(eight_off < 1.5 * one_off, "{eight_off} vs {one_off}");
}
