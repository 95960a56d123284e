//! A quick, exact answer to "is the goal cut off?" before a repair's D* Lite search
//! (ours, docs/design.md §6 "A goal cut off by an update").
//!
//! [`ReachScratch::probe`] floods the guidance graph breadth-first from both ends in
//! turn — forward along finite edges from the start, backward along finite edges into
//! the goal region — at most `limit` cells each. One side runs out of cells without
//! meeting the other: the start cannot reach the goal, exactly D* Lite's conclusion
//! (its start's cost-to-go is +∞ iff no finite path exists, which it proves only by
//! raising every settled vertex: ≈ 130 ms at 250k cells), [`Reach::CutOff`]; the two
//! floods meet: [`Reach::Connected`]; both reach `limit`: [`Reach::Unknown`]. Only
//! finiteness of edges is read, never their prices, so the answer does not depend on
//! D* Lite's state. The visited sets are bitsets of the grid (1 bit per cell and
//! side), kept between calls and cleared only where they were set.

use crate::dstar::EdgeCosts;
use terrain::{GridGeometry, Heading};

/// What a bounded two-sided flood found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// No finite path from the start into the goal region.
    CutOff,
    /// A finite path exists.
    Connected,
    /// Both floods reached their cell limit first.
    Unknown,
}

/// One side's flood: visited bits and the FIFO of cells to expand.
#[derive(Debug, Clone, Default)]
struct Flood {
    seen: Vec<u64>,
    queue: Vec<u32>,
    /// Next index of `queue` to expand.
    head: usize,
}

impl Flood {
    fn reset(&mut self, cells: usize) {
        let words = cells.div_ceil(64);
        if self.seen.len() != words {
            self.seen = vec![0; words];
        } else {
            for &c in &self.queue {
                self.seen[c as usize / 64] = 0;
            }
        }
        self.queue.clear();
        self.head = 0;
    }

    #[inline]
    fn has(&self, c: usize) -> bool {
        self.seen[c / 64] & (1 << (c % 64)) != 0
    }

    /// Marks `c`; whether it was new.
    #[inline]
    fn visit(&mut self, c: usize) -> bool {
        let (w, b) = (c / 64, 1u64 << (c % 64));
        if self.seen[w] & b != 0 {
            return false;
        }
        self.seen[w] |= b;
        self.queue.push(c as u32);
        true
    }

    fn exhausted(&self) -> bool {
        self.head == self.queue.len()
    }
}

/// Reusable scratch of [`ReachScratch::probe`] (two bitsets of the grid and two
/// queues of at most `limit` + 8 cells).
#[derive(Debug, Clone, Default)]
pub struct ReachScratch {
    from_start: Flood,
    into_goal: Flood,
}

