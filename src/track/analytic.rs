//! Closed forms the finite element track is checked against, written independently of it.

use super::params::SupportParams;
use nalgebra::{Complex, Matrix4, Vector4};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Pinned–pinned frequency of an Euler–Bernoulli rail on supports at spacing d, Hz:
/// f_pp = (π/d)²·√(EI/m_r)/(2π) (the first mode of a simply supported span d; on periodic
/// supports it is an exact mode of the track, the supports at its nodes).
pub fn pinned_pinned_eb(ei: f64, mass_per_m: f64, d: f64) -> f64 {
    (PI / d).powi(2) * (ei / mass_per_m).sqrt() / (2.0 * PI)
}

/// Pinned–pinned frequency of a Timoshenko rail, Hz: the lower root ω² of
/// (m_r·ρI/κGA)·ω⁴ − (m_r + k²·(ρI + EI·m_r/κGA))·ω² + EI·k⁴ = 0, k = π/d (the simply
/// supported Timoshenko beam, w = W sin kx, ψ = Ψ cos kx).
pub fn pinned_pinned_timoshenko(
    ei: f64,
    mass_per_m: f64,
    kappa_ga: f64,
    rho_i: f64,
    d: f64,
) -> f64 {
    let k = PI / d;
    let a = mass_per_m * rho_i / kappa_ga;
    let b = mass_per_m + k * k * (rho_i + ei * mass_per_m / kappa_ga);
    let c = ei * k.powi(4);
    // The lower root without cancellation: 2c/(b + √(b² − 4ac)).
    let w2 = 2.0 * c / (b + (b * b - 4.0 * a * c).sqrt());
    w2.sqrt() / (2.0 * PI)
}

/// Bending wavenumber of a free Euler–Bernoulli rail at frequency f, 1/m: (m_r·ω²/EI)^(1/4).
pub fn free_wavenumber_eb(ei: f64, mass_per_m: f64, f_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    (mass_per_m * w * w / ei).powf(0.25)
}

/// Bending wavenumber of a free Timoshenko rail at frequency f, 1/m: the positive root k² of
/// EI·k⁴ − (ρI + EI·m_r/κGA)·ω²·k² + (m_r·ρI/κGA)·ω⁴ − m_r·ω² = 0 (the propagating branch; the
/// same relation as [`pinned_pinned_timoshenko`], read for k at given ω).
pub fn free_wavenumber_timoshenko(
    ei: f64,
    mass_per_m: f64,
    kappa_ga: f64,
    rho_i: f64,
    f_hz: f64,
) -> f64 {
    let w = 2.0 * PI * f_hz;
    let b = (rho_i + ei * mass_per_m / kappa_ga) * w * w;
    let c = mass_per_m * rho_i / kappa_ga * w.powi(4) - mass_per_m * w * w;
    ((b + (b * b - 4.0 * ei * c).sqrt()) / (2.0 * ei)).sqrt()
}

/// β = (k/(4EI))^(1/4), 1/m: the wavenumber of an Euler–Bernoulli beam on a Winkler
/// foundation of stiffness k per metre.
pub fn winkler_beta(ei: f64, k_per_m: f64) -> f64 {
    (k_per_m / (4.0 * ei)).powf(0.25)
}

/// Static deflection under a point load P of an infinite Euler–Bernoulli beam on a Winkler
/// foundation, m: P·β/(2k) (Hetényi, *Beams on elastic foundation*, 1946).
pub fn winkler_static_deflection(p: f64, ei: f64, k_per_m: f64) -> f64 {
    p * winkler_beta(ei, k_per_m) / (2.0 * k_per_m)
}

/// Point receptance of an infinite Euler–Bernoulli beam on a foundation of dynamic stiffness
/// s_f(ω) per metre, m/N: 1/(8·EI·λ³), λ = ((s_f − m_r·ω²)/(4EI))^(1/4) on the principal
/// branch (the static limit is β/(2k); with damping, Im s_f > 0 keeps λ off the real-wave axis).
pub fn winkler_receptance(ei: f64, mass_per_m: f64, s_f: Complex64, omega: f64) -> Complex64 {
    let s = s_f - mass_per_m * omega * omega;
    let lambda = (s / (4.0 * ei)).powf(0.25);
    1.0 / (8.0 * ei * lambda * lambda * lambda)
}

