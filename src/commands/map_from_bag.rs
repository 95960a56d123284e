//! `vctp map from-bag BAG.mcap --topic /points --out REC.mcap`: a ROS 2 bag's
//! point clouds (transformed into the map frame with its tf) fused into a
//! recording of increments, one per scan (docs/design.md §13), with a progress bar
//! and a summary. The recording plays through the replayer and plans with
//! `vctp plan` like any scenario (give `--start`/`--goal`: a bag has no scenario).

use anyhow::Result;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mapper::daemon::{fuse_bag_file, MapperConfig};
use mapper::sensors::ros2::{BagFuseParams, BagSummary};
use serde_json::json;
use std::path::PathBuf;
use terrain::recording::{write_recording, Recording};

/// Arguments of `vctp map from-bag`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The ROS 2 MCAP bag.
    pub bag: PathBuf,
    /// Topic of its sensor_msgs/msg/PointCloud2 scans.
    #[arg(long, default_value = "/points")]
    pub topic: String,
    /// The output recording.
    #[arg(long)]
    pub out: PathBuf,
    /// The map frame (default: the root of the bag's tf tree).
    #[arg(long)]
    pub frame: Option<String>,
    /// Grid resolution, m.
    #[arg(long, default_value_t = 0.2, value_parser = ipc_types::bounds::bounded_f64(0.01, 10.0, "m"))]
    pub resolution: f64,
    /// Bag config: label field and label → surface table (config/bag.toml
    /// format; default: geometry only).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Surface catalogue the config's surface names refer to (default: built in).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The mapper configuration of these arguments (shared with `vctp run --bag`).
pub fn mapper_config(
    bag: PathBuf,
    topic: String,
    frame: Option<String>,
    resolution: f64,
    config: Option<PathBuf>,
    surfaces: Option<PathBuf>,
) -> MapperConfig {
    MapperConfig {
        bag,
        topic,
        frame,
        bag_config: config,
        surfaces,
        fuse: BagFuseParams {
            resolution_m: resolution as f32,
            ..BagFuseParams::default()
        },
        ..MapperConfig::default()
    }
}

/// Runs `vctp map from-bag`.
pub fn run(args: Args) -> Result<()> {
    let config = mapper_config(
        args.bag.clone(),
        args.topic.clone(),
        args.frame.clone(),
        args.resolution,
        args.config.clone(),
        args.surfaces.clone(),
    );
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("fusing scans [{bar:30}] {pos}/{len} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let fused = fuse_bag_file(&config, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let (increments, summary) = fused?;
    write_recording(
        &args.out,
        &Recording {
            increments,
            scenario: None,
        },
    )?;
    print_summary(&args, &summary);
    Ok(())
}

fn print_summary(args: &Args, s: &BagSummary) {
    if args.json {
        let v = json!({
            "bag": args.bag.display().to_string(),
            "out": args.out.display().to_string(),
            "topic": args.topic,
            "frame": s.frame,
            "scans_read": s.scans_read,
            "scans_dropped": s.scans_dropped,
            "points_read": s.points_read,
            "points_dropped": s.points_dropped,
            "points_non_finite": s.points_non_finite,
            "increments": s.increments,
            "cells_observed": s.cells_observed,
            "cells_obstructed": s.cells_obstructed,
            "elapsed_s": s.elapsed.as_secs_f64(),
            "warnings": s.warnings,
        });
        println!("{v}");
        return;
    }
    // The dropped scans were logged as warnings (tracing) while fusing.
    println!("{} → {}", args.bag.display(), args.out.display());
    println!("  topic {}, map frame {}", args.topic, s.frame);
    println!(
        "  scans read {}, dropped {} (no transform)",
        s.scans_read, s.scans_dropped
    );
    println!(
        "  points read {}, dropped {} ({} non-finite)",
        s.points_read, s.points_dropped, s.points_non_finite
    );
    println!(
        "  increments {}, cells observed {}, obstructed {}",
        s.increments, s.cells_observed, s.cells_obstructed
    );
    println!("  time {:.3} s", s.elapsed.as_secs_f64());
}
