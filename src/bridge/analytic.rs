//! Closed-form responses of a simply supported beam, to check the discretised [`super::Bridge`].
//!
//! Nothing here uses the discretisation: each mode's response to a constant force P moving at
//! speed v is the textbook solution of a damped oscillator under harmonic forcing from rest,
//! followed by free vibration once the force has left the span (Frýba, *Vibration of solids
//! and structures under moving loads*, ch. 1, with modal damping ζ instead of Frýba's ω_b).
//!
//! Signs as in the rest of the crate: z positive **upward**, P positive downward, so a load
//! deflects the beam to z < 0.

use super::BridgeParams;
use std::f64::consts::PI;

/// Modal displacement and velocity (qₙ in m, q̇ₙ in m/s) of mode `n` (1-based) at time `t`
/// (s) under a constant force `p` (N, downward) entering the span at x = 0 at t = 0 and moving
/// at `v` (m/s, > 0), so that its modal force is
///
/// fₙ(t) = −(2P/(μL))·sin(Ωₙt) for 0 ≤ t ≤ L/v, 0 afterwards,  Ωₙ = nπv/L,
///
/// with the mode at rest at t = 0. For t < 0 the result is (0, 0).
pub fn moving_force_mode(bp: &BridgeParams, n: usize, p: f64, v: f64, t: f64) -> (f64, f64) {
    if t <= 0.0 {
        return (0.0, 0.0);
    }
    let w = bp.omega(n);
    let zeta = bp.zeta;
    let big_omega = n as f64 * PI * v / bp.l;
    let f0 = -2.0 * p / (bp.mu * bp.l);
    let t_exit = bp.l / v;
    let forced = |t: f64| harmonic_from_rest(w, zeta, f0, big_omega, t);
    if t <= t_exit {
        forced(t)
    } else {
        let (q, qd) = forced(t_exit);
        free_vibration(w, zeta, q, qd, t - t_exit)
    }
}

/// Response (q, q̇) at time t of q̈ + 2ζωq̇ + ω²q = f₀·sin(Ωt) from q(0) = q̇(0) = 0: the
/// steady-state part A·sin Ωt + B·cos Ωt plus the damped homogeneous part that cancels it
/// at t = 0. At undamped resonance (ζ = 0, Ω = ω) the secular solution
/// q = f₀/(2ω²)·(sin ωt − ωt·cos ωt) is used.
fn harmonic_from_rest(w: f64, zeta: f64, f0: f64, big_omega: f64, t: f64) -> (f64, f64) {
    let d = (w * w - big_omega * big_omega).powi(2) + (2.0 * zeta * w * big_omega).powi(2);
    if d == 0.0 {
        let (s, c) = (w * t).sin_cos();
        let q = f0 / (2.0 * w * w) * (s - w * t * c);
        let qd = f0 / (2.0 * w * w) * (w * w * t * s);
        return (q, qd);
    }
    let a = f0 * (w * w - big_omega * big_omega) / d;
    let b = -f0 * 2.0 * zeta * w * big_omega / d;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    // Homogeneous part e^{−ζωt}(C₁ cos ω_d t + C₂ sin ω_d t) with q(0) = 0 → C₁ = −B and
    // q̇(0) = 0 → AΩ − ζωC₁ + ω_d C₂ = 0.
    let c1 = -b;
    let c2 = (zeta * w * c1 - a * big_omega) / wd;
    let (so, co) = (big_omega * t).sin_cos();
    let (sd, cd) = (wd * t).sin_cos();
    let e = (-zeta * w * t).exp();
    let q = a * so + b * co + e * (c1 * cd + c2 * sd);
    let qd = big_omega * (a * co - b * so)
        + e * ((-zeta * w * c1 + wd * c2) * cd + (-zeta * w * c2 - wd * c1) * sd);
    (q, qd)
}

/// Free damped vibration (q, q̇) a time τ after the state (q₀, q̇₀).
fn free_vibration(w: f64, zeta: f64, q0: f64, qd0: f64, tau: f64) -> (f64, f64) {
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let c1 = q0;
    let c2 = (qd0 + zeta * w * q0) / wd;
    let (sd, cd) = (wd * tau).sin_cos();
    let e = (-zeta * w * tau).exp();
    let q = e * (c1 * cd + c2 * sd);
    let qd = e * ((-zeta * w * c1 + wd * c2) * cd + (-zeta * w * c2 - wd * c1) * sd);
    (q, qd)
}

