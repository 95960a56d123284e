//! Binning a batch of points into the per-cell accumulators: cell indices first
//! (in parallel), then one pass per band of grid rows (bands in parallel), so the
//! returns of each cell are added in batch order whatever the thread count.

use super::cell::CellAccumulator;
use super::point::Point;
use super::surface::Surface;
use rayon::prelude::*;
use terrain::grid::GridGeometry;

/// Index marking a point that is outside the grid.
const OUTSIDE: u32 = u32::MAX;
/// Index marking a non-finite or out-of-range point.
const INVALID: u32 = u32::MAX - 1;

/// Counts of one binning pass.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BinCounts {
    /// Points added to a cell.
    pub used: usize,
    /// Points outside the grid.
    pub outside: usize,
    /// Points with a non-finite coordinate or |z| beyond the elevation range.
    pub invalid: usize,
}

/// The accumulators of a grid, allocated on first touch (8 bytes per untouched cell).
#[derive(Debug, Clone)]
pub struct Bins {
    geometry: GridGeometry,
    cells: Vec<Option<Box<CellAccumulator>>>,
}

impl Bins {
    /// Empty bins for `geometry` (validated by the caller).
    pub fn new(geometry: GridGeometry) -> Self {
        let mut cells = Vec::new();
        cells.resize_with(geometry.len(), || None);
        Self { geometry, cells }
    }

    /// The accumulator of cell `index`, if any return fell there.
    pub fn get(&self, index: usize) -> Option<&CellAccumulator> {
        self.cells.get(index).and_then(|c| c.as_deref())
    }

    /// Cells with an accumulator.
    pub fn allocated(&self) -> usize {
        self.cells.iter().filter(|c| c.is_some()).count()
    }

    /// Adds `points` and returns the sorted, duplicate-free cells they touched.
    /// `epoch` must differ from every earlier batch's.
    pub fn add(
        &mut self,
        points: &[Point],
        epoch: u32,
        max_abs_z_m: f64,
        parallel: bool,
    ) -> (Vec<u32>, BinCounts) {
        let g = self.geometry;
        let idx = point_indices(&g, points, max_abs_z_m, parallel);
        let mut counts = BinCounts::default();
        for &k in &idx {
            match k {
                OUTSIDE => counts.outside += 1,
                INVALID => counts.invalid += 1,
                _ => counts.used += 1,
            }
        }
        let touched = if parallel {
            let threads = rayon::current_num_threads().max(1);
            // Bands of whole rows, a few per thread for balance.
            let rows = (g.height as usize).div_ceil(threads * 4).max(1);
            let band_len = rows * g.width as usize;
            let lists: Vec<Vec<u32>> = self
                .cells
                .par_chunks_mut(band_len)
                .enumerate()
                .map(|(b, band)| add_band(band, b * band_len, &idx, points, epoch, &g))
                .collect();
            lists.concat()
        } else {
            add_band(&mut self.cells, 0, &idx, points, epoch, &g)
        };
        let mut touched = touched;
        touched.sort_unstable();
        (touched, counts)
    }

    /// Classifies `points` (already binned) against `surface` with the body band
    /// `body_band_m` (docs/design.md §12.2); returns how many were above the band.
    /// Points outside the grid, invalid, or in a cell without support are skipped.
    pub fn classify(
        &mut self,
        points: &[Point],
        surface: &Surface,
        body_band_m: f32,
        max_abs_z_m: f64,
        parallel: bool,
    ) -> usize {
        let g = self.geometry;
        let idx = point_indices(&g, points, max_abs_z_m, parallel);
        let run = |band: &mut [Option<Box<CellAccumulator>>], start: usize| -> usize {
            let end = start + band.len();
            let mut above = 0;
            for (k, &c) in idx.iter().enumerate() {
                let c = c as usize;
                if c < start || c >= end {
                    continue;
                }
                let Some(acc) = band[c - start].as_deref_mut() else {
                    continue;
                };
                let p = &points[k];
                let (dx, dy) = offset_in_cell(&g, c, p);
                let Some(h) = surface.height_above(c, dx, dy, p.z_m as f32) else {
                    continue;
                };
                acc.classify(h, body_band_m, p.label);
                if h > body_band_m {
                    above += 1;
                }
            }
            above
        };
        if parallel {
            let threads = rayon::current_num_threads().max(1);
            let rows = (g.height as usize).div_ceil(threads * 4).max(1);
            let band_len = rows * g.width as usize;
            self.cells
                .par_chunks_mut(band_len)
                .enumerate()
                .map(|(b, band)| run(band, b * band_len))
                .sum()
        } else {
            run(&mut self.cells, 0)
        }
    }
}

/// The cell index of every point ([`OUTSIDE`], [`INVALID`] markers).
fn point_indices(g: &GridGeometry, points: &[Point], max_abs_z_m: f64, parallel: bool) -> Vec<u32> {
    let index_of = |p: &Point| -> u32 {
        if !(p.x_m.is_finite() && p.y_m.is_finite() && p.z_m.is_finite())
            || p.z_m.abs() > max_abs_z_m
        {
            return INVALID;
        }
        match g.cell_at(p.x_m, p.y_m) {
            Some((i, j)) => g.index(i, j) as u32,
            None => OUTSIDE,
        }
    };
    if parallel {
        points.par_iter().with_min_len(4096).map(index_of).collect()
    } else {
        points.iter().map(index_of).collect()
    }
}

/// Offset (dx, dy) of point `p` from the centre of cell `index`, m.
#[inline]
fn offset_in_cell(g: &GridGeometry, index: usize, p: &Point) -> (f32, f32) {
    let (i, j) = g.cell_of(index);
    let (cx, cy) = g.cell_center(i, j);
    ((p.x_m - cx) as f32, (p.y_m - cy) as f32)
}

/// Adds the points whose cell lies in `band` (cells `start..start + band.len()`),
/// in batch order; returns the cells first touched in this epoch.
fn add_band(
    band: &mut [Option<Box<CellAccumulator>>],
    start: usize,
    idx: &[u32],
    points: &[Point],
    epoch: u32,
    g: &GridGeometry,
) -> Vec<u32> {
    let end = start + band.len();
    let mut touched = Vec::new();
    for (k, &c) in idx.iter().enumerate() {
        let c = c as usize;
        if c < start || c >= end {
            continue; // also skips the OUTSIDE/INVALID markers (beyond any grid)
        }
        let acc = band[c - start].get_or_insert_with(|| Box::new(CellAccumulator::new()));
        if acc.epoch != epoch {
            acc.epoch = epoch;
            touched.push(c as u32);
        }
        let p = &points[k];
        let (dx, dy) = offset_in_cell(g, c, p);
        acc.add_at(dx, dy, p.z_m as f32, p.label);
    }
    touched
}
