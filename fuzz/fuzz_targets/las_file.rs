//! Fuzz target: LAS/LAZ survey files (`mapper::survey`): the header and its VLRs
//! (CRS WKT and GeoTIFF keys, read by the `las` crate and settled into units by
//! `inspect_las`), the grid of the header bounds, and one streaming pass over the
//! points (LAZ decompression included), through a scratch file in `/dev/shm`
//! (the reader opens paths).
//!
//! The first byte picks the options (units from the file or forced to metres, the
//! batch size); the rest is the file. Invariants: header bounds in metres are
//! finite and ordered; a pass never reads more points than declared, reads all of
//! them when it succeeds, keeps at most what it reads, and counts every point read
//! in exactly one class; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::survey::read::{grid_for_bounds, inspect_las, stream_points, Keep};
use mapper::survey::{ClassTable, LengthUnit};
use terrain::SurfaceCatalogue;
use vctp_fuzz::{assert_error_text, scratch_file};

/// Points a pass may read at most: the input cannot hold more than this many
/// records anyway; it also bounds a pass over a corrupt LAZ stream.
const MAX_PASS_POINTS: u64 = 1 << 20;

fuzz_target!(|data: &[u8]| {
    let Some((&selector, file)) = data.split_first() else {
        return;
    };
    let Some(path) = scratch_file("las", file) else {
        return;
    };
    let metre = LengthUnit::metre();
    let units = (selector & 1 != 0).then_some(&metre);
    let info = match inspect_las(&path, units) {
        Ok(info) => info,
        Err(e) => return assert_error_text(&e),
    };
    let b = info.bounds_m;
    assert!(
        b.iter().all(|v| v.is_finite()) && (0..3).all(|k| b[k] <= b[k + 3]),
        "{b:?}"
    );
    if let Err(e) = grid_for_bounds(&b, 0.2) {
        assert!(!e.is_empty());
    }
    if info.points_declared > MAX_PASS_POINTS {
        return;
    }
    let catalogue = SurfaceCatalogue::builtin();
    let Ok(classes) = ClassTable::builtin(&catalogue) else {
        return;
    };
    let keep = Keep {
        classes: &classes,
        crop: None,
    };
    let batch = 1usize << (selector >> 4);
    let mut streamed = 0u64;
    let pass = stream_points(
        &path,
        &info,
        keep,
        batch,
        &mut |read, declared| assert!(read <= declared),
        &mut |points, codes| {
            assert_eq!(points.len(), codes.len());
            assert!(points.len() <= batch);
            streamed += points.len() as u64;
            Ok(())
        },
    );
    match pass {
        Ok(c) => {
            assert_eq!(c.points_read, info.points_declared);
            assert_eq!(c.points_kept, streamed);
            assert!(c.points_kept <= c.points_read);
            assert_eq!(c.per_class.iter().sum::<u64>(), c.points_read);
            assert_eq!(
                c.points_kept + c.dropped_withheld + c.dropped_class + c.dropped_crop,
                c.points_read
            );
        }
        Err(e) => assert_error_text(&e),
    }
});
