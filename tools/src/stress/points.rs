//! `vctp stress --points` (issue 25, docs/design.md §10/§13): sensor to route at
//! lidar rate. A synthetic 128 × 1024 scan (every ray hits a gently sloped, labelled
//! ground within ≈ 40–75 m) is published on `vctp/sensor/points` at `--rate` scans/s
//! from a vehicle driving east at 2 m/s (its pose on `vctp/vehicle/pose`) into the
//! real live mapper (a 100 × 100 m grid at 0.2 m, 250k cells) → costd → plannerd.
//! Per scan: published → the first route message reflecting it (route `stamp_ns` ≥
//! the scan's stamp) received, and per stage from the headers' stamps: fusion (scan
//! published → increment sent, the cost update's `source_sent_ns`), field
//! (→ cost update sent) and plan (→ route message sent).

use super::Args;
use anyhow::{bail, Context, Result};
use ipc_types::transport::settings::SENSOR_POINTS;
use ipc_types::transport::{create_node, goal_request, CostSeen, GoalPublisher, Observer};
use ipc_types::transport::{PointsPublisher, PosePublisher, RouteSeen};
use ipc_types::{monotonic_ns, Direction, Point, PointsHeader, VehiclePose, PROTOCOL_VERSION};
use launcher::locate::{start_specs_and_send_goal, Stages};
use launcher::summary::Percentiles;
use launcher::supervisor::Supervisor;
use launcher::{run_prefix, LiveInput};
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use terrain::scenario::surface_ids;

/// The scan-to-route p99 bar at 10 Hz, ms (issue 25).
const P99_BAR_MS: f64 = 100.0;
/// Vehicle speed, m/s, and where it starts and goes (map frame, m).
const SPEED_MPS: f64 = 2.0;
const START: (f64, f64) = (10.0, 50.0);
const GOAL: (f64, f64) = (90.0, 50.0);
/// Sensor height above the ground, m.
const SENSOR_H_M: f64 = 1.8;

fn ground_z(x: f64, y: f64) -> f64 {
    0.01 * x + 0.005 * y
}

/// One scan from a sensor at (sx, sy), in its frame (no rotation): 128 rings from
/// −45° to −2° elevation × 1024 azimuths, every ray on the ground, surface by
/// 10 m band ([`surface_at`]).
fn scan(sx: f64, sy: f64) -> Vec<Point> {
    let sz = ground_z(sx, sy) + SENSOR_H_M;
    let mut out = Vec::with_capacity(128 * 1024);
    for ring in 0..128 {
        let el = (-45.0 + 43.0 * f64::from(ring) / 127.0).to_radians();
        for az in 0..1024 {
            let a = std::f64::consts::TAU * f64::from(az) / 1024.0;
            // Flat-ground range, corrected once for the slope.
            let mut r = SENSOR_H_M / (-el.tan());
            let (x, y) = (sx + r * a.cos(), sy + r * a.sin());
            r *= SENSOR_H_M / (sz - ground_z(x, y)).max(0.1);
            let (x, y) = (sx + r * a.cos(), sy + r * a.sin());
            out.push(Point {
                x_m: (x - sx) as f32,
                y_m: (y - sy) as f32,
                z_m: (ground_z(x, y) - sz) as f32,
                label: surface_at(x),
                reserved: 0,
            });
        }
    }
    out
}

/// The surface label at map x: gravel and dirt in 10 m bands.
fn surface_at(x_m: f64) -> u16 {
    u16::from(if (x_m / 10.0).floor() as i64 % 2 == 0 {
        surface_ids::GRAVEL
    } else {
        surface_ids::DIRT
    })
}

/// `geometry` (a scan from x = 0) seen from map x `sx`: the labels of that place.
fn relabel(geometry: &[Point], sx: f64) -> Vec<Point> {
    geometry
        .iter()
        .map(|p| Point {
            label: surface_at(sx + f64::from(p.x_m)),
            ..*p
        })
        .collect()
}

/// One published scan.
#[derive(Debug, Clone, Copy)]
struct Sent {
    stamp_ns: u64,
    published_ns: u64,
}

/// What the run saw.
#[derive(Default)]
struct Seen {
    costs: Vec<CostSeen>,
    routes: Vec<RouteSeen>,
}

impl Seen {
    fn take(&mut self, observer: &Observer, timeout: Duration) -> Result<()> {
        let obs = observer.wait(timeout)?;
        self.costs.extend(obs.costs);
        self.routes.extend(obs.routes);
        Ok(())
    }
}

