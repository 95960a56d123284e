//! A scratch directory removed on drop.

use std::path::{Path, PathBuf};

/// A fresh directory under the system temp dir, removed (with its contents) on drop.
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// Creates `<tmp>/<prefix>` (use [`crate::unique_prefix`] for `prefix`).
    pub fn new(prefix: &str) -> Self {
        let path = std::env::temp_dir().join(format!("vctp-test-{prefix}"));
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        Self { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A path inside the directory.
    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Runs `vctp ARGS` inside the directory (no `VCTP_LOG`, no backtraces) and
    /// returns its output.
    pub fn vctp(&self, args: &[&str]) -> std::process::Output {
        std::process::Command::new(crate::bin("vctp"))
            .args(args)
            .current_dir(&self.path)
            .env_remove("VCTP_LOG")
            .env("RUST_BACKTRACE", "0")
            .output()
            .unwrap_or_else(|e| panic!("cannot run vctp {args:?}: {e}"))
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}
