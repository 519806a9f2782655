//! RailVehicle's FMU states: the snapshot behind an `FMUstate` pointer
//! ([`crate::fmu::state::StateData::Vehicle`]), and its serialized form.
//!
//! A snapshot holds everything that determines the instance's future: the call-sequence
//! state, every parameter (restoring a state adopts them and rebuilds the model if they
//! differ from the instance's), the start time and time, the inputs and their derivatives for the next step,
//! the state vector x = [q; q̇ − M⁻¹C_u u], the output buffer and the `contact_lost` flags
//! (their onset is reported once, so they are state), and the input jet the outputs were
//! computed with (their derivatives, `GetRealOutputDerivatives`, need it). The internal
//! generator is a pure function of the parameters and the time, so its "position" is the time.
//!
//! # Serialized layout (format version 4, all numbers little-endian)
//!
//! Version 2 (issue 6) added `x_start`, the inputs `rail_z` and the `contact_lost` flags;
//! version 3 (issue 11) the input jet of the outputs; version 4 (issue 12, Model Exchange) the
//! inputs `eta_rate` and the Model-Exchange call-sequence states. Older blobs are refused with
//! a message.
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `RVFMUST\0` |
//! | 8 | 4 | format version (u32) = 4 |
//! | 12 | 4 | reserved (u32) = 0 |
//! | 16 | 8 | total length in bytes, checksum included (u64) |
//! | 24 | 8 | FNV-1a 64 of the GUID (u64) |
//! | 32 | 8 | parameter fingerprint: FNV-1a 64 of the parameter block (u64) |
//! | 40 | 4 | call-sequence state: 1 Instantiated, 2 InitializationMode, 3 StepMode, 4 Terminated, 5 Error, 7 EventMode, 8 ContinuousTimeMode (u32) |
//! | 44 | … | parameter block: n_real (u32), n_real × f64 (`PARAMS` order, then speed, generator.f_min, generator.f_max, x_start); n_int (u32) = 6, 6 × i32 (track_model, irregularity_source, bending_modes, equipment, seed, generator.lines); spectrum length (u32), UTF-8 bytes |
//! | | 8 + 8 | start time, time (f64) |
//! | | 7 × 4 × 8 | inputs eta[1..4], their first and second derivatives for the next step, rail_z[1..4], their first and second derivatives, eta_rate[1..4] (f64) |
//! | | 4 + 8·n_x | n_x (u32), state vector x (f64) |
//! | | 4 + 8·n_out | n_out (u32) = 55, output buffer in value-reference order (f64) |
//! | | 4 × 1 | contact_lost[1..4] (u8: 0 or 1) |
//! | | 3 × 4 × 8 | the input jet of the outputs: u[1..4], u̇[1..4], ü[1..4] (f64) |
//! | end − 4 | 4 | CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of all bytes before it |
//!
//! A blob is refused, with a message saying why, when it is shorter than its header or its
//! stated length, has another magic, format version or GUID hash, fails its checksum, has
//! parameter-table sizes of another build, or an inconsistent fingerprint.

use super::rates::InputJet;
use super::settings::{Inputs, Settings};
use super::variables::N_OUT;
use super::GUID;
use crate::fmu::base::Mode;
use crate::fmu::state_bytes::{fnv1a, Envelope};
use crate::model::N_INPUTS;
use std::ffi::CString;

/// First bytes of a serialized FMU state.
pub const MAGIC: [u8; 8] = *b"RVFMUST\0";
/// Version of the serialized layout.
pub const FORMAT_VERSION: u32 = 4;
/// The frame of a RailVehicle blob.
const ENVELOPE: Envelope = Envelope {
    magic: MAGIC,
    version: FORMAT_VERSION,
    guid: GUID,
    model: "RailVehicle",
};
/// Largest state vector accepted from a blob (2 × degrees of freedom).
const MAX_STATES: usize = 256;

/// The GUID hash written into every blob.
pub fn guid_hash() -> u64 {
    crate::fmu::state_bytes::guid_hash(GUID)
}

/// A saved RailVehicle state.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Call-sequence state.
    pub(crate) machine: Mode,
    /// Every parameter.
    pub(crate) settings: Settings,
    /// [`Settings::fingerprint`] of `settings`.
    pub(crate) fingerprint: u64,
    /// Start time, s.
    pub(crate) start_time: f64,
    /// Time, s.
    pub(crate) time: f64,
    /// Inputs and their derivatives for the next step.
    pub(crate) io: Inputs,
    /// State vector (empty before initialisation).
    pub(crate) x: Vec<f64>,
    /// Output buffer.
    pub(crate) outputs: [f64; N_OUT],
    /// `contact_lost[j]`.
    pub(crate) contact_lost: [bool; N_INPUTS],
    /// The input jet the outputs were computed with (0 without a model).
    pub(crate) last: InputJet,
}

impl Snapshot {
    /// An empty snapshot (to be filled by the instance).
    pub fn empty() -> Self {
        Snapshot {
            machine: Mode::Instantiated,
            settings: Settings::default(),
            fingerprint: 0,
            start_time: 0.0,
            time: 0.0,
            io: Inputs::default(),
            x: Vec::new(),
            outputs: [0.0; N_OUT],
            contact_lost: [false; N_INPUTS],
            last: InputJet::default(),
        }
    }

    /// Size of the serialized form, bytes.
    pub fn serialized_size(&self) -> usize {
        let mut settings = 0usize;
        self.settings.visit_bytes(&mut |b| settings += b.len());
        Envelope::OVERHEAD
            + settings
            + 16
            + 7 * 8 * N_INPUTS
            + 4
            + 8 * self.x.len()
            + 4
            + 8 * N_OUT
            + N_INPUTS
            + 3 * 8 * N_INPUTS
    }

