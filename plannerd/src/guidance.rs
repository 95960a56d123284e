//! Grid guidance (docs/design.md §6): D* Lite edge prices from the query field and the
//! guidance path Π_g (its distance for the w_g term of Eq. 4: `crate::path_distance`).

use crate::dstar::{DStarLite, DStarStop, EdgeCosts};
use crate::field::CostView;
use terrain::Heading;
use terrain::QueryField;

/// Edge prices of docs/design.md §6 read from a query field: the edge c → c′ in grid
/// direction h costs its length × mean(K(c), K(c′)) at the cheaper admissible choice
/// of forward (heading h at both ends) and reverse (heading h + 4, × 1.25); ∞ when
/// neither is admissible.
#[derive(Debug, Clone, Copy)]
pub struct FieldEdges<'a, F: ?Sized = QueryField> {
    field: &'a F,
    width: i64,
    height: i64,
    resolution_m: f64,
    reverse_multiplier: f64,
}

impl<'a, F: CostView + ?Sized> FieldEdges<'a, F> {
    /// Edges over `field` with the given reverse multiplier (1.25 in the paper).
    pub fn new(field: &'a F, reverse_multiplier: f64) -> Self {
        let g = field.geometry();
        Self {
            field,
            width: i64::from(g.width),
            height: i64::from(g.height),
            resolution_m: f64::from(g.resolution_m),
            reverse_multiplier,
        }
    }
}

impl<F: CostView + ?Sized> EdgeCosts for FieldEdges<'_, F> {
    #[inline]
    fn cost(&self, u: usize, h: Heading) -> f64 {
        let (di, dj) = h.grid_step();
        let i = u as i64 % self.width + i64::from(di);
        let j = u as i64 / self.width + i64::from(dj);
        if !(i >= 0 && j >= 0 && i < self.width && j < self.height) {
            return f64::INFINITY;
        }
        let v = (j * self.width + i) as usize;
        let len = if di != 0 && dj != 0 {
            self.resolution_m * std::f64::consts::SQRT_2
        } else {
            self.resolution_m
        };
        let mean = |hh: Heading| match (self.field.k(u, hh), self.field.k(v, hh)) {
            (Some(a), Some(b)) => 0.5 * (f64::from(a) + f64::from(b)),
            _ => f64::INFINITY,
        };
        let fwd = mean(h);
        let rev = mean(h.opposite()) * self.reverse_multiplier;
        len * fwd.min(rev)
    }

    fn min_multiplier(&self) -> f64 {
        // K = 1 + non-negative terms, and the reverse multiplier is ≥ 1.
        1.0
    }
}

/// The guidance path Π_g (cell indices from cell `start` to the goal) by following
/// settled g-values; `None` when the goal is unreachable. At most `max_cells` cells.
/// `start` need not be the graph's own start
/// (its heuristic's focus, see [`crate::lattice::search::seed_focus`]): the
/// settled cost-to-go is exact for any cell, only the expansion order differs.
pub(crate) fn guidance_path_from<E: EdgeCosts>(
    dstar: &mut DStarLite,
    start: usize,
    edges: &E,
    budget: u64,
    max_cells: usize,
) -> Result<Option<Vec<usize>>, DStarStop> {
    if !dstar.cost_to_go(start, edges, budget)?.is_finite() {
        return Ok(None);
    }
    let mut path = vec![start];
    let mut u = start;
    while !dstar.is_goal(u) && path.len() < max_cells {
        match dstar.next_on_path(u, edges, budget)? {
            Some(v) => {
                path.push(v);
                u = v;
            }
            None => return Ok(None),
        }
    }
    Ok(dstar.is_goal(u).then_some(path))
}

/// Edge costs that also report a cancel flag, so that the backward search of
/// [`guidance_path_from`] stops when a new goal or SIGTERM cancels the query.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cancellable<'a, E> {
    /// The edge costs.
    pub edges: &'a E,
    /// Raised by the caller to cancel.
    pub cancel: &'a std::sync::atomic::AtomicBool,
}

