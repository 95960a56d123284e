//! Seeds of the decoder targets other than the increment and recording ones: small
//! valid inputs built with the formats' own writers (CDR, MCAP, sqlite3, LAS/LAZ,
//! GeoTIFF, ESRI ASCII, TOML, the live payloads), plus slices of the real files
//! of the folder named by `VCTP_REALDATA` when it is set and exists. Every
//! seed is written under the corpus directory only (git-ignored).

use mapper::dem::geotiff::{geokey_directory, write_geotiff};
use mapper::sensors::ros2::cdr::{encode, Header, PointCloud2, PointField, TfMessage, Time};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use tiff::encoder::colortype;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Largest slice of a real file used as a seed, bytes.
const MAX_REAL_SLICE: usize = 64 << 10;

/// Writes `name` under `dir/target/` (the first byte of the input, if any, is the
/// target's selector and is part of `bytes`).
fn put(dir: &Path, target: &str, name: &str, bytes: &[u8]) -> Result<usize> {
    let d = dir.join(target);
    std::fs::create_dir_all(&d)?;
    std::fs::write(d.join(name), bytes)?;
    Ok(1)
}

fn with_selector(selector: u8, bytes: &[u8]) -> Vec<u8> {
    let mut v = vec![selector];
    v.extend_from_slice(bytes);
    v
}

const T0: u64 = 1_700_000_000_000_000_000;

fn time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

/// A tf message of `(parent, child, translation)` edges at `ns`, each rotated
/// 45° about z, described as data.
fn tf_message(ns: u64, edges: &[(&str, &str, [f64; 3])]) -> Result<TfMessage> {
    let t = time(ns);
    let transforms: Vec<serde_json::Value> = edges
        .iter()
        .map(|(parent, child, [x, y, z])| {
            serde_json::json!({
                "header": { "stamp": { "sec": t.sec, "nanosec": t.nanosec }, "frame_id": parent },
                "child_frame_id": child,
                "transform": {
                    "translation": { "x": x, "y": y, "z": z },
                    "rotation": { "x": 0.0, "y": 0.0, "z": 0.382_683_432_365_089_8, "w": 0.923_879_532_511_286_7 }
                }
            })
        })
        .collect();
    Ok(serde_json::from_value(
        serde_json::json!({ "transforms": transforms }),
    )?)
}

/// The map → odom → base_link → lidar chain at `ns`.
fn tf_chain(ns: u64) -> Result<TfMessage> {
    tf_message(
        ns,
        &[
            ("map", "odom", [1.0, 2.0, 0.0]),
            ("odom", "base_link", [0.5, 0.0, 0.0]),
            ("base_link", "lidar", [0.2, 0.0, 1.1]),
        ],
    )
}

/// A 2 × 3 cloud of xyz f32 + u16 label (point_step 16) in `lidar`.
fn cloud_bytes(ns: u64, little_endian: bool, with_nan: bool) -> Result<Vec<u8>> {
    // Per point: x, y, z (f32), label (u16), 2 bytes of padding.
    let word = |v: [u8; 4], w: [u8; 4]| if little_endian { v } else { w };
    let data: Vec<u8> = (0..6u16)
        .flat_map(|k| {
            let x = if with_nan && k == 3 {
                f32::NAN
            } else {
                1.0 + f32::from(k)
            };
            let (y, z) = (-0.5 * f32::from(k), -1.0f32);
            let label = (k % 3).to_le_bytes();
            let label = if little_endian {
                label
            } else {
                [label[1], label[0]]
            };
            [x, y, z]
                .into_iter()
                .flat_map(move |v| word(v.to_le_bytes(), v.to_be_bytes()))
                .chain(label)
                .chain([0, 0])
        })
        .collect();
    let field = |name: &str, offset, datatype| PointField {
        name: name.into(),
        offset,
        datatype,
        count: 1,
    };
    let msg = PointCloud2 {
        header: Header {
            stamp: time(ns),
            frame_id: "lidar".into(),
        },
        height: 2,
        width: 3,
        fields: vec![
            field("x", 0, 7),
            field("y", 4, 7),
            field("z", 8, 7),
            field("label", 12, 4),
        ],
        is_bigendian: !little_endian,
        point_step: 16,
        row_step: 48,
        data: &data,
        is_dense: !with_nan,
    };
    Ok(encode(&msg, little_endian)?)
}

type Msg = (&'static str, &'static str, u64, Vec<u8>);

