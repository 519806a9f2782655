//! The output signals of a built model ([`output_signals`]) and its output map as the step
//! kernel uses it: `SparseOutputs` (copies of
//! state entries, zeros, and the rows of one dense matrix) and the fixed lengths of the map and
//! gather buffers.

use super::variables::{COORDS, N_OUT};
use crate::linear::statespace::{ColumnMajor, OutputMap, Signal};
use crate::model::{CarbodyPoint, ElementKind, Model, TrackModel, N_INPUTS};
use nalgebra::DMatrix;

/// Length of each of [`Simulation::maps`]: the 2n state entries (n ≤ every coordinate of every
/// model), at most N_OUT dense rows, 2·4 input values and a 0 fit, and u8 indices cover it.
pub(super) const MAP_LEN: usize = 256;

/// Length of the output gathers: 128 entries, so that an index below 0x80 (the fast path's
/// output codes) needs no bounds check.
pub(super) const GATHER_LEN: usize = 128;
const _: () = assert!(N_OUT < GATHER_LEN);
/// The outputs in their own order (the gather of the instance's `outputs`).
pub(super) const IN_ORDER: [u8; GATHER_LEN] = {
    let mut g = [0u8; GATHER_LEN];
    let mut i = 0;
    while i < N_OUT {
        g[i] = i as u8;
        i += 1;
    }
    g
};
const _: () = assert!(2 * COORDS.len() + N_OUT + 2 * N_INPUTS < MAP_LEN);

/// The output map y = C_x x + D_u u + D_u̇ u̇ over z = [x; u; u̇]: most outputs are one entry
/// 1 of z (displacements, velocities on the elastic track): copies; some are 0 (coordinates
/// the track model lacks); the others (carbody accelerations, contact forces, velocities on
/// the rigid track) are the rows of one dense matrix, multiplied by the state kernel's
/// column-wise fused multiply–adds.
pub(crate) struct SparseOutputs {
    /// (output, column in z): y = z[column].
    pub(super) copies: Vec<(usize, usize)>,
    /// Outputs without entries (0).
    pub(super) zeros: Vec<usize>,
    /// The outputs computed by `dense`, in its row order.
    pub(super) dense_rows: Vec<usize>,
    /// Those rows of [C | D_u | D_u̇] (the step computes them with the state,
    /// [`Discrete::with_outputs`]).
    pub(super) dense_m: DMatrix<f64>,
    pub(super) dense: ColumnMajor,
}

impl SparseOutputs {
    pub(super) fn new(out: &OutputMap) -> Self {
        let (n_rows, nx) = out.cx.shape();
        let mut copies = Vec::new();
        let mut zeros = Vec::new();
        let mut dense_rows = Vec::new();
        let z_row = |i: usize, c: usize| out.z_entry(i, c);
        let nz = nx + 2 * N_INPUTS;
        for i in 0..n_rows {
            let entries: Vec<(usize, f64)> = (0..nz)
                .map(|c| (c, z_row(i, c)))
                .filter(|&(_, v)| v != 0.0)
                .collect();
            match entries[..] {
                [] => zeros.push(i),
                [(c, 1.0)] => copies.push((i, c)),
                _ => dense_rows.push(i),
            }
        }
        let m = DMatrix::from_fn(dense_rows.len(), nz, |r, c| z_row(dense_rows[r], c));
        SparseOutputs {
            copies,
            zeros,
            dense: ColumnMajor::new(&m),
            dense_m: m,
            dense_rows,
        }
    }

    /// Where each output is in a [`Simulation::maps`] buffer (2n = `nx` state entries, the dense
    /// rows, u, u̇, 0).
    pub(super) fn gather(&self, nx: usize) -> Result<[u8; GATHER_LEN], String> {
        let p = self.dense_rows.len();
        let zero = nx + p + 2 * N_INPUTS;
        let mut g = [zero; N_OUT];
        for &(i, c) in &self.copies {
            // z = [x; u; u̇]: x in front, the inputs after the dense rows.
            g[i] = if c < nx { c } else { c + p };
        }
        for (r, &i) in self.dense_rows.iter().enumerate() {
            g[i] = nx + r;
        }
        let mut out = [0u8; GATHER_LEN];
        for (o, v) in out.iter_mut().zip(g) {
            // u8 indices into a MAP_LEN = 256 buffer: the gather needs no bounds checks.
            *o = u8::try_from(v).map_err(|_| "internal: output map too large".to_string())?;
        }
        Ok(out)
    }

    /// The number of dense rows (the length of [`SparseOutputs::apply`]'s `work`).
    pub(crate) fn dense_len(&self) -> usize {
        self.dense_rows.len()
    }

    /// y = S·z into `y` (every output written; no allocation); `work` has one entry per
    /// dense row.
    pub(crate) fn apply(&self, z: &[f64], y: &mut [f64], work: &mut [f64]) {
        for &i in &self.zeros {
            y[i] = 0.0;
        }
        for &(i, c) in &self.copies {
            y[i] = z[c];
        }
        self.dense.mul(z, work);
        for (&i, &v) in self.dense_rows.iter().zip(work.iter()) {
            y[i] = v;
        }
    }
}

/// The FMU's [`N_OUT`] output signals of a built model, in output-buffer order: the three
/// carbody accelerations, the four contact (rigid track: primary suspension) forces, then the
/// displacement and the velocity of every coordinate of [`COORDS`] (rows of zeros for those
/// the model does not have). The one list the instance's output map and the examples that
/// reproduce it are built from.
pub fn output_signals(model: &Model, track: TrackModel) -> Result<Vec<Signal>, String> {
    let n = model.dof();
    let mut signals = Vec::with_capacity(N_OUT);
    for point in [
        CarbodyPoint::Centre,
        CarbodyPoint::Bogie1,
        CarbodyPoint::Bogie2,
    ] {
        signals.push(Signal::Acceleration(model.carbody_row(point)));
    }
    for j in 0..N_INPUTS {
        let kind = if track.has_wheelsets() {
            ElementKind::Contact(j)
        } else {
            ElementKind::PrimaryVertical(j)
        };
        let e = model
            .element(kind)
            .ok_or_else(|| format!("internal: the model has no element {kind:?}"))?;
        // The element force k·Δ + c·Δ̇ is positive in extension; report compression.
        signals.push(Signal::compression_of(e, n));
    }
    let unit_row = |c| {
        let mut r = vec![0.0; n];
        if let Some(i) = model.index(c) {
            r[i] = 1.0;
        }
        r
    };
    for c in COORDS {
        signals.push(Signal::Displacement(unit_row(c)));
    }
    for c in COORDS {
        signals.push(Signal::Velocity(unit_row(c)));
    }
    debug_assert_eq!(signals.len(), N_OUT);
    Ok(signals)
}