impl<E: EdgeCosts> EdgeCosts for Cancellable<'_, E> {
    fn cost(&self, u: usize, h: terrain::Heading) -> f64 {
        self.edges.cost(u, h)
    }
    fn cost_ij(&self, u: usize, i: u32, j: u32, h: terrain::Heading) -> f64 {
        self.edges.cost_ij(u, i, j, h)
    }
    fn min_multiplier(&self) -> f64 {
        self.edges.min_multiplier()
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// The goal region: the cell containing the goal first, then every cell whose
/// centre lies within `tolerance_m` of it.
pub fn goal_cells(
    geometry: &terrain::GridGeometry,
    goal_xy_m: (f64, f64),
    tolerance_m: f64,
) -> Vec<usize> {
    let Some((gi, gj)) = geometry.cell_at(goal_xy_m.0, goal_xy_m.1) else {
        return Vec::new();
    };
    let mut v = vec![geometry.index(gi, gj)];
    let r = f64::from(geometry.resolution_m);
    let reach = (tolerance_m / r).ceil() as i64 + 1;
    for j in i64::from(gj) - reach..=i64::from(gj) + reach {
        for i in i64::from(gi) - reach..=i64::from(gi) + reach {
            if !geometry.contains(i, j) || (i, j) == (i64::from(gi), i64::from(gj)) {
                continue;
            }
            let (x, y) = geometry.cell_center(i as u32, j as u32);
            if (x - goal_xy_m.0).hypot(y - goal_xy_m.1) <= tolerance_m {
                v.push(geometry.index(i as u32, j as u32));
            }
        }
    }
    v
}

/// The edge prices of [`FieldEdges`], read from a compact copy of the field's K per
/// cell and heading (f32, +∞ where inadmissible: 32 bytes per cell, the only field
/// data the D* Lite inner loops touch), so an edge costs four loads from one small
/// array instead of four reads into 288-byte field cells. Kept current by
/// [`EdgeTable::update`] with the changed cells of each field update. Prices are
/// bit-identical to [`FieldEdges`] (same f32 K, same f64 arithmetic).
///
/// [`EdgeCosts::min_multiplier`] is the smallest admissible K of the field (ours,
/// docs/decisions.md): every edge costs at least its length × that K (the reverse
/// multiplier is ≥ 1), so the octile heuristic scaled by it stays consistent and D*
/// Lite settles the same exact cost-to-go with far fewer expansions on maps whose
/// cheapest ground costs more than K = 1 (e.g. dirt under policy A: K ≥ 1.48). An
/// update can only lower it; a planner whose D* Lite was built with a larger scale
/// rebuilds the graph ([`DStarLite::heuristic_scale`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeTable {
    width: i64,
    height: i64,
    resolution_m: f64,
    reverse_multiplier: f64,
    k: Vec<[f32; 8]>,
    min_k: f32,
    scaled: bool,
}

/// Smallest finite value of a row (+∞ if none).
fn row_min(row: &[f32; 8]) -> f32 {
    row.iter().copied().fold(f32::INFINITY, f32::min)
}

impl EdgeTable {
    /// Tabulates every cell of `field`: its K rows are copied, unless the field
    /// keeps them as one table ([`CostView::k_rows`]), which is then read in place
    /// through [`EdgeTable::priced`].
    pub fn from_field<F: CostView + ?Sized>(field: &F, reverse_multiplier: f64) -> Self {
        let g = field.geometry();
        let k: Vec<[f32; 8]> = if field.k_rows().is_some() {
            Vec::new()
        } else {
            (0..g.len()).map(|c| field.k_row(c)).collect()
        };
        let rows = field.k_rows().unwrap_or(&k);
        let min_k = rows.iter().map(row_min).fold(f32::INFINITY, f32::min);
        Self {
            width: i64::from(g.width),
            height: i64::from(g.height),
            resolution_m: f64::from(g.resolution_m),
            reverse_multiplier,
            k,
            min_k,
            scaled: true,
        }
    }

    /// The same table whose [`EdgeCosts::min_multiplier`] is the smallest K
    /// (`scaled`, the default) or 1 (the unscaled heuristic).
    pub fn with_scaled_heuristic(mut self, scaled: bool) -> Self {
        self.scaled = scaled;
        self
    }

    /// Whether the table was built for a grid of `field`'s size and the same kind of
    /// store (own rows, or the field's rows read in place).
    pub fn fits<F: CostView + ?Sized>(&self, field: &F) -> bool {
        let g = field.geometry();
        self.width == i64::from(g.width)
            && self.height == i64::from(g.height)
            && self.resolution_m == f64::from(g.resolution_m)
            && self.k.is_empty() == field.k_rows().is_some_and(|r| r.len() == g.len())
    }

