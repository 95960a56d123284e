//! MCAP recordings: round trips, clean errors on bad content, validation by replay,
//! and an in-process corruption sweep (truncations and byte flips) over zstd, lz4 and
//! uncompressed chunks that must yield clean errors or the original data, never a
//! panic or an abort.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::codec::encode_increment;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use std::collections::BTreeMap;
use terrain::recording::{
    decode_recording, decode_recording_with, encode_recording, encode_recording_with,
    read_messages, read_raw_recording, read_recording, validate, write_recording, ChunkCompression,
    FramingError, ReadLimits, Recording, RecordingError, WriteParams, MESSAGE_ENCODING,
    SCHEMA_NAME, TOPIC,
};
use terrain::{Increment, ScenarioInfo};

const W: u32 = 12;
const H: u32 = 10;

fn header(flags: u32, seq: u64, i0: u32, j0: u32, pw: u32, ph: u32) -> MapIncrementHeader {
    MapIncrementHeader {
        schema_version: 1,
        flags,
        seq,
        stamp_ns: 1_000_000_000 + seq * 100_000_000,
        sent_ns: 0,
        map_id: 42,
        origin_x_m: -2.0,
        origin_y_m: 1.5,
        resolution_m: 0.2,
        width: W,
        height: H,
        patch_i0: i0,
        patch_j0: j0,
        patch_w: pw,
        patch_h: ph,
        reserved: 0,
    }
}

fn cell(i: u32, j: u32, k: u64) -> MapCell {
    let z = 0.01 * i as f32 + 0.02 * j as f32 + 0.001 * k as f32;
    let mut flags = 0u8;
    if (i + j) % 5 != 0 {
        flags |= cell_flags::GEOMETRY_OBSERVED;
    }
    if (i * 3 + j) % 4 != 0 {
        flags |= cell_flags::SURFACE_OBSERVED;
    }
    if i == 7 && j == 3 {
        flags |= cell_flags::OBSTRUCTION;
    }
    if i < 2 && j < 2 {
        flags |= cell_flags::INFERRED;
    }
    let geo = flags & cell_flags::GEOMETRY_OBSERVED != 0;
    let surf = flags & cell_flags::SURFACE_OBSERVED != 0;
    MapCell {
        z_support_m: if geo { z } else { f32::NAN },
        z_upper_m: if (i + k as u32) % 3 == 0 {
            z + 0.1
        } else {
            f32::NAN
        },
        confidence: if surf {
            0.5 + 0.05 * (j % 10) as f32
        } else {
            0.0
        },
        surface: if surf { 1 + ((i + j) % 7) as u8 } else { 0 },
        flags,
        reserved: 0,
    }
}

fn patch(flags: u32, seq: u64, i0: u32, j0: u32, pw: u32, ph: u32) -> Increment {
    let h = header(flags, seq, i0, j0, pw, ph);
    let mut cells = Vec::new();
    for j in j0..j0 + ph {
        for i in i0..i0 + pw {
            cells.push(cell(i, j, seq));
        }
    }
    Increment { header: h, cells }
}

fn scenario() -> ScenarioInfo {
    ScenarioInfo {
        family: "hidden-object".into(),
        variant: 3,
        start_x_m: -1.3,
        start_y_m: 2.1,
        start_psi_deg: 45.0,
        goal_x_m: 0.1 + 0.2,
        goal_y_m: 3.3,
    }
}

fn sample() -> Recording {
    Recording {
        increments: vec![
            patch(increment_flags::NEW_MAP, 1, 0, 0, W, H),
            patch(0, 2, 3, 2, 3, 4),
            patch(0, 3, 0, 6, 5, 4),
            patch(0, 4, 9, 0, 3, 2),
            patch(0, 5, 4, 4, 1, 1),
        ],
        scenario: Some(scenario()),
    }
}

/// Bit-exact comparison (NaN-safe): the message bytes of every increment.
fn message_bytes(rec: &Recording) -> Vec<Vec<u8>> {
    rec.increments
        .iter()
        .map(|i| encode_increment(&i.header, &i.cells))
        .collect()
}

fn same(a: &Recording, b: &Recording) -> bool {
    message_bytes(a) == message_bytes(b) && a.scenario == b.scenario
}

