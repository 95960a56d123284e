//! Shared helpers of the VCTP fuzz targets (`fuzz_targets/`): a small terrain map to
//! apply decoded increments to, the memory cap the harness puts on new grids, a
//! scratch file for the decoders that read from a path (LAS, sqlite3), little-endian
//! views of the live payloads, interesting floats for structured inputs, and the
//! check that an error names what was wrong.
//!
//! It may depend on the libraries whose decoders it fuzzes (`ipc-types`, `terrain`,
//! `mapper`); nothing depends on it.

use ipc_types::{increment_flags, MapIncrementHeader};
use libfuzzer_sys::arbitrary::Unstructured;
use terrain::{GridGeometry, Increment, MapParams, TerrainMap};

/// Largest grid, cells, that the harness lets a `NEW_MAP` increment allocate.
///
/// The library itself accepts up to `terrain::grid::MAX_CELLS` (4 Mi cells, about
/// 70 MB of map and 1.2 GB of cost field): bounded, but too slow and too close to libFuzzer's RSS limit to
/// allocate on every input. Larger `NEW_MAP` grids are still decoded, just not
/// applied.
pub const FUZZ_MAX_CELLS: u64 = 1 << 16;

/// Map identity of [`small_map`].
pub const SMALL_MAP_ID: u64 = 7;

/// Geometry of [`small_map`]: 16 × 12 cells of 0.2 m at (−1.6, −1.2) m.
pub fn small_geometry() -> GridGeometry {
    GridGeometry {
        origin_x_m: -1.6,
        origin_y_m: -1.2,
        resolution_m: 0.2,
        width: 16,
        height: 12,
    }
}

/// A fresh, unobserved 16 × 12 map, or `None` if the map model rejects it (it never
/// does; the harness just avoids unwrap).
pub fn small_map() -> Option<TerrainMap> {
    TerrainMap::new(small_geometry(), SMALL_MAP_ID, MapParams::default()).ok()
}

/// Whether applying `header` may allocate a grid above [`FUZZ_MAX_CELLS`].
pub fn too_big(header: &MapIncrementHeader) -> bool {
    header.flags & increment_flags::NEW_MAP != 0
        && u64::from(header.width) * u64::from(header.height) > FUZZ_MAX_CELLS
}

/// `header` moved onto [`small_map`]'s grid (same map, no `NEW_MAP`), so that the
/// patch and value checks run instead of the geometry-mismatch check.
pub fn onto_small_map(header: &MapIncrementHeader) -> MapIncrementHeader {
    let g = small_geometry();
    MapIncrementHeader {
        flags: header.flags & !increment_flags::NEW_MAP,
        map_id: SMALL_MAP_ID,
        origin_x_m: g.origin_x_m,
        origin_y_m: g.origin_y_m,
        resolution_m: g.resolution_m,
        width: g.width,
        height: g.height,
        ..*header
    }
}

/// Applies `inc` to `map` and checks the result: every reported index is inside the
/// grid and sorted, a cell outside the reported change set is bit-identical to
/// before, and a rejected increment writes nothing (atomicity). Returns whether the
/// increment was accepted.
pub fn apply_checked(map: &mut TerrainMap, inc: &Increment) -> bool {
    let before: Vec<_> = (0..map.geometry().len()).map(|k| map.cell(k)).collect();
    let before_geometry = *map.geometry();
    match map.apply(&inc.header, &inc.cells) {
        Ok(changes) => {
            let n = map.geometry().len();
            assert!(changes.cells.iter().all(|&k| (k as usize) < n));
            assert!(changes.cells.windows(2).all(|w| w[0] < w[1]));
            assert!(changes.obstruction.iter().all(|&k| (k as usize) < n));
            if !changes.reset {
                assert_eq!(*map.geometry(), before_geometry);
                for (k, old) in before.iter().enumerate() {
                    if changes.cells.binary_search(&(k as u32)).is_err() {
                        assert!(same_cell(old, &map.cell(k)), "unreported change at {k}");
                    }
                }
            }
            true
        }
        Err(_) => {
            assert_eq!(*map.geometry(), before_geometry);
            for (k, old) in before.iter().enumerate() {
                assert!(same_cell(old, &map.cell(k)), "rejected increment wrote {k}");
            }
            false
        }
    }
}

/// Bitwise cell equality (NaN-safe), via the wire encoding.
fn same_cell(a: &ipc_types::MapCell, b: &ipc_types::MapCell) -> bool {
    let (mut ea, mut eb) = (Vec::new(), Vec::new());
    a.encode_into(&mut ea);
    b.encode_into(&mut eb);
    ea == eb
}

