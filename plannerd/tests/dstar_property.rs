//! D* Lite equals a fresh Dijkstra after random edge-cost changes and start moves.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plannerd::{DStarLite, EdgeCosts};
use plannerd::{Reach, ReachScratch};
use proptest::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use terrain::{GridGeometry, Heading};

struct Table {
    w: i64,
    h: i64,
    cost: Vec<[f64; 8]>,
}

impl EdgeCosts for Table {
    fn cost(&self, u: usize, h: Heading) -> f64 {
        self.cost[u][h.index()]
    }
}

impl Table {
    fn neighbour(&self, u: usize, h: Heading) -> Option<usize> {
        let (di, dj) = h.grid_step();
        let i = u as i64 % self.w + i64::from(di);
        let j = u as i64 / self.w + i64::from(dj);
        (i >= 0 && j >= 0 && i < self.w && j < self.h).then(|| (j * self.w + i) as usize)
    }

    fn set(&mut self, u: usize, h: Heading, value: Option<f64>) {
        let len = if h.index() % 2 == 1 {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        self.cost[u][h.index()] = match (self.neighbour(u, h), value) {
            (None, _) | (_, None) => f64::INFINITY,
            (Some(_), Some(m)) => len * m,
        };
    }

    /// Cost-to-go of every cell (Dijkstra from the goal over reversed edges).
    fn dijkstra(&self, goal: usize) -> Vec<f64> {
        let n = self.cost.len();
        let mut d = vec![f64::INFINITY; n];
        d[goal] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Reverse((0u64, goal)));
        let mut done = vec![false; n];
        while let Some(Reverse((_, v))) = heap.pop() {
            if done[v] {
                continue;
            }
            done[v] = true;
            for h in Heading::ALL {
                // Edge u → v where u = v + step(h), direction h.opposite().
                if let Some(u) = self.neighbour(v, h) {
                    let c = self.cost[u][h.opposite().index()];
                    if c.is_finite() && d[v] + c < d[u] {
                        d[u] = d[v] + c;
                        heap.push(Reverse((d[u].to_bits(), u)));
                    }
                }
            }
        }
        d
    }
}

#[derive(Debug, Clone)]
enum Op {
    /// Set every edge touching cell `cell` (out and in) to a new multiplier / ∞.
    Cell(usize, Vec<Option<f64>>),
    /// One directed edge.
    Edge(usize, u8, Option<f64>),
    /// Move the start.
    Start(usize),
}

fn mult() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![3 => (1.0f64..5.0).prop_map(Some), 1 => Just(None)]
}

fn op(n: usize) -> impl Strategy<Value = Op> {
    prop_oneof![
        (0..n, proptest::collection::vec(mult(), 16)).prop_map(|(c, v)| Op::Cell(c, v)),
        (0..n, 0u8..8, mult()).prop_map(|(c, h, m)| Op::Edge(c, h, m)),
        (0..n).prop_map(Op::Start),
    ]
}

/// A `w` × `h` grid of 1 m cells whose edges take the multipliers `mults` in turn.
fn random_table(w: usize, h: usize, mults: &[Option<f64>]) -> (GridGeometry, Table) {
    let n = w * h;
    let geometry = GridGeometry::new(0.0, 0.0, 1.0, w as u32, h as u32).unwrap();
    let mut t = Table {
        w: w as i64,
        h: h as i64,
        cost: vec![[f64::INFINITY; 8]; n],
    };
    for u in 0..n {
        for hh in Heading::ALL {
            t.set(u, hh, mults[(u * 8 + hh.index()) % mults.len()]);
        }
    }
    (geometry, t)
}