/// Runs `vctp stress --points` and prints the report.
pub(super) fn run(args: &Args) -> Result<()> {
    let prefix = args.prefix.clone().unwrap_or_else(run_prefix);
    let result = drive(args, &prefix);
    if args.prefix.is_none() {
        launcher::cleanup::remove_prefix_files(&prefix);
    }
    let report = result?;
    if !args.json {
        for l in text(&report) {
            println!("{l}");
        }
    }
    println!("{report}");
    if report["dropped"].as_u64() != Some(0) {
        bail!("scans were dropped (no route message reflects them)");
    }
    Ok(())
}

fn drive(args: &Args, prefix: &str) -> Result<Value> {
    let node = create_node("vctp-stress-points", Some(prefix))?;
    let mut points = PointsPublisher::create(&node, &SENSOR_POINTS)?;
    let mut poses = PosePublisher::create(&node)?;
    let observer = Observer::create(&node)?;
    let mut goals = GoalPublisher::create(&node)?;
    let stages = Stages::new(prefix)?;
    let mut sup = Supervisor::new(0);
    let live = LiveInput {
        grid: [0.0, 0.0, 100.0, 100.0],
        resolution_m: 0.2,
    };
    sup.start(stages.live_mapper(&live))?;
    let outcome = (|| -> Result<Value> {
        start_specs_and_send_goal(
            &mut sup,
            (
                stages.costd(&args.policy, args.method),
                stages.plannerd(&args.policy),
            ),
            &mut goals,
            goal_request(1, (START.0, START.1, 0.0), GOAL),
            || points.subscriber_count() >= 1,
        )?;
        let period = Duration::from_secs_f64(1.0 / args.rate);
        // On a plane every scan has the same geometry in the sensor frame.
        let geometry = scan(0.0, 0.0);
        let mut seen = Seen::default();
        let mut publish = |k: u64, x: f64| -> Result<Sent> {
            poses.send(VehiclePose::new(
                x,
                START.1,
                0.0,
                SPEED_MPS as f32,
                Direction::Forward,
            ))?;
            let pts = relabel(&geometry, x);
            let stamp_ns = monotonic_ns() + k;
            let header = PointsHeader {
                schema_version: PROTOCOL_VERSION,
                stamp_ns,
                point_count: pts.len() as u32,
                pose_x_m: x,
                pose_y_m: START.1,
                pose_z_m: ground_z(x, START.1) + SENSOR_H_M,
                qw: 1.0,
                ..PointsHeader::default()
            };
            let published_ns = monotonic_ns();
            points.publish_slice(header, &pts)?;
            Ok(Sent {
                stamp_ns,
                published_ns,
            })
        };
        // Warm-up: one scan from the start, until a route reflects it.
        let by = Instant::now() + Duration::from_secs(120);
        let s = publish(0, START.0)?;
        let first = loop {
            seen.take(&observer, Duration::from_millis(50))?;
            if seen.routes.iter().any(|r| r.header.stamp_ns >= s.stamp_ns) {
                break s;
            }
            if Instant::now() > by {
                bail!(
                    "no route reflecting a scan within 120 s: {} cost updates (newest stamp {:?}), \
                     {} route messages (newest stamp {:?}, event {:?}); scan stamp {}",
                    seen.costs.len(),
                    seen.costs.last().map(|c| c.header.stamp_ns),
                    seen.routes.len(),
                    seen.routes.last().map(|r| r.header.stamp_ns),
                    seen.routes.last().map(|r| r.header.event),
                    s.stamp_ns
                );
            }
            if let Some(e) = sup.poll().into_iter().next() {
                bail!("a stage stopped: {e}");
            }
        };
        let warm = (seen.costs.len(), seen.routes.len());
        let n = (args.rate * args.duration).ceil().max(1.0) as u64;
        let mut sent = Vec::with_capacity(n as usize);
        let t0 = Instant::now();
        for k in 0..n {
            let due = t0 + period.mul_f64(k as f64);
            while Instant::now() < due {
                seen.take(&observer, due.saturating_duration_since(Instant::now()))?;
            }
            let x = START.0 + SPEED_MPS * k as f64 / args.rate;
            sent.push(publish(k + 1, x)?);
            if let Some(e) = sup.poll().into_iter().next() {
                bail!("a stage stopped: {e}");
            }
        }
        let last = sent.last().map_or(first.stamp_ns, |s| s.stamp_ns);
        let by = Instant::now() + Duration::from_secs(10);
        while Instant::now() < by && !seen.routes.iter().any(|r| r.header.stamp_ns >= last) {
            seen.take(&observer, Duration::from_millis(50))?;
        }
        seen.costs.drain(..warm.0);
        seen.routes.drain(..warm.1);
        Ok(figures(args, &sent, &seen))
    })();
    sup.shutdown(Duration::from_secs(3));
    outcome.context("stress --points")
}

