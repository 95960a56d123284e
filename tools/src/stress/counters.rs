//! The daemons' exit counters (docs/ipc.md §8: costd and plannerd print one JSON
//! line on stdout when they stop): read from the files the stress run sent their
//! stdout to. An I/O module.

use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// The counters a stress run reports (0 where a daemon printed none, e.g. it was
/// killed; `present` says whether each was read).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub(super) struct DaemonCounters {
    /// costd's and plannerd's lines were read.
    pub present: (bool, bool),
    /// costd: increments applied in order.
    pub costd_increments: u64,
    /// costd: cost updates published.
    pub costd_updates: u64,
    /// costd: increment `seq` gaps seen (lost from its buffer).
    pub costd_gaps: u64,
    /// costd: resyncs from the map snapshot.
    pub costd_resyncs: u64,
    /// costd: in-order increments skipped while a resync was pending.
    pub costd_unsynced: u64,
    /// costd: cost snapshots served (plannerd's cost resyncs).
    pub costd_snapshots_served: u64,
    /// plannerd: cost updates applied.
    pub plannerd_cost_updates: u64,
    /// plannerd: field resyncs from the cost snapshot.
    pub plannerd_cost_resyncs: u64,
    /// plannerd: map resyncs from the map snapshot.
    pub plannerd_map_resyncs: u64,
    /// plannerd: messages rejected as invalid.
    pub plannerd_rejected: u64,
}

/// The last JSON object line of a file.
fn last_json(path: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .rev()
        .filter_map(|l| serde_json::from_str::<Value>(l.trim()).ok())
        .find(Value::is_object)
}

impl DaemonCounters {
    /// Reads costd's and plannerd's exit lines.
    pub(super) fn read(costd: &Path, plannerd: &Path) -> Self {
        Self::from_values(last_json(costd).as_ref(), last_json(plannerd).as_ref())
    }

    /// From the two parsed lines.
    pub(super) fn from_values(costd: Option<&Value>, plannerd: Option<&Value>) -> Self {
        let get = |v: Option<&Value>, k: &str| v.and_then(|v| v[k].as_u64()).unwrap_or(0);
        Self {
            present: (costd.is_some(), plannerd.is_some()),
            costd_increments: get(costd, "increments"),
            costd_updates: get(costd, "updates"),
            costd_gaps: get(costd, "gaps"),
            costd_resyncs: get(costd, "resyncs"),
            costd_unsynced: get(costd, "unsynced"),
            costd_snapshots_served: get(costd, "snapshots_served"),
            plannerd_cost_updates: get(plannerd, "cost_updates"),
            plannerd_cost_resyncs: get(plannerd, "cost_resyncs"),
            plannerd_map_resyncs: get(plannerd, "map_resyncs"),
            plannerd_rejected: get(plannerd, "rejected"),
        }
    }

    /// Resyncs of either daemon.
    pub(super) fn resyncs(&self) -> u64 {
        self.costd_resyncs + self.plannerd_cost_resyncs + self.plannerd_map_resyncs
    }

    /// Increments costd never applied in order (`published` includes the base map)
    /// plus cost updates plannerd never applied: what overflowed a buffer.
    pub(super) fn dropped(&self, published: u64) -> u64 {
        published.saturating_sub(self.costd_increments)
            + self
                .costd_updates
                .saturating_sub(self.plannerd_cost_updates)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn counts_drops_and_resyncs() {
        let c = json!({"increments": 90, "updates": 91, "resyncs": 2, "gaps": 2});
        let p = json!({"cost_updates": 88, "cost_resyncs": 1, "map_resyncs": 0});
        let k = DaemonCounters::from_values(Some(&c), Some(&p));
        assert_eq!(k.present, (true, true));
        assert_eq!(k.resyncs(), 3);
        assert_eq!(k.dropped(101), 11 + 3);
        let none = DaemonCounters::from_values(None, None);
        assert_eq!(none.present, (false, false));
    }
}
