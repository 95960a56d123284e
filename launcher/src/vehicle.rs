//! The simulated vehicle in a launcher run (`vctp demo`, `vctp run --vehicle-sim`):
//! options, watching its poses on `vctp/vehicle/pose` for the timeline, and the
//! figures of the summary (distance driven, time to goal, repairs, whether each
//! repair began at the vehicle's own pose).

use super::timeline::Timeline;
use iceoryx2::prelude::*;
use ipc_types::transport::{PoseSubscriber, RouteSeen, TransportError};
use ipc_types::{RouteEvent, VehiclePose};
use serde_json::{json, Value};

/// Sensor range of the demo's reveal, m: the hidden object appears once the
/// vehicle is this close to it (docs/design.md "Vehicle progress").
pub const DEMO_SENSOR_RANGE_M: f64 = 8.0;

/// A repair counts as "from the vehicle's pose" when its route begins within this
/// distance of the newest pose sent before the withdrawal, m.
pub const REPAIR_FROM_POSE_TOLERANCE_M: f64 = 0.5;

/// … and at least this far from the goal's start pose, m (so it is not the old
/// behaviour of repairing from the start).
pub const REPAIR_AWAY_FROM_START_M: f64 = 1.0;

/// The timeline notes the vehicle's position every this many metres driven.
const NOTE_EVERY_M: f64 = 5.0;

/// How the simulated vehicle runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleOptions {
    /// Simulated seconds per wall second (`vctp sim-vehicle --time-scale`).
    pub time_scale: f64,
    /// Sensor range of the replay, m (`vctp replayer --sensor-range-m`); `None`:
    /// the increments play at their recorded times.
    pub sensor_range_m: Option<f64>,
}

/// The `--vehicle-sim` flags of `vctp run` and `vctp stress`.
#[derive(clap::Args, Debug, Clone, Copy, PartialEq)]
pub struct VehicleArgs {
    /// Run a simulated vehicle (`vctp sim-vehicle`) from the start pose that
    /// drives the route; plannerd repairs from its pose, and the run ends when it
    /// has arrived.
    #[arg(long)]
    pub vehicle_sim: bool,
    /// Simulated seconds per wall second of the vehicle (with `--vehicle-sim`).
    #[arg(long, default_value_t = 1.0,
          value_parser = ipc_types::bounds::bounded_f64(0.01, plannerd::sim::MAX_TIME_SCALE, ""))]
    pub time_scale: f64,
    /// Publish each increment only when the vehicle is within this distance of
    /// its patch, m (with `--vehicle-sim`; default: recorded times).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.0, 10_000.0, "m"))]
    pub sensor_range_m: Option<f64>,
}

impl VehicleArgs {
    /// The vehicle options, when `--vehicle-sim` is given.
    pub fn options(&self) -> Option<VehicleOptions> {
        self.vehicle_sim.then_some(VehicleOptions {
            time_scale: self.time_scale,
            sensor_range_m: self.sensor_range_m,
        })
    }
}

/// One pose as the launcher saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSeen {
    /// The pose.
    pub pose: VehiclePose,
    /// CLOCK_MONOTONIC when received, ns.
    pub recv_ns: u64,
}

/// Subscribes to the vehicle's poses and notes its progress on the timeline.
#[derive(Debug)]
pub struct VehicleWatch {
    sub: PoseSubscriber,
    poses: Vec<PoseSeen>,
    noted_at_m: f64,
    driven_m: f64,
    moving: bool,
}

/// Most poses kept (at 50 Hz: over an hour).
const MAX_POSES: usize = 200_000;

