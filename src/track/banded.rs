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

impl Banded<f64> {
    /// y = A·x + B·z in one pass over the bands of A and B (`other` = B, of A's size and
    /// half-bandwidth: the track's M, C and K share one band).
    pub fn mul_add_pair(&self, x: &[f64], other: &Banded<f64>, z: &[f64], y: &mut [f64]) {
        assert!(
            other.n == self.n && other.b == self.b,
            "mul_add_pair needs equal shapes"
        );
        let (n, b) = (self.n, self.b);
        let w = 2 * b + 1;
        for (i, yi) in y.iter_mut().enumerate().take(n) {
            let lo = i.saturating_sub(b);
            let hi = (i + b).min(n - 1);
            // Row i's band starts at column i − b: entry (i, j) is at i·w + j + b − i.
            let base = i * w + b - i;
            let (ra, rb) = (
                &self.data[base + lo..=base + hi],
                &other.data[base + lo..=base + hi],
            );
            let mut s = 0.0;
            for (((a, bv), xj), zj) in ra.iter().zip(rb).zip(&x[lo..=hi]).zip(&z[lo..=hi]) {
                s += a * xj + bv * zj;
            }
            *yi = s;
        }
    }

    /// y = A·x + B·z − C·w in one pass over the bands of A, B and C (`b`, `c` of A's size and
    /// half-bandwidth): the right-hand side of the track's Newmark step solved for the
    /// increment, M·x + C·v − K·q.
    pub fn mul_add_pair_sub(
        &self,
        x: &[f64],
        (b_mat, z): (&Banded<f64>, &[f64]),
        (c_mat, w_vec): (&Banded<f64>, &[f64]),
        y: &mut [f64],
    ) {
        let (n, b) = (self.n, self.b);
        assert!(
            [b_mat, c_mat].iter().all(|m| m.n == n && m.b == b),
            "mul_add_pair_sub needs equal shapes"
        );
        let w = 2 * b + 1;
        for (i, yi) in y.iter_mut().enumerate().take(n) {
            let lo = i.saturating_sub(b);
            let hi = (i + b).min(n - 1);
            let base = i * w + b - i;
            let r = base + lo..=base + hi;
            let (ra, rb, rc) = (
                &self.data[r.clone()],
                &b_mat.data[r.clone()],
                &c_mat.data[r],
            );
            let (xs, zs, ws) = (&x[lo..=hi], &z[lo..=hi], &w_vec[lo..=hi]);
            let mut s = 0.0;
            for (((a, bv), cv), ((xj, zj), wj)) in
                ra.iter().zip(rb).zip(rc).zip(xs.iter().zip(zs).zip(ws))
            {
                s += a * xj + bv * zj - cv * wj;
            }
            *yi = s;
        }
    }

    /// The Cholesky factor L (A = L·Lᵀ) of a symmetric positive definite banded matrix: half
    /// the work of [`Banded::factor`]'s LU with partial pivoting, which an SPD matrix does not
    /// need, and a solve with b sub-diagonals each way instead of b and 2b. `None` if A is not
    /// positive definite (a non-positive or non-finite pivot). Only the lower band is read.
    pub fn cholesky(&self) -> Option<BandedCholesky> {
        let (n, b) = (self.n, self.b);
        // Row i of L holds columns i − b … i at i·(b + 1) + (j + b − i).
        let w = b + 1;
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            let lo = i.saturating_sub(b);
            for j in lo..=i {
                let mut s = self.get(i, j);
                // Σ_k L[i,k]·L[j,k] over the columns both rows hold (k ≥ max(lo_i, lo_j)).
                for k in lo.max(j.saturating_sub(b))..j {
                    s -= l[i * w + k + b - i] * l[j * w + k + b - j];
                }
                if j == i {
                    if !(s.is_finite() && s > 0.0) {
                        return None;
                    }
                    l[i * w + b] = s.sqrt();
                } else {
                    l[i * w + j + b - i] = s / l[j * w + b];
                }
            }
        }
        Some(BandedCholesky { n, b, l })
    }
}

/// The banded Cholesky factor of a symmetric positive definite matrix ([`Banded::cholesky`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BandedCholesky {
    n: usize,
    b: usize,
    l: Vec<f64>,
}

impl BandedCholesky {
    /// Solves A·x = rhs in place (`x` holds rhs on entry, of length n): L·y = rhs, Lᵀ·x = y.
    pub fn solve(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for i in 0..n {
            let lo = i.saturating_sub(b);
            let row = &self.l[i * w + lo + b - i..i * w + b];
            let s: f64 = row.iter().zip(&x[lo..i]).map(|(l, y)| l * y).sum();
            x[i] = (x[i] - s) / self.l[i * w + b];
        }
        for i in (0..n).rev() {
            x[i] /= self.l[i * w + b];
            let xi = x[i];
            let lo = i.saturating_sub(b);
            // Column i of Lᵀ is row i of L: x_k −= L[i,k]·x_i for k < i.
            let row = &self.l[i * w + lo + b - i..i * w + b];
            for (xk, l) in x[lo..i].iter_mut().zip(row) {
                *xk -= l * xi;
            }
        }
    }
}

#[cfg(test)]
mod cholesky_tests {
    use super::*;

    /// The Cholesky solve and the fused products against the LU solve and separate products,
    /// on a random SPD band (diagonally dominant).
    #[test]
    fn cholesky_and_fused_product_agree_with_lu_and_two_products() {
        let (n, b) = (200, 7);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
        };
        let mut a = Banded::<f64>::zeros(n, b);
        let mut c = Banded::<f64>::zeros(n, b);
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                let v = rnd();
                a.add(i, j, v);
                a.add(j, i, v);
                c.add(i, j, rnd());
                c.add(j, i, rnd());
            }
            a.add(i, i, 2.0 * b as f64 + 1.0);
            c.add(i, i, rnd());
        }
        let x: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let z: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let (mut y1, mut y2, mut fused) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        a.mul(&x, &mut y1);
        c.mul(&z, &mut y2);
        a.mul_add_pair(&x, &c, &z, &mut fused);
        for i in 0..n {
            assert!((fused[i] - y1[i] - y2[i]).abs() < 1e-12, "{i}");
        }
        // y = A·x + C·z − A·w against the three products.
        let w: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let mut y3 = vec![0.0; n];
        a.mul(&w, &mut y3);
        let mut triple = vec![0.0; n];
        a.mul_add_pair_sub(&x, (&c, &z), (&a, &w), &mut triple);
        for i in 0..n {
            assert!((triple[i] - y1[i] - y2[i] + y3[i]).abs() < 1e-12, "{i}");
        }
        let (mut s1, mut s2) = (y1.clone(), y1.clone());
        a.factor().unwrap().solve(&mut s1);
        a.cholesky().unwrap().solve(&mut s2);
        let worst = s1
            .iter()
            .zip(&s2)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-13, "{worst}");
        // A·x back from the solve.
        let mut back = vec![0.0; n];
        a.mul(&s2, &mut back);
        for i in 0..n {
            assert!((back[i] - y1[i]).abs() < 1e-12);
        }
        // Not positive definite: refused.
        let mut neg = a.clone();
        neg.add(n / 2, n / 2, -1e3);
        assert!(neg.cholesky().is_none());
    }
}