/// Deck displacement z(x, t) (m, upward) under one constant force `p` (N, downward) entering at
/// x = 0 at t = 0 with speed `v` (m/s), as the sum of the first `n_terms` modes of
/// [`moving_force_mode`] (`bp.n_modes` is ignored: many terms are meant, e.g. 100–200).
pub fn moving_force_z(bp: &BridgeParams, p: f64, v: f64, t: f64, x: f64, n_terms: usize) -> f64 {
    if !(0.0..=bp.l).contains(&x) {
        return 0.0;
    }
    (1..=n_terms)
        .map(|n| (n as f64 * PI * x / bp.l).sin() * moving_force_mode(bp, n, p, v, t).0)
        .sum()
}

/// Midspan displacement z(L/2, t) (m, upward) under one moving constant force; see
/// [`moving_force_z`].
pub fn moving_force_midspan_z(bp: &BridgeParams, p: f64, v: f64, t: f64, n_terms: usize) -> f64 {
    moving_force_z(bp, p, v, t, bp.l / 2.0, n_terms)
}

/// Midspan displacement (m, upward) under several constant forces `loads[j]` = (Pⱼ in N
/// downward, tⱼ in s: the time at which force j enters the span at x = 0), all moving at
/// `v`: the superposition Σⱼ z₁(t − tⱼ) of [`moving_force_midspan_z`].
pub fn moving_forces_midspan_z(
    bp: &BridgeParams,
    loads: &[(f64, f64)],
    v: f64,
    t: f64,
    n_terms: usize,
) -> f64 {
    loads
        .iter()
        .map(|&(p, tj)| moving_force_midspan_z(bp, p, v, t - tj, n_terms))
        .sum()
}

/// Static midspan displacement under a point load `p` (N, downward) at midspan:
/// z = −PL³/(48EI) (m, upward, so negative).
pub fn static_midspan_z(p: f64, l: f64, ei: f64) -> f64 {
    -p * l.powi(3) / (48.0 * ei)
}

/// Static deflection line z(x) (m, upward) of a simply supported beam of span `l` and stiffness
/// `ei` under a point load `p` (N, downward) at `a` (0 ≤ a ≤ L): for x ≤ a,
/// z = −P·b·x·(L² − b² − x²)/(6·L·EI) with b = L − a, and the mirror image for x > a; 0 off the
/// span.
pub fn static_z(p: f64, a: f64, x: f64, l: f64, ei: f64) -> f64 {
    if !(0.0..=l).contains(&x) || !(0.0..=l).contains(&a) {
        return 0.0;
    }
    // Mirror so that x lies left of the load.
    let (x, a) = if x <= a { (x, a) } else { (l - x, l - a) };
    let b = l - a;
    -p * b * x * (l * l - b * b - x * x) / (6.0 * l * ei)
}

