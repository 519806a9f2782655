//! First-order form of M q̈ + C q̇ + K q = K_u u + C_u u̇ and its exact discretisation.
//!
//! # Realisation without input derivatives
//! On the rigid track the primary dampers see the irregularity's rate (C_u ≠ 0). The state
//!
//! x = [q; v],  v = q̇ − M⁻¹C_u·u
//!
//! removes u̇ from the state equation:
//!
//! ẋ = A x + B u,  A = [0, I; −M⁻¹K, −M⁻¹C],  B = [M⁻¹C_u; M⁻¹(K_u − C·M⁻¹C_u)].
//!
//! The physical velocity is q̇ = v + M⁻¹C_u·u. This is exact for any input: a held
//! (piecewise-constant) input gives the exact response to that staircase, including the
//! damper impulses at its jumps; a piecewise-linear input (given its slope) is integrated
//! exactly too.
//!
//! # Exact discretisation
//! Over a step h with u(t_k + τ) = u_k + τ·u̇_k,
//! x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ u̇_k, with Φ = e^{Ah}, Γ₀ = ∫₀ʰ e^{Aσ}dσ·B and
//! Γ₁ = ∫₀ʰ e^{A(h−τ)}τ dτ·B, all read off one matrix exponential of the augmented matrix
//! [[A, B, 0], [0, 0, I], [0, 0, 0]]·h (Van Loan's block form).

use super::SecondOrder;
use crate::model::N_INPUTS;
use nalgebra::{DMatrix, DVector};

/// Continuous-time state space of a model, in the realisation described in the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// Degrees of freedom n (the state has 2n entries).
    pub dof: usize,
    /// A (2n×2n).
    pub a: DMatrix<f64>,
    /// B (2n×4).
    pub b: DMatrix<f64>,
    /// M⁻¹K (n×n).
    minv_k: DMatrix<f64>,
    /// M⁻¹C (n×n).
    minv_c: DMatrix<f64>,
    /// M⁻¹K_u (n×4).
    minv_ku: DMatrix<f64>,
    /// M⁻¹C_u (n×4): physical velocity = v + M⁻¹C_u·u.
    pub minv_cu: DMatrix<f64>,
}

/// A physical signal to read out of the state.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// r·q.
    Displacement(Vec<f64>),
    /// r·q̇ (physical velocity).
    Velocity(Vec<f64>),
    /// r·q̈.
    Acceleration(Vec<f64>),
    /// The force k·Δ + c·Δ̇ of an element with Δ = a·q − b·u (dense a over q, b over inputs).
    ElementForce {
        /// Stiffness.
        stiffness: f64,
        /// Damping.
        damping: f64,
        /// a.
        on_coords: Vec<f64>,
        /// b.
        on_inputs: Vec<f64>,
    },
}

/// Output equation y = C_x x + D_u u + D_du u̇ for a list of signals.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputMap {
    /// C_x (p×2n).
    pub cx: DMatrix<f64>,
    /// D_u (p×4).
    pub du: DMatrix<f64>,
    /// D_du (p×4): direct dependence on the input rate (bodies resting on dampers).
    pub ddu: DMatrix<f64>,
}

/// Largest ‖M·h‖₁ for which a step is discretised: nalgebra's matrix exponential squares
/// ⌈log₂(‖M·h‖/4.25)⌉ times, and for norms near the top of the f64 range that count (and the
/// time it takes) has no bound; 1e12 is 38 squarings, and a step beyond it would span
/// ~10¹¹ periods of the model's fastest mode, which no coupling needs.
pub const MAX_EXPM_NORM: f64 = 1e12;

impl StateSpace {
    /// The largest step [`Discrete::new`] accepts for this system (see [`MAX_EXPM_NORM`]),
    /// s: MAX_EXPM_NORM / ‖[[A, B, 0], [0, 0, I], [0, 0, 0]]‖₁.
    pub fn max_step(&self) -> f64 {
        let n2 = self.a.nrows();
        let col_a = (0..n2).map(|j| self.a.column(j).iter().map(|x| x.abs()).sum::<f64>());
        let col_b = (0..self.b.ncols()).map(|j| self.b.column(j).iter().map(|x| x.abs()).sum());
        let norm = col_a.chain(col_b).fold(1.0f64, f64::max);
        MAX_EXPM_NORM / norm
    }