fn pct(v: &[f64]) -> Value {
    let p = Percentiles::of(v);
    json!({"p50_ms": p.p50, "p99_ms": p.p99, "max_ms": p.max, "n": p.n})
}

/// Per scan, the first route message reflecting it and the stages on the way.
fn figures(args: &Args, sent: &[Sent], seen: &Seen) -> Value {
    let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 / 1e6;
    let (mut total, mut fusion, mut field, mut plan) = (vec![], vec![], vec![], vec![]);
    let mut dropped = 0u64;
    let mut exact = 0u64;
    for s in sent {
        let Some(r) = seen.routes.iter().find(|r| r.header.stamp_ns >= s.stamp_ns) else {
            dropped += 1;
            continue;
        };
        exact += u64::from(r.header.stamp_ns == s.stamp_ns);
        total.push(ms(s.published_ns, r.recv_ns));
        if let Some(c) = seen
            .costs
            .iter()
            .find(|c| c.header.seq == r.header.cost_seq)
        {
            fusion.push(ms(s.published_ns, c.header.source_sent_ns));
            field.push(ms(c.header.source_sent_ns, c.header.sent_ns));
            plan.push(ms(c.header.sent_ns, r.header.sent_ns));
        }
    }
    let p99 = Percentiles::of(&total).p99;
    json!({
        "type": "stress-points",
        "rate_hz": args.rate,
        "duration_s": args.duration,
        "grid": "500×500 cells @ 0.2 m (100 × 100 m)",
        "points_per_scan": 128 * 1024,
        "scans": sent.len(),
        "dropped": dropped,
        "scans_with_their_own_route_message": exact,
        "cost_updates": seen.costs.len(),
        "route_messages": seen.routes.len(),
        "scan_to_route": pct(&total),
        "stages": {"fusion": pct(&fusion), "field": pct(&field), "plan": pct(&plan)},
        "bar_p99_ms": P99_BAR_MS,
        "pass": dropped == 0 && p99 <= P99_BAR_MS,
        "load_1min": std::fs::read_to_string("/proc/loadavg").ok()
            .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse::<f64>().ok())),
    })
}

fn text(v: &Value) -> Vec<String> {
    let row = |name: &str, p: &Value| {
        format!(
            "  {name:<16} p50 {:>7.2} ms  p99 {:>7.2} ms  max {:>7.2} ms  (n {})",
            p["p50_ms"].as_f64().unwrap_or(f64::NAN),
            p["p99_ms"].as_f64().unwrap_or(f64::NAN),
            p["max_ms"].as_f64().unwrap_or(f64::NAN),
            p["n"]
        )
    };
    vec![
        format!(
            "stress --points: {} scans × {} returns at {} Hz into a 250k-cell live map; {} dropped, {} scans with their own route message",
            v["scans"], v["points_per_scan"], v["rate_hz"], v["dropped"], v["scans_with_their_own_route_message"]
        ),
        row("scan → route", &v["scan_to_route"]),
        row("fusion", &v["stages"]["fusion"]),
        row("field", &v["stages"]["field"]),
        row("plan", &v["stages"]["plan"]),
        format!("  bar p99 ≤ {P99_BAR_MS} ms at 10 Hz: {}", if v["pass"] == true { "met" } else { "NOT met" }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_ray_of_a_scan_lands_on_the_ground() {
        let pts = scan(20.0, 50.0);
        assert_eq!(pts.len(), 128 * 1024);
        let sz = ground_z(20.0, 50.0) + SENSOR_H_M;
        for p in pts.iter().step_by(97) {
            let (x, y) = (20.0 + f64::from(p.x_m), 50.0 + f64::from(p.y_m));
            let z = f64::from(p.z_m) + sz;
            assert!((z - ground_z(x, y)).abs() < 1e-3);
            let r = f64::from(p.x_m).hypot(f64::from(p.y_m));
            assert!((1.5..80.0).contains(&r), "range {r}");
            assert_eq!(p.label, surface_at(x));
        }
    }
}
