//! Clearance test (docs/design.md §4): is any stamped obstruction cell's centre inside the
//! body rectangle expanded by d_safe? Answered with a summed-area table of the
//! obstruction layer, so each query costs a few lookups instead of a cell scan:
//! the bounding box of the region first (4 lookups; enough when the region is its
//! box, as at axis-aligned headings), then, only when the box holds an obstruction,
//! one lookup per region row in a per-row "distance to the next obstruction" table.

use crate::stencil::HeadingStencil;
use terrain::TerrainMap;

/// Summed-area table of the obstruction layer: `s[(j)·(w+1) + i]` = number of
/// obstructions in columns 0..i of rows 0..j.
#[derive(Debug, Clone, Default)]
pub(crate) struct ObstructionTable {
    w1: usize,
    width: i64,
    height: i64,
    s: Vec<u32>,
    /// Per cell: columns from it to the first obstruction at or right of it in its
    /// row (0 = obstructed), [`NEXT_UNKNOWN`] when ≥ that many or none.
    next: Vec<u16>,
    /// Scratch of [`ObstructionTable::sync`] (one summed-area row).
    acc: Vec<u32>,
}

/// `next` value meaning "no obstruction within `u16::MAX - 1` columns": the row is
/// then counted in the summed-area table instead.
const NEXT_UNKNOWN: u16 = u16::MAX;

impl ObstructionTable {
    /// Brings the table up to date with `map`'s obstruction layer, whatever map it
    /// was built from: the same as [`ObstructionTable::rebuild`], but for a map of
    /// the same geometry only the rows whose obstruction changed are rebuilt (their
    /// `next` row) and the summed-area rows from the first such row down are moved
    /// by the rows' prefix differences (one vectorisable add per entry right of the
    /// first changed column). The layer the table reflects is read back from
    /// `next` (0 ⟺ obstructed), so no copy of the layer is kept. A selective update
    /// on a 250k-cell map rebuilt the whole table each time (36 % of costd's CPU in
    /// the 50 Hz stress run); with no obstruction change this is one compare pass.
    pub(crate) fn sync(&mut self, map: &TerrainMap) {
        let g = map.geometry();
        let (w, h) = (g.width as usize, g.height as usize);
        if self.width != i64::from(g.width)
            || self.height != i64::from(g.height)
            || self.next.len() != w * h
            || self.s.len() != (w + 1) * (h + 1)
        {
            self.rebuild(map);
            return;
        }
        let obs = map.obstruction();
        let w1 = self.w1;
        // acc[i] = Σ over the changed rows so far of (new − old) obstructions in
        // columns 0..i of that row (wrapping: the table's entries are exact counts
        // and every partial sum is taken modulo 2^32 alike).
        let acc = &mut self.acc;
        acc.clear();
        let mut lo = w1;
        for j in 0..h {
            let row = &obs[j * w..(j + 1) * w];
            let next = &mut self.next[j * w..(j + 1) * w];
            // No short-circuit: a fold the compiler vectorises.
            let differs = row
                .iter()
                .zip(next.iter())
                .fold(false, |a, (&o, &n)| a | (o != (n == 0)));
            if differs {
                if acc.is_empty() {
                    acc.resize(w1, 0);
                }
                let (mut pn, mut po) = (0u32, 0u32);
                for (i, (&o, &n)) in row.iter().zip(next.iter()).enumerate() {
                    let old = n == 0;
                    if o != old && i + 1 < lo {
                        lo = i + 1;
                    }
                    pn += u32::from(o);
                    po += u32::from(old);
                    acc[i + 1] = acc[i + 1].wrapping_add(pn.wrapping_sub(po));
                }
                Self::next_row(next, row);
            }
            if lo < w1 {
                let dst = &mut self.s[(j + 1) * w1 + lo..(j + 2) * w1];
                for (d, &a) in dst.iter_mut().zip(&acc[lo..]) {
                    *d = d.wrapping_add(a);
                }
            }
        }
    }

    /// The `next` row of obstruction row `obs`.
    fn next_row(next: &mut [u16], obs: &[bool]) {
        let mut d = NEXT_UNKNOWN;
        for (n, &o) in next.iter_mut().zip(obs).rev() {
            d = if o {
                0
            } else if d >= NEXT_UNKNOWN - 1 {
                NEXT_UNKNOWN
            } else {
                d + 1
            };
            *n = d;
        }
    }

    /// Rebuilds the table from `map` (reuses the allocation).
    pub(crate) fn rebuild(&mut self, map: &TerrainMap) {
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
        self.next.clear();
        self.next.resize(w * h, NEXT_UNKNOWN);
        for (next, obs) in self.next.chunks_exact_mut(w).zip(obs.chunks_exact(w)) {
            Self::next_row(next, obs);
        }
    }

