//! Wheelsets riding on the rail through the linear Hertz contact, stepped implicitly with the
//! track that carries them.
//!
//! # Why the wheelsets live with the track
//! Coupled with a vehicle through force and rail displacement, the stiff contact spring
//! k_H (3 GN/m per wheelset in the presets) sits in the vehicle and sees the rail one communication step late; the
//! rail's local mass on it diverges above about 20 µs (docs/track.md). With the wheelsets
//! here, the contact and the rail are solved together, implicitly, and a vehicle on the rigid
//! track (`track_model = 1`) exchanges only what its primary suspension carries: the force on
//! each wheelset from above, and the wheelset's displacement, which it takes as its `eta`.
//! The coupling's delay then falls on the bogie on its primary suspension (a few Hz), which a
//! 1-ms step resolves.
//!
//! # Equations (z, w, η upward; P, F_c positive in compression)
//! * Wheelset j: m_w·z̈_j = F_c,j − P_j, P_j the push from above (the wheelset's weight
//!   included, as a rigid-track vehicle's `wheel_load` has it);
//! * contact: F_c,j = Q_j + k_H·(η_j + w(x_j) − z_j), η_j the rail's irregularity under the
//!   wheel, w the rail, Q_j the preload (the push of the static equilibrium, so that there
//!   z_j = η_j + w(x_j));
//! * the rail is loaded by −F_c,j·N(x_j)ᵀ.
//!
//! Newmark's average-acceleration rule on track and wheelsets together, in increments (as
//! [`super::MovingLoadStepper`]): the wheelset's own equation gives
//! Δz_j = (r_j + k_H·N_j·Δy)/V, V = k_H + (4/h²)·m_w, and the track's becomes
//! (S₀ + Σ d·N_jᵀN_j)·Δy = r̂, d = k_H − k_H²/V, with S₀ the track's own effective matrix.
//! The Woodbury identity solves that with one solve by S₀, the columns of S₀⁻¹ at the rail
//! coordinates under the wheels (kept while a wheel stays in an element) and a small
//! symmetric positive definite system (D⁻¹ + PᵀS₀⁻¹P)·s = Pᵀ·S₀⁻¹r̂.

use crate::params::ParamError;

/// The rail's shape functions at one place: (coordinate, value), unused entries (_, 0).
pub type Shape = [(usize, f64); 4];

/// Columns of S₀⁻¹ kept per wheelset: the four of its element and those of the next.
const COLUMNS_PER_WHEEL: usize = 8;

/// The wheelsets on the rail, their Newmark state and the work space of a step.
#[derive(Debug, Clone)]
pub struct Wheelsets {
    /// m_w — mass of each wheelset, kg.
    m_w: f64,
    /// k_H — the linear Hertz contact stiffness of each wheelset, N/m.
    k_h: f64,
    /// z_j — each wheelset's displacement, m.
    pub z: Vec<f64>,
    /// ż_j.
    pub zd: Vec<f64>,
    /// z̈_j.
    pub zdd: Vec<f64>,
    /// Q_j — the contact's preload, N.
    pub preload: Vec<f64>,
    shapes: Vec<Shape>,
    /// The slot in `cols` of each shape entry of each wheel (`usize::MAX` for a zero entry).
    slots: Vec<[usize; 4]>,
    r: Vec<f64>,
    /// (coordinate, column of S₀⁻¹, step of last use); coordinate `usize::MAX` = empty.
    cols: Vec<(usize, Vec<f64>, u64)>,
    tick: u64,
    g: Vec<f64>,
    s: Vec<f64>,
}

