//! The typed error of the shared iceoryx2 plumbing.

use crate::check::HeaderError;

/// What went wrong talking to iceoryx2. iceoryx2's own error values are kept as
/// their debug text (`reason`), together with the service and the step.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TransportError {
    /// The prefix or a node/service name is not acceptable to iceoryx2.
    #[error("invalid iceoryx2 name {name:?}: {reason}")]
    InvalidName {
        /// The offending name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The node could not be created.
    #[error("cannot create iceoryx2 node {name:?}: {reason}")]
    Node {
        /// Node name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A service could not be opened or created (e.g. incompatible types or settings).
    #[error("cannot open service {service:?} ({pattern}): {reason}")]
    Service {
        /// Service name.
        service: String,
        /// Messaging pattern (publish-subscribe, event, request-response).
        pattern: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A port (publisher, subscriber, notifier, listener, server, client) could not be created.
    #[error("cannot create {port} on {service:?}: {reason}")]
    Port {
        /// Service name.
        service: String,
        /// Port kind.
        port: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Loaning, sending, receiving or notifying failed.
    #[error("{op} on {service:?} failed: {reason}")]
    Io {
        /// Service name.
        service: String,
        /// The operation.
        op: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The WaitSet could not be created, attached or run.
    #[error("waitset {op} failed: {reason}")]
    WaitSet {
        /// The operation.
        op: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A received header is invalid.
    #[error("invalid message on {service:?}: {source}")]
    BadMessage {
        /// Service name.
        service: String,
        /// What is wrong.
        #[source]
        source: HeaderError,
    },
    /// No answer arrived in time.
    #[error("no response from {service:?} within {timeout_ms} ms")]
    Timeout {
        /// Service name.
        service: String,
        /// The timeout, ms.
        timeout_ms: u64,
    },
}

impl TransportError {
    /// A service `service` of messaging `pattern` could not be opened or created.
    pub(crate) fn service(service: &str, pattern: &'static str, e: impl core::fmt::Debug) -> Self {
        Self::Service {
            service: service.to_string(),
            pattern,
            reason: reason(e),
        }
    }

    /// A `port` on `service` could not be created.
    pub(crate) fn port(service: &str, port: &'static str, e: impl core::fmt::Debug) -> Self {
        Self::Port {
            service: service.to_string(),
            port,
            reason: reason(e),
        }
    }

    /// The operation `op` on `service` failed.
    pub(crate) fn io(service: &str, op: &'static str, e: impl core::fmt::Debug) -> Self {
        Self::Io {
            service: service.to_string(),
            op,
            reason: reason(e),
        }
    }
}

/// Formats an iceoryx2 error value for [`TransportError`] in words: iceoryx2's
/// errors are enums whose innermost variant names the cause (e.g.
/// `ExceedsMaxSupportedPublishers`), which becomes "exceeds max supported
/// publishers" rather than a `Debug` dump.
pub(crate) fn reason<E: core::fmt::Debug>(e: E) -> String {
    debug_to_words(&format!("{e:?}"))
}

/// The last CamelCase identifier of a `Debug` text, in lower-case words.
pub fn debug_to_words(debug: &str) -> String {
    let last = debug
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .rfind(|t| t.chars().next().is_some_and(|c| c.is_ascii_uppercase()));
    let Some(ident) = last else {
        return debug.to_string();
    };
    let mut out = String::new();
    for (k, c) in ident.chars().enumerate() {
        if c.is_ascii_uppercase() && k > 0 {
            out.push(' ');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::debug_to_words;

    #[test]
    fn iceoryx2_errors_read_as_words() {
        assert_eq!(
            debug_to_words("BuilderWithServiceType { x: 1, e: ExceedsMaxSupportedPublishers }"),
            "exceeds max supported publishers"
        );
        assert_eq!(debug_to_words("InvalidContent"), "invalid content");
    }
}
