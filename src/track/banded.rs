//! Banded matrices and their LU factorisation without pivoting.
//!
//! The track's matrices are banded when the coordinates are numbered along the track (the
//! rail's nodes, each support's sleeper and ballast mass next to its node): a 100-m track has
//! a few thousand coordinates but a half-bandwidth of about two bays' worth. The matrices the
//! solver sees — K + (4/h²)M + (2/h)C for the time step, K − ω²M + iωC for the receptance —
//! are symmetric; the first is positive definite (no pivoting needed), the second is complex
//! symmetric, and the tests check the residual of its solutions.

use nalgebra::ComplexField;

/// An n×n matrix with entries only within `half_band` of the diagonal, stored by rows as
/// `data[i·(2b+1) + (j − i + b)]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Banded<T> {
    n: usize,
    b: usize,
    data: Vec<T>,
}

impl<T: ComplexField<RealField = f64> + Copy> Banded<T> {
    /// The zero matrix of size n with half-bandwidth b.
    pub fn zeros(n: usize, half_band: usize) -> Self {
        Self {
            n,
            b: half_band,
            data: vec![T::zero(); n * (2 * half_band + 1)],
        }
    }

    /// Size n.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Half-bandwidth b.
    pub fn half_band(&self) -> usize {
        self.b
    }

    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(i.abs_diff(j) <= self.b, "entry ({i}, {j}) outside the band");
        i * (2 * self.b + 1) + (j + self.b - i)
    }

    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> T {
        if i.abs_diff(j) > self.b {
            T::zero()
        } else {
            self.data[self.idx(i, j)]
        }
    }

    /// Adds v to entry (i, j) (inside the band).
    pub fn add(&mut self, i: usize, j: usize, v: T) {
        let k = self.idx(i, j);
        self.data[k] += v;
    }

    /// y = A·x.
    pub fn mul(&self, x: &[T], y: &mut [T]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            let lo = i.saturating_sub(self.b);
            let hi = (i + self.b).min(self.n - 1);
            let mut s = T::zero();
            for (j, xj) in x.iter().enumerate().take(hi + 1).skip(lo) {
                s += self.data[self.idx(i, j)] * *xj;
            }
            *yi = s;
        }
    }

    /// A linear combination Σ wₖ·Aₖ of matrices of the same size and band (at least one;
    /// panics otherwise: a programming error, not an input).
    pub fn combine(parts: &[(T, &Banded<T>)]) -> Self {
        let first = parts[0].1;
        let mut out = Self::zeros(first.n, first.b);
        for (w, a) in parts {
            assert!(
                a.n == first.n && a.b == first.b,
                "combine needs equal shapes"
            );
            for (o, v) in out.data.iter_mut().zip(&a.data) {
                *o += *w * *v;
            }
        }
        out
    }

    /// The LU factors with partial pivoting (row interchanges within the band, as LAPACK's
    /// `gbtrf` does: U's upper bandwidth grows to 2b); `None` if the matrix is singular to
    /// working precision or not finite.
    pub fn factor(&self) -> Option<BandedLu<T>> {
        let (n, b) = (self.n, self.b);
        let w = 3 * b + 1;
        // Row i holds columns i − b … i + 2b.
        let mut u = vec![T::zero(); n * w];
        let at = |i: usize, j: usize| i * w + (j + b - i);
        for i in 0..n {
            for j in i.saturating_sub(b)..=(i + b).min(n - 1) {
                u[at(i, j)] = self.get(i, j);
            }
        }
        let mut l = vec![T::zero(); n * b];
        let mut piv = vec![0usize; n];
        for k in 0..n {
            let last_row = (k + b).min(n - 1);
            let last_col = (k + 2 * b).min(n - 1);
            let p = (k..=last_row)
                .max_by(|&x, &y| u[at(x, k)].modulus().total_cmp(&u[at(y, k)].modulus()))
                .unwrap_or(k);
            piv[k] = p;
            if p != k {
                for j in k..=last_col {
                    u.swap(at(k, j), at(p, j));
                }
            }
            let pivot = u[at(k, k)];
            let size = pivot.modulus();
            if !(size.is_finite() && size > 0.0) {
                return None;
            }
            for i in k + 1..=last_row {
                let m = u[at(i, k)] / pivot;
                l[k * b + (i - k - 1)] = m;
                u[at(i, k)] = T::zero();
                if m != T::zero() {
                    for j in k + 1..=last_col {
                        let ukj = u[at(k, j)];
                        u[at(i, j)] -= m * ukj;
                    }
                }
            }
        }
        Some(BandedLu { n, b, u, l, piv })
    }
}

/// The LU factors of a [`Banded`] matrix: the row interchanges and multipliers of each
/// elimination step, and U (upper bandwidth 2b).
#[derive(Debug, Clone, PartialEq)]
pub struct BandedLu<T> {
    n: usize,
    b: usize,
    u: Vec<T>,
    l: Vec<T>,
    piv: Vec<usize>,
}

impl<T: ComplexField<RealField = f64> + Copy> BandedLu<T> {
    /// Solves A·x = rhs in place (`x` holds rhs on entry, of length n).
    pub fn solve(&self, x: &mut [T]) {
        let (n, b) = (self.n, self.b);
        let w = 3 * b + 1;
        for k in 0..n {
            x.swap(k, self.piv[k]);
            let xk = x[k];
            let last = (k + b).min(n - 1);
            for (xi, li) in x[k + 1..=last].iter_mut().zip(&self.l[k * b..]) {
                *xi -= *li * xk;
            }
        }
        for i in (0..n).rev() {
            let row = &self.u[i * w..(i + 1) * w];
            let mut s = x[i];
            for (j, xj) in x
                .iter()
                .enumerate()
                .take((i + 2 * b).min(n - 1) + 1)
                .skip(i + 1)
            {
                s -= row[j + b - i] * *xj;
            }
            x[i] = s / row[b];
        }
    }
}
