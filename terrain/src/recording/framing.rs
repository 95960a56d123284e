//! A pre-pass over MCAP record and chunk framing, run on the whole input before the
//! mcap `LinearReader` sees any byte ([`super::for_each_record`]). Why: docs/fuzzing.md
//! "The MCAP framing pre-pass" (mcap 0.26's reader subtracts an inner record's length
//! from an uncompressed chunk's remaining size unchecked, `sans_io/linear_reader.rs:745`).
//!
//! It refuses: a top-level record (opcode, u64 length, body) that does not fit the
//! input; a Chunk whose header (40 fixed bytes + its compression name) or records
//! section (`compressed_size`) does not fit the chunk record; inside an
//! **uncompressed** chunk, a record that does not fit the records section, or records
//! that do not fill it exactly (a compressed chunk's records are checked by the reader
//! against the decompressed size). It stops at the Footer, leaves a missing start
//! magic and a truncation on a record boundary to the reader (its own error texts),
//! allocates nothing and reads each framing byte once.

use mcap::records::op;

/// Opcode and length prefix of every MCAP record, bytes.
const RECORD_HEADER: u64 = 9;
/// Fixed part of a Chunk record's header before the compression name: message
/// start and end times, uncompressed size, uncompressed CRC, compression length.
const CHUNK_FIXED: u64 = 8 + 8 + 8 + 4 + 4;
/// The records-section length field after the compression name.
const CHUNK_RECORDS_LEN: u64 = 8;

/// What is wrong with an input's MCAP framing. Offsets are input bytes from the
/// start of the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FramingError {
    /// The input ends inside a record's 9-byte opcode + length prefix.
    #[error(
        "truncated record: the record at byte {offset} has only {have} of its 9 header \
         bytes (opcode + length) before the end of the input"
    )]
    TruncatedHeader {
        /// Offset of the record.
        offset: u64,
        /// Bytes of its header present.
        have: u64,
    },
    /// A record's length runs past the end of the input.
    #[error(
        "record length overflows the input: the record at byte {offset} (opcode \
         {opcode:#04x}) says its body is {len} bytes, but only {available} bytes follow"
    )]
    RecordOverflows {
        /// Offset of the record.
        offset: u64,
        /// Its opcode.
        opcode: u8,
        /// Its length field.
        len: u64,
        /// Bytes of input after its header.
        available: u64,
    },
    /// A chunk's header (fixed fields, compression name, records length) does not
    /// fit in the chunk record.
    #[error(
        "bad chunk length: the chunk at byte {offset} is {len} bytes, shorter than its \
         header ({header} bytes: 40 fixed + a {compression_len}-byte compression name)"
    )]
    ChunkHeader {
        /// Offset of the chunk record.
        offset: u64,
        /// The chunk record's length field.
        len: u64,
        /// Length of its header, bytes (saturated).
        header: u64,
        /// Its compression name's length field.
        compression_len: u32,
    },
    /// A chunk's records section runs past the end of the chunk record.
    #[error(
        "bad chunk length: the chunk at byte {offset} says its records section is \
         {records_len} bytes, but only {available} bytes of the chunk follow its header"
    )]
    ChunkRecords {
        /// Offset of the chunk record.
        offset: u64,
        /// Its records length field (`compressed_size`).
        records_len: u64,
        /// Bytes of the chunk after its header.
        available: u64,
    },
    /// Inside an uncompressed chunk, a record's header does not fit in what is left
    /// of the records section.
    #[error(
        "truncated record in chunk: the chunk at byte {chunk} has a record at byte \
         {offset} with only {have} of its 9 header bytes left in the records section"
    )]
    ChunkTruncatedHeader {
        /// Offset of the chunk record.
        chunk: u64,
        /// Offset of the inner record.
        offset: u64,
        /// Bytes of the records section left for its header.
        have: u64,
    },
    /// Inside an uncompressed chunk, a record's length runs past the records section.
    #[error(
        "record length overflows its chunk: the chunk at byte {chunk} has a record at \
         byte {offset} (opcode {opcode:#04x}) of {len} bytes, but only {available} bytes \
         of the records section follow its header"
    )]
    ChunkRecordOverflows {
        /// Offset of the chunk record.
        chunk: u64,
        /// Offset of the inner record.
        offset: u64,
        /// Its opcode.
        opcode: u8,
        /// Its length field.
        len: u64,
        /// Bytes of the records section after its header.
        available: u64,
    },
}

