//! The map's stamped obstruction layer as the planner's checks read it: one bit per
//! cell and the distance from each cell centre to the nearest obstruction centre.
//!
//! [`Obstacles::rect_hits`] is the inner test of the swept-rectangle check and of the
//! fine checker (every 1.25 cm of a candidate route), so it is built to be cheap and
//! exact: the distance transform answers "nothing within reach" at once; otherwise
//! only the rows of the rectangle's axis-aligned bounding box are visited, each as
//! one or two 64-bit words of the bit layer, and only obstruction cells in them are
//! tested against the rotated rectangle. The answer is the same as testing every
//! cell centre within the rectangle's half diagonal (property test in this file).

use crate::edt;
use terrain::GridGeometry;

/// The map's stamped obstruction layer with its distance transform.
#[derive(Debug, Clone)]
pub struct Obstacles {
    geometry: GridGeometry,
    /// Obstruction flags, bit `i % 64` of word `j · words_per_row + i / 64`.
    bits: Vec<u64>,
    words_per_row: usize,
    distance_m: Vec<f32>,
}

impl Obstacles {
    /// From the map's stamped obstruction layer.
    pub fn from_map(map: &terrain::TerrainMap) -> Self {
        Self::new(*map.geometry(), map.obstruction().to_vec())
    }

    /// From an explicit obstruction layer (row-major, one flag per cell; a short
    /// layer leaves the missing cells free, flags beyond the grid are ignored).
    pub fn new(geometry: GridGeometry, mut obstruction: Vec<bool>) -> Self {
        obstruction.resize(geometry.len(), false);
        let distance_m = edt::distance_m(&geometry, &obstruction);
        let w = geometry.width as usize;
        let words_per_row = w.div_ceil(64);
        let mut bits = vec![0u64; words_per_row * geometry.height as usize];
        for (c, _) in obstruction.iter().enumerate().filter(|(_, &o)| o) {
            let (i, j) = (c % w, c / w);
            if let Some(word) = bits.get_mut(j * words_per_row + i / 64) {
                *word |= 1 << (i % 64);
            }
        }
        Self {
            geometry,
            bits,
            words_per_row,
            distance_m,
        }
    }

    /// Grid geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Whether cell (i, j) (signed) is an obstruction; outside the grid: no.
    #[inline]
    pub fn at(&self, i: i64, j: i64) -> bool {
        self.geometry.contains(i, j)
            && self.bits[j as usize * self.words_per_row + i as usize / 64] & (1 << (i % 64)) != 0
    }

    /// Whether any of the cells (i0..=i1, j) (signed; clamped to the grid) is an
    /// obstruction: a word or two of the bit layer.
    #[inline]
    pub fn row_any(&self, j: i64, i0: i64, i1: i64) -> bool {
        let g = &self.geometry;
        let (i0, i1) = (i0.max(0), i1.min(i64::from(g.width) - 1));
        if j < 0 || j >= i64::from(g.height) || i0 > i1 {
            return false;
        }
        let row = j as usize * self.words_per_row;
        (i0 / 64..=i1 / 64).any(|word| self.masked_word(row, word, i0, i1) != 0)
    }

    /// Word `word` of the row starting at bit-layer index `row`, keeping only the
    /// bits of columns `i0..=i1` (in-grid columns, `i0 ≤ i1`).
    #[inline]
    fn masked_word(&self, row: usize, word: i64, i0: i64, i1: i64) -> u64 {
        let mut m = self.bits[row + word as usize];
        if word == i0 / 64 {
            m &= u64::MAX << (i0 % 64);
        }
        if word == i1 / 64 {
            m &= u64::MAX >> (63 - i1 % 64);
        }
        m
    }

    /// Distance from cell (i, j)'s centre to the nearest obstruction centre, m
    /// (`None` outside the grid).
    #[inline]
    pub fn distance(&self, i: i64, j: i64) -> Option<f32> {
        self.geometry
            .contains(i, j)
            .then(|| self.distance_m[j as usize * self.geometry.width as usize + i as usize])
    }