fn params(compression: ChunkCompression) -> WriteParams {
    // Small chunks: several chunks per file, so chunk boundaries get corrupted too.
    WriteParams {
        compression,
        chunk_size_bytes: 1024,
    }
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vctp-recording-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Writes a file with the raw mcap writer, for content our writer never produces.
fn raw_mcap(
    schema_name: &str,
    message_encoding: &str,
    messages: &[(u64, Vec<u8>)],
    metadata: Option<BTreeMap<String, String>>,
) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let sid = w
        .add_schema(schema_name, "vctp.layout+json", b"{}")
        .unwrap();
    let cid = w
        .add_channel(sid, TOPIC, message_encoding, &BTreeMap::new())
        .unwrap();
    if let Some(m) = metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: "vctp.scenario".into(),
            metadata: m,
        })
        .unwrap();
    }
    for (k, (t, data)) in messages.iter().enumerate() {
        let h = mcap::records::MessageHeader {
            channel_id: cid,
            sequence: k as u32,
            log_time: *t,
            publish_time: *t,
        };
        w.write_to_known_channel(&h, data).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn round_trip_every_compression() {
    let rec = sample();
    for c in [
        ChunkCompression::None,
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
    ] {
        let bytes = encode_recording_with(&rec, &params(c)).unwrap();
        let back = decode_recording(&bytes).unwrap();
        assert!(same(&rec, &back), "{c:?}");
    }
    let back = decode_recording(&encode_recording(&rec).unwrap()).unwrap();
    assert!(same(&rec, &back));
    let none = Recording {
        increments: rec.increments.clone(),
        scenario: None,
    };
    let back = decode_recording(&encode_recording(&none).unwrap()).unwrap();
    assert!(same(&none, &back) && back.scenario.is_none());
}

#[test]
fn file_round_trip_and_errors_name_the_file() {
    let rec = sample();
    let path = temp_path("roundtrip.mcap");
    write_recording(&path, &rec).unwrap();
    assert!(same(&rec, &read_recording(&path).unwrap()));
    let raw = read_raw_recording(&path).unwrap();
    assert_eq!(raw.scenario, rec.scenario);
    assert_eq!(raw.messages.len(), rec.increments.len());

    let missing = temp_path("does-not-exist.mcap");
    let e = read_recording(&missing).unwrap_err().to_string();
    assert!(e.contains("does-not-exist.mcap"), "{e}");

    let mut bytes = std::fs::read(&path).unwrap();
    bytes.truncate(bytes.len() / 2);
    let cut = temp_path("cut.mcap");
    std::fs::write(&cut, &bytes).unwrap();
    // Cut inside a record: the framing pre-pass names the record and its length.
    let cut_named = |e: &str| {
        e.contains("cut.mcap")
            && e.contains("MCAP framing")
            && (e.contains("overflows the input") || e.contains("truncated record"))
    };
    let e = read_recording(&cut).unwrap_err().to_string();
    assert!(cut_named(&e), "{e}");
    let e = read_raw_recording(&cut).unwrap_err().to_string();
    assert!(cut_named(&e), "{e}");
    std::fs::remove_file(&path).ok();
    std::fs::remove_file(&cut).ok();
}

#[test]
fn raw_messages_are_the_shared_memory_bytes() {
    let rec = sample();
    let msgs = read_messages(&encode_recording(&rec).unwrap()).unwrap();
    assert_eq!(msgs.len(), rec.increments.len());
    for (k, (m, inc)) in msgs.iter().zip(&rec.increments).enumerate() {
        assert_eq!(m.index, k);
        assert_eq!(m.log_time_ns, inc.header.stamp_ns);
        assert_eq!(m.bytes, encode_increment(&inc.header, &inc.cells));
        assert_eq!(m.bytes.len(), 88 + 16 * inc.cells.len());
    }
}

#[test]
fn wrong_schema_version_is_a_clean_error() {
    let mut rec = sample();
    rec.increments[3].header.schema_version = 2;
    let e = decode_recording(&encode_recording(&rec).unwrap()).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Message {
                index: 3,
                cause: ipc_types::DecodeError::SchemaVersion {
                    found: 2,
                    expected: 1
                },
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("increment message 3"), "{e}");
}

#[test]
fn wrong_payload_length_is_a_clean_error() {
    let mut rec = sample();
    rec.increments[1].cells.pop();
    let e = decode_recording(&encode_recording(&rec).unwrap()).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Message {
                index: 1,
                cause: ipc_types::DecodeError::PayloadLength { .. },
                ..
            }
        ),
        "{e}"
    );
    let short = raw_mcap(
        SCHEMA_NAME,
        MESSAGE_ENCODING,
        &[(5, vec![1, 0, 0, 0])],
        None,
    );
    let e = decode_recording(&short).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Message {
                index: 0,
                cause: ipc_types::DecodeError::ShortHeader { .. },
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn log_time_must_equal_stamp() {
    let inc = &sample().increments[0];
    let bytes = encode_increment(&inc.header, &inc.cells);
    let file = raw_mcap(
        SCHEMA_NAME,
        MESSAGE_ENCODING,
        &[(inc.header.stamp_ns + 1, bytes)],
        None,
    );
    let e = decode_recording(&file).unwrap_err();
    assert!(matches!(e, RecordingError::LogTime { index: 0, .. }), "{e}");
}

#[test]
fn wrong_channel_format_is_refused() {
    let inc = &sample().increments[0];
    let m = vec![(
        inc.header.stamp_ns,
        encode_increment(&inc.header, &inc.cells),
    )];
    let e = decode_recording(&raw_mcap("other.Schema", MESSAGE_ENCODING, &m, None)).unwrap_err();
    assert!(
        matches!(e, RecordingError::Channel { .. }) && e.to_string().contains("schema name"),
        "{e}"
    );
    let e = decode_recording(&raw_mcap(SCHEMA_NAME, "json", &m, None)).unwrap_err();
    assert!(
        matches!(e, RecordingError::Channel { .. }) && e.to_string().contains("message_encoding"),
        "{e}"
    );
    // The same file with the right strings reads.
    let ok = decode_recording(&raw_mcap(SCHEMA_NAME, MESSAGE_ENCODING, &m, None)).unwrap();
    assert_eq!(ok.increments.len(), 1);
}

#[test]
fn bad_scenario_metadata_names_the_key() {
    let mut md: BTreeMap<String, String> = [
        ("family", "hidden-object"),
        ("variant", "2"),
        ("start_x_m", "1.5"),
        ("start_y_m", "-2"),
        ("start_psi_deg", "90"),
        ("goal_x_m", "10.25"),
        ("goal_y_m", "3"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let file = raw_mcap(SCHEMA_NAME, MESSAGE_ENCODING, &[], Some(md.clone()));
    let s = decode_recording(&file).unwrap().scenario.unwrap();
    assert_eq!(
        (s.variant, s.start_y_m, s.goal_x_m, s.family.as_str()),
        (2, -2.0, 10.25, "hidden-object")
    );
    md.insert("goal_y_m".into(), "NaN".into());
    let file = raw_mcap(SCHEMA_NAME, MESSAGE_ENCODING, &[], Some(md.clone()));
    let e = decode_recording(&file).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Scenario {
                key: "goal_y_m",
                ..
            }
        ),
        "{e}"
    );
    md.remove("start_psi_deg");
    let file = raw_mcap(SCHEMA_NAME, MESSAGE_ENCODING, &[], Some(md));
    let e = decode_recording(&file).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Scenario {
                key: "start_psi_deg",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn limits_are_enforced() {
    let bytes = encode_recording(&sample()).unwrap();
    let few = ReadLimits {
        max_messages: 2,
        ..ReadLimits::default()
    };
    let e = decode_recording_with(&bytes, &few).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::TooLarge {
                what: "increment message count",
                ..
            }
        ),
        "{e}"
    );
    let small = ReadLimits {
        max_total_message_bytes: 1000,
        ..ReadLimits::default()
    };
    let e = decode_recording_with(&bytes, &small).unwrap_err();
    assert!(matches!(e, RecordingError::TooLarge { .. }), "{e}");
    let short_records = ReadLimits {
        max_record_bytes: 512,
        ..ReadLimits::default()
    };
    let e = decode_recording_with(&bytes, &short_records).unwrap_err();
    assert!(matches!(e, RecordingError::Container { .. }), "{e}");
    let tiny_file = ReadLimits {
        max_file_bytes: 100,
        ..ReadLimits::default()
    };
    let e = decode_recording_with(&bytes, &tiny_file).unwrap_err();
    assert!(
        matches!(e, RecordingError::TooLarge { what: "file", .. }),
        "{e}"
    );
}

#[test]
fn validate_replays_into_a_map() {
    let rec = sample();
    let map = validate(&rec).unwrap();
    assert_eq!(
        (map.geometry().width, map.geometry().height, map.map_id()),
        (W, H, 42)
    );
    // Cell (4, 4) was last written by increment seq 5.
    let c = map.cell(map.geometry().index(4, 4));
    let expect = cell(4, 4, 5);
    assert_eq!((c.flags, c.surface), (expect.flags, expect.surface));
    assert_eq!(c.z_support_m.to_bits(), expect.z_support_m.to_bits());
    // Cell (11, 9) only by seq 1.
    let c = map.cell(map.geometry().index(11, 9));
    let expect = cell(11, 9, 1);
    assert_eq!((c.flags, c.surface), (expect.flags, expect.surface));
}

#[test]
fn validate_reports_the_first_bad_increment() {
    let mut rec = sample();
    rec.increments[2].cells[3].flags |= cell_flags::SURFACE_OBSERVED;
    rec.increments[2].cells[3].surface = 1;
    rec.increments[2].cells[3].confidence = 2.0;
    rec.increments[4].header.width = 99;
    // Decoding accepts value errors; validation names the first bad message.
    let back = decode_recording(&encode_recording(&rec).unwrap()).unwrap();
    let e = validate(&back).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Increment {
                index: 2,
                cause: terrain::MapError::InvalidCell {
                    field: "confidence",
                    ..
                }
            }
        ),
        "{e}"
    );

    let mut rec = sample();
    rec.increments[4].header.width = 99;
    let e = validate(&rec).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::Increment {
                index: 4,
                cause: terrain::MapError::GeometryMismatch { .. }
            }
        ),
        "{e}"
    );

    let mut rec = sample();
    rec.increments[0].header.flags = 0;
    assert!(matches!(
        validate(&rec).unwrap_err(),
        RecordingError::FirstNotNewMap
    ));

    let mut rec = sample();
    rec.increments[3].header.stamp_ns = 0;
    let e = validate(&rec).unwrap_err();
    assert!(
        matches!(e, RecordingError::StampDecreases { index: 3, .. }),
        "{e}"
    );

    let empty = Recording {
        increments: vec![],
        scenario: None,
    };
    assert!(matches!(
        validate(&empty).unwrap_err(),
        RecordingError::Empty
    ));
}

