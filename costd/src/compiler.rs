//! The query-field compiler: full rebuilds and selective updates (docs/design.md §4–5).

use crate::clearance::ObstructionTable;
use crate::kernel::{Kernel, RunJob, View};
use crate::params::CompilerParams;
use crate::simd::{self, SimdLevel};
use crate::stencil::ClearRow;
use crate::{CellRect, CostError, Method, QueryField};
use ipc_types::CellCost;
use rayon::prelude::*;
use terrain::{ChangeSet, Heading, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Fewer cells than this are evaluated on the calling thread.
const PARALLEL_MIN_CELLS: usize = 64;

/// What an update recomputed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct UpdateStats {
    /// (cell, heading) pairs evaluated.
    pub recomputed_pairs: u64,
    /// All pairs of the field (cells × 8).
    pub total_pairs: u64,
    /// Sorted indices of the cells with at least one recomputed heading.
    pub recomputed_cells: Vec<u32>,
    /// Bounding rectangle of `recomputed_cells` (`None` when nothing was recomputed).
    pub rect: Option<CellRect>,
    /// The update was done as a full rebuild (new map, new geometry or a large change).
    pub full_rebuild: bool,
}

impl UpdateStats {
    /// Fraction of all pairs recomputed, in [0, 1].
    pub fn fraction(&self) -> f64 {
        if self.total_pairs == 0 {
            0.0
        } else {
            self.recomputed_pairs as f64 / self.total_pairs as f64
        }
    }
}

/// Reusable buffers of the update path (no allocation per update once warm).
#[derive(Debug, Default)]
struct Scratch {
    obstructions: ObstructionTable,
    /// Per cell: headings to recompute (all zero between updates).
    mask: Vec<u8>,
    /// Cells with a non-zero mask.
    touched: Vec<u32>,
}

/// Compiles the eight-heading query field of one vehicle, policy and method.
///
/// ```
/// use costd::{Compiler, Method};
/// use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
/// use terrain::{GridGeometry, Heading, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
///
/// let g = GridGeometry::new(0.0, 0.0, 0.2, 40, 30).unwrap();
/// let mut map = TerrainMap::new(g, 1, MapParams::default()).unwrap();
/// let flat = MapCell { z_support_m: 0.0, z_upper_m: 0.0, confidence: 1.0, surface: 1,
///     flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED, reserved: 0 };
/// let header = MapIncrementHeader { flags: increment_flags::NEW_MAP, patch_w: 40, patch_h: 30,
///     ..map.header_template() };
/// let changes = map.apply(&header, &vec![flat; 1200]).unwrap();
/// let mut compiler = Compiler::new(&VehicleParams::default(), &Policy::default(), Method::Vctp,
///     &SurfaceCatalogue::builtin(), 0.2).unwrap();
/// let mut field = compiler.full(&map).unwrap();
/// assert_eq!(field.k(g.index(20, 15), Heading::new(0)), Some(1.0)); // flat pavement
/// // Later increments: recompute only the affected pairs.
/// let stats = compiler.update(&map, &changes, &mut field).unwrap();
/// assert!(stats.full_rebuild); // a NEW_MAP increment rebuilds everything
/// ```
#[derive(Debug)]
pub struct Compiler {
    kernel: Kernel,
    resolution_m: f32,
    params: CompilerParams,
    scratch: Scratch,
    /// The instruction set of the kernel (a concrete level, never `Auto`).
    simd: SimdLevel,
}

impl Compiler {
    /// A compiler with default [`CompilerParams`].
    pub fn new(
        vehicle: &VehicleParams,
        policy: &Policy,
        method: Method,
        catalogue: &SurfaceCatalogue,
        resolution_m: f32,
    ) -> Result<Self, CostError> {
        Self::with_params(
            vehicle,
            policy,
            method,
            catalogue,
            resolution_m,
            CompilerParams::default(),
        )
    }

    /// A compiler with explicit parameters (e.g. body-cost weight and priority).
    pub fn with_params(
        vehicle: &VehicleParams,
        policy: &Policy,
        method: Method,
        catalogue: &SurfaceCatalogue,
        resolution_m: f32,
        params: CompilerParams,
    ) -> Result<Self, CostError> {
        Ok(Self {
            kernel: Kernel::new(vehicle, policy, method, catalogue, resolution_m, &params)?,
            resolution_m,
            params,
            scratch: Scratch::default(),
            simd: SimdLevel::best(),
        })
    }

