//! Unique iceoryx2 prefixes, so that parallel tests and stale resources of earlier
//! runs never share services.

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// A prefix unique to this process, call and moment:
/// `<VCTP_PREFIX_TAG>vt<tag>_<pid>_<n>_<µs>_` (see [`ipc_types::transport::prefix_tag`]).
///
/// `tag` names the test for debugging leftovers; non-alphanumeric characters are
/// dropped and it is truncated to 12 characters, so the prefix stays a short
/// valid file name component.
pub fn unique_prefix(tag: &str) -> String {
    let tag: String = tag
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .take(12)
        .collect();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let us = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_micros() % 1_000_000_000)
        .unwrap_or(0);
    format!(
        "{}vt{tag}_{}_{n}_{us}_",
        ipc_types::transport::prefix_tag(),
        std::process::id()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_differ_and_are_file_name_safe() {
        let a = unique_prefix("pipeline run/1");
        let b = unique_prefix("pipeline run/1");
        assert_ne!(a, b);
        let ci = ipc_types::transport::prefix_tag();
        assert!(a.starts_with(&format!("{ci}vtpipelinerun1_")));
        assert!(a.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    }
}

/// Removes the iceoryx2 files of one prefix (`/dev/shm/<prefix>*` and the files
/// named with it under `/tmp/iceoryx2`) on drop. Declare it right after creating
/// the prefix, so that it drops after every process and port using it: killed
/// processes cannot remove their own resources, and a CI machine's `/dev/shm` is
/// small.
#[derive(Debug)]
pub struct IpcCleanup {
    prefix: String,
}

impl IpcCleanup {
    /// A guard for `prefix` (must be a unique test prefix).
    pub fn new(prefix: &str) -> Self {
        Self {
            prefix: prefix.to_string(),
        }
    }
}

impl Drop for IpcCleanup {
    fn drop(&mut self) {
        // Never touches anything but this unique prefix's files.
        ipc_types::transport::remove_prefix_files(&self.prefix);
    }
}
