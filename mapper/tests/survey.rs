//! LAS/LAZ input (docs/design.md §12): the US-survey-foot laspy tile comes out in
//! metres, units are refused when undetermined, a LAZ written with the `las` crate
//! reads back to the same map as its LAS twin, and malformed files (truncated,
//! unsupported point format, NaN scale, geographic CRS) give errors naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::cell_flags;
use mapper::survey::read::LasErrorKind;
use mapper::survey::{fuse_las, ClassTable, LasError, LasOptions, LengthUnit};
use std::path::{Path, PathBuf};
use terrain::scenario::surface_ids;
use terrain::SurfaceCatalogue;

const TILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/laspy/file_with_both_wkt_and_geotiff_vlrs.las"
);

fn classes() -> ClassTable {
    ClassTable::builtin(&SurfaceCatalogue::builtin()).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vctp-survey-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fuse(path: &Path, options: &LasOptions) -> Result<mapper::fusion::Fusion, LasError> {
    fuse_las(path, options, &classes(), &mut |_, _| {}).map(|r| r.0)
}

#[test]
fn the_us_survey_foot_tile_comes_out_in_metres() {
    let mut calls = 0;
    let (fusion, info, summary) = fuse_las(
        Path::new(TILE),
        &LasOptions::default(),
        &classes(),
        &mut |done, total| {
            calls += 1;
            assert!(done <= total);
        },
    )
    .unwrap();
    assert!(calls >= 1);
    assert_eq!((info.version.as_str(), info.point_format), ("1.4", 6));
    assert_eq!(info.units_source, "WKT");
    assert!(info
        .units
        .horizontal
        .same_length(&LengthUnit::us_survey_foot()));
    assert!(info
        .units
        .vertical
        .same_length(&LengthUnit::us_survey_foot()));
    assert_eq!(summary.points_read, 25_408);
    assert_eq!(summary.dropped_class, 25, "the noise class is dropped");
    assert_eq!(summary.dropped_outside + summary.dropped_invalid, 0);
    let g = *fusion.geometry();
    let (w_m, h_m) = g.extent_m();
    // 60 × 40 US ft = 18.29 × 12.19 m, plus the snapping of the origin to 0.2 m.
    assert!((18.29..=18.9).contains(&w_m), "width {w_m} m");
    assert!((12.19..=12.8).contains(&h_m), "height {h_m} m");
    let m = fusion.map();
    let mut observed = 0;
    for k in 0..g.len() {
        if m.geometry_observed(k) {
            observed += 1;
            let (lo, hi) = (m.z_support()[k], m.z_upper()[k]);
            assert!((412.0..=428.5).contains(&lo), "support {lo} m");
            assert!((lo..=428.5).contains(&hi), "upper {hi} m");
        } else {
            assert!(m.z_support()[k].is_nan());
        }
    }
    assert!(
        observed * 2 > g.len(),
        "{observed} of {} cells observed",
        g.len()
    );
    // Ground → dirt, buildings and trees → obstruction evidence.
    assert!(m.surface().contains(&surface_ids::DIRT));
    let flagged = m
        .flags()
        .iter()
        .filter(|&&f| f & cell_flags::OBSTRUCTION != 0)
        .count();
    assert!(flagged > 100, "{flagged}");
    let lowest = (0..g.len())
        .filter(|&k| m.geometry_observed(k))
        .map(|k| m.z_support()[k])
        .fold(f32::INFINITY, f32::min);
    assert!((412.0..413.0).contains(&lowest), "lowest support {lowest}");
}

/// Writes `points` (x, y, z, class) as LAS 1.4 format 6 (LAZ if `path` ends .laz)
/// with a WKT CRS in `unit` (none if `None`).
fn write_las(path: &Path, points: &[(f64, f64, f64, u8)], wkt_unit: Option<(&str, f64)>) {
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(6).unwrap();
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 0.001,
            offset: 1000.0,
        },
        y: las::Transform {
            scale: 0.001,
            offset: 2000.0,
        },
        z: las::Transform {
            scale: 0.001,
            offset: 0.0,
        },
    };
    let mut header = b.into_header().unwrap();
    if let Some((name, metres)) = wkt_unit {
        let wkt = format!(
            r#"PROJCS["test",GEOGCS["g",DATUM["d",SPHEROID["s",6378137,298.257]],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],UNIT["{name}",{metres}]]"#
        );
        header.set_wkt_crs(wkt.into_bytes()).unwrap();
    }
    let mut w = las::Writer::from_path(path, header).unwrap();
    for &(x, y, z, c) in points {
        w.write_point(las::Point {
            x,
            y,
            z,
            classification: las::point::Classification::new(c).unwrap(),
            gps_time: Some(0.0),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

/// A 10 × 6 m ground patch (dirt, grass on the left third) with a post.
fn patch_points() -> Vec<(f64, f64, f64, u8)> {
    let mut pts = Vec::new();
    for a in 0..200 {
        for b in 0..120 {
            let (x, y) = (1000.0 + 0.05 * f64::from(a), 2000.0 + 0.05 * f64::from(b));
            let class = if a < 66 { 3 } else { 2 };
            pts.push((x, y, 5.0 + 0.01 * f64::from(a % 7), class));
        }
    }
    for k in 0..50 {
        pts.push((1005.02, 2003.02, 5.0 + 0.04 * f64::from(k), 6));
    }
    pts
}

#[test]
fn laz_reads_back_as_its_las_twin_and_units_are_refused_when_unknown() {
    let dir = scratch("laz");
    let (las_path, laz_path) = (dir.join("patch.las"), dir.join("patch.laz"));
    let pts = patch_points();
    write_las(&las_path, &pts, Some(("metre", 1.0)));
    write_las(&laz_path, &pts, Some(("metre", 1.0)));
    assert!(
        std::fs::metadata(&laz_path).unwrap().len() < std::fs::metadata(&las_path).unwrap().len()
    );
    let a = fuse(&las_path, &LasOptions::default()).unwrap();
    let (b, info, _) = fuse_las(
        &laz_path,
        &LasOptions::default(),
        &classes(),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(info.compressed);
    assert_eq!(a.map().flags(), b.map().flags());
    assert_eq!(a.map().surface(), b.map().surface());
    let g = *a.geometry();
    let m = a.map();
    let (i, j) = g.cell_at(1005.02, 2003.02).unwrap();
    assert!(m.obstruction()[g.index(i, j)], "the post is stamped");
    let (i, j) = g.cell_at(1001.0, 2003.0).unwrap();
    assert_eq!(m.surface()[g.index(i, j)], surface_ids::GRASS);
    let (i, j) = g.cell_at(1008.0, 2003.0).unwrap();
    let k = g.index(i, j);
    assert_eq!(m.surface()[k], surface_ids::DIRT);
    assert!((m.z_support()[k] - 5.0).abs() < 0.05);
    // Feet: the same file declared in feet is 0.3048 times the size in metres.
    let ft = dir.join("feet.las");
    write_las(&ft, &pts, Some(("foot", 0.3048)));
    let f = fuse(&ft, &LasOptions::default()).unwrap();
    let (i, j) = f
        .geometry()
        .cell_at(1008.0 * 0.3048, 2003.0 * 0.3048)
        .unwrap();
    let zf = f.map().z_support()[f.geometry().index(i, j)];
    assert!((zf - 5.0 * 0.3048).abs() < 0.02, "{zf}");
    // No CRS: refused, unless --units says what the numbers are.
    let bare = dir.join("bare.las");
    write_las(&bare, &pts, None);
    let e = fuse(&bare, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::UnknownUnits(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("bare.las") && text.contains("--units"),
        "{text}"
    );
    let ok = fuse(
        &bare,
        &LasOptions {
            units: Some(LengthUnit::metre()),
            ..LasOptions::default()
        },
    )
    .unwrap();
    assert_eq!(ok.map().flags(), a.map().flags());
    // A geographic CRS is refused.
    let geo = dir.join("geo.las");
    {
        let mut b = las::Builder::from((1, 4));
        b.point_format = las::point::Format::new(6).unwrap();
        let mut header = b.into_header().unwrap();
        header
            .set_wkt_crs(br#"GEOGCS["WGS 84",DATUM["d",SPHEROID["s",6378137,298.257]],UNIT["degree",0.0174532925199433]]"#.to_vec())
            .unwrap();
        let mut w = las::Writer::from_path(&geo, header).unwrap();
        w.write_point(las::Point {
            gps_time: Some(0.0),
            ..Default::default()
        })
        .unwrap();
        w.close().unwrap();
    }
    let e = fuse(&geo, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::Geographic), "{e}");
    // A truncated LAZ fails cleanly, naming the file.
    let bytes = std::fs::read(&laz_path).unwrap();
    let cut = dir.join("cut.laz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = fuse(&cut, &LasOptions::default()).unwrap_err();
    assert!(e.to_string().contains("cut.laz"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_las_files_name_the_file() {
    let dir = scratch("bad");
    let tile = std::fs::read(TILE).unwrap();
    // Truncated in the middle of the point records.
    let cut = dir.join("truncated.las");
    std::fs::write(&cut, &tile[..tile.len() / 2]).unwrap();
    let e = fuse(&cut, &LasOptions::default()).unwrap_err();
    assert!(
        matches!(
            e.kind,
            LasErrorKind::Truncated {
                declared: 25_408,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("truncated.las"), "{e}");
    // Header only.
    let head = dir.join("head.las");
    std::fs::write(&head, &tile[..200]).unwrap();
    let e = fuse(&head, &LasOptions::default()).unwrap_err();
    assert!(e.to_string().contains("head.las"), "{e}");
    // An unsupported point format (byte 104 of the header).
    let mut bad = tile.clone();
    bad[104] = 42;
    let fmt = dir.join("format42.las");
    std::fs::write(&fmt, &bad).unwrap();
    let e = fuse(&fmt, &LasOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("format42.las") && text.contains("42"),
        "{text}"
    );
    // A NaN x scale factor (offset 131).
    let mut nan = tile.clone();
    nan[131..139].copy_from_slice(&f64::NAN.to_le_bytes());
    let p = dir.join("nan.las");
    std::fs::write(&p, &nan).unwrap();
    let e = fuse(&p, &LasOptions::default()).unwrap_err();
    assert!(
        matches!(e.kind, LasErrorKind::Transform { axis: "x", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("nan.las"));
    // Not a LAS file at all.
    let txt = dir.join("notes.las");
    std::fs::write(&txt, b"hello").unwrap();
    assert!(fuse(&txt, &LasOptions::default())
        .unwrap_err()
        .to_string()
        .contains("notes.las"));
    // A map too large for the grid limit at the requested resolution.
    let e = fuse(
        Path::new(TILE),
        &LasOptions {
            resolution_m: 0.001,
            ..LasOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("resolution"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_class_table_decides_what_a_class_does() {
    let cat = SurfaceCatalogue::builtin();
    let t = ClassTable::from_toml(
        "default = \"drop\"\n[[class]]\ncode = 2\nuse = \"surface\"\nsurface = \"Gravel\"\n",
        &cat,
    )
    .unwrap();
    let (f, _, s) = fuse_las(Path::new(TILE), &LasOptions::default(), &t, &mut |_, _| {}).unwrap();
    assert_eq!(s.points_used, 9_808, "ground only");
    assert!(f
        .map()
        .surface()
        .iter()
        .all(|&id| id == 0 || id == surface_ids::GRAVEL));
}
