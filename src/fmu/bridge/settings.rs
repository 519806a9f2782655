//! RailBridge's parameters as an instance holds them ([`Settings`]) and its inputs with their
//! derivatives for the next step ([`Inputs`]), for all loads.

use super::variables::*;
use crate::bridge::{BridgeParams, MAX_LOADS, MAX_MODES};

/// Every parameter of the FMU. `n_modes` and `n_loads` are kept as set and checked when the
/// model is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// `L`, `EI`, `mu`, `zeta` ([`RealParam`] order).
    pub reals: [f64; 4],
    /// `n_modes`.
    pub n_modes: i32,
    /// `n_loads`: the number of active loads, 1 … [`MAX_LOADS`].
    pub n_loads: i32,
}

impl Default for Settings {
    fn default() -> Self {
        let p = BridgeParams::default();
        Settings {
            reals: RealParam::ALL.map(|r| r.get(&p)),
            n_modes: p.n_modes as i32,
            n_loads: DEFAULT_N_LOADS as i32,
        }
    }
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

impl Settings {
    /// The library's parameters, validated (the message names the variable).
    pub fn params(&self) -> Result<BridgeParams, String> {
        let n_modes = usize::try_from(self.n_modes)
            .ok()
            .filter(|n| (1..=MAX_MODES).contains(n))
            .ok_or_else(|| {
                format!(
                    "invalid parameter n_modes = {}: the number of bridge modes must be between \
                     1 and {MAX_MODES}",
                    self.n_modes
                )
            })?;
        let mut p = BridgeParams {
            n_modes,
            ..BridgeParams::default()
        };
        for r in RealParam::ALL {
            r.set(&mut p, self.reals[r as usize]);
        }
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }

    /// Feeds the settings' serialized bytes (the parameter block of an FMU state) to `f`.
    pub fn visit_bytes(&self, f: &mut dyn FnMut(&[u8])) {
        for v in self.reals {
            f(&v.to_le_bytes());
        }
        f(&self.n_modes.to_le_bytes());
        f(&self.n_loads.to_le_bytes());
    }

    /// FNV-1a (64 bit) of [`Settings::visit_bytes`].
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::fmu::state_bytes::Fnv1a::new();
        self.visit_bytes(&mut |b| h.write(b));
        h.finish()
    }

    /// Names the first parameter that differs (for error messages).
    pub fn first_difference(&self, other: &Settings) -> String {
        for r in RealParam::ALL {
            let (a, b) = (self.reals[r as usize], other.reals[r as usize]);
            if a.to_bits() != b.to_bits() {
                return format!("{} = {a} vs {b}", r.name());
            }
        }
        if self.n_modes != other.n_modes {
            return format!("n_modes = {} vs {}", self.n_modes, other.n_modes);
        }
        format!("n_loads = {} vs {}", self.n_loads, other.n_loads)
    }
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
    pub(super) fn clear_derivatives(&mut self, r: std::ops::Range<usize>) {
        self.force_der[r.clone()].fill(0.0);
        self.x_der[r.clone()].fill(0.0);
        self.force_der2[r.clone()].fill(0.0);
        self.x_der2[r].fill(0.0);
    }
}
