//! `vctp scenario <family> --variant N --out FILE.mcap`: generates one of the paper's
//! simulation scenarios (`mapper::scenario`) and writes it as an MCAP recording with
//! its `vctp.scenario` start/goal metadata.

use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use mapper::recording::{write_recording, Recording};
use mapper::scenario::{self, Family};
use std::path::PathBuf;

/// Arguments of `vctp scenario`.
#[derive(ClapArgs)]
pub struct Args {
    /// Family: surface-avoidance, cross-slope, contact-placement, joint-bank or
    /// hidden-object.
    pub family: Family,
    /// Variant, 0 to 7 (eight per family).
    #[arg(long, default_value_t = 0)]
    pub variant: u32,
    /// The MCAP file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Generates the scenario, writes it and prints a summary.
pub fn run(args: Args) -> Result<()> {
    let s = scenario::generate(args.family, args.variant)
        .with_context(|| format!("cannot generate {} variant {}", args.family, args.variant))?;
    let g = scenario::geometry();
    let (w_m, h_m) = g.extent_m();
    let info = s.info.clone();
    let increments = s.increments.len();
    let cells: usize = s.increments.iter().map(|i| i.cells.len()).sum();
    write_recording(
        &args.out,
        &Recording {
            increments: s.increments,
            scenario: Some(s.info),
        },
    )
    .context("cannot write the scenario recording")?;
    println!("wrote {}", args.out.display());
    println!("family      {} (variant {})", info.family, info.variant);
    println!(
        "grid        {} × {} cells @ {} m ({w_m:.2} × {h_m:.2} m), origin ({}, {})",
        g.width, g.height, g.resolution_m, g.origin_x_m, g.origin_y_m
    );
    println!("increments  {increments} ({cells} cells)");
    println!(
        "start       x {:.2} m, y {:.2} m, psi {:.1}°",
        info.start_x_m, info.start_y_m, info.start_psi_deg
    );
    println!(
        "goal        x {:.2} m, y {:.2} m",
        info.goal_x_m, info.goal_y_m
    );
    Ok(())
}
