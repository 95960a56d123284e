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

/// Capacity of the answered updates' cell buffers kept for reuse at most, bytes: a
/// fresh multi-megabyte buffer per update cost more in page faults and unmapping
/// than the copy itself (issue 25: 60 % of plannerd's CPU at 10 Hz lidar rate,
/// 250k cells, updates of 28–48 MB). The queue's own bound: two such buffers fit
/// (32 MiB held only 28 MB ones, and the plan stage fell back from 21–44 to 83 ms
/// median); a whole field's (72 MB at 250k cells) is freed, not kept for the
/// daemon's lifetime.
const MAX_SPARE_BYTES: usize = MAX_QUEUED_BYTES;

/// The queue of updates not yet answered, oldest first.
#[derive(Debug, Default)]
pub(super) struct CostQueue {
    queued: VecDeque<QueuedCost>,
    bytes: usize,
    /// Emptied buffers of answered updates, reused by [`Self::top_up`].
    spare: Vec<Vec<CellCost>>,
}

impl CostQueue {
    /// Moves updates from `costs`' buffer into the queue until it is empty or the
    /// queue is full.
    pub(super) fn top_up(&mut self, costs: &CostSubscriber) {
        while self.queued.len() < MAX_QUEUED && self.bytes < MAX_QUEUED_BYTES {
            match costs.receive() {
                Ok(Some(s)) => {
                    let mut cells = self.spare.pop().unwrap_or_default();
                    cells.extend_from_slice(s.payload());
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

    /// Returns an answered update's cell buffer for reuse, emptied, while the
    /// spares' capacity stays within [`MAX_SPARE_BYTES`] (else it is freed; the
    /// queue's byte bound is unaffected: spares hold no update).
    pub(super) fn recycle(&mut self, mut cells: Vec<CellCost>) {
        let bytes = |v: &Vec<CellCost>| v.capacity() * std::mem::size_of::<CellCost>();
        let kept: usize = self.spare.iter().map(bytes).sum();
        if kept + bytes(&cells) <= MAX_SPARE_BYTES {
            cells.clear();
            self.spare.push(cells);
        }
    }

    /// The oldest queued update.
    pub(super) fn pop(&mut self) -> Option<QueuedCost> {
        let q = self.queued.pop_front()?;
        self.bytes -= std::mem::size_of_val(q.cells.as_slice());
        Some(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recycled_buffers_are_kept_emptied_and_bounded() {
        let cells_in = |bytes: usize| bytes / std::mem::size_of::<CellCost>();
        let mut q = CostQueue::default();
        // Two of two fifths of the bound are kept, a third one no more.
        for _ in 0..3 {
            q.recycle(vec![CellCost::default(); cells_in(MAX_SPARE_BYTES / 5 * 2)]);
        }
        assert_eq!(q.spare.len(), 2);
        assert!(q.spare.iter().all(|b| b.is_empty() && b.capacity() > 0));
        // A whole field's buffer, beyond the bound, is freed.
        let mut q = CostQueue::default();
        q.recycle(vec![CellCost::default(); cells_in(MAX_SPARE_BYTES) + 1]);
        assert!(q.spare.is_empty());
        q.recycle(vec![CellCost::default(); 10]);
        assert_eq!(q.spare.len(), 1);
        // Spares are not queued updates: nothing to pop, no bytes counted.
        assert!(q.pop().is_none());
        assert_eq!(q.bytes, 0);
    }
}
