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

impl OutputMap {
    /// Entry (i, c) of [C_x | D_u | D_u̇], the map over z = [x; u; u̇].
    pub fn z_entry(&self, i: usize, c: usize) -> f64 {
        let nx = self.cx.ncols();
        if c < nx {
            self.cx[(i, c)]
        } else if c < nx + N_INPUTS {
            self.du[(i, c - nx)]
        } else {
            self.ddu[(i, c - nx - N_INPUTS)]
        }
    }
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
    /// Γ₂ (response to the input's second derivative: u(t_k + τ) = u + τu̇ + τ²ü/2).
    pub gamma2: DMatrix<f64>,
    /// [Φ | Γ₀ | Γ₁ | Γ₂] column by column, each column padded with zeros to `rows` entries
    /// (2n rounded up to a multiple of 4), copied from the matrices by [`Discrete::new`]: the
    /// layout [`Discrete::step`] reads. (The public matrices are for inspection: changing
    /// them afterwards does not change `step`.)
    packed: Vec<f64>,
    rows: usize,
    /// Output rows after the state rows ([`Discrete::with_outputs`]; 0 for [`Discrete::new`]).
    outputs: usize,
}

/// Most rows computed in one pass of the AVX kernel: 12 registers of 4 (of the 16), so the
/// accumulators and the broadcast input stay in registers (the loads are the FMAs' memory
/// operands). One pass covers the elastic track's 30 states and 7 dense outputs, which a
/// limit of 8 made two (issue 16: 1.88× → 1.54× the bare kernel).
#[cfg(target_arch = "x86_64")]
const PASS_VECTORS: usize = 12;

impl Discrete {
    /// Discretises for step `h` (> 0) by one augmented matrix exponential,
    /// exp([[A, B, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]·h) = [[Φ, Γ₀, Γ₁, Γ₂], …]
    /// (Van Loan): the input chain u, u̇, ü with ü constant gives
    /// u(t_k + τ) = u + τu̇ + τ²ü/2, so Γ₂ = ∫₀ʰ e^{A(h−τ)}·τ²/2 dτ·B.
    pub fn new(ss: &StateSpace, h: f64) -> Self {
        Self::with_outputs(ss, h, &DMatrix::zeros(0, ss.a.nrows() + 2 * N_INPUTS))
    }

    /// [`Discrete::new`] with output rows after the state rows, for [`Discrete::map`]: the
    /// outputs y = C x + D_u u + D_u̇ u̇ at the end of the step (`out` = [C | D_u | D_u̇], p ×
    /// (2n + 8)), of the new state and the input's value and rate there, as rows over the
    /// *old* state and the inputs: y_{k+1} = CΦ x + (CΓ₀ + D_u) u + (CΓ₁ + h D_u + D_u̇) u̇ +
    /// (CΓ₂ + h²/2 D_u + h D_u̇) ü. The step computes them with the state in one pass: the
    /// kernel's chains of additions are as long as the columns, so the extra rows come almost
    /// free (exact to rounding: C(Φx) and (CΦ)x differ in the last bits).
    pub fn with_outputs(ss: &StateSpace, h: f64, out: &DMatrix<f64>) -> Self {
        let n2 = ss.a.nrows();
        let m = N_INPUTS;
        let size = n2 + 3 * m;
        let mut z = DMatrix::zeros(size, size);
        z.view_mut((0, 0), (n2, n2)).copy_from(&ss.a);
        z.view_mut((0, n2), (n2, m)).copy_from(&ss.b);
        z.view_mut((n2, n2 + m), (2 * m, 2 * m))
            .fill_with_identity();
        let e = (z * h).exp();
        let phi = e.view((0, 0), (n2, n2)).into_owned();
        let gamma0 = e.view((0, n2), (n2, m)).into_owned();
        let gamma1 = e.view((0, n2 + m), (n2, m)).into_owned();
        let gamma2 = e.view((0, n2 + 2 * m), (n2, m)).into_owned();
        assert_eq!(out.ncols(), n2 + 2 * m, "output rows are over [x; u; u̇]");
        let p = out.nrows();
        let c = out.columns(0, n2);
        let (d_u, d_du) = (out.columns(n2, m), out.columns(n2 + m, m));
        let y_x = c * &phi;
        let y_u = c * &gamma0 + d_u;
        let y_du = c * &gamma1 + d_u * h + d_du;
        let y_ddu = c * &gamma2 + d_u * (0.5 * h * h) + d_du * h;
        let rows = (n2 + p).div_ceil(4) * 4;
        let mut packed = Vec::with_capacity(rows * (n2 + 3 * m));
        for (state, outs) in [
            (&phi, &y_x),
            (&gamma0, &y_u),
            (&gamma1, &y_du),
            (&gamma2, &y_ddu),
        ] {
            for (cs, co) in state.column_iter().zip(outs.column_iter()) {
                packed.extend(cs.iter());
                packed.extend(co.iter());
                packed.resize(packed.len() + rows - n2 - p, 0.0);
            }
        }
        Self {
            h,
            phi,
            gamma0,
            gamma1,
            gamma2,
            packed,
            rows,
            outputs: p,
        }
    }

