//! Cost updates taken out of the subscriber's buffer as they arrive, answered in
//! order afterwards (docs/ipc.md §8, the plannerd paragraph; docs/design.md §6).
//!
//! The subscriber buffer holds 16 updates (≈ 320 ms at 50 Hz). A planning run, a
//! slow step or a loaded machine can take longer; what overflowed was lost, and
//! the resync from the snapshot coalesced the lost updates into one planning step,
//! so the route stream depended on timing. The loop now copies every update it
//! sees into this queue (on every wake, also during a planning run) and plans on
//! each in order: the route stream is a function of the cost stream as long as the
//! backlog stays within [`MAX_QUEUED`] updates and [`MAX_QUEUED_BYTES`] bytes (plus
//! the 16 of the buffer). Beyond, updates stay in the buffer, it overflows and the
//! gap is resynced from the snapshot as before.

use ipc_types::transport::CostSubscriber;
use ipc_types::{CellCost, CostUpdateHeader};
use std::collections::VecDeque;

/// Cost updates queued at most.
pub(super) const MAX_QUEUED: usize = 32;

/// Payload bytes queued at most (a whole 250k-cell field is ≈ 9 MB).
pub(super) const MAX_QUEUED_BYTES: usize = 64 << 20;

/// One queued update: the publisher's id, its header and cells.
#[derive(Debug)]
pub(super) struct QueuedCost {
    /// `sample.origin().value()` of the update.
    pub(super) origin: u128,
    /// Its header.
    pub(super) header: CostUpdateHeader,
    /// Its cells.
    pub(super) cells: Vec<CellCost>,
}

/// The queue of updates not yet answered, oldest first.
#[derive(Debug, Default)]
pub(super) struct CostQueue {
    queued: VecDeque<QueuedCost>,
    bytes: usize,
}

impl CostQueue {
    /// Moves updates from `costs`' buffer into the queue until it is empty or the
    /// queue is full.
    pub(super) fn top_up(&mut self, costs: &CostSubscriber) {
        while self.queued.len() < MAX_QUEUED && self.bytes < MAX_QUEUED_BYTES {
            match costs.receive() {
                Ok(Some(s)) => {
                    let cells = s.payload().to_vec();
                    self.bytes += std::mem::size_of_val(cells.as_slice());
                    self.queued.push_back(QueuedCost {
                        origin: s.origin().value(),
                        header: *s.user_header(),
                        cells,
                    });
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("{e}");
                    break;
                }
            }
        }
    }

    /// The oldest queued update.
    pub(super) fn pop(&mut self) -> Option<QueuedCost> {
        let q = self.queued.pop_front()?;
        self.bytes -= std::mem::size_of_val(q.cells.as_slice());
        Some(q)
    }
}
