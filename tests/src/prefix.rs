//! Unique iceoryx2 prefixes, so that parallel tests and stale resources of earlier
//! runs never share services.

/// A prefix unique to this process, call and moment (one definition for the
/// whole project: [`ipc_types::transport::unique_prefix`]). `tag` names the test
/// for debugging leftovers.
pub use ipc_types::transport::unique_prefix;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_differ_and_are_file_name_safe() {
        let a = unique_prefix("pipeline run/1");
        let b = unique_prefix("pipeline run/1");
        assert_ne!(a, b);
        let ci = ipc_types::transport::prefix_tag();
        assert!(a.starts_with(&format!("{ci}vpipelineru_")));
        assert!(a.len() <= ipc_types::transport::MAX_PREFIX_LEN);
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