/// The cell at fraction `f` ∈ [0, 1) of `n` cells.
fn cell_at(f: f64, n: usize) -> usize {
    ((f * n as f64) as usize).min(n - 1)
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite() && a.signum() == b.signum())
        || (a - b).abs() <= 1e-9 * (1.0 + a.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn dstar_matches_fresh_dijkstra(
        w in 3usize..10,
        h in 3usize..10,
        seed_mults in proptest::collection::vec(mult(), 800),
        goal_frac in 0.0f64..1.0,
        start_frac in 0.0f64..1.0,
        ops in proptest::collection::vec(op(81), 1..25),
        probes in proptest::collection::vec(0usize..81, 3),
    ) {
        let n = w * h;
        let (geometry, mut t) = random_table(w, h, &seed_mults);
        let goal = cell_at(goal_frac, n);
        let mut start = cell_at(start_frac, n);
        let mut d = DStarLite::new(&geometry, &[goal], start, &t);
        let first = d.cost_to_go(start, &t, u64::MAX).unwrap();
        prop_assert!(close(first, t.dijkstra(goal)[start]));
        for o in ops {
            match o {
                Op::Cell(c, v) => {
                    let c = c % n;
                    for hh in Heading::ALL {
                        t.set(c, hh, v[hh.index()]);
                        if let Some(u) = t.neighbour(c, hh) {
                            t.set(u, hh.opposite(), v[8 + hh.index()]);
                        }
                    }
                    d.update_cells(&[c as u32], &t);
                }
                Op::Edge(c, hh, m) => {
                    let c = c % n;
                    t.set(c, Heading::new(hh), m);
                    d.update_cells(&[c as u32], &t);
                }
                Op::Start(s) => {
                    start = s % n;
                    d.set_start(start);
                }
            }
            let truth = t.dijkstra(goal);
            let g = d.cost_to_go(start, &t, u64::MAX).unwrap();
            prop_assert!(close(g, truth[start]), "start {start}: d* {g} vs dijkstra {}", truth[start]);
            // Lazy settlement: any other asked cell is exact too.
            for &p in &probes {
                let p = p % n;
                let gp = d.cost_to_go(p, &t, u64::MAX).unwrap();
                prop_assert!(close(gp, truth[p]), "probe {p}: d* {gp} vs dijkstra {}", truth[p]);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// The repair's reachability probe agrees with Dijkstra on random directed edge
    /// sets (a third of the edges impassable, so pockets are common): `CutOff` exactly
    /// when the start's cost-to-go is +∞ (the limit never binds on these grids), and
    /// with a small limit it never claims more than it knows.
    #[test]
    fn reach_probe_agrees_with_dijkstra(
        w in 3usize..12,
        h in 3usize..12,
        mults in proptest::collection::vec(mult(), 1200),
        goal_frac in 0.0f64..1.0,
        start_frac in 0.0f64..1.0,
        small in 1usize..12,
    ) {
        let n = w * h;
        let (geometry, t) = random_table(w, h, &mults);
        let (goal, start) = (cell_at(goal_frac, n), cell_at(start_frac, n));
        let finite = t.dijkstra(goal)[start].is_finite();
        let mut scratch = ReachScratch::default();
        let full = scratch.probe(&geometry, &t, start, &[goal], n + 1);
        prop_assert_eq!(full, if finite { Reach::Connected } else { Reach::CutOff });
        match scratch.probe(&geometry, &t, start, &[goal], small) {
            Reach::CutOff => prop_assert!(!finite),
            Reach::Connected => prop_assert!(finite),
            Reach::Unknown => {}
        }
    }
}

/// Field updates without any query between them (a retained route) re-key vertices
/// again and again: the queue stays bounded (one entry per queued vertex, so at most
/// one per cell) and the next query is still exact.
#[test]
fn many_updates_without_a_query_keep_the_queue_bounded_and_exact() {
    let (w, h) = (12usize, 10usize);
    let n = w * h;
    let geometry = GridGeometry::new(0.0, 0.0, 1.0, w as u32, h as u32).unwrap();
    let mut t = Table {
        w: w as i64,
        h: h as i64,
        cost: vec![[f64::INFINITY; 8]; n],
    };
    for u in 0..n {
        for hh in Heading::ALL {
            t.set(u, hh, Some(1.0));
        }
    }
    let (goal, start) = (n - 1, 0);
    let mut d = DStarLite::new(&geometry, &[goal], start, &t);
    d.cost_to_go(start, &t, u64::MAX).unwrap();
    let mut most = 0;
    for round in 0..2_000usize {
        let c = (round * 37) % n;
        let m = 1.0 + (round % 7) as f64 * 0.25;
        for hh in Heading::ALL {
            t.set(c, hh, Some(m));
        }
        d.update_cells(&[c as u32], &t);
        most = most.max(d.queue_len());
    }
    assert!(most <= n, "queue grew to {most} entries for {n} cells");
    assert!(
        most > n / 2,
        "the test re-keys most of the grid ({most} queued)"
    );
    let truth = t.dijkstra(goal);
    for p in [start, n / 2, goal] {
        let g = d.cost_to_go(p, &t, u64::MAX).unwrap();
        assert!(
            close(g, truth[p]),
            "cell {p}: d* {g} vs dijkstra {}",
            truth[p]
        );
    }
}

/// A `w` × `h` grid of `res` m cells, every edge priced at its length (multiplier
/// 1, so the octile heuristic is exact along straight and diagonal lines and keys tie
/// up to rounding), but the cells in `blocked`, whose edges are impassable.
fn uniform_table(w: usize, h: usize, res: f64, blocked: &[usize]) -> (GridGeometry, Table) {
    let geometry = GridGeometry::new(0.0, 0.0, res as f32, w as u32, h as u32).unwrap();
    // The edge length in the geometry's own resolution (f32, as the planner's).
    let r = f64::from(geometry.resolution_m);
    let (_, mut t) = random_table(w, h, &[Some(r)]);
    for &c in blocked {
        for hh in Heading::ALL {
            t.set(c, hh, None);
            if let Some(u) = t.neighbour(c, hh) {
                t.set(u, hh.opposite(), None);
            }
        }
    }
    (geometry, t)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    /// Lazy settlement is exact for any asked cell, first asked after a change,
    /// also on uniform ground where the heuristic is exact and the keys of the start
    /// side and of the changed cells tie up to rounding (a 0.2 m grid): the search
    /// must not stop on a top key that exceeds the asked cell's by a rounding error
    /// (it did: a goal walled in by an update kept its old finite cost-to-go at the
    /// repair's start).
    #[test]
    fn lazy_settlement_is_exact_on_uniform_ground_after_walls(
        w in 8usize..30,
        h in 8usize..30,
        goal_frac in 0.0f64..1.0,
        start_frac in 0.0f64..1.0,
        walls in proptest::collection::vec((0.0f64..1.0, 0u8..2, 1usize..12), 0..4),
        ring in 0usize..5,
        asked in proptest::collection::vec(0.0f64..1.0, 1..6),
    ) {
        let n = w * h;
        let goal = cell_at(goal_frac, n);
        let start = cell_at(start_frac, n);
        let (geometry, t0) = uniform_table(w, h, 0.2, &[]);
        let mut d = DStarLite::new(&geometry, &[goal], start, &t0);
        d.cost_to_go(start, &t0, u64::MAX).unwrap();
        // Straight walls, horizontal or vertical, none on the goal.
        let mut blocked = Vec::new();
        for &(at, dir, len) in &walls {
            let c0 = cell_at(at, n);
            let (i0, j0) = (c0 % w, c0 / w);
            for k in 0..len {
                let (i, j) = if dir == 0 { (i0 + k, j0) } else { (i0, j0 + k) };
                if i < w && j < h && j * w + i != goal {
                    blocked.push(j * w + i);
                }
            }
        }
        // A square ring of radius `ring` cells around the goal (0: none).
        if ring > 0 {
            let (gi, gj) = ((goal % w) as i64, (goal / w) as i64);
            let r = ring as i64 + 1;
            for i in gi - r..=gi + r {
                for j in gj - r..=gj + r {
                    let edge = (i - gi).abs() == r || (j - gj).abs() == r;
                    if edge && i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h {
                        blocked.push(j as usize * w + i as usize);
                    }
                }
            }
        }
        let (_, t1) = uniform_table(w, h, 0.2, &blocked);
        let mut changed: Vec<u32> = blocked.iter().map(|&c| c as u32).collect();
        changed.sort_unstable();
        changed.dedup();
        d.update_cells(&changed, &t1);
        let truth = t1.dijkstra(goal);
        for &f in &asked {
            let p = cell_at(f, n);
            let gp = d.cost_to_go(p, &t1, u64::MAX).unwrap();
            prop_assert!(close(gp, truth[p]), "asked {p}: d* {gp} vs dijkstra {}", truth[p]);
        }
        let gs = d.cost_to_go(start, &t1, u64::MAX).unwrap();
        prop_assert!(close(gs, truth[start]), "start {start}: d* {gs} vs dijkstra {}", truth[start]);
    }
}