impl VehicleWatch {
    /// Subscribes on `node`.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        Ok(Self {
            sub: PoseSubscriber::create(node)?,
            poses: Vec::new(),
            noted_at_m: 0.0,
            driven_m: 0.0,
            moving: false,
        })
    }

    /// Takes the poses received since the last call; notes on `timeline` when
    /// the vehicle starts and stops and every few metres.
    pub fn poll(&mut self, timeline: &Timeline) -> Result<(), TransportError> {
        let now = ipc_types::monotonic_ns();
        for p in self.sub.take_all()? {
            if p.check().is_err() {
                continue;
            }
            if let Some(last) = self.poses.last() {
                self.driven_m += (p.x_m - last.pose.x_m).hypot(p.y_m - last.pose.y_m);
            }
            let moving = p.speed_mps > 0.05;
            let at = format!(
                "({:.2}, {:.2}) ψ {:.0}°  {:.2} m/s  driven {:.1} m",
                p.x_m,
                p.y_m,
                p.psi_rad.to_degrees(),
                p.speed_mps,
                self.driven_m
            );
            if moving != self.moving {
                let what = if moving { "drives" } else { "stands" };
                timeline.note(p.sent_ns, "vehicle", &format!("{what} at {at}"));
                self.moving = moving;
                self.noted_at_m = self.driven_m;
            } else if self.driven_m - self.noted_at_m >= NOTE_EVERY_M {
                timeline.note(p.sent_ns, "vehicle", &format!("at {at}"));
                self.noted_at_m = self.driven_m;
            }
            if self.poses.len() < MAX_POSES {
                self.poses.push(PoseSeen {
                    pose: p,
                    recv_ns: now,
                });
            }
        }
        Ok(())
    }

    /// Notes where a repaired route begins relative to the vehicle.
    pub fn note_route(&self, r: &RouteSeen, timeline: &Timeline) {
        if r.header.event != RouteEvent::Repaired.code() {
            return;
        }
        let (Some(first), Some(last)) = (r.samples.first(), self.poses.last()) else {
            return;
        };
        timeline.note(
            r.header.sent_ns,
            "vehicle",
            &format!(
                "repair begins at ({:.2}, {:.2}), {:.2} m from the vehicle's newest pose",
                first.x_m,
                first.y_m,
                (first.x_m - last.pose.x_m).hypot(first.y_m - last.pose.y_m)
            ),
        );
    }

    /// The poses seen, in order.
    pub fn into_poses(self) -> Vec<PoseSeen> {
        self.poses
    }
}

/// Where one repair began, relative to the vehicle when its route was withdrawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepairStart {
    /// The vehicle's newest pose sent before the `Withdrawn`, (x, y) m.
    pub pose_xy_m: (f64, f64),
    /// The repaired route's first sample, (x, y) m.
    pub route_xy_m: (f64, f64),
    /// Their distance, m.
    pub gap_m: f64,
    /// The repaired route's first sample's distance from the goal's start, m.
    pub from_start_m: f64,
}

impl RepairStart {
    /// Whether the repair began at the vehicle's pose (and not at the start).
    pub fn began_at_vehicle(&self) -> bool {
        self.gap_m <= REPAIR_FROM_POSE_TOLERANCE_M && self.from_start_m >= REPAIR_AWAY_FROM_START_M
    }
}

/// The vehicle's figures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSummary {
    /// Distance driven (sum of the steps between received poses), m.
    pub distance_m: f64,
    /// Simulated time from the first moving pose to the last pose received
    /// before `Arrived`, s (`stamp_ns`); `None` without an arrival.
    pub time_to_goal_s: Option<f64>,
    /// `Arrived` messages.
    pub arrived: usize,
    /// The vehicle's last pose's distance from the goal, m.
    pub final_goal_distance_m: Option<f64>,
    /// Every withdrawal followed by a repair.
    pub repairs: Vec<RepairStart>,
}

