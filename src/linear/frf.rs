//! Frequency response to harmonic track irregularities (001 §3, 003 §4).
//!
//! A harmonic irregularity η(ξ) = η̂·e^{iΩξ} along the track, passed at speed V, reaches
//! wheelset j (at s_j ahead of the carbody centre) as η_j(t) = η̂·e^{iω(t + s_j/V)}, ω = VΩ:
//! the phase is referred to the irregularity under the carbody centre (003 eq 18). The complex
//! amplitudes of the coordinates solve
//!
//! (K − ω²M + iωC)·Q = (K_u + iωC_u)·u(ω),  u_j = e^{iωs_j/V},
//!
//! and the carbody acceleration at x is −ω²·(Q_zc + (x − l_c/2)Q_θc + Σ X_n(x)Q_Tn)
//! (001 eq 35–36).
//!
//! # Cost
//! Every evaluation factorises the dynamic stiffness once (a dense complex LU with partial
//! pivoting, kept in split real/imaginary rows so the elimination vectorises) in a workspace
//! that [`Frf::carbody`] reuses across frequencies: nothing is allocated per frequency.
//! [`Frf::carbody_sweep`] evaluates many excitations (e.g. speeds) at once: per frequency it
//! solves for the four unit inputs (the transfer matrix H(ω), n×4) and then combines the
//! carbody rows of H with each excitation's amplitudes, so a speed costs 12 complex products per
//! frequency instead of a factorisation; frequency blocks and excitations are spread over
//! threads (rayon), with results identical to one thread.

use super::SecondOrder;
use crate::model::{CarbodyPoint, Model, N_INPUTS};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// How the four wheelsets are excited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Excitation {
    /// One track profile passed at speed V (m/s): wheelset j lags by its distance behind.
    Track {
        /// Running speed V, m/s (> 0).
        speed: f64,
    },
    /// All wheelsets in phase (the limit V → ∞; 003 Fig. 2).
    InPhase,
    /// Unit amplitude under one wheelset only (0-based), the others at rest.
    Single(usize),
    /// Given complex amplitudes η̂_j.
    Custom([Complex64; N_INPUTS]),
}

impl Excitation {
    /// The complex amplitudes u_j(ω) for wheelsets at positions `s` (m, from the carbody centre).
    pub fn amplitudes(&self, omega: f64, s: &[f64; N_INPUTS]) -> [Complex64; N_INPUTS] {
        match *self {
            Excitation::Track { speed } => {
                s.map(|sj| Complex64::from_polar(1.0, omega * sj / speed))
            }
            Excitation::InPhase => [Complex64::new(1.0, 0.0); N_INPUTS],
            Excitation::Single(j) => {
                let mut u = [Complex64::new(0.0, 0.0); N_INPUTS];
                if j < N_INPUTS {
                    u[j] = Complex64::new(1.0, 0.0);
                }
                u
            }
            Excitation::Custom(u) => u,
        }
    }
}

/// Complex displacement amplitudes Q of every coordinate at angular frequency ω (rad/s).
/// Returns `None` where the dynamic stiffness is singular (an undamped resonance hit exactly).
pub fn coordinate_response(
    sys: &SecondOrder,
    omega: f64,
    u: &[Complex64; N_INPUTS],
) -> Option<DVector<Complex64>> {
    let mats = RowMajor::new(sys);
    let mut ws = Workspace::new(sys.dof());
    ws.coordinates(&mats, omega, u)
        .then(|| DVector::from_fn(sys.dof(), |i, _| ws.q(i)))
}

/// The second-order matrices copied row by row (what the per-frequency fill reads).
#[derive(Debug, Clone)]
struct RowMajor {
    k: Vec<f64>,
    m: Vec<f64>,
    c: Vec<f64>,
    /// K_u, n×4.
    ku: Vec<f64>,
    /// C_u, n×4.
    cu: Vec<f64>,
}

