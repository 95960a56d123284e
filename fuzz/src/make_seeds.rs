//! Writes small seed inputs for the fuzz targets: `make_seeds DIR` creates
//! `DIR/decode_increment/*.bin` (increment messages on the harness's 16 × 12 grid,
//! cells cut from the scenario generators) and `DIR/read_recording/*.mcap` (those
//! increments as recordings in every chunk compression, with a scenario record),
//! and the seeds of every other target (`seed_formats`).

mod seed_formats;

use ipc_types::codec::encode_increment;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use terrain::recording::{encode_recording_with, ChunkCompression, Recording, WriteParams};
use terrain::scenario::{generate, Family};
use terrain::Increment;
use vctp_fuzz::{small_geometry, SMALL_MAP_ID};

fn main() -> ExitCode {
    let Some(dir) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: make_seeds DIR");
        return ExitCode::FAILURE;
    };
    match write_seeds(&dir) {
        Ok(n) => {
            println!("wrote {n} seeds under {}", dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// An increment of the small map: patch (i0, j0, w, h) with `cells`.
fn increment(flags: u32, seq: u64, patch: [u32; 4], cells: Vec<MapCell>) -> Increment {
    let g = small_geometry();
    Increment {
        header: MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags,
            seq,
            stamp_ns: seq * 100_000_000,
            map_id: SMALL_MAP_ID,
            origin_x_m: g.origin_x_m,
            origin_y_m: g.origin_y_m,
            resolution_m: g.resolution_m,
            width: g.width,
            height: g.height,
            patch_i0: patch[0],
            patch_j0: patch[1],
            patch_w: patch[2],
            patch_h: patch[3],
            ..MapIncrementHeader::default()
        },
        cells,
    }
}

/// A short increment sequence per family: a new map cut from the family's first
/// increment, a 3 × 2 update, an obstruction-flagged cell and an unobserved patch.
fn sequence(
    family: Family,
) -> Result<(Vec<Increment>, terrain::ScenarioInfo), Box<dyn std::error::Error>> {
    let s = generate(family, 0)?;
    let g = small_geometry();
    let n = g.len();
    let source = &s.increments[0].cells;
    let full: Vec<MapCell> = source.iter().copied().cycle().take(n).collect();
    let update: Vec<MapCell> = source.iter().rev().copied().cycle().take(6).collect();
    let mut step = source.first().copied().unwrap_or(MapCell::UNOBSERVED);
    step.z_support_m += 0.5;
    step.z_upper_m += 0.5;
    step.flags |= cell_flags::OBSTRUCTION;
    Ok((
        vec![
            increment(increment_flags::NEW_MAP, 1, [0, 0, g.width, g.height], full),
            increment(0, 2, [4, 5, 3, 2], update),
            increment(0, 3, [7, 7, 1, 1], vec![step]),
            increment(0, 4, [0, 10, 2, 2], vec![MapCell::UNOBSERVED; 4]),
        ],
        s.info,
    ))
}

fn write_seeds(dir: &Path) -> Result<usize, Box<dyn std::error::Error>> {
    let (rec_dir, inc_dir) = (dir.join("read_recording"), dir.join("decode_increment"));
    std::fs::create_dir_all(&rec_dir)?;
    std::fs::create_dir_all(&inc_dir)?;
    let mut n = 0;
    let compressions = [
        ("none", ChunkCompression::None),
        ("zstd", ChunkCompression::Zstd),
        ("lz4", ChunkCompression::Lz4),
    ];
    for family in [
        Family::SurfaceAvoidance,
        Family::CrossSlope,
        Family::ContactPlacement,
        Family::JointBank,
    ] {
        let (increments, info) = sequence(family)?;
        for (k, inc) in increments.iter().enumerate() {
            let bytes = encode_increment(&inc.header, &inc.cells);
            std::fs::write(inc_dir.join(format!("{family}-{k}.bin")), bytes)?;
            n += 1;
        }
        let rec = Recording {
            increments,
            scenario: Some(info),
        };
        for (name, compression) in compressions {
            let params = WriteParams {
                compression,
                chunk_size_bytes: 2048,
            };
            let bytes = encode_recording_with(&rec, &params)?;
            std::fs::write(rec_dir.join(format!("{family}-{name}.mcap")), bytes)?;
            n += 1;
        }
    }
    n += seed_formats::write(dir)?;
    Ok(n)
}
