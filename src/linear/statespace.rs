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
use crate::model::{Element, N_INPUTS};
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

impl Signal {
    /// The compression −(k·Δ + c·Δ̇) of the element `e` of a model with `n` coordinates (its
    /// force positive when it pushes its ends apart, as a wheel load or a suspension force is
    /// read).
    pub fn compression_of(e: &Element, n: usize) -> Signal {
        let mut a = vec![0.0; n];
        for &(i, v) in &e.on_coords {
            a[i] += v;
        }
        let mut b = vec![0.0; N_INPUTS];
        for &(i, v) in &e.on_inputs {
            b[i] += v;
        }
        Signal::ElementForce {
            stiffness: -e.stiffness,
            damping: -e.damping,
            on_coords: a,
            on_inputs: b,
        }
    }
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
    /// [Φ | Γ₀ | Γ₁ | Γ₂] (with the output rows below, [`Discrete::with_outputs`]) packed for
    /// the kernel, copied from the matrices by [`Discrete::new`]: what [`Discrete::step`]
    /// reads. (The public matrices are for inspection: changing them afterwards does not
    /// change `step`.)
    packed: Packed,
    /// The kernel's passes over the 2n state rows ([`Discrete::step`]).
    state_plan: Plan,
    /// Its passes over the state and output rows ([`Discrete::map`]).
    map_plan: Plan,
    /// Output rows after the state rows ([`Discrete::with_outputs`]; 0 for [`Discrete::new`]).
    outputs: usize,
}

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
        let mut columns = Vec::with_capacity(n2 + 3 * m);
        for (state, outs) in [
            (&phi, &y_x),
            (&gamma0, &y_u),
            (&gamma1, &y_du),
            (&gamma2, &y_ddu),
        ] {
            for (cs, co) in state.column_iter().zip(outs.column_iter()) {
                columns.push(cs.iter().chain(co.iter()).copied().collect::<Vec<_>>());
            }
        }
        let packed = Packed::new(n2 + p, &columns);
        Self {
            h,
            phi,
            gamma0,
            gamma1,
            gamma2,
            packed,
            state_plan: Plan::new(n2),
            map_plan: Plan::new(n2 + p),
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
    /// order, fused multiply–adds from 0, the columns of ü left out when ü is zero and those of
    /// u̇ too when u̇ is also zero (the common held input costs nothing for them; a zero u̇ with
    /// a non-zero ü adds zeros). On x86-64 with AVX and FMA (every such CPU since 2013) four
    /// rows share a register and up to 48 rows are summed at once, bit for bit the portable
    /// fused reference of the tests; on aarch64 that reference itself, with the FMA
    /// instruction every such CPU has (so x86-64 and aarch64 give the same bits); elsewhere
    /// (x86-64 without FMA) the same sums with separate multiplies and adds, which differ in
    /// the last bits.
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
        let (jet, k) = input_jet(u, du, ddu);
        let out = scratch.as_mut_slice();
        self.packed.mul::<false>(
            &self.state_plan,
            &[x.as_slice(), &jet.as_flattened()[..k]],
            out,
        );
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
    #[inline]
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
        let (jet, k) = input_jet(u, du, ddu);
        self.packed
            .mul::<true>(&self.map_plan, &[x, &jet.as_flattened()[..k]], out)
    }
}

/// Whether any entry is non-zero (±0 count as zero; one branch for the four).
#[inline(always)]
fn nonzero(v: &[f64; N_INPUTS]) -> bool {
    v.iter().fold(0u64, |a, x| a | (x.to_bits() << 1)) != 0
}

/// The input part of z = [x; u; u̇; ü] in one array, and how much of it is used: u alone
/// while u̇ and ü are zero, [u; u̇] while ü is, else all three (a zero u̇ then adds zeros).
#[inline(always)]
fn input_jet(
    u: &[f64; N_INPUTS],
    du: &[f64; N_INPUTS],
    ddu: &[f64; N_INPUTS],
) -> ([[f64; N_INPUTS]; 3], usize) {
    let parts = if nonzero(ddu) {
        3
    } else if nonzero(du) {
        2
    } else {
        1
    };
    ([*u, *du, *ddu], parts * N_INPUTS)
}

/// A vector z in two consecutive parts, z = [z₀; z₁] (the state and the input jet), so that
/// the state is not copied into one vector with the inputs for each product. (Two parts, not
/// one per input: each part's loop has its own set-up, about 25 instructions.)
type ZParts<'a> = [&'a [f64]; 2];

