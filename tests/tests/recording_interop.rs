//! MCAP interop with an independent implementation: the PyPI `mcap` package plus
//! Python `struct`, following docs/recording.md and docs/ipc.md only.
//! (a) Python writes a recording, Rust's `read_recording` must yield exactly the
//! cells, geometry and scenario; (b) Rust writes one, Python must find the channel
//! and schema and decode the first message to exactly the same values.
//! The packages of tests/python/requirements.txt come from the test venv
//! (`vctp_tests::python_env`); fails (does not skip) without them.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::codec::encode_increment;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use terrain::recording::{
    read_recording, write_recording, Recording, MESSAGE_ENCODING, SCHEMA_ENCODING, SCHEMA_NAME,
    TOPIC,
};
use terrain::{Increment, ScenarioInfo};

const INSTALL_HINT: &str = "see tests/python/requirements.txt and vctp_tests::python_env";

fn python_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("python")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vctp-interop-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a script of tests/python with the test venv's interpreter; fails clearly if
/// it or the packages are missing.
fn python(script: &str, args: &[&str]) -> String {
    let interpreter = vctp_tests::python_env::python();
    let probe = Command::new(&interpreter)
        .args(["-c", "import mcap, zstandard, lz4"])
        .output()
        .unwrap_or_else(|e| panic!("{} cannot run ({e}): {INSTALL_HINT}", interpreter.display()));
    assert!(
        probe.status.success(),
        "{} lacks the mcap/zstandard/lz4 packages ({}): {INSTALL_HINT}",
        interpreter.display(),
        String::from_utf8_lossy(&probe.stderr).trim()
    );
    let out = Command::new(&interpreter)
        .arg(python_dir().join(script))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{script} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn header(flags: u32, seq: u64, i0: u32, j0: u32, w: u32, h: u32) -> MapIncrementHeader {
    MapIncrementHeader {
        schema_version: 1,
        flags,
        seq,
        stamp_ns: 1_700_000_000_123_456_789 + seq * 50_000_000,
        sent_ns: 0,
        map_id: 0xDEAD_BEEF_1234_5678,
        origin_x_m: -12.345678901,
        origin_y_m: 1e-3,
        resolution_m: 0.2,
        width: 9,
        height: 7,
        patch_i0: i0,
        patch_j0: j0,
        patch_w: w,
        patch_h: h,
        reserved: 0,
    }
}

fn cell(i: u32, j: u32, seq: u64) -> MapCell {
    let k = (i * 7 + j * 3 + seq as u32) % 6;
    let flags = [
        0,
        cell_flags::GEOMETRY_OBSERVED,
        cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
        cell_flags::SURFACE_OBSERVED,
        cell_flags::GEOMETRY_OBSERVED | cell_flags::OBSTRUCTION,
        cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED | cell_flags::INFERRED,
    ][k as usize];
    let z = -0.3 + 0.0137 * i as f32 + 0.0211 * j as f32 + 0.001 * seq as f32;
    let geo = flags & cell_flags::GEOMETRY_OBSERVED != 0;
    let surf = flags & cell_flags::SURFACE_OBSERVED != 0;
    MapCell {
        z_support_m: if geo { z } else { f32::NAN },
        z_upper_m: if geo && i % 2 == 0 {
            z + 0.45
        } else {
            f32::NAN
        },
        confidence: if surf {
            1.0 / (1.0 + (i + j) as f32)
        } else {
            0.0
        },
        surface: if surf { 1 + ((i + 2 * j) % 7) as u8 } else { 0 },
        flags,
        reserved: 0,
    }
}

fn patch(flags: u32, seq: u64, i0: u32, j0: u32, w: u32, h: u32) -> Increment {
    let mut cells = Vec::new();
    for j in j0..j0 + h {
        for i in i0..i0 + w {
            cells.push(cell(i, j, seq));
        }
    }
    Increment {
        header: header(flags, seq, i0, j0, w, h),
        cells,
    }
}

fn sample() -> Recording {
    Recording {
        increments: vec![
            patch(increment_flags::NEW_MAP, 1, 0, 0, 9, 7),
            patch(0, 2, 2, 1, 4, 3),
            patch(0, 3, 8, 6, 1, 1),
        ],
        scenario: Some(ScenarioInfo {
            family: "slope-band".into(),
            variant: 7,
            start_x_m: -11.9,
            start_y_m: 0.30000000000000004,
            start_psi_deg: -22.5,
            goal_x_m: -10.4,
            goal_y_m: 1.1,
        }),
    }
}

fn opt(v: f32) -> Value {
    if v.is_nan() {
        Value::Null
    } else {
        json!(f64::from(v))
    }
}

fn header_json(h: &MapIncrementHeader) -> Value {
    json!({
        "schema_version": h.schema_version, "flags": h.flags, "seq": h.seq,
        "stamp_ns": h.stamp_ns, "sent_ns": h.sent_ns, "map_id": h.map_id,
        "origin_x_m": h.origin_x_m, "origin_y_m": h.origin_y_m,
        "resolution_m": f64::from(h.resolution_m), "width": h.width, "height": h.height,
        "patch_i0": h.patch_i0, "patch_j0": h.patch_j0, "patch_w": h.patch_w,
        "patch_h": h.patch_h, "reserved": h.reserved,
    })
}

fn cells_json(cells: &[MapCell]) -> Value {
    cells
        .iter()
        .map(|c| {
            json!([
                opt(c.z_support_m),
                opt(c.z_upper_m),
                f64::from(c.confidence),
                c.surface,
                c.flags
            ])
        })
        .collect()
}

fn spec_json(rec: &Recording) -> Value {
    let s = rec.scenario.as_ref().unwrap();
    json!({
        "scenario": {
            "family": s.family, "variant": s.variant, "start_x_m": s.start_x_m,
            "start_y_m": s.start_y_m, "start_psi_deg": s.start_psi_deg,
            "goal_x_m": s.goal_x_m, "goal_y_m": s.goal_y_m,
        },
        "increments": rec.increments.iter().map(|i| json!({
            "header": header_json(&i.header), "cells": cells_json(&i.cells),
        })).collect::<Vec<_>>(),
    })
}

#[test]
fn python_written_recording_reads_exactly_in_rust() {
    let rec = sample();
    let dir = temp_dir("py-writes");
    let spec = dir.join("spec.json");
    std::fs::write(&spec, spec_json(&rec).to_string()).unwrap();
    for (compression, extra) in [("zstd", None), ("lz4", Some("--data-crc")), ("none", None)] {
        let out = dir.join(format!("py-{compression}.mcap"));
        let mut args = vec![
            spec.to_str().unwrap(),
            out.to_str().unwrap(),
            "--compression",
            compression,
        ];
        args.extend(extra);
        python("write_recording.py", &args);
        let back = read_recording(&out).unwrap_or_else(|e| panic!("{compression}: {e}"));
        assert_eq!(back.scenario, rec.scenario, "{compression}");
        assert_eq!(back.increments.len(), rec.increments.len(), "{compression}");
        for (k, (a, b)) in back.increments.iter().zip(&rec.increments).enumerate() {
            assert_eq!(a.header, b.header, "{compression} increment {k}");
            // Bit-exact cells (NaN-safe).
            assert_eq!(
                encode_increment(&a.header, &a.cells),
                encode_increment(&b.header, &b.cells),
                "{compression} increment {k}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Compares JSON trees; numbers to within 2 f64 ulps, since serde_json's default
/// float parser is not correctly rounded (f32 fields are then still bit-exact).
fn same_values(path: &str, got: &Value, want: &Value) {
    match (got, want) {
        (Value::Number(a), Value::Number(b)) if a.is_f64() || b.is_f64() => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                "{path}: {a} != {b}"
            );
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{path}: length");
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                same_values(&format!("{path}[{k}]"), x, y);
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            assert_eq!(a.len(), b.len(), "{path}: keys {a:?} vs {b:?}");
            for (k, y) in b {
                same_values(&format!("{path}.{k}"), &a[k], y);
            }
        }
        _ => assert_eq!(got, want, "{path}"),
    }
}

/// Byte flips over a Python-written file without a data-section CRC (the Python
/// writer's default): the reader must never panic or abort; flips outside the CRC'd
/// chunks (e.g. in the scenario metadata) may read as different but valid data.
#[test]
fn flips_in_a_python_written_file_are_clean() {
    let rec = sample();
    let dir = temp_dir("py-flips");
    let spec = dir.join("spec.json");
    std::fs::write(&spec, spec_json(&rec).to_string()).unwrap();
    let out = dir.join("py.mcap");
    python(
        "write_recording.py",
        &[spec.to_str().unwrap(), out.to_str().unwrap()],
    );
    let bytes = std::fs::read(&out).unwrap();
    let (mut errors, mut intact, mut changed) = (0, 0, 0);
    for pos in 0..bytes.len() {
        let mut b = bytes.clone();
        b[pos] ^= 0xA5;
        match terrain::recording::decode_recording(&b) {
            Err(_) => errors += 1,
            Ok(r) if r.scenario == rec.scenario && r.increments.len() == rec.increments.len() => {
                intact += 1
            }
            Ok(_) => changed += 1,
        }
    }
    eprintln!(
        "{} flips: {errors} errors, {intact} intact, {changed} changed",
        bytes.len()
    );
    assert!(
        errors > bytes.len() / 2,
        "{errors} errors of {}",
        bytes.len()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rust_written_recording_reads_in_python() {
    let rec = sample();
    let path = temp_dir("rust-writes").join("rust.mcap");
    write_recording(&path, &rec).unwrap();
    let printed = python("read_first_message.py", &[path.to_str().unwrap()]);
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
    let out: Value = serde_json::from_str(&printed).unwrap();
    assert_eq!(out["topic"], TOPIC);
    assert_eq!(out["message_encoding"], MESSAGE_ENCODING);
    assert_eq!(out["schema_name"], SCHEMA_NAME);
    assert_eq!(out["schema_encoding"], SCHEMA_ENCODING);
    assert!(out["schema_data_len"].as_u64().unwrap() > 100);
    assert_eq!(out["message_count"], rec.increments.len());
    let first = &rec.increments[0];
    assert_eq!(out["log_time"], first.header.stamp_ns);
    same_values("header", &out["header"], &header_json(&first.header));
    same_values("cells", &out["cells"], &cells_json(&first.cells));
    let s = rec.scenario.as_ref().unwrap();
    let md = &out["scenario"];
    assert_eq!(md["family"], s.family.as_str());
    assert_eq!(md["variant"], s.variant.to_string());
    for (key, v) in [
        ("start_x_m", s.start_x_m),
        ("start_y_m", s.start_y_m),
        ("start_psi_deg", s.start_psi_deg),
        ("goal_x_m", s.goal_x_m),
        ("goal_y_m", s.goal_y_m),
    ] {
        let text = md[key]
            .as_str()
            .unwrap_or_else(|| panic!("metadata key {key} missing"));
        assert_eq!(text.parse::<f64>().unwrap(), v, "{key}");
    }
}
