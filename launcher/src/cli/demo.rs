//! `vctp demo`: generates the built-in hidden-object scenario (variant 0), runs the
//! whole pipeline on it with a simulated vehicle that drives the route, and shows
//! the vehicle driving, the parked vehicle revealed ahead of it (the replay is
//! gated by the vehicle's sensor range), the withdrawal, the repair from where the
//! vehicle stands, and its arrival, with the latency of each step. Exits 0 only if
//! the vehicle reached the goal having repaired from its own pose.

use crate::summary::{repair_sequence, summarize};
use crate::timeline::span_ms;
use crate::vehicle::{report_vehicle, VehicleOptions, DEMO_SENSOR_RANGE_M};
use crate::RunError;
use crate::{run_pipeline, run_prefix, PipelineOptions, Timeline};
use clap::Args as ClapArgs;
use std::time::Duration;
use terrain::recording::{write_recording, Recording};
use terrain::scenario::{self, Family};

/// Arguments of `vctp demo`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Replay rate (1 = the recording's 10 increments per second).
    #[arg(long, default_value_t = 1.0, value_parser = ipc_types::bounds::replay_rate)]
    pub rate: f64,
    /// Print JSON lines instead of text.
    #[arg(long)]
    pub json: bool,
    /// The Foxglove view (`--foxglove`, `--record`).
    #[command(flatten)]
    pub viewer: super::viewer_args::ViewerArgs,
    /// Simulated seconds per wall second of the vehicle (e.g. 4: it drives four
    /// times as fast).
    #[arg(long, default_value_t = 1.0,
          value_parser = ipc_types::bounds::bounded_f64(0.01, plannerd::sim::MAX_TIME_SCALE, ""))]
    pub time_scale: f64,
    /// Run COMMAND in place of the stage NAME, as `vctp run --stage` (repeatable).
    #[arg(long = "stage", value_name = "NAME=COMMAND", value_parser = crate::swap::parse_stage_override)]
    pub stages: Vec<crate::swap::StageOverride>,
}

/// Removes the demo's temporary recording on drop.
struct TempFile(std::path::PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn ms(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.2} ms"))
}

/// Runs the demo.
pub fn run(args: Args) -> Result<(), RunError> {
    if !(args.rate.is_finite() && args.rate >= 0.0) {
        return Err(RunError::Flag {
            flag: "--rate",
            value: args.rate,
            must: "finite and >= 0",
        });
    }
    let s = scenario::generate(Family::HiddenObject, 0).map_err(RunError::DemoScenario)?;
    let prefix = run_prefix();
    let file = TempFile(std::env::temp_dir().join(format!("{prefix}hidden-object-0.mcap")));
    write_recording(
        &file.0,
        &Recording {
            increments: s.increments,
            scenario: Some(s.info),
        },
    )
    .map_err(|source| RunError::DemoRecording {
        path: file.0.clone(),
        source,
    })?;
    if !args.json {
        println!(
            "vctp demo: hidden-object scenario, variant 0 — a simulated vehicle drives the planned route; a parked vehicle is revealed ahead of it ({DEMO_SENSOR_RANGE_M} m sensor range)\n"
        );
    }
    let opts = PipelineOptions {
        live: None,
        map: file.0.clone(),
        bag: None,
        start: None,
        goal: None,
        rate: args.rate,
        policy: "A".into(),
        stage_config: crate::pipeline::StageConfig::default(),
        method: costd::Method::Vctp,
        prefix,
        timeout: Duration::from_secs(180),
        settle: Duration::from_millis(500),
        json: args.json,
        max_restarts: 3,
        viewer: args.viewer.options(),
        vehicle: Some(VehicleOptions {
            time_scale: args.time_scale,
            sensor_range_m: Some(DEMO_SENSOR_RANGE_M),
        }),
        stage_overrides: args.stages.clone(),
    };
    let timeline = Timeline::new(ipc_types::monotonic_ns(), args.json);
    let report = run_pipeline(&opts, &timeline);
    crate::cleanup::remove_prefix_files(&opts.prefix);
    let report = report?;
    if !args.json {
        println!();
    }
    summarize(&report).print(args.json);
    let vehicle = report_vehicle(&report, args.json);
    if report.interrupted {
        return Err(RunError::Interrupted);
    }
    let Some(seq) = repair_sequence(&report.routes) else {
        return Err(RunError::NoRepair(
            report
                .routes
                .iter()
                .map(|r| crate::timeline::event_name(r.header.event))
                .collect(),
        ));
    };
    if !args.json {
        println!("\ndemo sequence");
        println!(
            "  planned    L {:.1} m, planning {:.2} ms",
            seq.planned.header.length_m,
            seq.planned.header.plan_ns as f64 / 1e6
        );
        println!(
            "  withdrawn  increment {} → withdrawn in {}",
            seq.withdrawn.header.map_seq,
            ms(span_ms(
                seq.withdrawn.header.source_sent_ns,
                seq.withdrawn.header.sent_ns
            ))
        );
        println!(
            "  repaired   L {:.1} m, withdrawn → repaired {} (replanning {:.2} ms)",
            seq.repaired.header.length_m,
            ms(seq.repair_ms()),
            seq.repaired.header.plan_ns as f64 / 1e6
        );
    }
    let tolerance_m = plannerd::PlannerParams::default().goal_tolerance_m;
    if !vehicle.arrived_after_repair_from_pose(tolerance_m) {
        return Err(RunError::NoArrivalAfterRepair {
            arrived: vehicle.arrived,
            goal_distance: vehicle
                .final_goal_distance_m
                .map_or_else(|| "—".to_string(), |d| format!("{d:.2} m")),
            repairs_from_vehicle: vehicle
                .repairs
                .iter()
                .map(|r| r.began_at_vehicle())
                .collect(),
        });
    }
    if !args.json {
        println!(
            "  arrived    after {:.1} m driven in {} (simulated)",
            vehicle.distance_m,
            vehicle
                .time_to_goal_s
                .map_or_else(|| "—".to_string(), |t| format!("{t:.1} s"))
        );
    }
    Ok(())
}