    /// x ← Φx + Γ₀u + Γ₁u̇, using `scratch` (length 2n) so nothing is allocated.
    pub fn step(
        &self,
        x: &mut DVector<f64>,
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        scratch: &mut DVector<f64>,
    ) {
        self.step_quadratic(x, u, du, &[0.0; N_INPUTS], scratch);
    }

    /// x ← Φx + Γ₀u + Γ₁u̇ + Γ₂ü (the input u + τu̇ + τ²ü/2 over the step), using `scratch`
    /// (length 2n) so nothing is allocated.
    ///
    /// Column by column: each new state entry is Σ_c P_ic·z_c over z = [x; u; u̇; ü] in column
    /// order, fused multiply–adds from 0, the columns of u̇ (ü) left out when u̇ (ü) is zero
    /// (the common held input costs nothing for them). On x86-64 with AVX and FMA (every such
    /// CPU since 2013) four rows share a register and up to 32 rows are summed at once, bit for
    /// bit the portable fused reference of the tests; on aarch64 that reference itself, with
    /// the FMA instruction every such CPU has (so x86-64 and aarch64 give the same bits);
    /// elsewhere (x86-64 without FMA) the same sums with separate multiplies and adds, which
    /// differ in the last bits.
    pub fn step_quadratic(
        &self,
        x: &mut DVector<f64>,
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        ddu: &[f64; N_INPUTS],
        scratch: &mut DVector<f64>,
    ) {
        let n2 = self.phi.nrows();
        assert!(
            x.len() == n2 && scratch.len() == n2,
            "state and scratch must have 2n entries"
        );
        let inputs = [u, du, ddu];
        let used = [true, nonzero(du), nonzero(ddu)];
        let out = scratch.as_mut_slice();
        let segs = segments(x.as_slice(), &inputs, &used);
        sum_columns(&self.packed, self.rows, &segs, out);
        std::mem::swap(x, scratch);
    }

    /// Number of output rows ([`Discrete::with_outputs`]).
    pub fn output_rows(&self) -> usize {
        self.outputs
    }

    /// The new state and the outputs at the end of the step in one pass, into `out` (2n + p
    /// entries: x_{k+1}, then y_{k+1}); `x` is not changed. Summed as in
    /// [`Discrete::step_quadratic`]. Returns whether every entry of `out` is finite (an
    /// overflowing step).
    pub fn map(
        &self,
        x: &[f64],
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        ddu: &[f64; N_INPUTS],
        out: &mut [f64],
    ) -> bool {
        let n2 = self.phi.nrows();
        assert!(
            x.len() == n2 && out.len() == n2 + self.outputs,
            "x must have 2n entries and out 2n + p"
        );
        let inputs = [u, du, ddu];
        let used = [true, nonzero(du), nonzero(ddu)];
        let segs = segments(x, &inputs, &used);
        sum_columns_checked(&self.packed, self.rows, &segs, out)
    }
}