    /// This compiler running its kernel at `level` (`Auto`: the best this CPU has,
    /// the default). Every level gives the same bits (`costd::simd`); an explicit
    /// level the CPU lacks is an error.
    pub fn with_simd(mut self, level: SimdLevel) -> Result<Self, CostError> {
        self.simd = level.resolve()?;
        Ok(self)
    }

    /// The instruction set the kernel runs at (never `Auto`).
    pub fn simd_level(&self) -> SimdLevel {
        self.simd
    }

    /// The method compiled.
    pub fn method(&self) -> Method {
        self.kernel.method
    }

    /// The grid resolution the stencils were built for, m.
    pub fn resolution_m(&self) -> f32 {
        self.resolution_m
    }

    /// The compiler's parameters.
    pub fn params(&self) -> &CompilerParams {
        &self.params
    }

    fn check(&self, map: &TerrainMap) -> Result<(), CostError> {
        let r = map.geometry().resolution_m;
        if r.to_bits() != self.resolution_m.to_bits() {
            return Err(CostError::ResolutionMismatch {
                map_m: r,
                compiler_m: self.resolution_m,
            });
        }
        Ok(())
    }

    /// The full query field of `map`.
    pub fn full(&self, map: &TerrainMap) -> Result<QueryField, CostError> {
        self.check(map)?;
        let mut table = ObstructionTable::default();
        let mut field = QueryField::new(*map.geometry());
        compile_all(&self.kernel, self.simd, map, &mut table, &mut field);
        Ok(field)
    }

    /// The query field of `map` in bands of at most `band_rows` rows: of each row j
    /// the cells `span(j)` = `[i0, i1)` (`None`: none of the row), handed to
    /// `sink(j, i0, cells)`, so that a map too large to hold at 288 bytes per cell can
    /// be stored in another form (e.g. the planner's 56-byte compact field) or only
    /// in part (a corridor). Each pair is bit-identical to [`Self::full`]'s.
    pub fn field_in_bands(
        &self,
        map: &TerrainMap,
        band_rows: u32,
        span: &(dyn Fn(u32) -> Option<(u32, u32)> + Sync),
        sink: &mut dyn FnMut(u32, u32, &[CellCost]),
    ) -> Result<(), CostError> {
        self.check(map)?;
        let g = *map.geometry();
        let _span = tracing::debug_span!("costd.field_in_bands", cells = g.len()).entered();
        let mut table = ObstructionTable::default();
        table.rebuild(map);
        let view = View::new(&self.kernel, map, &table);
        let w = view.width();
        let band_rows = band_rows.clamp(1, g.height.max(1));
        let mut buf = vec![CellCost::default(); band_rows as usize * w];
        let clip = |j: u32| {
            span(j)
                .map(|(i0, i1)| (i0.min(g.width), i1.min(g.width)))
                .filter(|(i0, i1)| i0 < i1)
        };
        let mut j0 = 0u32;
        while j0 < g.height {
            let rows = band_rows.min(g.height - j0);
            let band = &mut buf[..rows as usize * w];
            band.par_chunks_mut(w).enumerate().for_each(|(dj, row)| {
                let j = j0 + dj as u32;
                let Some((i0, i1)) = clip(j) else { return };
                let cells = &mut row[i0 as usize..i1 as usize];
                cells.fill(CellCost::default());
                let job = RunJob::new(&self.kernel, &view, (i0, j), cells, |_| 0xFF);
                simd::run(self.simd, job);
            });
            for dj in 0..rows {
                let j = j0 + dj;
                if let Some((i0, i1)) = clip(j) {
                    let row = &band[dj as usize * w..(dj as usize + 1) * w];
                    sink(j, i0, &row[i0 as usize..i1 as usize]);
                }
            }
            j0 += rows;
        }
        Ok(())
    }