impl RowMajor {
    fn new(sys: &SecondOrder) -> Self {
        let rows = |a: &DMatrix<f64>| -> Vec<f64> {
            (0..a.nrows())
                .flat_map(|i| (0..a.ncols()).map(move |j| a[(i, j)]))
                .collect()
        };
        RowMajor {
            k: rows(&sys.k),
            m: rows(&sys.m),
            c: rows(&sys.c),
            ku: rows(&sys.ku),
            cu: rows(&sys.cu),
        }
    }
}

/// Work space of one frequency evaluation: the dynamic stiffness K − ω²M + iωC factorised in
/// place (LU with partial pivoting, rows split into real and imaginary parts) and up to
/// [`N_INPUTS`] right-hand sides (row-major, n × `nrhs`). Allocated once, reused per frequency.
#[derive(Debug, Clone)]
struct Workspace {
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
    /// Row exchanged with row k at elimination step k.
    piv: Vec<usize>,
    b_re: Vec<f64>,
    b_im: Vec<f64>,
    nrhs: usize,
}

impl Workspace {
    fn new(n: usize) -> Self {
        Workspace {
            n,
            re: vec![0.0; n * n],
            im: vec![0.0; n * n],
            piv: vec![0; n],
            b_re: vec![0.0; n * N_INPUTS],
            b_im: vec![0.0; n * N_INPUTS],
            nrhs: 1,
        }
    }

    /// Fills K − ω²M + iωC and factorises it; false if it is singular.
    #[inline(always)]
    fn factor(&mut self, mats: &RowMajor, omega: f64) -> bool {
        let n = self.n;
        let w2 = omega * omega;
        for (idx, (re, im)) in self.re.iter_mut().zip(self.im.iter_mut()).enumerate() {
            *re = mats.k[idx] - w2 * mats.m[idx];
            *im = omega * mats.c[idx];
        }
        for k in 0..n {
            // Partial pivoting on |re| + |im| of column k.
            let mut p = k;
            let mut best = -1.0;
            for i in k..n {
                let v = self.re[i * n + k].abs() + self.im[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if best == 0.0 {
                return false;
            }
            if best < 0.0 {
                // The whole column is NaN: carry on with it (the result is NaN, as before).
                p = k;
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..n {
                    self.re.swap(k * n + j, p * n + j);
                    self.im.swap(k * n + j, p * n + j);
                }
            }
            let d = Complex64::new(self.re[k * n + k], self.im[k * n + k]);
            let inv = d.inv();
            let (top_re, rest_re) = self.re.split_at_mut((k + 1) * n);
            let (top_im, rest_im) = self.im.split_at_mut((k + 1) * n);
            let pr = &top_re[k * n + k + 1..(k + 1) * n];
            let pi = &top_im[k * n + k + 1..(k + 1) * n];
            for (row_re, row_im) in rest_re.chunks_exact_mut(n).zip(rest_im.chunks_exact_mut(n)) {
                let l = Complex64::new(row_re[k], row_im[k]) * inv;
                row_re[k] = l.re;
                row_im[k] = l.im;
                if l.re == 0.0 && l.im == 0.0 {
                    continue;
                }
                for ((ar, ai), (&br, &bi)) in row_re[k + 1..]
                    .iter_mut()
                    .zip(row_im[k + 1..].iter_mut())
                    .zip(pr.iter().zip(pi))
                {
                    *ar -= l.re * br - l.im * bi;
                    *ai -= l.re * bi + l.im * br;
                }
            }
        }
        true
    }

    /// Solves for the `nrhs` right-hand sides in `b_re`/`b_im` (after [`Workspace::factor`]).
    #[inline(always)]
    fn solve(&mut self) {
        let (n, m) = (self.n, self.nrhs);
        let (br, bi) = (&mut self.b_re[..n * m], &mut self.b_im[..n * m]);
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                for c in 0..m {
                    br.swap(k * m + c, p * m + c);
                    bi.swap(k * m + c, p * m + c);
                }
            }
        }
        // L y = P b (unit diagonal).
        for i in 1..n {
            for j in 0..i {
                let (lr, li) = (self.re[i * n + j], self.im[i * n + j]);
                for c in 0..m {
                    let (yr, yi) = (br[j * m + c], bi[j * m + c]);
                    br[i * m + c] -= lr * yr - li * yi;
                    bi[i * m + c] -= lr * yi + li * yr;
                }
            }
        }
        // U x = y.
        for i in (0..n).rev() {
            for j in i + 1..n {
                let (ur, ui) = (self.re[i * n + j], self.im[i * n + j]);
                for c in 0..m {
                    let (xr, xi) = (br[j * m + c], bi[j * m + c]);
                    br[i * m + c] -= ur * xr - ui * xi;
                    bi[i * m + c] -= ur * xi + ui * xr;
                }
            }
            let inv = Complex64::new(self.re[i * n + i], self.im[i * n + i]).inv();
            for c in 0..m {
                let x = Complex64::new(br[i * m + c], bi[i * m + c]) * inv;
                br[i * m + c] = x.re;
                bi[i * m + c] = x.im;
            }
        }
    }

