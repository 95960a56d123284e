//! Cross-process: plannerd with a vehicle pose on `vctp/vehicle/pose` (docs/ipc.md
//! §4.9). The test process publishes the map increments (a flat 50 × 12 m map and
//! obstructions placed where it wants them) and the poses; costd and plannerd are
//! the real processes, and in the second test the pose publisher is a real
//! `vctp sim-vehicle` that is killed with SIGKILL.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::{
    create_node, goal_request, GoalPublisher, MapSnapshotServer, Observer, PosePublisher,
    PoseSubscriber, RouteSeen,
};
use ipc_types::{cell_flags, increment_flags, Direction, MapCell, RouteEvent, VehiclePose};
use replayer::MapSource;
use serde_json::Value;
use std::time::{Duration, Instant};
use terrain::{GridGeometry, MapParams, TerrainMap};
use vctp_tests::pipeline::start_daemons;
use vctp_tests::{bin, unique_prefix, IpcCleanup, Proc, ProcBuilder, Watchdog};

const START: (f64, f64, f64) = (4.0, 6.0, 0.0);
const GOAL: (f64, f64) = (40.0, 6.0);

/// The test's side of the pipeline: map source, goal and pose publishers, observer.
struct Rig {
    _node: iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
    map: TerrainMap,
    source: MapSource,
    server: MapSnapshotServer,
    published: usize,
    goals: GoalPublisher,
    observer: Observer,
    routes: Vec<RouteSeen>,
    costs_seen: u64,
}

impl Rig {
    fn new(prefix: &str) -> Self {
        let node = create_node("vctp-test-vehicle", Some(prefix)).unwrap();
        let (source, server) = MapSource::create(&node).unwrap();
        let g = GridGeometry::new(0.0, 0.0, 0.2, 250, 60).unwrap();
        Self {
            map: TerrainMap::new(g, 7, MapParams::default()).unwrap(),
            source,
            server,
            published: 0,
            goals: GoalPublisher::create(&node).unwrap(),
            observer: Observer::create(&node).unwrap(),
            _node: node,
            routes: Vec::new(),
            costs_seen: 0,
        }
    }

    fn publish(&mut self, i0: u32, j0: u32, w: u32, h: u32, cell: MapCell, new_map: bool) {
        let header = ipc_types::MapIncrementHeader {
            flags: if new_map { increment_flags::NEW_MAP } else { 0 },
            patch_i0: i0,
            patch_j0: j0,
            patch_w: w,
            patch_h: h,
            ..self.map.header_template()
        };
        let cells = vec![cell; (w * h) as usize];
        self.source
            .publish(self.published, &header, &cells)
            .unwrap();
        self.published += 1;
    }

    /// The flat, fully observed map.
    fn flat(&mut self) {
        let ground = MapCell {
            z_support_m: 0.0,
            z_upper_m: 0.0,
            confidence: 1.0,
            surface: 1,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        };
        self.publish(0, 0, 250, 60, ground, true);
    }

    /// A 1 × 1 m obstruction centred on the route's line y = 6 at x = `x_m`.. + 1.
    fn block(&mut self, x_m: f64) {
        let cell = MapCell {
            z_support_m: 0.0,
            z_upper_m: 1.5,
            confidence: 1.0,
            surface: 1,
            flags: cell_flags::GEOMETRY_OBSERVED
                | cell_flags::SURFACE_OBSERVED
                | cell_flags::OBSTRUCTION,
            reserved: 0,
        };
        self.publish((x_m / 0.2).round() as u32, 27, 5, 5, cell, false);
    }

    fn send_goal(&mut self) {
        let end = Instant::now() + Duration::from_secs(20);
        while self.goals.subscriber_count() == 0 || self.source.subscriber_count() < 2 {
            assert!(Instant::now() < end, "costd/plannerd did not subscribe");
            self.pump(Duration::from_millis(20));
        }
        self.goals.send(goal_request(1, START, GOAL)).unwrap();
    }

    fn pump(&mut self, wait: Duration) {
        let obs = self.observer.wait(wait).unwrap();
        self.costs_seen += obs.costs.len() as u64;
        self.routes.extend(obs.routes);
        self.source.serve(&self.server).unwrap();
        self.observer.cleanup_dead();
        let _ = self.goals.update_connections();
    }

    /// Pumps (calling `tick` every round, e.g. to publish a pose) until `done`.
    fn pump_until(
        &mut self,
        what: &str,
        timeout: Duration,
        mut tick: impl FnMut(&mut Self),
        mut done: impl FnMut(&Self) -> bool,
    ) {
        let end = Instant::now() + timeout;
        while !done(self) {
            assert!(
                Instant::now() < end,
                "timed out waiting for {what}; route events {:?}",
                self.events()
            );
            tick(self);
            self.pump(Duration::from_millis(40));
        }
    }

