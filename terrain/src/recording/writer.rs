//! Writing recordings with the mcap crate.

use super::{
    scenario, ChunkCompression, Recording, RecordingError, WriteParams, MESSAGE_ENCODING,
    SCENARIO_METADATA, SCHEMA_DATA_JSON, SCHEMA_ENCODING, SCHEMA_NAME, TOPIC,
};
use crate::{Increment, ScenarioInfo};
use ipc_types::codec::encode_increment;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, Write};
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
    let mut w = RecordingWriter::new(Cursor::new(Vec::new()), rec.scenario.as_ref(), params)?;
    for inc in &rec.increments {
        w.add(inc)?;
    }
    Ok(w.finish()?.into_inner())
}

/// Writes a recording increment by increment (the same bytes as
/// [`encode_recording_with`] of all of them), for producers that must not hold
/// them all (`vctp map from-bag`).
pub struct RecordingWriter<W: Write + Seek> {
    w: mcap::Writer<W>,
    channel_id: u16,
    next: usize,
}

impl<W: Write + Seek> RecordingWriter<W> {
    /// Starts a recording on `out`: schema, channel and the scenario, if any.
    pub fn new(
        out: W,
        scenario: Option<&ScenarioInfo>,
        params: &WriteParams,
    ) -> Result<Self, RecordingError> {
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
            .create(out)
            .map_err(RecordingError::Write)?;
        let schema_id = w
            .add_schema(SCHEMA_NAME, SCHEMA_ENCODING, SCHEMA_DATA_JSON.as_bytes())
            .map_err(RecordingError::Write)?;
        let channel_id = w
            .add_channel(schema_id, TOPIC, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(RecordingError::Write)?;
        if let Some(s) = scenario {
            w.write_metadata(&Metadata {
                name: SCENARIO_METADATA.to_string(),
                metadata: scenario::to_metadata(s),
            })
            .map_err(RecordingError::Write)?;
        }
        Ok(Self {
            w,
            channel_id,
            next: 0,
        })
    }

    /// Appends the next increment.
    pub fn add(&mut self, inc: &Increment) -> Result<(), RecordingError> {
        let bytes = encode_increment(&inc.header, &inc.cells);
        let header = MessageHeader {
            channel_id: self.channel_id,
            sequence: self.next as u32,
            log_time: inc.header.stamp_ns,
            publish_time: inc.header.stamp_ns,
        };
        self.next += 1;
        self.w
            .write_to_known_channel(&header, &bytes)
            .map_err(RecordingError::Write)
    }

    /// Writes the summary and footer; the output.
    pub fn finish(mut self) -> Result<W, RecordingError> {
        self.w.finish().map_err(RecordingError::Write)?;
        Ok(self.w.into_inner())
    }
}

/// Writes a recording (default [`WriteParams`]) to `path`; errors name the file.
pub fn write_recording(path: &Path, rec: &Recording) -> Result<(), RecordingError> {
    let bytes = encode_recording(rec).map_err(|e| e.in_file(path))?;
    std::fs::write(path, bytes)
        .map_err(|cause| RecordingError::Io { op: "write", cause }.in_file(path))
}
