//! Exact time derivatives of RailVehicle's outputs (`GetRealOutputDerivatives`).
//!
//! Over a step the input is a polynomial u(t) (held, or linear with the derivatives of
//! `SetRealInputDerivatives`), the state x = [q; q̇ − M⁻¹C_u·u] obeys ẋ = A x + B u
//! *without* input-rate terms (the realisation of [`crate::linear::statespace`] moved them into
//! the state), and every output is y = C_x x + D_u u + D_u̇ u̇ — the physical quantity, the
//! rigid track's damper forces and the carbody accelerations included. Differentiating that
//! along the step gives, exactly,
//!
//! * ẏ = C_x ẋ + D_u u̇ + D_u̇ ü, ẋ = A x + B u,
//! * ÿ = C_x ẍ + D_u ü + D_u̇ u⃛, ẍ = A ẋ + B u̇,
//!
//! i.e. the same sparse output map applied to [ẋ; u̇; ü] and [ẍ; ü; u⃛]. They are evaluated
//! with the state at the communication point and the input jet (u, u̇, ü) *that the outputs
//! were computed with*: after a step, the input of that step at its end (the outputs are left
//! limits, so are their derivatives); after initialisation, the inputs and derivatives set for
//! the first step, with the state at rest. A held input has u̇ = 0; a given input has u⃛ = 0
//! (it is at most quadratic over a step); the internal generator's η, η̇ at a communication
//! point are exact, and its η̈, η⃛ there are added exactly when the derivatives are asked for. No output needs an input derivative the master did not
//! give: without one the FMU's own output is that of the held input, and these are its exact
//! derivatives.

use super::outputs::SparseOutputs;
use super::variables::N_OUT;
use crate::linear::statespace::StateSpace;
use crate::model::N_INPUTS;
use nalgebra::{DMatrix, DVector, DVectorView};

/// The input and its first two derivatives at one instant, 1/s per order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputJet {
    /// u.
    pub u: [f64; N_INPUTS],
    /// u̇.
    pub du: [f64; N_INPUTS],
    /// ü (0 while inputs are at most linear over a step).
    pub ddu: [f64; N_INPUTS],
}

/// [A | B] of the state space, copied when the model is built, and work space; nothing here
/// runs in `DoStep`.
pub(crate) struct OutputRates {
    /// [A | B] (2n × (2n + 4)).
    ab: DMatrix<f64>,
    /// ẋ, then ẍ.
    xd: DVector<f64>,
    xdd: DVector<f64>,
    /// [x-derivative; input derivative; next input derivative] for the output map.
    z: Vec<f64>,
    /// The dense output rows' products.
    work: Vec<f64>,
}

impl OutputRates {
    /// Caches [A | B].
    pub(crate) fn new(ss: &StateSpace) -> Self {
        let n2 = ss.a.nrows();
        let mut ab = DMatrix::zeros(n2, n2 + N_INPUTS);
        ab.view_mut((0, 0), (n2, n2)).copy_from(&ss.a);
        ab.view_mut((0, n2), (n2, N_INPUTS)).copy_from(&ss.b);
        OutputRates {
            ab,
            xd: DVector::zeros(n2),
            xdd: DVector::zeros(n2),
            z: vec![0.0; n2 + 2 * N_INPUTS],
            work: Vec::new(),
        }
    }

    /// out = A·x + B·u.
    fn rate(ab: &DMatrix<f64>, x: &[f64], u: &[f64; N_INPUTS], out: &mut DVector<f64>) {
        let n2 = x.len();
        out.gemv(
            1.0,
            &ab.columns(0, n2),
            &DVectorView::from_slice(x, n2),
            0.0,
        );
        for (j, &uj) in u.iter().enumerate() {
            if uj != 0.0 {
                out.axpy(uj, &ab.column(n2 + j), 1.0);
            }
        }
    }

    /// The first (`order` 1) or second (`order` 2) time derivative of every output of the
    /// buffer, for the state `x` and the input jet (see the module docs).
    pub(crate) fn compute(
        &mut self,
        order: i32,
        x: &[f64],
        jet: &InputJet,
        dddu: &[f64; N_INPUTS],
        map: &SparseOutputs,
        out: &mut [f64; N_OUT],
    ) {
        let n2 = x.len();
        Self::rate(&self.ab, x, &jet.u, &mut self.xd);
        let (state, du, ddu) = if order == 1 {
            (&self.xd, jet.du, jet.ddu)
        } else {
            // ẍ = A ẋ + B u̇; u⃛: 0 for a given input (at most quadratic over a step), the
            // generator's own otherwise.
            Self::rate(&self.ab, self.xd.as_slice(), &jet.du, &mut self.xdd);
            (&self.xdd, jet.ddu, *dddu)
        };
        self.z[..n2].copy_from_slice(state.as_slice());
        self.z[n2..n2 + N_INPUTS].copy_from_slice(&du);
        self.z[n2 + N_INPUTS..].copy_from_slice(&ddu);
        // Sized on the first request (never in DoStep).
        self.work.resize(map.dense_len(), 0.0);
        map.apply(&self.z, out, &mut self.work);
    }
}