    /// Whether any obstruction centre lies in the rectangle of half extents (hl, hw)
    /// at the map pose (x, y, ψ) (boundary included).
    pub fn rect_hits(&self, x: f64, y: f64, psi: f64, hl: f64, hw: f64) -> bool {
        let g = &self.geometry;
        let r = f64::from(g.resolution_m);
        // The pose in cell units: cell i's centre is at fi = i.
        let fi = (x - g.origin_x_m) / r - 0.5;
        let fj = (y - g.origin_y_m) / r - 0.5;
        let (ci, cj) = (fi.round() as i64, fj.round() as i64);
        let half_diag = hl.hypot(hw);
        if let Some(d) = self.distance(ci, cj) {
            if f64::from(d) > half_diag + r * std::f64::consts::FRAC_1_SQRT_2 + 1e-9 {
                return false;
            }
        }
        let (c, s) = (psi.cos(), psi.sin());
        // Cells within the half diagonal (a bound that holds whatever ψ), narrowed
        // to the rectangle's axis-aligned bounding box; the 1e-6-cell margin keeps
        // every centre the exact test below could accept.
        let reach = (half_diag / r).ceil() as i64 + 1;
        let ex = (hl * c.abs() + hw * s.abs()) / r + 1e-6;
        let ey = (hl * s.abs() + hw * c.abs()) / r + 1e-6;
        let (w, h) = (i64::from(g.width), i64::from(g.height));
        let span = |f: f64, e: f64, centre: i64, n: i64| {
            let lo = ((f - e).ceil() as i64)
                .max(centre.saturating_sub(reach))
                .max(0);
            let hi = ((f + e).floor() as i64)
                .min(centre.saturating_add(reach))
                .min(n - 1);
            (lo, hi)
        };
        let (i_lo, i_hi) = span(fi, ex, ci, w);
        let (j_lo, j_hi) = span(fj, ey, cj, h);
        if i_lo > i_hi || j_lo > j_hi {
            return false;
        }
        for j in j_lo..=j_hi {
            let row = j as usize * self.words_per_row;
            for word in (i_lo / 64)..=(i_hi / 64) {
                let mut m = self.masked_word(row, word, i_lo, i_hi);
                while m != 0 {
                    let i = word * 64 + i64::from(m.trailing_zeros());
                    m &= m - 1;
                    let dx = g.origin_x_m + (i as f64 + 0.5) * r - x;
                    let dy = g.origin_y_m + (j as f64 + 0.5) * r - y;
                    // As `lattice::primitives::in_rect`, with ψ's cosine and sine
                    // computed once.
                    let lx = c * dx + s * dy;
                    let ly = -s * dx + c * dy;
                    if lx.abs() <= hl && ly.abs() <= hw {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::lattice::primitives::in_rect;
    use proptest::prelude::*;

    /// The definition: every obstruction centre within the half diagonal (+ 1 cell)
    /// of the pose's cell, tested against the rectangle.
    fn reference(o: &Obstacles, x: f64, y: f64, psi: f64, hl: f64, hw: f64) -> bool {
        let g = o.geometry();
        let r = f64::from(g.resolution_m);
        let ci = ((x - g.origin_x_m) / r - 0.5).round() as i64;
        let cj = ((y - g.origin_y_m) / r - 0.5).round() as i64;
        let reach = (hl.hypot(hw) / r).ceil() as i64 + 1;
        (cj - reach..=cj + reach).any(|j| {
            (ci - reach..=ci + reach).any(|i| {
                o.at(i, j)
                    && in_rect(
                        g.origin_x_m + (i as f64 + 0.5) * r,
                        g.origin_y_m + (j as f64 + 0.5) * r,
                        x,
                        y,
                        psi,
                        hl,
                        hw,
                    )
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn rect_hits_equals_the_definition(
            w in 20u32..140,
            h in 20u32..90,
            res in prop_oneof![Just(0.1f32), Just(0.2f32), Just(0.25f32)],
            density in 0.0f64..0.05,
            seed in any::<u64>(),
            poses in proptest::collection::vec(
                (0.0f64..1.0, 0.0f64..1.0, -4.0f64..4.0, 0.2f64..2.5, 0.2f64..1.8), 200),
        ) {
            let g = GridGeometry::new(-3.0, 7.5, res, w, h).unwrap();
            let mut state = seed | 1;
            let obstruction: Vec<bool> = (0..g.len())
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state % 10_000) as f64 / 10_000.0 < density
                })
                .collect();
            let o = Obstacles::new(g, obstruction.clone());
            for (c, &b) in obstruction.iter().enumerate() {
                let (i, j) = g.cell_of(c);
                prop_assert_eq!(o.at(i64::from(i), i64::from(j)), b);
            }
            // Row runs (also partly or wholly off the map) against the cells.
            for (k, &(u, v, psi, hl, hw)) in poses.iter().enumerate() {
                let j = (v * f64::from(h + 4)) as i64 - 2;
                let i0 = (u * f64::from(w + 140)) as i64 - 70;
                let i1 = i0 + ((psi + 4.0) * 20.0 * hl * hw) as i64 - (k % 3) as i64;
                prop_assert_eq!(
                    o.row_any(j, i0, i1),
                    (i0..=i1).any(|i| o.at(i, j)),
                    "row {} columns {}..={}", j, i0, i1
                );
            }
            let (ew, eh) = g.extent_m();
            for (u, v, psi, hl, hw) in poses {
                // Poses reach a little beyond the map on every side.
                let x = g.origin_x_m - 1.0 + u * (ew + 2.0);
                let y = g.origin_y_m - 1.0 + v * (eh + 2.0);
                prop_assert_eq!(
                    o.rect_hits(x, y, psi, hl, hw),
                    reference(&o, x, y, psi, hl, hw),
                    "pose ({}, {}, {}) half extents ({}, {})", x, y, psi, hl, hw
                );
            }
        }
    }

    #[test]
    fn a_single_obstruction_is_hit_on_the_boundary_and_missed_beyond_it() {
        let g = GridGeometry::new(0.0, 0.0, 1.0, 200, 3).unwrap();
        let mut obstruction = vec![false; g.len()];
        // Cell (130, 1), centre (130.5, 1.5): beyond the first 64-bit word of its row.
        obstruction[g.index(130, 1)] = true;
        let o = Obstacles::new(g, obstruction.clone());
        assert!(o.at(130, 1) && !o.at(129, 1) && !o.at(-1, 1) && !o.at(130, 3));
        // A layer of the wrong length: missing cells free, extra flags ignored.
        let short = Obstacles::new(g, obstruction[..g.index(131, 1)].to_vec());
        assert!(short.at(130, 1) && !short.at(131, 1));
        let long = Obstacles::new(g, [obstruction, vec![true; 50]].concat());
        assert!(long.at(130, 1) && !long.at(0, 2));
        assert!(o.rect_hits(128.5, 1.5, 0.0, 2.0, 0.5));
        assert!(!o.rect_hits(128.4, 1.5, 0.0, 2.0, 0.5));
        // Turned by 90°: the long side now runs along y.
        assert!(!o.rect_hits(128.5, 1.5, std::f64::consts::FRAC_PI_2, 2.0, 0.5));
    }
}