/// Writes `bytes` to this process's scratch file (`/dev/shm` when there is one, else
/// the temporary directory), one per extension, overwritten on every input; for
/// the decoders that only read paths. `None` if it cannot be written.
pub fn scratch_file(ext: &str, bytes: &[u8]) -> Option<std::path::PathBuf> {
    let shm = std::path::Path::new("/dev/shm");
    let dir = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let path = dir.join(format!("vctp-fuzz-{}.{ext}", std::process::id()));
    std::fs::write(&path, bytes).ok()?;
    Some(path)
}

/// Asserts that an error's text says something (every decoder error names what was
/// wrong; an empty or blank message would not).
pub fn assert_error_text(e: &impl std::fmt::Display) {
    let text = e.to_string();
    assert!(
        text.chars().any(|c| c.is_alphanumeric()),
        "error without a description: {text:?}"
    );
}

/// Little-endian reads at byte offsets of a fixed-size payload (zero past the end).
pub struct Le<'a>(pub &'a [u8]);

impl Le<'_> {
    fn array<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut a = [0u8; N];
        if let Some(b) = self.0.get(at..at + N) {
            a.copy_from_slice(b);
        }
        a
    }
    /// u8 at `at`.
    pub fn u8(&self, at: usize) -> u8 {
        self.0.get(at).copied().unwrap_or(0)
    }
    /// u16 at `at`.
    pub fn u16(&self, at: usize) -> u16 {
        u16::from_le_bytes(self.array(at))
    }
    /// u32 at `at`.
    pub fn u32(&self, at: usize) -> u32 {
        u32::from_le_bytes(self.array(at))
    }
    /// u64 at `at`.
    pub fn u64(&self, at: usize) -> u64 {
        u64::from_le_bytes(self.array(at))
    }
    /// f32 at `at`.
    pub fn f32(&self, at: usize) -> f32 {
        f32::from_le_bytes(self.array(at))
    }
    /// f64 at `at`.
    pub fn f64(&self, at: usize) -> f64 {
        f64::from_le_bytes(self.array(at))
    }
}

/// A `vctp/sensor/points` user header from its 96 wire bytes (docs/ipc.md §9).
pub fn points_header(b: &[u8]) -> ipc_types::PointsHeader {
    let b = Le(b);
    ipc_types::PointsHeader {
        schema_version: b.u32(0),
        flags: b.u32(4),
        seq: b.u64(8),
        stamp_ns: b.u64(16),
        sent_ns: b.u64(24),
        point_count: b.u32(32),
        reserved: b.u32(36),
        pose_x_m: b.f64(40),
        pose_y_m: b.f64(48),
        pose_z_m: b.f64(56),
        qx: b.f64(64),
        qy: b.f64(72),
        qz: b.f64(80),
        qw: b.f64(88),
    }
}

/// The 96 wire bytes of a points header (the inverse of [`points_header`]).
pub fn points_header_bytes(h: &ipc_types::PointsHeader) -> Vec<u8> {
    let mut v = Vec::with_capacity(ipc_types::PointsHeader::SIZE);
    v.extend_from_slice(&h.schema_version.to_le_bytes());
    v.extend_from_slice(&h.flags.to_le_bytes());
    for x in [h.seq, h.stamp_ns, h.sent_ns] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v.extend_from_slice(&h.point_count.to_le_bytes());
    v.extend_from_slice(&h.reserved.to_le_bytes());
    for x in [h.pose_x_m, h.pose_y_m, h.pose_z_m, h.qx, h.qy, h.qz, h.qw] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v
}

/// One 16-byte `vctp.Point.v1`.
pub fn point(b: &[u8]) -> ipc_types::Point {
    let b = Le(b);
    ipc_types::Point {
        x_m: b.f32(0),
        y_m: b.f32(4),
        z_m: b.f32(8),
        label: b.u16(12),
        reserved: b.u16(14),
    }
}

/// A `vctp/vehicle/pose` payload from its 80 wire bytes.
pub fn vehicle_pose(b: &[u8]) -> ipc_types::VehiclePose {
    let b = Le(b);
    ipc_types::VehiclePose {
        schema_version: b.u32(0),
        flags: b.u32(4),
        seq: b.u64(8),
        stamp_ns: b.u64(16),
        sent_ns: b.u64(24),
        map_id: b.u64(32),
        x_m: b.f64(40),
        y_m: b.f64(48),
        psi_rad: b.f64(56),
        speed_mps: b.f32(64),
        direction: b.u8(68) as i8,
        quality: b.u8(69),
        reserved: b.u16(70),
        sigma_xy_m: b.f32(72),
        sigma_psi_rad: b.f32(76),
    }
}

