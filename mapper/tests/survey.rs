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

/// A CRS record of a synthetic file.
enum Crs {
    Wkt(String),
    GeoKeys(Vec<(u16, u16)>),
}

/// Writes `points` (x, y, z, class) as LAS 1.4 format 6 with `crs`.
fn write_las_crs(path: &Path, points: &[(f64, f64, f64, u8)], crs: &Crs) {
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(6).unwrap();
    let (x0, y0) = points.first().map_or((0.0, 0.0), |p| (p.0, p.1));
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 1e-7,
            offset: x0.round(),
        },
        y: las::Transform {
            scale: 1e-7,
            offset: y0.round(),
        },
        z: las::Transform {
            scale: 0.001,
            offset: 0.0,
        },
    };
    if let Crs::GeoKeys(keys) = crs {
        let mut dir = vec![1u16, 1, 0, keys.len() as u16];
        for &(k, v) in keys {
            dir.extend_from_slice(&[k, 0, 1, v]);
        }
        b.vlrs.push(las::Vlr {
            user_id: "LASF_Projection".into(),
            record_id: 34735,
            description: String::new(),
            data: dir.iter().flat_map(|v| v.to_le_bytes()).collect(),
        });
    }
    let mut header = b.into_header().unwrap();
    if let Crs::Wkt(wkt) = crs {
        header.set_wkt_crs(wkt.clone().into_bytes()).unwrap();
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

/// A `side` × `side` m grid of points every `step` m from (x0, y0) at height
/// `z(x, y)`, class `class`.
fn grid_points(
    x0: f64,
    y0: f64,
    side: f64,
    step: f64,
    class: u8,
    z: impl Fn(f64, f64) -> f64,
) -> Vec<(f64, f64, f64, u8)> {
    let n = (side / step) as usize;
    let mut v = Vec::new();
    for a in 0..n {
        for b in 0..n {
            let (x, y) = (x0 + step * a as f64, y0 + step * b as f64);
            v.push((x, y, z(x, y), class));
        }
    }
    v
}

#[test]
fn an_epsg_code_alone_gives_metres() {
    let dir = scratch("epsg");
    let pts = grid_points(500_000.0, 4_000_000.0, 10.0, 0.25, 2, |x, _| {
        100.0 + 0.01 * x
    });
    // Only ProjectedCSTypeGeoKey: WGS 84 / UTM 33N, Lambert-93, NAD83 / UTM 12N.
    for code in [32633u16, 2154, 26912] {
        let p = dir.join(format!("epsg{code}.las"));
        write_las_crs(&p, &pts, &Crs::GeoKeys(vec![(1024, 1), (3072, code)]));
        let (f, info, _) =
            fuse_las(&p, &LasOptions::default(), &classes(), &mut |_, _| {}).unwrap();
        assert_eq!(info.units.horizontal.metres, 1.0, "{code}");
        assert_eq!(info.units_source, "GeoTIFF keys");
        let (w, h) = f.geometry().extent_m();
        assert!(
            (9.7..10.5).contains(&w) && (9.7..10.5).contains(&h),
            "{code}: {w} × {h}"
        );
    }
    // A code outside the table still needs --units, and says which code.
    let p = dir.join("epsg2263.las");
    write_las_crs(&p, &pts, &Crs::GeoKeys(vec![(1024, 1), (3072, 2263)]));
    let e = fuse(&p, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::UnknownUnits(_)), "{e}");
    assert!(
        e.to_string().contains("2263") && e.to_string().contains("--units"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_crs_that_contradicts_the_coordinates_is_explained() {
    let dir = scratch("contradict");
    // Claims WGS 84 degrees; the numbers are UTM metres (the hexbin tile's place).
    let utm = grid_points(393_780.0, 3_689_080.0, 20.0, 0.5, 2, |x, _| {
        3100.0 + 0.1 * (x - 393_780.0)
    });
    let geo = dir.join("geo_claim.las");
    let wgs84 = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],UNIT["degree",0.0174532925199433],AUTHORITY["EPSG","4326"]]"#;
    write_las_crs(&geo, &utm, &Crs::Wkt(wgs84.into()));
    let e = fuse(&geo, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::CrsContradiction(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("geo_claim.las") && text.contains("±180") && text.contains("--units"),
        "{text}"
    );
    // The same by GeoTIFF keys (GTModelType geographic).
    let keys = dir.join("geo_keys.las");
    write_las_crs(&keys, &utm, &Crs::GeoKeys(vec![(1024, 2), (2048, 4326)]));
    let e = fuse(&keys, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::CrsContradiction(_)), "{e}");
    // --units goes on, noting the contradiction.
    let (f, info, _) = fuse_las(
        &geo,
        &LasOptions {
            units: Some(LengthUnit::metre()),
            ..LasOptions::default()
        },
        &classes(),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(info.file_units_note.unwrap().contains("±180"));
    assert!((19.5..20.5).contains(&f.geometry().extent_m().0));
    // Degrees that agree with a geographic CRS: refused as geographic.
    let deg = grid_points(-97.48, 32.52, 0.002, 0.0001, 2, |_, _| 200.0);
    let real_geo = dir.join("real_geo.las");
    write_las_crs(&real_geo, &deg, &Crs::Wkt(wgs84.into()));
    let e = fuse(&real_geo, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::Geographic), "{e}");
    // Claims UTM metres; the numbers are degrees.
    let utm_claim = dir.join("utm_claim.las");
    write_las_crs(
        &utm_claim,
        &deg,
        &Crs::GeoKeys(vec![(1024, 1), (3072, 32614)]),
    );
    let e = fuse(&utm_claim, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::CrsContradiction(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("longitude/latitude") && text.contains("≈ 178 × 210 m"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_height_normalised_tile_is_refused_unless_allowed() {
    let dir = scratch("normalised");
    // 40 × 40 m: ground (class 2) within 0.2 m of 0, trees (5) up to 25 m.
    let mut pts = grid_points(481_260.0, 3_812_921.0, 40.0, 0.5, 2, |x, y| {
        0.1 + 0.1 * ((x * 3.0).sin() * (y * 2.0).cos())
    });
    pts.extend(grid_points(481_262.0, 3_812_923.0, 36.0, 2.0, 5, |x, _| {
        10.0 + (x % 15.0)
    }));
    let metre = Crs::GeoKeys(vec![(1024, 1), (3072, 26912), (3076, 9001), (4099, 9001)]);
    let p = dir.join("normalised.las");
    write_las_crs(&p, &pts, &metre);
    let e = fuse(&p, &LasOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::Normalised(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("normalised.las")
            && text.contains("height above ground")
            && text.contains("class 2")
            && text.contains("--allow-normalised"),
        "{text}"
    );
    // Without a ground class: the lowest returns give it away.
    let unclassified: Vec<_> = pts
        .iter()
        .map(|&(x, y, z, c)| (x, y, z, if c == 2 { 1 } else { c }))
        .collect();
    let q = dir.join("unclassified.las");
    write_las_crs(&q, &unclassified, &metre);
    let e = fuse(&q, &LasOptions::default()).unwrap_err();
    assert!(e.to_string().contains("lowest returns"), "{e}");
    // Allowed: mapped, with the note.
    let (_, _, s) = fuse_las(
        &p,
        &LasOptions {
            allow_normalised: true,
            ..LasOptions::default()
        },
        &classes(),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(s.notes.len(), 1);
    assert!(s.notes[0].contains("--allow-normalised"));
    // The same ground lifted to 1500 m is terrain.
    let lifted: Vec<_> = pts
        .iter()
        .map(|&(x, y, z, c)| (x, y, z + 1500.0, c))
        .collect();
    let t = dir.join("terrain.las");
    write_las_crs(&t, &lifted, &metre);
    fuse(&t, &LasOptions::default()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_grid_follows_the_kept_points_and_the_crop() {
    let dir = scratch("extent");
    // A 10 × 6 m patch plus noise (class 7, dropped) 900 m away: the header bounds
    // span 900 m, the kept points 10 × 6 m.
    let mut pts = patch_points();
    pts.push((1900.0, 2700.0, 5.0, 7));
    let p = dir.join("corner.las");
    write_las(&p, &pts, Some(("metre", 1.0)));
    let (f, info, s) = fuse_las(&p, &LasOptions::default(), &classes(), &mut |_, _| {}).unwrap();
    assert!(
        info.bounds_m[3] - info.bounds_m[0] > 899.0,
        "{:?}",
        info.bounds_m
    );
    let (w, h) = f.geometry().extent_m();
    assert!(
        (9.9..10.4).contains(&w) && (5.9..6.4).contains(&h),
        "{w} × {h}"
    );
    let e = s.extent_m.unwrap();
    assert!(
        (e[0] - 1000.0).abs() < 1e-6 && (e[3] - 2005.95).abs() < 1e-6,
        "{e:?}"
    );
    assert_eq!((s.dropped_class, s.dropped_outside), (1, 0));
    // The progress of both passes reaches the end once.
    let mut last = (0, 0);
    fuse_las(&p, &LasOptions::default(), &classes(), &mut |d, t| {
        last = (d, t)
    })
    .unwrap();
    assert_eq!(last, (2 * pts.len() as u64, 2 * pts.len() as u64));
    // --crop: a 4 × 3 m window; the grid is the window, points outside are counted.
    let crop = mapper::crop::Crop::parse("1002,2001,4,3").unwrap();
    let (f, _, s) = fuse_las(
        &p,
        &LasOptions {
            crop: Some(crop),
            ..LasOptions::default()
        },
        &classes(),
        &mut |_, _| {},
    )
    .unwrap();
    let g = *f.geometry();
    assert_eq!(
        (g.origin_x_m, g.origin_y_m, g.width, g.height),
        (1002.0, 2001.0, 20, 15)
    );
    assert_eq!((s.dropped_crop, s.points_used), (19_200, 4_850), "{s:?}");
    assert_eq!(s.dropped_outside, 0);
    assert!((0..g.len()).all(|k| f.map().geometry_observed(k)));
    // A crop with no point in it names the crop and the header bounds.
    let e = fuse(
        &p,
        &LasOptions {
            crop: Some(mapper::crop::Crop::parse("5000,5000,10,10").unwrap()),
            ..LasOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e.kind, LasErrorKind::Extent(_)), "{e}");
    assert!(
        e.to_string().contains("--crop") && e.to_string().contains("header bounds"),
        "{e}"
    );
    // Batches of 1000 points give the same map as one batch (two passes, streamed).
    let (a, _, _) = fuse_las(
        &p,
        &LasOptions {
            batch_points: 1000,
            ..LasOptions::default()
        },
        &classes(),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(
        a.map().flags(),
        fuse(&p, &LasOptions::default()).unwrap().map().flags()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
