//! Point-cloud fusion (docs/design.md §12): registered points with an optional
//! class label → the map's cells at its resolution, and per batch of points the one
//! increment that covers exactly the cells it changed (an example is on [`Fusion`]).
//!
//! Pure: no I/O, no IPC (the LAS reader is [`crate::sensors::las`]; the ROS 2 bag
//! reader and the `mapper` process feed the same API).
//!
//! Per cell ([`cell::CellAccumulator`], docs/design.md §12 "Per cell"): `z_support` is
//! a low quantile of the returns (capped at the 8th-lowest), `z_upper` the highest,
//! the surface the label with most votes and γ = c_win / (n_labelled + k); fewer than
//! `min_points` returns stay unobserved. Obstructions: the map's stamping rule
//! (`terrain::stamping`) plus obstruction-labelled returns. Optionally a gated local
//! plane fills a small start patch, flagged *inferred* ([`StartFill`]).

pub mod bins;
pub mod cell;
pub mod deadband;
mod error;
pub mod fill;
pub mod params;
mod plane;
pub mod point;
pub mod surface;
mod tin;

pub use bins::BinCounts;
pub use cell::CellAccumulator;
pub use deadband::PublishDeadband;
pub use error::FusionError;
pub use params::{FusionParams, StartFill, LOWEST_KEPT};
pub use point::{Point, PointLabel};
pub use surface::{CellRect, CellSupport, Surface, SurfaceParams};

use bins::Bins;
use ipc_types::{increment_flags, MapCell, MapIncrementHeader};
use rayon::prelude::*;
use terrain::grid::GridGeometry;
use terrain::increment::Increment;
use terrain::map::{ChangeSet, MapParams, TerrainMap};

/// What one batch did.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutcome {
    /// The increment to publish or record: the bounding rectangle of the changed
    /// cells, with the current values of every cell in it (the unchanged ones equal
    /// what a receiver already holds, so applying it changes exactly
    /// `changes.cells`). `None` when nothing changed. The first one carries
    /// `NEW_MAP`.
    pub increment: Option<Increment>,
    /// The change set applying `increment` gives (cells and stamped obstructions),
    /// as `TerrainMap::apply` computes it on fusion's own map.
    pub changes: ChangeSet,
    /// Counts of the batch.
    pub stats: BatchStats,
}

/// Counts of one batch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BatchStats {
    /// Points offered.
    pub points: usize,
    /// Points added to a cell.
    pub used: usize,
    /// Points outside the grid (dropped).
    pub outside: usize,
    /// Points with a non-finite coordinate or |z| beyond the elevation range (dropped).
    pub invalid: usize,
    /// Cells that received a return.
    pub cells_touched: usize,
    /// Cells whose published state changed.
    pub cells_changed: usize,
    /// Cells currently filled by the start patch (inferred).
    pub cells_inferred: usize,
    /// Returns above the body band (overhead: wires, canopy), support-surface
    /// model only.
    pub overhead: usize,
}

/// Incremental fusion onto one fixed grid.
///
/// ```
/// use mapper::fusion::{Fusion, FusionParams, Point};
/// use terrain::GridGeometry;
/// let g = GridGeometry::new(0.0, 0.0, 0.2, 50, 50).unwrap();
/// let mut f = Fusion::new(g, 7, FusionParams::default()).unwrap();
/// // 400 returns at z = 0.5 m in the cell [1.0, 1.2) × [1.0, 1.2).
/// let pts: Vec<Point> = (0..400).map(|k| Point::new(1.05 + 0.005 * (k % 20) as f64,
///     1.05 + 0.005 * (k / 20) as f64, 0.5)).collect();
/// let out = f.add_batch(&pts, 1_000).unwrap();
/// let inc = out.increment.unwrap(); // the first increment carries NEW_MAP
/// assert_eq!(out.changes.cells.len(), 1);
/// assert_eq!(f.map().z_support()[out.changes.cells[0] as usize], 0.5);
/// # let _ = inc;
/// ```
#[derive(Debug, Clone)]
pub struct Fusion {
    params: FusionParams,
    bins: Bins,
    map: TerrainMap,
    epoch: u32,
    seq: u64,
    started: bool,
    inferred: Vec<u32>,
    /// The support surface (support-surface model only).
    surface: Option<Surface>,
}