fn bag_messages() -> Result<Vec<Msg>> {
    const PC2: &str = "sensor_msgs/msg/PointCloud2";
    const TFM: &str = "tf2_msgs/msg/TFMessage";
    let statics = tf_message(T0, &[("base_link", "lidar", [0.2, 0.0, 1.1])])?;
    let dynamic = |ns: u64| tf_message(ns, &[("map", "base_link", [ns as f64 * 1e-10, 0.0, 0.0])]);
    Ok(vec![
        ("/tf_static", TFM, T0, encode(&statics, true)?),
        ("/tf", TFM, T0, encode(&dynamic(T0)?, true)?),
        (
            "/points",
            PC2,
            T0 + 50_000_000,
            cloud_bytes(T0 + 50_000_000, true, true)?,
        ),
        (
            "/tf",
            TFM,
            T0 + 100_000_000,
            encode(&dynamic(T0 + 100_000_000)?, true)?,
        ),
        (
            "/points",
            PC2,
            T0 + 60_000_000,
            cloud_bytes(T0 + 60_000_000, false, false)?,
        ),
    ])
}

fn mcap_bag(messages: &[Msg], compression: Option<mcap::Compression>) -> Result<Vec<u8>> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(compression)
        .chunk_size(Some(256))
        .create(Cursor::new(Vec::new()))?;
    let mut channels: BTreeMap<&str, u16> = BTreeMap::new();
    for (i, (topic, schema, ns, data)) in messages.iter().enumerate() {
        let id = match channels.get(topic) {
            Some(id) => *id,
            None => {
                let s = w.add_schema(schema, "ros2msg", b"")?;
                let c = w.add_channel(s, topic, "cdr", &BTreeMap::new())?;
                channels.insert(*topic, c);
                c
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: i as u32,
            log_time: *ns,
            publish_time: *ns,
        };
        w.write_to_known_channel(&header, data)?;
    }
    w.finish()?;
    Ok(w.into_inner().into_inner())
}

/// The same messages as a rosbag2 sqlite3 file (the schema `ros2 bag record -s
/// sqlite3` creates), written to `path`.
fn db3_bag(path: &Path, messages: &[Msg]) -> Result<Vec<u8>> {
    let _ = std::fs::remove_file(path);
    {
        let conn = rusqlite::Connection::open(path)?;
        conn.execute_batch(mapper::sensors::ros2::db3::ROSBAG2_SCHEMA_SQL)?;
        let mut ids: BTreeMap<&str, i64> = BTreeMap::new();
        for (topic, ty, ns, data) in messages {
            let id = match ids.get(topic) {
                Some(id) => *id,
                None => {
                    let id = ids.len() as i64 + 1;
                    conn.execute(
                        "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '')",
                        rusqlite::params![id, topic, ty],
                    )?;
                    ids.insert(*topic, id);
                    id
                }
            };
            conn.execute(
                "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
                rusqlite::params![id, *ns as i64, data],
            )?;
        }
    }
    let bytes = std::fs::read(path)?;
    std::fs::remove_file(path)?;
    Ok(bytes)
}

