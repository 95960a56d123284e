//! `vctp map from-las` end to end (docs/design.md §12): the US-survey-foot laspy tile
//! becomes a metric map recording that the replayer's reader accepts and on which a
//! small robot (`config/small_robot.toml`) plans across the free ground with
//! `vctp plan`; bad inputs (and a crop holding no point) fail with the file named.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use vctp_tests::{unique_prefix, ScratchDir};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn tile() -> PathBuf {
    repo("mapper/tests/data/laspy/file_with_both_wkt_and_geotiff_vlrs.las")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_laspy_tile_becomes_a_map_a_small_robot_plans_on() {
    let dir = ScratchDir::new(&unique_prefix("from_las"));
    let tile = tile();
    let out = dir.vctp(&[
        "map",
        "from-las",
        tile.to_str().unwrap(),
        "--out",
        "tile.mcap",
        "--json",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["points_read"], 25_408);
    assert!(r["units_horizontal"]
        .as_str()
        .unwrap()
        .contains("0.3048006096"));
    let g = &r["map"]["geometry"];
    let (w, h) = (
        g["width"].as_f64().unwrap() * 0.2,
        g["height"].as_f64().unwrap() * 0.2,
    );
    assert!(
        (18.29..=18.9).contains(&w) && (12.19..=12.8).contains(&h),
        "{w} × {h} m"
    );
    let (lo, hi) = (
        r["z_min_m"].as_f64().unwrap(),
        r["z_max_m"].as_f64().unwrap(),
    );
    // The highest return *within the body band* (2.3 m above the support for the
    // default vehicle, design §12.2): the tile's canopy up to ≈ 427.5 m is overhead.
    assert!(
        (412.0..413.0).contains(&lo) && (416.0..418.5).contains(&hi),
        "{lo}..{hi}"
    );
    // The replayer's reader takes it as it is.
    let raw = terrain::recording::read_raw_recording(&dir.join("tile.mcap")).unwrap();
    assert_eq!(raw.messages.len(), 1);
    // The free ground in the tile's north-west: 13 m west to east.
    let (ox, oy) = (
        g["origin_x_m"].as_f64().unwrap(),
        g["origin_y_m"].as_f64().unwrap(),
    );
    let start = format!("{:.2},{:.2},0", ox + 1.1, oy + 10.1);
    let goal = format!("{:.2},{:.2}", ox + 12.8, oy + 11.3);
    let robot = repo("config/small_robot.toml");
    let args = [
        "plan",
        "--map",
        "tile.mcap",
        "--vehicle",
        robot.to_str().unwrap(),
        "--start",
        &start,
        "--goal",
        &goal,
        "--json",
        "plan.json",
    ];
    let out = dir.vctp(&args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "vctp {args:?}:\n{}\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["outcome"], "reached");
    assert_eq!(plan["violations"], 0);
    assert!(plan["samples"].as_array().unwrap().len() > 10);
}

#[test]
fn bad_inputs_name_the_file() {
    let dir = ScratchDir::new(&unique_prefix("from_las_bad"));
    let bytes = std::fs::read(tile()).unwrap();
    std::fs::write(dir.join("cut.las"), &bytes[..bytes.len() / 3]).unwrap();
    std::fs::write(dir.join("classes.toml"), "default = \"nope\"\n").unwrap();
    let base = ["map", "from-las", "cut.las", "--out", "a.mcap"];
    for (extra, needle) in [
        (&[][..], "cut.las"),
        (&["--units", "furlong"][..], "furlong"),
        (&["--classes", "classes.toml"][..], "classes.toml"),
        (&["--resolution", "0"][..], "resolution"),
        (&["--crop", "1,2,3"][..], "X0,Y0,W,H"),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = dir.vctp(&args);
        let err = text(&out.stderr);
        assert!(
            !out.status.success() && out.status.code().is_some(),
            "{args:?}: {err}"
        );
        assert!(
            !err.contains("panicked") && err.contains(needle),
            "{args:?}: {err}"
        );
    }
    // A crop that holds no point of the tile.
    let tile = tile();
    let out = dir.vctp(&[
        "map",
        "from-las",
        tile.to_str().unwrap(),
        "--out",
        "a.mcap",
        "--crop",
        "0,0,10,10",
    ]);
    let err = text(&out.stderr);
    assert!(
        !out.status.success() && err.contains("no point to map inside --crop"),
        "{err}"
    );
    let out = dir.vctp(&["map", "from-las", "missing.las", "--out", "a.mcap"]);
    assert!(!out.status.success() && text(&out.stderr).contains("missing.las"));
    assert!(!dir.join("a.mcap").exists());
}
