//! The lattice search's candidate checks, one segment at a time (docs/design.md §6,
//! ours: "Candidates").
//!
//! A candidate route carries no speeds (`Route::assemble` leaves them at 0; the
//! profile is applied to the accepted route), so the fine checker's verdict on it is
//! the conjunction of checks of one segment each (`check::segment_alone`), the joins
//! between consecutive segments and the start at the requested pose. The search
//! memoises, per closed state, that verdict on its path (start connection and
//! steps) and the path's end pose; a candidate — a state's path, then a final
//! connection or the withdrawn route's steps from a join on — then costs the new
//! segments, not a walk of the whole route. A candidate found clear is assembled
//! and passes the whole-route fine checker before it is accepted.

use crate::check::{self, FineInputs, Segment, SegmentEnds};
use crate::field::CostView;
use crate::lattice::Connector;
use crate::planner::Pose;
use crate::route::{Route, RouteStep};
use std::collections::HashMap;

/// A body pose (x, y, ψ).
type Pose3 = (f64, f64, f64);

/// The fine checker's verdict on the path to a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Prefix {
    /// No segment: the state is the start state itself.
    Empty,
    /// Every segment passes; the path ends at this pose.
    Clear(Pose3),
    /// Some segment, join or the start fails.
    Fail,
}

/// What follows a candidate's path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Then {
    /// Nothing: the candidate is the path itself.
    Nothing,
    /// Segments that pass on their own and join one another, beginning at this pose;
    /// `None`: they do not.
    Chain(Option<Pose3>),
}

impl Then {
    /// One connection as the continuation.
    pub(super) fn connection<F: CostView + ?Sized>(c: &Connector, inp: &FineInputs<'_, F>) -> Self {
        Then::Chain(check::segment_alone(&Segment::Connection(c), inp).map(|e| e.begin))
    }
}

/// The fine checker's verdict on the candidate `prefix` then `then`; `None` when it
/// cannot be told without the whole route (an empty path: the continuation's first
/// segment is then the route's first, checked against the requested start).
pub(super) fn verdict(prefix: Prefix, then: Then) -> Option<bool> {
    match (prefix, then) {
        (Prefix::Fail, _) | (_, Then::Chain(None)) => Some(false),
        (Prefix::Empty, _) => None,
        (Prefix::Clear(_), Then::Nothing) => Some(true),
        (Prefix::Clear(end), Then::Chain(Some(begin))) => Some(check::joins(end, begin)),
    }
}

/// The memoised [`Prefix`] of the search's closed states (a closed state's parent no
/// longer changes; cleared when the search restarts).
#[derive(Debug, Clone, Default)]
pub(super) struct PrefixMemo {
    memo: HashMap<u32, Prefix>,
}

impl PrefixMemo {
    /// Forgets every state (the search's records were cleared).
    pub(super) fn clear(&mut self) {
        self.memo.clear();
    }

    /// The [`Prefix`] of closed state `s`, whose path is found through `parent`
    /// (`None` for a seed; else the parent state and the step from it) and `head`
    /// (a seed's start connection), for a route requested from `start`.
    pub(super) fn prefix<'c, F: CostView + ?Sized>(
        &mut self,
        s: u32,
        parent: impl Fn(u32) -> Option<(u32, RouteStep)>,
        head: impl Fn(u32) -> Option<&'c Connector>,
        inp: &FineInputs<'_, F>,
        start: Pose,
    ) -> Prefix {
        let mut chain = Vec::new();
        let mut t = s;
        let mut at = loop {
            if let Some(&p) = self.memo.get(&t) {
                break p;
            }
            match parent(t) {
                Some((p, step)) => {
                    chain.push((t, step));
                    t = p;
                }
                None => {
                    let root = match head(t) {
                        None => Prefix::Empty,
                        Some(c) => first(&Segment::Connection(c), inp, start),
                    };
                    self.memo.insert(t, root);
                    break root;
                }
            }
        };
        for (t, step) in chain.into_iter().rev() {
            let seg = Segment::Step(&step);
            at = match at {
                Prefix::Fail => Prefix::Fail,
                Prefix::Empty => first(&seg, inp, start),
                Prefix::Clear(end) => match check::segment_alone(&seg, inp) {
                    Some(e) if check::joins(end, e.begin) => Prefix::Clear(e.end),
                    _ => Prefix::Fail,
                },
            };
            self.memo.insert(t, at);
        }
        at
    }
}

/// The [`Prefix`] of a path whose only segment is `seg`.
fn first<F: CostView + ?Sized>(seg: &Segment<'_>, inp: &FineInputs<'_, F>, start: Pose) -> Prefix {
    match check::segment_alone(seg, inp) {
        Some(e) if check::starts_at(seg, &e, Some(start), inp) => Prefix::Clear(e.end),
        _ => Prefix::Fail,
    }
}

/// For each step k of a withdrawn route (k = `steps.len()`: the final connection),
/// where the route from step k on begins when all its segments pass on their own and
/// join one another (`None` otherwise; for k = `steps.len()` without a final
/// connection, nothing follows: see [`SuffixTable::then`]).
#[derive(Debug, Clone, Default)]
pub(super) struct SuffixTable {
    begin: Vec<Option<Pose3>>,
    has_tail: bool,
}

impl SuffixTable {
    /// The table of `old` on the search's inputs.
    pub(super) fn new<F: CostView + ?Sized>(old: &Route, inp: &FineInputs<'_, F>) -> Self {
        let n = old.steps.len();
        let mut begin = vec![None; n + 1];
        // The begin pose of the (passing) rest from k + 1 on; `None` at the end.
        let mut next: Option<Option<SegmentEnds>> = None;
        if let Some(c) = &old.tail {
            let e = check::segment_alone(&Segment::Connection(c), inp);
            begin[n] = e.map(|e| e.begin);
            next = Some(e);
        }
        for k in (0..n).rev() {
            let e = check::segment_alone(&Segment::Step(&old.steps[k]), inp);
            let ok = match (e, next) {
                (None, _) | (_, Some(None)) => None,
                (Some(e), None) => Some(e),
                (Some(e), Some(Some(nx))) => check::joins(e.end, nx.begin).then_some(e),
            };
            begin[k] = ok.map(|e| e.begin);
            next = Some(ok);
        }
        Self {
            begin,
            has_tail: old.tail.is_some(),
        }
    }

    /// The continuation of a join at step `k`.
    pub(super) fn then(&self, k: usize) -> Then {
        if k + 1 == self.begin.len() && !self.has_tail {
            return Then::Nothing;
        }
        Then::Chain(self.begin.get(k).copied().flatten())
    }
}
