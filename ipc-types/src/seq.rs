//! Sequence tracking on the consumer side: detects lost samples (gaps), late joins
//! and publisher restarts from the `seq` field and the sample's origin.

/// What one received `seq` means for the consumer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqEvent {
    /// The expected next sample: apply it.
    InOrder,
    /// Already reflected (e.g. a sample still queued when a snapshot was taken, or a
    /// history redelivery): skip it.
    Stale {
        /// The newest `seq` already reflected.
        last: u64,
        /// The `seq` received.
        got: u64,
    },
    /// The first sample seen from an unknown state does not start at 1: the consumer
    /// joined late and must resync from a snapshot.
    LateJoin {
        /// The `seq` received.
        got: u64,
    },
    /// Samples between `expected` and `got` were lost: resync.
    Gap {
        /// The `seq` that was expected.
        expected: u64,
        /// The `seq` received.
        got: u64,
    },
    /// A new publisher (another origin) took over, or the sequence restarted at 1:
    /// the consumer's state belongs to an old stream; resync (or reset on NEW_MAP).
    Restart {
        /// The `seq` received.
        got: u64,
    },
}

impl SeqEvent {
    /// Whether the sample may be applied on top of the current state.
    pub fn is_in_order(&self) -> bool {
        matches!(self, SeqEvent::InOrder)
    }

    /// Whether the consumer must resynchronise (late join, gap or restart).
    pub fn needs_resync(&self) -> bool {
        matches!(
            self,
            SeqEvent::LateJoin { .. } | SeqEvent::Gap { .. } | SeqEvent::Restart { .. }
        )
    }
}

/// Tracks the `seq` of one stream (docs/design.md §8: per publisher, +1 per sample, from 1).
///
/// `observe` classifies every received sample and then takes it as the newest
/// position (whatever the classification, except [`SeqEvent::Stale`]). After a
/// snapshot that reflects `seq` S, call [`SeqTracker::resync_to`] with S: queued
/// samples up to S are then reported stale and S + 1 is in order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SeqTracker {
    last: Option<u64>,
    origin: Option<u128>,
    gaps: u64,
    lost: u64,
    restarts: u64,
}

impl SeqTracker {
    /// A tracker that has seen nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Classifies sample `seq` from publisher `origin` (e.g.
    /// `sample.origin().value()`) and advances the position.
    pub fn observe(&mut self, origin: u128, seq: u64) -> SeqEvent {
        let event = match (self.last, self.origin) {
            (None, _) => {
                if seq == 1 {
                    SeqEvent::InOrder
                } else {
                    SeqEvent::LateJoin { got: seq }
                }
            }
            (Some(_), Some(known)) if known != origin => SeqEvent::Restart { got: seq },
            (Some(last), _) => {
                let expected = last.saturating_add(1);
                if seq == expected {
                    SeqEvent::InOrder
                } else if seq > expected {
                    SeqEvent::Gap { expected, got: seq }
                } else if seq == 1 && self.origin.is_some() {
                    SeqEvent::Restart { got: seq }
                } else {
                    SeqEvent::Stale { last, got: seq }
                }
            }
        };
        match event {
            SeqEvent::Stale { .. } => {
                self.origin = Some(origin);
            }
            SeqEvent::Gap { expected, got } => {
                self.gaps += 1;
                self.lost += got - expected;
                self.advance(origin, seq);
            }
            SeqEvent::Restart { .. } => {
                self.restarts += 1;
                self.advance(origin, seq);
            }
            SeqEvent::InOrder | SeqEvent::LateJoin { .. } => self.advance(origin, seq),
        }
        event
    }

    fn advance(&mut self, origin: u128, seq: u64) {
        self.last = Some(seq);
        self.origin = Some(origin);
    }

    /// After applying a snapshot that reflects `seq` (0 = nothing yet): samples up to
    /// `seq` from the known publisher are stale, `seq + 1` is next. The publisher
    /// origin is kept (it is the one whose sample triggered the resync), so a new
    /// publisher starting again at 1 is still reported as a restart; with no origin
    /// known yet, it is learnt from the next sample.
    pub fn resync_to(&mut self, seq: u64) {
        self.last = Some(seq);
    }

    /// Forgets everything (the next sample is judged as a first sample).
    pub fn reset(&mut self) {
        self.last = None;
        self.origin = None;
    }

    /// The newest `seq` taken, if any.
    pub fn last(&self) -> Option<u64> {
        self.last
    }

    /// Number of gaps seen so far.
    pub fn gaps(&self) -> u64 {
        self.gaps
    }

    /// Number of samples known to be lost in gaps.
    pub fn lost(&self) -> u64 {
        self.lost
    }

    /// Number of restarts (new publisher or sequence back at 1) seen so far.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
}

/// Produces the publisher side of the sequence: 1, 2, 3, …
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SeqCounter {
    last: u64,
}

impl SeqCounter {
    /// A counter whose first [`SeqCounter::next_seq`] is 1.
    pub fn new() -> Self {
        Self::default()
    }

    /// The next sequence number (1 on the first call).
    pub fn next_seq(&mut self) -> u64 {
        self.last = self.last.saturating_add(1);
        self.last
    }

