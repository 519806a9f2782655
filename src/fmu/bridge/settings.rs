//! RailBridge's parameters as an instance holds them ([`Settings`]); its inputs with their
//! derivatives for the next step are the moving-load interface's [`Inputs`].

use super::variables::*;
use crate::bridge::{BridgeParams, MAX_MODES};
pub use crate::fmu::moving_loads::{check_n_loads, Inputs};
use crate::fmu::track::settings::preset;
use crate::fmu::track::variables::{DEFAULT_ELEMENTS_PER_BAY, TRACK_UIC60};
use crate::track::TrackParams;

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
    /// `approach`, `h_max`, `wheelset_mass`, `contact_stiffness` ([`LayerReal`] order).
    pub layer_reals: [f64; 4],
    /// `track_layer`: [`LAYER_OFF`], [`LAYER_ON`] or [`LAYER_WHEELS`].
    pub track_layer: i32,
    /// `track`: the track layer's preset.
    pub track: i32,
    /// `elements_per_bay` of the track layer.
    pub elements_per_bay: i32,
}

/// The track layer's parameters, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerSettings {
    /// The track (its length is laid by [`crate::bridge::track_on_span::TrackOnSpan::laid`]).
    pub track: TrackParams,
    /// Track beyond each abutment, m.
    pub approach: f64,
    /// The largest internal step, s.
    pub h_max: f64,
    /// `track_layer` = 2: the wheelsets' mass m_w (kg) and contact stiffness k_H (N/m).
    pub wheels: Option<(f64, f64)>,
}

impl Default for Settings {
    fn default() -> Self {
        let p = BridgeParams::default();
        Settings {
            reals: RealParam::ALL.map(|r| r.get(&p)),
            n_modes: p.n_modes as i32,
            n_loads: DEFAULT_N_LOADS as i32,
            layer_reals: LayerReal::ALL.map(LayerReal::default_value),
            track_layer: DEFAULT_TRACK_LAYER,
            track: TRACK_UIC60,
            elements_per_bay: DEFAULT_ELEMENTS_PER_BAY,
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

    /// The track layer's parameters, checked (the message names the variable); `None` with
    /// `track_layer` = 0.
    pub fn layer(&self) -> Result<Option<LayerSettings>, String> {
        match self.track_layer {
            LAYER_OFF => return Ok(None),
            LAYER_ON | LAYER_WHEELS => {}
            t => return Err(track_layer_invalid(t)),
        }
        let track = preset(self.track, self.elements_per_bay)?;
        let approach = self.layer_reals[LayerReal::Approach as usize];
        let h_max = self.layer_reals[LayerReal::HMax as usize];
        if !(approach.is_finite() && (0.0..=1e4).contains(&approach)) {
            return Err(format!(
                "invalid parameter approach = {approach}: the track beyond each abutment must \
                 be between 0 and 10 km"
            ));
        }
        if !(h_max.is_finite() && h_max > 0.0) {
            return Err(format!(
                "invalid parameter h_max = {h_max}: the internal step must be a positive \
                 number of seconds"
            ));
        }
        let wheels = if self.track_layer == LAYER_WHEELS {
            let m_w = self.layer_reals[LayerReal::WheelsetMass as usize];
            let k_h = self.layer_reals[LayerReal::ContactStiffness as usize];
            for (name, v) in [("wheelset_mass", m_w), ("contact_stiffness", k_h)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(format!(
                        "invalid parameter {name} = {v}: must be a positive finite number"
                    ));
                }
            }
            Some((m_w, k_h))
        } else {
            None
        };
        Ok(Some(LayerSettings {
            track,
            approach,
            h_max,
            wheels,
        }))
    }

    /// Feeds the settings' serialized bytes (the parameter block of an FMU state) to `f`.
    pub fn visit_bytes(&self, f: &mut dyn FnMut(&[u8])) {
        for v in self.reals {
            f(&v.to_le_bytes());
        }
        f(&self.n_modes.to_le_bytes());
        f(&self.n_loads.to_le_bytes());
        for v in self.layer_reals {
            f(&v.to_le_bytes());
        }
        for i in [self.track_layer, self.track, self.elements_per_bay] {
            f(&i.to_le_bytes());
        }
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
        for r in LayerReal::ALL {
            let (a, b) = (self.layer_reals[r as usize], other.layer_reals[r as usize]);
            if a.to_bits() != b.to_bits() {
                return format!("{} = {a} vs {b}", r.name());
            }
        }
        for (name, a, b) in [
            ("n_modes", self.n_modes, other.n_modes),
            ("n_loads", self.n_loads, other.n_loads),
            ("track_layer", self.track_layer, other.track_layer),
            ("track", self.track, other.track),
            (
                "elements_per_bay",
                self.elements_per_bay,
                other.elements_per_bay,
            ),
        ] {
            if a != b {
                return format!("{name} = {a} vs {b}");
            }
        }
        String::new()
    }
}

/// The message for an invalid `track_layer`.
pub fn track_layer_invalid(t: i32) -> String {
    format!(
        "invalid parameter track_layer = {t}: 0 (the loads on the deck), 1 (the ballasted \
         track on the deck and the approaches) or 2 (that track carrying the wheelsets)"
    )
}
