//! D* Lite (Koenig & Likhachev 2002, optimised version with k_m) on the
//! 8-connected grid, searching backwards from the goal (docs/design.md §6).
//!
//! The search is generic over [`EdgeCosts`] so that it can be tested against random
//! edge costs; [`crate::guidance::FieldEdges`] prices edges from a query field.
//! g(s) is the cost-to-go from s to the goal. Cells are settled lazily:
//! [`DStarLite::cost_to_go`] continues the backward search until the asked cell is
//! locally consistent and its key is not above the queue's top key (then, with a
//! consistent heuristic, g(s) is the true cost-to-go: LPA* invariant).
//!
//! After edge-cost changes, [`DStarLite::update_cells`] re-derives rhs of every
//! vertex with an edge touching a changed cell from its successors (the robust form
//! of the paper's edge-update rule: it needs no old edge costs).

use queue::KeyQueue;
use std::cmp::Ordering;
use terrain::{GridGeometry, Heading};

mod queue;

/// Costs of directed grid edges: `cost(u, h)` is the cost of moving from cell `u`
/// to its neighbour in grid direction `h`; `f64::INFINITY` when impassable.
/// Costs must be ≥ `length × min_multiplier()` (for the heuristic to be consistent).
pub trait EdgeCosts {
    /// Cost of the edge from cell index `u` in direction `h` (the neighbour exists).
    fn cost(&self, u: usize, h: Heading) -> f64;
    /// [`EdgeCosts::cost`] for a caller that knows `u`'s column `i` and row `j`
    /// (saves the division; must return the same value).
    #[inline]
    fn cost_ij(&self, u: usize, _i: u32, _j: u32, h: Heading) -> f64 {
        self.cost(u, h)
    }
    /// A lower bound on cost per metre (≥ 0), used to scale the octile heuristic.
    fn min_multiplier(&self) -> f64 {
        1.0
    }
    /// Whether the query was cancelled: checked every [`CANCEL_CHECK_EVERY`]
    /// expansions, so a long backward search stops promptly.
    fn cancelled(&self) -> bool {
        false
    }
}

/// How many vertex expansions pass between two checks of [`EdgeCosts::cancelled`]
/// (a few hundred microseconds of search).
pub const CANCEL_CHECK_EVERY: u64 = 1024;

/// Relative slack of the lazy query's stop test ([`DStarLite::cost_to_go`]): far
/// above the rounding of a sum of thousands of edge costs (≈ 1e-13 relative), far
/// below any real difference of keys.
const KEY_SLACK: f64 = 1e-9;

/// Priority key (k1, k2), ordered lexicographically, then by vertex for determinism.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key(f64, f64);

impl Key {
    fn cmp_total(&self, o: &Key) -> Ordering {
        self.0.total_cmp(&o.0).then(self.1.total_cmp(&o.1))
    }
    fn lt(&self, o: &Key) -> bool {
        self.cmp_total(o) == Ordering::Less
    }
}

/// A queue entry: the key's two components as IEEE-754 bit patterns, then the
/// vertex. Queued keys are never negative or NaN (g, rhs, the heuristic and k_m are
/// ≥ 0 or +∞; `+ 0.0` turns a −0 into +0), and the bit patterns of non-negative
/// doubles order as their values do, so the derived integer order is exactly
/// `Key::cmp_total`'s, then the vertex: the same expansion order, compared as
/// integers (the heap's sift compares ≈ 2 log₂ n times per pop; `total_cmp` on two
/// doubles was the single hottest spot of a 250k-cell plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(u64, u64, u32);

impl Entry {
    #[inline]
    fn new(k: Key, s: usize) -> Self {
        debug_assert!(k.0 >= 0.0 && k.1 >= 0.0, "queued key {k:?}");
        Entry((k.0 + 0.0).to_bits(), (k.1 + 0.0).to_bits(), s as u32)
    }

    #[inline]
    fn key(self) -> Key {
        Key(f64::from_bits(self.0), f64::from_bits(self.1))
    }

    #[inline]
    fn vertex(self) -> usize {
        self.2 as usize
    }
}

/// The search state of one cell: g and rhs, kept together (16 B, aligned: one
/// cache line holds four cells) because every update of a vertex reads both.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Vertex {
    g: f64,
    rhs: f64,
}

impl Vertex {
    const UNSEEN: Self = Self {
        g: f64::INFINITY,
        rhs: f64::INFINITY,
    };
}

/// Why a lazy query could not be answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DStarStop {
    /// The expansion budget ran out before the cell was settled.
    Budget,
    /// The query was cancelled ([`EdgeCosts::cancelled`]).
    Cancelled,
}

