//! The Python interpreter of the interop tests: a virtual environment under the
//! target directory (`<target>/py-venv`) holding the pinned packages of
//! `tests/python/requirements.txt`, created on first use.
//!
//! Nothing is installed by hand: the first test that asks for [`python`] creates the
//! venv with the base interpreter (`$PYTHON`, default `python3`; Python ≥ 3.9 with the
//! `venv` module) and pip-installs the requirements into it (needs network access to
//! PyPI once). Tests run in parallel threads and several test binaries run at once,
//! so the set-up runs under an exclusive file lock (`<target>/py-venv.lock`); a marker
//! file inside the venv, written last and atomically, holds the requirements it was
//! built from, so later runs reuse the venv and a changed `requirements.txt` rebuilds
//! it.
//!
//! `VCTP_TEST_PYTHON=/path/to/python` skips all this and uses that interpreter as it
//! is (for machines without network access that have the packages installed).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Name of the marker file inside the venv.
const MARKER: &str = "vctp-requirements.txt";

/// The requirements file of the interop tests.
fn requirements_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("python/requirements.txt")
}

/// The Cargo target directory the tests run from: `$CARGO_TARGET_DIR` when it is an
/// absolute path, otherwise the parent of the profile directory holding the test
/// executable (`target/<profile>/deps/…` → `target`).
fn target_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from) {
        if dir.is_absolute() {
            return dir;
        }
    }
    let profile = crate::bin_dir();
    profile.parent().map(Path::to_path_buf).unwrap_or(profile)
}

/// The venv's interpreter, creating the venv first if needed.
///
/// # Panics
/// When the venv cannot be created or the packages cannot be installed, with the
/// failing step and its output (the test then fails; it never skips).
pub fn python() -> PathBuf {
    static PYTHON: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match PYTHON.get_or_init(resolve) {
        Ok(p) => p.clone(),
        Err(e) => panic!("the Python test environment is not available: {e}"),
    }
}

fn resolve() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("VCTP_TEST_PYTHON") {
        return Ok(PathBuf::from(p));
    }
    let requirements = std::fs::read_to_string(requirements_path())
        .map_err(|e| format!("cannot read {}: {e}", requirements_path().display()))?;
    let target = target_dir();
    let venv = target.join("py-venv");
    let interpreter = venv.join("bin").join("python");
    if is_ready(&venv, &requirements) {
        return Ok(interpreter);
    }
    std::fs::create_dir_all(&target)
        .map_err(|e| format!("cannot create {}: {e}", target.display()))?;
    let lock_path = target.join("py-venv.lock");
    let lock_file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|e| format!("cannot open the lock file {}: {e}", lock_path.display()))?;
    let mut lock = fd_lock::RwLock::new(lock_file);
    let _guard = lock
        .write()
        .map_err(|e| format!("cannot lock {}: {e}", lock_path.display()))?;
    // Another process may have finished the set-up while we waited for the lock.
    if is_ready(&venv, &requirements) {
        return Ok(interpreter);
    }
    build(&venv, &interpreter, &requirements)?;
    Ok(interpreter)
}

/// True when `venv` was completely built from exactly `requirements`.
fn is_ready(venv: &Path, requirements: &str) -> bool {
    venv.join("bin").join("python").is_file()
        && std::fs::read_to_string(venv.join(MARKER)).is_ok_and(|m| m == requirements)
}

/// Creates the venv from scratch and installs the requirements; holds the lock.
fn build(venv: &Path, interpreter: &Path, requirements: &str) -> Result<(), String> {
    if venv.exists() {
        // A venv of other requirements or an interrupted set-up: start over.
        std::fs::remove_dir_all(venv)
            .map_err(|e| format!("cannot remove the old {}: {e}", venv.display()))?;
    }
    let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    run(
        Command::new(&base).arg("-m").arg("venv").arg(venv),
        &format!(
            "creating the venv {} with `{base} -m venv` (Python ≥ 3.9 with the venv \
             module is required; on Debian/Ubuntu: the python3-venv package)",
            venv.display()
        ),
    )?;
    run(
        Command::new(interpreter)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "--no-input",
                "-r",
            ])
            .arg(requirements_path()),
        &format!(
            "installing {} into {} (needs network access to PyPI once)",
            requirements_path().display(),
            venv.display()
        ),
    )?;
    // The marker is written last and atomically: a venv without it is incomplete.
    let tmp = venv.join(format!("{MARKER}.tmp"));
    std::fs::write(&tmp, requirements)
        .and_then(|()| std::fs::rename(&tmp, venv.join(MARKER)))
        .map_err(|e| format!("cannot write the marker in {}: {e}", venv.display()))
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what}: {}\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}