    fn events(&self) -> Vec<&'static str> {
        self.routes
            .iter()
            .map(|r| RouteEvent::from_code(r.header.event).map_or("unknown", RouteEvent::name))
            .collect()
    }

    fn count(&self, e: RouteEvent) -> usize {
        self.routes
            .iter()
            .filter(|r| r.header.event == e.code())
            .count()
    }

    fn last(&self, e: RouteEvent) -> Option<&RouteSeen> {
        self.routes
            .iter()
            .rev()
            .find(|r| r.header.event == e.code())
    }

    /// Publishes increment `f` and waits until plannerd answered its cost update.
    fn increment_answered(
        &mut self,
        what: &str,
        f: impl FnOnce(&mut Self),
        mut tick: impl FnMut(&mut Self),
    ) {
        let before = self.routes.len();
        f(self);
        let want = self.published as u64;
        self.pump_until(what, Duration::from_secs(60), &mut tick, |r| {
            r.routes[before..].iter().any(|x| {
                x.header.map_seq >= want
                    && [
                        RouteEvent::Retained,
                        RouteEvent::Repaired,
                        RouteEvent::NoContinuation,
                    ]
                    .iter()
                    .any(|e| x.header.event == e.code())
            })
        });
    }
}

fn pose(x_m: f64) -> VehiclePose {
    VehiclePose::new(x_m, 6.0, 0.0, 0.0, Direction::Stopped)
}

/// plannerd's exit counters (its last stdout line).
fn counters(plannerd: &mut Proc) -> Value {
    plannerd.terminate(Duration::from_secs(10));
    let lines = plannerd.all_lines(Duration::from_secs(5));
    lines
        .iter()
        .rev()
        .find_map(|l| serde_json::from_str::<Value>(l).ok())
        .unwrap_or_else(|| panic!("no counters; stderr:\n{}", plannerd.stderr_text()))
}

fn first_xy(r: &RouteSeen) -> (f64, f64) {
    let s = r.samples.first().expect("a route");
    (s.x_m, s.y_m)
}

fn near(a: (f64, f64), b: (f64, f64), tol_m: f64) -> bool {
    (a.0 - b.0).hypot(a.1 - b.1) <= tol_m
}

#[test]
fn repairs_start_at_the_vehicle_and_blocks_behind_it_keep_the_route() {
    let _wd = Watchdog::new("vehicle_repair", Duration::from_secs(180));
    let prefix = unique_prefix("vehicle_repair");
    let _ipc = IpcCleanup::new(&prefix);
    let (mut costd, mut plannerd) = start_daemons(&prefix, &[]);
    let mut rig = Rig::new(&prefix);
    rig.send_goal();
    rig.flat();
    rig.pump_until(
        "the plan",
        Duration::from_secs(60),
        |_| {},
        |r| r.count(RouteEvent::Planned) == 1,
    );
    let planned = rig.last(RouteEvent::Planned).unwrap().clone();
    assert!(near(first_xy(&planned), (START.0, START.1), 0.05));
    // The vehicle (a publisher that joins now, after plannerd) stands at x = 14 m.
    let node = create_node("vctp-test-pose", Some(&prefix)).unwrap();
    let mut poses = PosePublisher::create(&node).unwrap();
    let mut tick = move |_: &mut Rig| {
        poses.send(pose(14.0)).unwrap();
    };
    for _ in 0..10 {
        tick(&mut rig);
        rig.pump(Duration::from_millis(40));
    }
    // A block behind it (x = 6–7 m, on the route it has driven): retained.
    rig.increment_answered("the block behind", |r| r.block(6.0), &mut tick);
    assert_eq!(rig.count(RouteEvent::Withdrawn), 0, "{:?}", rig.events());
    assert_eq!(
        rig.routes.last().unwrap().header.event,
        RouteEvent::Retained.code()
    );
    // A block ahead (x = 24–25 m): withdrawn, repaired from the vehicle's pose.
    rig.increment_answered("the block ahead", |r| r.block(24.0), &mut tick);
    let events = rig.events();
    let w = events
        .iter()
        .rposition(|e| *e == "withdrawn")
        .expect("withdrawn");
    assert_eq!(events.get(w + 1), Some(&"repaired"), "{events:?}");
    let repaired = rig.last(RouteEvent::Repaired).unwrap();
    assert!(
        near(first_xy(repaired), (14.0, 6.0), 0.05),
        "the repair begins at {:?}, not at the vehicle (14, 6)",
        first_xy(repaired)
    );
    assert!(!near(first_xy(repaired), (START.0, START.1), 5.0));
    let c = counters(&mut plannerd);
    assert_eq!(c["behind_blocks"], 1, "{c}");
    assert!(c["poses"].as_u64().unwrap() >= 10, "{c}");
    assert_eq!(c["pose_rejected"], 0, "{c}");
    costd.terminate(Duration::from_secs(5));
}

