//! Typed errors of MCAP recordings. Every variant names what was wrong and where.
//!
//! Each message is self-contained (it includes its cause's text), so causes are
//! fields named `cause` rather than error sources: `{e}` and `{e:#}` print the same.

use std::path::PathBuf;

/// Why a recording could not be written, read or validated.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// An error while reading or writing a named file (wraps the cause).
    #[error("recording {}: {cause}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        cause: Box<RecordingError>,
    },
    /// The operating system refused an I/O operation.
    #[error("{op}: {cause}")]
    Io {
        /// What was being done (`open`, `read`, `write`, …).
        op: &'static str,
        /// The OS error.
        cause: std::io::Error,
    },
    /// The mcap writer failed.
    #[error("writing MCAP: {0}")]
    Write(mcap::McapError),
    /// The MCAP container is malformed (bad magic, CRC, truncated, record too long, …).
    #[error(
        "MCAP record {record} (at or before input byte {offset}): {}",
        describe_mcap(cause)
    )]
    Container {
        /// Index of the record being read (0-based, counting records inside chunks).
        record: usize,
        /// Input bytes consumed so far.
        offset: usize,
        /// The mcap reader's error.
        cause: mcap::McapError,
    },
    /// The record or chunk framing is inconsistent (a record or chunk longer than
    /// what holds it): found by the pre-pass before the mcap reader runs.
    #[error("MCAP framing: {cause}")]
    Framing {
        /// What is wrong, and where.
        cause: super::FramingError,
    },
    /// A record's body is malformed.
    #[error("MCAP record {record} ({kind}): {problem}")]
    Record {
        /// Index of the record.
        record: usize,
        /// Record kind (`schema`, `channel`, `message`, `metadata`).
        kind: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The path is not a regular file (a FIFO, device, directory or socket).
    #[error("is a {kind}, not a regular file")]
    NotRegularFile {
        /// What it is instead.
        kind: &'static str,
    },
    /// A size limit of [`super::ReadLimits`] was exceeded.
    #[error("{what} is {size} bytes/items, over the limit of {limit}")]
    TooLarge {
        /// What was too large.
        what: &'static str,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// The increment channel or its schema does not follow the recording format.
    #[error("channel {channel_id} on {topic}: {problem}")]
    Channel {
        /// MCAP channel ID.
        channel_id: u16,
        /// Channel topic.
        topic: String,
        /// What is wrong.
        problem: String,
    },
    /// A message refers to a channel that was never defined.
    #[error("increment message {index}: unknown channel ID {channel_id}")]
    UnknownChannel {
        /// Message index (0-based, increments only).
        index: usize,
        /// The channel ID.
        channel_id: u16,
    },
    /// An increment message does not decode (short, wrong version, wrong payload length).
    #[error("increment message {index} (log_time {log_time_ns} ns): {cause}")]
    Message {
        /// Message index (0-based).
        index: usize,
        /// MCAP log time, ns.
        log_time_ns: u64,
        /// The decoding error.
        cause: ipc_types::DecodeError,
    },
    /// A message's MCAP log time differs from its header `stamp_ns`.
    #[error("increment message {index}: MCAP log_time {log_time_ns} ns differs from header stamp_ns {stamp_ns}")]
    LogTime {
        /// Message index.
        index: usize,
        /// MCAP log time, ns.
        log_time_ns: u64,
        /// Header stamp, ns.
        stamp_ns: u64,
    },
    /// The `vctp.scenario` metadata record is malformed.
    #[error("metadata vctp.scenario key {key}: {problem}")]
    Scenario {
        /// The key.
        key: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// More than one `vctp.scenario` metadata record.
    #[error("more than one vctp.scenario metadata record")]
    DuplicateScenario,
    /// Validation: the recording has no increments.
    #[error("the recording has no increment messages (channel /vctp/map/increments)")]
    Empty,
    /// Validation: the first increment does not start a new map.
    #[error("increment message 0 does not carry the NEW_MAP flag")]
    FirstNotNewMap,
    /// Validation: stamps must not decrease.
    #[error("increment message {index}: stamp_ns {stamp_ns} is before the previous {previous_ns}")]
    StampDecreases {
        /// Message index.
        index: usize,
        /// This stamp, ns.
        stamp_ns: u64,
        /// Previous stamp, ns.
        previous_ns: u64,
    },
    /// Validation: the map refused an increment.
    #[error("increment message {index}: {cause}")]
    Increment {
        /// Message index.
        index: usize,
        /// The map's refusal.
        cause: crate::MapError,
    },
}

impl RecordingError {
    /// The error of a malformed `kind` record at index `record`, given the problem in
    /// words (for `map_err` on a record decoder).
    pub fn bad_record(record: usize, kind: &'static str) -> impl Fn(String) -> Self {
        move |problem| RecordingError::Record {
            record,
            kind,
            problem,
        }
    }

    /// Wraps `self` with the file it concerns.
    pub fn in_file(self, path: &std::path::Path) -> Self {
        RecordingError::File {
            path: path.to_path_buf(),
            cause: Box::new(self),
        }
    }
}

/// The mcap reader's error in words (its I/O variant says nothing about reading
/// from memory: there it means a compressed chunk does not decompress).
pub(crate) fn describe_mcap(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(cause) => {
            format!("a compressed chunk does not decompress (corrupt zstd/lz4 data: {cause})")
        }
        mcap::McapError::BytesAfterEndMagic => {
            "there are bytes after the MCAP end magic (e.g. two recordings concatenated); \
             a recording must be exactly one MCAP file"
                .to_string()
        }
        other => other.to_string(),
    }
}
