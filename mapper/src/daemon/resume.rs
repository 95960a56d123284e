//! Resuming a restarted map source (`--resume FILE`, docs/reliability.md §4): the
//! source writes the index of each increment it has published to a small progress
//! file; a new incarnation that finds it publishes the map as of that increment as
//! one `NEW_MAP` increment (consumers see a restart with `NEW_MAP` and start the map
//! again from it, docs/ipc.md §5.2) and plays the rest at their recorded times
//! from there. Nothing is lost; at most the increment in flight at the kill is
//! published again, which leaves the map the same (a patch sets values).

use std::path::Path;

use super::SourceError;
use ipc_types::increment_flags;
use terrain::{GridGeometry, Increment, MapParams, TerrainMap};

/// The index of the last increment published by an earlier incarnation, if the
/// progress file holds one.
pub fn read_progress(path: &Path) -> Option<usize> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// Records that increment `index` is published (written beside, then renamed, so
/// a kill never leaves half a number).
pub fn write_progress(path: &Path, index: usize) -> Result<(), SourceError> {
    let io = |e: std::io::Error| {
        SourceError::Params(format!(
            "cannot write the progress file {}: {e}",
            path.display()
        ))
    };
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, format!("{index}\n")).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// The map after `increments[..=last]` as one `NEW_MAP` increment of the whole
/// grid, stamped as increment `last`.
pub fn resume_increment(increments: &[Increment], last: usize) -> Result<Increment, SourceError> {
    let apply = |index| move |cause| SourceError::Apply { index, cause };
    let first = increments
        .first()
        .ok_or_else(|| SourceError::Params("no increment to resume from".into()))?;
    let mut map = TerrainMap::new(
        GridGeometry::of_header(&first.header),
        first.header.map_id,
        MapParams::default(),
    )
    .map_err(apply(0))?;
    for (index, inc) in increments.iter().enumerate().take(last + 1) {
        map.apply(&inc.header, &inc.cells).map_err(apply(index))?;
    }
    let mut header = map.header_template();
    header.flags = increment_flags::NEW_MAP;
    header.patch_w = header.width;
    header.patch_h = header.height;
    header.stamp_ns = increments.get(last).map_or(0, |i| i.header.stamp_ns);
    let cells = (0..map.geometry().len()).map(|k| map.cell(k)).collect();
    Ok(Increment { header, cells })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use ipc_types::MapCell;

    #[test]
    fn the_resume_increment_is_the_map_after_the_last_one_and_progress_round_trips() {
        let g = GridGeometry::new(0.0, 0.0, 0.5, 4, 3).unwrap();
        let mut map = TerrainMap::new(g, 7, MapParams::default()).unwrap();
        let mut h = map.header_template();
        h.flags = increment_flags::NEW_MAP;
        h.patch_w = 4;
        h.patch_h = 3;
        let cell = |z: f32| MapCell {
            z_support_m: z,
            z_upper_m: z,
            flags: ipc_types::cell_flags::GEOMETRY_OBSERVED,
            ..MapCell::UNOBSERVED
        };
        let base = Increment {
            header: h,
            cells: vec![cell(1.0); 12],
        };
        let mut p = map.header_template();
        (
            p.seq, p.stamp_ns, p.patch_i0, p.patch_j0, p.patch_w, p.patch_h,
        ) = (2, 5, 1, 1, 2, 1);
        let patch = Increment {
            header: p,
            cells: vec![cell(2.0); 2],
        };
        let incs = [base, patch];
        for inc in &incs {
            map.apply(&inc.header, &inc.cells).unwrap();
        }
        let r = resume_increment(&incs, 1).unwrap();
        assert_ne!(r.header.flags & increment_flags::NEW_MAP, 0);
        assert_eq!(r.header.stamp_ns, 5);
        let mut again = TerrainMap::new(g, 7, MapParams::default()).unwrap();
        again.apply(&r.header, &r.cells).unwrap();
        assert_eq!(map.cell(5).z_support_m, 2.0);
        for k in 0..12 {
            let (a, b) = (again.cell(k), map.cell(k));
            assert_eq!(a.z_support_m.to_bits(), b.z_support_m.to_bits(), "cell {k}");
            assert_eq!((a.flags, a.surface), (b.flags, b.surface), "cell {k}");
        }
        let dir = std::env::temp_dir().join(format!("vctp-resume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("progress");
        assert_eq!(read_progress(&file), None);
        write_progress(&file, 41).unwrap();
        assert_eq!(read_progress(&file), Some(41));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