/// Whether any entry is non-zero (±0 count as zero; one branch for the four).
#[inline(always)]
fn nonzero(v: &[f64; N_INPUTS]) -> bool {
    v.iter().fold(0u64, |a, x| a | (x.to_bits() << 1)) != 0
}

/// The parts of z = [x; u; u̇; ü] in use, in column order: (first column, values); the
/// unused derivative parts are empty.
#[inline(always)]
fn segments<'a>(
    x: &'a [f64],
    inputs: &[&'a [f64; N_INPUTS]; 3],
    used: &[bool; 3],
) -> [(usize, &'a [f64]); 4] {
    let nx = x.len();
    let part = |k: usize| -> (usize, &'a [f64]) {
        let v: &'a [f64] = if used[k] { inputs[k] } else { &[] };
        (nx + k * N_INPUTS, v)
    };
    [(0, x), part(0), part(1), part(2)]
}

/// A dense matrix stored column by column, each column zero-padded to a multiple of 4 rows,
/// multiplied by vectors with the kernel of [`Discrete::step`] (no allocation).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMajor {
    nrows: usize,
    rows: usize,
    ncols: usize,
    packed: Vec<f64>,
}

impl ColumnMajor {
    /// Copies `m`.
    pub fn new(m: &DMatrix<f64>) -> Self {
        let (nrows, ncols) = m.shape();
        let rows = nrows.div_ceil(4) * 4;
        let mut packed = Vec::with_capacity(rows * ncols);
        for c in m.column_iter() {
            packed.extend(c.iter());
            packed.resize(packed.len() + rows - nrows, 0.0);
        }
        Self {
            nrows,
            rows,
            ncols,
            packed,
        }
    }

    /// out = M·z (`z`: one entry per column, `out`: one per row), summed as in
    /// [`Discrete::step`].
    pub fn mul(&self, z: &[f64], out: &mut [f64]) {
        assert!(z.len() == self.ncols && out.len() == self.nrows);
        let segs = [(0, z), (0, &[][..]), (0, &[][..]), (0, &[][..])];
        sum_columns(&self.packed, self.rows, &segs, out);
    }

    /// out = M·[x; u] for z = [x; u] in two parts (no copy into one vector), summed as
    /// [`ColumnMajor::mul`] sums it.
    pub fn mul_parts(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        assert!(x.len() + u.len() == self.ncols && out.len() == self.nrows);
        let segs = [(0, x), (x.len(), u), (0, &[][..]), (0, &[][..])];
        sum_columns(&self.packed, self.rows, &segs, out);
    }
}

/// The kernel of [`Discrete::step`], [`Discrete::map`] and [`ColumnMajor::mul`]:
/// `out[i] = Σ_c packed[c][i]·z_c` over the columns of the segments in order, from 0, with one
/// rounding per term (fused multiply–add) wherever the CPU has it — on x86-64 with AVX and FMA
/// ([`cols_fma`], detected at run time), on aarch64 always (FMA is part of its base
/// instruction set) — so both give the same bits as the portable fused reference; elsewhere
/// (x86-64 without FMA) separate multiplies and adds, which differ in the last bits.
#[inline(always)]
fn sum_columns(packed: &[f64], rows: usize, segs: &[(usize, &[f64]); 4], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX and FMA (checked just above).
            unsafe { cols_fma::<false>(packed, rows, segs, out) };
            return;
        }
    }
    cols::<{ cfg!(target_arch = "aarch64") }>(packed, rows, segs, out);
}

