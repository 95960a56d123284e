//! Obstruction stamping (docs/design.md §2, Sec. III-E): a cell is an obstruction when the
//! source marks it, when its upper/lower span exceeds the step threshold, or when
//! the support step to any observed 8-neighbour does. Recomputed for every changed
//! cell and its neighbours, never skipped by selective evaluation.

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
    for dj in -1i64..=1 {
        for di in -1i64..=1 {
            if di == 0 && dj == 0 {
                continue;
            }
            let (ni, nj) = (i64::from(i) + di, i64::from(j) + dj);
            if !g.contains(ni, nj) {
                continue;
            }
            let n = g.index(ni as u32, nj as u32);
            if map.geometry_observed(n) && (map.z_support()[n] - zs).abs() > step {
                return true;
            }
        }
    }
    false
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

/// Restamps the given cells and their 8-neighbours; returns the sorted cells whose
/// state flipped.
pub fn restamp_around(map: &mut TerrainMap, changed: &[u32]) -> Vec<u32> {
    let g = *map.geometry();
    let mut todo: Vec<u32> = Vec::with_capacity(changed.len() * 3);
    for &c in changed {
        let (i, j) = g.cell_of(c as usize);
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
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
