//! The path a real robot drove, checked against the map made from its own scan
//! (issue 20, docs/design.md §13): the monoforce Husky bag (`$VCTP_REALDATA/bags/
//! monoforce_husky`, never copied into the repository) holds one Ouster scan and
//! eight minutes of SLAM poses (`/tf` map -> base_link at ≈ 1 Hz) of the robot driving
//! through a forest. The scan is stamped 7 s before the first pose, over which the
//! robot stands still (0.01 m), so it is placed in `map` with `--tf-tolerance 7.1`.
//!
//! Along the driven path (poses interpolated every 0.25 s) the field of
//! config/husky.toml must find the cells admissible at the recorded heading's bin, and
//! its fitted pitch and roll must match the robot's recorded attitude, at the poses
//! *registered* with the scan: base_link's height above the scan's ground within
//! [`REGISTRATION_M`] of the first pose's (later the SLAM poses drift: base_link ends
//! 0.2–0.26 m higher). Without `VCTP_REALDATA` the test prints "skipped:
//! VCTP_REALDATA is unset" and passes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use mapper::sensors::hygiene::{Hygiene, SelfBox};
use mapper::sensors::ros2::{read_bag, BagOptions, ScanOutcome};
use serde::Deserialize;
use std::path::Path;
use vctp_tests::{realdata, unique_prefix, ScratchDir};

