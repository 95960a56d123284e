//! The support surface of fusion (docs/design.md §12.2): a TIN through one ground
//! candidate per cell, read at the cell centres, so that the support a vehicle is
//! fitted on does not depend on where in its cell a return fell, and sparse surveys
//! give a surface between their returns.
//!
//! Pure: no I/O. Used by [`super::Fusion`] when [`super::FusionParams::surface`] is set.

use super::bins::Bins;
use super::params::FusionParams;
use super::tin;
use terrain::GridGeometry;

/// Parameters of the support-surface model. Units in the names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Longest TIN edge interpolated across, m: a cell without enough returns gets
    /// the support of the triangle of ground candidates its centre lies in when
    /// every edge of that triangle is at most this long (a gap wider than it is
    /// never filled). Default 1.0 m (a scan); surveys derive it from the measured
    /// point spacing (`vctp map from-las --fill-edge auto`).
    pub max_edge_m: f64,
    /// The body band, m: returns more than this above the support surface
    /// (overhead wires, canopy, a bridge over the route) are counted as overhead
    /// and neither raise `z_upper` nor vote for an obstruction. The vehicle's body
    /// height plus a margin (`terrain::VehicleParams::body_band_m`). Default 2.3 m.
    pub body_band_m: f64,
}

/// Ground-candidate filter: a cell's lowest return is not ground when it lies more
/// than the body band above the cone of slope `GROUND_CONE_SLOPE` (m/m, 45°) raised
/// on the other cells' candidates (a wire, canopy or a roof with no ground return
/// beneath it in that cell): that cell's support is interpolated instead.
pub const GROUND_CONE_SLOPE: f64 = 1.0;

impl Default for SurfaceParams {
    fn default() -> Self {
        Self {
            max_edge_m: 1.0,
            body_band_m: 2.3,
        }
    }
}

/// Cells within one longest TIN edge of a cell, plus one: how far a changed ground
/// candidate can move the support.
pub fn edge_margin_cells(max_edge_m: f64, g: &GridGeometry) -> u32 {
    (max_edge_m / f64::from(g.resolution_m))
        .ceil()
        .min(f64::from(u32::MAX / 4)) as u32
        + 1
}

/// A rectangle of cells: columns `i0..i1`, rows `j0..j1` (exclusive ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellRect {
    /// First column.
    pub i0: u32,
    /// First row.
    pub j0: u32,
    /// One past the last column.
    pub i1: u32,
    /// One past the last row.
    pub j1: u32,
}

impl CellRect {
    /// The whole grid.
    pub fn all(g: &GridGeometry) -> Self {
        Self {
            i0: 0,
            j0: 0,
            i1: g.width,
            j1: g.height,
        }
    }

    /// Grown by `m` cells on every side, clipped to the grid.
    pub fn grown(&self, m: u32, g: &GridGeometry) -> Self {
        Self {
            i0: self.i0.saturating_sub(m),
            j0: self.j0.saturating_sub(m),
            i1: self.i1.saturating_add(m).min(g.width),
            j1: self.j1.saturating_add(m).min(g.height),
        }
    }

    /// Whether cell (i, j) lies inside.
    pub fn contains(&self, i: u32, j: u32) -> bool {
        i >= self.i0 && i < self.i1 && j >= self.j0 && j < self.j1
    }
}

/// The support surface of every cell: height at the centre, gradient and support
/// confidence (NaN height where there is none).
#[derive(Debug, Clone)]
pub struct Surface {
    z_m: Vec<f32>,
    gx: Vec<f32>,
    gy: Vec<f32>,
    confidence: Vec<f32>,
    own: Vec<bool>,
    /// The region's support before a rebuild (kept to reuse its allocation).
    scratch: Vec<SupportBits>,
}

/// Height, gradient and confidence bits and ownership of one cell's support.
type SupportBits = (u32, u32, u32, u32, bool);

/// The cell indices of `r`, row-major (increasing).
fn region_indices(g: &GridGeometry, r: CellRect) -> impl Iterator<Item = usize> + '_ {
    (r.j0..r.j1).flat_map(move |j| (r.i0..r.i1).map(move |i| g.index(i, j)))
}

/// The support of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellSupport {
    /// Support height at the cell centre, m.
    pub z_m: f32,
    /// Gradient along x and y, m/m (0 where the cell is not in a valid triangle).
    pub gradient: [f32; 2],
    /// 1 for a cell with its own ground candidate; else 1 − d/`max_edge_m`, d the
    /// distance from the centre to the nearest candidate of its triangle.
    pub confidence: f32,
    /// The cell has a ground candidate of its own (observed support); else the
    /// support is interpolated (inferred).
    pub own: bool,
}

