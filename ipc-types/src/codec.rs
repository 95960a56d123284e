//! Explicit little-endian encoding of the contract types, for recordings and for
//! untrusted byte buffers. Decoding validates lengths and versions and never panics.

use crate::increment::{MapCell, MapIncrementHeader};
use crate::PROTOCOL_VERSION;

/// Why a byte buffer is not a valid v1 increment.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than the fixed header.
    #[error("increment is {len} bytes, shorter than the {need}-byte header")]
    ShortHeader {
        /// Bytes available.
        len: usize,
        /// Bytes needed.
        need: usize,
    },
    /// `schema_version` is not the one this build speaks.
    #[error("increment schema_version is {found}, expected {expected}")]
    SchemaVersion {
        /// Version found in the header.
        found: u32,
        /// Version this build speaks.
        expected: u32,
    },
    /// The payload length does not match `patch_w × patch_h` cells.
    #[error("increment payload is {len} bytes, but patch {patch_w}×{patch_h} needs {need}")]
    PayloadLength {
        /// Payload bytes available.
        len: usize,
        /// Payload bytes needed.
        need: usize,
        /// Patch width in cells.
        patch_w: u32,
        /// Patch height in cells.
        patch_h: u32,
    },
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // Callers check the total length before reading, so this slice is in range;
        // `get` keeps it panic-free even if that invariant were broken.
        if let Some(src) = self.bytes.get(self.at..self.at + N) {
            out.copy_from_slice(src);
        }
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
}

impl MapIncrementHeader {
    /// Appends the 88 header bytes to `out`.
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.schema_version.to_le_bytes());
        out.extend_from_slice(&self.flags.to_le_bytes());
        out.extend_from_slice(&self.seq.to_le_bytes());
        out.extend_from_slice(&self.stamp_ns.to_le_bytes());
        out.extend_from_slice(&self.sent_ns.to_le_bytes());
        out.extend_from_slice(&self.map_id.to_le_bytes());
        out.extend_from_slice(&self.origin_x_m.to_le_bytes());
        out.extend_from_slice(&self.origin_y_m.to_le_bytes());
        out.extend_from_slice(&self.resolution_m.to_le_bytes());
        out.extend_from_slice(&self.width.to_le_bytes());
        out.extend_from_slice(&self.height.to_le_bytes());
        out.extend_from_slice(&self.patch_i0.to_le_bytes());
        out.extend_from_slice(&self.patch_j0.to_le_bytes());
        out.extend_from_slice(&self.patch_w.to_le_bytes());
        out.extend_from_slice(&self.patch_h.to_le_bytes());
        out.extend_from_slice(&self.reserved.to_le_bytes());
    }

    /// Decodes the first 88 bytes of `bytes` (no version check).
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        if bytes.len() < Self::SIZE {
            return Err(DecodeError::ShortHeader {
                len: bytes.len(),
                need: Self::SIZE,
            });
        }
        let mut r = Reader { bytes, at: 0 };
        Ok(Self {
            schema_version: r.u32(),
            flags: r.u32(),
            seq: r.u64(),
            stamp_ns: r.u64(),
            sent_ns: r.u64(),
            map_id: r.u64(),
            origin_x_m: r.f64(),
            origin_y_m: r.f64(),
            resolution_m: r.f32(),
            width: r.u32(),
            height: r.u32(),
            patch_i0: r.u32(),
            patch_j0: r.u32(),
            patch_w: r.u32(),
            patch_h: r.u32(),
            reserved: r.u32(),
        })
    }
}

impl MapCell {
    /// Appends the 16 cell bytes to `out`.
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.z_support_m.to_le_bytes());
        out.extend_from_slice(&self.z_upper_m.to_le_bytes());
        out.extend_from_slice(&self.confidence.to_le_bytes());
        out.push(self.surface);
        out.push(self.flags);
        out.extend_from_slice(&self.reserved.to_le_bytes());
    }

    /// Decodes one cell from exactly 16 bytes (shorter input yields zeros for the
    /// missing bytes; callers check lengths first).
    pub fn decode(bytes: &[u8]) -> Self {
        let mut r = Reader { bytes, at: 0 };
        Self {
            z_support_m: r.f32(),
            z_upper_m: r.f32(),
            confidence: r.f32(),
            surface: r.u8(),
            flags: r.u8(),
            reserved: r.u16(),
        }
    }
}

/// Encodes a whole increment message: header bytes followed by payload bytes,
/// exactly as in shared memory (the MCAP message format of docs/design.md §8).
pub fn encode_increment(header: &MapIncrementHeader, cells: &[MapCell]) -> Vec<u8> {
    let mut out = Vec::with_capacity(MapIncrementHeader::SIZE + cells.len() * MapCell::SIZE);
    header.encode_into(&mut out);
    for c in cells {
        c.encode_into(&mut out);
    }
    out
}

/// Decodes and checks a whole increment message (header + payload). Value-level
/// validation against a grid (bounds, NaN, confidence) is the map's job.
pub fn decode_increment(bytes: &[u8]) -> Result<(MapIncrementHeader, Vec<MapCell>), DecodeError> {
    let header = MapIncrementHeader::decode(bytes)?;
    if header.schema_version != PROTOCOL_VERSION {
        return Err(DecodeError::SchemaVersion {
            found: header.schema_version,
            expected: PROTOCOL_VERSION,
        });
    }
    let payload = &bytes[MapIncrementHeader::SIZE..];
    let need = header
        .cell_count()
        .and_then(|n| n.checked_mul(MapCell::SIZE));
    if need != Some(payload.len()) {
        return Err(DecodeError::PayloadLength {
            len: payload.len(),
            need: need.unwrap_or(usize::MAX),
            patch_w: header.patch_w,
            patch_h: header.patch_h,
        });
    }
    let cells = payload
        .chunks_exact(MapCell::SIZE)
        .map(MapCell::decode)
        .collect();
    Ok((header, cells))
}
