//! Loading the vehicle, policy and surface-catalogue configuration files (the only
//! file I/O of the configuration types; the parsers themselves are pure). Every
//! error names the file. Shared by the `vctp` command and the daemons (their
//! `--policy`, `--vehicle` and `--surfaces` flags are `stage::ConfigArgs`).

use crate::catalogue::CatalogueError;
use crate::{ConfigError, Policy, SurfaceCatalogue, VehicleParams};
use std::path::{Path, PathBuf};

/// Why a configuration file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read {what} {path}: {cause}")]
    Read {
        /// Which configuration.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        cause: std::io::Error,
    },
    /// The vehicle or policy file is invalid (the message names the field).
    #[error("{path}: {cause}")]
    Config {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        cause: ConfigError,
    },
    /// The surface catalogue file is invalid.
    #[error("{path}: {cause}")]
    Catalogue {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        cause: CatalogueError,
    },
    /// A ROS 2 bag config (`config/bag.toml` format) is invalid.
    #[error("{path}: {cause}")]
    BagConfig {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        cause: String,
    },
    /// Neither a built-in policy name nor an existing file.
    #[error("unknown policy `{0}` (built-in: A, B, D, E, F; or a path to a TOML file)")]
    UnknownPolicy(String),
}

/// Largest accepted configuration file, bytes.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Reads a configuration file (`what` names it in errors): only a regular file, at
/// most [`MAX_CONFIG_BYTES`], UTF-8 text. The loaders of this module and of other
/// crates' configuration files (the mapper's bag config) share it.
pub fn read(what: &'static str, path: &Path) -> Result<String, ConfigFileError> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let err = |cause: std::io::Error| ConfigFileError::Read {
        what,
        path: path.to_path_buf(),
        cause,
    };
    let invalid = |m: String| err(std::io::Error::new(std::io::ErrorKind::InvalidInput, m));
    // Only regular files (a FIFO would block, a device never end), bounded.
    let meta = std::fs::metadata(path).map_err(err)?;
    if !meta.is_file() {
        return Err(invalid("not a regular file".into()));
    }
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(err)?;
    if !file.metadata().map_err(err)?.is_file() {
        return Err(invalid("not a regular file".into()));
    }
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|_| invalid("not a UTF-8 text file".into()))?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(invalid(format!("larger than {MAX_CONFIG_BYTES} bytes")));
    }
    Ok(text)
}

/// The shipped Table II vehicle, or the one in `path`.
pub fn load_vehicle(path: Option<&Path>) -> Result<VehicleParams, ConfigFileError> {
    let Some(path) = path else {
        return Ok(VehicleParams::default());
    };
    VehicleParams::from_toml(&read("vehicle config", path)?).map_err(|cause| {
        ConfigFileError::Config {
            path: path.to_path_buf(),
            cause,
        }
    })
}

/// A built-in policy by name (A, B, D, E, F), or a single-policy TOML file.
pub fn load_policy(spec: &str) -> Result<Policy, ConfigFileError> {
    if let Ok(p) = Policy::builtin(spec) {
        return Ok(p);
    }
    let path = Path::new(spec);
    if !path.is_file() {
        return Err(ConfigFileError::UnknownPolicy(spec.to_string()));
    }
    // The error names the path once (ConfigFileError); the policy is named by
    // the file's stem.
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    Policy::from_toml(&read("policy", path)?, &stem).map_err(|cause| ConfigFileError::Config {
        path: path.to_path_buf(),
        cause,
    })
}

/// The shipped surface catalogue, or the one in `path`.
pub fn load_catalogue(path: Option<&Path>) -> Result<SurfaceCatalogue, ConfigFileError> {
    let Some(path) = path else {
        return Ok(SurfaceCatalogue::builtin());
    };
    SurfaceCatalogue::from_toml(&read("surface catalogue", path)?).map_err(|cause| {
        ConfigFileError::Catalogue {
            path: path.to_path_buf(),
            cause,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_builtins_and_errors_naming_the_file() {
        assert_eq!(load_vehicle(None).unwrap(), VehicleParams::default());
        assert_eq!(load_policy("F").unwrap().pitch_max_deg, 5.0);
        assert!(matches!(
            load_policy("Z"),
            Err(ConfigFileError::UnknownPolicy(_))
        ));
        let dir = std::env::temp_dir().join(format!("vctp-config-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("vehicle.toml");
        std::fs::write(
            &bad,
            crate::vehicle::DEFAULT_VEHICLE_TOML.replace("mass_kg = 700.0", "mass_kg = -1.0"),
        )
        .unwrap();
        let e = load_vehicle(Some(&bad)).unwrap_err().to_string();
        assert!(e.contains("vehicle.toml") && e.contains("mass_kg"), "{e}");
        let missing = dir.join("missing.toml");
        let e = load_catalogue(Some(&missing)).unwrap_err().to_string();
        assert!(e.contains("missing.toml"), "{e}");
        let policy = dir.join("p.toml");
        std::fs::write(
            &policy,
            "pitch_max_deg = 10\nroll_max_deg = 8\nw_a = 1\nw_s = 0\nw_u = 0\nw_t = 1\n",
        )
        .unwrap();
        assert_eq!(
            load_policy(policy.to_str().unwrap()).unwrap().roll_max_deg,
            8.0
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