    /// The coordinates' amplitudes under input amplitudes `u` (read with [`Workspace::q`]);
    /// false if the dynamic stiffness is singular.
    #[inline(always)]
    fn coordinates(&mut self, mats: &RowMajor, omega: f64, u: &[Complex64; N_INPUTS]) -> bool {
        if !self.factor(mats, omega) {
            return false;
        }
        let iw = Complex64::new(0.0, omega);
        self.nrhs = 1;
        for i in 0..self.n {
            let b = (0..N_INPUTS)
                .map(|j| {
                    let idx = i * N_INPUTS + j;
                    (Complex64::new(mats.ku[idx], 0.0) + iw * mats.cu[idx]) * u[j]
                })
                .sum::<Complex64>();
            self.b_re[i] = b.re;
            self.b_im[i] = b.im;
        }
        self.solve();
        true
    }

    /// The transfer matrix H(ω) (n×4: coordinates per unit input j, read with
    /// [`Workspace::h`]); false if the dynamic stiffness is singular.
    #[inline(always)]
    fn transfer(&mut self, mats: &RowMajor, omega: f64) -> bool {
        if !self.factor(mats, omega) {
            return false;
        }
        self.nrhs = N_INPUTS;
        for idx in 0..self.n * N_INPUTS {
            self.b_re[idx] = mats.ku[idx];
            self.b_im[idx] = omega * mats.cu[idx];
        }
        self.solve();
        true
    }

    /// Coordinate i of the last single-input solve.
    #[inline(always)]
    fn q(&self, i: usize) -> Complex64 {
        Complex64::new(self.b_re[i], self.b_im[i])
    }

    /// H_ij of the last [`Workspace::transfer`].
    #[inline(always)]
    fn h(&self, i: usize, j: usize) -> Complex64 {
        let idx = i * N_INPUTS + j;
        Complex64::new(self.b_re[idx], self.b_im[idx])
    }
}

/// −ω²·row·Q: the acceleration at a point with row `row` from the last single-input solve.
#[inline(always)]
fn acceleration(ws: &Workspace, row: &[f64], omega: f64) -> Complex64 {
    -omega
        * omega
        * row
            .iter()
            .enumerate()
            .map(|(i, r)| ws.q(i) * *r)
            .sum::<Complex64>()
}

/// Frequencies per block of [`Frf::carbody_sweep`]'s parallel transfer-matrix phase.
#[cfg(feature = "parallel")]
const SWEEP_BLOCK: usize = 256;

/// Carbody acceleration FRFs at the centre and above the bogies, (m/s²)/m.
#[derive(Debug, Clone, PartialEq)]
pub struct CarbodyFrf {
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Complex acceleration per unit irregularity amplitude at x = l_c/2.
    pub centre: Vec<Complex64>,
    /// The same above bogie 1 (leading).
    pub bogie1: Vec<Complex64>,
    /// The same above bogie 2.
    pub bogie2: Vec<Complex64>,
}

/// The carbody rows of H(ω) at one frequency (centre, bogie 1, bogie 2 × four inputs).
#[derive(Debug, Clone, Copy)]
struct Transfer {
    regular: bool,
    g: [[Complex64; N_INPUTS]; 3],
}

