//! Streaming big inputs (issue 24): the peak RSS of `vctp map from-las` and `vctp
//! map from-bag` does not grow with the input. A 10,000-point LAS 1.2 tile (written
//! with the `las` crate) is tiled in place (the same points again and again, the
//! header's counts scaled) to 120× and 480× (1.2 M and 4.8 M points, both beyond
//! the reader's batch of 2²⁰ points); a one-frame ROS 2 bag of 50,000 points to 10
//! and 100 frames (`vctp_tests::bag_tile`). The peak RSS (`VmHWM`, sampled while
//! it runs) of the larger must be within 1.25 × that of the smaller plus 16 MiB.
//! Measured figures are in docs/reliability.md §5.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::time::{Duration, Instant};
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

/// A 10,000-point tile, 50 × 50 m, ground class, gentle relief.
fn write_tile(path: &Path) {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 0.01,
            offset: 0.0,
        },
        y: las::Transform {
            scale: 0.01,
            offset: 0.0,
        },
        z: las::Transform {
            scale: 0.01,
            offset: 0.0,
        },
    };
    let header = b.into_header().unwrap();
    let mut w = las::Writer::from_path(path, header).unwrap();
    for j in 0..100 {
        for i in 0..100 {
            let (x, y) = (f64::from(i) * 0.5 + 0.1, f64::from(j) * 0.5 + 0.1);
            w.write_point(las::Point {
                x,
                y,
                z: 100.0 + 0.02 * x + 0.3 * (y * 0.2).sin(),
                classification: las::point::Classification::Ground,
                ..Default::default()
            })
            .unwrap();
        }
    }
    w.close().unwrap();
}

/// `src` with its point records repeated `n` times (LAS 1.2 header counts scaled).
fn tile_n(src: &Path, n: u32, out: &Path) {
    let f = std::fs::read(src).unwrap();
    let u32_at = |o: usize| u32::from_le_bytes(f[o..o + 4].try_into().unwrap());
    let offset = u32_at(96) as usize;
    let mut header = f[..offset].to_vec();
    for o in (107..131).step_by(4) {
        let v = u32_at(o) * n;
        header[o..o + 4].copy_from_slice(&v.to_le_bytes());
    }
    let mut out_f = std::io::BufWriter::new(std::fs::File::create(out).unwrap());
    use std::io::Write;
    out_f.write_all(&header).unwrap();
    for _ in 0..n {
        out_f.write_all(&f[offset..]).unwrap();
    }
    out_f.flush().unwrap();
}

/// Runs `vctp map from-las` on `las`; returns its peak RSS, KiB.
fn peak_rss_kib(las: &Path, out: &Path) -> u64 {
    peak_rss_of(
        &["map", "from-las"],
        las,
        out,
        &["--resolution", "1", "--units", "m"],
    )
}

/// Runs `vctp <command> INPUT --out OUT <extra>`; returns its peak RSS, KiB.
fn peak_rss_of(command: &[&str], input: &Path, out: &Path, extra: &[&str]) -> u64 {
    let mut p = ProcBuilder::new("vctp map", bin("vctp"))
        .args(command)
        .arg(input.as_os_str())
        .arg("--out")
        .arg(out.as_os_str())
        .args(extra)
        .spawn();
    let status_path = format!("/proc/{}/status", p.pid());
    let mut hwm = 0u64;
    let end = Instant::now() + Duration::from_secs(600);
    while p.is_running() && Instant::now() < end {
        if let Ok(s) = std::fs::read_to_string(&status_path) {
            if let Some(v) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.split_whitespace().next()?.parse().ok())
            {
                hwm = hwm.max(v);
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    p.expect_success(Duration::from_secs(10));
    hwm
}

/// The peak RSS `b` (KiB) of the larger input is within 1.25 × `a` + 16 MiB.
fn assert_flat(a: u64, b: u64, small: &str, big: &str) {
    assert!(a > 0 && b > 0, "no RSS read");
    assert!(
        b <= a + a / 4 + 16 * 1024,
        "peak RSS grew with the input: {a} KiB at {small}, {b} KiB at {big}"
    );
}

#[test]
fn from_las_peak_rss_does_not_grow_with_the_point_count() {
    let _wd = Watchdog::new("streaming RSS", Duration::from_secs(900));
    let dir = ScratchDir::new(&unique_prefix("rss"));
    let tile = dir.join("tile.las");
    write_tile(&tile);
    let (small, big) = (dir.join("x120.las"), dir.join("x480.las"));
    tile_n(&tile, 120, &small);
    tile_n(&tile, 480, &big);
    let a = peak_rss_kib(&small, &dir.join("x120.mcap"));
    let b = peak_rss_kib(&big, &dir.join("x480.mcap"));
    eprintln!("map from-las peak RSS: 1.2 M points {a} KiB, 4.8 M points {b} KiB");
    assert_flat(a, b, "1.2 M points", "4.8 M points");
}

/// Runs `vctp map from-bag` on `bag`; returns its peak RSS, KiB.
fn bag_peak_rss_kib(bag: &Path, out: &Path) -> u64 {
    peak_rss_of(
        &["map", "from-bag"],
        bag,
        out,
        &["--topic", "/points", "--resolution", "0.5"],
    )
}

#[test]
fn from_bag_peak_rss_does_not_grow_with_the_bag() {
    let _wd = Watchdog::new("streaming RSS, bag", Duration::from_secs(900));
    let dir = ScratchDir::new(&unique_prefix("rssbag"));
    let frame = dir.join("frame.mcap");
    vctp_tests::bag_tile::write_frame_bag(&frame, 50_000, 1_700_000_000_000_000_000);
    let (small, big, reversed) = (
        dir.join("x10.mcap"),
        dir.join("x100.mcap"),
        dir.join("x100r.mcap"),
    );
    let step_ns = 100_000_000;
    vctp_tests::bag_tile::tile_bag(&frame, 10, step_ns, false, &small);
    vctp_tests::bag_tile::tile_bag(&frame, 100, step_ns, false, &big);
    let a = bag_peak_rss_kib(&small, &dir.join("x10.out.mcap"));
    let b = bag_peak_rss_kib(&big, &dir.join("x100.out.mcap"));
    eprintln!("map from-bag peak RSS: 10 scans {a} KiB, 100 scans {b} KiB");
    assert_flat(a, b, "10 scans", "100 scans");
    // The same scans written in reverse time order (80 MB of clouds, beyond the
    // reader's 64 MiB window of clouds held early: several passes over the file)
    // give the same recording.
    vctp_tests::bag_tile::tile_bag(&frame, 100, step_ns, true, &reversed);
    let c = bag_peak_rss_kib(&reversed, &dir.join("x100r.out.mcap"));
    eprintln!("map from-bag peak RSS: 100 scans in reverse order {c} KiB");
    // Bounded by the clouds held early (at most the window).
    let window_kib = mapper::sensors::ros2::stream::WINDOW_BYTES / 1024;
    assert!(
        c <= a + a / 4 + window_kib + 16 * 1024,
        "reverse order: {c} KiB"
    );
    let forward = std::fs::read(dir.join("x100.out.mcap")).unwrap();
    let backward = std::fs::read(dir.join("x100r.out.mcap")).unwrap();
    assert!(
        forward == backward,
        "reverse file order changed the recording"
    );
    // No temporary file is left beside the outputs.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(left.is_empty(), "left: {left:?}");
}
