//! What runs under a prefix: its iceoryx2 nodes (name, process, alive or dead) and
//! services (name, messaging pattern, nodes attached), for `vctp status`. Only
//! reads the prefix's management data: creates nothing.

use super::error::reason;
use super::TransportError;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern;

/// One node under a prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeInfo {
    /// The node's name (e.g. `vctp-costd`; empty if it has none).
    pub name: String,
    /// The owning process (`None` when its details cannot be read).
    pub pid: Option<i32>,
    /// The owning process's executable file name.
    pub executable: String,
    /// Alive, dead (its process is gone, its resources are left), or unknown
    /// (inaccessible or inconsistent).
    pub state: NodeLife,
}

/// Whether a node's process lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeLife {
    /// Its process is running.
    Alive,
    /// Its process died without removing the node.
    Dead,
    /// It cannot be told (no permission, or inconsistent resources).
    Unknown,
}

impl NodeLife {
    /// `alive`, `dead` or `unknown`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Alive => "alive",
            Self::Dead => "dead",
            Self::Unknown => "unknown",
        }
    }
}

/// One service under a prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceInfo {
    /// The service name (with the prefix's service naming, e.g. `vctp/cost/updates`).
    pub name: String,
    /// `publish-subscribe`, `event`, `request-response`, …
    pub pattern: String,
    /// Nodes attached to it.
    pub nodes: usize,
}

fn details(view: &impl NodeView) -> (String, Option<i32>, String) {
    match view.details() {
        Some(d) => (
            d.name().as_str().to_string(),
            Some(d.process_id().value()),
            d.executable().to_string(),
        ),
        None => (String::new(), None, String::new()),
    }
}

/// The nodes under `prefix`, sorted by name.
pub fn list_nodes(prefix: Option<&str>) -> Result<Vec<NodeInfo>, TransportError> {
    let config = super::config_with_prefix(prefix)?;
    let mut out = Vec::new();
    Node::<ipc::Service>::list(&config, |state| {
        let (name, pid, executable, state) = match &state {
            NodeState::Alive(v) => {
                let (n, p, e) = details(v);
                (n, p, e, NodeLife::Alive)
            }
            NodeState::Dead(v) => {
                let (n, p, e) = details(v);
                (n, p, e, NodeLife::Dead)
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {
                (String::new(), None, String::new(), NodeLife::Unknown)
            }
        };
        out.push(NodeInfo {
            name,
            pid,
            executable,
            state,
        });
        CallbackProgression::Continue
    })
    .map_err(|e| TransportError::Node {
        name: "(listing nodes)".into(),
        reason: reason(e),
    })?;
    out.sort_by(|a, b| a.name.cmp(&b.name).then(a.pid.cmp(&b.pid)));
    Ok(out)
}

/// The services under `prefix`, sorted by name.
pub fn list_services(prefix: Option<&str>) -> Result<Vec<ServiceInfo>, TransportError> {
    let config = super::config_with_prefix(prefix)?;
    let mut out = Vec::new();
    ipc::Service::list(&config, |s| {
        let pattern = match s.static_details.messaging_pattern() {
            MessagingPattern::PublishSubscribe(_) => "publish-subscribe",
            MessagingPattern::Event(_) => "event",
            MessagingPattern::RequestResponse(_) => "request-response",
            _ => "other",
        };
        out.push(ServiceInfo {
            name: s.static_details.name().as_str().to_string(),
            pattern: pattern.to_string(),
            nodes: s.dynamic_details.as_ref().map_or(0, |d| d.nodes.len()),
        });
        CallbackProgression::Continue
    })
    .map_err(|e| TransportError::Node {
        name: "(listing services)".into(),
        reason: reason(e),
    })?;
    out.sort_by(|a, b| a.name.cmp(&b.name).then(a.pattern.cmp(&b.pattern)));
    Ok(out)
}
