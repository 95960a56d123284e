//! `vctp bench fusion --live`: the same synthetic OS1-128 scans through the real
//! live mapper process — published on `vctp/sensor/points` (docs/ipc.md §9), fused
//! by `vctp mapper --points`, answered as map increments on `vctp/map/increments`.
//! Lock-step (one scan in flight): each scan's latency is published → increment
//! received, and points/s over the run is a lower bound on the process's sustained
//! rate (transfer, frame transform, fusion and publication included).

use super::bench::{median_ms, Machine};
use super::bench_fusion::{scan, OS1_128_POINTS_PER_S};
use anyhow::{bail, Context, Result};
use ipc_types::transport::settings::{MAP_INCREMENTS, SENSOR_POINTS};
use ipc_types::transport::{create_node, IncrementSubscriber, PointsPublisher};
use ipc_types::{point_labels, PointsHeader, PROTOCOL_VERSION};
use launcher::supervisor::Supervisor;
use launcher::{locate::Stages, run_prefix, LiveInput};
use mapper::fusion::{Point, PointLabel};
use serde::Serialize;
use std::time::{Duration, Instant};
use terrain::scenario::SplitMix64;

#[derive(Serialize)]
struct Report {
    bench: &'static str,
    machine: Machine,
    grid: String,
    scans: usize,
    points_per_scan: usize,
    scan_to_increment_ms_median: f64,
    scan_to_increment_ms_max: f64,
    points_per_s: f64,
    target_points_per_s: f64,
    fraction_of_target: f64,
}

/// The sensor sits 1.8 m above the ground at (sx, sy): points in its frame (no
/// rotation), labels as the wire codes them.
fn in_sensor_frame(points: &[Point], origin: (f64, f64, f64)) -> Vec<ipc_types::Point> {
    points
        .iter()
        .map(|p| ipc_types::Point {
            x_m: (p.x_m - origin.0) as f32,
            y_m: (p.y_m - origin.1) as f32,
            z_m: (p.z_m - origin.2) as f32,
            label: match p.label {
                PointLabel::Unlabelled => 0,
                PointLabel::Surface(s) => u16::from(s),
                PointLabel::Obstruction => point_labels::OBSTRUCTION,
            },
            reserved: 0,
        })
        .collect()
}

/// Runs the live variant with `scans` scans; `json`: print only the JSON line.
pub(crate) fn run(scans: usize, json: bool) -> Result<()> {
    let prefix = run_prefix();
    let result = measure(&prefix, scans, json);
    launcher::cleanup::remove_prefix_files(&prefix);
    result
}

fn measure(prefix: &str, n_scans: usize, json: bool) -> Result<()> {
    let live = LiveInput {
        grid: [0.0, 0.0, 100.0, 100.0],
        resolution_m: 0.2,
    };
    let mut sup = Supervisor::new(0);
    let stages = Stages::new(prefix)?;
    let node = create_node("vctp-bench-fusion", Some(prefix))?;
    let mut publisher = PointsPublisher::create(&node, &SENSOR_POINTS)?;
    let increments = IncrementSubscriber::create(&node, &MAP_INCREMENTS)?;
    sup.start(stages.live_mapper(&live))?;
    let outcome = (|| -> Result<Report> {
        let end = Instant::now() + Duration::from_secs(30);
        while publisher.subscriber_count() < 1 || increments.publisher_count() < 1 {
            if Instant::now() > end {
                bail!("the live mapper did not connect within 30 s");
            }
            if let Some(e) = sup.poll().into_iter().next() {
                bail!("the live mapper stopped: {e}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let mut rng = SplitMix64::new(42);
        let mut times = Vec::with_capacity(n_scans);
        let mut per_scan = 0;
        let mut busy_s = 0.0;
        for k in 0..n_scans {
            let (sx, sy) = (30.0 + (k % 40) as f64, 50.0);
            let world = scan(sx, sy, &mut rng);
            let origin = (sx, sy, 0.02 * sx + 0.01 * sy + 1.8);
            let pts = in_sensor_frame(&world, origin);
            per_scan = pts.len();
            let header = PointsHeader {
                schema_version: PROTOCOL_VERSION,
                stamp_ns: (k as u64 + 1) * 100_000_000,
                point_count: pts.len() as u32,
                pose_x_m: origin.0,
                pose_y_m: origin.1,
                pose_z_m: origin.2,
                qw: 1.0,
                ..PointsHeader::default()
            };
            let t = Instant::now();
            publisher.publish_slice(header, &pts)?;
            wait_increment(&increments, &mut sup, Duration::from_secs(10))
                .with_context(|| format!("scan {k}"))?;
            let dt = t.elapsed().as_secs_f64();
            busy_s += dt;
            times.push(dt * 1e3);
        }
        let points_per_s = (per_scan * n_scans) as f64 / busy_s.max(1e-9);
        Ok(Report {
            bench: "fusion-live",
            machine: Machine::detect(),
            grid: "500×500 cells @ 0.2 m".into(),
            scans: n_scans,
            points_per_scan: per_scan,
            scan_to_increment_ms_max: times.iter().copied().fold(0.0, f64::max),
            scan_to_increment_ms_median: median_ms(times),
            points_per_s,
            target_points_per_s: OS1_128_POINTS_PER_S,
            fraction_of_target: points_per_s / OS1_128_POINTS_PER_S,
        })
    })();
    sup.shutdown(Duration::from_secs(3));
    let report = outcome?;
    if !json {
        println!(
            "live fusion benchmark: {} scans × {} returns through `vctp mapper --points` ({})",
            report.scans, report.points_per_scan, report.machine.cpu
        );
        println!(
            "  scan published → increment received: median {:.2} ms, max {:.2} ms",
            report.scan_to_increment_ms_median, report.scan_to_increment_ms_max
        );
        println!(
            "  throughput (lock-step) {:.2} M points/s = {:.2} × an OS1-128 at 10 Hz",
            report.points_per_s / 1e6,
            report.fraction_of_target
        );
    }
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

/// Waits for the next map increment (the answer to the scan just published).
fn wait_increment(
    increments: &IncrementSubscriber,
    sup: &mut Supervisor,
    timeout: Duration,
) -> Result<()> {
    let end = Instant::now() + timeout;
    loop {
        if increments.receive()?.is_some() {
            // Drain anything else that arrived with it.
            while increments.receive()?.is_some() {}
            return Ok(());
        }
        if Instant::now() > end {
            bail!("no map increment within {} s", timeout.as_secs_f64());
        }
        if let Some(e) = sup.poll().into_iter().next() {
            bail!("the live mapper stopped: {e}");
        }
        let _ = increments
            .listener()
            .timed_wait(|_| {}, Duration::from_millis(5));
    }
}