impl Fusion {
    /// Fusion onto `geometry` for map `map_id`; the map starts all-unobserved.
    pub fn new(
        geometry: GridGeometry,
        map_id: u64,
        params: FusionParams,
    ) -> Result<Self, FusionError> {
        params.validate()?;
        let map = TerrainMap::new(geometry, map_id, MapParams::default())?;
        Ok(Self {
            params,
            bins: Bins::new(geometry),
            map,
            epoch: 0,
            seq: 0,
            started: false,
            inferred: Vec::new(),
            surface: params.surface.map(|_| Surface::new(&geometry)),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FusionParams {
        &self.params
    }

    /// The grid.
    pub fn geometry(&self) -> &GridGeometry {
        self.map.geometry()
    }

    /// The published map: what a receiver of every increment so far holds.
    pub fn map(&self) -> &TerrainMap {
        &self.map
    }

    /// The accumulator of cell `index`, if any return fell there.
    pub fn accumulator(&self, index: usize) -> Option<&CellAccumulator> {
        self.bins.get(index)
    }

    /// Number of increments produced so far (the last one's `seq`).
    pub fn increments(&self) -> u64 {
        self.seq
    }

    /// Adds a batch of points observed at `stamp_ns` and returns the increment of
    /// the cells it changed. Non-finite and out-of-grid points are dropped and
    /// counted; the map is never partially updated.
    pub fn add_batch(
        &mut self,
        points: &[Point],
        stamp_ns: u64,
    ) -> Result<BatchOutcome, FusionError> {
        let _span = tracing::debug_span!("fusion_batch", points = points.len()).entered();
        let parallel = points.len() >= self.params.parallel_min_points;
        let (touched, mut stats) = self.bin(points);
        // New values of the touched cells (support-surface model: of every cell
        // whose support the batch may move), and of the start patch, if enabled.
        let mut updates: Vec<(u32, MapCell)> = match self.params.surface {
            None => {
                let _s = tracing::trace_span!("finalize").entered();
                touched
                    .iter()
                    .map(|&c| (c, self.finalized(c as usize)))
                    .collect()
            }
            Some(sp) => {
                let g = *self.map.geometry();
                let Some(region) = touched_region(&g, &touched, sp.max_edge_m) else {
                    return Ok(BatchOutcome {
                        increment: None,
                        changes: ChangeSet::default(),
                        stats,
                    });
                };
                let mut moved = Vec::new();
                if let Some(surface) = self.surface.as_mut() {
                    moved = surface.rebuild(&self.bins, &self.params, &sp, &g, region);
                    let _s = tracing::trace_span!("classify").entered();
                    stats.overhead = self.bins.classify(
                        points,
                        surface,
                        sp.body_band_m as f32,
                        self.params.max_abs_z_m,
                        parallel,
                    );
                }
                // Only the cells whose inputs changed: the returns (touched) or
                // the support (moved); any other cell of the region would
                // finalize to the value it had, already published or within the
                // deadband of it.
                let _s = tracing::trace_span!("finalize").entered();
                merge_sorted(&touched, &moved)
                    .map(|c| (c, self.finalized(c as usize)))
                    .collect()
            }
        };
        if let Some(fill) = self.params.start_fill {
            let _s = tracing::trace_span!("start_fill").entered();
            let filled =
                fill::fill_start_patch(&fill, &self.params, &self.bins, self.map.geometry());
            fill::merge_fill(&mut updates, &mut self.inferred, filled);
        }
        stats.cells_inferred = self.inferred.len();
        let changes = {
            let _s = tracing::trace_span!("apply").entered();
            self.apply_updates(&updates)?
        };
        stats.cells_changed = changes.cells.len();
        let increment = self.increment_of(&changes.cells, stamp_ns);
        Ok(BatchOutcome {
            increment,
            changes,
            stats,
        })
    }

    /// The map cell of `index` from the accumulated returns (and the support
    /// surface, in that model), without the start patch: what publishing would
    /// send for it now. The published map holds it, within the map's change
    /// tolerance (and the publish deadband, if any), for every cell.
    pub fn finalized(&self, index: usize) -> MapCell {
        let acc = self.bins.get(index);
        match &self.surface {
            None => acc.map_or(MapCell::UNOBSERVED, |a| a.finalize(&self.params)),
            Some(surface) => {
                CellAccumulator::finalize_on_surface(acc, surface.at(index), &self.params)
            }
        }
    }

    /// The binning pass of an offline import (a survey file streamed once per
    /// pass, docs/design.md §12.2): bins a batch into the accumulators without publishing. Call
    /// [`Self::build_surface`] after the last batch, then [`Self::classify_pass`]
    /// over the same points, then [`Self::publish_all`].
    pub fn bin_pass(&mut self, points: &[Point]) -> BatchStats {
        self.bin(points).1
    }

    /// Bins a batch in a new epoch: the sorted cells it touched and its counts.
    fn bin(&mut self, points: &[Point]) -> (Vec<u32>, BatchStats) {
        let _s = tracing::trace_span!("bin").entered();
        self.epoch = self.epoch.wrapping_add(1).max(1);
        let parallel = points.len() >= self.params.parallel_min_points;
        let (touched, counts) =
            self.bins
                .add(points, self.epoch, self.params.max_abs_z_m, parallel);
        let stats = BatchStats {
            points: points.len(),
            used: counts.used,
            outside: counts.outside,
            invalid: counts.invalid,
            cells_touched: touched.len(),
            ..BatchStats::default()
        };
        (touched, stats)
    }

    /// Between the passes of an offline import: the support surface of the whole
    /// grid from every binned return (nothing in the per-cell model).
    pub fn build_surface(&mut self) {
        let g = *self.map.geometry();
        if let (Some(sp), Some(surface)) = (self.params.surface, self.surface.as_mut()) {
            surface.build_all(&self.bins, &self.params, &sp, &g);
        }
    }

    /// The classification pass of an offline import: classifies a batch (the same
    /// points as the binning pass) against the support surface; returns the returns above the body band.
    pub fn classify_pass(&mut self, points: &[Point]) -> usize {
        let (Some(sp), Some(surface)) = (self.params.surface, self.surface.as_ref()) else {
            return 0;
        };
        let parallel = points.len() >= self.params.parallel_min_points;
        self.bins.classify(
            points,
            surface,
            sp.body_band_m as f32,
            self.params.max_abs_z_m,
            parallel,
        )
    }

    /// The end of an offline import: publishes every cell (and the start patch)
    /// onto the map; the change set is that of the whole grid. No increment is
    /// produced (take [`Self::snapshot`]).
    pub fn publish_all(&mut self) -> Result<ChangeSet, FusionError> {
        let cells = self.map.geometry().len() as u32;
        let this = &*self;
        let mut updates: Vec<(u32, MapCell)> = {
            let _s = tracing::trace_span!("finalize").entered();
            (0..cells)
                .into_par_iter()
                .with_min_len(4096)
                .map(|c| (c, this.finalized(c as usize)))
                .filter(|(_, cell)| cell.flags != 0)
                .collect()
        };
        if let Some(fill) = self.params.start_fill {
            let filled =
                fill::fill_start_patch(&fill, &self.params, &self.bins, self.map.geometry());
            fill::merge_fill(&mut updates, &mut self.inferred, filled);
        }
        self.started = true;
        self.apply_updates(&updates)
    }

    /// The support surface (support-surface model only).
    pub fn surface(&self) -> Option<&Surface> {
        self.surface.as_ref()
    }

    /// The whole published map as one `NEW_MAP` increment (a snapshot reply, or a
    /// recording's single increment), stamped `stamp_ns`. Does not count as a
    /// produced increment.
    pub fn snapshot(&self, stamp_ns: u64) -> Increment {
        let g = self.map.geometry();
        let header = MapIncrementHeader {
            flags: increment_flags::NEW_MAP,
            seq: self.seq.max(1),
            stamp_ns,
            patch_i0: 0,
            patch_j0: 0,
            patch_w: g.width,
            patch_h: g.height,
            ..self.map.header_template()
        };
        let cells = (0..g.len()).map(|k| self.map.cell(k)).collect();
        Increment { header, cells }
    }

    /// Applies new cell values (sorted by index) to the published map through
    /// `TerrainMap::apply` on their bounding rectangle; returns its change set.
    /// Values within the publish deadband of the published ones are left out.
    fn apply_updates(&mut self, updates: &[(u32, MapCell)]) -> Result<ChangeSet, FusionError> {
        let band = self.params.publish_deadband;
        let kept: Vec<(u32, MapCell)>;
        let updates = if band.is_exact() {
            updates
        } else {
            kept = updates
                .iter()
                .filter(|(c, new)| band.exceeds(&self.map.cell(*c as usize), new))
                .copied()
                .collect();
            &kept
        };
        let Some(rect) = bounding_rect(self.map.geometry(), updates.iter().map(|u| u.0)) else {
            return Ok(ChangeSet::default());
        };
        let mut cells = self.patch_cells(&rect);
        let g = *self.map.geometry();
        for &(c, cell) in updates {
            let (i, j) = g.cell_of(c as usize);
            cells[((j - rect.j0) * rect.w + (i - rect.i0)) as usize] = cell;
        }
        let header = self.header(&rect, 0, 0);
        Ok(self.map.apply(&header, &cells)?)
    }

    /// The increment of `changed` (sorted cell indices) from the published map.
    fn increment_of(&mut self, changed: &[u32], stamp_ns: u64) -> Option<Increment> {
        let rect = bounding_rect(self.map.geometry(), changed.iter().copied())?;
        let flags = if self.started {
            0
        } else {
            increment_flags::NEW_MAP
        };
        self.started = true;
        self.seq += 1;
        let header = self.header(&rect, flags, stamp_ns);
        let cells = self.patch_cells(&rect);
        Some(Increment { header, cells })
    }

    fn header(&self, r: &Rect, flags: u32, stamp_ns: u64) -> MapIncrementHeader {
        MapIncrementHeader {
            flags,
            seq: self.seq,
            stamp_ns,
            patch_i0: r.i0,
            patch_j0: r.j0,
            patch_w: r.w,
            patch_h: r.h,
            ..self.map.header_template()
        }
    }

    fn patch_cells(&self, r: &Rect) -> Vec<MapCell> {
        let g = self.map.geometry();
        let mut cells = Vec::with_capacity(r.w as usize * r.h as usize);
        for j in r.j0..r.j0 + r.h {
            for i in r.i0..r.i0 + r.w {
                cells.push(self.map.cell(g.index(i, j)));
            }
        }
        cells
    }
}

/// A rectangle of cells: columns `i0..i0 + w`, rows `j0..j0 + h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    i0: u32,
    j0: u32,
    w: u32,
    h: u32,
}

/// The cells whose support a batch touching `touched` (sorted cells) may move: their
/// bounding rectangle grown by the longest TIN edge.
fn touched_region(g: &GridGeometry, touched: &[u32], max_edge_m: f64) -> Option<CellRect> {
    let r = bounding_rect(g, touched.iter().copied())?;
    let margin = surface::edge_margin_cells(max_edge_m, g);
    Some(
        CellRect {
            i0: r.i0,
            j0: r.j0,
            i1: r.i0 + r.w,
            j1: r.j0 + r.h,
        }
        .grown(margin, g),
    )
}

/// The union of two sorted, duplicate-free cell lists, sorted.
fn merge_sorted<'a>(a: &'a [u32], b: &'a [u32]) -> impl Iterator<Item = u32> + 'a {
    let (mut x, mut y) = (a.iter().peekable(), b.iter().peekable());
    std::iter::from_fn(move || match (x.peek(), y.peek()) {
        (Some(&&p), Some(&&q)) if p == q => {
            x.next();
            y.next()
        }
        (Some(&&p), Some(&&q)) if p < q => x.next(),
        (Some(_), Some(_)) | (None, Some(_)) => y.next(),
        (Some(_), None) => x.next(),
        (None, None) => None,
    })
    .copied()
}

fn bounding_rect(g: &GridGeometry, cells: impl Iterator<Item = u32>) -> Option<Rect> {
    let (i0, j0, i1, j1) = g.bounding_box(cells)?;
    Some(Rect {
        i0,
        j0,
        w: i1 - i0 + 1,
        h: j1 - j0 + 1,
    })
}