/// [`sum_columns`], and whether every entry of `out` is finite. The AVX kernel tests the
/// accumulators while they are still in registers (one fused multiply–add per vector, issue
/// 16: a second pass over `out` cost as much as 12 of the kernel's columns); elsewhere
/// [`all_finite`] over `out`. The two agree: a padding lane can only be non-finite when an
/// entry of z is, and then every row is (0·∞ is NaN).
#[inline(always)]
fn sum_columns_checked(
    packed: &[f64],
    rows: usize,
    segs: &[(usize, &[f64]); 4],
    out: &mut [f64],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX and FMA (checked just above).
            return unsafe { cols_fma::<true>(packed, rows, segs, out) };
        }
    }
    cols::<{ cfg!(target_arch = "aarch64") }>(packed, rows, segs, out);
    all_finite(out)
}

/// Whether every entry of `v` is finite: x·0 is ±0 for a finite x and NaN otherwise; four
/// lanes (vectorised), one test at the end.
#[inline(always)]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    for (k, x) in rest.iter().enumerate() {
        acc[k] += x * 0.0;
    }
    (acc[0] + acc[1] + acc[2] + acc[3]).is_finite()
}

/// The portable kernel: `out[i] = Σ_c packed[c][i]·z_c` over the columns of the segments
/// (first column, entries of z) in order, fused (one rounding per term, from 0) or not. The
/// fused form is the reference of the FMA kernel's test and the kernel on aarch64: there
/// `f64::mul_add` is the `fmadd` instruction (vectorised to `fmla` over the rows), elsewhere
/// `libm::fma`, which rounds correctly everywhere, where `f64::mul_add` without the FMA
/// instruction calls the C runtime's `fma` (mingw's is wrong in the last bit).
#[inline(always)]
fn cols<const FUSED: bool>(
    packed: &[f64],
    rows: usize,
    segs: &[(usize, &[f64]); 4],
    out: &mut [f64],
) {
    out.fill(0.0);
    for &(first, values) in segs {
        for (c, &zc) in (first..).zip(values) {
            let col = &packed[c * rows..c * rows + out.len()];
            for (o, &p) in out.iter_mut().zip(col) {
                *o = if FUSED {
                    if cfg!(target_arch = "aarch64") {
                        p.mul_add(zc, *o)
                    } else {
                        libm::fma(p, zc, *o)
                    }
                } else {
                    *o + p * zc
                };
            }
        }
    }
}

/// [`cols`]`::<true>` with AVX and FMA: the rows in passes of up to [`PASS_VECTORS`]·4,
/// each pass's accumulators in registers for all the columns (no horizontal sums, and as
/// many independent chains of fused multiply–adds as registers). With `CHECK`, returns
/// whether every row (padding included) is finite, else `true`.
///
/// # Safety
/// The CPU must support AVX and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
unsafe fn cols_fma<const CHECK: bool>(
    packed: &[f64],
    rows: usize,
    segs: &[(usize, &[f64]); 4],
    out: &mut [f64],
) -> bool {
    assert!(rows % 4 == 0 && rows >= out.len());
    for &(first, values) in segs {
        assert!((first + values.len()) * rows <= packed.len());
    }
    let mut r0 = 0;
    let mut finite = true;
    // The fewest passes, of near-equal sizes (13 vectors as 7 + 6, not 12 + 1).
    let mut passes = out.len().div_ceil(4).div_ceil(PASS_VECTORS);
    while r0 < out.len() {
        let v = (out.len() - r0).div_ceil(4).div_ceil(passes);
        passes = passes.saturating_sub(1).max(1);
        // SAFETY (all arms): AVX and FMA are available (the caller's contract); the rows
        // r0..r0 + 4v lie inside every padded column (r0 + 4v ≤ rows), and every column of
        // the segments inside `packed`, asserted above.
        finite &= unsafe {
            match v {
                1 => pass_fma::<1, CHECK>(packed, rows, r0, segs, out),
                2 => pass_fma::<2, CHECK>(packed, rows, r0, segs, out),
                3 => pass_fma::<3, CHECK>(packed, rows, r0, segs, out),
                4 => pass_fma::<4, CHECK>(packed, rows, r0, segs, out),
                5 => pass_fma::<5, CHECK>(packed, rows, r0, segs, out),
                6 => pass_fma::<6, CHECK>(packed, rows, r0, segs, out),
                7 => pass_fma::<7, CHECK>(packed, rows, r0, segs, out),
                8 => pass_fma::<8, CHECK>(packed, rows, r0, segs, out),
                9 => pass_fma::<9, CHECK>(packed, rows, r0, segs, out),
                10 => pass_fma::<10, CHECK>(packed, rows, r0, segs, out),
                11 => pass_fma::<11, CHECK>(packed, rows, r0, segs, out),
                _ => pass_fma::<PASS_VECTORS, CHECK>(packed, rows, r0, segs, out),
            }
        };
        r0 += 4 * v;
    }
    finite
}

