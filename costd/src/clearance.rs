//! Clearance test (docs/design.md §4): is any stamped obstruction cell's centre inside the
//! body rectangle expanded by d_safe? Answered with a summed-area table of the
//! obstruction layer, so each query costs a few lookups instead of a cell scan.

use crate::stencil::HeadingStencil;
use mapper::TerrainMap;

/// Summed-area table of the obstruction layer: `s[(j)·(w+1) + i]` = number of
/// obstructions in columns 0..i of rows 0..j.
#[derive(Debug, Clone, Default)]
pub(crate) struct ObstructionTable {
    w1: usize,
    width: i64,
    height: i64,
    s: Vec<u32>,
}

impl ObstructionTable {
    /// Rebuilds the table from `map` (reuses the allocation).
    pub fn rebuild(&mut self, map: &TerrainMap) {
        let g = map.geometry();
        let (w, h) = (g.width as usize, g.height as usize);
        self.w1 = w + 1;
        self.width = i64::from(g.width);
        self.height = i64::from(g.height);
        self.s.clear();
        self.s.resize((w + 1) * (h + 1), 0);
        let obs = map.obstruction();
        for j in 0..h {
            let mut row = 0u32;
            for i in 0..w {
                row += u32::from(obs[j * w + i]);
                self.s[(j + 1) * self.w1 + i + 1] = self.s[j * self.w1 + i + 1] + row;
            }
        }
    }

    /// Obstructions in the inclusive cell rectangle (clamped to the grid).
    #[inline]
    fn count(&self, i0: i64, j0: i64, i1: i64, j1: i64) -> u32 {
        let (i0, j0) = (i0.max(0), j0.max(0));
        let (i1, j1) = (i1.min(self.width - 1), j1.min(self.height - 1));
        if i0 > i1 || j0 > j1 {
            return 0;
        }
        let (i0, j0, i1, j1) = (i0 as usize, j0 as usize, i1 as usize + 1, j1 as usize + 1);
        let s = &self.s;
        // Inclusion–exclusion; wrapping keeps intermediate values exact.
        s[j1 * self.w1 + i1]
            .wrapping_sub(s[j0 * self.w1 + i1])
            .wrapping_sub(s[j1 * self.w1 + i0])
            .wrapping_add(s[j0 * self.w1 + i0])
    }

    /// Whether the clearance region of heading stencil `hs` at cell (i, j) holds an
    /// obstruction. Cells outside the grid are not obstructions.
    #[inline]
    pub fn blocked(&self, hs: &HeadingStencil, i: u32, j: u32) -> bool {
        let Some(b) = hs.clearance_box else {
            return false;
        };
        let (i, j) = (i64::from(i), i64::from(j));
        if self.count(
            i + i64::from(b.di0),
            j + i64::from(b.dj0),
            i + i64::from(b.di1),
            j + i64::from(b.dj1),
        ) == 0
        {
            return false;
        }
        hs.clearance_rows.iter().any(|r| {
            let jj = j + i64::from(r.dj);
            self.count(i + i64::from(r.lo), jj, i + i64::from(r.hi), jj) > 0
        })
    }
}
