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

use super::fine_step::FineSteps;
use crate::check::{self, FineInputs, Segment, SegmentEnds};
use crate::field::CostView;
use crate::lattice::Connector;
use crate::planner::Pose;
use crate::route::{Route, RouteStep};
use std::collections::{HashMap, HashSet};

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
/// longer changes; cleared when the search restarts), and the steps found failing
/// the fine checker on their own.
#[derive(Debug, Clone, Default)]
pub(super) struct PrefixMemo {
    memo: HashMap<u32, Prefix>,
    /// Steps that fail on their own, by `parent state · 8 + primitive index`: no
    /// route through one passes (kept across a restart of the search).
    bad_steps: HashSet<u64>,
    /// Whether some state's path has failed (the search then checks every state it
    /// expands: `lattice::search`).
    failed: bool,
    /// The steps' verdicts ([`FineSteps::alone`]).
    steps: FineSteps,
}

impl PrefixMemo {
    /// Forgets every state (the search's records were cleared); the failing steps
    /// are kept.
    pub(super) fn clear(&mut self) {
        self.memo.clear();
    }

    /// Forgets state `t` (reopened: its path changes).
    pub(super) fn forget(&mut self, t: u32) {
        self.memo.remove(&t);
    }

    /// The step verdicts (shared with the withdrawn route's [`SuffixTable`]).
    pub(super) fn steps(&mut self) -> &mut FineSteps {
        &mut self.steps
    }

    /// Whether some path has failed so far.
    pub(super) fn any_failed(&self) -> bool {
        self.failed
    }

    /// Whether the step of primitive `prim` from state `parent` fails on its own.
    pub(super) fn bad_step(&self, parent: u32, prim: u8) -> bool {
        !self.bad_steps.is_empty() && self.bad_steps.contains(&step_key(parent, prim))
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
                    chain.push((t, p, step));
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
        for (t, p, step) in chain.into_iter().rev() {
            let seg = Segment::Step(&step);
            at = match at {
                Prefix::Fail => Prefix::Fail,
                Prefix::Empty | Prefix::Clear(_) => match self.steps.alone(&step, inp) {
                    None => {
                        self.bad_steps.insert(step_key(p, step.prim));
                        Prefix::Fail
                    }
                    Some(e) => {
                        let ok = match at {
                            Prefix::Clear(end) => check::joins(end, e.begin),
                            _ => check::starts_at(&seg, &e, Some(start), inp),
                        };
                        if ok {
                            Prefix::Clear(e.end)
                        } else {
                            Prefix::Fail
                        }
                    }
                },
            };
            self.memo.insert(t, at);
        }
        self.failed |= at == Prefix::Fail;
        at
    }
}