/// A dense matrix stored column by column, each column zero-padded to a multiple of 4 rows,
/// multiplied by vectors with the kernel of [`Discrete::step`] (no allocation).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMajor {
    packed: Packed,
    plan: Plan,
}

impl ColumnMajor {
    /// Copies `m`.
    pub fn new(m: &DMatrix<f64>) -> Self {
        let columns: Vec<Vec<f64>> = m
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect();
        Self {
            packed: Packed::new(m.nrows(), &columns),
            plan: Plan::new(m.nrows()),
        }
    }

    /// out = M·z (`z`: one entry per column, `out`: one per row), summed as in
    /// [`Discrete::step`].
    pub fn mul(&self, z: &[f64], out: &mut [f64]) {
        assert!(z.len() == self.packed.ncols);
        self.packed.mul::<false>(&self.plan, &[z, &[]], out);
    }

    /// out = M·[x; u] for z = [x; u] in two parts (no copy into one vector), summed as
    /// [`ColumnMajor::mul`] sums it.
    pub fn mul_parts(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        assert!(x.len() + u.len() == self.packed.ncols);
        self.packed.mul::<false>(&self.plan, &[x, u], out);
    }
}

/// The columns of a matrix as the kernel reads them: column by column, each zero-padded to
/// `rows` (the row count rounded up to a multiple of 4), and which kernel this CPU runs,
/// tested once here rather than at every product.
#[derive(Debug, Clone, PartialEq)]
struct Packed {
    data: Vec<f64>,
    /// Rows of a padded column (a multiple of 4).
    rows: usize,
    ncols: usize,
    /// x86-64 with AVX and FMA: [`cols_fma`] (detected when packed).
    fma: bool,
}

/// How the AVX kernel covers `len` rows: the fewest passes of at most [`PASS_VECTORS`]
/// vectors of 4 rows, of near-equal sizes (13 vectors as 7 + 6, not 12 + 1), fixed once with
/// the matrix (issue 16: worked out at each product, it cost two integer divisions, one of
/// them a `div` instruction of 20–40 cycles).
#[derive(Debug, Clone, PartialEq)]
struct Plan {
    /// Vectors in each pass, in row order.
    passes: Vec<u8>,
    /// Rows covered (the product's output length).
    len: usize,
}

/// Most vectors of 4 rows in one pass of the AVX kernel: 12 registers (of the 16), so the
/// accumulators and the broadcast input stay in registers (the loads are the FMAs' memory
/// operands). One pass covers the elastic track's 30 states and 7 dense outputs, which a
/// limit of 8 made two (issue 16: 1.88× → 1.54× the bare kernel).
const PASS_VECTORS: usize = 12;

impl Plan {
    fn new(len: usize) -> Self {
        let vectors = len.div_ceil(4);
        let mut count = vectors.div_ceil(PASS_VECTORS);
        let mut passes = Vec::with_capacity(count);
        let mut left = vectors;
        while left > 0 {
            let v = left.div_ceil(count);
            passes.push(v as u8);
            left -= v;
            count -= 1;
        }
        Self { passes, len }
    }
}

impl Packed {
    /// `columns[c]` holds the `nrows` entries of column c.
    fn new(nrows: usize, columns: &[Vec<f64>]) -> Self {
        let rows = nrows.div_ceil(4) * 4;
        let mut data = Vec::with_capacity(rows * columns.len());
        for c in columns {
            assert_eq!(c.len(), nrows, "every column has the matrix's rows");
            data.extend_from_slice(c);
            data.resize(data.len() + rows - nrows, 0.0);
        }
        #[cfg(target_arch = "x86_64")]
        let fma = std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let fma = false;
        Self {
            data,
            rows,
            ncols: columns.len(),
            fma,
        }
    }