    /// Builds the realisation from the second-order matrices.
    pub fn new(sys: &SecondOrder) -> Self {
        let n = sys.dof();
        let minv = sys
            .m
            .clone()
            .try_inverse()
            .expect("a validated model has a positive definite mass matrix");
        let minv_k = &minv * &sys.k;
        let minv_c = &minv * &sys.c;
        let minv_ku = &minv * &sys.ku;
        let minv_cu = &minv * &sys.cu;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&minv_k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&minv_c));
        let mut b = DMatrix::zeros(2 * n, N_INPUTS);
        b.view_mut((0, 0), (n, N_INPUTS)).copy_from(&minv_cu);
        b.view_mut((n, 0), (n, N_INPUTS))
            .copy_from(&(&minv_ku - &minv_c * &minv_cu));
        Self {
            dof: n,
            a,
            b,
            minv_k,
            minv_c,
            minv_ku,
            minv_cu,
        }
    }

    /// Output matrices for a list of signals.
    pub fn outputs(&self, signals: &[Signal]) -> OutputMap {
        let n = self.dof;
        let p = signals.len();
        let mut map = OutputMap {
            cx: DMatrix::zeros(p, 2 * n),
            du: DMatrix::zeros(p, N_INPUTS),
            ddu: DMatrix::zeros(p, N_INPUTS),
        };
        for (i, s) in signals.iter().enumerate() {
            match s {
                Signal::Displacement(r) => {
                    for (j, rj) in r.iter().enumerate() {
                        map.cx[(i, j)] = *rj;
                    }
                }
                Signal::Velocity(r) => {
                    let r = DMatrix::from_row_slice(1, n, r);
                    map.cx.view_mut((i, n), (1, n)).copy_from(&r);
                    map.du.row_mut(i).copy_from(&(&r * &self.minv_cu));
                }
                Signal::Acceleration(r) => {
                    let r = DMatrix::from_row_slice(1, n, r);
                    map.cx
                        .view_mut((i, 0), (1, n))
                        .copy_from(&(-&r * &self.minv_k));
                    map.cx
                        .view_mut((i, n), (1, n))
                        .copy_from(&(-&r * &self.minv_c));
                    let d = &r * (&self.minv_ku - &self.minv_c * &self.minv_cu);
                    map.du.row_mut(i).copy_from(&d);
                    map.ddu.row_mut(i).copy_from(&(&r * &self.minv_cu));
                }
                Signal::ElementForce {
                    stiffness,
                    damping,
                    on_coords,
                    on_inputs,
                } => {
                    // F = k(a·q − b·u) + c(a·(v + M⁻¹C_u u) − b·u̇).
                    let a = DMatrix::from_row_slice(1, n, on_coords);
                    let b = DMatrix::from_row_slice(1, N_INPUTS, on_inputs);
                    map.cx
                        .view_mut((i, 0), (1, n))
                        .copy_from(&(&a * *stiffness));
                    map.cx.view_mut((i, n), (1, n)).copy_from(&(&a * *damping));
                    let d = &b * (-*stiffness) + &a * &self.minv_cu * *damping;
                    map.du.row_mut(i).copy_from(&d);
                    map.ddu.row_mut(i).copy_from(&(&b * (-*damping)));
                }
            }
        }
        map
    }

    /// The state x = [q; q̇ − M⁻¹C_u u] for given physical q, q̇ and input u.
    pub fn state_from_physical(
        &self,
        q: &[f64],
        qdot: &[f64],
        u: &[f64; N_INPUTS],
    ) -> DVector<f64> {
        let n = self.dof;
        let uv = DVector::from_row_slice(u);
        let corr = &self.minv_cu * uv;
        DVector::from_fn(2 * n, |i, _| {
            if i < n {
                q[i]
            } else {
                qdot[i - n] - corr[i - n]
            }
        })
    }
}