/// Incremental D* Lite state over one grid and one goal.
///
/// # Example
///
/// The cost-to-go on a 5 × 3 grid of unit cost per metre, before and after the
/// middle cell is blocked (only the changed cell is notified):
///
/// ```
/// use plannerd::{DStarLite, EdgeCosts};
/// use terrain::{GridGeometry, Heading};
///
/// struct Grid {
///     width: i64,
///     blocked: Vec<bool>,
/// }
///
/// impl EdgeCosts for Grid {
///     fn cost(&self, u: usize, h: Heading) -> f64 {
///         let (di, dj) = h.grid_step();
///         let v = u as i64 + i64::from(dj) * self.width + i64::from(di);
///         if self.blocked[u] || self.blocked[v as usize] {
///             f64::INFINITY
///         } else {
///             f64::from(di * di + dj * dj).sqrt()
///         }
///     }
/// }
///
/// let geometry = GridGeometry::new(0.0, 0.0, 1.0, 5, 3).unwrap();
/// let (start, goal, middle) = (geometry.index(0, 1), geometry.index(4, 1), geometry.index(2, 1));
/// let mut grid = Grid { width: 5, blocked: vec![false; geometry.len()] };
/// let mut dstar = DStarLite::new(&geometry, &[goal], start, &grid);
/// assert_eq!(dstar.cost_to_go(start, &grid, u64::MAX), Ok(4.0));
/// assert_eq!(dstar.next_on_path(start, &grid, u64::MAX), Ok(Some(geometry.index(1, 1))));
///
/// grid.blocked[middle] = true;
/// dstar.update_cells(&[middle as u32], &grid);
/// let detour = dstar.cost_to_go(start, &grid, u64::MAX).unwrap();
/// assert!((detour - (2.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct DStarLite {
    width: i64,
    height: i64,
    /// (column, row) of `start`.
    start_ij: (u32, u32),
    resolution_m: f64,
    goal: usize,
    is_goal: Vec<bool>,
    start: usize,
    k_m: f64,
    /// g and rhs of every cell, in one record per cell.
    v: Vec<Vertex>,
    /// The inconsistent vertices, each at most once, by key.
    queue: KeyQueue,
    h_scale: f64,
    expansions: u64,
}

impl DStarLite {
    /// A search towards the goal region `goals` (cell indices, cost-to-go 0; the first
    /// is the primary goal) from `start`, nothing expanded yet.
    pub fn new<E: EdgeCosts>(
        geometry: &GridGeometry,
        goals: &[usize],
        start: usize,
        edges: &E,
    ) -> Self {
        let n = geometry.len();
        let goal = goals.first().copied().unwrap_or(start);
        let mut s = Self {
            width: i64::from(geometry.width),
            height: i64::from(geometry.height),
            start_ij: geometry.cell_of(start.min(n.saturating_sub(1))),
            resolution_m: f64::from(geometry.resolution_m),
            goal,
            is_goal: vec![false; n],
            start,
            k_m: 0.0,
            v: vec![Vertex::UNSEEN; n],
            queue: KeyQueue::new(n),
            h_scale: edges.min_multiplier().max(0.0),
            expansions: 0,
        };
        for &gc in goals.iter().chain(std::iter::once(&goal)) {
            if gc < n && !s.is_goal[gc] {
                s.is_goal[gc] = true;
                s.v[gc].rhs = 0.0;
                let k = s.key(gc);
                s.push(gc, k);
            }
        }
        s
    }

    /// The primary goal cell index.
    pub fn goal(&self) -> usize {
        self.goal
    }

    /// Whether `cell` belongs to the goal region.
    pub fn is_goal(&self, cell: usize) -> bool {
        self.is_goal[cell]
    }

    /// The current start cell index.
    pub fn start(&self) -> usize {
        self.start
    }

    /// Vertex expansions performed so far (cumulative).
    pub fn expansions(&self) -> u64 {
        self.expansions
    }

    /// The scale of the octile heuristic (cost per metre), fixed at construction from
    /// [`EdgeCosts::min_multiplier`]. Edge costs below length × this scale would make
    /// the heuristic inconsistent: after such a change, build a new search.
    pub fn heuristic_scale(&self) -> f64 {
        self.h_scale
    }

    /// Heap bytes held (per-cell arrays and the queue).
    pub fn heap_bytes(&self) -> usize {
        self.is_goal.capacity()
            + self.v.capacity() * std::mem::size_of::<Vertex>()
            + self.queue.heap_bytes()
    }

    /// Current g of a cell (may be unsettled; use [`Self::cost_to_go`] for a settled value).
    pub fn g_raw(&self, cell: usize) -> f64 {
        self.v[cell].g
    }

    /// (column, row) of a cell index.
    #[inline]
    fn ij(&self, s: usize) -> (u32, u32) {
        let w = self.width as u32;
        let s = s as u32;
        let j = s / w;
        (s - j * w, j)
    }

