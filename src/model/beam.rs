//! Free–free Euler–Bernoulli beam modes of the carbody (001 eq 2–4, 003 eq 2–3, 004 eq 7–8).
//!
//! X_n(x) = sin βx + sinh βx − σ·(cos βx + cosh βx), σ = (sin βL − sinh βL)/(cos βL − cosh βL),
//! with cos βL·cosh βL = 1. Mode index n follows the seeds: n = 2 is the first (symmetric)
//! bending mode, β₂L = 4.730041; n = 3 the second (antisymmetric), β₃L = 7.853205. The thesis
//! prints a minus sign before cosh in σ's factor; that is an erratum (physics.md).

use crate::math;

/// One bending mode of a free–free uniform beam of length L.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamMode {
    /// Seed index n (2 = symmetric, 3 = antisymmetric, …).
    pub n: u32,
    /// β_n, rad/m.
    pub beta: f64,
    /// σ_n, the eigenfunction's cos+cosh coefficient.
    pub sigma: f64,
    /// Beam length L, m.
    pub length: f64,
}

/// Root β_nL of cos x·cosh x = 1 for seed index n ≥ 2 (Newton from the asymptote (n − 0.5)π).
pub fn beta_l_root(n: u32) -> f64 {
    assert!(n >= 2, "bending modes start at n = 2");
    let mut x = (n as f64 - 0.5) * std::f64::consts::PI;
    for _ in 0..50 {
        // f = cos x cosh x − 1, written as cos x − 1/cosh x to keep it O(1).
        let f = math::cos(x) - 1.0 / math::cosh(x);
        let df = -math::sin(x) + math::tanh(x) / math::cosh(x);
        let dx = f / df;
        x -= dx;
        if dx.abs() < 1e-15 * x {
            break;
        }
    }
    x
}

impl BeamMode {
    /// Mode n of a beam of length `length`.
    pub fn new(n: u32, length: f64) -> Self {
        let bl = beta_l_root(n);
        let sigma = (math::sin(bl) - math::sinh(bl)) / (math::cos(bl) - math::cosh(bl));
        Self {
            n,
            beta: bl / length,
            sigma,
            length,
        }
    }

    /// X_n(x), dimensionless.
    pub fn shape(&self, x: f64) -> f64 {
        let b = self.beta * x;
        math::sin(b) + math::sinh(b) - self.sigma * (math::cos(b) + math::cosh(b))
    }

    /// dX_n/dx, 1/m (the local slope per unit modal coordinate).
    pub fn slope(&self, x: f64) -> f64 {
        let b = self.beta * x;
        self.beta * (math::cos(b) + math::cosh(b) - self.sigma * (-math::sin(b) + math::sinh(b)))
    }

    /// d²X_n/dx², 1/m².
    pub fn curvature(&self, x: f64) -> f64 {
        let b = self.beta * x;
        self.beta
            * self.beta
            * (-math::sin(b) + math::sinh(b) - self.sigma * (-math::cos(b) + math::cosh(b)))
    }

    /// ∫₀^L X_n² dx, m (composite Gauss–Legendre, exact to rounding for these smooth shapes).
    pub fn integral_shape_squared(&self) -> f64 {
        integrate(|x| self.shape(x).powi(2), 0.0, self.length)
    }

    /// ∫₀^L X_n''² dx, 1/m³ (equals β⁴·∫X_n² for a free–free mode).
    pub fn integral_curvature_squared(&self) -> f64 {
        integrate(|x| self.curvature(x).powi(2), 0.0, self.length)
    }
}

/// Composite 5-point Gauss–Legendre quadrature on 64 panels.
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const NODES: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const WEIGHTS: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_08,
        0.236_926_885_056_189_08,
    ];
    let panels = 64;
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        for (xi, wi) in NODES.iter().zip(WEIGHTS) {
            sum += wi * f(mid + 0.5 * h * xi);
        }
    }
    0.5 * h * sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_match_tabulated_values() {
        assert!((beta_l_root(2) - 4.730_040_745).abs() < 1e-8);
        assert!((beta_l_root(3) - 7.853_204_624).abs() < 1e-8);
    }

    #[test]
    fn free_ends_have_no_moment_or_shear() {
        for n in [2, 3] {
            let m = BeamMode::new(n, 26.4);
            let scale = m.beta * m.beta;
            assert!(m.curvature(0.0).abs() < 1e-9 * scale);
            assert!(m.curvature(26.4).abs() < 1e-6 * scale);
        }
    }

    #[test]
    fn symmetry_and_orthogonality_to_rigid_modes() {
        let l = 26.4;
        let s = BeamMode::new(2, l);
        let a = BeamMode::new(3, l);
        for x in [0.5, 3.0, 8.1] {
            assert!((s.shape(x) - s.shape(l - x)).abs() < 1e-9);
            assert!((a.shape(x) + a.shape(l - x)).abs() < 1e-9);
        }
        // Free–free modes are orthogonal to bounce (1) and pitch (x − L/2).
        for m in [s, a] {
            assert!(integrate(|x| m.shape(x), 0.0, l).abs() < 1e-9);
            assert!(integrate(|x| m.shape(x) * (x - l / 2.0), 0.0, l).abs() < 1e-8);
        }
        assert!(integrate(|x| s.shape(x) * a.shape(x), 0.0, l).abs() < 1e-8);
    }

    #[test]
    fn modal_mass_ratio_matches_seed001() {
        // 001 Table 1: m_mc = 35 224 kg for m_c = 34 000 kg, i.e. ∫X²/L = 1.03600 (physics.md: 1.03596).
        let m = BeamMode::new(2, 26.4);
        let ratio = m.integral_shape_squared() / 26.4;
        assert!((ratio - 35_224.0 / 34_000.0).abs() < 2e-4, "{ratio}");
        let k_over = m.integral_curvature_squared() / m.integral_shape_squared();
        assert!((k_over / m.beta.powi(4) - 1.0).abs() < 1e-9);
    }
}
