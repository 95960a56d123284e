//! D* Lite's priority queue: a 4-ary min-heap of [`Entry`]s indexed by vertex, so
//! a vertex is in the queue at most once and a new key replaces its old one in
//! place (decrease- and increase-key), instead of lazy deletion's stale entries.
//! The order of the entries is total (key, then vertex), so the top — and with it
//! the search's expansion order — is the same as any other exact priority queue's.

use super::Entry;

/// Children per heap node (a 4-ary heap: half the depth of a binary one, and the
/// four children of a node lie in one or two cache lines).
const ARITY: usize = 4;

/// Marks a vertex that is not in the queue.
const ABSENT: u32 = u32::MAX;

/// The queue: a heap of entries and each vertex's position in it.
#[derive(Debug, Clone)]
pub(super) struct KeyQueue {
    heap: Vec<Entry>,
    /// Heap index of each vertex's entry, [`ABSENT`] when it is not queued.
    pos: Vec<u32>,
}

impl KeyQueue {
    /// An empty queue over `n` vertices.
    pub(super) fn new(n: usize) -> Self {
        Self {
            heap: Vec::new(),
            pos: vec![ABSENT; n],
        }
    }

    /// Vertices queued.
    #[inline]
    pub(super) fn len(&self) -> usize {
        self.heap.len()
    }

    /// The smallest entry.
    #[inline]
    pub(super) fn top(&self) -> Option<Entry> {
        self.heap.first().copied()
    }

    /// The entry of vertex `s`, if queued.
    #[cfg(test)]
    pub(super) fn get(&self, s: usize) -> Option<Entry> {
        match self.pos[s] {
            ABSENT => None,
            i => Some(self.heap[i as usize]),
        }
    }

    /// Queues `e` for its vertex, replacing the vertex's entry if it has one.
    #[inline]
    pub(super) fn set(&mut self, e: Entry) {
        let s = e.vertex();
        match self.pos[s] {
            ABSENT => {
                self.heap.push(e);
                self.sift_up(self.heap.len() - 1);
            }
            i => self.replace_at(i as usize, e),
        }
    }

    /// Takes vertex `s` out of the queue (nothing if it is not queued).
    #[inline]
    pub(super) fn remove(&mut self, s: usize) {
        let i = self.pos[s];
        if i == ABSENT {
            return;
        }
        self.pos[s] = ABSENT;
        let i = i as usize;
        let Some(last) = self.heap.pop() else {
            return;
        };
        if i < self.heap.len() {
            self.replace_at(i, last);
        }
    }

    /// Puts `e` at heap index `i` in place of the entry there and restores the order.
    #[inline]
    fn replace_at(&mut self, i: usize, e: Entry) {
        let old = self.heap[i];
        self.heap[i] = e;
        if e < old {
            self.sift_up(i);
        } else {
            self.sift_down(i);
        }
    }

    /// Heap bytes held.
    pub(super) fn heap_bytes(&self) -> usize {
        self.heap.capacity() * std::mem::size_of::<Entry>()
            + self.pos.capacity() * std::mem::size_of::<u32>()
    }

    /// Moves the entry at `i` up to its place (a hole moves, the entry is written once).
    #[inline]
    fn sift_up(&mut self, mut i: usize) {
        let e = self.heap[i];
        while i > 0 {
            let parent = (i - 1) / ARITY;
            let p = self.heap[parent];
            if e >= p {
                break;
            }
            self.place(i, p);
            i = parent;
        }
        self.place(i, e);
    }

    /// Moves the entry at `i` down to its place.
    #[inline]
    fn sift_down(&mut self, mut i: usize) {
        let e = self.heap[i];
        let n = self.heap.len();
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + ARITY).min(n) {
                if self.heap[c] < self.heap[best] {
                    best = c;
                }
            }
            let b = self.heap[best];
            if b >= e {
                break;
            }
            self.place(i, b);
            i = best;
        }
        self.place(i, e);
    }

    #[inline]
    fn place(&mut self, i: usize, e: Entry) {
        self.heap[i] = e;
        self.pos[e.vertex()] = i as u32;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::Key;
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    proptest! {
        /// Any sequence of sets and removals leaves the queue holding exactly the
        /// model's entries (one per vertex, the last set), its top the smallest.
        #[test]
        fn the_queue_is_a_map_from_vertex_to_entry_with_its_minimum_on_top(
            ops in prop::collection::vec((0usize..40, 0u8..6, any::<bool>()), 0..400),
        ) {
            let mut q = KeyQueue::new(40);
            let mut model: BTreeMap<usize, Entry> = BTreeMap::new();
            for (s, k, remove) in ops {
                if remove {
                    q.remove(s);
                    model.remove(&s);
                } else {
                    // Few distinct keys: ties in k1 resolved by k2, then the vertex.
                    let e = Entry::new(Key(f64::from(k / 2), f64::from(k % 2)), s);
                    q.set(e);
                    model.insert(s, e);
                }
                prop_assert_eq!(q.len(), model.len());
                prop_assert_eq!(q.top(), model.values().min().copied());
                for v in 0..40 {
                    prop_assert_eq!(q.get(v), model.get(&v).copied());
                }
            }
            // Draining by the top gives the model's entries in order.
            let mut drained = Vec::new();
            while let Some(e) = q.top() {
                q.remove(e.vertex());
                drained.push(e);
            }
            let mut want: Vec<Entry> = model.values().copied().collect();
            want.sort();
            prop_assert_eq!(drained, want);
        }
    }
}