    /// Re-reads the K of `cells` from the updated `field` (every edge with an
    /// endpoint there is re-priced).
    pub fn update<F: CostView + ?Sized>(&mut self, field: &F, cells: &[u32]) {
        let n = field.geometry().len();
        for &c in cells {
            let c = c as usize;
            if c >= n {
                continue;
            }
            let row = field.k_row(c);
            self.min_k = self.min_k.min(row_min(&row));
            if let Some(slot) = self.k.get_mut(c) {
                *slot = row;
            }
        }
    }

    /// The edge prices over `field`: the field's own K rows when it keeps them
    /// (the table was built from it, [`EdgeTable::fits`]), else the table's copy.
    pub fn priced<'a, F: CostView + ?Sized>(&'a self, field: &'a F) -> PricedEdges<'a> {
        let n = (self.width * self.height) as usize;
        let rows = match field.k_rows() {
            Some(r) if self.k.is_empty() && r.len() == n => r,
            _ => &self.k,
        };
        PricedEdges { table: self, rows }
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.k.capacity() * std::mem::size_of::<[f32; 8]>()
    }
}

/// An [`EdgeTable`] priced over the K rows it reads (its own, or its field's).
#[derive(Debug, Clone, Copy)]
pub struct PricedEdges<'a> {
    table: &'a EdgeTable,
    rows: &'a [[f32; 8]],
}

impl EdgeTable {
    /// The edge price from `u` at column `i`, row `j` in direction `h` over `rows`
    /// (+∞ for a cell the rows do not hold: a table without its own rows priced
    /// by itself has no edges).
    #[inline]
    fn price(&self, rows: &[[f32; 8]], u: usize, i: i64, j: i64, h: Heading) -> f64 {
        let (di, dj) = h.grid_step();
        let (ni, nj) = (i + i64::from(di), j + i64::from(dj));
        if !(ni >= 0 && nj >= 0 && ni < self.width && nj < self.height) {
            return f64::INFINITY;
        }
        let v = (u as i64 + i64::from(di) + i64::from(dj) * self.width) as usize;
        let len = if di != 0 && dj != 0 {
            self.resolution_m * std::f64::consts::SQRT_2
        } else {
            self.resolution_m
        };
        let (Some(ku), Some(kv)) = (rows.get(u), rows.get(v)) else {
            return f64::INFINITY;
        };
        // Same arithmetic as `FieldEdges::cost` (∞ + x stays ∞ for inadmissible K).
        let mean = |hh: Heading| 0.5 * (f64::from(ku[hh.index()]) + f64::from(kv[hh.index()]));
        let fwd = mean(h);
        let rev = mean(h.opposite()) * self.reverse_multiplier;
        len * fwd.min(rev)
    }
}

impl EdgeCosts for PricedEdges<'_> {
    #[inline]
    fn cost(&self, u: usize, h: Heading) -> f64 {
        let t = self.table;
        t.price(self.rows, u, u as i64 % t.width, u as i64 / t.width, h)
    }

    #[inline]
    fn cost_ij(&self, u: usize, i: u32, j: u32, h: Heading) -> f64 {
        self.table
            .price(self.rows, u, i64::from(i), i64::from(j), h)
    }

    fn min_multiplier(&self) -> f64 {
        self.table.min_multiplier()
    }
}

impl EdgeCosts for EdgeTable {
    #[inline]
    fn cost(&self, u: usize, h: Heading) -> f64 {
        self.price(&self.k, u, u as i64 % self.width, u as i64 / self.width, h)
    }

    #[inline]
    fn cost_ij(&self, u: usize, i: u32, j: u32, h: Heading) -> f64 {
        self.price(&self.k, u, i64::from(i), i64::from(j), h)
    }

    fn min_multiplier(&self) -> f64 {
        EdgeTable::min_multiplier(self)
    }
}

impl EdgeTable {
    /// The smallest admissible K (the heuristic scale; 1 when unscaled or none).
    pub fn min_multiplier(&self) -> f64 {
        if self.scaled && self.min_k.is_finite() {
            f64::from(self.min_k).max(0.0)
        } else {
            // Unscaled, or no admissible pair (every edge ∞: any scale is consistent).
            1.0
        }
    }
}