    /// Whether row `j` holds an obstruction in columns `i0..=i1` (clamped to the grid).
    #[inline(always)]
    fn row_any(&self, j: i64, i0: i64, i1: i64) -> bool {
        let (i0, i1) = (i0.max(0), i1.min(self.width - 1));
        if j < 0 || j >= self.height || i0 > i1 {
            return false;
        }
        match self.next[(j * self.width + i0) as usize] {
            NEXT_UNKNOWN => self.count(i0, j, i1, j) > 0,
            d => i0 + i64::from(d) <= i1,
        }
    }

    /// Obstructions in the inclusive cell rectangle (clamped to the grid).
    #[inline(always)]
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
    #[inline(always)]
    pub(crate) fn blocked(&self, hs: &HeadingStencil, i: u32, j: u32) -> bool {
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
        if hs.clearance_is_box {
            return true;
        }
        hs.clearance_rows.iter().any(|r| {
            self.row_any(
                j + i64::from(r.dj),
                i + i64::from(r.lo),
                i + i64::from(r.hi),
            )
        })
    }

    /// [`ObstructionTable::blocked`] of the `N` consecutive cells (i0 + l, j),
    /// l < N, at once: one box count for the union of their regions (enough when it
    /// is empty), then per region row one walk over the obstructions in the union
    /// of the lanes' windows (each obstruction blocks the lanes whose window holds
    /// it). Same answers as `N` single queries (pinned by the test
    /// `blocked_equals_a_scan_of_the_region_at_every_heading`).
    #[inline(always)]
    pub(crate) fn blocked_run<const N: usize>(
        &self,
        hs: &HeadingStencil,
        i0: u32,
        j: u32,
    ) -> [bool; N] {
        let mut out = [false; N];
        let Some(b) = hs.clearance_box else {
            return out;
        };
        let (i, jj) = (i64::from(i0), i64::from(j));
        let last = N as i64 - 1;
        if self.count(
            i + i64::from(b.di0),
            jj + i64::from(b.dj0),
            i + last + i64::from(b.di1),
            jj + i64::from(b.dj1),
        ) == 0
        {
            return out;
        }
        if hs.clearance_is_box {
            for (l, o) in out.iter_mut().enumerate() {
                *o = self.blocked(hs, i0 + l as u32, j);
            }
            return out;
        }
        let mut left = N;
        for r in &hs.clearance_rows {
            let row = jj + i64::from(r.dj);
            if row < 0 || row >= self.height {
                continue;
            }
            let (lo, hi) = (i + i64::from(r.lo), i + i64::from(r.hi));
            // Obstructions in columns lo..=hi + last (clamped) block lanes
            // p − hi ..= p − lo.
            let end = (hi + last).min(self.width - 1);
            let mut p = lo.max(0);
            while p <= end {
                match self.next[(row * self.width + p) as usize] {
                    NEXT_UNKNOWN => {
                        if self.count(p, row, end, row) == 0 {
                            break;
                        }
                        // Only on rows of ≥ 65 535 columns: fall back to the lanes.
                        for (l, o) in out.iter_mut().enumerate() {
                            *o = self.blocked(hs, i0 + l as u32, j);
                        }
                        return out;
                    }
                    d => p += i64::from(d),
                }
                if p > end {
                    break;
                }
                let (l0, l1) = ((p - hi).max(0), (p - lo).min(last));
                for o in &mut out[l0 as usize..=l1 as usize] {
                    if !*o {
                        *o = true;
                        left -= 1;
                    }
                }
                if left == 0 {
                    return out;
                }
                p += 1;
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::stencil::Stencils;
    use crate::CompilerParams;
    use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
    use terrain::{GridGeometry, MapParams, SurfaceCatalogue, VehicleParams};

    /// A `w × h` map at 0.2 m whose cell k is obstructed when `obstructed(k)`.
    fn map(w: u32, h: u32, obstructed: impl Fn(usize) -> bool) -> TerrainMap {
        let g = GridGeometry::new(0.0, 0.0, 0.2, w, h).unwrap();
        let mut map = TerrainMap::new(g, 1, MapParams::default()).unwrap();
        let cells: Vec<MapCell> = (0..g.len())
            .map(|k| MapCell {
                z_support_m: 0.0,
                z_upper_m: if obstructed(k) { 1.0 } else { 0.0 },
                confidence: 1.0,
                surface: 1,
                flags: cell_flags::GEOMETRY_OBSERVED
                    | cell_flags::SURFACE_OBSERVED
                    | if obstructed(k) {
                        cell_flags::OBSTRUCTION
                    } else {
                        0
                    },
                reserved: 0,
            })
            .collect();
        let header = MapIncrementHeader {
            flags: increment_flags::NEW_MAP,
            patch_w: w,
            patch_h: h,
            ..map.header_template()
        };
        map.apply(&header, &cells).unwrap();
        map
    }

    #[test]
    fn blocked_equals_a_scan_of_the_region_at_every_heading() {
        let (w, h) = (70u32, 50u32);
        // Sparse pseudo-random obstructions: about half the regions hold one.
        let m = map(w, h, |k| {
            ((k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) % 600 == 0
        });
        let obs = m.obstruction();
        assert!(obs.iter().any(|&o| o) && obs.iter().any(|&o| !o));
        let st = Stencils::new(
            &VehicleParams::default(),
            &SurfaceCatalogue::builtin(),
            0.2,
            &CompilerParams::default(),
        )
        .unwrap();
        let mut t = ObstructionTable::default();
        t.rebuild(&m);
        let (mut yes, mut no) = (0, 0);
        for hs in &st.headings {
            for j in 0..h {
                for i in 0..w {
                    let scan = hs.clearance_rows.iter().any(|r| {
                        let jj = i64::from(j) + i64::from(r.dj);
                        (r.lo..=r.hi).any(|di| {
                            let ii = i64::from(i) + i64::from(di);
                            (0..i64::from(w)).contains(&ii)
                                && (0..i64::from(h)).contains(&jj)
                                && obs[(jj * i64::from(w) + ii) as usize]
                        })
                    });
                    assert_eq!(t.blocked(hs, i, j), scan, "cell ({i}, {j})");
                    if i + 8 <= w {
                        let run = t.blocked_run::<8>(hs, i, j);
                        for (l, &b) in run.iter().enumerate() {
                            assert_eq!(
                                b,
                                t.blocked(hs, i + l as u32, j),
                                "run at ({i}, {j}) lane {l}"
                            );
                        }
                    }
                    if scan {
                        yes += 1;
                    } else {
                        no += 1;
                    }
                }
            }
        }
        assert!(yes > 1000 && no > 1000, "{yes} blocked, {no} clear");
    }

    #[test]
    fn rows_beyond_the_distance_table_fall_back_to_counting() {
        let w = 70_000u32;
        let m = map(w, 1, |k| k == 69_990);
        let mut t = ObstructionTable::default();
        t.rebuild(&m);
        assert_eq!(t.next[0], NEXT_UNKNOWN);
        assert_eq!(t.next[69_000], 990);
        assert_eq!(t.next[69_990], 0);
        assert_eq!(t.next[69_991], NEXT_UNKNOWN);
        assert!(t.row_any(0, 0, 69_995));
        assert!(!t.row_any(0, 0, 69_000));
        assert!(t.row_any(0, 69_000, 80_000));
        assert!(!t.row_any(0, 69_991, 80_000));
        assert!(!t.row_any(1, 0, 80_000) && !t.row_any(-1, 0, 80_000));
    }

    /// The table's contents (for comparing a synced table with a rebuilt one).
    fn contents(t: &ObstructionTable) -> (usize, i64, i64, &[u32], &[u16]) {
        (t.w1, t.width, t.height, &t.s, &t.next)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Synced from the table of any earlier map (same or other geometry, or
        /// none), the table equals the one rebuilt from scratch.
        #[test]
        fn sync_from_any_earlier_map_equals_a_rebuild(
            (w, h) in (1u32..40, 1u32..30),
            density in 1u64..40,
            seeds in proptest::collection::vec(proptest::prelude::any::<u64>(), 1..5),
            other in proptest::prelude::any::<bool>(),
        ) {
            let layer = |seed: u64, k: usize| {
                ((k as u64 ^ seed).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) % density == 0
            };
            let mut synced = ObstructionTable::default();
            if other {
                synced.sync(&map(w + 3, h, |k| layer(7, k)));
            }
            for &seed in &seeds {
                // A small patch of change on the previous layer, then a new layer.
                let m = map(w, h, |k| layer(seed, k));
                synced.sync(&m);
                let mut rebuilt = ObstructionTable::default();
                rebuilt.rebuild(&m);
                proptest::prop_assert_eq!(contents(&synced), contents(&rebuilt));
                let patch = seed as usize % (w * h) as usize;
                let m2 = map(w, h, |k| layer(seed, k) ^ (k >= patch && k < patch + 3));
                synced.sync(&m2);
                rebuilt.rebuild(&m2);
                proptest::prop_assert_eq!(contents(&synced), contents(&rebuilt));
            }
        }
    }
}
