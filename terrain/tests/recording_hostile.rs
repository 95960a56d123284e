//! Hostile recording inputs (issue 13): non-regular files (FIFO, device,
//! directory), data after the MCAP end magic, the decompressed-bytes budget, and
//! value ranges of surface IDs, elevations and origins. Each is a clean error that
//! names the file or the increment, never a hang or a silent acceptance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use std::time::{Duration, Instant};
use terrain::recording::{
    decode_recording, decode_recording_with, encode_recording, read_raw_recording, read_recording,
    validate, ReadLimits, Recording, RecordingError,
};
use terrain::Increment;

const W: u32 = 8;
const H: u32 = 6;

fn full(seq: u64, z: f32) -> Increment {
    let header = MapIncrementHeader {
        schema_version: 1,
        flags: if seq == 1 {
            increment_flags::NEW_MAP
        } else {
            0
        },
        seq,
        stamp_ns: 1_000_000_000 + seq,
        sent_ns: 0,
        map_id: 7,
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        resolution_m: 0.2,
        width: W,
        height: H,
        patch_i0: 0,
        patch_j0: 0,
        patch_w: W,
        patch_h: H,
        reserved: 0,
    };
    let cell = MapCell {
        z_support_m: z,
        z_upper_m: f32::NAN,
        confidence: 1.0,
        surface: 2,
        flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
        reserved: 0,
    };
    Increment {
        header,
        cells: vec![cell; (W * H) as usize],
    }
}

fn rec(n: u64) -> Recording {
    Recording {
        increments: (1..=n).map(|s| full(s, 0.1)).collect(),
        scenario: None,
    }
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("vctp-hostile-rec-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `f` on a thread and fails the test if it does not return within 10 s.
fn within_10_s<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(10))
        .expect("the read did not return within 10 s")
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let path = dir().join("fifo.mcap");
    let _ = std::fs::remove_file(&path);
    let made = std::process::Command::new("mkfifo")
        .arg(&path)
        .status()
        .unwrap();
    assert!(made.success());
    let p = path.clone();
    let e = within_10_s(move || read_recording(&p).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("FIFO") && e.contains("fifo.mcap"), "{e}");
    let p = path.clone();
    let e = within_10_s(move || read_raw_recording(&p).map(|_| ())).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    let _ = std::fs::remove_file(&path);
}

#[test]
fn devices_and_directories_are_refused() {
    let e = within_10_s(|| read_recording(std::path::Path::new("/dev/zero")).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("character device") && e.contains("/dev/zero"),
        "{e}"
    );
    let d = dir();
    let e = read_recording(&d).unwrap_err().to_string();
    assert!(e.contains("directory"), "{e}");
}

#[test]
fn data_after_the_end_magic_is_refused() {
    let one = encode_recording(&rec(2)).unwrap();
    assert!(decode_recording(&one).is_ok());
    let mut two = one.clone();
    two.extend_from_slice(&one);
    let e = decode_recording(&two).unwrap_err().to_string();
    assert!(e.contains("after the MCAP end magic"), "{e}");
    let mut garbage = one.clone();
    garbage.extend_from_slice(b"x");
    let e = decode_recording(&garbage).unwrap_err().to_string();
    assert!(e.contains("after the MCAP end magic"), "{e}");
    // Through a file, the error names it.
    let path = dir().join("concatenated.mcap");
    std::fs::write(&path, &two).unwrap();
    let e = read_recording(&path).unwrap_err().to_string();
    assert!(e.contains("concatenated.mcap"), "{e}");
}

#[test]
fn the_decompressed_budget_bounds_the_whole_file() {
    // Highly compressible: many identical full-grid increments.
    let bytes = encode_recording(&rec(40)).unwrap();
    let limits = ReadLimits {
        max_decompressed_bytes: 10_000,
        ..ReadLimits::default()
    };
    let t = Instant::now();
    let e = decode_recording_with(&bytes, &limits).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::TooLarge {
                what: "total decompressed record size",
                ..
            }
        ),
        "{e}"
    );
    // Not a timing assertion on the machine: just that it stopped early.
    let _ = t.elapsed();
    assert!(decode_recording_with(&bytes, &ReadLimits::default()).is_ok());
    assert!(ReadLimits::default().max_decompressed_bytes <= 2 << 30);
}

fn first_error(mut r: Recording, edit: impl Fn(&mut Increment)) -> String {
    edit(&mut r.increments[1]);
    let back = decode_recording(&encode_recording(&r).unwrap()).unwrap();
    validate(&back).unwrap_err().to_string()
}

#[test]
fn value_ranges_are_enforced_naming_the_increment() {
    let e = first_error(rec(3), |i| i.cells[5].surface = 255);
    assert!(
        e.contains("increment message 1") && e.contains("surface"),
        "{e}"
    );
    let e = first_error(rec(3), |i| i.cells[0].z_support_m = 3e38);
    assert!(
        e.contains("z_support_m") && e.contains("elevation range"),
        "{e}"
    );
    let e = first_error(rec(3), |i| {
        i.cells[0].z_support_m = 0.0;
        i.cells[0].z_upper_m = 2e5;
    });
    assert!(e.contains("z_upper_m"), "{e}");
    // Origins: checked with the geometry of every increment (a first increment
    // with origin 1e300 is refused before any map is allocated).
    let mut r = rec(1);
    r.increments[0].header.origin_x_m = 1e300;
    let back = decode_recording(&encode_recording(&r).unwrap()).unwrap();
    let e = validate(&back).unwrap_err().to_string();
    assert!(e.contains("origin"), "{e}");
    let mut r = rec(1);
    r.increments[0].header.origin_y_m = -2e7;
    let back = decode_recording(&encode_recording(&r).unwrap()).unwrap();
    assert!(validate(&back).is_err());
    // In range: accepted.
    let mut r = rec(2);
    r.increments[1].cells[0].surface = terrain::map::MAX_SURFACE_ID;
    r.increments[1].cells[0].z_support_m = 9.9e4;
    assert!(validate(&r).is_ok());
}