    /// Rebuilds `field` fully from `map` (reusing its storage when the geometry fits).
    pub fn rebuild(
        &mut self,
        map: &TerrainMap,
        field: &mut QueryField,
    ) -> Result<UpdateStats, CostError> {
        self.check(map)?;
        if field.geometry() != map.geometry() {
            *field = QueryField::new(*map.geometry());
        }
        compile_all(
            &self.kernel,
            self.simd,
            map,
            &mut self.scratch.obstructions,
            field,
        );
        let g = map.geometry();
        let n = g.len();
        Ok(UpdateStats {
            recomputed_pairs: (n * Heading::COUNT) as u64,
            total_pairs: (n * Heading::COUNT) as u64,
            recomputed_cells: (0..n as u32).collect(),
            rect: Some(CellRect {
                i0: 0,
                j0: 0,
                w: g.width,
                h: g.height,
            }),
            full_rebuild: true,
        })
    }

    /// Brings `field` (the field of the map before the increment) up to date with
    /// `map` after the increment described by `changes`, recomputing exactly the
    /// pairs whose dependency footprint meets a changed cell. The result is
    /// bit-identical to [`Compiler::full`] of `map`.
    pub fn update(
        &mut self,
        map: &TerrainMap,
        changes: &ChangeSet,
        field: &mut QueryField,
    ) -> Result<UpdateStats, CostError> {
        self.check(map)?;
        let g = *map.geometry();
        let n = g.len();
        let large = (changes.cells.len() + changes.obstruction.len()) as f64
            > self.params.full_rebuild_fraction * n as f64;
        if changes.reset || field.geometry() != map.geometry() || large {
            return self.rebuild(map, field);
        }
        let total_pairs = (n * Heading::COUNT) as u64;
        if changes.is_empty() {
            return Ok(UpdateStats {
                total_pairs,
                ..UpdateStats::default()
            });
        }
        let _span = tracing::debug_span!("costd.update", cells = changes.cells.len()).entered();
        let kernel = &self.kernel;
        let level = self.simd;
        let s = &mut self.scratch;
        if s.mask.len() != n {
            s.mask.clear();
            s.mask.resize(n, 0);
        }
        s.touched.clear();
        {
            let _m = tracing::trace_span!("mark").entered();
            mark(kernel, &g, changes, &mut s.mask, &mut s.touched);
        }
        s.obstructions.sync(map);
        let view = View::new(kernel, map, &s.obstructions);
        // In place, row by row: the runs of cells with a non-zero mask (the
        // touched cells of the row, in order) are evaluated straight into the
        // field, the unmasked headings of a run's cells left as they are.
        let w = g.width as usize;
        let (first, last) = match (s.touched.first(), s.touched.last()) {
            (Some(&a), Some(&b)) => (a as usize / w, b as usize / w),
            _ => (0, 0),
        };
        let mask = &s.mask;
        let eval_row = |(k, row): (usize, &mut [CellCost])| -> u64 {
            let j = first + k;
            let m = &mask[j * w..(j + 1) * w];
            let mut n = 0;
            let mut i = 0;
            while i < w {
                if m[i] == 0 {
                    i += 1;
                    continue;
                }
                let start = i;
                while i < w && m[i] != 0 {
                    i += 1;
                }
                let run = &m[start..i];
                let job = RunJob::new(
                    kernel,
                    &view,
                    (start as u32, j as u32),
                    &mut row[start..i],
                    |l| run[l],
                );
                n += simd::run(level, job);
            }
            n
        };
        let rows = &mut field.cells_mut()[first * w..(last + 1) * w];
        let recomputed_pairs: u64 = {
            let _e = tracing::trace_span!("fit", cells = s.touched.len()).entered();
            if s.touched.len() < PARALLEL_MIN_CELLS {
                rows.chunks_mut(w).enumerate().map(eval_row).sum()
            } else {
                rows.par_chunks_mut(w).enumerate().map(eval_row).sum()
            }
        };
        let (mut i0, mut j0, mut i1, mut j1) = (u32::MAX, u32::MAX, 0u32, 0u32);
        for &c in &s.touched {
            s.mask[c as usize] = 0;
            let (i, j) = g.cell_of(c as usize);
            i0 = i0.min(i);
            j0 = j0.min(j);
            i1 = i1.max(i);
            j1 = j1.max(j);
        }
        let rect = (!s.touched.is_empty()).then(|| CellRect {
            i0,
            j0,
            w: i1 - i0 + 1,
            h: j1 - j0 + 1,
        });
        Ok(UpdateStats {
            recomputed_pairs,
            total_pairs,
            recomputed_cells: s.touched.clone(),
            rect,
            full_rebuild: false,
        })
    }
}