impl Wheelsets {
    /// `n` wheelsets of mass `m_w` (kg) on contacts of stiffness `k_h` (N/m), on a track of
    /// `dof` coordinates, at rest with no preload. All work space is allocated here.
    pub fn new(n: usize, m_w: f64, k_h: f64, dof: usize) -> Result<Self, ParamError> {
        for (name, v) in [("wheelset_mass", m_w), ("contact_stiffness", k_h)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamError::Invalid {
                    name: name.into(),
                    value: v,
                    reason: "must be a positive finite number".into(),
                });
            }
        }
        Ok(Self {
            m_w,
            k_h,
            z: vec![0.0; n],
            zd: vec![0.0; n],
            zdd: vec![0.0; n],
            preload: vec![0.0; n],
            shapes: vec![[(0, 0.0); 4]; n],
            slots: vec![[usize::MAX; 4]; n],
            r: vec![0.0; n],
            cols: (0..COLUMNS_PER_WHEEL * n)
                .map(|_| (usize::MAX, vec![0.0; dof], 0))
                .collect(),
            tick: 0,
            g: vec![0.0; n * n],
            s: vec![0.0; n],
        })
    }

    /// Number of wheelsets.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }

    /// Static equilibrium: wheelset j at rest on the rail at `rail[j]` + `eta[j]`, pressed by
    /// `push[j]`, which becomes its preload Q_j.
    pub fn set_static(&mut self, rail: &[f64], eta: &[f64], push: &[f64]) {
        for j in 0..self.len() {
            self.z[j] = rail[j] + eta[j];
            self.zd[j] = 0.0;
            self.zdd[j] = 0.0;
            self.preload[j] = push[j];
        }
    }

    /// F_c,j — the contact force of wheelset j on the rail at `rail` with irregularity `eta`,
    /// N (positive in compression; negative means the linear contact pulls).
    pub fn contact_force(&self, j: usize, rail: f64, eta: f64) -> f64 {
        self.preload[j] + self.k_h * (eta + rail - self.z[j])
    }

    /// k_H, N/m.
    pub fn contact_stiffness(&self) -> f64 {
        self.k_h
    }

    /// One Newmark step of length h with the track (module docs). On entry `rhs` holds the
    /// track's own increment right-hand side −K·y + C·ẏ + M·((4/h)·ẏ + ÿ) without loads, `y`
    /// is the track's state, `shape(x)` the rail's shape functions at x and `solve` applies
    /// S₀⁻¹ in place; `x`, `push`, `eta` are the wheels' positions, pushes and
    /// irregularities at the step's end. On return `rhs` holds the track's increment Δy and
    /// the wheelsets have stepped. No allocation.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        h: f64,
        shape: impl Fn(f64) -> Shape,
        x: &[f64],
        push: &[f64],
        eta: &[f64],
        y: &[f64],
        rhs: &mut [f64],
        solve: &mut impl FnMut(&mut [f64]),
    ) {
        let n = self.len();
        let (k, m) = (self.k_h, self.m_w);
        let c1 = 4.0 / (h * h);
        let v = k + c1 * m;
        let d = k - k * k / v;
        for j in 0..n {
            let sh = shape(x[j]);
            self.shapes[j] = sh;
            let w: f64 = sh.iter().map(|&(i, s)| s * y[i]).sum();
            let e = eta[j] + w - self.z[j];
            let rz = self.preload[j] - push[j] + k * e + m * (4.0 / h * self.zd[j] + self.zdd[j]);
            self.r[j] = rz;
            // −N·F_c of the old state at the new place, and the wheelset's share N·k_H·r/V.
            let f = -(self.preload[j] + k * e) + k * rz / v;
            for &(i, s) in &sh {
                rhs[i] += f * s;
            }
        }
        self.tick += 1;
        self.columns(solve);
        solve(rhs);
        // (D⁻¹ + G)·s = Pᵀ·S₀⁻¹r̂, G = PᵀS₀⁻¹P.
        for l in 0..n {
            self.s[l] = self.shapes[l].iter().map(|&(i, s)| s * rhs[i]).sum();
            for mm in 0..=l {
                let mut gl = 0.0;
                for (&(_, se), &slot) in self.shapes[mm].iter().zip(&self.slots[mm]) {
                    if se == 0.0 {
                        continue;
                    }
                    let col = &self.cols[slot].1;
                    gl += se * self.shapes[l].iter().map(|&(i, s)| s * col[i]).sum::<f64>();
                }
                self.g[l * n + mm] = gl;
                self.g[mm * n + l] = gl;
            }
            self.g[l * n + l] += 1.0 / d;
        }
        cholesky_solve(&mut self.g, n, &mut self.s);
        for l in 0..n {
            for (&(_, se), &slot) in self.shapes[l].iter().zip(&self.slots[l]) {
                if se == 0.0 {
                    continue;
                }
                let f = self.s[l] * se;
                for (yi, ci) in rhs.iter_mut().zip(&self.cols[slot].1) {
                    *yi -= f * ci;
                }
            }
        }
        for j in 0..n {
            let dw: f64 = self.shapes[j].iter().map(|&(i, s)| s * rhs[i]).sum();
            let dz = (self.r[j] + k * dw) / v;
            let zd1 = 2.0 / h * dz - self.zd[j];
            self.zdd[j] = c1 * dz - 4.0 / h * self.zd[j] - self.zdd[j];
            self.zd[j] = zd1;
            self.z[j] += dz;
        }
    }

    /// Makes sure the columns of S₀⁻¹ at every coordinate under a wheel are kept, computing
    /// the missing ones in the least recently used slots not needed now, and notes each shape
    /// entry's slot.
    fn columns(&mut self, solve: &mut impl FnMut(&mut [f64])) {
        let tick = self.tick;
        for j in 0..self.len() {
            for k in 0..4 {
                let (e, s) = self.shapes[j][k];
                self.slots[j][k] = usize::MAX;
                if s == 0.0 {
                    continue;
                }
                if let Some(i) = self.cols.iter().position(|c| c.0 == e) {
                    self.cols[i].2 = tick;
                    self.slots[j][k] = i;
                    continue;
                }
                let slot = (0..self.cols.len())
                    .filter(|&i| self.cols[i].2 != tick)
                    .min_by_key(|&i| self.cols[i].2)
                    .expect("eight columns per wheel leave a free one");
                self.slots[j][k] = slot;
                let c = &mut self.cols[slot];
                c.0 = e;
                c.2 = tick;
                c.1.fill(0.0);
                c.1[e] = 1.0;
                solve(&mut c.1);
            }
        }
    }

    /// Forgets the columns of S₀⁻¹ (its step changed).
    pub fn clear_columns(&mut self) {
        for c in &mut self.cols {
            c.0 = usize::MAX;
            c.2 = 0;
        }
    }
}

/// Solves A·x = b in place for a symmetric positive definite n×n A (row-major, overwritten by
/// its Cholesky factor); b becomes x.
fn cholesky_solve(a: &mut [f64], n: usize, b: &mut [f64]) {
    for j in 0..n {
        let mut djj = a[j * n + j];
        for k in 0..j {
            djj -= a[j * n + k] * a[j * n + k];
        }
        let ljj = djj.sqrt();
        a[j * n + j] = ljj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / ljj;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cholesky_solve_inverts_a_small_spd_matrix() {
        let a0 = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|k| a0[i * 3 + k] * x[k]).sum())
            .collect();
        let mut a = a0.to_vec();
        cholesky_solve(&mut a, 3, &mut b);
        for (bi, xi) in b.iter().zip(x) {
            assert!((bi - xi).abs() < 1e-14, "{bi} vs {xi}");
        }
    }
}
