//! `vctp run --vehicle FILE` (issue 21 item 5): the launcher starts costd and
//! plannerd with the vehicle it is given. On a map whose only passage is a 1.6 m
//! corridor between walls, the built-in vehicle (1.4 m wide, 1 m clearance) has no
//! route and the small robot (0.6 m, 0.3 m) reaches the goal — through the real
//! stage processes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;
use terrain::recording::{write_recording, Recording};
use terrain::{GridGeometry, MapParams, ScenarioInfo, TerrainMap};
use vctp_tests::{bin, map_cells, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

/// 30 × 10 m of flat dirt at 0.2 m; walls across it at x 10–20 m except a
/// corridor 1.6 m wide around y = 5 m. Start (2, 5) heading +x, goal (28, 5).
fn write_corridor(path: &Path) {
    let (w, h) = (150u32, 50u32);
    let g = GridGeometry::new(0.0, 0.0, 0.2, w, h).unwrap();
    let map = TerrainMap::new(g, 21, MapParams::default()).unwrap();
    let ground = map_cells::ground(2);
    let wall = map_cells::wall(ground);
    let cells: Vec<_> = (0..g.len())
        .map(|k| {
            let (i, j) = g.cell_of(k);
            let (x, y) = g.cell_center(i, j);
            let in_walls = (10.0..20.0).contains(&x);
            if in_walls && !(4.2..5.8).contains(&y) {
                wall
            } else {
                ground
            }
        })
        .collect();
    let info = ScenarioInfo {
        family: "corridor".into(),
        variant: 0,
        start_x_m: 2.0,
        start_y_m: 5.0,
        start_psi_deg: 0.0,
        goal_x_m: 28.0,
        goal_y_m: 5.0,
    };
    write_recording(
        path,
        &Recording {
            increments: vec![map_cells::whole_map(&map, cells, 1_000_000)],
            scenario: Some(info),
        },
    )
    .unwrap();
}

/// The outcomes of the route events `vctp run --map MAP EXTRA…` printed, each with
/// its `why`.
fn run(map: &Path, extra: &[&std::ffi::OsStr]) -> Vec<(String, String)> {
    let mut p = ProcBuilder::new("vctp run", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--rate", "0", "--json", "--timeout-s", "60"])
        .args(extra.iter().copied())
        .spawn();
    let status = p.wait_timeout(Duration::from_secs(120));
    assert!(status.is_some(), "vctp run did not finish");
    p.all_lines(Duration::from_secs(5))
        .iter()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|v| v["type"] == "route")
        .filter_map(|v| {
            let why = v["why"].as_str().unwrap_or_default().to_string();
            v["outcome"].as_str().map(|o| (o.to_string(), why))
        })
        .collect()
}

/// A watchdog, a scratch folder with the corridor map, and the small robot's file.
fn corridor(name: &str) -> (Watchdog, ScratchDir, PathBuf, PathBuf) {
    let wd = Watchdog::new(name, Duration::from_secs(300));
    let dir = ScratchDir::new(&unique_prefix(name));
    let map = dir.join("corridor.mcap");
    write_corridor(&map);
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/small_robot.toml");
    (wd, dir, map, robot)
}

#[test]
fn vctp_run_plans_for_the_vehicle_it_is_given() {
    let (_wd, _dir, map, robot) = corridor("run-vehicle");
    let default = run(&map, &[]);
    let small = run(&map, &["--vehicle".as_ref(), robot.as_os_str()]);
    println!("built-in vehicle: {default:?}; small robot: {small:?}");
    assert!(
        !default.is_empty() && !default.iter().any(|(o, _)| o == "reached"),
        "{default:?}"
    );
    // The failure is explained as `vctp plan` explains it: one side is walled in,
    // by the corridor's walls (clearance).
    assert!(
        default
            .iter()
            .any(|(_, why)| why.contains("enclosed") && why.contains("clearance")),
        "{default:?}"
    );
    assert!(small.iter().any(|(o, _)| o == "reached"), "{small:?}");
}

#[test]
fn vctp_run_passes_the_policy_file_and_budgets_to_the_stages() {
    let (_wd, dir, map, robot) = corridor("run-limits");
    // A single-policy file (policy A's values under another name).
    let policy = dir.join("mine.toml");
    std::fs::write(
        &policy,
        "description = \"A, from a file\"\npitch_max_deg = 20.0\nroll_max_deg = 15.0\n\
         w_a = 4.0\nw_s = 4.0\nw_u = 0.5\nw_t = 1.0\n",
    )
    .unwrap();
    let outcomes = |extra: &[&str]| {
        let mut args = vec![
            "--vehicle".as_ref(),
            robot.as_os_str(),
            "--policy".as_ref(),
            policy.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        run(&map, &args)
            .into_iter()
            .map(|(o, _)| o)
            .collect::<Vec<_>>()
    };
    let reached = outcomes(&[]);
    assert!(reached.iter().any(|o| o == "reached"), "{reached:?}");
    // A lattice budget of 3 states reaches plannerd: the search ends on it.
    let starved = outcomes(&["--max-expansions", "3"]);
    assert!(
        !starved.is_empty() && starved.iter().all(|o| o == "budget_exhausted"),
        "{starved:?}"
    );
}