/// The exact one-step map of a [`StateSpace`] for a step h.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// Step size h, s.
    pub h: f64,
    /// Φ = e^{Ah}.
    pub phi: DMatrix<f64>,
    /// Γ₀ (response to a held input).
    pub gamma0: DMatrix<f64>,
    /// Γ₁ (response to the input's slope over the step).
    pub gamma1: DMatrix<f64>,
    /// [Φ | Γ₀ | Γ₁] row by row (row stride 2n + 8), copied from the three matrices by
    /// [`Discrete::new`]: the one-step map as one contiguous matrix over [x; u; u̇], which
    /// [`Discrete::step`] reads front to back. (The public matrices are for inspection:
    /// changing them afterwards does not change `step`.)
    packed: Vec<f64>,
}

impl Discrete {
    /// Discretises for step `h` (> 0) by one augmented matrix exponential.
    pub fn new(ss: &StateSpace, h: f64) -> Self {
        let n2 = ss.a.nrows();
        let m = N_INPUTS;
        let size = n2 + 2 * m;
        let mut z = DMatrix::zeros(size, size);
        z.view_mut((0, 0), (n2, n2)).copy_from(&ss.a);
        z.view_mut((0, n2), (n2, m)).copy_from(&ss.b);
        z.view_mut((n2, n2 + m), (m, m)).fill_with_identity();
        let e = (z * h).exp();
        let phi = e.view((0, 0), (n2, n2)).into_owned();
        let gamma0 = e.view((0, n2), (n2, m)).into_owned();
        let gamma1 = e.view((0, n2 + m), (n2, m)).into_owned();
        let mut packed = Vec::with_capacity(n2 * (n2 + 2 * m));
        for i in 0..n2 {
            packed.extend(phi.row(i).iter());
            packed.extend(gamma0.row(i).iter());
            packed.extend(gamma1.row(i).iter());
        }
        Self {
            h,
            phi,
            gamma0,
            gamma1,
            packed,
        }
    }

    /// x ← Φx + Γ₀u + Γ₁u̇, using `scratch` (length 2n) so nothing is allocated.
    ///
    /// One pass over the packed rows [Φᵢ | Γ₀ᵢ | Γ₁ᵢ]: each new state entry is one dot product
    /// with [x; u; u̇], summed in four interleaved partial sums in a fixed order. On x86-64 with
    /// AVX and FMA (every such CPU since 2013) the products are fused multiply–adds, four rows
    /// at a time, bit for bit the portable fused reference of the tests; elsewhere (no FMA) the
    /// same sums with separate multiplies and adds, which differ in the last bits.
    pub fn step(
        &self,
        x: &mut DVector<f64>,
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        scratch: &mut DVector<f64>,
    ) {
        let n2 = self.phi.nrows();
        assert!(
            x.len() == n2 && scratch.len() == n2,
            "state and scratch must have 2n entries"
        );
        let stride = n2 + 2 * N_INPUTS;
        let out = scratch.as_mut_slice();
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX and FMA (checked just above).
                unsafe { step_rows_fma(&self.packed, stride, x.as_slice(), u, du, out) };
                std::mem::swap(x, scratch);
                return;
            }
        }
        step_rows::<false>(&self.packed, stride, x.as_slice(), u, du, out);
        std::mem::swap(x, scratch);
    }
}

/// All rows of the one-step map: `out[i] = packed row i · [x; u; du]` ([`row_dot`]).
#[inline(always)]
fn step_rows<const FUSED: bool>(
    packed: &[f64],
    stride: usize,
    x: &[f64],
    u: &[f64; N_INPUTS],
    du: &[f64; N_INPUTS],
    out: &mut [f64],
) {
    for (row, o) in packed.chunks_exact(stride).zip(out.iter_mut()) {
        *o = row_dot::<FUSED>(row, x, u, du);
    }
}