/// The 80 wire bytes of a vehicle pose (the inverse of [`vehicle_pose`]).
pub fn vehicle_pose_bytes(p: &ipc_types::VehiclePose) -> Vec<u8> {
    let mut v = Vec::with_capacity(ipc_types::VehiclePose::SIZE);
    v.extend_from_slice(&p.schema_version.to_le_bytes());
    v.extend_from_slice(&p.flags.to_le_bytes());
    for x in [p.seq, p.stamp_ns, p.sent_ns, p.map_id] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    for x in [p.x_m, p.y_m, p.psi_rad] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v.extend_from_slice(&p.speed_mps.to_le_bytes());
    v.push(p.direction as u8);
    v.push(p.quality);
    v.extend_from_slice(&p.reserved.to_le_bytes());
    v.extend_from_slice(&p.sigma_xy_m.to_le_bytes());
    v.extend_from_slice(&p.sigma_psi_rad.to_le_bytes());
    v
}

/// A float for structured inputs: usually an ordinary value, sometimes one of the
/// values that break arithmetic (NaN, ±∞, huge, tiny, −0).
pub fn interesting_f64(u: &mut Unstructured<'_>) -> f64 {
    const SPECIAL: [f64; 10] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN_POSITIVE,
        1e9,
    ];
    match u.int_in_range(0u8..=15).unwrap_or(0) {
        0..=9 => f64::from(u.int_in_range(-1000i32..=1000).unwrap_or(0)) * 0.25,
        10..=12 => SPECIAL[usize::from(u.int_in_range(0u8..=9).unwrap_or(0))],
        _ => f64::from_bits(u.arbitrary().unwrap_or(0)),
    }
}

/// Bag options chosen by one input byte: the points topic, a label field, a
/// requested map frame, a 10 s `--tf-tolerance` (held transforms).
pub fn bag_options(selector: u8) -> mapper::sensors::ros2::BagOptions {
    mapper::sensors::ros2::BagOptions {
        topic: if selector & 1 == 0 {
            "/points"
        } else {
            "/cloud"
        }
        .to_string(),
        frame: (selector & 2 != 0).then(|| "map".to_string()),
        label_field: (selector & 4 != 0).then(|| "label".to_string()),
        tf_tolerance_ns: if selector & 8 != 0 { 10_000_000_000 } else { 0 },
        ..Default::default()
    }
}

/// Checks a read bag (or its error): every scan (at most 8) is either dropped or
/// has `total` points split into kept ones and counted drops; errors have text.
pub fn check_bag(bag: Result<mapper::sensors::ros2::Bag, mapper::sensors::ros2::BagError>) {
    use mapper::sensors::ros2::ScanOutcome;
    let mut bag = match bag {
        Ok(bag) => bag,
        Err(e) => return assert_error_text(&e),
    };
    for k in 0..bag.len().min(8) {
        match bag.scan(k) {
            Ok(ScanOutcome::Scan(s)) => {
                assert_eq!(
                    s.points.len() as u64 + s.drops.total(),
                    s.total as u64,
                    "scan {k}: kept + dropped points differ from the message's"
                );
            }
            Ok(ScanOutcome::Dropped { .. }) => {}
            Err(e) => assert_error_text(&e),
        }
    }
    let _ = bag.suggest_frame();
}

/// Checks a DEM grid a reader returned: a non-empty grid within
/// `mapper::dem::MAX_POSTS`, one height per post, a finite positive spacing, a
/// finite corner and a finite area.
pub fn check_dem(g: &mapper::dem::DemGrid) {
    let posts = u64::from(g.ncols) * u64::from(g.nrows);
    assert!(
        posts > 0 && posts <= mapper::dem::MAX_POSTS,
        "{posts} posts"
    );
    assert_eq!(g.z.len() as u64, posts);
    assert!(g.x_first.is_finite() && g.y_first.is_finite());
    assert!(g.dx.is_finite() && g.dy.is_finite() && g.dx > 0.0 && g.dy > 0.0);
    assert!(g.nodata_posts() <= g.z.len());
    let area = g.area_bounds();
    assert!(
        area.iter().all(|v| v.is_finite()) && area[0] <= area[2] && area[1] <= area[3],
        "the grid's area {area:?} is not finite (corner {}, {}, spacing {} × {}, {} × {} posts)",
        g.x_first,
        g.y_first,
        g.dx,
        g.dy,
        g.ncols,
        g.nrows
    );
    assert!(!g.format.is_empty());
}