    /// The kernel of [`Discrete::step`], [`Discrete::map`] and [`ColumnMajor::mul`]:
    /// `out[i] = Σ_c P_ic·z_c` over z = [z₀; z₁] (the first |z| columns), in
    /// column order, from 0, with one rounding per term (fused multiply–add) wherever the CPU
    /// has it — on x86-64 with AVX and FMA ([`cols_fma`]), on aarch64 always (FMA is part of
    /// its base instruction set) — so both give the same bits as the portable fused
    /// reference; elsewhere (x86-64 without FMA) separate multiplies and adds, which differ
    /// in the last bits. `plan` covers `out`'s rows. With `CHECK`, returns whether every entry
    /// of `out` is finite (the AVX kernel tests its accumulators while they are still in
    /// registers; elsewhere [`all_finite`] over `out`), else `true`.
    #[inline(always)]
    fn mul<const CHECK: bool>(&self, plan: &Plan, z: &ZParts, out: &mut [f64]) -> bool {
        let columns = z[0].len() + z[1].len();
        assert!(
            columns <= self.ncols && out.len() == plan.len && plan.len <= self.rows,
            "z must fit the columns and out the plan"
        );
        #[cfg(target_arch = "x86_64")]
        if self.fma {
            // SAFETY: `fma` is set only where AVX and FMA were detected (Packed::new); the
            // columns of z and the plan's rows lie inside `data` (asserted above: every
            // column has `rows` entries, and a plan of `len` ≤ `rows` rows stays below the
            // next multiple of 4, which `rows` is).
            return unsafe { cols_fma::<CHECK>(self, plan, z, out) };
        }
        cols::<{ cfg!(target_arch = "aarch64") }>(&self.data, self.rows, z, out);
        !CHECK || all_finite(out)
    }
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

/// The portable kernel: `out[i] = Σ_c data[c][i]·z_c` over z in column order,
/// fused (one rounding per term, from 0) or not. The fused form is the reference of the FMA
/// kernel's test and the kernel on aarch64: there `f64::mul_add` is the `fmadd` instruction
/// (vectorised to `fmla` over the rows), elsewhere `libm::fma`, which rounds correctly
/// everywhere, where `f64::mul_add` without the FMA instruction calls the C runtime's `fma`
/// (mingw's is wrong in the last bit).
#[inline(always)]
fn cols<const FUSED: bool>(data: &[f64], rows: usize, z: &ZParts, out: &mut [f64]) {
    out.fill(0.0);
    for (c, &zc) in z.iter().copied().flatten().enumerate() {
        let col = &data[c * rows..c * rows + out.len()];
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

/// [`cols`]`::<true>` with AVX and FMA: the rows in the passes of `plan`, each pass's
/// accumulators in registers for all the columns (no horizontal sums, and as many
/// independent chains of fused multiply–adds as registers). With `CHECK`, returns whether
/// every row (padding included) is finite, else `true`; the two agree: a padding lane can
/// only be non-finite when an entry of z is, and then every row is (0·∞ is NaN).
///
/// # Safety
/// The CPU must support AVX and FMA; |z| ≤ the columns of `p`, and the
/// plan's rows (`out.len()`) ≤ `p.rows`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
unsafe fn cols_fma<const CHECK: bool>(
    p: &Packed,
    plan: &Plan,
    z: &ZParts,
    out: &mut [f64],
) -> bool {
    let mut r0 = 0;
    let mut finite = true;
    for &v in &plan.passes {
        let cols = p.data.as_ptr().wrapping_add(r0);
        let out = &mut out[r0..];
        // SAFETY (all arms): AVX and FMA (the caller's contract); the rows r0..r0 + 4v lie
        // inside every padded column (r0 + 4v ≤ the plan's rows rounded up to 4 ≤ p.rows),
        // and the columns of z inside `data` (the caller's contract).
        finite &= unsafe {
            match v {
                1 => pass_fma::<1, CHECK>(cols, p.rows, z, out),
                2 => pass_fma::<2, CHECK>(cols, p.rows, z, out),
                3 => pass_fma::<3, CHECK>(cols, p.rows, z, out),
                4 => pass_fma::<4, CHECK>(cols, p.rows, z, out),
                5 => pass_fma::<5, CHECK>(cols, p.rows, z, out),
                6 => pass_fma::<6, CHECK>(cols, p.rows, z, out),
                7 => pass_fma::<7, CHECK>(cols, p.rows, z, out),
                8 => pass_fma::<8, CHECK>(cols, p.rows, z, out),
                9 => pass_fma::<9, CHECK>(cols, p.rows, z, out),
                10 => pass_fma::<10, CHECK>(cols, p.rows, z, out),
                11 => pass_fma::<11, CHECK>(cols, p.rows, z, out),
                _ => pass_fma::<PASS_VECTORS, CHECK>(cols, p.rows, z, out),
            }
        };
        r0 += 4 * usize::from(v);
    }
    finite
}

/// Lane masks of `_mm256_maskstore_pd` for the first 1, 2 or 3 lanes (index 1…3).
#[cfg(target_arch = "x86_64")]
const TAIL_MASKS: [[i64; 4]; 4] = [[0; 4], [-1, 0, 0, 0], [-1, -1, 0, 0], [-1, -1, -1, 0]];

/// The first 4V rows of [`cols_fma`] from `cols` (the pass's first row of column 0) into
/// `out` (its first `min(4V, out.len())` entries; the last vector may be partial). With
/// `CHECK`, returns whether the 4V rows are all finite (a·0 is ±0 for finite a, NaN
/// otherwise), else `true`.
///
/// # Safety
/// AVX and FMA; `cols` + c·`rows` + 4V stays inside the packed data for every column c of
/// z.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
// Not inlined: inlined into `cols_fma`, the loop set-up of all twelve variants was hoisted to
// the start of every call (about 100 instructions for the 7-DOF step).
#[inline(never)]
unsafe fn pass_fma<const V: usize, const CHECK: bool>(
    cols: *const f64,
    rows: usize,
    z: &ZParts,
    out: &mut [f64],
) -> bool {
    use std::arch::x86_64::*;
    // SAFETY: every load reads entries 4k … 4k + 3 < 4V of a column of z, inside the data by
    // the caller's contract; a whole-vector store writes out[start..start + 4], a masked
    // store only out[start..out.len()], both bounds-checked; unaligned loads and stores.
    unsafe {
        let mut acc = [_mm256_setzero_pd(); V];
        let mut col = cols;
        // A plain loop per part, not `flatten`: that tests which part it is in at every
        // column (4 more instructions a column).
        for part in z {
            for &zc in *part {
                let b = _mm256_set1_pd(zc);
                for (k, a) in acc.iter_mut().enumerate() {
                    *a = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4 * k)), b, *a);
                }
                col = col.wrapping_add(rows);
            }
        }
        for (k, a) in acc.iter().enumerate() {
            let start = 4 * k;
            if start + 4 <= out.len() {
                _mm256_storeu_pd(out[start..start + 4].as_mut_ptr(), *a);
            } else if start < out.len() {
                let tail = &mut out[start..];
                let mask = _mm256_loadu_si256(TAIL_MASKS[tail.len()].as_ptr().cast());
                _mm256_maskstore_pd(tail.as_mut_ptr(), mask, *a);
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

    /// `Σ_c P_ic·z_c` over z = [x; w] written out with `libm::fma`, which rounds correctly
    /// on every platform.
    fn fused_reference(data: &[f64], rows: usize, x: &[f64], w: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        for (c, &zc) in x.iter().chain(w).enumerate() {
            for (i, o) in out.iter_mut().enumerate() {
                *o = libm::fma(data[c * rows + i], zc, *o);
            }
        }
        out
    }

    /// A packed nx × (nx + 12) test matrix (entries over many magnitudes, one all-zero
    /// column if `zero_col` is given) and its columns.
    fn test_matrix(nx: usize, zero_col: Option<usize>) -> Packed {
        let v = |i: usize| ((i as f64) * 0.613).sin() * 10f64.powi((i % 7) as i32 - 3);
        let rows = nx.div_ceil(4) * 4;
        let columns: Vec<Vec<f64>> = (0..nx + 3 * N_INPUTS)
            .map(|c| {
                (0..nx)
                    .map(|r| {
                        if Some(c) == zero_col {
                            0.0
                        } else {
                            v(c * rows + r)
                        }
                    })
                    .collect()
            })
            .collect();
        Packed::new(nx, &columns)
    }

    /// The kernel this CPU runs ([`Packed::mul`]: AVX+FMA on x86-64 where detected, `fmadd`
    /// on aarch64) and [`cols`]`::<true>` against the fused reference bit for bit; the kernel
    /// without FMA (x86-64 CPUs lacking it) and [`cols`]`::<false>` to rounding. The inputs
    /// are those [`input_jet`] passes: u, [u; u̇], [u; u̇; ü].
    #[test]
    fn the_kernel_equals_the_portable_fused_reference_bit_for_bit() {
        let v = |i: usize| ((i as f64) * 0.613).sin() * 10f64.powi((i % 7) as i32 - 3);
        // State sizes around the vector width and the pass length (48 rows), up to more
        // than two passes; every jet length.
        for nx in [
            1usize, 3, 4, 5, 14, 30, 31, 32, 33, 36, 44, 47, 48, 49, 70, 101,
        ] {
            let packed = test_matrix(nx, None);
            let plan = Plan::new(nx);
            assert_eq!(
                plan.passes
                    .iter()
                    .map(|&p| 4 * usize::from(p))
                    .sum::<usize>(),
                nx.div_ceil(4) * 4
            );
            let (data, rows) = (&packed.data, packed.rows);
            let x: Vec<f64> = (0..nx).map(|i| v(i + 1000)).collect();
            let jet: Vec<f64> = (0..3 * N_INPUTS).map(|i| v(i + 1)).collect();
            for k in [N_INPUTS, 2 * N_INPUTS, 3 * N_INPUTS] {
                let w = &jet[..k];
                let z = [&x[..], w];
                let mut a = vec![0.0; nx];
                let mut b = vec![0.0; nx];
                let mut c = vec![0.0; nx];
                let reference = fused_reference(data, rows, &x, w);
                cols::<true>(data, rows, &z, &mut a);
                assert!(packed.mul::<false>(&plan, &z, &mut b));
                cols::<false>(data, rows, &z, &mut c);
                // Σ|P_ic·z_c|, the scale of the rounding errors.
                let abs = |w: &[f64]| w.iter().map(|t| t.abs()).collect::<Vec<_>>();
                let mut scale = vec![0.0; nx];
                let (xa, wa) = (abs(&x), abs(w));
                cols::<false>(&abs(data), rows, &[&xa[..], &wa[..]], &mut scale);
                for (i, m) in scale.iter().enumerate() {
                    let r = reference[i];
                    assert_eq!(a[i].to_bits(), r.to_bits(), "nx = {nx}, k = {k}");
                    if packed.fma || cfg!(target_arch = "aarch64") {
                        assert_eq!(b[i].to_bits(), r.to_bits(), "nx = {nx}, k = {k}");
                    }
                    // The unfused sums (and the kernel without FMA) agree to rounding.
                    let ncols = (nx + k) as f64;
                    for q in [b[i], c[i]] {
                        assert!((q - r).abs() <= 1e-15 * ncols * m, "{q} vs {r}");
                    }
                }
            }
        }
    }

    /// A plan over fewer rows than the matrix has (the state rows of a map with outputs)
    /// writes exactly those rows: their bits are the full product's, nothing past them.
    #[test]
    fn a_plan_over_the_first_rows_writes_only_those() {
        let v = |i: usize| ((i as f64) * 0.29).cos();
        for (len, nrows) in [(14usize, 25usize), (30, 37), (44, 55), (5, 8), (3, 3)] {
            let columns: Vec<Vec<f64>> = (0..len + N_INPUTS)
                .map(|c| (0..nrows).map(|r| v(c * 131 + r)).collect())
                .collect();
            let packed = Packed::new(nrows, &columns);
            let x: Vec<f64> = (0..len).map(|i| v(i + 777)).collect();
            let u: Vec<f64> = (0..N_INPUTS).map(|i| v(i + 999)).collect();
            let mut full = vec![0.0; nrows];
            let z = [&x[..], &u[..]];
            packed.mul::<false>(&Plan::new(nrows), &z, &mut full);
            let mut buf = vec![f64::MAX; nrows];
            packed.mul::<false>(&Plan::new(len), &z, &mut buf[..len]);
            assert_eq!(buf[..len], full[..len], "{len} of {nrows}");
            assert!(
                buf[len..].iter().all(|&b| b == f64::MAX),
                "{len} of {nrows}"
            );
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
            // Column nx + 1 (u₂'s) is all zero.
            let packed = test_matrix(nx, Some(nx + 1));
            let plan = Plan::new(nx);
            let x0: Vec<f64> = (0..nx).map(|i| v(i + 1000)).collect();
            let w0 = [v(1), v(2), v(3), v(4), v(5), 0.0, v(7), -v(8)];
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
                let mut w = w0;
                if at < nx {
                    x[at] = value;
                } else if at != usize::MAX {
                    w[at - nx] = value;
                }
                let (mut plain, mut checked) = (vec![0.0; nx], vec![0.0; nx]);
                let z = [&x[..], &w[..]];
                packed.mul::<false>(&plan, &z, &mut plain);
                let verdict = packed.mul::<true>(&plan, &z, &mut checked);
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
