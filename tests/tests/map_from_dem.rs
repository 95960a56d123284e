//! `vctp map from-dem` end to end (docs/design.md §12.1): an ESRI ASCII grid with a
//! `.prj` and a geographic GeoTIFF written here become recordings whose cells hold
//! the posts' heights at the right map coordinates; bad inputs fail naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::io::Cursor;
use tiff::encoder::{colortype, TiffEncoder};
use tiff::tags::Tag;
use vctp_tests::{unique_prefix, ScratchDir};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const UTM13N: &str = r#"PROJCS["WGS 84 / UTM zone 13N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["central_meridian",-105],PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],UNIT["metre",1],AUTHORITY["EPSG","32613"]]"#;

#[test]
fn an_ascii_grid_with_a_prj_round_trips_its_posts() {
    let dir = ScratchDir::new(&unique_prefix("from_dem_asc"));
    // 4 × 3 posts of 10 m from (317284, 3808476); z = 1600 + 10·row + column, one
    // NODATA post.
    let mut grid = String::from(
        "ncols 4\nnrows 3\nxllcorner 317284\nyllcorner 3808476\ncellsize 10\nNODATA_value -9999\n",
    );
    for r in 0..3 {
        let row: Vec<String> = (0..4)
            .map(|c| {
                if (r, c) == (1, 2) {
                    "-9999".into()
                } else {
                    format!("{}", 1600 + 10 * r + c)
                }
            })
            .collect();
        grid.push_str(&row.join(" "));
        grid.push('\n');
    }
    std::fs::write(dir.join("g.asc"), &grid).unwrap();
    // Without a CRS: refused, naming the file and the flag.
    let out = dir.vctp(&["map", "from-dem", "g.asc", "--out", "g.mcap"]);
    let err = text(&out.stderr);
    assert!(
        !out.status.success() && err.contains("g.asc") && err.contains("--units"),
        "{err}"
    );
    assert!(!dir.join("g.mcap").exists());
    std::fs::write(dir.join("g.prj"), UTM13N).unwrap();
    // The default resamples at 1 m (design §12.1); at the posts' own 10 m each
    // cell is a post.
    let out = dir.vctp(&["map", "from-dem", "g.asc", "--out", "g1.mcap", "--json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["resolution_m"], 1.0, "{r}");
    let out = dir.vctp(&[
        "map",
        "from-dem",
        "g.asc",
        "--resolution",
        "10",
        "--out",
        "g.mcap",
        "--json",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(r["crs"].as_str().unwrap().contains("g.prj"), "{r}");
    assert_eq!(r["resolution_m"], 10.0);
    assert_eq!(
        (r["cells_observed"].as_u64(), r["cells_nodata"].as_u64()),
        (Some(11), Some(1))
    );
    let g = &r["map"]["geometry"];
    assert_eq!(
        (g["origin_x_m"].as_f64(), g["origin_y_m"].as_f64()),
        (Some(317_284.0), Some(3_808_476.0))
    );
    // The recording's cells: row 0 of the file is the northern row of the map.
    let rec = terrain::recording::read_recording(&dir.join("g.mcap")).unwrap();
    let map = terrain::recording::validate(&rec).unwrap();
    let geo = *map.geometry();
    let z = |x: f64, y: f64| {
        let (i, j) = geo.cell_at(x, y).unwrap();
        map.z_support()[geo.index(i, j)]
    };
    assert_eq!(z(317_289.0, 3_808_501.0), 1600.0);
    assert_eq!(z(317_319.0, 3_808_501.0), 1603.0);
    assert_eq!(z(317_289.0, 3_808_481.0), 1620.0);
    assert!(z(317_309.0, 3_808_491.0).is_nan(), "the NODATA post");
    // Text summary and map info agree.
    let out = dir.vctp(&[
        "map",
        "from-dem",
        "g.asc",
        "--out",
        "h.mcap",
        "--resolution",
        "5",
    ]);
    let t = text(&out.stdout);
    assert!(
        out.status.success() && t.contains("8 × 6 cells @ 5 m"),
        "{t}"
    );
    let out = dir.vctp(&["map", "info", "h.mcap"]);
    assert!(text(&out.stdout).contains("8 × 6 cells @ 5 m"));
    // A crop outside the DEM, a bad crop, a truncated grid: errors, no panic.
    std::fs::write(dir.join("cut.asc"), &grid[..grid.len() - 12]).unwrap();
    for (args, needle) in [
        (&["g.asc", "--crop", "0,0,10,10"][..], "does not overlap"),
        (&["g.asc", "--crop", "1,2,3"][..], "X0,Y0,W,H"),
        (&["cut.asc", "--units", "m"][..], "cut.asc"),
        (&["g.asc", "--units", "furlong"][..], "furlong"),
        (&["missing.tif"][..], "missing.tif"),
    ] {
        let mut a = vec!["map", "from-dem"];
        a.extend_from_slice(args);
        a.extend(["--out", "x.mcap"]);
        let out = dir.vctp(&a);
        let err = text(&out.stderr);
        assert!(
            !out.status.success() && out.status.code().is_some() && !err.contains("panicked"),
            "{a:?}: {err}"
        );
        assert!(err.contains(needle), "{a:?}: {err}");
    }
}

#[test]
fn a_geographic_geotiff_lands_in_utm() {
    let dir = ScratchDir::new(&unique_prefix("from_dem_tif"));
    // 40 × 30 int16 posts of 3 arc-seconds from (-97.36°, 32.77°), z = 200 + column.
    let (w, h) = (40u32, 30u32);
    let s = 3.0 / 3600.0;
    let z: Vec<i16> = (0..h)
        .flat_map(|_| (0..w).map(|c| 200 + c as i16))
        .collect();
    let mut buf = Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut buf).unwrap();
        let mut img = enc.new_image::<colortype::GrayI16>(w, h).unwrap();
        img.rows_per_strip(7).unwrap();
        let e = img.encoder();
        e.write_tag(Tag::ModelPixelScaleTag, &[s, s, 0.0][..])
            .unwrap();
        e.write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, -97.36, 32.77, 0.0][..],
        )
        .unwrap();
        let keys: [u16; 20] = [
            1, 1, 0, 4, 1024, 0, 1, 2, 1025, 0, 1, 1, 2048, 0, 1, 4326, 2054, 0, 1, 9102,
        ];
        e.write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
        e.write_tag(Tag::Unknown(42113), "-32768").unwrap();
        img.write_data(&z).unwrap();
    }
    std::fs::write(dir.join("geo.tif"), buf.into_inner()).unwrap();
    let out = dir.vctp(&["map", "from-dem", "geo.tif", "--out", "geo.mcap", "--json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        r["frame"]
            .as_str()
            .unwrap()
            .contains("UTM zone 14N (EPSG 32614)"),
        "{r}"
    );
    let (sx, sy) = (
        r["spacing_m"][0].as_f64().unwrap(),
        r["spacing_m"][1].as_f64().unwrap(),
    );
    assert!(
        (77.5..78.5).contains(&sx) && (92.0..92.8).contains(&sy),
        "{sx} × {sy}"
    );
    // Easting of the western edge at 32.76°: zone 14's central meridian is -99°, so
    // 1.64° east of it ≈ 653.9 km (UTM of (-97.36, 32.76)).
    let b = &r["dem_bounds_m"];
    let (x0, y0) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
    assert!(
        (653_000.0..655_000.0).contains(&x0) && (3_623_000.0..3_626_000.0).contains(&y0),
        "{b}"
    );
    let (lo, hi) = (
        r["z_min_m"].as_f64().unwrap(),
        r["z_max_m"].as_f64().unwrap(),
    );
    assert!(
        (200.0..201.0).contains(&lo) && (238.0..239.5).contains(&hi),
        "{lo}..{hi}"
    );
    let out = dir.vctp(&["map", "info", "geo.mcap", "--json"]);
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["geometry"], r["map"]["geometry"]);
}
