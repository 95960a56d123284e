//! The ROS 2 bag written by the official Python tooling (`rosbags`, pinned in
//! tests/python/requirements.txt) by `tests/python/write_ros2_bag.py`: a lidar on
//! a moving vehicle (`/tf`, `/tf_static`) observing a plane with a box, and the same
//! world points in the map frame, scan by scan, for comparison.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The world points the script wrote, one entry per scan that should survive.
#[derive(Debug, Clone)]
pub struct World {
    /// The bag's MCAP file.
    pub mcap: PathBuf,
    /// (stamp_ns, points as [x, y, z, label]) per kept scan, in time order.
    pub scans: Vec<(u64, Vec<[f64; 4]>)>,
    /// NaN points written in the kept scans.
    pub nan_points: usize,
    /// Scans written in a frame that is not in the tf tree.
    pub dropped_scans: usize,
    /// Scans written.
    pub scans_written: usize,
}

/// Runs the script into `dir` (bag directory `dir/bag`, world `dir/world.json`).
///
/// # Panics
/// When Python, rosbags or the script fails (the test then fails; it never skips).
pub fn write_bag(dir: &Path) -> World {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/write_ros2_bag.py");
    let bag_dir = dir.join("bag");
    let world = dir.join("world.json");
    let _ = std::fs::remove_dir_all(&bag_dir);
    let out = Command::new(crate::python_env::python())
        .arg(&script)
        .arg(&bag_dir)
        .arg(&world)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", script.display()));
    assert!(
        out.status.success(),
        "{} failed: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&world).expect("the script wrote no world file");
    let v: serde_json::Value = serde_json::from_str(&text).expect("world.json is not JSON");
    let count = |k: &str| {
        v[k].as_u64()
            .unwrap_or_else(|| panic!("world.json lacks {k}")) as usize
    };
    let scans = v["scans"]
        .as_array()
        .expect("world.json lacks scans")
        .iter()
        .map(|s| {
            let stamp = s["stamp_ns"].as_u64().expect("scan without stamp_ns");
            let pts = s["points"]
                .as_array()
                .expect("scan without points")
                .iter()
                .map(|p| {
                    let a = p.as_array().expect("a point is not an array");
                    let f = |i: usize| a[i].as_f64().expect("a coordinate is not a number");
                    [f(0), f(1), f(2), f(3)]
                })
                .collect();
            (stamp, pts)
        })
        .collect();
    World {
        mcap: PathBuf::from(v["mcap"].as_str().expect("world.json lacks mcap")),
        scans,
        nan_points: count("nan_points"),
        dropped_scans: count("dropped_scans"),
        scans_written: count("scans_written"),
    }
}
