//! The `--policy`, `--vehicle` and `--surfaces` flags and the three configurations
//! they load.

use std::path::{Path, PathBuf};
use terrain::config_files::{load_catalogue, load_policy, load_vehicle, ConfigFileError};
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// The `--policy`, `--vehicle` and `--surfaces` flags shared by every command that
/// loads the three configurations (`#[command(flatten)]` it into the command's
/// arguments): costd, plannerd, `vctp plan`, `vctp field`. Here rather than in
/// `terrain::config_files`, which loads the files, because terrain has no clap.
#[derive(clap::Args, Debug, Clone)]
pub struct ConfigArgs {
    /// Policy: a built-in name (A, B, D, E, F) or a single-policy TOML file.
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Vehicle TOML file (default: the built-in Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Surface catalogue TOML file (default: the built-in catalogue).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
}

/// The three configurations [`ConfigArgs`] name, loaded and checked.
#[derive(Debug, Clone)]
pub struct Configs {
    /// The policy (`--policy`).
    pub policy: Policy,
    /// The vehicle (`--vehicle`).
    pub vehicle: VehicleParams,
    /// The surface catalogue (`--surfaces`).
    pub catalogue: SurfaceCatalogue,
}

impl ConfigArgs {
    /// Loads the policy, the vehicle and the catalogue, in that order; the first
    /// error names its file.
    pub fn load(&self) -> Result<Configs, ConfigFileError> {
        Ok(Configs {
            policy: load_policy(&self.policy)?,
            vehicle: load_vehicle(self.vehicle.as_deref())?,
            catalogue: load_catalogue(self.surfaces.as_deref())?,
        })
    }

    /// The files the flags may name (the policy spec counts as a path), for
    /// refusing to overwrite an input with an output.
    pub fn input_paths(&self) -> Vec<&Path> {
        let mut paths = vec![Path::new(&self.policy)];
        paths.extend(self.vehicle.as_deref());
        paths.extend(self.surfaces.as_deref());
        paths
    }
}
