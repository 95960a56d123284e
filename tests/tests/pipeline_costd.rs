//! Cross-process smoke tests of replayer → costd over iceoryx2 (unique prefix per
//! test, watchdog, every child killed and reaped by `Proc`'s Drop guard).
//!
//! The binaries are the real `replayer` and `costd` from `target/<profile>/`,
//! located by `vctp_tests::bin` (next to this test executable's `deps/` folder or
//! `$VCTP_BIN_DIR`). `env!("CARGO_BIN_EXE_..")` only works inside the package that
//! defines the binary, so they must be built first: the test command is
//! `cargo build --workspace --bins && cargo test --workspace`.
//!
//! The test process subscribes to `vctp/cost/updates` like plannerd would: it applies
//! each update's rectangle to its own field (full updates replace it; a gap is
//! repaired from `vctp/cost/snapshot`) and finally compares that field, bit for bit,
//! with `costd::Compiler::full` on the recording's final map.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::time::{Duration, Instant};

use costd::{Compiler, Method, QueryField};
use ipc_types::transport::{create_node, settings, CostSnapshotClient, CostSubscriber};
use ipc_types::{
    cell_flags, check, cost_flags, CellCost, CostUpdateHeader, MapCell, SeqEvent, SeqTracker,
};
use terrain::recording::{validate, write_recording, Recording};
use terrain::scenario::{generate, Family};
use terrain::{GridGeometry, Increment, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
use vctp_tests::{bin, unique_prefix, IpcCleanup, Proc, ProcBuilder, ScratchDir, Watchdog};

/// The hidden-object scene plus `extra` small deterministic bumps (6 × 6 cells).
fn recording(extra: usize) -> Recording {
    let s = generate(Family::HiddenObject, 0).unwrap();
    let mut increments = s.increments;
    let template = increments[0].header;
    let mut stamp = increments.last().unwrap().header.stamp_ns;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        state >> 33
    };
    for _ in 0..extra {
        let (w, h) = (6u32, 6u32);
        let i0 = (next() % u64::from(template.width - w)) as u32;
        let j0 = (next() % u64::from(template.height - h)) as u32;
        let bump = (next() % 1000) as f32 * 1e-4;
        let cells = (0..w * h)
            .map(|_| MapCell {
                z_support_m: bump,
                z_upper_m: bump,
                confidence: 0.9,
                surface: 3,
                flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
                reserved: 0,
            })
            .collect();
        stamp += 10_000_000;
        let mut header = template;
        header.flags = 0;
        header.stamp_ns = stamp;
        header.patch_i0 = i0;
        header.patch_j0 = j0;
        header.patch_w = w;
        header.patch_h = h;
        increments.push(Increment { header, cells });
    }
    Recording {
        increments,
        scenario: Some(s.info),
    }
}

fn expected_field(rec: &Recording) -> QueryField {
    let map: TerrainMap = validate(rec).unwrap();
    let compiler = Compiler::new(
        &VehicleParams::default(),
        &Policy::default(),
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        map.geometry().resolution_m,
    )
    .unwrap();
    compiler.full(&map).unwrap()
}

fn replayer(prefix: &str, map: &Path, extra: &[&str]) -> Proc {
    ProcBuilder::new("replayer", bin("replayer"))
        .args(["--prefix", prefix, "--log", "info", "--map"])
        .arg(map)
        .args(extra.iter().copied())
        .spawn()
}

fn costd(prefix: &str, extra: &[&str]) -> Proc {
    ProcBuilder::new("costd", bin("costd"))
        .args(["--prefix", prefix, "--log", "info", "--verify-every", "5"])
        .args(extra.iter().copied())
        .spawn()
}

/// A consumer of cost updates, as plannerd would be.
struct Mirror {
    sub: CostSubscriber,
    client: CostSnapshotClient,
    tracker: SeqTracker,
    field: Option<QueryField>,
    map_seq: u64,
    updates: u64,
    full_updates: u64,
    snapshots: u64,
    /// IPC + costd latency samples: receive time − `sent_ns`, ns.
    ipc_ns: Vec<u64>,
}