    /// Octile distance × scale from the start to cell `s` at (i, j) (consistent
    /// heuristic), cost units.
    #[inline]
    fn heuristic_ij(&self, i: u32, j: u32) -> f64 {
        let dx = f64::from(i.abs_diff(self.start_ij.0));
        let dy = f64::from(j.abs_diff(self.start_ij.1));
        let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
        (hi - lo + lo * std::f64::consts::SQRT_2) * self.resolution_m * self.h_scale
    }

    #[inline]
    fn key(&self, s: usize) -> Key {
        let (i, j) = self.ij(s);
        self.key_ij(s, i, j)
    }

    #[inline]
    fn key_ij(&self, s: usize, i: u32, j: u32) -> Key {
        let m = self.v[s].g.min(self.v[s].rhs);
        Key(m + self.heuristic_ij(i, j) + self.k_m, m)
    }

    /// Queues `s` with key `k` (replacing its entry if it is queued).
    #[inline]
    fn push(&mut self, s: usize, k: Key) {
        self.queue.set(Entry::new(k, s));
    }

    /// Takes `s` out of the queue.
    #[inline]
    fn set_closed(&mut self, s: usize) {
        self.queue.remove(s);
    }

    /// Vertices in the queue (each at most once; for memory accounting and tests).
    pub fn queue_len(&self) -> usize {
        self.queue.len()
    }

    /// Top of the queue.
    #[inline]
    fn top(&self) -> Option<(Key, usize)> {
        self.queue.top().map(|e| (e.key(), e.vertex()))
    }

    fn update_vertex(&mut self, s: usize) {
        let (i, j) = self.ij(s);
        self.update_vertex_ij(s, i, j);
    }

    #[inline]
    fn update_vertex_ij(&mut self, s: usize, i: u32, j: u32) {
        if self.v[s].g != self.v[s].rhs {
            let k = self.key_ij(s, i, j);
            self.push(s, k);
        } else {
            self.set_closed(s);
        }
    }

    /// Neighbour of `u` in direction `h`, if inside the grid.
    #[inline]
    pub fn neighbour(&self, u: usize, h: Heading) -> Option<usize> {
        let (i, j) = self.ij(u);
        self.neighbour_ij(u, i, j, h).map(|(v, _, _)| v)
    }

    /// Neighbour of `u` (at column `i`, row `j`) in direction `h` with its column
    /// and row, if inside the grid.
    #[inline]
    fn neighbour_ij(&self, u: usize, i: u32, j: u32, h: Heading) -> Option<(usize, u32, u32)> {
        let (di, dj) = h.grid_step();
        let ni = i64::from(i) + i64::from(di);
        let nj = i64::from(j) + i64::from(dj);
        (ni >= 0 && nj >= 0 && ni < self.width && nj < self.height).then(|| {
            let v = u as i64 + i64::from(di) + i64::from(dj) * self.width;
            (v as usize, ni as u32, nj as u32)
        })
    }

    /// rhs(u) = min over successors s′ of c(u, s′) + g(s′).
    fn best_rhs<E: EdgeCosts>(&self, u: usize, edges: &E) -> f64 {
        let (i, j) = self.ij(u);
        let mut best = f64::INFINITY;
        for h in Heading::ALL {
            if let Some((v, _, _)) = self.neighbour_ij(u, i, j, h) {
                let c = edges.cost_ij(u, i, j, h);
                if c.is_finite() {
                    best = best.min(c + self.v[v].g);
                }
            }
        }
        best
    }

    /// Moves the start to `cell` (k_m += h(old start, new start)).
    pub fn set_start(&mut self, cell: usize) {
        if cell != self.start && cell < self.v.len() {
            // h(old start, new start) with the heuristic measured from the old start.
            let (i, j) = self.ij(cell);
            self.k_m += self.heuristic_ij(i, j);
            self.start = cell;
            self.start_ij = (i, j);
        }
    }

