//! Obstruction stamping (docs/design.md §2, Sec. III-E): a cell is an obstruction when the
//! source marks it, when its upper/lower span exceeds the step threshold, or when
//! the support step to any observed 8-neighbour does, net of the local slope
//! ([`step_excess`]: a plane is never a step, whatever the cell size). Recomputed
//! for every changed cell and the cells within two of it, never skipped by
//! selective evaluation.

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
    let mut todo: Vec<u32> = Vec::with_capacity(changed.len() * 5);
    for &c in changed {
        let (i, j) = g.cell_of(c as usize);
        for dj in -2i64..=2 {
            for di in -2i64..=2 {
                let (ni, nj) = (i64::from(i) + di, i64::from(j) + dj);
                if g.contains(ni, nj) {
                    todo.push(g.index(ni as u32, nj as u32) as u32);
                }
            }
        }
    }
    todo.sort_unstable();
    todo.dedup();
    let mut flipped = Vec::new();
    for c in todo {
        let (i, j) = g.cell_of(c as usize);
        restamp(map, i, j, &mut flipped);
    }
    flipped
}

fn restamp(map: &mut TerrainMap, i: u32, j: u32, flipped: &mut Vec<u32>) {
    let index = map.geometry().index(i, j);
    let now = is_obstruction(map, i, j);
    if now != map.obstruction()[index] {
        map.set_obstruction(index, now);
        flipped.push(index as u32);
    }
}