impl Mirror {
    fn new(node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>) -> Self {
        Self {
            sub: CostSubscriber::create(node, &settings::COST_UPDATES).unwrap(),
            client: CostSnapshotClient::create(node, &settings::COST_SNAPSHOT).unwrap(),
            tracker: SeqTracker::new(),
            field: None,
            map_seq: 0,
            updates: 0,
            full_updates: 0,
            snapshots: 0,
            ipc_ns: Vec::new(),
        }
    }

    fn replace(&mut self, h: &CostUpdateHeader, cells: &[CellCost]) {
        let g = GridGeometry::new(
            h.origin_x_m,
            h.origin_y_m,
            h.resolution_m,
            h.width,
            h.height,
        )
        .unwrap();
        self.field = Some(QueryField::from_cells(g, cells.to_vec()).unwrap());
        self.map_seq = h.map_seq;
    }

    fn resync(&mut self) {
        let (h, cells) = self.client.request(Duration::from_secs(10)).unwrap();
        check::check_cost_update(&h, cells.len()).unwrap();
        assert!(h.flags & cost_flags::SNAPSHOT != 0);
        self.replace(&h, &cells);
        self.tracker.resync_to(h.seq);
        self.snapshots += 1;
    }

    /// Drains pending updates; returns after at most `wait`.
    fn pump(&mut self, wait: Duration) {
        let _ = self.sub.listener().timed_wait(|_| {}, wait);
        while let Some(sample) = self.sub.receive().unwrap() {
            let now = ipc_types::monotonic_ns();
            let h = *sample.user_header();
            let cells = sample.payload();
            check::check_cost_update(&h, cells.len()).unwrap();
            self.ipc_ns.push(now.saturating_sub(h.sent_ns));
            self.updates += 1;
            let event = self.tracker.observe(sample.origin().value(), h.seq);
            if matches!(event, SeqEvent::Stale { .. }) {
                continue;
            }
            if h.flags & cost_flags::SNAPSHOT_DUE != 0 {
                drop(sample);
                self.resync();
                continue;
            }
            if h.flags & cost_flags::FULL != 0 {
                self.full_updates += 1;
                self.replace(&h, cells);
                continue;
            }
            if !event.is_in_order() || self.field.is_none() {
                drop(sample);
                self.resync();
                continue;
            }
            let field = self.field.as_mut().unwrap();
            let width = field.geometry().width as usize;
            let w = h.rect_w as usize;
            for (k, c) in cells.iter().enumerate() {
                let i = h.rect_i0 as usize + k % w;
                let j = h.rect_j0 as usize + k / w;
                field.cells_mut()[j * width + i] = *c;
            }
            self.map_seq = h.map_seq;
        }
    }

    fn wait_for_map_seq(&mut self, seq: u64, timeout: Duration) {
        let end = Instant::now() + timeout;
        while self.map_seq < seq && Instant::now() < end {
            self.pump(Duration::from_millis(50));
        }
        assert_eq!(
            self.map_seq, seq,
            "cost updates never reflected map_seq {seq}"
        );
    }
}

fn summary_of(p: &mut Proc) -> serde_json::Value {
    p.terminate(Duration::from_secs(10));
    let lines = p.all_lines(Duration::from_secs(2));
    let line = lines
        .iter()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("no summary line from {}: {lines:?}", p.name()));
    serde_json::from_str(line).unwrap()
}

#[test]
fn costd_field_equals_a_full_rebuild_of_the_final_map() {
    let _dog = Watchdog::new(
        "costd_field_equals_a_full_rebuild_of_the_final_map",
        Duration::from_secs(180),
    );
    let prefix = unique_prefix("pcostd");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let rec = recording(40);
    let path = dir.join("scene.mcap");
    write_recording(&path, &rec).unwrap();
    let n = rec.increments.len() as u64;

    let node = create_node("t_pipeline", Some(&prefix)).unwrap();
    let mut mirror = Mirror::new(&node);
    let mut costd = costd(&prefix, &[]);
    let mut replayer = replayer(
        &prefix,
        &path,
        &[
            "--rate",
            "0",
            "--wait-subscribers",
            "1",
            "--start-delay-ms",
            "200",
        ],
    );
    mirror.wait_for_map_seq(n, Duration::from_secs(120));
    let field = mirror.field.as_ref().unwrap();
    assert!(
        field.bit_equal(&expected_field(&rec)),
        "received field differs from Compiler::full"
    );
    assert!(mirror.updates >= 1);

    let s = summary_of(&mut costd);
    assert_eq!(s["verify_mismatches"], 0, "{s}");
    assert_eq!(s["invalid"], 0, "{s}");
    assert!(
        s["increments"].as_u64().unwrap() + s["resyncs"].as_u64().unwrap() >= 1,
        "{s}"
    );
    // SIGTERM: the replayer (idle, serving snapshots) shuts down cleanly.
    let status = replayer.terminate(Duration::from_secs(10)).unwrap();
    assert!(status.success(), "replayer exited with {status} on SIGTERM");
}

