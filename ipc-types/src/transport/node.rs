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
    if prefix.len() > MAX_PREFIX_LEN {
        return Err(TransportError::InvalidName {
            name: prefix.to_string(),
            reason: format!(
                "{} bytes long; at most {MAX_PREFIX_LEN} fit (an event listener's Unix \
                 socket path, /tmp/iceoryx2/…/<prefix><hash>…, must fit the 108-byte sun_path)",
                prefix.len()
            ),
        });
    }
    let name = FileName::new(prefix.as_bytes()).map_err(|e| TransportError::InvalidName {
        name: prefix.to_string(),
        reason: reason(e),
    })?;
    let mut config = Config::default();
    config.global.prefix = name;
    Ok(config)
}

/// The longest prefix with which every port of the pipeline can be created. An
/// iceoryx2 0.10 event listener (the `ipc` service's Unix-datagram event) binds a
/// socket whose path holds the prefix, and a Unix socket path has at most 108
/// bytes: with a longer prefix nodes, publishers and subscribers are created but
/// every listener fails with "resource creation failed". Measured with iceoryx2
/// 0.10.0 on Linux (57 works, 58 fails); test `prefixes_up_to_the_limit_open_listeners`.
pub const MAX_PREFIX_LEN: usize = 57;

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
/// `<VCTP_PREFIX_TAG>v<tag>_<pid><n>_<ns>_`, where `tag` keeps at most 10 letters and
/// digits and the pid, the call counter and the clock are in base 36 (`<pid><n>` as
/// two base-36 numbers joined by `x`). At most 16 + 1 + 10 + 1 + 5 + 1 + 7 + 1 + 8 + 1
/// = 51 bytes, within [`MAX_PREFIX_LEN`] whatever the tag and the clock.
pub fn unique_prefix(tag: &str) -> String {
    let tag: String = tag
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .take(10)
        .collect();
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(
        "{}v{tag}_{}x{}_{}_",
        prefix_tag(),
        base36(u64::from(std::process::id())),
        base36(u64::from(n) % 36_u64.pow(7)),
        // 36^8 ≈ 2.8e12 ns: the clock's last 47 minutes, in at most 8 digits.
        base36(crate::time::monotonic_ns() % 36_u64.pow(8))
    )
}

/// `v` in base 36 (digits then lower-case letters).
fn base36(mut v: u64) -> String {
    const DIGITS: &[u8; 36] = b"0123456789abcdefghijklmnopqrstuvwxyz";
    let mut out = Vec::new();
    loop {
        out.push(DIGITS[(v % 36) as usize]);
        v /= 36;
        if v == 0 {
            break;
        }
    }
    out.reverse();
    out.into_iter().map(char::from).collect()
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
