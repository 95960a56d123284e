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

/// Answered updates' cell buffers kept for reuse at most: a fresh multi-megabyte
/// buffer per update cost more in page faults and unmapping than the copy itself
/// (issue 25: 60 % of plannerd's CPU at 10 Hz lidar rate, 250k cells).
const MAX_SPARE: usize = 2;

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
                    cells.clear();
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

    /// Returns an answered update's cell buffer for reuse (at most [`MAX_SPARE`]
    /// are kept; the queue's byte bound is unaffected: spares hold no update).
    pub(super) fn recycle(&mut self, mut cells: Vec<CellCost>) {
        if self.spare.len() < MAX_SPARE {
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
        let mut q = CostQueue::default();
        for n in 1..=4 {
            q.recycle(vec![CellCost::default(); n * 10]);
        }
        assert_eq!(q.spare.len(), MAX_SPARE);
        assert!(q.spare.iter().all(|b| b.is_empty() && b.capacity() >= 10));
        // Spares are not queued updates: nothing to pop, no bytes counted.
        assert!(q.pop().is_none());
        assert_eq!(q.bytes, 0);
    }
}