/// Input bytes starting at file offset `base` (the whole input: 0; one record read
/// from a file: its offset), read at file offsets.
#[derive(Clone, Copy)]
struct View<'a> {
    bytes: &'a [u8],
    base: u64,
}

impl View<'_> {
    /// The bytes `at..at + n` (file offsets), if the view holds them.
    fn get(&self, at: u64, n: usize) -> Option<&[u8]> {
        let at = usize::try_from(at.checked_sub(self.base)?).ok()?;
        self.bytes.get(at..at.checked_add(n)?)
    }
    /// Little-endian u64 at `at`, if the view holds it.
    fn u64_at(&self, at: u64) -> Option<u64> {
        Some(u64::from_le_bytes(self.get(at, 8)?.try_into().ok()?))
    }
    /// Little-endian u32 at `at`, if the view holds it.
    fn u32_at(&self, at: u64) -> Option<u32> {
        Some(u32::from_le_bytes(self.get(at, 4)?.try_into().ok()?))
    }
    /// Byte `at`, if the view holds it.
    fn byte_at(&self, at: u64) -> Option<u8> {
        self.get(at, 1).map(|b| b[0])
    }
}

/// Checks the record and chunk framing of a whole MCAP input (see the module
/// docs). An input that does not start with the MCAP magic passes: the reader
/// rejects it with its own error.
pub fn check_framing(bytes: &[u8]) -> Result<(), FramingError> {
    let view = View { bytes, base: 0 };
    if !bytes.starts_with(mcap::MAGIC) {
        return Ok(());
    }
    let end = bytes.len() as u64;
    let mut at = mcap::MAGIC.len() as u64;
    while at < end {
        let left = end - at;
        // The end magic with no footer before it: the reader's error.
        if left == mcap::MAGIC.len() as u64 && bytes.ends_with(mcap::MAGIC) {
            return Ok(());
        }
        let (Some(opcode), Some(len)) = (view.byte_at(at), view.u64_at(at + 1)) else {
            return Err(FramingError::TruncatedHeader {
                offset: at,
                have: left,
            });
        };
        let available = left - RECORD_HEADER;
        if len > available {
            return Err(FramingError::RecordOverflows {
                offset: at,
                opcode,
                len,
                available,
            });
        }
        let body = at + RECORD_HEADER;
        if opcode == op::CHUNK {
            check_chunk(view, at, body, len)?;
        }
        if opcode == op::FOOTER {
            return Ok(());
        }
        at = body + len;
    }
    Ok(())
}

/// Checks the framing of one whole top-level record read on its own (opcode, u64
/// length, body: `record` holds exactly that) that starts at file offset `offset`,
/// as [`check_framing`] checks each record of a whole input: a Chunk's header and,
/// uncompressed, its inner records. For readers that stream a file record by
/// record, so that the reader sees only checked bytes (no check-then-reread race).
pub fn check_record(record: &[u8], offset: u64) -> Result<(), FramingError> {
    let view = View {
        bytes: record,
        base: offset,
    };
    let have = record.len() as u64;
    let (Some(opcode), Some(len)) = (view.byte_at(offset), view.u64_at(offset + 1)) else {
        return Err(FramingError::TruncatedHeader { offset, have });
    };
    let available = have - RECORD_HEADER;
    if len != available {
        return Err(FramingError::RecordOverflows {
            offset,
            opcode,
            len,
            available,
        });
    }
    if opcode == op::CHUNK {
        check_chunk(view, offset, offset + RECORD_HEADER, len)?;
    }
    Ok(())
}

