//! RailTrack's FMU states: the snapshot behind an `FMUstate` pointer
//! ([`crate::fmu::state::StateData::Track`]), and its serialized form.
//!
//! A snapshot holds everything that determines the instance's future: the call-sequence
//! state, the parameters, the start time and time, the inputs with their derivatives for the
//! next step, the track's Newmark state (q, q̇, q̈), and the communication point's loads
//! (positions, speeds, accelerations the outputs are evaluated with, and `x_load` as set then).
//!
//! # Serialized layout (format version 1, all numbers little-endian)
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 44 | the envelope's header: magic `RTFMUST\0`, version, length, GUID hash, parameter fingerprint, call-sequence state ([`crate::fmu::state_bytes`]) |
//! | 44 | 84 | parameter block: the nine Real parameters (f64), track, n_loads, elements_per_bay (i32) |
//! | 128 | 8 + 8 | start time, time (f64) |
//! | 144 | 384 × 8 | force[1..64], x_load[1..64], their first and second derivatives for the next step (f64) |
//! | 3216 | 4 + 3 × 8·n | n (u32): track coordinates, 0 before initialisation; q, q̇, q̈ (f64) |
//! | | 256 × 8 | the point's load positions, speeds, accelerations, and x_load as set (f64) |
//! | end − 4 | 4 | CRC-32 (IEEE 802.3) of all bytes before it |

use super::settings::Settings;
use super::GUID;
use crate::fmu::base::Mode;
use crate::fmu::moving_loads::{Inputs, MAX_LOADS};
use crate::fmu::state_bytes::Envelope;

/// First bytes of a serialized RailTrack state.
pub const MAGIC: [u8; 8] = *b"RTFMUST\0";
/// Version of the serialized layout.
pub const FORMAT_VERSION: u32 = 1;
const ENVELOPE: Envelope = Envelope {
    magic: MAGIC,
    version: FORMAT_VERSION,
    guid: GUID,
    model: "RailTrack",
};
const SETTINGS: usize = 9 * 8 + 3 * 4;
/// A track of more coordinates than this is refused when parsed (the largest track the
/// parameters allow is far smaller).
const MAX_COORDINATES: usize = 1 << 24;

/// A saved RailTrack state.
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub(crate) machine: Mode,
    pub(crate) settings: Settings,
    pub(crate) start_time: f64,
    pub(crate) time: f64,
    pub(crate) io: Inputs,
    /// q, q̇, q̈ (empty before initialisation).
    pub(crate) state: [Vec<f64>; 3],
    /// The point's loads: positions, speeds, accelerations, `x_load` as set.
    pub(crate) point: [[f64; MAX_LOADS]; 4],
}

impl Snapshot {
    /// An empty snapshot (to be filled by the instance).
    pub fn empty() -> Self {
        Snapshot {
            machine: Mode::Instantiated,
            settings: Settings::default(),
            start_time: 0.0,
            time: 0.0,
            io: Inputs::default(),
            state: [Vec::new(), Vec::new(), Vec::new()],
            point: [[0.0; MAX_LOADS]; 4],
        }
    }

    /// Size of the serialized form, bytes.
    pub fn serialized_size(&self) -> usize {
        Envelope::OVERHEAD
            + SETTINGS
            + 16
            + 6 * MAX_LOADS * 8
            + 4
            + 3 * 8 * self.state[0].len()
            + 4 * MAX_LOADS * 8
    }

    /// Writes the serialized form into `out` (exactly [`Snapshot::serialized_size`] bytes).
    pub fn serialize_into(&self, out: &mut Vec<u8>) {
        let total = self.serialized_size();
        ENVELOPE.begin(out, total, self.settings.fingerprint(), self.machine);
        self.settings.visit_bytes(&mut |b| out.extend_from_slice(b));
        for v in [self.start_time, self.time].iter().chain(self.io.values()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let n = self.state[0].len();
        out.extend_from_slice(&(n as u32).to_le_bytes());
        for v in self
            .state
            .iter()
            .flat_map(|s| s.iter().chain(std::iter::repeat(&0.0)).take(n))
        {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.point.iter().flatten() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        Envelope::finish(out);
        debug_assert_eq!(out.len(), total);
    }

    /// Parses a serialized state, checking everything the layout allows to check.
    pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, String> {
        let (header, mut r) = ENVELOPE.open(bytes)?;
        let mut settings = Settings::default();
        for v in settings.reals.iter_mut() {
            *v = r.f64()?;
        }
        settings.track = r.i32()?;
        settings.n_loads = r.i32()?;
        settings.elements_per_bay = r.i32()?;
        if settings.fingerprint() != header.fingerprint {
            return Err(
                "the serialized FMU state's parameter fingerprint does not match its parameters"
                    .into(),
            );
        }
        crate::fmu::moving_loads::check_n_loads(settings.n_loads)
            .map_err(|e| format!("the serialized FMU state is not RailTrack's: {e}"))?;
        let start_time = r.f64()?;
        let time = r.f64()?;
        let mut io = Inputs::default();
        for v in io.values_mut() {
            *v = r.f64()?;
        }
        let n = r.u32()? as usize;
        if n > MAX_COORDINATES {
            return Err(format!(
                "the serialized FMU state has {n} track coordinates (at most {MAX_COORDINATES})"
            ));
        }
        let mut state = [Vec::new(), Vec::new(), Vec::new()];
        for s in state.iter_mut() {
            s.reserve(n.min(bytes.len() / 8));
            for _ in 0..n {
                s.push(r.f64()?);
            }
        }
        let mut point = [[0.0; MAX_LOADS]; 4];
        for v in point.iter_mut().flatten() {
            *v = r.f64()?;
        }
        r.finish()?;
        Ok(Snapshot {
            machine: header.machine,
            settings,
            start_time,
            time,
            io,
            state,
            point,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_every_corruption_refused() {
        let mut s = Snapshot::empty();
        s.state = [vec![1.0, -2.0], vec![3.5, 0.25], vec![0.0, 7.0]];
        s.io.x[2] = 12.5;
        s.point[1][3] = 55.0;
        let mut blob = Vec::new();
        s.serialize_into(&mut blob);
        assert_eq!(blob.len(), s.serialized_size());
        let back = Snapshot::deserialize(&blob).unwrap();
        assert_eq!(back.state, s.state);
        assert_eq!(back.io, s.io);
        assert_eq!(back.point, s.point);
        assert_eq!(back.settings, s.settings);
        for n in (0..blob.len()).step_by(7) {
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

    #[test]
    fn crafted_states_with_valid_checksums_are_refused() {
        let crafted: [fn(&mut Snapshot); 3] = [
            |s| s.time = f64::NAN,
            |s| s.io.force[0] = f64::INFINITY,
            |s| s.state = [vec![f64::NAN], vec![0.0], vec![0.0]],
        ];
        for craft in crafted {
            let mut s = Snapshot::empty();
            craft(&mut s);
            let mut blob = Vec::new();
            s.serialize_into(&mut blob);
            let e = Snapshot::deserialize(&blob).unwrap_err();
            assert!(e.contains("non-finite"), "{e}");
        }
    }
}
