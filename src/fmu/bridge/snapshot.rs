//! RailBridge's FMU states: the snapshot behind an `FMUstate` pointer
//! ([`crate::fmu::state::StateData::Bridge`]) and its serialized form (an instance fills and
//! restores it in [`super::states`]).
//!
//! A snapshot holds everything that determines the instance's future: the call-sequence
//! state, the parameters, the start time and time, the inputs with their derivatives for the
//! next step, the interleaved modal state [q₁, q̇₁, …], the output buffer, and what the
//! output derivatives (`GetRealOutputDerivatives`) need of the last step: the loads'
//! positions at its end and their velocities, the modal force at its end and its rate.
//!
//! With the track layer (`track_layer` = 1, 2) it also holds the layer's Newmark state
//! (the layer's y, ẏ, ÿ, its last two modal accelerations, with the wheelsets their z, ż, z̈,
//! preloads, contact forces and past z̈, the loads' positions as set for the last step and its
//! size, and its internal step).
//!
//! # Serialized layout (format version 6, all numbers little-endian)
//!
//! Version 2 (issue 11) added the last step's loads and modal force, version 3 (issue 15) the
//! outputs `acc_midspan_en`, `theta_left`, `theta_right`, version 4 (issue 15, trains) the
//! parameter `n_loads` and 64 loads instead of 4 (every load's inputs are kept, the inactive
//! ones too), version 5 (issue 28) the track layer's parameters and state, version 6 (issue 28)
//! the wheelsets on it (parameters `wheelset_mass`, `contact_stiffness`, inputs `eta`, the
//! outputs `wheel_z`, `wheel_zdot`, `wheel_load`); older blobs are refused with a message.
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `RBFMUST\0` |
//! | 8 | 4 | format version (u32) = 6 |
//! | 12 | 4 | reserved (u32) = 0 |
//! | 16 | 8 | total length in bytes, checksum included (u64) |
//! | 24 | 8 | FNV-1a 64 of the GUID (u64) |
//! | 32 | 8 | parameter fingerprint: FNV-1a 64 of the parameter block (u64) |
//! | 40 | 4 | call-sequence state: 1 Instantiated, 2 InitializationMode, 3 StepMode, 4 Terminated, 5 Error, 7 EventMode, 8 ContinuousTimeMode (u32) |
//! | 44 | 84 | parameter block: L, EI, mu, zeta (f64), n_modes (i32), n_loads (i32, 1 … 64), approach, h_max, wheelset_mass, contact_stiffness (f64), track_layer, track, elements_per_bay (i32) |
//! | 128 | 8 + 8 | start time, time (f64) |
//! | 144 | 384 × 8 | force[1..64], x_load[1..64], their first and second derivatives for the next step (f64) |
//! | 3216 | 64 × 8 | eta[1..64] (f64) |
//! | 3728 | 4 + 8·n_q | n_q (u32) = 2·n_modes or 0 before initialisation, modal state (f64) |
//! | | 4 + 8·261 | n_out (u32) = 261, output buffer rail_z[1..64], z_midspan, acc_midspan, acc_midspan_en, theta_left, theta_right, wheel_z[1..64], wheel_zdot[1..64], wheel_load[1..64] (f64) |
//! | | 192 × 8 | x_load[1..64] at the end of the last step, their velocities and accelerations over it (f64) |
//! | | 2 × 8·n_q/2 | modal force at the end of the last step, its rate over it (f64) |
//! | | 4 + 8·n_l | n_l (u32): 0, or with the track layer 3·(its coordinates) + 2·n_modes + n_loads + 2 (+ 6·n_loads with the wheelsets); the layer's state, its internal step last (f64) |
//! | end − 4 | 4 | CRC-32 (IEEE 802.3) of all bytes before it |
//!
//! A blob is refused, with a message saying why, when it is truncated, has another magic,
//! version or GUID hash, fails its checksum or has an inconsistent fingerprint or size.

use super::settings::{Inputs, Settings};
use super::variables::N_OUT;
use super::Variant;
use crate::bridge::{MAX_LOADS, MAX_MODES};
use crate::fmu::base::Mode;
use crate::fmu::state_bytes::Envelope;

