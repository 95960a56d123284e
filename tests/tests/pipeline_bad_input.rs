//! plannerd never panics on bad input (docs/design.md §11): invalid cost updates, increments
//! and goals are rejected, the daemon keeps running and still plans afterwards.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use costd::{Compiler, Method};
use ipc_types::transport::settings::{COST_UPDATES, MAP_INCREMENTS};
use ipc_types::transport::{create_node, CostPublisher, IncrementPublisher};
use ipc_types::transport::{GoalPublisher, Observer};
use ipc_types::{
    cell_flags, cost_flags, increment_flags, CellCost, CostUpdateHeader, GoalRequest, MapCell,
    MapIncrementHeader, RouteEvent,
};
use std::time::{Duration, Instant};
use terrain::{GridGeometry, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
use vctp_tests::pipeline::plannerd;
use vctp_tests::{unique_prefix, IpcCleanup, Watchdog};

#[test]
fn plannerd_survives_bad_messages_and_still_plans() {
    let _wd = Watchdog::new("bad_input", Duration::from_secs(120));
    let prefix = unique_prefix("bad");
    let _ipc = IpcCleanup::new(&prefix);
    let mut daemon = plannerd(&prefix).spawn();
    let node = create_node("vctp-test-bad", Some(&prefix)).unwrap();
    let mut incs = IncrementPublisher::create(&node, &MAP_INCREMENTS).unwrap();
    let mut costs = CostPublisher::create(&node, &COST_UPDATES).unwrap();
    let mut goals = GoalPublisher::create(&node).unwrap();
    let observer = Observer::create(&node).unwrap();
    let end = Instant::now() + Duration::from_secs(20);
    while goals.subscriber_count() == 0 {
        assert!(Instant::now() < end, "plannerd did not come up");
        std::thread::sleep(Duration::from_millis(10));
    }

    // A flat, paved 24 × 12 m map and its field.
    let g = GridGeometry::new(0.0, 0.0, 0.2, 120, 60).unwrap();
    let mut map = TerrainMap::new(g, 5, MapParams::default()).unwrap();
    let cell = MapCell {
        z_support_m: 0.0,
        z_upper_m: 0.0,
        confidence: 1.0,
        surface: 1,
        flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
        reserved: 0,
    };
    let ih = MapIncrementHeader {
        flags: increment_flags::NEW_MAP,
        patch_w: g.width,
        patch_h: g.height,
        ..map.header_template()
    };
    let cells = vec![cell; g.len()];
    map.apply(&ih, &cells).unwrap();
    let field = Compiler::new(
        &VehicleParams::default(),
        &Policy::default(),
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        0.2,
    )
    .unwrap()
    .full(&map)
    .unwrap();
    let full = CostUpdateHeader {
        schema_version: ipc_types::PROTOCOL_VERSION,
        flags: cost_flags::FULL | cost_flags::RESET,
        map_id: 5,
        resolution_m: 0.2,
        width: g.width,
        height: g.height,
        rect_w: g.width,
        rect_h: g.height,
        // The valid map is the second increment sent (the first one is broken).
        map_seq: 2,
        ..CostUpdateHeader::default()
    };

    // Garbage first: a goal of another schema version, NaN coordinates, a cost
    // update whose rectangle lies outside the grid, one with too few cells, one with
    // unknown flags, and an increment with a wrong payload length.
    goals
        .send(GoalRequest {
            goal_id: 9,
            goal_x_m: f64::NAN,
            ..GoalRequest::default()
        })
        .unwrap();
    let bad_rect = CostUpdateHeader {
        flags: 0,
        rect_i0: g.width - 1,
        rect_w: 4,
        rect_h: 1,
        ..full
    };
    costs
        .publish_slice(bad_rect, &[CellCost::default(); 4])
        .unwrap();
    costs
        .publish_slice(full, &[CellCost::default(); 10])
        .unwrap();
    costs
        .publish_slice(
            CostUpdateHeader {
                flags: 1 << 20,
                ..full
            },
            field.cells(),
        )
        .unwrap();
    incs.publish_slice(ih, &cells[..100]).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        daemon.is_running(),
        "plannerd died on bad input:\n{}",
        daemon.stderr_text()
    );

    // Then valid input: the map, the field and a goal.
    incs.publish_slice(ih, &cells).unwrap();
    costs.publish_slice(full, field.cells()).unwrap();
    goals
        .send(GoalRequest {
            goal_id: 11,
            start_x_m: 4.0,
            start_y_m: 6.0,
            start_psi_rad: 0.0,
            goal_x_m: 20.0,
            goal_y_m: 6.0,
            ..GoalRequest::default()
        })
        .unwrap();
    let end = Instant::now() + Duration::from_secs(60);
    let mut planned = None;
    while planned.is_none() {
        assert!(
            Instant::now() < end,
            "no route after valid input:\n{}",
            daemon.stderr_text()
        );
        let obs = observer.wait(Duration::from_millis(100)).unwrap();
        planned = obs
            .routes
            .into_iter()
            .find(|r| r.header.goal_id == 11 && r.header.event == RouteEvent::Planned.code());
        let _ = incs.update_connections();
        let _ = costs.update_connections();
        let _ = goals.update_connections();
    }
    let r = planned.unwrap();
    assert!(!r.samples.is_empty());
    assert!(daemon.is_running());
    assert!(
        daemon.stderr_text().contains("rejected"),
        "the bad messages were not reported:\n{}",
        daemon.stderr_text()
    );
}
