//! RailVehicle's parameters as an instance holds them ([`Settings`]: what the model is built
//! from, with its fingerprint) and its Real inputs with their derivatives for the next step
//! ([`Inputs`]).

use super::variables::{defaults, equipment_code, IntParam};
use crate::model::N_INPUTS;
use crate::params::{Params, PARAMS};
use std::ffi::CString;

/// Every parameter of the FMU (what the model is built from). Integers are kept as set, and
/// checked when the model is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The [`PARAMS`] constants (`bending_modes` and `equipment` here are ignored: the Integer
    /// parameters below are used).
    pub params: Params,
    /// `speed`, m/s.
    pub speed: f64,
    /// `generator.f_min`, Hz.
    pub f_min: f64,
    /// `generator.f_max`, Hz.
    pub f_max: f64,
    /// `x_start`, m.
    pub x_start: f64,
    /// The Integer parameters, [`IntParam`] order.
    pub ints: [i32; 6],
    /// `spectrum`.
    pub spectrum: CString,
}

impl Default for Settings {
    fn default() -> Self {
        let params = Params::default();
        let mut ints = [0; 6];
        ints[IntParam::TrackModel as usize] = defaults::TRACK_MODEL;
        ints[IntParam::IrregularitySource as usize] = defaults::IRREGULARITY_SOURCE;
        ints[IntParam::BendingModes as usize] = params.bending_modes as i32;
        ints[IntParam::Equipment as usize] = equipment_code(params.equipment);
        ints[IntParam::Seed as usize] = defaults::SEED;
        ints[IntParam::GeneratorLines as usize] = defaults::LINES;
        Settings {
            params,
            speed: defaults::SPEED,
            f_min: defaults::F_MIN,
            f_max: defaults::F_MAX,
            x_start: defaults::X_START,
            ints,
            spectrum: CString::new(defaults::SPECTRUM).expect("no NUL in the default spectrum"),
        }
    }
}

impl Settings {
    /// Number of Real parameters in the serialized layout: [`PARAMS`], then speed, f_min,
    /// f_max, x_start.
    pub const N_REAL: usize = PARAMS.len() + 4;

    /// The Real parameters in serialized order (no allocation).
    pub fn real(&self, i: usize) -> f64 {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].get(&self.params),
            Some(0) => self.speed,
            Some(1) => self.f_min,
            Some(2) => self.f_max,
            Some(_) => self.x_start,
        }
    }

    /// Sets a Real parameter by serialized index.
    pub fn set_real(&mut self, i: usize, v: f64) {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].set(&mut self.params, v),
            Some(0) => self.speed = v,
            Some(1) => self.f_min = v,
            Some(2) => self.f_max = v,
            Some(_) => self.x_start = v,
        }
    }

    pub(super) fn real_name(i: usize) -> &'static str {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].name,
            Some(0) => "speed",
            Some(1) => "generator.f_min",
            Some(2) => "generator.f_max",
            Some(_) => "x_start",
        }
    }

    /// Feeds the settings' serialized bytes (the parameter block of an FMU state) to `f`.
    pub fn visit_bytes(&self, f: &mut dyn FnMut(&[u8])) {
        f(&(Self::N_REAL as u32).to_le_bytes());
        for i in 0..Self::N_REAL {
            f(&self.real(i).to_le_bytes());
        }
        f(&(self.ints.len() as u32).to_le_bytes());
        for v in self.ints {
            f(&v.to_le_bytes());
        }
        let s = self.spectrum.as_bytes();
        f(&(s.len() as u32).to_le_bytes());
        f(s);
    }

    /// FNV-1a (64 bit) of [`Settings::visit_bytes`]: equal settings, equal fingerprints.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::fmu::state_bytes::Fnv1a::new();
        self.visit_bytes(&mut |b| h.write(b));
        h.finish()
    }

    /// Names the first parameter that differs (for error messages).
    pub fn first_difference(&self, other: &Settings) -> String {
        for i in 0..Self::N_REAL {
            let (a, b) = (self.real(i), other.real(i));
            if a.to_bits() != b.to_bits() {
                return format!("{} = {a} vs {b}", Self::real_name(i));
            }
        }
        for (k, ip) in IntParam::ALL.iter().enumerate() {
            if self.ints[k] != other.ints[k] {
                return format!("{} = {} vs {}", int_name(*ip), self.ints[k], other.ints[k]);
            }
        }
        format!(
            "spectrum = {:?} vs {:?}",
            self.spectrum.to_string_lossy(),
            other.spectrum.to_string_lossy()
        )
    }
}

fn int_name(ip: IntParam) -> &'static str {
    match ip {
        IntParam::TrackModel => "track_model",
        IntParam::IrregularitySource => "irregularity_source",
        IntParam::BendingModes => "bending_modes",
        IntParam::Equipment => "equipment",
        IntParam::Seed => "seed",
        IntParam::GeneratorLines => "generator.lines",
    }
}

/// The Real inputs and the derivatives given for the next step (reset to 0 after each step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// `eta[j]`, m.
    pub eta: [f64; N_INPUTS],
    /// dη_j/dt for the next step, m/s.
    pub eta_der: [f64; N_INPUTS],
    /// `rail_z[j]`, m.
    pub rail_z: [f64; N_INPUTS],
    /// d rail_z_j/dt for the next step, m/s.
    pub rail_z_der: [f64; N_INPUTS],
    /// d²η_j/dt² for the next step, m/s² (order 2).
    pub eta_der2: [f64; N_INPUTS],
    /// d² rail_z_j/dt² for the next step, m/s² (order 2).
    pub rail_z_der2: [f64; N_INPUTS],
    /// `eta_rate[j]`, m/s (Model Exchange's rate of `eta[j]`).
    pub eta_rate: [f64; N_INPUTS],
}
