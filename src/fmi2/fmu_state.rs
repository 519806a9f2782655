//! The model-independent parts of FMU states: the checksums every serialized state carries
//! (CRC-32, FNV-1a) and a bounds-checked little-endian reader. Each model defines its own
//! snapshot and byte layout ([`super::vehicle::snapshot`], [`super::bridge::snapshot`]); the
//! `fmi2FMUstate` pointer is a [`super::component::FmuState`] box.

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