#[derive(Default, Debug)]
struct Sweep {
    cases: usize,
    errors: usize,
    intact: usize,
    changed: usize,
}

impl Sweep {
    fn run(&mut self, original: &Recording, bytes: &[u8]) {
        self.cases += 1;
        // A panic inside the reader fails this test; an abort kills the binary.
        match decode_recording(bytes) {
            Err(e) => {
                assert!(!e.to_string().is_empty());
                self.errors += 1;
            }
            Ok(r) if same(original, &r) => self.intact += 1,
            Ok(_) => self.changed += 1,
        }
    }
}

#[test]
fn corruption_sweep_never_panics_or_aborts() {
    let rec = sample();
    for c in [
        ChunkCompression::None,
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
    ] {
        let bytes = encode_recording_with(&rec, &params(c)).unwrap();
        // Every truncation is an error (at least the end magic is missing).
        let mut cut = Sweep::default();
        for len in 0..bytes.len() {
            cut.run(&rec, &bytes[..len]);
        }
        assert_eq!(cut.errors, bytes.len(), "{c:?} truncations: {cut:?}");
        // Byte flips: every position with one pattern, then pseudo-random
        // (position, value) pairs.
        let mut flips = Sweep::default();
        for pos in 0..bytes.len() {
            let mut b = bytes.clone();
            b[pos] ^= 0x5A;
            flips.run(&rec, &b);
        }
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..600 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mut b = bytes.clone();
            let pos = (state % bytes.len() as u64) as usize;
            let value = (state >> 32) as u8;
            if b[pos] == value {
                continue;
            }
            b[pos] = value;
            flips.run(&rec, &b);
        }
        eprintln!(
            "{c:?}: {} bytes; truncations {cut:?}; flips {flips:?}",
            bytes.len()
        );
        // Everything a recording uses is CRC-protected: a flip is either detected or
        // lands where it does not change the recording's content.
        assert_eq!(flips.changed, 0, "{c:?} flips: {flips:?}");
        assert!(
            flips.errors > flips.cases * 9 / 10,
            "{c:?} flips: {flips:?}"
        );
    }
}

