//! Test support for the cross-process tests of VCTP: locating the stage binaries,
//! unique iceoryx2 prefixes, child processes that are always killed and reaped, a
//! watchdog against hung tests, and scratch directories.
//!
//! The test command is `cargo build --workspace --bins && cargo test --workspace`,
//! so the binaries `vctp`, `replayer`, `costd` and `plannerd` exist next to the
//! test executables' profile directory (`target/<profile>/`).
//!
//! It may depend on every library of the workspace (the offline reference pipeline
//! is `offline::pipeline`); nothing but the workspace's tests depends on it.

// This crate only runs inside tests: a failed precondition should abort the test
// with a clear message, which is what panics are for here.
#![allow(clippy::panic, clippy::expect_used, clippy::unwrap_used)]

pub mod bag_tile;
pub mod bins;
pub mod child;
pub mod map_cells;
pub mod pipeline;
pub mod prefix;
pub mod python_env;
pub mod ros2_bag;
pub mod scratch;
pub mod slow_plan;
pub mod watchdog;

pub use bins::{bin, bin_dir};
pub use child::{vctp_json, Proc, ProcBuilder};
pub use prefix::{unique_prefix, IpcCleanup};
pub use scratch::ScratchDir;
pub use watchdog::Watchdog;

/// The folder of real recorded files named by `VCTP_REALDATA` (the real-data
/// suites); `None`, after printing that the test is skipped, when it is unset.
pub fn realdata() -> Option<std::path::PathBuf> {
    match std::env::var_os("VCTP_REALDATA") {
        Some(d) if !d.is_empty() => Some(std::path::PathBuf::from(d)),
        _ => {
            println!("skipped: VCTP_REALDATA is unset");
            None
        }
    }
}

/// The lines of a `--json` output that parse as JSON objects (others, e.g. progress
/// text, are skipped).
pub fn json_lines(lines: &[String]) -> Vec<serde_json::Value> {
    lines
        .iter()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .collect()
}
