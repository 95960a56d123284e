//! Running the real stage binaries under one prefix, observing their output
//! streams from the test process, and the offline reference results.

use crate::{bin, Proc, ProcBuilder};
use costd::{Method, QueryField};
use ipc_types::transport::settings::COST_SNAPSHOT;
use ipc_types::transport::{create_node, CostSnapshotClient};
use ipc_types::transport::{CostSeen, GoalPublisher, Observer, RouteSeen};
use ipc_types::{GoalRequest, RouteHeader, RouteSample};
use offline::pipeline::{plan_offline, FieldSetup};
use plannerd::daemon::FieldMirror;
use plannerd::PlannerParams;
use plannerd::{PlanResult, Pose};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use terrain::recording::{read_recording, validate, write_recording, Recording};
use terrain::scenario::{self, Family};
use terrain::{Policy, ScenarioInfo, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Writes `family`/`variant` as an MCAP recording to `path`; returns its scenario.
pub fn write_scenario(family: Family, variant: u32, path: &Path) -> ScenarioInfo {
    let s = scenario::generate(family, variant).expect("scenario");
    let info = s.info.clone();
    write_recording(
        path,
        &Recording {
            increments: s.increments,
            scenario: Some(s.info),
        },
    )
    .expect("write recording");
    info
}

/// `costd --prefix P --policy A --method vctp [extra…]`.
pub fn costd(prefix: &str, extra: &[&str]) -> ProcBuilder {
    ProcBuilder::new("costd", bin("costd"))
        .args(["--prefix", prefix, "--policy", "A", "--method", "vctp"])
        .args(extra.iter().copied())
        .env("VCTP_LOG", "info")
}

/// `plannerd --prefix P --policy A`.
pub fn plannerd(prefix: &str) -> ProcBuilder {
    ProcBuilder::new("plannerd", bin("plannerd"))
        .args(["--prefix", prefix, "--policy", "A"])
        .env("VCTP_LOG", "info")
}

/// `replayer --map F --prefix P --rate R --wait-subscribers 2`.
pub fn replayer(prefix: &str, map: &Path, rate: f64) -> ProcBuilder {
    ProcBuilder::new("replayer", bin("replayer"))
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--prefix", prefix, "--rate", &rate.to_string()])
        .args(["--wait-subscribers", "2"])
        .env("VCTP_LOG", "info")
}

/// A test-side client: observes cost updates and routes, mirrors the field, sends
/// goals, requests cost snapshots.
pub struct Client {
    /// Kept alive for the ports.
    _node: iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
    observer: Observer,
    goals: GoalPublisher,
    snapshots: CostSnapshotClient,
    /// Field mirrored from the observed cost updates (FULL ones reset it).
    pub field: FieldMirror,
    /// Every cost update seen.
    pub costs: Vec<CostSeen>,
    /// Every route message seen.
    pub routes: Vec<RouteSeen>,
}

impl Client {
    /// Creates the client's node and ports under `prefix`.
    pub fn new(prefix: &str) -> Self {
        let node = create_node("vctp-test", Some(prefix)).expect("node");
        Self {
            observer: Observer::create(&node).expect("observer"),
            goals: GoalPublisher::create(&node).expect("goal publisher"),
            snapshots: CostSnapshotClient::create(&node, &COST_SNAPSHOT).expect("snapshot client"),
            _node: node,
            field: FieldMirror::new(),
            costs: Vec::new(),
            routes: Vec::new(),
        }
    }

    /// Waits (event-driven) up to `wait` and records what arrived.
    pub fn pump(&mut self, wait: Duration) {
        let obs = self.observer.wait(wait).expect("observer wait");
        self.costs.extend(obs.costs);
        self.routes.extend(obs.routes);
        self.observer.cleanup_dead();
        let _ = self.goals.update_connections();
    }

    /// Pumps until `done(self)` holds; panics after `timeout`.
    pub fn pump_until(
        &mut self,
        what: &str,
        timeout: Duration,
        mut done: impl FnMut(&Self) -> bool,
    ) {
        let end = Instant::now() + timeout;
        while !done(self) {
            assert!(
                Instant::now() < end,
                "timed out after {timeout:?} waiting for {what}; saw {} cost updates, routes {:?}",
                self.costs.len(),
                self.route_events()
            );
            self.pump(Duration::from_millis(50));
        }
    }

    /// Waits until plannerd has subscribed to goals, then sends the scenario goal.
    pub fn send_goal(&mut self, goal_id: u64, info: &ScenarioInfo) {
        let end = Instant::now() + Duration::from_secs(20);
        while self.goals.subscriber_count() == 0 {
            assert!(Instant::now() < end, "plannerd did not subscribe to goals");
            std::thread::sleep(Duration::from_millis(10));
        }
        self.goals
            .send(GoalRequest {
                goal_id,
                start_x_m: info.start_x_m,
                start_y_m: info.start_y_m,
                start_psi_rad: info.start_psi_deg.to_radians(),
                goal_x_m: info.goal_x_m,
                goal_y_m: info.goal_y_m,
                ..GoalRequest::default()
            })
            .expect("send goal");
    }

    /// The event codes of all routes seen, in order.
    pub fn route_events(&self) -> Vec<u32> {
        self.routes.iter().map(|r| r.header.event).collect()
    }

    /// Whether a cost update reflecting increment `map_seq` was seen.
    pub fn saw_map_seq(&self, map_seq: u64) -> bool {
        self.costs.iter().any(|c| c.header.map_seq >= map_seq)
    }

    /// Whether a route answering a cost update that reflects `map_seq` was seen.
    pub fn route_reflects(&self, map_seq: u64) -> bool {
        self.routes.iter().any(|r| r.header.map_seq >= map_seq)
    }

    /// costd's current field via `vctp/cost/snapshot`.
    pub fn cost_snapshot(&mut self) -> (ipc_types::CostUpdateHeader, QueryField) {
        let (h, cells) = self
            .snapshots
            .request(Duration::from_secs(10))
            .expect("cost snapshot");
        let g = terrain::GridGeometry::of_header(&h);
        let field = QueryField::from_cells(g, cells).expect("snapshot matches its geometry");
        (h, field)
    }

    /// The last route message that carries a route (planned, retained, repaired).
    pub fn final_route(&self) -> Option<&RouteSeen> {
        self.routes.iter().rev().find(|r| !r.samples.is_empty())
    }
}

/// The offline reference for a recording: final map, full field, fresh plan.
pub struct Offline {
    /// Final map.
    pub map: TerrainMap,
    /// `Compiler::full` of the final map (policy A, VCTP).
    pub field: QueryField,
    /// A fresh plan from the scenario start to its goal on the final field.
    pub plan: PlanResult,
    /// The scenario.
    pub info: ScenarioInfo,
    /// Number of increments.
    pub increments: usize,
}

/// Computes the offline reference of the recording at `path`.
pub fn offline(path: &Path) -> Offline {
    let rec = read_recording(path).expect("read recording");
    let map = validate(&rec).expect("valid recording");
    let info = rec.scenario.clone().expect("scenario metadata");
    let vehicle = VehicleParams::default();
    let policy = Policy::builtin("A").expect("policy A");
    let catalogue = SurfaceCatalogue::builtin();
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    };
    let off = plan_offline(
        &map,
        &FieldSetup::new(&vehicle, &policy, &catalogue, Method::Vctp),
        PlannerParams::default(),
        (start, (info.goal_x_m, info.goal_y_m)),
    )
    .expect("offline field and plan");
    Offline {
        map,
        field: off.field,
        plan: off.planned.result,
        info,
        increments: rec.increments.len(),
    }
}