/// The static envelope at midspan: the largest static midspan deflection δ_stat (m, downward,
/// so ≥ 0) of a group of point loads crossing the span, over every position of the group.
/// `loads[j]` = (Pⱼ in N downward, dⱼ in m: its distance behind the leading load, ≥ 0). Each
/// load contributes [`static_z`] at L/2; the maximum is searched on a grid of L/4000 in the
/// leading load's position and at every position that puts one load at midspan (where the
/// sum of the piecewise-cubic influence lines has its kinks). The denominator of the dynamic
/// amplification φ = δ_dyn/δ_stat.
pub fn static_midspan_envelope(loads: &[(f64, f64)], l: f64, ei: f64) -> f64 {
    let z = |x1: f64| -> f64 {
        loads
            .iter()
            .map(|&(p, d)| static_z(p, x1 - d, l / 2.0, l, ei))
            .sum()
    };
    let d_max = loads.iter().fold(0.0f64, |m, &(_, d)| m.max(d));
    let n = 4000usize;
    let span = l + d_max;
    let grid = (0..=n).map(|i| span * i as f64 / n as f64);
    let kinks = loads.iter().map(|&(_, d)| l / 2.0 + d);
    grid.chain(kinks).map(|x1| -z(x1)).fold(0.0f64, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One load: δ_stat = PL³/(48EI); two equal loads a apart, symmetric about midspan at the
    /// maximum (for a < 0.586L): 2·P·b·(3L² − 4b²)/(48EI) with b = (L − a)/2 (each load at b
    /// from a support), written out here.
    #[test]
    fn static_envelope_of_one_and_two_loads() {
        let (p, l, ei) = (1e5, 25.0, 3e10);
        let one = static_midspan_envelope(&[(p, 0.0)], l, ei);
        assert!((one / (p * l.powi(3) / (48.0 * ei)) - 1.0).abs() < 1e-12);
        // Two loads 2.5 m apart: the envelope is reached with one load at midspan (the
        // other at 10 m) or symmetric? For a point x = L/2 the influence line is
        // z = P·x'(3L² − 4x'²)/(48EI) for a load at x' ≤ L/2: with one load at midspan the
        // other at L/2 − a gives P L³/48EI + P(L/2 − a)(3L² − 4(L/2 − a)²)/(48EI).
        let a = 2.5;
        let infl = |x: f64| p * x * (3.0 * l * l - 4.0 * x * x) / (48.0 * ei);
        let at_mid = infl(l / 2.0) + infl(l / 2.0 - a);
        let b = (l - a) / 2.0;
        let symmetric = 2.0 * infl(b);
        let two = static_midspan_envelope(&[(p, 0.0), (p, a)], l, ei);
        let expect = at_mid.max(symmetric);
        assert!((two / expect - 1.0).abs() < 1e-6, "{two} vs {expect}");
    }

    #[test]
    fn static_line_is_consistent() {
        let (p, l, ei) = (1e5, 25.0, 3e10);
        assert_eq!(
            static_z(p, l / 2.0, l / 2.0, l, ei),
            static_midspan_z(p, l, ei)
        );
        // Maxwell reciprocity: z at x under a load at a equals z at a under a load at x.
        let z1 = static_z(p, 5.0, 17.0, l, ei);
        let z2 = static_z(p, 17.0, 5.0, l, ei);
        assert!((z1 - z2).abs() < 1e-15 && z1 < 0.0);
        assert_eq!(static_z(p, 5.0, 0.0, l, ei), 0.0);
        assert_eq!(static_z(p, 5.0, l, l, ei), 0.0);
    }

    /// A very slow load is quasi-static: the midspan displacement when the load is at a equals
    /// the static influence line z(L/2) for a load at a (to the dynamic amplification of
    /// α = 0.002, measured < 1e-3 of the peak).
    #[test]
    fn slow_moving_force_is_quasi_static() {
        let bp = BridgeParams::default();
        let v = 0.002 * bp.critical_speed();
        let p = 1e5;
        let peak = static_midspan_z(p, bp.l, bp.ei).abs();
        for frac in [0.1, 0.25, 0.5, 0.8] {
            let a = frac * bp.l;
            let t = a / v;
            let z = moving_force_midspan_z(&bp, p, v, t, 100);
            let zs = static_z(p, a, bp.l / 2.0, bp.l, bp.ei);
            assert!((z - zs).abs() < 1e-3 * peak, "a = {a}: {z} vs {zs}");
        }
    }

    /// The closed form satisfies its ODE: finite-difference q̈ + 2ζωq̇ + ω²q = f(t), and q̇ is
    /// the derivative of q, on both sides of the exit time.
    #[test]
    fn modal_closed_form_satisfies_the_oscillator_equation() {
        let bp = BridgeParams::default();
        let (p, v) = (1e5, 80.0);
        for n in [1, 2, 5] {
            let w = bp.omega(n);
            let f = |t: f64| {
                if t <= bp.l / v {
                    -2.0 * p / (bp.mu * bp.l) * (n as f64 * PI * v / bp.l * t).sin()
                } else {
                    0.0
                }
            };
            for t in [0.05, 0.2, 0.5] {
                let dt = 1e-5;
                let (q, qd) = moving_force_mode(&bp, n, p, v, t);
                let (qp, qdp) = moving_force_mode(&bp, n, p, v, t + dt);
                let (qm, qdm) = moving_force_mode(&bp, n, p, v, t - dt);
                let scale = (2.0 * p / (bp.mu * bp.l)) / (w * w);
                assert!(((qp - qm) / (2.0 * dt) - qd).abs() < 1e-6 * scale * w);
                let qdd = (qdp - qdm) / (2.0 * dt);
                let res = qdd + 2.0 * bp.zeta * w * qd + w * w * q - f(t);
                assert!(res.abs() < 1e-5 * scale * w * w, "n {n} t {t}: {res:e}");
            }
        }
        // At rest at entry.
        assert_eq!(moving_force_mode(&bp, 1, p, v, 0.0), (0.0, 0.0));
    }
}