#[test]
fn a_killed_vehicle_falls_back_to_the_start_and_a_late_one_is_used_and_arrives_once() {
    let _wd = Watchdog::new("vehicle_kill", Duration::from_secs(240));
    let prefix = unique_prefix("vehicle_kill");
    let _ipc = IpcCleanup::new(&prefix);
    let (mut costd, mut plannerd) = start_daemons(&prefix, &[]);
    let mut rig = Rig::new(&prefix);
    let watch_node = create_node("vctp-test-watch", Some(&prefix)).unwrap();
    let watch = PoseSubscriber::create(&watch_node).unwrap();
    // The simulated vehicle drives the planned route, four times as fast.
    let mut sim = ProcBuilder::new("sim-vehicle", bin("vctp"))
        .args([
            "sim-vehicle",
            "--prefix",
            &prefix,
            "--start=4,6,0",
            "--time-scale=4",
        ])
        .env("VCTP_LOG", "info")
        .spawn();
    rig.send_goal();
    rig.flat();
    let mut newest_x = 0.0;
    let track = |w: &PoseSubscriber, x: &mut f64| {
        if let Some(p) = w.take_newest().unwrap().newest {
            *x = p.x_m;
        }
    };
    let end = Instant::now() + Duration::from_secs(60);
    while newest_x < 20.0 {
        assert!(
            Instant::now() < end,
            "the vehicle did not reach x = 20 m: {newest_x}"
        );
        rig.pump(Duration::from_millis(40));
        track(&watch, &mut newest_x);
    }
    sim.kill9();
    let dead_at = newest_x;
    // Its last pose ages (500 ms); plannerd falls back to the goal's start.
    rig.pump_until("the pose to age", Duration::from_secs(10), |_| {}, {
        let t = Instant::now();
        move |_| t.elapsed() > Duration::from_millis(1500)
    });
    // A block behind where the vehicle died (x = 14–15 m): without a current pose
    // the whole route is judged, so it is withdrawn and repaired from the start.
    assert!(dead_at > 14.0 + 2.5 + 1.0, "{dead_at}");
    rig.increment_answered(
        "the block behind the dead vehicle",
        |r| r.block(14.0),
        |_| {},
    );
    let repaired = rig.last(RouteEvent::Repaired).expect("repaired").clone();
    assert!(
        near(first_xy(&repaired), (START.0, START.1), 0.05),
        "fallback repair begins at {:?}",
        first_xy(&repaired)
    );
    // A new localiser joins at x = 30 m (the repaired route is back on y = 6 there):
    // a block behind it is retained again.
    let node = create_node("vctp-test-pose", Some(&prefix)).unwrap();
    let mut poses = PosePublisher::create(&node).unwrap();
    let mut x = 30.0;
    for _ in 0..10 {
        poses.send(pose(x)).unwrap();
        rig.pump(Duration::from_millis(40));
    }
    let withdrawn_before = rig.count(RouteEvent::Withdrawn);
    rig.increment_answered(
        "the block behind the new vehicle",
        |r| r.block(24.0),
        |_| {},
    );
    assert_eq!(
        rig.count(RouteEvent::Withdrawn),
        withdrawn_before,
        "{:?}",
        rig.events()
    );
    // It drives to the goal: Arrived, once, however long it keeps reporting.
    rig.pump_until(
        "arrived",
        Duration::from_secs(30),
        |_| {
            x = (x + 0.5).min(39.8);
            poses.send(pose(x)).unwrap();
        },
        |r| r.count(RouteEvent::Arrived) == 1,
    );
    for _ in 0..15 {
        poses.send(pose(39.8)).unwrap();
        rig.pump(Duration::from_millis(40));
    }
    assert_eq!(rig.count(RouteEvent::Arrived), 1, "{:?}", rig.events());
    let arrived = rig.last(RouteEvent::Arrived).unwrap();
    assert_eq!(
        arrived.header.outcome,
        ipc_types::RouteOutcome::Reached.code()
    );
    assert!(arrived.samples.is_empty());
    let c = counters(&mut plannerd);
    assert!(c["pose_stale"].as_u64().unwrap() >= 1, "{c}");
    assert_eq!(c["behind_blocks"], 1, "{c}");
    assert_eq!(c["arrived"], 1, "{c}");
    assert!(
        plannerd.stderr_text().contains("vehicle pose lost"),
        "the loss is logged:\n{}",
        plannerd.stderr_text()
    );
    costd.terminate(Duration::from_secs(5));
}