/// Evaluates every pair of `map` into `field` (geometry already matching).
fn compile_all(
    kernel: &Kernel,
    level: SimdLevel,
    map: &TerrainMap,
    table: &mut ObstructionTable,
    field: &mut QueryField,
) {
    let _span = tracing::debug_span!("costd.full", cells = map.geometry().len()).entered();
    table.rebuild(map);
    let view = View::new(kernel, map, table);
    let w = view.width();
    let _fit = tracing::trace_span!("fit").entered();
    field
        .cells_mut()
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(j, row)| {
            let job = RunJob::new(kernel, &view, (0, j as u32), row, |_| 0xFF);
            simd::run(level, job);
        });
}

/// Sets, for every pair whose footprint meets a changed cell, the heading bit of
/// its cell, and lists the cells whose mask became non-zero (sorted).
///
/// Changed cells are taken as row runs and footprints as row runs, so each
/// (changed run, footprint run) pair marks one contiguous interval.
fn mark(
    kernel: &Kernel,
    g: &terrain::GridGeometry,
    changes: &ChangeSet,
    mask: &mut [u8],
    touched: &mut Vec<u32>,
) {
    let w = i64::from(g.width);
    let coupled = kernel.method.couples_headings();
    // Bounding box of everything marked, to collect the touched cells in order.
    let mut bbox = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
    let headings = &kernel.stencils.headings;
    // Layer changes reach a pair through its samples, contact cells and centre.
    if coupled {
        mark_runs(g, &changes.cells, mask, &mut bbox, 1, |_| {
            (&kernel.fit_union, 0xFF)
        });
    } else {
        mark_runs(g, &changes.cells, mask, &mut bbox, Heading::COUNT, |hb| {
            (&headings[hb].fit_runs, 1 << hb)
        });
    }
    // Obstruction flips reach a pair through its clearance rectangle.
    mark_runs(
        g,
        &changes.obstruction,
        mask,
        &mut bbox,
        Heading::COUNT,
        |hb| {
            (
                &headings[hb].clearance_rows,
                if coupled { 0xFF } else { 1 << hb },
            )
        },
    );
    let [bi0, bj0, bi1, bj1] = bbox;
    if bi0 > bi1 {
        return;
    }
    for j in bj0..=bj1 {
        let row = (j * w) as usize;
        for i in bi0..=bi1 {
            if mask[row + i as usize] != 0 {
                touched.push((row + i as usize) as u32);
            }
        }
    }
}

/// ORs `bits` into the mask of every cell whose footprint (row runs, per heading
/// `0..n` from `runs_of`) meets one of `cells`; grows `bbox` = [i0, j0, i1, j1].
fn mark_runs<'a>(
    g: &terrain::GridGeometry,
    cells: &[u32],
    mask: &mut [u8],
    bbox: &mut [i64; 4],
    n: usize,
    runs_of: impl Fn(usize) -> (&'a [ClearRow], u8),
) {
    let (w, h) = (i64::from(g.width), i64::from(g.height));
    for_each_run(cells, g.width, |cj, a, b| {
        for hb in 0..n {
            let (runs, bits) = runs_of(hb);
            for r in runs {
                let tj = i64::from(cj) - i64::from(r.dj);
                if tj < 0 || tj >= h {
                    continue;
                }
                let lo = (i64::from(a) - i64::from(r.hi)).max(0);
                let hi = (i64::from(b) - i64::from(r.lo)).min(w - 1);
                if lo > hi {
                    continue;
                }
                let row = (tj * w) as usize;
                for m in &mut mask[row + lo as usize..=row + hi as usize] {
                    *m |= bits;
                }
                bbox[0] = bbox[0].min(lo);
                bbox[1] = bbox[1].min(tj);
                bbox[2] = bbox[2].max(hi);
                bbox[3] = bbox[3].max(tj);
            }
        }
    });
}

/// Calls `f(j, i_first, i_last)` for each run of consecutive cells of one row in
/// the sorted cell list.
fn for_each_run(cells: &[u32], width: u32, mut f: impl FnMut(u32, u32, u32)) {
    let mut k = 0;
    while k < cells.len() {
        let start = cells[k];
        let mut end = start;
        while k + 1 < cells.len() && cells[k + 1] == end + 1 && (end + 1) % width != 0 {
            end += 1;
            k += 1;
        }
        f(start / width, start % width, end % width);
        k += 1;
    }
}
