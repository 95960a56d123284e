//! Grid guidance (docs/design.md §6): D* Lite edge prices from the query field, the guidance
//! path Π_g and its distance field for the w_g term of Eq. 4.

use crate::dstar::{DStarLite, DStarStop, EdgeCosts};
use crate::edt;
use costd::QueryField;
use mapper::Heading;

/// Reverse travel multiplier m(reverse) of Eq. 4.
pub const REVERSE_MULTIPLIER: f64 = 1.25;

/// Edge prices of docs/design.md §6 read from a query field: the edge c → c′ in grid
/// direction h costs its length × mean(K(c), K(c′)) at the cheaper admissible choice
/// of forward (heading h at both ends) and reverse (heading h + 4, × 1.25); ∞ when
/// neither is admissible.
#[derive(Debug, Clone, Copy)]
pub struct FieldEdges<'a> {
    field: &'a QueryField,
    width: i64,
    height: i64,
    resolution_m: f64,
    reverse_multiplier: f64,
}

impl<'a> FieldEdges<'a> {
    /// Edges over `field` with the given reverse multiplier (1.25 in the paper).
    pub fn new(field: &'a QueryField, reverse_multiplier: f64) -> Self {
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

impl EdgeCosts for FieldEdges<'_> {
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

/// The guidance path Π_g (cell indices from start to goal) by following settled
/// g-values; `None` when the goal is unreachable. At most `max_cells` cells.
pub fn guidance_path<E: EdgeCosts>(
    dstar: &mut DStarLite,
    edges: &E,
    budget: u64,
    max_cells: usize,
) -> Result<Option<Vec<usize>>, DStarStop> {
    let start = dstar.start();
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
/// [`guidance_path`] stops when a new goal or SIGTERM cancels the query.
#[derive(Debug, Clone, Copy)]
pub struct Cancellable<'a, E> {
    /// The edge costs.
    pub edges: &'a E,
    /// Raised by the caller to cancel.
    pub cancel: &'a std::sync::atomic::AtomicBool,
}

impl<E: EdgeCosts> EdgeCosts for Cancellable<'_, E> {
    fn cost(&self, u: usize, h: mapper::Heading) -> f64 {
        self.edges.cost(u, h)
    }
    fn min_multiplier(&self) -> f64 {
        self.edges.min_multiplier()
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Distance (m) from each cell centre to the nearest cell of `path`.
pub fn path_distance_m(geometry: &mapper::GridGeometry, path: &[usize]) -> Vec<f32> {
    let mut site = vec![false; geometry.len()];
    for &c in path {
        if let Some(s) = site.get_mut(c) {
            *s = true;
        }
    }
    edt::distance_m(geometry, &site)
}

/// The goal region: the cell containing the goal first, then every cell whose
/// centre lies within `tolerance_m` of it.
pub fn goal_cells(
    geometry: &mapper::GridGeometry,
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

/// The edge prices of [`FieldEdges`] tabulated per cell and direction, so that the
/// D* Lite inner loops read one number per edge. Kept current by
/// [`EdgeTable::update`] with the changed cells of each field update.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeTable {
    width: i64,
    height: i64,
    reverse_multiplier: f64,
    cost: Vec<[f64; 8]>,
}

impl EdgeTable {
    /// Tabulates every edge of `field`.
    pub fn from_field(field: &QueryField, reverse_multiplier: f64) -> Self {
        let g = field.geometry();
        let e = FieldEdges::new(field, reverse_multiplier);
        let cost = (0..g.len())
            .map(|u| {
                let mut row = [f64::INFINITY; 8];
                for h in Heading::ALL {
                    row[h.index()] = e.cost(u, h);
                }
                row
            })
            .collect();
        Self {
            width: i64::from(g.width),
            height: i64::from(g.height),
            reverse_multiplier,
            cost,
        }
    }

    /// Whether the table was built for a grid of `field`'s size.
    pub fn fits(&self, field: &QueryField) -> bool {
        let g = field.geometry();
        self.width == i64::from(g.width) && self.height == i64::from(g.height)
    }

    /// Re-prices every edge with an endpoint in `cells` from the updated `field`.
    pub fn update(&mut self, field: &QueryField, cells: &[u32]) {
        let e = FieldEdges::new(field, self.reverse_multiplier);
        for &c in cells {
            let c = c as usize;
            if c >= self.cost.len() {
                continue;
            }
            let (ci, cj) = (c as i64 % self.width, c as i64 / self.width);
            for h in Heading::ALL {
                self.cost[c][h.index()] = e.cost(c, h);
                let (di, dj) = h.grid_step();
                let (ni, nj) = (ci + i64::from(di), cj + i64::from(dj));
                if ni >= 0 && nj >= 0 && ni < self.width && nj < self.height {
                    let n = (nj * self.width + ni) as usize;
                    let back = h.opposite();
                    self.cost[n][back.index()] = e.cost(n, back);
                }
            }
        }
    }
}

impl EdgeCosts for EdgeTable {
    #[inline]
    fn cost(&self, u: usize, h: Heading) -> f64 {
        self.cost[u][h.index()]
    }
}
