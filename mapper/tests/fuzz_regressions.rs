//! Regressions of the crashes the fuzz targets found (`fuzz/`, docs/fuzzing.md),
//! one test each, named after the target that found it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mapper::sensors::ros2::cdr::{Header, Quaternion, Time, Transform, TransformStamped, Vector3};
use mapper::sensors::ros2::tf::isometry;
use mapper::sensors::ros2::TfBuffer;
use mapper::survey::LengthUnit;

fn transform(rotation: Quaternion) -> Transform {
    Transform {
        translation: Vector3 {
            x: 0.0,
            y: 138.0,
            z: -42.25,
        },
        rotation,
    }
}

/// `ros2_tf`: a quaternion with finite but huge components (its norm overflows to
/// ∞) normalised to the zero quaternion, and lookups through the edge returned a
/// "rotation" of norm 0. It is refused when the transform is added.
#[test]
fn ros2_tf_quaternion_whose_norm_overflows_is_refused() {
    let huge = Quaternion {
        x: f64::MAX,
        y: 1.0,
        z: 0.0,
        w: 1e200,
    };
    let e = isometry(&transform(huge)).unwrap_err();
    assert!(e.contains("norm overflows"), "{e}");
    let t = TransformStamped {
        header: Header {
            stamp: Time { sec: 1, nanosec: 0 },
            frame_id: "map".into(),
        },
        child_frame_id: "lidar".into(),
        transform: transform(huge),
    };
    let mut tf = TfBuffer::new();
    let e = tf.add(&t, true).unwrap_err().to_string();
    assert!(
        e.contains("map -> lidar") && e.contains("norm overflows"),
        "{e}"
    );
    // Large but representable components are still a rotation.
    let big = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 1e150,
        w: 1e150,
    };
    let r = isometry(&transform(big)).unwrap().rotation;
    assert!(
        (r.norm() - 1.0).abs() < 1e-12 && (r.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12
    );
}

/// A one-point file at `dir/name` (LAZ if it ends `.laz`) of LAS `version`, read
/// back once (it must be accepted) and returned as bytes to break.
fn las_bytes(
    dir: &std::path::Path,
    name: &str,
    version: (u8, u8),
) -> (std::path::PathBuf, Vec<u8>) {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    let header = las::Builder::from(version).into_header().unwrap();
    let mut w = las::Writer::from_path(&path, header).unwrap();
    w.write_point(las::Point::default()).unwrap();
    w.close().unwrap();
    drop(w);
    assert!(mapper::survey::inspect_las(&path, Some(&LengthUnit::metre())).is_ok());
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

/// `inspect_las` of `bytes` written to `path`: its error text.
fn las_error(path: &std::path::Path, bytes: &[u8]) -> String {
    std::fs::write(path, bytes).unwrap();
    mapper::survey::inspect_las(path, Some(&LengthUnit::metre()))
        .unwrap_err()
        .to_string()
}

fn scratch(test: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("vctp-fuzz-regr-{test}-{}", std::process::id()))
}