    /// Writes the serialized form into `out` (exactly [`Snapshot::serialized_size`] bytes).
    pub fn serialize_into(&self, out: &mut Vec<u8>) {
        let total = self.serialized_size();
        ENVELOPE.begin(out, total, self.fingerprint, self.machine);
        self.settings.visit_bytes(&mut |b| out.extend_from_slice(b));
        for v in [self.start_time, self.time] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let io = &self.io;
        for v in io
            .eta
            .iter()
            .chain(&io.eta_der)
            .chain(&io.eta_der2)
            .chain(&io.rail_z)
            .chain(&io.rail_z_der)
            .chain(&io.rail_z_der2)
            .chain(&io.eta_rate)
        {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&(self.x.len() as u32).to_le_bytes());
        for v in &self.x {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&(N_OUT as u32).to_le_bytes());
        for v in &self.outputs {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for &b in &self.contact_lost {
            out.push(u8::from(b));
        }
        let jet = &self.last;
        for v in jet.u.iter().chain(&jet.du).chain(&jet.ddu) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        Envelope::finish(out);
        debug_assert_eq!(out.len(), total);
    }

    /// Parses a serialized FMU state, checking everything the layout allows to check.
    pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, String> {
        let (header, mut r) = ENVELOPE.open(bytes)?;
        let (fingerprint, machine) = (header.fingerprint, header.machine);

        let settings_start = r.pos;
        let mut settings = Settings::default();
        let n_real = r.u32()? as usize;
        if n_real != Settings::N_REAL {
            return Err(format!(
                "the serialized FMU state has {n_real} Real parameters, this FMU {}: it was written by another version",
                Settings::N_REAL
            ));
        }
        for i in 0..n_real {
            settings.set_real(i, r.f64()?);
        }
        let n_int = r.u32()? as usize;
        if n_int != settings.ints.len() {
            return Err(format!(
                "the serialized FMU state has {n_int} Integer parameters, this FMU {}",
                settings.ints.len()
            ));
        }
        for k in 0..n_int {
            settings.ints[k] = r.i32()?;
        }
        let len = r.u32()? as usize;
        let spectrum = r.take(len)?;
        if std::str::from_utf8(spectrum).is_err() {
            return Err("the serialized FMU state's spectrum name is not UTF-8".into());
        }
        settings.spectrum = CString::new(spectrum)
            .map_err(|_| "the serialized FMU state's spectrum name contains NUL".to_string())?;
        if fnv1a(r.read_since(settings_start)) != fingerprint
            || settings.fingerprint() != fingerprint
        {
            return Err(
                "the serialized FMU state's parameter fingerprint does not match its parameters"
                    .into(),
            );
        }
        let start_time = r.f64()?;
        let time = r.f64()?;
        let mut io = Inputs::default();
        for v in io
            .eta
            .iter_mut()
            .chain(io.eta_der.iter_mut())
            .chain(io.eta_der2.iter_mut())
            .chain(io.rail_z.iter_mut())
            .chain(io.rail_z_der.iter_mut())
            .chain(io.rail_z_der2.iter_mut())
            .chain(io.eta_rate.iter_mut())
        {
            *v = r.f64()?;
        }
        let n_x = r.u32()? as usize;
        if n_x > MAX_STATES {
            return Err(format!(
                "the serialized FMU state has {n_x} state variables (at most {MAX_STATES})"
            ));
        }
        let mut x = Vec::with_capacity(n_x);
        for _ in 0..n_x {
            x.push(r.f64()?);
        }
        let n_out = r.u32()? as usize;
        if n_out != N_OUT {
            return Err(format!(
                "the serialized FMU state has {n_out} outputs, this FMU {N_OUT}"
            ));
        }
        let mut outputs = [0.0; N_OUT];
        for v in outputs.iter_mut() {
            *v = r.f64()?;
        }
        let mut contact_lost = [false; N_INPUTS];
        for c in contact_lost.iter_mut() {
            *c = match r.take(1)?[0] {
                0 => false,
                1 => true,
                b => {
                    return Err(format!(
                        "the serialized FMU state has an invalid contact_lost flag {b}"
                    ))
                }
            };
        }
        let mut last = InputJet::default();
        for v in last
            .u
            .iter_mut()
            .chain(last.du.iter_mut())
            .chain(last.ddu.iter_mut())
        {
            *v = r.f64()?;
        }
        r.finish()?;
        Ok(Snapshot {
            machine,
            settings,
            fingerprint,
            start_time,
            time,
            io,
            x,
            outputs,
            contact_lost,
            last,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_of_an_empty_snapshot() {
        let mut s = Snapshot::empty();
        s.fingerprint = s.settings.fingerprint();
        s.x = vec![1.0, -2.0, 3.5];
        s.outputs[5] = 7.0;
        let mut blob = Vec::new();
        s.serialize_into(&mut blob);
        assert_eq!(blob.len(), s.serialized_size());
        let back = Snapshot::deserialize(&blob).unwrap();
        assert_eq!(back.x, s.x);
        assert_eq!(back.outputs, s.outputs);
        assert_eq!(back.settings, s.settings);
        // Every truncation and every single-bit flip is refused.
        for n in 0..blob.len() {
            assert!(
                Snapshot::deserialize(&blob[..n]).is_err(),
                "truncated to {n}"
            );
        }
        for i in 0..blob.len() {
            let mut c = blob.clone();
            c[i] ^= 0x10;
            assert!(Snapshot::deserialize(&c).is_err(), "flip at {i}");
        }
    }
}