/// Whether wire samples equal the planner's route samples (same f32/f64 values).
pub fn same_route(wire: &[RouteSample], plan: &PlanResult) -> bool {
    let Some(route) = &plan.route else {
        return false;
    };
    wire.len() == route.samples.len()
        && wire.iter().zip(&route.samples).all(|(w, s)| {
            w.x_m.to_bits() == s.x_m.to_bits()
                && w.y_m.to_bits() == s.y_m.to_bits()
                && w.s_m.to_bits() == s.s_m.to_bits()
                && w.psi_rad.to_bits() == (s.psi_rad as f32).to_bits()
                && w.v_mps.to_bits() == (s.v_mps as f32).to_bits()
                && w.dir == s.dir.sign()
        })
}

/// The route stream as bytes with the timing fields (`sent_ns`, `source_sent_ns`,
/// `plan_ns`) zeroed: what must be identical between two runs of one recording.
pub fn route_stream_bytes(routes: &[RouteSeen]) -> Vec<u8> {
    let mut out = Vec::new();
    for r in routes {
        let h = RouteHeader {
            sent_ns: 0,
            source_sent_ns: 0,
            plan_ns: 0,
            ..r.header
        };
        out.extend_from_slice(format!("{h:?}\n").as_bytes());
        for s in &r.samples {
            for v in [s.x_m, s.y_m, s.s_m] {
                out.extend_from_slice(&v.to_le_bytes());
            }
            for v in [s.psi_rad, s.v_mps, s.kappa_1pm] {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.push(s.dir as u8);
        }
    }
    out
}

/// A scratch recording path.
pub fn recording_path(dir: &crate::ScratchDir, name: &str) -> PathBuf {
    dir.join(&format!("{name}.mcap"))
}

/// Spawns a started pipeline's processes in the order costd, plannerd and returns them.
pub fn start_daemons(prefix: &str, costd_extra: &[&str]) -> (Proc, Proc) {
    (costd(prefix, costd_extra).spawn(), plannerd(prefix).spawn())
}