/// The dynamic stiffness per metre of the discrete support chain smeared over the sleeper
/// spacing (pad, sleeper mass, ballast, ballast mass, subgrade in series; the shear coupling
/// does not act on a uniform deflection and is left out), N/m².
pub fn smeared_support_stiffness(s: &SupportParams, omega: f64) -> Complex64 {
    let j = Complex64::new(0.0, omega);
    let series = |a: Complex64, b: Complex64| a * b / (a + b);
    let ground = s.k_subgrade + j * s.c_subgrade;
    let under_ballast = ground - s.m_ballast * omega * omega;
    let under_sleeper =
        series(s.k_ballast + j * s.c_ballast, under_ballast) - s.m_sleeper * omega * omega;
    series(s.k_pad + j * s.c_pad, under_sleeper) / s.spacing
}

/// Steady-state deflection of an infinite Euler–Bernoulli beam on a viscoelastic Winkler
/// foundation under a constant downward load P moving at speed v (Frýba, *Vibration of solids
/// and structures under moving loads*, 1972, ch. 6; Timoshenko 1927): in the moving
/// coordinate s = x − v·t,
///
/// EI·W'''' + m_r·v²·W'' − c·v·W' + k·W = −P·δ(s),
///
/// W = Σ Aⱼ·e^{rⱼ s} over the two roots with Re r < 0 ahead of the load (s > 0) and over the
/// two with Re r > 0 behind it, W, W′, W″ continuous at s = 0 and EI·[W‴] = −P.
#[derive(Debug, Clone, PartialEq)]
pub struct WinklerMovingLoad {
    ahead: [(Complex64, Complex64); 2],
    behind: [(Complex64, Complex64); 2],
}

impl WinklerMovingLoad {
    /// The solution for EI (N·m²), m_r (kg/m), k and c per metre (N/m², N·s/m²), v (m/s) and
    /// P (N, downward). `None` above the critical speed (the roots do not split two and two).
    pub fn new(ei: f64, mass_per_m: f64, k: f64, c: f64, v: f64, p: f64) -> Option<Self> {
        // Companion matrix of r⁴ + (m v²/EI) r² − (c v/EI) r + k/EI.
        let (a2, a1, a0) = (mass_per_m * v * v / ei, -c * v / ei, k / ei);
        let comp = Matrix4::new(
            0.0, 0.0, 0.0, -a0, //
            1.0, 0.0, 0.0, -a1, //
            0.0, 1.0, 0.0, -a2, //
            0.0, 0.0, 1.0, 0.0,
        );
        let roots: Vector4<Complex<f64>> = comp.complex_eigenvalues();
        let neg: Vec<Complex64> = roots.iter().filter(|r| r.re < 0.0).copied().collect();
        let pos: Vec<Complex64> = roots.iter().filter(|r| r.re > 0.0).copied().collect();
        if neg.len() != 2 || pos.len() != 2 {
            return None;
        }
        // Unknowns [A₁, A₂, B₁, B₂]: Σ A rⁿ − Σ B rⁿ = 0 (n = 0, 1, 2), EI(Σ A r³ − Σ B r³) = −P.
        let mut m = nalgebra::Matrix4::<Complex64>::zeros();
        let mut rhs = nalgebra::Vector4::<Complex64>::zeros();
        for n in 0..4 {
            for (col, r) in neg.iter().enumerate() {
                m[(n, col)] = r.powu(n as u32);
            }
            for (col, r) in pos.iter().enumerate() {
                m[(n, 2 + col)] = -r.powu(n as u32);
            }
        }
        rhs[3] = Complex64::new(-p / ei, 0.0);
        let x = m.lu().solve(&rhs)?;
        Some(Self {
            ahead: [(x[0], neg[0]), (x[1], neg[1])],
            behind: [(x[2], pos[0]), (x[3], pos[1])],
        })
    }

    /// W(s), m (upward positive), s = x − v·t the distance ahead of the load.
    pub fn deflection(&self, s: f64) -> f64 {
        let terms = if s >= 0.0 { &self.ahead } else { &self.behind };
        terms.iter().map(|(a, r)| (a * (r * s).exp()).re).sum()
    }
}
