//! Cross-process: plannerd plans off its event loop. A new goal sent while a long
//! plan runs is answered and the old plan cancelled; SIGTERM during a plan ends
//! the daemon promptly. Both are bounded by watchdogs and proven by what plannerd
//! publishes and counts, never by asserted latencies.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use costd::{Compiler, Method};
use ipc_types::{RouteEvent, RouteOutcome};
use plannerd::Obstacles;
use plannerd::{Outcome, PlannerParams};
use plannerd::{Planner, Pose};
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use terrain::{GridGeometry, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
use vctp_tests::pipeline::{costd, plannerd, replayer, Client};
use vctp_tests::slow_plan::{chicane, write_chicane};
use vctp_tests::{unique_prefix, IpcCleanup, Proc, ScratchDir, Watchdog};

/// plannerd flags that make the chicane plan slow: no wall-time limit to speak of
/// and an expansion budget the search does not reach (it explores the start side
/// of the chicane, tens of seconds).
const SLOW: [&str; 4] = [
    "--time-budget-s",
    "3600",
    "--lattice-expansions",
    "1000000000",
];

/// The premise: on the chicane the grid guidance finds a way, the lattice does
/// not within a small budget (with a large one it keeps searching).
#[test]
fn chicane_is_passable_for_the_grid_only() {
    let (inc, info) = chicane();
    let h = inc.header;
    let g = GridGeometry::new(
        h.origin_x_m,
        h.origin_y_m,
        h.resolution_m,
        h.width,
        h.height,
    )
    .unwrap();
    let mut map = TerrainMap::new(g, h.map_id, MapParams::default()).unwrap();
    map.apply(&h, &inc.cells).unwrap();
    let vehicle = VehicleParams::default();
    let policy = Policy::builtin("A").unwrap();
    let catalogue = SurfaceCatalogue::builtin();
    let compiler = Compiler::new(&vehicle, &policy, Method::Vctp, &catalogue, h.resolution_m);
    let field = compiler.unwrap().full(&map).unwrap();
    let params = PlannerParams {
        lattice_expansions: 20_000,
        ..PlannerParams::default()
    };
    let mut planner = Planner::new(vehicle, policy, params, f64::from(h.resolution_m)).unwrap();
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    };
    let goal = (info.goal_x_m, info.goal_y_m);
    let obstacles = Obstacles::from_map(&map);
    let cancel = AtomicBool::new(false);
    let r = planner
        .plan(&field, &obstacles, start, goal, &cancel)
        .unwrap();
    assert_eq!(r.outcome, Outcome::BudgetExhausted);
    assert!(!r.guidance.is_empty(), "the grid guidance found no way");
}

fn start(prefix: &str, dir: &ScratchDir) -> (Proc, Proc, Proc, Client, terrain::ScenarioInfo) {
    let path = dir.join("chicane.mcap");
    let info = write_chicane(&path);
    let costd = costd(prefix, &[]).spawn();
    let plannerd = plannerd(prefix).args(SLOW).spawn();
    let mut client = Client::new(prefix);
    client.send_goal(1, &info);
    let replay = replayer(prefix, &path, 0.0).spawn();
    // plannerd starts the slow plan as soon as it holds the field (and the map).
    client.pump_until("the chicane's field", Duration::from_secs(60), |c| {
        !c.costs.is_empty()
    });
    (costd, plannerd, replay, client, info)
}

/// The counters plannerd printed on exit (one JSON line on stdout).
fn counters(p: &mut Proc) -> serde_json::Value {
    let lines = p.all_lines(Duration::from_secs(5));
    let last = lines
        .last()
        .unwrap_or_else(|| panic!("plannerd printed no counters; stderr:\n{}", p.stderr_text()));
    serde_json::from_str(last).unwrap_or_else(|e| panic!("counters `{last}`: {e}"))
}

#[test]
fn a_new_goal_cancels_the_running_plan() {
    let _wd = Watchdog::new("new_goal_cancels", Duration::from_secs(180));
    let prefix = unique_prefix("cancel-goal");
    let _ipc = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let (mut costd, mut plannerd, mut replay, mut client, info) = start(&prefix, &dir);
    // Give the worker time to get into the lattice search, then a near goal.
    client.pump(Duration::from_secs(3));
    let near = terrain::ScenarioInfo {
        goal_y_m: info.start_y_m + 15.0,
        ..info
    };
    let sent = std::time::Instant::now();
    client.send_goal(2, &near);
    client.pump_until(
        "an answer to goal 2 (the slow plan for goal 1 would take tens of seconds)",
        Duration::from_secs(60),
        |c| c.routes.iter().any(|r| r.header.goal_id == 2),
    );
    eprintln!(
        "goal 2 answered {:?} after it was sent (information)",
        sent.elapsed()
    );
    let of = |id: u64| -> Vec<(u32, u32)> {
        client
            .routes
            .iter()
            .filter(|r| r.header.goal_id == id)
            .map(|r| (r.header.event, r.header.outcome))
            .collect()
    };
    assert_eq!(
        of(1),
        vec![(RouteEvent::Failed.code(), RouteOutcome::Cancelled.code())],
        "goal 1 must end with exactly its cancellation (its plan never finished)"
    );
    assert_eq!(
        of(2),
        vec![(RouteEvent::Planned.code(), RouteOutcome::Reached.code())]
    );
    plannerd
        .terminate(Duration::from_secs(5))
        .filter(|s| s.success())
        .unwrap_or_else(|| panic!("plannerd did not stop cleanly:\n{}", plannerd.stderr_text()));
    let c = counters(&mut plannerd);
    assert_eq!(c["runs_cancelled"], 1, "counters {c}");
    assert_eq!(c["goals"], 2, "counters {c}");
    replay.terminate(Duration::from_secs(5));
    costd.terminate(Duration::from_secs(5));
}

#[test]
fn sigterm_during_a_plan_exits_promptly() {
    let _wd = Watchdog::new("sigterm_during_plan", Duration::from_secs(180));
    let prefix = unique_prefix("cancel-term");
    let _ipc = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let (mut costd, mut plannerd, mut replay, mut client, _) = start(&prefix, &dir);
    client.pump(Duration::from_secs(3));
    assert!(plannerd.is_running(), "{}", plannerd.stderr_text());
    // SIGTERM, then at most 1 s before SIGKILL: a clean exit means it was in time.
    let sent = std::time::Instant::now();
    let status = plannerd.terminate(Duration::from_secs(1));
    eprintln!(
        "plannerd exited {:?} after SIGTERM (information)",
        sent.elapsed()
    );
    assert!(
        status.is_some_and(|s| s.success()),
        "plannerd did not exit on its own within 1 s of SIGTERM during a plan ({status:?}); stderr:\n{}",
        plannerd.stderr_text()
    );
    let c = counters(&mut plannerd);
    assert_eq!(c["runs_cancelled"], 1, "the plan was not in flight: {c}");
    assert_eq!(c["routes_published"], 0, "counters {c}");
    replay.terminate(Duration::from_secs(5));
    costd.terminate(Duration::from_secs(5));
}