impl Surface {
    /// No support anywhere, for `g`.
    pub fn new(g: &GridGeometry) -> Self {
        let n = g.len();
        Self {
            z_m: vec![f32::NAN; n],
            gx: vec![0.0; n],
            gy: vec![0.0; n],
            confidence: vec![0.0; n],
            own: vec![false; n],
            scratch: Vec::new(),
        }
    }

    /// The support of cell `index`, if any.
    pub fn at(&self, index: usize) -> Option<CellSupport> {
        let z = *self.z_m.get(index)?;
        z.is_finite().then(|| CellSupport {
            z_m: z,
            gradient: [self.gx[index], self.gy[index]],
            confidence: self.confidence[index],
            own: self.own[index],
        })
    }

    /// Height of a return at offset (dx, dy) m from the centre of cell `index` above
    /// the support there, m; `None` without support.
    #[inline]
    pub fn height_above(&self, index: usize, dx: f32, dy: f32, z_m: f32) -> Option<f32> {
        let s = self.at(index)?;
        Some(z_m - (s.z_m + s.gradient[0] * dx + s.gradient[1] * dy))
    }

    /// Recomputes the support of the cells of `region` from the ground candidates
    /// of the cells within `max_edge_m` of it (the TIN there), leaving the other
    /// cells as they are; returns the cells of `region` whose support changed (any
    /// bit of height, gradient, confidence or ownership), in index order.
    pub fn rebuild(
        &mut self,
        bins: &Bins,
        p: &FusionParams,
        sp: &SurfaceParams,
        g: &GridGeometry,
        region: CellRect,
    ) -> Vec<u32> {
        let mut before = std::mem::take(&mut self.scratch);
        before.clear();
        before.extend(region_indices(g, region).map(|k| self.bits(k)));
        self.compute(bins, (p, sp), g, region);
        let changed = region_indices(g, region)
            .zip(&before)
            .filter(|(k, old)| self.bits(*k) != **old)
            .map(|(k, _)| k as u32)
            .collect();
        self.scratch = before;
        changed
    }

    /// The support of every cell from every ground candidate (an offline import's
    /// surface): [`Self::rebuild`] of the whole grid without the change list.
    pub fn build_all(
        &mut self,
        bins: &Bins,
        p: &FusionParams,
        sp: &SurfaceParams,
        g: &GridGeometry,
    ) {
        self.compute(bins, (p, sp), g, CellRect::all(g));
    }

    /// The support of cell `k` as bits, to tell a change.
    fn bits(&self, k: usize) -> SupportBits {
        (
            self.z_m[k].to_bits(),
            self.gx[k].to_bits(),
            self.gy[k].to_bits(),
            self.confidence[k].to_bits(),
            self.own[k],
        )
    }

    /// [`Self::rebuild`] without the change list (`params`: fusion's and the
    /// surface model's).
    fn compute(
        &mut self,
        bins: &Bins,
        params: (&FusionParams, &SurfaceParams),
        g: &GridGeometry,
        region: CellRect,
    ) {
        let _span = tracing::trace_span!("support_surface").entered();
        let (p, sp) = params;
        let res = f64::from(g.resolution_m);
        let from = region.grown(edge_margin_cells(sp.max_edge_m, g), g);
        // One ground candidate per cell with enough returns, row-major, unless it
        // floats above the cone of the others (GROUND_CONE_SLOPE).
        let (w, h) = ((from.i1 - from.i0) as usize, (from.j1 - from.j0) as usize);
        let mut cand: Vec<Option<(f32, f32, f32)>> = Vec::with_capacity(w * h);
        for j in from.j0..from.j1 {
            for i in from.i0..from.i1 {
                let c = bins
                    .get(g.index(i, j))
                    .filter(|a| a.returns() >= p.min_points)
                    .and_then(|a| a.support_point(p.support_quantile));
                cand.push(c);
            }
        }
        let cone = cone_floor(&cand, w, h, res * GROUND_CONE_SLOPE);
        let mut pts: Vec<delaunator::Point> = Vec::new();
        let mut zs: Vec<f64> = Vec::new();
        let mut own: Vec<(usize, usize)> = Vec::new();
        // From here on `cand` holds the accepted candidates only.
        for (local, c) in cand.iter_mut().enumerate() {
            let Some((z, _, _)) = *c else { continue };
            if f64::from(z) > f64::from(cone[local]) + sp.body_band_m {
                *c = None;
                continue;
            }
            let (i, j) = (from.i0 + (local % w) as u32, from.j0 + (local / w) as u32);
            let Some((x, y, z)) = candidate_xyz(*c, g, i, j) else {
                continue;
            };
            pts.push(delaunator::Point { x, y });
            zs.push(z);
            if region.contains(i, j) {
                own.push((g.index(i, j), local));
            }
        }
        for j in region.j0..region.j1 {
            for i in region.i0..region.i1 {
                let k = g.index(i, j);
                self.z_m[k] = f32::NAN;
                self.gx[k] = 0.0;
                self.gy[k] = 0.0;
                self.confidence[k] = 0.0;
                self.own[k] = false;
            }
        }
        if pts.len() >= 3 {
            let tin = {
                let _s = tracing::trace_span!("triangulate", points = pts.len()).entered();
                delaunator::triangulate(&pts)
            };
            let rows = region.j0 as usize * g.width as usize..region.j1 as usize * g.width as usize;
            let layers = tin::Layers {
                z_m: &mut self.z_m[rows.clone()],
                gx: &mut self.gx[rows.clone()],
                gy: &mut self.gy[rows.clone()],
                confidence: &mut self.confidence[rows],
            };
            let tin = tin::Tin {
                pts: &pts,
                zs: &zs,
                triangles: &tin.triangles,
            };
            tin::rasterize(
                g,
                region,
                sp.max_edge_m,
                tin,
                layers,
                tin::PARALLEL_MIN_CELLS,
            );
        }
        // A cell's own candidate: full confidence. Outside every valid triangle
        // (the edge of the data) the support is a least-squares plane through the
        // candidates of the 5 × 5 cells around it, read at the centre, or the
        // candidate itself (slope unknown) when they do not span a plane.
        for (k, local) in own {
            if !self.z_m[k].is_finite() {
                let (i, j) = g.cell_of(k);
                let (cx, cy) = g.cell_center(i, j);
                let near = window(&cand, g, from, local, 2);
                match super::plane::fit(&near, (cx, cy)) {
                    Some((z, gx, gy)) => {
                        self.z_m[k] = z as f32;
                        self.gx[k] = gx as f32;
                        self.gy[k] = gy as f32;
                    }
                    None => {
                        self.z_m[k] = cand[local].map_or(f32::NAN, |c| c.0);
                    }
                }
            }
            self.confidence[k] = 1.0;
            self.own[k] = true;
        }
    }
}

