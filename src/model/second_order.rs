//! The second-order matrices M, C, K, K_u, C_u of a model, assembled from its inertias and
//! elements: the model layer's output that every linear analysis ([`crate::linear`]) reads.

use super::{Model, N_INPUTS};
use nalgebra::DMatrix;

/// The second-order matrices of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrder {
    /// Mass matrix M (n×n).
    pub m: DMatrix<f64>,
    /// Damping matrix C (n×n).
    pub c: DMatrix<f64>,
    /// Stiffness matrix K (n×n).
    pub k: DMatrix<f64>,
    /// Input stiffness K_u (n×4): forces per unit irregularity η_j.
    pub ku: DMatrix<f64>,
    /// Input damping C_u (n×4): forces per unit irregularity rate η̇_j (rigid track only).
    pub cu: DMatrix<f64>,
}

impl SecondOrder {
    /// Assembles M, C, K, K_u, C_u from the model's inertias and elements (see [`crate::model`]).
    pub fn assemble(model: &Model) -> Self {
        let n = model.dof();
        let mut s = SecondOrder {
            m: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            k: DMatrix::zeros(n, n),
            ku: DMatrix::zeros(n, N_INPUTS),
            cu: DMatrix::zeros(n, N_INPUTS),
        };
        for inertia in &model.inertias {
            for &(i, ai) in &inertia.on_coords {
                for &(j, aj) in &inertia.on_coords {
                    s.m[(i, j)] += inertia.mass * ai * aj;
                }
            }
        }
        for e in &model.elements {
            for &(i, ai) in &e.on_coords {
                for &(j, aj) in &e.on_coords {
                    s.k[(i, j)] += e.stiffness * ai * aj;
                    s.c[(i, j)] += e.damping * ai * aj;
                }
                for &(j, bj) in &e.on_inputs {
                    s.ku[(i, j)] += e.stiffness * ai * bj;
                    s.cu[(i, j)] += e.damping * ai * bj;
                }
            }
        }
        s
    }

    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.m.nrows()
    }

    /// A copy with all damping removed (C = 0, C_u = 0): the seeds' "undamped system".
    pub fn undamped(&self) -> Self {
        let mut s = self.clone();
        s.c.fill(0.0);
        s.cu.fill(0.0);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TrackModel;
    use crate::params::preset;

    #[test]
    fn matrices_are_symmetric_and_match_001_equations() {
        let p = preset("seed001").unwrap();
        let model = Model::build(&p, TrackModel::Rigid).unwrap();
        let s = SecondOrder::assemble(&model);
        assert!((&s.k - s.k.transpose()).norm() < 1e-6 * s.k.norm());
        assert!((&s.c - s.c.transpose()).norm() < 1e-9 * s.c.norm());
        // 001 eq 14: carbody bounce row: 2·2k_zc on z_c, −2k_zc on each bogie.
        assert!((s.k[(0, 0)] - 2.0 * p.k_zc).abs() < 1e-6);
        assert!((s.k[(0, 3)] + p.k_zc).abs() < 1e-6);
        // 001 eq 15: pitch: 2k_zc·2a_c² + 2k_xc·2h_c².
        let kpitch = 2.0 * p.k_zc * p.a_c.powi(2) + 2.0 * p.k_xc * p.h_c.powi(2);
        assert!((s.k[(1, 1)] - kpitch).abs() < 1e-6 * kpitch);
        // 001 eq 23: bogie pitch: 2k_zb·2a_b² + 2k_xc·h_b².
        let kb = 2.0 * p.k_zb * p.a_b.powi(2) + p.k_xc * p.h_b.powi(2);
        assert!((s.k[(4, 4)] - kb).abs() < 1e-6 * kb);
        // Primary forces on bogie 1 from η₁, η₂ (001 eq 21 with the erratum: two wheelsets).
        assert!((s.ku[(3, 0)] - p.k_zb).abs() < 1e-9 && (s.ku[(3, 1)] - p.k_zb).abs() < 1e-9);
        assert!((s.cu[(4, 0)] - p.c_zb * p.a_b).abs() < 1e-9);
        assert!((s.cu[(4, 1)] + p.c_zb * p.a_b).abs() < 1e-9);
    }
}
