//! Removing the iceoryx2 files of one prefix after every process using it has
//! stopped (a killed process cannot remove its resources, and `/dev/shm` is small
//! on many machines). Only files whose names start with the prefix are removed,
//! and only directories left empty by that; nothing of other prefixes or users.

use std::path::Path;

/// Shortest prefix accepted: a guard against removing a broad set of files.
const MIN_PREFIX_LEN: usize = 8;

fn remove_named(dir: &Path, prefix: &str, depth: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let named = e.file_name().to_string_lossy().starts_with(prefix);
        match e.file_type() {
            Ok(t) if t.is_dir() && depth > 0 => {
                let before = std::fs::read_dir(&path).map(|d| d.count()).unwrap_or(0);
                remove_named(&path, prefix, depth - 1);
                // A node directory holds one node's files: drop it once this
                // removal emptied it (never a directory that was empty already).
                if before > 0 {
                    let _ = std::fs::remove_dir(&path);
                }
            }
            Ok(t) if !t.is_dir() && named => {
                let _ = std::fs::remove_file(&path);
            }
            _ => {}
        }
    }
}

/// Removes `/dev/shm/<prefix>*` and the `<prefix>*` files under `/tmp/iceoryx2`
/// (and node directories that this empties). Call only for a prefix generated for
/// one run or test, after its processes are gone; a prefix shorter than 8
/// characters is ignored.
pub fn remove_prefix_files(prefix: &str) {
    if prefix.len() < MIN_PREFIX_LEN {
        return;
    }
    remove_named(Path::new("/dev/shm"), prefix, 0);
    remove_named(Path::new("/tmp/iceoryx2"), prefix, 2);
}

/// Removes the iceoryx2 files of one prefix ([`remove_prefix_files`]) on drop.
/// Declare it right after creating the prefix, so that it drops after every
/// process, node and port using it: killed processes cannot remove their own
/// resources, and iceoryx2 keeps one management file per prefix
/// (`*.global_mgmt`) that no node removes.
#[derive(Debug)]
pub struct IpcCleanup {
    prefix: String,
}

impl IpcCleanup {
    /// A guard for `prefix` (must be a prefix generated for one run or test).
    pub fn new(prefix: &str) -> Self {
        Self {
            prefix: prefix.to_string(),
        }
    }
}

impl Drop for IpcCleanup {
    fn drop(&mut self) {
        // Never touches anything but this prefix's files.
        remove_prefix_files(&self.prefix);
    }
}
