//! `vctp scenario <family> --variant N --out FILE.mcap`: generates one of the paper's
//! simulation scenarios (`terrain::scenario`) and writes it as an MCAP recording with
//! its `vctp.scenario` start/goal metadata. `vctp scenario rough --size-m 100
//! --resolution 0.2 --seed 1 --out F.mcap` writes the rough-terrain map at scale
//! (`terrain::scenario::rough`).

use crate::CommandError;
use clap::Args as ClapArgs;
use std::path::PathBuf;
use terrain::recording::{write_recording, Recording};
use terrain::scenario::rough::{self, RoughParams};
use terrain::scenario::{self, Family};
use terrain::{GridGeometry, Increment, ScenarioInfo};

/// Arguments of `vctp scenario`.
#[derive(ClapArgs)]
pub struct Args {
    /// Family: surface-avoidance, cross-slope, contact-placement, joint-bank,
    /// hidden-object, or `rough` (rough terrain at scale: --size-m, --resolution, --seed).
    pub family: String,
    /// Variant, 0 to 7 (eight per family; not used by `rough`).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u32(0, 1_000_000, ""))]
    pub variant: u32,
    /// `rough` only: map edge, m (square map).
    #[arg(long, default_value_t = 100.0,
          value_parser = ipc_types::bounds::bounded_f64(rough::SIZE_RANGE_M.0, rough::SIZE_RANGE_M.1, "m"))]
    pub size_m: f64,
    /// `rough` only: cell edge, m.
    #[arg(long, default_value_t = 0.2,
          value_parser = ipc_types::bounds::bounded_f64(rough::RESOLUTION_RANGE_M.0, rough::RESOLUTION_RANGE_M.1, "m"))]
    pub resolution: f64,
    /// `rough` only: seed of terrain and obstacles.
    #[arg(long, default_value_t = 1, value_parser = ipc_types::bounds::bounded_u32(0, 0xff_ffff, ""))]
    pub seed: u32,
    /// `rough` only: map area per obstacle, m² (default 80).
    #[arg(long, default_value_t = rough::OBSTACLE_AREA_M2,
          value_parser = ipc_types::bounds::bounded_f64(1.0, 1e12, "m²"))]
    pub obstacle_area_m2: f64,
    /// The MCAP file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Generates the scenario, writes it and prints a summary.
pub fn run(args: Args) -> Result<(), CommandError> {
    let (g, info, increments, extra) = if args.family == "rough" {
        let p = RoughParams {
            size_m: args.size_m,
            resolution_m: args.resolution as f32,
            seed: args.seed,
            obstacle_area_m2: args.obstacle_area_m2,
        };
        let m = rough::generate(&p).map_err(CommandError::Rough)?;
        let extra = format!("obstacles   {}", m.obstacles);
        (m.geometry, m.info, m.increments, Some(extra))
    } else {
        let family: Family = args.family.parse().map_err(CommandError::Family)?;
        let s =
            scenario::generate(family, args.variant).map_err(|source| CommandError::Scenario {
                family,
                variant: args.variant,
                source,
            })?;
        (scenario::geometry(), s.info, s.increments, None)
    };
    write_and_report(&args.out, g, info, increments)?;
    if let Some(extra) = extra {
        println!("{extra}");
    }
    Ok(())
}

fn write_and_report(
    out: &std::path::Path,
    g: GridGeometry,
    info: ScenarioInfo,
    increments: Vec<Increment>,
) -> Result<(), CommandError> {
    let (w_m, h_m) = g.extent_m();
    let count = increments.len();
    let cells: usize = increments.iter().map(|i| i.cells.len()).sum();
    write_recording(
        out,
        &Recording {
            increments,
            scenario: Some(info.clone()),
        },
    )
    .map_err(CommandError::WriteScenario)?;
    println!("wrote {}", out.display());
    println!("family      {} (variant {})", info.family, info.variant);
    println!(
        "grid        {} × {} cells @ {} m ({w_m:.2} × {h_m:.2} m), origin ({}, {})",
        g.width, g.height, g.resolution_m, g.origin_x_m, g.origin_y_m
    );
    println!("increments  {count} ({cells} cells)");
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