impl Transfer {
    const SINGULAR: Transfer = Transfer {
        regular: false,
        g: [[Complex64::new(0.0, 0.0); N_INPUTS]; 3],
    };
}

/// Frequency-response evaluator of one model: assembles once, evaluates at any frequency.
#[derive(Debug, Clone)]
pub struct Frf {
    sys: SecondOrder,
    mats: RowMajor,
    positions: [f64; N_INPUTS],
    rows: [Vec<f64>; 3],
    model: Model,
}

impl Frf {
    /// Prepares the FRF of a model (assembles its matrices).
    pub fn new(model: &Model) -> Self {
        Self::with_system(model, SecondOrder::assemble(model))
    }

    /// Uses given matrices (e.g. [`SecondOrder::undamped`]) with the model's geometry.
    pub fn with_system(model: &Model, sys: SecondOrder) -> Self {
        Self {
            positions: model.params.wheelset_positions(),
            rows: [
                model.carbody_row(CarbodyPoint::Centre),
                model.carbody_row(CarbodyPoint::Bogie1),
                model.carbody_row(CarbodyPoint::Bogie2),
            ],
            mats: RowMajor::new(&sys),
            sys,
            model: model.clone(),
        }
    }

    /// The matrices in use.
    pub fn system(&self) -> &SecondOrder {
        &self.sys
    }

    /// Complex amplitudes of all coordinates at f (Hz) under an excitation.
    pub fn coordinates(&self, f_hz: f64, exc: Excitation) -> Option<DVector<Complex64>> {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let mut ws = Workspace::new(self.sys.dof());
        self.solve_one(&mut ws, w, exc)
            .then(|| DVector::from_fn(self.sys.dof(), |i, _| ws.q(i)))
    }

    /// Carbody acceleration per unit irregularity at a point, at f (Hz).
    pub fn carbody_acceleration(
        &self,
        point: CarbodyPoint,
        f_hz: f64,
        exc: Excitation,
    ) -> Complex64 {
        let row = self.model.carbody_row(point);
        self.acceleration_of(&row, f_hz, exc)
    }

    fn acceleration_of(&self, row: &[f64], f_hz: f64, exc: Excitation) -> Complex64 {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let mut ws = Workspace::new(self.sys.dof());
        if self.solve_one(&mut ws, w, exc) {
            acceleration(&ws, row, w)
        } else {
            Complex64::new(f64::INFINITY, 0.0)
        }
    }