    /// The last number handed out (0 before the first).
    pub fn last(&self) -> u64 {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: u128 = 7;
    const B: u128 = 9;

    #[test]
    fn in_order_stream_from_one() {
        let mut t = SeqTracker::new();
        for s in 1..=5 {
            assert_eq!(t.observe(A, s), SeqEvent::InOrder);
        }
        assert_eq!(t.last(), Some(5));
        assert_eq!(t.gaps(), 0);
    }

    #[test]
    fn late_join_when_first_seq_is_not_one() {
        let mut t = SeqTracker::new();
        assert_eq!(t.observe(A, 4), SeqEvent::LateJoin { got: 4 });
        assert!(!t.observe(A, 4).needs_resync());
        assert_eq!(t.observe(A, 5), SeqEvent::InOrder);
    }

    #[test]
    fn gap_counts_lost_samples() {
        let mut t = SeqTracker::new();
        t.observe(A, 1);
        t.observe(A, 2);
        let e = t.observe(A, 6);
        assert_eq!(
            e,
            SeqEvent::Gap {
                expected: 3,
                got: 6
            }
        );
        assert!(e.needs_resync());
        assert_eq!(t.lost(), 3);
        assert_eq!(t.gaps(), 1);
        assert_eq!(t.observe(A, 7), SeqEvent::InOrder);
    }

    #[test]
    fn restart_on_new_origin_or_back_to_one() {
        let mut t = SeqTracker::new();
        t.observe(A, 1);
        t.observe(A, 2);
        assert_eq!(t.observe(B, 1), SeqEvent::Restart { got: 1 });
        assert_eq!(t.observe(B, 2), SeqEvent::InOrder);
        assert_eq!(t.observe(B, 1), SeqEvent::Restart { got: 1 });
        assert_eq!(t.restarts(), 2);
    }

    #[test]
    fn resync_marks_queued_samples_stale() {
        let mut t = SeqTracker::new();
        t.observe(A, 1);
        assert!(t.observe(A, 5).needs_resync());
        // Snapshot reflects seq 8; samples 6..=8 were still queued.
        t.resync_to(8);
        for s in 6..=8 {
            assert_eq!(t.observe(A, s), SeqEvent::Stale { last: 8, got: s });
        }
        assert_eq!(t.observe(A, 9), SeqEvent::InOrder);
        assert!(t.observe(A, 11).needs_resync());
    }

    #[test]
    fn resync_then_new_publisher_after_snapshot() {
        let mut t = SeqTracker::new();
        t.resync_to(0);
        assert_eq!(t.observe(B, 1), SeqEvent::InOrder);
        t.resync_to(10);
        assert_eq!(t.observe(B, 11), SeqEvent::InOrder);
        // A publisher restart after a resync starts at 1 again: not stale.
        t.resync_to(18);
        assert_eq!(t.observe(A, 1), SeqEvent::Restart { got: 1 });
        assert_eq!(t.observe(A, 2), SeqEvent::InOrder);
    }

    /// docs/ipc.md §5.2: the rules apply in their listed order, and a snapshot does
    /// not change the known publisher id.
    #[test]
    fn rule_order_and_publisher_id_across_a_resync() {
        // Publisher id known: a queued seq 1 after a resync is a restart (rule 5
        // before rule 6), not stale.
        let mut t = SeqTracker::new();
        assert_eq!(t.observe(A, 4), SeqEvent::LateJoin { got: 4 });
        t.resync_to(9);
        assert_eq!(t.observe(A, 1), SeqEvent::Restart { got: 1 });
        assert_eq!(t.observe(A, 2), SeqEvent::InOrder);
        // No publisher id known (snapshot before any sample): seq 1 is stale, and
        // its id is learnt from it.
        let mut t = SeqTracker::new();
        t.resync_to(9);
        assert_eq!(t.observe(A, 1), SeqEvent::Stale { last: 9, got: 1 });
        assert_eq!(
            t.observe(B, 10),
            SeqEvent::Restart { got: 10 },
            "A was learnt"
        );
        // The id kept after a snapshot is the one of the sample that caused it.
        let mut t = SeqTracker::new();
        t.observe(A, 1);
        assert!(t.observe(A, 5).needs_resync());
        t.resync_to(7);
        assert_eq!(t.observe(A, 8), SeqEvent::InOrder);
        t.resync_to(20);
        assert_eq!(t.observe(B, 21), SeqEvent::Restart { got: 21 });
        // A new publisher is a restart even with the expected seq (rule 2 before 3).
        let mut t = SeqTracker::new();
        t.observe(A, 1);
        assert_eq!(t.observe(B, 2), SeqEvent::Restart { got: 2 });
        // After a "no map yet" snapshot (resync to 0) seq 1 is simply next.
        let mut t = SeqTracker::new();
        t.resync_to(0);
        assert_eq!(t.observe(A, 1), SeqEvent::InOrder, "resync to 0: 1 is next");
    }

    #[test]
    fn counter_starts_at_one() {
        let mut c = SeqCounter::new();
        assert_eq!(c.last(), 0);
        assert_eq!(c.next_seq(), 1);
        assert_eq!(c.next_seq(), 2);
        assert_eq!(c.last(), 2);
    }
}