/// [`step_rows`]`::<true>` with AVX and FMA: the four partial sums of [`row_dot`] are the four
/// lanes of one 256-bit register, updated by the same fused multiply–adds and combined in the
/// same order, so the results are bit for bit those of the portable fused code. Four rows at a
/// time share each load of x and keep four independent chains of additions in flight.
///
/// # Safety
/// The CPU must support AVX and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
unsafe fn step_rows_fma(
    packed: &[f64],
    stride: usize,
    x: &[f64],
    u: &[f64; N_INPUTS],
    du: &[f64; N_INPUTS],
    out: &mut [f64],
) {
    use std::arch::x86_64::*;
    let nx = x.len();
    let full = nx - nx % 4;
    assert!(stride == nx + 2 * N_INPUTS && packed.len() >= stride * out.len());
    // SAFETY (all loads below): every 4-wide load reads entries c..c + 4 of a row
    // (c + 4 ≤ full ≤ nx) or of x, or the 4 + 4 input entries of a row (nx..nx + 8 = stride);
    // the assert bounds the rows; unaligned loads throughout.
    unsafe {
        let uv = _mm256_loadu_pd(u.as_ptr());
        let duv = _mm256_loadu_pd(du.as_ptr());
        // The input terms, then (acc0 + acc2) + (acc1 + acc3), then the remainder columns.
        let finish = |acc: __m256d, row: *const f64| -> f64 {
            let acc = _mm256_fmadd_pd(_mm256_loadu_pd(row.add(nx)), uv, acc);
            let acc = _mm256_fmadd_pd(_mm256_loadu_pd(row.add(nx + 4)), duv, acc);
            let pair = _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
            let mut s = _mm_cvtsd_f64(_mm_add_sd(pair, _mm_unpackhi_pd(pair, pair)));
            for (k, xk) in x.iter().enumerate().skip(full) {
                s = (*row.add(k)).mul_add(*xk, s);
            }
            s
        };
        let mut chunks = out.chunks_exact_mut(4);
        let mut i = 0;
        for o in chunks.by_ref() {
            let r0 = packed.as_ptr().add(i * stride);
            let (r1, r2, r3) = (r0.add(stride), r0.add(2 * stride), r0.add(3 * stride));
            let (mut a0, mut a1, mut a2, mut a3) = (
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
            );
            let mut c = 0;
            while c < full {
                let xv = _mm256_loadu_pd(x.as_ptr().add(c));
                a0 = _mm256_fmadd_pd(_mm256_loadu_pd(r0.add(c)), xv, a0);
                a1 = _mm256_fmadd_pd(_mm256_loadu_pd(r1.add(c)), xv, a1);
                a2 = _mm256_fmadd_pd(_mm256_loadu_pd(r2.add(c)), xv, a2);
                a3 = _mm256_fmadd_pd(_mm256_loadu_pd(r3.add(c)), xv, a3);
                c += 4;
            }
            o[0] = finish(a0, r0);
            o[1] = finish(a1, r1);
            o[2] = finish(a2, r2);
            o[3] = finish(a3, r3);
            i += 4;
        }
        for o in chunks.into_remainder() {
            let row = packed.as_ptr().add(i * stride);
            let mut acc = _mm256_setzero_pd();
            let mut c = 0;
            while c < full {
                let xv = _mm256_loadu_pd(x.as_ptr().add(c));
                acc = _mm256_fmadd_pd(_mm256_loadu_pd(row.add(c)), xv, acc);
                c += 4;
            }
            *o = finish(acc, row);
            i += 1;
        }
    }
}

// The four interleaved partial sums of `row_dot` take the inputs lane by lane.
const _: () = assert!(N_INPUTS == 4);

/// `acc + a·b`, fused (one rounding) or not. The fused form is the reference of the FMA
/// kernel's test: `libm::fma` rounds correctly everywhere, where `f64::mul_add` without the FMA
/// instruction calls the C runtime's `fma` (mingw's is wrong in the last bit).
#[inline(always)]
fn mac<const FUSED: bool>(acc: f64, a: f64, b: f64) -> f64 {
    if FUSED {
        libm::fma(a, b, acc)
    } else {
        acc + a * b
    }
}

