//! Node creation with an isolating prefix (iceoryx2 `config.global.prefix`).

use std::sync::atomic::{AtomicU32, Ordering};

use iceoryx2::prelude::*;

use super::error::{reason, TransportError};

/// Default iceoryx2 prefix of the pipeline's shared-memory files: iceoryx2's own
/// default, so that tools and other-language clients with a default config see it.
pub const DEFAULT_PREFIX: &str = "iox2_";

/// An iceoryx2 configuration whose files all start with `prefix` (default
/// [`DEFAULT_PREFIX`]). Processes only see each other when they use the same prefix;
/// tests use a unique one per run. No config file is read.
pub fn config_with_prefix(prefix: Option<&str>) -> Result<Config, TransportError> {
    let prefix = prefix.unwrap_or(DEFAULT_PREFIX);
    let name = FileName::new(prefix.as_bytes()).map_err(|e| TransportError::InvalidName {
        name: prefix.to_string(),
        reason: reason(e),
    })?;
    let mut config = Config::default();
    config.global.prefix = name;
    Ok(config)
}

/// Environment variable whose value starts every generated unique prefix
/// ([`unique_prefix`], the test harness's and the launcher's), so that a CI run can
/// find and remove exactly the iceoryx2 files of its own processes (`.ci/run` sets it).
pub const PREFIX_TAG_ENV: &str = "VCTP_PREFIX_TAG";

/// The value of [`PREFIX_TAG_ENV`]: its ASCII letters and digits, at most 16; empty
/// when unset.
pub fn prefix_tag() -> String {
    std::env::var(PREFIX_TAG_ENV)
        .unwrap_or_default()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .take(16)
        .collect()
}

/// A prefix unique to this process and moment, for tests:
/// `<VCTP_PREFIX_TAG>iox2_vctp<tag>_<pid>_<n>_<ns>_`.
pub fn unique_prefix(tag: &str) -> String {
    let tag: String = tag
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .take(16)
        .collect();
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(
        "{}iox2_vctp{tag}_{}_{n}_{}_",
        prefix_tag(),
        std::process::id(),
        crate::time::monotonic_ns() % 1_000_000_000_000
    )
}

/// Creates an inter-process node named `name` under `prefix`. iceoryx2's signal
/// handling is on: SIGINT/SIGTERM make WaitSets return `TerminationRequest`.
pub fn create_node(name: &str, prefix: Option<&str>) -> Result<Node<ipc::Service>, TransportError> {
    let config = config_with_prefix(prefix)?;
    let node_name = NodeName::new(name).map_err(|e| TransportError::InvalidName {
        name: name.to_string(),
        reason: reason(e),
    })?;
    NodeBuilder::new()
        .name(&node_name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .map_err(|e| TransportError::Node {
            name: name.to_string(),
            reason: reason(e),
        })
}

/// Parses a service name.
pub fn service_name(name: &str) -> Result<ServiceName, TransportError> {
    ServiceName::new(name).map_err(|e| TransportError::InvalidName {
        name: name.to_string(),
        reason: reason(e),
    })
}
