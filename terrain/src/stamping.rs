//! Obstruction stamping (docs/design.md §2, Sec. III-E): a cell is an obstruction when the
//! source marks it, when its upper/lower span exceeds the step threshold, or when
//! the support step to any observed 8-neighbour does, net of the local slope
//! ([`step_excess`]: a plane is never a step, whatever the cell size). Recomputed
//! for every changed cell and the cells within two of it, never skipped by
//! selective evaluation.

use crate::grid::GridGeometry;
use crate::map::TerrainMap;
use ipc_types::cell_flags;

/// The stamped obstruction state of cell (i, j) from the current layers.
pub fn is_obstruction(map: &TerrainMap, i: u32, j: u32) -> bool {
    let g = map.geometry();
    let index = g.index(i, j);
    let flags = map.flags()[index];
    if flags & cell_flags::OBSTRUCTION != 0 {
        return true;
    }
    if flags & cell_flags::GEOMETRY_OBSERVED == 0 {
        return false;
    }
    let step = map.params().obstruction_step_m;
    let zs = map.z_support()[index];
    let zu = map.z_upper()[index];
    if zu.is_finite() && zu - zs > step {
        return true;
    }
    let z_at = |i: i64, j: i64| -> Option<f32> {
        if !g.contains(i, j) {
            return None;
        }
        let n = g.index(i as u32, j as u32);
        map.geometry_observed(n).then(|| map.z_support()[n])
    };
    let (ci, cj) = (i64::from(i), i64::from(j));
    for dj in -1i64..=1 {
        for di in -1i64..=1 {
            if di == 0 && dj == 0 {
                continue;
            }
            let Some(zn) = z_at(ci + di, cj + dj) else {
                continue;
            };
            let d = zn - zs;
            if d.abs() <= step {
                continue;
            }
            // The slope's share of d: the same step one cell behind the cell or one
            // beyond the neighbour; at the edge of the data (neither observed), the
            // parallel pairs one cell to either side.
            let mut predicted: [Option<f32>; 7] = [None; 7];
            if let Some(zb) = z_at(ci - di, cj - dj) {
                predicted[0] = Some(zs - zb);
            }
            if let Some(zf) = z_at(ci + 2 * di, cj + 2 * dj) {
                predicted[1] = Some(zf - zn);
            }
            // Both sides known: their mean too (exact on any quadratic, so a
            // curvature at the cell's scale is never a step).
            if let (Some(b), Some(f)) = (predicted[0], predicted[1]) {
                predicted[6] = Some(0.5 * (b + f));
            }
            if predicted[0].is_none() && predicted[1].is_none() {
                for (slot, (si, sj)) in [(1, 0), (-1, 0), (0, 1), (0, -1)].into_iter().enumerate() {
                    if let (Some(a), Some(b)) =
                        (z_at(ci + si, cj + sj), z_at(ci + di + si, cj + dj + sj))
                    {
                        predicted[2 + slot] = Some(b - a);
                    }
                }
            }
            if step_excess(d, &predicted) > step {
                return true;
            }
        }
    }
    false
}

/// The support step `d` = z_neighbour − z_cell that the local slope does not
/// explain, m (docs/design.md §2): `d` less whichever of the `predicted` steps (the
/// same step taken next to the pair, where observed) explains most of it; `|d|`
/// when none is known. On a plane this is 0 at any cell size; between flat ground
/// and a raised box it is the box height, as with the plain difference.
pub fn step_excess(d: f32, predicted: &[Option<f32>]) -> f32 {
    predicted
        .iter()
        .flatten()
        .map(|p| (d - p).abs())
        .fold(d.abs(), f32::min)
}

/// Restamps every cell; returns the cells whose state flipped.
pub fn restamp_all(map: &mut TerrainMap) -> Vec<u32> {
    let g = *map.geometry();
    let mut flipped = Vec::new();
    for j in 0..g.height {
        for i in 0..g.width {
            restamp(map, i, j, &mut flipped);
        }
    }
    flipped
}

/// Restamps the given cells and the cells within two of them (a cell's state reads
/// its neighbours and the cells beyond them, [`step_excess`]); returns the sorted
/// cells whose state flipped.
pub fn restamp_around(map: &mut TerrainMap, changed: &[u32]) -> Vec<u32> {
    let g = *map.geometry();
    let mut flipped = Vec::new();
    for_cells_within_two(&g, changed, |i, j| restamp(map, i, j, &mut flipped));
    flipped
}

