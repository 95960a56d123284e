//! Finding the stage binaries (`replayer`, `costd`, `plannerd`) next to `vctp`.
//!
//! `cargo run --release -- demo` builds only the `vctp` binary. When the siblings
//! are missing and `vctp` runs from this workspace's target directory, the
//! launcher builds them with `cargo build --workspace --bins` in the same profile;
//! anywhere else it explains how to build them.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Names of the stage binaries, in pipeline order.
pub const STAGES: [&str; 3] = ["replayer", "costd", "plannerd"];

/// Paths of the three stage binaries.
#[derive(Debug, Clone)]
pub struct StageBinaries {
    /// The map replayer.
    pub replayer: PathBuf,
    /// The cost daemon.
    pub costd: PathBuf,
    /// The planner daemon.
    pub plannerd: PathBuf,
}

fn exe_name(name: &str) -> String {
    format!("{name}{}", std::env::consts::EXE_SUFFIX)
}

fn missing(dir: &Path) -> Vec<&'static str> {
    STAGES
        .iter()
        .copied()
        .filter(|n| !dir.join(exe_name(n)).is_file())
        .collect()
}

/// The cargo profile flag matching a target profile directory name.
fn profile_args(dir: &Path) -> Vec<String> {
    match dir.file_name().and_then(|n| n.to_str()) {
        Some("release") => vec!["--release".into()],
        Some("debug") | None => vec![],
        Some(other) => vec!["--profile".into(), other.into()],
    }
}

/// The workspace root this `vctp` was built from, if `dir` (the directory of the
/// running executable) lies inside its target directory.
fn workspace_root_for(dir: &Path) -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if !root.join("Cargo.toml").is_file() {
        return None;
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let dir = dir.canonicalize().ok()?;
    let target = target.canonicalize().ok()?;
    dir.starts_with(&target).then_some(root)
}

/// Locates the stage binaries next to the current executable, building them first
/// when they are missing and `vctp` runs from its workspace.
pub fn stage_binaries() -> Result<StageBinaries> {
    let exe = std::env::current_exe().context("cannot determine the path of vctp itself")?;
    let dir = exe
        .parent()
        .context("the vctp executable has no parent directory")?
        .to_path_buf();
    let absent = missing(&dir);
    if !absent.is_empty() {
        let Some(root) = workspace_root_for(&dir) else {
            bail!(
                "stage binaries {} not found next to {}; build them with \
                 `cargo build --release --workspace --bins` and run the vctp from the same \
                 target directory",
                absent.join(", "),
                exe.display()
            );
        };
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&root)
            .args(["build", "--workspace", "--bins"])
            .args(profile_args(&dir));
        eprintln!(
            "vctp: stage binaries {} missing in {}; building them: {:?}",
            absent.join(", "),
            dir.display(),
            cmd
        );
        let status = cmd
            .status()
            .context("cannot run cargo to build the stage binaries")?;
        if !status.success() {
            bail!("building the stage binaries failed ({status}); run `cargo build --release --workspace --bins`");
        }
        let still = missing(&dir);
        if !still.is_empty() {
            bail!(
                "stage binaries {} still missing in {} after building",
                still.join(", "),
                dir.display()
            );
        }
    }
    Ok(StageBinaries {
        replayer: dir.join(exe_name("replayer")),
        costd: dir.join(exe_name("costd")),
        plannerd: dir.join(exe_name("plannerd")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_flags_follow_the_target_directory() {
        assert_eq!(
            profile_args(Path::new("/x/target/release")),
            vec!["--release"]
        );
        assert!(profile_args(Path::new("/x/target/debug")).is_empty());
        assert_eq!(
            profile_args(Path::new("/x/target/bench")),
            vec!["--profile", "bench"]
        );
    }
}
