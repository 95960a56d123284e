//! Hardened reading of recordings from untrusted bytes (sans-io `LinearReader`).

use super::{
    records, scenario, RawMessage, RawRecording, ReadLimits, Recording, RecordingError,
    MESSAGE_ENCODING, SCENARIO_METADATA, SCHEMA_NAME, TOPIC,
};
use crate::{Increment, ScenarioInfo};
use ipc_types::codec::decode_increment;
use mcap::records::op;
use std::collections::BTreeMap;
use std::path::Path;

/// Decodes a recording from MCAP bytes with default [`ReadLimits`].
pub fn decode_recording(bytes: &[u8]) -> Result<Recording, RecordingError> {
    decode_recording_with(bytes, &ReadLimits::default())
}

/// Decodes a recording from untrusted MCAP bytes. Every increment is checked to
/// decode (schema version, payload length, `log_time = stamp_ns`); value checks
/// against a map are [`super::validate`]'s job.
pub fn decode_recording_with(
    bytes: &[u8],
    limits: &ReadLimits,
) -> Result<Recording, RecordingError> {
    let mut increments = Vec::new();
    let scenario = read_inner(bytes, limits, |index, log_time_ns, data| {
        let (header, cells) = decode_increment(data).map_err(|cause| RecordingError::Message {
            index,
            log_time_ns,
            cause,
        })?;
        increments.push(Increment { header, cells });
        Ok(())
    })?;
    Ok(Recording {
        increments,
        scenario,
    })
}

/// Reads and decodes the recording in `path` (default [`ReadLimits`]); every error
/// names the file.
pub fn read_recording(path: &Path) -> Result<Recording, RecordingError> {
    let limits = ReadLimits::default();
    let bytes = read_file(path, &limits)?;
    decode_recording_with(&bytes, &limits).map_err(|e| e.in_file(path))
}

/// Reads the increment messages of untrusted MCAP bytes without decoding the cells
/// (each is still checked to decode), plus the scenario. For replayers: each
/// [`RawMessage::bytes`] is exactly the shared-memory header + payload.
pub fn read_raw(bytes: &[u8], limits: &ReadLimits) -> Result<RawRecording, RecordingError> {
    let mut messages = Vec::new();
    let scenario = read_inner(bytes, limits, |index, log_time_ns, data| {
        messages.push(RawMessage {
            index,
            log_time_ns,
            bytes: data.to_vec(),
        });
        Ok(())
    })?;
    Ok(RawRecording { messages, scenario })
}

/// Reads the file `path` with [`read_raw`] and default [`ReadLimits`]; every error
/// names the file.
pub fn read_raw_recording(path: &Path) -> Result<RawRecording, RecordingError> {
    let limits = ReadLimits::default();
    let bytes = read_file(path, &limits)?;
    read_raw(&bytes, &limits).map_err(|e| e.in_file(path))
}

/// The increment messages of untrusted MCAP bytes (default [`ReadLimits`]); see
/// [`read_raw`].
pub fn read_messages(bytes: &[u8]) -> Result<Vec<RawMessage>, RecordingError> {
    read_raw(bytes, &ReadLimits::default()).map(|r| r.messages)
}

/// Reads a whole file after checking its size against the limits; errors name it.
pub fn read_file(path: &Path, limits: &ReadLimits) -> Result<Vec<u8>, RecordingError> {
    use std::io::Read;
    let (file, len) = open_regular(path, limits)?;
    // The read is bounded too, in case the file grows while it is read.
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(limits.max_file_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|cause| RecordingError::Io { op: "read", cause }.in_file(path))?;
    if bytes.len() as u64 > limits.max_file_bytes {
        return Err(file_too_large(bytes.len() as u64, limits).in_file(path));
    }
    Ok(bytes)
}

/// The error for a file of `size` bytes over the limit.
pub(crate) fn file_too_large(size: u64, limits: &ReadLimits) -> RecordingError {
    RecordingError::TooLarge {
        what: "file",
        size,
        limit: limits.max_file_bytes,
    }
}

/// Opens `path` for reading if it is a regular file within the size limit: the
/// file and its length at opening. FIFOs, devices, directories and sockets are
/// refused (checked before opening and again on the opened file); errors name it.
pub fn open_regular(
    path: &Path,
    limits: &ReadLimits,
) -> Result<(std::fs::File, u64), RecordingError> {
    let io = |op: &'static str| {
        move |cause: std::io::Error| RecordingError::Io { op, cause }.in_file(path)
    };
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let not_regular = |t: std::fs::FileType| {
        let kind = if t.is_fifo() {
            "FIFO (named pipe)"
        } else if t.is_char_device() {
            "character device"
        } else if t.is_block_device() {
            "block device"
        } else if t.is_dir() {
            "directory"
        } else if t.is_socket() {
            "socket"
        } else {
            "special file"
        };
        RecordingError::NotRegularFile { kind }.in_file(path)
    };
    // Checked before opening (opening a FIFO for reading blocks until a writer
    // appears), and again on the opened file: O_NONBLOCK makes a FIFO swapped in
    // between open at once instead of blocking.
    let meta = std::fs::metadata(path).map_err(io("stat"))?;
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(io("open"))?;
    let meta = file.metadata().map_err(io("stat"))?;
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    if meta.len() > limits.max_file_bytes {
        return Err(file_too_large(meta.len(), limits).in_file(path));
    }
    Ok((file, meta.len()))
}

struct ChannelInfo {
    topic: String,
    is_increments: bool,
}

