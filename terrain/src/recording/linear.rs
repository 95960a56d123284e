//! The hardened record loop shared by every MCAP reader of the crate (recordings,
//! ROS 2 bags): a pre-pass over record and chunk framing ([`super::check_framing`]),
//! then the sans-io `LinearReader` with a record length limit, chunk CRCs
//! validated before any record of a chunk is used, data and summary section CRCs
//! validated, a budget on the decompressed size of all records, and no bytes
//! allowed after the end magic.

use super::{ReadLimits, RecordingError};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// Feeds `bytes` through the hardened linear reader and hands every record
/// (index, opcode, body) to `on_record`, in file order (records inside chunks
/// included, after their chunk's CRC has been checked). The caller's error type
/// `E` holds the container errors.
pub fn for_each_record<E: From<RecordingError>>(
    bytes: &[u8],
    limits: &ReadLimits,
    mut on_record: impl FnMut(usize, u8, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    if bytes.len() as u64 > limits.max_file_bytes {
        return Err(RecordingError::TooLarge {
            what: "file",
            size: bytes.len() as u64,
            limit: limits.max_file_bytes,
        }
        .into());
    }
    // Before the reader sees a byte: mcap 0.26 trusts an uncompressed chunk's inner
    // record lengths (docs/fuzzing.md), the pre-pass does not.
    super::check_framing(bytes).map_err(|cause| RecordingError::Framing { cause })?;
    let mut reader = hardened_reader(limits);
    let mut fed = 0usize;
    let mut record = 0usize;
    let mut decompressed = 0u64;
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|cause| RecordingError::Container {
            record,
            offset: fed,
            cause,
        })?;
        let (opcode, body) = match event {
            LinearReadEvent::ReadRequest(want) => {
                let rest = bytes.get(fed..).unwrap_or(&[]);
                let n = want.min(rest.len());
                let buf = reader.insert(n);
                let n = n.min(buf.len());
                buf[..n].copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                fed += n;
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        count_decompressed(&mut decompressed, body, limits)?;
        on_record(record, opcode, body)?;
        record += 1;
    }
    if fed < bytes.len() {
        return Err(RecordingError::Container {
            record,
            offset: fed,
            cause: mcap::McapError::BytesAfterEndMagic,
        }
        .into());
    }
    Ok(())
}

/// The `LinearReader` with the hardened options (see the module docs).
pub(super) fn hardened_reader(limits: &ReadLimits) -> LinearReader {
    LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(limits.max_record_bytes)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true),
    )
}

/// Adds a record body to the decompressed total: every record body is counted
/// (after decompression), so a small file of highly compressible chunks cannot
/// demand unbounded time and memory.
pub(super) fn count_decompressed(
    total: &mut u64,
    body: &[u8],
    limits: &ReadLimits,
) -> Result<(), RecordingError> {
    *total += body.len() as u64;
    if *total > limits.max_decompressed_bytes {
        return Err(RecordingError::TooLarge {
            what: "total decompressed record size",
            size: *total,
            limit: limits.max_decompressed_bytes,
        });
    }
    Ok(())
}