/// Rows r0..r0 + 4V of [`cols_fma`] (the last vector may run into the padding). With
/// `CHECK`, returns whether they are all finite (a·0 is ±0 for finite a, NaN otherwise), else
/// `true`.
///
/// # Safety
/// AVX and FMA; r0 + 4V ≤ `rows`, and `packed` holds every column of the segments.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
#[inline]
unsafe fn pass_fma<const V: usize, const CHECK: bool>(
    packed: &[f64],
    rows: usize,
    r0: usize,
    segs: &[(usize, &[f64]); 4],
    out: &mut [f64],
) -> bool {
    use std::arch::x86_64::*;
    // SAFETY: every load reads entries r0 + 4k … r0 + 4k + 3 < rows of a column of a
    // segment, inside `packed` by the caller's contract; a whole-vector store writes
    // out[start..start + 4], a slice just bounds-checked; unaligned loads and stores throughout.
    unsafe {
        let mut acc = [_mm256_setzero_pd(); V];
        for &(first, values) in segs {
            let mut col = packed.as_ptr().wrapping_add(first * rows + r0);
            for &zc in values {
                let b = _mm256_set1_pd(zc);
                for (k, a) in acc.iter_mut().enumerate() {
                    *a = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4 * k)), b, *a);
                }
                col = col.wrapping_add(rows);
            }
        }
        let mut lanes = [0.0f64; 4];
        for (k, a) in acc.iter().enumerate() {
            let start = r0 + 4 * k;
            if start + 4 <= out.len() {
                // Whole vectors straight into `out` (a copy through `lanes` costs a memcpy
                // call each).
                _mm256_storeu_pd(out[start..start + 4].as_mut_ptr(), *a);
            } else if start < out.len() {
                _mm256_storeu_pd(lanes.as_mut_ptr(), *a);
                let n = out.len() - start;
                for (o, &l) in out[start..].iter_mut().zip(&lanes[..n]) {
                    *o = l;
                }
            }
        }
        if !CHECK {
            return true;
        }
        let zero = _mm256_setzero_pd();
        let mut probe = zero;
        for a in &acc {
            probe = _mm256_fmadd_pd(*a, zero, probe);
        }
        // Lanes equal to themselves are not NaN: all four, or an entry was not finite.
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_ORD_Q>(probe, probe)) == 0b1111
    }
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
            let ddu = [-20.0, 5.0, 0.0, 10.0];
            let reference = &d.phi * &x0
                + &d.gamma0 * DVector::from_row_slice(&u)
                + &d.gamma1 * DVector::from_row_slice(&du);
            let mut x = x0.clone();
            let mut scratch = DVector::zeros(n2);
            d.step(&mut x, &u, &du, &mut scratch);
            let err = (&x - &reference).amax();
            assert!(err <= 1e-14 * reference.amax(), "{track:?}: {err:e}");
            let reference = reference + &d.gamma2 * DVector::from_row_slice(&ddu);
            let mut x = x0.clone();
            d.step_quadratic(&mut x, &u, &du, &ddu, &mut scratch);
            let err = (&x - &reference).amax();
            assert!(err <= 1e-14 * reference.amax(), "{track:?}: {err:e}");
        }
    }

    /// `Σ_c P_ic·z_c` written out with `libm::fma`, which rounds correctly on every platform.
    fn fused_reference(packed: &[f64], rows: usize, segs: &[(usize, &[f64]); 4]) -> Vec<f64> {
        let nx = segs[0].1.len();
        let mut out = vec![0.0; nx];
        for &(first, values) in segs {
            for (c, &zc) in (first..).zip(values) {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = libm::fma(packed[c * rows + i], zc, *o);
                }
            }
        }
        out
    }

    /// The kernel this CPU runs ([`sum_columns`]: AVX+FMA on x86-64 where detected, `fmadd`
    /// on aarch64) and [`cols`]`::<true>` against the fused reference bit for bit; the kernel
    /// without FMA (x86-64 CPUs lacking it) and [`cols`]`::<false>` to rounding.
    #[test]
    fn the_kernel_equals_the_portable_fused_reference_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        let fused = std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let fused = cfg!(target_arch = "aarch64");
        let v = |i: usize| ((i as f64) * 0.613).sin() * 10f64.powi((i % 7) as i32 - 3);
        // State sizes around the vector width and the pass length (32 rows), up to more
        // than two passes; every combination of the derivative columns.
        for nx in [1usize, 3, 4, 5, 14, 30, 31, 32, 33, 36, 44, 70] {
            let rows = nx.div_ceil(4) * 4;
            let ncols = nx + 3 * N_INPUTS;
            let packed: Vec<f64> = (0..rows * ncols)
                .map(|i| if i % rows < nx { v(i) } else { 0.0 })
                .collect();
            let x: Vec<f64> = (0..nx).map(|i| v(i + 1000)).collect();
            let u = [v(1), v(2), v(3), v(4)];
            let du = [v(5), 0.0, v(7), -v(8)];
            let ddu = [-v(9), v(10), 0.0, v(12)];
            for used in [
                [true, false, false],
                [true, true, false],
                [true, false, true],
                [true, true, true],
            ] {
                let inputs = [&u, &du, &ddu];
                let mut a = vec![0.0; nx];
                let mut b = vec![0.0; nx];
                let mut c = vec![0.0; nx];
                let segs = segments(&x, &inputs, &used);
                let reference = fused_reference(&packed, rows, &segs);
                cols::<true>(&packed, rows, &segs, &mut a);
                sum_columns(&packed, rows, &segs, &mut b);
                cols::<false>(&packed, rows, &segs, &mut c);
                // Σ|P_ic·z_c|, the scale of the rounding errors.
                let abs = |w: &[f64]| w.iter().map(|t| t.abs()).collect::<Vec<_>>();
                let (pa, xa) = (abs(&packed), abs(&x));
                let (ua, dua, ddua) = (u.map(f64::abs), du.map(f64::abs), ddu.map(f64::abs));
                let mut scale = vec![0.0; nx];
                let segs = segments(&xa, &[&ua, &dua, &ddua], &used);
                cols::<false>(&pa, rows, &segs, &mut scale);
                for (i, m) in scale.iter().enumerate() {
                    let r = reference[i];
                    assert_eq!(a[i].to_bits(), r.to_bits(), "nx = {nx}, {used:?}");
                    if fused {
                        assert_eq!(b[i].to_bits(), r.to_bits(), "nx = {nx}, {used:?}");
                    }
                    // The unfused sums (and the kernel without FMA) agree to rounding.
                    for q in [b[i], c[i]] {
                        assert!((q - r).abs() <= 1e-15 * ncols as f64 * m, "{q} vs {r}");
                    }
                }
            }
        }
    }

    /// [`ColumnMajor::mul_parts`] gives [`ColumnMajor::mul`]'s bits for z = [x; u].
    #[test]
    fn the_product_in_two_parts_equals_the_product_of_the_joined_vector() {
        let v = |i: usize| ((i as f64) * 0.411).cos() * 10f64.powi((i % 5) as i32 - 2);
        for nx in [1usize, 4, 14, 30, 44] {
            let m = DMatrix::from_fn(nx, nx + N_INPUTS, |r, c| v(r * 97 + c));
            let cm = ColumnMajor::new(&m);
            let z: Vec<f64> = (0..nx + N_INPUTS).map(|i| v(i + 5000)).collect();
            let (mut joined, mut parts) = (vec![0.0; nx], vec![0.0; nx]);
            cm.mul(&z, &mut joined);
            cm.mul_parts(&z[..nx], &z[nx..], &mut parts);
            assert_eq!(joined, parts, "nx = {nx}");
            let reference = &m * DVector::from_column_slice(&z);
            for (a, b) in joined.iter().zip(reference.iter()) {
                assert!((a - b).abs() <= 1e-13 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
    }

    /// The checked kernel of [`Discrete::map`] gives the same bits as the plain one, and its
    /// verdict is [`all_finite`] over the result: for finite sums, for an ∞ or NaN in x, u or
    /// u̇ (in a column whose rows are all 0, too), and for sums that overflow.
    #[test]
    fn the_checked_kernel_says_whether_the_result_is_finite() {
        let v = |i: usize| ((i as f64) * 0.613).sin() * 10f64.powi((i % 7) as i32 - 3);
        for nx in [1usize, 3, 4, 5, 14, 30, 33, 44, 70] {
            let rows = nx.div_ceil(4) * 4;
            let ncols = nx + 3 * N_INPUTS;
            // Column nx + 1 (u₂'s) is all zero.
            let packed: Vec<f64> = (0..rows * ncols)
                .map(|i| {
                    let zero_col = i / rows == nx + 1;
                    if i % rows < nx && !zero_col {
                        v(i)
                    } else {
                        0.0
                    }
                })
                .collect();
            let x0: Vec<f64> = (0..nx).map(|i| v(i + 1000)).collect();
            let u0 = [v(1), v(2), v(3), v(4)];
            let du = [v(5), 0.0, v(7), -v(8)];
            let cases: [(&str, usize, f64); 6] = [
                ("finite", usize::MAX, 0.0),
                ("x = ∞", nx / 2, f64::INFINITY),
                ("x = NaN", nx - 1, f64::NAN),
                ("u₂ = ∞ on a zero column", nx + 1, f64::INFINITY),
                ("u₁ = NaN", nx, f64::NAN),
                ("overflow", nx + 3, f64::MAX),
            ];
            for (what, at, value) in cases {
                let mut x = x0.clone();
                let mut u = u0;
                if at < nx {
                    x[at] = value;
                } else if at != usize::MAX {
                    u[at - nx] = value;
                }
                let inputs = [&u, &du, &[0.0; N_INPUTS]];
                let segs = segments(&x, &inputs, &[true, true, false]);
                let (mut plain, mut checked) = (vec![0.0; nx], vec![0.0; nx]);
                sum_columns(&packed, rows, &segs, &mut plain);
                let verdict = sum_columns_checked(&packed, rows, &segs, &mut checked);
                assert_eq!(verdict, all_finite(&plain), "nx = {nx}, {what}");
                if what != "overflow" {
                    assert_eq!(verdict, what == "finite", "nx = {nx}, {what}");
                }
                for (p, c) in plain.iter().zip(&checked) {
                    assert!(p.to_bits() == c.to_bits() || (p.is_nan() && c.is_nan()));
                }
            }
        }
    }
}
