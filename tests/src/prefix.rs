//! Unique iceoryx2 prefixes, so that parallel tests and stale resources of earlier
//! runs never share services.

/// A prefix unique to this process, call and moment (one definition for the
/// whole project: [`ipc_types::transport::unique_prefix`]). `tag` names the test
/// for debugging leftovers.
pub use ipc_types::transport::unique_prefix;

/// Removes a prefix's iceoryx2 files on drop (one definition for the whole
/// project: [`ipc_types::transport::IpcCleanup`]).
pub use ipc_types::transport::IpcCleanup;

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