/// Checks one Chunk record at `offset` whose body (of `len` bytes, inside the
/// view) starts at `body`.
fn check_chunk(view: View<'_>, offset: u64, body: u64, len: u64) -> Result<(), FramingError> {
    let header_error = |compression_len: u32| FramingError::ChunkHeader {
        offset,
        len,
        header: CHUNK_FIXED + u64::from(compression_len) + CHUNK_RECORDS_LEN,
        compression_len,
    };
    if len < CHUNK_FIXED + CHUNK_RECORDS_LEN {
        // Too short even for an empty compression name; report the name length the
        // chunk has, when its field is there.
        let compression_len = if len >= CHUNK_FIXED {
            view.u32_at(body + CHUNK_FIXED - 4).unwrap_or(0)
        } else {
            0
        };
        return Err(header_error(compression_len));
    }
    let compression_len = view.u32_at(body + CHUNK_FIXED - 4).unwrap_or(0);
    let header = CHUNK_FIXED + u64::from(compression_len) + CHUNK_RECORDS_LEN;
    if header > len {
        return Err(header_error(compression_len));
    }
    let records_len = view.u64_at(body + header - CHUNK_RECORDS_LEN).unwrap_or(0);
    let available = len - header;
    if records_len > available {
        return Err(FramingError::ChunkRecords {
            offset,
            records_len,
            available,
        });
    }
    if compression_len != 0 {
        return Ok(());
    }
    // Uncompressed: the records must tile the records section exactly.
    let section_end = body + header + records_len;
    let mut at = body + header;
    while at < section_end {
        let left = section_end - at;
        if left < RECORD_HEADER {
            return Err(FramingError::ChunkTruncatedHeader {
                chunk: offset,
                offset: at,
                have: left,
            });
        }
        let opcode = view.byte_at(at).unwrap_or(0);
        let inner_len = view.u64_at(at + 1).unwrap_or(0);
        let available = left - RECORD_HEADER;
        if inner_len > available {
            return Err(FramingError::ChunkRecordOverflows {
                chunk: offset,
                offset: at,
                opcode,
                len: inner_len,
                available,
            });
        }
        at += RECORD_HEADER + inner_len;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    /// A chunk body: zero times and sizes, no CRC, `compression`, then `records`
    /// (whose length field is `records_len`).
    fn chunk_body(compression: &str, records_len: u64, records: &[u8]) -> Vec<u8> {
        let mut c = vec![0u8; 28];
        c.extend_from_slice(&(compression.len() as u32).to_le_bytes());
        c.extend_from_slice(compression.as_bytes());
        c.extend_from_slice(&records_len.to_le_bytes());
        c.extend_from_slice(records);
        c
    }

    fn file(records: &[Vec<u8>]) -> Vec<u8> {
        let mut f = mcap::MAGIC.to_vec();
        for r in records {
            f.extend_from_slice(r);
        }
        f
    }

    fn footer() -> Vec<u8> {
        record(op::FOOTER, &[0; 20])
    }

    #[test]
    fn well_framed_files_pass() {
        let inner = [record(op::SCHEMA, &[1, 2, 3]), record(op::MESSAGE, &[])].concat();
        let chunk = record(op::CHUNK, &chunk_body("", inner.len() as u64, &inner));
        let mut f = file(&[record(op::HEADER, &[0; 8]), chunk, footer()]);
        f.extend_from_slice(mcap::MAGIC);
        assert_eq!(check_framing(&f), Ok(()));
        // A compressed chunk's records are not walked (they are compressed bytes).
        let zchunk = record(op::CHUNK, &chunk_body("zstd", 3, &[0xff; 3]));
        assert_eq!(check_framing(&file(&[zchunk])), Ok(()));
        // Not MCAP, empty after the magic, or ending on a record boundary without a
        // footer: the reader's errors, not the pre-pass's.
        assert_eq!(check_framing(b"not an mcap file"), Ok(()));
        assert_eq!(check_framing(mcap::MAGIC), Ok(()));
        assert_eq!(check_framing(&file(&[record(op::HEADER, &[])])), Ok(()));
        let mut no_footer = file(&[record(op::HEADER, &[])]);
        no_footer.extend_from_slice(mcap::MAGIC);
        assert_eq!(check_framing(&no_footer), Ok(()));
    }

    /// A file of one chunk record with `body`.
    fn chunk_file(body: &[u8]) -> Vec<u8> {
        file(&[record(op::CHUNK, body)])
    }

    /// Asserts that `f` is refused with exactly `expected`, whose text contains
    /// `text`.
    fn refused(f: &[u8], expected: FramingError, text: &str) {
        let e = check_framing(f).unwrap_err();
        assert_eq!(e, expected);
        assert!(e.to_string().contains(text), "{e}");
    }

    #[test]
    fn truncated_record_is_named() {
        let mut f = file(&[record(op::HEADER, &[0; 4])]);
        f.extend_from_slice(&[op::MESSAGE, 1, 0, 0]);
        let e = FramingError::TruncatedHeader {
            offset: 21,
            have: 4,
        };
        refused(
            &f,
            e,
            "truncated record: the record at byte 21 has only 4 of its 9",
        );
    }

    #[test]
    fn record_length_overflowing_the_file_is_named() {
        let mut f = file(&[record(op::HEADER, &[0; 4])]);
        f.extend_from_slice(&record(op::MESSAGE, &[0; 10])[..15]);
        let e = FramingError::RecordOverflows {
            offset: 21,
            opcode: op::MESSAGE,
            len: 10,
            available: 6,
        };
        refused(
            &f,
            e,
            "overflows the input: the record at byte 21 (opcode 0x05)",
        );
        // u64::MAX must not wrap anything.
        let mut f = file(&[]);
        f.push(op::ATTACHMENT);
        f.extend_from_slice(&u64::MAX.to_le_bytes());
        let e = FramingError::RecordOverflows {
            offset: 8,
            opcode: op::ATTACHMENT,
            len: u64::MAX,
            available: 0,
        };
        refused(&f, e, "but only 0 bytes follow");
    }

    #[test]
    fn bad_chunk_lengths_are_named() {
        // Shorter than the fixed header.
        let e = FramingError::ChunkHeader {
            offset: 8,
            len: 20,
            header: 40,
            compression_len: 0,
        };
        refused(
            &chunk_file(&[0; 20]),
            e,
            "bad chunk length: the chunk at byte 8 is 20",
        );
        // A compression name longer than the chunk.
        let mut body = chunk_body("", 0, &[]);
        body[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = FramingError::ChunkHeader {
            offset: 8,
            len: 40,
            header: 40 + u64::from(u32::MAX),
            compression_len: u32::MAX,
        };
        refused(&chunk_file(&body), e, "a 4294967295-byte compression name");
        // A records section longer than the chunk.
        let e = FramingError::ChunkRecords {
            offset: 8,
            records_len: 100,
            available: 10,
        };
        let body = chunk_body("lz4", 100, &[0; 10]);
        refused(&chunk_file(&body), e, "records section is 100 bytes");
    }

    #[test]
    fn records_overflowing_an_uncompressed_chunk_are_named() {
        // The fuzzer's crash (docs/fuzzing.md): a 4-byte records section followed by a
        // 9-byte record header inside the chunk record.
        let e = FramingError::ChunkTruncatedHeader {
            chunk: 8,
            offset: 57,
            have: 4,
        };
        let body = chunk_body("", 4, &[0; 9]);
        refused(&chunk_file(&body), e, "only 4 of its 9 header bytes");
        // An inner record longer than the rest of the section.
        let e = FramingError::ChunkRecordOverflows {
            chunk: 8,
            offset: 57,
            opcode: op::MESSAGE,
            len: 30,
            available: 11,
        };
        let body = chunk_body("", 20, &record(op::MESSAGE, &[0; 30]));
        refused(&chunk_file(&body), e, "overflows its chunk");
    }
}