/// The key of the step of primitive `prim` from state `parent`.
fn step_key(parent: u32, prim: u8) -> u64 {
    u64::from(parent) * 8 + u64::from(prim)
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
    /// The table of `old` on the search's inputs (step verdicts from `steps`).
    pub(super) fn new<F: CostView + ?Sized>(
        old: &Route,
        inp: &FineInputs<'_, F>,
        steps: &mut FineSteps,
    ) -> Self {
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
            let e = steps.alone(&old.steps[k], inp);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::Obstacles;
    use crate::test_map::map;
    use crate::{Planner, PlannerParams};
    use terrain::{Policy, QueryField};

    /// A planner, its field and obstacles, and planned routes rebuilt as the search
    /// builds candidates (no speeds).
    fn fixture() -> (Planner, QueryField, Obstacles, Vec<Route>) {
        let map = map();
        let vehicle = terrain::VehicleParams::default();
        let field = crate::test_map::field(&map, &vehicle);
        let obstacles = Obstacles::from_map(&map);
        let params = PlannerParams {
            shortcut_checks: 0,
            ..PlannerParams::default()
        };
        let mut planner = Planner::new(vehicle, Policy::default(), params, 0.2).unwrap();
        let g = *field.geometry();
        let routes: Vec<Route> = crate::test_map::plan_trips(&mut planner, &field, &obstacles, 3)
            .into_iter()
            .map(|(start, r)| {
                Route::assemble(r.head, r.steps, r.tail, planner.primitive_set(), &g, 0.0)
                    .with_requested_start(start)
            })
            .collect();
        assert!(routes.len() >= 2, "only {} routes", routes.len());
        (planner, field, obstacles, routes)
    }

    fn inputs<'a>(
        p: &'a Planner,
        f: &'a QueryField,
        o: &'a Obstacles,
    ) -> FineInputs<'a, QueryField> {
        FineInputs {
            prims: p.primitive_set(),
            field: f,
            obstacles: o,
            vehicle: p.vehicle(),
            policy: p.policy(),
            spacing_m: p.params().check_spacing_m,
            angle_rad: p.params().check_angle_rad,
        }
    }

    /// The verdict from the segments alone, their joins and the start.
    fn by_segments(r: &Route, inp: &FineInputs<'_, QueryField>) -> bool {
        let mut prev: Option<SegmentEnds> = None;
        for seg in &check::segments(r) {
            let Some(e) = check::segment_alone(seg, inp) else {
                return false;
            };
            let ok = match prev {
                None => check::starts_at(seg, &e, r.requested_start, inp),
                Some(p) => check::joins(p.end, e.begin),
            };
            if !ok {
                return false;
            }
            prev = Some(e);
        }
        true
    }

    #[test]
    fn the_segment_verdicts_are_the_fine_checkers_on_routes_without_speeds() {
        let (p, f, o, routes) = fixture();
        let inp = inputs(&p, &f, &o);
        let post = f.geometry().index(20, 11) as u32;
        let (mut clear, mut failed) = (0, 0);
        for r in &routes {
            let mut variants = vec![r.clone()];
            for k in [0, r.steps.len() / 2, r.steps.len().saturating_sub(1)] {
                if k < r.steps.len() {
                    let mut shifted = r.clone();
                    shifted.steps[k].cell += 1;
                    variants.push(shifted);
                    let mut onto = r.clone();
                    onto.steps[k].cell = post;
                    variants.push(onto);
                }
            }
            let mut moved = r.clone();
            if let Some(s) = moved.requested_start.as_mut() {
                s.x_m += 0.5;
            }
            variants.push(moved);
            for v in &variants {
                let whole = check::fine_clear(v, &inp);
                assert_eq!(by_segments(v, &inp), whole);
                if whole {
                    clear += 1;
                } else {
                    failed += 1;
                }
            }
        }
        assert!(clear >= 2 && failed >= 4, "clear {clear}, failed {failed}");
    }

    #[test]
    fn a_step_failing_alone_is_remembered_and_fails_every_path_below_it() {
        let (p, f, o, routes) = fixture();
        let inp = inputs(&p, &f, &o);
        let r = routes.iter().find(|r| r.steps.len() >= 4).unwrap();
        let start = r.requested_start.unwrap();
        // States 100 + k: the path of k steps (state 100 is the seed).
        let path = |steps: Vec<RouteStep>| {
            move |t: u32| (t > 100).then(|| (t - 1, steps[(t - 101) as usize]))
        };
        let head = |_: u32| r.head.as_ref();
        let n = r.steps.len() as u32;
        let mut memo = PrefixMemo::default();
        let end = memo.prefix(100 + n, path(r.steps.clone()), head, &inp, start);
        assert!(matches!(end, Prefix::Clear(_)), "{end:?}");
        assert!(!memo.any_failed());
        // The third step moved onto a post: it fails alone.
        let mut bad = r.steps.clone();
        bad[2].cell = f.geometry().index(20, 11) as u32;
        let mut memo = PrefixMemo::default();
        assert_eq!(
            memo.prefix(100 + n, path(bad.clone()), head, &inp, start),
            Prefix::Fail
        );
        assert!(memo.any_failed());
        assert!(memo.bad_step(102, bad[2].prim));
        assert!(!memo.bad_step(101, bad[1].prim));
        assert!(matches!(
            memo.prefix(102, path(bad.clone()), head, &inp, start),
            Prefix::Clear(_)
        ));
        assert_eq!(verdict(Prefix::Fail, Then::Nothing), Some(false));
        // A reopened state is forgotten and judged again on its new path.
        assert_eq!(
            memo.prefix(103, path(r.steps.clone()), head, &inp, start),
            Prefix::Fail
        );
        memo.forget(103);
        assert!(matches!(
            memo.prefix(103, path(r.steps.clone()), head, &inp, start),
            Prefix::Clear(_)
        ));
    }
}