/// Runs the hardened linear reader over `bytes` ([`super::linear::for_each_record`]),
/// checks the increment channel and hands every increment message (index, log
/// time, bytes) to `on_message`, after checking that it decodes and that its log
/// time equals its stamp.
fn read_inner(
    bytes: &[u8],
    limits: &ReadLimits,
    mut on_message: impl FnMut(usize, u64, &[u8]) -> Result<(), RecordingError>,
) -> Result<Option<ScenarioInfo>, RecordingError> {
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let mut scenario: Option<ScenarioInfo> = None;
    let mut count = 0usize;
    let mut total_bytes = 0u64;
    super::linear::for_each_record(
        bytes,
        limits,
        |record, opcode, body| -> Result<(), RecordingError> {
            let bad = |kind| RecordingError::bad_record(record, kind);
            match opcode {
                op::SCHEMA => {
                    let s = records::schema(body).map_err(bad("schema"))?;
                    let value = (s.name, s.encoding);
                    if let Some(prev) = schemas.get(&s.id) {
                        if *prev != value {
                            return Err(bad("schema")(format!(
                                "schema ID {} redefined differently",
                                s.id
                            )));
                        }
                    }
                    schemas.insert(s.id, value);
                }
                op::CHANNEL => {
                    let c = records::channel(body).map_err(bad("channel"))?;
                    let is_increments = c.topic == TOPIC;
                    if is_increments {
                        check_increment_channel(&c, &schemas)?;
                    }
                    if let Some(prev) = channels.get(&c.id) {
                        if prev.topic != c.topic {
                            return Err(bad("channel")(format!(
                                "channel ID {} redefined with topic {:?} (was {:?})",
                                c.id, c.topic, prev.topic
                            )));
                        }
                    }
                    channels.insert(
                        c.id,
                        ChannelInfo {
                            topic: c.topic,
                            is_increments,
                        },
                    );
                }
                op::MESSAGE => {
                    let m = records::message(body).map_err(bad("message"))?;
                    let channel =
                        channels
                            .get(&m.channel_id)
                            .ok_or(RecordingError::UnknownChannel {
                                index: count,
                                channel_id: m.channel_id,
                            })?;
                    if !channel.is_increments {
                        return Ok(());
                    }
                    let index = count;
                    count += 1;
                    if count > limits.max_messages {
                        return Err(RecordingError::TooLarge {
                            what: "increment message count",
                            size: count as u64,
                            limit: limits.max_messages as u64,
                        });
                    }
                    total_bytes += m.data.len() as u64;
                    if total_bytes > limits.max_total_message_bytes {
                        return Err(RecordingError::TooLarge {
                            what: "total increment message size",
                            size: total_bytes,
                            limit: limits.max_total_message_bytes,
                        });
                    }
                    check_message(index, m.log_time_ns, m.data)?;
                    on_message(index, m.log_time_ns, m.data)?;
                }
                op::METADATA => {
                    let md = records::metadata(body).map_err(bad("metadata"))?;
                    if md.name == SCENARIO_METADATA {
                        if scenario.is_some() {
                            return Err(RecordingError::DuplicateScenario);
                        }
                        scenario = Some(scenario::from_metadata(&md.entries)?);
                    }
                }
                // Header, footer, indexes, statistics, attachments, data end: not used
                // (their integrity is covered by the section CRCs).
                _ => {}
            }
            Ok(())
        },
    )?;
    Ok(scenario)
}

fn check_increment_channel(
    c: &records::ChannelRecord,
    schemas: &BTreeMap<u16, (String, String)>,
) -> Result<(), RecordingError> {
    let bad = |problem: String| RecordingError::Channel {
        channel_id: c.id,
        topic: c.topic.clone(),
        problem,
    };
    if c.message_encoding != MESSAGE_ENCODING {
        return Err(bad(format!(
            "message_encoding is {:?}, expected {MESSAGE_ENCODING:?}",
            c.message_encoding
        )));
    }
    match schemas.get(&c.schema_id) {
        None => Err(bad(format!(
            "schema ID {} is not defined before the channel",
            c.schema_id
        ))),
        Some((name, _)) if name != SCHEMA_NAME => Err(bad(format!(
            "schema name is {name:?}, expected {SCHEMA_NAME:?}"
        ))),
        Some(_) => Ok(()),
    }
}

/// Checks that a message decodes as a v1 increment and that its log time is its stamp.
fn check_message(index: usize, log_time_ns: u64, data: &[u8]) -> Result<(), RecordingError> {
    let header =
        ipc_types::MapIncrementHeader::decode(data).map_err(|cause| RecordingError::Message {
            index,
            log_time_ns,
            cause,
        })?;
    // Version and payload length: decode_increment's checks, without building cells.
    if header.schema_version != ipc_types::PROTOCOL_VERSION {
        return Err(RecordingError::Message {
            index,
            log_time_ns,
            cause: ipc_types::DecodeError::SchemaVersion {
                found: header.schema_version,
                expected: ipc_types::PROTOCOL_VERSION,
            },
        });
    }
    let payload = data.len() - ipc_types::MapIncrementHeader::SIZE;
    let need = header
        .cell_count()
        .and_then(|n| n.checked_mul(ipc_types::MapCell::SIZE));
    if need != Some(payload) {
        return Err(RecordingError::Message {
            index,
            log_time_ns,
            cause: ipc_types::DecodeError::PayloadLength {
                len: payload,
                need: need.unwrap_or(usize::MAX),
                patch_w: header.patch_w,
                patch_h: header.patch_h,
            },
        });
    }
    if header.stamp_ns != log_time_ns {
        return Err(RecordingError::LogTime {
            index,
            log_time_ns,
            stamp_ns: header.stamp_ns,
        });
    }
    Ok(())
}
