//! A fresh grid A* with the `pathfinding` crate over the same edge prices as D* Lite:
//! the reference of the repair benchmark (docs/design.md §10).

use crate::dstar::EdgeCosts;
use terrain::{GridGeometry, Heading};

/// Cost units per cost metre of the integer A* (pathfinding needs `Ord` costs).
pub(crate) const MICRO: f64 = 1e6;

/// Cost (cost metres) of the cheapest grid path from `start` to any cell of `goals`
/// with a fresh A* (octile heuristic), or `None` when unreachable.
pub fn astar_cost<E: EdgeCosts>(
    geometry: &GridGeometry,
    edges: &E,
    start: usize,
    goals: &[usize],
) -> Option<f64> {
    let w = i64::from(geometry.width);
    let h = i64::from(geometry.height);
    let res = f64::from(geometry.resolution_m);
    let mut is_goal = vec![false; geometry.len()];
    for &g in goals {
        if let Some(x) = is_goal.get_mut(g) {
            *x = true;
        }
    }
    let goal_xy: Vec<(i64, i64)> = goals
        .iter()
        .map(|&g| (g as i64 % w, g as i64 / w))
        .collect();
    let scale = edges.min_multiplier();
    let heuristic = |&c: &usize| -> u64 {
        let (ci, cj) = (c as i64 % w, c as i64 / w);
        let best = goal_xy
            .iter()
            .map(|&(gi, gj)| {
                let (dx, dy) = ((ci - gi).abs() as f64, (cj - gj).abs() as f64);
                let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
                (hi - lo + lo * std::f64::consts::SQRT_2) * res * scale
            })
            .fold(f64::INFINITY, f64::min);
        // Floor keeps the integer heuristic admissible for the rounded edge costs.
        ((best * MICRO).floor() - 8.0).max(0.0) as u64
    };
    let successors = |&c: &usize| -> Vec<(usize, u64)> {
        let (ci, cj) = (c as i64 % w, c as i64 / w);
        let mut v = Vec::with_capacity(8);
        for d in Heading::ALL {
            let (di, dj) = d.grid_step();
            let (ni, nj) = (ci + i64::from(di), cj + i64::from(dj));
            if ni < 0 || nj < 0 || ni >= w || nj >= h {
                continue;
            }
            let cost = edges.cost(c, d);
            if cost.is_finite() {
                v.push(((nj * w + ni) as usize, (cost * MICRO).round() as u64));
            }
        }
        v
    };
    pathfinding::prelude::astar(&start, successors, heuristic, |c| is_goal[*c])
        .map(|(_, cost)| cost as f64 / MICRO)
}