/// `las_file`: a LAZ file whose chunk table claims 1.5 × 10⁹ chunks made laz
/// allocate 25 GB for the table before reading it (an abort, not an error). The
/// reader now refuses a chunk count the file cannot hold, naming it.
#[test]
fn las_file_laz_chunk_table_larger_than_the_file_is_refused() {
    let dir = scratch("laz");
    let (path, mut bytes) = las_bytes(&dir, "huge-chunk-table.laz", (1, 2));
    // The chunk table's offset is the first 8 bytes of the point data; its chunk
    // count follows a 4-byte version.
    let data = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let table = i64::from_le_bytes(bytes[data..data + 8].try_into().unwrap()) as usize;
    bytes[table + 4..table + 8].copy_from_slice(&1_566_399_837u32.to_le_bytes());
    let e = las_error(&path, &bytes);
    assert!(
        e.contains("huge-chunk-table.laz")
            && e.contains("not a readable LAS/LAZ file")
            && e.contains("lists 1566399837 chunks"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `las_file`: a LAS 1.4 header declaring 3.6 × 10¹⁸ point records (legacy count
/// 0) overflowed las's `offset_to_end_of_points` (a panic in builds with overflow
/// checks). The reader now refuses the header, naming the numbers.
#[test]
fn las_file_point_records_beyond_2_64_bytes_are_refused() {
    let dir = scratch("extent");
    let (path, mut bytes) = las_bytes(&dir, "huge-count.las", (1, 4));
    bytes[107..111].copy_from_slice(&0u32.to_le_bytes());
    bytes[247..255].copy_from_slice(&3_617_008_663_429_000_760u64.to_le_bytes());
    let e = las_error(&path, &bytes);
    assert!(
        e.contains("huge-count.las") && e.contains("3617008663429000760 point records"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A valid LAZ 1.4 file of 50 points in (layered) point `format` 6 or 7 at
/// `path`; returns its bytes.
fn layered_laz(path: &std::path::Path, format: u8) -> Vec<u8> {
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(format).unwrap();
    b.point_format.is_compressed = true;
    let mut w = las::Writer::from_path(path, b.into_header().unwrap()).unwrap();
    for i in 0..50 {
        w.write_point(las::Point {
            x: f64::from(i),
            gps_time: Some(f64::from(i)),
            color: (format == 7).then(|| las::Color::new(1, 2, 3)),
            ..las::Point::default()
        })
        .unwrap();
    }
    w.close().unwrap();
    drop(w);
    assert!(mapper::survey::inspect_las(path, Some(&LengthUnit::metre())).is_ok());
    std::fs::read(path).unwrap()
}

/// `las_file`: a LAZ 1.4 (layered, point format 6) chunk stating a layer of
/// 2.2 GB in a 15 KB file made laz allocate the layer's buffer before reading it
/// (docs/fuzzing.md crash 4). The reader now walks the chunks' layer sizes first
/// and refuses a layer that would run past the file, naming the chunk.
#[test]
fn las_file_laz_layer_larger_than_the_file_is_refused() {
    let dir = scratch("layers");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("huge-layer.laz");
    let mut bytes = layered_laz(&path, 6);
    // The first layer size: after the chunk table offset (8 bytes), the raw first
    // point (30 bytes) and the chunk's point count.
    let data = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let at = data + 8 + 30 + 4;
    bytes[at..at + 4].copy_from_slice(&2_225_864_704u32.to_le_bytes());
    let e = las_error(&path, &bytes);
    assert!(
        e.contains("huge-layer.laz") && e.contains("LAZ chunk 0") && e.contains("2225864704"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `las_file`: a LAZ file whose header states a point record of other than the
/// LASzip items' bytes (here 38 for format 7's 36) made laz's parallel reader
/// panic on an assertion while decompressing (docs/fuzzing.md crash 5). The
/// reader now refuses the file before opening it, with both sizes.
#[test]
fn las_file_laz_record_length_other_than_its_items_is_refused() {
    let dir = scratch("items");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("odd-record.laz");
    let mut bytes = layered_laz(&path, 7);
    assert_eq!(u16::from_le_bytes([bytes[105], bytes[106]]), 36);
    bytes[105..107].copy_from_slice(&38u16.to_le_bytes());
    let e = las_error(&path, &bytes);
    assert!(
        e.contains("odd-record.laz") && e.contains("take 36 bytes") && e.contains("are 38 bytes"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `las_file`: a LAS 1.4 file whose first extended VLR states 5 × 10¹⁸ bytes of
/// data made las allocate them before reading (an allocation failure, an abort;
/// docs/fuzzing.md crash 8). The reader now refuses it with the numbers.
#[test]
fn las_file_extended_vlr_longer_than_the_file_is_refused() {
    let dir = scratch("evlr");
    let (path, mut bytes) = las_bytes(&dir, "huge-evlr.las", (1, 4));
    let start = bytes.len() as u64;
    // An extended VLR header after the points: reserved, user id, record id, a
    // length of 0x4974_4345_4a4f_5250 bytes, description; no data.
    let mut evlr = vec![0u8; 60];
    evlr[2..6].copy_from_slice(b"test");
    evlr[20..28].copy_from_slice(&0x4974_4345_4a4f_5250u64.to_le_bytes());
    bytes.extend_from_slice(&evlr);
    bytes[235..243].copy_from_slice(&start.to_le_bytes());
    bytes[243..247].copy_from_slice(&1u32.to_le_bytes());
    let e = las_error(&path, &bytes);
    assert!(
        e.contains("huge-evlr.las")
            && e.contains("extended VLR")
            && e.contains(&format!("{}", 0x4974_4345_4a4f_5250u64)),
        "{e}"
    );
    // The same record with its data in the file is read.
    let mut ok = bytes[..start as usize + 60].to_vec();
    ok[start as usize + 20..start as usize + 28].copy_from_slice(&4u64.to_le_bytes());
    ok.extend_from_slice(b"data");
    std::fs::write(&path, &ok).unwrap();
    assert!(mapper::survey::inspect_las(&path, Some(&LengthUnit::metre())).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}
