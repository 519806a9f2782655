//! The track's checks against closed forms (docs/track.md):
//! `cargo test --release --lib track -- --nocapture`.

use super::analytic::*;
use super::*;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::time::Instant;

fn discrete(p: &TrackParams) -> SupportParams {
    match &p.foundation {
        Foundation::Discrete(s) => s.clone(),
        Foundation::Winkler { .. } => unreachable!("a discrete preset"),
    }
}

/// The frequency of the largest |receptance| in [lo, hi]: a scan, then golden sections.
fn peak_frequency(track: &Track, x: f64, lo: f64, hi: f64, n: usize) -> f64 {
    peak_of(
        |f| track.receptance(x, f).map_or(f64::INFINITY, |a| a.norm()),
        lo,
        hi,
        n,
    )
}

/// The argument of the largest value of `mag` in [lo, hi]: a scan of n intervals, then
/// golden sections around the best point.
fn peak_of(mag: impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> f64 {
    let df = (hi - lo) / n as f64;
    let best = (0..=n)
        .map(|i| lo + i as f64 * df)
        .max_by(|a, b| mag(*a).total_cmp(&mag(*b)))
        .unwrap();
    let (mut a, mut b) = ((best - df).max(lo), (best + df).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if mag(c) > mag(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

#[test]
fn validation_names_the_parameter() {
    let mut p = TrackParams::uic60_zhai();
    if let Foundation::Discrete(s) = &mut p.foundation {
        s.k_pad = -1.0;
    }
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("k_pad"), "{e}");
    let mut p = TrackParams::uic60_zhai();
    p.elements_per_bay = 0;
    assert!(Track::new(&p)
        .unwrap_err()
        .to_string()
        .contains("elements_per_bay"));
    let mut p = TrackParams::ttb2d_zhai();
    p.rail.ei = f64::NAN;
    assert!(Track::new(&p).unwrap_err().to_string().contains("rail.ei"));
    let mut p = TrackParams::uic60_zhai();
    p.length = 0.3;
    assert!(Track::new(&p).unwrap_err().to_string().contains("length"));
    TrackParams::uic60_zhai().validate().unwrap();
    TrackParams::ttb2d_zhai().validate().unwrap();
}

/// A Winkler-supported Euler–Bernoulli rail (UIC60's EI and m_r) with k per metre equal to
/// the UIC60/Zhai support chain smeared over 0.6 m (no shear), c giving ζ = 0.1.
fn winkler_rail(length: f64, element_length: f64) -> (TrackParams, f64, f64) {
    let s = SupportParams::zhai_2004();
    let mut rail = RailParams::uic60();
    rail.theory = BeamTheory::EulerBernoulli;
    let k = s.series_stiffness() / s.spacing;
    let c = 0.2 * (k * rail.mass_per_m).sqrt();
    let p = TrackParams {
        rail,
        foundation: Foundation::Winkler {
            k_per_m: k,
            c_per_m: c,
            element_length,
        },
        length,
        elements_per_bay: 1,
        ends: RailEnds::Pinned,
        variations: Vec::new(),
    };
    (p, k, c)
}

/// 3a: the pinned–pinned frequency of the discretely supported track (the peak of the
/// mid-bay receptance) against the simply supported span's closed form, Timoshenko (UIC60
/// preset, the h² error of the linear elements removed by Richardson extrapolation from 6 and
/// 12 elements per bay) and Euler–Bernoulli (cubic elements, 4 per bay), for d = 0.55, 0.6,
/// 0.65 m.
#[test]
fn pinned_pinned_frequency_against_closed_form() {
    let mut ratios = Vec::new();
    for d in [0.55, 0.6, 0.65] {
        let mut p = TrackParams::uic60_zhai();
        if let Foundation::Discrete(s) = &mut p.foundation {
            s.spacing = d;
        }
        p.length = 20.0 * d;
        let r = p.rail.clone();
        let exact_t = pinned_pinned_timoshenko(r.ei, r.mass_per_m, r.kappa_ga, r.rho_i, d);
        let exact_eb = pinned_pinned_eb(r.ei, r.mass_per_m, d);
        let x = 10.5 * d;
        let mut f = [0.0; 2];
        for (slot, ne) in [(0, 6), (1, 12)] {
            p.elements_per_bay = ne;
            let t = Track::new(&p).unwrap();
            f[slot] = peak_frequency(&t, x, 0.7 * exact_t, 1.4 * exact_t, 140);
        }
        let extrapolated = (4.0 * f[1] - f[0]) / 3.0;
        let mut q = p.clone();
        q.rail.theory = BeamTheory::EulerBernoulli;
        q.elements_per_bay = 4;
        let t = Track::new(&q).unwrap();
        let f_eb = peak_frequency(&t, x, 0.8 * exact_eb, 1.2 * exact_eb, 120);
        println!(
            "d = {d} m: Timoshenko f_pp 6/bay {:.1}, 12/bay {:.1}, extrapolated {:.2} Hz, \
             closed form {:.2} Hz ({:+.3} %); Euler–Bernoulli 4/bay {:.2} Hz, closed form \
             {:.2} Hz ({:+.3} %)",
            f[0],
            f[1],
            extrapolated,
            exact_t,
            100.0 * (extrapolated / exact_t - 1.0),
            f_eb,
            exact_eb,
            100.0 * (f_eb / exact_eb - 1.0),
        );
        assert!((extrapolated / exact_t - 1.0).abs() < 1e-3);
        assert!(
            (f[1] / exact_t - 1.0).abs() < 1e-2,
            "12 elements per bay within 1 %"
        );
        assert!((f_eb / exact_eb - 1.0).abs() < 1e-3);
        ratios.push((extrapolated, exact_t, f_eb, exact_eb));
    }
    // The dependence on d: f(0.55)/f(0.65), computed against closed form.
    let (a, b) = (ratios[0], ratios[2]);
    println!(
        "f_pp(0.55)/f_pp(0.65): Timoshenko {:.4} (closed form {:.4}), Euler–Bernoulli {:.4} \
         (closed form (0.65/0.55)² = {:.4})",
        a.0 / b.0,
        a.1 / b.1,
        a.2 / b.2,
        (0.65f64 / 0.55).powi(2)
    );
    assert!(((a.0 / b.0) / (a.1 / b.1) - 1.0).abs() < 1e-3);
    assert!(((a.2 / b.2) / (0.65f64 / 0.55).powi(2) - 1.0).abs() < 1e-3);
}

/// 3b: the static receptance of the discretely supported track (TTB-2D's, Euler–Bernoulli,
/// no shear coupling) against the continuously supported beam, P·β/(2k) with k the support
/// chain's series stiffness over d; and the Winkler-supported finite element rail against
/// the closed form at 0 Hz and at frequencies through its resonance.
#[test]
fn low_frequency_receptance_against_beam_on_elastic_foundation() {
    let p = TrackParams::ttb2d_zhai();
    let s = discrete(&p);
    let t = Track::new(&p).unwrap();
    let k = s.series_stiffness() / s.spacing;
    let closed = winkler_static_deflection(1.0, p.rail.ei, k);
    let x0 = t.supports()[t.supports().len() / 2].x;
    let above = t.receptance(x0, 0.0).unwrap().re;
    let mid = t.receptance(x0 + 0.5 * s.spacing, 0.0).unwrap().re;
    println!(
        "static receptance, TTB-2D track: above a sleeper {:.4e}, mid-bay {:.4e}, mean {:.4e} m/N; \
         P·β/(2k) = {:.4e} m/N (β = {:.4} 1/m, βd = {:.3}); errors {:+.2} %, {:+.2} %, {:+.2} %",
        above,
        mid,
        0.5 * (above + mid),
        closed,
        winkler_beta(p.rail.ei, k),
        winkler_beta(p.rail.ei, k) * s.spacing,
        100.0 * (above / closed - 1.0),
        100.0 * (mid / closed - 1.0),
        100.0 * (0.5 * (above + mid) / closed - 1.0),
    );
    assert!((0.5 * (above + mid) / closed - 1.0).abs() < 0.01);
    assert!(mid > above, "softer between the sleepers");

    let (wp, k, c) = winkler_rail(120.0, 0.05);
    let w = Track::new(&wp).unwrap();
    for (f, tol) in [
        (0.0, 1e-4),
        (50.0, 1e-4),
        (120.0, 1e-4),
        (200.0, 1e-4),
        (400.0, 5e-3),
    ] {
        let omega = 2.0 * PI * f;
        let fe = w.receptance(60.03, f).unwrap();
        let cf = winkler_receptance(
            wp.rail.ei,
            wp.rail.mass_per_m,
            Complex64::new(k, omega * c),
            omega,
        );
        println!(
            "Winkler rail, {f:5.0} Hz: FE {:.4e} {:+.4e}i, closed form {:.4e} {:+.4e}i m/N, |Δ|/|α| = {:.2e}",
            fe.re,
            fe.im,
            cf.re,
            cf.im,
            (fe - cf).norm() / cf.norm()
        );
        assert!((fe - cf).norm() < tol * cf.norm());
    }
}

/// 3a: the track resonance (the peak of |receptance| of the discrete track, rail and
/// sleepers on the ballast, between 30 and 500 Hz) against the continuously supported beam on
/// the smeared support chain.
#[test]
fn track_resonance_against_smeared_support() {
    for (name, p) in [
        ("TTB-2D", TrackParams::ttb2d_zhai()),
        ("UIC60/Zhai without shear", {
            let mut p = TrackParams::uic60_zhai();
            if let Foundation::Discrete(s) = &mut p.foundation {
                s.k_shear = 0.0;
                s.c_shear = 0.0;
            }
            p
        }),
    ] {
        let s = discrete(&p);
        let t = Track::new(&p).unwrap();
        let x = t.supports()[t.supports().len() / 2].x + 0.5 * s.spacing;
        let f_fe = peak_frequency(&t, x, 30.0, 500.0, 94);
        let r = &p.rail;
        let cf = |f: f64| {
            let omega = 2.0 * PI * f;
            winkler_receptance(
                r.ei,
                r.mass_per_m,
                smeared_support_stiffness(&s, omega),
                omega,
            )
            .norm()
        };
        let f_cf = peak_of(cf, 30.0, 500.0, 94);
        let peak_fe = t.receptance(x, f_fe).unwrap().norm();
        println!(
            "{name}: track resonance {f_fe:.1} Hz (|α| {peak_fe:.3e} m/N), smeared support {f_cf:.1} Hz \
             (|α| {:.3e} m/N): {:+.2} %",
            cf(f_cf),
            100.0 * (f_fe / f_cf - 1.0)
        );
        let low = t.receptance(x, 10.0).unwrap().norm();
        println!(
            "  at 10 Hz: |α| {low:.4e} m/N, smeared support (Euler–Bernoulli) {:.4e} m/N ({:+.2} %)",
            cf(10.0),
            100.0 * (low / cf(10.0) - 1.0)
        );
        assert!((f_fe / f_cf - 1.0).abs() < 0.03);
    }
}

/// Samples (x, w) of the rail.
type Line = Vec<(f64, f64)>;

/// Runs a constant load P at speed v from x_start over `distance` and returns
/// (x_load, w under the load, the rail's deflection line at the end as (x, w)).
fn run_moving_load(
    track: &Track,
    p: f64,
    v: f64,
    x_start: f64,
    distance: f64,
    h: f64,
) -> (Line, Line) {
    let mut st = MovingLoadStepper::new(track, h, &[(x_start, p)]).unwrap();
    let steps = (distance / (v * h)).round() as usize;
    let mut under = Vec::with_capacity(steps);
    for k in 1..=steps {
        let x = x_start + v * h * k as f64;
        st.step(track, &[(x, p)]);
        under.push((x, track.rail_z(&st.q, x)));
    }
    let x_end = x_start + v * h * steps as f64;
    let line = (-100..=100)
        .map(|i| {
            let x = x_end + 0.05 * i as f64;
            (x - x_end, track.rail_z(&st.q, x))
        })
        .collect();
    (under, line)
}

/// 3c: a constant load moving on the Winkler-supported rail against the steady-state closed
/// form (Frýba), at 0.07 and 0.3 of the critical speed, and the step's convergence.
#[test]
fn moving_load_on_winkler_rail_against_steady_state() {
    let (wp, k, c) = winkler_rail(120.0, 0.05);
    let track = Track::new(&wp).unwrap();
    let (ei, m) = (wp.rail.ei, wp.rail.mass_per_m);
    let v_cr = (4.0 * k * ei / (m * m)).powf(0.25);
    let p = 100e3;
    let static_w = winkler_static_deflection(p, ei, k);
    for v in [50.0, 0.3 * v_cr] {
        let closed = analytic::WinklerMovingLoad::new(ei, m, k, c, v, p).unwrap();
        let h = 0.025 / v;
        let mut errs = Vec::new();
        for hh in [2.0 * h, h] {
            let (under, line) = run_moving_load(&track, p, v, 20.0, 40.0, hh);
            let err = line
                .iter()
                .map(|&(s, w)| (w - closed.deflection(s)).abs())
                .fold(0.0, f64::max);
            let w0 = under.last().unwrap().1;
            let (s_min, w_min) = line
                .iter()
                .copied()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let s_cf = (-100..=100)
                .map(|i| 0.05 * i as f64)
                .min_by(|a, b| closed.deflection(*a).total_cmp(&closed.deflection(*b)))
                .unwrap();
            println!(
                "v = {v:.1} m/s ({:.2} v_cr), h = {:.2e} s: w under the load {:.4} mm (closed form \
                 {:.4} mm, static {:.4} mm); largest w {:.4} mm at s = {s_min:+.2} m (closed \
                 form {:.4} mm at {s_cf:+.2} m); max |Δw| over s ∈ [−5, 5] m = {:.2e} of the static",
                v / v_cr,
                hh,
                -1e3 * w0,
                -1e3 * closed.deflection(0.0),
                1e3 * static_w,
                -1e3 * w_min,
                -1e3 * closed.deflection(s_cf),
                err / static_w
            );
            errs.push(err / static_w);
        }
        assert!(errs[1] < 1e-4, "within 1e-4 of the static deflection");
        assert!(errs[1] < errs[0], "the error falls with the step");
    }
    // The closed form at a crawl is the static line P·β/(2k).
    let crawl = analytic::WinklerMovingLoad::new(ei, m, k, c, 1e-3, p).unwrap();
    assert!((-crawl.deflection(0.0) / static_w - 1.0).abs() < 1e-6);
}

/// 3d: the ends do not reach the result: the deflection under a load moving through the
/// middle of the UIC60/Zhai track is the same on a track twice as long.
#[test]
fn finite_ends_do_not_reach_the_middle() {
    let v = 300.0 / 3.6;
    let p = 100e3;
    let mut runs = Vec::new();
    for length in [60.0, 120.0] {
        let mut tp = TrackParams::uic60_zhai();
        tp.length = length;
        let t = Track::new(&tp).unwrap();
        let mid = 0.5 * t.length();
        let (under, _) = run_moving_load(&t, p, v, mid - 10.0, 13.0, 2e-5);
        runs.push(
            under
                .into_iter()
                .filter(|(x, _)| (x - mid).abs() <= 3.0)
                .map(|(x, w)| (x - mid, w))
                .collect::<Vec<_>>(),
        );
    }
    let peak = runs[1].iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let diff = runs[0]
        .iter()
        .zip(&runs[1])
        .map(|(a, b)| {
            assert!((a.0 - b.0).abs() < 1e-9);
            (a.1 - b.1).abs()
        })
        .fold(0.0, f64::max);
    println!(
        "ends: 300 km/h through the middle ±3 m, 60 m against 120 m of track: max |Δw| = {:.3e} m \
         = {:.2e} of the peak {:.4} mm",
        diff,
        diff / peak,
        1e3 * peak
    );
    assert!(diff < 1e-4 * peak);
}

/// The setup of the default track (100 m, UIC60/Zhai): assembly and the factorisation of
/// the time step's effective stiffness, timed.
#[test]
fn default_setup_is_well_under_a_second() {
    let t0 = Instant::now();
    let p = TrackParams::uic60_zhai();
    let track = Track::new(&p).unwrap();
    let assembled = t0.elapsed();
    let st = MovingLoadStepper::new(&track, 1e-4, &[(50.0, 1e5)]).unwrap();
    let total = t0.elapsed();
    println!(
        "default track: {} coordinates, half-bandwidth {}, assembly {:.2} ms, with the step's \
         factorisation and the static start {:.2} ms",
        track.dof(),
        track.half_band(),
        1e3 * assembled.as_secs_f64(),
        1e3 * total.as_secs_f64()
    );
    assert!(st.step_size() == 1e-4);
    assert!(total.as_secs_f64() < 0.5);
}

/// The banded, pivoted LU against nalgebra's dense LU on the complex, indefinite dynamic
/// stiffness of a short track (UIC60/Zhai, 8 bays, 4 elements per bay) at 700 Hz.
#[test]
fn banded_lu_matches_dense_lu() {
    let mut p = TrackParams::uic60_zhai();
    p.length = 4.8;
    p.elements_per_bay = 4;
    let t = Track::new(&p).unwrap();
    let n = t.dof();
    let omega = 2.0 * PI * 700.0;
    let entry = |i: usize, j: usize| {
        Complex64::new(
            t.stiffness().get(i, j) - omega * omega * t.mass().get(i, j),
            omega * t.damping().get(i, j),
        )
    };
    let dense = nalgebra::DMatrix::from_fn(n, n, entry);
    let mut band = banded::Banded::zeros(n, t.half_band());
    for i in 0..n {
        for j in i.saturating_sub(t.half_band())..=(i + t.half_band()).min(n - 1) {
            band.add(i, j, entry(i, j));
        }
    }
    let rhs: Vec<Complex64> = (0..n)
        .map(|i| Complex64::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
        .collect();
    let expected = dense
        .clone()
        .lu()
        .solve(&nalgebra::DVector::from_vec(rhs.clone()))
        .unwrap();
    let mut x = rhs.clone();
    band.factor().unwrap().solve(&mut x);
    let err = x
        .iter()
        .zip(expected.iter())
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let scale = expected.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let mut ax = vec![Complex64::new(0.0, 0.0); n];
    band.mul(&x, &mut ax);
    let residual = ax
        .iter()
        .zip(&rhs)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    println!(
        "banded LU, {n} coordinates: max |x − x_dense|/max|x| = {:.2e}, residual {residual:.2e}",
        err / scale
    );
    assert!(err < 1e-9 * scale);
    assert!(residual < 1e-6);
}

/// The Timoshenko rail elements against an independent static result: the point deflection of
/// an infinite Timoshenko beam on a Winkler foundation, (1/π)∫₀^∞ dk / (k_T(k) + k) with
/// k_T = EI·κGA·k⁴/(κGA + EI·k²) the beam's static stiffness in wavenumber (integrated over
/// k = tan θ), which is larger
/// than Euler–Bernoulli's P·β/(2k) by the shear flexibility under the load.
#[test]
fn timoshenko_static_deflection_on_winkler() {
    let (mut wp, k, _) = winkler_rail(40.0, 0.01);
    wp.rail.theory = BeamTheory::Timoshenko;
    let r = wp.rail.clone();
    let n = 200_000;
    let dtheta = 0.5 * PI / n as f64;
    let integral: f64 = (0..n)
        .map(|i| {
            let theta = (i as f64 + 0.5) * dtheta;
            let kk = theta.tan();
            let stiffness = r.ei * r.kappa_ga * kk.powi(4) / (r.kappa_ga + r.ei * kk * kk) + k;
            dtheta / (theta.cos().powi(2) * stiffness)
        })
        .sum::<f64>()
        / PI;
    let eb = winkler_static_deflection(1.0, r.ei, k);
    let mut fe = [0.0; 2];
    for (slot, h) in [(0, 0.02), (1, 0.01)] {
        let (mut q, _, _) = winkler_rail(40.0, h);
        q.rail.theory = BeamTheory::Timoshenko;
        fe[slot] = Track::new(&q).unwrap().receptance(20.0, 0.0).unwrap().re;
    }
    println!(
        "Timoshenko on Winkler, static: FE {:.5e} (h = 2 cm), {:.5e} (1 cm) m/N; integral {:.5e} \
         m/N ({:+.3} %, {:+.3} %); Euler–Bernoulli Pβ/(2k) {:.5e} (Timoshenko {:+.2} %)",
        fe[0],
        fe[1],
        integral,
        100.0 * (fe[0] / integral - 1.0),
        100.0 * (fe[1] / integral - 1.0),
        eb,
        100.0 * (integral / eb - 1.0)
    );
    assert!((fe[0] / integral - 1.0).abs() < 1e-4);
    assert!((fe[1] / integral - 1.0).abs() < 1e-4);
}

/// How far the two beam theories part with frequency (the free rail's bending wavenumber,
/// UIC60), and the two closed forms agree: the Timoshenko wavenumber at its f_pp is π/d.
#[test]
fn beam_theories_part_with_frequency() {
    let r = RailParams::uic60();
    for f in [50.0, 100.0, 215.0, 500.0, 1000.0] {
        let (eb, ti) = (
            free_wavenumber_eb(r.ei, r.mass_per_m, f),
            free_wavenumber_timoshenko(r.ei, r.mass_per_m, r.kappa_ga, r.rho_i, f),
        );
        println!(
            "free UIC60 at {f:6.0} Hz: bending wavenumber Euler–Bernoulli {eb:.4} 1/m, \
             Timoshenko {ti:.4} 1/m ({:+.2} %)",
            100.0 * (ti / eb - 1.0)
        );
        assert!(ti > eb);
    }
    let f_pp = pinned_pinned_timoshenko(r.ei, r.mass_per_m, r.kappa_ga, r.rho_i, 0.6);
    let k = free_wavenumber_timoshenko(r.ei, r.mass_per_m, r.kappa_ga, r.rho_i, f_pp);
    assert!((k / (PI / 0.6) - 1.0).abs() < 1e-12);
    let k_eb = free_wavenumber_eb(
        r.ei,
        r.mass_per_m,
        pinned_pinned_eb(r.ei, r.mass_per_m, 0.6),
    );
    assert!((k_eb / (PI / 0.6) - 1.0).abs() < 1e-12);
}

/// The time step on the discretely supported track (UIC60/Zhai, 300 km/h, 100 kN): the
/// deflection under the load over the middle 3 m at h = 20, 10, 5, 2.5 µs. The rail's own modes
/// are undamped (the pads damp only what moves them), and Newmark's rule neither damps nor
/// resolves those above ~1/(πh); the differences settle into second order (÷4 per halving)
/// only once h resolves the Timoshenko rail's shear cut-off √(κGA/ρI)/2π = 5.1 kHz.
#[test]
fn moving_load_step_converges_on_the_discrete_track() {
    let mut tp = TrackParams::uic60_zhai();
    tp.length = 30.0;
    let t = Track::new(&tp).unwrap();
    let v = 300.0 / 3.6;
    let mid = 0.5 * t.length();
    let mut runs = Vec::new();
    for h in [2e-5, 1e-5, 5e-6, 2.5e-6] {
        let (under, _) = run_moving_load(&t, 1e5, v, mid - 6.0, 7.5, h);
        // The samples at the positions the coarsest run has (every 8e-5 s of travel).
        let stride = (2e-5 / h).round() as usize;
        runs.push(
            under
                .into_iter()
                .skip(stride - 1)
                .step_by(stride)
                .filter(|(x, _)| (x - mid).abs() <= 1.5)
                .collect::<Vec<_>>(),
        );
    }
    let peak = runs[3].iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let diff = |a: &Line, b: &Line| {
        a.iter()
            .zip(b)
            .map(|(p, q)| {
                assert!((p.0 - q.0).abs() < 1e-9);
                (p.1 - q.1).abs()
            })
            .fold(0.0, f64::max)
    };
    let d: Vec<f64> = (0..3).map(|i| diff(&runs[i], &runs[i + 1])).collect();
    println!(
        "discrete track, 300 km/h: max |w(h) − w(h/2)| / peak for h = 20, 10, 5 µs: {:.2e}, \
         {:.2e}, {:.2e} (ratios {:.2}, {:.2}); peak {:.4} mm; shear cut-off {:.0} Hz",
        d[0] / peak,
        d[1] / peak,
        d[2] / peak,
        d[0] / d[1],
        d[1] / d[2],
        1e3 * peak,
        (tp.rail.kappa_ga / tp.rail.rho_i).sqrt() / (2.0 * PI)
    );
    assert!(
        d[1] / d[2] > 3.0,
        "second order once the shear cut-off is resolved"
    );
    assert!(d[2] < 1e-4 * peak);
    assert!(d[0] < 1e-3 * peak, "bounded below the cut-off: no growth");
}

/// The coupling to a base (the deck): with free rail ends, the supports' base forces balance
/// the load (statics, Σ F_base = P), and a uniform base displacement lifts the whole track
/// rigidly (every coordinate u₀, rotations 0) and leaves the base forces at zero.
#[test]
fn base_forces_balance_the_load_and_a_uniform_base_lifts_the_track() {
    for theory in [BeamTheory::Timoshenko, BeamTheory::EulerBernoulli] {
        let mut p = TrackParams::uic60_zhai();
        p.length = 30.0;
        p.ends = RailEnds::Free;
        p.rail.theory = theory;
        let t = Track::new(&p).unwrap();
        let lu = t.stiffness().factor().unwrap();
        let n = t.dof();
        let ns = t.supports().len();
        let load = 1e5;
        let mut q = vec![0.0; n];
        t.add_loads(&[(15.13, load)], &mut q);
        lu.solve(&mut q);
        let mut fb = vec![0.0; ns];
        t.base_forces(&q, &vec![0.0; n], &[], &[], &mut fb);
        let total: f64 = fb.iter().sum();
        let u0 = 2e-3;
        let mut r = vec![0.0; n];
        t.add_base_motion(&vec![u0; ns], &[], &mut r);
        lu.solve(&mut r);
        let mut translations = Vec::new();
        for s in t.supports() {
            translations.extend([r[s.sleeper], r[s.ballast], t.rail_z(&r, s.x)]);
        }
        let worst = translations
            .iter()
            .map(|z| (z - u0).abs())
            .fold(0.0, f64::max);
        let mut fb0 = vec![0.0; ns];
        t.base_forces(&r, &vec![0.0; n], &vec![u0; ns], &[], &mut fb0);
        let worst_force = fb0.iter().map(|f| f.abs()).fold(0.0, f64::max);
        println!(
            "{theory:?}: Σ base forces {total:.6} N for a {load} N load ({:+.1e}); uniform base \
             {u0} m: max |z − u₀| = {worst:.1e} m, max |F_base| = {worst_force:.1e} N",
            total / load - 1.0
        );
        assert!((total / load - 1.0).abs() < 1e-9);
        assert!(worst < 1e-9 * u0);
        assert!(worst_force < 1e-6);
    }
}

/// The generalised-α rule (ρ∞ = 0.8): on the Winkler rail against Frýba's steady state (as
/// Newmark's rule in `moving_load_on_winkler_rail_against_steady_state`), and on the discrete
/// track, where it does not cure what Newmark's rule shows below the shear cut-off: the
/// differences between steps stay at ~3e-4 of the peak (a measurement, bounded here).
#[test]
fn generalised_alpha_against_steady_state_and_on_the_discrete_track() {
    let (wp, k, c) = winkler_rail(120.0, 0.05);
    let wt = Track::new(&wp).unwrap();
    let (ei, m) = (wp.rail.ei, wp.rail.mass_per_m);
    let vw = 0.3 * (4.0 * k * ei / (m * m)).powf(0.25);
    let closed = analytic::WinklerMovingLoad::new(ei, m, k, c, vw, 1e5).unwrap();
    let h = 0.025 / vw;
    let mut st = AlphaStepper::new(&wt, h, 0.8, &[(20.0, 1e5)]).unwrap();
    let steps = (40.0 / (vw * h)).round() as usize;
    for k in 1..=steps {
        st.step(&wt, &[(20.0 + vw * h * k as f64, 1e5)]);
    }
    let x_end = 20.0 + vw * h * steps as f64;
    let static_w = winkler_static_deflection(1e5, ei, k);
    let err = (-100..=100)
        .map(|i| {
            let s = 0.05 * i as f64;
            (wt.rail_z(&st.q, x_end + s) - closed.deflection(s)).abs()
        })
        .fold(0.0, f64::max)
        / static_w;
    println!("generalised-α ρ∞ = 0.8 on the Winkler rail at 0.3 v_cr, h = {h:.2e} s: max |Δw| / static = {err:.2e}");
    assert!(err < 1e-4);

    let mut tp = TrackParams::uic60_zhai();
    tp.length = 30.0;
    let t = Track::new(&tp).unwrap();
    let v = 300.0 / 3.6;
    let mid = 0.5 * t.length();
    let p = 1e5;
    let run = |h: f64, rho: f64| -> Line {
        let x0 = mid - 6.0;
        let mut st = AlphaStepper::new(&t, h, rho, &[(x0, p)]).unwrap();
        let steps = (7.5 / (v * h)).round() as usize;
        let stride = (8e-5 / h).round() as usize;
        let mut out = Vec::new();
        for k in 1..=steps {
            let x = x0 + v * h * k as f64;
            st.step(&t, &[(x, p)]);
            if k % stride == 0 && (x - mid).abs() <= 1.5 {
                out.push((x, t.rail_z(&st.q, x)));
            }
        }
        out
    };
    let diff = |a: &Line, b: &Line| {
        a.iter()
            .zip(b)
            .map(|(p, q)| {
                assert!((p.0 - q.0).abs() < 1e-9);
                (p.1 - q.1).abs()
            })
            .fold(0.0, f64::max)
    };
    let runs: Vec<Line> = [8e-5, 4e-5, 2e-5, 1e-5]
        .iter()
        .map(|&h| run(h, 0.8))
        .collect();
    let peak = runs[3].iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let d: Vec<f64> = (0..3)
        .map(|i| diff(&runs[i], &runs[i + 1]) / peak)
        .collect();
    println!(
        "generalised-α ρ∞ = 0.8, 300 km/h: max |w(h) − w(h/2)| / peak for h = 80, 40, 20 µs: \
         {:.2e}, {:.2e}, {:.2e} (ratios {:.2}, {:.2})",
        d[0],
        d[1],
        d[2],
        d[0] / d[1],
        d[1] / d[2]
    );
    assert!(d.iter().all(|&x| x < 1e-3), "bounded");
}

/// The static point receptance above the sleeper at x and mid-bay at x + d/2, and their mean
/// (the discrete track's counterpart of the smeared closed form, as in check b.).
fn static_point(t: &Track, x: f64, d: f64) -> (f64, f64, f64) {
    let above = t.receptance(x, 0.0).unwrap().re;
    let mid = t.receptance(x + 0.5 * d, 0.0).unwrap().re;
    (above, mid, 0.5 * (above + mid))
}

/// P·β/(2k) per newton for the smeared support of (k_p, k_b, k_f) over d.
fn smeared_static(ei: f64, k_p: f64, k_b: f64, k_f: f64, d: f64) -> f64 {
    let k = 1.0 / (1.0 / k_p + 1.0 / k_b + 1.0 / k_f) / d;
    winkler_static_deflection(1.0, ei, k)
}

/// Support variations, check 1: a 40-m soft spot (k_f × 0.5) on a 200-m TTB-2D track. In
/// its middle the static point deflection is the beam on elastic foundation's P·β/(2k) with
/// the reduced k = (1/k_p + 1/k_b + 1/(0.5 k_f))⁻¹/d, far outside it the uniform one (and the
/// uniform track's own).
#[test]
fn soft_spot_static_deflection_against_beam_on_elastic_foundation() {
    let mut p = TrackParams::ttb2d_zhai();
    p.length = 200.0;
    let s = discrete(&p);
    let uniform = Track::new(&p).unwrap();
    let factor = 0.5;
    p.variations = vec![SupportVariation::SoftSpot {
        x: 80.0,
        length: 40.0,
        factor,
    }];
    let t = Track::new(&p).unwrap();
    let soft = (0..t.supports().len())
        .filter(|&j| t.effective_support(j).k_subgrade < s.k_subgrade)
        .count();
    // Sleepers at 80.0, 80.6, …, 120.0 (x_j = 0.6 j: 134 … 200).
    assert_eq!(soft, 67, "sleepers within [80, 120] m");
    let ei = p.rail.ei;
    let closed_soft = smeared_static(ei, s.k_pad, s.k_ballast, factor * s.k_subgrade, s.spacing);
    let closed_uniform = smeared_static(ei, s.k_pad, s.k_ballast, s.k_subgrade, s.spacing);
    let (a, m, mean) = static_point(&t, 100.2, s.spacing);
    println!(
        "soft spot 40 m, k_f × {factor}: in its middle (x = 100.2 m) above a sleeper {a:.4e}, \
         mid-bay {m:.4e}, mean {mean:.4e} m/N; P·β/(2k) with the reduced k {closed_soft:.4e} m/N \
         ({:+.2} %); uniform P·β/(2k) {closed_uniform:.4e} m/N (the spot {:+.1} %)",
        100.0 * (mean / closed_soft - 1.0),
        100.0 * (closed_soft / closed_uniform - 1.0)
    );
    assert!((mean / closed_soft - 1.0).abs() < 0.01);
    for x in [30.0, 170.4] {
        let (a, m, mean) = static_point(&t, x, s.spacing);
        let (_, _, mean_u) = static_point(&uniform, x, s.spacing);
        println!(
            "  far outside (x = {x} m): above a sleeper {a:.4e}, mid-bay {m:.4e}, mean {mean:.4e} \
             m/N; uniform P·β/(2k) {closed_uniform:.4e} ({:+.2} %), the uniform track's mean \
             {mean_u:.4e} (relative difference {:.1e})",
            100.0 * (mean / closed_uniform - 1.0),
            (mean / mean_u - 1.0).abs()
        );
        assert!((mean / closed_uniform - 1.0).abs() < 0.01);
        assert!((mean / mean_u - 1.0).abs() < 1e-6);
    }
}

/// Support variations, check 2: a 20-m transition (k_b, k_f from × 1 at 90 m to × 3 at 110 m)
/// on a 200-m TTB-2D track: far before it the uniform closed form, far after it the one of the
/// stiffer support; in between, on the ramp, the sleepers' factors are linear in x.
#[test]
fn transition_static_deflection_on_both_sides() {
    let mut p = TrackParams::ttb2d_zhai();
    p.length = 200.0;
    let s = discrete(&p);
    let factor = 3.0;
    p.variations = vec![SupportVariation::Transition {
        x: 90.0,
        length: 20.0,
        factor,
    }];
    let t = Track::new(&p).unwrap();
    // The ramp: sleeper 175 at 105 m is 3/4 along it.
    let at = |j: usize| t.effective_support(j);
    assert!((t.supports()[175].x - 105.0).abs() < 1e-9);
    assert!((at(175).k_ballast / s.k_ballast - 2.5).abs() < 1e-9);
    assert!((at(175).c_subgrade / s.c_subgrade - 2.5).abs() < 1e-9);
    assert_eq!(at(149).k_subgrade, s.k_subgrade, "89.4 m: before it");
    assert!((at(200).k_subgrade / s.k_subgrade - factor).abs() < 1e-12);
    assert_eq!(at(175).k_pad, s.k_pad);
    let ei = p.rail.ei;
    for (x, k_b, k_f, side) in [
        (40.2, s.k_ballast, s.k_subgrade, "before"),
        (160.2, factor * s.k_ballast, factor * s.k_subgrade, "after"),
    ] {
        let closed = smeared_static(ei, s.k_pad, k_b, k_f, s.spacing);
        let (a, m, mean) = static_point(&t, x, s.spacing);
        println!(
            "transition × {factor} over [90, 110] m, {side} it (x = {x} m): above a sleeper \
             {a:.4e}, mid-bay {m:.4e}, mean {mean:.4e} m/N; P·β/(2k) {closed:.4e} m/N ({:+.2} %)",
            100.0 * (mean / closed - 1.0)
        );
        assert!((mean / closed - 1.0).abs() < 0.01);
    }
}

/// The static rail deflection of a pinned–pinned Euler–Bernoulli rail on springs, assembled
/// densely here from scratch: nodes at the sleepers x_j = j·d, j = 0 … n, the exact beam
/// stiffness between them (no load between the nodes: the static line is cubic there), one
/// spring `k[j]` per sleeper (its pad, ballast and subgrade in series), a downward load
/// `p_load` at node `at`. Returns w at every node (0 at the pinned ends).
fn dense_static_rail(ei: f64, d: f64, k: &[f64], at: usize, p_load: f64) -> Vec<f64> {
    let nodes = k.len();
    // Coordinates: w_j, θ_j at 2j, 2j + 1; the ends' w removed later.
    let n = 2 * nodes;
    let mut kk = nalgebra::DMatrix::<f64>::zeros(n, n);
    let e = ei / d.powi(3);
    let ke = [
        [12.0, 6.0 * d, -12.0, 6.0 * d],
        [6.0 * d, 4.0 * d * d, -6.0 * d, 2.0 * d * d],
        [-12.0, -6.0 * d, 12.0, -6.0 * d],
        [6.0 * d, 2.0 * d * d, -6.0 * d, 4.0 * d * d],
    ];
    for el in 0..nodes - 1 {
        let dofs = [2 * el, 2 * el + 1, 2 * el + 2, 2 * el + 3];
        for a in 0..4 {
            for b in 0..4 {
                kk[(dofs[a], dofs[b])] += e * ke[a][b];
            }
        }
    }
    for (j, kj) in k.iter().enumerate() {
        kk[(2 * j, 2 * j)] += kj;
    }
    let mut f = nalgebra::DVector::<f64>::zeros(n);
    f[2 * at] = -p_load;
    // Pinned ends: w_0 = w_n = 0 (rows and columns dropped).
    let keep: Vec<usize> = (0..n).filter(|&i| i != 0 && i != 2 * (nodes - 1)).collect();
    let kr = kk.select_rows(&keep).select_columns(&keep);
    let fr = f.select_rows(&keep);
    let q = kr.lu().solve(&fr).expect("a supported rail");
    let mut w = vec![0.0; nodes];
    for (r, &i) in keep.iter().enumerate() {
        if i % 2 == 0 {
            w[i / 2] = q[r];
        }
    }
    w
}

/// Support variations, check 3: a hanging sleeper in the middle of a 60-m TTB-2D track
/// (Euler–Bernoulli, no ballast shear, so each support statically is its springs in series),
/// a 100-kN load above it. The banded `Track` (12 elements per bay, sleeper and ballast masses
/// as coordinates) against the dense static solution above, within 1e-6; and the increase
/// over the fully supported track.
#[test]
fn hanging_sleeper_against_an_independent_static_solution() {
    let mut p = TrackParams::ttb2d_zhai();
    p.length = 60.0;
    let s = discrete(&p);
    let load = 1e5;
    let x_h = 30.1; // the nearest sleeper is 50, at 30.0 m
    let j_h = 50;
    let k_series = 1.0 / (1.0 / s.k_pad + 1.0 / s.k_ballast + 1.0 / s.k_subgrade);
    let n_sleepers = 101;
    let mut w_track = [0.0; 2];
    let mut w_dense = [0.0; 2];
    let mut adjacent = [(0.0, 0.0); 2];
    for (case, hanging) in [false, true].into_iter().enumerate() {
        let mut tp = p.clone();
        if hanging {
            tp.variations = vec![SupportVariation::HangingSleeper { x: x_h }];
        }
        let t = Track::new(&tp).unwrap();
        assert_eq!(t.supports().len(), n_sleepers);
        let x0 = t.supports()[j_h].x;
        assert!((x0 - 30.0).abs() < 1e-9);
        let mut q = vec![0.0; t.dof()];
        t.add_loads(&[(x0, load)], &mut q);
        t.stiffness().factor().unwrap().solve(&mut q);
        w_track[case] = t.rail_z(&q, x0);
        // The next sleeper's displacement and the force its ballast carries.
        let next = t.supports()[j_h + 1];
        let e = t.effective_support(j_h + 1);
        adjacent[case] = (
            q[next.sleeper],
            -e.k_ballast * (q[next.sleeper] - q[next.ballast]),
        );
        let mut k = vec![k_series; n_sleepers];
        if hanging {
            k[j_h] = 0.0;
            let h = t.effective_support(j_h);
            assert_eq!((h.k_ballast, h.c_ballast), (0.0, 0.0));
            assert_eq!(t.effective_support(j_h - 1), s);
        }
        w_dense[case] = dense_static_rail(p.rail.ei, s.spacing, &k, j_h, load)[j_h];
        println!(
            "{}: rail above sleeper {j_h} under {load} N: banded track {:.6e} m, dense static \
             {:.6e} m (relative {:.1e}); next sleeper z_s {:.4e} m, its ballast force {:.1} N",
            if hanging {
                "hanging sleeper"
            } else {
                "fully supported"
            },
            w_track[case],
            w_dense[case],
            (w_track[case] / w_dense[case] - 1.0).abs(),
            adjacent[case].0,
            adjacent[case].1,
        );
        assert!((w_track[case] / w_dense[case] - 1.0).abs() < 1e-6);
    }
    let ratio = w_track[1] / w_track[0];
    println!(
        "hanging sleeper: deflection above it {ratio:.4} × the fully supported one ({:+.1} %); the \
         next sleeper's displacement {:+.1} %, its ballast force {:+.1} %",
        100.0 * (ratio - 1.0),
        100.0 * (adjacent[1].0 / adjacent[0].0 - 1.0),
        100.0 * (adjacent[1].1 / adjacent[0].1 - 1.0),
    );
    assert!((1.1..2.0).contains(&ratio), "tens of per cent more");

    // The UIC60/Zhai track (Timoshenko, ballast shear), from the banded track alone.
    let mut u = TrackParams::uic60_zhai();
    u.length = 60.0;
    let mut w = [0.0; 2];
    for (case, hanging) in [false, true].into_iter().enumerate() {
        if hanging {
            u.variations = vec![SupportVariation::HangingSleeper { x: 30.0 }];
        }
        let t = Track::new(&u).unwrap();
        let mut q = vec![0.0; t.dof()];
        t.add_loads(&[(30.0, load)], &mut q);
        t.stiffness().factor().unwrap().solve(&mut q);
        w[case] = t.rail_z(&q, 30.0);
    }
    println!(
        "UIC60/Zhai (one rail, with ballast shear), 100 kN above a hanging sleeper: {:.4e} m \
         against {:.4e} m fully supported ({:+.1} %)",
        w[1],
        w[0],
        100.0 * (w[1] / w[0] - 1.0)
    );
    assert!(w[1] < w[0] && w[0] < 0.0);
}

/// Support variations, check 4: bad variations are rejected, naming the variation and field.
#[test]
fn validation_of_support_variations() {
    let err = |v: SupportVariation| -> String {
        let mut p = TrackParams::uic60_zhai();
        p.variations = vec![SupportVariation::HangingSleeper { x: 10.0 }, v];
        Track::new(&p).unwrap_err().to_string()
    };
    for (v, name) in [
        (
            SupportVariation::SoftSpot {
                x: f64::NAN,
                length: 5.0,
                factor: 0.5,
            },
            "variations[1].x",
        ),
        (
            SupportVariation::SoftSpot {
                x: 10.0,
                length: 5.0,
                factor: 0.0,
            },
            "variations[1].factor",
        ),
        (
            SupportVariation::Transition {
                x: 10.0,
                length: 5.0,
                factor: -2.0,
            },
            "variations[1].factor",
        ),
        (
            SupportVariation::Transition {
                x: 10.0,
                length: 5.0,
                factor: f64::INFINITY,
            },
            "variations[1].factor",
        ),
        (
            SupportVariation::Transition {
                x: 10.0,
                length: -1.0,
                factor: 2.0,
            },
            "variations[1].length",
        ),
        (
            SupportVariation::SoftSpot {
                x: 10.0,
                length: f64::NAN,
                factor: 2.0,
            },
            "variations[1].length",
        ),
        (
            SupportVariation::Transition {
                x: f64::NEG_INFINITY,
                length: 1.0,
                factor: 2.0,
            },
            "variations[1].x",
        ),
        (
            SupportVariation::HangingSleeper { x: f64::NAN },
            "variations[1].x",
        ),
        (
            SupportVariation::HangingSleeper { x: 100.6 },
            "variations[1].x",
        ),
        (
            SupportVariation::HangingSleeper { x: -0.4 },
            "variations[1].x",
        ),
    ] {
        let e = err(v);
        println!("{v:?}: {e}");
        assert!(e.contains(name), "{e}");
    }
    // On a Winkler foundation there are no sleepers to vary.
    let (mut wp, _, _) = winkler_rail(20.0, 0.1);
    wp.variations = vec![SupportVariation::SoftSpot {
        x: 5.0,
        length: 1.0,
        factor: 0.5,
    }];
    assert!(wp
        .validate()
        .unwrap_err()
        .to_string()
        .contains("variations"));
    // Valid ones: a step (length 0), a transition beyond the track, a hanging end sleeper.
    let mut p = TrackParams::uic60_zhai();
    p.variations = vec![
        SupportVariation::Transition {
            x: 50.0,
            length: 0.0,
            factor: 2.0,
        },
        SupportVariation::SoftSpot {
            x: -10.0,
            length: 500.0,
            factor: 0.8,
        },
        SupportVariation::HangingSleeper { x: 100.2 },
    ];
    let t = Track::new(&p).unwrap();
    let s = discrete(&p);
    let last = t.supports().len() - 1;
    // The step at 50.0 m falls on sleeper 83 (49.8 m, before it) and 84 (50.4 m).
    let e83 = t.effective_support(83);
    let e84 = t.effective_support(84);
    assert_eq!(e83.k_ballast, s.k_ballast);
    assert!((e84.k_ballast / s.k_ballast - 2.0).abs() < 1e-12);
    // Factors multiply: k_f × 2 × 0.8 after the step.
    assert!((e84.k_subgrade / s.k_subgrade - 1.6).abs() < 1e-12);
    assert_eq!(t.effective_support(last).k_ballast, 0.0);
}