/// Calls `f(i, j)` once for every cell within two (Chebyshev) of a cell of
/// `changed`, in increasing index order. Dense sets (the neighbourhoods fill an
/// eighth or more of their bounding box, e.g. a survey's whole-grid publish) are
/// marked in a mask over that box; sparse ones are listed, sorted and deduplicated.
/// Either way the same cells in the same order, without 25 entries per changed
/// cell held at once for a dense set.
fn for_cells_within_two(g: &GridGeometry, changed: &[u32], mut f: impl FnMut(u32, u32)) {
    let Some((i0, j0, i1, j1)) = within_two_box(g, changed) else {
        return;
    };
    let (w, h) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    let neighbourhoods = changed.len().saturating_mul(25);
    if neighbourhoods.saturating_mul(8) >= w.saturating_mul(h) {
        let mut mask = vec![false; w * h];
        for &c in changed {
            let (i, j) = g.cell_of(c as usize);
            let (a0, a1) = (i.saturating_sub(2).max(i0), (i + 2).min(i1));
            for jj in j.saturating_sub(2).max(j0)..=(j + 2).min(j1) {
                let row = (jj - j0) as usize * w;
                mask[row + (a0 - i0) as usize..=row + (a1 - i0) as usize].fill(true);
            }
        }
        for (k, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
            f(i0 + (k % w) as u32, j0 + (k / w) as u32);
        }
        return;
    }
    let mut todo: Vec<u32> = Vec::with_capacity(neighbourhoods);
    for &c in changed {
        let (i, j) = g.cell_of(c as usize);
        for jj in j.saturating_sub(2)..=(j + 2).min(j1) {
            for ii in i.saturating_sub(2)..=(i + 2).min(i1) {
                todo.push(g.index(ii, jj) as u32);
            }
        }
    }
    todo.sort_unstable();
    todo.dedup();
    for c in todo {
        let (i, j) = g.cell_of(c as usize);
        f(i, j);
    }
}

/// The box (i0, j0, i1, j1), inclusive, of the cells within two of `changed`,
/// clipped to the grid; `None` when `changed` is empty.
fn within_two_box(g: &GridGeometry, changed: &[u32]) -> Option<(u32, u32, u32, u32)> {
    let (i0, j0, i1, j1) = g.bounding_box(changed.iter().copied())?;
    Some((
        i0.saturating_sub(2),
        j0.saturating_sub(2),
        (i1 + 2).min(g.width - 1),
        (j1 + 2).min(g.height - 1),
    ))
}

fn restamp(map: &mut TerrainMap, i: u32, j: u32, flipped: &mut Vec<u32>) {
    let index = map.geometry().index(i, j);
    let now = is_obstruction(map, i, j);
    if now != map.obstruction()[index] {
        map.set_obstruction(index, now);
        flipped.push(index as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The cells within two of `changed`, by brute force over the grid.
    fn naive(g: &GridGeometry, changed: &[u32]) -> Vec<(u32, u32)> {
        let near: Vec<(u32, u32)> = changed.iter().map(|&c| g.cell_of(c as usize)).collect();
        let mut out = Vec::new();
        for j in 0..g.height {
            for i in 0..g.width {
                if near
                    .iter()
                    .any(|&(a, b)| a.abs_diff(i) <= 2 && b.abs_diff(j) <= 2)
                {
                    out.push((i, j));
                }
            }
        }
        out
    }

    proptest! {
        /// Dense sets (the mask) and sparse ones (the sorted list) visit exactly
        /// the cells within two of a changed cell, once each, in index order.
        #[test]
        fn within_two_visits_each_neighbour_once_in_order(
            w in 1u32..40, h in 1u32..40,
            picks in proptest::collection::vec(any::<u32>(), 0..60),
        ) {
            let g = GridGeometry::new(0.0, 0.0, 0.2, w, h).unwrap();
            let mut changed: Vec<u32> = picks.iter().map(|p| p % (w * h)).collect();
            changed.sort_unstable();
            changed.dedup();
            let mut seen = Vec::new();
            for_cells_within_two(&g, &changed, |i, j| seen.push((i, j)));
            prop_assert_eq!(seen, naive(&g, &changed));
        }
    }

    #[test]
    fn far_apart_cells_take_the_sparse_path_and_visit_their_neighbourhoods() {
        let g = GridGeometry::new(0.0, 0.0, 0.2, 100, 100).unwrap();
        let changed = [g.index(0, 0) as u32, g.index(99, 99) as u32];
        let (i0, j0, i1, j1) = within_two_box(&g, &changed).unwrap();
        let area = ((i1 - i0 + 1) * (j1 - j0 + 1)) as usize;
        assert!(changed.len() * 25 * 8 < area, "the sparse path");
        let mut seen = Vec::new();
        for_cells_within_two(&g, &changed, |i, j| seen.push((i, j)));
        assert_eq!(seen.len(), 18);
        assert_eq!(seen, naive(&g, &changed));
    }
}