/// Little-endian bytes of u16 words.
fn le_words(words: &[u16]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// The CRS a LAS seed records.
enum Crs {
    Wkt(&'static str),
    GeoKeys(&'static [(u16, u16)]),
}

const WKT_UTM: &str = r#"PROJCS["WGS 84 / UTM zone 42N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["central_meridian",69],UNIT["metre",1],AUTHORITY["EPSG","32642"]]"#;
const WKT_FOOT: &str = r#"COMPD_CS["c",PROJCS["p",GEOGCS["g",DATUM["d",SPHEROID["s",6378137,298.257]],UNIT["degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic_2SP"],UNIT["US survey foot",0.304800609601219]],VERT_CS["v",VERT_DATUM["v",2005],UNIT["foot",0.3048]]]"#;
const WKT2: &str = r#"PROJCRS["RGF93 / Lambert-93",BASEGEOGCRS["RGF93",DATUM["RGF93",ELLIPSOID["GRS 1980",6378137,298.257222101,LENGTHUNIT["metre",1]]]],CONVERSION["Lambert-93",METHOD["Lambert Conic Conformal (2SP)"]],CS[Cartesian,2],AXIS["easting",east],LENGTHUNIT["metre",1],ID["EPSG",2154]]"#;
const WKT_GEO: &str = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],UNIT["degree",0.0174532925199433],AUTHORITY["EPSG","4326"]]"#;
const KEYS_UTM: &[(u16, u16)] = &[(1024, 1), (1025, 1), (3072, 32613)];
const KEYS_FOOT: &[(u16, u16)] = &[(1024, 1), (3072, 32767), (3076, 9002), (4099, 9003)];
const KEYS_GEO: &[(u16, u16)] = &[(1024, 2), (1025, 1), (2048, 4326)];

fn las_file(path: &Path, version: (u8, u8), format: u8, crs: &Crs) -> Result<Vec<u8>> {
    let mut b = las::Builder::from(version);
    b.point_format = las::point::Format::new(format)?;
    if path.extension().is_some_and(|e| e == "laz") {
        b.point_format.is_compressed = true;
    }
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 0.01,
            offset: 500_000.0,
        },
        y: las::Transform {
            scale: 0.01,
            offset: 4_000_000.0,
        },
        z: las::Transform {
            scale: 0.01,
            offset: 0.0,
        },
    };
    if let Crs::GeoKeys(keys) = crs {
        b.vlrs.push(las::Vlr {
            user_id: "LASF_Projection".into(),
            record_id: 34735,
            description: String::new(),
            data: le_words(&geokey_directory(keys)),
        });
    }
    let mut header = b.into_header()?;
    if let Crs::Wkt(wkt) = crs {
        header.set_wkt_crs(wkt.as_bytes().to_vec())?;
    }
    {
        let mut w = las::Writer::from_path(path, header)?;
        for k in 0..12u8 {
            w.write_point(las::Point {
                x: 500_000.0 + f64::from(k),
                y: 4_000_000.0 + f64::from(k % 4),
                z: 100.0 + 0.1 * f64::from(k),
                classification: las::point::Classification::new(
                    [1, 2, 3, 6, 7, 9][usize::from(k % 6)],
                )?,
                gps_time: Some(0.0),
                color: Some(las::Color::default()),
                ..Default::default()
            })?;
        }
        w.close()?;
    }
    let bytes = std::fs::read(path)?;
    std::fs::remove_file(path)?;
    Ok(bytes)
}

/// The real-data folder, if there is one.
fn realdata() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("VCTP_REALDATA")?);
    dir.is_dir().then_some(dir)
}

/// The first [`MAX_REAL_SLICE`] bytes of every file under `dir/sub` whose name
/// ends with one of `exts`, as seeds of `target` (after `selector`).
fn real_slices(
    out: &Path,
    target: &str,
    selector: Option<u8>,
    sub: &str,
    exts: &[&str],
) -> Result<usize> {
    let Some(root) = realdata() else {
        return Ok(0);
    };
    let mut stack = vec![root.join(sub)];
    let mut n = 0;
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let name = p.file_name().map(|s| s.to_string_lossy().into_owned());
            let Some(name) = name.filter(|s| exts.iter().any(|x| s.ends_with(x))) else {
                continue;
            };
            let mut f = std::fs::File::open(&p)?;
            let mut head = Vec::new();
            use std::io::Read;
            (&mut f)
                .take(MAX_REAL_SLICE as u64)
                .read_to_end(&mut head)?;
            let bytes = match selector {
                Some(s) => with_selector(s, &head),
                None => head,
            };
            n += put(out, target, &format!("real-{name}"), &bytes)?;
        }
    }
    Ok(n)
}