/// The cone floor of the candidates (row-major `w` × `h`, `None` where a cell has
/// none): per cell min over candidates k of z_k + `rise_per_cell`·d_k, d_k the
/// chamfer distance in cells (1 along an axis, √2 diagonally), by two raster passes;
/// +∞ where no candidate exists.
fn cone_floor(
    cand: &[Option<(f32, f32, f32)>],
    w: usize,
    h: usize,
    rise_per_cell: f64,
) -> Vec<f32> {
    let mut e: Vec<f32> = cand
        .iter()
        .map(|c| c.map_or(f32::INFINITY, |c| c.0))
        .collect();
    let (a, d) = (
        rise_per_cell as f32,
        (rise_per_cell * std::f64::consts::SQRT_2) as f32,
    );
    for y in 0..h {
        for x in 0..w {
            let mut v = e[y * w + x];
            if x > 0 {
                v = v.min(e[y * w + x - 1] + a);
            }
            if y > 0 {
                v = v.min(e[(y - 1) * w + x] + a);
                if x > 0 {
                    v = v.min(e[(y - 1) * w + x - 1] + d);
                }
                if x + 1 < w {
                    v = v.min(e[(y - 1) * w + x + 1] + d);
                }
            }
            e[y * w + x] = v;
        }
    }
    for y in (0..h).rev() {
        for x in (0..w).rev() {
            let mut v = e[y * w + x];
            if x + 1 < w {
                v = v.min(e[y * w + x + 1] + a);
            }
            if y + 1 < h {
                v = v.min(e[(y + 1) * w + x] + a);
                if x + 1 < w {
                    v = v.min(e[(y + 1) * w + x + 1] + d);
                }
                if x > 0 {
                    v = v.min(e[(y + 1) * w + x - 1] + d);
                }
            }
            e[y * w + x] = v;
        }
    }
    e
}

/// The accepted candidate `c` of cell (i, j) as a point (x, y, z), m.
fn candidate_xyz(
    c: Option<(f32, f32, f32)>,
    g: &GridGeometry,
    i: u32,
    j: u32,
) -> Option<(f64, f64, f64)> {
    let (z, dx, dy) = c?;
    let (cx, cy) = g.cell_center(i, j);
    Some((cx + f64::from(dx), cy + f64::from(dy), f64::from(z)))
}

/// The accepted candidates (`cand`, row-major over `from`) of the cells within
/// `r` cells of local cell `local`, as points.
fn window(
    cand: &[Option<(f32, f32, f32)>],
    g: &GridGeometry,
    from: CellRect,
    local: usize,
    r: usize,
) -> Vec<(f64, f64, f64)> {
    let (w, h) = ((from.i1 - from.i0) as usize, (from.j1 - from.j0) as usize);
    let (x, y) = (local % w, local / w);
    let mut out = Vec::new();
    for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
        for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
            let (i, j) = (from.i0 + xx as u32, from.j0 + yy as u32);
            if let Some(p) = candidate_xyz(cand[yy * w + xx], g, i, j) {
                out.push(p);
            }
        }
    }
    out
}
