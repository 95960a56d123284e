//! Removing the iceoryx2 files of a run's own, unique prefix after all its
//! processes have stopped (a killed stage cannot remove its resources, and
//! `/dev/shm` is small on many machines).

use std::path::Path;

fn remove_named(dir: &Path, prefix: &str, depth: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let named = e.file_name().to_string_lossy().starts_with(prefix);
        match e.file_type() {
            Ok(t) if t.is_dir() && depth > 0 => {
                remove_named(&path, prefix, depth - 1);
                // Node directories hold one node's files: drop them once empty.
                let _ = std::fs::remove_dir(&path);
            }
            Ok(t) if !t.is_dir() && named => {
                let _ = std::fs::remove_file(&path);
            }
            _ => {}
        }
    }
}

/// Removes `/dev/shm/<prefix>*` and the `<prefix>*` files under `/tmp/iceoryx2`.
/// Call only for a prefix generated for this run, after its processes are gone.
pub fn remove_prefix_files(prefix: &str) {
    if prefix.len() < 8 {
        return;
    }
    remove_named(Path::new("/dev/shm"), prefix, 0);
    remove_named(Path::new("/tmp/iceoryx2"), prefix, 2);
}
