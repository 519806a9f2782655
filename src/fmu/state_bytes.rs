//! The model-independent parts of FMU states: the checksums every serialized state carries
//! (CRC-32, FNV-1a), the `Envelope` every blob shares (header and checksum, checked the same
//! way for every model) and a bounds-checked little-endian reader. Each model defines its own
//! snapshot and payload ([`super::vehicle::snapshot`], [`super::bridge::snapshot`]); the
//! FMU-state pointer of either edition is a `crate::c_abi::fmu_state::FmuState` box.

use super::base::Mode;

/// The frame of every serialized FMU state of this library:
///
/// magic (8 bytes) | format version u32 | 0 u32 | total length u64 | GUID hash u64 |
/// parameter fingerprint u64 | call-sequence state u32 | model payload … | CRC-32 of all before.
///
/// All numbers little-endian. [`Envelope::open`] refuses a blob whose magic, version, length,
/// checksum or GUID hash is not this model's.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Envelope {
    /// First bytes of the blob.
    pub magic: [u8; 8],
    /// Version of the model's payload layout.
    pub version: u32,
    /// The model's GUID (hashed into the blob).
    pub guid: &'static str,
    /// The model's name, for messages.
    pub model: &'static str,
}

/// What [`Envelope::open`] reads from the header besides the checks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Header {
    /// The parameter fingerprint the model wrote.
    pub fingerprint: u64,
    /// The call-sequence state.
    pub machine: Mode,
}

impl Envelope {
    /// Bytes before the payload.
    pub const HEADER: usize = 44;
    /// Bytes of header and checksum together: a blob is this plus its payload.
    pub const OVERHEAD: usize = Self::HEADER + 4;

    /// Starts a blob of `total` bytes in `out` (cleared): writes the header.
    pub fn begin(&self, out: &mut Vec<u8>, total: usize, fingerprint: u64, machine: Mode) {
        out.clear();
        out.reserve(total);
        out.extend_from_slice(&self.magic);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&(total as u64).to_le_bytes());
        out.extend_from_slice(&guid_hash(self.guid).to_le_bytes());
        out.extend_from_slice(&fingerprint.to_le_bytes());
        out.extend_from_slice(&machine.code().to_le_bytes());
    }

    /// Ends a blob: appends the checksum of everything written.
    pub fn finish(out: &mut Vec<u8>) {
        let crc = crc32(out);
        out.extend_from_slice(&crc.to_le_bytes());
    }

    /// Checks the frame of `bytes` and returns the header and a reader over the payload.
    pub fn open<'a>(&self, bytes: &'a [u8]) -> Result<(Header, Reader<'a>), String> {
        let model = self.model;
        if bytes.len() < Self::OVERHEAD {
            return Err(format!(
                "the serialized FMU state is truncated: {} bytes, header and checksum alone have {}",
                bytes.len(),
                Self::OVERHEAD
            ));
        }
        if bytes[..8] != self.magic {
            return Err(format!(
                "the bytes are not a serialized FMU state of {model} (wrong magic)"
            ));
        }
        let mut r = Reader { bytes, pos: 8 };
        let version = r.u32()?;
        if version != self.version {
            return Err(format!(
                "serialized FMU state format version {version} is not supported ({model} reads version {})",
                self.version
            ));
        }
        let _reserved = r.u32()?;
        let total = r.u64()?;
        if total != bytes.len() as u64 {
            return Err(format!(
                "the serialized FMU state's length field says {total} bytes, but {} were given \
                 (truncated or with trailing bytes)",
                bytes.len()
            ));
        }
        let body = &bytes[..bytes.len() - 4];
        let mut stored = [0u8; 4];
        stored.copy_from_slice(&bytes[bytes.len() - 4..]);
        if crc32(body) != u32::from_le_bytes(stored) {
            return Err("the serialized FMU state is corrupted (checksum mismatch)".into());
        }
        let mut r = Reader {
            bytes: body,
            pos: 24,
        };
        if r.u64()? != guid_hash(self.guid) {
            return Err(format!(
                "the serialized FMU state belongs to another FMU, not {model} (GUID hash differs)"
            ));
        }
        let fingerprint = r.u64()?;
        let code = r.u32()?;
        let machine = Mode::from_snapshot_code(code).ok_or_else(|| {
            format!("the serialized FMU state has an invalid call-sequence state {code}")
        })?;
        Ok((
            Header {
                fingerprint,
                machine,
            },
            r,
        ))
    }
}

/// FNV-1a, 64 bit.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The offset basis.
    pub fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
    /// Hashes more bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// The hash.
    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// FNV-1a 64 of a byte string.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a::new();
    h.write(bytes);
    h.finish()
}

/// CRC-32 (IEEE 802.3): reflected, polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

/// The GUID hash written into every blob (FNV-1a 64 of the GUID string).
pub fn guid_hash(guid: &str) -> u64 {
    fnv1a(guid.as_bytes())
}

/// Reads little-endian numbers from a byte slice; every read is bounds-checked and a short
/// read is an error message.
pub(crate) struct Reader<'a> {
    /// The bytes.
    pub(crate) bytes: &'a [u8],
    /// The next position.
    pub(crate) pos: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| {
                format!(
                    "the serialized FMU state ends early (field at byte {} needs {n} bytes)",
                    self.pos
                )
            })?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    pub(crate) fn arr<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let s = self.take(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    pub(crate) fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.arr()?))
    }
    pub(crate) fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.arr()?))
    }
    pub(crate) fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.arr()?))
    }
    /// The bytes read since position `start`.
    pub(crate) fn read_since(&self, start: usize) -> &'a [u8] {
        &self.bytes[start..self.pos]
    }

    /// Checks that the payload was read to its end.
    pub(crate) fn finish(&self) -> Result<(), String> {
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(format!(
                "the serialized FMU state has {} unexpected bytes before its checksum",
                self.bytes.len() - self.pos
            ))
        }
    }

    /// A finite f64: every number an instance saves is finite (inputs, parameters and states
    /// are checked when set or stepped), so NaN or ±∞ means a crafted blob, refused even
    /// with a valid checksum.
    pub(crate) fn f64(&mut self) -> Result<f64, String> {
        let at = self.pos;
        let x = f64::from_le_bytes(self.arr()?);
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!(
                "the serialized FMU state holds a non-finite number ({x}) at byte {at}"
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_and_fnv_reference_values() {
        // Standard check values.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