impl ReachScratch {
    /// Floods from `start` and into `goals` (cell indices of `geo`), `limit` cells
    /// per side at most; see the module docs. Empty `goals`: [`Reach::CutOff`].
    pub fn probe<E: EdgeCosts>(
        &mut self,
        geo: &GridGeometry,
        edges: &E,
        start: usize,
        goals: &[usize],
        limit: usize,
    ) -> Reach {
        let n = geo.len();
        self.from_start.reset(n);
        self.into_goal.reset(n);
        if start >= n {
            return Reach::CutOff;
        }
        for &g in goals.iter().filter(|&&g| g < n) {
            self.into_goal.visit(g);
        }
        if self.into_goal.queue.is_empty() {
            return Reach::CutOff;
        }
        if self.into_goal.has(start) {
            return Reach::Connected;
        }
        self.from_start.visit(start);
        let (w, h) = (i64::from(geo.width), i64::from(geo.height));
        let step = |c: usize, hd: Heading, sign: i64| {
            let (di, dj) = hd.grid_step();
            let i = (c as i64 % w) + sign * i64::from(di);
            let j = (c as i64 / w) + sign * i64::from(dj);
            (i >= 0 && j >= 0 && i < w && j < h).then(|| (j * w + i) as usize)
        };
        let capped = |f: &Flood| f.queue.len() >= limit;
        loop {
            let s_open = !self.from_start.exhausted() && !capped(&self.from_start);
            let g_open = !self.into_goal.exhausted() && !capped(&self.into_goal);
            if self.from_start.exhausted() || self.into_goal.exhausted() {
                return Reach::CutOff;
            }
            if !s_open && !g_open {
                return Reach::Unknown;
            }
            if s_open {
                let u = self.from_start.queue[self.from_start.head] as usize;
                self.from_start.head += 1;
                for hd in Heading::ALL {
                    let Some(v) = step(u, hd, 1) else { continue };
                    if edges.cost(u, hd).is_finite()
                        && self.from_start.visit(v)
                        && self.into_goal.has(v)
                    {
                        return Reach::Connected;
                    }
                }
            }
            if g_open {
                let v = self.into_goal.queue[self.into_goal.head] as usize;
                self.into_goal.head += 1;
                for hd in Heading::ALL {
                    // The predecessor u with u + step(hd) = v, over edge (u, hd).
                    let Some(u) = step(v, hd, -1) else { continue };
                    if edges.cost(u, hd).is_finite()
                        && self.into_goal.visit(u)
                        && self.from_start.has(u)
                    {
                        return Reach::Connected;
                    }
                }
            }
        }
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        [&self.from_start, &self.into_goal]
            .iter()
            .map(|f| f.seen.capacity() * 8 + f.queue.capacity() * 4)
            .sum()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Unit costs everywhere except edges into or out of `walls`.
    struct Walls {
        geo: GridGeometry,
        walls: Vec<bool>,
    }

    impl EdgeCosts for Walls {
        fn cost(&self, u: usize, h: Heading) -> f64 {
            let (di, dj) = h.grid_step();
            let (i, j) = self.geo.cell_of(u);
            let (vi, vj) = (i64::from(i) + i64::from(di), i64::from(j) + i64::from(dj));
            if !self.geo.contains(vi, vj) {
                return f64::INFINITY;
            }
            let v = self.geo.index(vi as u32, vj as u32);
            if self.walls[u] || self.walls[v] {
                f64::INFINITY
            } else {
                1.0
            }
        }
    }

    fn grid(w: u32, h: u32) -> GridGeometry {
        GridGeometry::new(0.0, 0.0, 1.0, w, h).unwrap()
    }

    #[test]
    fn a_walled_pocket_is_cut_off_and_an_open_grid_is_connected() {
        let geo = grid(40, 30);
        let mut walls = vec![false; geo.len()];
        // A closed ring around (30, 20): cells with Chebyshev distance 3.
        for j in 17..=23 {
            for i in 27..=33 {
                if (i as i32 - 30).abs() == 3 || (j as i32 - 20).abs() == 3 {
                    walls[geo.index(i, j)] = true;
                }
            }
        }
        let e = Walls { geo, walls };
        let mut s = ReachScratch::default();
        let goal = [geo.index(30, 20)];
        assert_eq!(
            s.probe(&geo, &e, geo.index(2, 2), &goal, 10_000),
            Reach::CutOff
        );
        // The start inside the ring, the goal outside: cut off from the start's side.
        let out = [geo.index(2, 2)];
        assert_eq!(
            s.probe(&geo, &e, geo.index(30, 20), &out, 10_000),
            Reach::CutOff
        );
        // Reused scratch, no walls: connected.
        let open = Walls {
            geo,
            walls: vec![false; geo.len()],
        };
        assert_eq!(
            s.probe(&geo, &open, geo.index(2, 2), &goal, 10_000),
            Reach::Connected
        );
        // A limit below both components: undecided.
        assert_eq!(
            s.probe(&geo, &open, geo.index(2, 2), &goal, 5),
            Reach::Unknown
        );
        // The start in the goal region.
        assert_eq!(s.probe(&geo, &open, goal[0], &goal, 5), Reach::Connected);
    }
}