    /// Acceleration FRFs at the three reference points over a list of frequencies (one
    /// workspace for all of them; nothing is allocated per frequency).
    pub fn carbody(&self, freqs_hz: &[f64], exc: Excitation) -> CarbodyFrf {
        let mut out = CarbodyFrf {
            frequency_hz: freqs_hz.to_vec(),
            centre: Vec::with_capacity(freqs_hz.len()),
            bogie1: Vec::with_capacity(freqs_hz.len()),
            bogie2: Vec::with_capacity(freqs_hz.len()),
        };
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU supports AVX (checked just above).
                unsafe { self.carbody_into_avx(freqs_hz, exc, &mut out) };
                return out;
            }
        }
        self.carbody_into(freqs_hz, exc, &mut out);
        out
    }

    /// One frequency's coordinates into `ws` (see [`Workspace::coordinates`]), with AVX where
    /// the CPU has it (element-wise operations only: the same numbers either way).
    fn solve_one(&self, ws: &mut Workspace, w: f64, exc: Excitation) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU supports AVX (checked just above).
                return unsafe { self.solve_one_avx(ws, w, exc) };
            }
        }
        ws.coordinates(&self.mats, w, &exc.amplitudes(w, &self.positions))
    }

    /// [`Frf::solve_one`] compiled with AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn solve_one_avx(&self, ws: &mut Workspace, w: f64, exc: Excitation) -> bool {
        ws.coordinates(&self.mats, w, &exc.amplitudes(w, &self.positions))
    }

    /// [`Frf::carbody_into`] compiled with AVX (see [`Frf::transfer_block_avx`]).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn carbody_into_avx(&self, freqs_hz: &[f64], exc: Excitation, out: &mut CarbodyFrf) {
        self.carbody_into(freqs_hz, exc, out)
    }

    #[inline(always)]
    fn carbody_into(&self, freqs_hz: &[f64], exc: Excitation, out: &mut CarbodyFrf) {
        let mut ws = Workspace::new(self.sys.dof());
        for &f in freqs_hz {
            let w = 2.0 * std::f64::consts::PI * f;
            if ws.coordinates(&self.mats, w, &exc.amplitudes(w, &self.positions)) {
                out.centre.push(acceleration(&ws, &self.rows[0], w));
                out.bogie1.push(acceleration(&ws, &self.rows[1], w));
                out.bogie2.push(acceleration(&ws, &self.rows[2], w));
            } else {
                let inf = Complex64::new(f64::INFINITY, 0.0);
                out.centre.push(inf);
                out.bogie1.push(inf);
                out.bogie2.push(inf);
            }
        }
    }

    /// [`Frf::carbody`] for many excitations (e.g. one [`Excitation::Track`] per speed) over the
    /// same frequencies: one [`CarbodyFrf`] per excitation, in order.
    ///
    /// Per frequency the dynamic stiffness is factorised once and solved for the four unit
    /// inputs; the carbody rows of that transfer matrix are then combined with each
    /// excitation's amplitudes. The result equals [`Frf::carbody`] to rounding (superposition
    /// instead of one solve per excitation; the tests bound the difference by 1e-11 of the
    /// largest value); a singular frequency gives ∞ as there. Frequency
    /// blocks and then excitations run in parallel on rayon's thread pool (feature `parallel`,
    /// part of the default `cli`; without it, on the calling thread); the numbers are
    /// identical to [`Frf::carbody_sweep_serial`].
    #[cfg(feature = "parallel")]
    pub fn carbody_sweep(&self, freqs_hz: &[f64], excitations: &[Excitation]) -> Vec<CarbodyFrf> {
        let mut t = vec![Transfer::SINGULAR; freqs_hz.len()];
        freqs_hz
            .par_chunks(SWEEP_BLOCK)
            .zip(t.par_chunks_mut(SWEEP_BLOCK))
            .for_each(|(fs, ts)| self.transfer_block(fs, ts));
        excitations
            .par_iter()
            .with_min_len(1)
            .map(|exc| self.combine(freqs_hz, &t, *exc))
            .collect()
    }

    /// [`Frf::carbody_sweep`] without the feature `parallel`: on the calling thread.
    #[cfg(not(feature = "parallel"))]
    pub fn carbody_sweep(&self, freqs_hz: &[f64], excitations: &[Excitation]) -> Vec<CarbodyFrf> {
        self.carbody_sweep_serial(freqs_hz, excitations)
    }

    /// [`Frf::carbody_sweep`] on the calling thread only (same numbers).
    pub fn carbody_sweep_serial(
        &self,
        freqs_hz: &[f64],
        excitations: &[Excitation],
    ) -> Vec<CarbodyFrf> {
        let mut t = vec![Transfer::SINGULAR; freqs_hz.len()];
        self.transfer_block(freqs_hz, &mut t);
        excitations
            .iter()
            .map(|exc| self.combine(freqs_hz, &t, *exc))
            .collect()
    }

    /// The carbody rows of the transfer matrix, −ω²·row·H(ω), for each frequency.
    fn transfer_block(&self, freqs_hz: &[f64], out: &mut [Transfer]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU supports AVX (checked just above).
                unsafe { self.transfer_block_avx(freqs_hz, out) };
                return;
            }
        }
        self.transfer_block_portable(freqs_hz, out);
    }

    /// [`Frf::transfer_block_portable`] compiled with AVX enabled: the elimination and the
    /// four right-hand sides vectorise 4-wide. Element-wise operations only (no reordered sums,
    /// no fused multiply–add), so the numbers are bit for bit those of the portable build.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn transfer_block_avx(&self, freqs_hz: &[f64], out: &mut [Transfer]) {
        self.transfer_block_portable(freqs_hz, out)
    }

    #[inline(always)]
    fn transfer_block_portable(&self, freqs_hz: &[f64], out: &mut [Transfer]) {
        let n = self.sys.dof();
        let mut ws = Workspace::new(n);
        for (&f, t) in freqs_hz.iter().zip(out.iter_mut()) {
            let w = 2.0 * std::f64::consts::PI * f;
            if !ws.transfer(&self.mats, w) {
                *t = Transfer::SINGULAR;
                continue;
            }
            let mut g = [[Complex64::new(0.0, 0.0); N_INPUTS]; 3];
            for (gr, row) in g.iter_mut().zip(&self.rows) {
                for (j, gj) in gr.iter_mut().enumerate() {
                    let s: Complex64 = row.iter().enumerate().map(|(i, r)| ws.h(i, j) * *r).sum();
                    *gj = -w * w * s;
                }
            }
            *t = Transfer { regular: true, g };
        }
    }

    /// One excitation's FRFs from the transfer rows.
    fn combine(&self, freqs_hz: &[f64], t: &[Transfer], exc: Excitation) -> CarbodyFrf {
        let nf = freqs_hz.len();
        let mut out = CarbodyFrf {
            frequency_hz: freqs_hz.to_vec(),
            centre: Vec::with_capacity(nf),
            bogie1: Vec::with_capacity(nf),
            bogie2: Vec::with_capacity(nf),
        };
        let s = &self.positions;
        let symmetric = s[3] == -s[0] && s[2] == -s[1];
        for (&f, tf) in freqs_hz.iter().zip(t) {
            if !tf.regular {
                let inf = Complex64::new(f64::INFINITY, 0.0);
                out.centre.push(inf);
                out.bogie1.push(inf);
                out.bogie2.push(inf);
                continue;
            }
            let w = 2.0 * std::f64::consts::PI * f;
            let u = match exc {
                // Wheelsets placed symmetrically about the carbody centre (s₃ = −s₀,
                // s₂ = −s₁, which `Params::wheelset_positions` gives exactly): two
                // sin/cos pairs per frequency instead of four.
                Excitation::Track { speed } if symmetric => {
                    let e0 = Complex64::from_polar(1.0, w * self.positions[0] / speed);
                    let e1 = Complex64::from_polar(1.0, w * self.positions[1] / speed);
                    [e0, e1, e1.conj(), e0.conj()]
                }
                _ => exc.amplitudes(w, &self.positions),
            };
            let at = |r: usize| -> Complex64 {
                tf.g[r]
                    .iter()
                    .zip(u.iter())
                    .map(|(g, uj)| g * uj)
                    .sum::<Complex64>()
            };
            out.centre.push(at(0));
            out.bogie1.push(at(1));
            out.bogie2.push(at(2));
        }
        out
    }

    /// Acceleration FRF of one generalised coordinate (by index), per unit irregularity.
    pub fn coordinate_acceleration(&self, index: usize, f_hz: f64, exc: Excitation) -> Complex64 {
        let mut row = vec![0.0; self.sys.dof()];
        row[index] = 1.0;
        self.acceleration_of(&row, f_hz, exc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TrackModel;
    use crate::params::Params;

    fn models() -> Vec<Model> {
        [
            TrackModel::Rigid,
            TrackModel::Elastic,
            TrackModel::ExtendedRigid,
            TrackModel::ExtendedElastic,
        ]
        .into_iter()
        .map(|t| Model::build(&Params::default(), t).unwrap())
        .collect()
    }

    /// The plain dense solve (nalgebra's complex LU) the workspace replaces.
    fn reference(sys: &SecondOrder, w: f64, u: &[Complex64; N_INPUTS]) -> DVector<Complex64> {
        let n = sys.dof();
        let iw = Complex64::new(0.0, w);
        let a = DMatrix::from_fn(n, n, |i, j| {
            Complex64::new(sys.k[(i, j)] - w * w * sys.m[(i, j)], 0.0) + iw * sys.c[(i, j)]
        });
        let b = DVector::from_fn(n, |i, _| {
            (0..N_INPUTS)
                .map(|j| (Complex64::new(sys.ku[(i, j)], 0.0) + iw * sys.cu[(i, j)]) * u[j])
                .sum::<Complex64>()
        });
        a.lu().solve(&b).unwrap()
    }

    #[test]
    fn workspace_solve_matches_a_dense_lu() {
        for model in models() {
            let frf = Frf::new(&model);
            for f in [0.3, 1.1, 7.9, 9.6, 55.0, 140.0] {
                let w = 2.0 * std::f64::consts::PI * f;
                let exc = Excitation::Track { speed: 41.0 };
                let u = exc.amplitudes(w, &frf.positions);
                let q = frf.coordinates(f, exc).unwrap();
                let r = reference(&frf.sys, w, &u);
                let err = (&q - &r).norm();
                assert!(err <= 1e-11 * r.norm(), "{:?} {f} Hz: {err:e}", model.track);
            }
        }
    }

    #[test]
    fn sweep_equals_pointwise_and_parallel_equals_serial() {
        let freqs: Vec<f64> = (0..700).map(|i| 0.2 + 0.15 * i as f64).collect();
        let excs: Vec<Excitation> = [12.0, 33.3, 55.6, 90.0]
            .iter()
            .map(|&speed| Excitation::Track { speed })
            .chain([Excitation::InPhase, Excitation::Single(2)])
            .collect();
        for model in models() {
            let frf = Frf::new(&model);
            let par = frf.carbody_sweep(&freqs, &excs);
            let ser = frf.carbody_sweep_serial(&freqs, &excs);
            assert_eq!(par.len(), excs.len());
            for ((p, s), exc) in par.iter().zip(&ser).zip(&excs) {
                for (a, b) in [
                    (&p.centre, &s.centre),
                    (&p.bogie1, &s.bogie1),
                    (&p.bogie2, &s.bogie2),
                ] {
                    let same = a.iter().zip(b).all(|(x, y)| {
                        x.re.to_bits() == y.re.to_bits() && x.im.to_bits() == y.im.to_bits()
                    });
                    assert!(same, "parallel and serial sweeps differ");
                }
                let one = frf.carbody(&freqs, *exc);
                assert_eq!(p.frequency_hz, one.frequency_hz);
                for (a, b) in [
                    (&p.centre, &one.centre),
                    (&p.bogie1, &one.bogie1),
                    (&p.bogie2, &one.bogie2),
                ] {
                    let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    for (x, y) in a.iter().zip(b) {
                        assert!(
                            (x - y).norm() <= 1e-11 * scale,
                            "{:?} {exc:?}: {x} vs {y}",
                            model.track
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn singular_dynamic_stiffness_gives_infinity_in_both_paths() {
        // A singular K (zero-stiffness coordinate) at 0 Hz: the factorisation meets an exact zero
        // pivot column.
        let model = Model::build(&Params::default(), TrackModel::Rigid).unwrap();
        let mut sys = SecondOrder::assemble(&model);
        let n = sys.dof();
        for j in 0..n {
            sys.k[(n - 1, j)] = 0.0;
            sys.k[(j, n - 1)] = 0.0;
            sys.c[(n - 1, j)] = 0.0;
            sys.c[(j, n - 1)] = 0.0;
        }
        let frf = Frf::with_system(&model, sys);
        assert!(frf.coordinates(0.0, Excitation::InPhase).is_none());
        let one = frf.carbody(&[0.0, 1.0], Excitation::InPhase);
        let sw = frf.carbody_sweep(&[0.0, 1.0], &[Excitation::InPhase]);
        assert!(one.centre[0].re.is_infinite() && sw[0].centre[0].re.is_infinite());
        assert!(one.centre[1].is_finite() && sw[0].centre[1].is_finite());
        assert!(sw.iter().all(|c| c.centre.len() == 2));
        assert!(frf.carbody_sweep(&[], &[Excitation::InPhase])[0]
            .centre
            .is_empty());
    }
}
