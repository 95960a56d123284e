//! `vctp map from-bag BAG --topic /points --out REC.mcap`: a ROS 2 bag's point
//! clouds (a bag directory with metadata.yaml, or one `.mcap` / `.db3` file),
//! cleaned by the sensor-hygiene flags and transformed into the map frame with its
//! tf, fused into a recording of increments, one per scan (docs/design.md §13),
//! with a progress bar and a summary of what was dropped and why. The recording
//! plays through the replayer and plans with `vctp plan` like any scenario (give
//! `--start`/`--goal`: a bag has no scenario). The bag's scans are streamed and the
//! increments written as they are made, to a temporary file beside `--out`
//! renamed over it at the end (removed on an error): memory does not grow with the
//! bag (docs/reliability.md §5).

use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mapper::cli::{BagReadArgs, SupportArgs};
use mapper::daemon::fuse_bag_file_into;
use mapper::sensors::ros2::{BagFuseError, BagSummary};
use serde_json::json;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use terrain::recording::{RecordingError, RecordingWriter, WriteParams};

/// Arguments of `vctp map from-bag`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The ROS 2 bag: a bag directory (metadata.yaml + .mcap or .db3 files, as
    /// `ros2 bag record` writes it) or one .mcap / .db3 file.
    pub bag: PathBuf,
    /// The output recording.
    #[arg(long)]
    pub out: PathBuf,
    /// `--topic`, `--frame`, `--config`, `--surfaces`, `--resolution` and which
    /// returns are kept, and the start-patch fill.
    #[command(flatten)]
    pub read: BagReadArgs,
    /// The support model (`--support`, `--fill-edge`, `--vehicle`, `--body-band`).
    #[command(flatten)]
    pub support: SupportArgs,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vctp map from-bag`.
pub fn run(args: Args) -> Result<(), crate::CommandError> {
    let mut config = args.read.mapper_config(args.bag.clone());
    config.fuse.fusion.surface = args.support.surface()?;
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("fusing scans [{bar:30}] {pos}/{len} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let partial = partial_path(&args.out);
    let io = |op: &'static str, path: &Path| {
        let path = path.to_path_buf();
        move |cause: std::io::Error| RecordingError::Io { op, cause }.in_file(&path)
    };
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(&partial)
        .map_err(io("create", &partial))?;
    let written = (|| -> Result<BagSummary, crate::CommandError> {
        let out = BufWriter::with_capacity(1 << 20, file);
        let mut writer = RecordingWriter::new(out, None, &WriteParams::default())?;
        let summary = fuse_bag_file_into(
            &config,
            &mut |done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            },
            &mut |inc| writer.add(&inc).map_err(BagFuseError::Write),
        );
        bar.finish_and_clear();
        let summary = summary?;
        let out = writer.finish()?;
        out.into_inner()
            .map_err(|e| io("write", &partial)(e.into_error()))?;
        std::fs::rename(&partial, &args.out).map_err(io("rename to", &args.out))?;
        Ok(summary)
    })();
    let summary = match written {
        Ok(s) => s,
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            return Err(e);
        }
    };
    print_summary(&args, &summary);
    Ok(())
}

/// The temporary file beside `out` the recording is written to.
fn partial_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "recording".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

fn print_summary(args: &Args, s: &BagSummary) {
    let d = &s.point_drops;
    if args.json {
        let v = json!({
            "bag": args.bag.display().to_string(),
            "out": args.out.display().to_string(),
            "topic": args.read.topic,
            "frame": s.frame,
            "scans_read": s.scans_read,
            "scans_dropped": s.scans_dropped,
            "scans_dropped_by_cause": s.scan_drop_causes,
            "scans_held": s.scans_held,
            "max_held_s": s.max_held_s,
            "points_read": s.points_read,
            "points_used": s.points_used,
            "points_dropped": s.points_dropped,
            "points_dropped_by_cause": {
                "non_finite": d.non_finite,
                "zero": d.zero,
                "self_box": d.self_box,
                "min_range": d.min_range,
                "max_range": d.max_range,
                "crop": d.crop,
                "label": s.points_dropped_label,
                "outside_grid_or_elevation": s.points_dropped_fusion,
                "in_dropped_scans": s.points_in_dropped_scans,
            },
            "points_non_finite": d.non_finite,
            "grid": {
                "origin_x_m": s.grid.0,
                "origin_y_m": s.grid.1,
                "width": s.grid.2,
                "height": s.grid.3,
                "resolution_m": s.grid.4,
            },
            "increments": s.increments,
            "cells_observed": s.cells_observed,
            "cells_inferred": s.cells_inferred,
            "cells_obstructed": s.cells_obstructed,
            "overhead_returns": s.overhead_returns,
            "elapsed_s": s.elapsed.as_secs_f64(),
            "warnings": s.warnings,
        });
        println!("{v}");
        return;
    }
    // The dropped scans were logged as warnings (tracing) while fusing.
    println!("{} → {}", args.bag.display(), args.out.display());
    println!("  topic {}, map frame {}", args.read.topic, s.frame);
    let causes: Vec<String> = s
        .scan_drop_causes
        .iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    println!(
        "  scans read {}, dropped {}{}",
        s.scans_read,
        s.scans_dropped,
        if causes.is_empty() {
            String::new()
        } else {
            format!(" ({})", causes.join(", "))
        }
    );
    if s.scans_held > 0 {
        println!(
            "  scans placed by holding a transform (--tf-tolerance) {}, up to {:.3} s",
            s.scans_held, s.max_held_s
        );
    }
    let mut why = d.describe();
    for (name, n) in [
        ("label table", s.points_dropped_label),
        ("outside grid / elevation", s.points_dropped_fusion),
        ("in dropped scans", s.points_in_dropped_scans),
    ] {
        if n > 0 {
            why = if why == "none" {
                format!("{name} {n}")
            } else {
                format!("{why}, {name} {n}")
            };
        }
    }
    println!(
        "  points read {}, used {}, dropped {} ({why})",
        s.points_read, s.points_used, s.points_dropped
    );
    println!(
        "  grid {} × {} cells of {} m from ({:.2}, {:.2})",
        s.grid.2, s.grid.3, s.grid.4, s.grid.0, s.grid.1
    );
    println!(
        "  increments {}, cells observed {} ({} inferred), obstructed {}",
        s.increments, s.cells_observed, s.cells_inferred, s.cells_obstructed
    );
    if s.overhead_returns > 0 {
        println!(
            "  returns above the body band (overhead, not obstructing) {}",
            s.overhead_returns
        );
    }
    println!("  time {:.3} s", s.elapsed.as_secs_f64());
}