/// The vehicle's figures of `report`, printed (text lines, or one JSON object
/// `{"type": "vehicle", …}`).
pub fn report_vehicle(report: &super::pipeline::RunReport, json_out: bool) -> VehicleSummary {
    let (start, goal) = report.endpoints;
    let v = summarize_vehicle(&report.poses, &report.routes, (start.0, start.1), goal);
    if json_out {
        let mut obj = v.to_json();
        obj["type"] = json!("vehicle");
        println!("{obj}");
    } else {
        v.print_text();
    }
    v
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// Computes the vehicle's figures from the poses and route messages of a run
/// whose goal went from `start_xy_m` to `goal_xy_m`.
pub fn summarize_vehicle(
    poses: &[PoseSeen],
    routes: &[RouteSeen],
    start_xy_m: (f64, f64),
    goal_xy_m: (f64, f64),
) -> VehicleSummary {
    let distance_m = poses
        .windows(2)
        .map(|w| {
            dist(
                (w[0].pose.x_m, w[0].pose.y_m),
                (w[1].pose.x_m, w[1].pose.y_m),
            )
        })
        .sum();
    let is = |r: &RouteSeen, e: RouteEvent| r.header.event == e.code();
    let arrivals: Vec<&RouteSeen> = routes
        .iter()
        .filter(|r| is(r, RouteEvent::Arrived))
        .collect();
    let first_moving = poses.iter().find(|p| p.pose.speed_mps > 0.05);
    let time_to_goal_s = arrivals.first().and_then(|a| {
        let at = poses
            .iter()
            .rev()
            .find(|p| p.pose.sent_ns <= a.header.sent_ns)?;
        let from = first_moving?;
        Some(at.pose.stamp_ns.saturating_sub(from.pose.stamp_ns) as f64 / 1e9)
    });
    let mut repairs = Vec::new();
    let mut withdrawn_ns: Option<u64> = None;
    for r in routes {
        if is(r, RouteEvent::Withdrawn) {
            withdrawn_ns = Some(r.header.sent_ns);
        } else if is(r, RouteEvent::Repaired) {
            let (Some(w), Some(first)) = (withdrawn_ns.take(), r.samples.first()) else {
                continue;
            };
            let Some(p) = poses.iter().rev().find(|p| p.pose.sent_ns <= w) else {
                continue;
            };
            let pose_xy_m = (p.pose.x_m, p.pose.y_m);
            let route_xy_m = (first.x_m, first.y_m);
            repairs.push(RepairStart {
                pose_xy_m,
                route_xy_m,
                gap_m: dist(pose_xy_m, route_xy_m),
                from_start_m: dist(route_xy_m, start_xy_m),
            });
        }
    }
    VehicleSummary {
        distance_m,
        time_to_goal_s,
        arrived: arrivals.len(),
        final_goal_distance_m: poses
            .last()
            .map(|p| dist((p.pose.x_m, p.pose.y_m), goal_xy_m)),
        repairs,
    }
}

impl VehicleSummary {
    /// Whether the vehicle arrived (once) having repaired from its own pose.
    pub fn arrived_after_repair_from_pose(&self, goal_tolerance_m: f64) -> bool {
        self.arrived == 1
            && self
                .final_goal_distance_m
                .is_some_and(|d| d <= goal_tolerance_m)
            && !self.repairs.is_empty()
            && self.repairs.iter().all(RepairStart::began_at_vehicle)
    }

    /// As JSON.
    pub fn to_json(&self) -> Value {
        let repairs: Vec<Value> = self
            .repairs
            .iter()
            .map(|r| {
                json!({
                    "pose_xy_m": [r.pose_xy_m.0, r.pose_xy_m.1],
                    "route_start_xy_m": [r.route_xy_m.0, r.route_xy_m.1],
                    "gap_m": r.gap_m, "from_start_m": r.from_start_m,
                    "from_vehicle": r.began_at_vehicle(),
                })
            })
            .collect();
        json!({
            "distance_m": self.distance_m, "time_to_goal_s": self.time_to_goal_s,
            "arrived": self.arrived, "final_goal_distance_m": self.final_goal_distance_m,
            "repairs": repairs,
        })
    }

    /// Prints the vehicle lines of the text summary.
    pub fn print_text(&self) {
        println!("  vehicle: distance driven  {:.1} m", self.distance_m);
        match self.time_to_goal_s {
            Some(t) => println!("  vehicle: time to goal     {t:.1} s (simulated)"),
            None => println!("  vehicle: time to goal     — (not arrived)"),
        }
        if let Some(d) = self.final_goal_distance_m {
            println!("  vehicle: final distance   {d:.2} m from the goal");
        }
        for (k, r) in self.repairs.iter().enumerate() {
            println!(
                "  vehicle: repair {}         began at ({:.2}, {:.2}), {:.2} m from the vehicle at the withdrawal ({:.2}, {:.2}), {:.1} m from the start{}",
                k + 1,
                r.route_xy_m.0,
                r.route_xy_m.1,
                r.gap_m,
                r.pose_xy_m.0,
                r.pose_xy_m.1,
                r.from_start_m,
                if r.began_at_vehicle() { "" } else { "  (NOT from the vehicle's pose)" }
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::{Direction, RouteHeader, RouteSample};

    fn pose(x: f64, sent_ns: u64, speed: f32) -> PoseSeen {
        PoseSeen {
            pose: VehiclePose {
                sent_ns,
                stamp_ns: sent_ns * 2,
                ..VehiclePose::new(x, 0.0, 0.0, speed, Direction::Forward)
            },
            recv_ns: sent_ns,
        }
    }

    fn route(event: RouteEvent, sent_ns: u64, first_x: Option<f64>) -> RouteSeen {
        RouteSeen {
            header: RouteHeader {
                event: event.code(),
                sent_ns,
                ..RouteHeader::default()
            },
            samples: first_x
                .map(|x| RouteSample {
                    x_m: x,
                    ..RouteSample::default()
                })
                .into_iter()
                .collect(),
            recv_ns: sent_ns,
        }
    }

    #[test]
    fn a_repair_from_the_vehicle_and_an_arrival() {
        let poses = [
            pose(0.0, 10, 0.0),
            pose(1.0, 20, 1.0),
            pose(5.0, 30, 1.0),
            pose(6.0, 40, 0.5),
            pose(10.0, 50, 0.0),
        ];
        let routes = [
            route(RouteEvent::Planned, 5, Some(0.0)),
            route(RouteEvent::Withdrawn, 35, None),
            route(RouteEvent::Repaired, 36, Some(5.1)),
            route(RouteEvent::Arrived, 55, None),
        ];
        let s = summarize_vehicle(&poses, &routes, (0.0, 0.0), (10.5, 0.0));
        assert!((s.distance_m - 10.0).abs() < 1e-9);
        assert_eq!(s.repairs.len(), 1);
        assert!((s.repairs[0].gap_m - 0.1).abs() < 1e-9);
        assert!(s.repairs[0].began_at_vehicle());
        // From the first moving pose (stamp 40) to the last before Arrived (100).
        assert_eq!(s.time_to_goal_s, Some(60.0 / 1e9));
        assert!(s.arrived_after_repair_from_pose(1.0));
        assert!(!s.arrived_after_repair_from_pose(0.1));
    }

    #[test]
    fn a_repair_from_the_start_is_not_from_the_vehicle() {
        let poses = [pose(0.0, 10, 0.0), pose(5.0, 30, 1.0)];
        let routes = [
            route(RouteEvent::Withdrawn, 35, None),
            route(RouteEvent::Repaired, 36, Some(0.0)),
            route(RouteEvent::Arrived, 55, None),
        ];
        let s = summarize_vehicle(&poses, &routes, (0.0, 0.0), (5.0, 0.0));
        assert!(!s.repairs[0].began_at_vehicle());
        assert!(!s.arrived_after_repair_from_pose(1.0));
        // No repair at all does not count either.
        let s = summarize_vehicle(&poses, &routes[2..], (0.0, 0.0), (5.0, 0.0));
        assert!(!s.arrived_after_repair_from_pose(1.0));
    }
}