#[test]
fn a_slow_costd_loses_increments_resyncs_and_still_matches() {
    let _dog = Watchdog::new(
        "a_slow_costd_loses_increments_resyncs_and_still_matches",
        Duration::from_secs(180),
    );
    let prefix = unique_prefix("pslow");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let rec = recording(150);
    let path = dir.join("scene.mcap");
    write_recording(&path, &rec).unwrap();
    let n = rec.increments.len() as u64;

    let node = create_node("t_slow", Some(&prefix)).unwrap();
    let mut mirror = Mirror::new(&node);
    let mut costd = costd(&prefix, &["--slow-ms", "30"]);
    // Recorded speed: the 150 bumps come at 100 Hz, costd manages ~30 Hz.
    let mut replayer = replayer(
        &prefix,
        &path,
        &[
            "--rate",
            "1",
            "--wait-subscribers",
            "1",
            "--start-delay-ms",
            "300",
        ],
    );
    mirror.wait_for_map_seq(n, Duration::from_secs(150));
    assert!(mirror
        .field
        .as_ref()
        .unwrap()
        .bit_equal(&expected_field(&rec)));

    let s = summary_of(&mut costd);
    // The backlog outgrows costd's 32-sample buffer: the oldest samples are
    // overwritten (safe overflow, the replayer never blocks) and costd must resync.
    assert!(s["gaps"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["resyncs"].as_u64().unwrap() >= 1, "{s}");
    assert_eq!(s["verify_mismatches"], 0, "{s}");
    replayer.terminate(Duration::from_secs(10));
}

#[test]
fn killed_daemons_restart_and_resync() {
    let _dog = Watchdog::new(
        "killed_daemons_restart_and_resync",
        Duration::from_secs(180),
    );
    let prefix = unique_prefix("pkill");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let rec = recording(20);
    let path = dir.join("scene.mcap");
    write_recording(&path, &rec).unwrap();
    let n = rec.increments.len() as u64;
    let expected = expected_field(&rec);

    let node = create_node("t_kill", Some(&prefix)).unwrap();
    let mut mirror = Mirror::new(&node);
    let mut costd1 = costd(&prefix, &[]);
    let mut replayer1 = replayer(&prefix, &path, &["--fast", "--wait-subscribers", "1"]);
    mirror.wait_for_map_seq(n, Duration::from_secs(120));
    assert!(mirror.field.as_ref().unwrap().bit_equal(&expected));

    // SIGKILL costd (reaped by kill9); a new costd late-joins, resyncs from the
    // replayer's snapshot and publishes a full field that the mirror adopts.
    costd1.kill9();
    mirror.map_seq = 0;
    let mut costd2 = costd(&prefix, &[]);
    mirror.wait_for_map_seq(n, Duration::from_secs(60));
    assert!(mirror.field.as_ref().unwrap().bit_equal(&expected));

    // SIGKILL the replayer: costd keeps running; a new replayer starts over with
    // seq 1 (NEW_MAP), which costd applies as a restart.
    replayer1.kill9();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(costd2.is_running(), "costd died with its publisher");
    mirror.map_seq = 0;
    let mut replayer2 = replayer(&prefix, &path, &["--fast", "--wait-subscribers", "1"]);
    mirror.wait_for_map_seq(n, Duration::from_secs(60));
    assert!(mirror.field.as_ref().unwrap().bit_equal(&expected));

    let s = summary_of(&mut costd2);
    assert!(
        s["resyncs"].as_u64().unwrap() + s["restarts"].as_u64().unwrap() >= 1,
        "{s}"
    );
    assert_eq!(s["verify_mismatches"], 0, "{s}");
    replayer2.terminate(Duration::from_secs(10));
}