/// First bytes of a serialized RailBridge state.
pub const MAGIC: [u8; 8] = *b"RBFMUST\0";
/// Version of the serialized layout.
pub const FORMAT_VERSION: u32 = 6;
/// The frame of a blob of `variant` (RailBridge or RailBridgeTrack): the same layout, each
/// FMU's own GUID hashed in, so that one refuses the other's serialized state.
fn envelope(variant: Variant) -> Envelope {
    Envelope {
        magic: MAGIC,
        version: FORMAT_VERSION,
        guid: variant.guid(),
        model: variant.model_identifier(),
    }
}
const SETTINGS: usize = 4 * 8 + 4 + 4 + 4 * 8 + 3 * 4;

/// A saved RailBridge state.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The FMU it belongs to (RailBridge or RailBridgeTrack).
    pub(crate) variant: Variant,
    /// Call-sequence state.
    pub(crate) machine: Mode,
    /// Every parameter.
    pub(crate) settings: Settings,
    /// Start time, s.
    pub(crate) start_time: f64,
    /// Time, s.
    pub(crate) time: f64,
    /// Inputs and their derivatives for the next step.
    pub(crate) io: Inputs,
    /// The inputs `eta[j]`, m.
    pub(crate) eta: [f64; MAX_LOADS],
    /// Modal state (empty before initialisation).
    pub(crate) q: Vec<f64>,
    /// Output buffer.
    pub(crate) outputs: [f64; N_OUT],
    /// Load positions at the end of the last step, m.
    pub(crate) x_end: [f64; MAX_LOADS],
    /// Load velocities over the last step, m/s.
    pub(crate) x_rate: [f64; MAX_LOADS],
    /// The loads' acceleration over the last step.
    pub(crate) x_acc: [f64; MAX_LOADS],
    /// Modal force at the end of the last step (one per mode; empty with `q`).
    pub(crate) p_end: Vec<f64>,
    /// Its rate over the last step.
    pub(crate) pdot: Vec<f64>,
    /// The track layer's state (empty without it, and with `q`).
    pub(crate) layer: Vec<f64>,
}

impl Snapshot {
    /// An empty snapshot of `variant` (to be filled by the instance).
    pub fn empty(variant: Variant) -> Self {
        Snapshot {
            variant,
            machine: Mode::Instantiated,
            settings: Settings::default(),
            start_time: 0.0,
            time: 0.0,
            io: Inputs::default(),
            eta: [0.0; MAX_LOADS],
            q: Vec::new(),
            outputs: [0.0; N_OUT],
            x_end: [0.0; MAX_LOADS],
            x_rate: [0.0; MAX_LOADS],
            x_acc: [0.0; MAX_LOADS],
            p_end: Vec::new(),
            pdot: Vec::new(),
            layer: Vec::new(),
        }
    }

    /// Size of the serialized form, bytes.
    pub fn serialized_size(&self) -> usize {
        Envelope::OVERHEAD
            + SETTINGS
            + 16
            + 7 * MAX_LOADS * 8
            + 4
            + 8 * self.q.len()
            + 4
            + 8 * N_OUT
            + 3 * MAX_LOADS * 8
            + 8 * self.q.len()
            + 4
            + 8 * self.layer.len()
    }