/// `row · [x; u; du]` for a packed row [Φᵢ | Γ₀ᵢ | Γ₁ᵢ] (`row.len() = x.len() + 8`): four
/// partial sums over the columns of Φ taken four at a time, the inputs added lane by lane,
/// the partial sums combined as (s₀ + s₂) + (s₁ + s₃), then the remaining columns.
#[inline(always)]
fn row_dot<const FUSED: bool>(
    row: &[f64],
    x: &[f64],
    u: &[f64; N_INPUTS],
    du: &[f64; N_INPUTS],
) -> f64 {
    let (p, g) = row.split_at(x.len());
    let (g0, g1) = g.split_at(N_INPUTS);
    let mut acc = [0.0f64; 4];
    let pc = p.chunks_exact(4);
    let xc = x.chunks_exact(4);
    let (pr, xr) = (pc.remainder(), xc.remainder());
    for (a, b) in pc.zip(xc) {
        for k in 0..4 {
            acc[k] = mac::<FUSED>(acc[k], a[k], b[k]);
        }
    }
    for k in 0..4 {
        acc[k] = mac::<FUSED>(acc[k], g0[k], u[k]);
        acc[k] = mac::<FUSED>(acc[k], g1[k], du[k]);
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (a, b) in pr.iter().zip(xr) {
        s = mac::<FUSED>(s, *a, *b);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Model, TrackModel};
    use crate::params::Params;

    #[test]
    fn packed_step_is_phi_x_plus_gamma_u() {
        for track in [TrackModel::Rigid, TrackModel::ExtendedElastic] {
            let model = Model::build(&Params::default(), track).unwrap();
            let ss = StateSpace::new(&SecondOrder::assemble(&model));
            let d = Discrete::new(&ss, 1e-3);
            let n2 = 2 * ss.dof;
            let x0 = DVector::from_fn(n2, |i, _| ((i as f64) * 0.37).sin() * 1e-3);
            let u = [1e-3, -2e-3, 3e-3, 0.5e-3];
            let du = [0.1, 0.0, -0.3, 0.2];
            let reference = &d.phi * &x0
                + &d.gamma0 * DVector::from_row_slice(&u)
                + &d.gamma1 * DVector::from_row_slice(&du);
            let mut x = x0.clone();
            let mut scratch = DVector::zeros(n2);
            d.step(&mut x, &u, &du, &mut scratch);
            let err = (&x - &reference).amax();
            assert!(err <= 1e-14 * reference.amax(), "{track:?}: {err:e}");
        }
    }

    #[test]
    fn fma_kernel_equals_the_portable_fused_reference_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        {
            if !(std::arch::is_x86_feature_detected!("avx")
                && std::arch::is_x86_feature_detected!("fma"))
            {
                return;
            }
            for nx in [1usize, 3, 4, 14, 30, 31, 36, 44] {
                let stride = nx + 2 * N_INPUTS;
                for rows in [1usize, 3, 4, 7, nx] {
                    let v = |i: usize| ((i as f64) * 0.613).sin() * 10f64.powi((i % 7) as i32 - 3);
                    let packed: Vec<f64> = (0..rows * stride).map(v).collect();
                    let x: Vec<f64> = (0..nx).map(|i| v(i + 1000)).collect();
                    let u = [v(1), v(2), v(3), v(4)];
                    let du = [v(5), 0.0, v(7), -v(8)];
                    let mut a = vec![0.0; rows];
                    let mut b = vec![0.0; rows];
                    let mut c = vec![0.0; rows];
                    step_rows::<true>(&packed, stride, &x, &u, &du, &mut a);
                    // SAFETY: AVX and FMA are available (checked above); the sizes match.
                    unsafe { step_rows_fma(&packed, stride, &x, &u, &du, &mut b) };
                    step_rows::<false>(&packed, stride, &x, &u, &du, &mut c);
                    for ((p, q), r) in a.iter().zip(&b).zip(&c) {
                        assert_eq!(p.to_bits(), q.to_bits(), "nx = {nx}, rows = {rows}");
                        // The unfused fallback agrees to rounding.
                        assert!((p - r).abs() <= 1e-13 * (1.0 + p.abs()), "{p} vs {r}");
                    }
                }
            }
        }
    }
}
