//! Writing recordings with the mcap crate.

use super::{
    scenario, ChunkCompression, Recording, RecordingError, WriteParams, MESSAGE_ENCODING,
    SCENARIO_METADATA, SCHEMA_DATA_JSON, SCHEMA_ENCODING, SCHEMA_NAME, TOPIC,
};
use ipc_types::codec::encode_increment;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

/// Encodes a recording as MCAP bytes with default [`WriteParams`] (zstd chunks).
pub fn encode_recording(rec: &Recording) -> Result<Vec<u8>, RecordingError> {
    encode_recording_with(rec, &WriteParams::default())
}

/// Encodes a recording as MCAP bytes. Message `i` has `log_time = publish_time =
/// stamp_ns` and MCAP sequence `i` (wrapping at 2³²).
pub fn encode_recording_with(
    rec: &Recording,
    params: &WriteParams,
) -> Result<Vec<u8>, RecordingError> {
    let compression = match params.compression {
        ChunkCompression::None => None,
        ChunkCompression::Zstd => Some(Compression::Zstd),
        ChunkCompression::Lz4 => Some(Compression::Lz4),
    };
    let mut w = WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(params.chunk_size_bytes.max(1)))
        .profile("")
        .library(concat!("vctp-mapper ", env!("CARGO_PKG_VERSION")))
        .create(Cursor::new(Vec::new()))
        .map_err(RecordingError::Write)?;
    let schema_id = w
        .add_schema(SCHEMA_NAME, SCHEMA_ENCODING, SCHEMA_DATA_JSON.as_bytes())
        .map_err(RecordingError::Write)?;
    let channel_id = w
        .add_channel(schema_id, TOPIC, MESSAGE_ENCODING, &BTreeMap::new())
        .map_err(RecordingError::Write)?;
    if let Some(s) = &rec.scenario {
        w.write_metadata(&Metadata {
            name: SCENARIO_METADATA.to_string(),
            metadata: scenario::to_metadata(s),
        })
        .map_err(RecordingError::Write)?;
    }
    for (i, inc) in rec.increments.iter().enumerate() {
        let bytes = encode_increment(&inc.header, &inc.cells);
        let header = MessageHeader {
            channel_id,
            sequence: i as u32,
            log_time: inc.header.stamp_ns,
            publish_time: inc.header.stamp_ns,
        };
        w.write_to_known_channel(&header, &bytes)
            .map_err(RecordingError::Write)?;
    }
    w.finish().map_err(RecordingError::Write)?;
    Ok(w.into_inner().into_inner())
}

/// Writes a recording (default [`WriteParams`]) to `path`; errors name the file.
pub fn write_recording(path: &Path, rec: &Recording) -> Result<(), RecordingError> {
    let bytes = encode_recording(rec).map_err(|e| e.in_file(path))?;
    std::fs::write(path, bytes)
        .map_err(|cause| RecordingError::Io { op: "write", cause }.in_file(path))
}
