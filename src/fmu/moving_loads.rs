//! The moving-load interface that RailBridge and RailTrack share: up to [`MAX_LOADS`] loads,
//! each an input `force[j]` (downward, N) at an input position `x_load[j]` (m), answered by
//! the output `rail_z[j]` (m, upward) under it. Here: the inputs with their derivatives for
//! the next step ([`Inputs`]), the check of `n_loads`, and the FMI 3.0 `der(…)` inputs that
//! carry those derivatives ([`input_derivatives`]). The value references of the family are
//! the same in both models.

pub use crate::bridge::MAX_LOADS;
use crate::fmu::variable::InputDerivative;

/// First value reference of the inputs `force[j]` (`force[j]` is `VR_FORCE + j − 1`, j = 1 …
/// [`MAX_LOADS`]).
pub const VR_FORCE: u32 = 400;
/// First value reference of the inputs `x_load[j]`.
pub const VR_X_LOAD: u32 = 500;
/// First value reference of the outputs `rail_z[j]`.
pub const VR_RAIL_Z: u32 = 600;
/// Value reference of FMI 3.0's input `der(force)` (its elements 3000–3063).
pub const VR_DER_FORCE: u32 = 3000;
/// Value reference of FMI 3.0's input `der(x_load)` (3100–3163).
pub const VR_DER_X_LOAD: u32 = 3100;
/// Value reference of FMI 3.0's input `der(force,2)` (3200–3263).
pub const VR_DER2_FORCE: u32 = 3200;
/// Value reference of FMI 3.0's input `der(x_load,2)` (3300–3363).
pub const VR_DER2_X_LOAD: u32 = 3300;
/// Value reference of the Integer parameter `n_loads`.
pub const VR_N_LOADS: u32 = 2001;
/// Default of `n_loads`: one vehicle's four wheelsets.
pub const DEFAULT_N_LOADS: usize = crate::bridge::N_LOADS;

/// Which input of a load.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadInput {
    /// `force[j]`.
    Force,
    /// `x_load[j]`.
    X,
}

/// Checks a value of `n_loads` (the message names it).
pub fn check_n_loads(n_loads: i32) -> Result<usize, String> {
    usize::try_from(n_loads)
        .ok()
        .filter(|n| (1..=MAX_LOADS).contains(n))
        .ok_or_else(|| {
            format!(
                "invalid parameter n_loads = {n_loads}: the number of moving loads must be \
                 between 1 and {MAX_LOADS} (4 per coach, up to 16 coaches)"
            )
        })
}

/// The inputs and the derivatives given for the next step, for all [`MAX_LOADS`] loads
/// (those above `n_loads` are kept but act on nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// `force[j]`, N.
    pub force: [f64; MAX_LOADS],
    /// `x_load[j]`, m.
    pub x: [f64; MAX_LOADS],
    /// d force_j/dt for the next step, N/s.
    pub force_der: [f64; MAX_LOADS],
    /// d x_j/dt for the next step, m/s.
    pub x_der: [f64; MAX_LOADS],
    /// d² force_j/dt² for the next step, N/s².
    pub force_der2: [f64; MAX_LOADS],
    /// d² x_j/dt² for the next step, m/s².
    pub x_der2: [f64; MAX_LOADS],
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            force: [0.0; MAX_LOADS],
            x: [0.0; MAX_LOADS],
            force_der: [0.0; MAX_LOADS],
            x_der: [0.0; MAX_LOADS],
            force_der2: [0.0; MAX_LOADS],
            x_der2: [0.0; MAX_LOADS],
        }
    }
}

impl Inputs {
    /// Clears the input derivatives of the loads `r` (after a step: the active ones).
    pub fn clear_derivatives(&mut self, r: std::ops::Range<usize>) {
        self.force_der[r.clone()].fill(0.0);
        self.x_der[r.clone()].fill(0.0);
        self.force_der2[r.clone()].fill(0.0);
        self.x_der2[r].fill(0.0);
    }

    /// The derivative of order 1 or 2 of an input of load j, mutably (`None` for another
    /// order).
    pub fn derivative_mut(&mut self, which: LoadInput, j: usize, order: usize) -> Option<&mut f64> {
        match (which, order) {
            (LoadInput::Force, 1) => Some(&mut self.force_der[j]),
            (LoadInput::X, 1) => Some(&mut self.x_der[j]),
            (LoadInput::Force, 2) => Some(&mut self.force_der2[j]),
            (LoadInput::X, 2) => Some(&mut self.x_der2[j]),
            _ => None,
        }
    }

    /// Load j's position and force after τ of the step (the inputs' Taylor polynomial), and its
    /// speed then.
    pub fn at(&self, j: usize, tau: f64) -> (f64, f64, f64) {
        (
            self.x[j] + tau * self.x_der[j] + 0.5 * tau * tau * self.x_der2[j],
            self.force[j] + tau * self.force_der[j] + 0.5 * tau * tau * self.force_der2[j],
            self.x_der[j] + tau * self.x_der2[j],
        )
    }

    /// Every number, in the serialized order of the FMU states: force, x_load, their first
    /// and their second derivatives.
    pub fn values(&self) -> impl Iterator<Item = &f64> {
        self.force
            .iter()
            .chain(&self.x)
            .chain(&self.force_der)
            .chain(&self.x_der)
            .chain(&self.force_der2)
            .chain(&self.x_der2)
    }

    /// [`Inputs::values`], mutably (to read them back).
    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut f64> {
        self.force
            .iter_mut()
            .chain(self.x.iter_mut())
            .chain(self.force_der.iter_mut())
            .chain(self.x_der.iter_mut())
            .chain(self.force_der2.iter_mut())
            .chain(self.x_der2.iter_mut())
    }
}

/// FMI 3.0's `der(force)`, `der(x_load)` and their second orders, the inputs that carry
/// [`Inputs`]' derivatives.
pub fn input_derivatives() -> Vec<InputDerivative> {
    [
        (VR_DER_FORCE, "force", 1, "N/s"),
        (VR_DER_X_LOAD, "x_load", 1, "m/s"),
        (VR_DER2_FORCE, "force", 2, "N/s2"),
        (VR_DER2_X_LOAD, "x_load", 2, "m/s2"),
    ]
    .into_iter()
    .map(|(vr, input, order, unit)| InputDerivative {
        vr,
        input,
        order,
        unit,
    })
    .collect()
}
