//! RailTrack's parameters as an instance holds them ([`Settings`]), and the track they build
//! ([`Settings::params`]).

use super::variables::*;
use crate::fmu::moving_loads::check_n_loads;
use crate::track::{SupportVariation, TrackParams};

/// Every parameter of the FMU, kept as set and checked when the track is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The Real parameters ([`RealParam`] order).
    pub reals: [f64; 9],
    /// `track`: [`TRACK_UIC60`] or [`TRACK_TTB2D`].
    pub track: i32,
    /// `n_loads`: the number of active loads.
    pub n_loads: i32,
    /// `elements_per_bay`.
    pub elements_per_bay: i32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            reals: RealParam::ALL.map(RealParam::default_value),
            track: TRACK_UIC60,
            n_loads: DEFAULT_N_LOADS as i32,
            elements_per_bay: DEFAULT_ELEMENTS_PER_BAY,
        }
    }
}

/// The track of the preset `track` ([`TRACK_UIC60`] or [`TRACK_TTB2D`]) with
/// `elements_per_bay` rail elements per bay (1 … 64), or the message naming the parameter
/// out of range (RailTrack's and RailBridge's track layer's `track`).
pub fn preset(track: i32, elements_per_bay: i32) -> Result<TrackParams, String> {
    let base = match track {
        TRACK_UIC60 => TrackParams::uic60_zhai().both_rails(),
        TRACK_TTB2D => TrackParams::ttb2d_zhai(),
        t => {
            return Err(format!(
                "invalid parameter track = {t}: 1 (UIC60 on concrete monoblock sleepers) or 2 \
                 (TTB-2D's track)"
            ))
        }
    };
    let epb = usize::try_from(elements_per_bay)
        .ok()
        .filter(|n| (1..=64).contains(n))
        .ok_or_else(|| {
            format!("invalid parameter elements_per_bay = {elements_per_bay}: between 1 and 64")
        })?;
    Ok(TrackParams {
        elements_per_bay: epb,
        ..base
    })
}

impl Settings {
    /// A Real parameter.
    pub fn real(&self, r: RealParam) -> f64 {
        self.reals[r as usize]
    }

    /// The track's parameters with its support variations, validated (the message names the
    /// variable), and the largest internal step.
    pub fn params(&self) -> Result<(TrackParams, f64), String> {
        check_n_loads(self.n_loads)?;
        let base = preset(self.track, self.elements_per_bay)?;
        let h_max = self.real(RealParam::HMax);
        if !(h_max.is_finite() && h_max > 0.0) {
            return Err(format!(
                "invalid parameter h_max = {h_max}: the internal step must be a positive \
                 number of seconds"
            ));
        }
        let mut variations = Vec::new();
        if self.real(RealParam::TransitionFactor) != 1.0 {
            variations.push(SupportVariation::Transition {
                x: self.real(RealParam::TransitionX),
                length: self.real(RealParam::TransitionLength),
                factor: self.real(RealParam::TransitionFactor),
            });
        }
        if self.real(RealParam::SoftSpotFactor) != 1.0 {
            variations.push(SupportVariation::SoftSpot {
                x: self.real(RealParam::SoftSpotX),
                length: self.real(RealParam::SoftSpotLength),
                factor: self.real(RealParam::SoftSpotFactor),
            });
        }
        let hanging = self.real(RealParam::HangingSleeperX);
        if hanging >= 0.0 {
            variations.push(SupportVariation::HangingSleeper { x: hanging });
        }
        let p = TrackParams {
            length: self.real(RealParam::Length),
            variations,
            ..base
        };
        p.validate().map_err(|e| e.to_string())?;
        Ok((p, h_max))
    }

    /// Feeds the settings' serialized bytes (the parameter block of an FMU state) to `f`.
    pub fn visit_bytes(&self, f: &mut dyn FnMut(&[u8])) {
        for v in self.reals {
            f(&v.to_le_bytes());
        }
        for i in [self.track, self.n_loads, self.elements_per_bay] {
            f(&i.to_le_bytes());
        }
    }

    /// FNV-1a (64 bit) of [`Settings::visit_bytes`].
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::fmu::state_bytes::Fnv1a::new();
        self.visit_bytes(&mut |b| h.write(b));
        h.finish()
    }

    /// Names the first parameter that differs (for messages).
    pub fn first_difference(&self, other: &Settings) -> String {
        for r in RealParam::ALL {
            let (a, b) = (self.real(r), other.real(r));
            if a.to_bits() != b.to_bits() {
                return format!("{} = {a} vs {b}", r.name());
            }
        }
        for (name, a, b) in [
            ("track", self.track, other.track),
            ("n_loads", self.n_loads, other.n_loads),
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