/// Offsets of the top-level records (opcode byte) of an MCAP file.
fn top_level_records(bytes: &[u8]) -> Vec<(usize, u8)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((at, bytes[at]));
        at += 9 + len;
    }
    out
}

#[test]
fn huge_length_fields_are_refused() {
    for c in [
        ChunkCompression::None,
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
    ] {
        let bytes = encode_recording_with(&sample(), &params(c)).unwrap();
        let records = top_level_records(&bytes);
        // A record length of 2⁶⁴ − 1.
        let mut b = bytes.clone();
        b[9..17].copy_from_slice(&u64::MAX.to_le_bytes());
        let e = decode_recording(&b).unwrap_err();
        assert!(
            matches!(
                e,
                RecordingError::Framing {
                    cause: FramingError::RecordOverflows {
                        offset: 8,
                        len: u64::MAX,
                        ..
                    }
                }
            ),
            "{c:?}: {e}"
        );
        // A chunk claiming 1 TiB uncompressed (and, separately, compressed) data.
        let (chunk, _) = *records.iter().find(|(_, op)| *op == 0x06).unwrap();
        for field in [16usize, 0] {
            let mut b = bytes.clone();
            let at = if field == 16 {
                chunk + 9 + 16
            } else {
                // compressed_size follows the compression string.
                let n = u32::from_le_bytes(b[chunk + 9 + 28..chunk + 9 + 32].try_into().unwrap());
                chunk + 9 + 32 + n as usize
            };
            b[at..at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
            let e = decode_recording(&b).unwrap_err();
            // The uncompressed size is the reader's to check; a records section
            // longer than its chunk is the framing pre-pass's.
            let ok = if field == 16 {
                matches!(e, RecordingError::Container { .. })
            } else {
                matches!(
                    e,
                    RecordingError::Framing {
                        cause: FramingError::ChunkRecords {
                            records_len: 1_099_511_627_776,
                            ..
                        }
                    }
                )
            };
            assert!(ok, "{c:?} field {field}: {e}");
        }
    }
}

/// Fuzz regression (`fuzz/` target `read_recording`, docs/fuzzing.md): an
/// uncompressed chunk without CRC whose records section (4 bytes) is shorter than
/// one record header (9 bytes). mcap 0.26's LinearReader subtracts the record size
/// from the chunk's remaining bytes unchecked (a panic with overflow checks); the
/// framing pre-pass refuses the file before the reader sees it, naming the chunk.
#[test]
fn chunk_shorter_than_its_first_record_is_an_error() {
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&48_378_511_622_144u64.to_le_bytes()); // message_start_time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message_end_time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // uncompressed_size
    chunk.extend_from_slice(&0u32.to_le_bytes()); // uncompressed_crc: not computed
    chunk.extend_from_slice(&0u32.to_le_bytes()); // compression: "" (none)
    chunk.extend_from_slice(&4u64.to_le_bytes()); // records length
    chunk.extend_from_slice(&[0; 9]); // opcode 0, length 0: 9 bytes > 4
    for record_len in [1051, chunk.len() as u64] {
        let mut file = b"\x89MCAP0\r\n".to_vec();
        file.push(0x06);
        file.extend_from_slice(&record_len.to_le_bytes());
        file.extend_from_slice(&chunk);
        let e = decode_recording(&file).unwrap_err();
        let named = match &e {
            // The chunk record says 1051 bytes, the file holds 57 after its header.
            RecordingError::Framing {
                cause: FramingError::RecordOverflows { offset: 8, len, .. },
            } => *len == 1051,
            RecordingError::Framing {
                cause:
                    FramingError::ChunkTruncatedHeader {
                        chunk: 8, have: 4, ..
                    },
            } => record_len != 1051,
            _ => false,
        };
        assert!(named, "chunk record length {record_len}: {e}");
    }
}