/// Writes the seeds of every decoder target; returns how many.
pub fn write(dir: &Path) -> Result<usize> {
    let mut n = 0;
    let scratch = std::env::temp_dir().join(format!("vctp-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;

    // ros2_cloud: CDR messages (mode 0), then structured layouts (mode 1).
    for (le, nan) in [(true, false), (false, false), (true, true)] {
        let name = format!(
            "cloud-{}{}.bin",
            if le { "le" } else { "be" },
            if nan { "-nan" } else { "" }
        );
        n += put(
            dir,
            "ros2_cloud",
            &name,
            &with_selector(0, &cloud_bytes(T0, le, nan)?),
        )?;
    }
    n += put(
        dir,
        "ros2_cloud",
        "layout-a.bin",
        &with_selector(1, &[1, 2, 3, 4, 5, 6, 7, 8, 16, 3, 2, 0, 1, 1, 1, 1]),
    )?;
    n += put(
        dir,
        "ros2_cloud",
        "layout-b.bin",
        &with_selector(3, &[0u8; 64]),
    )?;

    // ros2_tf.
    n += put(
        dir,
        "ros2_tf",
        "tf-le.bin",
        &with_selector(0, &encode(&tf_chain(T0)?, true)?),
    )?;
    n += put(
        dir,
        "ros2_tf",
        "tf-be-static.bin",
        &with_selector(2, &encode(&tf_chain(T0)?, false)?),
    )?;
    n += put(
        dir,
        "ros2_tf",
        "structured.bin",
        &with_selector(
            1,
            &[
                5, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
            ],
        ),
    )?;

    // read_bag and read_db3: the same messages, MCAP (three compressions) and sqlite3.
    let messages = bag_messages()?;
    for (name, c) in [
        ("none", None),
        ("zstd", Some(mcap::Compression::Zstd)),
        ("lz4", Some(mcap::Compression::Lz4)),
    ] {
        let bag = mcap_bag(&messages, c)?;
        n += put(
            dir,
            "read_bag",
            &format!("bag-{name}.mcap"),
            &with_selector(0, &bag),
        )?;
        n += put(
            dir,
            "read_bag",
            &format!("bag-{name}-label-map.mcap"),
            &with_selector(6, &bag),
        )?;
    }
    let db3 = db3_bag(&scratch.join("bag.db3"), &messages)?;
    n += put(dir, "read_db3", "bag.db3", &with_selector(0, &db3))?;
    n += put(
        dir,
        "read_db3",
        "bag-label-map.db3",
        &with_selector(6, &db3),
    )?;
    n += real_slices(dir, "read_bag", Some(0), "bags", &[".mcap"])?;
    n += real_slices(dir, "read_db3", Some(0), "bags", &[".db3"])?;

    // las_file: LAS 1.2 and 1.4, plain and LAZ, WKT and GeoTIFF-key CRSs.
    let crss = [
        ("wkt-utm", Crs::Wkt(WKT_UTM)),
        ("wkt-foot", Crs::Wkt(WKT_FOOT)),
        ("wkt2", Crs::Wkt(WKT2)),
        ("keys-utm", Crs::GeoKeys(KEYS_UTM)),
        ("keys-foot", Crs::GeoKeys(KEYS_FOOT)),
        ("keys-geo", Crs::GeoKeys(KEYS_GEO)),
    ];
    for (name, crs) in &crss {
        let (version, format) = if matches!(crs, Crs::Wkt(_)) {
            ((1, 4), 7)
        } else {
            ((1, 2), 3)
        };
        for ext in ["las", "laz"] {
            let bytes = las_file(&scratch.join(format!("seed.{ext}")), version, format, crs)?;
            n += put(
                dir,
                "las_file",
                &format!("{name}.{ext}"),
                &with_selector(0, &bytes),
            )?;
        }
    }
    let laspy = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../mapper/tests/data/laspy/file_with_both_wkt_and_geotiff_vlrs.las");
    if let Ok(bytes) = std::fs::read(&laspy) {
        let head = &bytes[..bytes.len().min(MAX_REAL_SLICE)];
        n += put(
            dir,
            "las_file",
            "laspy-both-crs-head.las",
            &with_selector(0, head),
        )?;
    }
    n += real_slices(dir, "las_file", Some(0), "las", &[".las", ".laz"])?;

    // crs_units: WKT texts and GeoKey directories.
    for (name, wkt) in [
        ("utm", WKT_UTM),
        ("foot", WKT_FOOT),
        ("wkt2", WKT2),
        ("geo", WKT_GEO),
    ] {
        n += put(dir, "crs_units", &format!("wkt-{name}.txt"), wkt.as_bytes())?;
    }
    for (name, keys) in [("utm", KEYS_UTM), ("foot", KEYS_FOOT), ("geo", KEYS_GEO)] {
        let bytes = le_words(&geokey_directory(keys));
        n += put(dir, "crs_units", &format!("keys-{name}.bin"), &bytes)?;
    }

    // live_payloads: a valid points sample (with filters) and a valid pose.
    let header = ipc_types::PointsHeader {
        schema_version: ipc_types::PROTOCOL_VERSION,
        seq: 1,
        stamp_ns: T0,
        point_count: 3,
        pose_x_m: 10.0,
        pose_y_m: 20.0,
        pose_z_m: 1.0,
        qz: std::f64::consts::FRAC_PI_8.sin(),
        qw: std::f64::consts::FRAC_PI_8.cos(),
        ..Default::default()
    };
    let mut sample = vec![0u8];
    sample.extend_from_slice(&[50, 0, 200, 0, 1, 0, 0, 20, 0, 40, 40, 0]);
    sample.extend_from_slice(&vctp_fuzz::points_header_bytes(&header));
    for (x, label) in [(2.0f32, 0u16), (5.0, 3), (f32::NAN, 0xFFFF)] {
        for v in [x, 1.0, -0.5] {
            sample.extend_from_slice(&v.to_le_bytes());
        }
        sample.extend_from_slice(&label.to_le_bytes());
        sample.extend_from_slice(&[0, 0]);
    }
    n += put(dir, "live_payloads", "points.bin", &sample)?;
    let pose = ipc_types::VehiclePose {
        schema_version: ipc_types::PROTOCOL_VERSION,
        seq: 1,
        stamp_ns: T0,
        ..ipc_types::VehiclePose::new(3.0, -4.0, 0.5, 1.5, ipc_types::Direction::Forward)
    };
    n += put(
        dir,
        "live_payloads",
        "pose.bin",
        &with_selector(1, &vctp_fuzz::vehicle_pose_bytes(&pose)),
    )?;

    // dem_ascii and dem_geotiff.
    let asc = "ncols 3\nnrows 2\nxllcorner 500000\nyllcorner 4000000\ncellsize 10\nNODATA_value -9999\n1 2 3\n4 -9999 6\n";
    n += put(dir, "dem_ascii", "small.asc", asc.as_bytes())?;
    let asc_centre = "NCOLS 2\r\nNROWS 2\r\nXLLCENTER -97.5\r\nYLLCENTER 32.8\r\nDX 0.001\r\nDY 0.001\r\n1.5 2.5\r\n3.5 4.5\r\n";
    n += put(dir, "dem_ascii", "centre.asc", asc_centre.as_bytes())?;
    n += real_slices(dir, "dem_ascii", None, "dem", &[".asc"])?;
    let s = 3.0 / 3600.0;
    let tif = write_geotiff::<colortype::GrayI16>(
        3,
        2,
        &[100, 101, 102, -32768, 104, 105],
        [s, s, 0.0],
        [0.0, 0.0, 0.0, -97.5, 32.8, 0.0],
        KEYS_GEO,
        Some("-32768"),
        1,
    )?;
    n += put(dir, "dem_geotiff", "int16-geo.tif", &tif)?;
    let tif = write_geotiff::<colortype::Gray32Float>(
        2,
        2,
        &[1.0, 2.0, 3.0, f32::NAN],
        [10.0, 10.0, 0.0],
        [0.0, 0.0, 0.0, 500_000.0, 4_000_000.0, 0.0],
        KEYS_UTM,
        None,
        1,
    )?;
    n += put(dir, "dem_geotiff", "f32-utm.tif", &tif)?;
    let tif = write_geotiff::<colortype::Gray64Float>(
        2,
        1,
        &[1.0, 2.0],
        [3.0, 3.0, 0.0],
        [0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0],
        KEYS_FOOT,
        None,
        1,
    )?;
    n += put(dir, "dem_geotiff", "f64-foot.tif", &tif)?;
    n += real_slices(dir, "dem_geotiff", None, "dem", &[".tif", ".tiff"])?;

    // toml_configs: the shipped files, one per loader.
    let configs = [
        (0u8, "vehicle", terrain::vehicle::DEFAULT_VEHICLE_TOML),
        (
            1,
            "policy",
            "pitch_max_deg = 10\nroll_max_deg = 8\nw_a = 1\nw_s = 0\nw_u = 0\nw_t = 1\n",
        ),
        (2, "surfaces", terrain::catalogue::DEFAULT_CATALOGUE_TOML),
        (
            3,
            "self_box",
            include_str!("../../config/self_box_husky.toml"),
        ),
        (4, "las_classes", mapper::survey::DEFAULT_CLASSES_TOML),
        (5, "bag", mapper::sensors::ros2::DEFAULT_BAG_TOML),
        (
            0,
            "small_robot",
            include_str!("../../config/small_robot.toml"),
        ),
    ];
    for (selector, name, text) in configs {
        n += put(
            dir,
            "toml_configs",
            &format!("{name}.toml"),
            &with_selector(selector, text.as_bytes()),
        )?;
    }
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(n)
}
