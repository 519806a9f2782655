//! RailBridge's parameters as an instance holds them ([`Settings`]); its inputs with their
//! derivatives for the next step are the moving-load interface's [`Inputs`].

use super::variables::*;
use crate::bridge::{BridgeParams, MAX_MODES};
pub use crate::fmu::moving_loads::{check_n_loads, Inputs};

/// Every parameter of the FMU. `n_modes` and `n_loads` are kept as set and checked when the
/// model is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// `L`, `EI`, `mu`, `zeta` ([`RealParam`] order).
    pub reals: [f64; 4],
    /// `n_modes`.
    pub n_modes: i32,
    /// `n_loads`: the number of active loads, 1 … [`crate::bridge::MAX_LOADS`].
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
