//! Distance from cell centres to the guidance path Π_g, answered on demand (ours,
//! docs/decisions.md): the lattice search reads it only at the cells it reaches (tens
//! of thousands), so instead of a distance transform over the whole map (O(cells) per
//! plan and repair) the path cells are binned into square buckets and each query
//! scans buckets in growing rings until no unscanned bucket can hold a closer cell.
//! The value is the same f32 as [`crate::edt::distance_m`] gives (exact integer
//! squared distance, then √ · resolution), so routes do not change.

use terrain::GridGeometry;

/// Bucket edge, cells.
const BUCKET: u32 = 16;

/// The path cells of Π_g, bucketed for nearest-cell queries.
#[derive(Debug, Clone)]
pub(crate) struct PathDistance {
    width: u32,
    resolution_m: f64,
    /// Buckets per row and column.
    bw: u32,
    bh: u32,
    /// `start[b]..start[b + 1]` indexes `cells` for bucket b (row-major).
    start: Vec<u32>,
    /// Path cells (column, row), grouped by bucket.
    cells: Vec<(u32, u32)>,
}

impl PathDistance {
    /// Buckets the cells of `path` (cell indices; out-of-grid ones ignored).
    pub(crate) fn new(geometry: &GridGeometry, path: &[usize]) -> Self {
        let (w, h) = (geometry.width, geometry.height);
        let (bw, bh) = (w.div_ceil(BUCKET), h.div_ceil(BUCKET));
        let nb = (bw * bh) as usize;
        let mut ij: Vec<(u32, u32, u32)> = path
            .iter()
            .filter(|&&c| c < geometry.len())
            .map(|&c| {
                let (i, j) = geometry.cell_of(c);
                (((j / BUCKET) * bw + i / BUCKET), i, j)
            })
            .collect();
        ij.sort_unstable();
        ij.dedup();
        let mut start = vec![0u32; nb + 1];
        for &(b, _, _) in &ij {
            start[b as usize + 1] += 1;
        }
        for b in 0..nb {
            start[b + 1] += start[b];
        }
        Self {
            width: w,
            resolution_m: f64::from(geometry.resolution_m),
            bw,
            bh,
            start,
            cells: ij.into_iter().map(|(_, i, j)| (i, j)).collect(),
        }
    }

    /// Distance (m) from the centre of cell `c` to the nearest path cell centre;
    /// ∞ when the path is empty.
    pub(crate) fn at(&self, c: usize) -> f32 {
        if self.cells.is_empty() {
            return f32::INFINITY;
        }
        let c = c as u32;
        let (ci, cj) = (c % self.width, c / self.width);
        let (bi, bj) = (i64::from(ci / BUCKET), i64::from(cj / BUCKET));
        let mut best = u64::MAX;
        let reach = i64::from(self.bw.max(self.bh));
        for ring in 0..=reach {
            for y in bj - ring..=bj + ring {
                if y < 0 || y >= i64::from(self.bh) {
                    continue;
                }
                let edge_row = (y - bj).abs() == ring;
                let mut x = bi - ring;
                while x <= bi + ring {
                    if x >= 0 && x < i64::from(self.bw) {
                        let b = (y as u32 * self.bw + x as u32) as usize;
                        let (lo, hi) = (self.start[b] as usize, self.start[b + 1] as usize);
                        for &(pi, pj) in &self.cells[lo..hi] {
                            let dx = u64::from(pi.abs_diff(ci));
                            let dy = u64::from(pj.abs_diff(cj));
                            best = best.min(dx * dx + dy * dy);
                        }
                    }
                    // Inner rows of the ring: only its first and last bucket.
                    x += if edge_row || ring == 0 { 1 } else { 2 * ring };
                }
            }
            // Cells in rings beyond `ring` are more than ring·BUCKET cells away
            // along x or y.
            let bound = ring as u64 * u64::from(BUCKET);
            if best != u64::MAX && best <= bound * bound {
                break;
            }
        }
        ((best as f64).sqrt() * self.resolution_m) as f32
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::edt;

    #[test]
    fn equals_the_distance_transform() {
        let g = GridGeometry::new(0.0, 0.0, 0.2, 83, 47).unwrap();
        let mut seed = 12345u64;
        for n in [0usize, 1, 3, 40, 200] {
            let path: Vec<usize> = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 33) as usize % g.len()
                })
                .collect();
            let mut site = vec![false; g.len()];
            for &c in &path {
                site[c] = true;
            }
            let edt = edt::distance_m(&g, &site);
            let lazy = PathDistance::new(&g, &path);
            for (c, &e) in edt.iter().enumerate() {
                assert_eq!(
                    lazy.at(c).to_bits(),
                    e.to_bits(),
                    "cell {c}, {n} path cells"
                );
            }
        }
    }
}