    /// Notifies changed edge costs: every edge with an endpoint in `cells` may have
    /// changed (the field changed at those cells).
    pub fn update_cells<E: EdgeCosts>(&mut self, cells: &[u32], edges: &E) {
        let mut touched: Vec<usize> = Vec::with_capacity(cells.len() * 9);
        for &c in cells {
            let c = c as usize;
            if c >= self.v.len() {
                continue;
            }
            touched.push(c);
            for h in Heading::ALL {
                if let Some(v) = self.neighbour(c, h) {
                    touched.push(v);
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        for u in touched {
            if !self.is_goal[u] {
                self.v[u].rhs = self.best_rhs(u, edges);
            }
            self.update_vertex(u);
        }
    }

    /// Continues the backward search until `target` is settled; returns its g
    /// (∞ when unreachable). `budget` bounds the total expansions counter.
    pub fn cost_to_go<E: EdgeCosts>(
        &mut self,
        target: usize,
        edges: &E,
        budget: u64,
    ) -> Result<f64, DStarStop> {
        while let Some((k_old, u)) = self.top() {
            let k_target = self.key(target);
            // Stop only on a top key clearly above the target's. Keys that tie in
            // exact arithmetic differ by rounding (g is a sum of edge costs, the
            // heuristic one product; on uniform ground the heuristic is exact, so
            // ties are everywhere), and stopping on a top key one rounding error
            // above the target's can leave a changed vertex the target depends on
            // unprocessed: the target then keeps its cost-to-go from before the
            // change (found by the test `lazy_settlement_is_exact_on_uniform_ground_
            // after_walls`). Processing more is always safe.
            let slack = KEY_SLACK * (1.0 + k_target.0.abs());
            if !(k_old.0 <= k_target.0 + slack || self.v[target].rhs != self.v[target].g) {
                break;
            }
            if self.expansions >= budget {
                return Err(DStarStop::Budget);
            }
            if self.expansions % CANCEL_CHECK_EVERY == 0 && edges.cancelled() {
                return Err(DStarStop::Cancelled);
            }
            self.expansions += 1;
            let (ui, uj) = self.ij(u);
            let k_new = self.key_ij(u, ui, uj);
            if k_old.lt(&k_new) {
                self.push(u, k_new);
            } else if self.v[u].g > self.v[u].rhs {
                self.v[u].g = self.v[u].rhs;
                self.set_closed(u);
                let gu = self.v[u].g;
                for h in Heading::ALL {
                    if let Some((s, si, sj)) = self.neighbour_ij(u, ui, uj, h) {
                        if self.is_goal[s] {
                            continue;
                        }
                        let c = edges.cost_ij(s, si, sj, h.opposite());
                        if c.is_finite() && c + gu < self.v[s].rhs {
                            self.v[s].rhs = c + gu;
                            self.update_vertex_ij(s, si, sj);
                        }
                    }
                }
            } else {
                let g_old = self.v[u].g;
                self.v[u].g = f64::INFINITY;
                for h in Heading::ALL {
                    if let Some((s, si, sj)) = self.neighbour_ij(u, ui, uj, h) {
                        if !self.is_goal[s]
                            && self.v[s].rhs == edges.cost_ij(s, si, sj, h.opposite()) + g_old
                        {
                            self.v[s].rhs = self.best_rhs(s, edges);
                        }
                        self.update_vertex_ij(s, si, sj);
                    }
                }
                if !self.is_goal[u] {
                    self.v[u].rhs = self.best_rhs(u, edges);
                }
                self.update_vertex_ij(u, ui, uj);
            }
        }
        // An empty queue means every vertex is locally consistent.
        Ok(self.v[target].g)
    }

    /// The next cell from `u` along the guidance (argmin c(u, s′) + g(s′), ties by
    /// heading order); settles the neighbours first. `None` at a dead end.
    pub fn next_on_path<E: EdgeCosts>(
        &mut self,
        u: usize,
        edges: &E,
        budget: u64,
    ) -> Result<Option<usize>, DStarStop> {
        let mut best: Option<(f64, usize)> = None;
        for h in Heading::ALL {
            if let Some(v) = self.neighbour(u, h) {
                let c = edges.cost(u, h);
                if !c.is_finite() {
                    continue;
                }
                let gv = self.cost_to_go(v, edges, budget)?;
                let t = c + gv;
                if t.is_finite() && best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, v));
                }
            }
        }
        Ok(best.map(|(_, v)| v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integer order of queue entries is the key order (`Key::cmp_total`,
    /// then the vertex) for every kind of key a queue holds: zero, ties in k1,
    /// +∞, subnormal and ordinary values.
    #[test]
    fn entry_order_is_the_key_order() {
        let values = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 4.0,
            1e-300,
            0.2,
            0.200_000_000_000_000_04,
            1.0,
            36.047_518_547_796_94,
            1e300,
            f64::INFINITY,
        ];
        let mut keys = Vec::new();
        for &a in &values {
            for &b in &values {
                for s in [0usize, 7] {
                    keys.push((Key(a, b), s));
                }
            }
        }
        for &(ka, sa) in &keys {
            for &(kb, sb) in &keys {
                // −0 is stored as +0 (keys never hold −0; the sum of non-negative
                // terms is +0).
                let norm = |k: Key| Key(k.0 + 0.0, k.1 + 0.0);
                let want = norm(ka).cmp_total(&norm(kb)).then(sa.cmp(&sb));
                assert_eq!(
                    Entry::new(ka, sa).cmp(&Entry::new(kb, sb)),
                    want,
                    "{ka:?}/{sa} vs {kb:?}/{sb}"
                );
                assert_eq!(Entry::new(ka, sa).key(), norm(ka));
            }
        }
    }
}