/// How far base_link's height above the scan's ground may differ from the first
/// pose's for the pose to count as registered with the scan, m: the body rides
/// ±0.05 m on its tyres over the start's patch; more is drift of the SLAM poses.
const REGISTRATION_M: f64 = 0.1;
/// The largest difference between the field's fitted pitch/roll and the robot's
/// recorded attitude at an admissible registered pose, degrees (the recorded
/// heading lies up to 22.5° from its bin's; the fit uses 5 support samples per
/// contact).
const ATTITUDE_TOLERANCE_DEG: f64 = 3.0;
/// Half side of the square around a pose in which the scan's ground is read, m.
const GROUND_WINDOW_M: f64 = 0.75;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn config(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

#[derive(Deserialize)]
struct Field {
    grid: FieldGrid,
    /// Per cell (row-major), per heading bin (k · 45°).
    cells: Vec<Vec<Pair>>,
}

#[derive(Deserialize)]
struct FieldGrid {
    origin: [f64; 2],
    resolution: f64,
    width: usize,
    height: usize,
}

#[derive(Deserialize)]
struct Pair {
    reasons: u32,
    unknown: bool,
    pitch_rad: f64,
    roll_rad: f64,
}

/// One pose of the driven path: time since the first sample (s), x, y, z (m), roll,
/// pitch (REP 103: positive nose down), yaw (rad).
struct Pose {
    t_s: f64,
    /// A sample of the bag (else interpolated between two).
    recorded: bool,
    xyz: [f64; 3],
    rpy: [f64; 3],
}

/// The 10th-percentile height of the scan's returns within the window around
/// (x, y), if it holds at least 5.
fn ground_at(points: &[[f64; 3]], x: f64, y: f64) -> Option<f64> {
    let mut z: Vec<f64> = points
        .iter()
        .filter(|p| (p[0] - x).abs() <= GROUND_WINDOW_M && (p[1] - y).abs() <= GROUND_WINDOW_M)
        .map(|p| p[2])
        .collect();
    if z.len() < 5 {
        return None;
    }
    z.sort_by(f64::total_cmp);
    Some(z[z.len() / 10])
}

#[test]
fn the_husky_s_driven_path_lies_on_admissible_cells_with_its_recorded_attitude() {
    let Some(root) = realdata() else { return };
    let bag = root.join("bags/monoforce_husky");
    let dir = ScratchDir::new(&unique_prefix("realdata-husky"));
    let bag_arg = bag.to_str().unwrap();
    let (vehicle, self_box) = (config("husky.toml"), config("self_box_husky.toml"));
    let o = dir.vctp(&[
        "map",
        "from-bag",
        bag_arg,
        "--tf-tolerance",
        "7.1",
        "--self-box",
        &self_box,
        "--vehicle",
        &vehicle,
        "--out",
        "h.mcap",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["frame"], "map", "{summary}");
    assert_eq!(summary["scans_held"], 1, "{summary}");
    let o = dir.vctp(&[
        "field",
        "--map",
        "h.mcap",
        "--vehicle",
        &vehicle,
        "--json",
        "f.json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let field: Field =
        serde_json::from_slice(&std::fs::read(dir.path().join("f.json")).unwrap()).unwrap();
    let g = &field.grid;

    // The poses, and the scan's own returns in map (the body removed).
    let mut read = read_bag(
        &bag,
        &BagOptions {
            frame: Some("map".into()),
            tf_tolerance_ns: 7_100_000_000,
            ..BagOptions::default()
        },
    )
    .unwrap();
    let self_box: SelfBox = mapper::daemon::load_self_box(Path::new(&self_box)).unwrap();
    let filters = Hygiene {
        self_box: Some(self_box),
        ..Hygiene::default()
    }
    .resolve()
    .unwrap();
    let ScanOutcome::Scan(scan) = read.scan_with(0, &filters).unwrap() else {
        panic!("the scan is not placed in map")
    };
    let points: Vec<[f64; 3]> = scan.points.iter().map(|p| [p.x_m, p.y_m, p.z_m]).collect();
    let mut tf = read.tf().clone();
    let stamps = tf.stamps("base_link");
    let (first, last) = (stamps[0], *stamps.last().unwrap());
    // The recorded samples and, between them, interpolated points ≤ 0.25 s apart:
    // admissibility is judged on all, attitude only on the recorded ones (between
    // samples a 1 Hz attitude is a guess, wrong in a ditch).
    let step_ns = 250_000_000;
    let mut times: Vec<(u64, bool)> = Vec::new();
    for w in stamps.windows(2) {
        let mut t = w[0];
        times.push((t, true));
        while t + step_ns < w[1] {
            t += step_ns;
            times.push((t, false));
        }
    }
    times.push((last, true));
    let poses: Vec<Pose> = times
        .iter()
        .map(|&(t, recorded)| {
            let p = tf.lookup("map", "base_link", t).unwrap();
            let (r, pi, y) = p.rotation.euler_angles();
            let v = p.translation.vector;
            Pose {
                t_s: (t - first) as f64 * 1e-9,
                recorded,
                xyz: [v.x, v.y, v.z],
                rpy: [r, pi, y],
            }
        })
        .collect();

    let mut h0: Option<f64> = None;
    let (mut on_ground, mut unregistered, mut outside) = (0, 0, 0);
    let (mut unknown, mut unknown_ok) = (0, 0);
    let mut judged: Vec<(f64, u32, f64)> = Vec::new(); // (t, reasons, attitude error °)
    for pose in &poses {
        let [x, y, z] = pose.xyz;
        let Some(ground) = ground_at(&points, x, y) else {
            continue;
        };
        on_ground += 1;
        let h = z - ground;
        let h0 = *h0.get_or_insert(h);
        let (i, j) = (
            (x - g.origin[0]) / g.resolution,
            (y - g.origin[1]) / g.resolution,
        );
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < g.width && (j as usize) < g.height) {
            outside += 1;
            continue;
        }
        if (h - h0).abs() > REGISTRATION_M {
            unregistered += 1;
            continue;
        }
        let bin = (pose.rpy[2] / std::f64::consts::FRAC_PI_4)
            .round()
            .rem_euclid(8.0) as usize;
        let pair = &field.cells[j as usize * g.width + i as usize][bin];
        if pair.unknown {
            unknown += 1;
            unknown_ok += usize::from(pair.reasons == 0);
            continue;
        }
        // The field's pitch is positive nose up, REP 103's nose down.
        let dp = (pair.pitch_rad + pose.rpy[1]).to_degrees();
        let dr = (pair.roll_rad - pose.rpy[0]).to_degrees();
        let err = if pose.recorded {
            dp.abs().max(dr.abs())
        } else {
            f64::NAN
        };
        if pair.reasons != 0 || err > ATTITUDE_TOLERANCE_DEG {
            println!(
                "  t {:.2} s at ({x:.2}, {y:.2}) heading {:.0}° (bin {bin}): reasons {}, \
                 recorded pitch {:.1}° roll {:.1}°, fitted {:.1}° {:.1}°",
                pose.t_s,
                pose.rpy[2].to_degrees(),
                pair.reasons,
                -pose.rpy[1].to_degrees(),
                pose.rpy[0].to_degrees(),
                pair.pitch_rad.to_degrees(),
                pair.roll_rad.to_degrees()
            );
        }
        judged.push((pose.t_s, pair.reasons, err));
    }
    let admissible = judged.iter().filter(|j| j.1 == 0).count();
    let mut errs: Vec<f64> = judged
        .iter()
        .filter(|j| j.1 == 0 && j.2.is_finite())
        .map(|j| j.2)
        .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs.get(errs.len() / 2).copied().unwrap_or(f64::NAN);
    let worst = errs.last().copied().unwrap_or(f64::NAN);
    println!(
        "monoforce_husky: {} poses every 0.25 s, {on_ground} over the scan's ground: {outside} \
         off the grid, {unregistered} not registered with the scan, {unknown} on unknown support \
         ({unknown_ok} admissible), {} judged on measured support: {admissible} admissible; at \
         the {} recorded samples of those the fitted attitude is off by median {median:.2}°, \
         worst {worst:.2}°",
        poses.len(),
        judged.len(),
        errs.len()
    );
    assert!(judged.len() >= 60, "too few poses judged: {}", judged.len());
    assert!(
        errs.len() >= 15,
        "too few recorded samples judged: {}",
        errs.len()
    );
    let share = admissible as f64 / judged.len() as f64;
    assert!(
        share >= 0.9,
        "only {:.0} % of the registered poses on measured support are admissible",
        share * 100.0
    );
    assert!(median <= 1.5, "attitude error median {median:.2}°");
    assert!(
        worst <= ATTITUDE_TOLERANCE_DEG,
        "an admissible pose's fitted attitude is {worst:.2}° from the recorded one"
    );
}