    /// Writes the serialized form into `out` (exactly [`Snapshot::serialized_size`] bytes).
    pub fn serialize_into(&self, out: &mut Vec<u8>) {
        let total = self.serialized_size();
        envelope(self.variant).begin(out, total, self.settings.fingerprint(), self.machine);
        self.settings.visit_bytes(&mut |b| out.extend_from_slice(b));
        let io = &self.io;
        for v in [self.start_time, self.time]
            .iter()
            .chain(io.values())
            .chain(&self.eta)
        {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&(self.q.len() as u32).to_le_bytes());
        for v in &self.q {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&(N_OUT as u32).to_le_bytes());
        for v in &self.outputs {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.x_end.iter().chain(&self.x_rate).chain(&self.x_acc) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        // One modal force and rate per mode, as many as the modal state has (0 if missing).
        let modes = self.q.len() / 2;
        for p in [&self.p_end, &self.pdot] {
            for m in 0..modes {
                let v = p.get(m).copied().unwrap_or(0.0);
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out.extend_from_slice(&(self.layer.len() as u32).to_le_bytes());
        for v in &self.layer {
            out.extend_from_slice(&v.to_le_bytes());
        }
        Envelope::finish(out);
        debug_assert_eq!(out.len(), total);
    }

    /// Parses a serialized state of `variant`, checking everything the layout allows to check.
    pub fn deserialize(bytes: &[u8], variant: Variant) -> Result<Snapshot, String> {
        let model = variant.model_identifier();
        let (header, mut r) = envelope(variant).open(bytes)?;
        let (fingerprint, machine) = (header.fingerprint, header.machine);
        let mut settings = Settings::default();
        for v in settings.reals.iter_mut() {
            *v = r.f64()?;
        }
        settings.n_modes = r.i32()?;
        settings.n_loads = r.i32()?;
        for v in settings.layer_reals.iter_mut() {
            *v = r.f64()?;
        }
        settings.track_layer = r.i32()?;
        settings.track = r.i32()?;
        settings.elements_per_bay = r.i32()?;
        if settings.fingerprint() != fingerprint {
            return Err(
                "the serialized FMU state's parameter fingerprint does not match its parameters"
                    .into(),
            );
        }
        super::settings::check_n_loads(settings.n_loads)
            .map_err(|e| format!("the serialized FMU state is not {model}'s: {e}"))?;
        let start_time = r.f64()?;
        let time = r.f64()?;
        let mut io = Inputs::default();
        for v in io.values_mut() {
            *v = r.f64()?;
        }
        let mut eta = [0.0; MAX_LOADS];
        for v in eta.iter_mut() {
            *v = r.f64()?;
        }
        let n_q = r.u32()? as usize;
        if n_q > 2 * MAX_MODES || n_q % 2 != 0 {
            return Err(format!(
                "the serialized FMU state has {n_q} state variables (an even number up to {})",
                2 * MAX_MODES
            ));
        }
        let mut q = Vec::with_capacity(n_q);
        for _ in 0..n_q {
            q.push(r.f64()?);
        }
        let n_out = r.u32()? as usize;
        if n_out != N_OUT {
            return Err(format!(
                "the serialized FMU state has {n_out} outputs, {model} {N_OUT}"
            ));
        }
        let mut outputs = [0.0; N_OUT];
        for v in outputs.iter_mut() {
            *v = r.f64()?;
        }
        let mut x_end = [0.0; MAX_LOADS];
        let mut x_rate = [0.0; MAX_LOADS];
        let mut x_acc = [0.0; MAX_LOADS];
        for v in x_end
            .iter_mut()
            .chain(x_rate.iter_mut())
            .chain(x_acc.iter_mut())
        {
            *v = r.f64()?;
        }
        let mut p_end = vec![0.0; n_q / 2];
        let mut pdot = vec![0.0; n_q / 2];
        for v in p_end.iter_mut().chain(pdot.iter_mut()) {
            *v = r.f64()?;
        }
        let n_l = r.u32()? as usize;
        // The layer's state: no more numbers than the blob has left (the length is checked
        // against the built layer when the state is restored).
        if n_l > bytes.len() / 8 || (n_l > 0 && n_q == 0) {
            return Err(format!(
                "the serialized FMU state has {n_l} track layer numbers, more than it holds or \
                 without a modal state"
            ));
        }
        let mut layer = Vec::with_capacity(n_l);
        for _ in 0..n_l {
            layer.push(r.f64()?);
        }
        r.finish()?;
        Ok(Snapshot {
            variant,
            machine,
            settings,
            start_time,
            time,
            io,
            eta,
            q,
            outputs,
            x_end,
            x_rate,
            x_acc,
            p_end,
            pdot,
            layer,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_every_corruption_refused() {
        let mut s = Snapshot::empty(Variant::Deck);
        s.q = vec![1.0, -2.0, 3.5, 0.25];
        s.layer = vec![0.5, -0.25, 1e-3];
        s.settings.track_layer = 1;
        s.outputs[4] = 7.0;
        s.io.x[2] = 12.5;
        s.eta[3] = -1e-3;
        let mut blob = Vec::new();
        s.serialize_into(&mut blob);
        assert_eq!(blob.len(), s.serialized_size());
        let back = Snapshot::deserialize(&blob, Variant::Deck).unwrap();
        assert_eq!(back.q, s.q);
        assert_eq!(back.layer, s.layer);
        assert_eq!(back.outputs, s.outputs);
        assert_eq!(back.io, s.io);
        assert_eq!(back.eta, s.eta);
        assert_eq!(back.settings, s.settings);
        for n in 0..blob.len() {
            assert!(
                Snapshot::deserialize(&blob[..n], Variant::Deck).is_err(),
                "truncated to {n}"
            );
        }
        for i in 0..blob.len() {
            let mut c = blob.clone();
            c[i] ^= 0x10;
            assert!(
                Snapshot::deserialize(&c, Variant::Deck).is_err(),
                "flip at {i}"
            );
        }
    }

    #[test]
    fn crafted_states_with_valid_checksums_are_refused() {
        // Non-finite numbers (time, an input, a modal state) and trailing bytes: the checksum
        // is recomputed by serialize_into, so only the content checks can refuse them.
        let crafted: [fn(&mut Snapshot); 4] = [
            |s| s.time = f64::NAN,
            |s| s.io.force[0] = f64::INFINITY,
            |s| s.q = vec![f64::NAN, 0.0],
            |s| {
                s.q = vec![0.0, 0.0];
                s.layer = vec![0.0, f64::NAN];
            },
        ];
        for craft in crafted {
            let mut s = Snapshot::empty(Variant::Deck);
            craft(&mut s);
            let mut blob = Vec::new();
            s.serialize_into(&mut blob);
            let e = Snapshot::deserialize(&blob, Variant::Deck).unwrap_err();
            assert!(e.contains("non-finite"), "{e}");
        }
        let mut blob = Vec::new();
        Snapshot::empty(Variant::Deck).serialize_into(&mut blob);
        blob.extend([0u8; 16]);
        let e = Snapshot::deserialize(&blob, Variant::Deck).unwrap_err();
        assert!(e.contains("trailing"), "{e}");
    }

    /// RailBridge and RailBridgeTrack share the layout but not the GUID: each reads its own
    /// blobs back and refuses the other's.
    #[test]
    fn each_variant_refuses_the_others_blob() {
        for (own, other) in [
            (Variant::Deck, Variant::Track),
            (Variant::Track, Variant::Deck),
        ] {
            let mut s = Snapshot::empty(own);
            s.time = 0.25;
            let mut blob = Vec::new();
            s.serialize_into(&mut blob);
            let back = Snapshot::deserialize(&blob, own).unwrap();
            assert_eq!((back.variant, back.time), (own, 0.25));
            let e = Snapshot::deserialize(&blob, other).unwrap_err();
            assert!(
                e.contains("another FMU") && e.contains(other.model_identifier()),
                "{e}"
            );
        }
    }

    /// A version-3 blob (four loads, before `n_loads`) and a crafted one with n_loads = 65
    /// are refused with a message saying why.
    #[test]
    fn older_versions_and_bad_n_loads_are_refused() {
        let mut blob = Vec::new();
        Snapshot::empty(Variant::Deck).serialize_into(&mut blob);
        let mut v3 = blob.clone();
        v3[8..12].copy_from_slice(&3u32.to_le_bytes());
        let e = Snapshot::deserialize(&v3, Variant::Deck).unwrap_err();
        assert!(e.contains("version 3"), "{e}");
        let mut s = Snapshot::empty(Variant::Deck);
        s.settings.n_loads = 65;
        let mut bad = Vec::new();
        s.serialize_into(&mut bad);
        let e = Snapshot::deserialize(&bad, Variant::Deck).unwrap_err();
        assert!(e.contains("n_loads = 65"), "{e}");
    }
}
