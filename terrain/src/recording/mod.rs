//! MCAP recordings of map increments (docs/design.md §8 and §11.1 "Recordings";
//! `docs/recording.md` the format; docs/fuzzing.md the hardening).
//!
//! One channel [`TOPIC`] of increment bytes exactly as in shared memory (`log_time =
//! stamp_ns`), a schema record [`SCHEMA_NAME`] (JSON of the layout) and optionally a
//! [`SCENARIO_METADATA`] record. Reading is hardened for untrusted files: the framing
//! pre-pass [`check_framing`], then the sans-io `LinearReader` with a record length
//! limit, chunk and section CRCs validated before use, bounds-checked parsers of the
//! few record kinds used, and caps on message bytes and count ([`ReadLimits`]).
//!
//! Write: [`encode_recording`], [`write_recording`], [`RecordingWriter`]. Read:
//! [`decode_recording`], [`read_recording`]; raw for a replayer (each checked to
//! decode): [`read_raw`], [`read_raw_recording`], [`read_messages`]; [`validate`]
//! replays into a [`crate::TerrainMap`]. The MCAP layer, shared with the bag reader:
//! [`read_file`], [`for_each_record`], [`records`]; streamed: [`for_each_record_in`].

mod error;
mod framing;
mod linear;
mod reader;
pub mod records;
mod scenario;
mod schema;
mod stream;
mod validate;
mod writer;

pub use error::RecordingError;
pub use framing::{check_framing, check_record, FramingError};
pub use linear::for_each_record;
pub use reader::{
    decode_recording, decode_recording_with, read_messages, read_raw, read_raw_recording,
    read_recording,
};
pub use reader::{open_regular, read_file};
pub use schema::SCHEMA_DATA_JSON;
pub use stream::for_each_record_in;
pub use validate::{replay, validate, validate_with};
pub use writer::{encode_recording, encode_recording_with, write_recording, RecordingWriter};

use crate::{Increment, ScenarioInfo};

/// MCAP topic of the increment channel.
pub const TOPIC: &str = ipc_types::services::MCAP_INCREMENT_TOPIC;
/// Name of the schema record of the increment channel.
pub const SCHEMA_NAME: &str = ipc_types::services::MCAP_INCREMENT_SCHEMA;
/// Encoding of the schema record: its data is a JSON layout description.
pub const SCHEMA_ENCODING: &str = "vctp.layout+json";
/// Message encoding of the increment channel: raw little-endian header + payload
/// bytes as specified in `docs/ipc.md`.
pub const MESSAGE_ENCODING: &str = "vctp.MapIncrement.v1";
/// Name of the scenario metadata record.
pub const SCENARIO_METADATA: &str = ipc_types::services::MCAP_SCENARIO_METADATA;

/// A recording: increments in application order and the scenario, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Increments in file (= application) order.
    pub increments: Vec<Increment>,
    /// The `vctp.scenario` metadata record, if present.
    pub scenario: Option<ScenarioInfo>,
}

/// One increment message as stored: header bytes followed by payload bytes, already
/// checked to decode (schema version, payload length). A replayer copies `bytes`
/// once into a loaned sample.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    /// Index among the increment messages (0-based, file order).
    pub index: usize,
    /// MCAP log time (= header `stamp_ns`), ns.
    pub log_time_ns: u64,
    /// Header (88 bytes) followed by the payload.
    pub bytes: Vec<u8>,
}

/// A recording read without decoding the cells: what a replayer needs.
#[derive(Debug, Clone, PartialEq)]
pub struct RawRecording {
    /// Increment messages in file order.
    pub messages: Vec<RawMessage>,
    /// The `vctp.scenario` metadata record, if present.
    pub scenario: Option<ScenarioInfo>,
}

/// Bounds on what a reader accepts, so an untrusted file cannot demand unbounded
/// memory. Defaults suit grids of several million cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Largest input file, bytes (default 1 GiB + 64 MiB, as the decompressed budget).
    pub max_file_bytes: u64,
    /// Largest single MCAP record or decompressed chunk, bytes (default 256 MiB).
    pub max_record_bytes: usize,
    /// Largest sum of increment message bytes, bytes (default 1 GiB).
    pub max_total_message_bytes: u64,
    /// Most increment messages (default 10 million).
    pub max_messages: usize,
    /// Largest sum of all record bodies after decompression, bytes (default
    /// 1 GiB + 64 MiB: sixteen full increments of the largest grid, 4 Mi cells ×
    /// 16 B, plus room for the rest). Replay time and memory are proportional to it.
    pub max_decompressed_bytes: u64,
}

impl Default for ReadLimits {
    fn default() -> Self {
        Self {
            max_file_bytes: (1 << 30) + (64 << 20),
            max_record_bytes: 256 << 20,
            max_total_message_bytes: 1 << 30,
            max_messages: 10_000_000,
            max_decompressed_bytes: (1 << 30) + (64 << 20),
        }
    }
}

/// Chunk compression of a written recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// Uncompressed chunks.
    None,
    /// zstd chunks (the default).
    #[default]
    Zstd,
    /// lz4 chunks.
    Lz4,
}

/// How a recording is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteParams {
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size, bytes (default 1 MiB).
    pub chunk_size_bytes: u64,
}

impl Default for WriteParams {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::Zstd,
            chunk_size_bytes: 1 << 20,
        }
    }
}
